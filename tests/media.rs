//! Water and mud against the laws they state: a rising box reaches the
//! terminal velocity its drag and buoyancy predict, a floating one settles at
//! Archimedes' draft, a towed one feels the drag law, a current carries a
//! passive body at its speed, mud slows a body; the swimming preset swims,
//! the same bits every run. (Friction patches: `tests/terrain.rs`.)

mod common;

use std::f64::consts::PI;
use std::path::Path;

use serpens::model::media::GRAVITY;
use serpens::physics::{Link, MediumForce, Physics, RobotLinks};
use serpens::scene::Scene;
use serpens::sim::Simulation;

/// Two 0.07 × 0.05 × 0.05 m links of `mass` kg each, their one joint held
/// straight, heading `heading`, in `media`.
fn two_links(mass: f64, heading: f64, media: &str) -> Simulation {
    let text = format!(
        r#"(
    name: "box",
    simulation: (dt: 0.004166666666666667, duration: 10.0, physics: true),
    units: [(name: "yaw", axis: Yaw, joints: 1, amplitude: 0.0)],
    body: (link: (length: 0.07, width: 0.05, height: 0.05, mass: {mass}), friction: (coefficient: 0.8)),
    robots: [(name: "box", heading: {heading})],
    media: [{media}],
)"#
    );
    Simulation::new(&Scene::parse(&text, "box.ron").unwrap()).unwrap()
}

fn run_to(sim: &mut Simulation, t: f64) {
    while sim.time() < t - 1e-9 {
        sim.step().unwrap();
    }
}

/// Mean of the links' linear velocities and centres.
fn mean_state(sim: &Simulation) -> ([f64; 3], [f64; 3]) {
    let poses = sim.link_poses();
    let n = poses.len() as f64;
    let mean = |f: &dyn Fn(&serpens::physics::LinkPose) -> [f64; 3]| {
        let mut m = [0.0; 3];
        for p in &poses {
            for (k, v) in f(p).into_iter().enumerate() {
                m[k] += v / n;
            }
        }
        m
    };
    (mean(&|p| p.linear_velocity), mean(&|p| p.translation))
}

const VOLUME: f64 = 0.07 * 0.05 * 0.05;
/// The equivalent sphere's radius of a link, `(h_x + h_y + h_z)/3`.
const RADIUS: f64 = (0.035 + 0.025 + 0.025) / 3.0;

#[test]
fn a_buoyant_box_rises_at_the_terminal_velocity_of_its_drag_and_buoyancy() {
    // Per link: (ρV − m) g = ½ρ C A_z v² + 6πβ r v, A_z = 0.07 × 0.05 m².
    let (rho, mass, beta) = (1000.0, 0.15, 0.001);
    let mut sim = two_links(mass, 0.0, "(region: Below(level: 3.0), medium: Water())");
    run_to(&mut sim, 1.5);
    let (a, b, c) = (0.5 * rho * 0.07 * 0.05, 6.0 * PI * beta * RADIUS, -(rho * VOLUME - mass) * GRAVITY);
    let terminal = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    let (v, x) = mean_state(&sim);
    assert!(x[2] < 2.5, "still under water: z = {}", x[2]);
    assert!((v[2] / terminal - 1.0).abs() < 0.02, "rises at {:.4} m/s, terminal {terminal:.4}", v[2]);
    assert!(v[0].hypot(v[1]) < 0.01 * terminal, "straight up: {v:?}");
}

#[test]
fn a_floating_box_settles_at_the_draft_archimedes_predicts() {
    // A viscous liquid (1 Pa·s) damps the heave within a second. Draft d: ρ A d = m / (h·w) ⇒
    // immersed fraction m/(ρV); the centre sits at level − d + h/2.
    let (rho, mass, level) = (1000.0, 0.15, 0.4);
    let water = format!("(region: Below(level: {level}), medium: Water(density: {rho}, viscosity: 1.0))");
    let mut sim = two_links(mass, 0.0, &water);
    run_to(&mut sim, 6.0);
    let draft = mass / (rho * VOLUME) * 0.05;
    let (v, x) = mean_state(&sim);
    let measured = level - (x[2] - 0.025);
    assert!((measured / draft - 1.0).abs() < 0.01, "draft {measured:.5} m, Archimedes {draft:.5}");
    assert!(v.iter().all(|c| c.abs() < 1e-3), "at rest: {v:?}");
}

#[test]
fn a_towed_box_feels_the_stated_drag_at_any_heading() {
    // Neutrally buoyant in still water, the links moved at 0.3 m/s along world x, turned 0.5 rad.
    let (rho, beta, speed, heading) = (1000.0, 0.001, 0.3, 0.5_f64);
    let neutral = 0.07 * 0.05 * 0.05 * rho;
    let mut sim = two_links(neutral, heading, "(region: Everywhere, medium: Water())");
    run_to(&mut sim, 0.5);
    let (u, w) = (speed * heading.cos(), -speed * heading.sin()); // along and across the link
    let along = -(0.5 * rho * 0.05 * 0.05 * u * u.abs() + 6.0 * PI * beta * RADIUS * u);
    let across = -(0.5 * rho * 0.07 * 0.05 * w * w.abs() + 6.0 * PI * beta * RADIUS * w);
    let expected =
        [along * heading.cos() - across * heading.sin(), along * heading.sin() + across * heading.cos()];
    let robot = sim.robot().unwrap();
    let links: Vec<_> = sim.world().get::<RobotLinks>(robot).unwrap().entities().to_vec();
    let bodies: Vec<_> = links.iter().map(|&l| sim.world().get::<Link>(l).unwrap().body).collect();
    for _ in 0..24 {
        {
            let world = sim.world_mut();
            let mut physics = world.resource_mut::<Physics>();
            for &b in &bodies {
                let rb = physics.world.bodies.get_mut(b).unwrap();
                rb.set_linvel(serpens::physics::rapier::math::Vector::new(speed as f32, 0.0, 0.0), true);
                rb.set_angvel(serpens::physics::rapier::math::Vector::ZERO, true);
            }
        }
        sim.step().unwrap();
    }
    for &l in &links {
        let f = sim.world().get::<MediumForce>(l).unwrap().0.force;
        for k in 0..2 {
            assert!(
                (f[k] - expected[k]).abs() < 1e-3 * expected[0].hypot(expected[1]),
                "force {f:?}, law {expected:?}"
            );
        }
        assert!(
            (f[2] - neutral * GRAVITY).abs() < 1e-9,
            "buoyancy {} N, weight {} N",
            f[2],
            neutral * GRAVITY
        );
    }
}

#[test]
fn a_current_carries_a_neutral_body_at_its_speed() {
    let rho = 1000.0;
    let neutral = 0.07 * 0.05 * 0.05 * rho;
    let water = "(region: Everywhere, medium: Water(viscosity: 1.0, current: (0.2, 0.1, 0.0)))";
    let mut sim = two_links(neutral, 0.5, water);
    run_to(&mut sim, 4.0);
    let (v, _) = mean_state(&sim);
    assert!(
        (v[0] - 0.2).abs() < 0.004 && (v[1] - 0.1).abs() < 0.004,
        "carried at {v:?}, current (0.2, 0.1, 0)"
    );
}

#[test]
fn mud_slows_a_sliding_body_and_holds_it_where_it_stops() {
    // Launched at 0.5 m/s across a 2 cm layer of mud on frictionless ground: the
    // mud's stress, not friction, stops it; then it stays.
    let mud = "(region: Box(min: (-5.0, -5.0, -1.0), max: (5.0, 5.0, 0.02)), medium: Mud()), \
               (region: Everywhere, medium: Friction(coefficient: 0.0))";
    let mut sim = two_links(0.15, 0.0, mud);
    run_to(&mut sim, 0.1);
    let robot = sim.robot().unwrap();
    common::fling(sim.world_mut(), robot, 0, 0.5);
    run_to(&mut sim, 3.0);
    let (v, x) = mean_state(&sim);
    assert!(v[0].abs() < 1e-3, "stopped: {v:?}");
    assert!(x[0] > 0.01 && x[0] < 0.5, "slid {} m", x[0]);
    let held = x[0];
    run_to(&mut sim, 4.0);
    assert!((mean_state(&sim).1[0] - held).abs() < 1e-3, "held");
    assert!(sim.media_work(0).unwrap()[0] < 0.0, "the mud took the energy");
}

fn preset(name: &str) -> Scene {
    Scene::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(format!("{name}.ron"))).unwrap()
}

#[test]
fn the_swimming_preset_swims_forward_the_same_bits_every_run() {
    let scene = preset("swimming");
    let run = || {
        let mut sim = Simulation::new(&scene).unwrap();
        run_to(&mut sim, 12.0);
        let m = sim.metrics(scene.body().length(), scene.network().units[0].frequency).unwrap();
        (m.speed, m.travel_angle, sim.link_poses())
    };
    let (speed, angle, poses) = run();
    assert!(speed > 0.02, "swims at {speed} m/s");
    assert!(angle.abs() < 20.0, "forward, along the body: {angle}°");
    let (again, _, poses_again) = run();
    assert_eq!(speed.to_bits(), again.to_bits());
    assert_eq!(poses, poses_again);
}

#[test]
fn the_shore_trigger_fires_where_the_head_enters_the_water_and_switches_to_swimming() {
    let scene = preset("shore");
    let mut sim = Simulation::new(&scene).unwrap();
    let level = -0.05;
    let mut head_before = sim.link_poses()[0].translation;
    while sim.trigger_times(0)[0].1.is_none() {
        head_before = sim.link_poses()[0].translation;
        sim.step().unwrap();
        assert!(sim.time() < 20.0, "the trigger never fired");
    }
    let fired = sim.trigger_times(0)[0].1.unwrap();
    let head = sim.link_poses()[0].translation;
    assert!(
        head_before[2] > level && head[2] <= level,
        "fired as the head entered: {head_before:?} → {head:?}"
    );
    assert!((fired - sim.time()).abs() < 1e-9);
    // Two seconds later the CPG swims: both units at 1 Hz, the pitch joints (the first unit) flat.
    run_to(&mut sim, fired + 4.0);
    let layout = sim.layout().clone();
    for unit in &layout.units {
        let f = sim.world().get::<serpens::cpg::IntrinsicFrequency>(unit.rhythm).unwrap().0;
        assert!((f - 1.0).abs() < 1e-6, "{} at {f} Hz", unit.name);
    }
    let pitch = sim.joint_states().iter().take(6).map(|s| s.target.abs()).fold(0.0, f64::max);
    assert!(pitch < 1e-3, "pitch commands {pitch} rad");
    // And it swims away from the shore's line along its body.
    let start = mean_state(&sim).1;
    run_to(&mut sim, fired + 12.0);
    let end = mean_state(&sim).1;
    assert!((end[0] - start[0]).hypot(end[1] - start[1]) > 0.2, "swam from {start:?} to {end:?}");
}
