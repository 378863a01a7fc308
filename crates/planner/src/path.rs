//! Paths and the independent path checker.

use crate::graph::{Graph, MoveId, NodeId};
use crate::problem::{is_outage, meets_delta, within, Problem};
use thiserror::Error;

/// A path: its moves, its nodes, and its sums.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    /// The moves from origin to destination (empty when o == d).
    pub moves: Vec<MoveId>,
    /// The nodes from origin to destination (`moves.len() + 1` of them).
    pub nodes: Vec<NodeId>,
    /// Sum of move durations in seconds.
    pub cost_s: f64,
    /// Sum of message weights `sum n_e`.
    pub messages: f64,
    /// Expected delivered messages `sum n_e s_e`.
    pub delivered: f64,
    /// Sum of move energies in joules.
    pub energy_j: f64,
    /// Longest run of consecutive time in outage moves, in seconds.
    pub longest_gap_s: f64,
}

/// The sums of a sequence of moves, in path order: `(cost_s, messages, delivered, energy_j,
/// longest_gap_s)`. The single place where a path's figures are computed.
fn sums(graph: &Graph, moves: &[MoveId], outage_loss: f64) -> (f64, f64, f64, f64, f64) {
    let (mut cost, mut msgs, mut deliv, mut energy) = (0.0, 0.0, 0.0, 0.0);
    let (mut run, mut gap) = (0.0f64, 0.0f64);
    for &id in moves {
        let m = graph.get(id);
        cost += m.cost_s;
        msgs += m.messages;
        deliv += m.messages * m.score;
        energy += m.energy_j;
        if is_outage(m.score, outage_loss) {
            run += m.cost_s;
            gap = gap.max(run);
        } else {
            run = 0.0;
        }
    }
    (cost, msgs, deliv, energy, gap)
}

impl Path {
    /// Number of moves.
    pub fn hops(&self) -> usize {
        self.moves.len()
    }

    /// Expected delivery ratio `sum n_e s_e / sum n_e`; 1.0 for an empty path.
    pub fn delivery_ratio(&self) -> f64 {
        if self.moves.is_empty() {
            1.0
        } else {
            self.delivered / self.messages
        }
    }

    /// `sum n_e s_e - delta sum n_e`: >= 0 when the path meets delta.
    pub fn slack(&self, delta: f64) -> f64 {
        self.delivered - delta * self.messages
    }

    /// The path from `o` along `moves`, with its sums (the outage threshold of `problem` gives
    /// the longest gap). `None` if a move does not start where the previous one ended.
    pub fn new(problem: &Problem, o: NodeId, moves: Vec<MoveId>) -> Option<Path> {
        let g = problem.graph();
        let mut nodes = vec![o];
        for &id in &moves {
            if id.0 >= g.n_moves() {
                return None;
            }
            let m = g.get(id);
            if m.from != *nodes.last().expect("non-empty") {
                return None;
            }
            nodes.push(m.to);
        }
        let (cost_s, messages, delivered, energy_j, longest_gap_s) =
            sums(g, &moves, problem.outage_loss());
        Some(Path {
            moves,
            nodes,
            cost_s,
            messages,
            delivered,
            energy_j,
            longest_gap_s,
        })
    }

    /// The path along internal move ids (solver use).
    pub(crate) fn from_internal(problem: &Problem, moves: &[usize]) -> Path {
        let g = problem.graph();
        let ids = moves.iter().map(|&e| g.public_id(e)).collect();
        Path::new(problem, problem.o(), ids).expect("a chain of moves")
    }

    /// The path along a node sequence, taking the first move between consecutive nodes
    /// (internal order; the heuristic's graphs have one move per pair). `None` if a step is not
    /// a move.
    pub(crate) fn from_nodes(problem: &Problem, nodes: &[usize]) -> Option<Path> {
        let g = problem.graph();
        let moves: Option<Vec<usize>> = nodes
            .windows(2)
            .map(|p| g.find_move(p[0], p[1]).map(|s| s.id))
            .collect();
        Some(Path::from_internal(problem, &moves?))
    }

    /// Does the path meet every constraint of `problem` (delta, energy budget, gap limit)?
    /// Assumes its sums are right (see [`check_path`]).
    pub(crate) fn feasible(&self, problem: &Problem) -> bool {
        meets_delta(self.delivered, self.messages, problem.delta())
            && problem
                .energy_budget_j()
                .is_none_or(|b| within(self.energy_j, b))
            && problem
                .max_gap_s()
                .is_none_or(|g| within(self.longest_gap_s, g))
    }
}

/// What is wrong with a path, as found by [`check_path`].
#[derive(Clone, Debug, Error, PartialEq)]
pub enum PathDefect {
    /// Does not start at o.
    #[error("the path starts at {found}, not at o = {expected}")]
    WrongStart {
        /// Expected origin.
        expected: NodeId,
        /// First node.
        found: NodeId,
    },
    /// Does not end at d.
    #[error("the path ends at {found}, not at d = {expected}")]
    WrongEnd {
        /// Expected destination.
        expected: NodeId,
        /// Last node.
        found: NodeId,
    },
    /// A move that is not in the graph, or does not continue from the previous node.
    #[error("step {step}: move {id} is not a move of the graph from node {from}")]
    NotAMove {
        /// Step index.
        step: usize,
        /// The move id.
        id: MoveId,
        /// The node the step starts from.
        from: NodeId,
    },
    /// The node list does not match the moves.
    #[error("the node list does not follow the moves")]
    NodesMismatch,
    /// A node visited twice.
    #[error("node {node} is visited twice (positions {first} and {second}): not elementary")]
    Repeated {
        /// The node.
        node: NodeId,
        /// First position.
        first: usize,
        /// Second position.
        second: usize,
    },
    /// A stated sum differs from the sum over the moves.
    #[error("stated {field} {stated} differs from the moves' sum {actual}")]
    SumMismatch {
        /// `"cost_s"`, `"messages"`, `"delivered"`, `"energy_j"` or `"longest_gap_s"`.
        field: &'static str,
        /// The stated value.
        stated: f64,
        /// Recomputed.
        actual: f64,
    },
    /// Delivery ratio below delta.
    #[error("delivery ratio {ratio} over {hops} moves is below delta = {delta}")]
    BelowDelta {
        /// Recomputed delivery ratio.
        ratio: f64,
        /// Hops.
        hops: usize,
        /// Threshold.
        delta: f64,
    },
    /// Energy above the budget.
    #[error("energy {used_j} J exceeds the budget of {budget_j} J")]
    OverBudget {
        /// Energy of the path.
        used_j: f64,
        /// The budget.
        budget_j: f64,
    },
    /// A gap longer than the limit.
    #[error("a gap of {gap_s} s exceeds the limit of {limit_s} s")]
    GapTooLong {
        /// Longest gap of the path.
        gap_s: f64,
        /// The limit.
        limit_s: f64,
    },
}

/// Checks a path independently of the solver: the moves are a chain of graph moves from `o` to
/// `d`, the node list follows them, no node repeats, the stated sums match the moves (relative
/// tolerance 1e-9), the delivery constraint holds (`sum n_e s_e - delta sum n_e >= -FEAS_TOL`),
/// the energy is within the budget and the longest gap (recomputed move by move) within the
/// limit, when set.
pub fn check_path(problem: &Problem, path: &Path) -> Result<(), PathDefect> {
    let g = problem.graph();
    let (o, d) = (problem.o(), problem.d());
    let mut at = o;
    let mut nodes = vec![o];
    for (step, &id) in path.moves.iter().enumerate() {
        if id.0 >= g.n_moves() || g.get(id).from != at {
            return Err(PathDefect::NotAMove { step, id, from: at });
        }
        at = g.get(id).to;
        nodes.push(at);
    }
    let first = *path.nodes.first().ok_or(PathDefect::NodesMismatch)?;
    if first != o {
        return Err(PathDefect::WrongStart {
            expected: o,
            found: first,
        });
    }
    if nodes != path.nodes {
        return Err(PathDefect::NodesMismatch);
    }
    if at != d {
        return Err(PathDefect::WrongEnd {
            expected: d,
            found: at,
        });
    }
    let mut seen: Vec<Option<usize>> = vec![None; g.n_nodes()];
    for (i, &v) in nodes.iter().enumerate() {
        if let Some(first) = seen[v.0] {
            return Err(PathDefect::Repeated {
                node: v,
                first,
                second: i,
            });
        }
        seen[v.0] = Some(i);
    }
    // recomputed here, move by move, independently of `Path::new`
    let (mut cost, mut msgs, mut deliv, mut energy, mut gap, mut run) =
        (0.0, 0.0, 0.0, 0.0, 0.0f64, 0.0f64);
    for &id in &path.moves {
        let m = g.get(id);
        cost += m.cost_s;
        msgs += m.messages;
        deliv += m.messages * m.score;
        energy += m.energy_j;
        run = if 1.0 - m.score >= problem.outage_loss() {
            run + m.cost_s
        } else {
            0.0
        };
        gap = gap.max(run);
    }
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);
    for (field, stated, actual) in [
        ("cost_s", path.cost_s, cost),
        ("messages", path.messages, msgs),
        ("delivered", path.delivered, deliv),
        ("energy_j", path.energy_j, energy),
        ("longest_gap_s", path.longest_gap_s, gap),
    ] {
        if !close(stated, actual) {
            return Err(PathDefect::SumMismatch {
                field,
                stated,
                actual,
            });
        }
    }
    let hops = path.moves.len();
    if deliv - problem.delta() * msgs < -crate::FEAS_TOL {
        return Err(PathDefect::BelowDelta {
            ratio: if hops == 0 { 1.0 } else { deliv / msgs },
            hops,
            delta: problem.delta(),
        });
    }
    if let Some(budget_j) = problem.energy_budget_j() {
        if energy > budget_j + 1e-9 * budget_j.max(1.0) {
            return Err(PathDefect::OverBudget {
                used_j: energy,
                budget_j,
            });
        }
    }
    if let Some(limit_s) = problem.max_gap_s() {
        if gap > limit_s + 1e-9 * limit_s.max(1.0) {
            return Err(PathDefect::GapTooLong {
                gap_s: gap,
                limit_s,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Move;

    fn line() -> Graph {
        let m = |from, to, score| Move::flat(from, to, 2.0, score);
        Graph::from_moves(4, &[m(0, 1, 1.0), m(1, 2, 0.5), m(2, 3, 0.0), m(1, 0, 1.0)]).unwrap()
    }

    #[test]
    fn checker_accepts_and_rejects() {
        let g = line();
        let p = Problem::new(&g, NodeId(0), NodeId(2), 0.75).unwrap();
        let ok = Path::new(&p, NodeId(0), vec![MoveId(0), MoveId(1)]).unwrap();
        assert_eq!(ok.hops(), 2);
        assert_eq!(ok.cost_s, 4.0);
        assert_eq!(ok.delivery_ratio(), 0.75);
        assert_eq!(
            ok.longest_gap_s, 2.0,
            "the 0.5-loss move is an outage at 0.5"
        );
        assert_eq!(check_path(&p, &ok), Ok(()));
        let strict = Problem::new(&g, NodeId(0), NodeId(2), 0.76).unwrap();
        assert!(matches!(
            check_path(&strict, &ok),
            Err(PathDefect::BelowDelta { .. })
        ));
        let bad = Path {
            cost_s: 5.0,
            ..ok.clone()
        };
        assert!(matches!(
            check_path(&p, &bad),
            Err(PathDefect::SumMismatch {
                field: "cost_s",
                ..
            })
        ));
        let gap = Path {
            longest_gap_s: 0.0,
            ..ok.clone()
        };
        assert!(matches!(
            check_path(&p, &gap),
            Err(PathDefect::SumMismatch {
                field: "longest_gap_s",
                ..
            })
        ));
        let rep = Path::new(
            &p,
            NodeId(0),
            vec![MoveId(0), MoveId(3), MoveId(0), MoveId(1)],
        )
        .unwrap();
        assert!(matches!(
            check_path(&p, &rep),
            Err(PathDefect::Repeated {
                node: NodeId(0),
                ..
            })
        ));
        let jump = Path {
            moves: vec![MoveId(1)],
            ..ok.clone()
        };
        assert!(matches!(
            check_path(&p, &jump),
            Err(PathDefect::NotAMove { .. })
        ));
        let limited = p.with_gap_limit(0.5, 1.9).unwrap();
        assert!(matches!(
            check_path(&limited, &ok),
            Err(PathDefect::GapTooLong { .. })
        ));
        let loose = p.with_gap_limit(0.6, 0.0).unwrap();
        let ok2 = Path::new(&loose, NodeId(0), vec![MoveId(0), MoveId(1)]).unwrap();
        assert_eq!(ok2.longest_gap_s, 0.0);
        assert_eq!(check_path(&loose, &ok2), Ok(()));
    }

    #[test]
    fn energy_and_weights() {
        let moves = [
            Move {
                messages: 3.0,
                energy_j: 10.0,
                ..Move::flat(0, 1, 1.0, 1.0)
            },
            Move {
                messages: 1.0,
                energy_j: 5.0,
                ..Move::flat(1, 2, 1.0, 0.0)
            },
        ];
        let g = Graph::from_moves(3, &moves).unwrap();
        let p = Problem::new(&g, NodeId(0), NodeId(2), 0.75).unwrap();
        let path = Path::new(&p, NodeId(0), vec![MoveId(0), MoveId(1)]).unwrap();
        assert_eq!(path.delivery_ratio(), 0.75, "weighted: 3 of 4 messages");
        assert_eq!(check_path(&p, &path), Ok(()));
        let tight = p.with_energy_budget(14.0).unwrap();
        assert!(matches!(
            check_path(&tight, &path),
            Err(PathDefect::OverBudget { .. })
        ));
        assert!(path.feasible(&p.with_energy_budget(15.0).unwrap()));
    }

    #[test]
    fn empty_path_ratio_is_one() {
        let g = line();
        let p = Problem::new(&g, NodeId(3), NodeId(3), 0.5).unwrap();
        let path = Path::new(&p, NodeId(3), vec![]).unwrap();
        assert_eq!(path.hops(), 0);
        assert_eq!(path.delivery_ratio(), 1.0);
        assert_eq!(check_path(&p, &path), Ok(()));
    }
}
