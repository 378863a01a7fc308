//! The planning problem: a graph, an origin and a destination, the delivery threshold and the
//! optional budgets, validated once by its constructors.
//!
//! A path meets the threshold when `sum n_e ((1 - P_e) - delta) >= 0` over its moves (the
//! expected ratio of delivered position messages, `sum n_e s_e / sum n_e`, is at least delta;
//! `docs/model.md`). Its energy must not exceed the energy budget, and its longest *gap* (the
//! longest run of consecutive time in moves whose loss `1 - s_e` is at least the outage
//! threshold) must not exceed the gap limit, when these are set.

use crate::graph::{Graph, NodeId, PlanError};

/// Absolute tolerance on `sum n_e s_e - delta sum n_e` when deciding whether a path meets delta.
pub const FEAS_TOL: f64 = 1e-9;

/// Relative tolerance on the energy budget and on the gap limit.
pub(crate) const RESOURCE_TOL: f64 = 1e-9;

/// Default outage threshold: a move whose loss is at least this counts towards a gap.
pub const DEFAULT_OUTAGE_LOSS: f64 = 0.5;

/// Does a path with these sums meet delta? `delivered = sum n_e s_e`, `messages = sum n_e`.
/// The single definition of the delivery constraint.
pub(crate) fn meets_delta(delivered: f64, messages: f64, delta: f64) -> bool {
    delivered - delta * messages >= -FEAS_TOL
}

/// Is `used` within `limit` (relative tolerance [`RESOURCE_TOL`])?
pub(crate) fn within(used: f64, limit: f64) -> bool {
    used <= limit + RESOURCE_TOL * limit.abs().max(1.0)
}

/// Is a move of this score an outage (its loss `1 - score` at least `loss_threshold`)?
pub(crate) fn is_outage(score: f64, loss_threshold: f64) -> bool {
    1.0 - score >= loss_threshold
}

/// How to choose among paths of least time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Ties {
    /// Any least-time path (the first the search proves optimal; deterministic).
    #[default]
    Any,
    /// The least-time path of highest delivery ratio, proven (ratios within 1e-8 count as
    /// equal).
    MostDelivered,
}

/// A validated planning problem. Build it with [`Problem::new`] and the `with_` methods.
#[derive(Clone, Copy, Debug)]
pub struct Problem<'a> {
    graph: &'a Graph,
    o: usize,
    d: usize,
    delta: f64,
    energy_budget_j: Option<f64>,
    outage_loss: f64,
    max_gap_s: Option<f64>,
    ties: Ties,
}

fn bad(field: &'static str, value: f64, allowed: &'static str) -> PlanError {
    PlanError::BadParameter {
        field,
        value,
        allowed,
    }
}

impl<'a> Problem<'a> {
    /// A problem on `graph` from `o` to `d` with threshold `delta` in (0, 1], no energy budget,
    /// no gap limit, the outage threshold [`DEFAULT_OUTAGE_LOSS`] and [`Ties::Any`].
    pub fn new(graph: &'a Graph, o: NodeId, d: NodeId, delta: f64) -> Result<Self, PlanError> {
        let n_nodes = graph.n_nodes();
        for (field, value) in [("o", o.0), ("d", d.0)] {
            if value >= n_nodes {
                return Err(PlanError::EndpointOutOfRange {
                    field,
                    value,
                    n_nodes,
                });
            }
        }
        if !(delta > 0.0 && delta <= 1.0) {
            return Err(bad("delta", delta, "in (0, 1]"));
        }
        Ok(Problem {
            graph,
            o: o.0,
            d: d.0,
            delta,
            energy_budget_j: None,
            outage_loss: DEFAULT_OUTAGE_LOSS,
            max_gap_s: None,
            ties: Ties::Any,
        })
    }

    /// Limits the path's energy to `budget_j` joules (finite, >= 0).
    pub fn with_energy_budget(self, budget_j: f64) -> Result<Self, PlanError> {
        if !(budget_j.is_finite() && budget_j >= 0.0) {
            return Err(bad("energy_budget_j", budget_j, "finite and >= 0"));
        }
        Ok(Problem {
            energy_budget_j: Some(budget_j),
            ..self
        })
    }

    /// Sets the outage threshold (a move whose loss is at least `loss_threshold`, in (0, 1],
    /// counts towards a gap), used for the reported longest gap and for the gap limit.
    pub fn with_outage_loss(self, loss_threshold: f64) -> Result<Self, PlanError> {
        if !(loss_threshold > 0.0 && loss_threshold <= 1.0) {
            return Err(bad("gap.loss_threshold", loss_threshold, "in (0, 1]"));
        }
        Ok(Problem {
            outage_loss: loss_threshold,
            ..self
        })
    }

    /// Limits the longest gap to `max_s` seconds (finite, >= 0) with the outage threshold
    /// `loss_threshold` (see [`Problem::with_outage_loss`]).
    pub fn with_gap_limit(self, loss_threshold: f64, max_s: f64) -> Result<Self, PlanError> {
        if !(max_s.is_finite() && max_s >= 0.0) {
            return Err(bad("gap.max_s", max_s, "finite and >= 0"));
        }
        Ok(Problem {
            max_gap_s: Some(max_s),
            ..self.with_outage_loss(loss_threshold)?
        })
    }

    /// Sets the tie-breaking rule among least-time paths.
    pub fn with_ties(self, ties: Ties) -> Self {
        Problem { ties, ..self }
    }

    /// The graph.
    pub fn graph(&self) -> &'a Graph {
        self.graph
    }

    /// The origin.
    pub fn o(&self) -> NodeId {
        NodeId(self.o)
    }

    /// The destination.
    pub fn d(&self) -> NodeId {
        NodeId(self.d)
    }

    /// The delivery threshold delta.
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// The energy budget in joules, if any.
    pub fn energy_budget_j(&self) -> Option<f64> {
        self.energy_budget_j
    }

    /// The outage threshold on a move's loss.
    pub fn outage_loss(&self) -> f64 {
        self.outage_loss
    }

    /// The gap limit in seconds, if any.
    pub fn max_gap_s(&self) -> Option<f64> {
        self.max_gap_s
    }

    /// The tie-breaking rule.
    pub fn ties(&self) -> Ties {
        self.ties
    }

    pub(crate) fn o_index(&self) -> usize {
        self.o
    }

    pub(crate) fn d_index(&self) -> usize {
        self.d
    }

    /// The same problem with another threshold (internal: the tie-breaking passes use
    /// thresholds above delta, possibly 1).
    pub(crate) fn with_delta_unchecked(&self, delta: f64) -> Self {
        Problem { delta, ..*self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Move;

    #[test]
    fn constructors_validate() {
        let g = Graph::from_moves(2, &[Move::flat(0, 1, 1.0, 1.0)]).unwrap();
        assert!(Problem::new(&g, NodeId(0), NodeId(1), 0.5).is_ok());
        let e = Problem::new(&g, NodeId(0), NodeId(9), 0.5).unwrap_err();
        assert!(matches!(
            e,
            PlanError::EndpointOutOfRange { field: "d", .. }
        ));
        let e = Problem::new(&g, NodeId(0), NodeId(1), 1.5).unwrap_err();
        assert_eq!(e.to_string(), "delta = 1.5 must be in (0, 1]");
        let p = Problem::new(&g, NodeId(0), NodeId(1), 0.5).unwrap();
        assert!(p.with_energy_budget(-1.0).is_err());
        assert!(p.with_gap_limit(0.5, f64::NAN).is_err());
        assert!(p.with_gap_limit(0.0, 3.0).is_err());
        let q = p.with_gap_limit(0.7, 3.0).unwrap();
        assert_eq!((q.outage_loss(), q.max_gap_s()), (0.7, Some(3.0)));
    }

    #[test]
    fn predicates() {
        assert!(meets_delta(0.75, 1.0, 0.75));
        assert!(!meets_delta(0.74, 1.0, 0.75));
        assert!(within(10.0, 10.0) && !within(10.001, 10.0));
        assert!(is_outage(0.5, 0.5) && !is_outage(0.51, 0.5));
    }
}
