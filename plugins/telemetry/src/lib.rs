//! Telemetry of a serpens run for the [Rerun](https://rerun.io) viewer.
//!
//! [`TelemetryPlugin`] adds one exclusive system, [`record_telemetry`], in
//! [`TelemetrySet::Record`] after the CPG's and the physics' sets: it samples
//! every network (phases, outputs, commands), its robot (link poses, COM,
//! joint angles and torques) and the metrics on the `sim_time` timeline,
//! logs a line when a transition starts or ends, and sends the columns in
//! batches. The entity paths are in [`paths`]; where the recording goes (an
//! `.rrd` file, a live viewer, memory) is a [`Recording`].
//!
//! # Schedule
//!
//! | set | after | system |
//! |---|---|---|
//! | [`TelemetrySet::Record`] | `CpgSet::MotorTargets`, `PhysicsSet::Metrics` | [`record_telemetry`] |
//!
//! # Example
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use serpens_cpg::prelude::*;
//! use serpens_telemetry::{Recording, TelemetryPlugin, finish_telemetry, record_telemetry};
//!
//! let mut world = World::new();
//! let mut schedule = Schedule::default();
//! let dt = 1.0 / 240.0;
//! CpgPlugin::new(dt).add_to(&mut world, &mut schedule);
//! let (recording, storage) = Recording::memory("figure 8").unwrap();
//! TelemetryPlugin::new(100.0).add_to(&mut world, &mut schedule, recording);
//! spawn_network(&mut world, &serpens_model::network::figure8()).unwrap();
//! record_telemetry(&mut world); // t = 0
//! for _ in 0..240 {
//!     schedule.run(&mut world);
//! }
//! finish_telemetry(&mut world).unwrap();
//! assert!(storage.num_msgs() > 0);
//! ```
//!
//! Logging cost per step is a few pushes onto columns; a batch goes out every
//! [`FLUSH_SECONDS`] of simulated time (`TelemetryPlugin::with_flush_seconds`).

mod blueprint;
mod graph;
mod layout;
pub mod paths;
mod record;
mod recording;
mod terrain;

use bevy_ecs::prelude::*;
use serpens_cpg::CpgSet;
use serpens_feedback::FeedbackSet;
use serpens_physics::PhysicsSet;

pub use record::{FLUSH_SECONDS, MAX_GRAPH_NEURONS, TIMELINE, Telemetry, finish_telemetry, record_telemetry};
pub use recording::{
    APPLICATION_ID, DEFAULT_VIEWER_URL, FinishedRecording, Recording, RecordingOptions, TelemetryError,
};
/// The Rerun SDK this plugin logs with.
pub use rerun;

/// The telemetry set, after everything that changes the state of a step.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TelemetrySet {
    /// Sample, log transitions, send full batches.
    Record,
}

/// Adds telemetry to a world and schedule.
#[derive(Clone, Debug)]
pub struct TelemetryPlugin {
    /// Samples per simulated second.
    pub sample_hz: f64,
    /// Simulated seconds between two sends (default [`FLUSH_SECONDS`]).
    pub flush_seconds: f64,
    /// Also record every link's contact points and forces (`robot/contacts`).
    pub contacts: bool,
}

impl TelemetryPlugin {
    /// Telemetry at `sample_hz` samples per simulated second (`> 0`).
    pub fn new(sample_hz: f64) -> Self {
        Self { sample_hz, flush_seconds: FLUSH_SECONDS, contacts: false }
    }

    /// Also record the contact points of every link and the force on the
    /// link at each (`robot/contacts`: arrows, 2 cm per newton).
    pub fn with_contacts(mut self, contacts: bool) -> Self {
        self.contacts = contacts;
        self
    }

    /// Send every `seconds` of simulated time: longer for long runs (less
    /// memory for the file's manifest), shorter for a more live viewer.
    pub fn with_flush_seconds(mut self, seconds: f64) -> Self {
        self.flush_seconds = seconds;
        self
    }

    /// Insert the [`Telemetry`] resource recording to `recording` and add
    /// [`record_telemetry`] after the CPG and physics sets.
    pub fn add_to(&self, world: &mut World, schedule: &mut Schedule, recording: Recording) {
        world.insert_resource(
            Telemetry::new(recording, self.sample_hz, self.flush_seconds).with_contacts(self.contacts),
        );
        schedule.configure_sets(
            TelemetrySet::Record
                .after(CpgSet::MotorTargets)
                .after(PhysicsSet::Metrics)
                .after(FeedbackSet::Control),
        );
        schedule.add_systems(record_telemetry.in_set(TelemetrySet::Record));
    }
}
