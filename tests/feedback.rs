//! Closed loop: sensors, feedback controllers (heading hold, steering to a
//! point) and sensory phase modulation keep the joint commands smooth and do
//! what their presets say.

use std::path::Path;

use bevy_ecs::prelude::*;
use serpens::cpg::{Couplings, CpgPlugin, IntrinsicFrequency, Phase, PhaseInput, spawn_network};
use serpens::feedback::{
    BodySensors, FeedbackPlugin, FeedbackState, PhaseFeedback, PhaseFeedbackState, PhaseSensor,
    spawn_controller,
};
use serpens::physics::JointState;
use serpens::physics::{PhysicsPlugin, Placement, RobotMetrics, spawn_robot_at};
use serpens::scene::Scene;
use serpens::sim::Simulation;

fn scene(name: &str) -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(format!("{name}.ron"))).unwrap()
}

/// Run a scene for `duration` s and sample, once per simulated second, the
/// cycle-averaged heading (rad) and the COM (m). Open-loop scenes get body
/// sensors too, so both are measured the same way.
fn run(scene: &Scene, duration: f64) -> (Vec<(f64, f64, [f64; 2])>, Simulation) {
    let mut sim = Simulation::new(scene).unwrap();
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
    // The second difference of u stays the gait's own: no step, no kink.
    for (closed, open) in [
        ("sidewinding_heading_hold", "sidewinding"),
        ("lateral_undulation_torque_feedback", "lateral_undulation"),
    ] {
        let (closed, open) = (peak(closed), peak(open));
        assert!(closed < 1.5 * open, "peak |d²u/dt²| {closed:.2} with feedback vs {open:.2} without");
    }
}

/// A lone interneuron with a constant sensory input `s` runs at Adler's
/// `√(ω² − s²)`; removing the input gives back `ω`.
#[test]
fn a_sensory_input_slows_a_neuron_as_adlers_equation_says() {
    let dt = 1.0 / 240.0;
    let mut world = World::new();
    let mut schedule = Schedule::default();
    CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
    let omega = std::f64::consts::TAU * 0.5;
    let s = 0.8 * omega;
    let neuron = world.spawn((Phase(0.0), IntrinsicFrequency(0.5), Couplings::default(), PhaseInput(s))).id();
    let mut rate_over = |world: &mut World, seconds: f64| {
        let before = world.get::<Phase>(neuron).unwrap().0;
        for _ in 0..(seconds / dt).round() as usize {
            schedule.run(world);
        }
        (world.get::<Phase>(neuron).unwrap().0 - before) / seconds
    };
    // 30 s holds whole slow periods of 3.33 s, so the mean rate is exact up to RK4.
    let slowed = rate_over(&mut world, 30.0);
    let adler = (omega * omega - s * s).sqrt();
    assert!((slowed - adler).abs() / adler < 1e-3, "{slowed} rad/s vs Adler's {adler}");
    world.entity_mut(neuron).remove::<PhaseInput>();
    let free = rate_over(&mut world, 4.0);
    assert!((free - omega).abs() < 1e-9, "without its input the neuron runs at ω again: {free}");
}

#[test]
fn phase_feedback_feeds_each_joints_torque_into_its_neuron() {
    let closed = scene("lateral_undulation_torque_feedback");
    let (_, mut sim) = run(&closed, 5.0);
    // Over the last second, every joint's filtered torque leaves zero (an
    // instant may catch one crossing it).
    let mut loudest = std::collections::HashMap::new();
    for _ in 0..240 {
        sim.step().unwrap();
        for e in sim.world().iter_entities() {
            if let Some(state) = e.get::<PhaseFeedbackState>() {
                let peak = loudest.entry(e.id()).or_insert(0.0_f64);
                *peak = peak.max(state.signal.abs());
            }
        }
    }
    let world = sim.world();
    let spec = &closed.network().phase_feedback[0];
    let feedbacks: Vec<(Entity, &PhaseFeedback, &PhaseFeedbackState)> = world
        .iter_entities()
        .filter_map(|e| Some((e.id(), e.get::<PhaseFeedback>()?, e.get::<PhaseFeedbackState>()?)))
        .collect();
    assert_eq!(feedbacks.len(), 6, "one per yaw joint");
    for (entity, feedback, state) in feedbacks {
        let PhaseSensor::JointTorque(joint) = feedback.sensor else { panic!("a torque feedback") };
        let torque = world.get::<JointState>(joint).unwrap().torque;
        let input = world.get::<PhaseInput>(feedback.neuron).unwrap().0;
        assert_eq!(input, spec.sigma * state.signal, "the neuron gets σ·F̄");
        assert!(loudest[&entity] > 0.01, "joint {:?} senses its torque", feedback.joint);
        // 50 ms of low-pass: the filtered torque follows the torque of a 0.3 Hz gait closely.
        assert!((state.signal - torque).abs() < 0.25, "F̄ {} vs τ {torque}", state.signal);
    }
    // The loop acts on the gait: the yaw phases leave the open-loop ones;
    // with σ = 0 the run is the open loop to the bit.
    let phases = |scene: &Scene| {
        let (_, sim) = run(scene, 6.0);
        sim.layout().units[1]
            .pattern
            .iter()
            .map(|&p| sim.world().get::<Phase>(p).unwrap().0)
            .collect::<Vec<_>>()
    };
    let text = std::fs::read_to_string(&closed.origin).unwrap();
    let silent = Scene::parse(&text.replace("sigma: 5.0", "sigma: 0.0"), "silent.ron").unwrap();
    let open = phases(&scene("lateral_undulation"));
    assert_eq!(phases(&silent), open, "σ = 0 changes no bit");
    let moved = phases(&closed).iter().zip(&open).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(moved > 0.01, "the yaw phases moved by {moved} rad");
}

#[test]
fn two_snakes_feedback_loops_stay_independent() {
    let hold = scene("sidewinding_heading_hold");
    let dt = hold.simulation().dt;
    let run_world = |placements: &[Placement]| -> Vec<[f64; 3]> {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
        PhysicsPlugin.add_to(&mut world, &mut schedule);
        FeedbackPlugin.add_to(&mut world, &mut schedule);
        let robots: Vec<Entity> = placements
            .iter()
            .map(|p| {
                let root = spawn_network(&mut world, hold.network()).unwrap();
                let robot = spawn_robot_at(&mut world, root, hold.body(), *p);
                spawn_controller(&mut world, root, hold.network(), robot, &hold.network().feedback[0])
                    .unwrap();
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
