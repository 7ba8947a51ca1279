//! The physics systems, in schedule order:
//!
//! | set | system | does |
//! |---|---|---|
//! | `CpgSystems::Actuate` | [`drive_joint_motors`] | each joint motor tracks its motoneuron's `u`, `u̇` |
//! | [`PhysicsSystems::Media`] | [`apply_media`](crate::apply_media) | water's and mud's wrench on each link, from its pose and velocity after the last step |
//! | [`PhysicsSystems::Forces`] | — | an app's own forces on the links (friction, isotropic or anisotropic, is rapier's contact friction) |
//! | [`PhysicsSystems::Step`] | [`step_physics`] | one rapier step of `dt` |
//! | [`PhysicsSystems::Writeback`] | [`write_back`] | link poses; joint angle, rate and torque (motor law, or spring law if series-elastic); divergence guard |
//! | [`PhysicsSystems::Metrics`] | [`update_metrics`] | COM, heading, tracking, torque, energy, progress, slip |
//!
//! [`PhysicsSystems::Media`]: crate::PhysicsSystems::Media
//! [`PhysicsSystems::Forces`]: crate::PhysicsSystems::Forces
//! [`PhysicsSystems::Step`]: crate::PhysicsSystems::Step
//! [`PhysicsSystems::Writeback`]: crate::PhysicsSystems::Writeback
//! [`PhysicsSystems::Metrics`]: crate::PhysicsSystems::Metrics

use bevy_ecs::prelude::*;
use rapier3d::prelude::*;
use serpens_core::{GaitFrequency, Halted, MotorCommand, SimClock};

use crate::components::*;
use crate::contacts::for_each_pressing_contact;
use crate::metrics::{RobotMetrics, SlipSums};
use crate::world::{LinkFailure, Physics, PhysicsError, PhysicsFault};

/// A link moving faster than this (m/s) has exploded.
pub const MAX_LINK_SPEED: f64 = 50.0;

/// Angle of a revolute joint from its bodies' rotations (as rapier measures
/// it): with `R_i = rot_i · frame_i`, `E = R_1⁻¹ R_2`, `q = 2·asin(E_x)`
/// (sign-corrected on the quaternion's double cover).
pub fn revolute_angle(data: &GenericJoint, rot1: &Rotation, rot2: &Rotation) -> f64 {
    revolute_angle_of_frames(*rot1 * data.local_frame1.rotation, *rot2 * data.local_frame2.rotation)
}

/// [`revolute_angle`] from the joint frames `R_1`, `R_2` in the world.
fn revolute_angle_of_frames(joint1: Rotation, joint2: Rotation) -> f64 {
    let error = joint1.inverse() * joint2;
    let angle = 2.0 * (error.x.clamp(-1.0, 1.0) as f64).asin();
    if joint1.dot(joint2) < 0.0 { -angle } else { angle }
}

/// The robot of the joint last asked about: a robot's joints come one after
/// another, so most lookups are the previous one's.
#[derive(Default)]
struct RobotOf<'a> {
    last: Option<(Entity, &'a Robot)>,
}

impl<'a> RobotOf<'a> {
    fn get(&mut self, robots: &'a Query<&Robot>, owner: Entity) -> Option<&'a Robot> {
        match self.last {
            Some((entity, robot)) if entity == owner => Some(robot),
            _ => {
                let robot = robots.get(owner).ok()?;
                self.last = Some((owner, robot));
                Some(robot)
            }
        }
    }
}

fn set_motor(
    physics: &mut Physics,
    handle: JointHandle,
    target: f64,
    rate: f64,
    stiffness: f64,
    damping: f64,
) {
    let data = match handle {
        JointHandle::Impulse(h) => physics.world.impulse_joints.get_mut(h, true).map(|j| &mut j.data),
        // `get_mut_internal`: a motor target does not move the links, so rapier
        // need not re-run the multibody's forward kinematics for it.
        JointHandle::Multibody(h) => physics
            .world
            .multibody_joints
            .get_mut_internal(h)
            .and_then(|(mb, id)| mb.link_mut(id))
            .map(|link| &mut link.joint.data),
    };
    if let Some(data) = data {
        data.set_motor(JointAxis::AngX, target as f32, rate as f32, stiffness as f32, damping as f32);
    }
}

/// Each joint motor tracks its motoneuron's command: position `u`, velocity
/// `u̇`. A series-elastic joint's motor angle `φ` steps towards the command
/// first ([`SeriesElastic::step`](serpens_model::body::SeriesElastic::step),
/// against the link's last `q`, `q̇`), and the link's drive becomes the
/// spring: target `φ`, `φ̇`, gains `k_s`, `d_s`.
pub fn drive_joint_motors(
    mut physics: ResMut<Physics>,
    clock: Res<SimClock>,
    motoneurons: Query<(&MotorCommand, &Actuates)>,
    mut joints: Query<(&Joint, &JointOf, &mut JointState, Option<&mut SeriesElasticDrive>)>,
    robots: Query<&Robot>,
) {
    let mut robot = RobotOf::default();
    for (command, actuates) in &motoneurons {
        let Ok((joint, owner, mut state, elastic)) = joints.get_mut(actuates.0) else { continue };
        let Some(robot) = robot.get(&robots, owner.0) else { continue };
        state.target = command.position;
        state.target_velocity = command.velocity;
        let motor = robot.body.motor;
        let (target, rate, stiffness, damping) = match elastic {
            None => (command.position, command.velocity, motor.stiffness, motor.damping),
            Some(mut drive) => {
                let [angle, rate] = drive.spring.step(
                    &motor,
                    drive.angle,
                    [command.position, command.velocity],
                    [state.angle, state.velocity],
                    clock.dt(),
                );
                (drive.angle, drive.rate) = (angle, rate);
                (angle, rate, drive.spring.stiffness, drive.spring.damping)
            }
        };
        set_motor(&mut physics, joint.handle, target, rate, stiffness, damping);
    }
}

/// One rapier step (skipped once a fault halted the simulation: the
/// physics', the controller's, any plugin's), with the friction patches'
/// contact hook where the terrain has patches.
pub fn step_physics(mut physics: ResMut<Physics>, fault: Res<PhysicsFault>, halted: Res<Halted>) {
    if fault.0.is_none() && !halted.is_halted() {
        let Physics { world, terrain, terrain_colliders, friction_patches, .. } = &mut *physics;
        if *friction_patches {
            let hook = crate::media::GroundFrictionHook { media: &terrain.media, terrain: terrain_colliders };
            world.step_with_events(&hook, &());
        } else {
            world.step();
        }
    }
}

/// A rapier body's pose and velocity as a [`LinkPose`].
pub fn link_pose(rb: &RigidBody) -> LinkPose {
    let (t, r, v, w) = (rb.translation(), rb.rotation(), rb.linvel(), rb.angvel());
    LinkPose {
        translation: [t.x as f64, t.y as f64, t.z as f64],
        rotation: [r.x as f64, r.y as f64, r.z as f64, r.w as f64],
        linear_velocity: [v.x as f64, v.y as f64, v.z as f64],
        angular_velocity: [w.x as f64, w.y as f64, w.z as f64],
    }
}

/// Read the new state into the components; stop on a link that is no longer
/// finite or faster than [`MAX_LINK_SPEED`].
pub fn write_back(
    physics: Res<Physics>,
    clock: Res<SimClock>,
    mut fault: ResMut<PhysicsFault>,
    robots: Query<&Robot>,
    mut links: Query<(&Link, &LinkOf, &mut LinkPose)>,
    mut joints: Query<(&Joint, &JointOf, &mut JointState, Option<&SeriesElasticDrive>)>,
) {
    if fault.0.is_some() {
        return;
    }
    let bodies = &physics.world.bodies;
    let mut worst: Option<(f64, Entity, usize, bool)> = None;
    for (link, owner, mut pose) in &mut links {
        let Some(rb) = bodies.get(link.body) else { continue };
        *pose = link_pose(rb);
        let v = rb.linvel();
        let finite = pose.translation.iter().chain(&pose.linear_velocity).all(|x| x.is_finite());
        let speed = if finite { v.length() as f64 } else { f64::INFINITY };
        if speed > MAX_LINK_SPEED && worst.is_none_or(|(s, ..)| speed > s) {
            worst = Some((speed, owner.0, link.index, finite));
        }
    }
    if let Some((speed, robot, link, finite)) = worst {
        let failure = if finite { LinkFailure::Exploded { speed } } else { LinkFailure::Diverged };
        fault.0 = Some(PhysicsError { time: clock.time(), robot, link, failure });
        return;
    }
    let mut robot = RobotOf::default();
    for (joint, owner, mut state, elastic) in &mut joints {
        let (Some(b1), Some(b2)) = (bodies.get(joint.bodies.0), bodies.get(joint.bodies.1)) else { continue };
        let Some(robot) = robot.get(&robots, owner.0) else { continue };
        let frame1 = *b1.rotation() * joint.data.local_frame1.rotation;
        let axis = frame1 * Vector::X;
        state.angle = revolute_angle_of_frames(frame1, *b2.rotation() * joint.data.local_frame2.rotation);
        state.velocity = (b2.angvel() - b1.angvel()).dot(axis) as f64;
        let max = robot.body.motor.max_torque;
        state.torque = match elastic {
            None => robot.body.motor.torque(state.target, state.target_velocity, state.angle, state.velocity),
            Some(d) => d.spring.torque(d.angle, d.rate, state.angle, state.velocity).clamp(-max, max),
        };
    }
}

/// One step's slip sums of `links`: the sliding speed `|v − (v·n)n|` of
/// every contact point pressing on the terrain (`v` the link's velocity at
/// the point, `n` the contact normal), and the speed of every link's centre.
fn slip_of(physics: &Physics, links: impl Iterator<Item = Link>) -> SlipSums {
    let mut sums = SlipSums::default();
    for link in links {
        let Some(rb) = physics.world.bodies.get(link.body) else { continue };
        sums.link_speed += rb.linvel().length() as f64;
        sums.links += 1;
        for_each_pressing_contact(physics, link.collider, |contact| {
            if physics.is_terrain(contact.other) {
                let (v, n) = (rb.velocity_at_point(contact.point), contact.normal);
                sums.contact_speed += (v - n * v.dot(n)).length() as f64;
                sums.contacts += 1;
            }
        });
    }
    sums
}

/// Accumulate every robot's [`RobotMetrics`].
#[allow(clippy::too_many_arguments)]
pub fn update_metrics(
    clock: Res<SimClock>,
    physics: Res<Physics>,
    mut robots: Query<(&RobotLinks, &RobotJoints, Option<&ControlledBy>, &mut RobotMetrics)>,
    link_bodies: Query<&Link>,
    links: Query<&LinkPose>,
    joints: Query<&JointState>,
    frequencies: Query<&GaitFrequency>,
) {
    for (robot_links, robot_joints, network, mut metrics) in &mut robots {
        let robot_links = robot_links.entities();
        let translation = |e: &Entity| links.get(*e).ok().map(|p| p.translation);
        let (Some(head), Some(tail)) =
            (robot_links.first().and_then(translation), robot_links.last().and_then(translation))
        else {
            continue;
        };
        let com = crate::metrics::centroid(robot_links.iter().filter_map(translation), robot_links.len());
        let frequency = network.and_then(|n| frequencies.get(n.network()).ok()).map_or(0.0, |f| f.0);
        let cycle = if frequency > 0.0 { 1.0 / frequency } else { 1.0 };
        let states = robot_joints.entities().iter().map(|&e| joints.get(e).copied().unwrap_or_default());
        metrics.record(
            clock.time(),
            clock.dt(),
            com,
            head,
            tail,
            states.map(|s| (s.target, s.angle, s.torque, s.velocity)),
            cycle,
        );
        if metrics.is_steady() {
            let step =
                slip_of(&physics, robot_links.iter().filter_map(|&e| link_bodies.get(e).ok().copied()));
            metrics.record_slip(step);
        }
    }
}
