//! Gait metrics, accumulated every step from the robot's state.
//!
//! - **COM**: mass-weighted mean of the link centres (equal masses: the mean).
//! - **Heading**: angle in the ground plane of the vector from the last link
//!   to the first, unwrapped.
//! - Over the *steady window* (from [`STEADY_AFTER`] s to the end): mean
//!   velocity = net COM displacement / time (m/s, and body lengths per gait
//!   cycle), path speed = COM path length sampled once per cycle / time,
//!   heading rate (°/s).
//! - Per joint over the steady window: RMS tracking error `u − q`; over the
//!   whole run: peak |torque|, peak |d²u/dt²| (second difference of the
//!   command), and mechanical energy `Σ |τ·q̇|·dt`.
//! - Terrain metrics: progress `(c − c₀)·d̂` of the COM along a [`Course`]'s
//!   direction since the start, its rate over the steady window, and the
//!   first time it reaches the course's goal line; cost of transport
//!   `E / (m·g·s)` over the steady window (mechanical energy `E`, the
//!   robot's weight `m·g`, net COM displacement `s`); slip: the mean
//!   sliding speed `|v − (v·n)n|` of the links' ground contact points
//!   divided by the links' mean speed (0: every contact grips, 1: the body
//!   slides as fast as it moves).

use bevy_ecs::prelude::*;
use serpens_model::terrain::Course;

/// Time (s) after which the gait counts as steady: the start-up mask
/// (μ = 1 s) has faded in and the motors have caught up.
pub const STEADY_AFTER: f64 = 2.0;

/// Running metrics of one robot.
#[derive(Component, Clone, Debug, Default)]
pub struct RobotMetrics {
    /// Current COM (m).
    pub com: [f64; 3],
    /// Current heading (rad, unwrapped).
    pub heading: f64,
    steady_start: Option<(f64, [f64; 3], f64)>,
    last_cycle_com: Option<(f64, [f64; 3])>,
    path_length: f64,
    time: f64,
    tracking_sq: Vec<f64>,
    tracking_samples: u64,
    /// Peak |torque| per joint (N·m).
    pub peak_torque: Vec<f64>,
    /// Peak |d²u/dt²| per joint (rad/s²).
    pub peak_command_acceleration: Vec<f64>,
    previous_commands: Vec<[f64; 2]>,
    steps: u64,
    /// Mechanical energy `Σ |τ·q̇|·dt` (J).
    pub energy: f64,
    /// The course the terrain metrics measure progress along.
    pub course: Option<Course>,
    /// The robot's weight `m·g` (N), for the cost of transport.
    pub weight: f64,
    start_com: Option<[f64; 3]>,
    steady_energy: f64,
    goal_time: Option<f64>,
    slip: SlipSums,
}

/// Sums over the steady window for the slip ratio.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlipSums {
    /// `Σ |v_t|` over ground contact points (m/s).
    pub contact_speed: f64,
    /// Contact points summed.
    pub contacts: u64,
    /// `Σ |v|` over links (m/s).
    pub link_speed: f64,
    /// Links summed.
    pub links: u64,
}

/// The metrics of a run, ready to print.
#[derive(Clone, Debug, PartialEq)]
pub struct MetricsSummary {
    /// Length of the steady window (s).
    pub window: f64,
    /// Mean velocity in the ground plane (m/s): net displacement / time.
    pub velocity: [f64; 2],
    /// Its magnitude (m/s).
    pub speed: f64,
    /// Speed along the COM path sampled once per gait cycle (m/s).
    pub path_speed: f64,
    /// Body lengths per gait cycle.
    pub body_lengths_per_cycle: f64,
    /// Direction of travel relative to the body's heading at the start of
    /// the window (deg): 0 along the body towards the head, ±90 sideways.
    pub travel_angle: f64,
    /// Heading rate (deg/s).
    pub heading_rate: f64,
    /// RMS tracking error per joint (rad).
    pub tracking_rms: Vec<f64>,
    /// Peak |torque| per joint (N·m).
    pub peak_torque: Vec<f64>,
    /// Peak |d²u/dt²| per joint (rad/s²).
    pub peak_command_acceleration: Vec<f64>,
    /// Energy (J).
    pub energy: f64,
    /// The course progress is measured along.
    pub course: Option<Course>,
    /// Progress (m) of the COM along the course since the start (`None` without a course).
    pub progress: Option<f64>,
    /// Rate of progress along the course over the steady window (m/s).
    pub progress_speed: Option<f64>,
    /// When the COM first crossed the course's goal line (s); `None`
    /// without a goal or when it was not reached.
    pub goal_time: Option<f64>,
    /// Cost of transport over the steady window: energy / (m·g·net
    /// displacement); NaN without displacement.
    pub cost_of_transport: f64,
    /// Mean sliding speed of the ground contact points over the steady window (m/s).
    pub slip_speed: f64,
    /// That over the links' mean speed (NaN when nothing moved or touched).
    pub slip: f64,
    /// Final COM (m).
    pub com: [f64; 3],
    /// Final heading (rad, unwrapped).
    pub heading: f64,
}

/// The mean of `count` points (the COM of equal links): `Σ p / count`.
pub fn centroid(points: impl Iterator<Item = [f64; 3]>, count: usize) -> [f64; 3] {
    let n = count as f64;
    points.fold([0.0; 3], |c, p| [c[0] + p[0] / n, c[1] + p[1] / n, c[2] + p[2] / n])
}

/// Heading `atan2(dy, dx)` of `head − tail`, unwrapped against `previous`.
pub fn unwrapped_heading(head: [f64; 3], tail: [f64; 3], previous: f64) -> f64 {
    let raw = (head[1] - tail[1]).atan2(head[0] - tail[0]);
    let turns = ((previous - raw) / std::f64::consts::TAU).round();
    raw + turns * std::f64::consts::TAU
}

impl RobotMetrics {
    /// Account one step ending at time `t` of length `dt`. `joints` gives,
    /// per joint, `(u, q, torque, q̇)`; `cycle` is the gait period (s).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        t: f64,
        dt: f64,
        com: [f64; 3],
        head: [f64; 3],
        tail: [f64; 3],
        joints: impl ExactSizeIterator<Item = (f64, f64, f64, f64)>,
        cycle: f64,
    ) {
        let n = joints.len();
        if self.peak_torque.len() != n {
            self.tracking_sq = vec![0.0; n];
            self.peak_torque = vec![0.0; n];
            self.peak_command_acceleration = vec![0.0; n];
            self.previous_commands = vec![[0.0; 2]; n];
            self.heading = unwrapped_heading(head, tail, 0.0);
        }
        let start = *self.start_com.get_or_insert(self.com);
        self.time = t;
        self.com = com;
        self.heading = unwrapped_heading(head, tail, self.heading);
        if let Some(course) = self.course
            && let Some(goal) = course.goal
            && self.goal_time.is_none()
            && course.progress([com[0] - start[0], com[1] - start[1]]) >= goal
        {
            self.goal_time = Some(t);
        }
        let steady = t >= STEADY_AFTER;
        if steady && self.steady_start.is_none() {
            self.steady_start = Some((t, com, self.heading));
            self.last_cycle_com = Some((t, com));
            self.steady_energy = self.energy;
        }
        if let Some((t0, c0)) = self.last_cycle_com
            && t - t0 >= cycle
        {
            self.path_length += ((com[0] - c0[0]).powi(2) + (com[1] - c0[1]).powi(2)).sqrt();
            self.last_cycle_com = Some((t, com));
        }
        for (k, (u, q, torque, rate)) in joints.enumerate() {
            if steady {
                self.tracking_sq[k] += (u - q) * (u - q);
            }
            self.peak_torque[k] = self.peak_torque[k].max(torque.abs());
            self.energy += (torque * rate).abs() * dt;
            let [u1, u2] = self.previous_commands[k];
            if self.steps >= 2 {
                let acceleration = (u - 2.0 * u1 + u2) / (dt * dt);
                self.peak_command_acceleration[k] = self.peak_command_acceleration[k].max(acceleration.abs());
            }
            self.previous_commands[k] = [u, u1];
        }
        if steady {
            self.tracking_samples += 1;
        }
        self.steps += 1;
    }

    /// Whether the steady window has begun (the slip sums count from then).
    pub fn is_steady(&self) -> bool {
        self.steady_start.is_some()
    }

    /// Add one step's contact and link speeds to the slip sums (see [`SlipSums`]).
    pub fn record_slip(&mut self, step: SlipSums) {
        let s = &mut self.slip;
        s.contact_speed += step.contact_speed;
        s.contacts += step.contacts;
        s.link_speed += step.link_speed;
        s.links += step.links;
    }

    /// The summary so far, for a body of `length` m and a gait of `frequency` Hz.
    pub fn summary(&self, length: f64, frequency: f64) -> MetricsSummary {
        let (t0, c0, h0) = self.steady_start.unwrap_or((self.time, self.com, self.heading));
        let window = self.time - t0;
        let per = |x: f64| if window > 0.0 { x / window } else { 0.0 };
        let velocity = [per(self.com[0] - c0[0]), per(self.com[1] - c0[1])];
        let speed = velocity[0].hypot(velocity[1]);
        let travel = velocity[1].atan2(velocity[0]) - h0;
        let travel_angle = travel.sin().atan2(travel.cos()).to_degrees();
        let samples = self.tracking_samples.max(1) as f64;
        let start = self.start_com.unwrap_or(self.com);
        let distance = (self.com[0] - c0[0]).hypot(self.com[1] - c0[1]);
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
        let slip_speed = ratio(self.slip.contact_speed, self.slip.contacts as f64);
        let link_speed = ratio(self.slip.link_speed, self.slip.links as f64);
        MetricsSummary {
            course: self.course,
            progress: self.course.map(|c| c.progress([self.com[0] - start[0], self.com[1] - start[1]])),
            progress_speed: self.course.map(|c| c.progress(velocity)),
            goal_time: self.goal_time,
            cost_of_transport: ratio(self.energy - self.steady_energy, self.weight * distance),
            slip_speed,
            slip: ratio(slip_speed, link_speed),
            window,
            velocity,
            speed,
            path_speed: per(self.path_length),
            body_lengths_per_cycle: if frequency > 0.0 { speed / frequency / length } else { 0.0 },
            travel_angle,
            heading_rate: per(self.heading - h0).to_degrees(),
            tracking_rms: self.tracking_sq.iter().map(|s| (s / samples).sqrt()).collect(),
            peak_torque: self.peak_torque.clone(),
            peak_command_acceleration: self.peak_command_acceleration.clone(),
            energy: self.energy,
            com: self.com,
            heading: self.heading,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_unwraps_across_pi() {
        let h1 = unwrapped_heading([-1.0, 0.01, 0.0], [0.0; 3], 0.0);
        assert!((h1 - (std::f64::consts::PI - 0.01)).abs() < 1e-4);
        let h2 = unwrapped_heading([-1.0, -0.01, 0.0], [0.0; 3], h1);
        assert!((h2 - (std::f64::consts::PI + 0.01)).abs() < 1e-4, "{h2}");
    }
}
