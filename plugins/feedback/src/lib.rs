#![doc = include_str!("../README.md")]
//!
//! # Schedule
//!
//! | set | after | systems |
//! |---|---|---|
//! | [`FeedbackSystems::Sense`] | in `SimSystems::Feedback`, after the physics | [`sense_bodies`], [`sense_contacts`] |
//! | [`FeedbackSystems::Control`] | [`FeedbackSystems::Sense`] | [`run_controllers`], [`run_phase_feedback`], [`fire_triggers`] |
//!
//! The transitions a controller spawns at the end of step `n` start at the
//! beginning of step `n + 1` (`CpgSystems::Transitions`), from the current value;
//! the [`PhaseInput`](serpens_cpg::PhaseInput)s a phase feedback writes
//! enter the RK4 step of step `n + 1`.
//!
//! Two kinds of feedback ([`serpens_model::feedback`]):
//! - a [`FeedbackController`] (PI law on the heading or the course to a
//!   point) moves a unit, joint or coupling parameter through smootherstep
//!   transitions ([`spawn_controller`]);
//! - a [`PhaseFeedback`] per joint adds the sensory term `σ·F̄·cos θ` to its
//!   PGL neuron's `θ̇`, from the joint's torque or its link's ground contact
//!   ([`spawn_phase_feedback`]);
//! - a [`Trigger`] starts transitions once, when the robot's head enters a
//!   region: the switch from a land gait to swimming at the shore
//!   ([`spawn_trigger`]).
//!
//! # Example: a sidewinder that holds its heading and feels its joints
//!
//! Feedback is declared on the [`NetworkBuilder`](serpens_model::network::NetworkBuilder)
//! like the rest of the network, and spawned for a robot with [`spawn_feedback`].
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use serpens_cpg::prelude::*;
//! use serpens_feedback::{FeedbackPlugin, FeedbackState, PhaseFeedbackState, spawn_feedback};
//! use serpens_model::body::BodySpec;
//! use serpens_model::feedback::{FeedbackSignal, FeedbackSpec, PhaseFeedbackSpec, PhaseSignal, PiLaw};
//! use serpens_model::network::{TransitionTarget, UnitParameter};
//! use serpens_model::prelude::*;
//! use serpens_physics::PhysicsPlugin;
//!
//! let spec = NetworkBuilder::new("snake")
//!     .unit(UnitBuilder::new("pitch", 3).amplitude(0.3).lag(1.0))
//!     .unit(UnitBuilder::new("yaw", 3).amplitude(0.6).lag(1.0))
//!     .rhythm_coupling("pitch", "yaw", 80.0, 0.8)
//!     .feedback(FeedbackSpec {
//!         name: "heading".into(),
//!         signal: FeedbackSignal::Heading { target: None },
//!         law: PiLaw { kp: -1.0, ki: -0.1, min: -0.2, max: 0.2, max_rate: 0.1 },
//!         output: TransitionTarget::Unit { unit: 1, parameter: UnitParameter::Offset },
//!         period: 1.0,
//!         start: 2.0,
//!     })
//!     .phase_feedback(PhaseFeedbackSpec {
//!         name: "torque".into(),
//!         signal: PhaseSignal::JointTorque,
//!         units: vec![1],
//!         sigma: 2.0,
//!         time_constant: 0.05,
//!         start: 1.0,
//!     })
//!     .build()
//!     .unwrap();
//! let (mut world, mut schedule, dt) = (World::new(), Schedule::default(), 1.0 / 240.0);
//! CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
//! PhysicsPlugin.add_to(&mut world, &mut schedule);
//! FeedbackPlugin.add_to(&mut world, &mut schedule);
//! let root = spawn_network(&mut world, &spec).unwrap();
//! // Pitch and yaw joints alternate along the body.
//! let body = BodySpec::alternating(&spec);
//! let robot = serpens_physics::spawn_robot(&mut world, root, &body);
//! let spawned = spawn_feedback(&mut world, root, &spec, robot).unwrap();
//! assert_eq!(spawned.len(), 1 + 3, "one controller, one phase feedback per yaw joint");
//! for _ in 0..(6.0 / dt) as usize {
//!     schedule.run(&mut world);
//! }
//! let state = world.query::<&FeedbackState>().single(&world).unwrap();
//! assert!(state.updates >= 2, "updated once a second after the sensors settled");
//! let inputs = world.query::<&PhaseFeedbackState>().iter(&world).filter(|s| s.input != 0.0).count();
//! assert_eq!(inputs, 3, "every yaw joint's neuron feels its torque");
//! ```

pub mod controller;
pub mod phase;
pub mod sensors;
pub mod trigger;

use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use serpens_core::{SimSystems, in_sim_schedule};

pub use controller::{
    FeedbackController, FeedbackError, FeedbackProblem, FeedbackState, run_controllers, spawn_controller,
};
pub use phase::{PhaseFeedback, PhaseFeedbackState, PhaseSensor, run_phase_feedback, spawn_phase_feedback};
pub use sensors::{BodySensors, GroundContact, sense_bodies, sense_contacts};
use serpens_model::network::NetworkSpec;
pub use trigger::{Trigger, fire_triggers, spawn_trigger};

/// The feedback sets, in this order inside `SimSystems::Feedback`.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FeedbackSystems {
    /// Sensors read the state the physics wrote back.
    Sense,
    /// Controllers update and spawn their transitions.
    Control,
}

/// The sensors and the controllers, after the physics (add it after
/// [`serpens_physics::PhysicsPlugin`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct FeedbackPlugin;

impl FeedbackPlugin {
    /// Add the systems to a plain `World` + `Schedule` that has the physics.
    pub fn add_to(&self, _world: &mut World, schedule: &mut Schedule) {
        schedule.configure_sets(
            (FeedbackSystems::Sense, FeedbackSystems::Control).chain().in_set(SimSystems::Feedback),
        );
        schedule.add_systems((
            (sense_bodies, sense_contacts).in_set(FeedbackSystems::Sense),
            (run_controllers, run_phase_feedback, fire_triggers.run_if(any_with_component::<Trigger>))
                .in_set(FeedbackSystems::Control),
        ));
    }
}

impl Plugin for FeedbackPlugin {
    fn build(&self, app: &mut App) {
        in_sim_schedule(app, "FeedbackPlugin", |world, schedule| self.add_to(world, schedule));
    }
}

/// Spawn every controller, phase feedback and trigger of `network` (its
/// [`NetworkSpec::feedback`], [`NetworkSpec::phase_feedback`] and
/// [`NetworkSpec::triggers`]) for the
/// network at `root`, spawned from it, reading the sensors of `robot`.
pub fn spawn_feedback(
    world: &mut World,
    root: Entity,
    network: &NetworkSpec,
    robot: Entity,
) -> Result<Vec<Entity>, FeedbackError> {
    let mut spawned = Vec::new();
    for controller in &network.feedback {
        spawned.push(spawn_controller(world, root, network, robot, controller)?);
    }
    for feedback in &network.phase_feedback {
        spawned.extend(spawn_phase_feedback(world, root, robot, feedback)?);
    }
    for trigger in &network.triggers {
        spawned.push(spawn_trigger(world, root, network, robot, trigger)?);
    }
    Ok(spawned)
}
