//! The mathematics of the serpens triple-layered CPG.
//!
//! Three layers of neurons generate the joint commands of a snake robot
//! (DESIGN §1):
//!
//! - the **rhythm generation layer** (RGL): one Kuramoto phase oscillator per
//!   functional unit (e.g. the pitch joints, the yaw joints), mutually coupled —
//!   it fixes the phase relation *between* units ([`kuramoto`]);
//! - the **pattern generation layer** (PGL): one Kuramoto oscillator per joint,
//!   chained within its unit and driven one-way by its unit's RGL neuron — it
//!   fixes the phase relation of joints *within* a unit;
//! - the **motoneuron layer** (MNL): one periodic DMP per joint mapping its PGL
//!   phase to a joint angle ([`dmp`]), faded in by a start-up mask ([`mask`]).
//!
//! Parameters move smoothly with [`transition`]s; the whole CPG is one ODE
//! integrated by classical RK4 ([`rk4`], [`kernel`]). Topologies of any size
//! are described by [`network::NetworkSpec`] and built with
//! [`network::NetworkBuilder`].
//!
//! Everything is `f64`, time in seconds, angles in radians, frequencies in Hz.

pub mod body;
pub mod dmp;
pub mod feedback;
pub mod flat;
pub mod kernel;
pub mod kuramoto;
pub mod mask;
pub mod network;
pub mod rk4;
pub mod serpenoid;
pub mod transition;
pub mod trig;

/// The types needed to describe and run a network.
pub mod prelude {
    pub use crate::dmp::{DesiredFunction, DmpGains, DmpMode, Harmonic};
    pub use crate::flat::FlatCpg;
    pub use crate::kernel::{DenseCpg, KernelFault};
    pub use crate::mask::StartupMask;
    pub use crate::network::{
        CouplingParameter, JointParameter, NetworkBuilder, NetworkSpec, TransitionTarget, UnitBuilder,
        UnitParameter,
    };
    pub use crate::serpenoid::{JointWave, SerpenoidShape};
    pub use crate::transition::{Transition, TransitionShape};
}
