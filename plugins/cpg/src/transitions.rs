//! Parameter transitions as entities (DESIGN §1.6).
//!
//! A [`ParameterTransition`] names the entity and parameter it moves. Each
//! step, in [`crate::CpgSet::Transitions`], [`advance_transitions`]:
//!
//! 1. writes the value at `t` of every started transition into its target
//!    component, and despawns those that are over (their end value stays);
//! 2. starts every transition that is due before `t + dt`, in order of their
//!    beginning: it takes the target's current value as `p0` and supersedes a
//!    started transition of the same parameter.
//!
//! The integrator then evaluates started transitions exactly at every RK4
//! stage, with their analytic rates feeding the motoneurons' `ẏ_des`, `ÿ_des`.

use bevy_ecs::prelude::*;
use serpens_model::transition::{Transition, TransitionCurve};

use crate::clock::SimClock;
use serpens_model::network::ParameterRef;

use crate::components::{Couplings, DesiredOutput, IntrinsicFrequency, MotoneuronGains, NetworkIndex};

/// Which parameter of its target entity a transition moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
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
}

/// Where a transition is in its life.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TransitionState {
    /// Not due yet.
    Pending,
    /// Moving its parameter along this curve (`p0` captured when it started).
    Running(TransitionCurve),
    /// Over or superseded; the entity is despawned.
    Done,
}

/// A scheduled move of one parameter of one entity.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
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
    /// A transition that has not started yet.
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
    }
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
    let (frequency, couplings, desired, gains) = targets.get_mut(target).ok()?;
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
    };
    if let Some(v) = value {
        *slot = v;
    }
    Some(*slot)
}

/// Start, apply and retire transitions (see the module docs).
pub fn advance_transitions(
    mut commands: Commands,
    clock: Res<SimClock>,
    mut transitions: Query<(Entity, &mut ParameterTransition)>,
    mut targets: ParameterQuery,
) {
    let (t, dt) = (clock.time(), clock.dt());
    for (entity, mut tr) in &mut transitions {
        let Some(curve) = tr.running().copied() else { continue };
        let exists = access(&mut targets, tr.target, tr.parameter, Some(curve.at(t).value)).is_some();
        if curve.transition.is_over(t) || !exists {
            tr.state = TransitionState::Done;
            commands.entity(entity).despawn();
        }
    }
    let mut due: Vec<(f64, Entity)> = transitions
        .iter()
        .filter(|(_, tr)| tr.state == TransitionState::Pending && tr.transition.is_due(t, dt))
        .map(|(e, tr)| (tr.transition.begins(), e))
        .collect();
    due.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (_, entity) in due {
        let Ok((_, tr)) = transitions.get(entity) else { continue };
        let (target, parameter, transition) = (tr.target, tr.parameter, tr.transition);
        let from = access(&mut targets, target, parameter, None);
        for (other, mut older) in &mut transitions {
            let same = older.target == target && older.parameter == parameter;
            if other != entity && same && older.running().is_some() {
                older.state = TransitionState::Done;
                commands.entity(other).despawn();
            }
        }
        let Ok((_, mut tr)) = transitions.get_mut(entity) else { continue };
        match from {
            Some(from) => tr.state = TransitionState::Running(transition.from_value(from)),
            // The target is gone or lacks the parameter: nothing to move.
            None => {
                tr.state = TransitionState::Done;
                commands.entity(entity).despawn();
            }
        }
    }
}
