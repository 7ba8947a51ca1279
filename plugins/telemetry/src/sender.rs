//! How columns leave: the timeline they are on, a column taken for sending,
//! and the thread that turns taken columns into chunks and sends them.
//!
//! Building a chunk is the SDK's work: a row id per row, the Arrow arrays,
//! a sanity check. Done on the simulation's thread it stalls a step at
//! every send (tens of milliseconds for a batch of a few seconds); here the
//! simulation only moves its columns into a [`ColumnSend`] and goes on. The
//! sends run in the order they were submitted; [`ColumnSender::wait`] is a
//! barrier (everything submitted before it has been sent) and
//! [`ColumnSender::close`] sends the rest and ends the thread, which lets go
//! of its handle on the recording stream (the file is finished only when
//! every handle is gone).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::thread::JoinHandle;

use rerun::RecordingStream;
/// The timeline every sample is on (seconds of simulated time).
pub const TIMELINE: &str = "sim_time";

/// Move a column out for sending, leaving an empty one of the same capacity:
/// the next batch fills it without growing it step by step.
pub(crate) fn take_column<T>(column: &mut Vec<T>) -> Vec<T> {
    let capacity = column.len();
    std::mem::replace(column, Vec::with_capacity(capacity))
}

/// One deferred send: columns moved off a recorder, turned into a chunk and
/// sent by the sender thread.
pub(crate) type ColumnSend = Box<dyn FnOnce(&RecordingStream) -> rerun::RecordingStreamResult<()> + Send>;

enum Job {
    Sends(Vec<ColumnSend>),
    /// Answered, with the first error since the last answer, once every
    /// earlier job is done.
    Barrier(mpsc::SyncSender<Option<String>>),
}

/// Sends [`ColumnSend`]s on a thread of its own (or, if that thread cannot
/// be started, at once on the caller's).
pub(crate) struct ColumnSender {
    stream: RecordingStream,
    queue: Option<mpsc::Sender<Job>>,
    thread: Option<JoinHandle<Option<String>>>,
    /// Jobs of sends submitted and not yet written out (the thread flushes
    /// the stream after each, so this counts down only once the sink has them).
    pending: Arc<AtomicUsize>,
    /// The first error of sends made on the caller's thread.
    inline_error: Option<String>,
}

impl ColumnSender {
    pub(crate) fn new(stream: RecordingStream) -> Self {
        let (queue, jobs) = mpsc::channel::<Job>();
        let worker = stream.clone();
        let pending = Arc::new(AtomicUsize::new(0));
        let done = pending.clone();
        let thread = std::thread::Builder::new()
            .name("serpens-telemetry".into())
            .spawn(move || {
                let mut first_error = None;
                for job in jobs {
                    match job {
                        Job::Sends(sends) => {
                            for send in sends {
                                if let Err(e) = send(&worker) {
                                    first_error.get_or_insert_with(|| e.to_string());
                                }
                            }
                            // Written out (encoded, in the file or on the wire) before it counts as done.
                            if let Err(e) = worker.flush_blocking() {
                                first_error.get_or_insert_with(|| e.to_string());
                            }
                            done.fetch_sub(1, Ordering::Release);
                        }
                        Job::Barrier(answer) => {
                            let _ = answer.send(first_error.take());
                        }
                    }
                }
                first_error
            })
            .ok();
        let queue = thread.is_some().then_some(queue);
        Self { stream, queue, thread, pending, inline_error: None }
    }

    /// Queue `sends` (in order after everything queued before).
    pub(crate) fn submit(&mut self, sends: Vec<ColumnSend>) {
        if sends.is_empty() {
            return;
        }
        let job = match &self.queue {
            Some(queue) => {
                self.pending.fetch_add(1, Ordering::Relaxed);
                match queue.send(Job::Sends(sends)) {
                    Ok(()) => return,
                    // The thread is gone (it panicked): send here instead.
                    Err(mpsc::SendError(job)) => {
                        self.pending.fetch_sub(1, Ordering::Relaxed);
                        job
                    }
                }
            }
            None => Job::Sends(sends),
        };
        let Job::Sends(sends) = job else { return };
        for send in sends {
            if let Err(e) = send(&self.stream) {
                self.inline_error.get_or_insert_with(|| e.to_string());
            }
        }
    }

    /// Whether everything submitted so far is written out: the thread is idle.
    pub(crate) fn is_idle(&self) -> bool {
        self.pending.load(Ordering::Acquire) == 0
    }

    /// Wait until everything submitted so far is sent; the first error since the last wait.
    pub(crate) fn wait(&mut self) -> Option<String> {
        let (answer, answered) = mpsc::sync_channel(1);
        let sent = self.queue.as_ref().is_some_and(|q| q.send(Job::Barrier(answer)).is_ok());
        let worker_error = if sent { answered.recv().ok().flatten() } else { None };
        self.inline_error.take().or(worker_error)
    }

    /// Send the rest and end the thread; the first error not yet reported.
    pub(crate) fn close(&mut self) -> Option<String> {
        self.queue = None;
        let worker_error = self.thread.take().and_then(|t| t.join().ok().flatten());
        self.inline_error.take().or(worker_error)
    }
}

impl Drop for ColumnSender {
    fn drop(&mut self) {
        self.close();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_taken_column_leaves_its_capacity_behind() {
        let mut column: Vec<f64> = (0..300).map(f64::from).collect();
        let taken = take_column(&mut column);
        assert_eq!(taken.len(), 300);
        assert!(column.is_empty() && column.capacity() >= 300);
    }
}
