//! Motoneurons: the periodic dynamic movement primitive (DMP) of the MNL.
//!
//! Each motoneuron maps the phase `θ` of the PGL neuron that drives it to a
//! joint angle `y`. The desired function is
//!
//! `y_des(θ) = γ + A·sin θ + Σ_m (a_m·sin mθ + b_m·cos mθ)`
//!
//! (`A = 0` is the "circle" primitive, `A = γ = 0` the "reset" one), and the
//! transformation system, with `β = α/4` (critical damping), is
//!
//! - `τ·ẏ = z`
//! - `Tracking`: `τ·ż = α·(β·(y_des − y) − (z − τ·ẏ_des)) + τ²·ÿ_des`
//! - `Filter`:   `τ·ż = α·(β·(y_des − y) − z)`
//!
//! In `Tracking` mode the error `e = y − y_des` obeys `τ²ë + ατė + αβe = 0`,
//! so `y → y_des` exactly, critically damped with rate `α/(2τ)`. In `Filter`
//! mode the DMP is a critically damped low-pass of `y_des` with natural
//! frequency `ω_n = √(αβ)/τ = α/(2τ)`: a sinusoid of angular frequency `ω` is
//! passed with gain `ω_n²/(ω_n² + ω²)`.

/// How the motoneuron follows its desired function.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum DmpMode {
    /// Feed-forward of `ẏ_des`, `ÿ_des`: the output converges to `y_des` exactly.
    #[default]
    Tracking,
    /// Plain critically damped low-pass of `y_des` (lags and attenuates).
    Filter,
}

/// Time constant and gain of a motoneuron. `β = α/4` always.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize, serde::Serialize),
    serde(deny_unknown_fields, default)
)]
pub struct DmpGains {
    /// Time constant `τ` (s), `> 0`.
    pub tau: f64,
    /// Gain `α`, `> 0`.
    pub alpha: f64,
    /// Tracking or filter.
    pub mode: DmpMode,
}

impl Default for DmpGains {
    /// The paper's `τ = 1`, `α = 8` (`β = 2`), `Tracking`.
    fn default() -> Self {
        Self { tau: 1.0, alpha: 8.0, mode: DmpMode::Tracking }
    }
}

impl DmpGains {
    /// `β = α/4`.
    pub fn beta(&self) -> f64 {
        self.alpha / 4.0
    }

    /// Natural angular frequency of the (critically damped) DMP: `ω_n = α/(2τ)`.
    pub fn natural_frequency(&self) -> f64 {
        self.alpha / (2.0 * self.tau)
    }

    /// Steady-state gain of `Filter` mode for a sinusoid of angular frequency
    /// `ω`: `ω_n²/(ω_n² + ω²)`.
    pub fn filter_gain(&self, omega: f64) -> f64 {
        let wn2 = self.natural_frequency().powi(2);
        wn2 / (wn2 + omega * omega)
    }
}

/// One extra harmonic `a_m·sin mθ + b_m·cos mθ` of a desired function.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Harmonic {
    /// Order `m ≥ 1`.
    pub order: u32,
    /// `a_m`, the coefficient of `sin mθ`.
    pub sin: f64,
    /// `b_m`, the coefficient of `cos mθ`.
    pub cos: f64,
}

/// Rates of a harmonic's coefficients under transition: `ȧ_m`, `ä_m`, `ḃ_m`, `b̈_m`
/// (all zero at rest).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HarmonicRates {
    /// `ȧ_m`.
    pub sin_rate: f64,
    /// `ä_m`.
    pub sin_acceleration: f64,
    /// `ḃ_m`.
    pub cos_rate: f64,
    /// `b̈_m`.
    pub cos_acceleration: f64,
}

/// `y_des(θ) = γ + A·sin θ + Σ_m (a_m·sin mθ + b_m·cos mθ)`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DesiredFunction {
    /// Offset `γ` (rad).
    pub offset: f64,
    /// Amplitude `A` of the fundamental `sin θ` (rad).
    pub amplitude: f64,
    /// Further harmonics (constant coefficients).
    pub harmonics: Vec<Harmonic>,
}

impl DesiredFunction {
    /// `y_des = A·sin θ + γ`.
    pub fn sine(amplitude: f64, offset: f64) -> Self {
        Self { offset, amplitude, harmonics: Vec::new() }
    }

    /// `y_des = γ` (the "circle" primitive; `γ = 0` is "reset").
    pub fn constant(offset: f64) -> Self {
        Self::sine(0.0, offset)
    }
}

/// `y_des`, `ẏ_des`, `ÿ_des` at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DesiredMotion {
    /// `y_des`.
    pub position: f64,
    /// `ẏ_des`.
    pub velocity: f64,
    /// `ÿ_des`.
    pub acceleration: f64,
}

/// Value and first two time derivatives of a parameter (see `transition`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moving {
    /// `p`.
    pub value: f64,
    /// `ṗ`.
    pub rate: f64,
    /// `p̈`.
    pub acceleration: f64,
}

impl Moving {
    /// A parameter at rest.
    pub fn at_rest(value: f64) -> Self {
        Self { value, rate: 0.0, acceleration: 0.0 }
    }
}

/// One [`Moving`] parameter of many motoneurons, as three columns (`p`,
/// `ṗ`, `p̈`), so that a pass over the motoneurons reads contiguous memory.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MovingColumns {
    /// `p` per motoneuron.
    pub value: Vec<f64>,
    /// `ṗ` per motoneuron.
    pub rate: Vec<f64>,
    /// `p̈` per motoneuron.
    pub acceleration: Vec<f64>,
}

impl MovingColumns {
    /// Motoneuron `j`'s.
    #[inline(always)]
    pub fn get(&self, j: usize) -> Moving {
        Moving { value: self.value[j], rate: self.rate[j], acceleration: self.acceleration[j] }
    }

    /// Set motoneuron `j`'s.
    pub fn set(&mut self, j: usize, p: Moving) {
        (self.value[j], self.rate[j], self.acceleration[j]) = (p.value, p.rate, p.acceleration);
    }

    /// The columns `[p, ṗ, p̈]`.
    pub fn columns(&self) -> [&[f64]; 3] {
        [&self.value, &self.rate, &self.acceleration]
    }

    /// Append a motoneuron's.
    pub fn push(&mut self, p: Moving) {
        self.value.push(p.value);
        self.rate.push(p.rate);
        self.acceleration.push(p.acceleration);
    }
}

/// [`HarmonicSums`] of many motoneurons, a column per sum.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HarmonicSumColumns {
    value: Vec<f64>,
    slope: Vec<f64>,
    curvature: Vec<f64>,
    rate: Vec<f64>,
    acceleration: Vec<f64>,
    cross: Vec<f64>,
}

impl HarmonicSumColumns {
    /// `count` motoneurons without harmonics (all sums zero).
    pub fn zeros(count: usize) -> Self {
        let zero = || vec![0.0; count];
        Self {
            value: zero(),
            slope: zero(),
            curvature: zero(),
            rate: zero(),
            acceleration: zero(),
            cross: zero(),
        }
    }

    /// Motoneuron `j`'s.
    #[inline(always)]
    pub fn get(&self, j: usize) -> HarmonicSums {
        HarmonicSums {
            value: self.value[j],
            slope: self.slope[j],
            curvature: self.curvature[j],
            rate: self.rate[j],
            acceleration: self.acceleration[j],
            cross: self.cross[j],
        }
    }

    /// The columns, in [`HarmonicSums`]' field order.
    pub fn columns(&self) -> [&[f64]; 6] {
        [&self.value, &self.slope, &self.curvature, &self.rate, &self.acceleration, &self.cross]
    }

    /// Set motoneuron `j`'s.
    pub fn set(&mut self, j: usize, h: HarmonicSums) {
        (self.value[j], self.slope[j], self.curvature[j]) = (h.value, h.slope, h.curvature);
        (self.rate[j], self.acceleration[j], self.cross[j]) = (h.rate, h.acceleration, h.cross);
    }
}

/// The extra harmonics `h(θ) = Σ (a_m sin mθ + b_m cos mθ)` at one phase:
/// `h`, `h′`, `h″`, and the terms of their coefficients' rates,
/// `Σ (ȧ_m sin mθ + ḃ_m cos mθ)`, `Σ (ä_m sin mθ + b̈_m cos mθ)` and
/// `Σ m(ȧ_m cos mθ − ḃ_m sin mθ)`. All zero without harmonics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HarmonicSums {
    /// `h(θ)`.
    pub value: f64,
    /// `h′(θ)`.
    pub slope: f64,
    /// `h″(θ)`.
    pub curvature: f64,
    /// `Σ (ȧ_m sin mθ + ḃ_m cos mθ)`.
    pub rate: f64,
    /// `Σ (ä_m sin mθ + b̈_m cos mθ)`.
    pub acceleration: f64,
    /// `Σ m(ȧ_m cos mθ − ḃ_m sin mθ)`.
    pub cross: f64,
}

/// [`HarmonicSums`] of `harmonics` at `θ` (`rates[i]` for `harmonics[i]`;
/// missing ones are at rest).
#[inline]
pub fn harmonic_sums(theta: f64, harmonics: &[Harmonic], rates: &[HarmonicRates]) -> HarmonicSums {
    let mut sums = HarmonicSums::default();
    for (i, harmonic) in harmonics.iter().enumerate() {
        let m = harmonic.order as f64;
        let (sm, cm) = (m * theta).sin_cos();
        sums.value += harmonic.sin * sm + harmonic.cos * cm;
        sums.slope += m * (harmonic.sin * cm - harmonic.cos * sm);
        sums.curvature -= m * m * (harmonic.sin * sm + harmonic.cos * cm);
        if let Some(r) = rates.get(i) {
            sums.rate += r.sin_rate * sm + r.cos_rate * cm;
            sums.acceleration += r.sin_acceleration * sm + r.cos_acceleration * cm;
            sums.cross += m * (r.sin_rate * cm - r.cos_rate * sm);
        }
    }
    sums
}

/// The desired motion given the driving phase and its derivatives, with
/// amplitude and offset possibly in transition:
///
/// - `y_des = γ + A·sin θ + h(θ)`
/// - `ẏ_des = γ̇ + Ȧ·sin θ + (A·cos θ + h′(θ))·θ̇`
/// - `ÿ_des = γ̈ + Ä·sin θ + 2Ȧ·cos θ·θ̇ + (−A·sin θ + h″(θ))·θ̇² + (A·cos θ + h′(θ))·θ̈`
///
/// with `h` the extra harmonics, whose coefficients may be in transition too:
/// `ḣ = Σ (ȧ_m sin mθ + ḃ_m cos mθ) + h′(θ)·θ̇` and
/// `ḧ = Σ (ä_m sin mθ + b̈_m cos mθ) + 2θ̇·Σ m(ȧ_m cos mθ − ḃ_m sin mθ) + h″(θ)·θ̇² + h′(θ)·θ̈`
/// (`rates[i]` for `harmonics[i]`; missing ones are at rest). `sin_cos` is `(sin θ, cos θ)`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn desired_motion(
    theta: f64,
    sin_cos: (f64, f64),
    theta_rate: f64,
    theta_acceleration: f64,
    amplitude: Moving,
    offset: Moving,
    harmonics: &[Harmonic],
    rates: &[HarmonicRates],
) -> DesiredMotion {
    let sums = harmonic_sums(theta, harmonics, rates);
    desired_motion_with(sin_cos, theta_rate, theta_acceleration, amplitude, offset, sums)
}

/// [`desired_motion`] with the harmonics already summed (branch-free, so
/// that a loop of it vectorizes).
#[inline(always)]
pub fn desired_motion_with(
    sin_cos: (f64, f64),
    theta_rate: f64,
    theta_acceleration: f64,
    amplitude: Moving,
    offset: Moving,
    h: HarmonicSums,
) -> DesiredMotion {
    let (s, c) = sin_cos;
    let two = 2.0;
    let slope = amplitude.value * c + h.slope;
    let curvature = -amplitude.value * s + h.curvature;
    DesiredMotion {
        position: offset.value + amplitude.value * s + h.value,
        velocity: offset.rate + amplitude.rate * s + slope * theta_rate + h.rate,
        acceleration: offset.acceleration
            + amplitude.acceleration * s
            + two * amplitude.rate * c * theta_rate
            + curvature * theta_rate * theta_rate
            + slope * theta_acceleration
            + h.acceleration
            + two * h.cross * theta_rate,
    }
}

/// Right-hand side of the transformation system: returns `(ẏ, ż)`.
///
/// `ẏ = z/τ`; `Tracking`: `ż = [α(β(y_des − y) − (z − τẏ_des)) + τ²ÿ_des]/τ`;
/// `Filter`: `ż = α(β(y_des − y) − z)/τ`.
#[inline]
pub fn transformation_rhs(gains: &DmpGains, y: f64, z: f64, desired: &DesiredMotion) -> (f64, f64) {
    let rates = transformation_rates(gains, y, z, desired);
    match gains.mode {
        DmpMode::Tracking => (rates.output, rates.tracking),
        DmpMode::Filter => (rates.output, rates.filter),
    }
}

/// `ẏ` and `ż` of the transformation system in either mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransformationRates {
    /// `ẏ = z/τ`.
    pub output: f64,
    /// `ż` in `Tracking` mode.
    pub tracking: f64,
    /// `ż` in `Filter` mode.
    pub filter: f64,
}

/// [`transformation_rhs`] in both modes, with `β = α/4` (the kernel computes
/// both and picks one, without a branch).
#[inline(always)]
pub fn transformation_rates(
    gains: &DmpGains,
    y: f64,
    z: f64,
    desired: &DesiredMotion,
) -> TransformationRates {
    let (tau, alpha) = (gains.tau, gains.alpha);
    let beta = gains.beta();
    // One division, not two: both rates are over τ.
    let per_tau = 1.0 / tau;
    let spring = beta * (desired.position - y);
    TransformationRates {
        output: z * per_tau,
        tracking: (alpha * (spring - (z - tau * desired.velocity)) + tau * tau * desired.acceleration)
            * per_tau,
        filter: alpha * (spring - z) * per_tau,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn desired_motion_derivatives_match_finite_differences() {
        // The harmonic's coefficients move too: a(t) = 0.1 + 0.05t², b(t) = −0.05 + 0.02t³.
        let harmonics =
            |t: f64| [Harmonic { order: 3, sin: 0.1 + 0.05 * t * t, cos: -0.05 + 0.02 * t * t * t }];
        let rates = |t: f64| {
            [HarmonicRates {
                sin_rate: 0.1 * t,
                sin_acceleration: 0.1,
                cos_rate: 0.06 * t * t,
                cos_acceleration: 0.12 * t,
            }]
        };
        let theta = |t: f64| 0.3 + 1.9 * t + 0.2 * t * t;
        let amp = |t: f64| Moving { value: 0.5 + 0.1 * t * t, rate: 0.2 * t, acceleration: 0.2 };
        let off = |t: f64| Moving { value: 0.1 * t * t * t, rate: 0.3 * t * t, acceleration: 0.6 * t };
        let at = |t: f64| {
            let th = theta(t);
            desired_motion(th, th.sin_cos(), 1.9 + 0.4 * t, 0.4, amp(t), off(t), &harmonics(t), &rates(t))
        };
        let (t, h) = (0.8, 1e-4);
        let m = at(t);
        let dv = (at(t + h).position - at(t - h).position) / (2.0 * h);
        let da = (at(t + h).velocity - at(t - h).velocity) / (2.0 * h);
        assert!((dv - m.velocity).abs() < 1e-6, "{dv} vs {}", m.velocity);
        assert!((da - m.acceleration).abs() < 1e-6, "{da} vs {}", m.acceleration);
    }

    #[test]
    fn tracking_holds_on_the_desired_trajectory() {
        // On the trajectory (y = y_des, z = τ ẏ_des) the system stays on it: ż = τ ÿ_des.
        let gains = DmpGains { tau: 0.5, ..Default::default() };
        let d = DesiredMotion { position: 0.3, velocity: -0.7, acceleration: 2.0 };
        let (dy, dz) = transformation_rhs(&gains, d.position, gains.tau * d.velocity, &d);
        assert!((dy - d.velocity).abs() < 1e-15);
        assert!((dz - gains.tau * d.acceleration).abs() < 1e-12);
    }

    #[test]
    fn filter_gain_is_critically_damped_low_pass() {
        let gains = DmpGains::default();
        assert_eq!(gains.natural_frequency(), 4.0);
        assert!((gains.filter_gain(0.0) - 1.0).abs() < 1e-15);
        assert!((gains.filter_gain(4.0) - 0.5).abs() < 1e-15);
    }
}
