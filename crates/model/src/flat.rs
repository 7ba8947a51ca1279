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
use crate::mask::StartupMask;
use crate::mask::masked;
use crate::network::{MaskParameter, ParameterRef};
use crate::network::{NetworkGraph, NetworkSpec};
use crate::transition::{Advance, ParameterSchedule, Schedule};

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
    /// The start-up mask now, and the schedules of its parameters.
    mask: StartupMask,
    mask_schedules: Vec<(MaskParameter, ParameterSchedule<()>)>,
    running_mask: Vec<(MaskParameter, Schedule)>,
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
        let mut schedules = Vec::new();
        let mut mask_schedules = Vec::new();
        for scheduled in &spec.transitions {
            for (parameter, transition) in spec.expand_transition(scheduled) {
                // Same-time transitions keep their declaration order.
                let transition = transition.on_step_grid(dt);
                match parameter {
                    ParameterRef::Mask(which) => {
                        schedule_of(&mut mask_schedules, which).insert((), transition)
                    }
                    other => {
                        let Some(slot) = cpg.system.slot(other) else { continue };
                        schedule_of(&mut schedules, slot).insert((), transition);
                    }
                }
            }
        }
        let m = cpg.motoneuron_count();
        Self {
            cpg,
            graph,
            spec: spec.clone(),
            schedules,
            mask: spec.mask,
            mask_schedules,
            running_mask: Vec::new(),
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
        advance_schedules(&mut self.schedules, t, dt, &mut drivers, |slot, value| match value {
            Some(v) => {
                system.write(slot, Moving::at_rest(v));
                v
            }
            None => system.read(slot),
        });
        system.set_drivers(drivers);
        let mask = &mut self.mask;
        self.running_mask.clear();
        advance_schedules(&mut self.mask_schedules, t, dt, &mut self.running_mask, |which, value| {
            let slot = match which {
                MaskParameter::Steepness => &mut mask.steepness,
                MaskParameter::Midpoint => &mut mask.midpoint,
            };
            *slot = value.unwrap_or(*slot);
            *slot
        });
        self.cpg.step(t, dt)?;
        self.steps += 1;
        let factors = mask_factors(&self.mask, &self.running_mask, self.time());
        for j in 0..self.commands.len() {
            let (y, _) = self.cpg.motoneuron_state(j);
            (self.commands[j], self.command_rates[j]) = masked(y, self.cpg.output_rate(j), factors);
        }
        Ok(())
    }
}

/// One step's bookkeeping of every schedule in `list` (see
/// [`ParameterSchedule::advance`]): `access(key, Some(v))` sets the parameter,
/// `access(key, None)` reads it; finished schedules leave `list`, running ones
/// are pushed onto `running` to be evaluated within the step.
fn advance_schedules<K: Copy>(
    list: &mut Vec<(K, ParameterSchedule<()>)>,
    t: f64,
    dt: f64,
    running: &mut Vec<(K, Schedule)>,
    mut access: impl FnMut(K, Option<f64>) -> f64,
) {
    list.retain_mut(|(key, schedule)| match schedule.advance(t, dt, || Some(access(*key, None)), |()| {}) {
        Advance::Idle => true,
        Advance::Gone => false,
        Advance::Finished(end) => {
            access(*key, Some(end));
            false
        }
        Advance::Running(value, resolved) => {
            access(*key, Some(value));
            running.push((*key, resolved));
            true
        }
    });
}

/// The schedule of `key` in `list`, added at the end if new.
fn schedule_of<K: PartialEq>(
    list: &mut Vec<(K, ParameterSchedule<()>)>,
    key: K,
) -> &mut ParameterSchedule<()> {
    let at = match list.iter().position(|(k, _)| *k == key) {
        Some(at) => at,
        None => {
            list.push((key, ParameterSchedule::default()));
            list.len() - 1
        }
    };
    &mut list[at].1
}

/// `(m, ṁ)` of the mask at `t`, with `κ`, `μ` on their running schedules.
fn mask_factors(mask: &StartupMask, running: &[(MaskParameter, Schedule)], t: f64) -> (f64, f64) {
    let moving = |which| running.iter().find(|(w, _)| *w == which).map(|(_, s)| s.at(t));
    mask.factors_moving(t, moving(MaskParameter::Steepness), moving(MaskParameter::Midpoint))
}
