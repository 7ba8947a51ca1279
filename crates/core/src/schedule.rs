//! The step: [`SimSchedulePlugin`] inserts the [`SimClock`], the
//! [`SimSchedule`] label and [`Halted`], and orders the [`SimSystems`] every
//! serpens plugin puts its systems in.

use bevy_app::{App, Plugin};
use bevy_ecs::message::{MessageRegistry, message_update_system};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{InternedScheduleLabel, ScheduleLabel};

use crate::clock::SimClock;
use crate::fault::{Halted, running};

/// The sets of one step, run in this order. Every serpens plugin puts its
/// own sets inside one of them; an app's systems go where they belong (an
/// actuator of its own in [`SimSystems::Actuate`], a sensor in
/// [`SimSystems::Feedback`]).
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SimSystems {
    /// Before anything reads: message buffers swap (on a plain `World`),
    /// telemetry takes the start's sample.
    First,
    /// Parameter changes at `t` (the CPG's transitions).
    Transitions,
    /// The controller's step `t → t + dt` (the CPG's RK4 step).
    Integrate,
    /// The clock advances to `t + dt` ([`advance_clock`]; not once halted).
    Advance,
    /// The controller's joint commands at `t + dt` (the CPG's start-up
    /// mask): every [`MotorCommand`](crate::MotorCommand) is final after it.
    Command,
    /// Actuators read the commands (the physics plugin's joint motors, or yours).
    Actuate,
    /// The body's step: forces, the physics step, the state read back, metrics.
    Physics,
    /// Sensors, and the rules that act on them in the next step (feedback).
    Feedback,
    /// The step's state recorded (telemetry).
    Record,
}

/// The schedule every serpens plugin adds its systems to: one run of it is
/// one step of [`SimClock::dt`]. [`SimSchedulePlugin`] inserts it; the other
/// plugins read it, so that moving the step (`in_schedule(FixedUpdate)`)
/// moves all of them.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq)]
pub struct SimSchedule(pub InternedScheduleLabel);

/// The step: [`SimClock`] (`dt`), [`SimSchedule`], [`Halted`], the
/// [`SimSystems`] order and [`advance_clock`]. `serpens_cpg`'s `CpgPlugin`
/// adds it with its own `dt`; add it yourself to run the physics (or any
/// plugin) under another controller.
///
/// ```
/// use bevy_app::{App, FixedUpdate};
/// use serpens_core::prelude::*;
///
/// let mut app = App::new();
/// app.add_plugins(SimSchedulePlugin::new(0.01).in_schedule(FixedUpdate));
/// for _ in 0..50 {
///     app.world_mut().run_schedule(FixedUpdate);
/// }
/// assert_eq!(app.world().resource::<SimClock>().steps(), 50);
/// ```
#[derive(Clone, Debug)]
pub struct SimSchedulePlugin {
    /// Fixed step (s) of every schedule run.
    pub dt: f64,
    /// Where the systems run (default `Update`).
    pub schedule: InternedScheduleLabel,
}

impl SimSchedulePlugin {
    /// A step of `dt` seconds per schedule run, in `Update`.
    pub fn new(dt: f64) -> Self {
        Self { dt, schedule: bevy_app::Update.intern() }
    }

    /// Run in `schedule` instead of `Update` (e.g. `FixedUpdate`, with
    /// `Time<Fixed>`'s timestep set to `dt`).
    pub fn in_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }

    /// Add the step to a plain `World` + `Schedule`, with (as `bevy_app`
    /// does in its `First` schedule) the update of every registered message
    /// at the start of each run. Call `world.clear_trackers()` after each
    /// run, as `bevy_app` does.
    pub fn add_to(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(SimSchedule(self.schedule));
        self.install(world, schedule);
        schedule.add_systems(message_update_system.in_set(SimSystems::First));
    }

    /// What both forms share.
    fn install(&self, world: &mut World, schedule: &mut Schedule) {
        world.insert_resource(SimClock::new(self.dt));
        world.init_resource::<Halted>();
        schedule.configure_sets(
            (
                SimSystems::First,
                SimSystems::Transitions,
                SimSystems::Integrate,
                SimSystems::Advance,
                SimSystems::Command,
                SimSystems::Actuate,
                SimSystems::Physics,
                SimSystems::Feedback,
                SimSystems::Record,
            )
                .chain(),
        );
        schedule.add_systems(advance_clock.run_if(running).in_set(SimSystems::Advance));
    }
}

impl Plugin for SimSchedulePlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(SimSchedule(self.schedule));
        in_sim_schedule(app, "SimSchedulePlugin", |world, schedule| self.install(world, schedule));
    }
}

/// The clock moves to `t + dt`.
pub fn advance_clock(mut clock: ResMut<SimClock>) {
    clock.advance();
}

/// Run `install` on the [`SimSchedule`] of `app` (creating the schedule if
/// needed): how every serpens plugin's `build` shares its plain `add_to`.
///
/// # Panics
/// If no [`SimSchedulePlugin`] (which `CpgPlugin` adds) was added before
/// `plugin`: it owns the step.
pub fn in_sim_schedule(app: &mut App, plugin: &str, install: impl FnOnce(&mut World, &mut Schedule)) {
    let Some(&SimSchedule(label)) = app.world().get_resource::<SimSchedule>() else {
        panic!("{plugin} {NEEDS_THE_STEP}")
    };
    app.edit_schedule(label, |_| {});
    app.world_mut().schedule_scope(label, install);
}

/// What a plugin added before the step is told.
const NEEDS_THE_STEP: &str = "needs the step added before it: CpgPlugin (or SimSchedulePlugin, \
                              to run without the CPG) owns dt and the schedule; or add `SerpensPlugins`";

/// The step of the world's [`SimClock`], for the plugins that follow it.
///
/// # Panics
/// If there is no clock: `plugin` was added before [`SimSchedulePlugin`].
pub fn sim_dt(world: &World, plugin: &str) -> f64 {
    match world.get_resource::<SimClock>() {
        Some(clock) => clock.dt(),
        None => panic!("{plugin} {NEEDS_THE_STEP}"),
    }
}

/// Register message `M` in `world` once, however its plugin is added (as
/// `App::add_message` does).
pub fn register_message<M: Message>(world: &mut World) {
    if !world.contains_resource::<Messages<M>>() {
        MessageRegistry::register_message::<M>(world);
    }
}
