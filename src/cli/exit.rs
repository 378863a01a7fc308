//! The exit codes of `trackplan`, one table for every command (see the README, "Exit codes, outputs and limits").
//!
//! | code | meaning |
//! |------|---------|
//! | 0    | success, including a proven infeasible plan and a plan whose search budget ran out |
//! | 1    | an I/O or environment failure: the message names the file (or standard output) |
//! | 2    | bad input: a malformed, binary or oversized file, a value out of range, a bad flag, an output that is an input or a folder |
//! | 3    | a resource limit: the work would need more memory than allowed, or the time budget ran out before a plan could be made |
//! | 129, 130, 143 | interrupted by SIGHUP, SIGINT, SIGTERM (temporary files removed) |
//!
//! A closed pipe on standard output (`trackplan ... | head`) is not an error (0).

use std::fmt;
use std::process::ExitCode;

use super::files::BadInput;

/// Success (including a proven infeasible plan).
pub const SUCCESS: u8 = 0;
/// An I/O or environment failure.
pub const IO_FAILURE: u8 = 1;
/// Bad input.
pub const BAD_INPUT: u8 = 2;
/// A resource limit (memory, time budget).
pub const RESOURCE_LIMIT: u8 = 3;

/// The work would exceed a resource limit (memory or time); the message gives the estimate, the
/// limit and the option that raises it. Exits with [`RESOURCE_LIMIT`].
#[derive(Debug)]
pub struct ResourceLimit(pub String);

impl fmt::Display for ResourceLimit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ResourceLimit {}

/// Wraps a message as a resource-limit error.
pub fn limit(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(ResourceLimit(message.into()))
}

/// The exit code of an error, and whether it is to be reported (a closed pipe is not).
pub fn code_of(err: &anyhow::Error) -> (u8, bool) {
    if err.chain().any(|e| {
        e.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    }) {
        return (SUCCESS, false);
    }
    if err.chain().any(|e| e.is::<BadInput>()) {
        (BAD_INPUT, true)
    } else if err.chain().any(|e| e.is::<ResourceLimit>()) {
        (RESOURCE_LIMIT, true)
    } else {
        (IO_FAILURE, true)
    }
}

/// The process exit code of a command's result, reporting the error on standard error.
pub fn exit_code(result: anyhow::Result<()>) -> ExitCode {
    use std::io::Write;
    match result {
        Ok(()) => ExitCode::from(SUCCESS),
        Err(err) => {
            let (code, report) = code_of(&err);
            if report {
                let _ = writeln!(std::io::stderr(), "trackplan: error: {err:#}");
            }
            ExitCode::from(code)
        }
    }
}
