#![doc = include_str!("../README.md")]
//!
//! # Example: a robot built in code, stepped on a plain `World`
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use serpens_cpg::prelude::*;
//! use serpens_model::body::BodySpec;
//! use serpens_model::prelude::*;
//! use serpens_physics::{PhysicsPlugin, RobotMetrics, spawn_robot};
//!
//! let spec = NetworkBuilder::new("snake")
//!     .unit(UnitBuilder::new("pitch", 3).amplitude(0.3).lag(1.0))
//!     .unit(UnitBuilder::new("yaw", 3).amplitude(0.6).lag(1.0))
//!     .rhythm_coupling("pitch", "yaw", 80.0, 0.8)
//!     .build()
//!     .unwrap();
//! let (mut world, mut schedule) = (World::new(), Schedule::default());
//! CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
//! PhysicsPlugin.add_to(&mut world, &mut schedule);
//! let network = spawn_network(&mut world, &spec).unwrap();
//! // Pitch and yaw joints alternating along the body, the standard modules.
//! let robot = spawn_robot(&mut world, network, &BodySpec::alternating(&spec));
//! for _ in 0..480 {
//!     schedule.run(&mut world);
//!     world.clear_trackers();
//! }
//! let com = world.get::<RobotMetrics>(robot).unwrap().com;
//! assert!(com[2] > 0.0 && com[2] < 0.05, "resting on the ground");
//! ```
//!
//! # Example: under a controller of your own, without the CPG
//!
//! The physics reads only `serpens_core`: a root entity with a
//! [`CommandLayout`](serpens_core::CommandLayout) naming, per unit, the
//! entities whose [`MotorCommand`](serpens_core::MotorCommand) drives each
//! joint (`tests/own_controller.rs` runs a travelling wave this way).
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use serpens_core::prelude::*;
//! use serpens_model::body::{BodySpec, YAW_AXIS};
//! use serpens_physics::{JointState, PhysicsPlugin, RobotJoints, spawn_robot};
//!
//! let (mut world, mut schedule) = (World::new(), Schedule::default());
//! SimSchedulePlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
//! PhysicsPlugin.add_to(&mut world, &mut schedule);
//! // Three yaw joints, each held at 0.3 rad by a command of our own.
//! let commands: Vec<Entity> =
//!     (0..3).map(|_| world.spawn(MotorCommand { position: 0.3, velocity: 0.0 }).id()).collect();
//! let controller = world.spawn(CommandLayout { units: vec![("yaw".into(), commands)] }).id();
//! let robot = spawn_robot(&mut world, controller, &BodySpec::interleaved(&[3], &[YAW_AXIS]));
//! for _ in 0..240 {
//!     schedule.run(&mut world);
//!     world.clear_trackers();
//! }
//! let joint = world.get::<RobotJoints>(robot).unwrap().entities()[1];
//! assert!((world.get::<JointState>(joint).unwrap().angle - 0.3).abs() < 0.02);
//! ```

pub mod components;
pub mod contacts;
pub mod half_space;
pub mod lookup;
pub mod media;

/// The `rapier3d` this plugin is built on (and its glam types).
pub use rapier3d as rapier;
pub mod metrics;
pub mod robot;
pub mod systems;
pub mod terrain;
pub mod world;

use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use serpens_core::{SimSystems, announce_fault, in_sim_schedule, register_message, sim_dt};

pub use components::*;
pub use contacts::{PressingContact, for_each_pressing_contact};
pub use lookup::{JointLookup, joint_of};
pub use media::{GroundFrictionHook, MediaWork, MediumForce, apply_media};
pub use metrics::{MetricsSummary, RobotMetrics, STEADY_AFTER, SlipSums};
pub use robot::{Placement, build_robot, link_centre, spawn_robot, spawn_robot_at, start_clearance};
pub use systems::{
    MAX_LINK_SPEED, drive_joint_motors, link_pose, revolute_angle, step_physics, update_metrics, write_back,
};
pub use world::{LinkFailure, Physics, PhysicsError, PhysicsFault, PhysicsFaulted};

/// The physics sets, run in this order inside `SimSystems::Physics` (after
/// `SimSystems::Actuate`, where [`drive_joint_motors`] runs).
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PhysicsSystems {
    /// The terrain's water and mud on the links ([`apply_media`]): their wrench
    /// replaces the links' rapier forces for the coming step (nothing runs
    /// without media).
    Media,
    /// Forces of an app's own on the links before the step, added to the
    /// media's (empty in serpens: its friction, isotropic or anisotropic, is
    /// rapier's contact friction).
    Forces,
    /// The rapier step.
    Step,
    /// Link poses, joint states, the divergence guard.
    Writeback,
    /// Gait metrics.
    Metrics,
}

/// The rapier world ([`Physics`], stepping the step's `dt`), [`PhysicsFault`]
/// and its message [`PhysicsFaulted`], and the systems: the joint motors in
/// `SimSystems::Actuate`, then [`PhysicsSystems`] in `SimSystems::Physics`.
/// Add it after the step (`serpens_core::SimSchedulePlugin`, which
/// `serpens_cpg::CpgPlugin` adds), whose `dt` and schedule it takes.
#[derive(Clone, Copy, Debug, Default)]
pub struct PhysicsPlugin;

impl PhysicsPlugin {
    /// Add the physics to a plain `World` + `Schedule` that has the step.
    ///
    /// # Panics
    /// Without the step's clock (add `SimSchedulePlugin` or `CpgPlugin` first).
    pub fn add_to(&self, world: &mut World, schedule: &mut Schedule) {
        let dt = sim_dt(world, "PhysicsPlugin");
        world.insert_resource(Physics::new(dt));
        world.init_resource::<PhysicsFault>();
        register_message::<PhysicsFaulted>(world);
        schedule.configure_sets(
            (
                PhysicsSystems::Media,
                PhysicsSystems::Forces,
                PhysicsSystems::Step,
                PhysicsSystems::Writeback,
                PhysicsSystems::Metrics,
            )
                .chain()
                .in_set(SimSystems::Physics),
        );
        schedule.add_systems((
            drive_joint_motors.in_set(SimSystems::Actuate),
            apply_media.in_set(PhysicsSystems::Media),
            step_physics.in_set(PhysicsSystems::Step),
            (write_back, announce_fault::<PhysicsFault>.run_if(resource_changed::<PhysicsFault>))
                .chain()
                .in_set(PhysicsSystems::Writeback),
            update_metrics.in_set(PhysicsSystems::Metrics),
        ));
    }
}

impl Plugin for PhysicsPlugin {
    fn build(&self, app: &mut App) {
        in_sim_schedule(app, "PhysicsPlugin", |world, schedule| self.add_to(world, schedule));
    }
}
