#![doc = include_str!("../README.md")]
//!
//! # Schedule
//!
//! | set | when | system |
//! |---|---|---|
//! | [`TelemetrySystems::First`] | in `SimSystems::First`, until the first sample | [`record_telemetry`] |
//! | [`TelemetrySystems::Record`] | in `SimSystems::Record`, after every other set of the step | [`record_telemetry`] |
//!
//! An example is on [`TelemetryPlugin`]. Logging cost per step is a few
//! pushes onto columns; a batch goes out every [`FLUSH_INTERVAL`] of wall
//! time (`TelemetryPlugin::with_flush_interval`), when the sender thread is
//! idle and [`IDLE_BATCH_SECONDS`] are buffered, or, at the latest, every
//! [`FLUSH_SECONDS`] of simulated time (`TelemetryPlugin::with_flush_seconds`).

mod blueprint;
mod colour;
mod graph;
pub mod paths;
mod record;
mod recording;
mod rrd_writer;
mod sender;
mod terrain;

use std::sync::Mutex;

use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use serpens_core::{SimSystems, in_sim_schedule};

pub use record::{
    FLUSH_INTERVAL, FLUSH_SECONDS, IDLE_BATCH_SECONDS, MAX_GRAPH_NEURONS, TIMELINE, Telemetry,
    finish_telemetry, record_telemetry,
};
pub use recording::{
    APPLICATION_ID, DEFAULT_VIEWER_URL, FinishedRecording, Recording, RecordingOptions, TelemetryError,
};
/// The Rerun SDK this plugin logs with.
pub use rerun;

/// The telemetry sets: the first sample before the first step, then one
/// after everything that changes the state of a step.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TelemetrySystems {
    /// `t = 0` (or the instant recording starts): in `SimSystems::First`, until the first sample.
    First,
    /// Sample, log transitions, send full batches.
    Record,
}

/// Telemetry of every network and robot in the world, to one [`Recording`].
///
/// ```
/// use bevy_ecs::prelude::*;
/// use serpens_cpg::prelude::*;
/// use serpens_telemetry::{Recording, TelemetryPlugin, finish_telemetry};
///
/// let (mut world, mut schedule) = (World::new(), Schedule::default());
/// CpgPlugin::new(1.0 / 240.0).add_to(&mut world, &mut schedule);
/// let (recording, storage) = Recording::memory("figure 8").unwrap();
/// TelemetryPlugin::new(recording).sample_hz(100.0).add_to(&mut world, &mut schedule);
/// spawn_network(&mut world, &serpens_model::network::figure8()).unwrap();
/// for _ in 0..240 {
///     schedule.run(&mut world);
/// }
/// finish_telemetry(&mut world).unwrap();
/// assert!(storage.num_msgs() > 0);
/// ```
pub struct TelemetryPlugin {
    /// Samples per simulated second (default 100).
    pub sample_hz: f64,
    /// Most simulated seconds between two sends (default [`FLUSH_SECONDS`]).
    pub flush_seconds: f64,
    /// Wall time after which the next sample sends (default [`FLUSH_INTERVAL`]).
    pub flush_interval: std::time::Duration,
    /// Also record every link's contact points and forces (`robot/contacts`).
    pub contacts: bool,
    /// Where the recording goes, until the plugin is added (a recording goes to one world).
    target: Mutex<Option<Target>>,
}

/// A recording, or how to open one when the plugin is added.
enum Target {
    Open(Recording),
    Options(RecordingOptions),
}

impl Default for TelemetryPlugin {
    /// 100 Hz to a live viewer at [`DEFAULT_VIEWER_URL`] (start one with
    /// `rerun`), connected when the plugin is added; without a viewer, a
    /// warning and nothing recorded.
    fn default() -> Self {
        Self::with_target(Target::Options(RecordingOptions {
            name: "serpens".into(),
            connect: Some(DEFAULT_VIEWER_URL.into()),
            ..RecordingOptions::default()
        }))
    }
}

impl TelemetryPlugin {
    /// Telemetry at 100 samples per simulated second to `recording`.
    pub fn new(recording: Recording) -> Self {
        Self::with_target(Target::Open(recording))
    }

    fn with_target(target: Target) -> Self {
        Self {
            sample_hz: 100.0,
            flush_seconds: FLUSH_SECONDS,
            flush_interval: FLUSH_INTERVAL,
            contacts: false,
            target: Mutex::new(Some(target)),
        }
    }

    /// Record at `hz` samples per simulated second (`> 0`).
    pub fn sample_hz(mut self, hz: f64) -> Self {
        self.sample_hz = hz;
        self
    }

    /// Also record the contact points of every link and the force on the
    /// link at each (`robot/contacts`: arrows, 2 cm per newton).
    pub fn with_contacts(mut self, contacts: bool) -> Self {
        self.contacts = contacts;
        self
    }

    /// Send at least every `seconds` of simulated time (the most buffered
    /// in memory: about 2 kB per simulated second and series at 100 Hz).
    pub fn with_flush_seconds(mut self, seconds: f64) -> Self {
        self.flush_seconds = seconds;
        self
    }

    /// Send at the first sample `interval` of wall time after the last send:
    /// shorter for a more live viewer, longer for fewer chunks (each costs
    /// the file writer encoding time and ~1 kB of the footer's manifest).
    /// Also sends when the sender thread is idle and [`IDLE_BATCH_SECONDS`]
    /// (or an eighth of the run so far) are buffered.
    /// [`std::time::Duration::MAX`] sends by simulated time only (no idle sends either).
    pub fn with_flush_interval(mut self, interval: std::time::Duration) -> Self {
        self.flush_interval = interval;
        self
    }

    /// Insert the [`Telemetry`] resource and add [`record_telemetry`] in
    /// [`TelemetrySystems`] to a plain `World` + `Schedule`. End the run with
    /// [`finish_telemetry`], which sends the rest and closes the recording.
    ///
    /// # Panics
    /// If this plugin's recording went to a world already.
    pub fn add_to(&self, world: &mut World, schedule: &mut Schedule) {
        let target = self.target.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take();
        let recording = match target {
            Some(Target::Open(recording)) => recording,
            // Only a viewer URL: valid by construction, so opening cannot fail.
            Some(Target::Options(options)) => Recording::open(&options).unwrap_or_else(|e| panic!("{e}")),
            None => panic!("a TelemetryPlugin's recording goes to one world only"),
        };
        world.insert_resource(
            Telemetry::new(recording, self.sample_hz, self.flush_seconds)
                .with_flush_interval(self.flush_interval)
                .with_contacts(self.contacts),
        );
        record::watch_world(world);
        schedule.configure_sets((
            TelemetrySystems::First.in_set(SimSystems::First),
            TelemetrySystems::Record.in_set(SimSystems::Record),
        ));
        schedule.add_systems((
            record_telemetry.run_if(not_sampled_yet).in_set(TelemetrySystems::First),
            record_telemetry.in_set(TelemetrySystems::Record),
        ));
    }
}

/// Whether the recording has no sample yet.
fn not_sampled_yet(telemetry: Option<Res<Telemetry>>) -> bool {
    telemetry.is_some_and(|t| t.samples() == 0)
}

impl Plugin for TelemetryPlugin {
    /// Adds it to the app's serpens schedule; the recording's warnings (no
    /// viewer listening) go to `log::warn!` (printed by Bevy's `LogPlugin`).
    fn build(&self, app: &mut App) {
        in_sim_schedule(app, "TelemetryPlugin", |world, schedule| self.add_to(world, schedule));
        let mut telemetry = app.world_mut().resource_mut::<Telemetry>();
        for warning in telemetry.recording_mut().take_warnings() {
            log::warn!("{warning}");
        }
    }
}
