//! The pipeline that joins the pieces: scenario -> grid -> coverage -> planning instance -> plan.
//!
//! This is the only place where radio meets the planner: the loss map becomes a graph of moves, each
//! with a cost `c_ij = d_ij / S` (s) and a success score `1 - P_ij` (eq. 15-16); the planner sees
//! nothing else.

use std::fmt;

use serde::Serialize;
use trackplan_hex::{AuId, HexGrid};
use trackplan_planner::{
    shortest_path, solve_since, Budget, InfeasibleReason, Instance, InstanceMove, InstanceNode,
    Path, Status, Ties,
};
use trackplan_radio::{move_loss, n_max};

use crate::coverage::{self, CoverageMap};
use crate::scenario::Scenario;

/// Everything computed from a scenario before planning: the grid, the loss map, and O and D snapped
/// to their AUs. Built only by [`Prepared::new`], so the parts always agree.
#[derive(Clone, Debug)]
pub struct Prepared {
    scenario: Scenario,
    grid: HexGrid,
    /// One loss map per altitude layer, lowest first.
    layers: Vec<CoverageMap>,
    o: AuId,
    d: AuId,
}

impl Prepared {
    /// Builds the grid and the loss map, and snaps O and D to their AUs.
    pub fn new(scenario: Scenario) -> Prepared {
        Self::build(scenario, None).expect("without a deadline every AU is computed")
    }

    /// [`Prepared::new`], given up (`None`) once `deadline` has passed (the loss map is computed
    /// until then).
    pub fn new_until(scenario: Scenario, deadline: std::time::Instant) -> Option<Prepared> {
        Self::build(scenario, Some(deadline))
    }

    fn build(scenario: Scenario, deadline: Option<std::time::Instant>) -> Option<Prepared> {
        let area = scenario.area();
        let grid = HexGrid::new(area.width_m, area.height_m, area.au_radius_m);
        let layers = scenario
            .flight()
            .altitudes_m
            .iter()
            .map(|&z| coverage::compute_until_at(&scenario, &grid, z, deadline))
            .collect::<Option<Vec<_>>>()?;
        Some(Self::from_parts(scenario, grid, layers))
    }

    fn from_parts(scenario: Scenario, grid: HexGrid, layers: Vec<CoverageMap>) -> Prepared {
        let mission = scenario.mission();
        // The scenario guarantees O and D inside the area, so the grid is not empty.
        let snap = |p| grid.au_containing(p).unwrap_or(AuId::new(0));
        let (o, d) = (snap(mission.origin_m), snap(mission.destination_m));
        Prepared {
            scenario,
            grid,
            layers,
            o,
            d,
        }
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The grid of AUs.
    pub fn grid(&self) -> &HexGrid {
        &self.grid
    }

    /// The loss map of the lowest layer (the only one of a flight at one altitude), in AU order.
    pub fn coverage(&self) -> &CoverageMap {
        &self.layers[0]
    }

    /// The loss maps of every altitude layer, lowest first, with their altitudes.
    pub fn layers(&self) -> impl Iterator<Item = (f64, &CoverageMap)> {
        self.scenario
            .flight()
            .altitudes_m
            .iter()
            .copied()
            .zip(self.layers.iter())
    }

    /// The AU of O.
    pub fn o(&self) -> AuId {
        self.o
    }

    /// The AU of D.
    pub fn d(&self) -> AuId {
        self.d
    }

    /// The planning instance. At one altitude and one speed without a battery or zones: one node
    /// per AU (id = AU id), one move per neighbour pair and direction. Otherwise the layered graph
    /// of a 3-D flight ([`crate::layered`]).
    pub fn instance(&self) -> Instance {
        if self.scenario.flight().is_3d() {
            return crate::layered::instance(self);
        }
        let mut instance = self.flat_instance();
        instance.gap = self.gap();
        instance
    }

    /// The gap limit of the scenario, as the planner takes it.
    pub(crate) fn gap(&self) -> Option<trackplan_planner::instance::InstanceGap> {
        self.scenario.flight().gap.map(|(loss_threshold, max_s)| {
            trackplan_planner::instance::InstanceGap {
                loss_threshold,
                max_s,
            }
        })
    }

    /// The paper's instance: one layer, one speed.
    fn flat_instance(&self) -> Instance {
        let uav = self.scenario.uav();
        let move_length_m = self.grid.layout().move_length_m();
        let cost_s = move_length_m / uav.speed_m_per_s;
        // The UAV flies centre to centre: half of each move in each AU (eq. 15).
        let n_half = n_max(
            1.0 / uav.message_period_s,
            move_length_m / 2.0,
            uav.speed_m_per_s,
        );
        let cells = self.coverage().cells();
        let nodes = cells
            .iter()
            .map(|c| InstanceNode {
                id: c.id.index() as u64,
                q: c.q,
                r: c.r,
                x_m: c.x_m,
                y_m: c.y_m,
                p_loss: c.p_loss,
            })
            .collect();
        let mut moves = Vec::with_capacity(self.grid.len() * 6);
        for from in self.grid.ids() {
            let p_i = cells[from.index()].p_loss;
            for to in self.grid.neighbours(from) {
                let p_j = cells[to.index()].p_loss;
                moves.push(InstanceMove {
                    from: from.index() as u64,
                    to: to.index() as u64,
                    cost_s,
                    p_ij: move_loss(n_half, p_i, n_half, p_j),
                    messages: None,
                    energy_j: None,
                });
            }
        }
        Instance {
            nodes,
            moves,
            o: self.o.index() as u64,
            d: self.d.index() as u64,
            delta: self.scenario.mission().delta,
            seed: Some(self.scenario.seed()),
            energy_budget_j: None,
            gap: None,
        }
    }
}

/// A point of a path in a report: the AU (or instance node) and its centre.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PathPoint {
    /// The node's id in the instance (the AU id when planning a scenario).
    pub id: u64,
    /// Axial column of the AU.
    pub q: i32,
    /// Axial row of the AU.
    pub r: i32,
    /// Centre, metres east.
    pub x_m: f64,
    /// Centre, metres north.
    pub y_m: f64,
    /// The flight at this point (3-D flights only).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub flight: Option<PointFlight>,
}

/// Where the drone is at a point of a 3-D flight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PointFlight {
    /// Altitude above ground, m (0 on the ground at O and D).
    pub z_m: f64,
    /// Speed of the move that reaches this point, m/s (a vertical move: its climb or descent
    /// rate; 0 at O).
    pub speed_m_per_s: f64,
    /// Time since take-off, s.
    pub t_s: f64,
}

/// The figures of a 3-D flight, beside the path's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FlightFigures {
    /// Propulsion and radio energy of the flight, J.
    pub energy_j: f64,
    /// Battery left at D, Wh (with a battery).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub battery_left_wh: Option<f64>,
    /// Longest run of consecutive time in outage moves, s.
    pub longest_gap_s: f64,
}

/// A path as reported: its AUs and its figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PathReport {
    /// The AUs from O to D.
    pub path: Vec<PathPoint>,
    /// Number of moves.
    pub hops: usize,
    /// Length along the AU centres, m.
    pub length_m: f64,
    /// Flight time (the sum of the move costs), s.
    pub delay_s: f64,
    /// Expected ratio of delivered position messages.
    pub delivery_ratio: f64,
    /// Energy, battery and longest gap (3-D flights and flights with a gap limit).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub flight: Option<FlightFigures>,
    /// The time of each move, s.
    #[serde(skip)]
    pub move_times_s: Vec<f64>,
    /// Energy of the path's moves, J (0 where the instance has none).
    #[serde(skip)]
    pub energy_j: f64,
    /// Longest run of consecutive time in outage moves (loss at least the outage threshold), s.
    #[serde(skip)]
    pub longest_gap_s: f64,
}

/// What the planner proved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PlanStatus {
    /// The planned path is optimal.
    Optimal,
    /// No path meets delta (proven).
    Infeasible,
    /// The search budget ran out: the best path found (if any) and a proven lower bound.
    Budget,
}

impl PlanStatus {
    /// The status as written in files: `optimal`, `infeasible` or `budget`.
    pub fn as_str(self) -> &'static str {
        match self {
            PlanStatus::Optimal => "optimal",
            PlanStatus::Infeasible => "infeasible",
            PlanStatus::Budget => "budget",
        }
    }

    /// Whether the answer is proven (optimal or infeasible).
    pub fn is_proven(self) -> bool {
        self != PlanStatus::Budget
    }
}

impl fmt::Display for PlanStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a plan has no proven optimal path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanReason {
    /// No path meets delta, for this reason.
    Infeasible(InfeasibleReason),
    /// The search budget ran out before optimality was proven.
    BudgetExhausted,
}

impl fmt::Display for PlanReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlanReason::Infeasible(why) => why.fmt(f),
            PlanReason::BudgetExhausted => {
                f.write_str("the search budget ran out before optimality was proven")
            }
        }
    }
}

/// Solver statistics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveStats {
    /// Wall-clock solve time, ms.
    pub solve_ms: f64,
    /// Labels (partial paths) the search created.
    pub labels: u64,
    /// Deepening iterations run.
    pub iterations: u64,
}

/// The outcome of planning one instance: the planned path (if any), the shortest path, and what was
/// proven.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    status: PlanStatus,
    reason: Option<PlanReason>,
    delta: f64,
    planned: Option<PathReport>,
    lower_bound_hops: Option<usize>,
    lower_bound_s: Option<f64>,
    shortest: Option<PathReport>,
    stats: SolveStats,
    seed: Option<u64>,
}

impl Plan {
    /// What was proven.
    pub fn status(&self) -> PlanStatus {
        self.status
    }

    /// Why there is no proven optimal path (`None` when optimal).
    pub fn reason(&self) -> Option<PlanReason> {
        self.reason
    }

    /// The delivery threshold planned for.
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// The planned path: optimal, or the best found when the budget ran out.
    pub fn planned(&self) -> Option<&PathReport> {
        self.planned.as_ref()
    }

    /// The shortest path (Dijkstra on the move costs), whatever its delivery ratio.
    pub fn shortest(&self) -> Option<&PathReport> {
        self.shortest.as_ref()
    }

    /// Proven lower bound on the hops of any elementary path that meets delta.
    pub fn lower_bound_hops(&self) -> Option<usize> {
        self.lower_bound_hops
    }

    /// Proven lower bound on the time of any path that meets every constraint, s.
    pub fn lower_bound_s(&self) -> Option<f64> {
        self.lower_bound_s
    }

    /// Solver statistics.
    pub fn stats(&self) -> SolveStats {
        self.stats
    }

    /// The seed recorded in the instance.
    pub fn seed(&self) -> Option<u64> {
        self.seed
    }
}

/// Why an instance cannot be planned.
#[derive(Debug, thiserror::Error)]
pub enum PlanningError {
    /// The instance is malformed (the message names the field).
    #[error("{0}")]
    Instance(#[from] trackplan_planner::InstanceError),
    /// The solver refused the problem (an origin or destination out of range, a bad delta).
    #[error("{0}")]
    Problem(#[from] trackplan_planner::PlanError),
}

/// Plans on an instance: the shortest path and the exact constrained search.
///
/// The time budget counts from the call: building the graph is charged to it as well.
pub fn plan(instance: &Instance, budget: &Budget) -> Result<Plan, PlanningError> {
    let started = std::time::Instant::now();
    let reduced = without_dominated_moves(instance);
    let instance = reduced.as_ref().unwrap_or(instance);
    let (graph, _, _) = instance.graph()?;
    // Among least-time paths, the one that delivers most (proven).
    let problem = instance.problem(&graph)?.with_ties(Ties::MostDelivered);
    let solution = solve_since(&problem, budget, started);
    let (status, reason) = match solution.status {
        Status::Optimal => (PlanStatus::Optimal, None),
        Status::Infeasible(why) => (PlanStatus::Infeasible, Some(PlanReason::Infeasible(why))),
        Status::BudgetExhausted => (PlanStatus::Budget, Some(PlanReason::BudgetExhausted)),
    };
    Ok(Plan {
        status,
        reason,
        delta: instance.delta,
        planned: solution.path.as_ref().map(|p| path_report(instance, p)),
        lower_bound_hops: solution.lower_bound_hops,
        lower_bound_s: solution.lower_bound_cost_s,
        shortest: shortest_path(&problem).map(|p| path_report(instance, &p)),
        stats: SolveStats {
            solve_ms: solution.stats.solve_ms,
            labels: solution.stats.labels,
            iterations: solution.stats.iterations,
        },
        seed: instance.seed,
    })
}

/// The instance without the parallel moves that no optimal path takes, or `None` when every move
/// may be taken.
///
/// A move `e` between two nodes is dominated by a parallel move `f` (another speed) when `f` takes no
/// longer, spends no more energy, has no higher loss, and adds at least as much to the delivery
/// constraint, `n_f (1 - P_f - delta) >= n_e (1 - P_e - delta)`, and is strictly better in one of
/// them (or equal and listed first). Swapping `e` for `f` in any path keeps it feasible (the gap
/// run only shortens) and no slower, and among least-time paths delivers no less, so dropping
/// `e` changes no answer. (At equal times the two must carry as many messages: a path's ratio
/// could otherwise prefer either.) For a move that loses more than `1 - delta`, the fastest speed
/// usually dominates the slower ones.
fn without_dominated_moves(instance: &Instance) -> Option<Instance> {
    // the moves grouped by their two nodes: one sort, no allocation per group
    let mut order: Vec<(u64, u64, usize)> = instance
        .moves
        .iter()
        .enumerate()
        .map(|(k, m)| (m.from, m.to, k))
        .collect();
    order.sort_unstable();
    let groups: Vec<&[(u64, u64, usize)]> = order
        .chunk_by(|a, b| (a.0, a.1) == (b.0, b.1))
        .filter(|ks| ks.len() > 1)
        .collect();
    if groups.is_empty() {
        return None;
    }
    let delta = instance.delta;
    let key = |k: usize| {
        let m = &instance.moves[k];
        let n = m.messages.unwrap_or(1.0);
        (
            m.cost_s,
            m.energy_j.unwrap_or(0.0),
            m.p_ij,
            n * (1.0 - m.p_ij - delta),
            n,
        )
    };
    let dominates = |f: usize, e: usize| {
        let (tf, ef, pf, wf, nf) = key(f);
        let (te, ee, pe, we, ne) = key(e);
        // at equal times the tie rule compares ratios, which only equal message counts keep in
        // order (trackplan's moves carry t / T messages, so equal times have equal counts)
        let no_worse = tf <= te && ef <= ee && pf <= pe && wf >= we && (tf < te || nf == ne);
        let better = tf < te || ef < ee || pf < pe || wf > we;
        no_worse && (better || f < e)
    };
    let mut keep = vec![true; instance.moves.len()];
    for ks in groups {
        for &(_, _, e) in ks {
            if ks
                .iter()
                .any(|&(_, _, f)| f != e && keep[f] && dominates(f, e))
            {
                keep[e] = false;
            }
        }
    }
    if keep.iter().all(|&k| k) {
        return None;
    }
    let mut reduced = instance.clone();
    reduced.moves = instance
        .moves
        .iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(m, _)| m.clone())
        .collect();
    Some(reduced)
}

/// Plans `instance` (made by `prepared`, perhaps with another delta) and, for a 3-D flight or a
/// flight with a gap limit, adds the flight's figures: altitude, speed and time at every point,
/// energy, battery left, longest gap.
pub fn plan_prepared(
    prepared: &Prepared,
    instance: &Instance,
    budget: &Budget,
) -> Result<Plan, PlanningError> {
    let mut plan = plan(instance, budget)?;
    let fl = prepared.scenario().flight();
    if fl.is_3d() || fl.gap.is_some() {
        let battery_wh = fl.battery_wh;
        let three_d = fl.is_3d();
        for report in [plan.planned.as_mut(), plan.shortest.as_mut()]
            .into_iter()
            .flatten()
        {
            if three_d {
                crate::layered::decorate(prepared, report);
            }
            report.flight = Some(FlightFigures {
                energy_j: report.energy_j,
                battery_left_wh: battery_wh.map(|wh| wh - report.energy_j / 3600.0),
                longest_gap_s: report.longest_gap_s,
            });
        }
    }
    Ok(plan)
}

/// A solver path in report form: node ids to AU points, length from the centres' coordinates.
pub fn path_report(instance: &Instance, path: &Path) -> PathReport {
    let points: Vec<PathPoint> = path
        .nodes
        .iter()
        .map(|&k| {
            let n = &instance.nodes[k.index()];
            PathPoint {
                id: n.id,
                q: n.q,
                r: n.r,
                x_m: n.x_m,
                y_m: n.y_m,
                flight: None,
            }
        })
        .collect();
    let length_m = points
        .windows(2)
        .map(|w| ((w[1].x_m - w[0].x_m).powi(2) + (w[1].y_m - w[0].y_m).powi(2)).sqrt())
        .fold(0.0, |a, b| a + b);
    PathReport {
        path: points,
        hops: path.hops(),
        length_m,
        delay_s: path.cost_s,
        delivery_ratio: path.delivery_ratio(),
        flight: None,
        move_times_s: path
            .moves
            .iter()
            .map(|m| instance.moves[m.index()].cost_s)
            .collect(),
        energy_j: path.energy_j,
        longest_gap_s: path.longest_gap_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Preset;
    use trackplan_hex::PointM;

    #[test]
    fn instance_has_six_moves_per_interior_au_and_eq16_losses() {
        let p = Prepared::new(Scenario::preset(Preset::Demo, 5, 7).unwrap());
        let inst = p.instance();
        assert_eq!(inst.nodes.len(), 986);
        let interior = p.grid.au_containing(PointM::new(125.0, 125.0)).unwrap();
        assert_eq!(
            inst.moves
                .iter()
                .filter(|m| m.from == interior.index() as u64)
                .count(),
            6
        );
        for m in &inst.moves {
            let (pi, pj) = (
                inst.nodes[m.from as usize].p_loss,
                inst.nodes[m.to as usize].p_loss,
            );
            assert!((m.p_ij - (pi + pj) / 2.0).abs() < 1e-12);
            assert!((m.cost_s - 5.0 * 3f64.sqrt() / 10.0).abs() < 1e-12);
        }
    }

    #[test]
    fn at_low_delta_the_paper_preset_plans_the_shortest_length() {
        let sc = Scenario::preset(Preset::Paper, 25, 7)
            .unwrap()
            .with_delta(0.1)
            .unwrap();
        let p = Prepared::new(sc);
        let plan = plan(&p.instance(), &Budget::default()).unwrap();
        assert_eq!(plan.status(), PlanStatus::Optimal);
        let shortest = plan.shortest().unwrap();
        assert!((plan.planned().unwrap().length_m - shortest.length_m).abs() < 1e-9);
    }
}
