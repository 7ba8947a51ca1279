//! Changing a running network: a parameter named as the builder and the
//! scenes name it (`Unit("yaw", Frequency)`), moved by the transitions it
//! takes — one per neuron, motoneuron or coupling it sets, exactly as a
//! transition declared in the network's spec.
//!
//! Plain component writes work too (an [`IntrinsicFrequency`](crate::IntrinsicFrequency),
//! a [`Coupling`](crate::Coupling)'s weight, a [`DesiredOutput`](crate::DesiredOutput)):
//! the integrator reads every changed component before its next step. But a
//! unit's frequency lives on `1 + J` neurons, and a jump in a parameter is a
//! jump in the joint commands' derivatives; [`ChangeParameter`] does both right.
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use serpens_cpg::prelude::*;
//! use serpens_model::prelude::*;
//!
//! let spec = NetworkBuilder::new("snake").unit(UnitBuilder::new("yaw", 4).frequency(0.5)).build().unwrap();
//! let (mut world, mut schedule) = (World::new(), Schedule::default());
//! CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
//! let root = spawn_network(&mut world, &spec).unwrap();
//! schedule.run(&mut world);
//! // From 0.5 Hz to 1 Hz over 2 s, starting 1 s from now.
//! let frequency = NamedParameter::Unit("yaw".into(), UnitParameter::Frequency);
//! let change = ChangeParameter::new(frequency, 1.0, 2.0).shape(TransitionShape::Smootherstep);
//! let transitions = change.start(Start::In(1.0)).apply_to(&mut world, root).unwrap();
//! assert_eq!(transitions.len(), 1 + 4, "its RGL neuron and every PGL neuron");
//! for _ in 0..(4 * 240) {
//!     schedule.run(&mut world);
//! }
//! let layout = world.get::<NetworkLayout>(root).unwrap();
//! let pgl = layout.pattern("yaw", 3).unwrap();
//! assert!((world.get::<IntrinsicFrequency>(pgl).unwrap().0 - 1.0).abs() < 1e-12);
//! // From a system: `commands.entity(root).queue(ChangeParameter::new(…))`.
//! ```

use bevy_ecs::prelude::*;
use bevy_ecs::system::EntityCommand;
use serpens_model::network::{NamedParameter, NetworkSpec, ScheduledTransition, UnitParameter};
use serpens_model::transition::{Transition, TransitionShape};

use crate::components::{InNetwork, NetworkIndex, NetworkLayout};
use crate::transitions::ParameterTransition;
use serpens_core::SimClock;

/// The spec a network was spawned from: its topology, for run-time changes
/// by name. Its parameter values are the ones at spawn time.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct SpawnedFrom(pub NetworkSpec);

/// When a change starts: explicitly relative to now, or at an absolute
/// simulation time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// At the current simulation time.
    Now,
    /// This many seconds from now.
    In(f64),
    /// At this simulation time (s), as [`SimClock::time`] counts.
    At(f64),
}

impl Start {
    /// The absolute start time, with the clock at `now`.
    pub fn time(self, now: f64) -> f64 {
        match self {
            Start::Now => now,
            Start::In(delay) => now + delay,
            Start::At(t) => t,
        }
    }
}

/// A run-time change of one network parameter to `to` over `duration`
/// seconds (the paper's sigmoid by default), by name.
#[derive(Clone, Debug, PartialEq)]
pub struct ChangeParameter {
    /// The parameter.
    pub parameter: NamedParameter,
    /// Its new value.
    pub to: f64,
    /// `D` (s).
    pub duration: f64,
    /// The curve (default: the sigmoid `σ(12/D·(t − t1 − D/2))`). A sigmoid
    /// already acts before `t1`, from `t1 + D/2 − 36/a` (its tail, below
    /// `e^{−36}` earlier): a change issued later than that starts its tail
    /// where it is then, a jump of `|p1 − p0|·σ(a·(now − t1 − D/2))`. A
    /// `Smootherstep` acts from `t1` exactly.
    pub shape: TransitionShape,
    /// When it starts (default [`Start::Now`]).
    pub start: Start,
}

/// Why a change cannot be made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ControlError {
    /// The entity is not a network root spawned by [`spawn_network`](crate::spawn_network).
    NotANetwork(Entity),
    /// The parameter names nothing in the network, or cannot move.
    Parameter {
        /// The network's name.
        network: String,
        /// Why.
        message: String,
    },
    /// A duration that is not positive and finite, or a start that is not finite.
    Timing(String),
}

impl std::fmt::Display for ControlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ControlError::NotANetwork(e) => write!(f, "entity {e} is not a spawned CPG network"),
            ControlError::Parameter { network, message } => write!(f, "network `{network}`: {message}"),
            ControlError::Timing(message) => f.write_str(message),
        }
    }
}

impl std::error::Error for ControlError {}

impl ChangeParameter {
    /// Move `parameter` to `to` over `duration` seconds, from now, on the sigmoid.
    pub fn new(parameter: NamedParameter, to: f64, duration: f64) -> Self {
        Self { parameter, to, duration, shape: TransitionShape::default(), start: Start::Now }
    }

    /// Start at `start` instead of now.
    pub fn start(mut self, start: Start) -> Self {
        self.start = start;
        self
    }

    /// Another curve.
    pub fn shape(mut self, shape: TransitionShape) -> Self {
        self.shape = shape;
        self
    }

    /// Spawn the change's transitions in the network at `root`; returns them.
    pub fn apply_to(&self, world: &mut World, root: Entity) -> Result<Vec<Entity>, ControlError> {
        let now = world.get_resource::<SimClock>().map_or(0.0, SimClock::time);
        let (Some(SpawnedFrom(spec)), Some(layout)) =
            (world.get::<SpawnedFrom>(root), world.get::<NetworkLayout>(root))
        else {
            return Err(ControlError::NotANetwork(root));
        };
        let index = &NetworkIndex::of(root, layout, spec);
        let start = self.start.time(now);
        if !(self.duration > 0.0 && self.duration.is_finite() && start.is_finite()) {
            return Err(ControlError::Timing(format!(
                "a change needs a duration > 0 s and a finite start (got {} s at {start} s)",
                self.duration
            )));
        }
        let target = spec
            .resolve(&self.parameter)
            .map_err(|message| ControlError::Parameter { network: spec.name.clone(), message })?;
        let transition = Transition { shape: self.shape, start, duration: self.duration, to: self.to };
        let spawns = transitions(spec, index, &ScheduledTransition { target, transition });
        Ok(spawns.into_iter().map(|bundle| world.spawn((bundle, InNetwork(root))).id()).collect())
    }
}

/// The transitions a scheduled change of `spec` takes, on the entities of
/// `index`: what spawning a spec's transitions, a run-time change and a
/// feedback controller's outputs all use.
pub fn transitions(
    spec: &NetworkSpec,
    index: &NetworkIndex,
    scheduled: &ScheduledTransition,
) -> Vec<ParameterTransition> {
    spec.expand_transition(scheduled)
        .into_iter()
        .map(|(parameter, transition)| {
            let (target, parameter) = index.resolve(parameter);
            ParameterTransition::new(target, parameter, transition)
        })
        .collect()
}

/// A run-time change of one parameter of every unit of the network together,
/// with one curve and one start: one [`ChangeParameter`] per unit. For the
/// frequency of coupled units, which lock to a common frequency — moving one
/// unit's alone pulls the pair only part of the way there.
///
/// ```
/// use bevy_ecs::prelude::*;
/// use serpens_cpg::prelude::*;
/// use serpens_model::prelude::*;
///
/// let (mut world, mut schedule) = (World::new(), Schedule::default());
/// CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
/// let root = spawn_network(&mut world, &serpens_model::network::figure8()).unwrap();
/// let transitions = ChangeEveryUnit::new(UnitParameter::Frequency, 0.6, 2.0).apply_to(&mut world, root).unwrap();
/// assert_eq!(transitions.len(), 2 * (1 + 2), "both units: the RGL neuron and two PGL neurons each");
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ChangeEveryUnit {
    /// The parameter, of every unit.
    parameter: UnitParameter,
    /// The value, duration, curve and start of every unit's change (its
    /// unit's name replaced by each unit's in turn).
    each: ChangeParameter,
}

impl ChangeEveryUnit {
    /// Move `parameter` of every unit to `to` over `duration` seconds, from now, on the sigmoid.
    pub fn new(parameter: UnitParameter, to: f64, duration: f64) -> Self {
        let each = ChangeParameter::new(NamedParameter::Unit(String::new(), parameter), to, duration);
        Self { parameter, each }
    }

    /// Start at `start` instead of now.
    pub fn start(self, start: Start) -> Self {
        Self { each: self.each.start(start), ..self }
    }

    /// Another curve.
    pub fn shape(self, shape: TransitionShape) -> Self {
        Self { each: self.each.shape(shape), ..self }
    }

    /// Spawn every unit's transitions in the network at `root`; returns them.
    /// Nothing is spawned if any unit's change cannot be made.
    pub fn apply_to(&self, world: &mut World, root: Entity) -> Result<Vec<Entity>, ControlError> {
        let Some(SpawnedFrom(spec)) = world.get::<SpawnedFrom>(root) else {
            return Err(ControlError::NotANetwork(root));
        };
        let changes: Vec<ChangeParameter> = spec
            .units
            .iter()
            .map(|unit| ChangeParameter {
                parameter: NamedParameter::Unit(unit.name.clone(), self.parameter),
                ..self.each.clone()
            })
            .collect();
        for change in &changes {
            spec.resolve(&change.parameter)
                .map_err(|message| ControlError::Parameter { network: spec.name.clone(), message })?;
        }
        let mut spawned = Vec::new();
        for change in &changes {
            spawned.extend(change.apply_to(world, root)?);
        }
        Ok(spawned)
    }
}

impl EntityCommand for ChangeEveryUnit {
    type Out = Result<(), ControlError>;

    fn apply(self, entity: EntityWorldMut) -> Result<(), ControlError> {
        let root = entity.id();
        self.apply_to(entity.into_world_mut(), root).map(|_| ())
    }
}

/// From a system: `commands.entity(root).queue(change)`; an error goes to
/// the world's error handler.
impl EntityCommand for ChangeParameter {
    type Out = Result<(), ControlError>;

    fn apply(self, entity: EntityWorldMut) -> Result<(), ControlError> {
        let root = entity.id();
        self.apply_to(entity.into_world_mut(), root).map(|_| ())
    }
}
