//! The planning graph: a directed multigraph in compressed sparse row (CSR) form. Each move
//! carries a duration in seconds (> 0), a success score in [0, 1] (score = 1 - P_e, the
//! probability that a position message sent during the move is delivered), a message weight
//! `n_e > 0` (the number of messages sent during the move) and an energy in joules (>= 0).
//! Several moves may join the same two nodes (one per speed, say).
//!
//! Architecture invariant: the graph knows nothing of radio or geometry.

use std::fmt;
use thiserror::Error;

/// A node of the planning graph: an index in `0..n_nodes`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeId(pub usize);

impl NodeId {
    /// The index of the node.
    pub fn index(self) -> usize {
        self.0
    }
}

impl fmt::Display for NodeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A move of the planning graph: its position in the slice given to [`Graph::from_moves`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct MoveId(pub usize);

impl MoveId {
    /// The index of the move in the input slice.
    pub fn index(self) -> usize {
        self.0
    }
}

impl fmt::Display for MoveId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// One directed move `from -> to` of the planning graph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Move {
    /// Tail node.
    pub from: NodeId,
    /// Head node.
    pub to: NodeId,
    /// Duration of the move in seconds (the delay c_e of the objective); finite and > 0.
    pub cost_s: f64,
    /// Success score s_e = 1 - P_e in [0, 1].
    pub score: f64,
    /// Messages sent during the move, `n_e = t_e / T` for a message period T; finite and > 0.
    /// The delivery ratio of a path is `sum n_e s_e / sum n_e`.
    pub messages: f64,
    /// Energy drawn by the move in joules; finite and >= 0.
    pub energy_j: f64,
}

impl Move {
    /// A move of the flat model: one message, no energy.
    pub fn flat(from: usize, to: usize, cost_s: f64, score: f64) -> Move {
        Move {
            from: NodeId(from),
            to: NodeId(to),
            cost_s,
            score,
            messages: 1.0,
            energy_j: 0.0,
        }
    }
}

/// Errors building a [`Graph`] or stating a [`crate::Problem`].
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PlanError {
    /// A move names a node index outside `0..n_nodes`.
    #[error(
        "moves[{index}].{field} = {value} is not a node index (the graph has {n_nodes} nodes)"
    )]
    NodeOutOfRange {
        /// Index of the move in the input slice.
        index: usize,
        /// `"from"` or `"to"`.
        field: &'static str,
        /// The offending node index.
        value: usize,
        /// Number of nodes of the graph.
        n_nodes: usize,
    },
    /// A move's number is outside its allowed range.
    #[error("moves[{index}].{field} = {value} must be {allowed}")]
    BadMoveValue {
        /// Index of the move.
        index: usize,
        /// `"cost_s"`, `"score"`, `"messages"` or `"energy_j"`.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range, e.g. `"finite and > 0"`.
        allowed: &'static str,
    },
    /// A move from a node to itself.
    #[error("moves[{index}] is a self-loop at node {node}")]
    SelfLoop {
        /// Index of the move.
        index: usize,
        /// The node.
        node: usize,
    },
    /// The origin or destination is not a node.
    #[error("{field} = {value} is not a node index (the graph has {n_nodes} nodes)")]
    EndpointOutOfRange {
        /// `"o"` or `"d"`.
        field: &'static str,
        /// The value given.
        value: usize,
        /// Number of nodes.
        n_nodes: usize,
    },
    /// A problem parameter is outside its allowed range.
    #[error("{field} = {value} must be {allowed}")]
    BadParameter {
        /// `"delta"`, `"energy_budget_j"`, `"gap.loss_threshold"` or `"gap.max_s"`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
}

/// Checks one move (node indices, ranges of its numbers, no self-loop): the single place where
/// a move is validated.
pub(crate) fn validate_move(index: usize, m: &Move, n_nodes: usize) -> Result<(), PlanError> {
    for (field, value) in [("from", m.from.0), ("to", m.to.0)] {
        if value >= n_nodes {
            return Err(PlanError::NodeOutOfRange {
                index,
                field,
                value,
                n_nodes,
            });
        }
    }
    let checks: [(&'static str, f64, bool, &'static str); 4] = [
        (
            "cost_s",
            m.cost_s,
            m.cost_s.is_finite() && m.cost_s > 0.0,
            "finite and > 0",
        ),
        (
            "score",
            m.score,
            (0.0..=1.0).contains(&m.score),
            "in [0, 1]",
        ),
        (
            "messages",
            m.messages,
            m.messages.is_finite() && m.messages > 0.0,
            "finite and > 0",
        ),
        (
            "energy_j",
            m.energy_j,
            m.energy_j.is_finite() && m.energy_j >= 0.0,
            "finite and >= 0",
        ),
    ];
    for (field, value, ok, allowed) in checks {
        if !ok {
            return Err(PlanError::BadMoveValue {
                index,
                field,
                value,
                allowed,
            });
        }
    }
    if m.from == m.to {
        return Err(PlanError::SelfLoop {
            index,
            node: m.from.0,
        });
    }
    Ok(())
}

/// How many moves [`Graph::from_moves_until`] takes between two questions to its `stop`.
const STOP_EVERY_MOVES: usize = 1 << 16;

/// A directed multigraph in CSR form with forward and reverse adjacency.
///
/// Successors of each node are sorted by head index, then by input order, so every traversal is
/// deterministic. Internally moves are numbered by CSR position; [`MoveId`] is the input index.
#[derive(Clone, Debug)]
pub struct Graph {
    n: usize,
    moves: Vec<Move>,
    // forward CSR (internal ids = CSR positions)
    fwd_start: Vec<usize>,
    fwd_to: Vec<usize>,
    fwd_cost: Vec<f64>,
    fwd_score: Vec<f64>,
    fwd_input: Vec<usize>,
    // reverse CSR: for each node, the forward move indices entering it
    rev_start: Vec<usize>,
    rev_move: Vec<usize>,
    rev_from: Vec<usize>,
}

/// One outgoing move as seen from its tail (internal ids).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Succ {
    /// Head node.
    pub(crate) to: usize,
    /// Cost in seconds.
    pub(crate) cost_s: f64,
    /// Internal move id (CSR position).
    pub(crate) id: usize,
}

impl Graph {
    /// Builds the CSR graph, validating every move (node indices, `cost_s` finite and > 0,
    /// `score` in [0, 1], `messages` finite and > 0, `energy_j` finite and >= 0, no self-loops).
    /// Parallel moves (same tail and head) are allowed.
    pub fn from_moves(n_nodes: usize, moves: &[Move]) -> Result<Graph, PlanError> {
        Ok(Self::from_moves_until(n_nodes, moves, &|| false)?
            .expect("a build that is never stopped ends"))
    }

    /// [`Graph::from_moves`], given up (`Ok(None)`) as soon as `stop` returns true: it is asked
    /// between the build's passes and every 65,536 moves within them, so a caller
    /// can cancel a large build (a superseded plan, a spent deadline) within one slice of work.
    /// Input already in the order of tails, heads and index is sorted in one pass.
    pub fn from_moves_until(
        n_nodes: usize,
        moves: &[Move],
        stop: &dyn Fn() -> bool,
    ) -> Result<Option<Graph>, PlanError> {
        let stopped = |k: usize| k % STOP_EVERY_MOVES == 0 && stop();
        for (index, m) in moves.iter().enumerate() {
            if stopped(index) {
                return Ok(None);
            }
            validate_move(index, m, n_nodes)?;
        }
        let mut order: Vec<usize> = (0..moves.len()).collect();
        order.sort_by_key(|&i| (moves[i].from, moves[i].to, i));
        if stop() {
            return Ok(None);
        }
        let mut fwd_start = vec![0usize; n_nodes + 1];
        for m in moves {
            fwd_start[m.from.0 + 1] += 1;
        }
        for i in 0..n_nodes {
            fwd_start[i + 1] += fwd_start[i];
        }
        let fwd_to: Vec<usize> = order.iter().map(|&i| moves[i].to.0).collect();
        if stop() {
            return Ok(None);
        }
        let fwd_cost: Vec<f64> = order.iter().map(|&i| moves[i].cost_s).collect();
        if stop() {
            return Ok(None);
        }
        let fwd_score: Vec<f64> = order.iter().map(|&i| moves[i].score).collect();
        if stop() {
            return Ok(None);
        }
        let mut rev_start = vec![0usize; n_nodes + 1];
        for &t in &fwd_to {
            rev_start[t + 1] += 1;
        }
        for i in 0..n_nodes {
            rev_start[i + 1] += rev_start[i];
        }
        let mut fill = rev_start.clone();
        let mut rev_move = vec![0usize; moves.len()];
        let mut rev_from = vec![0usize; moves.len()];
        for (e, &i) in order.iter().enumerate() {
            if stopped(e) {
                return Ok(None);
            }
            let t = fwd_to[e];
            rev_move[fill[t]] = e;
            rev_from[fill[t]] = moves[i].from.0;
            fill[t] += 1;
        }
        if stop() {
            return Ok(None);
        }
        Ok(Some(Graph {
            n: n_nodes,
            moves: moves.to_vec(),
            fwd_start,
            fwd_to,
            fwd_cost,
            fwd_score,
            fwd_input: order,
            rev_start,
            rev_move,
            rev_from,
        }))
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.n
    }

    /// Number of moves.
    pub fn n_moves(&self) -> usize {
        self.moves.len()
    }

    /// The move with this id.
    ///
    /// # Panics
    /// If `id` is not a move of the graph.
    pub fn get(&self, id: MoveId) -> &Move {
        &self.moves[id.0]
    }

    /// The moves in input order.
    pub fn moves(&self) -> &[Move] {
        &self.moves
    }

    /// The moves leaving `v`, sorted by head, then by id.
    pub fn moves_from(&self, v: NodeId) -> impl Iterator<Item = MoveId> + '_ {
        (self.fwd_start[v.0]..self.fwd_start[v.0 + 1]).map(move |e| MoveId(self.fwd_input[e]))
    }

    /// The moves leaving `v` (internal ids), sorted by head index.
    pub(crate) fn successors(&self, v: usize) -> impl Iterator<Item = Succ> + '_ {
        (self.fwd_start[v]..self.fwd_start[v + 1]).map(move |e| Succ {
            to: self.fwd_to[e],
            cost_s: self.fwd_cost[e],
            id: e,
        })
    }

    /// The moves entering `v`: `(tail, internal move id)`.
    pub(crate) fn predecessors(&self, v: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        (self.rev_start[v]..self.rev_start[v + 1])
            .map(move |k| (self.rev_from[k], self.rev_move[k]))
    }

    /// The first move `from -> to` (internal id order), if any, by binary search.
    pub(crate) fn find_move(&self, from: usize, to: usize) -> Option<Succ> {
        if from >= self.n {
            return None;
        }
        let range = self.fwd_start[from]..self.fwd_start[from + 1];
        let slice = &self.fwd_to[range.clone()];
        let k = slice.partition_point(|&x| x < to);
        (k < slice.len() && slice[k] == to).then(|| {
            let e = range.start + k;
            Succ {
                to,
                cost_s: self.fwd_cost[e],
                id: e,
            }
        })
    }

    /// All moves `from -> to` (internal ids).
    pub(crate) fn moves_between(&self, from: usize, to: usize) -> impl Iterator<Item = Succ> + '_ {
        let first = self.find_move(from, to).map(|s| s.id);
        let end = self.fwd_start[from.min(self.n.saturating_sub(1)) + 1];
        first
            .into_iter()
            .flat_map(move |e| e..end)
            .take_while(move |&e| self.fwd_to[e] == to)
            .map(move |e| Succ {
                to,
                cost_s: self.fwd_cost[e],
                id: e,
            })
    }

    /// Cost of internal move `e` in seconds.
    pub(crate) fn move_cost(&self, e: usize) -> f64 {
        self.fwd_cost[e]
    }

    /// Score of internal move `e`.
    pub(crate) fn move_score(&self, e: usize) -> f64 {
        self.fwd_score[e]
    }

    /// The input move of internal move `e`.
    pub(crate) fn internal(&self, e: usize) -> &Move {
        &self.moves[self.fwd_input[e]]
    }

    /// The public id of internal move `e`.
    pub(crate) fn public_id(&self, e: usize) -> MoveId {
        MoveId(self.fwd_input[e])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mv(from: usize, to: usize) -> Move {
        Move::flat(from, to, 1.0, 1.0)
    }

    #[test]
    fn a_stopped_build_gives_up_and_an_unstopped_one_is_the_build() {
        let moves = [mv(0, 2), mv(0, 1), mv(1, 2), mv(2, 0), mv(0, 1)];
        assert!(Graph::from_moves_until(3, &moves, &|| true)
            .unwrap()
            .is_none());
        let asked = std::cell::Cell::new(0);
        let late = || {
            asked.set(asked.get() + 1);
            asked.get() > 2
        };
        assert!(Graph::from_moves_until(3, &moves, &late).unwrap().is_none());
        let g = Graph::from_moves_until(3, &moves, &|| false)
            .unwrap()
            .unwrap();
        let h = Graph::from_moves(3, &moves).unwrap();
        assert_eq!(format!("{g:?}"), format!("{h:?}"));
        // A bad move is refused whether or not the build may stop.
        assert!(Graph::from_moves_until(3, &[mv(0, 0)], &|| false).is_err());
    }

    #[test]
    fn csr_is_sorted_and_reversible() {
        let g = Graph::from_moves(3, &[mv(0, 2), mv(0, 1), mv(1, 2), mv(2, 0), mv(0, 1)]).unwrap();
        assert_eq!(g.n_nodes(), 3);
        assert_eq!(g.n_moves(), 5);
        let s: Vec<usize> = g.successors(0).map(|s| s.to).collect();
        assert_eq!(s, vec![1, 1, 2]);
        let ids: Vec<MoveId> = g.moves_from(NodeId(0)).collect();
        assert_eq!(ids, vec![MoveId(1), MoveId(4), MoveId(0)]);
        let p: Vec<usize> = g.predecessors(2).map(|p| p.0).collect();
        assert_eq!(p, vec![0, 1]);
        assert_eq!(g.moves_between(0, 1).count(), 2);
        assert_eq!(g.moves_between(0, 2).count(), 1);
        assert_eq!(g.moves_between(2, 1).count(), 0);
        assert!(g.find_move(2, 1).is_none());
        for e in 0..g.n_moves() {
            assert_eq!(g.get(g.public_id(e)), g.internal(e));
        }
    }

    #[test]
    fn rejects_bad_moves() {
        assert!(matches!(
            Graph::from_moves(2, &[mv(0, 5)]),
            Err(PlanError::NodeOutOfRange {
                field: "to",
                value: 5,
                ..
            })
        ));
        let bad = |m: Move, name: &str| {
            let e = Graph::from_moves(2, &[m]).unwrap_err();
            assert!(
                matches!(e, PlanError::BadMoveValue { field, .. } if field == name),
                "{e}"
            );
        };
        bad(
            Move {
                cost_s: 0.0,
                ..mv(0, 1)
            },
            "cost_s",
        );
        bad(
            Move {
                score: f64::NAN,
                ..mv(0, 1)
            },
            "score",
        );
        bad(
            Move {
                messages: 0.0,
                ..mv(0, 1)
            },
            "messages",
        );
        bad(
            Move {
                energy_j: -1.0,
                ..mv(0, 1)
            },
            "energy_j",
        );
        assert!(matches!(
            Graph::from_moves(2, &[mv(1, 1)]),
            Err(PlanError::SelfLoop { .. })
        ));
        let e = Graph::from_moves(
            2,
            &[Move {
                cost_s: -2.0,
                ..mv(0, 1)
            }],
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "moves[0].cost_s = -2 must be finite and > 0");
    }
}
