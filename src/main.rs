//! The `trackplan` command: flags, files and exit codes. The work is done by the library.
//!
//! Exit codes (`cli::exit`, the README): 0 success (a proven infeasible plan included);
//! 1 an I/O or environment failure naming the file; 2 bad input (a malformed file, a value out of
//! range, an unknown field, a bad flag); 3 a resource limit (memory, time budget); 128 + the signal
//! when interrupted.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    cli::output::install_signal_cleanup();
    cli::exit::exit_code(cli::run(args))
}
