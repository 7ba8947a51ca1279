#![doc = include_str!("../README.md")]
//!
//! # In the code
//!
//! Three layers of neurons generate the joint commands of a snake robot:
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
pub mod columns;
pub mod dmp;
pub mod feedback;
pub mod flat;
pub mod kernel;
pub mod kuramoto;
pub mod lanes;
pub mod mask;
pub mod media;
pub mod network;
pub mod parameter;
pub mod random;
pub mod rk4;
pub mod serpenoid;
pub mod terrain;
pub mod transition;
pub mod trig;

/// A number as messages show it: between 10⁻³ and 10¹⁵ in magnitude its
/// shortest decimal, or six significant digits if that is long
/// (`0.00347222`); scientific beyond (`1e308`, not 309 digits; `2.0833e-7`,
/// not `0.000000`).
pub fn readable(v: f64) -> String {
    let magnitude = v.abs();
    if v == 0.0 || !v.is_finite() {
        format!("{v}")
    } else if (1e-3..1e15).contains(&magnitude) {
        let shortest = format!("{v}");
        if shortest.len() <= 10 {
            return shortest;
        }
        // Six significant digits, trailing zeros dropped.
        let decimals = (5 - magnitude.log10().floor() as i32).max(0) as usize;
        let fixed = format!("{v:.decimals$}");
        if fixed.contains('.') {
            fixed.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            fixed
        }
    } else if magnitude < 1e-3 {
        format!("{v:.4e}")
    } else {
        format!("{v:e}")
    }
}

/// The types needed to describe and run a network.
pub mod prelude {
    pub use crate::dmp::{DesiredFunction, DmpGains, DmpMode, Harmonic};
    pub use crate::flat::FlatCpg;
    pub use crate::kernel::{DenseCpg, KernelFault};
    pub use crate::mask::StartupMask;
    pub use crate::network::{
        CouplingParameter, JointParameter, MaskParameter, NamedParameter, NetworkBuilder, NetworkSpec,
        TransitionTarget, UnitBuilder, UnitParameter,
    };
    pub use crate::serpenoid::{JointWave, SerpenoidShape};
    pub use crate::transition::{Transition, TransitionShape};
}

#[cfg(test)]
mod tests {
    #[test]
    fn readable_numbers() {
        use super::readable;
        assert_eq!(readable(1e308), "1e308");
        assert_eq!(readable(-1e308), "-1e308");
        assert_eq!(readable(2.0833333e-7), "2.0833e-7");
        assert_eq!(readable(1.0 / 288.0), "0.00347222");
        assert_eq!(readable(0.25), "0.25");
        assert_eq!(readable(80.0), "80");
        assert_eq!(readable(0.0), "0");
    }
}
