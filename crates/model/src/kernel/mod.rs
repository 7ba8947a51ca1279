//! The whole CPG as dense arrays: one ODE over every phase `θ`, motoneuron
//! output `y` and velocity state `z`, integrated with classical RK4.
//!
//! State layout: `x = [θ_0 … θ_{n−1} | y_0 … y_{m−1} | z_0 … z_{m−1}]` for `n`
//! interneurons (RGL and PGL alike) and `m` motoneurons. Couplings are
//! directed edges grouped by receiving neuron (CSR, the edge order); their
//! parameters and per-stage values are laid out in [`crate::lanes`]' table,
//! where row `k` holds every neuron's `k`-th coupling. Each right-hand side
//! evaluation:
//!
//! 1. moves the parameters under transition to the stage time (exact `p`, `ṗ`, `p̈`);
//! 2. takes one `sin_cos` per neuron ([`crate::trig`]) and forms every coupling's
//!    `sin/cos(θ_j − θ_i − ϕ_ij)` from those and the cached `sin/cos ϕ_ij`
//!    ([`crate::kuramoto::coupling_sin_cos`]) — the sine of each PGL phase is
//!    reused by its motoneuron;
//! 3. sums `θ̇_i = ω_i + Σ w_ij sin(·) + s_i cos θ_i` in each neuron's
//!    coupling order (`s_i`: the sensory input, zero without feedback);
//! 4. forms the analytic `θ̈_i` of every neuron the same way ([`crate::kuramoto`]);
//! 5. for each motoneuron, the desired motion at its driver's phase and its
//!    DMP ([`crate::dmp`]).
//!
//! [`RhsKernel::Vectorized`] (the default) runs each of these as passes over
//! all neurons, table rows or motoneurons, loops without branches that the
//! compiler vectorizes, built twice: for the build target (SSE2 on x86-64)
//! and for AVX2, chosen at run time. A pass reads contiguous memory on both
//! sides of a coupling: it goes over a row in runs of consecutive sources
//! ([`crate::lanes::IndexRuns`]; in a chain a row is a few long runs), and
//! over the motoneurons in runs of consecutive drivers, instead of gathering
//! by index. The motoneurons' parameters are columns ([`MovingColumns`]).
//! [`RhsKernel::Reference`] goes neuron by neuron as the equations read.
//! Every element does the same IEEE-754 operations in the same order in all
//! of them (a padding cell of the table adds `−0.0`, which changes no sum),
//! so the results are bit-identical whichever runs, on any x86-64 machine
//! (tested).
//!
//! The ECS plugin and [`crate::flat::FlatCpg`] both drive this kernel, so both
//! give the same numbers.

use std::f64::consts::TAU;
use std::fmt;

use crate::dmp::{
    DesiredFunction, DmpGains, DmpMode, Harmonic, HarmonicRates, HarmonicSumColumns, HarmonicSums, Moving,
    MovingColumns, desired_motion, desired_motion_with, harmonic_sums, transformation_rates,
    transformation_rhs,
};
use crate::kuramoto::{
    coupling_acceleration, coupling_rate, coupling_sin_cos, sensory_acceleration, sensory_rate,
};
use crate::lanes::{CouplingLanes, IndexRuns, term_or_nothing};
use crate::network::{CouplingEdge, NetworkGraph, ParameterRef, RK4_STABILITY_LIMIT};
use crate::rk4::{OdeSystem, Rk4};
use crate::transition::Schedule;
use crate::trig::sin_cos_each;

/// An interneuron as the kernel is built from it.
#[derive(Clone, Copy, Debug)]
pub struct KernelNeuron<'a> {
    /// Intrinsic frequency (Hz).
    pub frequency: f64,
    /// Current phase (rad).
    pub phase: f64,
    /// Incoming couplings (`source` is a kernel neuron index).
    pub couplings: &'a [CouplingEdge],
}

/// A motoneuron as the kernel is built from it.
#[derive(Clone, Copy, Debug)]
pub struct KernelMotoneuron<'a> {
    /// Kernel index of the driving PGL neuron.
    pub driver: usize,
    /// Current output `y`.
    pub y: f64,
    /// Current velocity state `z = τ·ẏ`.
    pub z: f64,
    /// Desired function.
    pub desired: &'a DesiredFunction,
    /// Gains.
    pub gains: DmpGains,
}

/// One scalar parameter of the kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParameterSlot {
    /// Frequency of a neuron.
    Frequency(usize),
    /// Weight of an edge.
    Weight(usize),
    /// Phase bias of an edge.
    PhaseBias(usize),
    /// `A` of a motoneuron.
    Amplitude(usize),
    /// `γ` of a motoneuron.
    Offset(usize),
    /// `τ` of a motoneuron.
    TimeConstant(usize),
    /// `α` of a motoneuron.
    Gain(usize),
    /// `a_m` of harmonic `i` of motoneuron `j`: `(j, i)`.
    HarmonicSin(usize, usize),
    /// `b_m` of harmonic `i` of motoneuron `j`: `(j, i)`.
    HarmonicCos(usize, usize),
}

/// Which state variable a fault concerns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateRef {
    /// Phase of neuron `i`.
    Phase(usize),
    /// Output `y` of motoneuron `j`.
    Output(usize),
    /// Velocity state `z` of motoneuron `j`.
    Velocity(usize),
}

/// Why a step was not taken or not kept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KernelFault {
    /// `dt` exceeds RK4's stability limit for the current couplings and gains.
    StepTooLarge {
        /// The step asked for (s).
        dt: f64,
        /// The largest stable step (s).
        max_dt: f64,
        /// The stiffest state variable.
        stiffest: StateRef,
    },
    /// A state variable became NaN or infinite.
    Diverged {
        /// The first non-finite variable.
        at: StateRef,
    },
}

impl fmt::Display for KernelFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KernelFault::StepTooLarge { dt, max_dt, stiffest } => write!(
                f,
                "dt = {dt} s is too large for the couplings and gains (RK4 is stable up to {max_dt:.6} s here; stiffest: {stiffest:?})"
            ),
            KernelFault::Diverged { at } => write!(f, "the CPG diverged ({at:?} is not finite)"),
        }
    }
}

impl std::error::Error for KernelFault {}

/// Topology, parameters and scratch space: the right-hand side of the ODE.
#[derive(Clone, Debug, Default)]
pub struct CpgSystem {
    /// `ω_i = 2π f_i` per neuron.
    pub omega: Vec<f64>,
    omega_rate: Vec<f64>,
    /// Sensory input `s_i = σ·F` per neuron, held over a step ([`crate::kuramoto`]).
    phase_input: Vec<f64>,
    /// Neuron `i`'s incoming edges are `edge_offsets[i]..edge_offsets[i+1]`.
    pub edge_offsets: Vec<u32>,
    /// Receiving neuron of each edge.
    pub edge_target: Vec<u32>,
    /// Source neuron of each edge.
    pub edge_source: Vec<u32>,
    /// `ϕ` per edge (edge order).
    phase_bias: Vec<f64>,
    /// Where each edge's parameters and per-stage values sit: the arrays
    /// below are in [`CouplingLanes`] positions, not in edge order.
    lanes: CouplingLanes,
    weight: Vec<f64>,
    weight_rate: Vec<f64>,
    /// `sin ϕ` and `cos ϕ`, kept with `phase_bias`.
    bias_sin: Vec<f64>,
    bias_cos: Vec<f64>,
    phase_bias_rate: Vec<f64>,
    /// Driving neuron of each motoneuron ([`CpgSystem::driver`]).
    driver: Vec<u32>,
    /// `driver` as runs of consecutive drivers, which the motoneuron pass reads in place.
    driver_runs: IndexRuns,
    /// `A` (with rates under transition) per motoneuron.
    amplitude: MovingColumns,
    /// `γ` (with rates under transition) per motoneuron.
    offset: MovingColumns,
    /// The gains per motoneuron, a column each.
    tau: Vec<f64>,
    alpha: Vec<f64>,
    mode: Vec<DmpMode>,
    /// Extra harmonics per motoneuron (set with [`CpgSystem::set_harmonics`]).
    harmonics: Vec<Vec<Harmonic>>,
    /// Their coefficients' rates under transition, one per harmonic.
    harmonic_rates: Vec<Vec<HarmonicRates>>,
    /// The motoneurons that have harmonics, in order.
    harmonic_motoneurons: Vec<u32>,
    drivers: Vec<(ParameterSlot, Schedule)>,
    /// [`CpgSystem::stiffness`], kept until a weight, a gain or the drivers change.
    stiffness_cache: Option<(f64, StateRef)>,
    kernel: RhsKernel,
    /// Per stage: `sin θ`, `cos θ` and `θ̈` per neuron; `sin`, `cos` of each
    /// coupling's argument (lane positions); the harmonics' sums per
    /// motoneuron (zero without harmonics).
    phase_sin: Vec<f64>,
    phase_cos: Vec<f64>,
    phase_acceleration: Vec<f64>,
    edge_sin: Vec<f64>,
    edge_cos: Vec<f64>,
    harmonic_sums: HarmonicSumColumns,
}

/// How the right-hand side is evaluated. All three give the same bits: a
/// vectorized loop does each element's IEEE-754 operations in the scalar
/// order (Rust never reassociates nor fuses a multiply and an add), so the
/// results do not depend on the instruction set; they differ only in speed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RhsKernel {
    /// Passes over all neurons, couplings and motoneurons, each a loop the
    /// compiler vectorizes: four elements to an instruction with AVX2 where
    /// the processor has it (detected at run time), two with SSE2 or NEON
    /// otherwise.
    #[default]
    Vectorized,
    /// As `Vectorized`, never with instructions beyond the build target's.
    Portable,
    /// One neuron, coupling and motoneuron at a time, in the order the
    /// equations read: the reference the others are checked against.
    Reference,
}

impl RhsKernel {
    /// Whether this kernel runs its AVX2 build here: `Vectorized` on a
    /// processor that has AVX2 (detected at run time, cached by `std`).
    fn uses_avx2(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        return self == RhsKernel::Vectorized && std::arch::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        return false;
    }
}

/// A CPG ready to integrate: [`CpgSystem`] plus its state and RK4 buffers.
#[derive(Clone, Debug, Default)]
pub struct DenseCpg {
    /// Right-hand side.
    pub system: CpgSystem,
    /// `[θ | y | z]`.
    pub state: Vec<f64>,
    rk4: Rk4,
    /// The state after the step being taken (kept only if finite).
    next: Vec<f64>,
}

mod dense;
mod rhs;
mod system;
#[cfg(test)]
mod tests;
