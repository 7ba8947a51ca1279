//! The `.rrd` file writer: a [`LogSink`] that writes exactly what the SDK's
//! `FileSink` writes (each message an LZ4-compressed Arrow IPC payload in a
//! protobuf frame, then a footer whose manifest has a row per chunk), in two
//! stages so that more than one core can do the work:
//!
//! 1. *encoding* a message (`LogMsg::to_transport`, and for the footer the
//!    parse of its chunk, `ChunkBatch::try_from`) needs nothing but the
//!    message: any thread can do it;
//! 2. *writing* it (its frame, its byte offset, its manifest row) goes in
//!    order, on the writer thread.
//!
//! While the simulation runs, the writer thread encodes alone, on the core
//! the simulation leaves free. Once the run has ended
//! ([`RrdWriterHandle::run_ended`]: the simulation thread only waits from then
//! on), the messages waiting in the queue are encoded on every core — what
//! finishing a recording waits for is the last batch and the footer. While the
//! run goes on, data is synced to disk at flushes (once a mebibyte has been
//! written since the last sync); at the end, what is left is synced on a
//! second thread while the footer is built, so that the recording's final
//! `fsync` has next to nothing to do.

use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::num::NonZeroUsize;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::thread::JoinHandle;
use std::time::Duration;

use rerun::StoreId;
use rerun::external::re_log_encoding::{
    CrateVersion, EncodeError, Encoder, EncodingOptions, MessageHeader, RrdFooter, RrdManifestBuilder,
    ToTransport,
};
use rerun::log::LogMsg;
use rerun::sink::{LogSink, SinkFlushError};

/// The SDK's on-disk encoding (what `FileSink` uses).
const ENCODING: EncodingOptions = EncodingOptions::PROTOBUF_COMPRESSED;

/// Messages that may wait for the writer before `send` blocks (as `FileSink`).
const QUEUE_LENGTH: usize = 1024;

/// Most messages taken off the queue to be encoded on every core at once.
const MOST_AT_ONCE: usize = 256;

/// Bytes written since the last sync that make a flush sync them to disk.
const SYNC_BYTES: u64 = 1 << 20;

/// What the sink hands its writer thread.
enum Command {
    Message(LogMsg),
    /// Write out everything before this; answer on the channel.
    Flush(mpsc::SyncSender<()>),
}

/// A command once encoded: ready to be written in order.
// Nearly every command is a message: boxing it would only add an allocation.
#[allow(clippy::large_enum_variant)]
enum Ready {
    Message(Encoded),
    Flush(mpsc::SyncSender<()>),
}

/// A message's frame payload and, for a data chunk of a recording with a
/// footer, the chunk as the manifest reads it.
struct Encoded {
    transport: <LogMsg as ToTransport>::Output,
    chunk: Option<(StoreId, re_sorbet::ChunkBatch)>,
}

/// State shared by the sink, its handle and its writer thread.
#[derive(Default)]
struct Shared {
    /// The run has ended: encode on every core.
    run_ended: AtomicBool,
    /// Why the writer stopped early (the file is then incomplete).
    failure: Mutex<Option<String>>,
}

impl Shared {
    fn failure(&self) -> Option<String> {
        self.failure.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }
}

/// A [`LogSink`] writing an `.rrd` file on a thread of its own; dropping it
/// writes the footer (unless left out) and waits for the thread.
pub(crate) struct RrdWriter {
    queue: Mutex<Option<mpsc::SyncSender<Command>>>,
    thread: Option<JoinHandle<()>>,
    shared: Arc<Shared>,
}

/// What the recording keeps of its file writer: a way to say the run has
/// ended, and to learn whether writing failed.
#[derive(Clone)]
pub(crate) struct RrdWriterHandle(Arc<Shared>);

impl RrdWriterHandle {
    /// The simulation has stopped stepping: from now on, queued messages
    /// are encoded on every core.
    pub(crate) fn run_ended(&self) {
        self.0.run_ended.store(true, Ordering::Release);
    }

    /// Why writing failed, if it did (the file is then incomplete).
    pub(crate) fn failure(&self) -> Option<String> {
        self.0.failure()
    }
}

impl RrdWriter {
    /// Create (truncate) `path` and start its writer thread; with `footer`,
    /// the footer's manifest is kept from chunk to chunk and written last.
    pub(crate) fn create(path: &Path, footer: bool) -> std::io::Result<(Self, RrdWriterHandle)> {
        let file = File::create(path)?;
        let writer = Writer::new(file, footer).map_err(std::io::Error::other)?;
        let shared = Arc::new(Shared::default());
        let (queue, commands) = mpsc::sync_channel(QUEUE_LENGTH);
        let thread = std::thread::Builder::new().name("rrd writer".into()).spawn({
            let shared = shared.clone();
            move || {
                if let Err(e) = writer.run(&commands, &shared.run_ended) {
                    *shared.failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(e.to_string());
                }
            }
        })?;
        let handle = RrdWriterHandle(shared.clone());
        Ok((Self { queue: Mutex::new(Some(queue)), thread: Some(thread), shared }, handle))
    }

    fn queue(&self) -> Option<mpsc::SyncSender<Command>> {
        self.queue.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    fn failed(&self) -> SinkFlushError {
        SinkFlushError::failed(self.shared.failure().unwrap_or_else(|| "the file writer stopped".to_string()))
    }
}

impl LogSink for RrdWriter {
    fn send(&self, msg: LogMsg) {
        // After a failure the writer is gone and the message is dropped; the
        // failure is reported by the next flush and when the recording finishes.
        if let Some(queue) = self.queue() {
            let _ = queue.send(Command::Message(msg));
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        let (done, flushed) = mpsc::sync_channel(1);
        let queued = self.queue().is_some_and(|queue| queue.send(Command::Flush(done)).is_ok());
        if !queued {
            return Err(self.failed());
        }
        match flushed.recv_timeout(timeout) {
            Ok(()) => Ok(()),
            Err(mpsc::RecvTimeoutError::Timeout) => Err(SinkFlushError::Timeout),
            Err(mpsc::RecvTimeoutError::Disconnected) => Err(self.failed()),
        }
    }

    fn defers_finalization_to_shutdown(&self) -> bool {
        true
    }
}

impl Drop for RrdWriter {
    fn drop(&mut self) {
        // The writer thread sees the queue close, writes the footer and ends.
        self.queue.lock().unwrap_or_else(|p| p.into_inner()).take();
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// The writer thread's state: the encoder over the file, and the footer's
/// manifests (one per store) when there is a footer.
struct Writer {
    encoder: Encoder<BufWriter<File>>,
    /// The same file, to sync it.
    file: File,
    manifests: Option<HashMap<StoreId, RrdManifestBuilder>>,
    unsynced: u64,
    threads: usize,
}

impl Writer {
    fn new(file: File, footer: bool) -> Result<Self, EncodeError> {
        let mut encoder =
            Encoder::new_eager(CrateVersion::LOCAL, ENCODING, BufWriter::new(file.try_clone()?))?;
        // The footer, if any, is built here from what this writer wrote.
        encoder.do_not_emit_footer();
        Ok(Self {
            encoder,
            file,
            manifests: footer.then(HashMap::new),
            unsynced: 0,
            threads: std::thread::available_parallelism().map_or(1, NonZeroUsize::get),
        })
    }

    /// Write what comes until the queue closes, then finish the file.
    fn run(mut self, commands: &mpsc::Receiver<Command>, run_ended: &AtomicBool) -> Result<(), EncodeError> {
        while let Ok(first) = commands.recv() {
            let mut taken = vec![first];
            let ended = run_ended.load(Ordering::Acquire);
            let threads = if ended {
                taken.extend(commands.try_iter().take(MOST_AT_ONCE - 1));
                self.threads
            } else {
                1
            };
            for ready in encode_all(taken, self.manifests.is_some(), threads)? {
                match ready {
                    Ready::Message(encoded) => self.write(encoded)?,
                    Ready::Flush(done) => {
                        // Once the run has ended, the footer comes next: the
                        // sync waits for it and goes beside its building.
                        self.flush(!ended)?;
                        let _ = done.send(());
                    }
                }
            }
        }
        self.finish()
    }

    fn write(&mut self, encoded: Encoded) -> Result<(), EncodeError> {
        // SAFETY: the contract is about the file's format, not memory: the
        // message must be encoded with the encoder's own settings, and it is
        // (`ENCODING.compression`, the encoder's, in `encode`). The footer
        // this turns off is built here instead, from the same spans.
        #[allow(unsafe_code)]
        let (span, uncompressed) =
            unsafe { self.encoder.append_transport_without_footer(&encoded.transport)? };
        self.unsynced += span.len + MessageHeader::ENCODED_SIZE_BYTES as u64;
        if let (Some(manifests), Some((store, chunk))) = (&mut self.manifests, encoded.chunk) {
            manifests.entry(store).or_default().append(&chunk, span, uncompressed)?;
        }
        Ok(())
    }

    /// Hand the buffered bytes to the file; with `sync`, to the disk too
    /// (once a mebibyte has come since the last sync).
    fn flush(&mut self, sync: bool) -> Result<(), EncodeError> {
        self.encoder.flush_blocking()?;
        if sync && self.unsynced >= SYNC_BYTES {
            self.file.sync_data()?;
            self.unsynced = 0;
        }
        Ok(())
    }

    /// The footer (the manifests of every store written), then the end of the
    /// stream; without a footer, the stream just ends (as `FileSink`'s).
    /// What was written before is synced to disk while the footer is built.
    fn finish(mut self) -> Result<(), EncodeError> {
        self.encoder.flush_blocking()?;
        let Self { encoder, file, manifests, .. } = &mut self;
        std::thread::scope(|scope| {
            let synced = scope.spawn(|| file.sync_data());
            match manifests.take() {
                Some(manifests) => {
                    let manifests = manifests
                        .into_iter()
                        .map(|(store, manifest)| Ok((store.clone(), manifest.build(store)?)))
                        .collect::<Result<_, EncodeError>>()?;
                    // SAFETY: as in `write`, a contract on the format: the
                    // footer must describe the chunks as written, and it is
                    // built from the spans the encoder returned for each of them.
                    #[allow(unsafe_code)]
                    unsafe {
                        encoder.finish_with_custom_footer(&RrdFooter { manifests })?;
                    }
                }
                None => encoder.finish()?,
            }
            synced.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
            Ok::<_, EncodeError>(())
        })?;
        self.encoder.flush_blocking()
    }
}

/// Encode `commands` in order, split between `threads` threads (this one
/// and `threads - 1` others).
fn encode_all(commands: Vec<Command>, footer: bool, threads: usize) -> Result<Vec<Ready>, EncodeError> {
    let encode_part =
        |part: Vec<Command>| part.into_iter().map(|c| encode(c, footer)).collect::<Result<Vec<_>, _>>();
    if threads < 2 || commands.len() < 2 {
        return encode_part(commands);
    }
    let size = commands.len().div_ceil(threads);
    let mut parts = Vec::with_capacity(threads);
    let mut rest = commands;
    while rest.len() > size {
        let tail = rest.split_off(size);
        parts.push(std::mem::replace(&mut rest, tail));
    }
    parts.push(rest);
    let mut parts = parts.into_iter();
    let first = parts.next().unwrap_or_default();
    std::thread::scope(|scope| {
        let others: Vec<_> = parts.map(|part| scope.spawn(move || encode_part(part))).collect();
        let mut ready = encode_part(first)?;
        for other in others {
            ready.extend(other.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))?);
        }
        Ok(ready)
    })
}

fn encode(command: Command, footer: bool) -> Result<Ready, EncodeError> {
    let msg = match command {
        Command::Message(msg) => msg,
        Command::Flush(done) => return Ok(Ready::Flush(done)),
    };
    let transport = msg.to_transport(ENCODING.compression)?;
    let chunk = match &msg {
        LogMsg::ArrowMsg(store, arrow) if footer => {
            Some((store.clone(), re_sorbet::ChunkBatch::try_from(&arrow.batch)?))
        }
        _ => None,
    };
    Ok(Ready::Message(Encoded { transport, chunk }))
}

#[cfg(test)]
mod tests {
    use std::future::Future as _;

    use rerun::external::re_log_encoding::RawRrdManifest;

    use super::*;

    /// A recording's messages: its store info, then chunks of scalars on a
    /// few entity paths (one per entity and flush), all of one store.
    fn messages(chunks: usize) -> Vec<LogMsg> {
        let (stream, storage) =
            rerun::RecordingStreamBuilder::new("rrd_writer_test").memory().expect("memory recording");
        for batch in 0..chunks.div_ceil(4) {
            for step in 0..10 {
                let t = (batch * 10 + step) as f64 * 0.01;
                stream.set_duration_secs("sim_time", t);
                for joint in 0..4 {
                    stream
                        .log(format!("joints/{joint}/angle"), &rerun::Scalars::single(t.sin() + joint as f64))
                        .unwrap();
                }
            }
            stream.flush_blocking().unwrap();
        }
        drop(stream);
        storage.take()
    }

    /// What the SDK's own encoder writes for `messages`, with or without the footer.
    fn sdk_bytes(messages: &[LogMsg], footer: bool) -> Vec<u8> {
        let mut encoder = Encoder::new_eager(CrateVersion::LOCAL, ENCODING, Vec::new()).unwrap();
        if !footer {
            encoder.do_not_emit_footer();
        }
        for msg in messages {
            encoder.append(msg).unwrap();
        }
        encoder.finish().unwrap();
        encoder.into_inner().unwrap()
    }

    fn temporary(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("serpens-rrd-writer-{}-{name}.rrd", std::process::id()))
    }

    /// What this writer writes for `messages` (flushed every 7), before or
    /// after the run has ended.
    fn written(messages: &[LogMsg], run_ended: bool, footer: bool) -> Vec<u8> {
        let path = temporary(&format!("{run_ended}-{footer}"));
        let (writer, handle) = RrdWriter::create(&path, footer).unwrap();
        if run_ended {
            handle.run_ended();
        }
        for (i, msg) in messages.iter().enumerate() {
            writer.send(msg.clone());
            if i % 7 == 6 {
                writer.flush_blocking(Duration::from_secs(60)).unwrap();
            }
        }
        drop(writer);
        assert_eq!(handle.failure(), None);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        bytes
    }

    /// The footer's manifests, read back as the viewer reads them.
    fn footer_of(bytes: &[u8]) -> HashMap<StoreId, RawRrdManifest> {
        let path = temporary("footer");
        std::fs::write(&path, bytes).unwrap();
        let file = File::open(&path).unwrap();
        let mut read = std::pin::pin!(rerun::external::re_log_encoding::read_rrd_footer(&file));
        // Reading a file completes at the first poll; no executor is needed.
        let mut context = std::task::Context::from_waker(std::task::Waker::noop());
        let std::task::Poll::Ready(footer) = read.as_mut().poll(&mut context) else { panic!("pending") };
        std::fs::remove_file(&path).unwrap();
        footer.unwrap().expect("a footer").manifests
    }

    #[test]
    fn the_file_is_what_the_sdk_encoder_writes() {
        let messages = messages(40);
        assert!(messages.iter().filter(|m| matches!(m, LogMsg::ArrowMsg(..))).count() >= 40);
        let stream = sdk_bytes(&messages, false);
        let sdk = sdk_bytes(&messages, true);
        assert_eq!(written(&messages, false, false), stream, "without a footer: the same bytes");
        assert_eq!(written(&messages, true, false), stream, "the same, encoded on every core");
        let expected = footer_of(&sdk);
        assert_eq!(expected.len(), 1);
        for run_ended in [false, true] {
            // The messages are the same bytes; the footer's manifest the
            // same table (its bytes vary from run to run, the SDK's too:
            // the order of Arrow metadata maps).
            let bytes = written(&messages, run_ended, true);
            assert!(
                bytes.starts_with(&stream) && bytes.len() > stream.len() + 1000,
                "run ended: {run_ended}"
            );
            let footer = footer_of(&bytes);
            assert_eq!(footer.len(), 1);
            for (store, manifest) in &footer {
                let sdk = &expected[store];
                assert_eq!(manifest.data, sdk.data, "manifest rows");
                // The recording's schema: the same fields, in no set order.
                let fields = |schema: &rerun::external::arrow::datatypes::Schema| {
                    let mut fields: Vec<_> = schema.fields().iter().cloned().collect();
                    fields.sort_by(|a, b| a.name().cmp(b.name()));
                    fields
                };
                assert_eq!(fields(&manifest.sorbet_schema), fields(&sdk.sorbet_schema));
                assert_eq!(manifest.sorbet_schema_sha256, sdk.sorbet_schema_sha256);
                assert_eq!(
                    manifest.data.num_rows(),
                    40 + 1,
                    "a row per chunk (and the recording's properties)"
                );
            }
        }
    }

    #[test]
    fn encoding_split_between_threads_keeps_the_order() {
        let messages = messages(12);
        let commands = |flush_every: usize| {
            let mut commands = Vec::new();
            for (i, msg) in messages.iter().enumerate() {
                commands.push(Command::Message(msg.clone()));
                if i % flush_every == 0 {
                    commands.push(Command::Flush(mpsc::sync_channel(1).0));
                }
            }
            commands
        };
        let shape = |ready: Vec<Ready>| -> Vec<Option<<LogMsg as ToTransport>::Output>> {
            ready
                .into_iter()
                .map(|r| match r {
                    Ready::Message(encoded) => Some(encoded.transport),
                    Ready::Flush(_) => None,
                })
                .collect()
        };
        let one = shape(encode_all(commands(5), true, 1).unwrap());
        assert_eq!(one.len(), messages.len() + messages.len().div_ceil(5));
        for threads in [2, 3, 7, 64] {
            assert_eq!(shape(encode_all(commands(5), true, threads).unwrap()), one, "{threads} threads");
        }
    }

    #[test]
    fn a_full_disk_fails_the_flush_and_says_why() {
        let (writer, handle) = RrdWriter::create(Path::new("/dev/full"), true).unwrap();
        for msg in messages(8) {
            writer.send(msg);
        }
        let flushed = writer.flush_blocking(Duration::from_secs(60));
        let why = flushed.expect_err("nothing can be written to /dev/full").to_string();
        assert!(why.contains("No space left on device"), "{why}");
        // Later messages are dropped, not blocked on; the failure stays.
        writer.send(messages(1).remove(0));
        drop(writer);
        assert!(handle.failure().is_some_and(|f| f.contains("No space left")), "{:?}", handle.failure());
    }
}
