//! Joints by their unit's name and their index in it.
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use serpens_physics::JointLookup;
//!
//! /// Print `yaw[3]`'s command and angle every step.
//! fn watch(lookup: JointLookup, networks: Query<Entity, With<serpens_core::CommandLayout>>) {
//!     for network in &networks {
//!         if let (Some(command), Some(state)) = (lookup.command(network, "yaw", 3), lookup.state(network, "yaw", 3)) {
//!             println!("u = {:.3} rad, q = {:.3} rad", command.position, state.angle);
//!         }
//!     }
//! }
//! # let mut schedule = Schedule::default();
//! # schedule.add_systems(watch);
//! ```

use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use serpens_core::{CommandLayout, MotorCommand};

use crate::components::{Actuates, JointState};

/// Look up a joint of a network's robot by unit name and index, from a system.
#[derive(SystemParam)]
pub struct JointLookup<'w, 's> {
    layouts: Query<'w, 's, &'static CommandLayout>,
    actuates: Query<'w, 's, &'static Actuates>,
    commands: Query<'w, 's, &'static MotorCommand>,
    states: Query<'w, 's, &'static JointState>,
}

impl JointLookup<'_, '_> {
    /// The entity commanding joint `k` of unit `unit` of the controller (the
    /// CPG network) at `network`: the CPG's motoneuron.
    pub fn motoneuron(&self, network: Entity, unit: &str, k: usize) -> Option<Entity> {
        self.layouts.get(network).ok()?.source_named(unit, k)
    }

    /// The joint entity it actuates (with physics).
    pub fn joint(&self, network: Entity, unit: &str, k: usize) -> Option<Entity> {
        Some(self.actuates.get(self.motoneuron(network, unit, k)?).ok()?.0)
    }

    /// Its command `u`, `u̇` (final after `SimSystems::Command`).
    pub fn command(&self, network: Entity, unit: &str, k: usize) -> Option<MotorCommand> {
        self.commands.get(self.motoneuron(network, unit, k)?).ok().copied()
    }

    /// Its measured state (after `PhysicsSystems::Writeback`).
    pub fn state(&self, network: Entity, unit: &str, k: usize) -> Option<JointState> {
        self.states.get(self.joint(network, unit, k)?).ok().copied()
    }
}

/// The joint entity of joint `k` of unit `unit` of the network at
/// `network`, on a `World`.
pub fn joint_of(world: &World, network: Entity, unit: &str, k: usize) -> Option<Entity> {
    let motoneuron = world.get::<CommandLayout>(network)?.source_named(unit, k)?;
    Some(world.get::<Actuates>(motoneuron)?.0)
}
