//! The reference path: a [`DenseCpg`] driven straight from a [`NetworkSpec`],
//! with its transition schedule and start-up mask, no ECS involved.
//!
//! Each step from `t = n·dt`:
//! 1. every parameter's schedule of transitions (ordered by `t1`, see
//!    [`crate::transition`]) retires what no longer acts and sets its parameter
//!    to its value at `t`; a finished one leaves its end value in place;
//! 2. a schedule that becomes due (a curve leaves its `p0` before `t + dt`)
//!    starts from the parameter's current value;
//! 3. one RK4 step integrates all `θ, y, z`, every running schedule evaluated
//!    exactly at each stage time;
//! 4. joint commands `u = y·σ(κ(t + dt − μ))` are formed.

use crate::dmp::Moving;
use crate::kernel::{DenseCpg, KernelFault, ParameterSlot};
use crate::mask::masked;
use crate::network::{NetworkGraph, NetworkSpec};
use crate::transition::ParameterSchedule;

/// A network integrated on flat arrays.
#[derive(Clone, Debug)]
pub struct FlatCpg {
    /// The kernel (state and parameters).
    pub cpg: DenseCpg,
    /// The expanded graph the kernel was built from.
    pub graph: NetworkGraph,
    spec: NetworkSpec,
    /// One schedule per parameter that has transitions, in order of first mention.
    schedules: Vec<(ParameterSlot, ParameterSchedule<()>)>,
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
        let mut schedules: Vec<(ParameterSlot, ParameterSchedule<()>)> = Vec::new();
        for scheduled in &spec.transitions {
            for (parameter, transition) in spec.expand_transition(scheduled) {
                let Some(slot) = cpg.system.slot(parameter) else { continue };
                let at = match schedules.iter().position(|(s, _)| *s == slot) {
                    Some(at) => at,
                    None => {
                        schedules.push((slot, ParameterSchedule::default()));
                        schedules.len() - 1
                    }
                };
                // Same-time transitions keep their declaration order.
                schedules[at].1.insert((), transition.on_step_grid(dt));
            }
        }
        let m = cpg.motoneuron_count();
        Self {
            cpg,
            graph,
            spec: spec.clone(),
            schedules,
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
        let mut drivers = Vec::new();
        self.schedules.retain_mut(|(slot, schedule)| {
            if !schedule.is_due(t, dt) {
                return true;
            }
            if !schedule.is_active() {
                schedule.activate(system.read(*slot));
            }
            if let Some(end) = schedule.retire(t, |()| {}) {
                system.write(*slot, Moving::at_rest(end));
                return false;
            }
            let resolved = schedule.resolved();
            system.write(*slot, Moving::at_rest(resolved.at(t).value));
            drivers.push((*slot, resolved));
            true
        });
        system.set_drivers(drivers);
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
