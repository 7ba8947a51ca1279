//! The vocabulary of network parameters, by level:
//!
//! | type | names a parameter by | used by |
//! |---|---|---|
//! | [`NamedParameter`] | unit names (`Unit("yaw", Frequency)`) | the builder, scene files, sweeps, run-time changes |
//! | [`TransitionTarget`] | unit and coupling indices of one spec | [`ScheduledTransition`], feedback outputs, sweeps |
//! | `network::ParameterRef` | neuron and motoneuron indices of the expanded graph | spawning transitions |
//! | `NeuronParameter` (in `serpens_cpg`) | the entity that holds it | the running transitions |
//! | `kernel::ParameterSlot` | its place in the dense kernel's arrays | the integrator |
//!
//! Each level resolves to the next: [`NetworkSpec::resolve`](crate::network::NetworkSpec::resolve),
//! [`NetworkSpec::expand_transition`](crate::network::NetworkSpec::expand_transition),
//! and the spawned network's index of entities.

use crate::transition::Transition;

/// A parameter of a whole unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum UnitParameter {
    /// `f` of the RGL neuron and of every PGL neuron of the unit (Hz).
    Frequency,
    /// `f` of the RGL neuron alone (Hz).
    RhythmFrequency,
    /// `w_P` of the PGL chain.
    Weight,
    /// `w_RP` of the RGL → PGL drive.
    DriveWeight,
    /// `ϕ_RP` of the RGL → PGL drive.
    DrivePhaseBias,
    /// The intragroup lag `Δ`.
    Lag,
    /// `A` of every motoneuron of the unit.
    Amplitude,
    /// `γ` of every motoneuron of the unit.
    Offset,
    /// `τ` of every motoneuron of the unit.
    TimeConstant,
    /// `α` of every motoneuron of the unit.
    Gain,
    /// `a_m` of the harmonic of order `m` of every motoneuron of the unit.
    HarmonicSin(u32),
    /// `b_m` of the harmonic of order `m` of every motoneuron of the unit.
    HarmonicCos(u32),
}

/// A parameter of one joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum JointParameter {
    /// `f` of the joint's PGL neuron (Hz).
    Frequency,
    /// `A` of the joint's motoneuron.
    Amplitude,
    /// `γ` of the joint's motoneuron.
    Offset,
    /// `τ` of the joint's motoneuron.
    TimeConstant,
    /// `α` of the joint's motoneuron.
    Gain,
    /// `w_P` of the pair with the previous joint (joint ≥ 1).
    Weight,
    /// `Δ` of the pair with the previous joint (joint ≥ 1).
    Lag,
    /// `a_m` of the joint's harmonic of order `m`.
    HarmonicSin(u32),
    /// `b_m` of the joint's harmonic of order `m`.
    HarmonicCos(u32),
}

/// A parameter of the start-up mask `σ(κ(t − μ))`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MaskParameter {
    /// `κ` (1/s).
    Steepness,
    /// `μ` (s).
    Midpoint,
}

/// A parameter of an RGL coupling.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum CouplingParameter {
    /// `w_ab = w_ba`.
    Weight,
    /// `ϕ_ab = −ϕ_ba`.
    PhaseBias,
}

/// What a transition moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TransitionTarget {
    /// A parameter of unit `unit`.
    Unit {
        /// Unit index.
        unit: usize,
        /// Which parameter.
        parameter: UnitParameter,
    },
    /// A parameter of joint `joint` of unit `unit`.
    Joint {
        /// Unit index.
        unit: usize,
        /// Joint index within the unit.
        joint: usize,
        /// Which parameter.
        parameter: JointParameter,
    },
    /// A parameter of RGL coupling `coupling` (index into `rhythm_couplings`).
    Coupling {
        /// Coupling index.
        coupling: usize,
        /// Which parameter.
        parameter: CouplingParameter,
    },
    /// A parameter of the network's start-up mask.
    Mask {
        /// Which parameter.
        parameter: MaskParameter,
    },
}

/// A transition of one network parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScheduledTransition {
    /// The parameter.
    pub target: TransitionTarget,
    /// When, how and to what.
    pub transition: Transition,
}

/// A network parameter named by its units' names, as a scene or the
/// builder names it; [`NetworkSpec::resolve`](crate::network::NetworkSpec::resolve) turns it into the
/// [`TransitionTarget`] of one spec.
///
/// In a scene file: `Unit("yaw", Amplitude)`, `Joint("yaw", 3, Amplitude)`,
/// `Coupling("pitch", "yaw", PhaseBias)` (the coupling `between: ("pitch",
/// "yaw")`), `Mask(Steepness)` or `Mask(Midpoint)`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NamedParameter {
    /// A parameter of the unit of this name (on the unit and every joint of it).
    Unit(String, UnitParameter),
    /// A parameter of joint `k` (from the head) of the unit of this name.
    Joint(String, usize, JointParameter),
    /// A parameter of the RGL coupling from the first unit to the second.
    Coupling(String, String, CouplingParameter),
    /// A parameter of the start-up mask.
    Mask(MaskParameter),
}

/// The joint parameter a unit parameter sets on each joint of the unit.
pub(crate) fn parameter_of_unit(parameter: UnitParameter) -> JointParameter {
    match parameter {
        UnitParameter::Amplitude => JointParameter::Amplitude,
        UnitParameter::Offset => JointParameter::Offset,
        UnitParameter::TimeConstant => JointParameter::TimeConstant,
        UnitParameter::Gain => JointParameter::Gain,
        UnitParameter::Frequency => JointParameter::Frequency,
        UnitParameter::HarmonicSin(m) => JointParameter::HarmonicSin(m),
        UnitParameter::HarmonicCos(m) => JointParameter::HarmonicCos(m),
        _ => unreachable!("not a motoneuron parameter: {parameter:?}"),
    }
}
