//! What the domain's work keeps in memory, estimated before anything large is allocated, so that
//! a front end can refuse work too large for the machine: the loss map and the planning graph (by
//! the sizes of their types), the bytes per AU of the output formats (measured, the largest seen,
//! rounded up), and the number of AUs of a scenario's grid. The grid itself is
//! [`trackplan_hex::HexGrid::BYTES_PER_AU`], the planner's tables `trackplan_planner::memory`.

use std::mem::size_of;

use trackplan_hex::{HexGrid, NEIGHBOUR_OFFSETS};

use crate::coverage::AuCoverage;
use crate::graph::{GraphMove, GraphNode};
use crate::scenario::Scenario;

/// Bytes per AU of the coverage CSV ([`crate::formats::coverage_csv`]).
pub const COVERAGE_CSV_BYTES_PER_AU: u64 = 180;
/// Bytes per AU of the JSON loss map ([`crate::formats::coverage_json`]).
pub const COVERAGE_JSON_BYTES_PER_AU: u64 = 340;

/// At least the number of AUs of the scenario's grid, without building it.
pub fn au_count(scenario: &Scenario) -> u64 {
    let area = scenario.area();
    HexGrid::count_bound(area.width_m, area.height_m, area.au_radius_m, area.au_set)
}

/// Moves per node of the planning graph at most: one to each of the six neighbours at each of
/// `speeds` speeds, and with several `layers` a climb and a descent.
pub fn moves_per_node(layers: u64, speeds: u64) -> u64 {
    NEIGHBOUR_OFFSETS.len() as u64 * speeds.max(1) + if layers > 1 { 2 } else { 0 }
}

/// Bytes of a loss map of `nodes` AU-layers (one [`AuCoverage`] each).
pub fn loss_map_bytes(nodes: u64) -> u64 {
    nodes * size_of::<AuCoverage>() as u64
}

/// Bytes of a planning graph ([`crate::graph::PlanningGraph`]) of `nodes` nodes and `moves`
/// moves.
pub fn planning_graph_bytes(nodes: u64, moves: u64) -> u64 {
    nodes * size_of::<GraphNode>() as u64 + moves * size_of::<GraphMove>() as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{PlanRequest, Prepared};
    use crate::scenario::Preset;

    #[test]
    fn the_estimate_counts_every_au_and_move_of_the_paper_graph() {
        let scenario = Scenario::preset(Preset::Paper, 5, 1).unwrap();
        let aus = au_count(&scenario);
        let prepared = Prepared::new(scenario);
        let graph = prepared.planning_graph(&PlanRequest::new()).unwrap();
        assert!(aus >= prepared.grid().len() as u64);
        assert!(aus * moves_per_node(1, 1) >= graph.moves().len() as u64);
        assert_eq!(moves_per_node(4, 3), 20);
    }
}
