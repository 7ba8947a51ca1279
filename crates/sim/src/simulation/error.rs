//! [`SimulationError`]: why a simulation cannot start or go on, with the
//! CPG's errors told in the network's names (`pgl.yaw.3`).

use serpens_cpg::{CpgError, CpgErrorKind};
use serpens_physics::PhysicsError;

use super::Simulation;
use crate::spawn::SpawnError;

/// Why a simulation cannot start or go on.
#[derive(Clone, Debug, PartialEq)]
pub enum SimulationError {
    /// The scene's robots could not be spawned.
    Spawn(SpawnError),
    /// The CPG stopped; `message` names the neuron (`pgl.yaw.3`).
    Cpg {
        /// The error.
        error: CpgError,
        /// It, in the network's names: `at t = … s: …`.
        message: String,
    },
    /// The physics stopped; `message` names the robot when there are several.
    Physics {
        /// The error.
        error: PhysicsError,
        /// It, with the robot's name: `physics stopped at t = … s: …`.
        message: String,
    },
}

impl std::fmt::Display for SimulationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimulationError::Spawn(e) => write!(f, "{e}"),
            SimulationError::Cpg { message, .. } | SimulationError::Physics { message, .. } => {
                f.write_str(message)
            }
        }
    }
}

impl std::error::Error for SimulationError {}

impl From<SpawnError> for SimulationError {
    fn from(e: SpawnError) -> Self {
        SimulationError::Spawn(e)
    }
}

impl Simulation {
    /// `e` at its time, in the network's names.
    pub(super) fn describe_error(&self, e: &CpgError) -> String {
        let what = match &e.kind {
            CpgErrorKind::StepTooLarge { dt, max_dt, entity } => format!(
                "dt = {dt} s is too large for the couplings of {} (RK4 is stable up to {max_dt:.6} s)",
                self.name_of(*entity)
            ),
            CpgErrorKind::Diverged { entity } => {
                format!("the CPG diverged: the state of {} is no longer finite", self.name_of(*entity))
            }
            CpgErrorKind::DanglingCoupling { neuron, source } => {
                format!(
                    "{} is coupled to {}, which is not a neuron",
                    self.name_of(*neuron),
                    self.name_of(*source)
                )
            }
            CpgErrorKind::DanglingDriver { motoneuron, driver } => {
                format!(
                    "{} is driven by {}, which is not a neuron",
                    self.name_of(*motoneuron),
                    self.name_of(*driver)
                )
            }
        };
        format!("at t = {:.6} s: {what}", e.time)
    }
}
