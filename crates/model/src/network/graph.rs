//! The expanded graph of a network: neurons with their couplings, motoneurons
//! with their drivers, and the scalar parameters a transition moves.

use super::*;
use crate::transition::Transition;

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
