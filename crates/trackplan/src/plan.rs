//! What a plan is: its status, the planned and the shortest path with every figure a front end
//! shows (points with altitude, speed and time; length, time, delivery; energy, battery, gap), the
//! proven bounds and the solver's statistics.
//!
//! Every front end (the CLI, the web server, Python, the sweep) gets its plans as this one type
//! from [`crate::pipeline::Prepared::plan`] (or [`crate::pipeline::plan_instance`] for an instance
//! file) and serialises it with [`crate::formats`].

use std::fmt;

use serde::Serialize;
use trackplan_planner::InfeasibleReason;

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
    /// Altitude above the elevation model's datum (mean sea level for most models), m: the
    /// ground under the AU plus `z_m` (only over an elevation model, `[terrain]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alt_amsl_m: Option<f64>,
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
    /// The energy of each move, J (0 where not modelled).
    #[serde(skip)]
    pub move_energies_j: Vec<f64>,
    /// The loss `P_i` of each point's node (its layer's map at that AU), for simulation.
    #[serde(skip)]
    pub node_losses: Vec<f64>,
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
    pub(crate) status: PlanStatus,
    pub(crate) least_time_proven: bool,
    pub(crate) reason: Option<PlanReason>,
    pub(crate) delta: f64,
    pub(crate) planned: Option<PathReport>,
    pub(crate) lower_bound_hops: Option<usize>,
    pub(crate) lower_bound_s: Option<f64>,
    pub(crate) shortest: Option<PathReport>,
    pub(crate) stats: SolveStats,
    pub(crate) seed: Option<u64>,
}

impl Plan {
    /// What was proven.
    pub fn status(&self) -> PlanStatus {
        self.status
    }

    /// Whether the planned path's time is proven least. `optimal` means this and the tie rule (the
    /// most delivering of the least-time paths) both proven; a plan whose budget ran out in the tie
    /// pass has its time proven but not its delivery among the least-time paths.
    pub fn least_time_proven(&self) -> bool {
        self.least_time_proven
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

    /// Whether the plan is a flight whose figures go beyond the paper's (3-D, several speeds, a
    /// battery or a gap limit): its paths carry energy and gap figures, and its bound is stated
    /// in seconds (its moves differ in time, so a bound in hops says little).
    pub fn is_flight(&self) -> bool {
        self.planned
            .as_ref()
            .or(self.shortest.as_ref())
            .is_some_and(|p| p.flight.is_some())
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

/// What stopped a plan before its search: its cancel flag or its deadline.
fn stop_cause(cancelled: &bool) -> &'static str {
    if *cancelled {
        "the plan was cancelled"
    } else {
        "the time budget ran out"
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
    /// A value of the request is refused (the message names the field).
    #[error("{field}: {message}")]
    Request {
        /// The request's field: `delta`, `origin_m`, `destination_m`.
        field: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// O and D fall in the same AU.
    #[error("the origin and the destination are in the same AU ({0}): there is nothing to plan")]
    SameAu(u64),
    /// The time budget ran out, or the plan was cancelled, before the search could start.
    #[error("{} while {phase}, before the search could start", stop_cause(.cancelled))]
    Stopped {
        /// The pass that was given up (`building the planning graph`, ...).
        phase: &'static str,
        /// The cancel flag was raised (otherwise the deadline passed).
        cancelled: bool,
    },
}
