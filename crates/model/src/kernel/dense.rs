//! [`DenseCpg`]: building the dense system from neurons and motoneurons,
//! and one classical RK4 step with its stability check and divergence guard.

use super::*;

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
