//! [`CpgKernel`]: the dense kernel of every network in the world and its
//! entity ↔ slot maps, rebuilt on each topology change.

use bevy_ecs::entity::EntityHashMap;
use bevy_ecs::prelude::*;
use serpens_model::kernel::{DenseCpg, ParameterSlot, StateRef};
use serpens_model::mask::StartupMask;

use crate::transitions::{NeuronParameter, TransitionSchedules};

/// The dense kernel and its entity ↔ slot maps.
#[derive(Resource, Default)]
pub struct CpgKernel {
    /// Kernel state and parameters (slot order).
    pub cpg: DenseCpg,
    pub(crate) neurons: Vec<Entity>,
    pub(crate) motoneurons: Vec<Entity>,
    pub(crate) neuron_slots: EntityHashMap<u32>,
    /// Slot of each motoneuron entity.
    pub(crate) motoneuron_slots: EntityHashMap<u32>,
    /// Network of each motoneuron slot (index into `masks`), if any.
    pub(crate) motoneuron_network: Vec<Option<u32>>,
    /// Start-up mask and spawn time of each network.
    pub(crate) masks: Vec<(StartupMask, f64)>,
    /// The root entity of each network, as `masks`.
    pub(crate) mask_networks: Vec<Entity>,
    /// The index no longer matches the entities (set by component hooks).
    pub(crate) stale: bool,
    pub(crate) built: bool,
    pub(crate) rebuilds: u64,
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

    /// Into `factors`: `(m, ṁ)` of every network's mask at time `t`, with `κ`
    /// and `μ` on their running schedules where they are in transition.
    pub(crate) fn mask_factors(
        &self,
        t: f64,
        schedules: &TransitionSchedules,
        factors: &mut Vec<(f64, f64)>,
    ) {
        factors.clear();
        factors.extend(self.masks.iter().zip(&self.mask_networks).map(|((mask, spawned), &network)| {
            let moving = |parameter| schedules.running_of(network, parameter).map(|s| s.at(t));
            mask.factors_moving(
                t - spawned,
                moving(NeuronParameter::MaskSteepness),
                moving(NeuronParameter::MaskMidpoint),
            )
        }));
    }

    /// Which network (index into [`Self::mask_factors`]) a motoneuron slot belongs to.
    pub(crate) fn network_of(&self, motoneuron: usize) -> Option<u32> {
        self.motoneuron_network[motoneuron]
    }

    pub(crate) fn entity_of(&self, at: StateRef) -> Entity {
        match at {
            StateRef::Phase(i) => self.neurons[i],
            StateRef::Output(j) | StateRef::Velocity(j) => self.motoneurons[j],
        }
    }

    pub(crate) fn slot_of(&self, entity: Entity, parameter: NeuronParameter) -> Option<ParameterSlot> {
        let neuron = || self.neuron_slots.get(&entity).map(|&s| s as usize);
        let motoneuron = || self.motoneuron_slots.get(&entity).map(|&s| s as usize);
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
