//! Integration of every CPG in the world: a dense index over the entities,
//! rebuilt on topology change, and one RK4 step per schedule run.
//!
//! [`integrate_cpg`] (in [`crate::CpgSet::Integrate`]):
//!
//! 1. **rebuild** the [`CpgKernel`] when interneurons or motoneurons were
//!    spawned or despawned (component hooks mark it stale), or a coupling or
//!    drive now names another entity (seen while gathering):
//!    every entity gets its [`NeuronSlot`] / [`MotoneuronSlot`], couplings are
//!    translated from entities to slots, the current state is read in;
//! 2. **gather** whatever components changed since the last step (phases set
//!    by hand, frequencies, couplings, desired functions, gains, sensory
//!    [`PhaseInput`]s);
//! 3. hand the running [`ParameterTransition`]s to the kernel, which
//!    evaluates them exactly at each RK4 stage;
//! 4. take **one RK4 step** of `dt` over all `θ, y, z` ([`serpens_model::kernel`]);
//! 5. **scatter** the new phases and motoneuron states back to the components
//!    and advance the [`SimClock`].
//!
//! Networks share the kernel but not couplings, so they never interact
//! unless a coupling names a neuron of another network.
//!
//! A step that RK4 cannot take stably, or a state that is no longer finite,
//! stops the integration and is reported in [`CpgFault`]; the world keeps the
//! last good state.

use std::fmt;

use bevy_ecs::entity::EntityHashMap;
use bevy_ecs::prelude::*;
use serpens_model::dmp::Moving;
use serpens_model::kernel::{DenseCpg, KernelFault, KernelMotoneuron, KernelNeuron, ParameterSlot, StateRef};
use serpens_model::mask::StartupMask;
use serpens_model::network::CouplingEdge;

use crate::clock::SimClock;
use crate::components::*;
use crate::transitions::{NeuronParameter, TransitionSchedules};

/// The dense kernel and its entity ↔ slot maps.
#[derive(Resource, Default)]
pub struct CpgKernel {
    /// Kernel state and parameters (slot order).
    pub cpg: DenseCpg,
    neurons: Vec<Entity>,
    motoneurons: Vec<Entity>,
    neuron_slots: EntityHashMap<u32>,
    /// Network of each motoneuron slot (index into `masks`), if any.
    motoneuron_network: Vec<Option<u32>>,
    /// Start-up mask and spawn time of each network.
    masks: Vec<(StartupMask, f64)>,
    /// The root entity of each network, as `masks`.
    mask_networks: Vec<Entity>,
    /// The index no longer matches the entities (set by component hooks).
    stale: bool,
    built: bool,
    rebuilds: u64,
}

impl CpgKernel {
    /// Interneuron entities in slot order.
    pub fn neurons(&self) -> &[Entity] {
        &self.neurons
    }

    /// Motoneuron entities in slot order.
    pub fn motoneurons(&self) -> &[Entity] {
        &self.motoneurons
    }

    /// Rebuild the index before the next step.
    pub fn mark_topology_changed(&mut self) {
        self.stale = true;
    }

    /// How many times the index was rebuilt (once per topology change).
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// The mask factors `(m, ṁ)` of every network at time `t`.
    /// `(m, ṁ)` of every network's mask at time `t`, with `κ` and `μ` on their
    /// running schedules where they are in transition.
    pub(crate) fn mask_factors(&self, t: f64, schedules: &TransitionSchedules) -> Vec<(f64, f64)> {
        self.masks
            .iter()
            .zip(&self.mask_networks)
            .map(|((mask, spawned), &network)| {
                let moving = |parameter| schedules.running_of(network, parameter).map(|s| s.at(t));
                mask.factors_moving(
                    t - spawned,
                    moving(NeuronParameter::MaskSteepness),
                    moving(NeuronParameter::MaskMidpoint),
                )
            })
            .collect()
    }

    /// Which network (index into [`Self::mask_factors`]) a motoneuron slot belongs to.
    pub(crate) fn network_of(&self, motoneuron: usize) -> Option<u32> {
        self.motoneuron_network[motoneuron]
    }

    fn entity_of(&self, at: StateRef) -> Entity {
        match at {
            StateRef::Phase(i) => self.neurons[i],
            StateRef::Output(j) | StateRef::Velocity(j) => self.motoneurons[j],
        }
    }

    fn slot_of(
        &self,
        entity: Entity,
        parameter: NeuronParameter,
        motoneurons: &EntityHashMap<u32>,
    ) -> Option<ParameterSlot> {
        let neuron = || self.neuron_slots.get(&entity).map(|&s| s as usize);
        let motoneuron = || motoneurons.get(&entity).map(|&s| s as usize);
        let system = &self.cpg.system;
        Some(match parameter {
            NeuronParameter::Frequency => ParameterSlot::Frequency(neuron()?),
            NeuronParameter::CouplingWeight { source } => ParameterSlot::Weight(
                system.edge_index(neuron()?, *self.neuron_slots.get(&source)? as usize)?,
            ),
            NeuronParameter::CouplingPhaseBias { source } => ParameterSlot::PhaseBias(
                system.edge_index(neuron()?, *self.neuron_slots.get(&source)? as usize)?,
            ),
            NeuronParameter::Amplitude => ParameterSlot::Amplitude(motoneuron()?),
            NeuronParameter::Offset => ParameterSlot::Offset(motoneuron()?),
            NeuronParameter::TimeConstant => ParameterSlot::TimeConstant(motoneuron()?),
            NeuronParameter::Gain => ParameterSlot::Gain(motoneuron()?),
            NeuronParameter::HarmonicSin { order } => {
                let j = motoneuron()?;
                ParameterSlot::HarmonicSin(j, system.harmonics(j).iter().position(|h| h.order == order)?)
            }
            NeuronParameter::HarmonicCos { order } => {
                let j = motoneuron()?;
                ParameterSlot::HarmonicCos(j, system.harmonics(j).iter().position(|h| h.order == order)?)
            }
            // The mask acts on the commands, after the kernel (`apply_startup_mask`).
            NeuronParameter::MaskSteepness | NeuronParameter::MaskMidpoint => return None,
        })
    }
}

/// What stopped the CPG.
#[derive(Clone, Debug, PartialEq)]
pub enum CpgErrorKind {
    /// `dt` is beyond RK4's stability limit for the couplings and gains.
    StepTooLarge {
        /// The step (s).
        dt: f64,
        /// The largest stable step (s).
        max_dt: f64,
        /// The stiffest neuron or motoneuron.
        entity: Entity,
    },
    /// A phase or motoneuron state became NaN or infinite.
    Diverged {
        /// The neuron or motoneuron.
        entity: Entity,
    },
    /// A coupling names an entity that is not an interneuron.
    DanglingCoupling {
        /// The receiving neuron.
        neuron: Entity,
        /// The missing source.
        source: Entity,
    },
    /// A motoneuron is driven by an entity that is not an interneuron.
    DanglingDriver {
        /// The motoneuron.
        motoneuron: Entity,
        /// The missing driver.
        driver: Entity,
    },
}

/// An error that stopped the CPG at simulation time `time`.
#[derive(Clone, Debug, PartialEq)]
pub struct CpgError {
    /// Simulation time of the step that failed (s).
    pub time: f64,
    /// What happened.
    pub kind: CpgErrorKind,
}

impl fmt::Display for CpgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at t = {} s: ", self.time)?;
        match &self.kind {
            CpgErrorKind::StepTooLarge { dt, max_dt, entity } => write!(
                f,
                "dt = {dt} s is too large for the couplings and gains of neuron {entity} (RK4 is stable up to {max_dt:.6} s)"
            ),
            CpgErrorKind::Diverged { entity } => {
                write!(f, "the CPG diverged: the state of {entity} is not finite")
            }
            CpgErrorKind::DanglingCoupling { neuron, source } => {
                write!(f, "neuron {neuron} is coupled to {source}, which is not an interneuron")
            }
            CpgErrorKind::DanglingDriver { motoneuron, driver } => {
                write!(f, "motoneuron {motoneuron} is driven by {driver}, which is not an interneuron")
            }
        }
    }
}

impl std::error::Error for CpgError {}

/// The first error that stopped the CPG, if any. While it is set the CPG does
/// not integrate and the clock does not advance.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct CpgFault(pub Option<CpgError>);

type InterneuronQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static mut NeuronSlot,
        &'static mut Phase,
        Ref<'static, IntrinsicFrequency>,
        Ref<'static, Couplings>,
    ),
>;

type MotoneuronQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static mut MotoneuronSlot,
        Ref<'static, DrivenBy>,
        &'static mut MotoneuronState,
        Ref<'static, DesiredOutput>,
        Ref<'static, MotoneuronGains>,
        Option<&'static InNetwork>,
    ),
>;

/// Build the kernel from the entities (see the module docs).
fn rebuild(
    kernel: &mut CpgKernel,
    interneurons: &mut InterneuronQuery,
    motoneurons: &mut MotoneuronQuery,
    networks: &Query<(Entity, &CpgNetwork, &NetworkMask)>,
) -> Result<EntityHashMap<u32>, CpgErrorKind> {
    let mut neuron_entities: Vec<Entity> = interneurons.iter().map(|q| q.0).collect();
    neuron_entities.sort();
    let neuron_slots: EntityHashMap<u32> =
        neuron_entities.iter().enumerate().map(|(i, &e)| (e, i as u32)).collect();
    let mut edges: Vec<Vec<CouplingEdge>> = vec![Vec::new(); neuron_entities.len()];
    let (mut frequency, mut phase) = (vec![0.0; neuron_entities.len()], vec![0.0; neuron_entities.len()]);
    for (entity, mut slot, p, f, couplings) in interneurons.iter_mut() {
        let i = neuron_slots[&entity] as usize;
        slot.0 = i as u32;
        frequency[i] = f.0;
        phase[i] = p.0;
        for c in &couplings.0 {
            let source = *neuron_slots
                .get(&c.source)
                .ok_or(CpgErrorKind::DanglingCoupling { neuron: entity, source: c.source })?;
            edges[i].push(CouplingEdge {
                source: source as usize,
                weight: c.weight,
                phase_bias: c.phase_bias,
            });
        }
    }
    let mut network_list: Vec<(Entity, StartupMask, f64)> =
        networks.iter().map(|(e, n, m)| (e, m.0, n.spawned_at)).collect();
    network_list.sort_by_key(|n| n.0);
    let mut motor_entities: Vec<Entity> = motoneurons.iter().map(|q| q.0).collect();
    motor_entities.sort();
    let motor_slots: EntityHashMap<u32> =
        motor_entities.iter().enumerate().map(|(j, &e)| (e, j as u32)).collect();
    let mut motor_defs = vec![None; motor_entities.len()];
    let mut motor_network = vec![None; motor_entities.len()];
    for (entity, mut slot, driven, state, desired, gains, network) in motoneurons.iter_mut() {
        let j = motor_slots[&entity] as usize;
        slot.0 = j as u32;
        let driver = *neuron_slots
            .get(&driven.0)
            .ok_or(CpgErrorKind::DanglingDriver { motoneuron: entity, driver: driven.0 })?;
        motor_network[j] =
            network.and_then(|n| network_list.iter().position(|(e, _, _)| *e == n.0)).map(|i| i as u32);
        motor_defs[j] = Some((driver as usize, *state, desired.0.clone(), gains.0));
    }
    let motor_defs: Vec<_> = motor_defs.into_iter().flatten().collect();
    kernel.cpg = DenseCpg::new(
        (0..neuron_entities.len()).map(|i| KernelNeuron {
            frequency: frequency[i],
            phase: phase[i],
            couplings: &edges[i],
        }),
        motor_defs.iter().map(|(driver, state, desired, gains)| KernelMotoneuron {
            driver: *driver,
            y: state.y,
            z: state.z,
            desired,
            gains: *gains,
        }),
    );
    kernel.neurons = neuron_entities;
    kernel.motoneurons = motor_entities;
    kernel.neuron_slots = neuron_slots;
    kernel.motoneuron_network = motor_network;
    kernel.mask_networks = network_list.iter().map(|(e, _, _)| *e).collect();
    kernel.masks = network_list.into_iter().map(|(_, m, t)| (m, t)).collect();
    kernel.built = true;
    kernel.stale = false;
    kernel.rebuilds += 1;
    Ok(motor_slots)
}

/// Copy the components that changed since the last step into the kernel.
/// Returns `false` if a coupling's structure changed (a rebuild is needed).
fn gather(
    kernel: &mut CpgKernel,
    interneurons: &mut InterneuronQuery,
    motoneurons: &mut MotoneuronQuery,
) -> bool {
    let sys = &mut kernel.cpg.system;
    let n = sys.omega.len();
    let m = sys.driver.len();
    for (_, slot, phase, frequency, couplings) in interneurons.iter_mut() {
        let i = slot.0 as usize;
        if phase.is_changed() {
            kernel.cpg.state[i] = phase.0;
        }
        if frequency.is_changed() {
            sys.write(ParameterSlot::Frequency(i), Moving::at_rest(frequency.0));
        }
        if couplings.is_changed() {
            let range = sys.edge_offsets[i] as usize..sys.edge_offsets[i + 1] as usize;
            if range.len() != couplings.0.len() {
                return false;
            }
            for (e, c) in range.zip(&couplings.0) {
                if kernel.neurons[sys.edge_source[e] as usize] != c.source {
                    return false;
                }
                sys.set_weight(e, c.weight);
                sys.set_phase_bias(e, c.phase_bias);
            }
        }
    }
    for (_, slot, driven, state, desired, gains, _) in motoneurons.iter_mut() {
        let j = slot.0 as usize;
        if driven.is_changed() && kernel.neurons.get(sys.driver[j] as usize) != Some(&driven.0) {
            return false;
        }
        if state.is_changed() {
            kernel.cpg.state[n + j] = state.y;
            kernel.cpg.state[n + m + j] = state.z;
        }
        if desired.is_changed() {
            sys.amplitude[j] = Moving::at_rest(desired.0.amplitude);
            sys.offset[j] = Moving::at_rest(desired.0.offset);
            sys.set_harmonics(j, &desired.0.harmonics);
        }
        if gains.is_changed() {
            sys.set_gains(j, gains.0);
        }
    }
    true
}

/// Rebuild if needed, gather, step, scatter, advance the clock (module docs).
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn integrate_cpg(
    mut kernel: ResMut<CpgKernel>,
    mut clock: ResMut<SimClock>,
    mut fault: ResMut<CpgFault>,
    mut interneurons: InterneuronQuery,
    mut motoneurons: MotoneuronQuery,
    networks: Query<(Entity, &CpgNetwork, &NetworkMask)>,
    schedules: Res<TransitionSchedules>,
    changed_masks: Query<(Entity, &NetworkMask), Changed<NetworkMask>>,
    phase_inputs: Query<(Entity, Ref<PhaseInput>)>,
    mut motor_slots: Local<EntityHashMap<u32>>,
) {
    if fault.0.is_some() {
        return;
    }
    let t = clock.time();
    let fail = |kind| Some(CpgError { time: t, kind });
    let kernel = &mut *kernel;
    let mut fresh = false;
    // A mask changed (by hand or by a transition): only the commands use it.
    for (network, mask) in &changed_masks {
        if let Some(i) = kernel.mask_networks.iter().position(|&e| e == network) {
            kernel.masks[i].0 = mask.0;
        }
    }
    if !kernel.built || kernel.stale {
        match rebuild(kernel, &mut interneurons, &mut motoneurons, &networks) {
            Ok(slots) => *motor_slots = slots,
            Err(kind) => return fault.0 = fail(kind),
        }
        fresh = true;
    }
    if !fresh && !gather(kernel, &mut interneurons, &mut motoneurons) {
        match rebuild(kernel, &mut interneurons, &mut motoneurons, &networks) {
            Ok(slots) => *motor_slots = slots,
            Err(kind) => return fault.0 = fail(kind),
        }
        fresh = true;
    }
    // A rebuilt kernel starts without inputs: read them all in.
    for (entity, input) in &phase_inputs {
        if (fresh || input.is_changed())
            && let Some(&i) = kernel.neuron_slots.get(&entity)
        {
            kernel.cpg.system.set_phase_input(i as usize, input.0);
        }
    }
    let drivers: Vec<_> = schedules
        .running()
        .filter_map(|(target, parameter, schedule)| {
            Some((kernel.slot_of(target, parameter, &motor_slots)?, schedule.clone()))
        })
        .collect();
    kernel.cpg.system.set_drivers(drivers);
    if let Err(e) = kernel.cpg.step(t, clock.dt()) {
        fault.0 = fail(match e {
            KernelFault::StepTooLarge { dt, max_dt, stiffest } => {
                CpgErrorKind::StepTooLarge { dt, max_dt, entity: kernel.entity_of(stiffest) }
            }
            KernelFault::Diverged { at } => CpgErrorKind::Diverged { entity: kernel.entity_of(at) },
        });
        return;
    }
    let state = &kernel.cpg.state;
    let n = kernel.neurons.len();
    let m = kernel.motoneurons.len();
    for (_, slot, mut phase, _, _) in interneurons.iter_mut() {
        phase.0 = state[slot.0 as usize];
    }
    for (_, slot, _, mut st, _, _, _) in motoneurons.iter_mut() {
        let j = slot.0 as usize;
        *st = MotoneuronState { y: state[n + j], z: state[n + m + j] };
    }
    clock.advance();
}

/// Joint commands `u = y·σ(κ(t − t_spawn − μ))`, `u̇ = ẏ·m + y·ṁ` (in
/// [`crate::CpgSet::Mask`]). A motoneuron outside any network is not masked.
pub fn apply_startup_mask(
    kernel: Res<CpgKernel>,
    clock: Res<SimClock>,
    schedules: Res<TransitionSchedules>,
    mut motoneurons: Query<(&MotoneuronSlot, &MotoneuronState, &MotoneuronGains, &mut MotorCommand)>,
) {
    let factors = kernel.mask_factors(clock.time(), &schedules);
    for (slot, state, gains, mut command) in &mut motoneurons {
        let Some(j) = Some(slot.0 as usize).filter(|&j| j < kernel.motoneurons.len()) else { continue };
        let f = kernel.network_of(j).map_or((1.0, 0.0), |k| factors[k as usize]);
        let (position, velocity) = serpens_model::mask::masked(state.y, state.z / gains.0.tau, f);
        *command = MotorCommand { position, velocity };
    }
}
