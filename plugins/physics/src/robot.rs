//! Building the robot: rapier bodies, colliders and joints from a
//! [`BodySpec`], and an entity for every link and joint.
//!
//! The body lies straight behind the head (link 0 centred at the placement's
//! origin, pointing along its heading; by default the origin and +x),
//! resting on the ground `z = 0`. Joint `i` joins link `i` and
//! `i + 1` at their touching faces, turns about its unit's axis, is limited to
//! `±joint_limit` and carries a force-based position motor
//! `τ = k·(u − q) + d·(u̇ − q̇)`, clamped to `±max_torque` (a series-elastic
//! joint's motor drives its spring instead, see [`SeriesElasticDrive`]). Contacts between
//! the two links of a joint are off; every other pair of links collides.

use bevy_ecs::prelude::*;
use rapier3d::prelude::*;
use serpens_core::CommandLayout;
use serpens_model::body::{BodySpec, JointModel};
use serpens_model::terrain::Terrain;

use crate::components::*;
use crate::metrics::RobotMetrics;
use crate::systems::link_pose;
use crate::world::Physics;

/// Where a robot starts: its head link's centre on the ground plane and the
/// direction its head points (rad from +x, counter-clockwise).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Placement {
    /// Head position `(x, y)` (m).
    pub origin: [f64; 2],
    /// Heading (rad).
    pub heading: f64,
}

/// Where link `i` (from the head) starts in the ground plane: the body laid
/// straight back from `placement.origin` against its heading.
pub fn link_centre(body: &BodySpec, placement: Placement, i: usize) -> (f64, f64) {
    let (sin, cos) = placement.heading.sin_cos();
    let back = i as f64 * body.link.length;
    (placement.origin[0] - back * cos, placement.origin[1] - back * sin)
}

/// How high the level body starts above `z = 0`: the highest ground (the
/// surface, or an obstacle's top) under any link's centre or ends (never
/// below 0); its links' bottoms are 1 mm above it.
pub fn start_clearance(body: &BodySpec, placement: Placement, terrain: &Terrain) -> f64 {
    let (sin, cos) = placement.heading.sin_cos();
    let half = 0.5 * body.link.length;
    (0..body.link_count())
        .flat_map(|i| {
            let (x, y) = link_centre(body, placement, i);
            [(x, y), (x + half * cos, y + half * sin), (x - half * cos, y - half * sin)]
        })
        .map(|(x, y)| terrain.height_at(x, y))
        .fold(0.0, f64::max)
}

/// Build `body` at the origin heading +x; see [`spawn_robot_at`].
pub fn spawn_robot(world: &mut World, network: Entity, body: &BodySpec) -> Entity {
    spawn_robot_at(world, network, body, Placement::default())
}

/// Build `body` in the [`Physics`] world at `placement`, driven by the
/// network rooted at `network`: each joint's motoneuron (same unit, same
/// index) gets [`Actuates`]. Several robots may share a world; they collide
/// with each other like any bodies unless [`Physics::robot_collisions`] is
/// off. Returns the robot entity.
///
/// ```
/// use bevy_ecs::prelude::*;
/// use serpens_cpg::prelude::*;
/// use serpens_model::body::{BodySpec, YAW_AXIS};
/// use serpens_model::prelude::*;
/// use serpens_physics::{Physics, PhysicsPlugin, Placement, RobotLinks, spawn_robot_at};
///
/// let spec = NetworkBuilder::new("snake").unit(UnitBuilder::new("yaw", 4).amplitude(0.5)).build().unwrap();
/// let (mut world, mut schedule) = (World::new(), Schedule::default());
/// CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
/// PhysicsPlugin.add_to(&mut world, &mut schedule);
/// let network = spawn_network(&mut world, &spec).unwrap();
/// let body = BodySpec::interleaved(&[4], &[YAW_AXIS]); // four yaw joints
/// let robot = spawn_robot_at(&mut world, network, &body, Placement { origin: [1.0, 2.0], heading: 0.5 });
/// assert_eq!(world.get::<RobotLinks>(robot).unwrap().entities().len(), 5);
/// // Despawning the robot takes its links, joints, network and rapier bodies with it.
/// world.despawn(robot);
/// assert_eq!(world.resource::<Physics>().world.bodies.len(), 0);
/// assert!(world.get_entity(network).is_err());
/// ```
pub fn spawn_robot_at(world: &mut World, network: Entity, body: &BodySpec, placement: Placement) -> Entity {
    let robot = world.spawn_empty().id();
    build_robot(world, robot, network, body, placement);
    robot
}

/// [`spawn_robot_at`] on an existing entity `robot` (e.g. reserved by
/// `Commands`), which gets the robot's components.
pub fn build_robot(world: &mut World, robot: Entity, network: Entity, body: &BodySpec, placement: Placement) {
    let (links, joints) = {
        let mut physics = world.resource_mut::<Physics>();
        let p = &mut *physics;
        // One solver setting per world: the robot spawned last decides.
        p.world.integration_parameters.num_solver_iterations = body.solver_iterations;
        p.world.integration_parameters.num_internal_pgs_iterations = body.pgs_iterations;
        // Rapier's tolerances scale with its length unit (allowed penetration
        // 0.005, contact prediction distance 0.02, in length units): the
        // smallest link dimension of any robot, so that they scale with the
        // modules (0.25 mm and 1 mm for 5 cm links) instead of metres.
        let scale = body.link.length.min(body.link.width).min(body.link.height) as f32;
        let params = &mut p.world.integration_parameters;
        params.length_unit = params.length_unit.min(scale);
        let (l, w, h) = (body.link.length as f32, body.link.width as f32, body.link.height as f32);
        // Coulomb friction in rapier's contact solver: isotropic, or an elliptic cone in
        // each link's frame (`tangential` along its x axis, `normal` across it).
        // A friction patch with two coefficients needs each link's axis,
        // which an isotropic link then carries with its one coefficient both ways.
        let axis_needed =
            p.terrain().media.iter().any(
                |m| matches!(m.medium, serpens_model::media::Medium::Friction(f) if f.along != f.across),
            );
        let friction = |collider: ColliderBuilder| match body.friction.anisotropic {
            None if axis_needed => {
                let mu = body.friction.coefficient as f32;
                collider.friction(mu).friction_anisotropy(Vector::X, mu)
            }
            None => collider.friction(body.friction.coefficient as f32),
            Some(a) => collider.friction(a.tangential as f32).friction_anisotropy(Vector::X, a.normal as f32),
        };
        let groups = p.link_groups(p.robots);
        p.robots += 1;
        let centre = |i: usize| link_centre(body, placement, i);
        let clearance = start_clearance(body, placement, p.terrain()) as f32;
        let links: Vec<(RigidBodyHandle, ColliderHandle)> = (0..body.link_count())
            .map(|i| {
                let (x, y) = centre(i);
                let rb = RigidBodyBuilder::dynamic()
                    .translation(Vector::new(x as f32, y as f32, clearance + 0.5 * h + 1e-3))
                    .rotation(Vector::new(0.0, 0.0, placement.heading as f32))
                    .can_sleep(false);
                let handle = p.world.bodies.insert(rb);
                let collider = friction(ColliderBuilder::cuboid(0.5 * l, 0.5 * w, 0.5 * h))
                    .mass(body.link.mass as f32)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .collision_groups(groups)
                    .build();
                let c = p.world.colliders.insert_with_parent(collider, handle, &mut p.world.bodies);
                (handle, c)
            })
            .collect();
        let limit = body.joint_limit as f32;
        let joints: Vec<(JointHandle, GenericJoint, (RigidBodyHandle, RigidBodyHandle))> = body
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let axis = Vector::new(j.axis[0] as f32, j.axis[1] as f32, j.axis[2] as f32);
                let data: GenericJoint = RevoluteJointBuilder::new(axis)
                    .local_anchor1(Vector::new(-0.5 * l, 0.0, 0.0))
                    .local_anchor2(Vector::new(0.5 * l, 0.0, 0.0))
                    .limits([-limit, limit])
                    .motor_model(MotorModel::ForceBased)
                    .motor_position(0.0, body.motor.stiffness as f32, body.motor.damping as f32)
                    .motor_max_force(body.motor.max_torque as f32)
                    .contacts_enabled(false)
                    .build()
                    .into();
                let (b1, b2) = (links[i].0, links[i + 1].0);
                let handle = match body.joint_model {
                    JointModel::Impulse => {
                        JointHandle::Impulse(p.world.impulse_joints.insert(b1, b2, data, true))
                    }
                    JointModel::Multibody => JointHandle::Multibody(
                        p.world.multibody_joints.insert(b1, b2, data, true).expect("a chain has no loops"),
                    ),
                };
                (handle, data, (b1, b2))
            })
            .collect();
        if let Some(JointHandle::Multibody(h)) = joints.first().map(|j| j.0)
            && let Some((multibody, _)) = p.world.multibody_joints.get_mut(h)
        {
            // Gyroscopic and Coriolis forces explicit: the links turn at a few
            // rad/s, dt·ω ≪ 1, and the free motion then reuses the inverse
            // mass matrix that the constraints need anyway (measured: the
            // gait's speed within 1 % of the semi-implicit solve).
            multibody.set_implicit_velocity_forces(false);
        }
        (links, joints)
    };
    // Poses and metrics start from the placed body, not from the origin.
    let poses: Vec<LinkPose> = {
        let bodies = &world.resource::<Physics>().world.bodies;
        links.iter().map(|&(body, _)| bodies.get(body).map(link_pose).unwrap_or_default()).collect()
    };
    for (index, (&(body, collider), &pose)) in links.iter().zip(&poses).enumerate() {
        world.spawn((Link { index, body, collider }, LinkOf(robot), pose));
    }
    if let (Some(head), Some(tail)) = (poses.first(), poses.last()) {
        let com = crate::metrics::centroid(poses.iter().map(|p| p.translation), poses.len());
        let heading = crate::metrics::unwrapped_heading(head.translation, tail.translation, 0.0);
        let mut metrics = RobotMetrics::default();
        (metrics.com, metrics.heading) = (com, heading);
        let gravity = world.resource::<Physics>().world.gravity.length() as f64;
        metrics.weight = body.link.mass * body.link_count() as f64 * gravity;
        world.entity_mut(robot).insert(metrics);
    }
    let joint_entities: Vec<Entity> = joints
        .into_iter()
        .enumerate()
        .map(|(index, (handle, data, bodies))| {
            let mut joint =
                world.spawn((Joint { index, handle, data, bodies }, JointOf(robot), JointState::default()));
            if let Some(spring) = body.joints[index].series_elastic {
                joint.insert(SeriesElasticDrive { spring, angle: 0.0, rate: 0.0 });
            }
            joint.id()
        })
        .collect();
    if let Some(layout) = world.get::<CommandLayout>(network).cloned() {
        for (joint, &entity) in body.joints.iter().zip(&joint_entities) {
            if let Some(source) = layout.source(joint.unit, joint.index) {
                world.entity_mut(source).insert(Actuates(entity));
            }
        }
    }
    world.entity_mut(robot).insert(Robot { body: body.clone() });
    if world.get_entity(network).is_ok() {
        world.entity_mut(network).insert(Controls(robot));
    }
}
