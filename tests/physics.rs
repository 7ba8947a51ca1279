//! The robot in rapier3d: each gait's signature in physics (≥ 15 s simulated),
//! the smooth transition, determinism, the divergence guard.

mod common;

use std::path::Path;

use serpens::physics::{MetricsSummary, Physics, PhysicsFault};
use serpens::scene::Scene;
use serpens::sim::{Simulation, SimulationOptions};

const SECONDS: f64 = 16.0;

fn preset(name: &str) -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(format!("{name}.ron"))).unwrap()
}

/// Run a scene with physics for `seconds`; return the simulation.
fn run(scene: &Scene, seconds: f64) -> Simulation {
    let mut sim = Simulation::new(scene).unwrap();
    while sim.time() < seconds - 1e-9 {
        sim.step().unwrap();
    }
    sim
}

fn metrics(scene: &Scene, seconds: f64) -> MetricsSummary {
    let f = scene.network().units[0].frequency;
    run(scene, seconds).metrics(scene.body().length(), f).unwrap()
}

fn sideways(m: &MetricsSummary) -> bool {
    (60.0..=120.0).contains(&m.travel_angle.abs())
}

#[test]
fn the_3d_gaits_show_their_signatures() {
    let sidewinding = metrics(&preset("sidewinding"), SECONDS);
    let rolling = metrics(&preset("lateral_rolling"), SECONDS);
    let spinning = metrics(&preset("spinning"), SECONDS);
    let circular_scene = preset("circular_travelling_wave");
    let circular = metrics(&circular_scene, SECONDS);

    // Sidewinding: sideways, and the fastest of the 3D gaits.
    assert!(sidewinding.speed > 0.05 && sideways(&sidewinding), "{sidewinding:?}");
    for other in [&rolling, &spinning, &circular] {
        assert!(sidewinding.speed > other.speed, "sidewinding {} vs {}", sidewinding.speed, other.speed);
    }
    // Lateral rolling: sideways, perpendicular to the body.
    assert!(rolling.speed > 0.02 && sideways(&rolling), "{rolling:?}");
    // Spinning: turns in place.
    assert!(spinning.heading_rate.abs() >= 5.0, "{spinning:?}");
    // Nearly fixed: under 2 % of the body length (0.91 m) per second. (The
    // converged physics drifts ≈ 10 mm/s; MuJoCo's replay of the same commands too.)
    assert!(spinning.speed < 0.018, "COM drifts at {} m/s", spinning.speed);
    // Circular travelling wave: along a circle whose radius is the body's arc.
    let bend: f64 = circular_scene.network().units[1].joints.iter().map(|j| j.desired.offset).sum();
    let arc_radius = circular_scene.body().length() / bend;
    let turn = circular.heading_rate.abs().to_radians();
    assert!(circular.speed > 0.005 && turn > 0.5f64.to_radians(), "{circular:?}");
    let radius = circular.speed / turn;
    assert!((0.5..2.0).contains(&(radius / arc_radius)), "path radius {radius} m, body arc {arc_radius} m");
}

#[test]
fn the_2d_gaits_move_along_the_body() {
    let vertical = metrics(&preset("vertical_undulation"), SECONDS);
    assert!(vertical.speed > 0.005, "{vertical:?}");
    assert!(vertical.travel_angle.abs() < 20.0 || vertical.travel_angle.abs() > 160.0, "{vertical:?}");

    let lateral = preset("lateral_undulation");
    let anisotropic = metrics(&lateral, SECONDS);
    assert!(anisotropic.speed > 0.1, "{anisotropic:?}");
    assert!(anisotropic.travel_angle.abs() < 20.0 || anisotropic.travel_angle.abs() > 160.0);
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/lateral_undulation.ron"))
            .unwrap()
            .replace("anisotropic: (normal: 2.0, tangential: 0.1)", "");
    let isotropic = metrics(&Scene::parse(&text, "isotropic.ron").unwrap(), SECONDS);
    assert!(
        isotropic.speed < 0.2 * anisotropic.speed,
        "isotropic {} vs anisotropic {}",
        isotropic.speed,
        anisotropic.speed
    );
}

/// Peak |torque| over the first second of the transition, peak |d²u/dt²|
/// over all of it (8.5–12.5 s), and the COM speed before and after.
fn transition_run(text: &str) -> (f64, f64, f64, f64) {
    let scene = Scene::parse(text, "transition.ron").unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let dt = scene.simulation().dt;
    let (mut peak_torque, mut peak_acc) = (0.0f64, 0.0f64);
    let mut history: Vec<Vec<f64>> = Vec::new();
    let mut com = Vec::new();
    while sim.time() < 20.0 - 1e-9 {
        sim.step().unwrap();
        let t = sim.time();
        let states = sim.joint_states();
        history.push(states.iter().map(|s| s.target).collect());
        if history.len() > 3 {
            history.remove(0);
        }
        if (8.5..=12.5).contains(&t) {
            for (k, s) in states.iter().enumerate() {
                // The torque the change itself asks for: a Step's transient is
                // over within a second; later, ground impacts of the new gait
                // dominate both runs (≈ 13 N·m, chaotic in either).
                if t <= 9.5 {
                    peak_torque = peak_torque.max(s.torque.abs());
                }
                if history.len() == 3 {
                    let acc = (history[2][k] - 2.0 * history[1][k] + history[0][k]) / (dt * dt);
                    peak_acc = peak_acc.max(acc.abs());
                }
            }
        }
        com.push((t, sim.metrics(1.0, 0.3).unwrap().com));
    }
    let speed = |a: f64, b: f64| {
        let at = |t: f64| com.iter().find(|(s, _)| *s >= t).unwrap().1;
        let (p, q) = (at(a), at(b));
        (q[0] - p[0]).hypot(q[1] - p[1]) / (b - a)
    };
    (peak_torque, peak_acc, speed(3.0, 8.0), speed(14.0, 20.0))
}

#[test]
fn rolling_to_sidewinding_is_smooth_and_changes_the_gait() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/rolling_to_sidewinding.ron"),
    )
    .unwrap();
    // The motors' torque limit would cap both peaks at 3 N·m: lift it so the
    // demanded torque shows.
    let text = text.replace("max_torque: 3.0", "max_torque: 100.0");
    let (sigmoid_torque, sigmoid_acc, before, after) = transition_run(&text);
    let (step_torque, step_acc, _, _) = transition_run(&text.replace("shape: Sigmoid", "shape: Step"));
    assert!(sigmoid_acc < step_acc, "peak |d²u/dt²|: sigmoid {sigmoid_acc} vs step {step_acc}");
    assert!(sigmoid_torque < step_torque, "peak |torque|: sigmoid {sigmoid_torque} vs step {step_torque}");
    // Rolling before, sidewinding (faster) after.
    assert!(after > 1.3 * before, "COM speed {before} m/s before, {after} m/s after");
}

#[test]
fn runs_are_deterministic() {
    let scene = preset("sidewinding");
    let trace = || {
        let mut sim = Simulation::new(&scene).unwrap();
        let mut rows = Vec::new();
        for _ in 0..1200 {
            sim.step().unwrap();
            let s = sim.snapshots();
            rows.push(sim.row(&s));
        }
        rows
    };
    let (a, b) = (trace(), trace());
    assert_eq!(a.len(), 1200);
    assert!(a.iter().zip(&b).all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())));
}

#[test]
fn an_exploding_body_stops_the_run_with_time_and_link() {
    let scene = preset("sidewinding");
    let mut sim = run(&scene, 1.0);
    // Fling the robot far beyond any physical speed.
    let robot = sim.robot().unwrap();
    common::fling(sim.world_mut(), robot, 4, 500.0);
    let err = sim.step().unwrap_err();
    let serpens::sim::SimulationError::Physics { error, .. } = &err else { panic!("{err}") };
    assert!(
        matches!(error.failure, serpens::physics::LinkFailure::Exploded { speed } if speed > 50.0),
        "{error:?}"
    );
    assert_eq!(error.robot, robot);
    let err = err.to_string();
    // The fastest link is named.
    assert!(err.starts_with("physics stopped at t = 1.004167 s: link "), "{err}");
    assert!(err.contains(" exploded: speed ") && err.contains("(more than 50 m/s)"), "{err}");
    let link: usize = err.split("link ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(link < 13);
    assert!(sim.world().resource::<PhysicsFault>().0.is_some());
}

#[test]
fn the_cpg_columns_are_the_same_with_and_without_physics() {
    // The CPG never reads the robot: its part of every row is bit-identical.
    let scene = preset("sidewinding");
    let rows = |physics: bool| {
        let mut sim =
            Simulation::with_options(&scene, SimulationOptions::default().physics(physics)).unwrap();
        (0..600)
            .map(|_| {
                sim.step().unwrap();
                let s = sim.snapshots();
                sim.row(&s)
            })
            .collect::<Vec<_>>()
    };
    let (with, without) = (rows(true), rows(false));
    let cpg_columns = without[0].len();
    assert!(with[0].len() > cpg_columns);
    for (a, b) in with.iter().zip(&without) {
        assert!(a[..cpg_columns].iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

/// Rapier's own motor impulse of the last substep, as a torque (N·m): the
/// impulse over the substep `dt / iterations`.
fn rapier_motor_torque(sim: &Simulation, joint: bevy_ecs::entity::Entity) -> f64 {
    let physics = sim.world().resource::<Physics>();
    let joint = sim.world().get::<serpens::physics::Joint>(joint).unwrap();
    let serpens::physics::JointHandle::Impulse(handle) = joint.handle else { panic!("impulse joints") };
    let data = &physics.world.impulse_joints.get(handle).unwrap().data;
    let p = &physics.world.integration_parameters;
    let substep = p.dt / p.num_solver_iterations as f32;
    (data.motors[serpens::physics::rapier::prelude::JointAxis::AngX as usize].impulse / substep) as f64
}

/// Where rapier's motor impulse and the motor law describe the same thing —
/// a joint holding its lifted link still against gravity, nothing else
/// sharing the load — they agree; rapier reports the impulse with the
/// opposite sign. (In motion they differ: rapier's motor is implicit, on the
/// end-of-substep state; the reported torque is the explicit law.)
#[test]
fn the_motor_law_torque_matches_rapiers_impulse_on_a_held_joint() {
    for offset in [0.2, 0.3] {
        let text = format!(
            "(units: [(name: \"p\", axis: Pitch, joints: 1, amplitude: 0.0, offset: {offset})], body: (joints: Impulse))"
        );
        let scene = Scene::parse(&text, "held.ron").unwrap();
        let sim = run(&scene, 5.0);
        let joint =
            sim.world().get::<serpens::physics::RobotJoints>(sim.robot().unwrap()).unwrap().entities()[0];
        let state = *sim.world().get::<serpens::physics::JointState>(joint).unwrap();
        assert!((state.angle - offset).abs() < 0.01, "held near {offset}: q = {}", state.angle);
        assert!(state.torque > 0.02, "the motor holds the link up: {} N·m", state.torque);
        let rapier = rapier_motor_torque(&sim, joint);
        assert!(
            (state.torque + rapier).abs() < 0.01 * state.torque,
            "offset {offset}: motor law {} N·m, rapier {rapier} N·m",
            state.torque
        );
    }
}

/// A series-elastic joint holding its lifted link still: rapier applies the
/// spring law `k_s·(φ − q) + d_s·(φ̇ − q̇)` (what the joint reports as its
/// torque), the massless motor carries the same torque `k·(u − φ)`, so the
/// link sags by `τ·(1/k + 1/k_s)` below the command where a rigid drive
/// sags by `τ/k`.
#[test]
fn a_series_elastic_joint_applies_the_spring_law_and_sags_by_both_compliances() {
    let (offset, k, ks) = (0.3, 30.0, 2.0);
    let held = |elastic: &str| {
        let text = format!(
            "(units: [(name: \"p\", axis: Pitch, joints: 1, amplitude: 0.0, offset: {offset})], \
             body: (joints: Impulse, series_elastic: [{elastic}]))"
        );
        let sim = run(&Scene::parse(&text, "held.ron").unwrap(), 6.0);
        let joint =
            sim.world().get::<serpens::physics::RobotJoints>(sim.robot().unwrap()).unwrap().entities()[0];
        let state = *sim.world().get::<serpens::physics::JointState>(joint).unwrap();
        let drive = sim.world().get::<serpens::physics::SeriesElasticDrive>(joint).copied();
        (state, drive, rapier_motor_torque(&sim, joint))
    };
    let (rigid, none, _) = held("");
    assert!(none.is_none(), "a rigid joint has no series-elastic drive");
    let (elastic, drive, rapier) = held(&format!("(stiffness: {ks}, damping: 0.05)"));
    let drive = drive.expect("the joint is series-elastic");
    let spring = ks * (drive.angle - elastic.angle) + 0.05 * (drive.rate - elastic.velocity);
    assert!((elastic.torque - spring).abs() < 1e-12, "reported {} vs spring law {spring}", elastic.torque);
    assert!(elastic.torque > 0.02, "the spring holds the link up: {} N·m", elastic.torque);
    assert!(
        (elastic.torque + rapier).abs() < 0.01 * elastic.torque,
        "spring law {} N·m, rapier {rapier} N·m",
        elastic.torque
    );
    assert!(
        (k * (offset - drive.angle) - elastic.torque).abs() < 0.01 * elastic.torque,
        "motor and spring carry one torque"
    );
    let sag = |s: &serpens::physics::JointState| offset - s.angle;
    let expected = elastic.torque * (1.0 / k + 1.0 / ks);
    assert!(
        (sag(&elastic) - expected).abs() < 0.02 * expected,
        "sag {} vs τ(1/k + 1/k_s) = {expected}",
        sag(&elastic)
    );
    assert!(
        (sag(&rigid) - rigid.torque / k).abs() < 0.02 * rigid.torque / k,
        "rigid sag {} vs τ/k",
        sag(&rigid)
    );
    assert!(sag(&elastic) > 5.0 * sag(&rigid), "the spring yields: {} vs {}", sag(&elastic), sag(&rigid));
}

/// A joint's reported velocity is the step's final one: the multibody's own
/// generalized velocity of that joint, after every step (a velocity one
/// substep old lags it by a substep of acceleration: 0.09 rad/s RMS, 3 rad/s
/// at worst on sidewinding).
#[test]
fn a_joints_velocity_is_the_multibodys_joint_velocity_at_the_end_of_the_step() {
    let mut sim = run(&preset("sidewinding"), 1.0);
    let joints =
        sim.world().get::<serpens::physics::RobotJoints>(sim.robot().unwrap()).unwrap().entities().to_vec();
    let (mut worst, mut rms, mut n) = (0.0_f64, 0.0, 0.0);
    for _ in 0..480 {
        sim.step().unwrap();
        let physics = sim.world().resource::<Physics>();
        for &entity in &joints {
            let joint = sim.world().get::<serpens::physics::Joint>(entity).unwrap();
            let serpens::physics::JointHandle::Multibody(handle) = joint.handle else {
                panic!("a multibody")
            };
            let (multibody, link) = physics.world.multibody_joints.get(handle).unwrap();
            let generalized = multibody.joint_velocity(multibody.link(link).unwrap())[0] as f64;
            let reported = sim.world().get::<serpens::physics::JointState>(entity).unwrap().velocity;
            worst = worst.max((reported - generalized).abs());
            rms += generalized * generalized;
            n += 1.0;
        }
    }
    let rms = (rms / n).sqrt();
    assert!(rms > 0.3, "the joints move: {rms} rad/s RMS");
    assert!(worst < 1e-4, "reported vs generalized joint velocity: {worst} rad/s at worst");
}

/// The friction is isotropic: the same sidewinding started facing another
/// direction is the same gait turned (speed within 0.5 %, heading rate within
/// 0.2 °/s). A friction force that depends on the world axes is not.
#[test]
fn sidewinding_is_the_same_gait_whichever_way_the_robot_starts() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sidewinding.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let facing = |heading: f64| {
        let end = text.trim_end().rfind(')').unwrap();
        let turned = format!("{}    robots: [(name: \"turned\", heading: {heading})],\n)", &text[..end]);
        metrics(&Scene::parse(&turned, path.to_str().unwrap()).unwrap(), SECONDS)
    };
    let reference = facing(0.0);
    for heading in [0.7, 2.0] {
        let turned = facing(heading);
        let speed = turned.speed / reference.speed - 1.0;
        let rate = turned.heading_rate - reference.heading_rate;
        assert!(speed.abs() < 0.005, "facing {heading} rad: speed {:+.2} %", 100.0 * speed);
        assert!(rate.abs() < 0.2, "facing {heading} rad: heading rate {rate:+.3} °/s");
    }
}
