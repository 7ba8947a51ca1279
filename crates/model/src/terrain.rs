//! The ground a robot moves on: a surface — flat, a slope, a flight of steps
//! or a heightfield — and obstacles standing on it, with one friction.
//!
//! Plain data (metres, radians, z up): the physics plugin builds colliders
//! from it, the recording draws it and the MuJoCo export writes it. The
//! media over it (water, mud, friction patches) are [`crate::media`]'s.

/// The ground of a world.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Terrain {
    /// Its surface.
    pub surface: Surface,
    /// Obstacles standing on `z = 0`.
    pub obstacles: Vec<Obstacle>,
    /// The ground's Coulomb friction; `None`: the links' own decides (the
    /// smaller of the two acts).
    pub friction: Option<f64>,
    /// Water and mud over the ground and friction patches on it, in order
    /// (the first region holding a point decides there).
    pub media: Vec<crate::media::MediumRegion>,
}

/// The shape of the ground.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Surface {
    /// The plane `z = 0`.
    #[default]
    Flat,
    /// The plane through the origin rising at `angle` towards `direction`
    /// (from +x): `z = tan(angle)·(x·cos d + y·sin d)`.
    Slope {
        /// Inclination (rad), `0 ≤ angle < 1.2`.
        angle: f64,
        /// Uphill direction in the ground plane (rad from +x).
        direction: f64,
    },
    /// Flat ground, then `count` steps up, each `height` higher and `depth`
    /// long, the first at distance `start` from the origin along `direction`,
    /// then a landing of 2 m at the top; `width` across.
    Steps {
        /// Rise of each step (m).
        height: f64,
        /// Run of each step (m).
        depth: f64,
        /// Number of steps.
        count: usize,
        /// Distance from the origin to the first step (m).
        start: f64,
        /// Climbing direction (rad from +x).
        direction: f64,
        /// Width of the flight (m).
        width: f64,
    },
    /// Heights on a regular grid.
    Heightfield(Heightfield),
}

/// Heights `z` on a grid of `rows × columns` points `cell` apart, row `r`
/// at `y = origin.y + r·cell`, column `c` at `x = origin.x + c·cell`.
#[derive(Clone, Debug, PartialEq)]
pub struct Heightfield {
    /// Points along y.
    pub rows: usize,
    /// Points along x.
    pub columns: usize,
    /// Grid spacing (m).
    pub cell: f64,
    /// The corner point `(x, y)` of row 0, column 0.
    pub origin: [f64; 2],
    /// `rows × columns` heights, row after row.
    pub heights: Vec<f64>,
}

impl Heightfield {
    /// Seeded fractal noise (four octaves of smooth value noise) of about
    /// `amplitude` (m, peak height) and `wavelength` (m, of the coarsest
    /// octave), on a `size` (m) grid of spacing `cell` centred on the origin.
    /// The same seed gives the same ground on every machine.
    pub fn noise(seed: u64, amplitude: f64, wavelength: f64, size: [f64; 2], cell: f64) -> Self {
        let columns = (size[0] / cell).round() as usize + 1;
        let rows = (size[1] / cell).round() as usize + 1;
        let origin = [-((columns - 1) as f64) * cell / 2.0, -((rows - 1) as f64) * cell / 2.0];
        let mut heights = Vec::with_capacity(rows * columns);
        for r in 0..rows {
            for c in 0..columns {
                let (x, y) = (origin[0] + c as f64 * cell, origin[1] + r as f64 * cell);
                let mut h = 0.0;
                let mut weight = 1.0;
                let mut total = 0.0;
                for octave in 0..4u64 {
                    let scale = (1u64 << octave) as f64 / wavelength;
                    h += weight * value_noise(seed.wrapping_add(octave), x * scale, y * scale);
                    total += weight;
                    weight *= 0.5;
                }
                heights.push(amplitude * h / total);
            }
        }
        Self { rows, columns, cell, origin, heights }
    }

    /// The height at grid point `(row, column)`.
    pub fn at(&self, row: usize, column: usize) -> f64 {
        self.heights[row * self.columns + column]
    }

    /// The lowest and highest height.
    pub fn range(&self) -> (f64, f64) {
        self.heights.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| (lo.min(h), hi.max(h)))
    }

    /// The grid's extent `[x0, y0, x1, y1]`.
    pub fn extent(&self) -> [f64; 4] {
        let [x0, y0] = self.origin;
        [x0, y0, x0 + (self.columns - 1) as f64 * self.cell, y0 + (self.rows - 1) as f64 * self.cell]
    }
}

/// Smooth value noise in `[−1, 1]`: hashed lattice values, smoothstep-blended.
fn value_noise(seed: u64, x: f64, y: f64) -> f64 {
    let (xi, yi) = (x.floor(), y.floor());
    let (fx, fy) = (x - xi, y - yi);
    let lattice = |i: f64, j: f64| {
        // SplitMix64's mix of the cell and the seed, to [−1, 1].
        let z = seed
            ^ ((i as i64 as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
            ^ ((j as i64 as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F));
        crate::random::unit(crate::random::mix(z)) * 2.0 - 1.0
    };
    let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (smooth(fx), smooth(fy));
    let bottom = lattice(xi, yi) + sx * (lattice(xi + 1.0, yi) - lattice(xi, yi));
    let top = lattice(xi, yi + 1.0) + sx * (lattice(xi + 1.0, yi + 1.0) - lattice(xi, yi + 1.0));
    bottom + sy * (top - bottom)
}

/// An obstacle standing on `z = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Obstacle {
    /// A box with its base centred at `center`, turned by `yaw` about z.
    Box {
        /// Centre of its base `(x, y)` (m).
        center: [f64; 2],
        /// Length (x), width (y) and height (z) (m).
        size: [f64; 3],
        /// Rotation about z (rad).
        yaw: f64,
        /// Its Coulomb friction; `None`: the terrain's.
        friction: Option<f64>,
    },
    /// A vertical cylinder (a peg) with its base centred at `center`.
    Cylinder {
        /// Centre of its base `(x, y)` (m).
        center: [f64; 2],
        /// Radius (m).
        radius: f64,
        /// Height (m).
        height: f64,
        /// Its Coulomb friction; `None`: the terrain's.
        friction: Option<f64>,
    },
}

impl Terrain {
    /// The height of the ground at `(x, y)`: the surface's, or the top of an
    /// obstacle standing there if that is higher.
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        self.obstacles
            .iter()
            .filter(|o| o.covers(x, y))
            .map(|o| match *o {
                Obstacle::Box { size, .. } => size[2],
                Obstacle::Cylinder { height, .. } => height,
            })
            .fold(self.surface.height_at(x, y), f64::max)
    }
}

impl Obstacle {
    /// Whether `(x, y)` lies within its footprint.
    pub fn covers(&self, x: f64, y: f64) -> bool {
        match *self {
            Obstacle::Box { center: [cx, cy], size: [l, w, _], yaw, .. } => {
                let (s, c) = yaw.sin_cos();
                let (dx, dy) = (x - cx, y - cy);
                (dx * c + dy * s).abs() <= l / 2.0 && (-dx * s + dy * c).abs() <= w / 2.0
            }
            Obstacle::Cylinder { center: [cx, cy], radius, .. } => (x - cx).hypot(y - cy) <= radius,
        }
    }

    /// A `rows × columns` array of pegs `spacing` apart, the first at
    /// `origin`, each `(radius, height)` with `friction`.
    pub fn pegs(
        origin: [f64; 2],
        (rows, columns): (usize, usize),
        spacing: f64,
        (radius, height): (f64, f64),
        friction: Option<f64>,
    ) -> Vec<Obstacle> {
        (0..rows)
            .flat_map(|r| {
                (0..columns).map(move |c| Obstacle::Cylinder {
                    center: [origin[0] + c as f64 * spacing, origin[1] + r as f64 * spacing],
                    radius,
                    height,
                    friction,
                })
            })
            .collect()
    }

    /// Its own friction, if it has one.
    pub fn friction(&self) -> Option<f64> {
        match *self {
            Obstacle::Box { friction, .. } | Obstacle::Cylinder { friction, .. } => friction,
        }
    }
}

impl Surface {
    /// The boxes of a flight of steps: `(base centre (x, y), size (along, across, height), yaw)`.
    pub fn step_boxes(&self) -> Vec<([f64; 2], [f64; 3], f64)> {
        let Surface::Steps { height, depth, count, start, direction, width } = *self else { return vec![] };
        let (sin, cos) = direction.sin_cos();
        (0..=count)
            .map(|k| {
                // Step k spans [start + k·depth, start + (k+1)·depth]; the landing is 2 m.
                let run = if k == count { 2.0 } else { depth };
                let along = start + k as f64 * depth + run / 2.0;
                let rise = height * (k.min(count - 1) + 1) as f64;
                ([along * cos, along * sin], [run, width, rise], direction)
            })
            .collect()
    }

    /// The height of the surface at `(x, y)` (the top of the highest step there).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        match self {
            Surface::Flat => 0.0,
            Surface::Slope { angle, direction } => angle.tan() * (x * direction.cos() + y * direction.sin()),
            Surface::Steps { .. } => self
                .step_boxes()
                .iter()
                .filter(|([cx, cy], [l, w, _], yaw)| {
                    let (s, c) = yaw.sin_cos();
                    let (dx, dy) = (x - cx, y - cy);
                    (dx * c + dy * s).abs() <= l / 2.0 && (-dx * s + dy * c).abs() <= w / 2.0
                })
                .map(|(_, [_, _, h], _)| *h)
                .fold(0.0, f64::max),
            Surface::Heightfield(field) => {
                let [x0, y0, _, _] = field.extent();
                let (u, v) = ((x - x0) / field.cell, (y - y0) / field.cell);
                if !(0.0..=(field.columns - 1) as f64).contains(&u)
                    || !(0.0..=(field.rows - 1) as f64).contains(&v)
                {
                    return 0.0;
                }
                let (c, r) =
                    ((u.floor() as usize).min(field.columns - 2), (v.floor() as usize).min(field.rows - 2));
                let (fu, fv) = (u - c as f64, v - r as f64);
                let bottom = field.at(r, c) + fu * (field.at(r, c + 1) - field.at(r, c));
                let top = field.at(r + 1, c) + fu * (field.at(r + 1, c + 1) - field.at(r + 1, c));
                bottom + fv * (top - bottom)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_seeded_bounded_and_smooth() {
        let a = Heightfield::noise(7, 0.03, 0.5, [2.0, 1.0], 0.05);
        assert_eq!((a.rows, a.columns), (21, 41));
        assert_eq!(a, Heightfield::noise(7, 0.03, 0.5, [2.0, 1.0], 0.05));
        assert_ne!(a, Heightfield::noise(8, 0.03, 0.5, [2.0, 1.0], 0.05));
        let (lo, hi) = a.range();
        assert!(lo >= -0.03 && hi <= 0.03 && hi - lo > 0.01, "{lo} … {hi}");
        // Neighbours differ by far less than the amplitude.
        let step = (0..a.rows)
            .flat_map(|r| (1..a.columns).map(move |c| (r, c)))
            .map(|(r, c)| (a.at(r, c) - a.at(r, c - 1)).abs());
        assert!(step.fold(0.0, f64::max) < 0.012);
        assert_eq!(a.extent(), [-1.0, -0.5, 1.0, 0.5]);
    }

    #[test]
    fn surfaces_give_their_heights() {
        let slope = Surface::Slope { angle: 0.2, direction: std::f64::consts::FRAC_PI_2 };
        assert!((slope.height_at(5.0, 1.0) - 0.2f64.tan()).abs() < 1e-12);
        let steps =
            Surface::Steps { height: 0.02, depth: 0.3, count: 3, start: 1.0, direction: 0.0, width: 2.0 };
        assert_eq!(steps.height_at(0.5, 0.0), 0.0);
        assert_eq!(steps.height_at(1.1, 0.0), 0.02);
        assert_eq!(steps.height_at(1.75, 0.0), 0.06);
        assert_eq!(steps.height_at(3.0, 0.0), 0.06, "the landing");
        assert_eq!(steps.height_at(1.1, 1.5), 0.0, "beside the flight");
        let field = Heightfield {
            rows: 2,
            columns: 3,
            cell: 0.5,
            origin: [0.0, 0.0],
            heights: vec![0.0, 0.1, 0.2, 0.3, 0.4, 0.5],
        };
        let surface = Surface::Heightfield(field);
        assert!((surface.height_at(0.5, 0.5) - 0.4).abs() < 1e-12);
        assert!((surface.height_at(0.25, 0.25) - 0.2).abs() < 1e-12);
        assert_eq!(Obstacle::pegs([1.0, 2.0], (2, 3), 0.5, (0.02, 0.1), None).len(), 6);
    }
}

/// The task across the ground that the terrain metrics measure: progress
/// along `direction` and, if given, the time to cross a goal line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Course {
    /// Direction of progress in the ground plane (rad from +x).
    pub direction: f64,
    /// Distance (m) from the robot's starting centre of mass, along
    /// `direction`, of a goal line perpendicular to it.
    pub goal: Option<f64>,
}

impl Course {
    /// Progress of a displacement `d` (m) along the course: `d · (cos a, sin a)`.
    pub fn progress(&self, displacement: [f64; 2]) -> f64 {
        let (sin, cos) = self.direction.sin_cos();
        displacement[0] * cos + displacement[1] * sin
    }
}
