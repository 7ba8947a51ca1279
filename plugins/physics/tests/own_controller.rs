//! The physics under a controller that is not the CPG: it reads only
//! `serpens_core` (the step, `MotorCommand`, `CommandLayout`,
//! `GaitFrequency`), so a travelling wave written by hand drives the robot,
//! its joints track it, and a fault of the controller's own halts the
//! physics step.

use bevy_ecs::prelude::*;
use serpens_core::prelude::*;
use serpens_core::{announce_fault, register_message};
use serpens_model::body::{BodySpec, YAW_AXIS};
use serpens_physics::{JointState, PhysicsPlugin, RobotJoints, RobotMetrics, spawn_robot};

const DT: f64 = 1.0 / 240.0;

/// Joint `k` of a wave of our own: `u = A sin(2π f t − k Δ)`.
#[derive(Component)]
struct Wave(usize);

const A: f64 = 0.6;
const F: f64 = 1.0;
const LAG: f64 = std::f64::consts::FRAC_PI_3;

/// Commands at the clock's `t + dt` (the clock has advanced in `SimSystems::Advance`).
fn travelling_wave(clock: Res<SimClock>, mut joints: Query<(&Wave, &mut MotorCommand)>) {
    let t = clock.time();
    for (Wave(k), mut command) in &mut joints {
        let phase = std::f64::consts::TAU * F * t - *k as f64 * LAG;
        *command =
            MotorCommand { position: A * phase.sin(), velocity: A * std::f64::consts::TAU * F * phase.cos() };
    }
}

/// A world with the step, the physics and an 8-joint yaw robot driven by `travelling_wave`.
fn world_with_own_controller() -> (World, Schedule, Entity) {
    let (mut world, mut schedule) = (World::new(), Schedule::default());
    SimSchedulePlugin::new(DT).add_to(&mut world, &mut schedule);
    PhysicsPlugin.add_to(&mut world, &mut schedule);
    schedule.add_systems(travelling_wave.in_set(SimSystems::Command));
    let commands: Vec<Entity> =
        (0..8).map(|k| world.spawn((Wave(k), MotorCommand::default())).id()).collect();
    let controller =
        world.spawn((CommandLayout { units: vec![("yaw".into(), commands)] }, GaitFrequency(F))).id();
    let robot = spawn_robot(&mut world, controller, &BodySpec::interleaved(&[8], &[YAW_AXIS]));
    (world, schedule, robot)
}

fn run(world: &mut World, schedule: &mut Schedule, steps: usize) {
    for _ in 0..steps {
        schedule.run(world);
        world.clear_trackers();
    }
}

#[test]
fn a_controller_of_its_own_drives_the_robot_without_the_cpg() {
    let (mut world, mut schedule, robot) = world_with_own_controller();
    let start = world.get::<RobotMetrics>(robot).unwrap().com;
    run(&mut world, &mut schedule, 6 * 240);
    assert_eq!(world.resource::<SimClock>().steps(), 6 * 240, "the step's clock advanced without the CPG");
    // Every joint follows its command (the motor's PD tracking, within a tenth of the amplitude).
    let joints = world.get::<RobotJoints>(robot).unwrap().entities().to_vec();
    for joint in &joints {
        let state = world.get::<JointState>(*joint).unwrap();
        assert!((state.angle - state.target).abs() < 0.1 * A, "{state:?}");
    }
    let metrics = world.get::<RobotMetrics>(robot).unwrap();
    let moved = ((metrics.com[0] - start[0]).powi(2) + (metrics.com[1] - start[1]).powi(2)).sqrt();
    assert!(moved > 0.02, "the wave moved the robot {moved} m");
    let summary = metrics.summary(8.0 * 0.07, F);
    assert!(summary.path_speed > 0.0 && summary.body_lengths_per_cycle > 0.0, "{summary:?}");
}

/// The controller's fault, announced through `serpens_core`, stops the physics and the clock.
#[derive(Resource, Default)]
struct WaveFault(Option<String>);

#[derive(Message, Clone)]
struct WaveFaulted;

impl Fault for WaveFault {
    type Message = WaveFaulted;
    fn announcement(&self) -> Option<WaveFaulted> {
        self.0.as_ref().map(|_| WaveFaulted)
    }
}

#[test]
fn a_fault_of_the_controller_halts_the_physics_and_the_clock() {
    let (mut world, mut schedule, robot) = world_with_own_controller();
    world.init_resource::<WaveFault>();
    register_message::<WaveFaulted>(&mut world);
    schedule.add_systems(
        announce_fault::<WaveFault>.run_if(resource_changed::<WaveFault>).in_set(SimSystems::Integrate),
    );
    run(&mut world, &mut schedule, 240);
    world.resource_mut::<WaveFault>().0 = Some("sensor lost".into());
    let pose = |world: &World| world.get::<RobotMetrics>(robot).unwrap().com;
    run(&mut world, &mut schedule, 1);
    let (halted_at, steps) = (pose(&world), world.resource::<SimClock>().steps());
    assert!(world.resource::<Halted>().is_halted());
    run(&mut world, &mut schedule, 240);
    assert_eq!(world.resource::<SimClock>().steps(), steps, "the clock stands still");
    assert_eq!(pose(&world), halted_at, "no physics step while halted");
    // Cleared, the simulation goes on.
    world.resource_mut::<WaveFault>().0 = None;
    run(&mut world, &mut schedule, 10);
    assert_eq!(world.resource::<SimClock>().steps(), steps + 10);
}

/// The physics crate's manifest names no CPG among its dependencies.
#[test]
fn the_physics_depends_on_the_step_not_on_the_cpg() {
    let manifest = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml")).unwrap();
    let dependencies = manifest.split("[dependencies]").nth(1).unwrap().split("\n[").next().unwrap();
    assert!(dependencies.contains("serpens_core") && !dependencies.contains("serpens_cpg"), "{dependencies}");
}
