//! Messages the CPG writes: a fault that stopped it, and every
//! [`ParameterTransition`](crate::ParameterTransition) that starts moving
//! its parameter or is over. Read them with a `MessageReader` in any
//! system after [`CpgSystems::Transitions`](crate::CpgSystems) (or in the
//! next step).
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

use bevy_ecs::prelude::*;

use crate::fault::{CpgError, CpgFault};
use crate::transitions::NeuronParameter;

/// The CPG stopped: it no longer integrates and its clock stands still.
/// Written once, in the step that failed; [`CpgFault`] keeps the error.
#[derive(Message, Clone, Debug, PartialEq)]
pub struct CpgFaulted(pub CpgError);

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

/// A resource that holds the error that stopped a plugin, announced once by
/// [`announce_fault`] as its message.
pub trait Fault: Resource {
    /// The message that announces it.
    type Message: Message;
    /// The message for the error held now, if any.
    fn announcement(&self) -> Option<Self::Message>;
}

impl Fault for CpgFault {
    type Message = CpgFaulted;
    fn announcement(&self) -> Option<CpgFaulted> {
        self.0.clone().map(CpgFaulted)
    }
}

/// Write `F`'s message once, in the step its error is set (again after it
/// was cleared and set anew).
pub fn announce_fault<F: Fault>(
    fault: Res<F>,
    mut announced: Local<bool>,
    mut messages: MessageWriter<F::Message>,
) {
    if !fault.is_changed() {
        return;
    }
    match fault.announcement() {
        Some(message) if !*announced => {
            messages.write(message);
            *announced = true;
        }
        Some(_) => {}
        None => *announced = false,
    }
}
