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

impl DenseCpg {
    /// Compile neurons (with their incoming couplings) and motoneurons.
    pub fn new<'a>(
        neurons: impl IntoIterator<Item = KernelNeuron<'a>>,
        motoneurons: impl IntoIterator<Item = KernelMotoneuron<'a>>,
    ) -> Self {
        let mut s = CpgSystem::default();
        let (mut phases, mut weights) = (Vec::new(), Vec::new());
        s.edge_offsets.push(0);
        for (i, n) in neurons.into_iter().enumerate() {
            s.omega.push(TAU * n.frequency);
            phases.push(n.phase);
            for c in n.couplings {
                s.edge_target.push(i as u32);
                s.edge_source.push(c.source as u32);
                weights.push(c.weight);
                s.phase_bias.push(c.phase_bias);
            }
            s.edge_offsets.push(s.edge_target.len() as u32);
        }
        s.lanes = CouplingLanes::new(&s.edge_offsets, &s.edge_source);
        // Padding cells: no weight, no bias (`sin ϕ = 0`, `cos ϕ = 1`).
        let positions = s.lanes.len();
        (s.weight, s.weight_rate, s.phase_bias_rate) =
            (vec![0.0; positions], vec![0.0; positions], vec![0.0; positions]);
        (s.bias_sin, s.bias_cos) = (vec![0.0; positions], vec![1.0; positions]);
        for (e, &weight) in weights.iter().enumerate() {
            let at = s.lanes.of(e);
            s.weight[at] = weight;
            (s.bias_sin[at], s.bias_cos[at]) = s.phase_bias[e].sin_cos();
        }
        let (mut ys, mut zs) = (Vec::new(), Vec::new());
        for (j, m) in motoneurons.into_iter().enumerate() {
            if !m.desired.harmonics.is_empty() {
                s.harmonic_motoneurons.push(j as u32);
            }
            s.driver.push(m.driver as u32);
            s.amplitude.push(Moving::at_rest(m.desired.amplitude));
            s.offset.push(Moving::at_rest(m.desired.offset));
            s.tau.push(m.gains.tau);
            s.alpha.push(m.gains.alpha);
            s.mode.push(m.gains.mode);
            s.harmonics.push(m.desired.harmonics.clone());
            s.harmonic_rates.push(vec![HarmonicRates::default(); m.desired.harmonics.len()]);
            ys.push(m.y);
            zs.push(m.z);
        }
        let n = s.omega.len();
        s.omega_rate = vec![0.0; n];
        s.phase_input = vec![0.0; n];
        (s.phase_sin, s.phase_cos, s.phase_acceleration) = (vec![0.0; n], vec![1.0; n], vec![0.0; n]);
        (s.edge_sin, s.edge_cos) = (vec![0.0; positions], vec![1.0; positions]);
        s.harmonic_sums = HarmonicSumColumns::zeros(s.driver.len());
        s.driver_runs = IndexRuns::new(&s.driver);
        phases.extend(ys);
        phases.extend(zs);
        DenseCpg { system: s, state: phases, rk4: Rk4::default(), next: Vec::new() }
    }

    /// Compile an expanded [`NetworkGraph`] at its initial state.
    pub fn from_graph(graph: &NetworkGraph) -> Self {
        Self::new(
            graph.neurons.iter().map(|n| KernelNeuron {
                frequency: n.frequency,
                phase: n.initial_phase,
                couplings: &n.couplings,
            }),
            graph.motoneurons.iter().map(|m| KernelMotoneuron {
                driver: m.driver,
                y: m.initial_y,
                z: m.initial_z,
                desired: &m.desired,
                gains: m.gains,
            }),
        )
    }

    /// Number of interneurons.
    pub fn neuron_count(&self) -> usize {
        self.system.omega.len()
    }

    /// Number of motoneurons.
    pub fn motoneuron_count(&self) -> usize {
        self.system.motoneuron_count()
    }

    /// Phases `θ`.
    pub fn phases(&self) -> &[f64] {
        &self.state[..self.neuron_count()]
    }

    /// Mutable phases `θ`.
    pub fn phases_mut(&mut self) -> &mut [f64] {
        let n = self.neuron_count();
        &mut self.state[..n]
    }

    /// Motoneuron outputs `y`.
    pub fn outputs(&self) -> &[f64] {
        let n = self.neuron_count();
        &self.state[n..n + self.motoneuron_count()]
    }

    /// Motoneuron velocity states `z`.
    pub fn velocities(&self) -> &[f64] {
        &self.state[self.neuron_count() + self.motoneuron_count()..]
    }

    /// `(y, z)` of motoneuron `j`.
    pub fn motoneuron_state(&self, j: usize) -> (f64, f64) {
        let (n, m) = (self.neuron_count(), self.motoneuron_count());
        (self.state[n + j], self.state[n + m + j])
    }

    /// Set `(y, z)` of motoneuron `j`.
    pub fn set_motoneuron_state(&mut self, j: usize, y: f64, z: f64) {
        let (n, m) = (self.neuron_count(), self.motoneuron_count());
        self.state[n + j] = y;
        self.state[n + m + j] = z;
    }

    /// Joint velocity `ẏ = z/τ` of motoneuron `j`.
    pub fn output_rate(&self, j: usize) -> f64 {
        self.motoneuron_state(j).1 / self.system.tau[j]
    }

    /// One RK4 step from `t` to `t + dt`. Refuses a `dt` beyond RK4's
    /// stability limit and reports a state that is no longer finite (the
    /// state is then left as it was before the step).
    pub fn step(&mut self, t: f64, dt: f64) -> Result<(), KernelFault> {
        let (stiffness, stiffest) = self.system.cached_stiffness();
        if dt * stiffness > RK4_STABILITY_LIMIT {
            return Err(KernelFault::StepTooLarge { dt, max_dt: RK4_STABILITY_LIMIT / stiffness, stiffest });
        }
        self.next.resize(self.state.len(), 0.0);
        #[cfg(target_arch = "x86_64")]
        let finite = if self.system.kernel.uses_avx2() {
            // SAFETY: the processor has AVX2 (`uses_avx2` detected it).
            #[allow(unsafe_code)]
            unsafe {
                self.integrate_avx2(t, dt)
            }
        } else {
            self.integrate(t, dt)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let finite = self.integrate(t, dt);
        if !finite {
            let i = self.next.iter().position(|v| !v.is_finite()).unwrap_or(0);
            return Err(KernelFault::Diverged { at: self.state_ref(i) });
        }
        std::mem::swap(&mut self.state, &mut self.next);
        Ok(())
    }

    /// [`Self::integrate`] compiled for AVX2: the stage sums `x + a·k` four
    /// states to an instruction; the same operations, the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn integrate_avx2(&mut self, t: f64, dt: f64) -> bool {
        self.integrate(t, dt)
    }

    /// The RK4 step into `next`; whether every new state is finite (one pass
    /// without an early exit, so that it vectorizes).
    #[inline(always)]
    fn integrate(&mut self, t: f64, dt: f64) -> bool {
        self.rk4.step_to(&mut self.system, t, dt, &self.state, &mut self.next);
        !self.next.iter().fold(false, |bad, v| bad | !v.is_finite())
    }

    fn state_ref(&self, i: usize) -> StateRef {
        let (n, m) = (self.neuron_count(), self.motoneuron_count());
        if i < n {
            StateRef::Phase(i)
        } else if i < n + m {
            StateRef::Output(i - n)
        } else {
            StateRef::Velocity(i - n - m)
        }
    }
}

impl CpgSystem {
    /// The neuron driving motoneuron `j`.
    pub fn driver(&self, j: usize) -> usize {
        self.driver[j] as usize
    }

    /// Number of motoneurons.
    pub fn motoneuron_count(&self) -> usize {
        self.driver.len()
    }

    /// Index of the edge into `target` from `source`.
    pub fn edge_index(&self, target: usize, source: usize) -> Option<usize> {
        let range = self.edge_offsets[target] as usize..self.edge_offsets[target + 1] as usize;
        range.into_iter().find(|&e| self.edge_source[e] as usize == source)
    }

    /// The kernel slot of a graph parameter (graph and kernel indices agree
    /// when the kernel was built with [`DenseCpg::from_graph`]).
    pub fn slot(&self, parameter: ParameterRef) -> Option<ParameterSlot> {
        Some(match parameter {
            ParameterRef::Frequency { neuron } => ParameterSlot::Frequency(neuron),
            ParameterRef::CouplingWeight { neuron, source } => {
                ParameterSlot::Weight(self.edge_index(neuron, source)?)
            }
            ParameterRef::CouplingPhaseBias { neuron, source } => {
                ParameterSlot::PhaseBias(self.edge_index(neuron, source)?)
            }
            ParameterRef::Amplitude { motoneuron } => ParameterSlot::Amplitude(motoneuron),
            ParameterRef::Offset { motoneuron } => ParameterSlot::Offset(motoneuron),
            ParameterRef::TimeConstant { motoneuron } => ParameterSlot::TimeConstant(motoneuron),
            ParameterRef::Gain { motoneuron } => ParameterSlot::Gain(motoneuron),
            ParameterRef::HarmonicSin { motoneuron, order } => {
                ParameterSlot::HarmonicSin(motoneuron, self.harmonic_index(motoneuron, order)?)
            }
            ParameterRef::HarmonicCos { motoneuron, order } => {
                ParameterSlot::HarmonicCos(motoneuron, self.harmonic_index(motoneuron, order)?)
            }
            // The mask acts on the commands, outside the kernel.
            ParameterRef::Mask(_) => return None,
        })
    }

    /// Index of motoneuron `j`'s harmonic of order `order`.
    fn harmonic_index(&self, j: usize, order: u32) -> Option<usize> {
        self.harmonics.get(j)?.iter().position(|h| h.order == order)
    }

    /// Motoneuron `j`'s extra harmonics.
    pub fn harmonics(&self, j: usize) -> &[Harmonic] {
        &self.harmonics[j]
    }

    /// Replace motoneuron `j`'s harmonics (their coefficients come to rest).
    pub fn set_harmonics(&mut self, j: usize, harmonics: &[Harmonic]) {
        if self.harmonics[j] != harmonics {
            self.harmonics[j].clear();
            self.harmonics[j].extend_from_slice(harmonics);
            self.harmonic_rates[j] = vec![HarmonicRates::default(); harmonics.len()];
            self.harmonic_sums.set(j, HarmonicSums::default());
            let listed = self.harmonic_motoneurons.binary_search(&(j as u32));
            match (listed, harmonics.is_empty()) {
                (Err(at), false) => self.harmonic_motoneurons.insert(at, j as u32),
                (Ok(at), true) => _ = self.harmonic_motoneurons.remove(at),
                _ => {}
            }
        }
    }

    /// How the right-hand side is evaluated (default [`RhsKernel::Vectorized`]).
    pub fn set_kernel(&mut self, kernel: RhsKernel) {
        self.kernel = kernel;
    }

    /// `ϕ` of edge `e`.
    pub fn phase_bias(&self, e: usize) -> f64 {
        self.phase_bias[e]
    }

    /// Set `ϕ` of edge `e` (and its cached sine and cosine, if it changed).
    pub fn set_phase_bias(&mut self, e: usize, phase_bias: f64) {
        if self.phase_bias[e] != phase_bias {
            self.phase_bias[e] = phase_bias;
            let at = self.lanes.of(e);
            (self.bias_sin[at], self.bias_cos[at]) = phase_bias.sin_cos();
        }
    }

    /// Current value of a parameter (frequencies in Hz).
    pub fn read(&self, slot: ParameterSlot) -> f64 {
        match slot {
            ParameterSlot::Frequency(i) => self.omega[i] / TAU,
            ParameterSlot::Weight(e) => self.weight(e),
            ParameterSlot::PhaseBias(e) => self.phase_bias[e],
            ParameterSlot::Amplitude(j) => self.amplitude.value[j],
            ParameterSlot::Offset(j) => self.offset.value[j],
            ParameterSlot::TimeConstant(j) => self.tau[j],
            ParameterSlot::Gain(j) => self.alpha[j],
            ParameterSlot::HarmonicSin(j, i) => self.harmonics[j][i].sin,
            ParameterSlot::HarmonicCos(j, i) => self.harmonics[j][i].cos,
        }
    }

    /// Set a parameter and its rates (frequencies in Hz).
    pub fn write(&mut self, slot: ParameterSlot, p: Moving) {
        match slot {
            ParameterSlot::Frequency(i) => {
                self.omega[i] = TAU * p.value;
                self.omega_rate[i] = TAU * p.rate;
            }
            ParameterSlot::Weight(e) => {
                self.set_weight(e, p.value);
                self.weight_rate[self.lanes.of(e)] = p.rate;
            }
            ParameterSlot::PhaseBias(e) => {
                self.set_phase_bias(e, p.value);
                self.phase_bias_rate[self.lanes.of(e)] = p.rate;
            }
            ParameterSlot::Amplitude(j) => self.amplitude.set(j, p),
            ParameterSlot::Offset(j) => self.offset.set(j, p),
            ParameterSlot::TimeConstant(j) => self.set_gains(j, DmpGains { tau: p.value, ..self.gains(j) }),
            ParameterSlot::Gain(j) => self.set_gains(j, DmpGains { alpha: p.value, ..self.gains(j) }),
            ParameterSlot::HarmonicSin(j, i) => {
                self.harmonics[j][i].sin = p.value;
                let r = &mut self.harmonic_rates[j][i];
                (r.sin_rate, r.sin_acceleration) = (p.rate, p.acceleration);
            }
            ParameterSlot::HarmonicCos(j, i) => {
                self.harmonics[j][i].cos = p.value;
                let r = &mut self.harmonic_rates[j][i];
                (r.cos_rate, r.cos_acceleration) = (p.rate, p.acceleration);
            }
        }
    }

    /// Sensory input `s_i` of neuron `i` (rad/s).
    pub fn phase_input(&self, i: usize) -> f64 {
        self.phase_input[i]
    }

    /// Set the sensory input `s_i` of neuron `i`, which adds `s_i·cos θ_i`
    /// to `θ̇_i` until it is set again.
    pub fn set_phase_input(&mut self, i: usize, input: f64) {
        if self.phase_input[i] != input {
            self.phase_input[i] = input;
            self.stiffness_cache = None;
        }
    }

    /// `w` of edge `e`.
    pub fn weight(&self, e: usize) -> f64 {
        self.weight[self.lanes.of(e)]
    }

    /// Set `w` of edge `e`.
    pub fn set_weight(&mut self, e: usize, weight: f64) {
        let at = self.lanes.of(e);
        if self.weight[at] != weight {
            self.weight[at] = weight;
            self.stiffness_cache = None;
        }
    }

    /// Gains of motoneuron `j`.
    pub fn gains(&self, j: usize) -> DmpGains {
        DmpGains { tau: self.tau[j], alpha: self.alpha[j], mode: self.mode[j] }
    }

    /// Set the gains of motoneuron `j`.
    pub fn set_gains(&mut self, j: usize, gains: DmpGains) {
        if self.gains(j) != gains {
            (self.tau[j], self.alpha[j], self.mode[j]) = (gains.tau, gains.alpha, gains.mode);
            self.stiffness_cache = None;
        }
    }

    /// Replace the parameters under transition for the next step. Each is
    /// re-evaluated at every RK4 stage time; parameters that stop being driven
    /// keep their value and come to rest.
    pub fn set_drivers(&mut self, drivers: impl IntoIterator<Item = (ParameterSlot, Schedule)>) {
        let old = std::mem::take(&mut self.drivers);
        for (slot, _) in old {
            let value = self.read(slot);
            self.write(slot, Moving::at_rest(value));
        }
        self.drivers.extend(drivers);
        // The bound counts transitions at their larger end.
        if !self.drivers.is_empty() {
            self.stiffness_cache = None;
        }
    }

    /// [`Self::stiffness`], computed again only after a weight, a gain or
    /// the set of transitions changed.
    pub fn cached_stiffness(&mut self) -> (f64, StateRef) {
        match self.stiffness_cache {
            Some(cached) => cached,
            None => {
                let fresh = self.stiffness();
                self.stiffness_cache = Some(fresh);
                fresh
            }
        }
    }

    /// Upper bound on `|λ|` of the Jacobian (Gershgorin: `2·Σ_j |w_ij| + |s_i|`
    /// per neuron, `α/(2τ)` per motoneuron), counting transitions at their
    /// larger end, and the state variable that attains it.
    pub fn stiffness(&self) -> (f64, StateRef) {
        let driven = |slot: ParameterSlot, value: f64| {
            self.drivers
                .iter()
                .filter(|(s, _)| *s == slot)
                .flat_map(|(_, schedule)| schedule.end_values())
                .fold(value, |v, p| v.max(p.abs()))
        };
        let mut best = (0.0, StateRef::Phase(0));
        for i in 0..self.omega.len() {
            let range = self.edge_offsets[i] as usize..self.edge_offsets[i + 1] as usize;
            let sum: f64 = range.map(|e| driven(ParameterSlot::Weight(e), self.weight(e).abs())).sum();
            let bound = 2.0 * sum + self.phase_input[i].abs();
            if bound > best.0 {
                best = (bound, StateRef::Phase(i));
            }
        }
        for j in 0..self.tau.len() {
            let g = self.gains(j);
            let alpha = driven(ParameterSlot::Gain(j), g.alpha);
            let tau = self
                .drivers
                .iter()
                .filter(|(s, _)| *s == ParameterSlot::TimeConstant(j))
                .flat_map(|(_, schedule)| schedule.end_values())
                .fold(g.tau, f64::min);
            let lambda = alpha / (2.0 * tau);
            if lambda > best.0 {
                best = (lambda, StateRef::Output(j));
            }
        }
        best
    }
}

impl OdeSystem for CpgSystem {
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        for k in 0..self.drivers.len() {
            let (slot, value) = (self.drivers[k].0, self.drivers[k].1.at(t));
            self.write(slot, value);
        }
        match self.kernel {
            RhsKernel::Reference => self.rhs_reference(x, dx),
            #[cfg(target_arch = "x86_64")]
            kernel if kernel.uses_avx2() => {
                // SAFETY: the processor has AVX2 (`uses_avx2` detected it).
                #[allow(unsafe_code)]
                unsafe {
                    self.rhs_avx2(x, dx)
                }
            }
            RhsKernel::Vectorized | RhsKernel::Portable => self.rhs_vectorized(x, dx),
        }
    }
}

impl CpgSystem {
    /// [`Self::rhs_vectorized`] compiled for AVX2: the same operations, four
    /// neurons to an instruction instead of two.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn rhs_avx2(&mut self, x: &[f64], dx: &mut [f64]) {
        self.rhs_vectorized(x, dx);
    }

    /// The right-hand side in passes over all neurons, couplings and
    /// motoneurons (module docs), each a loop without branches that the
    /// compiler vectorizes: every element computes exactly what
    /// [`Self::rhs_reference`] computes for it, and the sums over a neuron's
    /// couplings run in its coupling order.
    #[inline(always)]
    fn rhs_vectorized(&mut self, x: &[f64], dx: &mut [f64]) {
        let (n, m) = (self.omega.len(), self.driver.len());
        let (theta, motor) = x.split_at(n);
        let (y, z) = motor.split_at(m);
        let (theta_rate, dmotor) = dx.split_at_mut(n);
        let (dy, dz) = dmotor.split_at_mut(m);
        sin_cos_each(theta, &mut self.phase_sin, &mut self.phase_cos);
        let (sin, cos) = (&self.phase_sin[..n], &self.phase_cos[..n]);
        let lanes = &self.lanes;
        let (cells, positions) = (lanes.cells(), lanes.len());
        let (bias_sin, bias_cos) = (&self.bias_sin[..positions], &self.bias_cos[..positions]);
        let (weight, weight_rate) = (&self.weight[..positions], &self.weight_rate[..positions]);
        let bias_rate = &self.phase_bias_rate[..positions];
        let (edge_sin, edge_cos) = (&mut self.edge_sin[..positions], &mut self.edge_cos[..positions]);
        // θ̇_i = ω_i + s_i cos θ_i + Σ_j w_ij sin(θ_j − θ_i − ϕ_ij), in coupling
        // order: a pass per table row (every neuron's k-th coupling), then the
        // overflow; sin/cos(·) kept per coupling for θ̈.
        let theta_rate = &mut theta_rate[..n];
        for i in 0..n {
            theta_rate[i] = self.omega[i] + sensory_rate(self.phase_input[i], cos[i]);
        }
        // Each row in runs of consecutive sources: receivers `at..at + len`
        // (cells `row + at..`), sources `from..from + len`.
        for (k, runs) in lanes.row_sources.iter().enumerate() {
            for (at, from, len) in runs.iter() {
                let (cell, receivers, sources) =
                    (k * n + at..k * n + at + len, at..at + len, from..from + len);
                let (own_sin, own_cos) = (&sin[receivers.clone()], &cos[receivers.clone()]);
                let (source_sin, source_cos) = (&sin[sources.clone()], &cos[sources]);
                let (bias_sin, bias_cos) = (&bias_sin[cell.clone()], &bias_cos[cell.clone()]);
                let (weight, present) = (&weight[cell.clone()], &lanes.present[cell.clone()]);
                let (row_sin, row_cos) = (&mut edge_sin[cell.clone()], &mut edge_cos[cell]);
                let rate = &mut theta_rate[receivers];
                for q in 0..len {
                    let (s, c) = coupling_sin_cos(
                        (own_sin[q], own_cos[q]),
                        (source_sin[q], source_cos[q]),
                        (bias_sin[q], bias_cos[q]),
                    );
                    (row_sin[q], row_cos[q]) = (s, c);
                    rate[q] += term_or_nothing(present[q], coupling_rate(weight[q], s));
                }
            }
        }
        for p in cells..positions {
            let (i, j) = (lanes.target[p] as usize, lanes.source[p] as usize);
            let (s, c) = coupling_sin_cos((sin[i], cos[i]), (sin[j], cos[j]), (bias_sin[p], bias_cos[p]));
            (edge_sin[p], edge_cos[p]) = (s, c);
            theta_rate[i] += coupling_rate(weight[p], s);
        }
        let theta_rate: &[f64] = theta_rate;
        // θ̈_i = ω̇_i − s_i sin θ_i θ̇_i + Σ_j [ẇ_ij sin(·) + w_ij cos(·)(θ̇_j − θ̇_i − ϕ̇_ij)], the same way.
        let acceleration = &mut self.phase_acceleration[..n];
        for i in 0..n {
            acceleration[i] =
                self.omega_rate[i] + sensory_acceleration(self.phase_input[i], sin[i], theta_rate[i]);
        }
        for (k, runs) in lanes.row_sources.iter().enumerate() {
            for (at, from, len) in runs.iter() {
                let (cell, receivers, sources) =
                    (k * n + at..k * n + at + len, at..at + len, from..from + len);
                let (own_rate, source_rate) = (&theta_rate[receivers.clone()], &theta_rate[sources]);
                let (edge_sin, edge_cos) = (&edge_sin[cell.clone()], &edge_cos[cell.clone()]);
                let (weight, weight_rate) = (&weight[cell.clone()], &weight_rate[cell.clone()]);
                let (bias_rate, present) = (&bias_rate[cell.clone()], &lanes.present[cell]);
                let acceleration = &mut acceleration[receivers];
                for q in 0..len {
                    let term = coupling_acceleration(
                        weight[q],
                        weight_rate[q],
                        edge_sin[q],
                        edge_cos[q],
                        own_rate[q],
                        source_rate[q],
                        bias_rate[q],
                    );
                    acceleration[q] += term_or_nothing(present[q], term);
                }
            }
        }
        for p in cells..positions {
            let (i, j) = (lanes.target[p] as usize, lanes.source[p] as usize);
            acceleration[i] += coupling_acceleration(
                weight[p],
                weight_rate[p],
                edge_sin[p],
                edge_cos[p],
                theta_rate[i],
                theta_rate[j],
                bias_rate[p],
            );
        }
        let acceleration: &[f64] = acceleration;
        // Per motoneuron: the desired motion at its driver's phase, the DMP.
        for &j in &self.harmonic_motoneurons {
            let j = j as usize;
            let d = self.driver[j] as usize;
            self.harmonic_sums.set(j, harmonic_sums(theta[d], &self.harmonics[j], &self.harmonic_rates[j]));
        }
        // Motoneurons `at..at + len` are driven by neurons `from..from + len`.
        for (at, from, len) in self.driver_runs.iter() {
            let (motoneurons, drivers) = (at..at + len, from..from + len);
            let [sin, cos, rate, acceleration] =
                [sin, cos, theta_rate, acceleration].map(|c| &c[drivers.clone()]);
            let own = motoneurons.clone();
            let (amplitude, offset) = (
                self.amplitude.columns().map(|c| &c[own.clone()]),
                self.offset.columns().map(|c| &c[own.clone()]),
            );
            let [h0, h1, h2, h3, h4, h5] = self.harmonic_sums.columns().map(|c| &c[own.clone()]);
            let [tau, alpha, y, z] = [&self.tau[..], &self.alpha, y, z].map(|c| &c[own.clone()]);
            let mode = &self.mode[own];
            let (dy, dz) = (&mut dy[motoneurons.clone()], &mut dz[motoneurons]);
            for q in 0..len {
                let moving = |[value, rate, acceleration]: [&[f64]; 3]| Moving {
                    value: value[q],
                    rate: rate[q],
                    acceleration: acceleration[q],
                };
                let sums = HarmonicSums {
                    value: h0[q],
                    slope: h1[q],
                    curvature: h2[q],
                    rate: h3[q],
                    acceleration: h4[q],
                    cross: h5[q],
                };
                let (phase, offset) = ((sin[q], cos[q]), moving(offset));
                let desired =
                    desired_motion_with(phase, rate[q], acceleration[q], moving(amplitude), offset, sums);
                let gains = DmpGains { tau: tau[q], alpha: alpha[q], mode: mode[q] };
                let rates = transformation_rates(&gains, y[q], z[q], &desired);
                dy[q] = rates.output;
                dz[q] = if mode[q] == DmpMode::Tracking { rates.tracking } else { rates.filter };
            }
        }
    }

    /// The right-hand side one element at a time (module docs), as the
    /// equations read: the reference [`RhsKernel::Vectorized`] is checked against.
    #[allow(clippy::needless_range_loop)] // indices as in the equations
    fn rhs_reference(&mut self, x: &[f64], dx: &mut [f64]) {
        let n = self.omega.len();
        let m = self.driver.len();
        let (theta, motor) = x.split_at(n);
        let (y, z) = motor.split_at(m);
        let (theta_rate, dmotor) = dx.split_at_mut(n);
        let (dy, dz) = dmotor.split_at_mut(m);
        for i in 0..n {
            (self.phase_sin[i], self.phase_cos[i]) = crate::trig::sin_cos(theta[i]);
        }
        let phase = |i: usize| (self.phase_sin[i], self.phase_cos[i]);
        let edges_of = |i: usize| self.edge_offsets[i] as usize..self.edge_offsets[i + 1] as usize;
        for i in 0..n {
            let mut rate = self.omega[i] + sensory_rate(self.phase_input[i], self.phase_cos[i]);
            for e in edges_of(i) {
                let (source, at) = (phase(self.edge_source[e] as usize), self.lanes.of(e));
                let (sin, cos) = coupling_sin_cos(phase(i), source, (self.bias_sin[at], self.bias_cos[at]));
                (self.edge_sin[at], self.edge_cos[at]) = (sin, cos);
                rate += coupling_rate(self.weight[at], sin);
            }
            theta_rate[i] = rate;
        }
        for j in 0..m {
            let d = self.driver[j] as usize;
            let own = theta_rate[d];
            let mut acceleration =
                self.omega_rate[d] + sensory_acceleration(self.phase_input[d], self.phase_sin[d], own);
            for e in edges_of(d) {
                let (source, at) = (theta_rate[self.edge_source[e] as usize], self.lanes.of(e));
                let (w, w_rate, bias_rate) =
                    (self.weight[at], self.weight_rate[at], self.phase_bias_rate[at]);
                acceleration += coupling_acceleration(
                    w,
                    w_rate,
                    self.edge_sin[at],
                    self.edge_cos[at],
                    own,
                    source,
                    bias_rate,
                );
            }
            let desired = desired_motion(
                theta[d],
                phase(d),
                own,
                acceleration,
                self.amplitude.get(j),
                self.offset.get(j),
                &self.harmonics[j],
                &self.harmonic_rates[j],
            );
            (dy[j], dz[j]) = transformation_rhs(&self.gains(j), y[j], z[j], &desired);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::figure8;

    #[test]
    fn coupling_terms_match_direct_evaluation() {
        let mut cpg = DenseCpg::from_graph(&figure8().graph());
        for (i, th) in cpg.phases_mut().iter_mut().enumerate() {
            *th = 0.37 * i as f64 + 0.1;
        }
        let x = cpg.state.clone();
        let mut dx = vec![0.0; x.len()];
        cpg.system.rhs(0.0, &x, &mut dx);
        for e in 0..cpg.system.edge_target.len() {
            let arg = x[cpg.system.edge_source[e] as usize]
                - x[cpg.system.edge_target[e] as usize]
                - cpg.system.phase_bias(e);
            let at = cpg.system.lanes.of(e);
            let (s, c) = (cpg.system.edge_sin[at], cpg.system.edge_cos[at]);
            assert!((s - arg.sin()).abs() < 1e-15 && (c - arg.cos()).abs() < 1e-15, "edge {e}");
        }
    }

    /// A free neuron with a constant sensory input `s` follows Adler's
    /// equation: it runs at `√(ω² − s²)/2π` for `|s| < ω` and stops at
    /// `cos θ = −ω/s` for `|s| > ω`.
    #[test]
    fn a_sensory_input_follows_adlers_equation() {
        let run = |input: f64, seconds: f64| {
            let mut cpg = DenseCpg::new([KernelNeuron { frequency: 0.5, phase: 0.0, couplings: &[] }], []);
            cpg.system.set_phase_input(0, input);
            let dt = 1e-3;
            for k in 0..(seconds / dt) as usize {
                cpg.step(k as f64 * dt, dt).unwrap();
            }
            cpg.phases()[0]
        };
        let omega = TAU * 0.5;
        let s = 0.6 * omega;
        // Time for whole turns: phase advanced over 40 s ≈ 40 · √(ω² − s²).
        let measured = run(s, 40.0) / 40.0;
        let expected = (omega * omega - s * s).sqrt();
        assert!((measured - expected).abs() / expected < 2e-3, "{measured} vs {expected}");
        // Too strong: the neuron stops where ω + s cos θ = 0, on the stable branch.
        let s = 2.0 * omega;
        let stopped = run(s, 20.0);
        assert!((omega + s * stopped.cos()).abs() < 1e-9, "θ = {stopped}");
        assert!(-s * stopped.sin() < 0.0, "stable fixed point");
    }

    #[test]
    fn the_sensory_term_enters_rate_and_acceleration() {
        // θ̇ gains exactly s·cos θ.
        let graph = figure8().graph();
        let mut cpg = DenseCpg::from_graph(&graph);
        let input = |i: usize| 0.8 + 0.1 * i as f64;
        let mut open = cpg.clone();
        for i in 0..cpg.neuron_count() {
            cpg.system.set_phase_input(i, input(i));
        }
        let x: Vec<f64> = (0..cpg.state.len()).map(|k| 0.3 * k as f64).collect();
        let (mut with, mut without) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        cpg.system.rhs(0.0, &x, &mut with);
        open.system.rhs(0.0, &x, &mut without);
        for i in 0..cpg.neuron_count() {
            assert!((with[i] - without[i] - input(i) * x[i].cos()).abs() < 1e-12, "neuron {i}");
        }
        // Tracking mode makes y follow y_des exactly only if ÿ_des holds the
        // true θ̈, sensory term included: 20 s with the inputs on.
        let dt = 1.0 / 240.0;
        for k in 0..4800 {
            cpg.step(k as f64 * dt, dt).unwrap();
        }
        for (j, m) in graph.motoneurons.iter().enumerate() {
            let theta = cpg.phases()[m.driver];
            let y_des = m.desired.offset + m.desired.amplitude * theta.sin();
            let (y, _) = cpg.motoneuron_state(j);
            assert!((y - y_des).abs() < 1e-6, "motoneuron {j}: y {y} vs y_des {y_des}");
        }
    }

    /// Three units of 5, 7 and 2 joints (no count a multiple of the lane
    /// width), harmonics and the filter mode on some joints, sensory inputs,
    /// and every kind of parameter moving.
    fn mixed_network() -> DenseCpg {
        use crate::network::{NetworkBuilder, UnitBuilder};
        let harmonic = DesiredFunction {
            offset: 0.1,
            amplitude: 0.4,
            harmonics: vec![
                Harmonic { order: 2, sin: 0.1, cos: -0.05 },
                Harmonic { order: 3, sin: 0.02, cos: 0.03 },
            ],
        };
        let filter = DmpGains { tau: 0.7, alpha: 6.0, mode: DmpMode::Filter };
        let spec = NetworkBuilder::new("mixed")
            .unit(UnitBuilder::new("a", 5).amplitude(0.5).lag(0.6).joint_desired(2, harmonic.clone()))
            .unit(
                UnitBuilder::new("b", 7)
                    .amplitude(0.3)
                    .lag(-0.4)
                    .joint_gains(3, filter)
                    .joint_gains(6, filter),
            )
            .unit(UnitBuilder::new("c", 2).amplitude(0.2).joint_desired(1, harmonic))
            .rhythm_coupling("a", "b", 40.0, 0.8)
            .rhythm_coupling("b", "c", 20.0, -1.1)
            .rhythm_coupling("a", "c", 10.0, 0.3)
            .build()
            .unwrap();
        let mut cpg = DenseCpg::from_graph(&spec.graph());
        for i in 0..cpg.neuron_count() {
            cpg.system.set_phase_input(i, 0.3 * (i as f64).sin());
        }
        let moving = |k: f64| Moving { value: 0.5 + 0.1 * k, rate: 0.2 - 0.03 * k, acceleration: -0.1 * k };
        let s = &mut cpg.system;
        for i in 0..s.omega.len() {
            let f = s.read(ParameterSlot::Frequency(i));
            s.write(ParameterSlot::Frequency(i), Moving { value: f, ..moving(i as f64) });
        }
        for e in 0..s.edge_target.len() {
            s.write(ParameterSlot::Weight(e), Moving { value: s.weight(e), ..moving(e as f64) });
            s.write(ParameterSlot::PhaseBias(e), Moving { value: s.phase_bias(e), ..moving(-(e as f64)) });
        }
        for j in 0..s.driver.len() {
            s.write(ParameterSlot::Amplitude(j), moving(j as f64));
            s.write(ParameterSlot::Offset(j), moving(0.5 * j as f64));
        }
        let with_harmonics = s.harmonic_motoneurons.clone();
        for j in with_harmonics {
            s.write(ParameterSlot::HarmonicSin(j as usize, 1), moving(2.0));
            s.write(ParameterSlot::HarmonicCos(j as usize, 0), moving(3.0));
        }
        cpg
    }

    /// The vectorized kernels give the reference's bits, derivative by derivative
    /// and over many steps, whatever the instruction set.
    #[test]
    fn every_kernel_gives_the_reference_bits() {
        let cpg = mixed_network();
        let x: Vec<f64> =
            (0..cpg.state.len()).map(|k| 0.37 * k as f64 - 2.0 + 1e3 * (k % 3) as f64).collect();
        let rhs = |kernel: RhsKernel| {
            let mut system = cpg.system.clone();
            system.set_kernel(kernel);
            let mut dx = vec![0.0; x.len()];
            system.rhs(0.3, &x, &mut dx);
            dx.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        let reference = rhs(RhsKernel::Reference);
        assert_eq!(rhs(RhsKernel::Portable), reference);
        assert_eq!(rhs(RhsKernel::Vectorized), reference);
        every_kernel_steps_to_the_reference_bits(&mixed_network(), 600);
    }

    /// `steps` steps of `cpg` with each kernel end in the same bits.
    fn every_kernel_steps_to_the_reference_bits(cpg: &DenseCpg, steps: usize) {
        let run = |kernel: RhsKernel| {
            let mut cpg = cpg.clone();
            cpg.system.set_kernel(kernel);
            let dt = 1.0 / 240.0;
            for k in 0..steps {
                cpg.step(k as f64 * dt, dt).unwrap();
            }
            cpg.state.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        let reference = run(RhsKernel::Reference);
        assert_eq!(run(RhsKernel::Portable), reference);
        assert_eq!(run(RhsKernel::Vectorized), reference);
    }

    /// Six units coupled all to all: each rhythm neuron has five couplings,
    /// its pattern neurons one or two, so the table is two rows deep and the
    /// rhythm neurons' other couplings overflow; still the reference's bits.
    #[test]
    fn overflowing_couplings_keep_the_reference_bits() {
        use crate::network::{NetworkBuilder, UnitBuilder};
        let names: Vec<String> = (0..6).map(|u| format!("u{u}")).collect();
        let mut builder = NetworkBuilder::new("all_to_all");
        for name in &names {
            builder = builder.unit(UnitBuilder::new(name, 3).amplitude(0.4).lag(0.3));
        }
        for (a, first) in names.iter().enumerate() {
            for second in &names[a + 1..] {
                builder = builder.rhythm_coupling(first, second, 5.0 + a as f64, 0.2 * a as f64);
            }
        }
        let spec = builder.build().unwrap();
        let vectorized = DenseCpg::from_graph(&spec.graph());
        let lanes = &vectorized.system.lanes;
        assert_eq!(lanes.width, 2, "{lanes:?}");
        assert!(lanes.len() > lanes.cells(), "some couplings overflow");
        every_kernel_steps_to_the_reference_bits(&vectorized, 480);
    }

    #[test]
    fn harmonics_set_later_enter_the_vectorized_kernel() {
        let mut vectorized = DenseCpg::from_graph(&figure8().graph());
        let mut reference = vectorized.clone();
        reference.system.set_kernel(RhsKernel::Reference);
        let harmonics = [Harmonic { order: 2, sin: 0.2, cos: 0.1 }];
        for cpg in [&mut vectorized, &mut reference] {
            cpg.system.set_harmonics(3, &harmonics);
            cpg.system.set_harmonics(0, &harmonics);
            cpg.system.set_harmonics(3, &[]);
        }
        assert_eq!(vectorized.system.harmonic_motoneurons, [0]);
        let dt = 1.0 / 240.0;
        for k in 0..240 {
            vectorized.step(k as f64 * dt, dt).unwrap();
            reference.step(k as f64 * dt, dt).unwrap();
        }
        assert_eq!(vectorized.state, reference.state);
    }

    #[test]
    fn refuses_an_unstable_step() {
        let mut cpg = DenseCpg::from_graph(&figure8().graph());
        let err = cpg.step(0.0, 0.05).unwrap_err();
        assert!(matches!(err, KernelFault::StepTooLarge { .. }), "{err}");
        assert!(err.to_string().contains("too large"));
        assert!(cpg.step(0.0, 1.0 / 240.0).is_ok());
    }
}
