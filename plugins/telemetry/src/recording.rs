//! Where a recording goes: an `.rrd` file, a running viewer, a viewer this
//! process starts, or memory (for tests and embedders).
//!
//! A file is written to a hidden temporary file beside its target and moved
//! into place by [`Recording::finish`], after the stream is flushed and its
//! footer written: a reader never sees half a recording under the target's
//! name. A viewer that is missing when the run starts, or goes away during
//! it, costs one warning ([`Recording::take_warnings`]); the run goes on.

use std::io::Read as _;
use std::net::{TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use rerun::sink::{GrpcSink, GrpcSinkConnectionState, LogSink, MemorySinkStorage, SinkFlushError};
use rerun::{RecordingStream, RecordingStreamBuilder};
use serpens_files::PartialFile;

use crate::rrd_writer::{RrdWriter, RrdWriterHandle};

/// An `.rrd` file being written: the temporary file its writer fills, moved
/// into place when the recording finishes.
struct RrdFile {
    partial: PartialFile,
    writer: RrdWriterHandle,
}

/// The viewer's default gRPC endpoint (`rerun` listens there).
pub const DEFAULT_VIEWER_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Application id of every serpens recording (the viewer groups by it).
pub const APPLICATION_ID: &str = "serpens";

/// How long to wait for a viewer to accept a connection before going on without it.
const CONNECT_PROBE: Duration = Duration::from_millis(500);

/// How long a spawned viewer may take to start listening.
const SPAWN_WAIT: Duration = Duration::from_secs(5);

/// A telemetry failure; each kind's message names the path or endpoint and
/// what went wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TelemetryError {
    /// A viewer URL that is not one.
    ViewerUrl(String),
    /// An output file that cannot be created, written or moved into place.
    File(String),
    /// The Rerun SDK could not start the recording or log to it.
    Rerun(String),
}

impl std::fmt::Display for TelemetryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TelemetryError::ViewerUrl(m) | TelemetryError::File(m) | TelemetryError::Rerun(m) => {
                f.write_str(m)
            }
        }
    }
}

impl std::error::Error for TelemetryError {}

/// Where to send a recording. Several can be combined.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RecordingOptions {
    /// Recording name shown in the viewer (e.g. the scene's name).
    pub name: String,
    /// Write an `.rrd` file here.
    pub file: Option<PathBuf>,
    /// Stream to a running viewer at this gRPC URL.
    pub connect: Option<String>,
    /// Start a viewer (the `rerun` executable on `PATH`) and stream to it.
    pub spawn: bool,
    /// If no viewer can be reached, write this file instead (so the run is kept).
    pub fallback_file: Option<PathBuf>,
    /// Create the file's missing parent directories (e.g. the default `runs/`).
    pub create_dirs: bool,
    /// Leave out the `.rrd` footer (the chunk manifest). The file is valid
    /// without it, and `rerun rrd optimize` adds it; the writer then keeps
    /// no per-chunk metadata, so memory stays flat however long the run.
    pub no_footer: bool,
}

/// An open recording stream and what finishing it takes.
pub struct Recording {
    stream: RecordingStream,
    file: Option<RrdFile>,
    viewer_lost: Option<Arc<AtomicBool>>,
    viewer_warned: bool,
    warnings: Vec<String>,
    viewer: Option<String>,
}

/// A gRPC sink that notices when its viewer is gone and then drops messages
/// instead of blocking the simulation on a dead connection.
struct WatchedViewerSink {
    inner: GrpcSink,
    lost: Arc<AtomicBool>,
}

impl LogSink for WatchedViewerSink {
    fn send(&self, msg: rerun::log::LogMsg) {
        if self.lost.load(Ordering::Relaxed) {
            return;
        }
        if let GrpcSinkConnectionState::Disconnected(_) = self.inner.status() {
            self.lost.store(true, Ordering::Relaxed);
            return;
        }
        self.inner.send(msg);
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        if self.lost.load(Ordering::Relaxed) {
            return Ok(());
        }
        let flushed = self.inner.flush_blocking(timeout);
        if flushed.is_err() {
            self.lost.store(true, Ordering::Relaxed);
        }
        Ok(())
    }

    fn default_batcher_config(&self) -> rerun::log::ChunkBatcherConfig {
        rerun::log::ChunkBatcherConfig::LOW_LATENCY
    }
}

/// `host:port` of a `rerun+http://host:port/proxy` URL.
fn socket_of(url: &str) -> Result<String, TelemetryError> {
    let bad = || {
        TelemetryError::ViewerUrl(format!("{url}: not a viewer URL (expected rerun+http://HOST:PORT/proxy)"))
    };
    let rest = url
        .strip_prefix("rerun+http://")
        .or_else(|| url.strip_prefix("rerun+https://"))
        .or_else(|| url.strip_prefix("rerun://"))
        .ok_or_else(bad)?;
    let authority = rest.split('/').next().filter(|a| !a.is_empty()).ok_or_else(bad)?;
    if rest.trim_start_matches(authority).trim_end_matches('/') != "/proxy" {
        return Err(bad());
    }
    Ok(if authority.contains(':') { authority.to_string() } else { format!("{authority}:9876") })
}

/// Whether something accepts TCP connections at `socket` (`host:port`).
fn listening(socket: &str, wait: Duration) -> bool {
    let Ok(addrs) = socket.to_socket_addrs() else { return false };
    addrs.into_iter().any(|a| {
        TcpStream::connect_timeout(&a, wait).is_ok_and(|mut s| {
            // A peer that accepts and immediately closes is not a viewer either.
            let _ = s.set_read_timeout(Some(Duration::from_millis(20)));
            !matches!(s.read(&mut [0u8; 1]), Ok(0))
        })
    })
}

impl Recording {
    /// Open the sinks `options` names. Errors are bad output paths or URLs;
    /// an unreachable viewer is a warning (and the fallback file, if any).
    pub fn open(options: &RecordingOptions) -> Result<Self, TelemetryError> {
        let mut warnings = Vec::new();
        let mut viewer = None;
        if options.connect.is_some() || options.spawn {
            let url = options.connect.clone().unwrap_or_else(|| DEFAULT_VIEWER_URL.to_string());
            let socket = socket_of(&url)?;
            let mut reachable = listening(&socket, CONNECT_PROBE);
            if !reachable && options.spawn {
                match spawn_viewer(&socket) {
                    Ok(()) => reachable = true,
                    Err(why) => warnings.push(why),
                }
            } else if !reachable {
                warnings.push(format!("no Rerun viewer is listening at {url} (start one with `rerun`)"));
            }
            if reachable {
                viewer = Some(url);
            }
        }
        let partial = match (&options.file, &viewer, &options.fallback_file) {
            (Some(path), _, _) => Some(
                PartialFile::create(path, options.create_dirs)
                    .map_err(|e| TelemetryError::File(e.to_string()))?
                    .0,
            ),
            (None, None, Some(fallback)) => Some(
                PartialFile::create(fallback, options.create_dirs)
                    .map_err(|e| TelemetryError::File(e.to_string()))?
                    .0,
            ),
            _ => None,
        };
        if viewer.is_none() && options.file.is_none() && (options.connect.is_some() || options.spawn) {
            if let Some(f) = &partial {
                warnings.push(format!("recording to {} instead", f.path().display()));
            } else {
                warnings.push("telemetry of this run goes nowhere".to_string());
            }
        }
        let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
        let mut viewer_lost = None;
        if let Some(url) = &viewer {
            let uri = url.parse().map_err(|e| TelemetryError::ViewerUrl(format!("{url}: {e}")))?;
            let lost = Arc::new(AtomicBool::new(false));
            sinks.push(Box::new(WatchedViewerSink { inner: GrpcSink::new(uri), lost: lost.clone() }));
            viewer_lost = Some(lost);
        }
        let file = match partial {
            Some(partial) => {
                let (sink, writer) =
                    RrdWriter::create(partial.partial_path(), !options.no_footer).map_err(|e| {
                        TelemetryError::File(format!("{}: cannot write: {e}", partial.path().display()))
                    })?;
                sinks.push(Box::new(sink));
                Some(RrdFile { partial, writer })
            }
            None => None,
        };
        let stream = match sinks.len() {
            0 => RecordingStream::disabled(),
            _ => builder(&options.name).set_sinks(sinks).map_err(cannot_start)?,
        };
        Ok(Self { stream, file, viewer_lost, viewer_warned: false, warnings, viewer })
    }

    /// A recording kept in memory (tests, embedders that post-process).
    pub fn memory(name: &str) -> Result<(Self, MemorySinkStorage), TelemetryError> {
        let (stream, storage) = builder(name).memory().map_err(cannot_start)?;
        Ok((Self::from_stream(stream), storage))
    }

    /// A recording on an existing stream (an embedder's own sinks).
    pub fn from_stream(stream: RecordingStream) -> Self {
        Self { stream, file: None, viewer_lost: None, viewer_warned: false, warnings: vec![], viewer: None }
    }

    /// The stream to log to.
    pub fn stream(&self) -> &RecordingStream {
        &self.stream
    }

    /// The `.rrd` file this recording ends up in, if any.
    pub fn file(&self) -> Option<&Path> {
        self.file.as_ref().map(|f| f.partial.path())
    }

    /// The viewer URL this recording streams to, if one was reached.
    pub fn viewer(&self) -> Option<&str> {
        self.viewer.as_deref()
    }

    /// Warnings not yet reported: an unreachable viewer at the start, and
    /// (once) a viewer that went away during the run.
    pub fn take_warnings(&mut self) -> Vec<String> {
        if !self.viewer_warned && self.viewer_lost.as_ref().is_some_and(|l| l.load(Ordering::Relaxed)) {
            self.viewer_warned = true;
            let url = self.viewer.as_deref().unwrap_or(DEFAULT_VIEWER_URL);
            let kept = self.file().map_or(String::new(), |p| format!("; {} keeps recording", p.display()));
            self.warnings
                .push(format!("the Rerun viewer at {url} went away; the run goes on without it{kept}"));
        }
        std::mem::take(&mut self.warnings)
    }

    /// The simulation has stopped stepping: the file writer may encode what
    /// is left on every core (what finishing waits for).
    pub(crate) fn run_ended(&self) {
        if let Some(file) = &self.file {
            file.writer.run_ended();
        }
    }

    /// Flush everything, write the file's footer and move it into place.
    pub fn finish(mut self) -> Result<FinishedRecording, TelemetryError> {
        self.run_ended();
        let flushed = self.stream.flush_blocking();
        // A viewer that went away is often noticed only by this last flush.
        let warnings = self.take_warnings();
        let Self { stream, file, .. } = self;
        // Dropping the last handle shuts the sinks down: the file writer
        // writes the footer and closes the file.
        drop(stream);
        let Some(RrdFile { partial, writer }) = file else {
            return Ok(FinishedRecording { file: None, warnings });
        };
        let target = partial.path().to_path_buf();
        let write_failed =
            |e: String| TelemetryError::File(format!("{}: write failed: {e}", target.display()));
        flushed.map_err(|e| write_failed(e.to_string()))?;
        if let Some(failure) = writer.failure() {
            return Err(write_failed(failure));
        }
        partial.finish().map_err(|e| TelemetryError::File(e.to_string()))?;
        Ok(FinishedRecording { file: Some(target), warnings })
    }
}

/// What a finished recording left.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FinishedRecording {
    /// The `.rrd` file written, if any.
    pub file: Option<PathBuf>,
    /// Warnings not reported before (a viewer that went away at the end).
    pub warnings: Vec<String>,
}

/// A serpens recording named `name`, enabled whatever `RERUN` says.
fn builder(name: &str) -> RecordingStreamBuilder {
    RecordingStreamBuilder::new(APPLICATION_ID).recording_name(name).enabled(true)
}

fn cannot_start(e: rerun::RecordingStreamError) -> TelemetryError {
    TelemetryError::Rerun(format!("cannot start the recording: {e}"))
}

/// Start `rerun` in the background and wait until it listens at `socket`.
fn spawn_viewer(socket: &str) -> Result<(), String> {
    let port = socket.rsplit(':').next().unwrap_or("9876");
    let child = std::process::Command::new("rerun")
        .args(["--port", port])
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn();
    if let Err(e) = child {
        return Err(format!(
            "cannot start the Rerun viewer (`rerun`: {e}); install it with `pip install rerun-sdk==0.36.3`"
        ));
    }
    let started = std::time::Instant::now();
    while started.elapsed() < SPAWN_WAIT {
        if listening(socket, CONNECT_PROBE) {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Err(format!("the Rerun viewer started but does not listen at {socket} after {}s", SPAWN_WAIT.as_secs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viewer_urls_name_a_socket() {
        assert_eq!(socket_of("rerun+http://127.0.0.1:9876/proxy").unwrap(), "127.0.0.1:9876");
        assert_eq!(socket_of("rerun+http://viewer.lab/proxy").unwrap(), "viewer.lab:9876");
        let e = socket_of("http://127.0.0.1:9876").unwrap_err();
        assert!(matches!(&e, TelemetryError::ViewerUrl(m) if m.contains("not a viewer URL")), "{e}");
        assert!(socket_of("rerun+http://127.0.0.1:9876/other").is_err());
    }

    #[test]
    fn a_missing_viewer_is_a_warning_and_the_fallback_file_keeps_the_run() {
        let dir = std::env::temp_dir().join(format!("serpens-telemetry-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fallback = dir.join("run.rrd");
        // Port 9 (discard) has no viewer on a test machine.
        let options = RecordingOptions {
            name: "t".into(),
            connect: Some("rerun+http://127.0.0.1:9/proxy".into()),
            fallback_file: Some(fallback.clone()),
            ..Default::default()
        };
        let mut recording = Recording::open(&options).unwrap();
        let warnings = recording.take_warnings();
        assert!(warnings[0].contains("no Rerun viewer is listening at rerun+http://127.0.0.1:9/proxy"));
        assert!(warnings[1].contains("run.rrd instead"), "{warnings:?}");
        assert!(recording.take_warnings().is_empty(), "warned once");
        assert_eq!(recording.finish().unwrap().file.as_deref(), Some(fallback.as_path()));
        assert!(std::fs::metadata(&fallback).unwrap().len() > 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_file_targets_are_refused_before_anything_is_written() {
        let e = Recording::open(&RecordingOptions { file: Some(".".into()), ..Default::default() }).err();
        assert_eq!(e.unwrap(), TelemetryError::File(".: is a directory".into()));
        let e = Recording::open(&RecordingOptions {
            file: Some("/nonexistent-dir/run.rrd".into()),
            ..Default::default()
        })
        .err();
        assert!(e.unwrap().to_string().starts_with("/nonexistent-dir/run.rrd: cannot write"));
    }
}
