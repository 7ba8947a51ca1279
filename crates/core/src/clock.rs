//! The simulation clock.

use bevy_ecs::prelude::*;

/// Fixed-step simulation time: one schedule run advances it by `dt`.
/// `time() = steps·dt` exactly (no accumulated rounding).
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct SimClock {
    dt: f64,
    steps: u64,
}

impl SimClock {
    /// A clock at `t = 0` with step `dt` (s).
    pub fn new(dt: f64) -> Self {
        Self { dt, steps: 0 }
    }

    /// The fixed step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulation time `steps·dt` (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// Time at the end of the current step.
    pub fn next_time(&self) -> f64 {
        (self.steps + 1) as f64 * self.dt
    }

    /// Advance by one step.
    pub fn advance(&mut self) {
        self.steps += 1;
    }
}

/// Sampling at a fixed rate on a fixed-step clock: a sample is
/// taken at the first step at or after each instant `i / rate`, at most one
/// per step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampler {
    period: f64,
    next: u64,
}

impl Sampler {
    /// Samples at `rate` per simulated second (`rate > 0`).
    pub fn new(rate: f64) -> Self {
        Self { period: 1.0 / rate, next: 0 }
    }

    /// Whether the step ending at time `t` (of length `dt`) is due a sample
    /// ([`Self::take`] would take it), without taking it.
    pub fn due(&self, t: f64, dt: f64) -> bool {
        t >= self.next as f64 * self.period - 1e-9 * dt
    }

    /// Whether the step ending at time `t` (of length `dt`) takes a sample;
    /// if so, the next sample instant moves past `t`.
    pub fn take(&mut self, t: f64, dt: f64) -> bool {
        if !self.due(t, dt) {
            return false;
        }
        self.next = (t / self.period + 1e-9).floor() as u64 + 1;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_at_the_first_step_at_or_after_each_instant() {
        let dt = 1.0 / 240.0;
        let mut sampler = Sampler::new(100.0);
        let mut clock = SimClock::new(dt);
        let mut taken = vec![];
        for _ in 0..=240 {
            if sampler.take(clock.time(), dt) {
                taken.push(clock.steps());
            }
            clock.advance();
        }
        // 0, 0.0125 (≥ 0.01), 0.025 (≥ 0.02), 0.0333 (≥ 0.03), …: 101 samples in 1 s.
        assert_eq!(&taken[..4], &[0, 3, 5, 8]);
        assert_eq!(taken.len(), 101);
        // Sampling faster than the step takes every step once.
        let mut fast = Sampler::new(1000.0);
        assert!(fast.take(0.0, dt) && fast.take(dt, dt) && fast.take(2.0 * dt, dt));
    }
}
