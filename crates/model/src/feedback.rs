//! Sensory feedback laws: plain data and the arithmetic of one update.
//!
//! A feedback controller reads a sensor signal, computes an error `e`, and
//! moves one network parameter (any [`TransitionTarget`]) to
//!
//! `p = p_scene + clamp(k_p·e + k_i·∫e dt, min, max)`, the change per update
//! limited to `max_rate·period`,
//!
//! once per `period`, through a [`TransitionShape::Smootherstep`] over that
//! period: the parameter is C² (zero rate and curvature at every update), so
//! the motoneurons' `ẏ_des`, `ÿ_des` stay continuous and no joint command
//! ever steps. The integral is frozen while the output saturates
//! (anti-windup).
//!
//! A [`PhaseFeedbackSpec`] is the other kind: sensory phase modulation.
//! Each PGL neuron `i` of its units gets the input
//!
//! `s_i = σ·F̄_i`, with `F̄_i ← F̄_i + (F_i − F̄_i)·(1 − e^(−dt/τ_F))` each step,
//!
//! a low-pass of its joint's sensor signal `F_i`, which adds `s_i·cos θ_i`
//! to `θ̇_i` ([`crate::kuramoto`]): the neuron slows or hurries where its
//! joint meets resistance. The filter starts from zero at `start`, so the
//! term fades in; the phase stays continuous, and the joint command
//! (the DMP's output) stays C¹.

use crate::parameter::TransitionTarget;
use crate::transition::{Transition, TransitionShape};

/// What the controller measures, and so what its error is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FeedbackSignal {
    /// Hold the body heading (head − tail in the ground plane, averaged over
    /// one gait cycle): `e = target − heading` (rad, wrapped to ±π). `None`
    /// holds the heading the robot has when control starts.
    Heading {
        /// Heading to hold (rad).
        target: Option<f64>,
    },
    /// Steer the course (direction of the COM's motion over the last gait
    /// cycle) at a point on the ground: `e = bearing(point) − course`.
    Target {
        /// The point (m, world frame).
        point: [f64; 2],
    },
}

/// The PI law with its limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PiLaw {
    /// Proportional gain (parameter units per rad of error).
    pub kp: f64,
    /// Integral gain (per rad·s).
    pub ki: f64,
    /// Lowest correction.
    pub min: f64,
    /// Highest correction.
    pub max: f64,
    /// Largest change of the correction per second.
    pub max_rate: f64,
}

/// Transitions started when a robot's head enters a region: the amphibious
/// switch (sidewinding on land, swimming in the water) made where the water
/// begins rather than at a time fixed in advance.
#[derive(Clone, Debug, PartialEq)]
pub struct MediumTrigger {
    /// Name for messages and the summary (`triggers[0]`).
    pub name: String,
    /// The region whose entry (of the head link's centre) fires it, once.
    pub region: crate::media::Region,
    /// What then moves: each transition's `start` counts from the entry (s).
    pub changes: Vec<(crate::parameter::NamedParameter, Transition)>,
}

/// A feedback controller as described in a scene or built in code.
#[derive(Clone, Debug, PartialEq)]
pub struct FeedbackSpec {
    /// Name for telemetry and errors.
    pub name: String,
    /// What it measures.
    pub signal: FeedbackSignal,
    /// The law.
    pub law: PiLaw,
    /// The parameter it moves.
    pub output: TransitionTarget,
    /// Time between updates (s); each update moves the parameter over one period.
    pub period: f64,
    /// When control starts (s from the start of the run).
    pub start: f64,
}

/// What a phase feedback senses at each joint of its units.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
pub enum PhaseSignal {
    /// The joint's motor torque (N·m).
    JointTorque,
    /// The ground's normal force on the link behind (tail side of) the joint (N).
    GroundContact,
}

/// Sensory phase modulation of the PGL neurons of some units (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseFeedbackSpec {
    /// Name for telemetry and errors.
    pub name: String,
    /// What each joint senses.
    pub signal: PhaseSignal,
    /// The units whose PGL neurons it modulates (indices; empty: every unit).
    pub units: Vec<usize>,
    /// Gain `σ` (rad/s per N·m or per N).
    pub sigma: f64,
    /// Time constant `τ_F` of the signal's low-pass (s, `> 0`).
    pub time_constant: f64,
    /// When it starts (s from the start of the run).
    pub start: f64,
}

/// Weight of a new reading in a first-order low-pass of time constant
/// `τ_F` sampled every `dt`: `1 − e^(−dt/τ_F)` (exact for a signal held over the step).
pub fn low_pass_gain(dt: f64, time_constant: f64) -> f64 {
    -(-dt / time_constant).exp_m1()
}

/// The running state of a PI law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PiState {
    /// `∫e dt` so far.
    pub integral: f64,
    /// The correction of the last update.
    pub output: f64,
    /// The error of the last update.
    pub error: f64,
}

/// Wrap an angle to `(−π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    a.sin().atan2(a.cos())
}

impl PiLaw {
    /// One update with error `e` after `period` seconds: returns the new
    /// correction `clamp(k_p·e + k_i·I, min, max)` rate-limited against the
    /// previous one; `I` grows by `e·period` unless the output saturates.
    pub fn update(&self, state: &mut PiState, e: f64, period: f64) -> f64 {
        let integral = state.integral + e * period;
        let raw = self.kp * e + self.ki * integral;
        let clamped = raw.clamp(self.min, self.max);
        if clamped == raw {
            state.integral = integral;
        }
        let step = self.max_rate * period;
        let output = clamped.clamp(state.output - step, state.output + step);
        state.output = output;
        state.error = e;
        output
    }
}

impl FeedbackSpec {
    /// The move of the parameter for an update at `t` to the value `to`.
    pub fn transition(&self, t: f64, to: f64) -> Transition {
        Transition { shape: TransitionShape::Smootherstep, start: t, duration: self.period, to }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAW: PiLaw = PiLaw { kp: 2.0, ki: 0.5, min: -1.0, max: 1.0, max_rate: 10.0 };

    #[test]
    fn proportional_plus_integral() {
        let mut s = PiState::default();
        // e = 0.1 for 1 s: 2·0.1 + 0.5·0.1 = 0.25.
        assert!((LAW.update(&mut s, 0.1, 1.0) - 0.25).abs() < 1e-12);
        // Again: I = 0.2 → 0.2 + 0.1 = 0.3.
        assert!((LAW.update(&mut s, 0.1, 1.0) - 0.3).abs() < 1e-12);
        assert_eq!(s.error, 0.1);
    }

    #[test]
    fn saturation_freezes_the_integral() {
        let mut s = PiState::default();
        for _ in 0..100 {
            assert!(LAW.update(&mut s, 5.0, 1.0) <= 1.0);
        }
        assert_eq!(s.integral, 0.0, "no windup while saturated");
        // Once the error changes sign the output leaves the limit at once.
        assert!(LAW.update(&mut s, -0.1, 1.0) < 0.0);
    }

    #[test]
    fn the_rate_limit_bounds_each_change() {
        let slow = PiLaw { max_rate: 0.05, ..LAW };
        let mut s = PiState::default();
        assert!((slow.update(&mut s, 0.4, 0.5) - 0.025).abs() < 1e-12);
        assert!((slow.update(&mut s, 0.4, 0.5) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn the_low_pass_settles_with_its_time_constant() {
        // After τ_F of a unit step the filtered signal is 1 − 1/e, whatever dt.
        for dt in [1e-3f64, 1.0 / 240.0, 0.01] {
            let mut filtered = 0.0;
            for _ in 0..(0.1 / dt).round() as usize {
                filtered += (1.0 - filtered) * low_pass_gain(dt, 0.1);
            }
            assert!((filtered - (1.0 - (-1.0f64).exp())).abs() < 1e-9, "dt {dt}: {filtered}");
        }
    }

    #[test]
    fn angles_wrap_to_plus_minus_pi() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI / 2.0) + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((wrap_angle(-0.3) + 0.3).abs() < 1e-12);
    }
}
