//! Sampling the world into columns and sending them to the recording.
//!
//! Each sample (the [`Sampler`] at the plugin's rate, on the `sim_time`
//! timeline) appends one value per series to in-memory columns, so the
//! per-step cost is a few pushes, not a log call per scalar. Every
//! [`FLUSH_INTERVAL`] of wall time (at the latest every `flush_seconds`
//! simulated, and earlier when the sender is idle: [`IDLE_BATCH_SECONDS`])
//! the columns are moved to the sender thread ([`sender`]),
//! which builds one chunk per entity path and sends it (`send_columns`)
//! while the simulation goes on. Static data — link boxes, the ground, the
//! view's up axis, series names, the blueprint — is logged once, when a
//! network is first seen.

pub(crate) mod layout;
mod network;
mod transitions;

use std::collections::HashMap;
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;
use rerun::RecordingStream;
use serpens_cpg::prelude::*;

use crate::recording::{FinishedRecording, Recording, TelemetryError};

use crate::sender::ColumnSender;
pub use crate::sender::TIMELINE;
pub use network::MAX_GRAPH_NEURONS;
pub(crate) use network::NetworkRecorder;
use network::{GROUND_MARGIN, log_ground};
use transitions::TransitionLabel;

/// Columns are sent at least every this many simulated seconds by default
/// (the most a recorder buffers: 6 000 rows per series at 100 Hz).
pub const FLUSH_SECONDS: f64 = 60.0;

/// Columns are also sent at the first sample after this much wall time
/// since the last send, so that a live viewer is never more than about half
/// a second behind however fast or slow the run goes. Each chunk costs the
/// file writer about 50 µs of encoding whatever its length, and about 1 kB
/// of memory for the footer's manifest until the recording ends: sending by
/// wall time keeps the chunk count proportional to the run's wall time, not
/// to its simulated time (idle sends, [`IDLE_BATCH_SECONDS`], add a number
/// that grows with the logarithm of the run's length).
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(500);

/// While sending by wall time, columns are also sent as soon as the sender
/// thread is idle (the previous batch written out) and at least this many
/// simulated seconds are buffered — or an eighth of the run so far, if that
/// is more. The encoding of a run faster than [`FLUSH_INTERVAL`] then goes
/// on beside the simulation, on another core, instead of all after its last
/// step; the eighth keeps a long run's chunk count growing with the
/// logarithm of its length, not in proportion to it.
pub const IDLE_BATCH_SECONDS: f64 = 5.0;

/// Whether `buffered` samples at `sample_hz` are enough for a batch sent
/// because the sender is idle, at simulated time `t`: at least
/// [`IDLE_BATCH_SECONDS`] of them, or an eighth of the run so far.
fn idle_batch_due(buffered: usize, sample_hz: f64, t: f64) -> bool {
    buffered as f64 >= sample_hz * IDLE_BATCH_SECONDS.max(t / 8.0)
}

/// The filter that finds network roots.
type NetworkRoots = (With<CpgNetwork>, With<NetworkLayout>);

/// What telemetry would otherwise search the world for at every step, kept
/// up to date by observers ([`watch_world`]): whether a network root may have
/// appeared or gone since the last look, and how many entities hold a
/// [`ParameterTransition`]. A step without a sample, without transitions
/// and with the networks known then costs three resource reads.
#[derive(Resource)]
pub(crate) struct TelemetryWatch {
    network_roots_changed: bool,
    transitions: usize,
}

/// Insert [`TelemetryWatch`] and the observers that keep it (once per world;
/// a later recording in the same world starts with a search for networks).
pub(crate) fn watch_world(world: &mut World) {
    if let Some(mut watch) = world.get_resource_mut::<TelemetryWatch>() {
        watch.network_roots_changed = true;
        return;
    }
    let transitions = world.query::<&ParameterTransition>().iter(world).count();
    world.insert_resource(TelemetryWatch { network_roots_changed: true, transitions });
    world.add_observer(|_: On<Add<(CpgNetwork, NetworkLayout)>>, mut watch: ResMut<TelemetryWatch>| {
        watch.network_roots_changed = true;
    });
    world.add_observer(|_: On<Remove<(CpgNetwork, NetworkLayout)>>, mut watch: ResMut<TelemetryWatch>| {
        watch.network_roots_changed = true;
    });
    world.add_observer(|_: On<Add<ParameterTransition>>, mut watch: ResMut<TelemetryWatch>| {
        watch.transitions += 1;
    });
    world.add_observer(|_: On<Remove<ParameterTransition>>, mut watch: ResMut<TelemetryWatch>| {
        watch.transitions = watch.transitions.saturating_sub(1);
    });
}

/// Whether to look for networks now (and forget the flag): always if nothing
/// watches the world (a [`Telemetry`] inserted without its plugin).
fn take_network_roots_changed(world: &mut World) -> bool {
    world
        .get_resource_mut::<TelemetryWatch>()
        .is_none_or(|mut watch| std::mem::take(&mut watch.network_roots_changed))
}

/// The recording and the columns not yet sent.
#[derive(Resource)]
pub struct Telemetry {
    recording: Recording,
    sender: ColumnSender,
    sampler: Sampler,
    flush_every: usize,
    flush_interval: Duration,
    last_flush: Instant,
    blueprint_sent: bool,
    send_blueprint: bool,
    sample_hz: f64,
    contacts: bool,
    networks: Vec<NetworkRecorder>,
    /// The ground grid's extent so far: `[x0, y0, x1, y1]` (m).
    ground: Option<[f32; 4]>,
    /// Whether the ground is the flat plane (drawn as the grid; else the terrain's surface is drawn).
    flat_ground: bool,
    /// Scheduled transitions: entity → its description.
    running: HashMap<Entity, TransitionLabel>,
    /// The end of the last step whose transitions were looked at (s).
    transitions_seen_until: f64,
    error: Option<TelemetryError>,
    samples: u64,
    /// Cached queries (made on first use): no per-step query building.
    roots: Option<QueryState<Entity, NetworkRoots>>,
    scheduled: Option<QueryState<(Entity, &'static ParameterTransition)>>,
}

impl Telemetry {
    /// Record to `recording`, sampling `sample_hz` times per simulated second,
    /// sending at least every `flush_seconds` simulated seconds and at the
    /// first sample [`FLUSH_INTERVAL`] of wall time after the last send.
    pub fn new(recording: Recording, sample_hz: f64, flush_seconds: f64) -> Self {
        Self {
            sender: ColumnSender::new(recording.stream().clone()),
            recording,
            sampler: Sampler::new(sample_hz),
            flush_every: ((sample_hz * flush_seconds).round() as usize).clamp(1, 100_000),
            flush_interval: FLUSH_INTERVAL,
            last_flush: Instant::now(),
            blueprint_sent: false,
            send_blueprint: true,
            sample_hz,
            contacts: false,
            networks: Vec::new(),
            ground: None,
            flat_ground: true,
            running: HashMap::new(),
            transitions_seen_until: f64::NEG_INFINITY,
            error: None,
            samples: 0,
            roots: None,
            scheduled: None,
        }
    }

    /// Whether to record contact points and forces (see [`crate::TelemetryPlugin::with_contacts`]).
    pub fn with_contacts(mut self, contacts: bool) -> Self {
        self.contacts = contacts;
        self
    }

    /// Send at the first sample `interval` of wall time after the last send
    /// (default [`FLUSH_INTERVAL`]), or when the sender is idle ([`IDLE_BATCH_SECONDS`]);
    /// [`Duration::MAX`]: by simulated time only.
    pub fn with_flush_interval(mut self, interval: Duration) -> Self {
        self.flush_interval = interval;
        self
    }

    /// Whether to send the default blueprint (3D view beside the time series).
    pub fn with_blueprint(mut self, send: bool) -> Self {
        self.send_blueprint = send;
        self
    }

    /// The recording (its file, its viewer, its warnings).
    pub fn recording_mut(&mut self) -> &mut Recording {
        &mut self.recording
    }

    /// Samples taken so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The first error sending the recording hit, if any (the run goes on).
    /// The sender thread's errors show here after the next [`Telemetry::flush`]
    /// (and [`finish_telemetry`] returns them).
    pub fn error(&self) -> Option<&TelemetryError> {
        self.error.as_ref()
    }

    fn note<E: std::fmt::Display>(&mut self, result: Result<(), E>) {
        if let Err(e) = result
            && self.error.is_none()
        {
            self.error = Some(TelemetryError::Rerun(format!("telemetry: {e}")));
        }
    }

    /// Hand every buffered column to the sender thread (which builds the
    /// chunks and sends them while the simulation goes on).
    fn send_columns(&mut self) {
        self.last_flush = Instant::now();
        let mut sends = Vec::new();
        for network in &mut self.networks {
            network.take_sends(&mut sends);
        }
        self.sender.submit(sends);
    }

    /// Send every buffered column now: on return it is in the recording
    /// stream (and any error sending it is in [`Telemetry::error`]).
    pub fn flush(&mut self) {
        self.send_columns();
        let error = self.sender.wait();
        self.note_sent(error);
    }

    fn note_sent(&mut self, error: Option<String>) {
        self.note(error.map_or(Ok(()), Err));
    }
}

impl Drop for Telemetry {
    /// Columns still buffered when the world goes away are sent, not lost.
    fn drop(&mut self) {
        self.send_columns();
        self.sender.close();
    }
}

/// Sample every network into the columns (when the sampler says so), log
/// transition starts and ends, and send full columns. Runs in
/// [`crate::TelemetrySystems::Record`] (and, until the first sample, in `TelemetrySystems::First`) to
/// record `t = 0` as well.
pub fn record_telemetry(world: &mut World) {
    if world.get_resource::<Telemetry>().is_some_and(|telemetry| !telemetry.idle_step(world)) {
        world.resource_scope(|world, mut telemetry: Mut<Telemetry>| telemetry.record(world));
    }
}

impl Telemetry {
    /// Whether this step has nothing to record: no sample due, the networks
    /// found, no transition to label or log ([`TelemetryWatch`]).
    fn idle_step(&self, world: &World) -> bool {
        let (Some(clock), Some(watch)) =
            (world.get_resource::<SimClock>(), world.get_resource::<TelemetryWatch>())
        else {
            return false;
        };
        !self.sampler.due(clock.time(), clock.dt())
            && !self.networks.is_empty()
            && watch.transitions == 0
            && self.running.is_empty()
    }

    /// One step's work (see [`record_telemetry`]).
    fn record(&mut self, world: &mut World) {
        let (t, dt) = world.get_resource::<SimClock>().map_or((0.0, 1.0), |c| (c.time(), c.dt()));
        let sample = self.sampler.take(t, dt);
        if (sample || self.networks.is_empty()) && take_network_roots_changed(world) {
            self.discover_networks(world);
        }
        self.log_transitions(world, t, dt);
        if !sample {
            return;
        }
        // Transitions that are gone (over, superseded, despawned) are forgotten.
        self.running.retain(|&e, _| world.get_entity(e).is_ok());
        self.samples += 1;
        // A step (D = 0) shows for one sample interval.
        let shortest = 1.0 / self.sample_hz;
        let acting: Vec<(&[String], &str)> = self
            .running
            .values()
            .filter(|l| l.start <= t && t < l.start + l.duration.max(shortest))
            .map(|l| (l.prefix.as_slice(), l.unit.as_str()))
            .collect();
        let mut full = self.last_flush.elapsed() >= self.flush_interval;
        let mut buffered = 0;
        for n in &mut self.networks {
            n.sample(world, t, &acting);
            buffered = buffered.max(n.times.len());
        }
        full |= buffered >= self.flush_every;
        full |= self.flush_interval != Duration::MAX
            && idle_batch_due(buffered, self.sample_hz, t)
            && self.sender.is_idle();
        self.update_ground(world, t);
        if full {
            self.send_columns();
        }
    }

    /// Start recording networks spawned since the last look; forget despawned ones.
    fn discover_networks(&mut self, world: &mut World) {
        let query = self.roots.get_or_insert_with(|| world.query_filtered());
        let roots: Vec<Entity> = query.iter(world).collect();
        // A network that is gone is forgotten, its columns sent first (nothing lost).
        let mut sends = Vec::new();
        for gone in self.networks.iter_mut().filter(|n| !roots.contains(&n.root)) {
            gone.take_sends(&mut sends);
        }
        self.sender.submit(sends);
        self.networks.retain(|n| roots.contains(&n.root));
        let several = roots.len() > 1;
        let stream = self.recording.stream().clone();
        let mut added = false;
        for root in roots {
            if self.networks.iter().any(|n| n.root == root) {
                continue;
            }
            let prefix = if several {
                vec![world.get::<CpgNetwork>(root).map_or_else(|| format!("{root}"), |n| n.name.clone())]
            } else {
                vec![]
            };
            let Some(recorder) = NetworkRecorder::new(world, root, prefix, self.sample_hz, self.contacts)
            else {
                continue;
            };
            let r = recorder.log_static(world, &stream);
            self.note(r);
            self.networks.push(recorder);
            added = true;
        }
        if added && !self.blueprint_sent {
            let send_blueprint = self.send_blueprint;
            let start = self.networks.iter().find_map(|n| n.tracked_position(world));
            let terrain = world.get_resource::<serpens_physics::Physics>().map(|p| p.terrain().clone());
            let flat_ground = &mut self.flat_ground;
            let r = (|| -> rerun::RecordingStreamResult<()> {
                stream.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
                if let Some(terrain) = &terrain {
                    *flat_ground = crate::terrain::log_terrain(&stream, terrain)?;
                }
                if send_blueprint {
                    let layout = layout::default_layout(&self.networks, start);
                    crate::blueprint::send(&stream, &layout, TIMELINE)?;
                }
                Ok(())
            })();
            self.note(r);
            self.blueprint_sent = true;
        }
    }

    /// Grow the ground grid when a robot comes within [`GROUND_MARGIN`] of its edge.
    fn update_ground(&mut self, world: &World, t: f64) {
        if !self.flat_ground {
            return;
        }
        let Some([x0, y0, x1, y1]) = self
            .networks
            .iter()
            .filter_map(|n| n.footprint(world))
            .reduce(|a, b| [a[0].min(b[0]), a[1].min(b[1]), a[2].max(b[2]), a[3].max(b[3])])
        else {
            return;
        };
        if let Some([g0, h0, g1, h1]) = self.ground
            && x0 >= g0 + GROUND_MARGIN / 2.0
            && y0 >= h0 + GROUND_MARGIN / 2.0
            && x1 <= g1 - GROUND_MARGIN / 2.0
            && y1 <= h1 - GROUND_MARGIN / 2.0
        {
            return;
        }
        let (down, up) = (|v: f32| (v / 0.5).floor() * 0.5, |v: f32| (v / 0.5).ceil() * 0.5);
        let old = self.ground.unwrap_or([f32::MAX, f32::MAX, f32::MIN, f32::MIN]);
        let grown = [
            down(x0 - GROUND_MARGIN).min(old[0]),
            down(y0 - GROUND_MARGIN).min(old[1]),
            up(x1 + GROUND_MARGIN).max(old[2]),
            up(y1 + GROUND_MARGIN).max(old[3]),
        ];
        self.ground = Some(grown);
        let stream = self.recording.stream().clone();
        stream.set_duration_secs(TIMELINE, t);
        let r = log_ground(&stream, grown);
        self.note(r);
    }
}

/// Send what is buffered, close the recording (footer, file moved into
/// place) and say what it left. Call at the end of a run.
pub fn finish_telemetry(world: &mut World) -> Result<FinishedRecording, TelemetryError> {
    let Some(mut telemetry) = world.remove_resource::<Telemetry>() else {
        return Ok(FinishedRecording::default());
    };
    // From here on the simulation thread only waits: the file writer may use its core.
    telemetry.recording.run_ended();
    telemetry.send_columns();
    // The sender thread ends and lets go of its handle on the stream.
    let error = telemetry.sender.close();
    telemetry.note_sent(error);
    let error = telemetry.error.take();
    let placeholder = Recording::from_stream(RecordingStream::disabled());
    let recording = std::mem::replace(&mut telemetry.recording, placeholder);
    drop(telemetry);
    let written = recording.finish()?;
    match error {
        Some(e) => Err(e),
        None => Ok(written),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn idle_batches_span_five_seconds_then_an_eighth_of_the_run() {
        // 100 Hz: 500 samples make a batch until t = 40 s, then t/8 of them.
        assert!(!idle_batch_due(499, 100.0, 10.0));
        assert!(idle_batch_due(500, 100.0, 10.0));
        assert!(idle_batch_due(500, 100.0, 40.0));
        assert!(!idle_batch_due(999, 100.0, 80.0));
        assert!(idle_batch_due(1000, 100.0, 80.0));
        // An hour: 8 batches to t = 40 s, then ×9/8 each: ln 90 / ln 1.125 ≈ 39 more, not 712.
        let (mut t, mut batches) = (0.0, 0);
        while t < 3600.0 {
            t += IDLE_BATCH_SECONDS.max(t / 8.0);
            batches += 1;
        }
        assert!((40..50).contains(&batches), "{batches} batches");
    }
}
