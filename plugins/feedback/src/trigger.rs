//! Triggers: transitions started when a robot's head enters a region (the
//! amphibious switch: a gait for land, another for the water, changed where
//! the water begins). Each [`MediumTrigger`] of a network is an entity of its
//! network ([`spawn_trigger`]); [`fire_triggers`] checks, after every step,
//! whether the head link's centre is in the region, and the first time it is
//! starts each of the trigger's transitions, `start` seconds later, as a
//! [`ChangeParameter`] would: from the parameter's value then.

use bevy_ecs::prelude::*;
use serpens_cpg::control::{ChangeParameter, Start};
use serpens_cpg::prelude::*;
use serpens_model::feedback::MediumTrigger;
use serpens_physics::{LinkPose, RobotLinks};

use crate::controller::{FeedbackError, FeedbackProblem};

/// A trigger of a network: its description, its robot, when it fired.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct Trigger {
    /// Region and transitions.
    pub spec: MediumTrigger,
    /// The robot whose head it watches.
    pub robot: Entity,
    /// When the head entered the region (s); `None` until then.
    pub fired_at: Option<f64>,
}

/// Spawn `spec` for the network at `root` (every transition checked against
/// it) watching `robot`'s head.
pub fn spawn_trigger(
    world: &mut World,
    root: Entity,
    network: &serpens_model::network::NetworkSpec,
    robot: Entity,
    spec: &MediumTrigger,
) -> Result<Entity, FeedbackError> {
    let fail = |problem| FeedbackError { what: "trigger", name: spec.name.clone(), problem };
    if world.get::<RobotLinks>(robot).is_none() {
        return Err(fail(FeedbackProblem::NoRobot));
    }
    for (parameter, transition) in &spec.changes {
        network.resolve(parameter).map_err(|message| fail(FeedbackProblem::Missing(message)))?;
        if !(transition.duration > 0.0 && transition.start >= 0.0) {
            return Err(fail(FeedbackProblem::Invalid(
                "a transition needs a duration > 0 s and a start ≥ 0 s".into(),
            )));
        }
    }
    Ok(world.spawn((Trigger { spec: spec.clone(), robot, fired_at: None }, InNetwork(root))).id())
}

/// Fire every trigger whose robot's head is now in its region (once each).
pub fn fire_triggers(world: &mut World, query: &mut QueryState<(Entity, &Trigger, &InNetwork)>) {
    let head = |world: &World, robot: Entity| {
        let link = world.get::<RobotLinks>(robot)?.head()?;
        world.get::<LinkPose>(link).map(|p| p.translation)
    };
    let due: Vec<(Entity, MediumTrigger, Entity)> = query
        .iter(world)
        .filter(|(_, t, _)| {
            t.fired_at.is_none() && head(world, t.robot).is_some_and(|p| t.spec.region.contains(p))
        })
        .map(|(e, t, n)| (e, t.spec.clone(), n.0))
        .collect();
    let now = world.get_resource::<SimClock>().map_or(0.0, SimClock::time);
    for (entity, spec, root) in due {
        for (parameter, transition) in &spec.changes {
            let change = ChangeParameter::new(parameter.clone(), transition.to, transition.duration)
                .shape(transition.shape)
                .start(Start::In(transition.start));
            // Checked against the network when the trigger was spawned.
            let _ = change.apply_to(world, root);
        }
        if let Some(mut trigger) = world.get_mut::<Trigger>(entity) {
            trigger.fired_at = Some(now);
        }
    }
}
