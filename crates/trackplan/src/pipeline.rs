//! The pipeline that joins the pieces: scenario -> grid -> coverage -> planning graph -> plan.
//!
//! This is the only place where radio meets the planner: the loss maps become a graph of moves
//! ([`crate::layered`]), each with a time, a loss, messages and energy; the planner sees their
//! numbers and nothing else. [`Prepared::plan`] is the one way every front end (the CLI, the web
//! server, Python, the sweep) plans a scenario; [`plan_instance`] plans an instance file.

use std::time::Instant;

use trackplan_hex::{AuId, HexGrid, PointM};
use trackplan_planner::{Budget, Instance};

use crate::coverage::{self, CoverageMap};
use crate::graph::PlanningGraph;
use crate::layered::{planning_graph, GraphInputs};
use crate::plan::{Plan, PlanningError};
use crate::scenario::{check_delta, Scenario};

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
        let grid = scenario.area().grid();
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

    /// The AU containing `p`, or a [`PlanningError::Request`] naming `field` when `p` lies outside
    /// the area's AUs.
    fn snap(&self, field: &'static str, p: PointM) -> Result<AuId, PlanningError> {
        let area = self.scenario.area();
        let inside = p.x_m.is_finite()
            && p.y_m.is_finite()
            && (0.0..=area.width_m).contains(&p.x_m)
            && (0.0..=area.height_m).contains(&p.y_m);
        match self.grid.au_containing(p).filter(|_| inside) {
            Some(au) => Ok(au),
            None => Err(PlanningError::Request {
                field,
                message: format!(
                    "({}, {}) m is outside the area (0..{} m east, 0..{} m north)",
                    p.x_m, p.y_m, area.width_m, area.height_m
                ),
            }),
        }
    }

    /// The planning graph for a request's O and D (the scenario's where the request gives none).
    pub fn planning_graph(&self, request: &PlanRequest) -> Result<PlanningGraph, PlanningError> {
        let o = match request.origin_m {
            Some(p) => self.snap("origin_m", p)?,
            None => self.o,
        };
        let d = match request.destination_m {
            Some(p) => self.snap("destination_m", p)?,
            None => self.d,
        };
        if o == d {
            return Err(PlanningError::SameAu(o.index() as u64));
        }
        let layers: Vec<(f64, &CoverageMap)> = self.layers().collect();
        Ok(planning_graph(&GraphInputs {
            scenario: &self.scenario,
            grid: &self.grid,
            layers: &layers,
            o,
            d,
        }))
    }

    /// The delta a request plans for: its own, or the scenario's.
    pub fn delta_of(&self, request: &PlanRequest) -> f64 {
        request.delta.unwrap_or(self.scenario.mission().delta)
    }

    /// The instance file of a request (`trackplan export --instance`): every move of its graph.
    pub fn instance(&self, request: &PlanRequest) -> Result<Instance, PlanningError> {
        Ok(self
            .planning_graph(request)?
            .to_instance(self.delta_of(request)))
    }

    /// Plans the scenario: the fastest path from O to D whose expected delivery ratio is at least
    /// delta (proven optimal, proven infeasible, or the best found within the budget), beside the
    /// shortest path, with every figure of both. The one planning path of every front end.
    ///
    /// The time budget counts from the request's start (by default this call): building the graph
    /// is charged to it.
    pub fn plan(&self, request: &PlanRequest) -> Result<Plan, PlanningError> {
        let started = request.started.unwrap_or_else(Instant::now);
        let graph = self.planning_graph(request)?;
        graph.plan(self.delta_of(request), &request.budget, started)
    }
}

/// What to plan: delta, O and D (each the scenario's unless given), the solver's budget and the
/// clock it counts from. Values are validated as they are set.
#[derive(Clone, Debug, Default)]
pub struct PlanRequest {
    delta: Option<f64>,
    origin_m: Option<PointM>,
    destination_m: Option<PointM>,
    budget: Budget,
    started: Option<Instant>,
}

impl PlanRequest {
    /// The scenario's delta, O and D, no budget.
    pub fn new() -> PlanRequest {
        PlanRequest::default()
    }

    /// Plans for `delta` in (0, 1] instead of the scenario's.
    pub fn with_delta(mut self, delta: f64) -> Result<PlanRequest, PlanningError> {
        let delta = check_delta("delta", delta).map_err(|e| PlanningError::Request {
            field: "delta",
            message: e.to_string(),
        })?;
        self.delta = Some(delta);
        Ok(self)
    }

    /// Starts at `p` (m; snapped to its AU, which must be in the area) instead of the scenario's O.
    pub fn with_origin_m(mut self, p: PointM) -> PlanRequest {
        self.origin_m = Some(p);
        self
    }

    /// Ends at `p` (m) instead of the scenario's D.
    pub fn with_destination_m(mut self, p: PointM) -> PlanRequest {
        self.destination_m = Some(p);
        self
    }

    /// The solver's budget (time and labels).
    pub fn with_budget(mut self, budget: Budget) -> PlanRequest {
        self.budget = budget;
        self
    }

    /// Counts the time budget from `started` (a command's start, so that reading and the loss map
    /// are charged to it too).
    pub fn started_at(mut self, started: Instant) -> PlanRequest {
        self.started = Some(started);
        self
    }

    /// The budget.
    pub fn budget(&self) -> &Budget {
        &self.budget
    }
}

/// Plans an instance file: the same search and reports as [`Prepared::plan`], with every figure
/// the instance allows (energy and gap where its moves carry them; no altitudes).
pub fn plan_instance(instance: &Instance, budget: &Budget) -> Result<Plan, PlanningError> {
    let started = Instant::now();
    PlanningGraph::from_instance(instance)?.plan(instance.delta, budget, started)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::PlanStatus;
    use crate::scenario::Preset;
    use trackplan_hex::PointM;

    #[test]
    fn instance_has_six_moves_per_interior_au_and_eq16_losses() {
        let p = Prepared::new(Scenario::preset(Preset::Demo, 5, 7).unwrap());
        let inst = p.instance(&PlanRequest::new()).unwrap();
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
        let plan = p.plan(&PlanRequest::new()).unwrap();
        assert_eq!(plan.status(), PlanStatus::Optimal);
        let shortest = plan.shortest().unwrap();
        assert!((plan.planned().unwrap().length_m - shortest.length_m).abs() < 1e-9);
    }
}
