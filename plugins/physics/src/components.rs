//! Components of the robot: small, plain data.
//!
//! | entity | components |
//! |---|---|
//! | robot | [`Robot`], [`RobotMetrics`], [`MediaWork`](crate::MediaWork), [`RobotLinks`], [`RobotJoints`], [`ControlledBy`] (its network) |
//! | link | [`Link`], [`LinkOf`], [`LinkPose`], [`MediumForce`](crate::MediumForce) |
//! | joint | [`Joint`], [`JointOf`], [`JointState`] (+ [`SeriesElasticDrive`] if series-elastic) |
//! | network root (from the CPG) | + [`Controls`] |
//! | motoneuron (from the CPG) | + [`Actuates`] |
//!
//! Links, joints and the network are bevy relationships of their robot:
//! despawning the robot despawns them, and a despawned link takes its rapier
//! body, collider and joints out of the [`Physics`](crate::Physics) world.

use bevy_ecs::lifecycle::HookContext;
use bevy_ecs::prelude::*;
use bevy_ecs::world::DeferredWorld;
use rapier3d::prelude::{
    ColliderHandle, GenericJoint, ImpulseJointHandle, MultibodyJointHandle, RigidBodyHandle,
};
use serpens_model::body::{BodySpec, SeriesElastic};

use crate::metrics::RobotMetrics;

/// A snake robot (its network is [`ControlledBy`]).
#[derive(Component, Clone, Debug)]
#[require(RobotMetrics, crate::media::MediaWork)]
pub struct Robot {
    /// Its body, as built.
    pub body: BodySpec,
}

/// The robot a link belongs to.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
#[relationship(relationship_target = RobotLinks)]
pub struct LinkOf(pub Entity);

/// A robot's links, head to tail; they despawn with it.
#[derive(Component, Debug, Default, PartialEq, Eq)]
#[relationship_target(relationship = LinkOf, linked_spawn)]
pub struct RobotLinks(Vec<Entity>);

impl RobotLinks {
    /// The link entities, head to tail.
    pub fn entities(&self) -> &[Entity] {
        &self.0
    }

    /// The head link (the first), whose [`LinkPose`] is the robot's head pose.
    pub fn head(&self) -> Option<Entity> {
        self.0.first().copied()
    }
}

/// The pose and velocity of `robot`'s head link after the last step (or as
/// placed), the most common thing a user reads: `None` if `robot` is not a
/// robot.
///
/// ```
/// use bevy_ecs::prelude::*;
/// use serpens_cpg::{CpgPlugin, spawn_network};
/// use serpens_model::body::BodySpec;
/// use serpens_physics::{Placement, PhysicsPlugin, head_pose, spawn_robot_at};
///
/// let (mut world, mut schedule) = (World::new(), Schedule::default());
/// CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
/// PhysicsPlugin.add_to(&mut world, &mut schedule);
/// let network = spawn_network(&mut world, &serpens_model::network::figure8()).unwrap();
/// let body = BodySpec::interleaved(&[2, 2], &[serpens_model::body::PITCH_AXIS, serpens_model::body::YAW_AXIS]);
/// let robot = spawn_robot_at(&mut world, network, &body, Placement { origin: [1.0, 2.0], heading: 0.0 });
/// let head = head_pose(&world, robot).unwrap();
/// assert!((head.translation[0] - 1.0).abs() < 1e-6 && (head.translation[1] - 2.0).abs() < 1e-6);
/// ```
pub fn head_pose(world: &World, robot: Entity) -> Option<LinkPose> {
    world.get::<RobotLinks>(robot)?.head().and_then(|head| world.get::<LinkPose>(head)).copied()
}

/// The robot a joint belongs to.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
#[relationship(relationship_target = RobotJoints)]
pub struct JointOf(pub Entity);

/// A robot's joints, head to tail; they despawn with it.
#[derive(Component, Debug, Default, PartialEq, Eq)]
#[relationship_target(relationship = JointOf, linked_spawn)]
pub struct RobotJoints(Vec<Entity>);

impl RobotJoints {
    /// The joint entities, head to tail.
    pub fn entities(&self) -> &[Entity] {
        &self.0
    }
}

/// On a network root: the robot it drives.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
#[relationship(relationship_target = ControlledBy)]
pub struct Controls(pub Entity);

/// On a robot: the network that drives it; it despawns with the robot.
#[derive(Component, Debug, PartialEq, Eq)]
#[relationship_target(relationship = Controls, linked_spawn)]
pub struct ControlledBy(Entity);

impl ControlledBy {
    /// The network root.
    pub fn network(&self) -> Entity {
        self.0
    }
}

/// One rigid link. Removing it (or despawning its entity) removes its
/// rapier body, collider and joints from the [`Physics`](crate::Physics) world.
#[derive(Component, Clone, Copy, Debug)]
#[component(on_remove = link_removed)]
#[require(crate::media::MediumForce)]
pub struct Link {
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

/// Hook of [`Link`]: its rapier body (with its collider and joints) leaves the world.
fn link_removed(mut world: DeferredWorld, context: HookContext) {
    let Some(&Link { body, .. }) = world.get::<Link>(context.entity) else { return };
    if let Some(mut physics) = world.get_resource_mut::<crate::Physics>() {
        physics.world.remove_body(body);
    }
}
