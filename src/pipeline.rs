//! The pipeline that joins the pieces: scenario -> grid -> coverage -> planning instance -> plan.
//!
//! This is the only place where radio meets the planner: the loss map becomes a graph of moves, each
//! with a cost `c_ij = d_ij / S` (s) and a success score `1 - P_ij` (eq. 15-16); the planner sees
//! nothing else.

use serde::Serialize;
use trackplan_planner::{
    shortest_path, solve, Budget, Instance, InstanceMove, InstanceNode, Path, Solution, Status,
};
use trackplan_radio::{move_loss, n_max};

use crate::coverage::{self, CoverageMap};
use crate::grid::HexGrid;
use crate::scenario::Scenario;

/// Everything computed from a scenario before planning.
#[derive(Clone, Debug)]
pub struct Prepared {
    pub scenario: Scenario,
    pub grid: HexGrid,
    pub coverage: CoverageMap,
    /// AU of O and of D.
    pub o: usize,
    pub d: usize,
}

impl Prepared {
    /// Builds the grid and the loss map, and snaps O and D to their AUs.
    pub fn new(scenario: Scenario) -> Prepared {
        let grid = HexGrid::new(
            scenario.area.width_m,
            scenario.area.height_m,
            scenario.area.au_radius_m,
        );
        let coverage = coverage::compute(&scenario, &grid);
        let (ox, oy) = scenario.mission.origin_m;
        let (dx, dy) = scenario.mission.destination_m;
        // The scenario guarantees O and D inside the area, so the grid is not empty.
        let o = grid.au_containing(ox, oy).unwrap_or(0);
        let d = grid.au_containing(dx, dy).unwrap_or(0);
        Prepared {
            scenario,
            grid,
            coverage,
            o,
            d,
        }
    }

    /// The planning instance: one node per AU (id = AU id), one move per neighbour pair and direction.
    pub fn instance(&self) -> Instance {
        let s = &self.scenario;
        let move_length_m = self.grid.move_length_m();
        let cost_s = move_length_m / s.uav.speed_m_per_s;
        // The UAV flies centre to centre: half of each move in each AU (eq. 15).
        let n_half = n_max(
            1.0 / s.uav.message_period_s,
            move_length_m / 2.0,
            s.uav.speed_m_per_s,
        );
        let nodes = self
            .coverage
            .cells
            .iter()
            .map(|c| InstanceNode {
                id: c.id as u64,
                q: c.q,
                r: c.r,
                x_m: c.x_m,
                y_m: c.y_m,
                p_loss: c.p_loss,
            })
            .collect();
        let mut moves = Vec::with_capacity(self.grid.len() * 6);
        for from in 0..self.grid.len() {
            let p_i = self.coverage.cells[from].p_loss;
            for to in self.grid.neighbours(from) {
                let p_j = self.coverage.cells[to].p_loss;
                moves.push(InstanceMove {
                    from: from as u64,
                    to: to as u64,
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
            o: self.o as u64,
            d: self.d as u64,
            delta: s.mission.delta,
            seed: Some(s.seed),
            energy_budget_j: None,
            gap: None,
        }
    }
}

/// A point of a path in a report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PathPoint {
    pub id: u64,
    pub q: i32,
    pub r: i32,
    pub x_m: f64,
    pub y_m: f64,
}

/// A path as reported: its AUs and its figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PathReport {
    pub path: Vec<PathPoint>,
    pub hops: usize,
    pub length_m: f64,
    pub delay_s: f64,
    pub delivery_ratio: f64,
}

/// Solver statistics as reported.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StatsReport {
    /// Wall-clock solve time; `None` where the output must be reproducible byte for byte.
    pub solve_ms: Option<f64>,
    pub labels: u64,
    pub iterations: u64,
}

/// The outcome of `trackplan plan`, as written to JSON.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanReport {
    /// `optimal`, `infeasible` or `budget`.
    pub status: &'static str,
    /// Why no path is returned (infeasible), or what ran out (budget).
    pub reason: Option<String>,
    pub delta: f64,
    /// The planned path (empty when there is none).
    pub path: Vec<PathPoint>,
    pub hops: Option<usize>,
    pub length_m: Option<f64>,
    pub delay_s: Option<f64>,
    pub delivery_ratio: Option<f64>,
    /// Proven lower bound on the hops of any elementary path that meets delta.
    pub lower_bound_hops: Option<usize>,
    /// The shortest path (Dijkstra), whatever its delivery ratio.
    pub shortest: Option<PathReport>,
    pub stats: StatsReport,
    pub seed: Option<u64>,
}

impl PlanReport {
    /// The planned path as a [`PathReport`], if there is one.
    pub fn planned(&self) -> Option<PathReport> {
        Some(PathReport {
            path: self.path.clone(),
            hops: self.hops?,
            length_m: self.length_m?,
            delay_s: self.delay_s?,
            delivery_ratio: self.delivery_ratio?,
        })
    }
}

/// Why an instance cannot be planned.
#[derive(Debug, thiserror::Error)]
pub enum PlanningError {
    #[error("{0}")]
    Instance(#[from] trackplan_planner::InstanceError),
    /// The solver refused the problem (an origin or destination out of range, a bad delta).
    #[error("{0}")]
    Problem(String),
}

/// Plans on an instance: the shortest path and the exact constrained search.
pub fn plan(instance: &Instance, budget: &Budget) -> Result<(PlanReport, Solution), PlanningError> {
    let (graph, _, _) = instance.graph()?;
    let problem = instance
        .problem(&graph)
        .map_err(|e| PlanningError::Problem(e.to_string()))?;
    let solution = solve(&problem, budget);
    let shortest = shortest_path(&problem).map(|p| path_report(instance, &p));
    let (status, reason) = match &solution.status {
        Status::Optimal => ("optimal", None),
        Status::Infeasible(why) => ("infeasible", Some(why.to_string())),
        Status::BudgetExhausted => (
            "budget",
            Some("the search budget ran out before optimality was proven".to_string()),
        ),
    };
    let planned = solution.path.as_ref().map(|p| path_report(instance, p));
    let report = PlanReport {
        status,
        reason,
        delta: instance.delta,
        path: planned.as_ref().map(|p| p.path.clone()).unwrap_or_default(),
        hops: planned.as_ref().map(|p| p.hops),
        length_m: planned.as_ref().map(|p| p.length_m),
        delay_s: planned.as_ref().map(|p| p.delay_s),
        delivery_ratio: planned.as_ref().map(|p| p.delivery_ratio),
        lower_bound_hops: solution.lower_bound_hops,
        shortest,
        stats: StatsReport {
            solve_ms: Some(solution.stats.solve_ms),
            labels: solution.stats.labels,
            iterations: solution.stats.iterations,
        },
        seed: instance.seed,
    };
    Ok((report, solution))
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Preset;

    #[test]
    fn instance_has_six_moves_per_interior_au_and_eq16_losses() {
        let p = Prepared::new(Scenario::preset(Preset::Demo, 5, 7).unwrap());
        let inst = p.instance();
        assert_eq!(inst.nodes.len(), 986);
        let interior = p.grid.au_containing(125.0, 125.0).unwrap();
        assert_eq!(
            inst.moves
                .iter()
                .filter(|m| m.from == interior as u64)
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
        let (report, _) = plan(&p.instance(), &Budget::default()).unwrap();
        assert_eq!(report.status, "optimal");
        let shortest = report.shortest.as_ref().unwrap();
        assert!((report.length_m.unwrap() - shortest.length_m).abs() < 1e-9);
    }
}
