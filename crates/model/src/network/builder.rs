//! Building a [`NetworkSpec`] in code, by unit names, and the paper's
//! Figure 8 network.

use super::resolve_named;
use super::*;
use crate::serpenoid::SerpenoidShape;
use crate::transition::Transition;

/// Builds a [`NetworkSpec`] by name. Every setting defaults to the paper's
/// values (f = 0.3 Hz, w = 80, τ = 1, α = 8, κ = 10, μ = 1).
///
/// ```
/// use serpens_model::prelude::*;
/// use std::f64::consts::PI;
///
/// let spec = NetworkBuilder::new("snake")
///     .unit(UnitBuilder::new("pitch", 6).amplitude(0.3).lag(PI / 3.0))
///     .unit(UnitBuilder::new("yaw", 6).amplitude(0.6).lag(PI / 3.0))
///     .rhythm_coupling("pitch", "yaw", 80.0, PI / 4.0)
///     .build()
///     .unwrap();
/// assert_eq!(spec.joint_count(), 12);
/// ```
#[derive(Clone, Debug)]
pub struct NetworkBuilder {
    name: String,
    units: Vec<UnitBuilder>,
    couplings: Vec<(String, String, f64, f64)>,
    mask: StartupMask,
    transitions: Vec<(NamedParameter, Transition)>,
    feedback: Vec<FeedbackSpec>,
    phase_feedback: Vec<PhaseFeedbackSpec>,
    triggers: Vec<crate::feedback::MediumTrigger>,
}

impl NetworkBuilder {
    /// An empty network.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            units: Vec::new(),
            couplings: Vec::new(),
            mask: StartupMask::default(),
            transitions: Vec::new(),
            feedback: Vec::new(),
            phase_feedback: Vec::new(),
            triggers: Vec::new(),
        }
    }

    /// Close a loop with a PI controller ([`crate::feedback`]); its output
    /// names a unit, joint or coupling by index, like a [`ScheduledTransition`].
    pub fn feedback(mut self, controller: FeedbackSpec) -> Self {
        self.feedback.push(controller);
        self
    }

    /// Add sensory phase modulation of some units' PGL neurons ([`crate::feedback`]).
    pub fn phase_feedback(mut self, feedback: PhaseFeedbackSpec) -> Self {
        self.phase_feedback.push(feedback);
        self
    }

    /// Add a trigger: transitions started where the robot's head enters a region.
    pub fn trigger(mut self, trigger: crate::feedback::MediumTrigger) -> Self {
        self.triggers.push(trigger);
        self
    }

    /// Add a functional unit.
    pub fn unit(mut self, unit: UnitBuilder) -> Self {
        self.units.push(unit);
        self
    }

    /// Couple the RGL neurons of units `a` and `b`: at lock `b` leads `a` by
    /// `phase_bias`.
    pub fn rhythm_coupling(mut self, a: &str, b: &str, weight: f64, phase_bias: f64) -> Self {
        self.couplings.push((a.into(), b.into(), weight, phase_bias));
        self
    }

    /// Set the start-up mask.
    pub fn mask(mut self, mask: StartupMask) -> Self {
        self.mask = mask;
        self
    }

    /// Schedule a transition of a parameter of the start-up mask.
    pub fn mask_transition(mut self, parameter: MaskParameter, transition: Transition) -> Self {
        self.transitions.push((NamedParameter::Mask(parameter), transition));
        self
    }

    /// Schedule a transition of a unit parameter.
    pub fn unit_transition(mut self, unit: &str, parameter: UnitParameter, transition: Transition) -> Self {
        self.transitions.push((NamedParameter::Unit(unit.into(), parameter), transition));
        self
    }

    /// Schedule a transition of one joint's parameter.
    pub fn joint_transition(
        mut self,
        unit: &str,
        joint: usize,
        parameter: JointParameter,
        transition: Transition,
    ) -> Self {
        self.transitions.push((NamedParameter::Joint(unit.into(), joint, parameter), transition));
        self
    }

    /// Schedule a transition of the RGL coupling between `a` and `b` (the
    /// phase bias is the one `b` leads `a` by).
    pub fn coupling_transition(
        mut self,
        a: &str,
        b: &str,
        parameter: CouplingParameter,
        transition: Transition,
    ) -> Self {
        self.transitions.push((NamedParameter::Coupling(a.into(), b.into(), parameter), transition));
        self
    }

    /// Resolve names and validate.
    pub fn build(self) -> Result<NetworkSpec, SpecErrors> {
        let mut errors = Vec::new();
        let find = |name: &str| self.units.iter().position(|u| u.name == name);
        let mut rhythm_couplings = Vec::new();
        for (i, (a, b, weight, phase_bias)) in self.couplings.iter().enumerate() {
            match (find(a), find(b)) {
                (Some(ia), Some(ib)) => rhythm_couplings.push(RhythmCoupling {
                    a: ia,
                    b: ib,
                    weight: *weight,
                    phase_bias: *phase_bias,
                }),
                (ia, _) => errors.push(SpecError {
                    path: format!("rhythm_couplings[{i}]"),
                    message: format!("unknown unit `{}`", if ia.is_none() { a } else { b }),
                }),
            }
        }
        let mut transitions = Vec::new();
        for (i, (target, transition)) in self.transitions.iter().enumerate() {
            let target = resolve_named(target, |name| find(name), &rhythm_couplings)
                .map_err(|message| SpecError { path: format!("transitions[{i}].target"), message });
            match target {
                Ok(target) => transitions.push(ScheduledTransition { target, transition: *transition }),
                Err(e) => errors.push(e),
            }
        }
        let spec = NetworkSpec {
            name: self.name,
            units: self.units.into_iter().map(UnitBuilder::into_spec).collect(),
            rhythm_couplings,
            mask: self.mask,
            transitions,
            feedback: self.feedback,
            phase_feedback: self.phase_feedback,
            triggers: self.triggers,
        };
        if let Err(SpecErrors(more)) = spec.validate() {
            errors.extend(more);
        }
        if errors.is_empty() { Ok(spec) } else { Err(SpecErrors(errors)) }
    }
}

/// Builds one functional unit. Unit-wide settings apply to every joint that
/// has no per-joint override, whatever the order of the calls.
#[derive(Clone, Debug)]
pub struct UnitBuilder {
    name: String,
    frequency: f64,
    weight: f64,
    drive_weight: Option<f64>,
    drive_phase_bias: f64,
    lag: f64,
    initial_phase: f64,
    desired: DesiredFunction,
    gains: DmpGains,
    joints: Vec<JointOverrides>,
}

/// What a [`UnitBuilder`] sets for one joint instead of the unit's value.
#[derive(Clone, Debug, Default)]
struct JointOverrides {
    desired: Option<DesiredFunction>,
    gains: Option<DmpGains>,
    frequency: Option<f64>,
    initial_phase: f64,
    weight: Option<f64>,
    lag: Option<f64>,
    initial_y: f64,
    initial_z: f64,
}

impl UnitBuilder {
    /// A unit of `joints` joints with the paper's defaults and `y_des = 0`.
    pub fn new(name: impl Into<String>, joints: usize) -> Self {
        Self {
            name: name.into(),
            frequency: DEFAULT_FREQUENCY,
            weight: DEFAULT_WEIGHT,
            drive_weight: None,
            drive_phase_bias: 0.0,
            lag: 0.0,
            initial_phase: 0.0,
            desired: DesiredFunction::default(),
            gains: DmpGains::default(),
            joints: vec![JointOverrides::default(); joints],
        }
    }

    /// Intrinsic frequency `f` (Hz) of every neuron of the unit.
    pub fn frequency(mut self, hz: f64) -> Self {
        self.frequency = hz;
        self
    }

    /// Weight `w_P` of the PGL chain (and of the drive unless [`Self::drive`] sets it).
    pub fn weight(mut self, weight: f64) -> Self {
        self.weight = weight;
        self
    }

    /// Weight `w_RP` and phase bias `ϕ_RP` of the RGL → PGL drive.
    pub fn drive(mut self, weight: f64, phase_bias: f64) -> Self {
        self.drive_weight = Some(weight);
        self.drive_phase_bias = phase_bias;
        self
    }

    /// Intragroup lag `Δ` (rad).
    pub fn lag(mut self, lag: f64) -> Self {
        self.lag = lag;
        self
    }

    /// Amplitude `A` of the unit's desired function.
    pub fn amplitude(mut self, amplitude: f64) -> Self {
        self.desired.amplitude = amplitude;
        self
    }

    /// Offset `γ` of the unit's desired function.
    pub fn offset(mut self, offset: f64) -> Self {
        self.desired.offset = offset;
        self
    }

    /// The unit's desired function.
    pub fn desired(mut self, desired: DesiredFunction) -> Self {
        self.desired = desired;
        self
    }

    /// Amplitude, lag and offset from a serpenoid body shape over this unit's joints.
    pub fn serpenoid(self, shape: SerpenoidShape) -> Self {
        let wave = shape.joint_wave(self.joints.len());
        self.amplitude(wave.alpha).lag(wave.lag()).offset(wave.gamma)
    }

    /// Motoneuron gains of every joint.
    pub fn gains(mut self, gains: DmpGains) -> Self {
        self.gains = gains;
        self
    }

    /// Initial phase of the RGL neuron.
    pub fn initial_phase(mut self, phase: f64) -> Self {
        self.initial_phase = phase;
        self
    }

    /// Change joint `k`'s overrides (nothing if `k` is out of range).
    fn with_joint(mut self, k: usize, edit: impl FnOnce(&mut JointOverrides)) -> Self {
        if let Some(joint) = self.joints.get_mut(k) {
            edit(joint);
        }
        self
    }

    /// Override joint `k`'s desired function (ignored if `k` is out of range).
    pub fn joint_desired(self, k: usize, desired: DesiredFunction) -> Self {
        self.with_joint(k, |j| j.desired = Some(desired))
    }

    /// Override joint `k`'s motoneuron gains.
    pub fn joint_gains(self, k: usize, gains: DmpGains) -> Self {
        self.with_joint(k, |j| j.gains = Some(gains))
    }

    /// Override joint `k`'s PGL frequency (Hz).
    pub fn joint_frequency(self, k: usize, hz: f64) -> Self {
        self.with_joint(k, |j| j.frequency = Some(hz))
    }

    /// Initial phase of joint `k`'s PGL neuron.
    pub fn joint_initial_phase(self, k: usize, phase: f64) -> Self {
        self.with_joint(k, |j| j.initial_phase = phase)
    }

    /// `w_P` of the pair joint `k` forms with joint `k − 1` (`k ≥ 1`), both directions.
    pub fn joint_weight(self, k: usize, weight: f64) -> Self {
        self.with_joint(k, |j| j.weight = Some(weight))
    }

    /// `Δ` of the pair joint `k` forms with joint `k − 1` (`k ≥ 1`): `k` lags `k − 1` by `Δ`.
    pub fn joint_lag(self, k: usize, lag: f64) -> Self {
        self.with_joint(k, |j| j.lag = Some(lag))
    }

    /// Initial motoneuron state `y(0)`, `z(0)` of joint `k`.
    pub fn joint_initial_state(self, k: usize, y: f64, z: f64) -> Self {
        self.with_joint(k, |j| (j.initial_y, j.initial_z) = (y, z))
    }

    fn into_spec(self) -> UnitSpec {
        let joints = self
            .joints
            .iter()
            .map(|j| JointSpec {
                frequency: j.frequency.unwrap_or(self.frequency),
                initial_phase: j.initial_phase,
                desired: j.desired.clone().unwrap_or_else(|| self.desired.clone()),
                gains: j.gains.unwrap_or(self.gains),
                weight: j.weight,
                lag: j.lag,
                initial_y: j.initial_y,
                initial_z: j.initial_z,
            })
            .collect();
        UnitSpec {
            name: self.name,
            frequency: self.frequency,
            weight: self.weight,
            drive_weight: self.drive_weight.unwrap_or(self.weight),
            drive_phase_bias: self.drive_phase_bias,
            lag: self.lag,
            initial_phase: self.initial_phase,
            joints,
        }
    }
}

/// The paper's Figure 8 network: 2 RGL, 2×2 PGL, 4 MNL neurons with
/// `ϕ_R12 = π/4`, `Δ = −π/4` and `−π/3`, and desired functions `π/4`,
/// `π/6·sin θ_P2`, `π/3`, `π/6·sin θ_P4`.
pub fn figure8() -> NetworkSpec {
    use std::f64::consts::PI;
    let unit = |name: &str, lag: f64, constant: f64| {
        UnitBuilder::new(name, 2)
            .lag(lag)
            .joint_desired(0, DesiredFunction::constant(constant))
            .joint_desired(1, DesiredFunction::sine(PI / 6.0, 0.0))
    };
    NetworkBuilder::new("figure8")
        .unit(unit("unit1", -PI / 4.0, PI / 4.0))
        .unit(unit("unit2", -PI / 3.0, PI / 3.0))
        .rhythm_coupling("unit1", "unit2", DEFAULT_WEIGHT, PI / 4.0)
        .build()
        .expect("the Figure 8 network is valid")
}
