//! [`CpgSystem`]'s parameters: where each lives (its [`ParameterSlot`]),
//! reading and writing them, the drivers of running transitions, the
//! stiffness that bounds RK4's step.

use super::*;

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
