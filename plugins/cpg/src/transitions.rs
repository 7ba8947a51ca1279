//! Parameter transitions as entities.
//!
//! A [`ParameterTransition`] names the entity and parameter it moves. The
//! transitions of one parameter form a schedule, ordered by their scheduled
//! start `t1` (ties: by entity), never by when a curve first moves: with `s_k`
//! the 0 → 1 curve of transition `k` and `P_{k−1}` the value of the earlier
//! ones, `p0_k = P_{k−1}(t1_k)`; for `t ≥ t1_k`, `p = p0_k + (p1_k − p0_k)·s_k(t)`;
//! before, `p = P_{k−1}(t) + (p1_k − p0_k)·s_k(t)` (a Sigmoid's tail). So the
//! value is continuous at every hand-over and every transition that is not
//! overtaken reaches its `p1`. A `Step` acts from the first step boundary at or
//! after its `t1`.
//!
//! Each step, in [`crate::CpgSystems::Transitions`], [`advance_transitions`]:
//!
//! 1. adds every new transition to its parameter's schedule
//!    ([`TransitionSchedules`]);
//! 2. starts a schedule when one of its curves leaves `p0` before `t + dt`,
//!    from the parameter's current value;
//! 3. retires (despawns) the transitions that no longer act — overtaken, or
//!    over — and writes each running schedule's value at `t` into the target
//!    component; a finished schedule leaves its last `p1` there.
//!
//! The integrator then evaluates the running schedules exactly at every RK4
//! stage, with their analytic rates feeding the motoneurons' `ẏ_des`, `ÿ_des`.
//! `Transition::start` is absolute simulation time here (the scene and the
//! network builder give it the same way).
//!
//! Every transition that starts moving its parameter writes
//! [`TransitionStarted`], and [`TransitionEnded`] when it is over: read them
//! with a `MessageReader` in any system after `CpgSystems::Transitions` (or
//! in the next step).
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use serpens_cpg::prelude::*;
//! use serpens_model::network::{NetworkBuilder, UnitBuilder, UnitParameter};
//! use serpens_model::transition::{Transition, TransitionShape};
//!
//! let spec = NetworkBuilder::new("snake")
//!     .unit(UnitBuilder::new("yaw", 4).frequency(0.5))
//!     .unit_transition("yaw", UnitParameter::Frequency, Transition { shape: TransitionShape::default(), start: 0.5, duration: 1.0, to: 1.0 })
//!     .build()
//!     .unwrap();
//! let (mut world, mut schedule) = (World::new(), Schedule::default());
//! CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
//! spawn_network(&mut world, &spec).unwrap();
//! let mut started = Vec::new();
//! for _ in 0..300 {
//!     schedule.run(&mut world);
//!     let messages = world.resource::<Messages<TransitionStarted>>();
//!     started.extend(messages.iter_current_update_messages().map(|m| m.time));
//! }
//! // One transition per neuron of the unit (its RGL neuron and 4 PGL neurons).
//! assert_eq!(started.len(), 5);
//! ```

use std::cmp::Reverse;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

use bevy_ecs::lifecycle::HookContext;
use bevy_ecs::world::DeferredWorld;

use bevy_ecs::prelude::*;
use serpens_model::transition::{Advance, ParameterSchedule, Schedule, Transition, TransitionCurve};

use serpens_core::SimClock;
use serpens_model::network::ParameterRef;

use crate::components::{
    Couplings, DesiredOutput, IntrinsicFrequency, MotoneuronGains, NetworkIndex, NetworkMask,
};
use serpens_model::dmp::{DesiredFunction, Harmonic};
use serpens_model::network::MaskParameter;

/// A transition began to move its parameter, in the step from `time`.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct TransitionStarted {
    /// The transition's entity.
    pub transition: Entity,
    /// The entity whose parameter it moves.
    pub target: Entity,
    /// Which parameter.
    pub parameter: NeuronParameter,
    /// Simulation time at the start of the step (s).
    pub time: f64,
    /// The value it moves the parameter to.
    pub to: f64,
}

/// A transition is over (it reached its value, or a later one overtook it);
/// its entity is despawned at the end of the step.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct TransitionEnded {
    /// The transition's entity.
    pub transition: Entity,
    /// The entity whose parameter it moved.
    pub target: Entity,
    /// Which parameter.
    pub parameter: NeuronParameter,
    /// Simulation time at the start of the step (s).
    pub time: f64,
}

/// Which parameter of its target entity a transition moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum NeuronParameter {
    /// [`IntrinsicFrequency`] of an interneuron (Hz).
    Frequency,
    /// Weight of the interneuron's coupling from `source`.
    CouplingWeight {
        /// The coupling's source interneuron.
        source: Entity,
    },
    /// Phase bias of the interneuron's coupling from `source`.
    CouplingPhaseBias {
        /// The coupling's source interneuron.
        source: Entity,
    },
    /// Amplitude `A` of a motoneuron's [`DesiredOutput`].
    Amplitude,
    /// Offset `γ` of a motoneuron's [`DesiredOutput`].
    Offset,
    /// `τ` of a motoneuron's [`MotoneuronGains`].
    TimeConstant,
    /// `α` of a motoneuron's [`MotoneuronGains`].
    Gain,
    /// `a_m` of the harmonic of order `order` of a motoneuron's [`DesiredOutput`].
    HarmonicSin {
        /// `m`.
        order: u32,
    },
    /// `b_m` of that harmonic.
    HarmonicCos {
        /// `m`.
        order: u32,
    },
    /// `κ` of a network's [`NetworkMask`] (the target is the network's root).
    MaskSteepness,
    /// `μ` of a network's [`NetworkMask`].
    MaskMidpoint,
}

/// Where a transition is in its life.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TransitionState {
    /// Not due yet.
    Pending,
    /// Moving its parameter along this curve (`p0` resolved by its schedule).
    Running(TransitionCurve),
    /// Over or overtaken; the entity is despawned.
    Done,
}

/// The schedule of every parameter that has transitions, keyed by target
/// entity and parameter (see the module docs); the running ones with their
/// resolved curves, which the integrator evaluates at each RK4 stage.
///
/// Work per step is in proportion to the schedules that act: new transitions
/// arrive through a component hook, waiting schedules sit in a queue ordered
/// by when their first curve moves.
#[derive(Resource, Debug, Default)]
pub struct TransitionSchedules {
    schedules: BTreeMap<ScheduleKey, ParameterSchedule<Entity>>,
    running: Vec<(Entity, NeuronParameter, Schedule)>,
    /// Transitions inserted since the last step (by [`transition_inserted`]).
    inserted: Vec<Entity>,
    /// Schedules by the instant a member's curve first moves (earliest first;
    /// stale entries are harmless).
    waiting: BinaryHeap<Reverse<(u64, ScheduleKey)>>,
    /// The schedules that act (started, or due within the step).
    active: BTreeSet<ScheduleKey>,
    /// Whether every existing transition was looked at once (those spawned
    /// before this resource existed, which the hook could not record).
    scanned: bool,
}

/// A schedule's parameter: target entity and which parameter.
type ScheduleKey = (Entity, NeuronParameter);

/// `x`'s position in the total order of `f64` as an unsigned integer.
fn order_key(x: f64) -> u64 {
    let bits = x.to_bits();
    if bits >> 63 == 1 { !bits } else { bits | (1 << 63) }
}

/// Hook of [`ParameterTransition`]: record the entity for the next step.
fn transition_inserted(mut world: DeferredWorld, context: HookContext) {
    if let Some(mut book) = world.get_resource_mut::<TransitionSchedules>() {
        book.inserted.push(context.entity);
    }
}

impl TransitionSchedules {
    /// The schedules acting during the coming step: target, parameter and the
    /// resolved transitions.
    pub fn running(&self) -> impl Iterator<Item = (Entity, NeuronParameter, &Schedule)> {
        self.running.iter().map(|(e, p, s)| (*e, *p, s))
    }

    /// The first waiting schedule whose first curve moves before `step_end` (s).
    fn first_waiting_due(&self, step_end: f64) -> Option<ScheduleKey> {
        let Reverse((begins, key)) = *self.waiting.peek()?;
        (begins < order_key(step_end)).then_some(key)
    }

    /// The running schedule of `parameter` of `target`, if it is in transition.
    pub fn running_of(&self, target: Entity, parameter: NeuronParameter) -> Option<&Schedule> {
        self.running.iter().find(|(e, p, _)| (*e, *p) == (target, parameter)).map(|(_, _, s)| s)
    }
}

/// A scheduled move of one parameter of one entity.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[component(on_insert = transition_inserted)]
pub struct ParameterTransition {
    /// The neuron or motoneuron whose parameter moves.
    pub target: Entity,
    /// Which parameter.
    pub parameter: NeuronParameter,
    /// When, how and to what.
    pub transition: Transition,
    /// Pending, running or done.
    pub state: TransitionState,
}

impl ParameterTransition {
    /// A transition that has not started yet; `transition.start` is absolute
    /// simulation time. (To change a parameter by name, with the start
    /// relative or absolute, use [`ChangeParameter`](crate::ChangeParameter).)
    ///
    /// ```
    /// use bevy_ecs::prelude::*;
    /// use serpens_cpg::prelude::*;
    /// use serpens_model::prelude::*;
    ///
    /// let (mut world, mut schedule) = (World::new(), Schedule::default());
    /// CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
    /// let root = spawn_network(&mut world, &serpens_model::network::figure8()).unwrap();
    /// let rgl = world.get::<NetworkLayout>(root).unwrap().rhythm("unit1").unwrap();
    /// // Only this neuron: 0.3 → 0.5 Hz from t = 1 s over 1 s.
    /// let to = Transition { shape: TransitionShape::Smootherstep, start: 1.0, duration: 1.0, to: 0.5 };
    /// world.spawn((ParameterTransition::new(rgl, NeuronParameter::Frequency, to), InNetwork(root)));
    /// for _ in 0..(3 * 240) {
    ///     schedule.run(&mut world);
    /// }
    /// assert_eq!(world.get::<IntrinsicFrequency>(rgl).unwrap().0, 0.5);
    /// ```
    pub fn new(target: Entity, parameter: NeuronParameter, transition: Transition) -> Self {
        Self { target, parameter, transition, state: TransitionState::Pending }
    }

    /// The curve while running.
    pub fn running(&self) -> Option<&TransitionCurve> {
        match &self.state {
            TransitionState::Running(curve) => Some(curve),
            _ => None,
        }
    }
}

impl NetworkIndex {
    /// The entity and parameter a spec's [`ParameterRef`] names.
    pub fn resolve(&self, parameter: ParameterRef) -> (Entity, NeuronParameter) {
        let (n, m) = (&self.neurons, &self.motoneurons);
        match parameter {
            ParameterRef::Frequency { neuron } => (n[neuron], NeuronParameter::Frequency),
            ParameterRef::CouplingWeight { neuron, source } => {
                (n[neuron], NeuronParameter::CouplingWeight { source: n[source] })
            }
            ParameterRef::CouplingPhaseBias { neuron, source } => {
                (n[neuron], NeuronParameter::CouplingPhaseBias { source: n[source] })
            }
            ParameterRef::Amplitude { motoneuron } => (m[motoneuron], NeuronParameter::Amplitude),
            ParameterRef::Offset { motoneuron } => (m[motoneuron], NeuronParameter::Offset),
            ParameterRef::TimeConstant { motoneuron } => (m[motoneuron], NeuronParameter::TimeConstant),
            ParameterRef::Gain { motoneuron } => (m[motoneuron], NeuronParameter::Gain),
            ParameterRef::HarmonicSin { motoneuron, order } => {
                (m[motoneuron], NeuronParameter::HarmonicSin { order })
            }
            ParameterRef::HarmonicCos { motoneuron, order } => {
                (m[motoneuron], NeuronParameter::HarmonicCos { order })
            }
            ParameterRef::Mask(MaskParameter::Steepness) => (self.network, NeuronParameter::MaskSteepness),
            ParameterRef::Mask(MaskParameter::Midpoint) => (self.network, NeuronParameter::MaskMidpoint),
        }
    }
}

/// The current value of `parameter` of `target`; `None` if the entity does
/// not have it.
pub fn read_parameter(world: &World, target: Entity, parameter: NeuronParameter) -> Option<f64> {
    let entity = world.get_entity(target).ok()?;
    match parameter {
        NeuronParameter::Frequency => entity.get::<IntrinsicFrequency>().map(|f| f.0),
        NeuronParameter::CouplingWeight { source } => {
            entity.get::<Couplings>()?.from_source(source).map(|c| c.weight)
        }
        NeuronParameter::CouplingPhaseBias { source } => {
            entity.get::<Couplings>()?.from_source(source).map(|c| c.phase_bias)
        }
        NeuronParameter::Amplitude => entity.get::<DesiredOutput>().map(|d| d.0.amplitude),
        NeuronParameter::Offset => entity.get::<DesiredOutput>().map(|d| d.0.offset),
        NeuronParameter::TimeConstant => entity.get::<MotoneuronGains>().map(|g| g.0.tau),
        NeuronParameter::Gain => entity.get::<MotoneuronGains>().map(|g| g.0.alpha),
        NeuronParameter::HarmonicSin { order } => {
            harmonic(&entity.get::<DesiredOutput>()?.0, order).map(|h| h.sin)
        }
        NeuronParameter::HarmonicCos { order } => {
            harmonic(&entity.get::<DesiredOutput>()?.0, order).map(|h| h.cos)
        }
        NeuronParameter::MaskSteepness => entity.get::<NetworkMask>().map(|m| m.0.steepness),
        NeuronParameter::MaskMidpoint => entity.get::<NetworkMask>().map(|m| m.0.midpoint),
    }
}

fn harmonic(desired: &DesiredFunction, order: u32) -> Option<&Harmonic> {
    desired.harmonics.iter().find(|h| h.order == order)
}

/// Mutable access to every parameter a transition can move.
pub type ParameterQuery<'w, 's> = Query<
    'w,
    's,
    (
        Option<&'static mut IntrinsicFrequency>,
        Option<&'static mut Couplings>,
        Option<&'static mut DesiredOutput>,
        Option<&'static mut MotoneuronGains>,
        Option<&'static mut NetworkMask>,
    ),
>;

/// Read or (with `Some(value)`) write one parameter; `None` if the entity
/// does not have it.
fn access(
    targets: &mut ParameterQuery,
    target: Entity,
    parameter: NeuronParameter,
    value: Option<f64>,
) -> Option<f64> {
    let (frequency, couplings, desired, gains, mask) = targets.get_mut(target).ok()?;
    let slot: &mut f64 = match parameter {
        NeuronParameter::Frequency => &mut frequency?.into_inner().0,
        NeuronParameter::CouplingWeight { source } => {
            &mut couplings?.into_inner().from_source_mut(source)?.weight
        }
        NeuronParameter::CouplingPhaseBias { source } => {
            &mut couplings?.into_inner().from_source_mut(source)?.phase_bias
        }
        NeuronParameter::Amplitude => &mut desired?.into_inner().0.amplitude,
        NeuronParameter::Offset => &mut desired?.into_inner().0.offset,
        NeuronParameter::TimeConstant => &mut gains?.into_inner().0.tau,
        NeuronParameter::Gain => &mut gains?.into_inner().0.alpha,
        NeuronParameter::HarmonicSin { order } => {
            &mut desired?.into_inner().0.harmonics.iter_mut().find(|h| h.order == order)?.sin
        }
        NeuronParameter::HarmonicCos { order } => {
            &mut desired?.into_inner().0.harmonics.iter_mut().find(|h| h.order == order)?.cos
        }
        NeuronParameter::MaskSteepness => &mut mask?.into_inner().0.steepness,
        NeuronParameter::MaskMidpoint => &mut mask?.into_inner().0.midpoint,
    };
    if let Some(v) = value {
        *slot = v;
    }
    Some(*slot)
}

/// Whether [`advance_transitions`] has anything to do this step: transitions
/// inserted (or never looked at), schedules acting, or a waiting schedule
/// whose first curve moves within the step. Its run condition in the plugin:
/// a world without transitions does not pay for the system's parameters.
pub fn transitions_to_advance(book: Res<TransitionSchedules>, clock: Res<SimClock>) -> bool {
    !book.scanned
        || !book.inserted.is_empty()
        || !book.active.is_empty()
        || book.first_waiting_due(clock.time() + clock.dt()).is_some()
}

/// Schedule, start, apply and retire transitions (see the module docs).
#[allow(clippy::too_many_arguments)]
pub fn advance_transitions(
    mut commands: Commands,
    mut started: MessageWriter<TransitionStarted>,
    mut ended: MessageWriter<TransitionEnded>,
    clock: Res<SimClock>,
    mut book: ResMut<TransitionSchedules>,
    mut transitions: Query<(Entity, &mut ParameterTransition)>,
    mut targets: ParameterQuery,
) {
    let (t, dt) = (clock.time(), clock.dt());
    let book = &mut *book;
    // 1. New transitions join their parameter's schedule, by start then entity.
    let mut inserted = std::mem::take(&mut book.inserted);
    if !book.scanned {
        inserted.extend(transitions.iter().map(|(e, _)| e));
        book.scanned = true;
    }
    let mut fresh: Vec<(f64, Entity)> = inserted
        .into_iter()
        .filter_map(|e| transitions.get(e).ok())
        .filter(|(e, tr)| {
            tr.state == TransitionState::Pending
                && !book.schedules.get(&(tr.target, tr.parameter)).is_some_and(|s| s.contains(*e))
        })
        .map(|(e, tr)| (tr.transition.start, e))
        .collect();
    fresh.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    fresh.dedup_by_key(|f| f.1);
    for (_, entity) in fresh {
        let Ok((_, tr)) = transitions.get(entity) else { continue };
        let key = (tr.target, tr.parameter);
        let transition = tr.transition.on_step_grid(dt);
        book.schedules.entry(key).or_default().insert(entity, transition);
        book.waiting.push(Reverse((order_key(transition.begins()), key)));
    }
    // Waiting schedules whose first curve moves within this step start acting.
    while let Some(key) = book.first_waiting_due(t + dt) {
        book.waiting.pop();
        if book.schedules.contains_key(&key) {
            book.active.insert(key);
        }
    }
    // 2–3. Start, retire and apply.
    book.running.clear();
    let mut retired = Vec::new();
    let mut finished = Vec::new();
    let active: Vec<ScheduleKey> = book.active.iter().copied().collect();
    for (target, parameter) in active {
        let Some(schedule) = book.schedules.get_mut(&(target, parameter)) else {
            book.active.remove(&(target, parameter));
            continue;
        };
        if !schedule.is_due(t, dt) {
            continue;
        }
        let alive = |tr: &ParameterTransition| tr.target == target && tr.parameter == parameter;
        // A member despawned by someone else leaves the schedule.
        let gone: Vec<Entity> = schedule
            .members()
            .iter()
            .filter(|(e, _)| !transitions.get(*e).is_ok_and(|(_, tr)| alive(tr)))
            .map(|(e, _)| *e)
            .collect();
        for entity in gone {
            schedule.remove(entity);
        }
        if schedule.members().is_empty() {
            finished.push((target, parameter));
            continue;
        }
        let current = || access(&mut targets, target, parameter, None);
        let resolved = match schedule.advance(t, dt, current, |e| retired.push(e)) {
            Advance::Idle => continue,
            // The target is gone or lacks the parameter: nothing to move.
            Advance::Gone => {
                finished.push((target, parameter));
                continue;
            }
            Advance::Finished(end) => {
                access(&mut targets, target, parameter, Some(end));
                finished.push((target, parameter));
                continue;
            }
            Advance::Running(value, resolved) => {
                if access(&mut targets, target, parameter, Some(value)).is_none() {
                    retired.extend(schedule.members().iter().map(|(e, _)| *e));
                    finished.push((target, parameter));
                    continue;
                }
                resolved
            }
        };
        for ((entity, transition), curve) in schedule.members().iter().zip(resolved.curves()) {
            if let Ok((_, mut tr)) = transitions.get_mut(*entity) {
                let state = if transition.is_due(t, dt) {
                    TransitionState::Running(*curve)
                } else {
                    TransitionState::Pending
                };
                // Marked changed only when the state differs.
                if tr.state != state {
                    if tr.state == TransitionState::Pending {
                        started.write(TransitionStarted {
                            transition: *entity,
                            target,
                            parameter,
                            time: t,
                            to: transition.to,
                        });
                    }
                    tr.state = state;
                }
            }
        }
        book.running.push((target, parameter, resolved));
    }
    for key in finished {
        book.schedules.remove(&key);
        book.active.remove(&key);
    }
    for entity in retired {
        if let Ok((_, mut tr)) = transitions.get_mut(entity) {
            tr.state = TransitionState::Done;
            ended.write(TransitionEnded {
                transition: entity,
                target: tr.target,
                parameter: tr.parameter,
                time: t,
            });
            commands.entity(entity).despawn();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prelude::*;
    use serpens_model::prelude::*;

    /// Idle between transitions, the run condition holds the system back;
    /// a transition spawned at any time still runs, to its end.
    #[test]
    fn the_system_runs_only_while_transitions_need_it() {
        let (mut world, mut schedule) = (World::new(), bevy_ecs::schedule::Schedule::default());
        CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
        let root = spawn_network(&mut world, &serpens_model::network::figure8()).unwrap();
        let rgl = world.get::<NetworkLayout>(root).unwrap().rhythm("unit1").unwrap();
        let due = |world: &mut World| world.run_system_cached(transitions_to_advance).unwrap();
        assert!(due(&mut world), "the existing transitions are looked at once");
        schedule.run(&mut world);
        assert!(!due(&mut world), "no transition: nothing to do");
        let now = world.resource::<SimClock>().time();
        let to =
            Transition { shape: TransitionShape::Smootherstep, start: now + 0.5, duration: 0.25, to: 0.5 };
        world.spawn((ParameterTransition::new(rgl, NeuronParameter::Frequency, to), InNetwork(root)));
        assert!(due(&mut world), "a new transition is scheduled at the next step");
        schedule.run(&mut world);
        assert!(!due(&mut world), "waiting for its start");
        let mut ran = 0;
        for _ in 0..240 {
            ran += due(&mut world) as u32;
            schedule.run(&mut world);
        }
        assert!((60..=65).contains(&ran), "due from its start to its end ({ran} steps)");
        assert_eq!(world.get::<IntrinsicFrequency>(rgl).unwrap().0, 0.5);
        assert!(!due(&mut world));
    }
}
