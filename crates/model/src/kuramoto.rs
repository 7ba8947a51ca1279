//! Kuramoto phase interneurons of the rhythm (RGL) and pattern (PGL) layers.
//!
//! Neuron `i` with intrinsic frequency `f_i` and incoming couplings
//! `(w_ij, ϕ_ij)` from neurons `j`:
//!
//! `θ̇_i = 2π·f_i + Σ_j w_ij·sin(θ_j − θ_i − ϕ_ij)`, output `ψ_i = sin θ_i`.
//!
//! At phase lock `θ_j − θ_i = ϕ_ij`: `ϕ_ij` is how far `j` leads `i`.
//! RGL neurons couple to each other both ways (`w_ij = w_ji`, `ϕ_ij = −ϕ_ji`);
//! the first PGL neuron of a unit receives a one-way coupling from its unit's
//! RGL neuron, and PGL neighbours in a unit couple both ways. The same
//! equation serves both layers: which couplings exist is the topology.
//!
//! Differentiating in time (with the parameters themselves moving during a
//! transition) gives the analytic phase acceleration
//!
//! `θ̈_i = 2π·ḟ_i + Σ_j [ẇ_ij·sin(·) + w_ij·cos(·)·(θ̇_j − θ̇_i − ϕ̇_ij)]`.
//!
//! # Sensory phase modulation
//!
//! A neuron may also receive a sensory input `s_i = σ·F` (a gain `σ` times
//! a sensor signal `F`, e.g. a joint torque), which adds the phase-resetting
//! term of the CPG literature:
//!
//! `θ̇_i = 2π·f_i + Σ_j w_ij·sin(θ_j − θ_i − ϕ_ij) + s_i·cos θ_i`.
//!
//! A free neuron with constant `s` follows Adler's equation: for `|s| < ω`
//! it runs at `√(ω² − s²)/2π` Hz, slowing where `s·cos θ < 0`; for `|s| ≥ ω`
//! it stops where `cos θ = −ω/s`. Inputs are held over a step, so the term
//! adds `−s_i·sin θ_i·θ̇_i` to `θ̈_i`.

use std::f64::consts::TAU;

/// One incoming coupling as seen by the receiving neuron, with the rates of
/// its parameters (zero unless a transition moves them).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CouplingInput {
    /// Weight `w_ij`.
    pub weight: f64,
    /// Rate `ẇ_ij`.
    pub weight_rate: f64,
    /// Phase bias `ϕ_ij` (rad): at lock the source leads the receiver by it.
    pub phase_bias: f64,
    /// Rate `ϕ̇_ij`.
    pub phase_bias_rate: f64,
    /// Source phase `θ_j`.
    pub source_phase: f64,
    /// Source phase velocity `θ̇_j` (only needed for [`phase_acceleration`]).
    pub source_rate: f64,
}

/// Argument of the coupling sine: `θ_j − θ_i − ϕ_ij`.
#[inline]
pub fn coupling_argument(receiver_phase: f64, source_phase: f64, phase_bias: f64) -> f64 {
    source_phase - receiver_phase - phase_bias
}

/// `(sin, cos)` of the coupling argument `θ_j − θ_i − ϕ_ij` from the sines
/// and cosines of the two phases and of the bias (angle-difference
/// identities): `d = θ_j − θ_i` has `sin d = s_j c_i − c_j s_i`,
/// `cos d = c_j c_i + s_j s_i`, and then `sin(d − ϕ) = sin d·cos ϕ − cos d·sin ϕ`,
/// `cos(d − ϕ) = cos d·cos ϕ + sin d·sin ϕ`. With one `sin_cos` per neuron
/// instead of one per coupling, and no cancellation in `θ_j − θ_i` for large
/// unwrapped phases.
#[inline]
pub fn coupling_sin_cos(receiver: (f64, f64), source: (f64, f64), bias: (f64, f64)) -> (f64, f64) {
    let ((si, ci), (sj, cj), (sp, cp)) = (receiver, source, bias);
    let sd = sj * ci - cj * si;
    let cd = cj * ci + sj * si;
    (sd * cp - cd * sp, cd * cp + sd * sp)
}

/// Contribution of one coupling to `θ̇_i`: `w·sin(θ_j − θ_i − ϕ)`, given `sin(·)`.
#[inline]
pub fn coupling_rate(weight: f64, sin_argument: f64) -> f64 {
    weight * sin_argument
}

/// Contribution of one coupling to `θ̈_i`:
/// `ẇ·sin(·) + w·cos(·)·(θ̇_j − θ̇_i − ϕ̇)`, given `sin(·)` and `cos(·)`.
#[inline]
pub fn coupling_acceleration(
    weight: f64,
    weight_rate: f64,
    sin_argument: f64,
    cos_argument: f64,
    receiver_rate: f64,
    source_rate: f64,
    phase_bias_rate: f64,
) -> f64 {
    weight_rate * sin_argument + weight * cos_argument * (source_rate - receiver_rate - phase_bias_rate)
}

/// `θ̇_i = 2π·f_i + Σ_j w_ij·sin(θ_j − θ_i − ϕ_ij)`.
pub fn phase_rate(frequency_hz: f64, phase: f64, inputs: &[CouplingInput]) -> f64 {
    inputs.iter().fold(TAU * frequency_hz, |acc, c| {
        acc + coupling_rate(c.weight, coupling_argument(phase, c.source_phase, c.phase_bias).sin())
    })
}

/// `θ̈_i = 2π·ḟ_i + Σ_j [ẇ_ij·sin(·) + w_ij·cos(·)·(θ̇_j − θ̇_i − ϕ̇_ij)]`,
/// where `rate` is this neuron's `θ̇_i`.
pub fn phase_acceleration(frequency_rate: f64, phase: f64, rate: f64, inputs: &[CouplingInput]) -> f64 {
    inputs.iter().fold(TAU * frequency_rate, |acc, c| {
        let (s, co) = coupling_argument(phase, c.source_phase, c.phase_bias).sin_cos();
        acc + coupling_acceleration(c.weight, c.weight_rate, s, co, rate, c.source_rate, c.phase_bias_rate)
    })
}

/// Contribution of a sensory input `s = σ·F` to `θ̇`: `s·cos θ`, given `cos θ`.
#[inline]
pub fn sensory_rate(input: f64, cos_phase: f64) -> f64 {
    input * cos_phase
}

/// Contribution of a sensory input held over the step to `θ̈`:
/// `d/dt (s·cos θ) = −s·sin θ·θ̇`, given `sin θ` and the neuron's `θ̇`.
#[inline]
pub fn sensory_acceleration(input: f64, sin_phase: f64, rate: f64) -> f64 {
    -input * sin_phase * rate
}

/// Interneuron output `ψ = sin θ`.
#[inline]
pub fn output(phase: f64) -> f64 {
    phase.sin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identities_match_direct_evaluation() {
        for (ti, tj, phi) in [(0.3, 1.9, 0.4), (1234.5, 1236.1, -2.0), (-3.0, 0.0, 3.1)] {
            let (s, c) = coupling_sin_cos(f64::sin_cos(ti), f64::sin_cos(tj), f64::sin_cos(phi));
            let arg = coupling_argument(ti, tj, phi);
            assert!((s - arg.sin()).abs() < 1e-12 && (c - arg.cos()).abs() < 1e-12);
        }
    }

    #[test]
    fn free_neuron_runs_at_its_frequency() {
        assert!((phase_rate(0.3, 1.0, &[]) - TAU * 0.3).abs() < 1e-15);
        assert_eq!(phase_acceleration(0.0, 1.0, 2.0, &[]), 0.0);
    }

    #[test]
    fn locked_pair_feels_no_coupling() {
        // Source leads by exactly the bias: the coupling term vanishes.
        let input = CouplingInput { weight: 80.0, phase_bias: 0.4, source_phase: 1.4, ..Default::default() };
        assert!((phase_rate(0.3, 1.0, &[input]) - TAU * 0.3).abs() < 1e-12);
    }

    #[test]
    fn sensory_acceleration_is_the_time_derivative_of_the_term() {
        // θ(t) = 0.7 + 2.3 t with s fixed: d/dt (s cos θ) by central difference.
        let (s, rate, h) = (1.7, 2.3, 1e-6);
        let term = |t: f64| sensory_rate(s, (0.7 + rate * t).cos());
        let numeric = (term(0.4 + h) - term(0.4 - h)) / (2.0 * h);
        let analytic = sensory_acceleration(s, (0.7 + rate * 0.4).sin(), rate);
        assert!((numeric - analytic).abs() < 1e-7, "{numeric} vs {analytic}");
    }

    #[test]
    fn acceleration_is_the_time_derivative_of_the_rate() {
        // Move everything linearly in time and compare with a central difference.
        let at = |t: f64| {
            let input = CouplingInput {
                weight: 5.0 + 2.0 * t,
                weight_rate: 2.0,
                phase_bias: 0.3 - 0.5 * t,
                phase_bias_rate: -0.5,
                source_phase: 0.2 + 1.7 * t,
                source_rate: 1.7,
            };
            (input, 0.9 + 0.4 * t)
        };
        let rate = |t: f64| {
            let (input, phase) = at(t);
            phase_rate(0.3 + 0.1 * t, phase, &[input])
        };
        let h = 1e-5;
        let numeric = (rate(0.5 + h) - rate(0.5 - h)) / (2.0 * h);
        let (input, phase) = at(0.5);
        // The receiver's own θ̇ in this made-up motion is 0.4.
        let analytic = phase_acceleration(0.1, phase, 0.4, &[input]);
        assert!((numeric - analytic).abs() < 1e-6, "{numeric} vs {analytic}");
    }
}
