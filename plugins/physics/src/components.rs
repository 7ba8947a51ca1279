//! Components of the robot: small, plain data.
//!
//! | entity | components |
//! |---|---|
//! | robot | [`Robot`], [`RobotMetrics`] |
//! | link | [`Link`], [`LinkPose`] |
//! | joint | [`Joint`], [`JointState`] (+ [`SeriesElasticDrive`] if series-elastic) |
//! | motoneuron (from the CPG) | + [`Actuates`] |

use bevy_ecs::prelude::*;
use rapier3d::prelude::{
    ColliderHandle, GenericJoint, ImpulseJointHandle, MultibodyJointHandle, RigidBodyHandle,
};
use serpens_model::body::{BodySpec, SeriesElastic};

use crate::metrics::RobotMetrics;

/// A snake robot and the CPG network that drives it.
#[derive(Component, Clone, Debug)]
#[require(RobotMetrics)]
pub struct Robot {
    /// The CPG network root.
    pub network: Entity,
    /// Its body, as built.
    pub body: BodySpec,
    /// Links, head to tail.
    pub links: Vec<Entity>,
    /// Joints, head to tail.
    pub joints: Vec<Entity>,
}

/// One rigid link.
#[derive(Component, Clone, Copy, Debug)]
pub struct Link {
    /// Its robot.
    pub robot: Entity,
    /// Index from the head (0).
    pub index: usize,
    /// The rapier body.
    pub body: RigidBodyHandle,
    /// Its box collider.
    pub collider: ColliderHandle,
}

/// Pose and velocity of a link in the world frame (z up), written after each step.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkPose {
    /// Centre (m).
    pub translation: [f64; 3],
    /// Orientation as a quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
    /// Linear velocity (m/s).
    pub linear_velocity: [f64; 3],
    /// Angular velocity (rad/s).
    pub angular_velocity: [f64; 3],
}

/// The rapier handle of a joint, by joint model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointHandle {
    /// An impulse joint.
    Impulse(ImpulseJointHandle),
    /// A multibody joint.
    Multibody(MultibodyJointHandle),
}

/// One revolute joint between link `index` and `index + 1`.
#[derive(Component, Clone, Debug)]
pub struct Joint {
    /// Its robot.
    pub robot: Entity,
    /// Index from the head.
    pub index: usize,
    /// The rapier joint.
    pub handle: JointHandle,
    /// The joint's description (its frames give the angle).
    pub data: GenericJoint,
    /// Parent (head side) and child link bodies.
    pub bodies: (RigidBodyHandle, RigidBodyHandle),
}

/// Measured state of a joint and its motor, written after each step.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct JointState {
    /// Angle `q` (rad).
    pub angle: f64,
    /// Rate `q̇` (rad/s).
    pub velocity: f64,
    /// Motor torque (N·m) from the motor law.
    pub torque: f64,
    /// The target `u` the motor tracked this step (rad).
    pub target: f64,
    /// The target rate `u̇` (rad/s).
    pub target_velocity: f64,
}

/// A series-elastic joint's spring and its motor's output angle `φ`: the
/// motor law drives `φ` (massless), the spring `k_s·(φ − q) + d_s·(φ̇ − q̇)`
/// drives the link (see [`SeriesElastic`]).
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct SeriesElasticDrive {
    /// Spring and damper.
    pub spring: SeriesElastic,
    /// Motor output angle `φ` (rad), after the last step.
    pub angle: f64,
    /// Its rate `φ̇` (rad/s).
    pub rate: f64,
}

/// The joint a motoneuron drives.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Actuates(pub Entity);
