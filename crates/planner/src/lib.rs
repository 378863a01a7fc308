//! # trackplan-planner: the fastest tracked path, exact and proven
//!
//! The planning problem of `docs/model.md` on a graph that knows nothing of radio: a directed
//! multigraph ([`Graph`]) whose moves carry a duration `t_e` in seconds (> 0), a success score
//! `s_e = 1 - P_e` in [0, 1], a message weight `n_e > 0` (`n_e = t_e / T` for a message period
//! T) and an energy `energy_j >= 0`; several moves may join two nodes (one per speed). A
//! [`Problem`] adds an origin `o`, a destination `d`, a threshold `delta` in (0, 1] and,
//! optionally, an energy budget `E` and a gap limit `G` with an outage threshold `L`. Among
//! **elementary** o-d paths (each node at most once), find one of least total time with
//!
//! - `sum n_e ((1 - P_e) - delta) >= 0` (the expected delivery ratio `sum n_e s_e / sum n_e` is
//!   at least delta; with equal `n_e` this is the paper's mean-score constraint, eq. 1f),
//! - `sum energy_j <= E`,
//! - every run of consecutive moves with loss `1 - s_e >= L` lasting at most `G` seconds (an
//!   outage-duration constraint after Zhang and Zhang, "Trajectory design for
//!   cellular-connected UAV under outage duration constraint", arXiv:1901.04286),
//!
//! or prove that none exists. Every answer reports its time, delivery ratio, energy and
//! longest gap ([`Path`]).
//!
//! - [`shortest_path`]: Dijkstra on time, the paper's baseline (deterministic tie-breaks).
//! - [`solve()`]: the exact search, answering [`Status::Optimal`], [`Status::Infeasible`] with an
//!   [`InfeasibleReason`], or [`Status::BudgetExhausted`] with the best path found and a proven
//!   lower bound.
//! - [`check_path`]: an independent checker of every constraint of any returned path.
//! - [`Instance`]: a planning instance as plain data (node ids, moves, o, d, delta, budgets),
//!   validated and turned into a [`Graph`] and [`Problem`]; its JSON file is the domain
//!   library's. [`write_lp`] / [`write_lp_paper`]: the ILPs of an instance.
//! - [`memory`]: the sizes of the planner's graph and tables, for callers that refuse work too
//!   large for the machine.
//!
//! Seeded synthetic instances (flat hex grids; layered grids with several speeds and a battery)
//! for the tests and benchmarks are the dev-only crate `trackplan-synth`.
//!
//! ## The exactness contract
//!
//! Every prune uses an upper bound on what any elementary completion can
//! collect, or a lower bound on what it must spend; the cap levels are lower bounds; hence
//! `Optimal` and `Infeasible` are proofs (up to the tolerances [`FEAS_TOL`] = 1e-9 on the
//! delivery constraint, 1e-9 relative on energy and gap, and 1e-7 on prunes, which only make
//! pruning more cautious; dominance compares with 1e-12 relative, for sums of the same moves
//! in another order). With equal message weights, no energy budget and no gap limit the
//! search is the original single-resource one, with the same answers.
//!
//! ## Complexity
//!
//! Preprocessing O(k (n + m) log n) for the Dijkstra passes, O(H m) for H DP
//! layers (hop table) or K layers (time table, `K = (cap - tau(o)) / step`), O(2^12 * 144) for
//! Held-Karp; the search is exponential in the worst case (the
//! problem is strongly NP-hard: a Hamiltonian path reduces to it). It is fast when the walk
//! bound is nearly tight, slow when coverage comes in small patches far apart (delta near 1):
//! then the budget returns the heuristic's path and a bound.
//!
//! ## Where the method is
//!
//! The method (screens, completion bounds, the deepening levels, the heuristic, the tie passes)
//! and why each piece is there: the solver module's documentation (`solve.rs`), each bound in
//! its own module (`bounds`, `hops`, `units`, `search`, `heur`, `ties`). `docs/planner-notes.md`
//! keeps the experiments behind the choices and the commands that measure them.
//!
//! Architecture invariant: the library prints nothing and touches no files; single-threaded.

// Libraries print nothing and touch no files (ARCHITECTURE.md); `crates/clippy.toml` lists the
// file functions these deny.
#![deny(
    clippy::print_stdout,
    clippy::print_stderr,
    clippy::disallowed_methods,
    clippy::disallowed_types
)]
#![deny(missing_docs)]

mod bounds;
mod clock;
mod dijkstra;
mod graph;
mod heur;
mod hops;
mod instance;
mod lp;
pub mod memory;
mod path;
mod problem;
mod search;
mod solve;
mod ties;
mod units;

// The unit tests build grids with the dev-only crate `trackplan-synth`, compiled from its source
// into this crate so that its instances are this crate's `Instance` (a dev-dependency would be a
// second copy of the planner's types); in that file `trackplan_planner` names this crate.
#[cfg(test)]
extern crate self as trackplan_planner;
#[cfg(test)]
#[allow(dead_code)]
#[path = "../../synth/src/lib.rs"]
mod synth;

pub use clock::CancelFlag;
pub use dijkstra::shortest_path;
pub use graph::{Graph, Move, MoveId, NodeId, PlanError};
pub use instance::{Instance, InstanceError, InstanceGap, InstanceMove, InstanceNode};
pub use lp::{write_lp, write_lp_paper};
pub use path::{check_path, Path, PathDefect};
pub use problem::{Problem, Ties, DEFAULT_OUTAGE_LOSS, FEAS_TOL};
pub use solve::{solve, solve_since, Budget, InfeasibleReason, Solution, Stats, Status, TieProof};
