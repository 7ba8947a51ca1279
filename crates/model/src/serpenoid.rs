//! The serpenoid curve (Hirose) and its discretisation for `N` links (Saito).
//!
//! Continuous body curve: `θ(s) = a·cos(b·s) + c·s`, `s ∈ [0, 1]`.
//! Discretised, joint `i` (1-based) follows
//! `φ_i(t) = α·sin(2πf·t + (i−1)·β) + γ` with
//! `α = −2a·sin(b/(2N))`, `β = b/N`, `γ = −c/N`.
//!
//! On a functional unit with `N` joints the wave maps onto the CPG as
//! amplitude `A = α`, intragroup lag `Δ = −β` (Saito's joint `i+1` leads joint
//! `i`), offset `γ`.

use std::f64::consts::TAU;

/// Body shape of the continuous serpenoid `θ(s) = a·cos(b·s) + c·s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SerpenoidShape {
    /// Winding angle `a` (rad).
    pub a: f64,
    /// Phase advance along the body `b = 2πK` (rad) for `K` waves on the body.
    pub b: f64,
    /// Curvature offset `c` (rad) that bends the whole body (steering).
    pub c: f64,
}

/// Joint wave of the discretised serpenoid: `φ_i = α·sin(ωt + (i−1)β) + γ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointWave {
    /// Joint amplitude `α` (rad).
    pub alpha: f64,
    /// Phase difference between consecutive joints `β` (rad).
    pub beta: f64,
    /// Joint offset `γ` (rad).
    pub gamma: f64,
}

impl SerpenoidShape {
    /// A shape with `waves` full waves on the body: `b = 2π·waves`.
    pub fn with_waves(a: f64, waves: f64, c: f64) -> Self {
        Self { a, b: TAU * waves, c }
    }

    /// Discretise for `links` links: `α = −2a·sin(b/(2N))`, `β = b/N`, `γ = −c/N`.
    pub fn joint_wave(&self, links: usize) -> JointWave {
        let n = links as f64;
        JointWave { alpha: -2.0 * self.a * (self.b / (2.0 * n)).sin(), beta: self.b / n, gamma: -self.c / n }
    }
}

impl JointWave {
    /// Invert [`SerpenoidShape::joint_wave`]: `b = N·β`, `a = −α / (2·sin(β/2))`,
    /// `c = −N·γ`. `None` when `sin(β/2) = 0` and `α ≠ 0` (no shape has that wave).
    pub fn shape(&self, links: usize) -> Option<SerpenoidShape> {
        let n = links as f64;
        let half = (self.beta / 2.0).sin();
        let a = if self.alpha == 0.0 {
            0.0
        } else if half.abs() < 1e-12 {
            return None;
        } else {
            -self.alpha / (2.0 * half)
        };
        Some(SerpenoidShape { a, b: n * self.beta, c: -n * self.gamma })
    }

    /// Joint `i`'s angle (0-based) at wave phase `ωt`: `α·sin(ωt + i·β) + γ`.
    pub fn joint_angle(&self, i: usize, wave_phase: f64) -> f64 {
        self.alpha * (wave_phase + i as f64 * self.beta).sin() + self.gamma
    }

    /// The CPG lag of a unit playing this wave: `Δ = −β`.
    pub fn lag(&self) -> f64 {
        -self.beta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_shape_to_wave_and_back() {
        let shape = SerpenoidShape::with_waves(0.7, 1.5, 0.3);
        let wave = shape.joint_wave(6);
        assert!((wave.beta - TAU * 1.5 / 6.0).abs() < 1e-15);
        assert!((wave.gamma + 0.05).abs() < 1e-15);
        assert!((wave.alpha + 2.0 * 0.7 * (TAU * 1.5 / 12.0).sin()).abs() < 1e-15);
        let back = wave.shape(6).unwrap();
        assert!((back.a - shape.a).abs() < 1e-12);
        assert!((back.b - shape.b).abs() < 1e-12);
        assert!((back.c - shape.c).abs() < 1e-12);
    }

    #[test]
    fn degenerate_wave_has_no_shape() {
        let wave = JointWave { alpha: 0.3, beta: 0.0, gamma: 0.0 };
        assert!(wave.shape(6).is_none());
        let flat = JointWave { alpha: 0.0, beta: 0.0, gamma: 0.1 };
        assert_eq!(flat.shape(4).unwrap().a, 0.0);
    }

    #[test]
    fn joint_angles_follow_saito() {
        let wave = SerpenoidShape::with_waves(0.5, 1.0, 0.0).joint_wave(8);
        // Joint i+1 leads joint i by β.
        let t = 0.37;
        assert!((wave.joint_angle(1, t) - wave.joint_angle(0, t + wave.beta)).abs() < 1e-15);
        assert_eq!(wave.lag(), -wave.beta);
    }
}
