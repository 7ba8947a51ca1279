//! [`CpgPlugin`]: the clock, the kernel, the messages and the CPG's ordered
//! system sets, for a `bevy_app::App` or a plain `World` + `Schedule`.

use bevy_app::{App, Plugin};
use bevy_ecs::message::{MessageRegistry, message_update_system};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{InternedScheduleLabel, ScheduleLabel};

use crate::clock::SimClock;
use crate::fault::CpgFault;
use crate::integrate::{apply_startup_mask, integrate_cpg};
use crate::kernel::CpgKernel;
use crate::messages::{CpgFaulted, TransitionEnded, TransitionStarted, announce_fault};
use crate::transitions::{TransitionSchedules, advance_transitions, transitions_to_advance};

/// The CPG's system sets, run in this order every step.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CpgSystems {
    /// Parameter transitions at `t` ([`advance_transitions`]).
    Transitions,
    /// One RK4 step `t → t + dt` of every network; the clock advances
    /// ([`integrate_cpg`]).
    Integrate,
    /// Start-up mask: the joint commands `u = y·σ(κ(t − μ))`, `u̇` at `t + dt`
    /// ([`apply_startup_mask`]).
    Mask,
    /// The joint commands ([`MotorCommand`](crate::MotorCommand)) are final:
    /// actuators read them here. The physics plugin's joint motors run in
    /// this set; so do your own actuators in place of (or beside) rapier.
    Actuate,
}

/// The sets' names before they followed Bevy's `*Systems` naming.
#[deprecated(since = "0.2.0", note = "renamed `CpgSystems`")]
pub type CpgSet = CpgSystems;

#[allow(non_upper_case_globals)]
impl CpgSystems {
    /// `CpgSet::MotorTargets`, now [`CpgSystems::Actuate`].
    #[deprecated(since = "0.2.0", note = "renamed `CpgSystems::Actuate`")]
    pub const MotorTargets: Self = Self::Actuate;
}

/// The schedule every serpens plugin adds its systems to: one run of it is
/// one step of [`SimClock::dt`]. [`CpgPlugin`] inserts it; the physics,
/// feedback and telemetry plugins read it, so that
/// `CpgPlugin::new(dt).in_schedule(FixedUpdate)` (or
/// `SerpensPlugins::new(dt).in_schedule(FixedUpdate)`) moves all of them.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq)]
pub struct SimSchedule(pub InternedScheduleLabel);

/// The CPG: resources ([`SimClock`], [`CpgKernel`], [`CpgFault`],
/// [`TransitionSchedules`], [`SimSchedule`]), messages ([`CpgFaulted`],
/// [`TransitionStarted`], [`TransitionEnded`]) and the systems in
/// [`CpgSystems`]. It owns the step: `dt` and the schedule are set here
/// once, and every other serpens plugin takes them from here.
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
    /// Fixed step (s) of every schedule run.
    pub dt: f64,
    /// Where the systems run (default `Update`).
    pub schedule: InternedScheduleLabel,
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
        Self { dt, schedule: bevy_app::Update.intern() }
    }

    /// Run in `schedule` instead of `Update` (e.g. `FixedUpdate`, with
    /// `Time<Fixed>`'s timestep set to `dt`); the other serpens plugins follow.
    pub fn in_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }

    /// Add the CPG to a plain `World` + `Schedule`: the resources, the
    /// systems, and (as `bevy_app` does in its `First` schedule) the update
    /// of every registered message at the start of each run. Call
    /// `world.clear_trackers()` after each run, as `bevy_app` does.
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
        world.insert_resource(SimSchedule(self.schedule));
        self.install(world, schedule);
        schedule.add_systems(message_update_system.before(CpgSystems::Transitions));
    }

    /// What both forms share: resources, messages, ordered sets, systems.
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(SimClock::new(self.dt));
        world.init_resource::<CpgKernel>();
        world.init_resource::<CpgFault>();
        world.init_resource::<TransitionSchedules>();
        register_message::<CpgFaulted>(world);
        register_message::<TransitionStarted>(world);
        register_message::<TransitionEnded>(world);
        schedule.configure_sets(
            (CpgSystems::Transitions, CpgSystems::Integrate, CpgSystems::Mask, CpgSystems::Actuate).chain(),
        );
        schedule.add_systems((
            advance_transitions.run_if(transitions_to_advance).in_set(CpgSystems::Transitions),
            (integrate_cpg, announce_fault::<CpgFault>.run_if(resource_changed::<CpgFault>))
                .chain()
                .in_set(CpgSystems::Integrate),
            apply_startup_mask.in_set(CpgSystems::Mask),
        ));
    }
}

impl Plugin for CpgPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(SimSchedule(self.schedule));
        in_sim_schedule(app, "CpgPlugin", |world, schedule| self.install(world, schedule));
    }
}

/// Run `install` on the [`SimSchedule`] of `app` (creating the schedule if
/// needed): how every serpens plugin's `build` shares its plain `add_to`.
///
/// # Panics
/// If no [`CpgPlugin`] was added before `plugin`: it owns the step.
pub fn in_sim_schedule(app: &mut App, plugin: &str, install: impl FnOnce(&mut World, &mut Schedule)) {
    let Some(&SimSchedule(label)) = app.world().get_resource::<SimSchedule>() else {
        panic!(
            "{plugin} needs CpgPlugin added before it (it owns dt and the schedule); or add `SerpensPlugins`"
        )
    };
    app.edit_schedule(label, |_| {});
    app.world_mut().schedule_scope(label, install);
}

/// The step of the world's [`SimClock`], for the plugins that follow the CPG's.
///
/// # Panics
/// If there is no clock: `plugin` was added before [`CpgPlugin`].
pub fn sim_dt(world: &World, plugin: &str) -> f64 {
    match world.get_resource::<SimClock>() {
        Some(clock) => clock.dt(),
        None => panic!("{plugin} needs CpgPlugin added before it (it owns dt and the schedule)"),
    }
}

/// Register message `M` in `world` once, however its plugin is added (as
/// `App::add_message` does).
pub fn register_message<M: Message>(world: &mut World) {
    if !world.contains_resource::<Messages<M>>() {
        MessageRegistry::register_message::<M>(world);
    }
}
