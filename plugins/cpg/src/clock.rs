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
