//! The reference path: a [`DenseCpg`] driven straight from a [`NetworkSpec`],
//! with its transition schedule and start-up mask, no ECS involved.
//!
//! Each step from `t = n·dt`:
//! 1. every started transition sets its parameter to its value at `t`;
//!    finished ones leave their end value in place and retire;
//! 2. every scheduled transition that is due (its curve leaves `p0` before
//!    `t + dt`) starts, taking the parameter's current value as `p0` and
//!    superseding an older transition of the same parameter;
//! 3. one RK4 step integrates all `θ, y, z`, the active transitions evaluated
//!    exactly at each stage time;
//! 4. joint commands `u = y·σ(κ(t + dt − μ))` are formed.

use crate::dmp::Moving;
use crate::kernel::{DenseCpg, KernelFault, ParameterSlot};
use crate::mask::masked;
use crate::network::{NetworkGraph, NetworkSpec};
use crate::transition::{Transition, TransitionCurve};

/// A network integrated on flat arrays.
#[derive(Clone, Debug)]
pub struct FlatCpg {
    /// The kernel (state and parameters).
    pub cpg: DenseCpg,
    /// The expanded graph the kernel was built from.
    pub graph: NetworkGraph,
    spec: NetworkSpec,
    pending: Vec<(ParameterSlot, Transition)>,
    active: Vec<(ParameterSlot, TransitionCurve)>,
    steps: u64,
    dt: f64,
    commands: Vec<f64>,
    command_rates: Vec<f64>,
}

impl FlatCpg {
    /// Compile `spec` (assumed valid) for steps of `dt` seconds.
    pub fn new(spec: &NetworkSpec, dt: f64) -> Self {
        let graph = spec.graph();
        let cpg = DenseCpg::from_graph(&graph);
        let mut pending = Vec::new();
        for scheduled in &spec.transitions {
            for (parameter, transition) in spec.expand_transition(scheduled) {
                if let Some(slot) = cpg.system.slot(parameter) {
                    pending.push((slot, transition));
                }
            }
        }
        // Stable sort: same-time transitions keep their declaration order.
        pending.sort_by(|a, b| a.1.begins().total_cmp(&b.1.begins()));
        let m = cpg.motoneuron_count();
        Self {
            cpg,
            graph,
            spec: spec.clone(),
            pending,
            active: Vec::new(),
            steps: 0,
            dt,
            commands: vec![0.0; m],
            command_rates: vec![0.0; m],
        }
    }

    /// Simulation time `n·dt`.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// The spec this was built from.
    pub fn spec(&self) -> &NetworkSpec {
        &self.spec
    }

    /// Masked joint commands `u` after the last step.
    pub fn commands(&self) -> &[f64] {
        &self.commands
    }

    /// Their rates `u̇`.
    pub fn command_rates(&self) -> &[f64] {
        &self.command_rates
    }

    /// Advance one step of `dt`.
    pub fn step(&mut self) -> Result<(), KernelFault> {
        let t = self.time();
        let dt = self.dt;
        let system = &mut self.cpg.system;
        self.active.retain(|(slot, curve)| {
            system.write(*slot, Moving::at_rest(curve.at(t).value));
            !curve.transition.is_over(t)
        });
        while let Some(&(slot, transition)) = self.pending.first() {
            if !transition.is_due(t, dt) {
                break;
            }
            self.pending.remove(0);
            self.active.retain(|(s, _)| *s != slot);
            self.active.push((slot, transition.from_value(system.read(slot))));
        }
        system.set_drivers(self.active.iter().copied());
        self.cpg.step(t, dt)?;
        self.steps += 1;
        let factors = self.spec.mask.factors(self.time());
        for j in 0..self.commands.len() {
            let (y, _) = self.cpg.motoneuron_state(j);
            (self.commands[j], self.command_rates[j]) = masked(y, self.cpg.output_rate(j), factors);
        }
        Ok(())
    }
}
