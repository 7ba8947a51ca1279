//! Sensory phase modulation as entities.
//!
//! One [`PhaseFeedback`] entity per modulated joint: it reads its joint's
//! [`JointState`] torque or its link's [`GroundContact`], low-passes it, and
//! writes `s = σ·F̄` into the PGL neuron's [`PhaseInput`], which adds
//! `s·cos θ` to the neuron's `θ̇` from the next step on
//! ([`serpens_model::feedback`], [`serpens_model::kuramoto`]). Several
//! feedbacks on one neuron add up.

use bevy_ecs::entity::EntityHashMap;
use bevy_ecs::prelude::*;
use serpens_cpg::prelude::*;
use serpens_model::feedback::{PhaseFeedbackSpec, PhaseSignal, low_pass_gain};
use serpens_physics::{Actuates, Joint, JointState, Robot, RobotLinks};

use crate::controller::{FeedbackError, FeedbackProblem};
use crate::sensors::GroundContact;

/// Where a phase feedback reads its signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseSensor {
    /// The motor torque of this joint entity (N·m).
    JointTorque(Entity),
    /// The ground's normal force on this link entity (N).
    GroundContact(Entity),
}

/// Modulates one PGL neuron's phase from one sensor.
#[derive(Component, Clone, Debug, PartialEq)]
#[require(PhaseFeedbackState)]
pub struct PhaseFeedback {
    /// The spec's name (telemetry groups by it).
    pub name: String,
    /// Unit index and joint index within the unit of the modulated neuron.
    pub joint: (usize, usize),
    /// The PGL neuron whose [`PhaseInput`] it writes.
    pub neuron: Entity,
    /// What it reads.
    pub sensor: PhaseSensor,
    /// Gain `σ`.
    pub sigma: f64,
    /// Low-pass time constant `τ_F` (s).
    pub time_constant: f64,
    /// Simulation time it starts at (s).
    pub start: f64,
}

/// The filtered signal and the input it gives.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseFeedbackState {
    /// `F̄`, the low-passed sensor signal.
    pub signal: f64,
    /// `s = σ·F̄` (rad/s).
    pub input: f64,
}

/// Spawn the phase feedback of `spec` for the network at `root`, driving
/// `robot`: one entity per joint of the spec's units (all units if it names
/// none). Gives the neurons a [`PhaseInput`] and, for
/// [`PhaseSignal::GroundContact`], the links a [`GroundContact`]. The start
/// time counts from now.
pub fn spawn_phase_feedback(
    world: &mut World,
    root: Entity,
    robot: Entity,
    spec: &PhaseFeedbackSpec,
) -> Result<Vec<Entity>, FeedbackError> {
    let fail = |problem| FeedbackError { what: "phase feedback", name: spec.name.clone(), problem };
    let layout = world.get::<NetworkLayout>(root).ok_or_else(|| fail(FeedbackProblem::NoNetwork))?;
    let layout = layout.clone();
    if world.get::<Robot>(robot).is_none() {
        return Err(fail(FeedbackProblem::NoRobot));
    }
    let links = world.get::<RobotLinks>(robot).map_or_else(Vec::new, |l| l.entities().to_vec());
    if !(spec.time_constant > 0.0 && spec.time_constant.is_finite()) {
        return Err(fail(FeedbackProblem::Invalid(format!(
            "time_constant must be > 0 s, got {}",
            spec.time_constant
        ))));
    }
    if !spec.sigma.is_finite() {
        return Err(fail(FeedbackProblem::Invalid(format!("sigma must be finite, got {}", spec.sigma))));
    }
    let units: Vec<usize> =
        if spec.units.is_empty() { (0..layout.units.len()).collect() } else { spec.units.clone() };
    let now = world.get_resource::<SimClock>().map_or(0.0, SimClock::time);
    let mut spawned = Vec::new();
    for u in units {
        let unit = layout
            .units
            .get(u)
            .ok_or_else(|| fail(FeedbackProblem::Missing(format!("the network has no unit {u}"))))?;
        for (k, (&neuron, &motoneuron)) in unit.pattern.iter().zip(&unit.motoneurons).enumerate() {
            let joint = world.get::<Actuates>(motoneuron).map(|a| a.0).ok_or_else(|| {
                fail(FeedbackProblem::Missing(format!(
                    "joint {k} of unit `{}` drives no robot joint",
                    unit.name
                )))
            })?;
            let index = world
                .get::<Joint>(joint)
                .map(|j| j.index)
                .ok_or_else(|| fail(FeedbackProblem::Missing("a joint is missing".into())))?;
            let sensor = match spec.signal {
                PhaseSignal::JointTorque => PhaseSensor::JointTorque(joint),
                PhaseSignal::GroundContact => {
                    let link = links[index + 1];
                    if world.get::<GroundContact>(link).is_none() {
                        world.entity_mut(link).insert(GroundContact::default());
                    }
                    PhaseSensor::GroundContact(link)
                }
            };
            if world.get::<PhaseInput>(neuron).is_none() {
                world.entity_mut(neuron).insert(PhaseInput(0.0));
            }
            let feedback = PhaseFeedback {
                name: spec.name.clone(),
                joint: (u, k),
                neuron,
                sensor,
                sigma: spec.sigma,
                time_constant: spec.time_constant,
                start: now + spec.start,
            };
            spawned.push(world.spawn((feedback, InNetwork(root))).id());
        }
    }
    Ok(spawned)
}

/// Filter every phase feedback's signal and write the summed inputs (module docs).
pub fn run_phase_feedback(
    clock: Res<SimClock>,
    mut feedbacks: Query<(&PhaseFeedback, &mut PhaseFeedbackState)>,
    joints: Query<&JointState>,
    contacts: Query<&GroundContact>,
    mut inputs: Query<&mut PhaseInput>,
    mut sums: Local<EntityHashMap<f64>>,
) {
    sums.clear();
    let (t, dt) = (clock.time(), clock.dt());
    for (feedback, mut state) in &mut feedbacks {
        let sum = sums.entry(feedback.neuron).or_insert(0.0);
        if t < feedback.start - 1e-9 * dt {
            continue;
        }
        let reading = match feedback.sensor {
            PhaseSensor::JointTorque(joint) => joints.get(joint).map_or(0.0, |j| j.torque),
            PhaseSensor::GroundContact(link) => contacts.get(link).map_or(0.0, |c| c.normal_force),
        };
        state.signal += (reading - state.signal) * low_pass_gain(dt, feedback.time_constant);
        state.input = feedback.sigma * state.signal;
        *sum += state.input;
    }
    for (&neuron, &input) in sums.iter() {
        if let Ok(mut current) = inputs.get_mut(neuron) {
            current.set_if_neq(PhaseInput(input));
        }
    }
}
