//! Long calls: the work runs on a worker thread with the GIL released, and the calling thread
//! waits for it, returning to Python every [`POLL`] to run signal handlers (`py.check_signals()`),
//! so that Ctrl-C raises `KeyboardInterrupt` at once.
//!
//! What the interrupt stops depends on the work: a sweep is cancelled between layouts (the
//! `cancel` callback sets its flag and the caller waits for the layouts under way); a single plan
//! or coverage map has no cancel point in the library, so its worker goes on until the work ends
//! (a plan stops at its time or label budget) and the result is dropped.
//!
//! Workers are kept and reused (a few idle ones at most): a new thread per call would cost a
//! thread start and, worse, a fresh allocator arena whose pages are faulted in again on every
//! call, which is measurable on the demo (a plan of about a millisecond).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Mutex;
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// How often the waiting thread checks for signals.
pub const POLL: Duration = Duration::from_millis(50);

/// Idle workers kept for later calls.
const MAX_IDLE: usize = 4;

type Job = Box<dyn FnOnce() + Send>;

/// The idle workers, each waiting on its channel, and the process they belong to (a child made
/// by `fork` has none of its parent's threads, so it must not wait for them).
static IDLE: Mutex<(u32, Vec<mpsc::Sender<Job>>)> = Mutex::new((0, Vec::new()));

/// What to do with the worker when the caller is interrupted.
pub enum OnInterrupt<'a> {
    /// Leave it running; its result is dropped.
    Detach,
    /// Call this (which asks the work to stop), then wait for the work to end.
    CancelAndJoin(&'a dyn Fn()),
}

/// Runs `job` on an idle worker, or on a new one.
fn submit(job: Job) -> std::io::Result<()> {
    let pid = std::process::id();
    let idle = IDLE
        .lock()
        .map(|mut idle| {
            if idle.0 != pid {
                *idle = (pid, Vec::new());
            }
            idle.1.pop()
        })
        .unwrap_or(None);
    let job = match idle {
        Some(worker) => match worker.send(job) {
            Ok(()) => return Ok(()),
            Err(mpsc::SendError(job)) => job,
        },
        None => job,
    };
    let (tx, rx) = mpsc::channel::<Job>();
    std::thread::Builder::new()
        .name("trackplan-worker".into())
        .spawn(move || {
            let mut next = Some(job);
            while let Some(job) = next {
                job();
                match IDLE.lock() {
                    Ok(mut idle) if idle.0 == pid && idle.1.len() < MAX_IDLE => {
                        idle.1.push(tx.clone())
                    }
                    _ => return,
                }
                next = rx.recv().ok();
            }
        })
        .map(|_| ())
}

/// Runs `work` on a worker thread with the GIL released; raises `KeyboardInterrupt` (or whatever
/// a signal handler raises) if a signal arrives first.
pub fn run<T, F>(py: Python<'_>, on_interrupt: OnInterrupt<'_>, work: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let (tx, rx) = mpsc::sync_channel(1);
    submit(Box::new(move || {
        let _ = tx.send(catch_unwind(AssertUnwindSafe(work)));
    }))
    .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
    let mut rx = rx;
    loop {
        // The receiver is `Send` but not `Sync`: it moves into the detached closure and back.
        let (received, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match received {
            Ok(Ok(value)) => return Ok(value),
            Ok(Err(panic)) => return Err(panicked(panic)),
            Err(RecvTimeoutError::Timeout) => {
                if let Err(signal) = py.check_signals() {
                    if let OnInterrupt::CancelAndJoin(cancel) = on_interrupt {
                        cancel();
                        let _ = py.detach(move || rx.recv());
                    }
                    return Err(signal);
                }
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "trackplan: internal error: the worker ended without a result",
                ))
            }
        }
    }
}

fn panicked(payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let why = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string());
    PyRuntimeError::new_err(format!("trackplan: internal error: {why}"))
}
