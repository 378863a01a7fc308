//! The planning graph: nodes and moves that know what they are.
//!
//! The domain builds one [`PlanningGraph`] per plan ([`crate::layered`] builds it from a prepared
//! scenario; [`PlanningGraph::from_instance`] reads an instance file's). Each node records its AU,
//! its layer and its altitude; each move its kind (a level move at a speed, a climb, a descent, a
//! take-off, a landing), time, loss, messages and energy. Planning hands the planner only the
//! moves' numbers (it knows nothing of radio or of AUs); reporting a path reads the nodes and
//! moves it went through, so the altitude, speed and time of every point are looked up, not
//! reconstructed.
//!
//! An instance file is a format only: [`PlanningGraph::to_instance`] writes one and
//! [`PlanningGraph::from_instance`] reads one; neither is on the way from a scenario to its plan.

use std::time::Instant;

use trackplan_hex::AuId;
use trackplan_planner::{
    shortest_path, solve_since, Budget, Graph, Instance, InstanceGap, InstanceMove, InstanceNode,
    Move, NodeId, Path, Problem, Status, Ties,
};

use crate::plan::{
    FlightFigures, PathPoint, PathReport, Plan, PlanReason, PlanStatus, PlanningError, PointFlight,
    SolveStats,
};
use crate::stop::Stop;

/// How many nodes [`PlanningGraph::kept_moves`] takes between two readings of the stop.
const STOP_EVERY_NODES: usize = 1024;

/// How many moves are handed to the solver between two readings of the stop.
const STOP_EVERY_MOVES: usize = 1 << 16;

/// Where a node of the planning graph is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Place {
    /// Over an AU at an altitude layer (0 = the lowest; the flat model has one).
    Air {
        /// The AU.
        au: AuId,
        /// The layer, 0 = lowest.
        layer: usize,
    },
    /// On the ground at an AU (O before take-off, D after landing).
    Ground {
        /// The AU.
        au: AuId,
    },
    /// A node of an instance file: nothing is known of it but its fields.
    Given,
}

/// A node of the planning graph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraphNode {
    /// The node's id in files (the AU id in the flat model).
    pub id: u64,
    /// Where it is.
    pub place: Place,
    /// Axial column of its AU.
    pub q: i32,
    /// Axial row of its AU.
    pub r: i32,
    /// Centre, metres east.
    pub x_m: f64,
    /// Centre, metres north.
    pub y_m: f64,
    /// Altitude above ground, m (0 on the ground).
    pub z_m: f64,
    /// Altitude above the elevation model's datum, m (`None` without an elevation model).
    pub alt_amsl_m: Option<f64>,
    /// The loss `P_i` of a position message sent here: the AU's in its layer's map (the lowest
    /// layer's on the ground, which is not mapped).
    pub p_loss: f64,
}

/// What a move does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MoveKind {
    /// Between neighbouring AUs of one layer, at a horizontal speed.
    Level {
        /// The speed, m/s.
        speed_m_per_s: f64,
    },
    /// Up to the next layer, inside one AU.
    Climb {
        /// The climb rate, m/s.
        rate_m_per_s: f64,
    },
    /// Down to the layer below, inside one AU.
    Descent {
        /// The descent rate, m/s.
        rate_m_per_s: f64,
    },
    /// From the ground at O to the lowest layer.
    TakeOff {
        /// The climb rate, m/s.
        rate_m_per_s: f64,
    },
    /// From the lowest layer to the ground at D.
    Landing {
        /// The descent rate, m/s.
        rate_m_per_s: f64,
    },
    /// A move of an instance file.
    Given,
}

impl MoveKind {
    /// The speed written at the point a move reaches: the horizontal speed of a level move, the
    /// rate of a vertical one; `None` for a move of an instance file.
    pub fn speed_m_per_s(self) -> Option<f64> {
        match self {
            MoveKind::Level { speed_m_per_s } => Some(speed_m_per_s),
            MoveKind::Climb { rate_m_per_s }
            | MoveKind::Descent { rate_m_per_s }
            | MoveKind::TakeOff { rate_m_per_s }
            | MoveKind::Landing { rate_m_per_s } => Some(rate_m_per_s),
            MoveKind::Given => None,
        }
    }
}

/// A directed move of the planning graph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraphMove {
    /// Tail node (index in the graph's nodes).
    pub from: usize,
    /// Head node.
    pub to: usize,
    /// What it does.
    pub kind: MoveKind,
    /// Its duration, s (> 0).
    pub time_s: f64,
    /// Its loss `P_e` (eq. 16 for a level move), in [0, 1].
    pub p_loss: f64,
    /// Position messages sent during it (`None`: one, the flat model).
    pub messages: Option<f64>,
    /// Energy drawn, J (`None`: not modelled).
    pub energy_j: Option<f64>,
}

/// The planning graph of one request: nodes, moves, O and D, and the flight's limits.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanningGraph {
    nodes: Vec<GraphNode>,
    moves: Vec<GraphMove>,
    o: usize,
    d: usize,
    energy_budget_j: Option<f64>,
    /// `(loss_threshold, max_s)`.
    gap: Option<(f64, f64)>,
    battery_wh: Option<f64>,
    seed: Option<u64>,
    /// Points carry their altitude, speed and time (a 3-D flight).
    three_d: bool,
    /// Paths carry energy, battery and gap figures.
    flight_figures: bool,
}

/// The limits and reporting of a [`PlanningGraph`] beside its nodes and moves.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GraphLimits {
    /// The energy budget, J.
    pub energy_budget_j: Option<f64>,
    /// The gap limit, `(loss_threshold, max_s)`.
    pub gap: Option<(f64, f64)>,
    /// The battery, Wh (for the battery left at D).
    pub battery_wh: Option<f64>,
    /// The scenario's seed.
    pub seed: Option<u64>,
    /// A 3-D flight: points carry altitude, speed and time.
    pub three_d: bool,
}

impl PlanningGraph {
    /// A graph built by the domain (its values are valid by construction).
    pub(crate) fn new(
        nodes: Vec<GraphNode>,
        moves: Vec<GraphMove>,
        o: usize,
        d: usize,
        limits: GraphLimits,
    ) -> PlanningGraph {
        PlanningGraph {
            nodes,
            moves,
            o,
            d,
            energy_budget_j: limits.energy_budget_j,
            gap: limits.gap,
            battery_wh: limits.battery_wh,
            seed: limits.seed,
            three_d: limits.three_d,
            flight_figures: limits.three_d || limits.gap.is_some(),
        }
    }

    /// The graph of an instance file (validated first: every error names the field).
    ///
    /// Paths of such a graph report energy and gap figures when the instance has per-move
    /// messages or energy, or a gap limit; their points carry no altitude (the file records none).
    pub fn from_instance(instance: &Instance) -> Result<PlanningGraph, PlanningError> {
        instance.validate()?;
        let index: std::collections::HashMap<u64, usize> = instance
            .nodes
            .iter()
            .enumerate()
            .map(|(k, n)| (n.id, k))
            .collect();
        let nodes = instance
            .nodes
            .iter()
            .map(|n| GraphNode {
                id: n.id,
                place: Place::Given,
                q: n.q,
                r: n.r,
                x_m: n.x_m,
                y_m: n.y_m,
                z_m: 0.0,
                alt_amsl_m: None,
                p_loss: n.p_loss,
            })
            .collect();
        let moves = instance
            .moves
            .iter()
            .map(|m| GraphMove {
                from: index[&m.from],
                to: index[&m.to],
                kind: MoveKind::Given,
                time_s: m.cost_s,
                p_loss: m.p_ij,
                messages: m.messages,
                energy_j: m.energy_j,
            })
            .collect();
        let flight_like = instance
            .moves
            .iter()
            .any(|m| m.messages.is_some() || m.energy_j.is_some());
        let gap = instance.gap.as_ref().map(|g| (g.loss_threshold, g.max_s));
        Ok(PlanningGraph {
            nodes,
            moves,
            o: index[&instance.o],
            d: index[&instance.d],
            energy_budget_j: instance.energy_budget_j,
            gap,
            battery_wh: None,
            seed: instance.seed,
            three_d: false,
            flight_figures: flight_like || gap.is_some(),
        })
    }

    /// The instance file of this graph, planned at `delta`: every move, as built.
    pub fn to_instance(&self, delta: f64) -> Instance {
        Instance {
            nodes: self
                .nodes
                .iter()
                .map(|n| InstanceNode {
                    id: n.id,
                    q: n.q,
                    r: n.r,
                    x_m: n.x_m,
                    y_m: n.y_m,
                    p_loss: n.p_loss,
                })
                .collect(),
            moves: self
                .moves
                .iter()
                .map(|m| InstanceMove {
                    from: self.nodes[m.from].id,
                    to: self.nodes[m.to].id,
                    cost_s: m.time_s,
                    p_ij: m.p_loss,
                    messages: m.messages,
                    energy_j: m.energy_j,
                })
                .collect(),
            o: self.nodes[self.o].id,
            d: self.nodes[self.d].id,
            delta,
            seed: self.seed,
            energy_budget_j: self.energy_budget_j,
            gap: self.gap.map(|(loss_threshold, max_s)| InstanceGap {
                loss_threshold,
                max_s,
            }),
        }
    }

    /// The nodes.
    pub fn nodes(&self) -> &[GraphNode] {
        &self.nodes
    }

    /// The moves, as built (before dominated moves are dropped for a solve).
    pub fn moves(&self) -> &[GraphMove] {
        &self.moves
    }

    /// The origin node.
    pub fn o(&self) -> &GraphNode {
        &self.nodes[self.o]
    }

    /// The destination node.
    pub fn d(&self) -> &GraphNode {
        &self.nodes[self.d]
    }

    /// The indices of the moves an optimal path may take at `delta`: every move but the parallel
    /// moves that another dominates, in the order of their tail, head and index (the order of the
    /// solver's graph, which it then builds in one pass); `None` once `stop` has expired.
    ///
    /// A move `e` between two nodes is dominated by a parallel move `f` (another speed) when `f`
    /// takes no longer, spends no more energy, has no higher loss, and adds at least as much to
    /// the delivery constraint, `n_f (1 - P_f - delta) >= n_e (1 - P_e - delta)`, and is strictly
    /// better in one of them (or equal and listed first). Swapping `e` for `f` in any path keeps
    /// it feasible (the gap run only shortens) and no slower, and among least-time paths delivers
    /// no less, so dropping `e` changes no answer. (At equal times the two must carry as many
    /// messages: a path's ratio could otherwise prefer either.) For a move that loses more than
    /// `1 - delta`, the fastest speed usually dominates the slower ones.
    fn kept_moves(&self, delta: f64, stop: &Stop) -> Option<Vec<usize>> {
        // the moves by tail (a counting sort), then by head and index within each tail's few
        let n = self.nodes.len();
        let mut start = vec![0usize; n + 1];
        for m in &self.moves {
            start[m.from + 1] += 1;
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut order = vec![0usize; self.moves.len()];
        for (k, m) in self.moves.iter().enumerate() {
            order[fill[m.from]] = k;
            fill[m.from] += 1;
        }
        drop(fill);
        let key = |k: usize| {
            let m = &self.moves[k];
            let n = m.messages.unwrap_or(1.0);
            (
                m.time_s,
                m.energy_j.unwrap_or(0.0),
                m.p_loss,
                n * (1.0 - m.p_loss - delta),
                n,
            )
        };
        let dominates = |f: usize, e: usize| {
            let (tf, ef, pf, wf, nf) = key(f);
            let (te, ee, pe, we, ne) = key(e);
            // at equal times the tie rule compares ratios, which only equal message counts keep
            // in order (trackplan's moves carry t / T messages, so equal times have equal counts)
            let no_worse = tf <= te && ef <= ee && pf <= pe && wf >= we && (tf < te || nf == ne);
            let better = tf < te || ef < ee || pf < pe || wf > we;
            no_worse && (better || f < e)
        };
        let mut keep = vec![true; self.moves.len()];
        for v in 0..n {
            if v % STOP_EVERY_NODES == 0 && stop.expired() {
                return None;
            }
            let out = &mut order[start[v]..start[v + 1]];
            // indices ascend within a tail already: a stable sort by head keeps them so
            out.sort_by_key(|&k| self.moves[k].to);
            for ks in out.chunk_by(|&a, &b| self.moves[a].to == self.moves[b].to) {
                if ks.len() < 2 {
                    continue;
                }
                for &e in ks {
                    if ks.iter().any(|&f| f != e && keep[f] && dominates(f, e)) {
                        keep[e] = false;
                    }
                }
            }
        }
        order.retain(|&k| keep[k]);
        Some(order)
    }

    /// Plans on the graph at `delta`: the exact constrained search (ties to the most delivering
    /// of the least-time paths) and the shortest path, with every figure of both paths.
    ///
    /// The time budget counts from `started`: building the graph is charged to it as well.
    pub fn plan(
        &self,
        delta: f64,
        budget: &Budget,
        started: Instant,
    ) -> Result<Plan, PlanningError> {
        self.plan_until(delta, budget, started, &Stop::of_budget(budget, started))
    }

    /// [`PlanningGraph::plan`], with the passes before the search (dropping dominated moves, the
    /// solver's graph, the shortest path) given up at `stop` ([`PlanningError::Stopped`]); a
    /// search cut by `stop` (the budget's deadline or flag) returns its best path and bound.
    pub fn plan_until(
        &self,
        delta: f64,
        budget: &Budget,
        started: Instant,
        stop: &Stop,
    ) -> Result<Plan, PlanningError> {
        let stopped = |phase| PlanningError::Stopped {
            phase,
            cancelled: stop.cancelled(),
        };
        let kept = self
            .kept_moves(delta, stop)
            .ok_or_else(|| stopped("dropping dominated moves"))?;
        let mut moves: Vec<Move> = Vec::with_capacity(kept.len());
        for (i, &k) in kept.iter().enumerate() {
            if i % STOP_EVERY_MOVES == 0 && stop.expired() {
                return Err(stopped("building the solver's graph"));
            }
            let m = &self.moves[k];
            moves.push(Move {
                from: NodeId(m.from),
                to: NodeId(m.to),
                cost_s: m.time_s,
                score: 1.0 - m.p_loss,
                messages: m.messages.unwrap_or(1.0),
                energy_j: m.energy_j.unwrap_or(0.0),
            });
        }
        let graph = Graph::from_moves_until(self.nodes.len(), &moves, &|| stop.expired())?
            .ok_or_else(|| stopped("building the solver's graph"))?;
        drop(moves);
        if stop.expired() {
            return Err(stopped("building the solver's graph"));
        }
        let mut problem = Problem::new(&graph, NodeId(self.o), NodeId(self.d), delta)?;
        if let Some(b) = self.energy_budget_j {
            problem = problem.with_energy_budget(b)?;
        }
        if let Some((loss_threshold, max_s)) = self.gap {
            problem = problem.with_gap_limit(loss_threshold, max_s)?;
        }
        // Among least-time paths, the one that delivers most (proven).
        let problem = problem.with_ties(Ties::MostDelivered);
        // Beside the plan, before the search (one Dijkstra pass, charged to the budget, so that a
        // search cut at the deadline ends there).
        let shortest = shortest_path(&problem);
        if stop.expired() {
            return Err(stopped("finding the shortest path"));
        }
        let solution = solve_since(&problem, budget, started);
        let (status, reason) = match solution.status {
            Status::Optimal => (PlanStatus::Optimal, None),
            Status::Infeasible(why) => (PlanStatus::Infeasible, Some(PlanReason::Infeasible(why))),
            Status::BudgetExhausted => (PlanStatus::Budget, Some(PlanReason::BudgetExhausted)),
        };
        let report = |p: &Path| self.report(p, &kept);
        Ok(Plan {
            status,
            least_time_proven: solution.least_time_proven(),
            reason,
            delta,
            planned: solution.path.as_ref().map(report),
            lower_bound_hops: solution.lower_bound_hops,
            lower_bound_s: solution.lower_bound_cost_s,
            shortest: shortest.as_ref().map(report),
            stats: SolveStats {
                solve_ms: solution.stats.solve_ms,
                labels: solution.stats.labels,
                iterations: solution.stats.iterations,
            },
            seed: self.seed,
        })
    }

    /// A solver path (moves indexing `kept`) in report form: every point and figure looked up in
    /// the nodes and moves it went through.
    fn report(&self, path: &Path, kept: &[usize]) -> PathReport {
        let moves: Vec<&GraphMove> = path
            .moves
            .iter()
            .map(|m| &self.moves[kept[m.index()]])
            .collect();
        let mut t_s = 0.0;
        let points: Vec<PathPoint> = path
            .nodes
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let n = &self.nodes[v.index()];
                let flight = self.three_d.then(|| {
                    let reached_by = k.checked_sub(1).map(|i| moves[i]);
                    t_s += reached_by.map_or(0.0, |m| m.time_s);
                    PointFlight {
                        z_m: n.z_m,
                        alt_amsl_m: n.alt_amsl_m,
                        speed_m_per_s: reached_by
                            .and_then(|m| m.kind.speed_m_per_s())
                            .unwrap_or(0.0),
                        t_s,
                    }
                });
                PathPoint {
                    id: n.id,
                    q: n.q,
                    r: n.r,
                    x_m: n.x_m,
                    y_m: n.y_m,
                    flight,
                }
            })
            .collect();
        let length_m = points
            .windows(2)
            .map(|w| ((w[1].x_m - w[0].x_m).powi(2) + (w[1].y_m - w[0].y_m).powi(2)).sqrt())
            .fold(0.0, |a, b| a + b);
        let flight = self.flight_figures.then(|| FlightFigures {
            energy_j: path.energy_j,
            battery_left_wh: self.battery_wh.map(|wh| wh - path.energy_j / 3600.0),
            longest_gap_s: path.longest_gap_s,
        });
        PathReport {
            node_losses: path
                .nodes
                .iter()
                .map(|v| self.nodes[v.index()].p_loss)
                .collect(),
            path: points,
            hops: path.hops(),
            length_m,
            delay_s: path.cost_s,
            delivery_ratio: path.delivery_ratio(),
            flight,
            move_times_s: moves.iter().map(|m| m.time_s).collect(),
            move_energies_j: moves.iter().map(|m| m.energy_j.unwrap_or(0.0)).collect(),
            energy_j: path.energy_j,
            longest_gap_s: path.longest_gap_s,
        }
    }
}
