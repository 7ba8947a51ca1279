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

/// Call `visit` with every contact point of the last step that has a
/// positive normal impulse on `collider`, pair by pair (in the narrow
/// phase's order), manifold by manifold, point by point. Plain loops rather
/// than an iterator: the metrics call it for every link at every step.
pub fn for_each_pressing_contact(
    physics: &Physics,
    collider: ColliderHandle,
    mut visit: impl FnMut(PressingContact),
) {
    let world = &physics.world;
    let Some(position) = world.colliders.get(collider).map(|c| *c.position()) else { return };
    for pair in world.narrow_phase.contact_pairs_with(collider) {
        let first = pair.collider1 == collider;
        let (other, sign) = if first { (pair.collider2, -1.0) } else { (pair.collider1, 1.0) };
        let Some(rigid) = pair.rigid() else { continue };
        for manifold in rigid.solver_manifolds() {
            let normal = manifold.data.normal * sign;
            for p in manifold.points.iter().filter(|p| p.data.impulse > 0.0) {
                let local = if first { p.local_p1 } else { p.local_p2 };
                visit(PressingContact {
                    other,
                    point: position.transform_point(local),
                    normal,
                    impulse: p.data.impulse,
                });
            }
        }
    }
}
