//! The right-hand side: the vectorized passes (and their AVX2 build) and
//! the reference that goes neuron by neuron (module docs of [`super`]).

use super::*;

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
