//! A CPG network as plain data: [`NetworkSpec`], built in code with
//! [`NetworkBuilder`] (or by the scene loader), and expanded into neurons and
//! couplings by [`NetworkSpec::graph`].
//!
//! Topology, for units `u` with `J_u` joints each:
//!
//! - one RGL neuron per unit; each [`RhythmCoupling`] `(a, b, w, ϕ)` adds
//!   `w·sin(θ_Rb − θ_Ra − ϕ)` to `θ̇_Ra` and `w·sin(θ_Ra − θ_Rb + ϕ)` to `θ̇_Rb`;
//! - one PGL neuron per joint, chained in body order inside its unit:
//!   `ϕ_P,k,k+1 = −Δ_u` and `ϕ_P,k+1,k = +Δ_u` (joint `k+1` lags joint `k` by
//!   `Δ_u`), plus a one-way drive `w_RP·sin(θ_Ru − θ_P0 − ϕ_RP)` into the
//!   unit's first PGL neuron;
//! - one motoneuron per joint, driven by that joint's PGL neuron.

mod builder;
mod graph;
mod validate;

/// The parameter vocabulary (see [`crate::parameter`]), here too where it always was.
pub use crate::parameter::{
    CouplingParameter, JointParameter, MaskParameter, NamedParameter, ScheduledTransition, TransitionTarget,
    UnitParameter,
};
pub use builder::{NetworkBuilder, UnitBuilder, figure8};
pub use graph::{CouplingEdge, MotoneuronNode, NetworkGraph, NeuronNode, NeuronRole, ParameterRef};
pub use validate::{SpecError, SpecErrors};

use crate::dmp::{DesiredFunction, DmpGains};
use crate::feedback::{FeedbackSpec, MediumTrigger, PhaseFeedbackSpec};
use crate::mask::StartupMask;
use crate::parameter::parameter_of_unit;

/// The paper's intrinsic frequency, 0.3 Hz.
pub const DEFAULT_FREQUENCY: f64 = 0.3;
/// The paper's coupling weight, 80.
pub const DEFAULT_WEIGHT: f64 = 80.0;
/// The largest `h·|λ|` on the negative real axis for which classical RK4 is
/// stable.
pub const RK4_STABILITY_LIMIT: f64 = 2.785;

/// A whole network: units, the couplings between their rhythm neurons, the
/// start-up mask and a schedule of parameter transitions.
#[derive(Clone, Debug, PartialEq)]
pub struct NetworkSpec {
    /// Name (e.g. the scene's).
    pub name: String,
    /// Functional units, in order.
    pub units: Vec<UnitSpec>,
    /// RGL couplings between units.
    pub rhythm_couplings: Vec<RhythmCoupling>,
    /// Start-up mask of the joint commands.
    pub mask: StartupMask,
    /// Scheduled parameter transitions.
    pub transitions: Vec<ScheduledTransition>,
    /// Feedback controllers (they need a robot's sensors; see `serpens_feedback`).
    pub feedback: Vec<FeedbackSpec>,
    /// Sensory phase modulation of PGL neurons (needs a robot too).
    pub phase_feedback: Vec<PhaseFeedbackSpec>,
    /// Transitions started where the robot's head enters a region (needs a robot).
    pub triggers: Vec<MediumTrigger>,
}

/// One functional unit: an RGL neuron and a chain of joints.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitSpec {
    /// Unique name (e.g. `"pitch"`).
    pub name: String,
    /// Intrinsic frequency `f` (Hz) of the unit's RGL neuron.
    pub frequency: f64,
    /// Weight `w_P` of the couplings between neighbouring PGL neurons.
    pub weight: f64,
    /// Weight `w_RP` of the one-way RGL → first-PGL drive.
    pub drive_weight: f64,
    /// Phase bias `ϕ_RP` of that drive (rad).
    pub drive_phase_bias: f64,
    /// Intragroup lag `Δ` (rad): joint `k+1` lags joint `k` by `Δ`.
    pub lag: f64,
    /// Initial phase of the RGL neuron (rad).
    pub initial_phase: f64,
    /// The joints, in body order within the unit.
    pub joints: Vec<JointSpec>,
}

impl UnitSpec {
    /// `(w_P, Δ)` of the pair joints `k − 1` and `k` form (`k ≥ 1`).
    pub fn pair(&self, k: usize) -> (f64, f64) {
        let joint = &self.joints[k];
        (joint.weight.unwrap_or(self.weight), joint.lag.unwrap_or(self.lag))
    }
}

/// One joint: its PGL neuron and its motoneuron.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    /// Intrinsic frequency `f` (Hz) of the joint's PGL neuron.
    pub frequency: f64,
    /// Initial phase of the PGL neuron (rad).
    pub initial_phase: f64,
    /// The motoneuron's desired function `y_des(θ)`.
    pub desired: DesiredFunction,
    /// The motoneuron's `τ`, `α` and mode.
    pub gains: DmpGains,
    /// `w_P` of the pair this joint forms with the previous one (joints `k − 1`
    /// and `k`, both directions); `None`: the unit's. Not used for joint 0.
    pub weight: Option<f64>,
    /// `Δ` of that pair (joint `k` lags joint `k − 1` by `Δ`); `None`: the unit's.
    pub lag: Option<f64>,
    /// Initial motoneuron output `y(0)` (rad).
    pub initial_y: f64,
    /// Initial motoneuron velocity state `z(0) = τ·ẏ(0)` (rad).
    pub initial_z: f64,
}

/// A bidirectional RGL coupling: at lock unit `b` leads unit `a` by `phase_bias`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RhythmCoupling {
    /// Index of unit `a`.
    pub a: usize,
    /// Index of unit `b`.
    pub b: usize,
    /// `w_ab = w_ba`.
    pub weight: f64,
    /// `ϕ_ab = −ϕ_ba` (rad).
    pub phase_bias: f64,
}

impl NetworkSpec {
    /// Number of joints (PGL neurons, motoneurons) over all units.
    pub fn joint_count(&self) -> usize {
        self.units.iter().map(|u| u.joints.len()).sum()
    }

    /// Index in [`NetworkGraph::neurons`] of unit `unit`'s RGL neuron.
    pub fn rhythm_index(&self, unit: usize) -> usize {
        unit
    }

    /// Index in [`NetworkGraph::motoneurons`] of joint `joint` of unit `unit`
    /// (its PGL neuron is at `units.len()` plus this).
    pub fn motoneuron_index(&self, unit: usize, joint: usize) -> usize {
        self.units[..unit].iter().map(|u| u.joints.len()).sum::<usize>() + joint
    }

    /// Index in [`NetworkGraph::neurons`] of joint `joint` of unit `unit`'s PGL neuron.
    pub fn pattern_index(&self, unit: usize, joint: usize) -> usize {
        self.units.len() + self.motoneuron_index(unit, joint)
    }

    /// Set one parameter for the whole run (no transition), as a sweep does:
    /// a unit parameter on the unit and every joint of it, a joint parameter
    /// on that joint, a coupling parameter on that coupling. Returns `false`
    /// if the target names nothing.
    pub fn set_parameter(&mut self, target: TransitionTarget, value: f64) -> bool {
        match target {
            TransitionTarget::Unit { unit, parameter } => {
                let Some(u) = self.units.get_mut(unit) else { return false };
                match parameter {
                    UnitParameter::Frequency => {
                        u.frequency = value;
                        u.joints.iter_mut().for_each(|j| j.frequency = value);
                    }
                    UnitParameter::RhythmFrequency => u.frequency = value,
                    // Every pair of the chain, as a transition of it moves every pair.
                    UnitParameter::Weight => {
                        u.weight = value;
                        u.joints.iter_mut().for_each(|j| j.weight = None);
                    }
                    UnitParameter::DriveWeight => u.drive_weight = value,
                    UnitParameter::DrivePhaseBias => u.drive_phase_bias = value,
                    UnitParameter::Lag => {
                        u.lag = value;
                        u.joints.iter_mut().for_each(|j| j.lag = None);
                    }
                    other => {
                        let joint = parameter_of_unit(other);
                        u.joints.iter_mut().for_each(|j| set_joint(j, joint, value));
                    }
                }
            }
            TransitionTarget::Joint { unit, joint, parameter } => {
                let Some(j) = self.units.get_mut(unit).and_then(|u| u.joints.get_mut(joint)) else {
                    return false;
                };
                set_joint(j, parameter, value);
            }
            TransitionTarget::Coupling { coupling, parameter } => {
                let Some(c) = self.rhythm_couplings.get_mut(coupling) else { return false };
                match parameter {
                    CouplingParameter::Weight => c.weight = value,
                    CouplingParameter::PhaseBias => c.phase_bias = value,
                }
            }
            TransitionTarget::Mask { parameter } => match parameter {
                MaskParameter::Steepness => self.mask.steepness = value,
                MaskParameter::Midpoint => self.mask.midpoint = value,
            },
        }
        true
    }

    /// The value of the parameter [`set_parameter`](Self::set_parameter)
    /// would set; for a unit's motoneuron parameter, its first joint's (the
    /// joints of a unit may differ). `None` if the target names nothing (or
    /// a harmonic the joint does not have).
    pub fn parameter(&self, target: TransitionTarget) -> Option<f64> {
        let of_joint = |u: &UnitSpec, j: &JointSpec, parameter: JointParameter| match parameter {
            JointParameter::Frequency => Some(j.frequency),
            JointParameter::Amplitude => Some(j.desired.amplitude),
            JointParameter::Offset => Some(j.desired.offset),
            JointParameter::TimeConstant => Some(j.gains.tau),
            JointParameter::Gain => Some(j.gains.alpha),
            JointParameter::Weight => Some(j.weight.unwrap_or(u.weight)),
            JointParameter::Lag => Some(j.lag.unwrap_or(u.lag)),
            JointParameter::HarmonicSin(m) => {
                j.desired.harmonics.iter().find(|h| h.order == m).map(|h| h.sin)
            }
            JointParameter::HarmonicCos(m) => {
                j.desired.harmonics.iter().find(|h| h.order == m).map(|h| h.cos)
            }
        };
        match target {
            TransitionTarget::Unit { unit, parameter } => {
                let u = self.units.get(unit)?;
                match parameter {
                    UnitParameter::Frequency | UnitParameter::RhythmFrequency => Some(u.frequency),
                    UnitParameter::Weight => Some(u.weight),
                    UnitParameter::DriveWeight => Some(u.drive_weight),
                    UnitParameter::DrivePhaseBias => Some(u.drive_phase_bias),
                    UnitParameter::Lag => Some(u.lag),
                    other => of_joint(u, u.joints.first()?, parameter_of_unit(other)),
                }
            }
            TransitionTarget::Joint { unit, joint, parameter } => {
                let u = self.units.get(unit)?;
                of_joint(u, u.joints.get(joint)?, parameter)
            }
            TransitionTarget::Coupling { coupling, parameter } => {
                let c = self.rhythm_couplings.get(coupling)?;
                Some(match parameter {
                    CouplingParameter::Weight => c.weight,
                    CouplingParameter::PhaseBias => c.phase_bias,
                })
            }
            TransitionTarget::Mask { parameter } => Some(match parameter {
                MaskParameter::Steepness => self.mask.steepness,
                MaskParameter::Midpoint => self.mask.midpoint,
            }),
        }
    }

    /// Whether the network closes any loop (controllers, phase feedback, triggers).
    pub fn has_feedback(&self) -> bool {
        !self.feedback.is_empty() || !self.phase_feedback.is_empty() || !self.triggers.is_empty()
    }
}

fn set_joint(joint: &mut JointSpec, parameter: JointParameter, value: f64) {
    match parameter {
        JointParameter::Frequency => joint.frequency = value,
        JointParameter::Amplitude => joint.desired.amplitude = value,
        JointParameter::Offset => joint.desired.offset = value,
        JointParameter::TimeConstant => joint.gains.tau = value,
        JointParameter::Gain => joint.gains.alpha = value,
        JointParameter::Weight => joint.weight = Some(value),
        JointParameter::Lag => joint.lag = Some(value),
        JointParameter::HarmonicSin(m) | JointParameter::HarmonicCos(m) => {
            if let Some(h) = joint.desired.harmonics.iter_mut().find(|h| h.order == m) {
                if matches!(parameter, JointParameter::HarmonicSin(_)) {
                    h.sin = value;
                } else {
                    h.cos = value;
                }
            }
        }
    }
}

/// Resolve `named` with `find` (unit name → index) among `couplings`.
pub(crate) fn resolve_named(
    named: &NamedParameter,
    find: impl Fn(&str) -> Option<usize>,
    couplings: &[RhythmCoupling],
) -> Result<TransitionTarget, String> {
    let unit = |name: &str| find(name).ok_or_else(|| format!("unknown unit `{name}`"));
    Ok(match named {
        NamedParameter::Unit(u, parameter) => {
            TransitionTarget::Unit { unit: unit(u)?, parameter: *parameter }
        }
        NamedParameter::Joint(u, joint, parameter) => {
            TransitionTarget::Joint { unit: unit(u)?, joint: *joint, parameter: *parameter }
        }
        NamedParameter::Mask(parameter) => TransitionTarget::Mask { parameter: *parameter },
        NamedParameter::Coupling(a, b, parameter) => {
            let (ia, ib) = (find(a), find(b));
            match couplings.iter().position(|c| (Some(c.a), Some(c.b)) == (ia, ib)) {
                Some(coupling) => TransitionTarget::Coupling { coupling, parameter: *parameter },
                None => return Err(format!("no rhythm coupling from `{a}` to `{b}`")),
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transition::{Transition, TransitionShape};

    #[test]
    fn builder_checks_feedback_with_field_paths() {
        use crate::feedback::{FeedbackSignal, PhaseSignal, PiLaw};
        let controller = FeedbackSpec {
            name: "steer".into(),
            signal: FeedbackSignal::Heading { target: None },
            law: PiLaw { kp: -1.0, ki: 0.0, min: 0.1, max: -0.1, max_rate: f64::INFINITY },
            output: TransitionTarget::Unit { unit: 5, parameter: UnitParameter::Offset },
            period: 0.0,
            start: 0.0,
        };
        let phase = PhaseFeedbackSpec {
            name: "steer".into(),
            signal: PhaseSignal::JointTorque,
            units: vec![0, 3, 0],
            sigma: 1.0,
            time_constant: 0.0,
            start: 0.0,
        };
        let errors = NetworkBuilder::new("n")
            .unit(UnitBuilder::new("a", 2))
            .feedback(controller)
            .phase_feedback(phase)
            .build()
            .unwrap_err();
        let paths: Vec<&str> = errors.0.iter().map(|e| e.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "feedback[0].output",
                "feedback[0].law.max",
                "feedback[0].period",
                "phase_feedback[0].units[1]",
                "phase_feedback[0].units[2]",
                "phase_feedback[0].time_constant",
                "phase_feedback[0].name",
            ]
        );
        assert!(errors.to_string().contains("`steer` names feedback[0] already"), "{errors}");
    }

    #[test]
    fn a_parameter_reads_back_what_set_parameter_set() {
        let mut spec = figure8();
        let unit = |parameter| TransitionTarget::Unit { unit: 1, parameter };
        let joint = |parameter| TransitionTarget::Joint { unit: 0, joint: 1, parameter };
        let targets = [
            unit(UnitParameter::Frequency),
            unit(UnitParameter::RhythmFrequency),
            unit(UnitParameter::Weight),
            unit(UnitParameter::DriveWeight),
            unit(UnitParameter::DrivePhaseBias),
            unit(UnitParameter::Lag),
            unit(UnitParameter::Amplitude),
            unit(UnitParameter::Offset),
            unit(UnitParameter::TimeConstant),
            unit(UnitParameter::Gain),
            joint(JointParameter::Amplitude),
            joint(JointParameter::Weight),
            joint(JointParameter::Lag),
            TransitionTarget::Coupling { coupling: 0, parameter: CouplingParameter::PhaseBias },
            TransitionTarget::Coupling { coupling: 0, parameter: CouplingParameter::Weight },
            TransitionTarget::Mask { parameter: MaskParameter::Midpoint },
            TransitionTarget::Mask { parameter: MaskParameter::Steepness },
        ];
        for (k, target) in targets.into_iter().enumerate() {
            let value = 0.125 + k as f64;
            assert!(spec.set_parameter(target, value));
            assert_eq!(spec.parameter(target), Some(value), "{target:?}");
        }
        assert_eq!(spec.parameter(TransitionTarget::Unit { unit: 9, parameter: UnitParameter::Gain }), None);
        assert_eq!(spec.parameter(joint(JointParameter::HarmonicSin(7))), None, "no such harmonic");
    }

    #[test]
    fn figure8_graph_has_the_papers_couplings() {
        let spec = figure8();
        let g = spec.graph();
        assert_eq!(g.neurons.len(), 6);
        assert_eq!(g.motoneurons.len(), 4);
        // RGL 0 hears RGL 1 with ϕ = π/4, RGL 1 hears RGL 0 with −π/4.
        assert_eq!(g.neurons[0].couplings[0].source, 1);
        assert!((g.neurons[1].couplings[0].phase_bias + std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        // First PGL neuron of unit 1 is driven by RGL 0 and hears its neighbour.
        assert_eq!(g.neurons[2].couplings.len(), 2);
        assert_eq!(g.neurons[2].couplings[0].source, 0);
        assert_eq!(g.neurons[2].couplings[1].source, 3);
        // The RGL neuron hears nothing from the PGL.
        assert!(g.neurons[..2].iter().all(|n| n.couplings.iter().all(|c| c.source < 2)));
    }

    #[test]
    fn builder_reports_every_error_with_its_path() {
        let err = NetworkBuilder::new("bad")
            .unit(UnitBuilder::new("a", 0))
            .unit(UnitBuilder::new("a", 2).frequency(-1.0).gains(DmpGains { tau: 0.0, ..Default::default() }))
            .rhythm_coupling("a", "ghost", 1.0, 0.0)
            .build()
            .unwrap_err();
        let text = err.to_string();
        for needle in [
            "rhythm_couplings[0]: unknown unit `ghost`",
            "units[0].joints: unit `a` has no joints",
            "units[1].name: duplicate unit name `a`",
            "units[1].frequency: must be ≥ 0 Hz",
            "units[1].joints[1].gains.tau: must be a finite number > 0",
        ] {
            assert!(text.contains(needle), "missing `{needle}` in:\n{text}");
        }
    }

    #[test]
    fn stiffness_bounds_the_default_network() {
        // Interior PGL neuron: two neighbours of weight 80 → 2·160 = 320.
        let spec = NetworkBuilder::new("s").unit(UnitBuilder::new("u", 6)).build().unwrap();
        assert_eq!(spec.stiffness(), 320.0);
        assert!(spec.max_stable_dt() > 1.0 / 240.0);
        assert!(spec.max_stable_dt() < 0.01);
    }

    #[test]
    fn lag_transition_keeps_pairs_antisymmetric() {
        let spec = NetworkBuilder::new("s")
            .unit(UnitBuilder::new("u", 3))
            .unit_transition(
                "u",
                UnitParameter::Lag,
                Transition { shape: TransitionShape::Smootherstep, start: 1.0, duration: 1.0, to: 0.5 },
            )
            .build()
            .unwrap();
        let moved = spec.expand_transition(&spec.transitions[0]);
        assert_eq!(moved.len(), 4);
        assert_eq!(moved[0].0, ParameterRef::CouplingPhaseBias { neuron: 1, source: 2 });
        assert_eq!(moved[0].1.to, -0.5);
        assert_eq!(moved[1].1.to, 0.5);
    }
}
