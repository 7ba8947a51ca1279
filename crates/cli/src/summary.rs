//! The summary printed at the end of a run: per unit its frequency, locked
//! phase differences and time to lock; per joint the amplitude reached.

use std::collections::VecDeque;
use std::f64::consts::{PI, TAU};
use std::fmt::Write;

use serpens_cpg::NetworkSnapshot;
use serpens_model::network::NetworkSpec;

/// A unit counts as locked while every coupling term `|sin(θ_j − θ_i − ϕ)|`
/// of its neurons stays below this.
pub const LOCK_TOLERANCE: f64 = 1e-3;

/// How much history the summary keeps (s): enough for one period down to 0.1 Hz.
const WINDOW: f64 = 10.0;

/// Accumulates samples of a run.
#[derive(Default)]
pub struct Summary {
    /// Per unit: the last time its lock error exceeded the tolerance.
    unlocked_at: Vec<f64>,
    /// Recent `(t, snapshot)` samples.
    history: VecDeque<(f64, NetworkSnapshot)>,
}

/// Angle wrapped to `(−π, π]`.
fn wrap(angle: f64) -> f64 {
    let a = angle.rem_euclid(TAU);
    if a > PI { a - TAU } else { a }
}

impl Summary {
    /// Record one sample.
    pub fn record(&mut self, t: f64, snapshot: NetworkSnapshot, lock_errors: &[f64]) {
        self.unlocked_at.resize(lock_errors.len(), 0.0);
        for (at, &e) in self.unlocked_at.iter_mut().zip(lock_errors) {
            if e.is_nan() || e >= LOCK_TOLERANCE {
                *at = t;
            }
        }
        self.history.push_back((t, snapshot));
        while self.history.front().is_some_and(|(s, _)| *s < t - WINDOW) {
            self.history.pop_front();
        }
    }

    /// The table, for a run that ended at `t_end`.
    pub fn render(&self, spec: &NetworkSpec, t_end: f64) -> String {
        let mut out = String::new();
        let Some((_, last)) = self.history.back() else { return out };
        let first_after = |t: f64| self.history.iter().find(|(s, _)| *s >= t).unwrap_or(&self.history[0]);
        let _ = writeln!(
            out,
            "{:<12} {:>16} {:>23} {:>18}",
            "unit", "frequency (Hz)", "lag Δ (rad, measured)", "locked after (s)"
        );
        let mut frequencies = Vec::new();
        for (u, unit) in last.units.iter().enumerate() {
            let (t0, s0) = first_after(t_end - 2.0_f64.min(t_end / 2.0));
            let span = t_end - t0;
            let f = if span > 0.0 {
                (unit.rhythm_phase - s0.units[u].rhythm_phase) / span / TAU
            } else {
                f64::NAN
            };
            frequencies.push(f);
            let lags: Vec<f64> = unit.pattern_phases.windows(2).map(|w| wrap(w[0] - w[1])).collect();
            let lag = if lags.is_empty() {
                "—".to_string()
            } else {
                format!("{:.4}", Num(lags.iter().sum::<f64>() / lags.len() as f64))
            };
            let locked = match self.unlocked_at.get(u) {
                Some(&t) if t >= t_end => "not locked".to_string(),
                Some(&t) => format!("{t:.2}"),
                None => "—".to_string(),
            };
            let _ = writeln!(out, "{:<12} {:>16.4} {:>23} {:>18}", unit.name, Num(f), lag, locked);
        }
        if !spec.rhythm_couplings.is_empty() {
            let _ = writeln!(
                out,
                "\n{:<24} {:>18} {:>21}",
                "rhythm coupling", "phase bias (rad)", "measured lead (rad)"
            );
            for c in &spec.rhythm_couplings {
                let (a, b) = (&last.units[c.a], &last.units[c.b]);
                let _ = writeln!(
                    out,
                    "{:<24} {:>18.4} {:>21.4}",
                    format!("{} → {}", a.name, b.name),
                    Num(c.phase_bias),
                    Num(wrap(b.rhythm_phase - a.rhythm_phase))
                );
            }
        }
        let _ = writeln!(
            out,
            "\n{:<16} {:>17} {:>14}   (joint command u over the last period)",
            "joint", "amplitude (rad)", "offset (rad)"
        );
        for (u, unit) in last.units.iter().enumerate() {
            let period = if frequencies[u] > 0.05 { 1.0 / frequencies[u] } else { 2.0 };
            for k in 0..unit.commands.len() {
                let values = self
                    .history
                    .iter()
                    .filter(|(s, _)| *s >= t_end - period - 1e-9)
                    .map(|(_, s)| s.units[u].commands[k]);
                let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
                let _ = writeln!(
                    out,
                    "{:<16} {:>17.4} {:>14.4}",
                    format!("{}[{k}]", unit.name),
                    Num((hi - lo) / 2.0),
                    Num((hi + lo) / 2.0)
                );
            }
        }
        out
    }
}

/// The gait metrics table of a run with physics.
pub fn render_metrics(
    m: &serpens_physics::MetricsSummary,
    spec: &NetworkSpec,
    body: &serpens_model::body::BodySpec,
) -> String {
    let mut out = String::new();
    let _ =
        writeln!(out, "gait (steady window of {:.1} s, after {} s)", m.window, serpens_physics::STEADY_AFTER);
    let _ = writeln!(
        out,
        "  mean velocity     {:.4} m/s ({:.1} mm/s), {:.3} body lengths per cycle",
        Num(m.speed),
        Num(1e3 * m.speed),
        Num(m.body_lengths_per_cycle)
    );
    let _ =
        writeln!(out, "  path speed        {:.1} mm/s (COM path sampled once per cycle)", 1e3 * m.path_speed);
    let _ = writeln!(
        out,
        "  direction         {:+.1}° from the body axis (0 = towards the head, ±90 = sideways)",
        Num(m.travel_angle)
    );
    let _ = writeln!(out, "  heading rate      {:+.2} °/s", Num(m.heading_rate));
    let _ = writeln!(
        out,
        "  final COM         ({:.3}, {:.3}, {:.3}) m, heading {:.1}°",
        Num(m.com[0]),
        Num(m.com[1]),
        Num(m.com[2]),
        Num(m.heading.to_degrees())
    );
    let _ = writeln!(out, "  energy            {:.3} J", m.energy);
    let _ = writeln!(
        out,
        "  cost of transport {:.3} (energy / (m·g·displacement) over the steady window)",
        Num(m.cost_of_transport)
    );
    let _ = if m.slip_speed.is_nan() {
        writeln!(out, "  slip              — (no contact point pressed on the ground)")
    } else {
        writeln!(
            out,
            "  slip              {:.3} (contact points slide at {:.1} mm/s, over the links' mean speed)",
            Num(m.slip),
            Num(1e3 * m.slip_speed)
        )
    };
    if let (Some(progress), Some(rate), Some(course)) = (m.progress, m.progress_speed, m.course) {
        let goal = match (course.goal, m.goal_time) {
            (Some(goal), Some(t)) => format!(", goal line at {goal} m crossed at {t:.2} s"),
            (Some(goal), None) => format!(", goal line at {goal} m not reached"),
            (None, _) => String::new(),
        };
        let _ = writeln!(
            out,
            "  progress          {:.3} m along {:.1}° ({:.1} mm/s in the steady window){goal}",
            Num(progress),
            Num(course.direction.to_degrees()),
            Num(1e3 * rate)
        );
    }
    let _ = writeln!(
        out,
        "\n{:<16} {:>20} {:>21} {:>26}",
        "joint", "tracking RMS (rad)", "peak |torque| (N·m)", "peak |d²u/dt²| (rad/s²)"
    );
    for (j, joint) in body.joints.iter().enumerate() {
        let _ = writeln!(
            out,
            "{:<16} {:>20.4} {:>21.3} {:>26.3}",
            format!("{}[{}]", spec.units[joint.unit].name, joint.index),
            m.tracking_rms[j],
            m.peak_torque[j],
            m.peak_command_acceleration[j]
        );
    }
    out
}

/// A number for the tables: formatted as `f64` with the given width,
/// precision and sign flag, except that a value that rounds to zero prints
/// as `0.0000`, never `-0.0000`.
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let scale = 10f64.powi(f.precision().unwrap_or(6) as i32);
        let v = if (self.0 * scale).round() == 0.0 { 0.0 } else { self.0 };
        std::fmt::Display::fmt(&v, f)
    }
}

/// The work each fluid medium (water, mud) did on a robot's links over the
/// run, and its size against the motors' energy `motor_energy` (J); empty
/// without such media.
pub fn render_media(work: &[f64], media: &[serpens_model::media::MediumRegion], motor_energy: f64) -> String {
    let mut out = String::new();
    let fluids: Vec<(usize, &serpens_model::media::MediumRegion)> =
        media.iter().enumerate().filter(|(_, m)| m.medium.is_fluid()).collect();
    if fluids.is_empty() {
        return out;
    }
    let _ = writeln!(out, "\nmedia (work on the links over the run; negative: energy taken from the robot)");
    for (r, m) in fluids {
        let w = work.get(r).copied().unwrap_or(0.0);
        let share = if motor_energy > 0.0 {
            format!(" ({:.1} % of the motors' energy)", 100.0 * w.abs() / motor_energy)
        } else {
            String::new()
        };
        let _ = writeln!(out, "  media[{r}] {:<6} {}: {:+.3} J{share}", m.medium.kind(), m.region, Num(w));
    }
    out
}

/// When each trigger fired (empty without triggers).
pub fn render_triggers(fired: &[(String, Option<f64>)]) -> String {
    let mut out = String::new();
    for (name, at) in fired {
        let _ = match at {
            Some(t) => writeln!(out, "  {name} fired at {t:.3} s (the head entered its region)"),
            None => writeln!(out, "  {name} did not fire (the head never entered its region)"),
        };
    }
    if out.is_empty() { out } else { format!("\ntriggers\n{out}") }
}

#[cfg(test)]
mod tests {
    use super::Num;

    #[test]
    fn no_negative_zero_in_tables() {
        assert_eq!(format!("{:>10.4}", Num(-0.00001)), "    0.0000");
        assert_eq!(format!("{:+.1}", Num(-0.01)), "+0.0");
        assert_eq!(format!("{:.4}", Num(-0.5)), "-0.5000");
    }
}
