//! Two snakes in one world, each with its own CPG, far apart: each moves
//! exactly as it would alone.

use std::path::Path;

use bevy_ecs::prelude::*;
use serpens::cpg::{CpgPlugin, spawn_network};
use serpens::physics::{LinkPose, PhysicsPlugin, Placement, Robot, spawn_robot_at};
use serpens::scene::Scene;

fn scene(name: &str) -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(format!("{name}.ron"))).unwrap()
}

/// Link centres of each robot after `steps` steps, robots spawned in order.
fn run(snakes: &[(&Scene, Placement)], steps: usize) -> Vec<Vec<[f64; 3]>> {
    let dt = snakes[0].0.simulation().dt;
    let mut world = World::new();
    let mut schedule = Schedule::default();
    CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
    PhysicsPlugin::new(dt).add_to(&mut world, &mut schedule);
    let robots: Vec<Entity> = snakes
        .iter()
        .map(|(scene, placement)| {
            let network = spawn_network(&mut world, scene.network()).unwrap();
            spawn_robot_at(&mut world, network, scene.body(), *placement)
        })
        .collect();
    for _ in 0..steps {
        schedule.run(&mut world);
    }
    robots
        .iter()
        .map(|&r| {
            let links = world.get::<Robot>(r).unwrap().links.clone();
            links.iter().map(|&l| world.get::<LinkPose>(l).unwrap().translation).collect()
        })
        .collect()
}

#[test]
fn two_snakes_move_as_each_would_alone() {
    let (sidewinding, rolling) = (scene("sidewinding"), scene("lateral_rolling"));
    let far = Placement { origin: [0.0, 20.0], heading: 0.0 };
    let steps = 6 * 240;
    let together = run(&[(&sidewinding, Placement::default()), (&rolling, far)], steps);
    let alone_a = run(&[(&sidewinding, Placement::default())], steps);
    let alone_b = run(&[(&rolling, far)], steps);
    let worst = |x: &[[f64; 3]], y: &[[f64; 3]]| {
        x.iter().zip(y).flat_map(|(p, q)| (0..3).map(move |i| (p[i] - q[i]).abs())).fold(0.0, f64::max)
    };
    // The snakes did move, and each followed its solo trajectory.
    assert!(worst(&alone_a[0], &run(&[(&sidewinding, Placement::default())], 1)[0]) > 0.05);
    assert!(
        worst(&together[0], &alone_a[0]) < 1e-6,
        "sidewinder differs by {}",
        worst(&together[0], &alone_a[0])
    );
    assert!(
        worst(&together[1], &alone_b[0]) < 1e-6,
        "roller differs by {}",
        worst(&together[1], &alone_b[0])
    );
}
