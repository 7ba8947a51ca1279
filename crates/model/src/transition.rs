//! Smooth parameter transitions (DESIGN §1.6).
//!
//! A parameter moves from `p0` to `p1` starting at `t1` over a duration `D`:
//!
//! - `Sigmoid` (the paper's): `p(t) = p0 + (p1 − p0)·σ(a·(t − t1 − ε))`, midpoint
//!   `ε = D/2`, steepness `a` (default `12/D`);
//!   `ṗ = (p1 − p0)·a·σ(1 − σ)`, `p̈ = (p1 − p0)·a²·σ(1 − σ)(1 − 2σ)`.
//! - `Smootherstep`: `s = clamp((t − t1)/D, 0, 1)`,
//!   `p = p0 + (p1 − p0)(6s⁵ − 15s⁴ + 10s³)` — C² at both ends.
//! - `Step`: `p = p1` for `t ≥ t1` (for comparison only).
//!
//! The sigmoid never reaches its end values; it is evaluated only inside its
//! *window* `|a·(t − t1 − ε)| ≤ 36`, where it differs from `p0`, `p1` by more
//! than `e^{−36} ≈ 2·10⁻¹⁶` of the step: outside, the end values hold exactly,
//! so entering and leaving the window is smooth to machine precision.

use crate::dmp::Moving;
use crate::mask::logistic;

/// Half-width of the sigmoid window, in units of the sigmoid argument.
const SIGMOID_WINDOW: f64 = 36.0;

/// The shape of a transition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TransitionShape {
    /// `σ(a·(t − t1 − D/2))`; `steepness` is `a` (1/s), default `12/D`.
    Sigmoid {
        /// `a` (1/s); `None` means `12/D`.
        steepness: Option<f64>,
    },
    /// `6s⁵ − 15s⁴ + 10s³` over `[t1, t1 + D]`.
    Smootherstep,
    /// A jump at `t1` (the duration is ignored).
    Step,
}

impl Default for TransitionShape {
    fn default() -> Self {
        TransitionShape::Sigmoid { steepness: None }
    }
}

/// A scheduled move of one parameter to `to`, whose starting value is only
/// known when it begins (see [`Transition::from_value`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// Shape of the move.
    pub shape: TransitionShape,
    /// `t1` (s).
    pub start: f64,
    /// `D` (s), `> 0`.
    pub duration: f64,
    /// `p1`.
    pub to: f64,
}

impl Transition {
    /// Sigmoid steepness `a`.
    fn steepness(&self) -> f64 {
        match self.shape {
            TransitionShape::Sigmoid { steepness } => steepness.unwrap_or(12.0 / self.duration),
            _ => 0.0,
        }
    }

    /// First instant at which the parameter leaves `p0`.
    pub fn begins(&self) -> f64 {
        match self.shape {
            TransitionShape::Sigmoid { .. } => {
                self.start + 0.5 * self.duration - SIGMOID_WINDOW / self.steepness()
            }
            TransitionShape::Smootherstep | TransitionShape::Step => self.start,
        }
    }

    /// Instant from which the parameter equals `p1` exactly.
    pub fn ends(&self) -> f64 {
        match self.shape {
            TransitionShape::Sigmoid { .. } => {
                self.start + 0.5 * self.duration + SIGMOID_WINDOW / self.steepness()
            }
            TransitionShape::Smootherstep => self.start + self.duration,
            TransitionShape::Step => self.start,
        }
    }

    /// Whether a step from `t` to `t + dt` must drive this transition: its
    /// curve leaves `p0` before the step ends.
    pub fn is_due(&self, t: f64, dt: f64) -> bool {
        self.begins() < t + dt
    }

    /// Whether the parameter sits at `p1` for good from time `t` on.
    pub fn is_over(&self, t: f64) -> bool {
        t >= self.ends()
    }

    /// The full curve, once the starting value `p0` is known.
    pub fn from_value(&self, from: f64) -> TransitionCurve {
        TransitionCurve { transition: *self, from, steepness: self.steepness() }
    }
}

/// A transition with its starting value: `p(t)`, `ṗ(t)`, `p̈(t)` for any `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransitionCurve {
    /// The schedule.
    pub transition: Transition,
    /// `p0`.
    pub from: f64,
    steepness: f64,
}

impl TransitionCurve {
    /// `(p, ṗ, p̈)` at time `t` (see the module docs for each shape).
    pub fn at(&self, t: f64) -> Moving {
        let tr = &self.transition;
        let (p0, p1) = (self.from, tr.to);
        if t < tr.begins() {
            return Moving::at_rest(p0);
        }
        if t >= tr.ends() {
            return Moving::at_rest(p1);
        }
        let jump = p1 - p0;
        match tr.shape {
            TransitionShape::Sigmoid { .. } => {
                let a = self.steepness;
                let s = logistic(a * (t - tr.start - 0.5 * tr.duration));
                let ds = s * (1.0 - s);
                Moving {
                    value: p0 + jump * s,
                    rate: jump * a * ds,
                    acceleration: jump * a * a * ds * (1.0 - 2.0 * s),
                }
            }
            TransitionShape::Smootherstep => {
                let d = tr.duration;
                let s = (t - tr.start) / d;
                let s2 = s * s;
                Moving {
                    value: p0 + jump * s2 * s * (10.0 + s * (6.0 * s - 15.0)),
                    rate: jump * 30.0 * s2 * (s - 1.0) * (s - 1.0) / d,
                    acceleration: jump * 60.0 * s * (s - 1.0) * (2.0 * s - 1.0) / (d * d),
                }
            }
            // `begins() == ends()`: unreachable in practice, but well defined.
            TransitionShape::Step => Moving::at_rest(p1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(curve: &TransitionCurve, t: f64) {
        let h = 1e-5;
        let m = curve.at(t);
        let dv = (curve.at(t + h).value - curve.at(t - h).value) / (2.0 * h);
        let da = (curve.at(t + h).rate - curve.at(t - h).rate) / (2.0 * h);
        assert!((dv - m.rate).abs() < 1e-6 * (1.0 + m.rate.abs()), "rate at {t}: {dv} vs {}", m.rate);
        assert!(
            (da - m.acceleration).abs() < 1e-5 * (1.0 + m.acceleration.abs()),
            "acceleration at {t}: {da} vs {}",
            m.acceleration
        );
    }

    #[test]
    fn sigmoid_is_the_papers_and_smooth() {
        let tr = Transition { shape: TransitionShape::default(), start: 8.5, duration: 3.0, to: 2.0 };
        let curve = tr.from_value(1.0);
        assert_eq!(curve.at(10.0).value, 1.5); // midpoint t1 + D/2
        assert!((curve.at(8.5).value - (1.0 + logistic(-6.0))).abs() < 1e-15);
        assert_eq!(curve.at(0.0).value, 1.0);
        assert_eq!(curve.at(100.0).value, 2.0);
        for t in [8.0, 9.0, 10.0, 10.7, 12.0] {
            check_derivatives(&curve, t);
        }
        // Entering and leaving the window is invisible at f64 resolution.
        let eps = 1e-9;
        assert!((curve.at(tr.begins() + eps).value - 1.0).abs() < 1e-15);
        assert!((curve.at(tr.ends() - eps).value - 2.0).abs() < 1e-15);
    }

    #[test]
    fn smootherstep_is_c2_at_both_ends() {
        let tr = Transition { shape: TransitionShape::Smootherstep, start: 1.0, duration: 2.0, to: -1.0 };
        let curve = tr.from_value(1.0);
        for t in [1.0, 3.0] {
            let m = curve.at(t);
            assert!(m.rate.abs() < 1e-15 && m.acceleration.abs() < 1e-15);
        }
        assert_eq!(curve.at(2.0).value, 0.0);
        for t in [1.3, 2.0, 2.9] {
            check_derivatives(&curve, t);
        }
    }

    #[test]
    fn step_jumps_at_its_start() {
        let tr = Transition { shape: TransitionShape::Step, start: 5.0, duration: 1.0, to: 3.0 };
        let curve = tr.from_value(0.0);
        assert_eq!(curve.at(4.999).value, 0.0);
        assert_eq!(curve.at(5.0).value, 3.0);
        assert_eq!(curve.at(5.0).rate, 0.0);
    }
}
