//! Feedback controllers as entities.
//!
//! A controller belongs to a network (it despawns with it) and reads one
//! robot's [`BodySensors`]. From its `start` on, once per `period`, it
//! computes the error of its [`FeedbackSignal`], updates its [`PiLaw`](serpens_model::feedback::PiLaw), and
//! spawns one [`ParameterTransition`] per parameter its output names
//! (a unit's offset moves every motoneuron of the unit; a lag moves both
//! phase biases of every chain link, with opposite signs), from the current
//! value to `value_at_start + sign·correction`, as a smootherstep over the
//! period. Transitions end exactly when the next update starts them again:
//! every parameter, and so every joint command, stays C².

use bevy_ecs::prelude::*;
use serpens_cpg::prelude::*;
use serpens_cpg::read_parameter;
use serpens_model::feedback::{FeedbackSignal, FeedbackSpec, PiState, wrap_angle};
use serpens_model::network::{NetworkSpec, ScheduledTransition};
use serpens_model::transition::Transition;

use crate::sensors::BodySensors;

/// A feedback controller: its description, its robot and the parameters it moves.
#[derive(Component, Clone, Debug, PartialEq)]
#[require(FeedbackState)]
pub struct FeedbackController {
    /// Signal, law, output, period, start.
    pub spec: FeedbackSpec,
    /// The robot whose sensors it reads.
    pub robot: Entity,
    /// Each parameter it moves, with the sign the correction takes there.
    pub outputs: Vec<(Entity, NeuronParameter, f64)>,
}

/// The running state of a controller.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct FeedbackState {
    /// The PI law's integral and last output.
    pub pi: PiState,
    /// The parameters' values when control started.
    pub base: Vec<f64>,
    /// The heading held (rad), fixed at the first update for `Heading { target: None }`.
    pub held_heading: Option<f64>,
    /// The error of the last update (rad).
    pub error: f64,
    /// The correction of the last update (parameter units).
    pub correction: f64,
    /// Updates so far.
    pub updates: u64,
    /// When the next update is due (s); `None`: at the controller's start.
    pub next_update: Option<f64>,
}

/// Why a controller or a phase feedback cannot be spawned.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FeedbackError {
    /// `"feedback"` (a controller) or `"phase feedback"`.
    pub what: &'static str,
    /// Its name in the spec.
    pub name: String,
    /// What is wrong.
    pub problem: FeedbackProblem,
}

/// What is wrong with a feedback.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FeedbackProblem {
    /// The network root it belongs to is not spawned.
    NoNetwork,
    /// The robot whose sensors it reads is not spawned.
    NoRobot,
    /// A value out of range (the message names it and what it must be).
    Invalid(String),
    /// Its output names no parameter of the network.
    NoOutput,
    /// It names a unit or joint the network or its robot does not have.
    Missing(String),
}

impl std::fmt::Display for FeedbackError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} `{}`: ", self.what, self.name)?;
        match &self.problem {
            FeedbackProblem::NoNetwork => f.write_str("its network is not spawned"),
            FeedbackProblem::NoRobot => f.write_str("its robot is not spawned"),
            FeedbackProblem::NoOutput => f.write_str("its output moves no parameter"),
            FeedbackProblem::Invalid(message) | FeedbackProblem::Missing(message) => f.write_str(message),
        }
    }
}

impl std::error::Error for FeedbackError {}

/// Spawn a controller for the network at `root` (spawned from `network`),
/// reading the sensors of `robot`; gives the robot [`BodySensors`] over one
/// gait cycle if it has none. The start time counts from now.
pub fn spawn_controller(
    world: &mut World,
    root: Entity,
    network: &NetworkSpec,
    robot: Entity,
    spec: &FeedbackSpec,
) -> Result<Entity, FeedbackError> {
    let fail = |problem| FeedbackError { what: "feedback", name: spec.name.clone(), problem };
    let layout = world.get::<NetworkLayout>(root).ok_or_else(|| fail(FeedbackProblem::NoNetwork))?;
    let index = NetworkIndex::of(root, layout, network);
    if world.get::<serpens_physics::Robot>(robot).is_none() {
        return Err(fail(FeedbackProblem::NoRobot));
    }
    if !(spec.period > 0.0 && spec.period.is_finite()) {
        return Err(fail(FeedbackProblem::Invalid("period must be > 0 s".into())));
    }
    let unit_probe = ScheduledTransition { target: spec.output, transition: spec.transition(0.0, 1.0) };
    let outputs: Vec<(Entity, NeuronParameter, f64)> =
        serpens_cpg::control::transitions(network, &index, &unit_probe)
            .into_iter()
            .map(|t| (t.target, t.parameter, t.transition.to))
            .collect();
    if outputs.is_empty() {
        return Err(fail(FeedbackProblem::NoOutput));
    }
    if world.get::<BodySensors>(robot).is_none() {
        let frequency = network.units.first().map_or(1.0, |u| u.frequency);
        world.entity_mut(robot).insert(BodySensors::new(1.0 / frequency.max(1e-3)));
    }
    let now = world.get_resource::<SimClock>().map_or(0.0, SimClock::time);
    let mut spec = spec.clone();
    spec.start += now;
    Ok(world.spawn((FeedbackController { spec, robot, outputs }, InNetwork(root))).id())
}

/// The controller's error now, or `None` while its sensors have not seen a
/// whole gait cycle.
fn error(controller: &FeedbackController, state: &mut FeedbackState, sensors: &BodySensors) -> Option<f64> {
    if !sensors.is_settled() {
        return None;
    }
    Some(match controller.spec.signal {
        FeedbackSignal::Heading { target } => {
            let held = *state.held_heading.get_or_insert(target.unwrap_or(sensors.mean_heading));
            wrap_angle(held - sensors.mean_heading)
        }
        FeedbackSignal::Target { point } => {
            let bearing = (point[1] - sensors.com[1]).atan2(point[0] - sensors.com[0]);
            wrap_angle(bearing - sensors.course)
        }
    })
}

/// The controllers, as [`run_controllers`] queries them (its state, kept
/// between steps: building a query costs more than running it).
pub type ControllerQuery =
    QueryState<(Entity, &'static FeedbackController, &'static FeedbackState, &'static InNetwork)>;

/// Update every controller that is due (see the module docs).
pub fn run_controllers(world: &mut World, query: &mut ControllerQuery) {
    let Some(clock) = world.get_resource::<SimClock>().copied() else { return };
    let t = clock.time();
    if query.iter(world).next().is_none() {
        return;
    }
    let due: Vec<(Entity, FeedbackController, FeedbackState, Entity)> = query
        .iter(world)
        .filter(|(_, c, s, _)| t >= s.next_update.unwrap_or(c.spec.start) - 1e-9 * clock.dt())
        .map(|(e, c, s, n)| (e, c.clone(), s.clone(), n.0))
        .collect();
    for (entity, controller, mut state, network) in due {
        let Some(sensors) = world.get::<BodySensors>(controller.robot).cloned() else { continue };
        let Some(e) = error(&controller, &mut state, &sensors) else {
            // Not settled yet: try again next step (the schedule of updates starts later).
            continue;
        };
        if state.base.is_empty() {
            state.base = controller
                .outputs
                .iter()
                .map(|&(e, p, _)| read_parameter(world, e, p).unwrap_or(0.0))
                .collect();
        }
        let spec = &controller.spec;
        let correction = spec.law.update(&mut state.pi, e, spec.period);
        for (&(target, parameter, sign), &base) in controller.outputs.iter().zip(&state.base) {
            let transition: Transition = spec.transition(t, base + sign * correction);
            world.spawn((ParameterTransition::new(target, parameter, transition), InNetwork(network)));
        }
        state.error = e;
        state.correction = correction;
        state.updates += 1;
        // One period after this update, when its transition is over.
        state.next_update = Some(t + spec.period);
        if let Some(mut s) = world.get_mut::<FeedbackState>(entity) {
            *s = state;
        }
    }
}
