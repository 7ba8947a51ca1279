//! Integration of every CPG in the world: a dense index over the entities,
//! rebuilt on topology change, and one RK4 step per schedule run.
//!
//! [`integrate_cpg`] (in [`crate::CpgSystems::Integrate`]):
//!
//! 1. **rebuild** the [`CpgKernel`] when interneurons or motoneurons were
//!    spawned or despawned, or a motoneuron got a new [`DrivenBy`] (component
//!    hooks mark it stale), or a coupling now names another entity (seen
//!    while gathering):
//!    every entity gets its [`NeuronSlot`] / [`MotoneuronSlot`], couplings are
//!    translated from entities to slots, the current state is read in;
//! 2. **gather** whatever components changed since the last step (phases set
//!    by hand, frequencies, couplings, desired functions, gains, sensory
//!    [`PhaseInput`]s);
//! 3. hand the running [`ParameterTransition`](crate::ParameterTransition)s to the kernel, which
//!    evaluates them exactly at each RK4 stage;
//! 4. take **one RK4 step** of `dt` over all `θ, y, z` ([`serpens_model::kernel`]);
//! 5. **scatter** the new phases and motoneuron states back to the
//!    components (the [`SimClock`] advances next, in
//!    `SimSystems::Advance`).
//!
//! Networks share the kernel but not couplings, so they never interact
//! unless a coupling names a neuron of another network.
//!
//! A step that RK4 cannot take stably, or a state that is no longer finite,
//! stops the integration and is reported in [`CpgFault`]; the world keeps the
//! last good state.

use bevy_ecs::entity::EntityHashMap;
use bevy_ecs::prelude::*;
use serpens_model::dmp::Moving;
use serpens_model::kernel::{DenseCpg, KernelFault, KernelMotoneuron, KernelNeuron, ParameterSlot};
use serpens_model::mask::StartupMask;
use serpens_model::network::CouplingEdge;

use serpens_core::{GaitFrequency, MotorCommand, SimClock};

use crate::components::*;
use crate::fault::{CpgError, CpgErrorKind, CpgFault};
use crate::kernel::CpgKernel;
use crate::transitions::TransitionSchedules;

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

/// The interneurons with a component changed since the last step (the
/// filter reads the change ticks only; the others are not fetched).
type ChangedInterneurons<'w, 's> = Query<
    'w,
    's,
    (&'static NeuronSlot, Ref<'static, Phase>, Ref<'static, IntrinsicFrequency>, Ref<'static, Couplings>),
    Or<(Changed<Phase>, Changed<IntrinsicFrequency>, Changed<Couplings>)>,
>;

/// The motoneurons with a component changed since the last step (a new
/// [`DrivenBy`] is an insertion, which marks the kernel stale instead).
type ChangedMotoneurons<'w, 's> = Query<
    'w,
    's,
    (
        &'static MotoneuronSlot,
        Ref<'static, MotoneuronState>,
        Ref<'static, DesiredOutput>,
        Ref<'static, MotoneuronGains>,
    ),
    Or<(Changed<MotoneuronState>, Changed<DesiredOutput>, Changed<MotoneuronGains>)>,
>;

/// Where the new phases go.
type PhaseWrites<'w, 's> = Query<'w, 's, (&'static NeuronSlot, &'static mut Phase)>;

/// Where the new motoneuron states go.
type StateWrites<'w, 's> = Query<'w, 's, (&'static MotoneuronSlot, &'static mut MotoneuronState)>;

/// Copy the components that changed since the last step into the kernel.
/// Returns `false` if a coupling's structure changed (a rebuild is needed).
fn gather(
    kernel: &mut CpgKernel,
    interneurons: &ChangedInterneurons,
    motoneurons: &ChangedMotoneurons,
) -> bool {
    let sys = &mut kernel.cpg.system;
    let n = sys.omega.len();
    let m = sys.motoneuron_count();
    let (state, neurons) = (&mut kernel.cpg.state, &kernel.neurons);
    let mut same_structure = true;
    // Internal iteration (`for_each`): bevy runs it as one tight loop per table.
    interneurons.iter().for_each(|(slot, phase, frequency, couplings)| {
        let i = slot.0 as usize;
        if phase.is_changed() {
            state[i] = phase.0;
        }
        if frequency.is_changed() {
            sys.write(ParameterSlot::Frequency(i), Moving::at_rest(frequency.0));
        }
        if couplings.is_changed() {
            let range = sys.edge_offsets[i] as usize..sys.edge_offsets[i + 1] as usize;
            // Another source or count is a new structure: the kernel is rebuilt from scratch.
            same_structure &= range.len() == couplings.0.len()
                && range
                    .clone()
                    .zip(&couplings.0)
                    .all(|(e, c)| neurons[sys.edge_source[e] as usize] == c.source);
            if same_structure {
                for (e, c) in range.zip(&couplings.0) {
                    sys.set_weight(e, c.weight);
                    sys.set_phase_bias(e, c.phase_bias);
                }
            }
        }
    });
    motoneurons.iter().for_each(|(slot, st, desired, gains)| {
        let j = slot.0 as usize;
        if st.is_changed() {
            state[n + j] = st.y;
            state[n + m + j] = st.z;
        }
        if desired.is_changed() {
            sys.write(ParameterSlot::Amplitude(j), Moving::at_rest(desired.0.amplitude));
            sys.write(ParameterSlot::Offset(j), Moving::at_rest(desired.0.offset));
            sys.set_harmonics(j, &desired.0.harmonics);
        }
        if gains.is_changed() {
            sys.set_gains(j, gains.0);
        }
    });
    same_structure
}

/// Rebuild if needed, gather, step, scatter (module docs).
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn integrate_cpg(
    mut kernel: ResMut<CpgKernel>,
    clock: Res<SimClock>,
    mut fault: ResMut<CpgFault>,
    mut interneurons: ParamSet<(InterneuronQuery, ChangedInterneurons, PhaseWrites)>,
    mut motoneurons: ParamSet<(MotoneuronQuery, ChangedMotoneurons, StateWrites)>,
    networks: Query<(Entity, &CpgNetwork, &NetworkMask)>,
    schedules: Res<TransitionSchedules>,
    changed_masks: Query<(Entity, &NetworkMask), Changed<NetworkMask>>,
    phase_inputs: Query<(Entity, Ref<PhaseInput>)>,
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
    let rebuild_needed =
        !kernel.built || kernel.stale || !gather(kernel, &interneurons.p1(), &motoneurons.p1());
    if rebuild_needed {
        match rebuild(kernel, &mut interneurons.p0(), &mut motoneurons.p0(), &networks) {
            Ok(slots) => kernel.motoneuron_slots = slots,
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
            Some((kernel.slot_of(target, parameter)?, schedule.clone()))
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
    // Internal iteration (`for_each`): bevy runs it as one tight loop per table.
    interneurons.p2().iter_mut().for_each(|(slot, mut phase)| phase.0 = state[slot.0 as usize]);
    motoneurons.p2().iter_mut().for_each(|(slot, mut st)| {
        let j = slot.0 as usize;
        *st = MotoneuronState { y: state[n + j], z: state[n + m + j] };
    });
}

/// Joint commands `u = y·σ(κ(t − t_spawn − μ))`, `u̇ = ẏ·m + y·ṁ` (in
/// [`crate::CpgSystems::Mask`], at the clock's `t + dt`). A motoneuron
/// outside any network is not masked.
pub fn apply_startup_mask(
    kernel: Res<CpgKernel>,
    clock: Res<SimClock>,
    schedules: Res<TransitionSchedules>,
    mut motoneurons: Query<(&MotoneuronSlot, &MotoneuronState, &MotoneuronGains, &mut MotorCommand)>,
    mut factors: Local<Vec<(f64, f64)>>,
) {
    kernel.mask_factors(clock.time(), &schedules, &mut factors);
    motoneurons.iter_mut().for_each(|(slot, state, gains, mut command)| {
        let Some(j) = Some(slot.0 as usize).filter(|&j| j < kernel.motoneurons.len()) else { return };
        let f = kernel.network_of(j).map_or((1.0, 0.0), |k| factors[k as usize]);
        let (position, velocity) = serpens_model::mask::masked(state.y, state.z / gains.0.tau, f);
        *command = MotorCommand { position, velocity };
    });
}

/// Each network's [`GaitFrequency`]: its first unit's rhythm frequency `f`
/// (Hz), for the metrics per cycle of whatever body it drives.
pub fn publish_gait_frequency(
    mut networks: Query<(&NetworkLayout, &mut GaitFrequency)>,
    frequencies: Query<&IntrinsicFrequency>,
) {
    for (layout, mut gait) in &mut networks {
        let f = layout.units.first().and_then(|u| frequencies.get(u.rhythm).ok()).map_or(0.0, |f| f.0);
        gait.set_if_neq(GaitFrequency(f));
    }
}
