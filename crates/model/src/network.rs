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

use std::fmt;

use crate::dmp::{DesiredFunction, DmpGains};
use crate::feedback::{FeedbackSpec, PhaseFeedbackSpec};
use crate::mask::StartupMask;
use crate::serpenoid::SerpenoidShape;
use crate::transition::{Transition, TransitionShape};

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

// ---------------------------------------------------------------------------
// The expanded graph
// ---------------------------------------------------------------------------

/// Which layer a neuron belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NeuronRole {
    /// The RGL neuron of unit `unit`.
    Rhythm {
        /// Unit index.
        unit: usize,
    },
    /// The PGL neuron of joint `joint` of unit `unit`.
    Pattern {
        /// Unit index.
        unit: usize,
        /// Joint index within the unit.
        joint: usize,
    },
}

/// One incoming coupling of a neuron, by neuron index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CouplingEdge {
    /// Index of the source neuron in [`NetworkGraph::neurons`].
    pub source: usize,
    /// `w`.
    pub weight: f64,
    /// `ϕ` (rad).
    pub phase_bias: f64,
}

/// An interneuron of the expanded graph.
#[derive(Clone, Debug, PartialEq)]
pub struct NeuronNode {
    /// Layer and position.
    pub role: NeuronRole,
    /// Intrinsic frequency (Hz).
    pub frequency: f64,
    /// Initial phase (rad).
    pub initial_phase: f64,
    /// Incoming couplings, in evaluation order.
    pub couplings: Vec<CouplingEdge>,
}

/// A motoneuron of the expanded graph.
#[derive(Clone, Debug, PartialEq)]
pub struct MotoneuronNode {
    /// Unit index.
    pub unit: usize,
    /// Joint index within the unit.
    pub joint: usize,
    /// Index of the driving PGL neuron in [`NetworkGraph::neurons`].
    pub driver: usize,
    /// `y_des(θ)`.
    pub desired: DesiredFunction,
    /// `τ`, `α`, mode.
    pub gains: DmpGains,
    /// `y(0)`.
    pub initial_y: f64,
    /// `z(0)`.
    pub initial_z: f64,
}

/// Neurons (RGL first, in unit order, then PGL in unit and body order) and
/// motoneurons (one per PGL neuron, same order).
#[derive(Clone, Debug, PartialEq)]
pub struct NetworkGraph {
    /// RGL and PGL interneurons.
    pub neurons: Vec<NeuronNode>,
    /// MNL motoneurons.
    pub motoneurons: Vec<MotoneuronNode>,
}

/// One scalar parameter of the expanded graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParameterRef {
    /// Frequency of neuron `neuron`.
    Frequency {
        /// Neuron index.
        neuron: usize,
    },
    /// Weight of the coupling into `neuron` from `source`.
    CouplingWeight {
        /// Receiving neuron.
        neuron: usize,
        /// Source neuron.
        source: usize,
    },
    /// Phase bias of the coupling into `neuron` from `source`.
    CouplingPhaseBias {
        /// Receiving neuron.
        neuron: usize,
        /// Source neuron.
        source: usize,
    },
    /// `A` of motoneuron `motoneuron`.
    Amplitude {
        /// Motoneuron index.
        motoneuron: usize,
    },
    /// `γ` of motoneuron `motoneuron`.
    Offset {
        /// Motoneuron index.
        motoneuron: usize,
    },
    /// `τ` of motoneuron `motoneuron`.
    TimeConstant {
        /// Motoneuron index.
        motoneuron: usize,
    },
    /// `α` of motoneuron `motoneuron`.
    Gain {
        /// Motoneuron index.
        motoneuron: usize,
    },
    /// `a_m` of motoneuron `motoneuron`'s harmonic of order `order`.
    HarmonicSin {
        /// Motoneuron index.
        motoneuron: usize,
        /// `m`.
        order: u32,
    },
    /// `b_m` of motoneuron `motoneuron`'s harmonic of order `order`.
    HarmonicCos {
        /// Motoneuron index.
        motoneuron: usize,
        /// `m`.
        order: u32,
    },
    /// A parameter of the network's start-up mask.
    Mask(MaskParameter),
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

    /// Expand into neurons, couplings and motoneurons (see the module docs).
    /// Assumes a valid spec ([`NetworkSpec::validate`]).
    pub fn graph(&self) -> NetworkGraph {
        let mut neurons: Vec<NeuronNode> = self
            .units
            .iter()
            .enumerate()
            .map(|(u, unit)| NeuronNode {
                role: NeuronRole::Rhythm { unit: u },
                frequency: unit.frequency,
                initial_phase: unit.initial_phase,
                couplings: Vec::new(),
            })
            .collect();
        for c in &self.rhythm_couplings {
            neurons[c.a].couplings.push(CouplingEdge {
                source: c.b,
                weight: c.weight,
                phase_bias: c.phase_bias,
            });
            neurons[c.b].couplings.push(CouplingEdge {
                source: c.a,
                weight: c.weight,
                phase_bias: -c.phase_bias,
            });
        }
        let mut motoneurons = Vec::with_capacity(self.joint_count());
        for (u, unit) in self.units.iter().enumerate() {
            let n = unit.joints.len();
            for (k, joint) in unit.joints.iter().enumerate() {
                let index = self.pattern_index(u, k);
                let mut couplings = Vec::with_capacity(3);
                if k == 0 {
                    couplings.push(CouplingEdge {
                        source: self.rhythm_index(u),
                        weight: unit.drive_weight,
                        phase_bias: unit.drive_phase_bias,
                    });
                } else {
                    let (weight, lag) = unit.pair(k);
                    couplings.push(CouplingEdge { source: index - 1, weight, phase_bias: lag });
                }
                if k + 1 < n {
                    let (weight, lag) = unit.pair(k + 1);
                    couplings.push(CouplingEdge { source: index + 1, weight, phase_bias: -lag });
                }
                neurons.push(NeuronNode {
                    role: NeuronRole::Pattern { unit: u, joint: k },
                    frequency: joint.frequency,
                    initial_phase: joint.initial_phase,
                    couplings,
                });
                motoneurons.push(MotoneuronNode {
                    unit: u,
                    joint: k,
                    driver: index,
                    desired: joint.desired.clone(),
                    gains: joint.gains,
                    initial_y: joint.initial_y,
                    initial_z: joint.initial_z,
                });
            }
        }
        NetworkGraph { neurons, motoneurons }
    }

    /// The graph parameters a transition moves, each with the transition it
    /// follows (phase biases of reverse edges get the negated target, so the
    /// pair stays antisymmetric at every instant).
    pub fn expand_transition(&self, scheduled: &ScheduledTransition) -> Vec<(ParameterRef, Transition)> {
        let tr = scheduled.transition;
        let negated = Transition { to: -tr.to, ..tr };
        let mut out = Vec::new();
        match scheduled.target {
            TransitionTarget::Unit { unit, parameter } => {
                let n = self.units[unit].joints.len();
                let motoneurons = (0..n).map(|k| self.motoneuron_index(unit, k));
                let chain = || {
                    (0..n.saturating_sub(1))
                        .map(|k| (self.pattern_index(unit, k), self.pattern_index(unit, k + 1)))
                };
                match parameter {
                    UnitParameter::Frequency => {
                        out.push((ParameterRef::Frequency { neuron: self.rhythm_index(unit) }, tr));
                        for k in 0..n {
                            out.push((ParameterRef::Frequency { neuron: self.pattern_index(unit, k) }, tr));
                        }
                    }
                    UnitParameter::RhythmFrequency => {
                        out.push((ParameterRef::Frequency { neuron: self.rhythm_index(unit) }, tr));
                    }
                    UnitParameter::Weight => {
                        for (a, b) in chain() {
                            out.push((ParameterRef::CouplingWeight { neuron: a, source: b }, tr));
                            out.push((ParameterRef::CouplingWeight { neuron: b, source: a }, tr));
                        }
                    }
                    UnitParameter::DriveWeight | UnitParameter::DrivePhaseBias => {
                        let (neuron, source) = (self.pattern_index(unit, 0), self.rhythm_index(unit));
                        out.push(match parameter {
                            UnitParameter::DriveWeight => {
                                (ParameterRef::CouplingWeight { neuron, source }, tr)
                            }
                            _ => (ParameterRef::CouplingPhaseBias { neuron, source }, tr),
                        });
                    }
                    UnitParameter::Lag => {
                        for (a, b) in chain() {
                            out.push((ParameterRef::CouplingPhaseBias { neuron: a, source: b }, negated));
                            out.push((ParameterRef::CouplingPhaseBias { neuron: b, source: a }, tr));
                        }
                    }
                    UnitParameter::Amplitude
                    | UnitParameter::Offset
                    | UnitParameter::TimeConstant
                    | UnitParameter::Gain
                    | UnitParameter::HarmonicSin(_)
                    | UnitParameter::HarmonicCos(_) => {
                        for motoneuron in motoneurons {
                            out.push((motoneuron_parameter(parameter_of_unit(parameter), motoneuron), tr));
                        }
                    }
                }
            }
            TransitionTarget::Joint { unit, joint, parameter } => match parameter {
                JointParameter::Frequency => {
                    out.push((ParameterRef::Frequency { neuron: self.pattern_index(unit, joint) }, tr));
                }
                JointParameter::Weight | JointParameter::Lag if joint > 0 => {
                    let (a, b) = (self.pattern_index(unit, joint - 1), self.pattern_index(unit, joint));
                    if parameter == JointParameter::Weight {
                        out.push((ParameterRef::CouplingWeight { neuron: a, source: b }, tr));
                        out.push((ParameterRef::CouplingWeight { neuron: b, source: a }, tr));
                    } else {
                        out.push((ParameterRef::CouplingPhaseBias { neuron: a, source: b }, negated));
                        out.push((ParameterRef::CouplingPhaseBias { neuron: b, source: a }, tr));
                    }
                }
                // Joint 0 has no previous joint (validation refuses it).
                JointParameter::Weight | JointParameter::Lag => {}
                other => out.push((motoneuron_parameter(other, self.motoneuron_index(unit, joint)), tr)),
            },
            TransitionTarget::Mask { parameter } => out.push((ParameterRef::Mask(parameter), tr)),
            TransitionTarget::Coupling { coupling, parameter } => {
                let c = self.rhythm_couplings[coupling];
                match parameter {
                    CouplingParameter::Weight => {
                        out.push((ParameterRef::CouplingWeight { neuron: c.a, source: c.b }, tr));
                        out.push((ParameterRef::CouplingWeight { neuron: c.b, source: c.a }, tr));
                    }
                    CouplingParameter::PhaseBias => {
                        out.push((ParameterRef::CouplingPhaseBias { neuron: c.a, source: c.b }, tr));
                        out.push((ParameterRef::CouplingPhaseBias { neuron: c.b, source: c.a }, negated));
                    }
                }
            }
        }
        out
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

    /// Whether the network closes any loop (controllers or phase feedback).
    pub fn has_feedback(&self) -> bool {
        !self.feedback.is_empty() || !self.phase_feedback.is_empty()
    }
}

fn parameter_of_unit(parameter: UnitParameter) -> JointParameter {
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

fn motoneuron_parameter(parameter: JointParameter, motoneuron: usize) -> ParameterRef {
    match parameter {
        JointParameter::Amplitude => ParameterRef::Amplitude { motoneuron },
        JointParameter::Offset => ParameterRef::Offset { motoneuron },
        JointParameter::TimeConstant => ParameterRef::TimeConstant { motoneuron },
        JointParameter::Gain => ParameterRef::Gain { motoneuron },
        JointParameter::HarmonicSin(order) => ParameterRef::HarmonicSin { motoneuron, order },
        JointParameter::HarmonicCos(order) => ParameterRef::HarmonicCos { motoneuron, order },
        JointParameter::Frequency | JointParameter::Weight | JointParameter::Lag => {
            unreachable!("{parameter:?} belongs to the PGL neurons")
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

// ---------------------------------------------------------------------------
// Builder
// ---------------------------------------------------------------------------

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
    transitions: Vec<(NamedTarget, Transition)>,
    feedback: Vec<FeedbackSpec>,
    phase_feedback: Vec<PhaseFeedbackSpec>,
}

#[derive(Clone, Debug)]
enum NamedTarget {
    Unit(String, UnitParameter),
    Joint(String, usize, JointParameter),
    Coupling(String, String, CouplingParameter),
    Mask(MaskParameter),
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
        self.transitions.push((NamedTarget::Mask(parameter), transition));
        self
    }

    /// Schedule a transition of a unit parameter.
    pub fn unit_transition(mut self, unit: &str, parameter: UnitParameter, transition: Transition) -> Self {
        self.transitions.push((NamedTarget::Unit(unit.into(), parameter), transition));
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
        self.transitions.push((NamedTarget::Joint(unit.into(), joint, parameter), transition));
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
        self.transitions.push((NamedTarget::Coupling(a.into(), b.into(), parameter), transition));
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
            let unknown = |name: &str| SpecError {
                path: format!("transitions[{i}].target"),
                message: format!("unknown unit `{name}`"),
            };
            let target = match target {
                NamedTarget::Unit(u, parameter) => find(u)
                    .map(|unit| TransitionTarget::Unit { unit, parameter: *parameter })
                    .ok_or_else(|| unknown(u)),
                NamedTarget::Joint(u, joint, parameter) => find(u)
                    .map(|unit| TransitionTarget::Joint { unit, joint: *joint, parameter: *parameter })
                    .ok_or_else(|| unknown(u)),
                NamedTarget::Mask(parameter) => Ok(TransitionTarget::Mask { parameter: *parameter }),
                NamedTarget::Coupling(a, b, parameter) => {
                    let (ia, ib) = (find(a), find(b));
                    match rhythm_couplings.iter().position(|c| (Some(c.a), Some(c.b)) == (ia, ib)) {
                        Some(coupling) => Ok(TransitionTarget::Coupling { coupling, parameter: *parameter }),
                        None => Err(SpecError {
                            path: format!("transitions[{i}].target"),
                            message: format!("no rhythm coupling from `{a}` to `{b}`"),
                        }),
                    }
                }
            };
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

#[cfg(test)]
mod tests {
    use super::*;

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
