//! Long calls: the work runs on a worker thread with the GIL released, and the calling thread
//! waits for it, returning to Python every [`POLL`] to run signal handlers (`py.check_signals()`),
//! so that Ctrl-C raises `KeyboardInterrupt` at once.
//!
//! What the interrupt stops depends on the work: a sweep is cancelled between layouts (the
//! `cancel` callback sets its flag and the worker is joined); a single plan or coverage map has no
//! cancel point in the library, so its worker thread is left to finish on its own (a plan stops at
//! its time or label budget) and its result is dropped.

use std::sync::mpsc::{self, RecvTimeoutError};
use std::thread::JoinHandle;
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// How often the waiting thread checks for signals.
pub const POLL: Duration = Duration::from_millis(50);

/// What to do with the worker when the caller is interrupted.
pub enum OnInterrupt<'a> {
    /// Leave it running; its result is dropped.
    Detach,
    /// Call this (which asks the worker to stop), then wait for the worker to end.
    CancelAndJoin(&'a dyn Fn()),
}

/// Runs `work` on a new thread with the GIL released; raises `KeyboardInterrupt` (or whatever a
/// signal handler raises) if a signal arrives first.
pub fn run<T, F>(py: Python<'_>, on_interrupt: OnInterrupt<'_>, work: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let (tx, rx) = mpsc::sync_channel(1);
    let handle = std::thread::Builder::new()
        .name("trackplan-work".into())
        .spawn(move || {
            let _ = tx.send(work());
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
    let mut rx = rx;
    loop {
        // The receiver is `Send` but not `Sync`: it moves into the detached closure and back.
        let (received, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match received {
            Ok(value) => {
                let _ = handle.join();
                return Ok(value);
            }
            Err(RecvTimeoutError::Timeout) => {
                if let Err(signal) = py.check_signals() {
                    if let OnInterrupt::CancelAndJoin(cancel) = on_interrupt {
                        cancel();
                        let _ = py.detach(|| handle.join());
                    }
                    return Err(signal);
                }
            }
            Err(RecvTimeoutError::Disconnected) => return Err(panicked(handle)),
        }
    }
}

fn panicked(handle: JoinHandle<()>) -> PyErr {
    let why = match handle.join() {
        Err(payload) => payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string()),
        Ok(()) => "the worker ended without a result".to_string(),
    };
    PyRuntimeError::new_err(format!("trackplan: internal error: {why}"))
}
