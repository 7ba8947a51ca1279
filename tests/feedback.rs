//! Closed loop: sensors and feedback controllers (heading hold, steering to
//! a point) keep the joint commands smooth and do what their presets say.

use std::path::Path;

use bevy_ecs::prelude::*;
use serpens::cli::Simulation;
use serpens::cpg::{CpgPlugin, spawn_network};
use serpens::feedback::{BodySensors, FeedbackPlugin, FeedbackState, spawn_controller};
use serpens::physics::{PhysicsPlugin, Placement, RobotMetrics, spawn_robot_at};
use serpens::scene::Scene;

fn scene(name: &str) -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(format!("{name}.ron"))).unwrap()
}

/// Run a scene for `duration` s and sample, once per simulated second, the
/// cycle-averaged heading (rad) and the COM (m). Open-loop scenes get body
/// sensors too, so both are measured the same way.
fn run(scene: &Scene, duration: f64) -> (Vec<(f64, f64, [f64; 2])>, Simulation) {
    let mut sim = Simulation::new(scene, true).unwrap();
    let robot = sim.robot().unwrap();
    if sim.world().get::<BodySensors>(robot).is_none() {
        sim.world_mut().entity_mut(robot).insert(BodySensors::new(1.0 / scene.network().units[0].frequency));
    }
    let dt = scene.simulation().dt;
    let per_second = (1.0 / dt).round() as usize;
    let mut samples = Vec::new();
    for second in 1..=duration as usize {
        for _ in 0..per_second {
            sim.step().unwrap();
        }
        let s = sim.world().get::<BodySensors>(robot).unwrap();
        samples.push((second as f64, s.mean_heading, s.com));
    }
    (samples, sim)
}

#[test]
fn heading_hold_keeps_the_heading_where_open_loop_drifts() {
    let hold = scene("sidewinding_heading_hold");
    let (closed, sim) = run(&hold, 60.0);
    let held =
        sim.world().iter_entities().find_map(|e| e.get::<FeedbackState>().and_then(|s| s.held_heading));
    let held = held.expect("the controller fixed its heading");
    let worst =
        closed.iter().filter(|(t, ..)| *t >= 30.0).map(|(_, h, _)| (h - held).abs()).fold(0.0, f64::max);
    assert!(worst.to_degrees() < 5.0, "closed loop: {:.2}° off after 30 s", worst.to_degrees());

    let mut open_scene = scene("sidewinding");
    open_scene.file.simulation.duration = 60.0;
    let (open, _) = run(&open_scene, 60.0);
    let start = open[2].1; // at 3 s, when the controller would start
    let drift = (open[59].1 - start).abs();
    assert!(drift > 2.0 * worst && drift.to_degrees() > 5.0, "open loop drifts {:.1}°", drift.to_degrees());
}

#[test]
fn steering_to_a_point_passes_within_one_body_length() {
    let to = scene("sidewinding_to_target");
    let (samples, _) = run(&to, 60.0);
    let target = [2.0, 2.5];
    let closest = samples
        .iter()
        .map(|(_, _, c)| (c[0] - target[0]).hypot(c[1] - target[1]))
        .fold(f64::INFINITY, f64::min);
    let body_length = to.body().length();
    assert!(closest < body_length, "closest approach {closest:.2} m, body length {body_length:.2} m");
    // Open loop it misses by far more.
    let mut open = scene("sidewinding");
    open.file.simulation.duration = 60.0;
    let (free, _) = run(&open, 60.0);
    let free_closest =
        free.iter().map(|(_, _, c)| (c[0] - target[0]).hypot(c[1] - target[1])).fold(f64::INFINITY, f64::min);
    assert!(free_closest > 2.0 * closest, "open loop passes at {free_closest:.2} m");
}

#[test]
fn feedback_never_steps_a_joint_command() {
    let peak = |name: &str| {
        let s = scene(name);
        let (_, sim) = run(&s, 40.0);
        let m = sim.world().get::<RobotMetrics>(sim.robot().unwrap()).unwrap().clone();
        m.peak_command_acceleration.iter().copied().fold(0.0, f64::max)
    };
    let (closed, open) = (peak("sidewinding_heading_hold"), peak("sidewinding"));
    // The second difference of u stays the gait's own: no step, no kink.
    assert!(closed < 1.5 * open, "peak |d²u/dt²| {closed:.2} with feedback vs {open:.2} without");
}

#[test]
fn two_snakes_feedback_loops_stay_independent() {
    let hold = scene("sidewinding_heading_hold");
    let dt = hold.simulation().dt;
    let run_world = |placements: &[Placement]| -> Vec<[f64; 3]> {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
        PhysicsPlugin::new(dt).add_to(&mut world, &mut schedule);
        FeedbackPlugin.add_to(&mut schedule);
        let robots: Vec<Entity> = placements
            .iter()
            .map(|p| {
                let root = spawn_network(&mut world, hold.network()).unwrap();
                let robot = spawn_robot_at(&mut world, root, hold.body(), *p);
                spawn_controller(&mut world, root, hold.network(), robot, &hold.feedback()[0]).unwrap();
                robot
            })
            .collect();
        for _ in 0..(15.0 / dt) as usize {
            schedule.run(&mut world);
        }
        robots.iter().map(|&r| world.get::<RobotMetrics>(r).unwrap().com).collect()
    };
    let a = Placement::default();
    let b = Placement { origin: [0.0, 20.0], heading: 1.0 };
    let together = run_world(&[a, b]);
    let (alone_a, alone_b) = (run_world(&[a])[0], run_world(&[b])[0]);
    let off = |x: [f64; 3], y: [f64; 3]| (0..3).map(|i| (x[i] - y[i]).abs()).fold(0.0, f64::max);
    assert!(off(together[0], alone_a) < 1e-6, "first snake differs by {}", off(together[0], alone_a));
    assert!(off(together[1], alone_b) < 1e-6, "second snake differs by {}", off(together[1], alone_b));
}
