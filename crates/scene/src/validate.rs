//! Semantic checks of a parsed scene: every problem, each with its field path.

use std::collections::BTreeMap;

use serpens_model::network::SpecError;
use serpens_model::network::{JointParameter, UnitParameter};

use crate::SceneError;
use crate::schema::*;

/// The largest unit a scene may declare (a guard against typos such as
/// `joints: 60000000`, which would try to allocate gigabytes).
pub const MAX_JOINTS: usize = 100_000;

/// Most joints a scene may have over all its units (a guard against memory
/// exhaustion: each costs kilobytes in the network, the body and the kernel).
pub const MAX_TOTAL_JOINTS: usize = 100_000;

/// Most joints of a robot whose joints are a multibody (the default): its
/// dense mass matrix, inverse and per-link jacobians take about
/// `127 B · joints²` (measured: 134 MB at 1 000 joints, 509 MB at 2 000), and
/// its step time grows faster still. Longer chains run as impulse joints.
pub const MAX_MULTIBODY_JOINTS: usize = 2_000;

/// Most parameter schedules a scene's transitions may expand to: a unit's
/// transition moves its rhythm neuron and every joint of the unit, each a
/// schedule of about half a kilobyte, so this bounds their memory (≈ 0.5 GB)
/// before any is made.
pub const MAX_SCHEDULES: usize = 1_000_000;

/// About how many bytes one parameter schedule takes (transition, curve, queue
/// entry): 421 MB of resident memory for 800 020 of them, measured.
const SCHEDULE_BYTES: usize = 530;

/// Collects problems with their paths.
struct Problems(Vec<SceneError>);

impl Problems {
    fn add(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.0.push(SceneError::Semantic(SpecError { path: path.into(), message: message.into() }));
    }

    fn finite(&mut self, path: impl Into<String>, value: f64) -> bool {
        let ok = value.is_finite();
        if !ok {
            self.add(path, format!("must be a finite number, got {}", serpens_model::readable(value)));
        }
        ok
    }

    fn positive(&mut self, path: impl Into<String>, value: f64, unit: &str) {
        let path = path.into();
        if self.finite(path.clone(), value) && value <= 0.0 {
            self.add(path, format!("must be > 0{unit}, got {}", serpens_model::readable(value)));
        }
    }

    fn non_negative(&mut self, path: impl Into<String>, value: f64, unit: &str) {
        let path = path.into();
        if self.finite(path.clone(), value) && value < 0.0 {
            self.add(path, format!("must be ≥ 0{unit}, got {}", serpens_model::readable(value)));
        }
    }

    /// `lo ≤ value ≤ hi` (finite), else a problem naming the range.
    fn within(&mut self, path: impl Into<String>, value: f64, lo: f64, hi: f64, unit: &str) {
        let path = path.into();
        if self.finite(path.clone(), value) && !(lo..=hi).contains(&value) {
            let r = serpens_model::readable;
            self.add(path, format!("must be {} … {}{unit}, got {}", r(lo), r(hi), r(value)));
        }
    }

    fn motoneuron(&mut self, at: &str, m: &serpens_model::dmp::DmpGains) {
        self.positive(format!("{at}.tau"), m.tau, " s");
        self.positive(format!("{at}.alpha"), m.alpha, "");
    }

    fn harmonics(&mut self, at: &str, list: &[HarmonicSettings]) {
        for (h, harmonic) in list.iter().enumerate() {
            if harmonic.order == 0 {
                self.add(format!("{at}[{h}].order"), "must be ≥ 1");
            }
            self.finite(format!("{at}[{h}].sin"), harmonic.sin);
            self.finite(format!("{at}[{h}].cos"), harmonic.cos);
        }
    }
}

/// The RGL couplings in force: the file's, or consecutive units with `w = 80`, `ϕ = 0`.
pub(crate) fn couplings(file: &SceneFile) -> Vec<CouplingSettings> {
    file.couplings.clone().unwrap_or_else(|| {
        file.units
            .windows(2)
            .map(|w| CouplingSettings {
                between: (w[0].name.clone(), w[1].name.clone()),
                weight: serpens_model::network::DEFAULT_WEIGHT,
                phase_bias: 0.0,
            })
            .collect()
    })
}

/// Unit index of every joint from head to tail (assumes a valid file).
pub(crate) fn joint_order(file: &SceneFile) -> Vec<usize> {
    match &file.body.order {
        Some(names) => names.iter().filter_map(|n| file.units.iter().position(|u| &u.name == n)).collect(),
        None => {
            let counts: Vec<usize> = file.units.iter().map(|u| u.joints).collect();
            serpens_model::body::interleaved_units(&counts)
        }
    }
}

/// Why a unit or robot name cannot name CSV columns (`rgl.<unit>.theta`,
/// `<robot>.…`), if it cannot: a comma, a quote or a line break would
/// split or break the header.
pub(crate) fn unfit_for_columns(name: &str) -> Option<String> {
    name.chars().find(|c| matches!(c, ',' | '"') || c.is_control()).map(|c| {
        let what = if c.is_control() { "a control character " } else { "" };
        format!(
            "`{}` must not contain {what}{c:?}: names are printed and become CSV column names",
            name.escape_debug()
        )
    })
}

/// Every semantic problem of `file`, each with its field path, in the file's order.
pub(crate) fn validate(file: &SceneFile) -> Vec<SceneError> {
    let mut problems = Problems(Vec::new());
    let p = &mut problems;
    let unit_index: BTreeMap<&str, usize> =
        file.units.iter().enumerate().rev().map(|(i, u)| (u.name.as_str(), i)).collect();
    let couplings = couplings(file);
    check_simulation(p, file);
    check_name(p, file);
    check_size(p, file);
    check_robots(p, file);
    check_units(p, file, &unit_index);
    check_couplings(p, file, &unit_index);
    p.positive("mask.steepness", file.mask.steepness, " 1/s");
    p.finite("mask.midpoint", file.mask.midpoint);
    check_body(p, file, &unit_index);
    check_transitions(p, file, &unit_index, &couplings);
    check_triggers(p, file, &unit_index, &couplings);
    check_feedback(p, file, &unit_index, &couplings);
    check_phase_feedback(p, file, &unit_index);
    check_names(p, file);
    ground(p, &file.ground);
    check_media(p, file);
    check_course(p, file);
    problems.0
}

/// Check the step and the run's duration.
fn check_simulation(p: &mut Problems, file: &SceneFile) {
    let sim = &file.simulation;
    p.positive("simulation.dt", sim.dt, " s");
    p.positive("simulation.duration", sim.duration, " s");
    if sim.dt.is_finite() && sim.duration.is_finite() && sim.dt > sim.duration && sim.duration > 0.0 {
        let (dt, duration) = (serpens_model::readable(sim.dt), serpens_model::readable(sim.duration));
        p.add("simulation.dt", format!("{dt} s is longer than the whole run ({duration} s)"));
    }
}

/// Check the scene's name: printed, naming the recording and, in an
/// optimization's log, its columns.
fn check_name(p: &mut Problems, file: &SceneFile) {
    if let Some(name) = &file.name {
        if name.trim().is_empty() {
            p.add("name", "must not be empty");
        } else if let Some(problem) = unfit_for_columns(name) {
            // The scene's name is printed, names the recording and, in an
            // optimization's log, its columns (`<scene>.<term>`).
            p.add("name", problem);
        }
    }
}

/// Check how many joints and units, within what memory allows.
fn check_size(p: &mut Problems, file: &SceneFile) {
    let total_joints = file.units.iter().map(|u| u.joints).fold(0usize, usize::saturating_add);
    // (A unit beyond MAX_JOINTS is reported on its own.)
    if total_joints > MAX_TOTAL_JOINTS && file.units.iter().all(|u| u.joints <= MAX_JOINTS) {
        p.add(
            "units",
            format!("at most {MAX_TOTAL_JOINTS} joints in all, got {total_joints} (memory grows with each)"),
        );
    } else if file.simulation.physics
        && file.body.joints == serpens_model::body::JointModel::Multibody
        && total_joints > MAX_MULTIBODY_JOINTS
        && file.units.iter().all(|u| u.joints <= MAX_JOINTS)
    {
        // Refused before the body is built: its memory grows as the square.
        let gigabytes = 127.0 * (total_joints as f64).powi(2) / 1e9;
        p.add(
            "body.joints",
            format!(
                "a multibody of {total_joints} joints would need about {gigabytes:.1} GB (it grows as the square of the joints); at most {MAX_MULTIBODY_JOINTS}: use `joints: Impulse` for longer chains"
            ),
        );
    }

    if file.units.len() > MAX_JOINTS {
        p.add("units", format!("at most {MAX_JOINTS} units, got {}", file.units.len()));
    }
    let own_robot_used = file.robots.as_ref().is_none_or(|r| r.iter().any(|r| r.scene.is_none()));
    if file.units.is_empty() && own_robot_used {
        p.add("units", "a scene needs at least one functional unit");
    }
}

/// Check the robots placed (names, poses, scene files).
fn check_robots(p: &mut Problems, file: &SceneFile) {
    if let Some(robots) = &file.robots {
        if robots.is_empty() {
            p.add("robots", "must place at least one robot (leave it out for one robot at the origin)");
        }
        for (i, r) in robots.iter().enumerate() {
            let at = format!("robots[{i}]");
            if r.name.trim().is_empty() {
                p.add(format!("{at}.name"), "must not be empty");
            } else if let Some(why) = unfit_for_columns(&r.name) {
                p.add(format!("{at}.name"), why);
            } else if let Some(j) = robots[..i].iter().position(|o| o.name == r.name) {
                p.add(format!("{at}.name"), format!("duplicate robot name `{}` (also robots[{j}])", r.name));
            }
            if !(r.origin.0.is_finite() && r.origin.1.is_finite()) {
                p.add(
                    format!("{at}.origin"),
                    format!("must be finite, got ({}, {})", r.origin.0, r.origin.1),
                );
            }
            p.finite(format!("{at}.heading"), r.heading);
            if r.scene.as_ref().is_some_and(|s| s.trim().is_empty()) {
                p.add(format!("{at}.scene"), "must name a scene file");
            }
        }
    }
}

/// Check every unit: name, joints, axis, rhythm, shape, motoneuron, overrides.
fn check_units(p: &mut Problems, file: &SceneFile, unit_index: &BTreeMap<&str, usize>) {
    for (u, unit) in file.units.iter().enumerate() {
        let at = format!("units[{u}]");
        if unit.name.trim().is_empty() {
            p.add(format!("{at}.name"), "must not be empty");
        } else if let Some(why) = unfit_for_columns(&unit.name) {
            p.add(format!("{at}.name"), why);
        } else if unit_index[unit.name.as_str()] != u {
            p.add(
                format!("{at}.name"),
                format!(
                    "duplicate unit name `{}` (also units[{}])",
                    unit.name,
                    unit_index[unit.name.as_str()]
                ),
            );
        }
        if unit.joints == 0 {
            p.add(format!("{at}.joints"), format!("unit `{}` has no joints (an empty unit)", unit.name));
        } else if unit.joints > MAX_JOINTS {
            p.add(
                format!("{at}.joints"),
                format!("at most {MAX_JOINTS} joints per unit, got {}", unit.joints),
            );
        }
        if let JointAxis::Vector(x, y, z) = unit.axis {
            let finite = [x, y, z].iter().all(|v| v.is_finite());
            if !finite || x * x + y * y + z * z < 1e-18 {
                p.add(
                    format!("{at}.axis"),
                    format!("must be a finite, non-zero vector, got ({x}, {y}, {z})"),
                );
            }
        }
        p.non_negative(format!("{at}.frequency"), unit.frequency, " Hz");
        p.non_negative(format!("{at}.weight"), unit.weight, "");
        if let Some(w) = unit.drive_weight {
            p.non_negative(format!("{at}.drive_weight"), w, "");
        }
        p.finite(format!("{at}.drive_phase_bias"), unit.drive_phase_bias);
        for (field, value) in [("lag", unit.lag), ("amplitude", unit.amplitude), ("offset", unit.offset)] {
            if let Some(v) = value {
                p.finite(format!("{at}.{field}"), v);
                if unit.shape.is_some() {
                    p.add(
                        format!("{at}.{field}"),
                        "give either `shape` or `amplitude`/`lag`/`offset`, not both",
                    );
                }
            }
        }
        if let Some(s) = unit.shape {
            for (field, v) in [("a", s.a), ("b", s.b), ("c", s.c)] {
                p.finite(format!("{at}.shape.{field}"), v);
            }
        }
        p.harmonics(&format!("{at}.harmonics"), &unit.harmonics);
        p.motoneuron(&format!("{at}.motoneuron"), &unit.motoneuron);
        if let Some(phase) = unit.initial_phase {
            p.finite(format!("{at}.initial_phase"), phase);
        }
        joint_overrides(p, &at, unit);
    }
}

/// Check the rhythm couplings the file gives (the default ones are made
/// from the units themselves).
fn check_couplings(p: &mut Problems, file: &SceneFile, unit_index: &BTreeMap<&str, usize>) {
    let known = |name: &str| unit_index.contains_key(name);
    // Only the couplings the file gives need checking; the default ones are
    // made from the units themselves.
    let given = file.couplings.as_deref().unwrap_or(&[]);
    for (i, c) in given.iter().enumerate() {
        let at = format!("couplings[{i}]");
        for name in [&c.between.0, &c.between.1] {
            if !known(name) {
                p.add(format!("{at}.between"), format!("unknown unit `{name}`"));
            }
        }
        if c.between.0 == c.between.1 {
            p.add(format!("{at}.between"), format!("a unit cannot be coupled to itself (`{}`)", c.between.0));
        }
        let same = |o: &CouplingSettings| {
            (&o.between.0, &o.between.1) == (&c.between.0, &c.between.1)
                || (&o.between.0, &o.between.1) == (&c.between.1, &c.between.0)
        };
        if let Some(j) = given[..i].iter().position(same) {
            p.add(format!("{at}.between"), format!("these units are already coupled by couplings[{j}]"));
        }
        p.non_negative(format!("{at}.weight"), c.weight, "");
        p.finite(format!("{at}.phase_bias"), c.phase_bias);
    }
}

/// Check the body: links, motors, limits, solver, series elastics, friction.
fn check_body(p: &mut Problems, file: &SceneFile, unit_index: &BTreeMap<&str, usize>) {
    let body = &file.body;
    body_order(p, file, unit_index);
    for (field, v) in [("length", body.link.length), ("width", body.link.width), ("height", body.link.height)]
    {
        p.positive(format!("body.link.{field}"), v, " m");
    }
    p.positive("body.link.mass", body.link.mass, " kg");
    p.non_negative("body.motor.stiffness", body.motor.stiffness, " N·m/rad");
    p.non_negative("body.motor.damping", body.motor.damping, " N·m·s/rad");
    p.positive("body.motor.max_torque", body.motor.max_torque, " N·m");
    if p.finite("body.joint_limit", body.joint_limit)
        && !(body.joint_limit > 0.0 && body.joint_limit <= std::f64::consts::PI)
    {
        p.add("body.joint_limit", format!("must be in (0, π] rad, got {}", body.joint_limit));
    }
    for (field, n) in [("solver_iterations", body.solver_iterations), ("pgs_iterations", body.pgs_iterations)]
    {
        if let Some(n) = n
            && !(1..=64).contains(&n)
        {
            p.add(format!("body.{field}"), format!("must be 1 to 64, got {n}"));
        }
    }
    for (i, e) in body.series_elastic.iter().enumerate() {
        let at = format!("body.series_elastic[{i}]");
        p.positive(format!("{at}.stiffness"), e.stiffness, " N·m/rad");
        p.non_negative(format!("{at}.damping"), e.damping, " N·m·s/rad");
        match (&e.unit, e.joint) {
            (None, Some(_)) => p.add(format!("{at}.joint"), "names a joint of which unit? give `unit` too"),
            (Some(name), joint) => match file.units.iter().find(|u| &u.name == name) {
                None => p.add(format!("{at}.unit"), format!("no unit is named `{name}`")),
                Some(unit) => {
                    if let Some(k) = joint.filter(|&k| k >= unit.joints) {
                        p.add(
                            format!("{at}.joint"),
                            format!(
                                "unit `{name}` has {} joints (0 to {}), got {k}",
                                unit.joints,
                                unit.joints.saturating_sub(1)
                            ),
                        );
                    }
                }
            },
            (None, None) => {}
        }
    }
    p.non_negative("body.friction.coefficient", body.friction.coefficient, "");
    if let Some(a) = body.friction.anisotropic {
        p.non_negative("body.friction.anisotropic.normal", a.normal, "");
        p.non_negative("body.friction.anisotropic.tangential", a.tangential, "");
    }
}

/// Check the transitions: their memory, times, shapes, targets and values.
fn check_transitions(
    p: &mut Problems,
    file: &SceneFile,
    unit_index: &BTreeMap<&str, usize>,
    couplings: &[CouplingSettings],
) {
    // The memory the transitions will take, estimated from what each fans out to.
    let schedules = file
        .transitions
        .iter()
        .map(|t| match &t.target {
            NamedParameter::Unit(name, _) => {
                file.units.iter().find(|u| &u.name == name).map_or(1, |u| u.joints.saturating_add(1))
            }
            _ => 1,
        })
        .fold(0usize, usize::saturating_add);
    if schedules > MAX_SCHEDULES {
        p.add(
            "transitions",
            format!(
                "{} transitions move {schedules} parameters (about {} MB); a scene may schedule at most {MAX_SCHEDULES}",
                file.transitions.len(),
                schedules.saturating_mul(SCHEDULE_BYTES) / 1_000_000
            ),
        );
    }
    for (i, t) in file.transitions.iter().enumerate() {
        check_transition(p, &format!("transitions[{i}]"), t, file, unit_index, couplings);
    }
}

/// Check one transition (of `transitions` or of a trigger) at `at`.
fn check_transition(
    p: &mut Problems,
    at: &str,
    t: &TransitionSettings,
    file: &SceneFile,
    unit_index: &BTreeMap<&str, usize>,
    couplings: &[CouplingSettings],
) {
    p.finite(format!("{at}.to"), t.to);
    p.non_negative(format!("{at}.start"), t.start, " s");
    p.positive(format!("{at}.duration"), t.duration, " s");
    if let Some(a) = t.steepness {
        p.positive(format!("{at}.steepness"), a, " 1/s");
        if t.shape != ShapeSettings::Sigmoid {
            p.add(format!("{at}.steepness"), "only a Sigmoid transition has a steepness");
        }
    }
    let (positive, non_negative) =
        check_target(p, &format!("{at}.target"), &t.target, file, unit_index, couplings);
    if t.to.is_finite() {
        if positive && t.to <= 0.0 {
            p.add(format!("{at}.to"), format!("τ and α must stay > 0, got {}", t.to));
        }
        if non_negative && t.to < 0.0 {
            p.add(format!("{at}.to"), format!("must stay ≥ 0, got {}", t.to));
        }
    }
}

/// Check the triggers: a region that exists, physics, their transitions.
fn check_triggers(
    p: &mut Problems,
    file: &SceneFile,
    unit_index: &BTreeMap<&str, usize>,
    couplings: &[CouplingSettings],
) {
    for (i, trigger) in file.triggers.iter().enumerate() {
        let at = format!("triggers[{i}]");
        if !file.simulation.physics {
            p.add(&at, "a trigger needs the robot's head: simulation.physics is false");
        }
        let TriggerCondition::HeadEnters(region) = trigger.when;
        if region >= file.media.len() {
            let n = file.media.len();
            p.add(
                format!("{at}.when"),
                format!("names media[{region}], but the scene has {n} media regions"),
            );
        }
        if trigger.transitions.is_empty() {
            p.add(format!("{at}.transitions"), "a trigger needs at least one transition");
        }
        for (j, t) in trigger.transitions.iter().enumerate() {
            check_transition(p, &format!("{at}.transitions[{j}]"), t, file, unit_index, couplings);
        }
    }
}

/// Check the feedback controllers: targets, gains, bounds, periods, signals.
fn check_feedback(
    p: &mut Problems,
    file: &SceneFile,
    unit_index: &BTreeMap<&str, usize>,
    couplings: &[CouplingSettings],
) {
    for (i, f) in file.feedback.iter().enumerate() {
        let at = format!("feedback[{i}]");
        if !file.simulation.physics {
            p.add(&at, "feedback needs the robot's sensors: simulation.physics is false");
        }
        check_target(p, &format!("{at}.output"), &f.output, file, unit_index, couplings);
        for (field, value) in [("kp", f.kp), ("ki", f.ki), ("min", f.min), ("max", f.max)] {
            p.finite(format!("{at}.{field}"), value);
        }
        if f.min.is_finite() && f.max.is_finite() && f.min >= f.max {
            p.add(format!("{at}.max"), format!("must be greater than min ({}), got {}", f.min, f.max));
        }
        if let Some(rate) = f.max_rate {
            p.positive(format!("{at}.max_rate"), rate, " per s");
        }
        p.positive(format!("{at}.period"), f.period, " s");
        if f.period.is_finite() && f.period > 0.0 && f.period < file.simulation.dt {
            p.add(
                format!("{at}.period"),
                format!("must be at least one step (dt = {} s)", file.simulation.dt),
            );
        }
        p.non_negative(format!("{at}.start"), f.start, " s");
        match f.signal {
            SignalSettings::HoldHeading => {}
            SignalSettings::Heading(h) => {
                p.finite(format!("{at}.signal"), h);
            }
            SignalSettings::Target(x, y) => {
                if !(x.is_finite() && y.is_finite()) {
                    p.add(format!("{at}.signal"), format!("the target point must be finite, got ({x}, {y})"));
                }
            }
        }
    }
}

/// Check the phase feedbacks: their units, gains and time constants.
fn check_phase_feedback(p: &mut Problems, file: &SceneFile, unit_index: &BTreeMap<&str, usize>) {
    for (i, f) in file.phase_feedback.iter().enumerate() {
        let at = format!("phase_feedback[{i}]");
        if !file.simulation.physics {
            p.add(&at, "phase feedback needs the robot's sensors: simulation.physics is false");
        }
        for (k, name) in f.units.iter().flatten().enumerate() {
            if !unit_index.contains_key(name.as_str()) {
                p.add(format!("{at}.units[{k}]"), format!("unknown unit `{name}`"));
            } else if f.units.iter().flatten().take(k).any(|n| n == name) {
                p.add(format!("{at}.units[{k}]"), format!("unit `{name}` is listed twice"));
            }
        }
        if f.units.as_ref().is_some_and(|u| u.is_empty()) {
            p.add(format!("{at}.units"), "must name at least one unit (leave it out for every unit)");
        }
        p.finite(format!("{at}.sigma"), f.sigma);
        p.positive(format!("{at}.time_constant"), f.time_constant, " s");
        p.non_negative(format!("{at}.start"), f.start, " s");
    }
}

/// Check every feedback's name fit for columns and unique.
fn check_names(p: &mut Problems, file: &SceneFile) {
    let names = feedback_names(file);
    for (k, (name, at)) in names.iter().enumerate() {
        if let Some(why) = unfit_for_columns(name) {
            p.add(format!("{at}.name"), why);
        } else if let Some((_, first)) = names[..k].iter().find(|(n, _)| n == name) {
            p.add(format!("{at}.name"), format!("`{name}` names {first} already"));
        }
    }
}

/// Check the course: a finite direction, a positive goal distance.
fn check_course(p: &mut Problems, file: &SceneFile) {
    if let Some(course) = &file.course {
        p.finite("course.direction", course.direction);
        if let Some(goal) = course.goal {
            p.positive("course.goal", goal, " m");
        }
    }
}

/// Check that `body.order` names each unit as often as it has joints.
fn body_order(p: &mut Problems, file: &SceneFile, unit_index: &BTreeMap<&str, usize>) {
    let body = &file.body;
    if let Some(order) = &body.order {
        let mut counts = vec![0usize; file.units.len()];
        for (k, name) in order.iter().enumerate() {
            match unit_index.get(name.as_str()) {
                None => p.add(format!("body.order[{k}]"), format!("unknown unit `{name}`")),
                Some(&u) => {
                    counts[u] += 1;
                    if counts[u] == file.units[u].joints + 1 {
                        p.add(
                            format!("body.order[{k}]"),
                            format!(
                                "unit `{name}` has only {} joints, but body.order names it more often",
                                file.units[u].joints
                            ),
                        );
                    }
                }
            }
        }
        for (u, unit) in file.units.iter().enumerate() {
            if counts[u] < unit.joints {
                p.add(
                    "body.order",
                    format!(
                        "names unit `{}` {} times, but it has {} joints",
                        unit.name, counts[u], unit.joints
                    ),
                );
            }
        }
    }
}

/// Check a unit's per-joint overrides (`at`: the unit's field path).
fn joint_overrides(p: &mut Problems, at: &str, unit: &UnitSettings) {
    for (&k, o) in &unit.overrides {
        let at = format!("{at}.overrides[{k}]");
        if k >= unit.joints {
            p.add(
                at.clone(),
                format!(
                    "unit `{}` has {} joints (0 to {})",
                    unit.name,
                    unit.joints,
                    unit.joints.saturating_sub(1)
                ),
            );
        }
        for (field, value) in [
            ("amplitude", o.amplitude),
            ("offset", o.offset),
            ("initial_phase", o.initial_phase),
            ("lag", o.lag),
            ("initial_y", o.initial_y),
            ("initial_z", o.initial_z),
        ] {
            if let Some(v) = value {
                p.finite(format!("{at}.{field}"), v);
            }
        }
        if let Some(w) = o.weight {
            p.non_negative(format!("{at}.weight"), w, "");
        }
        if k == 0 && (o.weight.is_some() || o.lag.is_some()) {
            p.add(
                format!("{at}.{}", if o.weight.is_some() { "weight" } else { "lag" }),
                "joint 0 has no previous joint in its unit; its drive from the RGL neuron is the unit's `drive_weight` and `drive_phase_bias`".to_string(),
            );
        }
        if let Some(f) = o.frequency {
            p.non_negative(format!("{at}.frequency"), f, " Hz");
        }
        if let Some(h) = &o.harmonics {
            p.harmonics(&format!("{at}.harmonics"), h);
        }
        if let Some(m) = &o.motoneuron {
            p.motoneuron(&format!("{at}.motoneuron"), &m.over(unit.motoneuron));
        }
    }
}

/// Every feedback's name (its own, else `feedback<i>` or `phase<i>`) and
/// its field path, controllers first.
pub(crate) fn feedback_names(file: &SceneFile) -> Vec<(String, String)> {
    let controllers =
        file.feedback.iter().enumerate().map(|(i, f)| {
            (f.name.clone().unwrap_or_else(|| format!("feedback{i}")), format!("feedback[{i}]"))
        });
    let phase = file.phase_feedback.iter().enumerate().map(|(i, f)| {
        (f.name.clone().unwrap_or_else(|| format!("phase{i}")), format!("phase_feedback[{i}]"))
    });
    controllers.chain(phase).collect()
}

/// Check that a transition's or a controller's target names a unit, joint or
/// coupling of the file (errors at `field`); returns whether its values
/// must be `> 0` (τ, α) and whether `≥ 0` (frequencies, weights).
fn check_target(
    p: &mut Problems,
    field: &str,
    target: &NamedParameter,
    file: &SceneFile,
    unit_index: &BTreeMap<&str, usize>,
    couplings: &[CouplingSettings],
) -> (bool, bool) {
    let known = |name: &str| unit_index.contains_key(name);
    match target {
        NamedParameter::Unit(name, _) => {
            if !known(name) {
                p.add(field.to_string(), format!("unknown unit `{name}`"));
            }
        }
        NamedParameter::Joint(name, k, parameter) => {
            match unit_index.get(name.as_str()) {
                None => p.add(field.to_string(), format!("unknown unit `{name}`")),
                Some(&u) if *k >= file.units[u].joints => p.add(
                    field.to_string(),
                    format!("unit `{name}` has no joint {k} (it has {} joints)", file.units[u].joints),
                ),
                Some(_) => {}
            }
            if *k == 0 && matches!(parameter, JointParameter::Weight | JointParameter::Lag) {
                p.add(
                    field.to_string(),
                    format!("joint 0 has no previous joint in its unit: `{parameter:?}` names the pair of a joint ≥ 1 with the one before it (the drive from the RGL neuron is the unit's `DriveWeight`, `DrivePhaseBias`)"),
                );
            }
        }
        NamedParameter::Coupling(a, b, _) => {
            let exists = couplings.iter().any(|c| (&c.between.0, &c.between.1) == (a, b));
            if !exists {
                let reversed = couplings.iter().any(|c| (&c.between.0, &c.between.1) == (b, a));
                let hint = if reversed {
                    format!(" (there is one between (\"{b}\", \"{a}\"): name it in that order)")
                } else {
                    String::new()
                };
                p.add(field.to_string(), format!("no coupling between (\"{a}\", \"{b}\"){hint}"));
            }
        }
        NamedParameter::Mask(_) => {}
    }
    value_bounds(target)
}

/// Whether a target's values must be `> 0` (τ, α, the mask's steepness) and
/// whether `≥ 0` (frequencies, weights), for transitions, controllers and
/// sweep axes alike.
pub(crate) fn value_bounds(target: &NamedParameter) -> (bool, bool) {
    use serpens_model::network::{CouplingParameter, MaskParameter};
    match target {
        NamedParameter::Unit(_, parameter) => (
            matches!(parameter, UnitParameter::TimeConstant | UnitParameter::Gain),
            matches!(
                parameter,
                UnitParameter::Frequency
                    | UnitParameter::RhythmFrequency
                    | UnitParameter::Weight
                    | UnitParameter::DriveWeight
            ),
        ),
        NamedParameter::Joint(_, _, parameter) => (
            matches!(parameter, JointParameter::TimeConstant | JointParameter::Gain),
            matches!(parameter, JointParameter::Frequency | JointParameter::Weight),
        ),
        NamedParameter::Coupling(_, _, parameter) => (false, *parameter == CouplingParameter::Weight),
        NamedParameter::Mask(parameter) => (*parameter == MaskParameter::Steepness, false),
    }
}

/// What is wrong with `v` as a value of `target` (a scene's own check of
/// that field), if anything.
pub(crate) fn value_problem(target: &NamedParameter, v: f64) -> Option<String> {
    let (positive, non_negative) = value_bounds(target);
    if !v.is_finite() {
        Some(format!("must be a finite number, got {v}"))
    } else if positive && v <= 0.0 {
        Some(format!("must be > 0 (τ, α, the mask's steepness), got {v}"))
    } else if non_negative && v < 0.0 {
        Some(format!("must be ≥ 0 (frequencies and weights), got {v}"))
    } else {
        None
    }
}

/// Most points of a heightfield grid (4 bytes each in the physics, 12 in the recording's mesh).
pub const MAX_HEIGHTFIELD_POINTS: usize = 4_000_000;

/// Most obstacles, pegs counted one by one.
pub const MAX_OBSTACLES: usize = 10_000;

/// The ground's values: each in a range that makes a terrain (an absurd cell
/// size or peg count is refused before anything is built).
fn ground(p: &mut Problems, g: &GroundSettings) {
    if let Some(mu) = g.friction {
        p.non_negative("ground.friction", mu, "");
    }
    let at = "ground.surface";
    match &g.surface {
        SurfaceSettings::Flat => {}
        SurfaceSettings::Slope { angle, direction } => {
            p.within(format!("{at}.angle"), *angle, 0.0, 1.2, " rad");
            p.finite(format!("{at}.direction"), *direction);
        }
        SurfaceSettings::Steps { height, depth, count, start, direction, width } => {
            p.within(format!("{at}.height"), *height, 1e-4, 1.0, " m");
            p.within(format!("{at}.depth"), *depth, 1e-3, 100.0, " m");
            p.within(format!("{at}.width"), *width, 1e-3, 1000.0, " m");
            p.within(format!("{at}.start"), *start, 0.0, 1000.0, " m");
            p.finite(format!("{at}.direction"), *direction);
            if !(1..=1000).contains(count) {
                p.add(format!("{at}.count"), format!("must be 1 … 1000 steps, got {count}"));
            }
        }
        SurfaceSettings::Rough { amplitude, wavelength, size, cell, .. } => {
            p.within(format!("{at}.amplitude"), *amplitude, 0.0, 1.0, " m");
            p.within(format!("{at}.cell"), *cell, 0.005, 10.0, " m");
            p.within(format!("{at}.size.0"), size.0, 0.01, 1000.0, " m");
            p.within(format!("{at}.size.1"), size.1, 0.01, 1000.0, " m");
            p.positive(format!("{at}.wavelength"), *wavelength, " m");
            if wavelength.is_finite() && cell.is_finite() && *wavelength < 2.0 * cell {
                p.add(
                    format!("{at}.wavelength"),
                    format!("must span at least two cells ({} m), got {wavelength} m", 2.0 * cell),
                );
            }
            let points = |side: f64| (side / cell).round() + 1.0;
            let n = points(size.0) * points(size.1);
            if n.is_finite() && n > MAX_HEIGHTFIELD_POINTS as f64 {
                p.add(
                    format!("{at}.cell"),
                    format!("{} × {} m at {cell} m is {n:.0} points; a heightfield may have at most {MAX_HEIGHTFIELD_POINTS}", size.0, size.1),
                );
            }
        }
        SurfaceSettings::Heights { cell, scale, .. } => {
            p.within(format!("{at}.cell"), *cell, 0.005, 10.0, " m");
            p.finite(format!("{at}.scale"), *scale);
        }
    }
    let mut count = 0usize;
    for (i, o) in g.obstacles.iter().enumerate() {
        let at = format!("ground.obstacles[{i}]");
        let (ObstacleSettings::Box { friction, .. }
        | ObstacleSettings::Cylinder { friction, .. }
        | ObstacleSettings::Pegs { friction, .. }) = o;
        if let Some(mu) = friction {
            p.non_negative(format!("{at}.friction"), *mu, "");
        }
        match o {
            ObstacleSettings::Box { center, size, yaw, .. } => {
                p.finite(format!("{at}.center.0"), center.0);
                p.finite(format!("{at}.center.1"), center.1);
                for (k, v) in [size.0, size.1, size.2].into_iter().enumerate() {
                    p.within(format!("{at}.size.{k}"), v, 1e-3, 100.0, " m");
                }
                p.finite(format!("{at}.yaw"), *yaw);
                count += 1;
            }
            ObstacleSettings::Cylinder { center, radius, height, .. } => {
                p.finite(format!("{at}.center.0"), center.0);
                p.finite(format!("{at}.center.1"), center.1);
                p.within(format!("{at}.radius"), *radius, 1e-3, 100.0, " m");
                p.within(format!("{at}.height"), *height, 1e-3, 100.0, " m");
                count += 1;
            }
            ObstacleSettings::Pegs { origin, rows, columns, spacing, radius, height, .. } => {
                p.finite(format!("{at}.origin.0"), origin.0);
                p.finite(format!("{at}.origin.1"), origin.1);
                p.within(format!("{at}.radius"), *radius, 1e-3, 100.0, " m");
                p.within(format!("{at}.height"), *height, 1e-3, 100.0, " m");
                p.within(format!("{at}.spacing"), *spacing, 2e-3, 100.0, " m");
                if spacing.is_finite() && radius.is_finite() && 2.0 * radius >= *spacing {
                    p.add(
                        format!("{at}.spacing"),
                        format!("must exceed the pegs' diameter ({} m), got {spacing} m", 2.0 * radius),
                    );
                }
                if *rows == 0 || *columns == 0 {
                    p.add(format!("{at}.rows"), "a peg array needs at least one row and one column");
                }
                count = count.saturating_add(rows.saturating_mul(*columns));
            }
        }
    }
    if count > MAX_OBSTACLES {
        p.add("ground.obstacles", format!("{count} obstacles; a ground may have at most {MAX_OBSTACLES}"));
    }
}

/// Most media regions of a scene (each link tests every region every step).
pub const MAX_MEDIA: usize = 64;

/// Every medium's values, and a region that holds some volume.
fn check_media(p: &mut Problems, file: &SceneFile) {
    if file.media.len() > MAX_MEDIA {
        let n = file.media.len();
        p.add("media", format!("{n} media regions; a scene may have at most {MAX_MEDIA}"));
    }
    if !file.media.is_empty() && !file.simulation.physics {
        p.add("media", "media act on the robot's links: simulation.physics is false");
    }
    for (i, m) in file.media.iter().enumerate() {
        let at = format!("media[{i}].region");
        match m.region {
            RegionSettings::Everywhere => {}
            RegionSettings::Below { level } => {
                p.finite(format!("{at}.level"), level);
            }
            RegionSettings::Box { min, max } => {
                let (lo, hi) = ([min.0, min.1, min.2], [max.0, max.1, max.2]);
                for k in 0..3 {
                    let (ok_lo, ok_hi) =
                        (p.finite(format!("{at}.min.{k}"), lo[k]), p.finite(format!("{at}.max.{k}"), hi[k]));
                    if ok_lo && ok_hi && hi[k] <= lo[k] {
                        let r = serpens_model::readable;
                        p.add(
                            format!("{at}.max.{k}"),
                            format!(
                                "must exceed min.{k} ({} m), got {} m: the region has no volume",
                                r(lo[k]),
                                r(hi[k])
                            ),
                        );
                    }
                }
            }
        }
        let at = format!("media[{i}].medium");
        match m.medium {
            MediumKindSettings::Water { density, drag, viscosity, current } => {
                p.positive(format!("{at}.density"), density, " kg/m³");
                for (k, c) in [drag.0, drag.1, drag.2].into_iter().enumerate() {
                    p.non_negative(format!("{at}.drag.{k}"), c, "");
                }
                p.non_negative(format!("{at}.viscosity"), viscosity, " Pa·s");
                for (k, v) in [current.0, current.1, current.2].into_iter().enumerate() {
                    p.within(format!("{at}.current.{k}"), v, -10.0, 10.0, " m/s");
                }
            }
            MediumKindSettings::Mud { resistance, sinkage, creep_speed } => {
                for (k, xi) in [resistance.0, resistance.1, resistance.2].into_iter().enumerate() {
                    p.non_negative(format!("{at}.resistance.{k}"), xi, " N/m³");
                }
                p.non_negative(format!("{at}.sinkage"), sinkage, " N/m³");
                p.positive(format!("{at}.creep_speed"), creep_speed, " m/s");
            }
            MediumKindSettings::Friction { coefficient, across } => {
                p.non_negative(format!("{at}.coefficient"), coefficient, "");
                if let Some(mu) = across {
                    p.non_negative(format!("{at}.across"), mu, "");
                }
            }
        }
    }
}
