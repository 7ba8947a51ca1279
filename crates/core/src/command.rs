//! What a controller hands to the actuators: a [`MotorCommand`] per joint,
//! found through the [`CommandLayout`] of the controller's root entity, and
//! its [`GaitFrequency`] for per-cycle metrics. The CPG writes them; the
//! physics reads them, and so can any actuator or any other controller.

use bevy_ecs::prelude::*;

/// A joint's command: position target `u` and its rate `u̇`, for a joint
/// motor (target and velocity feed-forward). Final after
/// [`SimSystems::Command`](crate::SimSystems::Command): read it in
/// [`SimSystems::Actuate`](crate::SimSystems::Actuate).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorCommand {
    /// `u` (rad).
    pub position: f64,
    /// `u̇` (rad/s).
    pub velocity: f64,
}

/// On a controller's root entity: for each functional unit (by name, in
/// order) the entities whose [`MotorCommand`] commands its joints, head to
/// tail. A body's joint `k` of unit `u` is driven by `units[u].1[k]`.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct CommandLayout {
    /// `(unit name, command entities)` per unit.
    pub units: Vec<(String, Vec<Entity>)>,
}

impl CommandLayout {
    /// The entity commanding joint `k` of the unit at `unit` (its index).
    pub fn source(&self, unit: usize, k: usize) -> Option<Entity> {
        self.units.get(unit)?.1.get(k).copied()
    }

    /// The entity commanding joint `k` of the unit named `unit`.
    pub fn source_named(&self, unit: &str, k: usize) -> Option<Entity> {
        self.units.iter().find(|(name, _)| name == unit)?.1.get(k).copied()
    }
}

/// On a controller's root entity: the frequency of its rhythm (Hz), kept
/// current by the controller; metrics per cycle divide by it.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct GaitFrequency(pub f64);
