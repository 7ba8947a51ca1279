//! [`SerpensPlugins`]: every serpens plugin as one Bevy plugin group.

use bevy_app::{App, AppExit, Last, Plugin, PluginGroup, PluginGroupBuilder};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleLabel;
use serpens_cpg::{CpgFaulted, CpgPlugin};

/// The serpens plugins, in their order: [`CpgPlugin`] (which owns `dt` and
/// the schedule), then with the `physics` feature `PhysicsPlugin` and
/// `FeedbackPlugin`, with `telemetry` `TelemetryPlugin` (default: a live
/// viewer), and [`ExitOnFaultPlugin`].
///
/// ```
/// use bevy_app::{App, FixedUpdate, PluginGroup};
/// use serpens::prelude::*;
///
/// let scene = serpens::scene::presets::find("sidewinding").unwrap().scene().unwrap();
/// let mut app = App::new();
/// app.add_plugins(
///     SerpensPlugins::for_scene(&scene)
///         .in_schedule(FixedUpdate)
///         .build()
///         .disable::<serpens::telemetry::TelemetryPlugin>(),
/// );
/// let spawned = spawn_scene(app.world_mut(), &scene).unwrap();
/// for _ in 0..240 {
///     app.world_mut().run_schedule(FixedUpdate);
/// }
/// let robot = spawned.robots[0].robot.unwrap();
/// assert!(app.world().get::<RobotMetrics>(robot).unwrap().com[2] > 0.0);
/// ```
#[derive(Clone, Debug, Default)]
pub struct SerpensPlugins {
    /// The CPG plugin: the step `dt` and the schedule every plugin follows
    /// (default 240 steps per second in `Update`).
    pub cpg: CpgPlugin,
}

impl SerpensPlugins {
    /// Every plugin stepping `dt` seconds per run of `Update`.
    pub fn new(dt: f64) -> Self {
        Self { cpg: CpgPlugin::new(dt) }
    }

    /// Stepping the scene's `dt`.
    #[cfg(feature = "scene")]
    pub fn for_scene(scene: &serpens_scene::Scene) -> Self {
        Self::new(scene.simulation().dt)
    }

    /// Every plugin in `schedule` (e.g. `FixedUpdate`, with `Time<Fixed>`'s
    /// timestep set to `dt`).
    pub fn in_schedule(self, schedule: impl ScheduleLabel) -> Self {
        Self { cpg: self.cpg.in_schedule(schedule) }
    }
}

impl PluginGroup for SerpensPlugins {
    fn build(self) -> PluginGroupBuilder {
        let group = PluginGroupBuilder::start::<Self>().add(self.cpg);
        #[cfg(feature = "physics")]
        let group = group.add(serpens_physics::PhysicsPlugin).add(serpens_feedback::FeedbackPlugin);
        #[cfg(feature = "telemetry")]
        let group = group.add(serpens_telemetry::TelemetryPlugin::default());
        group.add(ExitOnFaultPlugin)
    }
}

/// Ends the app with an error ([`AppExit`] code 1) when the CPG or the
/// physics stops, so that `App::run` does not carry on silently; the
/// fault's message is logged (`log::error!`, which Bevy's `LogPlugin`
/// prints). It also says, once, when the simulation has not stepped in
/// [`NEVER_STEPPED_AFTER`] app updates — the schedule it runs in never runs
/// (e.g. `FixedUpdate` without bevy_time's `TimePlugin`): [`NeverStepped`],
/// and a `log::warn!`.
#[derive(Clone, Copy, Debug, Default)]
pub struct ExitOnFaultPlugin;

/// App updates without a simulation step after which [`ExitOnFaultPlugin`]
/// says that the simulation's schedule does not run.
pub const NEVER_STEPPED_AFTER: u32 = 100;

/// The simulation has not stepped in this many app updates: its schedule
/// (`CpgPlugin::in_schedule`) never runs.
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct NeverStepped(pub u32);

impl Plugin for ExitOnFaultPlugin {
    fn build(&self, app: &mut App) {
        // Registered here too, so that disabling a plugin of the group leaves a valid app.
        app.add_message::<CpgFaulted>().add_systems(Last, exit_on_cpg_fault);
        app.add_message::<NeverStepped>().add_systems(Last, say_if_never_stepped);
        #[cfg(feature = "physics")]
        app.add_message::<serpens_physics::PhysicsFaulted>().add_systems(Last, exit_on_physics_fault);
    }
}

fn say_if_never_stepped(
    clock: Option<Res<serpens_core::SimClock>>,
    mut updates: Local<u32>,
    mut said: MessageWriter<NeverStepped>,
) {
    if clock.is_some_and(|c| c.steps() > 0) || *updates > NEVER_STEPPED_AFTER {
        return;
    }
    *updates += 1;
    if *updates == NEVER_STEPPED_AFTER {
        log::warn!(
            "{NEVER_STEPPED_AFTER} app updates and the simulation has not stepped: the schedule it runs in never runs (FixedUpdate needs bevy_time's TimePlugin, or run it yourself)"
        );
        said.write(NeverStepped(*updates));
    }
}

fn exit_on_cpg_fault(mut faults: MessageReader<CpgFaulted>, mut exit: MessageWriter<AppExit>) {
    for CpgFaulted(error) in faults.read() {
        log::error!("the CPG stopped {error}");
        exit.write(AppExit::from_code(1));
    }
}

#[cfg(feature = "physics")]
fn exit_on_physics_fault(
    mut faults: MessageReader<serpens_physics::PhysicsFaulted>,
    mut exit: MessageWriter<AppExit>,
) {
    for serpens_physics::PhysicsFaulted(error) in faults.read() {
        log::error!("physics stopped {error}");
        exit.write(AppExit::from_code(1));
    }
}
