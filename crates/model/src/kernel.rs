//! The whole CPG as dense arrays: one ODE over every phase `θ`, motoneuron
//! output `y` and velocity state `z`, integrated with classical RK4.
//!
//! State layout: `x = [θ_0 … θ_{n−1} | y_0 … y_{m−1} | z_0 … z_{m−1}]` for `n`
//! interneurons (RGL and PGL alike) and `m` motoneurons. Couplings are
//! directed edges grouped by receiving neuron (CSR). Each right-hand side
//! evaluation:
//!
//! 1. moves the parameters under transition to the stage time (exact `p`, `ṗ`, `p̈`);
//! 2. takes one `sin_cos` per neuron ([`crate::trig`]) and forms every coupling's
//!    `sin/cos(θ_j − θ_i − ϕ_ij)` from those and the cached `sin/cos ϕ_ij`
//!    ([`crate::kuramoto::coupling_sin_cos`]) — the sine of each PGL phase is
//!    reused by its motoneuron;
//! 3. sums `θ̇_i = ω_i + Σ w_ij sin(·) + s_i cos θ_i` in each neuron's
//!    coupling order (`s_i`: the sensory input, zero without feedback);
//! 4. for each motoneuron, the analytic `θ̈` of its driving neuron
//!    ([`crate::kuramoto`]), its desired motion and its DMP ([`crate::dmp`]).
//!
//! The ECS plugin and [`crate::flat::FlatCpg`] both drive this kernel, so both
//! give the same numbers.

use std::f64::consts::TAU;
use std::fmt;

use crate::dmp::{
    DesiredFunction, DmpGains, Harmonic, HarmonicRates, Moving, desired_motion, transformation_rhs,
};
use crate::kuramoto::{
    coupling_acceleration, coupling_rate, coupling_sin_cos, sensory_acceleration, sensory_rate,
};
use crate::network::{CouplingEdge, NetworkGraph, ParameterRef, RK4_STABILITY_LIMIT};
use crate::rk4::{OdeSystem, Rk4};
use crate::transition::Schedule;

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
    weight: Vec<f64>,
    weight_rate: Vec<f64>,
    phase_bias: Vec<f64>,
    /// `(sin ϕ, cos ϕ)` per edge, kept with `phase_bias`.
    bias_sin_cos: Vec<(f64, f64)>,
    phase_bias_rate: Vec<f64>,
    /// Driving neuron of each motoneuron.
    pub driver: Vec<u32>,
    /// `A` (with rates under transition) per motoneuron.
    pub amplitude: Vec<Moving>,
    /// `γ` (with rates under transition) per motoneuron.
    pub offset: Vec<Moving>,
    gains: Vec<DmpGains>,
    /// Extra harmonics per motoneuron (set with [`CpgSystem::set_harmonics`]).
    pub harmonics: Vec<Vec<Harmonic>>,
    /// Their coefficients' rates under transition, one per harmonic.
    harmonic_rates: Vec<Vec<HarmonicRates>>,
    drivers: Vec<(ParameterSlot, Schedule)>,
    /// [`CpgSystem::stiffness`], kept until a weight, a gain or the drivers change.
    stiffness_cache: Option<(f64, StateRef)>,
    phase_sin_cos: Vec<(f64, f64)>,
    edge_sin_cos: Vec<(f64, f64)>,
}

/// A CPG ready to integrate: [`CpgSystem`] plus its state and RK4 buffers.
#[derive(Clone, Debug, Default)]
pub struct DenseCpg {
    /// Right-hand side.
    pub system: CpgSystem,
    /// `[θ | y | z]`.
    pub state: Vec<f64>,
    rk4: Rk4,
    previous: Vec<f64>,
}

impl DenseCpg {
    /// Compile neurons (with their incoming couplings) and motoneurons.
    pub fn new<'a>(
        neurons: impl IntoIterator<Item = KernelNeuron<'a>>,
        motoneurons: impl IntoIterator<Item = KernelMotoneuron<'a>>,
    ) -> Self {
        let mut s = CpgSystem::default();
        let mut phases = Vec::new();
        s.edge_offsets.push(0);
        for (i, n) in neurons.into_iter().enumerate() {
            s.omega.push(TAU * n.frequency);
            phases.push(n.phase);
            for c in n.couplings {
                s.edge_target.push(i as u32);
                s.edge_source.push(c.source as u32);
                s.weight.push(c.weight);
                s.phase_bias.push(c.phase_bias);
                s.bias_sin_cos.push(c.phase_bias.sin_cos());
            }
            s.edge_offsets.push(s.edge_target.len() as u32);
        }
        let (mut ys, mut zs) = (Vec::new(), Vec::new());
        for m in motoneurons {
            s.driver.push(m.driver as u32);
            s.amplitude.push(Moving::at_rest(m.desired.amplitude));
            s.offset.push(Moving::at_rest(m.desired.offset));
            s.gains.push(m.gains);
            s.harmonics.push(m.desired.harmonics.clone());
            s.harmonic_rates.push(vec![HarmonicRates::default(); m.desired.harmonics.len()]);
            ys.push(m.y);
            zs.push(m.z);
        }
        let (n, e) = (s.omega.len(), s.edge_target.len());
        s.omega_rate = vec![0.0; n];
        s.phase_input = vec![0.0; n];
        s.weight_rate = vec![0.0; e];
        s.phase_bias_rate = vec![0.0; e];
        s.phase_sin_cos = vec![(0.0, 1.0); n];
        s.edge_sin_cos = vec![(0.0, 1.0); e];
        phases.extend(ys);
        phases.extend(zs);
        DenseCpg { system: s, state: phases, rk4: Rk4::default(), previous: Vec::new() }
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
        self.system.driver.len()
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
        self.motoneuron_state(j).1 / self.system.gains[j].tau
    }

    /// One RK4 step from `t` to `t + dt`. Refuses a `dt` beyond RK4's
    /// stability limit and reports a state that is no longer finite (the
    /// state is then left as it was before the step).
    pub fn step(&mut self, t: f64, dt: f64) -> Result<(), KernelFault> {
        let (stiffness, stiffest) = self.system.cached_stiffness();
        if dt * stiffness > RK4_STABILITY_LIMIT {
            return Err(KernelFault::StepTooLarge { dt, max_dt: RK4_STABILITY_LIMIT / stiffness, stiffest });
        }
        self.previous.clone_from(&self.state);
        self.rk4.step(&mut self.system, t, dt, &mut self.state);
        if let Some(i) = self.state.iter().position(|v| !v.is_finite()) {
            let at = self.state_ref(i);
            self.state.clone_from(&self.previous);
            return Err(KernelFault::Diverged { at });
        }
        Ok(())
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

    /// Replace motoneuron `j`'s harmonics (their coefficients come to rest).
    pub fn set_harmonics(&mut self, j: usize, harmonics: &[Harmonic]) {
        if self.harmonics[j] != harmonics {
            self.harmonics[j].clear();
            self.harmonics[j].extend_from_slice(harmonics);
            self.harmonic_rates[j] = vec![HarmonicRates::default(); harmonics.len()];
        }
    }

    /// `ϕ` of edge `e`.
    pub fn phase_bias(&self, e: usize) -> f64 {
        self.phase_bias[e]
    }

    /// Set `ϕ` of edge `e` (and its cached sine and cosine, if it changed).
    pub fn set_phase_bias(&mut self, e: usize, phase_bias: f64) {
        if self.phase_bias[e] != phase_bias {
            self.phase_bias[e] = phase_bias;
            self.bias_sin_cos[e] = phase_bias.sin_cos();
        }
    }

    /// Current value of a parameter (frequencies in Hz).
    pub fn read(&self, slot: ParameterSlot) -> f64 {
        match slot {
            ParameterSlot::Frequency(i) => self.omega[i] / TAU,
            ParameterSlot::Weight(e) => self.weight[e],
            ParameterSlot::PhaseBias(e) => self.phase_bias[e],
            ParameterSlot::Amplitude(j) => self.amplitude[j].value,
            ParameterSlot::Offset(j) => self.offset[j].value,
            ParameterSlot::TimeConstant(j) => self.gains[j].tau,
            ParameterSlot::Gain(j) => self.gains[j].alpha,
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
                self.weight_rate[e] = p.rate;
            }
            ParameterSlot::PhaseBias(e) => {
                self.set_phase_bias(e, p.value);
                self.phase_bias_rate[e] = p.rate;
            }
            ParameterSlot::Amplitude(j) => self.amplitude[j] = p,
            ParameterSlot::Offset(j) => self.offset[j] = p,
            ParameterSlot::TimeConstant(j) => self.set_gains(j, DmpGains { tau: p.value, ..self.gains[j] }),
            ParameterSlot::Gain(j) => self.set_gains(j, DmpGains { alpha: p.value, ..self.gains[j] }),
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
        self.weight[e]
    }

    /// Set `w` of edge `e`.
    pub fn set_weight(&mut self, e: usize, weight: f64) {
        if self.weight[e] != weight {
            self.weight[e] = weight;
            self.stiffness_cache = None;
        }
    }

    /// Gains of motoneuron `j`.
    pub fn gains(&self, j: usize) -> DmpGains {
        self.gains[j]
    }

    /// Set the gains of motoneuron `j`.
    pub fn set_gains(&mut self, j: usize, gains: DmpGains) {
        if self.gains[j] != gains {
            self.gains[j] = gains;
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
            let sum: f64 = range.map(|e| driven(ParameterSlot::Weight(e), self.weight[e].abs())).sum();
            let bound = 2.0 * sum + self.phase_input[i].abs();
            if bound > best.0 {
                best = (bound, StateRef::Phase(i));
            }
        }
        for (j, g) in self.gains.iter().enumerate() {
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
        let n = self.omega.len();
        let m = self.driver.len();
        let (theta, motor) = x.split_at(n);
        let (y, z) = motor.split_at(m);
        let (dtheta, dmotor) = dx.split_at_mut(n);
        let (dy, dz) = dmotor.split_at_mut(m);

        // One sin_cos per neuron; every coupling's sin/cos from the identities,
        // summed into θ̇ in each neuron's coupling order after the sensory
        // term. (Zipped slices keep the loops free of bounds checks but for
        // the source look-ups.)
        for (sc, &th) in self.phase_sin_cos.iter_mut().zip(theta) {
            *sc = crate::trig::sin_cos(th);
        }
        let phase_sc = &self.phase_sin_cos[..];
        for ((((rate_out, &omega), &own), &input), bounds) in dtheta
            .iter_mut()
            .zip(&self.omega)
            .zip(phase_sc)
            .zip(&self.phase_input)
            .zip(self.edge_offsets.windows(2))
        {
            let edges = bounds[0] as usize..bounds[1] as usize;
            let mut rate = omega + sensory_rate(input, own.1);
            for (((sc_out, &source), &bias), &w) in self.edge_sin_cos[edges.clone()]
                .iter_mut()
                .zip(&self.edge_source[edges.clone()])
                .zip(&self.bias_sin_cos[edges.clone()])
                .zip(&self.weight[edges])
            {
                let sc = coupling_sin_cos(own, phase_sc[source as usize], bias);
                *sc_out = sc;
                rate += coupling_rate(w, sc.0);
            }
            *rate_out = rate;
        }
        let theta_rate: &[f64] = dtheta;

        // Per motoneuron: θ̈ of its driving neuron, the desired motion, the DMP.
        // (Every per-motoneuron slice is cut to `m` so indexing by `j < m` is
        // checked once, not per access.)
        let (driver, amplitude, offset) = (&self.driver[..m], &self.amplitude[..m], &self.offset[..m]);
        let (gains, harmonics, harmonic_rates) =
            (&self.gains[..m], &self.harmonics[..m], &self.harmonic_rates[..m]);
        let (y, z, dy, dz) = (&y[..m], &z[..m], &mut dy[..m], &mut dz[..m]);
        let phase_sc = &phase_sc[..n];
        let (omega_rate, theta, phase_input) = (&self.omega_rate[..n], &theta[..n], &self.phase_input[..n]);
        for j in 0..m {
            let d = driver[j] as usize;
            let own = theta_rate[d];
            let edges = self.edge_offsets[d] as usize..self.edge_offsets[d + 1] as usize;
            let mut acceleration = omega_rate[d] + sensory_acceleration(phase_input[d], phase_sc[d].0, own);
            for ((((&(s, c), &source), &w), &w_rate), &bias_rate) in self.edge_sin_cos[edges.clone()]
                .iter()
                .zip(&self.edge_source[edges.clone()])
                .zip(&self.weight[edges.clone()])
                .zip(&self.weight_rate[edges.clone()])
                .zip(&self.phase_bias_rate[edges])
            {
                acceleration +=
                    coupling_acceleration(w, w_rate, s, c, own, theta_rate[source as usize], bias_rate);
            }
            let desired = desired_motion(
                theta[d],
                phase_sc[d],
                own,
                acceleration,
                amplitude[j],
                offset[j],
                &harmonics[j],
                &harmonic_rates[j],
            );
            (dy[j], dz[j]) = transformation_rhs(&gains[j], y[j], z[j], &desired);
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
            let (s, c) = cpg.system.edge_sin_cos[e];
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

    #[test]
    fn refuses_an_unstable_step() {
        let mut cpg = DenseCpg::from_graph(&figure8().graph());
        let err = cpg.step(0.0, 0.05).unwrap_err();
        assert!(matches!(err, KernelFault::StepTooLarge { .. }), "{err}");
        assert!(err.to_string().contains("too large"));
        assert!(cpg.step(0.0, 1.0 / 240.0).is_ok());
    }
}
