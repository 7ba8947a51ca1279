//! Components of the CPG: small, single-purpose, plain data.
//!
//! | entity | components |
//! |---|---|
//! | network root | [`CpgNetwork`], [`NetworkMask`], [`NetworkLayout`], [`NetworkMembers`], [`SpawnedFrom`](crate::SpawnedFrom) |
//! | RGL interneuron | [`RhythmNeuron`], [`Phase`], [`IntrinsicFrequency`], [`Couplings`], [`InNetwork`] |
//! | PGL interneuron | [`PatternNeuron`], [`Phase`], [`IntrinsicFrequency`], [`Couplings`], [`InNetwork`], optionally [`PhaseInput`] |
//! | MNL motoneuron | [`Motoneuron`], [`DrivenBy`], [`DesiredOutput`], [`MotoneuronGains`], [`MotoneuronState`], [`MotorCommand`], [`InNetwork`] |
//! | transition | [`crate::ParameterTransition`], [`InNetwork`] |
//!
//! Any entity with [`Phase`], [`IntrinsicFrequency`] and [`Couplings`] is
//! integrated as an interneuron; any entity with [`DrivenBy`],
//! [`DesiredOutput`], [`MotoneuronGains`] and [`MotoneuronState`] as a
//! motoneuron. The layer markers only say which layer it belongs to.

use bevy_ecs::lifecycle::HookContext;
use bevy_ecs::prelude::*;
use bevy_ecs::world::DeferredWorld;
use serpens_model::dmp::{DesiredFunction, DmpGains};
use serpens_model::mask::StartupMask;
use serpens_model::network::NetworkSpec;

/// Root entity of one CPG network (one snake's controller).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct CpgNetwork {
    /// Name (e.g. the scene's).
    pub name: String,
    /// Simulation time at which the network was spawned; its start-up mask
    /// counts from here.
    pub spawned_at: f64,
}

/// The network's start-up mask `u = y·σ(κ(t − t_spawn − μ))`.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[component(on_insert = topology_changed, on_remove = topology_changed)]
pub struct NetworkMask(pub StartupMask);

/// Names and entities of a network's units, for reading it out.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct NetworkLayout {
    /// One entry per functional unit, in order.
    pub units: Vec<UnitLayout>,
}

impl NetworkLayout {
    /// The unit of this name.
    pub fn unit(&self, name: &str) -> Option<&UnitLayout> {
        self.units.iter().find(|u| u.name == name)
    }

    /// The RGL neuron of unit `unit`.
    pub fn rhythm(&self, unit: &str) -> Option<Entity> {
        self.unit(unit).map(|u| u.rhythm)
    }

    /// The PGL neuron of joint `k` (from the head) of unit `unit`.
    pub fn pattern(&self, unit: &str, k: usize) -> Option<Entity> {
        self.unit(unit)?.pattern.get(k).copied()
    }

    /// The motoneuron of joint `k` of unit `unit`: its [`MotorCommand`] is
    /// that joint's command.
    pub fn motoneuron(&self, unit: &str, k: usize) -> Option<Entity> {
        self.unit(unit)?.motoneurons.get(k).copied()
    }

    /// The motoneurons as the [`CommandLayout`](serpens_core::CommandLayout)
    /// that actuators read.
    pub fn commands(&self) -> serpens_core::CommandLayout {
        serpens_core::CommandLayout {
            units: self.units.iter().map(|u| (u.name.clone(), u.motoneurons.clone())).collect(),
        }
    }
}

/// The entities of a network in its spec's graph order: how a
/// [`ParameterRef`](serpens_model::network::ParameterRef) of that spec names
/// an entity (see [`NetworkIndex::resolve`](crate::transitions)). Not a
/// component: [`NetworkIndex::of`] reads it off the [`NetworkLayout`].
#[derive(Clone, Debug, PartialEq)]
pub struct NetworkIndex {
    /// The network's root entity (it holds the [`NetworkMask`]).
    pub network: Entity,
    /// Interneurons, by graph neuron index.
    pub neurons: Vec<Entity>,
    /// Motoneurons, by graph motoneuron index.
    pub motoneurons: Vec<Entity>,
}

impl NetworkIndex {
    /// The graph order of the network at `network`, spawned from `spec`
    /// with this layout (each entity at the spec's `rhythm_index`,
    /// `pattern_index`, `motoneuron_index`).
    pub fn of(network: Entity, layout: &NetworkLayout, spec: &NetworkSpec) -> Self {
        let joints = spec.joint_count();
        let mut index = Self {
            network,
            neurons: vec![Entity::PLACEHOLDER; spec.units.len() + joints],
            motoneurons: vec![Entity::PLACEHOLDER; joints],
        };
        for (u, unit) in layout.units.iter().enumerate() {
            index.neurons[spec.rhythm_index(u)] = unit.rhythm;
            for (k, (&pattern, &motoneuron)) in unit.pattern.iter().zip(&unit.motoneurons).enumerate() {
                index.neurons[spec.pattern_index(u, k)] = pattern;
                index.motoneurons[spec.motoneuron_index(u, k)] = motoneuron;
            }
        }
        index
    }
}

/// The entities of one functional unit.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitLayout {
    /// Unit name.
    pub name: String,
    /// Its RGL neuron.
    pub rhythm: Entity,
    /// Its PGL neurons, in body order within the unit.
    pub pattern: Vec<Entity>,
    /// Its motoneurons, one per PGL neuron, same order.
    pub motoneurons: Vec<Entity>,
}

/// Membership of a neuron, motoneuron or transition in a network. Despawning
/// the network root despawns its members.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
#[relationship(relationship_target = NetworkMembers)]
pub struct InNetwork(pub Entity);

/// Every entity that belongs to a network root.
#[derive(Component, Debug, Default)]
#[relationship_target(relationship = InNetwork, linked_spawn)]
pub struct NetworkMembers(Vec<Entity>);

impl NetworkMembers {
    /// The member entities.
    pub fn entities(&self) -> &[Entity] {
        &self.0
    }
}

/// Marks the RGL interneuron of unit `unit` (index in its network).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct RhythmNeuron {
    /// Unit index.
    pub unit: usize,
}

/// Marks the PGL interneuron of joint `joint` of unit `unit`.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct PatternNeuron {
    /// Unit index.
    pub unit: usize,
    /// Joint index within the unit.
    pub joint: usize,
}

/// Marks the MNL motoneuron of joint `joint` of unit `unit`.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Motoneuron {
    /// Unit index.
    pub unit: usize,
    /// Joint index within the unit.
    pub joint: usize,
}

/// Phase `θ` (rad, unwrapped) of an interneuron; its output is `sin θ`.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Phase(pub f64);

/// Intrinsic frequency `f` (Hz) of an interneuron: `θ̇ = 2πf + …`.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct IntrinsicFrequency(pub f64);

/// Sensory input `s = σ·F` of an interneuron (rad/s): adds `s·cos θ` to
/// `θ̇` ([`serpens_model::kuramoto`]). Written by feedback systems; read
/// into the kernel when it changes, held over each step. Removing it
/// removes the term.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
#[component(on_remove = topology_changed)]
pub struct PhaseInput(pub f64);

/// One incoming coupling: adds `weight·sin(θ_source − θ − phase_bias)` to `θ̇`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coupling {
    /// The interneuron this one listens to.
    pub source: Entity,
    /// `w`.
    pub weight: f64,
    /// `ϕ` (rad): at lock the source leads this neuron by `ϕ`.
    pub phase_bias: f64,
}

/// The incoming couplings of an interneuron, in evaluation order.
#[derive(Component, Clone, Debug, Default, PartialEq)]
#[require(NeuronSlot)]
#[component(on_insert = topology_changed, on_remove = topology_changed)]
pub struct Couplings(pub Vec<Coupling>);

impl Couplings {
    /// The coupling from `source`, if any.
    pub fn from_source(&self, source: Entity) -> Option<&Coupling> {
        self.0.iter().find(|c| c.source == source)
    }

    /// The coupling from `source`, mutably.
    pub fn from_source_mut(&mut self, source: Entity) -> Option<&mut Coupling> {
        self.0.iter_mut().find(|c| c.source == source)
    }
}

/// The PGL interneuron whose phase drives this motoneuron.
///
/// Immutable: a motoneuron changes its driver by inserting a new `DrivenBy`
/// (`entity.insert(DrivenBy(neuron))`), which rebuilds the kernel's index;
/// so the integration never has to look for a changed driver.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
#[require(MotoneuronSlot, MotorCommand)]
#[component(immutable, on_insert = topology_changed, on_remove = topology_changed)]
pub struct DrivenBy(pub Entity);

/// The motoneuron's desired function `y_des(θ)`.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct DesiredOutput(pub DesiredFunction);

/// The motoneuron's `τ`, `α` and mode.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct MotoneuronGains(pub DmpGains);

/// The motoneuron's state: output `y` (rad) and `z = τ·ẏ`.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct MotoneuronState {
    /// `y`.
    pub y: f64,
    /// `z`.
    pub z: f64,
}

/// The masked joint command `u = y·σ(κ(t − μ))` and its rate `u̇`, on every
/// motoneuron (`serpens_core`'s, so that any actuator reads it). Final after
/// `CpgSystems::Mask`: read it in `SimSystems::Actuate`.
///
/// ```
/// use bevy_ecs::prelude::*;
/// use serpens_cpg::prelude::*;
///
/// /// An actuator of our own: print joint 1 of `unit2`'s command.
/// fn actuate(motoneurons: Query<(&Motoneuron, &MotorCommand)>) {
///     for (m, command) in &motoneurons {
///         if (m.unit, m.joint) == (1, 1) {
///             assert!(command.position.abs() < 1.0);
///         }
///     }
/// }
/// let (mut world, mut schedule) = (World::new(), Schedule::default());
/// CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
/// schedule.add_systems(actuate.in_set(SimSystems::Actuate));
/// spawn_network(&mut world, &serpens_model::network::figure8()).unwrap();
/// schedule.run(&mut world);
/// ```
pub use serpens_core::MotorCommand;

/// Index of an interneuron in the dense kernel, maintained by the plugin
/// (reassigned on every topology change).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NeuronSlot(pub(crate) u32);

/// Index of a motoneuron in the dense kernel, maintained by the plugin.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MotoneuronSlot(pub(crate) u32);

/// Hook of the components that shape the dense index (an interneuron's
/// couplings, a motoneuron's driver, a network's mask): inserting or removing
/// one marks the [`crate::CpgKernel`] for a rebuild before the next step.
fn topology_changed(mut world: DeferredWorld, _: HookContext) {
    if let Some(mut kernel) = world.get_resource_mut::<crate::CpgKernel>() {
        kernel.mark_topology_changed();
    }
}
