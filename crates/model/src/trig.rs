//! `sin θ` and `cos θ` together, for the kernel's phases.
//!
//! Every RK4 stage takes one `sin_cos` per interneuron, a fifth of the
//! kernel's work with libm's general routine. Phases are moderate
//! (unwrapped, growing by `2π·f` per second), so this one reduces by `π/2`
//! with Cody–Waite (`π/2` in three parts of 33 bits: `n·p_i` is exact for
//! `|n| < 2²⁰`), evaluates the fdlibm minimax polynomials on `[−π/4, π/4]`
//! (error below one ulp there) and picks the quadrant without branches.
//! Beyond `|θ| ≤ 2²⁰·π/2 ≈ 1.6·10⁶` rad it hands over to [`f64::sin_cos`].
//! Deterministic like everything else: a pure function of its argument,
//! whether [`sin_cos_each`] runs vectorized or not.

use std::f64::consts::FRAC_2_PI;

/// `π/2 = P1 + P2 + P3 + …`, each of 33 significant bits (fdlibm's `pio2_1`, `pio2_2`, `pio2_3`).
const P1: f64 = 1.570_796_326_734_125_6;
const P2: f64 = 6.077_100_506_303_966e-11;
const P3: f64 = 2.022_266_248_711_166_5e-21;
/// Largest `|θ|` reduced here.
const LIMIT: f64 = 1_647_099.0;
/// `1.5·2⁵²`: adding it rounds to the nearest integer, kept in the low mantissa bits.
const ROUND: f64 = 6_755_399_441_055_744.0;

/// fdlibm `__kernel_sin` coefficients.
const S: [f64; 6] = [
    -1.666_666_666_666_663_2e-1,
    8.333_333_333_322_49e-3,
    -1.984_126_982_985_795e-4,
    2.755_731_370_707_007e-6,
    -2.505_076_025_340_686_3e-8,
    1.589_690_995_211_55e-10,
];
/// fdlibm `__kernel_cos` coefficients (as published: each literal is the f64 fdlibm uses).
#[allow(clippy::excessive_precision)]
const C: [f64; 6] = [
    4.166_666_666_666_660_2e-2,
    -1.388_888_888_887_411e-3,
    2.480_158_728_947_673e-5,
    -2.755_731_435_139_066_3e-7,
    2.087_572_321_298_175e-9,
    -1.135_964_755_778_819_5e-11,
];

/// `(sin θ, cos θ)` (see the module docs).
#[inline]
pub fn sin_cos(theta: f64) -> (f64, f64) {
    if theta.abs() <= LIMIT { reduced(theta) } else { theta.sin_cos() }
}

/// `(sin[i], cos[i]) = sin_cos(θ[i])` for every `i`. When every phase is in
/// the reduced range (always, but for runs of days) the loop has no branch
/// and the compiler vectorizes it.
#[inline(always)]
pub fn sin_cos_each(theta: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    let each = theta.iter().zip(sin).zip(cos);
    // A fold without an early exit: it vectorizes (`all` would go one by one).
    if theta.iter().fold(true, |reduced, t| reduced & (t.abs() <= LIMIT)) {
        for ((&t, s), c) in each {
            (*s, *c) = reduced(t);
        }
    } else {
        for ((&t, s), c) in each {
            (*s, *c) = sin_cos(t);
        }
    }
}

/// Cody–Waite reduction by `π/2`, the fdlibm polynomials, the quadrant's
/// signs (selects, no branches).
#[inline(always)]
fn reduced(theta: f64) -> (f64, f64) {
    // n = round(θ·2/π); r = θ − n·π/2 in [−π/4, π/4].
    let shifted = theta * FRAC_2_PI + ROUND;
    let quadrant = shifted.to_bits() & 3;
    let n = shifted - ROUND;
    let r = ((theta - n * P1) - n * P2) - n * P3;
    let z = r * r;
    let sin_r = r + r * z * (S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])))));
    let poly = z * z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
    let half = 0.5 * z;
    let w = 1.0 - half;
    let cos_r = w + (((1.0 - w) - half) + poly);
    // Quadrant q: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
    let odd = quadrant & 1 == 1;
    let (s, c) = (if odd { cos_r } else { sin_r }, if odd { -sin_r } else { cos_r });
    let opposite = quadrant & 2 == 2;
    (if opposite { -s } else { s }, if opposite { -c } else { c })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within two ulps of 1 of libm's, over the range it reduces, at the
    /// quadrant boundaries and beyond it.
    #[test]
    fn matches_libm() {
        let mut worst: f64 = 0.0;
        let mut x = 0.123_456_789_f64;
        let mut check = |theta: f64| {
            let (s, c) = sin_cos(theta);
            let (s0, c0) = theta.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        };
        for k in 0..200_000 {
            // A deterministic spread over ±LIMIT, denser near 0.
            x = (x * 7.31 + 0.377).fract();
            let scale = [1.0, 10.0, 1e3, 1e5, LIMIT][k % 5];
            check((2.0 * x - 1.0) * scale);
        }
        for q in -40..=40 {
            let edge = q as f64 * std::f64::consts::FRAC_PI_4;
            for d in [-1e-12, 0.0, 1e-12] {
                check(edge + d);
            }
        }
        assert!(worst < 4.5e-16, "largest difference from libm: {worst:e}");
        for theta in [2e6, -3.5e7, 1e300] {
            assert_eq!(sin_cos(theta), theta.sin_cos(), "beyond the limit it is libm's");
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }

    /// [`sin_cos_each`] is [`sin_cos`] of each phase, bit for bit, also
    /// when some phase takes libm's path.
    #[test]
    fn each_is_the_scalar_bits() {
        let long: Vec<f64> = (0..37).map(|k| 0.37 * k as f64 - 5.0 + 1e5 * (k % 4) as f64).collect();
        for theta in [long.clone(), [long, vec![2e6, f64::NAN, -0.0, 1e300]].concat()] {
            let (mut sin, mut cos) = (vec![0.0; theta.len()], vec![0.0; theta.len()]);
            sin_cos_each(&theta, &mut sin, &mut cos);
            for (k, &t) in theta.iter().enumerate() {
                let (s0, c0) = sin_cos(t);
                assert_eq!((sin[k].to_bits(), cos[k].to_bits()), (s0.to_bits(), c0.to_bits()), "{t}");
            }
        }
    }
}
