//! trackplan: plans UAV flights that stay trackable over terrestrial wireless networks.
//!
//! A drone flies from O to D and reports its position every `T` seconds over the base stations below
//! it. trackplan cuts the area into hexagonal Area Units (AUs), estimates each AU's packet loss from
//! the stations, and finds the fastest path whose expected ratio of delivered position messages is at
//! least delta, proven optimal (or proven infeasible), beside the shortest path.
//!
//! The pipeline (see `ARCHITECTURE.md`; the model is `docs/model.md`):
//!
//! ```text
//! Scenario --> HexGrid --> CoverageMap --> PlanningGraph --> Plan --> files (formats, maps, missions)
//! scenario     hex         coverage        layered, graph    plan     formats, maps, missions
//! ```
//!
//! - [`scenario`]: a [`scenario::RawScenario`] (TOML, a [`scenario::Preset`], a station file through
//!   [`stations`]) validated into a [`scenario::Scenario`];
//! - [`hex`]: the hexagonal AUs ([`hex::HexGrid`]), the one place that converts metres to AUs;
//! - [`coverage`]: each AU's best server, SINR, MCS and loss, through the formulas of [`radio`];
//! - [`pipeline`]: [`pipeline::Prepared`] (grid and loss maps) and [`pipeline::Prepared::plan`], the
//!   one planning path of every front end; [`layered`] builds the [`graph::PlanningGraph`] (nodes
//!   and moves that know their AU, layer, kind and speed); [`plan`] is what a plan reports;
//! - [`budgets`]: the front ends' default budgets and the rule for user limits;
//! - [`planner`]: the exact constrained search, which knows nothing of radio;
//! - [`formats`], [`maps`]: the output files as strings and the pictures' inputs;
//! - [`simulate`], [`sweep`]: Monte Carlo flights and the paper's experiments;
//! - [`calibrate`]: the cellular model's path-loss offset and shadowing fitted to measurement logs.
//!
//! The library prints nothing and touches no files: only the `trackplan` binary does I/O.
//!
//! Planning the demo from Rust:
//!
//! ```
//! use trackplan::pipeline::{PlanRequest, Prepared};
//! use trackplan::scenario::{Preset, Scenario};
//!
//! let scenario = Scenario::preset(Preset::Demo, 25, 11)?;
//! let prepared = Prepared::new(scenario);
//! let plan = prepared.plan(&PlanRequest::new().with_delta(0.9)?)?;
//! let planned = plan.planned().expect("the demo has a path at delta 0.9");
//! assert!(planned.delivery_ratio >= 0.9);
//! assert!(planned.length_m >= plan.shortest().unwrap().length_m);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// Libraries print nothing and touch no files (ARCHITECTURE.md); `crates/clippy.toml` lists the
// file functions these deny.
#![deny(
    clippy::print_stdout,
    clippy::print_stderr,
    clippy::disallowed_methods,
    clippy::disallowed_types
)]
#![deny(missing_docs)]

pub mod airspace;
pub mod budgets;
pub mod buildings;
pub mod calibrate;
pub mod cellular;
pub mod coverage;
pub mod energy;
pub mod formats;
pub mod graph;
pub mod instance_file;
pub mod layered;
pub mod lossmap;
pub mod maps;
pub mod memory;
pub mod missions;
pub mod networks;
pub mod obstruction;
pub mod pipeline;
pub mod plan;
pub mod probe;
pub mod scenario;
pub mod simulate;
pub mod stations;
pub mod stop;
pub mod sweep;
pub mod terrain;

pub use trackplan_geo as geo;
pub use trackplan_hex as hex;
pub use trackplan_planner as planner;
pub use trackplan_radio as radio;
pub use trackplan_render as render;
