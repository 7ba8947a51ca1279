//! Faults: a plugin that cannot go on holds its error in a [`Fault`]
//! resource; [`announce_fault`] writes its message once and marks the
//! simulation [`Halted`], which stops every plugin's step (the CPG's
//! integration, the clock, the physics step) until the error is cleared.

use bevy_ecs::prelude::*;

/// A resource that holds the error that stopped a plugin, announced once by
/// [`announce_fault`] as its message.
pub trait Fault: Resource {
    /// The message that announces it.
    type Message: Message;
    /// The message for the error held now, if any.
    fn announcement(&self) -> Option<Self::Message>;
}

/// The faults that stopped the simulation, by the name of the resource that
/// holds each; empty while it runs.
#[derive(Resource, Clone, Debug, Default, PartialEq, Eq)]
pub struct Halted {
    by: Vec<&'static str>,
}

impl Halted {
    /// Whether a fault stopped the simulation.
    pub fn is_halted(&self) -> bool {
        !self.by.is_empty()
    }

    /// The fault resources that hold an error (type names).
    pub fn by(&self) -> &[&'static str] {
        &self.by
    }

    fn set(&mut self, fault: &'static str, holds_error: bool) {
        let held = self.by.iter().position(|f| *f == fault);
        match (held, holds_error) {
            (None, true) => self.by.push(fault),
            (Some(i), false) => {
                self.by.remove(i);
            }
            _ => {}
        }
    }
}

/// Run condition: no fault stopped the simulation.
pub fn running(halted: Res<Halted>) -> bool {
    !halted.is_halted()
}

/// Write `F`'s message once, in the step its error is set (again after it
/// was cleared and set anew), and keep [`Halted`] in step with it. Run it
/// right after the systems that set `F` (with
/// `.run_if(resource_changed::<F>)`).
pub fn announce_fault<F: Fault>(
    fault: Res<F>,
    mut halted: ResMut<Halted>,
    mut announced: Local<bool>,
    mut messages: MessageWriter<F::Message>,
) {
    if !fault.is_changed() {
        return;
    }
    let announcement = fault.announcement();
    halted.set(std::any::type_name::<F>(), announcement.is_some());
    match announcement {
        Some(message) if !*announced => {
            messages.write(message);
            *announced = true;
        }
        Some(_) => {}
        None => *announced = false,
    }
}
