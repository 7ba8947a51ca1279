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

use crate::clock::SimClock;
use crate::components::*;
use crate::transitions::ParameterTransition;

/// Spawn every neuron, motoneuron and transition of `spec` under a new
/// network root, and return the root. The network's start-up mask and its
/// transition times count from the current [`SimClock`] time.
pub fn spawn_network(world: &mut World, spec: &NetworkSpec) -> Result<Entity, SpecErrors> {
    spec.validate()?;
    let now = world.get_resource::<SimClock>().map_or(0.0, SimClock::time);
    let graph = spec.graph();
    let root =
        world.spawn((CpgNetwork { name: spec.name.clone(), spawned_at: now }, NetworkMask(spec.mask))).id();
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
    for scheduled in &spec.transitions {
        for (parameter, mut transition) in spec.expand_transition(scheduled) {
            transition.start += now;
            let (target, parameter) = index.resolve(parameter);
            world.spawn((ParameterTransition::new(target, parameter, transition), InNetwork(root)));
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
    world.entity_mut(root).insert((NetworkLayout { units }, index));
    Ok(root)
}

/// A [`Command`] that spawns a network; an invalid spec spawns nothing and
/// goes to the world's error handler.
pub struct SpawnNetwork(pub NetworkSpec);

impl Command for SpawnNetwork {
    type Out = Result<(), SpecErrors>;

    fn apply(self, world: &mut World) -> Self::Out {
        spawn_network(world, &self.0).map(|_| ())
    }
}

/// Despawn a network root and every entity that belongs to it.
pub fn despawn_network(world: &mut World, root: Entity) -> bool {
    world.get_entity_mut(root).map(EntityWorldMut::despawn).is_ok()
}
