//! Validation of a spec: every number and reference checked, every problem
//! reported with the path of its field; the stiffness bound that sets the
//! largest stable RK4 step.

use std::fmt;

use super::resolve_named;
use super::*;
use crate::transition::TransitionShape;

impl NetworkSpec {
    /// Upper bound on `|λ|` of the CPG's Jacobian (Gershgorin on the phase
    /// couplings, `2·Σ_j |w_ij|`, and the DMP's `α/(2τ)`), over the initial
    /// parameters and every transition target.
    pub fn stiffness(&self) -> f64 {
        let graph = self.graph();
        let mut weights: Vec<Vec<f64>> =
            graph.neurons.iter().map(|n| n.couplings.iter().map(|c| c.weight.abs()).collect()).collect();
        let mut gains: Vec<DmpGains> = graph.motoneurons.iter().map(|m| m.gains).collect();
        for scheduled in &self.transitions {
            for (parameter, tr) in self.expand_transition(scheduled) {
                match parameter {
                    ParameterRef::CouplingWeight { neuron, source } => {
                        if let Some(i) =
                            graph.neurons[neuron].couplings.iter().position(|c| c.source == source)
                        {
                            weights[neuron][i] = weights[neuron][i].max(tr.to.abs());
                        }
                    }
                    ParameterRef::TimeConstant { motoneuron } => {
                        gains[motoneuron].tau = gains[motoneuron].tau.min(tr.to);
                    }
                    ParameterRef::Gain { motoneuron } => {
                        gains[motoneuron].alpha = gains[motoneuron].alpha.max(tr.to);
                    }
                    _ => {}
                }
            }
        }
        let phase = weights.iter().map(|w| 2.0 * w.iter().sum::<f64>()).fold(0.0, f64::max);
        let dmp = gains.iter().map(DmpGains::natural_frequency).fold(0.0, f64::max);
        phase.max(dmp)
    }

    /// The largest step classical RK4 is stable at for this network:
    /// `RK4_STABILITY_LIMIT / stiffness` (infinite for a network with no stiffness).
    pub fn max_stable_dt(&self) -> f64 {
        RK4_STABILITY_LIMIT / self.stiffness()
    }

    /// Check every number and reference. Returns every problem found, each
    /// with the path of the offending field.
    pub fn validate(&self) -> Result<(), SpecErrors> {
        let mut errors = Vec::new();
        let mut err = |path: String, message: String| errors.push(SpecError { path, message });
        if self.units.is_empty() {
            err("units".into(), "a network needs at least one unit".into());
        }
        for (u, unit) in self.units.iter().enumerate() {
            let at = |field: &str| format!("units[{u}].{field}");
            if unit.name.is_empty() {
                err(at("name"), "must not be empty".into());
            }
            if self.units[..u].iter().any(|other| other.name == unit.name) {
                err(at("name"), format!("duplicate unit name `{}`", unit.name));
            }
            if unit.joints.is_empty() {
                err(at("joints"), format!("unit `{}` has no joints", unit.name));
            }
            for (field, value) in [
                ("frequency", unit.frequency),
                ("weight", unit.weight),
                ("drive_weight", unit.drive_weight),
                ("drive_phase_bias", unit.drive_phase_bias),
                ("lag", unit.lag),
                ("initial_phase", unit.initial_phase),
            ] {
                check_finite(&mut err, at(field), value);
            }
            if unit.frequency < 0.0 {
                err(at("frequency"), format!("must be ≥ 0 Hz, got {}", unit.frequency));
            }
            for (k, joint) in unit.joints.iter().enumerate() {
                let at = |field: &str| format!("units[{u}].joints[{k}].{field}");
                check_finite(&mut err, at("frequency"), joint.frequency);
                if joint.frequency < 0.0 {
                    err(at("frequency"), format!("must be ≥ 0 Hz, got {}", joint.frequency));
                }
                check_finite(&mut err, at("initial_phase"), joint.initial_phase);
                check_finite(&mut err, at("desired.amplitude"), joint.desired.amplitude);
                check_finite(&mut err, at("desired.offset"), joint.desired.offset);
                for (h, harmonic) in joint.desired.harmonics.iter().enumerate() {
                    if harmonic.order == 0 {
                        err(at(&format!("desired.harmonics[{h}].order")), "must be ≥ 1".into());
                    }
                    check_finite(&mut err, at(&format!("desired.harmonics[{h}].sin")), harmonic.sin);
                    check_finite(&mut err, at(&format!("desired.harmonics[{h}].cos")), harmonic.cos);
                }
                check_positive(&mut err, at("gains.tau"), joint.gains.tau);
                check_positive(&mut err, at("gains.alpha"), joint.gains.alpha);
                for (field, value) in [("weight", joint.weight), ("lag", joint.lag)] {
                    if let Some(v) = value {
                        check_finite(&mut err, at(field), v);
                    }
                }
                check_finite(&mut err, at("initial_y"), joint.initial_y);
                check_finite(&mut err, at("initial_z"), joint.initial_z);
            }
        }
        for (i, c) in self.rhythm_couplings.iter().enumerate() {
            let at = |field: &str| format!("rhythm_couplings[{i}].{field}");
            for (field, index) in [("a", c.a), ("b", c.b)] {
                if index >= self.units.len() {
                    err(at(field), format!("unit index {index} out of range ({} units)", self.units.len()));
                }
            }
            if c.a == c.b {
                err(at("b"), "a rhythm neuron cannot be coupled to itself".into());
            }
            if self.rhythm_couplings[..i].iter().any(|o| (o.a, o.b) == (c.a, c.b) || (o.a, o.b) == (c.b, c.a))
            {
                err(at("b"), "this pair of units is already coupled".into());
            }
            check_finite(&mut err, at("weight"), c.weight);
            check_finite(&mut err, at("phase_bias"), c.phase_bias);
        }
        check_positive(&mut err, "mask.steepness".into(), self.mask.steepness);
        check_finite(&mut err, "mask.midpoint".into(), self.mask.midpoint);
        for (i, s) in self.transitions.iter().enumerate() {
            let at = |field: &str| format!("transitions[{i}].{field}");
            let tr = &s.transition;
            check_finite(&mut err, at("start"), tr.start);
            check_finite(&mut err, at("to"), tr.to);
            if tr.shape != TransitionShape::Step && !(tr.duration > 0.0 && tr.duration.is_finite()) {
                err(at("duration"), format!("must be a finite number > 0 s, got {}", tr.duration));
            }
            if let TransitionShape::Sigmoid { steepness: Some(a) } = tr.shape
                && !(a > 0.0 && a.is_finite())
            {
                err(at("shape.steepness"), format!("must be a finite number > 0, got {a}"));
            }
            if !self.names(s.target) {
                err(at("target"), format!("{:?} names nothing in this network", s.target));
            } else if let Some(problem) = self.target_problem(s.target) {
                err(at("target"), problem);
            }
            if s.target == (TransitionTarget::Mask { parameter: MaskParameter::Steepness })
                && (tr.to <= 0.0 || tr.to.is_nan())
            {
                err(at("to"), format!("the mask's steepness must stay > 0, got {}", tr.to));
            }
            let positive = matches!(
                s.target,
                TransitionTarget::Unit { parameter: UnitParameter::TimeConstant | UnitParameter::Gain, .. }
                    | TransitionTarget::Joint {
                        parameter: JointParameter::TimeConstant | JointParameter::Gain,
                        ..
                    }
            );
            if positive && tr.to <= 0.0 {
                err(at("to"), format!("τ and α must stay > 0, got {}", tr.to));
            }
            let frequency = matches!(
                s.target,
                TransitionTarget::Unit {
                    parameter: UnitParameter::Frequency | UnitParameter::RhythmFrequency,
                    ..
                } | TransitionTarget::Joint { parameter: JointParameter::Frequency, .. }
            );
            if frequency && tr.to < 0.0 {
                err(at("to"), format!("a frequency must stay ≥ 0 Hz, got {}", tr.to));
            }
        }
        let mut names: Vec<(&str, String)> = Vec::new();
        for (i, f) in self.feedback.iter().enumerate() {
            let at = |field: &str| format!("feedback[{i}].{field}");
            if !self.names(f.output) {
                err(at("output"), format!("{:?} names nothing in this network", f.output));
            }
            let law = &f.law;
            for (field, value) in [("kp", law.kp), ("ki", law.ki), ("min", law.min), ("max", law.max)] {
                check_finite(&mut err, at(&format!("law.{field}")), value);
            }
            if law.min >= law.max {
                err(at("law.max"), format!("must be greater than min ({}), got {}", law.min, law.max));
            }
            if law.max_rate.is_nan() || law.max_rate <= 0.0 {
                err(at("law.max_rate"), format!("must be > 0 (or infinite), got {}", law.max_rate));
            }
            check_positive(&mut err, at("period"), f.period);
            check_non_negative(&mut err, at("start"), f.start);
            names.push((&f.name, format!("feedback[{i}]")));
        }
        for (i, f) in self.phase_feedback.iter().enumerate() {
            let at = |field: &str| format!("phase_feedback[{i}].{field}");
            for (k, &unit) in f.units.iter().enumerate() {
                if unit >= self.units.len() {
                    err(
                        at(&format!("units[{k}]")),
                        format!("unit index {unit} out of range ({} units)", self.units.len()),
                    );
                } else if f.units[..k].contains(&unit) {
                    err(at(&format!("units[{k}]")), format!("unit {unit} is listed twice"));
                }
            }
            check_finite(&mut err, at("sigma"), f.sigma);
            check_positive(&mut err, at("time_constant"), f.time_constant);
            check_non_negative(&mut err, at("start"), f.start);
            names.push((&f.name, format!("phase_feedback[{i}]")));
        }
        for (k, (name, at)) in names.iter().enumerate() {
            if let Some((_, first)) = names[..k].iter().find(|(n, _)| n == name) {
                err(format!("{at}.name"), format!("`{name}` names {first} already"));
            }
        }
        if errors.is_empty() { Ok(()) } else { Err(SpecErrors(errors)) }
    }

    /// Whether `target` names a unit, joint or coupling of this network.
    fn names(&self, target: TransitionTarget) -> bool {
        match target {
            TransitionTarget::Unit { unit, .. } => unit < self.units.len(),
            TransitionTarget::Joint { unit, joint, .. } => {
                unit < self.units.len() && joint < self.units[unit].joints.len()
            }
            TransitionTarget::Coupling { coupling, .. } => coupling < self.rhythm_couplings.len(),
            TransitionTarget::Mask { .. } => true,
        }
    }

    /// Why `target` cannot be moved, if it cannot: a pair parameter of joint
    /// 0, or a harmonic order some joint it names does not have.
    pub fn target_problem(&self, target: TransitionTarget) -> Option<String> {
        let missing = |unit: usize, joints: std::ops::Range<usize>, order: u32| {
            let u = &self.units[unit];
            joints.into_iter().find(|&k| !u.joints[k].desired.harmonics.iter().any(|h| h.order == order)).map(|k| {
                format!("joint {k} of unit `{}` has no harmonic of order {order} (add `(order: {order})` to its harmonics)", u.name)
            })
        };
        match target {
            TransitionTarget::Joint { joint: 0, parameter: JointParameter::Weight | JointParameter::Lag, .. } => {
                Some("joint 0 has no previous joint in its unit; the drive from the RGL neuron is the unit's `DriveWeight` and `DrivePhaseBias`".into())
            }
            TransitionTarget::Joint {
                unit,
                joint,
                parameter: JointParameter::HarmonicSin(m) | JointParameter::HarmonicCos(m),
            } => missing(unit, joint..joint + 1, m),
            TransitionTarget::Unit { unit, parameter: UnitParameter::HarmonicSin(m) | UnitParameter::HarmonicCos(m) } => {
                missing(unit, 0..self.units[unit].joints.len(), m)
            }
            _ => None,
        }
    }

    /// The target `named` names in this network, or why it names nothing: an
    /// unknown unit, a coupling the network lacks, or (see
    /// [`Self::target_problem`]) a parameter that cannot move.
    pub fn resolve(&self, named: &NamedParameter) -> Result<TransitionTarget, String> {
        let find = |name: &str| self.units.iter().position(|u| u.name == name);
        let target = resolve_named(named, find, &self.rhythm_couplings)?;
        if !self.names(target) {
            return Err(match named {
                NamedParameter::Joint(unit, joint, _) => format!("unit `{unit}` has no joint {joint}"),
                other => format!("{other:?} names nothing in network `{}`", self.name),
            });
        }
        match self.target_problem(target) {
            Some(problem) => Err(problem),
            None => Ok(target),
        }
    }
}

fn check_finite(err: &mut impl FnMut(String, String), path: String, value: f64) {
    if !value.is_finite() {
        err(path, format!("must be a finite number, got {value}"));
    }
}

fn check_non_negative(err: &mut impl FnMut(String, String), path: String, value: f64) {
    if !(value >= 0.0 && value.is_finite()) {
        err(path, format!("must be a finite number ≥ 0, got {value}"));
    }
}

fn check_positive(err: &mut impl FnMut(String, String), path: String, value: f64) {
    if !(value > 0.0 && value.is_finite()) {
        err(path, format!("must be a finite number > 0, got {value}"));
    }
}

/// One problem in a spec, at a field path such as `units[1].joints[3].gains.tau`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpecError {
    /// Field path.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

/// Every problem found in a spec.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpecErrors(pub Vec<SpecError>);

impl fmt::Display for SpecErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{}: {}", e.path, e.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for SpecErrors {}
