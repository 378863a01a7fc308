//! What the planner keeps in memory, estimated before a graph is built, so that a caller can
//! refuse work too large for the machine. The figures are the sizes of the planner's tables per
//! node and per move, rounded up, and the caps of the tables that grow on demand; measured peak
//! resident memory stayed below them (the README, "Exit codes, outputs and limits").

/// Bytes per move of the graph (adjacency, costs and scores) and of its copy while built.
pub const GRAPH_BYTES_PER_MOVE: u64 = 80;
/// Bytes per node of the per-node tables (distances, bounds, labels' heads, id index).
pub const BYTES_PER_NODE: u64 = 324;
/// The tables for moves of several durations, at their largest: the time table (32 M entries of
/// 20 bytes in its exact configuration, [`crate::units`]; 6 M in the others), the dominance cache
/// (12 MB) and the labels kept per node in the levels near the shortest time (2^18 of 32 bytes,
/// in per-node vectors of at least four, with their headers: under 64 MiB).
pub const SEVERAL_DURATIONS_TABLE_BYTES: u64 = 720 << 20;
/// The hop table at its largest (it grows by layers of hop slack as the search needs them, up to
/// 256 MiB and one layer, or 20 bytes per node and layer when every layer fits).
pub const HOP_TABLE_MAX_BYTES: u64 = (256 << 20) + (32 << 20);
/// Bytes per entry (node and layer) of the hop table stored exactly.
pub const HOP_TABLE_BYTES_PER_ENTRY: u64 = 20;
/// Bytes per move of the hop table's own adjacency (head, units, weight).
pub const HOP_TABLE_BYTES_PER_MOVE: u64 = 16;
/// Bytes per move of the per-move arrays of the bounds and the heuristic with moves of several
/// durations (measured: 5 km x 5 km at a = 10 m, 4 layers x 3 speeds, 7.3 M moves, peaks at
/// 1.43 GB at delta 0.5 and 1.94 GB at delta 0.9 within 20 s), plus the time table's reduced
/// time and class per move (9 bytes) and their residues while it picks its classes (8 bytes),
/// and the exact configuration's unit counts per move (32 bytes, and 24 more while it finds them).
pub const SEVERAL_DURATIONS_BYTES_PER_MOVE: u64 = 137;
/// Bytes of one LP model ([`crate::write_lp`], [`crate::write_lp_paper`]) per node of a
/// hexagonal grid (six moves a node): the largest measured, rounded up.
pub const LP_BYTES_PER_AU: u64 = 900;

/// The planner's peak memory on a graph of `nodes` nodes and `moves` moves, in named parts
/// (bytes): the graph and per-node tables, the hop table, and, when the moves have several
/// durations (`several_durations`: several speeds, or layers), the time table, dominance cache
/// and per-move bounds.
pub fn estimate_bytes(nodes: u64, moves: u64, several_durations: bool) -> Vec<(&'static str, u64)> {
    let mut parts = vec![
        (
            "planner graph and tables",
            moves * GRAPH_BYTES_PER_MOVE + nodes * BYTES_PER_NODE,
        ),
        (
            "planner hop table",
            HOP_TABLE_MAX_BYTES.min(
                (nodes + 2)
                    .saturating_mul(nodes)
                    .saturating_mul(HOP_TABLE_BYTES_PER_ENTRY),
            ) + moves * HOP_TABLE_BYTES_PER_MOVE,
        ),
    ];
    if several_durations {
        parts.push((
            "planner time table, dominance cache and per-move bounds",
            SEVERAL_DURATIONS_TABLE_BYTES + moves * SEVERAL_DURATIONS_BYTES_PER_MOVE,
        ));
    }
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hop_table_is_capped_and_several_durations_add_their_tables() {
        let total = |parts: &[(&str, u64)]| parts.iter().map(|p| p.1).sum::<u64>();
        let small = estimate_bytes(10, 60, false);
        assert_eq!(small[1].1, 12 * 10 * 20 + 60 * 16, "every layer fits");
        let big = estimate_bytes(1_000_000, 6_000_000, false);
        assert_eq!(big[1].1, HOP_TABLE_MAX_BYTES + 6_000_000 * 16, "capped");
        let several = estimate_bytes(1_000_000, 6_000_000, true);
        assert_eq!(several.len(), 3);
        assert!(total(&several) > total(&big) + SEVERAL_DURATIONS_TABLE_BYTES);
    }
}
