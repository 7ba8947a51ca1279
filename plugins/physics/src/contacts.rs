//! The contact points pressing on a collider after a step, as the solver
//! left them: for a composite shape (a heightfield) these are the solver's
//! merged manifolds, not the narrow phase's raw ones.

use rapier3d::prelude::*;

use crate::world::Physics;

/// One contact point pressing on a collider.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressingContact {
    /// The collider it touches.
    pub other: ColliderHandle,
    /// Where, on this collider's surface (world frame, m).
    pub point: Vector,
    /// Unit normal pushing this collider away from the other.
    pub normal: Vector,
    /// Normal impulse of the last step (N·s, > 0).
    pub impulse: f32,
}

/// Every contact point of the last step with a positive normal impulse on `collider`.
pub fn pressing_contacts(
    physics: &Physics,
    collider: ColliderHandle,
) -> impl Iterator<Item = PressingContact> + '_ {
    let world = &physics.world;
    world.narrow_phase.contact_pairs_with(collider).flat_map(move |pair| {
        let first = pair.collider1 == collider;
        let (other, sign) = if first { (pair.collider2, -1.0) } else { (pair.collider1, 1.0) };
        let position = world.colliders.get(collider).map(|c| *c.position());
        let manifolds = pair.rigid().map_or(&[][..], |r| r.solver_manifolds());
        manifolds.iter().flat_map(move |manifold| {
            let normal = manifold.data.normal * sign;
            manifold.points.iter().filter(|p| p.data.impulse > 0.0).filter_map(move |p| {
                let local = if first { p.local_p1 } else { p.local_p2 };
                Some(PressingContact {
                    other,
                    point: position?.transform_point(local),
                    normal,
                    impulse: p.data.impulse,
                })
            })
        })
    })
}
