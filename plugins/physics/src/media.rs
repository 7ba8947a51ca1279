//! The terrain's media in the rapier world (the force laws are
//! [`serpens_model::media`]'s):
//!
//! - **water and mud** push on the links: [`apply_media`] (in
//!   [`PhysicsSystems::Media`](crate::PhysicsSystems::Media), before the step)
//!   reads each link's pose and velocity as the last step left them, and sets
//!   the media's wrench as the link's rapier force and torque for the step
//!   (replacing the links' user forces: an app adds its own after it, in
//!   `PhysicsSystems::Forces`). The work each medium does is summed per
//!   robot ([`MediaWork`]), each link's wrench kept ([`MediumForce`]).
//! - **friction patches** change the ground's friction where a contact is:
//!   [`GroundFrictionHook`], rapier's contact-modification hook on the
//!   terrain's colliders, gives a contact whose points' centre lies in a patch
//!   the patch's coefficients (the smaller of the patch's and the link's,
//!   along and across the link, as for the ground).
//!
//! A world without media runs neither: no hook is set, no force is written.

use bevy_ecs::prelude::*;
use rapier3d::prelude::*;
use serpens_core::{Halted, SimClock};
use serpens_model::media::{
    Immersion, ImmersionScratch, LinkBody, Medium, MediumRegion, Wrench, ground_friction_at, media_wrenches,
};

use crate::components::{Link, Robot, RobotLinks};
use crate::world::{Physics, PhysicsFault};

/// On a robot: the work each medium of the terrain did on its links so far
/// (J, `∫ F·v + M·ω dt`; negative where it took energy), one entry per
/// `Terrain::media` region (friction patches' stay 0: their work is the contacts').
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct MediaWork(pub Vec<f64>);

/// On a link: the media's wrench on it for the last step (world frame, at its centre).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct MediumForce(pub Wrench);

/// Whether `media` has water or mud.
pub fn has_fluid(media: &[MediumRegion]) -> bool {
    media.iter().any(|m| m.medium.is_fluid())
}

/// Whether `media` has a friction patch.
pub fn has_friction_patch(media: &[MediumRegion]) -> bool {
    media.iter().any(|m| matches!(m.medium, Medium::Friction(_)))
}

/// The media's wrench on every link of every robot, set as its rapier force
/// for the coming step; the work summed per robot.
#[allow(clippy::type_complexity)]
pub fn apply_media(
    mut physics: ResMut<Physics>,
    clock: Res<SimClock>,
    fault: Res<PhysicsFault>,
    halted: Res<Halted>,
    mut robots: Query<(&Robot, &RobotLinks, &mut MediaWork)>,
    mut links: Query<(&Link, &mut MediumForce)>,
    mut scratch: Local<(Vec<Immersion>, Vec<Wrench>, ImmersionScratch)>,
) {
    if !has_fluid(&physics.terrain.media) || fault.0.is_some() || halted.is_halted() {
        return;
    }
    let physics = &mut *physics;
    let media = &physics.terrain.media;
    let dt = clock.dt();
    let (immersions, wrenches, buffers) = &mut *scratch;
    immersions.resize(media.len(), Immersion::default());
    wrenches.resize(media.len(), Wrench::default());
    for (robot, robot_links, mut work) in &mut robots {
        work.0.resize(media.len(), 0.0);
        let spec = robot.body.link;
        let half = [spec.length / 2.0, spec.width / 2.0, spec.height / 2.0];
        for &entity in robot_links.entities() {
            let Ok((link, mut medium_force)) = links.get_mut(entity) else { continue };
            let Some(rb) = physics.world.bodies.get_mut(link.body) else { continue };
            let pose = crate::systems::link_pose(rb);
            let body = LinkBody {
                half,
                mass: spec.mass,
                position: pose.translation,
                rotation: pose.rotation,
                velocity: pose.linear_velocity,
                angular_velocity: pose.angular_velocity,
            };
            media_wrenches(media, &body, dt, immersions, buffers, wrenches);
            let mut total = Wrench::default();
            for (r, wrench) in wrenches.iter().enumerate() {
                work.0[r] += wrench.power(body.velocity, body.angular_velocity) * dt;
                for k in 0..3 {
                    total.force[k] += wrench.force[k];
                    total.torque[k] += wrench.torque[k];
                }
            }
            let vector = |v: [f64; 3]| Vector::new(v[0] as f32, v[1] as f32, v[2] as f32);
            rb.reset_forces(false);
            rb.add_force(vector(total.force), true);
            rb.add_torque(vector(total.torque), true);
            medium_force.0 = total;
        }
    }
}

/// Rapier's contact-modification hook for friction patches: on a contact of
/// a link with the terrain whose solver points' centre lies in a patch,
/// friction `min(μ_link, μ_patch)` along the link and across it.
#[derive(Clone, Copy, Debug)]
pub struct GroundFrictionHook<'a> {
    /// The terrain's media (only the friction patches act here).
    pub media: &'a [MediumRegion],
    /// The terrain's colliders.
    pub terrain: &'a [ColliderHandle],
}

impl PhysicsHooks for GroundFrictionHook<'_> {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        let (c1, c2) = (context.collider1, context.collider2);
        let link = if self.terrain.contains(&c1) { c2 } else { c1 };
        let Some(material) = context.colliders.get(link).map(|c| *c.material()) else { return };
        let Some(manifold) = context.rigid_mut() else { return };
        let contacts = &manifold.solver_contacts;
        if contacts.is_empty() {
            return;
        }
        let mut centre = Vector::ZERO;
        for contact in contacts.iter() {
            centre += (contact.anchor1 + contact.anchor2) * 0.5;
        }
        centre /= contacts.len() as f32;
        let point = [centre.x as f64, centre.y as f64, centre.z as f64];
        let Some(patch) = ground_friction_at(self.media, point) else { return };
        let along = material.friction;
        let across = material.friction_anisotropy.map_or(along, |a| a.cross_friction);
        *manifold.friction = along.min(patch.along as f32);
        *manifold.cross_friction = across.min(patch.across as f32);
    }
}
