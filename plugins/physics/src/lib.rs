//! The snake robot in `rapier3d`, driven by the CPG's motoneurons.
//!
//! [`spawn_robot`] builds a [`BodySpec`](serpens_model::body::BodySpec) as
//! rapier bodies and joints, with an entity per link and joint; each
//! motoneuron gets [`Actuates`] naming its joint. [`PhysicsPlugin`] adds the
//! systems after the CPG's sets (see [`systems`] for the order): motor
//! targets, friction, the rapier step, writeback and metrics.
//!
//! # Physics
//!
//! World frame z up, gravity −9.81 m/s², ground plane z = 0. One rapier step
//! per schedule run at the CPG's `dt` (rapier's own solver iterations inside).
//! Position motors are force-based: the torque is `k·(u − q) + d·(u̇ − q̇)`
//! clamped to the torque limit, with the motoneuron's `u̇` as velocity
//! feed-forward; the torque reported in [`JointState`] is that motor law on the
//! measured `q`, `q̇`. Anisotropic friction replaces the contact friction by
//! directional Coulomb forces per link ([`systems::apply_anisotropic_friction`]).

pub mod components;
pub mod contacts;

/// The `rapier3d` this plugin is built on (and its glam types).
pub use rapier3d as rapier;
pub mod metrics;
pub mod robot;
pub mod systems;
pub mod terrain;
pub mod world;

use bevy_ecs::prelude::*;
use serpens_cpg::CpgSet;

pub use components::*;
pub use contacts::{PressingContact, pressing_contacts};
pub use metrics::{MetricsSummary, RobotMetrics, STEADY_AFTER, SlipSums};
pub use robot::{Placement, link_centre, spawn_robot, spawn_robot_at, start_clearance};
pub use systems::{
    MAX_LINK_SPEED, apply_anisotropic_friction, drive_joint_motors, link_pose, revolute_angle, step_physics,
    update_metrics, write_back,
};
pub use world::{Physics, PhysicsError, PhysicsFault};

/// The physics sets, run in this order after `CpgSet::MotorTargets`.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PhysicsSet {
    /// Directional friction forces.
    Friction,
    /// The rapier step.
    Step,
    /// Link poses, joint states, the divergence guard.
    Writeback,
    /// Gait metrics.
    Metrics,
}

/// Adds the physics world and systems (after [`serpens_cpg::CpgPlugin`]'s).
#[derive(Clone, Debug)]
pub struct PhysicsPlugin {
    /// Step (s); must equal the CPG's.
    pub dt: f64,
}

impl PhysicsPlugin {
    /// Physics stepping `dt` seconds per schedule run.
    pub fn new(dt: f64) -> Self {
        Self { dt }
    }

    /// Insert the resources and add the systems to a plain schedule.
    pub fn add_to(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(Physics::new(self.dt));
        world.init_resource::<PhysicsFault>();
        schedule.configure_sets(
            (PhysicsSet::Friction, PhysicsSet::Step, PhysicsSet::Writeback, PhysicsSet::Metrics)
                .chain()
                .after(CpgSet::MotorTargets),
        );
        schedule.add_systems((
            drive_joint_motors.in_set(CpgSet::MotorTargets),
            apply_anisotropic_friction.in_set(PhysicsSet::Friction),
            step_physics.in_set(PhysicsSet::Step),
            write_back.in_set(PhysicsSet::Writeback),
            update_metrics.in_set(PhysicsSet::Metrics),
        ));
    }
}
