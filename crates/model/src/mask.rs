//! The start-up mask of the joint commands.
//!
//! `u_k(t) = y_k(t)·σ(κ·(t − μ))`, `σ(x) = 1/(1 + e^{−x})`: the outputs of the
//! motoneurons are faded in while the oscillators are still locking.

use crate::dmp::Moving;

/// Logistic function `σ(x) = 1/(1 + e^{−x})`, evaluated without overflow.
#[inline]
pub fn logistic(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// Steepness `κ` (1/s) and midpoint `μ` (s) of the start-up mask.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct StartupMask {
    /// `κ` (1/s), `> 0`.
    pub steepness: f64,
    /// `μ` (s): time since the start of the run at which the mask is ½.
    pub midpoint: f64,
}

impl Default for StartupMask {
    /// The paper's `κ = 10 s⁻¹`, `μ = 1 s`.
    fn default() -> Self {
        Self { steepness: 10.0, midpoint: 1.0 }
    }
}

impl StartupMask {
    /// The mask `m(t) = σ(κ·(t − μ))` at time `t` since the start of the run.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        logistic(self.steepness * (t - self.midpoint))
    }

    /// Its rate `ṁ = κ·σ·(1 − σ)`.
    #[inline]
    pub fn rate(&self, t: f64) -> f64 {
        let s = self.value(t);
        self.steepness * s * (1.0 - s)
    }

    /// `(m, ṁ)` at time `t`, to apply to many outputs with [`masked`].
    #[inline]
    pub fn factors(&self, t: f64) -> (f64, f64) {
        let m = self.value(t);
        (m, self.steepness * m * (1.0 - m))
    }

    /// `(m, ṁ)` with `κ` and `μ` in transition: `m = σ(κ(t − μ))`,
    /// `ṁ = m(1 − m)·(κ̇(t − μ) + κ(1 − μ̇))`.
    #[inline]
    pub fn moving_factors(t: f64, steepness: Moving, midpoint: Moving) -> (f64, f64) {
        let (k, mu) = (steepness.value, midpoint.value);
        let m = logistic(k * (t - mu));
        (m, m * (1.0 - m) * (steepness.rate * (t - mu) + k * (1.0 - midpoint.rate)))
    }

    /// `(m, ṁ)` at time `t` with `κ`, `μ` moving as given (`None`: at rest, the
    /// same bits as [`Self::factors`] when both are).
    #[inline]
    pub fn factors_moving(&self, t: f64, steepness: Option<Moving>, midpoint: Option<Moving>) -> (f64, f64) {
        if steepness.is_none() && midpoint.is_none() {
            return self.factors(t);
        }
        let at_rest = |moving: Option<Moving>, value| moving.unwrap_or(Moving::at_rest(value));
        Self::moving_factors(t, at_rest(steepness, self.steepness), at_rest(midpoint, self.midpoint))
    }

    /// Joint command and its rate at time `t`: see [`masked`].
    #[inline]
    pub fn apply(&self, t: f64, y: f64, y_rate: f64) -> (f64, f64) {
        masked(y, y_rate, self.factors(t))
    }
}

/// Joint command and its rate: `u = y·m`, `u̇ = ẏ·m + y·ṁ`, with
/// `(m, ṁ)` from [`StartupMask::factors`].
#[inline]
pub fn masked(y: f64, y_rate: f64, (m, dm): (f64, f64)) -> (f64, f64) {
    (y * m, y_rate * m + y * dm)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mask_fades_in_around_its_midpoint() {
        let mask = StartupMask::default();
        assert!(mask.value(0.0) < 1e-4);
        assert_eq!(mask.value(1.0), 0.5);
        assert!(mask.value(3.0) > 1.0 - 1e-8);
        assert!(logistic(-800.0) >= 0.0 && logistic(800.0) == 1.0);
    }

    #[test]
    fn rate_matches_finite_difference() {
        let mask = StartupMask::default();
        let h = 1e-6;
        let numeric = (mask.value(1.1 + h) - mask.value(1.1 - h)) / (2.0 * h);
        assert!((numeric - mask.rate(1.1)).abs() < 1e-6);
        let (u, du) = mask.apply(1.1, 2.0, 0.5);
        assert!((u - 2.0 * mask.value(1.1)).abs() < 1e-15);
        assert!((du - (0.5 * mask.value(1.1) + 2.0 * mask.rate(1.1))).abs() < 1e-12);
    }

    #[test]
    fn moving_factors_rate_is_the_derivative_of_the_factor() {
        let kappa = |t: f64| Moving { value: 8.0 + t * t, rate: 2.0 * t, acceleration: 2.0 };
        let mu = |t: f64| Moving { value: 1.0 + 0.3 * t, rate: 0.3, acceleration: 0.0 };
        let m = |t: f64| StartupMask::moving_factors(t, kappa(t), mu(t));
        for t in [0.5, 1.2, 1.6] {
            let h = 1e-6;
            let numeric = (m(t + h).0 - m(t - h).0) / (2.0 * h);
            assert!((numeric - m(t).1).abs() < 1e-6, "at {t}: {numeric} vs {}", m(t).1);
        }
        // At rest it is the fixed mask, bit for bit.
        let mask = StartupMask::default();
        assert_eq!(mask.factors_moving(1.3, None, None), mask.factors(1.3));
    }
}
