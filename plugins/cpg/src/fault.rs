//! What stops the CPG: [`CpgError`], kept in [`CpgFault`] and announced
//! once as [`CpgFaulted`] (by `serpens_core::announce_fault`, which also
//! halts the step).

use std::fmt;

use bevy_ecs::prelude::*;

/// What stopped the CPG.
#[derive(Clone, Debug, PartialEq)]
pub enum CpgErrorKind {
    /// `dt` is beyond RK4's stability limit for the couplings and gains.
    StepTooLarge {
        /// The step (s).
        dt: f64,
        /// The largest stable step (s).
        max_dt: f64,
        /// The stiffest neuron or motoneuron.
        entity: Entity,
    },
    /// A phase or motoneuron state became NaN or infinite.
    Diverged {
        /// The neuron or motoneuron.
        entity: Entity,
    },
    /// A coupling names an entity that is not an interneuron.
    DanglingCoupling {
        /// The receiving neuron.
        neuron: Entity,
        /// The missing source.
        source: Entity,
    },
    /// A motoneuron is driven by an entity that is not an interneuron.
    DanglingDriver {
        /// The motoneuron.
        motoneuron: Entity,
        /// The missing driver.
        driver: Entity,
    },
}

/// An error that stopped the CPG at simulation time `time`.
#[derive(Clone, Debug, PartialEq)]
pub struct CpgError {
    /// Simulation time of the step that failed (s).
    pub time: f64,
    /// What happened.
    pub kind: CpgErrorKind,
}

impl fmt::Display for CpgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at t = {} s: ", self.time)?;
        match &self.kind {
            CpgErrorKind::StepTooLarge { dt, max_dt, entity } => write!(
                f,
                "dt = {dt} s is too large for the couplings and gains of neuron {entity} (RK4 is stable up to {max_dt:.6} s)"
            ),
            CpgErrorKind::Diverged { entity } => {
                write!(f, "the CPG diverged: the state of {entity} is not finite")
            }
            CpgErrorKind::DanglingCoupling { neuron, source } => {
                write!(f, "neuron {neuron} is coupled to {source}, which is not an interneuron")
            }
            CpgErrorKind::DanglingDriver { motoneuron, driver } => {
                write!(f, "motoneuron {motoneuron} is driven by {driver}, which is not an interneuron")
            }
        }
    }
}

impl std::error::Error for CpgError {}

/// The first error that stopped the CPG, if any. While it is set the CPG does
/// not integrate and the clock does not advance.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct CpgFault(pub Option<CpgError>);

/// The CPG stopped: it no longer integrates and its clock stands still.
/// Written once, in the step that failed; [`CpgFault`] keeps the error.
#[derive(Message, Clone, Debug, PartialEq)]
pub struct CpgFaulted(pub CpgError);

impl serpens_core::Fault for CpgFault {
    type Message = CpgFaulted;
    fn announcement(&self) -> Option<CpgFaulted> {
        self.0.clone().map(CpgFaulted)
    }
}
