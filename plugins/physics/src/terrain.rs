//! The terrain as rapier colliders, all fixed (no body), z up:
//!
//! - flat ground: the half-space `z ≤ 0`;
//! - a slope: the half-space below the tilted plane, outward normal
//!   `n = (−sin a·cos d, −sin a·sin d, cos a)`;
//! - steps: the flat half-space and one cuboid per step (and the landing);
//! - a heightfield: parry's heightfield (its heights along its local y, its
//!   rows along local z) turned by +90° about x, so that heights are world z
//!   and row `r` of the grid lies at `y = origin.y + r·cell`; the half-space
//!   `z ≤ min height − 1 cm` under it catches anything that leaves its edge;
//! - obstacles: cuboids turned by their yaw, and cylinders (parry's are along
//!   y, turned to z), standing on `z = 0`.
//!
//! Every collider has the terrain's friction, an obstacle its own where it
//! has one (`Min` combine: the smaller of the collider's and the link's
//! acts); without either it is 10³, so the link's decides, as on the default ground.

use rapier3d::parry::utils::Array2;
use rapier3d::prelude::*;
use serpens_model::terrain::{Obstacle, Surface, Terrain};

/// The colliders of `terrain`, the surface's first.
pub fn colliders(terrain: &Terrain) -> Vec<Collider> {
    let with_friction = |builder: ColliderBuilder, friction: Option<f64>| {
        let mu = friction.or(terrain.friction).unwrap_or(1.0e3) as f32;
        builder.friction(mu).friction_combine_rule(CoefficientCombineRule::Min).build()
    };
    let finish = |builder: ColliderBuilder| with_friction(builder, None);
    let plane = |normal: Vector, at: f32| {
        finish(ColliderBuilder::new(SharedShape::halfspace(normal)).translation(Vector::new(0.0, 0.0, at)))
    };
    let standing_box = |[x, y]: [f64; 2], [l, w, h]: [f64; 3], yaw: f64, friction: Option<f64>| {
        with_friction(
            ColliderBuilder::cuboid(l as f32 / 2.0, w as f32 / 2.0, h as f32 / 2.0)
                .translation(Vector::new(x as f32, y as f32, h as f32 / 2.0))
                .rotation(Vector::new(0.0, 0.0, yaw as f32)),
            friction,
        )
    };
    let mut out = match &terrain.surface {
        Surface::Flat => vec![plane(Vector::Z, 0.0)],
        Surface::Slope { angle, direction } => {
            let (sa, ca) = angle.sin_cos();
            let (sd, cd) = direction.sin_cos();
            let normal = Vector::new((-sa * cd) as f32, (-sa * sd) as f32, ca as f32);
            vec![plane(normal, 0.0)]
        }
        steps @ Surface::Steps { .. } => std::iter::once(plane(Vector::Z, 0.0))
            .chain(steps.step_boxes().into_iter().map(|(c, size, yaw)| standing_box(c, size, yaw, None)))
            .collect(),
        Surface::Heightfield(field) => {
            let (rows, columns) = (field.rows, field.columns);
            // Column-major, parry row i = grid row (rows − 1 − i): the turn about x maps local +z to world −y.
            let mut heights = Vec::with_capacity(rows * columns);
            for c in 0..columns {
                for i in 0..rows {
                    heights.push(field.at(rows - 1 - i, c) as f32);
                }
            }
            let [x0, y0, x1, y1] = field.extent();
            let scale = Vector::new((x1 - x0) as f32, 1.0, (y1 - y0) as f32);
            let surface = finish(
                ColliderBuilder::heightfield(Array2::new(rows, columns, heights), scale)
                    .translation(Vector::new(((x0 + x1) / 2.0) as f32, ((y0 + y1) / 2.0) as f32, 0.0))
                    .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0)),
            );
            let (low, _) = field.range();
            vec![surface, plane(Vector::Z, (low - 0.01) as f32)]
        }
    };
    out.extend(terrain.obstacles.iter().map(|o| {
        match *o {
            Obstacle::Box { center, size, yaw, friction } => standing_box(center, size, yaw, friction),
            Obstacle::Cylinder { center: [x, y], radius, height, friction } => with_friction(
                ColliderBuilder::cylinder(height as f32 / 2.0, radius as f32)
                    .translation(Vector::new(x as f32, y as f32, height as f32 / 2.0))
                    .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0)),
                friction,
            ),
        }
    }));
    out
}
