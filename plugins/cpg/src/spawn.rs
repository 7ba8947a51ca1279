//! Spawning a network described by a [`NetworkSpec`] as entities.
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use serpens_cpg::prelude::*;
//! use serpens_model::network::figure8;
//!
//! let mut world = World::new();
//! let mut schedule = Schedule::default();
//! CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
//! let root = spawn_network(&mut world, &figure8()).unwrap();
//! for _ in 0..240 {
//!     schedule.run(&mut world);
//! }
//! let snapshot = NetworkSnapshot::read(&mut world, root).unwrap();
//! assert_eq!(snapshot.units.len(), 2);
//! ```

use bevy_ecs::prelude::*;
use serpens_model::network::{NetworkSpec, NeuronRole, SpecErrors};

use bevy_ecs::system::EntityCommand;

use crate::components::*;
use crate::control::{SpawnedFrom, transitions};
use serpens_core::SimClock;

/// Spawn every neuron, motoneuron and transition of `spec` under a new
/// network root, and return the root. The network's start-up mask and its
/// transition times count from the current [`SimClock`] time.
///
/// From a system: [`SpawnNetworkExt::spawn_network`] on `Commands`.
pub fn spawn_network(world: &mut World, spec: &NetworkSpec) -> Result<Entity, SpecErrors> {
    let root = world.spawn_empty().id();
    match spawn_network_at(world, root, spec) {
        Ok(()) => Ok(root),
        Err(errors) => {
            world.despawn(root);
            Err(errors)
        }
    }
}

/// [`spawn_network`] with `root` as the network's root: an existing entity
/// (e.g. reserved by `Commands`) that gets the root's components. An
/// invalid spec changes nothing.
pub fn spawn_network_at(world: &mut World, root: Entity, spec: &NetworkSpec) -> Result<(), SpecErrors> {
    spec.validate()?;
    let now = world.get_resource::<SimClock>().map_or(0.0, SimClock::time);
    let graph = spec.graph();
    world.entity_mut(root).insert((
        CpgNetwork { name: spec.name.clone(), spawned_at: now },
        NetworkMask(spec.mask),
        SpawnedFrom(spec.clone()),
    ));
    let neurons: Vec<Entity> = graph
        .neurons
        .iter()
        .map(|n| {
            let mut e =
                world.spawn((Phase(n.initial_phase), IntrinsicFrequency(n.frequency), InNetwork(root)));
            match n.role {
                NeuronRole::Rhythm { unit } => e.insert(RhythmNeuron { unit }),
                NeuronRole::Pattern { unit, joint } => e.insert(PatternNeuron { unit, joint }),
            };
            e.id()
        })
        .collect();
    for (node, &entity) in graph.neurons.iter().zip(&neurons) {
        let couplings = node
            .couplings
            .iter()
            .map(|c| Coupling { source: neurons[c.source], weight: c.weight, phase_bias: c.phase_bias })
            .collect();
        world.entity_mut(entity).insert(Couplings(couplings));
    }
    let motoneurons: Vec<Entity> = graph
        .motoneurons
        .iter()
        .map(|m| {
            world
                .spawn((
                    Motoneuron { unit: m.unit, joint: m.joint },
                    DrivenBy(neurons[m.driver]),
                    DesiredOutput(m.desired.clone()),
                    MotoneuronGains(m.gains),
                    MotoneuronState { y: m.initial_y, z: m.initial_z },
                    InNetwork(root),
                ))
                .id()
        })
        .collect();
    let index = NetworkIndex { network: root, neurons, motoneurons };
    // The spec's transition times count from the spawn.
    for scheduled in &spec.transitions {
        let mut scheduled = *scheduled;
        scheduled.transition.start += now;
        for transition in transitions(spec, &index, &scheduled) {
            world.spawn((transition, InNetwork(root)));
        }
    }
    let (neurons, motoneurons) = (&index.neurons, &index.motoneurons);
    let units = spec
        .units
        .iter()
        .enumerate()
        .map(|(u, unit)| UnitLayout {
            name: unit.name.clone(),
            rhythm: neurons[spec.rhythm_index(u)],
            pattern: (0..unit.joints.len()).map(|k| neurons[spec.pattern_index(u, k)]).collect(),
            motoneurons: (0..unit.joints.len()).map(|k| motoneurons[spec.motoneuron_index(u, k)]).collect(),
        })
        .collect();
    let layout = NetworkLayout { units };
    world.entity_mut(root).insert((layout.commands(), serpens_core::GaitFrequency::default(), layout));
    Ok(())
}

/// An [`EntityCommand`] that makes its entity the root of a network
/// ([`spawn_network_at`]); with an invalid spec it despawns the entity and
/// the error goes to the world's error handler.
pub struct SpawnNetwork(pub NetworkSpec);

impl EntityCommand for SpawnNetwork {
    type Out = Result<(), SpecErrors>;

    fn apply(self, entity: EntityWorldMut) -> Self::Out {
        let root = entity.id();
        let world = entity.into_world_mut();
        let spawned = spawn_network_at(world, root, &self.0);
        if spawned.is_err() {
            world.despawn(root);
        }
        spawned
    }
}

/// Spawning networks from a system.
pub trait SpawnNetworkExt {
    /// Queue the spawn of `spec` and return its root entity now (spawned
    /// when the commands apply).
    ///
    /// ```
    /// use bevy_ecs::prelude::*;
    /// use bevy_ecs::system::RunSystemOnce;
    /// use serpens_cpg::prelude::*;
    ///
    /// fn spawn_snake(mut commands: Commands) {
    ///     let root = commands.spawn_network(serpens_model::network::figure8());
    ///     commands.entity(root).insert(Name::new("figure 8"));
    /// }
    /// let mut world = World::new();
    /// world.run_system_once(spawn_snake).unwrap();
    /// let mut roots = world.query_filtered::<&NetworkLayout, With<Name>>();
    /// assert_eq!(roots.single(&world).unwrap().units.len(), 2);
    /// ```
    fn spawn_network(&mut self, spec: NetworkSpec) -> Entity;
}

impl SpawnNetworkExt for Commands<'_, '_> {
    fn spawn_network(&mut self, spec: NetworkSpec) -> Entity {
        let mut root = self.spawn_empty();
        root.queue(SpawnNetwork(spec));
        root.id()
    }
}

/// Despawn a network root and every entity that belongs to it.
pub fn despawn_network(world: &mut World, root: Entity) -> bool {
    world.get_entity_mut(root).map(EntityWorldMut::despawn).is_ok()
}
