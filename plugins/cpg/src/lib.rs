//! The triple-layered CPG as a `bevy_ecs` dataflow.
//!
//! Every RGL interneuron, PGL interneuron and MNL motoneuron is an entity
//! ([`components`]); couplings are components naming their source entity
//! with a weight and a phase bias; a motoneuron names the PGL neuron that
//! drives it. The equations live in [`serpens_model`]; this crate owns the
//! entities, the schedule and the dense index that makes the per-entity
//! model as fast as a flat loop ([`integrate`]).
//!
//! # Schedule
//!
//! One schedule run is one fixed step of [`SimClock::dt`]. The plugin's
//! systems run in these sets, in this order:
//!
//! | set | system | does |
//! |---|---|---|
//! | [`CpgSet::Transitions`] | [`advance_transitions`] | starts, applies and retires [`ParameterTransition`]s at `t` |
//! | [`CpgSet::Integrate`] | [`integrate_cpg`] | one RK4 step `t → t + dt` of every network; advances the clock |
//! | [`CpgSet::Mask`] | [`apply_startup_mask`] | writes [`MotorCommand`] `u = y·σ(κ(t − μ))` and `u̇` |
//! | [`CpgSet::MotorTargets`] | (the physics plugin's) | hands `u`, `u̇` to the joint motors |
//!
//! # Use from plain `bevy_ecs`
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
//! schedule.run(&mut world);
//! // As bevy_app does after each update: removal messages (of retired
//! // transitions, despawned entities) do not pile up.
//! world.clear_trackers();
//! assert!(world.resource::<CpgFault>().0.is_none());
//! assert_eq!(world.resource::<SimClock>().steps(), 1);
//! ```
//!
//! With the `bevy_app` feature, [`CpgPlugin`] is also a `bevy_app::Plugin`.

pub mod clock;
pub mod components;
pub mod integrate;
pub mod snapshot;
pub mod spawn;
pub mod transitions;

use bevy_ecs::prelude::*;
#[cfg(feature = "bevy_app")]
use bevy_ecs::schedule::{InternedScheduleLabel, ScheduleLabel};

pub use clock::{Sampler, SimClock};
pub use components::*;
pub use integrate::{CpgError, CpgErrorKind, CpgFault, CpgKernel, apply_startup_mask, integrate_cpg};
pub use snapshot::{NetworkSnapshot, UnitSnapshot};
pub use spawn::{SpawnNetwork, despawn_network, spawn_network};
pub use transitions::{
    NeuronParameter, ParameterTransition, TransitionSchedules, TransitionState, advance_transitions,
    read_parameter,
};

/// The CPG's system sets, run in this order every step.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CpgSet {
    /// Parameter transitions at `t`.
    Transitions,
    /// One RK4 step of every network; the clock advances to `t + dt`.
    Integrate,
    /// Start-up mask: joint commands at `t + dt`.
    Mask,
    /// Joint motors take the commands (systems of the physics plugin).
    MotorTargets,
}

/// Adds the CPG's resources and systems to a world and schedule.
#[derive(Clone, Debug)]
pub struct CpgPlugin {
    /// Fixed step (s) of every schedule run.
    pub dt: f64,
    #[cfg(feature = "bevy_app")]
    schedule: InternedScheduleLabel,
}

impl CpgPlugin {
    /// A plugin stepping `dt` seconds per schedule run.
    pub fn new(dt: f64) -> Self {
        Self {
            dt,
            #[cfg(feature = "bevy_app")]
            schedule: bevy_app::Update.intern(),
        }
    }

    /// Run in `schedule` instead of `Update` (e.g. `FixedUpdate` with a fixed
    /// timestep of `dt`).
    #[cfg(feature = "bevy_app")]
    pub fn in_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }

    /// Insert the resources ([`SimClock`], [`CpgKernel`], [`CpgFault`]).
    pub fn init_resources(&self, world: &mut World) {
        world.insert_resource(SimClock::new(self.dt));
        world.init_resource::<CpgKernel>();
        world.init_resource::<CpgFault>();
        world.init_resource::<TransitionSchedules>();
    }

    /// Order the sets and add the systems.
    pub fn add_systems(&self, schedule: &mut Schedule) {
        schedule.configure_sets(
            (CpgSet::Transitions, CpgSet::Integrate, CpgSet::Mask, CpgSet::MotorTargets).chain(),
        );
        schedule.add_systems((
            advance_transitions.in_set(CpgSet::Transitions),
            integrate_cpg.in_set(CpgSet::Integrate),
            apply_startup_mask.in_set(CpgSet::Mask),
        ));
    }

    /// Both: the way to use the CPG from a plain `World` + `Schedule`.
    pub fn add_to(&self, world: &mut World, schedule: &mut Schedule) {
        self.init_resources(world);
        self.add_systems(schedule);
    }
}

#[cfg(feature = "bevy_app")]
impl bevy_app::Plugin for CpgPlugin {
    fn build(&self, app: &mut bevy_app::App) {
        self.init_resources(app.world_mut());
        app.configure_sets(
            self.schedule,
            (CpgSet::Transitions, CpgSet::Integrate, CpgSet::Mask, CpgSet::MotorTargets).chain(),
        );
        app.add_systems(
            self.schedule,
            (
                advance_transitions.in_set(CpgSet::Transitions),
                integrate_cpg.in_set(CpgSet::Integrate),
                apply_startup_mask.in_set(CpgSet::Mask),
            ),
        );
    }
}

/// Everything needed to spawn and run networks.
pub mod prelude {
    pub use crate::components::*;
    pub use crate::{
        CpgError, CpgErrorKind, CpgFault, CpgKernel, CpgPlugin, CpgSet, NetworkSnapshot, NeuronParameter,
        ParameterTransition, Sampler, SimClock, SpawnNetwork, despawn_network, spawn_network,
    };
}
