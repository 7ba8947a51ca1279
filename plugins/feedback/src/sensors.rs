//! Sensors: components written each step after the physics writeback.

use std::collections::VecDeque;

use bevy_ecs::prelude::*;
use serpens_cpg::SimClock;
use serpens_physics::{Link, Physics, RobotMetrics};

/// What a robot's body senses, over one gait cycle (`window`).
///
/// - `heading`: the head − tail angle in the ground plane now (rad, unwrapped);
/// - `mean_heading`: its mean over the last `window` seconds (the body
///   swings within a cycle; the mean is what a gait holds);
/// - `heading_rate`: `(heading(t) − heading(t − window)) / window` (rad/s);
/// - `com_velocity`: `(com(t) − com(t − window)) / window` in the ground
///   plane (m/s), and `course`, its direction (rad).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct BodySensors {
    /// Averaging window (s), one gait cycle.
    pub window: f64,
    /// Heading now (rad, unwrapped).
    pub heading: f64,
    /// Mean heading over the window (rad).
    pub mean_heading: f64,
    /// Heading rate over the window (rad/s).
    pub heading_rate: f64,
    /// COM in the ground plane (m).
    pub com: [f64; 2],
    /// COM velocity over the window (m/s).
    pub com_velocity: [f64; 2],
    /// Direction of `com_velocity` (rad).
    pub course: f64,
    history: VecDeque<(f64, f64, [f64; 2])>,
    heading_sum: f64,
}

impl BodySensors {
    /// Sensors averaging over `window` seconds (`> 0`).
    pub fn new(window: f64) -> Self {
        Self {
            window,
            heading: 0.0,
            mean_heading: 0.0,
            heading_rate: 0.0,
            com: [0.0; 2],
            com_velocity: [0.0; 2],
            course: 0.0,
            history: VecDeque::new(),
            heading_sum: 0.0,
        }
    }

    /// Whether a whole window has been seen.
    pub fn is_settled(&self) -> bool {
        self.history.front().zip(self.history.back()).is_some_and(|(a, b)| b.0 - a.0 >= self.window * 0.999)
    }

    /// Take one reading at time `t`.
    pub fn record(&mut self, t: f64, heading: f64, com: [f64; 2]) {
        self.history.push_back((t, heading, com));
        self.heading_sum += heading;
        while self.history.front().is_some_and(|f| t - f.0 > self.window + 1e-9) {
            let (_, h, _) = self.history.pop_front().expect("non-empty");
            self.heading_sum -= h;
        }
        let (t0, h0, c0) = *self.history.front().expect("just pushed");
        self.heading = heading;
        self.com = com;
        self.mean_heading = self.heading_sum / self.history.len() as f64;
        let span = t - t0;
        if span > 0.0 {
            self.heading_rate = (heading - h0) / span;
            self.com_velocity = [(com[0] - c0[0]) / span, (com[1] - c0[1]) / span];
            self.course = self.com_velocity[1].atan2(self.com_velocity[0]);
        }
    }
}

/// Ground contact of one link (insert it on the links to sense).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct GroundContact {
    /// Normal force from the ground (N): contact impulse along z / dt.
    pub normal_force: f64,
    /// Whether the link presses on the ground.
    pub touching: bool,
}

/// Update every robot's [`BodySensors`] from its metrics.
pub fn sense_bodies(clock: Res<SimClock>, mut robots: Query<(&RobotMetrics, &mut BodySensors)>) {
    for (metrics, mut sensors) in &mut robots {
        sensors.record(clock.time(), metrics.heading, [metrics.com[0], metrics.com[1]]);
    }
}

/// Update every [`GroundContact`] from rapier's contact impulses.
pub fn sense_contacts(
    physics: Option<Res<Physics>>,
    clock: Res<SimClock>,
    mut links: Query<(&Link, &mut GroundContact)>,
) {
    let Some(physics) = physics else { return };
    let narrow = &physics.world.narrow_phase;
    for (link, mut contact) in &mut links {
        // Vertical impulse of the step from every part of the terrain, either sign convention.
        let impulse: f64 = narrow
            .contact_pairs_with(link.collider)
            .filter(|p| physics.is_terrain(p.collider1) || physics.is_terrain(p.collider2))
            .map(|p| (p.total_impulse().z as f64).abs())
            .sum();
        let force = impulse / clock.dt();
        *contact = GroundContact { normal_force: force, touching: force > 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_averages_heading_and_measures_course() {
        let mut s = BodySensors::new(1.0);
        for i in 0..=200 {
            let t = i as f64 * 0.01;
            // Heading oscillates ±0.2 around 0.5; the COM moves along +y at 0.1 m/s.
            s.record(t, 0.5 + 0.2 * (std::f64::consts::TAU * t).sin(), [0.0, 0.1 * t]);
        }
        assert!(s.is_settled());
        assert!((s.mean_heading - 0.5).abs() < 0.01, "{}", s.mean_heading);
        assert!((s.course - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert!((s.com_velocity[1] - 0.1).abs() < 1e-9);
        assert!(s.heading_rate.abs() < 1e-9, "one whole cycle: no net turn");
    }
}
