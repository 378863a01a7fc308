//! The heuristic dive: a depth-first search for a first feasible path when the heuristic's
//! repairs found none. It runs the exact search's level machinery ([`crate::search::run_level`]
//! in [`Mode::Dive`]) with another branch order: while the slack is short it stays on positive
//! moves and follows walls (fewest free neighbours first), sweeping covered regions; off them it
//! heads for the most promising clusters (largest cluster bound); it never enters a node that
//! would wall the path off from d, and stops at its first path. The branch rules of the dive
//! (its order and walls) are part of the level machinery, in [`crate::search`].

use crate::path::Path;
use crate::search::{run_level, Ctx, Meter, Mode};

/// Runs the dive with at most `labels` labels (and the caller's time budget); a path found
/// becomes the incumbent. Returns the labels used.
pub(crate) fn run(
    ctx: &mut Ctx,
    best: &mut Option<Path>,
    meter: &Meter,
    labels: u64,
    visited: &mut [bool],
) -> u64 {
    let mut dive = Meter {
        start: meter.start,
        labels: 0,
        until: meter.until.clone(),
        max_labels: Some(labels),
        exhausted: false,
    };
    let dive_cap = (ctx.n_rel as f64) * ctx.cmax;
    let hmax = ctx.hops_allowed(dive_cap).min(ctx.table.max_height());
    // the full height can take seconds on a large graph: it stops at the deadline
    ctx.grow_table(hmax, meter.deadline());
    run_level(ctx, dive_cap, best, &mut dive, visited, Mode::Dive);
    dive.labels
}
