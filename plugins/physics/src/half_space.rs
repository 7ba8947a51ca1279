//! Contact manifolds of a box on a half-space, the pair every link on flat
//! ground forms, computed without the general shape dispatch.
//!
//! The contact points are the vertices of the box's face most opposed to
//! the plane's normal `n` (its support face towards `−n`) whose signed
//! distance to the plane, `d = p·n` in the half-space's frame, is at most
//! the contact prediction distance; each is reported on the plane at
//! `p − d·n` and on the box at its vertex. That is parry's half-space
//! contact manifold for any polygonal shape, computed here with the same
//! operations in the same order (the same bits), for the one shape and
//! without its two costs per pair and step: a chain of dynamic dispatches
//! on the shape types, and a fresh allocation of the manifold's point list
//! (parry takes the old list out to match the new points against it). Every
//! other pair goes to parry's [`DefaultQueryDispatcher`].

use rapier3d::geometry::{ContactData, ContactManifold, ContactManifoldData};
use rapier3d::math::{Pose, Real};
use rapier3d::parry::query::details::{NormalConstraints, contact_manifold_halfspace_pfm};
use rapier3d::parry::query::{
    ClosestPoints, Contact, ContactManifoldsWorkspace, DefaultQueryDispatcher, NonlinearRigidMotion,
    PersistentQueryDispatcher, QueryDispatcher, ShapeCastHit, ShapeCastOptions, ShapeDistance,
    ShapeIntersection, TrackedContact, Unsupported,
};
use rapier3d::parry::shape::{
    Cuboid, HalfSpace, PackedFeatureId, PolygonalFeature, PolygonalFeatureMap, Shape, ShapeType,
};

/// The narrow phase's query dispatcher: [`BoxOnHalfSpace`], then parry's default.
pub fn query_dispatcher() -> impl PersistentQueryDispatcher<ContactManifoldData, ContactData> {
    BoxOnHalfSpace.chain(DefaultQueryDispatcher)
}

/// Contact manifolds of a cuboid and a half-space (either order); every
/// other query is left to the next dispatcher of the chain.
#[derive(Clone, Copy, Debug, Default)]
pub struct BoxOnHalfSpace;

/// The most points a box's face gives: its four vertices.
const FACE_VERTICES: usize = 4;

/// The manifold of `cuboid` (pose `pos12` in the half-space's frame) against
/// `half_space` (see the module docs); `flipped` when the cuboid is the
/// pair's first shape. The tracked data of the previous points carries over
/// to the new points of the same features.
pub fn box_on_half_space_manifold(
    pos12: &Pose,
    half_space: &HalfSpace,
    cuboid: &Cuboid,
    prediction: Real,
    manifold: &mut ContactManifold,
    flipped: bool,
) {
    let mut previous = [TrackedContact::<ContactData>::new(
        Default::default(),
        Default::default(),
        PackedFeatureId::UNKNOWN,
        PackedFeatureId::UNKNOWN,
        0.0,
    ); FACE_VERTICES];
    let kept = manifold.points.len();
    if kept > FACE_VERTICES {
        // Points from something else than a face: parry's own version.
        return contact_manifold_halfspace_pfm(pos12, half_space, cuboid, 0.0, prediction, manifold, flipped);
    }
    previous[..kept].copy_from_slice(&manifold.points);
    manifold.points.clear();
    // As parry's, with the cuboid's border radius (0) kept in the expressions.
    let border_radius = 0.0;
    let normal1_2 = pos12.rotation.inverse() * half_space.normal;
    let mut face = PolygonalFeature::default();
    cuboid.local_support_feature(-normal1_2, &mut face);
    for i in 0..face.num_vertices {
        let vertex = face.vertices[i];
        let vertex_1 = pos12 * vertex;
        let distance = vertex_1.dot(half_space.normal);
        if distance - border_radius <= prediction {
            manifold.points.push(TrackedContact::flipped(
                vertex_1 - half_space.normal * distance,
                vertex - normal1_2 * border_radius,
                PackedFeatureId::face(0),
                face.vids[i],
                distance - border_radius,
                flipped,
            ));
        }
    }
    (manifold.local_n1, manifold.local_n2) =
        if flipped { (-normal1_2, half_space.normal) } else { (half_space.normal, -normal1_2) };
    manifold.match_contacts(&previous[..kept]);
}

impl PersistentQueryDispatcher<ContactManifoldData, ContactData> for BoxOnHalfSpace {
    fn contact_manifolds(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: Real,
        manifolds: &mut Vec<ContactManifold>,
        _workspace: &mut Option<ContactManifoldsWorkspace>,
    ) -> Result<(), Unsupported> {
        let (half_space, cuboid, pos12, flipped) = match (g1.shape_type(), g2.shape_type()) {
            (ShapeType::HalfSpace, ShapeType::Cuboid) => (g1.as_halfspace(), g2.as_cuboid(), *pos12, false),
            (ShapeType::Cuboid, ShapeType::HalfSpace) => {
                (g2.as_halfspace(), g1.as_cuboid(), pos12.inverse(), true)
            }
            _ => return Err(Unsupported),
        };
        let (Some(half_space), Some(cuboid)) = (half_space, cuboid) else { return Err(Unsupported) };
        // One manifold, as parry keeps for two convex shapes.
        if manifolds.is_empty() {
            manifolds.push(ContactManifold::new());
        }
        box_on_half_space_manifold(&pos12, half_space, cuboid, prediction, &mut manifolds[0], flipped);
        Ok(())
    }

    fn contact_manifold_convex_convex(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
        _: Option<&dyn NormalConstraints>,
        _: Option<&dyn NormalConstraints>,
        _: Real,
        _: &mut ContactManifold,
    ) -> Result<(), Unsupported> {
        Err(Unsupported)
    }
}

/// Only contact manifolds: the one-shot queries go down the chain.
impl QueryDispatcher for BoxOnHalfSpace {
    fn intersection_test(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
    ) -> Result<ShapeIntersection, Unsupported> {
        Err(Unsupported)
    }

    fn distance(&self, _: &Pose, _: &dyn Shape, _: &dyn Shape) -> Result<ShapeDistance, Unsupported> {
        Err(Unsupported)
    }

    fn contact(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
        _: Real,
    ) -> Result<Option<Contact>, Unsupported> {
        Err(Unsupported)
    }

    fn closest_points(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
        _: Real,
    ) -> Result<ClosestPoints, Unsupported> {
        Err(Unsupported)
    }

    fn cast_shapes(
        &self,
        _: &Pose,
        _: rapier3d::math::Vector,
        _: &dyn Shape,
        _: &dyn Shape,
        _: ShapeCastOptions,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        Err(Unsupported)
    }

    fn cast_shapes_nonlinear(
        &self,
        _: &NonlinearRigidMotion,
        _: &dyn Shape,
        _: &NonlinearRigidMotion,
        _: &dyn Shape,
        _: Real,
        _: Real,
        _: bool,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        Err(Unsupported)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::math::{Rotation, Vector};

    /// Parry's general half-space manifold and this one give the same
    /// points, normals and carried-over data, bit for bit, step after step
    /// as a box rolls and sinks onto the plane, in both pair orders.
    #[test]
    fn matches_parrys_half_space_manifold_bit_for_bit() {
        let half_space = HalfSpace::new(Vector::Z);
        let cuboid = Cuboid::new(Vector::new(0.035, 0.025, 0.025));
        let bits = |m: &ContactManifold| {
            let mut out: Vec<u32> =
                [m.local_n1, m.local_n2].iter().flat_map(|v| v.to_array()).map(f32::to_bits).collect();
            for p in &m.points {
                out.extend([p.local_p1, p.local_p2].iter().flat_map(|v| v.to_array()).map(f32::to_bits));
                out.extend([p.dist.to_bits(), p.data.impulse.to_bits()]);
                out.extend([p.fid1, p.fid2].map(|f| f.0));
            }
            out
        };
        for flipped in [false, true] {
            let (mut ours, mut parrys) = (ContactManifold::new(), ContactManifold::new());
            let mut touched = 0;
            for step in 0..200 {
                let s = step as f32;
                let rotation = Rotation::from_scaled_axis(Vector::new(
                    0.3 * (0.05 * s).sin(),
                    0.2 * (0.07 * s).cos(),
                    0.01 * s,
                ));
                // The box in the half-space's frame, sinking through the plane as it turns.
                let pose = Pose::from_parts(Vector::new(0.001 * s, -0.002 * s, 0.03 - 0.0002 * s), rotation);
                box_on_half_space_manifold(&pose, &half_space, &cuboid, 0.001, &mut ours, flipped);
                contact_manifold_halfspace_pfm(&pose, &half_space, &cuboid, 0.0, 0.001, &mut parrys, flipped);
                assert_eq!(bits(&ours), bits(&parrys), "step {step}, flipped {flipped}");
                touched += ours.points.len();
                // The solver's impulses, which the next step carries over by feature.
                for (k, (a, b)) in ours.points.iter_mut().zip(parrys.points.iter_mut()).enumerate() {
                    (a.data.impulse, b.data.impulse) = (s + k as f32, s + k as f32);
                }
            }
            assert!(touched > 100, "the box reached the plane ({touched} points)");
        }
    }

    /// The dispatcher takes box–half-space pairs in both orders and leaves
    /// every other pair to the next dispatcher.
    #[test]
    fn takes_only_box_half_space_pairs() {
        let (half_space, cuboid, ball) = (
            HalfSpace::new(Vector::Z),
            Cuboid::new(Vector::splat(0.5)),
            rapier3d::parry::shape::Ball::new(0.5),
        );
        let pose = Pose::from_translation(Vector::new(0.0, 0.0, 0.4));
        let mut manifolds = Vec::new();
        let query = |g1: &dyn Shape, g2: &dyn Shape, manifolds: &mut Vec<ContactManifold>| {
            BoxOnHalfSpace.contact_manifolds(&pose, g1, g2, 0.01, manifolds, &mut None)
        };
        assert!(query(&half_space, &cuboid, &mut manifolds).is_ok());
        assert_eq!(manifolds.len(), 1);
        assert_eq!(manifolds[0].points.len(), 4, "the bottom face, 0.1 below the plane");
        let mut flipped = Vec::new();
        assert!(query(&cuboid, &half_space, &mut flipped).is_ok());
        assert_eq!(flipped[0].points.len(), 4);
        assert!(query(&half_space, &ball, &mut Vec::new()).is_err());
        assert!(query(&cuboid, &cuboid, &mut Vec::new()).is_err());
    }
}
