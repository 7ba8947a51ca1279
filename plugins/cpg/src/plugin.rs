//! [`CpgPlugin`]: the kernel, the messages and the CPG's ordered system
//! sets inside the step's [`SimSystems`], for a `bevy_app::App` or a plain
//! `World` + `Schedule`. It adds the step itself
//! ([`SimSchedulePlugin`]) with its `dt` when the app has none yet.

use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleLabel;
use serpens_core::{
    SimClock, SimSchedulePlugin, SimSystems, announce_fault, in_sim_schedule, register_message, running,
};

use crate::fault::{CpgFault, CpgFaulted};
use crate::integrate::{apply_startup_mask, integrate_cpg, publish_gait_frequency};
use crate::kernel::CpgKernel;
use crate::transitions::{
    TransitionEnded, TransitionSchedules, TransitionStarted, advance_transitions, transitions_to_advance,
};

/// The CPG's system sets, each inside one of the step's [`SimSystems`].
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CpgSystems {
    /// Parameter transitions at `t` ([`advance_transitions`]), in
    /// `SimSystems::Transitions`.
    Transitions,
    /// One RK4 step `t → t + dt` of every network ([`integrate_cpg`]), in
    /// `SimSystems::Integrate`; the clock advances after it.
    Integrate,
    /// Start-up mask: the joint commands `u = y·σ(κ(t − μ))`, `u̇` at `t + dt`
    /// ([`apply_startup_mask`]), and each network's gait frequency, in
    /// `SimSystems::Command`. Actuators read the commands in
    /// `SimSystems::Actuate`.
    Mask,
}

/// The CPG: resources ([`CpgKernel`], [`CpgFault`],
/// [`TransitionSchedules`]), messages ([`CpgFaulted`],
/// [`TransitionStarted`], [`TransitionEnded`]) and the systems in
/// [`CpgSystems`]. It sets the step: unless the app already has one, it adds
/// [`SimSchedulePlugin`] with its `dt` and schedule, which every other
/// serpens plugin takes.
///
/// As a `bevy_app::Plugin` (add it before the other serpens plugins, or use
/// the `SerpensPlugins` group of the `serpens` crate):
///
/// ```
/// use bevy_app::{App, FixedUpdate};
/// use serpens_cpg::prelude::*;
///
/// let mut app = App::new();
/// app.add_plugins(CpgPlugin::new(1.0 / 240.0).in_schedule(FixedUpdate));
/// let root = spawn_network(app.world_mut(), &serpens_model::network::figure8()).unwrap();
/// for _ in 0..240 {
///     app.world_mut().run_schedule(FixedUpdate);
/// }
/// assert_eq!(app.world().resource::<SimClock>().steps(), 240);
/// assert!(app.world().get::<NetworkLayout>(root).is_some());
/// ```
///
/// On a plain `World` + `Schedule`: [`CpgPlugin::add_to`].
#[derive(Clone, Debug)]
pub struct CpgPlugin {
    /// The step it runs in (and adds, unless the app has one): `dt` and the
    /// schedule (default `Update`).
    pub step: SimSchedulePlugin,
}

impl Default for CpgPlugin {
    /// 240 steps per second in `Update`, the scenes' default.
    fn default() -> Self {
        Self::new(1.0 / 240.0)
    }
}

impl CpgPlugin {
    /// A plugin stepping `dt` seconds per schedule run, in `Update`.
    pub fn new(dt: f64) -> Self {
        Self { step: SimSchedulePlugin::new(dt) }
    }

    /// Run in `schedule` instead of `Update` (e.g. `FixedUpdate`, with
    /// `Time<Fixed>`'s timestep set to `dt`); the other serpens plugins follow.
    pub fn in_schedule(self, schedule: impl ScheduleLabel) -> Self {
        Self { step: self.step.in_schedule(schedule) }
    }

    /// Add the CPG (and the step, unless the world has a [`SimClock`]) to a
    /// plain `World` + `Schedule`. Call `world.clear_trackers()` after each
    /// run, as `bevy_app` does.
    ///
    /// ```
    /// use bevy_ecs::prelude::*;
    /// use serpens_cpg::prelude::*;
    ///
    /// let (mut world, mut schedule) = (World::new(), Schedule::default());
    /// CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
    /// spawn_network(&mut world, &serpens_model::network::figure8()).unwrap();
    /// schedule.run(&mut world);
    /// world.clear_trackers();
    /// assert_eq!(world.resource::<SimClock>().steps(), 1);
    /// ```
    pub fn add_to(&self, world: &mut World, schedule: &mut Schedule) {
        if !world.contains_resource::<SimClock>() {
            self.step.add_to(world, schedule);
        }
        self.install(world, schedule);
    }

    /// What both forms share: resources, messages, ordered sets, systems.
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.init_resource::<CpgKernel>();
        world.init_resource::<CpgFault>();
        world.init_resource::<TransitionSchedules>();
        register_message::<CpgFaulted>(world);
        register_message::<TransitionStarted>(world);
        register_message::<TransitionEnded>(world);
        schedule.configure_sets((
            CpgSystems::Transitions.in_set(SimSystems::Transitions),
            CpgSystems::Integrate.in_set(SimSystems::Integrate),
            CpgSystems::Mask.in_set(SimSystems::Command),
        ));
        schedule.add_systems((
            advance_transitions.run_if(transitions_to_advance).in_set(CpgSystems::Transitions),
            (integrate_cpg.run_if(running), announce_fault::<CpgFault>.run_if(resource_changed::<CpgFault>))
                .chain()
                .in_set(CpgSystems::Integrate),
            (apply_startup_mask, publish_gait_frequency).in_set(CpgSystems::Mask),
        ));
    }
}

impl Plugin for CpgPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<SimSchedulePlugin>() {
            app.add_plugins(self.step.clone());
        }
        in_sim_schedule(app, "CpgPlugin", |world, schedule| self.install(world, schedule));
    }
}
