//! The `trackplan` binary's integration tests: one test binary, a module per area. Every test runs
//! the real binary (`common::BIN`) or its web server.
//!
//! Run one area with `cargo test --release --test cli AREA::` (e.g. `golden::`, `serve::`).

mod common;

mod calibrate;
mod cellular;
mod commands;
mod flight;
mod front_ends;
mod fuzz;
mod geo;
mod golden;
mod missions;
mod safety;
mod serve;
#[cfg(target_os = "linux")]
mod serve_hardening;
mod sweep;
mod sweep_journal_fuzz;
mod terrain;
