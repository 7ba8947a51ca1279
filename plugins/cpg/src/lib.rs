#![doc = include_str!("../README.md")]
//!
//! # Example
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use serpens_cpg::prelude::*;
//! use serpens_model::prelude::*;
//!
//! let spec = NetworkBuilder::new("snake")
//!     .unit(UnitBuilder::new("pitch", 6).amplitude(0.3).lag(1.0))
//!     .unit(UnitBuilder::new("yaw", 6).amplitude(0.6).lag(1.0))
//!     .rhythm_coupling("pitch", "yaw", 80.0, 0.8)
//!     .build()
//!     .unwrap();
//! let mut world = World::new();
//! let mut schedule = Schedule::default();
//! CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
//! let snake = spawn_network(&mut world, &spec).unwrap();
//! for _ in 0..240 {
//!     schedule.run(&mut world);
//!     // As bevy_app does after each update: removal messages (of retired
//!     // transitions, despawned entities) do not pile up.
//!     world.clear_trackers();
//! }
//! let layout = world.get::<NetworkLayout>(snake).unwrap();
//! let yaw3 = world.get::<MotorCommand>(layout.motoneuron("yaw", 3).unwrap()).unwrap();
//! assert!(yaw3.position.abs() < 0.6);
//! assert!(world.resource::<CpgFault>().0.is_none());
//! ```

pub mod components;
pub mod control;
pub mod fault;
pub mod integrate;
pub mod kernel;
pub mod plugin;
pub mod snapshot;
pub mod spawn;
pub mod transitions;

pub use components::*;
pub use control::{ChangeEveryUnit, ChangeParameter, ControlError, SpawnedFrom, Start};
pub use fault::{CpgError, CpgErrorKind, CpgFault, CpgFaulted};
pub use integrate::{apply_startup_mask, integrate_cpg, publish_gait_frequency};
pub use kernel::CpgKernel;
pub use plugin::{CpgPlugin, CpgSystems};
/// The step the CPG runs in, from `serpens_core`.
pub use serpens_core::{Sampler, SimClock, SimSchedule, SimSystems};
pub use snapshot::{NetworkSnapshot, UnitSnapshot};
pub use spawn::{SpawnNetwork, SpawnNetworkExt, despawn_network, spawn_network, spawn_network_at};
pub use transitions::{
    NeuronParameter, ParameterTransition, TransitionEnded, TransitionSchedules, TransitionStarted,
    TransitionState, advance_transitions, read_parameter, transitions_to_advance,
};

/// Everything needed to spawn, run and change networks.
pub mod prelude {
    pub use crate::components::*;
    pub use crate::{
        ChangeEveryUnit, ChangeParameter, CpgError, CpgErrorKind, CpgFault, CpgFaulted, CpgKernel, CpgPlugin,
        CpgSystems, NetworkSnapshot, NeuronParameter, ParameterTransition, Sampler, SimClock, SimSchedule,
        SimSystems, SpawnNetwork, SpawnNetworkExt, Start, TransitionEnded, TransitionStarted,
        despawn_network, spawn_network,
    };
}
