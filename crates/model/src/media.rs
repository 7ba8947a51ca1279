//! Media the links move through — water and mud in regions of space — and
//! patches of the ground with a friction of their own. Plain data and the
//! force laws, in SI units, world frame z up, a link's frame as in
//! [`body`](crate::body) (x along the body, y lateral, z up).
//!
//! # The models
//!
//! A link is a box of half-extents `h = (h_x, h_y, h_z)`, volume `V = 8 h_x h_y h_z`,
//! projected areas `A_i = 4 h_j h_k`. The part of it inside a region is found
//! by [`immersion`]: wholly inside one region, all of it; cut only by a
//! region's bottom or top (a surface, a layer), exactly, at any tilt
//! ([`slab_immersion`]); else (a side wall, overlapping regions) the box is
//! cut into 6 × 6 columns along its most vertical axis, each column's centre
//! line clipped to the regions (error falling with the column count squared:
//! within 1 % at 30° in a test). Where regions overlap, the first listed
//! holds the point. With `f = V_in / V` the immersed fraction, `u`, `ω` the link's
//! velocity relative to the medium and angular velocity in its own frame:
//!
//! **Water** ([`Water`]; the inertia-box model of MuJoCo's fluid forces, with
//! a drag coefficient per axis and the buoyancy of the immersed part only):
//!
//! - quadratic drag `F_i = −f·½ ρ C_i A_i u_i |u_i|` and its moment over the
//!   box, `M_i = −f·½ ρ h_i (C_j h_k⁴ + C_k h_j⁴) ω_i |ω_i|` (the face normal
//!   to `e_j` sweeping with lever arm `h_k`);
//! - viscous (Stokes) drag on the box's equivalent sphere, radius
//!   `r = (h_x + h_y + h_z)/3`: `F = −f·6π β r u`, `M = −f·8π β r³ ω`;
//! - buoyancy `ρ g V_in ẑ` at the immersed part's centroid (Archimedes).
//!
//! **Mud** ([`Mud`]; resistive force theory, after Maladen et al., *Science*
//! 325, 2009, and Zhang & Goldman, *Phys. Fluids* 26, 2014: a stress that
//! grows with depth and does not depend on speed), a layer on firm ground:
//! it resists the links' horizontal motion and their turning about the
//! vertical (the vertical is the ground contact's and the sinkage's). With
//! `d̄` the immersed part's mean depth below the region's top, `u` and `ω`
//! the horizontal velocity and the vertical spin in the link's frame, and
//! `û = u / max(|u|, v₀)`,
//!
//! - `F_i = −f·ξ_i A_i d̄ û_i`, and over the box
//!   `M_i = −f·2 d̄ h_i (ξ_j h_k² + ξ_k h_j²) ω_i / max(|ω_i|, v₀/h_max)`,
//!   the force's horizontal part and the moment's vertical part;
//! - sinkage resistance, a pressure `k·depth` on the immersed part (Bekker's
//!   law with exponent 1), `k V_in ẑ` at its centroid.
//!
//!   Speed-independent stress is stiff near rest (its gain `k = f ξ_i A_i d̄ / v₀`
//!   below `v₀`), so each component `−k·u` is taken over the step, linearly
//!   implicitly with its secant gain: `−k·u / (1 + k·dt/m)` (`I_i`, the box's
//!   inertia, for the moments). It cannot reverse a link's motion within a
//!   step and tends to the law as `dt → 0`.
//!
//! **Friction patches** ([`GroundFriction`]): a contact with the ground whose
//! points' centre lies in the region takes the patch's coefficients in place
//! of the ground's, combined with the link's as the ground's are (the
//! smaller acts): along and across the link.

/// Gravitational acceleration (m/s²), as the physics world's.
pub const GRAVITY: f64 = 9.81;

/// Columns per side of a link's box in [`immersion`].
pub const COLUMNS: usize = 6;

/// A region of space and the medium that fills it.
#[derive(Clone, Debug, PartialEq)]
pub struct MediumRegion {
    /// Where.
    pub region: Region,
    /// What.
    pub medium: Medium,
}

/// A part of space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Region {
    /// All of it.
    Everywhere,
    /// The half-space `z ≤ level`.
    Below {
        /// Its top (m).
        level: f64,
    },
    /// The axis-aligned box `min ≤ p ≤ max`.
    Box {
        /// Lowest corner (m).
        min: [f64; 3],
        /// Highest corner (m).
        max: [f64; 3],
    },
}

impl Region {
    /// The region as an axis-aligned box, unbounded sides infinite.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let (lo, hi) = (f64::NEG_INFINITY, f64::INFINITY);
        match *self {
            Region::Everywhere => ([lo; 3], [hi; 3]),
            Region::Below { level } => ([lo; 3], [hi, hi, level]),
            Region::Box { min, max } => (min, max),
        }
    }

    /// Whether `point` is in the region.
    pub fn contains(&self, point: [f64; 3]) -> bool {
        let (lo, hi) = self.bounds();
        (0..3).all(|k| lo[k] <= point[k] && point[k] <= hi[k])
    }
}

impl std::fmt::Display for Region {
    /// `everywhere`, `below z = 0.3 m`, `box (0, 0, -1) … (1, 1, 0.02) m`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let r = crate::readable;
        match self {
            Region::Everywhere => f.write_str("everywhere"),
            Region::Below { level } => write!(f, "below z = {} m", r(*level)),
            Region::Box { min, max } => write!(
                f,
                "box ({}, {}, {}) … ({}, {}, {}) m",
                r(min[0]),
                r(min[1]),
                r(min[2]),
                r(max[0]),
                r(max[1]),
                r(max[2])
            ),
        }
    }
}

/// What fills a region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Medium {
    /// A liquid.
    Water(Water),
    /// A granular or muddy layer.
    Mud(Mud),
    /// The ground's friction within the region.
    Friction(GroundFriction),
}

impl Medium {
    /// The medium's kind as the summary and the recording name it.
    pub fn kind(&self) -> &'static str {
        match self {
            Medium::Water(_) => "water",
            Medium::Mud(_) => "mud",
            Medium::Friction(_) => "friction",
        }
    }

    /// Whether it pushes on the links' volume (water, mud), not on their contacts.
    pub fn is_fluid(&self) -> bool {
        !matches!(self, Medium::Friction(_))
    }
}

/// Water, or any liquid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Water {
    /// `ρ` (kg/m³).
    pub density: f64,
    /// Quadratic drag coefficients `C_x, C_y, C_z` along the link's axes.
    pub drag: [f64; 3],
    /// Dynamic viscosity `β` (Pa·s).
    pub viscosity: f64,
    /// The liquid's uniform velocity (m/s, world frame).
    pub current: [f64; 3],
}

impl Default for Water {
    /// Fresh water at 20 °C, at rest; drag coefficients 1 (MuJoCo's inertia-box model).
    fn default() -> Self {
        Self { density: 1000.0, drag: [1.0; 3], viscosity: 0.001, current: [0.0; 3] }
    }
}

/// Mud or sand: resistive force theory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mud {
    /// `ξ_x, ξ_y, ξ_z`: stress per metre of depth for motion along each link axis (N/m³).
    pub resistance: [f64; 3],
    /// `k`: sinkage modulus, pressure per metre of depth (N/m³).
    pub sinkage: f64,
    /// `v₀`: below this speed the stress grows linearly from zero (m/s).
    pub creep_speed: f64,
}

impl Default for Mud {
    /// A soft mud: ξ = (1, 3, 3)·10⁴ N/m³ (three times the stress across the link as along
    /// it, as granular media resist a plate's broadside more than its edge), k = 10⁴ N/m³,
    /// v₀ = 2 cm/s.
    fn default() -> Self {
        Self { resistance: [1.0e4, 3.0e4, 3.0e4], sinkage: 1.0e4, creep_speed: 0.02 }
    }
}

/// Coulomb coefficients of a friction patch, along and across a link's axis
/// (equal: isotropic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundFriction {
    /// Along the link.
    pub along: f64,
    /// Across the link.
    pub across: f64,
}

/// The first friction patch containing `point`, if any.
pub fn ground_friction_at(media: &[MediumRegion], point: [f64; 3]) -> Option<GroundFriction> {
    media.iter().find_map(|m| match m.medium {
        Medium::Friction(f) if m.region.contains(point) => Some(f),
        _ => None,
    })
}

/// A link as the media see it: its box, mass, pose and velocity (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkBody {
    /// Half-extents along its x, y, z (m).
    pub half: [f64; 3],
    /// kg.
    pub mass: f64,
    /// Centre (m).
    pub position: [f64; 3],
    /// Unit quaternion `[x, y, z, w]` from the link's frame to the world.
    pub rotation: [f64; 4],
    /// Of the centre (m/s).
    pub velocity: [f64; 3],
    /// rad/s.
    pub angular_velocity: [f64; 3],
}

impl LinkBody {
    /// Its volume (m³).
    pub fn volume(&self) -> f64 {
        8.0 * self.half[0] * self.half[1] * self.half[2]
    }

    /// Its axis `k` in the world.
    pub fn axis(&self, k: usize) -> [f64; 3] {
        self.axes()[k]
    }

    /// Its three axes in the world: the columns of its rotation matrix.
    pub fn axes(&self) -> [[f64; 3]; 3] {
        let [x, y, z, w] = self.rotation;
        [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)],
            [2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)],
            [2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)],
        ]
    }
}

/// The part of a link inside one region.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Immersion {
    /// Volume inside (m³).
    pub volume: f64,
    /// Its centroid (m, world).
    pub centroid: [f64; 3],
    /// Its mean depth below the region's top (m; 0 for an unbounded top).
    pub depth: f64,
}

/// A force at a link's centre and a moment (world frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// N.
    pub force: [f64; 3],
    /// N·m.
    pub torque: [f64; 3],
}

impl Wrench {
    /// Its power on a link moving at `velocity`, `angular_velocity`: `F·v + M·ω` (W).
    pub fn power(&self, velocity: [f64; 3], angular_velocity: [f64; 3]) -> f64 {
        dot(self.force, velocity) + dot(self.torque, angular_velocity)
    }

    fn add(&mut self, other: Wrench) {
        for k in 0..3 {
            self.force[k] += other.force[k];
            self.torque[k] += other.torque[k];
        }
    }
}

/// The part of `link` between the heights `bottom` and `top` (either may be
/// infinite), exactly: in the link's frame the height is
/// `z = c_z + Σ w_i x_i` (`w_i = e_i·ẑ`), so with `y_i = w_i x_i` uniform on
/// `[−a_i, a_i]`, `a_i = |w_i| h_i`, the immersed fraction is the distribution
/// function of a sum of uniforms, `P(Σy ≤ s) = Φ_k(s) / Π 2a_i` with the
/// truncated powers `Φ_n(s) = Σ_ε (Πε_i)(s + Σ ε_i a_i)₊ⁿ / n!` over the `k`
/// axes with `a_i > 0`, and each axis' first moment
/// `E[y_j; Σy ≤ s] = (Φ'_{k+1}(s+a_j) − Φ'_{k+1}(s−a_j) − a_j(Φ'_k(s+a_j) + Φ'_k(s−a_j))) / Π 2a_i`
/// (`Φ'` over the other axes: the rest's distribution `Φ'_{k−1}` times `y_j`,
/// integrated by parts). Axes within 10⁻⁷ of the
/// level (`a_i` below 10⁻⁷ of the box) count as level.
pub fn slab_immersion(link: &LinkBody, bottom: f64, top: f64) -> Immersion {
    let axes = link.axes();
    let w: [f64; 3] = std::array::from_fn(|i| axes[i][2]);
    let largest = link.half.iter().copied().fold(0.0, f64::max);
    let a: [f64; 3] = std::array::from_fn(|i| {
        let a = (w[i] * link.half[i]).abs();
        if a < 1e-7 * largest { 0.0 } else { a }
    });
    let width: f64 = (0..3).filter(|&i| a[i] > 0.0).map(|i| 2.0 * a[i]).product();
    // `(Φ_n(s), Φ_{n+1}(s))` over the axes with `a_i > 0` but `skip`.
    let phi = |n: i32, s: f64, skip: usize| -> (f64, f64) {
        const FACTORIAL: [f64; 6] = [1.0, 1.0, 2.0, 6.0, 24.0, 120.0];
        let mut counted = [0.0; 3];
        let mut m = 0;
        for (i, &a) in a.iter().enumerate() {
            if a > 0.0 && i != skip {
                counted[m] = a;
                m += 1;
            }
        }
        let (mut low, mut high) = (0.0, 0.0);
        for signs in 0..1usize << m {
            let (mut shift, mut sign) = (0.0, 1.0);
            for (bit, &a) in counted[..m].iter().enumerate() {
                if signs >> bit & 1 == 1 {
                    shift -= a;
                    sign = -sign;
                } else {
                    shift += a;
                }
            }
            let t = s + shift;
            if t > 0.0 {
                let power = t.powi(n);
                low += sign * power;
                high += sign * power * t;
            }
        }
        (low / FACTORIAL[n as usize], high / FACTORIAL[n as usize + 1])
    };
    let k = a.iter().filter(|&&a| a > 0.0).count() as i32;
    // Fraction below height `z`, and each axis' moment `E[x_j; below]`.
    let below = |z: f64| -> (f64, [f64; 3]) {
        if z == f64::INFINITY {
            return (1.0, [0.0; 3]);
        }
        if z == f64::NEG_INFINITY {
            return (0.0, [0.0; 3]);
        }
        let s = z - link.position[2];
        let reach: f64 = a.iter().sum();
        if s <= -reach {
            return (0.0, [0.0; 3]);
        }
        if s >= reach {
            return (1.0, [0.0; 3]);
        }
        let fraction = phi(k, s, usize::MAX).0 / width;
        let moment = std::array::from_fn(|j| {
            if a[j] == 0.0 {
                return 0.0;
            }
            let (up, down) = (s + a[j], s - a[j]);
            let ((low_up, high_up), (low_down, high_down)) = (phi(k, up, j), phi(k, down, j));
            let m = high_up - high_down - a[j] * (low_up + low_down);
            m / width / w[j]
        });
        (fraction, moment)
    };
    let ((f1, m1), (f0, m0)) = (below(top), below(bottom));
    let fraction = (f1 - f0).clamp(0.0, 1.0);
    if fraction <= 0.0 {
        return Immersion::default();
    }
    let local: [f64; 3] = std::array::from_fn(|j| (m1[j] - m0[j]) / fraction);
    let offset: [f64; 3] = std::array::from_fn(|c| (0..3).map(|j| local[j] * axes[j][c]).sum());
    let centroid: [f64; 3] = std::array::from_fn(|c| link.position[c] + offset[c]);
    let depth = if top.is_finite() { (top - centroid[2]).max(0.0) } else { 0.0 };
    Immersion { volume: fraction * link.volume(), centroid, depth }
}

/// Buffers [`immersion`] reuses from one link to the next (no allocation per
/// link once they have grown).
#[derive(Clone, Debug, Default)]
pub struct ImmersionScratch {
    touched: Vec<usize>,
    bounds: Vec<([f64; 3], [f64; 3])>,
    claimed: Vec<(f64, f64)>,
    pieces: Vec<(f64, f64)>,
    split: Vec<(f64, f64)>,
    sums: Vec<[f64; 5]>,
}

/// The part of `link` inside each fluid region of `media` (the first listed
/// holds an overlap; friction patches are skipped and get none): `out[r]`
/// for `media[r]`, `out` as long as `media`.
pub fn immersion(
    media: &[MediumRegion],
    link: &LinkBody,
    out: &mut [Immersion],
    scratch: &mut ImmersionScratch,
) {
    out.fill(Immersion::default());
    let radius = link.half.iter().map(|h| h * h).sum::<f64>().sqrt();
    let reach = |r: &Region| {
        let (lo, hi) = r.bounds();
        (0..3).all(|k| link.position[k] + radius >= lo[k] && link.position[k] - radius <= hi[k])
    };
    let touched = &mut scratch.touched;
    touched.clear();
    touched.extend((0..media.len()).filter(|&r| media[r].medium.is_fluid() && reach(&media[r].region)));
    if touched.is_empty() {
        return;
    }
    let inside = |r: &Region| {
        let (lo, hi) = r.bounds();
        (0..3).all(|k| link.position[k] - radius >= lo[k] && link.position[k] + radius <= hi[k])
    };
    if let [r] = touched[..]
        && inside(&media[r].region)
    {
        let top = media[r].region.bounds().1[2];
        let depth = if top.is_finite() { top - link.position[2] } else { 0.0 };
        out[r] = Immersion { volume: link.volume(), centroid: link.position, depth };
        return;
    }
    // One region that only its bottom or top can cut: the exact slab.
    if let [r] = touched[..] {
        let (lo, hi) = media[r].region.bounds();
        let within = |c: usize| link.position[c] - radius >= lo[c] && link.position[c] + radius <= hi[c];
        if within(0) && within(1) {
            out[r] = slab_immersion(link, lo[2], hi[2]);
            return;
        }
    }
    // Columns along the most vertical axis `k`, across `a` and `b`.
    let axes = link.axes();
    let k = (0..3).max_by(|&i, &j| axes[i][2].abs().total_cmp(&axes[j][2].abs())).unwrap_or(2);
    let (a, b) = ((k + 1) % 3, (k + 2) % 3);
    let (hk, ha, hb) = (link.half[k], link.half[a], link.half[b]);
    let area = 4.0 * ha * hb / (COLUMNS * COLUMNS) as f64;
    let inverse = axes[k].map(|d| if d.abs() < 1e-12 { f64::INFINITY } else { 1.0 / d });
    // Per region, the sides that can cut this link (the others it lies within).
    scratch.bounds.clear();
    for &r in touched.iter() {
        let (mut lo, mut hi) = media[r].region.bounds();
        for c in 0..3 {
            if link.position[c] - radius >= lo[c] && link.position[c] + radius <= hi[c] {
                (lo[c], hi[c]) = (f64::NEG_INFINITY, f64::INFINITY);
            }
        }
        scratch.bounds.push((lo, hi));
    }
    let sums = &mut scratch.sums; // volume, centroid·volume, depth·volume
    sums.clear();
    sums.resize(media.len(), [0.0; 5]);
    for i in 0..COLUMNS {
        for j in 0..COLUMNS {
            let ua = ha * (-1.0 + (2 * i + 1) as f64 / COLUMNS as f64);
            let ub = hb * (-1.0 + (2 * j + 1) as f64 / COLUMNS as f64);
            let base: [f64; 3] =
                std::array::from_fn(|c| link.position[c] + ua * axes[a][c] + ub * axes[b][c]);
            let column = Column { base, axis: axes[k], area };
            scratch.claimed.clear();
            for (n, &r) in touched.iter().enumerate() {
                let Some((t0, t1)) = clip(base, inverse, scratch.bounds[n], hk) else { continue };
                let top = media[r].region.bounds().1[2];
                if scratch.claimed.is_empty() {
                    column.add((t0, t1), top, &mut sums[r]);
                } else {
                    unclaimed((t0, t1), &scratch.claimed, &mut scratch.pieces, &mut scratch.split);
                    for &piece in &scratch.pieces {
                        column.add(piece, top, &mut sums[r]);
                    }
                }
                scratch.claimed.push((t0, t1));
            }
        }
    }
    for (r, s) in sums.iter().enumerate() {
        if s[0] > 0.0 {
            out[r] = Immersion {
                volume: s[0],
                centroid: [s[1] / s[0], s[2] / s[0], s[3] / s[0]],
                depth: s[4] / s[0],
            };
        }
    }
}

/// One column of a link's box: the line `base + t·axis`, its cross-section `area`.
struct Column {
    base: [f64; 3],
    axis: [f64; 3],
    area: f64,
}

impl Column {
    /// Add the piece `[s0, s1]` of the column, in a region whose top is at
    /// `top`, to `sums` (volume, centroid·volume, depth·volume).
    fn add(&self, (s0, s1): (f64, f64), top: f64, sums: &mut [f64; 5]) {
        let t = 0.5 * (s0 + s1);
        let mid: [f64; 3] = std::array::from_fn(|c| self.base[c] + t * self.axis[c]);
        let volume = (s1 - s0) * self.area;
        let depth = if top.is_finite() { (top - mid[2]).max(0.0) } else { 0.0 };
        sums[0] += volume;
        for c in 0..3 {
            sums[1 + c] += volume * mid[c];
        }
        sums[4] += volume * depth;
    }
}

/// The parameter interval `[t0, t1] ⊂ [−h, h]` of the line `base + t·dir`
/// inside the box `[lo, hi]` (slab clipping; `inverse` is `1/dir` per axis,
/// infinite where `dir` has no component; unbounded sides cost nothing), if
/// not empty.
fn clip(base: [f64; 3], inverse: [f64; 3], (lo, hi): ([f64; 3], [f64; 3]), h: f64) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (-h, h);
    for c in 0..3 {
        if lo[c] == f64::NEG_INFINITY && hi[c] == f64::INFINITY {
            continue;
        }
        if inverse[c].is_infinite() {
            if base[c] < lo[c] || base[c] > hi[c] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[c] - base[c]) * inverse[c], (hi[c] - base[c]) * inverse[c]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t1 > t0).then_some((t0, t1))
}

/// The pieces of `interval` outside every interval of `claimed`, into
/// `pieces` (`split` a second buffer).
fn unclaimed(
    (t0, t1): (f64, f64),
    claimed: &[(f64, f64)],
    pieces: &mut Vec<(f64, f64)>,
    split: &mut Vec<(f64, f64)>,
) {
    pieces.clear();
    pieces.push((t0, t1));
    for &(c0, c1) in claimed {
        split.clear();
        for &(p0, p1) in pieces.iter() {
            split.extend([(p0, p1.min(c0)), (p0.max(c1), p1)].into_iter().filter(|(a, b)| b > a));
        }
        std::mem::swap(pieces, split);
    }
}

/// The wrench of `medium` on `link` given its [`Immersion`] in the medium's
/// region (the laws of the [module docs](self)); zero for a friction patch
/// or a link outside. `dt` (s) caps the mud's stress.
pub fn medium_wrench(medium: &Medium, link: &LinkBody, part: &Immersion, dt: f64) -> Wrench {
    if part.volume <= 0.0 {
        return Wrench::default();
    }
    let f = part.volume / link.volume();
    let h = link.half;
    let area = [4.0 * h[1] * h[2], 4.0 * h[0] * h[2], 4.0 * h[0] * h[1]];
    let axes = link.axes();
    let local = |v: [f64; 3]| [dot(v, axes[0]), dot(v, axes[1]), dot(v, axes[2])];
    let world = |v: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|c| v[0] * axes[0][c] + v[1] * axes[1][c] + v[2] * axes[2][c])
    };
    let w = local(link.angular_velocity);
    let (lift, pressure) = match medium {
        Medium::Water(water) => {
            let u = local(sub(link.velocity, water.current));
            let rho = water.density;
            let r = (h[0] + h[1] + h[2]) / 3.0;
            let stokes = 6.0 * std::f64::consts::PI * water.viscosity * r;
            let spin = 8.0 * std::f64::consts::PI * water.viscosity * r * r * r;
            let force = std::array::from_fn(|i| {
                -f * (0.5 * rho * water.drag[i] * area[i] * u[i] * u[i].abs() + stokes * u[i])
            });
            let torque = std::array::from_fn(|i| {
                let (j, k) = ((i + 1) % 3, (i + 2) % 3);
                let sweep = 0.5 * rho * h[i] * (water.drag[j] * h[k].powi(4) + water.drag[k] * h[j].powi(4));
                -f * (sweep * w[i] * w[i].abs() + spin * w[i])
            });
            (Wrench { force: world(force), torque: world(torque) }, rho * GRAVITY)
        }
        Medium::Mud(mud) => {
            // Horizontal motion only: the vertical is the ground's and the sinkage's.
            let up = [0.0, 0.0, 1.0];
            let horizontal = |v: [f64; 3]| [v[0], v[1], 0.0];
            let u = local(horizontal(link.velocity));
            let w = local(up.map(|c| c * link.angular_velocity[2]));
            let speed = norm(u).max(mud.creep_speed);
            let turn = mud.creep_speed / h.iter().copied().fold(0.0, f64::max);
            let inertia: [f64; 3] = std::array::from_fn(|i| {
                let (j, k) = ((i + 1) % 3, (i + 2) % 3);
                link.mass * (h[j] * h[j] + h[k] * h[k]) / 3.0
            });
            // `−k·x` with the secant gain `k`, taken over the step: `−k·x / (1 + k·dt/m)`.
            let implicit = |gain: f64, x: f64, mass: f64| -gain * x / (1.0 + gain * dt / mass);
            let force = std::array::from_fn(|i| {
                let gain = f * mud.resistance[i] * area[i] * part.depth / speed;
                implicit(gain, u[i], link.mass)
            });
            let torque = std::array::from_fn(|i| {
                let (j, k) = ((i + 1) % 3, (i + 2) % 3);
                let arm = 2.0
                    * part.depth
                    * h[i]
                    * (mud.resistance[j] * h[k] * h[k] + mud.resistance[k] * h[j] * h[j]);
                implicit(f * arm / w[i].abs().max(turn), w[i], inertia[i])
            });
            let torque = world(torque)[2];
            (Wrench { force: horizontal(world(force)), torque: [0.0, 0.0, torque] }, mud.sinkage)
        }
        Medium::Friction(_) => return Wrench::default(),
    };
    // Buoyancy or sinkage resistance at the immersed centroid.
    let up = pressure * part.volume;
    let arm = sub(part.centroid, link.position);
    let mut wrench = lift;
    wrench.add(Wrench { force: [0.0, 0.0, up], torque: cross(arm, [0.0, 0.0, up]) });
    wrench
}

/// Every fluid medium's wrench on `link`: `out[r]` for `media[r]`
/// (`immersions` a buffer as long as `media`, which gets each region's [`Immersion`]).
pub fn media_wrenches(
    media: &[MediumRegion],
    link: &LinkBody,
    dt: f64,
    immersions: &mut [Immersion],
    scratch: &mut ImmersionScratch,
    out: &mut [Wrench],
) {
    immersion(media, link, immersions, scratch);
    for ((m, part), wrench) in media.iter().zip(immersions.iter()).zip(out.iter_mut()) {
        *wrench = medium_wrench(&m.medium, link, part, dt);
    }
}

/// `q·v·q⁻¹` for a unit quaternion `[x, y, z, w]`.
pub fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let (u, w) = ([q[0], q[1], q[2]], q[3]);
    let t = cross(u, v).map(|c| 2.0 * c);
    let ut = cross(u, t);
    std::array::from_fn(|c| v[c] + w * t[c] + ut[c])
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(position: [f64; 3], rotation: [f64; 4]) -> LinkBody {
        LinkBody {
            half: [0.035, 0.025, 0.025],
            mass: 0.15,
            position,
            rotation,
            velocity: [0.0; 3],
            angular_velocity: [0.0; 3],
        }
    }

    fn water(region: Region) -> MediumRegion {
        MediumRegion { region, medium: Medium::Water(Water::default()) }
    }

    #[test]
    fn a_level_box_half_under_the_surface_is_half_immersed_exactly() {
        let media = [water(Region::Below { level: 0.0 })];
        let l = link([0.3, -0.2, 0.0], [0.0, 0.0, 0.0, 1.0]);
        let mut out = [Immersion::default()];
        immersion(&media, &l, &mut out, &mut ImmersionScratch::default());
        assert!((out[0].volume - l.volume() / 2.0).abs() < 1e-15);
        assert!((out[0].centroid[2] + 0.0125).abs() < 1e-12, "{:?}", out[0].centroid);
        assert!((out[0].depth - 0.0125).abs() < 1e-12);
    }

    #[test]
    fn a_tilted_box_is_measured_to_a_fraction_of_a_percent() {
        // 30° about y: the most vertical axis is z; the surface through the centre halves it.
        let (s, c) = (0.25f64.sin(), 0.25f64.cos());
        let l = link([0.0, 0.0, 0.0], [0.0, s, 0.0, c]);
        let media = [water(Region::Below { level: 0.0 })];
        let mut out = [Immersion::default()];
        immersion(&media, &l, &mut out, &mut ImmersionScratch::default());
        assert!((out[0].volume / l.volume() - 0.5).abs() < 1e-12, "symmetric: exact");
        immersion(
            &media,
            &LinkBody { position: [0.0, 0.0, 0.01], ..l },
            &mut out,
            &mut ImmersionScratch::default(),
        );
        // Exact immersed volume of the tilted box 1 cm above the surface, by fine columns.
        let fine = fine_volume(&LinkBody { position: [0.0, 0.0, 0.01], ..l }, 0.0);
        assert!((out[0].volume - fine).abs() / fine < 0.01, "{} vs {fine}", out[0].volume);
    }

    fn fine_volume(l: &LinkBody, level: f64) -> f64 {
        let n = 100;
        let mut v = 0.0;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let p = [i, j, k].map(|q| -1.0 + (2 * q + 1) as f64 / n as f64);
                    let local = [p[0] * l.half[0], p[1] * l.half[1], p[2] * l.half[2]];
                    let w = rotate(l.rotation, local);
                    if l.position[2] + w[2] <= level {
                        v += 1.0;
                    }
                }
            }
        }
        v / (n * n * n) as f64 * l.volume()
    }

    #[test]
    fn the_exact_slab_matches_fine_voxels_at_any_tilt() {
        for (angle, z, axis) in
            [(0.5f64, 0.01, 1), (0.9, -0.02, 0), (0.3, 0.0, 2), (1e-9, 0.005, 1), (0.7, 0.03, 1)]
        {
            let (s, c) = ((angle / 2.0).sin(), (angle / 2.0).cos());
            let mut q = [0.0, 0.0, 0.0, c];
            q[axis] = s;
            let l = link([0.0, 0.0, z], q);
            let exact = slab_immersion(&l, f64::NEG_INFINITY, 0.0);
            let (volume, centroid) = fine_part(&l, 0.0);
            assert!(
                (exact.volume - volume).abs() < 2e-3 * l.volume(),
                "{angle} {z}: {} vs {volume}",
                exact.volume
            );
            for k in 0..3 {
                assert!(
                    (exact.centroid[k] - centroid[k]).abs() < 2e-4,
                    "{angle} {z}: {:?} vs {centroid:?}",
                    exact.centroid
                );
            }
        }
        // Turned about every axis at once.
        let mut rng = crate::random::SplitMix64(7);
        for _ in 0..6 {
            let q =
                [rng.next_unit() - 0.5, rng.next_unit() - 0.5, rng.next_unit() - 0.5, rng.next_unit() - 0.5];
            let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
            let l = link([0.1, -0.2, 0.03 * (rng.next_unit() - 0.5)], q.map(|c| c / n));
            let exact = slab_immersion(&l, f64::NEG_INFINITY, 0.0);
            let (volume, centroid) = fine_part(&l, 0.0);
            assert!((exact.volume - volume).abs() < 2e-3 * l.volume(), "{q:?}: {} vs {volume}", exact.volume);
            for k in 0..3 {
                assert!(
                    (exact.centroid[k] - centroid[k]).abs() < 2e-4,
                    "{q:?}: {:?} vs {centroid:?}",
                    exact.centroid
                );
            }
        }
        // A slab: what lies below the top minus what lies below the bottom.
        let l = link([0.0, 0.0, 0.0], [0.0, 0.3f64.sin(), 0.0, 0.3f64.cos()]);
        let slab = slab_immersion(&l, -0.01, 0.02).volume;
        let difference = slab_immersion(&l, f64::NEG_INFINITY, 0.02).volume
            - slab_immersion(&l, f64::NEG_INFINITY, -0.01).volume;
        assert!((slab - difference).abs() < 1e-15);
    }

    /// The volume of `l` below `level` and its centroid, by 100³ voxels.
    fn fine_part(l: &LinkBody, level: f64) -> (f64, [f64; 3]) {
        let n = 100;
        let (mut count, mut sum) = (0.0, [0.0; 3]);
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let p = [i, j, k].map(|q| -1.0 + (2 * q + 1) as f64 / n as f64);
                    let w = rotate(l.rotation, [p[0] * l.half[0], p[1] * l.half[1], p[2] * l.half[2]]);
                    if l.position[2] + w[2] <= level {
                        count += 1.0;
                        for c in 0..3 {
                            sum[c] += l.position[c] + w[c];
                        }
                    }
                }
            }
        }
        (count / (n * n * n) as f64 * l.volume(), sum.map(|s| s / count))
    }

    #[test]
    fn the_first_region_holds_an_overlap() {
        let pool = Region::Box { min: [-1.0, -1.0, -1.0], max: [1.0, 1.0, 0.0] };
        let media = [water(pool), water(Region::Below { level: 0.0 })];
        let mut out = [Immersion::default(); 2];
        immersion(
            &media,
            &link([0.0, 0.0, -0.5], [0.0, 0.0, 0.0, 1.0]),
            &mut out,
            &mut ImmersionScratch::default(),
        );
        assert!(out[0].volume > 0.0 && out[1].volume == 0.0, "{out:?}");
        // Straddling the pool's wall at x = 1: half in each.
        immersion(
            &media,
            &link([1.0, 0.0, -0.5], [0.0, 0.0, 0.0, 1.0]),
            &mut out,
            &mut ImmersionScratch::default(),
        );
        assert!((out[0].volume - out[1].volume).abs() < 1e-15, "{out:?}");
    }

    #[test]
    fn quadratic_drag_opposes_the_motion_along_each_axis() {
        let mut l = link([0.0, 0.0, -1.0], [0.0, 0.0, 0.0, 1.0]);
        l.velocity = [0.2, 0.0, 0.0];
        let media = [water(Region::Below { level: 0.0 })];
        let (mut parts, mut out) = ([Immersion::default()], [Wrench::default()]);
        media_wrenches(&media, &l, 1e-3, &mut parts, &mut ImmersionScratch::default(), &mut out);
        let stokes = 6.0 * std::f64::consts::PI * 1e-3 * (0.085 / 3.0) * 0.2;
        let expected = -(0.5 * 1000.0 * 1.0 * (4.0 * 0.025 * 0.025) * 0.04 + stokes);
        assert!((out[0].force[0] - expected).abs() < 1e-12, "{:?}", out[0]);
        assert!((out[0].force[2] - 1000.0 * GRAVITY * l.volume()).abs() < 1e-9, "buoyancy");
    }

    #[test]
    fn mud_cannot_reverse_a_step() {
        let mut l = link([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]);
        l.velocity = [1e-4, 0.0, 0.0];
        let media = [MediumRegion {
            region: Region::Box { min: [-1.0; 3], max: [1.0, 1.0, 0.02] },
            medium: Medium::Mud(Mud::default()),
        }];
        let (mut parts, mut out) = ([Immersion::default()], [Wrench::default()]);
        media_wrenches(&media, &l, 1.0 / 240.0, &mut parts, &mut ImmersionScratch::default(), &mut out);
        let dv = out[0].force[0] * (1.0 / 240.0) / l.mass;
        assert!(dv < 0.0 && dv > -1e-4, "the step's velocity change {dv} m/s of 1e-4");
    }
}
