//! Two snakes in one world, each with its own CPG: far apart, or with
//! robot collisions off, each moves exactly as it would alone; from the API
//! and from a scene's `robots`.

mod common;

use std::path::Path;

use bevy_ecs::prelude::*;
use serpens::cpg::{CpgPlugin, spawn_network};
use serpens::physics::{LinkPose, PhysicsPlugin, Placement, RobotLinks, RobotMetrics, spawn_robot_at};
use serpens::scene::Scene;
use serpens::sim::Simulation;

fn scene(name: &str) -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(format!("{name}.ron"))).unwrap()
}

/// Link centres of each robot after `steps` steps, robots spawned in order.
fn run(snakes: &[(&Scene, Placement)], steps: usize) -> Vec<Vec<[f64; 3]>> {
    let dt = snakes[0].0.simulation().dt;
    let mut world = World::new();
    let mut schedule = Schedule::default();
    CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
    PhysicsPlugin.add_to(&mut world, &mut schedule);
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
            let links = world.get::<RobotLinks>(r).unwrap().entities().to_vec();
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

/// A scene of `robots` (RON entries), parsed as a file in `scenes/` so
/// that their `scene` paths resolve there.
fn robots_scene(robots: &str, collisions: bool) -> Scene {
    let text = format!(
        "(simulation: (dt: 0.004166666666666667, duration: 6.0, robot_collisions: {collisions}), robots: [{robots}])"
    );
    let origin = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join("inline.ron");
    Scene::parse(&text, &origin.display().to_string()).unwrap()
}

/// Each robot's COM after `seconds`, in the scene's order.
fn coms(scene: &Scene, seconds: f64) -> Vec<[f64; 3]> {
    let mut sim = Simulation::new(scene).unwrap();
    for _ in 0..(seconds / scene.simulation().dt).round() as usize {
        sim.step().unwrap();
    }
    sim.robots().iter().map(|(_, r)| sim.world().get::<RobotMetrics>(r.unwrap()).unwrap().com).collect()
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

#[test]
fn a_scene_places_robots_that_move_as_each_would_alone() {
    let two = scene("two_snakes");
    assert_eq!(two.robots().len(), 2);
    assert_eq!(two.robots()[1].network.name, "roller", "each robot's network is named after it");
    let together = coms(&two, 6.0);
    let sidewinder = r#"(name: "sidewinder", scene: "sidewinding.ron")"#;
    let roller =
        r#"(name: "roller", scene: "lateral_rolling.ron", origin: (0.0, 2.0), heading: 1.5707963267948966)"#;
    let alone = [coms(&robots_scene(sidewinder, false), 6.0)[0], coms(&robots_scene(roller, false), 6.0)[0]];
    for (k, (a, b)) in together.iter().zip(&alone).enumerate() {
        assert!(distance(*a, *b) < 1e-6, "robot {k}: {a:?} together vs {b:?} alone");
    }
    // The roller started heading +y and rolls sideways: along x.
    assert!((together[1][0]).abs() > 0.1, "the roller moved: {:?}", together[1]);
}

#[test]
fn without_robot_collisions_crossing_bodies_pass_through_each_other() {
    // The second sidewinder starts across the first one's body.
    let first = r#"(name: "a", scene: "sidewinding.ron")"#;
    let second =
        r#"(name: "b", scene: "sidewinding.ron", origin: (-0.4, 0.45), heading: 1.5707963267948966)"#;
    let both = format!("{first}, {second}");
    let ghost = coms(&robots_scene(&both, false), 3.0);
    let alone = [coms(&robots_scene(first, false), 3.0)[0], coms(&robots_scene(second, false), 3.0)[0]];
    for (k, (a, b)) in ghost.iter().zip(&alone).enumerate() {
        assert!(distance(*a, *b) < 1e-6, "robot {k} felt the other: {a:?} vs {b:?}");
    }
    // The control: with collisions the bodies push each other.
    let solid = coms(&robots_scene(&both, true), 3.0);
    let pushed = distance(solid[0], alone[0]).max(distance(solid[1], alone[1]));
    assert!(pushed > 0.01, "colliding robots moved only {pushed} m off their solo paths");
}

#[test]
fn several_robots_prefix_their_csv_columns() {
    let sim = Simulation::new(&scene("two_snakes")).unwrap();
    let columns = sim.columns();
    assert_eq!(columns[0], "t");
    assert_eq!(columns[1], "sidewinder.rgl.pitch.theta");
    assert_eq!(columns.last().unwrap(), "roller.heading");
    let one = Simulation::new(&scene("sidewinding")).unwrap().columns().len();
    assert_eq!(columns.len(), 1 + 2 * (one - 1), "t once, then each robot's columns");
}

#[test]
fn a_robot_that_explodes_is_named() {
    let mut sim = Simulation::new(&scene("two_snakes")).unwrap();
    for _ in 0..240 {
        sim.step().unwrap();
    }
    // Fling the roller.
    let roller = sim.robots()[1].1.unwrap();
    common::fling(sim.world_mut(), roller, 4, 500.0);
    let err = sim.step().unwrap_err().to_string();
    assert!(err.contains(" exploded: speed ") && err.ends_with("(robot `roller`)"), "{err}");
}
