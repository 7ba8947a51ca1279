//! Smooth parameter transitions.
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
//! Several transitions of one parameter form a [`Schedule`]: ordered by their
//! scheduled start `t1` (ties: declaration order), never by when a curve first
//! moves. With `s_k` the 0 → 1 curve of transition `k` and `P_{k−1}` the value
//! the earlier ones give, `p0_k = P_{k−1}(t1_k)`; for `t ≥ t1_k`,
//! `p = p0_k + (p1_k − p0_k)·s_k(t)` and the earlier ones no longer act; for
//! `t < t1_k`, `p = P_{k−1}(t) + (p1_k − p0_k)·s_k(t)` (only a Sigmoid's tail is
//! non-zero there). The value is continuous at every hand-over and every
//! transition that is not overtaken reaches its `p1`. [`ParameterSchedule`]
//! keeps such a schedule while it runs.
//!
//! A `Step` acts from the first step boundary at or after its `t1`
//! ([`Transition::on_step_grid`]), so an RK4 step never straddles its jump.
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

    /// This transition for steps of `dt` from `t = 0`: a `Step` moves to the
    /// first step boundary `n·dt ≥ t1` (a boundary within `10⁻⁹·dt` of `t1` counts
    /// as `t1`), so that no RK4 step straddles its jump; other shapes are smooth
    /// and stay as they are.
    pub fn on_step_grid(&self, dt: f64) -> Transition {
        match self.shape {
            TransitionShape::Step => {
                let n = (self.start / dt - 1e-9).ceil().max(0.0);
                Transition { start: n * dt, ..*self }
            }
            _ => *self,
        }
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
        if t >= self.transition.ends() {
            return Moving::at_rest(self.transition.to);
        }
        let change = self.change_at(t);
        Moving { value: self.from + change.value, ..change }
    }

    /// `(p1 − p0)·(s, ṡ, s̈)` at time `t`: what this transition adds to `p0`.
    pub fn change_at(&self, t: f64) -> Moving {
        let tr = &self.transition;
        if t < tr.begins() {
            return Moving::at_rest(0.0);
        }
        let jump = tr.to - self.from;
        if t >= tr.ends() {
            return Moving::at_rest(jump);
        }
        match tr.shape {
            TransitionShape::Sigmoid { .. } => {
                let a = self.steepness;
                let s = logistic(a * (t - tr.start - 0.5 * tr.duration));
                let ds = s * (1.0 - s);
                Moving {
                    value: jump * s,
                    rate: jump * a * ds,
                    acceleration: jump * a * a * ds * (1.0 - 2.0 * s),
                }
            }
            TransitionShape::Smootherstep => {
                let d = tr.duration;
                let s = (t - tr.start) / d;
                let s2 = s * s;
                Moving {
                    value: jump * s2 * s * (10.0 + s * (6.0 * s - 15.0)),
                    rate: jump * 30.0 * s2 * (s - 1.0) * (s - 1.0) / d,
                    acceleration: jump * 60.0 * s * (s - 1.0) * (2.0 * s - 1.0) / (d * d),
                }
            }
            // `begins() == ends()`: unreachable in practice, but well defined.
            TransitionShape::Step => Moving::at_rest(jump),
        }
    }
}

/// The transitions of one parameter, each with its resolved starting value:
/// `p(t)`, `ṗ(t)`, `p̈(t)` for any `t` (see the module docs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Schedule {
    /// `p0` before the first transition.
    base: f64,
    /// In schedule order, each with `p0_k = P_{k−1}(t1_k)`.
    curves: Vec<TransitionCurve>,
}

impl Schedule {
    /// Resolve `transitions`, given in schedule order (non-decreasing `t1`),
    /// from the value `base` the parameter has before them.
    pub fn resolve(base: f64, transitions: impl IntoIterator<Item = Transition>) -> Self {
        let mut curves: Vec<TransitionCurve> = Vec::new();
        for transition in transitions {
            // P_{k−1}(t1_k): at t1_k ≥ t1_{k−1} the previous transition is the one acting.
            let from = curves.last().map_or(base, |previous| previous.at(transition.start).value);
            curves.push(transition.from_value(from));
        }
        Self { base, curves }
    }

    /// The resolved transitions, in schedule order.
    pub fn curves(&self) -> &[TransitionCurve] {
        &self.curves
    }

    /// `(p, ṗ, p̈)` at `t`: the last transition with `t1 ≤ t` from its `p0` (or the
    /// base before any), plus the changes of the later ones (their tails).
    pub fn at(&self, t: f64) -> Moving {
        let started = self.curves.partition_point(|c| c.transition.start <= t);
        let (mut p, later) = match started {
            0 => (Moving::at_rest(self.base), &self.curves[..]),
            k => (self.curves[k - 1].at(t), &self.curves[k..]),
        };
        for curve in later {
            let change = curve.change_at(t);
            p.value += change.value;
            p.rate += change.rate;
            p.acceleration += change.acceleration;
        }
        p
    }

    /// Every value the transitions start from or move to, with the base.
    pub fn end_values(&self) -> impl Iterator<Item = f64> + '_ {
        std::iter::once(self.base).chain(self.curves.iter().flat_map(|c| [c.from, c.transition.to]))
    }
}

/// What [`ParameterSchedule::advance`] found.
#[derive(Clone, Debug, PartialEq)]
pub enum Advance {
    /// Nothing acts yet.
    Idle,
    /// The parameter the schedule moves is gone; every member was retired.
    Gone,
    /// Every member is over: this value holds for good.
    Finished(f64),
    /// Running: the value at `t`, and the schedule to evaluate within the step.
    Running(f64, Schedule),
}

/// A schedule of one parameter while it runs: its transitions (each with an
/// identifier `Id` of the caller's) in schedule order, and the value it starts
/// from once it acts.
///
/// Life: [`insert`](Self::insert) transitions; when one is due,
/// [`activate`](Self::activate) with the parameter's value; each step
/// [`retire`](Self::retire) what no longer acts, then evaluate
/// [`resolved`](Self::resolved). A transition inserted with a `t1` before the
/// first remaining one's is placed first and starts from that one's `p0`.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterSchedule<Id> {
    base: Option<f64>,
    members: Vec<(Id, Transition)>,
    /// The earliest instant a member's curve leaves its `p0`.
    begins: f64,
}

impl<Id> Default for ParameterSchedule<Id> {
    fn default() -> Self {
        Self { base: None, members: Vec::new(), begins: f64::INFINITY }
    }
}

impl<Id: Copy + PartialEq> ParameterSchedule<Id> {
    /// Add `transition` after every member whose `t1` is not later.
    pub fn insert(&mut self, id: Id, transition: Transition) {
        let at = self.members.partition_point(|(_, m)| m.start <= transition.start);
        self.members.insert(at, (id, transition));
        self.begins = self.begins.min(transition.begins());
    }

    /// Take member `id` out: the schedule goes on as if it had never been
    /// scheduled (the others resolved again from the same base).
    pub fn remove(&mut self, id: Id) {
        self.members.retain(|(m, _)| *m != id);
        self.begins = self.members.iter().map(|(_, m)| m.begins()).fold(f64::INFINITY, f64::min);
    }

    /// Whether `id` is a member.
    pub fn contains(&self, id: Id) -> bool {
        self.members.iter().any(|(m, _)| *m == id)
    }

    /// The members in schedule order.
    pub fn members(&self) -> &[(Id, Transition)] {
        &self.members
    }

    /// Whether the schedule acts during a step from `t` to `t + dt`: it is
    /// active, or a member's curve leaves its `p0` before the step ends. `O(1)`.
    pub fn is_due(&self, t: f64, dt: f64) -> bool {
        self.base.is_some() || self.begins < t + dt
    }

    /// Whether [`Self::activate`] was called.
    pub fn is_active(&self) -> bool {
        self.base.is_some()
    }

    /// Start acting from the parameter's current value `base`.
    pub fn activate(&mut self, base: f64) {
        self.base = Some(base);
    }

    /// Drop the members that no longer act at `t`, handing each id to
    /// `retired`: every one overtaken by a later member with `t1 ≤ t` (the
    /// first remaining one's `p0` becomes the base), then the acting one if it
    /// is over (its `p1` becomes the base). Returns the value that holds for
    /// good once no member is left (then the schedule is finished).
    pub fn retire(&mut self, t: f64, retired: impl FnMut(Id)) -> Option<f64> {
        let mut resolved = self.resolved();
        self.retire_resolved(t, &mut resolved, retired)
    }

    /// [`Self::retire`] given this schedule `resolved`, which is brought along:
    /// the dropped members' curves leave it and its base becomes the new one
    /// (the remaining curves' `p0` are the same resolved again, so nothing is
    /// resolved twice).
    fn retire_resolved(
        &mut self,
        t: f64,
        resolved: &mut Schedule,
        mut retired: impl FnMut(Id),
    ) -> Option<f64> {
        self.base?;
        let started = self.members.partition_point(|(_, m)| m.start <= t);
        if started == 0 {
            return None;
        }
        let acting = &resolved.curves[started - 1];
        let (drop, new_base) = if acting.transition.is_over(t) {
            (started, acting.transition.to)
        } else {
            (started - 1, acting.from)
        };
        if drop > 0 {
            self.members.drain(..drop).for_each(|(id, _)| retired(id));
            resolved.curves.drain(..drop);
            resolved.base = new_base;
            self.base = Some(new_base);
        }
        self.members.is_empty().then_some(new_base)
    }

    /// One step's bookkeeping at `t` for a step of `dt`: start if due, from the
    /// parameter's value `current()` (`None`: the parameter is gone), retire
    /// what no longer acts (ids to `retired`), and say what holds now.
    pub fn advance(
        &mut self,
        t: f64,
        dt: f64,
        current: impl FnOnce() -> Option<f64>,
        mut retired: impl FnMut(Id),
    ) -> Advance {
        if !self.is_due(t, dt) {
            return Advance::Idle;
        }
        if !self.is_active() {
            match current() {
                Some(value) => self.activate(value),
                None => {
                    self.members.drain(..).for_each(|(id, _)| retired(id));
                    return Advance::Gone;
                }
            }
        }
        let mut schedule = self.resolved();
        match self.retire_resolved(t, &mut schedule, &mut retired) {
            Some(end) => Advance::Finished(end),
            None => Advance::Running(schedule.at(t).value, schedule),
        }
    }

    /// The schedule with every member's `p0` (base `NaN` before activation).
    pub fn resolved(&self) -> Schedule {
        Schedule::resolve(self.base.unwrap_or(f64::NAN), self.members.iter().map(|(_, m)| *m))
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

    // ---- Schedules of several transitions of one parameter ----

    /// `(s, ṡ, s̈)` of one shape, written out again from the formulas.
    fn unit_curve(tr: &Transition, t: f64) -> (f64, f64, f64) {
        match tr.shape {
            TransitionShape::Sigmoid { steepness } => {
                let a = steepness.unwrap_or(12.0 / tr.duration);
                let x = a * (t - tr.start - tr.duration / 2.0);
                if x < -36.0 {
                    (0.0, 0.0, 0.0)
                } else if x >= 36.0 {
                    (1.0, 0.0, 0.0)
                } else {
                    let s = 1.0 / (1.0 + (-x).exp());
                    (s, a * s * (1.0 - s), a * a * s * (1.0 - s) * (1.0 - 2.0 * s))
                }
            }
            TransitionShape::Smootherstep => {
                let d = tr.duration;
                let u = ((t - tr.start) / d).clamp(0.0, 1.0);
                (
                    u.powi(3) * (6.0 * u * u - 15.0 * u + 10.0),
                    30.0 * u * u * (u - 1.0).powi(2) / d,
                    60.0 * u * (u - 1.0) * (2.0 * u - 1.0) / (d * d),
                )
            }
            TransitionShape::Step => (if t >= tr.start { 1.0 } else { 0.0 }, 0.0, 0.0),
        }
    }

    /// The schedule formula as written: `P_k(t) = p0_k + Δ_k·s_k(t)` for
    /// `t ≥ t1_k`, `P_{k−1}(t) + Δ_k·s_k(t)` before, `p0_k = P_{k−1}(t1_k)`.
    fn formula(base: f64, ordered: &[Transition], t: f64) -> (f64, f64, f64) {
        let Some((last, earlier)) = ordered.split_last() else { return (base, 0.0, 0.0) };
        let p0 = formula(base, earlier, last.start).0;
        let jump = last.to - p0;
        let (s, ds, dds) = unit_curve(last, t);
        let (v, r, a) = if t >= last.start { (p0, 0.0, 0.0) } else { formula(base, earlier, t) };
        (v + jump * s, r + jump * ds, a + jump * dds)
    }

    fn sigmoid(start: f64, duration: f64, to: f64) -> Transition {
        Transition { shape: TransitionShape::Sigmoid { steepness: None }, start, duration, to }
    }

    fn smootherstep(start: f64, duration: f64, to: f64) -> Transition {
        Transition { shape: TransitionShape::Smootherstep, start, duration, to }
    }

    #[test]
    fn a_second_sigmoid_takes_over_at_its_start_and_the_first_reaches_its_target() {
        // 0.3 → 0.55 (t1 = 3 s, D = 2 s), then → 0.2 (t1 = 7 s, D = 2 s). The second
        // one's curve first moves at 7 + 1 − 3 = 5 s, but it takes over only at 7 s.
        let schedule = Schedule::resolve(0.3, [sigmoid(3.0, 2.0, 0.55), sigmoid(7.0, 2.0, 0.2)]);
        let p = |t: f64| schedule.at(t).value;
        // At the default steepness 6/s the first curve moves from 4 − 6 = −2 s on.
        assert!((p(0.0) - 0.3).abs() < 1e-10);
        assert!((p(4.0) - 0.425).abs() < 1e-6, "midway through the first: {}", p(4.0));
        // Before 7 s: the first one's value plus the second one's tail.
        let tail = (0.2 - schedule.curves()[1].from) * logistic(6.0 * (6.5 - 8.0));
        let first = 0.3 + 0.25 * logistic(6.0 * (6.5 - 4.0));
        assert!((p(6.5) - (first + tail)).abs() < 1e-15);
        assert!((p(6.5) - 0.55).abs() < 2e-3, "0.55 is reached: {}", p(6.5));
        // The second starts from the first's value at 7 s.
        let from = schedule.curves()[1].from;
        assert!((from - (0.3 + 0.25 * logistic(18.0))).abs() < 1e-15);
        assert!((p(8.0) - (from + (0.2 - from) * 0.5)).abs() < 1e-15);
        assert_eq!(p(20.0), 0.2);
    }

    #[test]
    fn a_later_sigmoid_does_not_cancel_an_earlier_smootherstep() {
        // → 0.5 (Smootherstep at 4 s), then → 0.15 (Sigmoid at 8 s, D = 2 s, curve
        // moving from 3 s): the Smootherstep still runs, the Sigmoid then takes over.
        let schedule = Schedule::resolve(0.3, [smootherstep(4.0, 2.0, 0.5), sigmoid(8.0, 2.0, 0.15)]);
        let p = |t: f64| schedule.at(t).value;
        assert!((p(3.5) - 0.3).abs() < 1e-9, "only the Sigmoid's tail before 4 s");
        assert!((p(5.0) - 0.4).abs() < 1e-9, "the Smootherstep's midpoint");
        assert!((p(6.5) - 0.5).abs() < 1e-6, "0.5 is reached");
        assert_eq!(schedule.curves()[1].from, 0.5);
        assert_eq!(p(9.0), 0.5 + (0.15 - 0.5) * 0.5);
        assert_eq!(p(30.0), 0.15);
    }

    #[test]
    fn random_schedules_follow_the_formula() {
        // A fixed stream of schedules of 1–4 transitions of every shape.
        let mut rng = crate::random::SplitMix64(0x5eed);
        let mut next = move || rng.next_unit();
        let mut worst: f64 = 0.0;
        for _ in 0..400 {
            let count = 1 + (next() * 4.0) as usize;
            let mut list: Vec<Transition> = (0..count)
                .map(|_| {
                    let shape = match (next() * 4.0) as usize {
                        0 => TransitionShape::Sigmoid { steepness: None },
                        1 => TransitionShape::Sigmoid { steepness: Some(2.0 + 20.0 * next()) },
                        2 => TransitionShape::Smootherstep,
                        _ => TransitionShape::Step,
                    };
                    Transition {
                        shape,
                        start: 10.0 * next(),
                        duration: 0.2 + 3.0 * next(),
                        to: 4.0 * next() - 2.0,
                    }
                })
                .collect();
            list.sort_by(|a, b| a.start.total_cmp(&b.start));
            let base = 2.0 * next() - 1.0;
            let schedule = Schedule::resolve(base, list.iter().copied());
            for k in 0..200 {
                let t = -1.0 + 16.0 * k as f64 / 200.0;
                let m = schedule.at(t);
                let (v, r, a) = formula(base, &list, t);
                let scale = 1.0 + r.abs() + a.abs();
                worst = worst.max((m.value - v).abs()).max((m.rate - r).abs() / scale);
                worst = worst.max((m.acceleration - a).abs() / scale);
            }
        }
        assert!(worst < 1e-12, "largest difference from the formula: {worst:e}");
    }

    #[test]
    fn a_running_schedule_retires_what_no_longer_acts_and_keeps_its_values() {
        let list = [sigmoid(3.0, 2.0, 0.55), smootherstep(5.0, 1.0, 0.1), sigmoid(7.0, 2.0, 0.2)];
        let whole = Schedule::resolve(0.3, list);
        let mut running = ParameterSchedule::default();
        for (id, tr) in list.iter().enumerate().rev() {
            running.insert(id, *tr);
        }
        assert_eq!(running.members().iter().map(|(id, _)| *id).collect::<Vec<_>>(), [0, 1, 2]);
        // The first Sigmoid's curve moves from 4 − 36/6 = −2 s: due from the start.
        assert!(running.is_due(0.0, 0.01) && !running.is_due(-2.02, 0.01));
        let mut later = ParameterSchedule::default();
        later.insert(0, smootherstep(5.0, 1.0, 0.1));
        assert!(!later.is_due(4.99, 0.01) && later.is_due(4.995, 0.01));
        running.activate(0.3);
        let mut retired = Vec::new();
        for k in 0..1500 {
            let t = k as f64 * 0.01;
            if let Some(end) = running.retire(t, |id| retired.push(id)) {
                assert_eq!(end, 0.2);
                assert!(t >= list[2].ends());
                assert_eq!(retired, [0, 1, 2]);
                return;
            }
            assert!((running.resolved().at(t).value - whole.at(t).value).abs() < 1e-15, "at {t}");
        }
        panic!("the schedule never finished");
    }

    #[test]
    fn a_step_moves_to_the_next_step_boundary() {
        let dt = 1.0 / 240.0;
        let step = Transition { shape: TransitionShape::Step, start: 1.001, duration: 1.0, to: 1.0 };
        assert_eq!(step.on_step_grid(dt).start, 241.0 * dt);
        // On a boundary already (up to rounding): stays there.
        let on = Transition { start: 120.0 * dt * (1.0 + 1e-15), ..step };
        assert_eq!(on.on_step_grid(dt).start, 120.0 * dt);
        let smooth = smootherstep(1.001, 1.0, 1.0);
        assert_eq!(smooth.on_step_grid(dt), smooth);
    }
}
