//! A planning instance as plain data: a graph of area units with per-move cost and loss, its
//! origin, destination, threshold and budgets, validated field by field and turned into the
//! planner's [`Graph`] and [`Problem`]. The serde derives give the schema of the instance file
//! (`trackplan export --instance`, `trackplan plan --instance`); reading and writing its JSON text
//! is the domain library's (`trackplan::instance_file`).
//!
//! Schema: `{"nodes": [{id, q, r, x_m, y_m, p_loss}], "moves": [{from, to, cost_s, p_ij,
//! messages?, energy_j?}], "o", "d", "delta", "seed"?, "energy_budget_j"?, "gap"?: {loss_threshold,
//! max_s}}`. Unknown fields are rejected. Node ids are arbitrary distinct u64; moves and `o`, `d`
//! refer to ids; several moves may join two nodes. A move's score is `1 - p_ij`
//! (`docs/model.md`). The optional fields are written only when set, so files without them (the
//! flat model: one message per move, no energy, no budgets) read and write as before; a move
//! without `messages` carries one message, without `energy_j` none.

use crate::dijkstra::distances_to;
use crate::graph::{Graph, Move, NodeId, PlanError};
use crate::problem::Problem;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A node (area unit) of an instance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceNode {
    /// Distinct identifier.
    pub id: u64,
    /// Axial hex coordinate q.
    pub q: i32,
    /// Axial hex coordinate r.
    pub r: i32,
    /// Centre x in metres.
    pub x_m: f64,
    /// Centre y in metres.
    pub y_m: f64,
    /// Per-AU message loss probability P_i in [0, 1].
    pub p_loss: f64,
}

/// A directed move of an instance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceMove {
    /// Tail node id.
    pub from: u64,
    /// Head node id.
    pub to: u64,
    /// Delay of the move in seconds (> 0).
    pub cost_s: f64,
    /// Loss probability on the move, P_ij in [0, 1].
    pub p_ij: f64,
    /// Messages sent during the move (> 0); one when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub messages: Option<f64>,
    /// Energy of the move in joules (>= 0); none when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_j: Option<f64>,
}

/// The gap limit of an instance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceGap {
    /// A move whose loss `p_ij` is at least this (in (0, 1]) counts towards a gap.
    pub loss_threshold: f64,
    /// Longest gap allowed in seconds (>= 0).
    pub max_s: f64,
}

/// A planning instance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Instance {
    /// Nodes.
    pub nodes: Vec<InstanceNode>,
    /// Moves.
    pub moves: Vec<InstanceMove>,
    /// Origin node id.
    pub o: u64,
    /// Destination node id.
    pub d: u64,
    /// Threshold delta in (0, 1].
    pub delta: f64,
    /// Seed of the scenario that produced the instance, if any.
    #[serde(default)]
    pub seed: Option<u64>,
    /// Energy budget of the path in joules, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_budget_j: Option<f64>,
    /// Gap limit, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap: Option<InstanceGap>,
}

/// Errors validating an instance; each names the field and index at fault.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum InstanceError {
    /// A field value is invalid.
    #[error("{field} = {value} {problem}")]
    Field {
        /// Field path, e.g. `moves[12].p_ij`.
        field: String,
        /// The offending value as text.
        value: String,
        /// What is wrong, e.g. "is outside [0, 1]".
        problem: String,
    },
    /// The graph or the problem could not be built.
    #[error("instance graph: {0}")]
    Graph(#[from] PlanError),
}

fn field_err(field: String, value: impl ToString, problem: &str) -> InstanceError {
    InstanceError::Field {
        field,
        value: value.to_string(),
        problem: problem.to_string(),
    }
}

fn check_unit(field: impl FnOnce() -> String, v: f64) -> Result<(), InstanceError> {
    if v.is_nan() {
        return Err(field_err(field(), v, "is not a number"));
    }
    if !(0.0..=1.0).contains(&v) {
        return Err(field_err(field(), v, "is outside [0, 1]"));
    }
    Ok(())
}

/// The node index of `id` in sorted `(id, index)` pairs from [`Instance::id_index`] (binary
/// search; with duplicate ids, one of their indices).
pub(crate) fn index_in(ids: &[(u64, usize)], id: u64) -> Option<usize> {
    // ids numbered from 0 without holes (every instance trackplan makes) are found at once
    if let Some(&(at, index)) = usize::try_from(id).ok().and_then(|k| ids.get(k)) {
        if at == id {
            return Some(index);
        }
    }
    ids.binary_search_by_key(&id, |x| x.0)
        .ok()
        .map(|k| ids[k].1)
}

impl Instance {
    /// Sorted `(id, index)` pairs for id lookup with [`index_in`] (no hash map: deterministic).
    pub(crate) fn id_index(&self) -> Vec<(u64, usize)> {
        let mut v: Vec<(u64, usize)> = self
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.id, i))
            .collect();
        v.sort_unstable();
        v
    }

    /// One line describing the instance: `986 nodes, 5666 moves, o = 0, d = 985, delta = 0.9`.
    pub fn summary(&self) -> String {
        format!(
            "{} nodes, {} moves, o = {}, d = {}, delta = {}",
            self.nodes.len(),
            self.moves.len(),
            self.o,
            self.d,
            self.delta
        )
    }

    /// Index in `nodes` of the node with this id.
    pub fn index_of(&self, id: u64) -> Option<usize> {
        self.nodes.iter().position(|n| n.id == id)
    }

    /// Checks every field: distinct node ids, finite coordinates, p_loss and p_ij in [0, 1],
    /// cost_s finite and > 0, messages > 0 and energy_j >= 0 when given, moves and o, d naming
    /// node ids, no self-loops, delta in (0, 1], the budgets in range.
    pub fn validate(&self) -> Result<(), InstanceError> {
        let ids = self.id_index();
        for w in ids.windows(2) {
            if w[0].0 == w[1].0 {
                return Err(field_err(
                    format!("nodes[{}].id", w[1].1.max(w[0].1)),
                    w[0].0,
                    &format!("duplicates nodes[{}].id", w[1].1.min(w[0].1)),
                ));
            }
        }
        for (i, n) in self.nodes.iter().enumerate() {
            for (name, v) in [("x_m", n.x_m), ("y_m", n.y_m)] {
                if !v.is_finite() {
                    return Err(field_err(format!("nodes[{i}].{name}"), v, "is not finite"));
                }
            }
            check_unit(|| format!("nodes[{i}].p_loss"), n.p_loss)?;
        }
        let known = |id: u64| index_in(&ids, id).is_some();
        for (i, m) in self.moves.iter().enumerate() {
            for (name, id) in [("from", m.from), ("to", m.to)] {
                if !known(id) {
                    return Err(field_err(
                        format!("moves[{i}].{name}"),
                        id,
                        "is not a node id",
                    ));
                }
            }
            if m.from == m.to {
                return Err(field_err(
                    format!("moves[{i}].to"),
                    m.to,
                    "equals moves[].from (a self-loop)",
                ));
            }
            if !(m.cost_s.is_finite() && m.cost_s > 0.0) {
                return Err(field_err(
                    format!("moves[{i}].cost_s"),
                    m.cost_s,
                    "must be finite and > 0",
                ));
            }
            check_unit(|| format!("moves[{i}].p_ij"), m.p_ij)?;
            if let Some(n) = m.messages {
                if !(n.is_finite() && n > 0.0) {
                    return Err(field_err(
                        format!("moves[{i}].messages"),
                        n,
                        "must be finite and > 0",
                    ));
                }
            }
            if let Some(e) = m.energy_j {
                if !(e.is_finite() && e >= 0.0) {
                    return Err(field_err(
                        format!("moves[{i}].energy_j"),
                        e,
                        "must be finite and >= 0",
                    ));
                }
            }
        }
        for (name, id) in [("o", self.o), ("d", self.d)] {
            if !known(id) {
                return Err(field_err(name.to_string(), id, "is not a node id"));
            }
        }
        if !(self.delta > 0.0 && self.delta <= 1.0) {
            return Err(field_err(
                "delta".to_string(),
                self.delta,
                "is outside (0, 1]",
            ));
        }
        if let Some(b) = self.energy_budget_j {
            if !(b.is_finite() && b >= 0.0) {
                return Err(field_err(
                    "energy_budget_j".to_string(),
                    b,
                    "must be finite and >= 0",
                ));
            }
            // A budget over moves that spend nothing bounds nothing: a file that says it plans
            // within a battery must say what each move costs.
            if self.moves.iter().all(|m| m.energy_j.is_none()) {
                return Err(field_err(
                    "energy_budget_j".to_string(),
                    b,
                    "is set, but no move has an energy_j: give each move its energy, or leave the budget out",
                ));
            }
        }
        if let Some(gap) = &self.gap {
            if !(gap.loss_threshold > 0.0 && gap.loss_threshold <= 1.0) {
                return Err(field_err(
                    "gap.loss_threshold".to_string(),
                    gap.loss_threshold,
                    "is outside (0, 1]",
                ));
            }
            if !(gap.max_s.is_finite() && gap.max_s >= 0.0) {
                return Err(field_err(
                    "gap.max_s".to_string(),
                    gap.max_s,
                    "must be finite and >= 0",
                ));
            }
        }
        Ok(())
    }

    /// Validates and builds the planning graph (node index = position in `nodes`, move id =
    /// position in `moves`, score = 1 - p_ij), returning it with the nodes of o and d.
    pub fn graph(&self) -> Result<(Graph, NodeId, NodeId), InstanceError> {
        self.validate()?;
        let ids = self.id_index();
        let idx = |id: u64| NodeId(index_in(&ids, id).expect("validated"));
        let moves: Vec<Move> = self
            .moves
            .iter()
            .map(|m| Move {
                from: idx(m.from),
                to: idx(m.to),
                cost_s: m.cost_s,
                score: 1.0 - m.p_ij,
                messages: m.messages.unwrap_or(1.0),
                energy_j: m.energy_j.unwrap_or(0.0),
            })
            .collect();
        let g = Graph::from_moves(self.nodes.len(), &moves)?;
        Ok((g, idx(self.o), idx(self.d)))
    }

    /// The least energy of an o-d route, joules (a backward Dijkstra from d on the moves'
    /// `energy_j`; `INFINITY` when d cannot be reached from o).
    pub fn least_energy_j(&self) -> Result<f64, InstanceError> {
        let (g, o, d) = self.graph()?;
        Ok(distances_to(&g, &[d.index()], |e| g.internal(e).energy_j)[o.index()])
    }

    /// The planning problem of the instance on its graph (from [`Instance::graph`]): o, d,
    /// delta, and the energy budget and gap limit when set.
    pub fn problem<'a>(&self, graph: &'a Graph) -> Result<Problem<'a>, InstanceError> {
        let ids = self.id_index();
        let idx = |name: &str, id: u64| {
            index_in(&ids, id)
                .map(NodeId)
                .ok_or_else(|| field_err(name.to_string(), id, "is not a node id"))
        };
        let mut p = Problem::new(graph, idx("o", self.o)?, idx("d", self.d)?, self.delta)?;
        if let Some(b) = self.energy_budget_j {
            p = p.with_energy_budget(b)?;
        }
        if let Some(gap) = &self.gap {
            p = p.with_gap_limit(gap.loss_threshold, gap.max_s)?;
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> Instance {
        let node = |id, q, p_loss| InstanceNode {
            id,
            q,
            r: 0,
            x_m: 7.5 * q as f64,
            y_m: 0.0,
            p_loss,
        };
        let mv = |from, to| InstanceMove {
            from,
            to,
            cost_s: 1.0,
            p_ij: 0.25,
            messages: None,
            energy_j: None,
        };
        Instance {
            nodes: vec![node(10, 0, 0.0), node(20, 1, 0.5), node(30, 2, 0.0)],
            moves: vec![mv(10, 20), mv(20, 30), mv(20, 10), mv(30, 20)],
            o: 10,
            d: 30,
            delta: 0.5,
            seed: Some(7),
            energy_budget_j: None,
            gap: None,
        }
    }

    #[test]
    fn graph_and_problem() {
        let inst = tiny();
        let (g, o, d) = inst.graph().unwrap();
        assert_eq!(
            (g.n_nodes(), g.n_moves(), o, d),
            (3, 4, NodeId(0), NodeId(2))
        );
        assert_eq!(g.get(crate::MoveId(0)).score, 0.75);
        assert_eq!(g.get(crate::MoveId(0)).messages, 1.0);
        let p = inst.problem(&g).unwrap();
        assert_eq!((p.o(), p.d(), p.delta()), (o, d, 0.5));
        assert_eq!(inst.index_of(20), Some(1));
        assert_eq!(inst.index_of(99), None);
    }

    #[test]
    fn errors_name_the_field() {
        let err = |i: &Instance| i.validate().unwrap_err().to_string();
        let mut i = tiny();
        i.moves[1].p_ij = 1.3;
        assert_eq!(err(&i), "moves[1].p_ij = 1.3 is outside [0, 1]");
        let mut i = tiny();
        i.o = 77;
        assert_eq!(err(&i), "o = 77 is not a node id");
        let mut i = tiny();
        i.nodes[2].id = 10;
        assert!(err(&i).starts_with("nodes[2].id = 10 duplicates nodes[0].id"));
        let mut i = tiny();
        i.moves[0].cost_s = 0.0;
        assert!(err(&i).contains("moves[0].cost_s"));
        let mut i = tiny();
        i.delta = 0.0;
        assert!(err(&i).starts_with("delta = 0"));
        let mut i = tiny();
        i.nodes[1].p_loss = f64::NAN;
        assert!(err(&i).contains("nodes[1].p_loss"));
        let mut i = tiny();
        i.moves[2].messages = Some(0.0);
        assert_eq!(err(&i), "moves[2].messages = 0 must be finite and > 0");
        let mut i = tiny();
        i.gap = Some(InstanceGap {
            loss_threshold: 0.5,
            max_s: -1.0,
        });
        assert!(err(&i).starts_with("gap.max_s = -1"));
    }

    #[test]
    fn new_fields_reach_the_problem() {
        let mut inst = tiny();
        inst.moves.push(InstanceMove {
            messages: Some(2.0),
            energy_j: Some(30.0),
            ..inst.moves[0].clone()
        });
        inst.energy_budget_j = Some(100.0);
        inst.gap = Some(InstanceGap {
            loss_threshold: 0.6,
            max_s: 4.0,
        });
        let (g, _, _) = inst.graph().unwrap();
        assert_eq!(g.n_moves(), 5, "a parallel move");
        let p = inst.problem(&g).unwrap();
        assert_eq!(p.energy_budget_j(), Some(100.0));
        // the least energy to d: 10 -> 20 by the move without energy (none), then 5 J
        inst.moves[1].energy_j = Some(5.0);
        assert_eq!(inst.least_energy_j(), Ok(5.0));
        assert_eq!((p.outage_loss(), p.max_gap_s()), (0.6, Some(4.0)));
    }

    #[test]
    fn an_energy_budget_needs_moves_with_energy() {
        let mut inst = tiny();
        inst.energy_budget_j = Some(100.0);
        let e = inst.validate().unwrap_err().to_string();
        assert!(
            e.starts_with("energy_budget_j = 100 is set, but no move has an energy_j"),
            "{e}"
        );
        inst.moves[0].energy_j = Some(1.0);
        assert!(inst.validate().is_ok());
    }
}
