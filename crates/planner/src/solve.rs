//! The solver: screens, the root bound, the deepening levels with the primal heuristic, and the
//! tie-breaking passes. The problem and the exactness contract are on the crate's front page.
//!
//! # The method, and why
//! This is a resource-constrained elementary shortest path problem (RCSPP) with one
//! "collectable" resource (the delivery slack, which may grow or shrink along a path), one
//! consumable resource (energy) and one resource that resets (the current gap). The literature
//! offers labelling algorithms (Irnich and Desaulniers 2005), their bidirectional variants,
//! ng-route and DSSR relaxations of elementarity (Baldacci, Mingozzi and Roberti 2011;
//! Righini and Salani 2008), and the *pulse* algorithm (Lozano and Medaglia 2013): a
//! depth-first search that prunes with completion bounds from backward Dijkstra passes. We use
//! the pulse algorithm, because (i) the slack is not monotone along a path, so labels dominate
//! poorly and label-setting methods keep huge fronts, while a depth-first search needs memory
//! only for the current path; (ii) elementarity is then free (a visited set); (iii) the
//! backward bounds it needs are cheap on these sparse graphs. Instead of ng-routes or DSSR we
//! relax elementarity *inside the bounds* (walk bounds, below), and restore it with an
//! elementary cluster bound; bidirectional search is not used (the backward bounds already
//! play its role). Write `w_e = (n_e / n_min) (s_e - delta)`. Steps of [`solve()`]:
//! 1. **Screens.** o = d: the empty path. d unreachable: `Unreachable`. Least energy to d
//!    (backward Dijkstra on energy) above the budget: `BatteryCannotReachD`; nodes whose least
//!    energy from o plus to d exceeds it are dropped. No walk within the gap limit (a
//!    label-correcting pass, since a covered move resets the run): `NoPathWithinGap`. If the
//!    Dijkstra path meets every constraint it is optimal. Walk relaxation: a positive 2-cycle
//!    among moves on o-d walks, or a Bellman-Ford longest-walk pass, decides whether some walk
//!    meets delta; if none does: `NoWalk`, or `NoWalkWithinBattery` when the walks left out
//!    only because of the battery include one that meets delta. With a battery the root also
//!    asks whether any walk *within* it meets delta (the Lagrangian energy bound): if none
//!    does, `NoWalkWithinBattery`. An infeasibility proven later (the elementary cluster bound,
//!    a hop bound beyond the relevant nodes, or a completed search) is `NoElementaryPath` only
//!    when an energy-indexed walk DP with 2-cycle elimination (`bounds::battery_walk_best`,
//!    `O(K m)` for `K = E / e_min`) finds a walk within the battery that meets delta; otherwise
//!    the battery is named. The reasons thus name what binds: reachability
//!    (`Unreachable`), the battery (`BatteryCannotReachD`, `NoWalkWithinBattery`), the gap
//!    limit (`NoPathWithinGap`), delta itself (`NoWalk`) or elementarity (`NoElementaryPath`).
//! 2. **Completion bounds** on what a remainder `v -> d` can still collect or must spend:
//!    - *Backward Dijkstra on time and on energy*: the least time and the least energy to d.
//!    - *Gap need*: the least outage time a remainder must fly before its first covered move;
//!      a partial path with current run `r` at `v` needs `r + need(v) <= G`.
//!    - *Layered DP by hop slack* (the hop table, module `hops`): with `hd(v)` the least hop count from `v`
//!      to d, `F[k][v]` = max w-sum of a walk `v -> d` with at most `hd(v) + k` moves that never
//!      goes straight back to the node it came from (2-cycle elimination, as in the time table
//!      below: it is that table with every move lasting one unit). Indexing by slack, a search
//!      with hop budget `H` at o needs only `H - hd(o)` layers, not `H`. Grown on demand, never
//!      beyond as many layers as relevant nodes, at most 256 MiB: f64 entries when
//!      `max(hd(o), 128)` layers (or as many as relevant nodes, if fewer) fit, else f32 rounded
//!      up (still an upper bound; 4 km x 4 km at 5 m gets 90 layers).
//!      Without the 2-cycle elimination a walk bouncing between two covered cells collects
//!      twice what any path can, and the 1 km and 4 km delta-0.9 benches stay unproven.
//!      Beyond its height, the *Lagrangian hop bound* `h * lambda - pen_lambda(v)`,
//!      `pen_lambda` = least `sum (lambda - w_e)` over `v -> d` (Dijkstra, `lambda >= max w`).
//!      Both hold for elementary paths because elementary paths are walks (that never step
//!      straight back).
//!    - *Time table* (outside the flat model: several speeds, unequal message weights, an
//!      energy budget or a gap limit): with `tau(v)` the least time to d and the reduced time
//!      `t'_e = t_e - tau(tail) + tau(head) >= 0`, `F[k][v]` = max w-sum of a walk `v -> d`
//!      whose slack units `q_e = floor(t'_e / step)` sum to at most `k` (`step = c_min / m`)
//!      and that never goes straight back to the node it came from (2-cycle elimination: the
//!      best two values with distinct first moves). A remainder with `R` seconds left collects
//!      at most `F[floor((R - tau(v)) / step)][v]`. Two refinements make it exact where the
//!      3-D flights need it:
//!      - *Classes of moves off the lattice.* A climb's reduced time (25 s on the city: 10 s
//!        up, 15 s back down) is no multiple of the step, and rounding it down let every
//!        partial path with 24.83 s of slack left believe it could still climb: the city at
//!        delta 0.9 stalled at 258.8 s against a path of 259.0 s, the paper-area flights at
//!        0.13 % and 0.33 %, with millions of near-optimal partial paths none of the bounds
//!        could cut. Moves whose residue `t'_e - q_e step` is at least 1 % of a step are put
//!        in up to two classes by residue (cut at the widest gap), each charged the least
//!        residue of its moves, and the table keeps one entry per class of walk (the largest
//!        class of its moves): a walk of class `j` spends at least `rho_j` beyond its units,
//!        so its remainder is read at `floor((R - tau(v) - rho_j) / step)`. This is exact
//!        when each class has one residue (the city's climbs; the paper area's two kinds of
//!        vertical move), and proves those three cases at once (0.8 s to 5 s).
//!      - *Step and classes by reach.* Beyond its height the table prunes nothing, so the
//!        configuration is the first of (m = 8, 6, 4, 2 with two classes; m = 2 with one; m =
//!        2 without) whose 6 M entries cover the slack asked for; it restarts with the next
//!        when a level's cap needs more. On the city (62 000 nodes) m = 8 without classes, the
//!        old choice, covered 9 s of slack and the bound stopped at `tau(o) + 9 s`; m = 2 with
//!        one class covers 27 s. The height never exceeds the largest reduced time of an
//!        elementary path (the sum over nodes of their largest reduced move time), so small
//!        graphs build small tables.
//!      - *Exact time where move times share a few units* (module `units`). On a layered hex
//!        grid every move time is a whole number of one of at most three units: the level
//!        step `L / v_k` for speeds in small ratios (8, 10, 15 m/s: `L / 120`), and the climbs
//!        and descents `dz / v` (10 s and 15 s: 5 s). When every move time is such a count
//!        (within 1e-7 units), each node's least time to d is a count vector along its tight
//!        moves, and every reduced time is a non-negative count vector, the table's first
//!        configuration counts time without rounding: its layers count the least unit, and
//!        its classes of walks are their exact counts of the others (the climbs), each class
//!        charged its exact time. It is then the exact walk bound (no 2-cycles) over exact
//!        time: a partial path with elapsed time `t` at `v` is pruned when no walk within
//!        `cap - t` collects `-S`. A class whose time exceeds the slack is computed only once
//!        the table reaches it (`lag`), so the climbs cost nothing below 25 s of slack. Its
//!        cap is 32 M entries of 20 bytes (640 MB, touched as it grows); where the units do
//!        not exist, a reduced time trades one unit for another, or a level needs more slack
//!        than the cap covers, the lattice configurations above take over. The root bound grows this table a few
//!        layers at a time until it answers, so its bound is the exact walk bound; on the
//!        paper's area with 3 layers x 3 speeds at delta 0.9 it is 0.01 % below the optimum,
//!        and the first level closes the instance.
//!
//!      This is the bound that
//!      makes several speeds tractable: the hop bound must charge each move the least duration
//!      `c_min` yet credit it the largest weight of its parallel moves (a slow move carries more
//!      messages), so it is loose by the speed ratio, while the time table charges each move
//!      its own time. Indexing by slack, not time, makes it exact on every least-time move
//!      (a 10 s climb among 0.577 s horizontal moves loses nothing) and keeps it small (height
//!      `(cap - tau(o)) / step`, grown level by level). With it (and the dominance rule of
//!      step 3) the layered benchmark (`examples/bench_layered`, 3 seeds, 5 s) proves 59 of 60
//!      instances instead of 54 (the sixtieth fell to the heuristic's choice of speeds, step
//!      3), and the 3-D flights of the pipeline (`bench --only flight`, deltas 0.1 to 0.9) 178
//!      of 180 instead of 170 (all 180 with the classes below). Tried and not kept, since they
//!      pruned nothing the time table had not: Lagrangian bounds `mu R + CB_mu(v)` with the cluster
//!      bound below for the weights `w_e - mu t_e`, time tables for `w_e - lambda energy_e`
//!      (time and energy at once), an energy-indexed table of the same kind (no prune on the
//!      layered benchmark), and finer steps without classes (m = 24 only raised a paper-area
//!      bound from 52.93 s to 52.98 s against 53.00 s; classes made it exact).
//!    - *Elementary cluster bound* (valid for paths of any length): with
//!      `cap(v) = max(0, max_out w)` and `r_e = cap(tail) - w_e >= 0`, every path has
//!      `sum w = sum_{v on path, v != d} cap(v) - sum r_e`; an elementary path collects each
//!      node's `cap` at most once, hence at most `cap(C)` from each cluster `C` of positive
//!      nodes it touches (the 11 largest kept, the rest merged), paying at least the
//!      `r`-distances between them: a Held-Karp DP over cluster subsets (2^k k^2, k <= 12).
//! 3. **Exact search: iterative deepening on the time cap with the pulse algorithm.** Level
//!    `L` enumerates elementary paths of time `<= L` (and below the incumbent), pruning a
//!    partial path when it cannot finish within the energy budget or the gap limit, when the
//!    cluster bound is negative, when its time plus the least time to d exceeds `L`, or when
//!    `S + F[h - hd(v)][v] < 0` for the `h = min(floor((L - C) / c_min), unvisited nodes)` moves still
//!    allowed, or when the time table or a Lagrangian bound on time or energy says that the
//!    time or energy left cannot collect `-S`. Outside the flat model a partial path is also
//!    skipped when *dominated*: an explored one with the same visited set and last node had no more
//!    time, energy and current gap and no less slack (Irnich and Desaulniers 2005; with equal
//!    node sets the rule holds for elementary paths). With three speeds the same cells are
//!    reached by many speed orders, and these collapse; sets are compared by 128-bit Zobrist
//!    keys in a fixed cache (a collision has probability about `labels^2 / 2^128`; a label
//!    pushed out of the cache only loses a prune). *Near the shortest time* the node sets drop
//!    out: a walk that repeats a node contains a cycle, so it lasts at least `tau(o) + c_cyc`
//!    (`c_cyc`, a lower bound on any cycle's time: the least out-move plus in-move of a node),
//!    and in a level whose cap is below that every walk within the cap is elementary. A
//!    completion of a dominated partial path then also completes the dominating one, whatever
//!    nodes each visited, so labels at the same node are compared across node sets (up to 32
//!    per node): the depth-first level then prunes by last node and resources alone, as a
//!    label-setting search would. A completion beyond the cap that
//!    would revisit the dominating path's nodes lasts at least `tau(o) + c_cyc`, which each such
//!    skip records as a lower bound. With a gap limit at low delta (layered benchmark, 5
//!    stations, a 10 s limit, a battery of 1.1 times the least energy) this settles in 1,300
//!    labels what 5 M labels had not. Each cap prune records the least time a
//!    feasible completion could have; their minimum is a proven lower bound and the next level.
//!    A level runs a relative 1e-8 above its bound (the time table's bounds sit a hair below a
//!    path's exact time, by its step's shrink, so a level at exactly the bound could miss a
//!    path of that time); any completed level that finds a path proves it optimal.
//!    A level that finds a path finishes its branch and bound, so the path is optimal. A level
//!    with no cap prune and no skip across node sets proves `NoElementaryPath` (the other prunes
//!    hold for every length).
//!    Successors are tried by best bound, then fewest unvisited neighbours (Warnsdorff), then
//!    index: deterministic.
//!    A **primal heuristic** (module `heur`: Lagrangian base paths, detour repair, local
//!    search, and on graphs with parallel moves the least-time choice of speeds along each
//!    route within delta and the battery; a dive when those fail) provides incumbents; if one meets the proven bound it is
//!    optimal at once, and an exact level stops as soon as it finds or tightens an incumbent
//!    within 1e-9 relative of the proven bound (the check runs only when the incumbent
//!    improves). When a level reaches 10,000 labels, the incumbent it has is *tightened*: runs
//!    of one or two inner nodes that a single move can skip while the path stays feasible are
//!    cut (on hex grids a sharp turn `a -> b -> c` with `a` and `c` adjacent trades two covered
//!    moves for one), which can bring the incumbent down to the level's cap and close it.
//! 4. **Ties** ([`Ties::MostDelivered`]): once the least time `C*` is proven, one more level
//!    with cap `C*` and the threshold raised to the current path's ratio (plus 1e-8) seeks a
//!    least-time path of higher ratio, repeatedly, until none exists (Dinkelbach 1967): the
//!    answer then has the highest ratio among least-time paths, proven. A pass whose threshold
//!    is at most 1e-6 above the last one's takes over that search's grown hop table, every
//!    bound lowered by the raise times `hd(v)` (a walk from `v` has at least `hd(v)` moves,
//!    each weighing at least the raise less), instead of computing it again. When `C*` is the
//!    shortest o-d time, the least-time paths are the paths of a DAG (the tight moves), and
//!    module `ties` finds the best ratio with one longest-path pass per Dinkelbach step,
//!    falling back to the levels only when that path breaks the energy or gap limit. The planner knows no
//!    geometry, so the last tie-break of a pilot (fewest straight legs) is the caller's: a
//!    smoothing pass over the path's cells that keeps its time and delivery.
//! 5. **Budgets**: labels and time are checked throughout, most of the preprocessing included:
//!    the Dijkstra passes behind the bounds, the energy screens, the heuristic's base paths and
//!    the tie-break read the clock every few thousand nodes and give up at the deadline, which
//!    on a graph of a million nodes is seconds earlier than their end. The hop table and the
//!    time table read the clock every 4096 nodes of a layer, and drop a layer left incomplete.
//!    What is not interrupted is linear and short (reachability, the gap pass, a table's first
//!    layer). A [`CancelFlag`] in the [`Budget`] is read with the clock (the one test is
//!    `clock::Until::expired`), so a cancelled solve stops as soon as a time budget would:
//!    within tens of milliseconds on the 62,000-node layered grids of `trackplan-synth`, with
//!    [`Status::BudgetExhausted`].
//!    [`solve_since`] counts the time from an earlier instant, so that a caller's own work
//!    (building the graph) is charged to the same budget. On exhaustion the answer carries the
//!    best path found (if any) and the proven lower bound (the current level's cap, or before
//!    the search the least time to `d`).
//!
//!    With [`Ties::MostDelivered`], [`Status::Optimal`] means both rules are proven: the least
//!    time and the highest delivery ratio among least-time paths ([`Solution::ties`] is
//!    [`TieProof::Proven`]). When the budget runs out in the tie passes, after the least time
//!    is proven, the answer is [`Status::BudgetExhausted`] with [`TieProof::Unproven`], the
//!    least-time path of the best ratio found so far, and the lower bound equal to its time
//!    ([`Solution::least_time_proven`] is then true). With [`Ties::Any`] the tie rule is
//!    [`TieProof::NotAsked`].
//!

use crate::bounds::{
    battery_walk_best, gap_need, ClusterBound, Lagrange, ResourceLagrange, TimeTable,
    BATTERY_WALK_MAX_WORK,
};
use crate::clock::{CancelFlag, Until};
use crate::dijkstra::{
    dijkstra, distances_to_until, hops_to, reachable_from, shortest_path, Dir, Interrupted, Opts,
};
use crate::graph::Graph;
use crate::heur::{self, dive};
use crate::hops::HopTable;
use crate::path::Path;
use crate::problem::{is_outage, within, Problem, Ties, FEAS_TOL};
use crate::search::{
    least_cycle_s, meets_lb, run_level, Ctx, EnergyCtx, GapCtx, Meter, Mode, PRUNE_TOL,
};
use crate::ties::{best_ratio_among_shortest, TightAnswer};
use std::fmt;
use std::time::Instant;

/// Labels of the first, probing search before the heuristic dive (user budgets only).
const PROBE_LABELS: u64 = 50_000;
/// Label limit of the heuristic dive.
const DIVE_LABELS: u64 = 20_000;
/// Fraction of the remaining time budget the heuristic may use before the exact search.
const HEURISTIC_TIME_SHARE: f64 = 0.5;
/// Relative margin of a level's cap above the proven bound it starts from.
const LEVEL_CAP_SLACK: f64 = 1e-8;
/// Ratios closer than this count as equal in the tie-breaking passes.
const RATIO_TOL: f64 = 1e-8;

/// User limits on the search. `None` means unlimited (the default): callers facing arbitrary
/// instances should set one, since the problem is NP-hard. The label limit is deterministic; the
/// time limit depends on the machine.
///
/// With a [`CancelFlag`], another thread can stop the solve at any time: it then answers as if
/// its time budget had run out ([`Status::BudgetExhausted`], the best path found so far and the
/// proven lower bound), within a few milliseconds of work (every pass that can run long reads
/// the flag with the clock).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Budget {
    /// Wall-clock limit in milliseconds.
    pub time_ms: Option<u64>,
    /// Limit on the number of labels (partial paths) created.
    pub max_labels: Option<u64>,
    /// Raised by the caller to stop the solve early (`None`: it cannot be cancelled).
    pub cancel: Option<CancelFlag>,
}

impl Budget {
    /// The same budget, cancelled when `flag` is raised.
    pub fn with_cancel(self, flag: CancelFlag) -> Budget {
        Budget {
            cancel: Some(flag),
            ..self
        }
    }
}

/// Why no path exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InfeasibleReason {
    /// d cannot be reached from o at all.
    Unreachable,
    /// Even the least-energy route from o to d needs more energy than the budget.
    BatteryCannotReachD,
    /// No route from o to d of any length keeps every gap within the limit.
    NoPathWithinGap,
    /// No walk from o to d of any length (node repetitions allowed) meets delta.
    NoWalk,
    /// No walk from o to d within the energy budget (node repetitions allowed) meets delta:
    /// the battery is what binds (walks beyond it may meet delta).
    NoWalkWithinBattery,
    /// Walks pass every relaxation, but the exact search proved that no elementary path meets
    /// all the constraints together.
    NoElementaryPath,
}

impl fmt::Display for InfeasibleReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            InfeasibleReason::Unreachable => "the destination cannot be reached from the origin",
            InfeasibleReason::BatteryCannotReachD => {
                "even the least-energy route to the destination needs more energy than the budget"
            }
            InfeasibleReason::NoPathWithinGap => {
                "no route to the destination keeps every tracking gap within the limit"
            }
            InfeasibleReason::NoWalk => "no route of any length, even one revisiting cells, reaches the delivery threshold",
            InfeasibleReason::NoWalkWithinBattery => {
                "no route within the battery, even one revisiting cells, reaches the delivery threshold"
            }
            InfeasibleReason::NoElementaryPath => {
                "routes that revisit cells could reach the delivery threshold, but the exact search proved that no path visiting each cell at most once does"
            }
        })
    }
}

/// Outcome of [`solve`].
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// The returned path is optimal (proven): of least time and, with [`Ties::MostDelivered`],
    /// of the highest delivery ratio among least-time paths.
    Optimal,
    /// No elementary path meets the constraints (proven), with the reason.
    Infeasible(InfeasibleReason),
    /// The budget ran out, or the solve was cancelled ([`Budget::cancel`]): the best path found
    /// (if any) and a proven lower bound are returned. When the lower bound equals the path's
    /// time ([`Solution::least_time_proven`]), the least time is proven and only the tie rule
    /// is not ([`Solution::ties`] is then [`TieProof::Unproven`]).
    BudgetExhausted,
}

/// What is proven of the tie rule ([`Problem::with_ties`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TieProof {
    /// [`Ties::Any`]: no tie rule was asked for.
    NotAsked,
    /// [`Ties::MostDelivered`], proven: no least-time path delivers more than the returned one
    /// (with [`Status::Optimal`]), or no path exists at all (with [`Status::Infeasible`]).
    Proven,
    /// [`Ties::MostDelivered`], not proven: the budget ran out first (in the least-time search,
    /// or in the tie passes after the least time was proven); the status is then
    /// [`Status::BudgetExhausted`].
    Unproven,
}

/// Search statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Wall-clock time of the solve in milliseconds.
    pub solve_ms: f64,
    /// Labels (partial paths) created by the search.
    pub labels: u64,
    /// Deepening iterations (cost levels) run.
    pub iterations: u64,
}

/// Result of [`solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// What was proven.
    pub status: Status,
    /// The optimal path, or the best found when the budget ran out.
    pub path: Option<Path>,
    /// Proven lower bound on the hops of an optimal path.
    pub lower_bound_hops: Option<usize>,
    /// Proven lower bound on the optimal cost in seconds.
    pub lower_bound_cost_s: Option<f64>,
    /// Energy budget left by the path in joules (budget minus the path's energy), when both are
    /// there.
    pub energy_left_j: Option<f64>,
    /// What is proven of the tie rule: [`TieProof::Proven`] exactly when
    /// [`Ties::MostDelivered`] was asked for and the status is `Optimal` or `Infeasible`.
    pub ties: TieProof,
    /// Statistics.
    pub stats: Stats,
}

impl Solution {
    /// Whether the path's time is proven least: the status is [`Status::Optimal`], or the
    /// budget ran out after the least-time search had proven the path's time (its lower bound
    /// meets the path's time within a relative 1e-9) but before the tie rule was settled.
    pub fn least_time_proven(&self) -> bool {
        self.status == Status::Optimal
            || self
                .path
                .as_ref()
                .zip(self.lower_bound_cost_s)
                .is_some_and(|(p, lb)| p.cost_s <= lb + 1e-9 * lb.max(1.0))
    }
}

fn finish(
    problem: &Problem,
    status: Status,
    path: Option<Path>,
    lb: Option<(usize, f64)>,
    meter: &Meter,
    iterations: u64,
) -> Solution {
    let energy_left_j = problem
        .energy_budget_j()
        .zip(path.as_ref())
        .map(|(b, p)| b - p.energy_j);
    Solution {
        status,
        path,
        lower_bound_hops: lb.map(|x| x.0),
        lower_bound_cost_s: lb.map(|x| x.1),
        energy_left_j,
        ties: TieProof::NotAsked,
        stats: Stats {
            solve_ms: meter.start.elapsed().as_secs_f64() * 1000.0,
            labels: meter.labels,
            iterations,
        },
    }
}

/// Replaces the incumbent `best` by `candidate` when that is strictly cheaper (or there is none).
fn keep_cheaper(best: &mut Option<Path>, candidate: Option<Path>) {
    if let Some(p) = candidate {
        if best.as_ref().is_none_or(|b| p.cost_s < b.cost_s) {
            *best = Some(p);
        }
    }
}

/// `(hops, cost_s)` of the incumbent when its cost meets the proven lower bound `lb_cost_s`
/// (within a relative 1e-9): the incumbent is then optimal.
fn meets_bound(best: &Option<Path>, lb_cost_s: f64) -> Option<(usize, f64)> {
    best.as_ref()
        .filter(|p| meets_lb(p.cost_s, lb_cost_s))
        .map(|p| (p.hops(), p.cost_s))
}

/// Is there an o-d walk (repetitions allowed) with w-sum >= 0? Positive 2-cycles answer yes at once;
/// otherwise a Bellman-Ford longest-walk pass decides (a change in round n means a positive cycle).
fn walk_feasible(
    g: &Graph,
    o: usize,
    d: usize,
    w: &[f64],
    relevant: &[bool],
    meter: &mut Meter,
) -> Option<bool> {
    let n = g.n_nodes();
    for v in 0..n {
        if !relevant[v] {
            continue;
        }
        for s in g.successors(v) {
            if relevant[s.to] && w[s.id] > 0.0 {
                let back = g
                    .moves_between(s.to, v)
                    .map(|b| w[b.id])
                    .fold(f64::NEG_INFINITY, f64::max);
                if w[s.id] + back > 0.0 {
                    return Some(true);
                }
            }
        }
    }
    let mut best = vec![f64::NEG_INFINITY; n];
    best[d] = 0.0;
    for round in 0..=n {
        let mut changed = false;
        for v in 0..n {
            if !relevant[v] {
                continue;
            }
            for s in g.successors(v) {
                if relevant[s.to] && best[s.to] > f64::NEG_INFINITY {
                    let c = best[s.to] + w[s.id];
                    if c > best[v] + 1e-12 {
                        best[v] = c;
                        changed = true;
                    }
                }
            }
        }
        if meter.check_clock() {
            return None;
        }
        if !changed {
            return Some(best[o] >= -FEAS_TOL);
        }
        if round == n {
            return Some(true);
        }
    }
    Some(true)
}

/// The constraint weights `w_e = (n_e / n_min) (s_e - delta)` per internal move (equal to
/// `s_e - delta` when all message weights are equal).
fn weights(g: &Graph, delta: f64) -> Vec<f64> {
    let n_min = g
        .moves()
        .iter()
        .map(|m| m.messages)
        .fold(f64::INFINITY, f64::min);
    (0..g.n_moves())
        .map(|e| (g.internal(e).messages / n_min) * (g.move_score(e) - delta))
        .collect()
}

/// What the screens leave for the search: nodes on some feasible o-d route, hop distances,
/// and the resource contexts.
struct Screened {
    relevant: Vec<bool>,
    /// with a battery: the nodes on some o-d route whatever its energy (`relevant` keeps those
    /// on a route within the battery), to tell the battery from delta when no walk meets it
    unbounded: Option<Vec<bool>>,
    hopdist: Vec<usize>,
    energy: Option<EnergyCtx>,
    gap: Option<GapCtx>,
}

/// Reachability and the resource screens: `Ok(Err(reason))` when one proves infeasibility,
/// `Err(Interrupted)` once `until` has expired (in the energy passes; the others are
/// breadth-first or linear).
fn screen(
    problem: &Problem,
    until: &Until,
) -> Result<Result<Screened, InfeasibleReason>, Interrupted> {
    let g = problem.graph();
    let (o, d) = (problem.o_index(), problem.d_index());
    let reach = reachable_from(g, o);
    let hopdist = hops_to(g, d);
    if until.expired() {
        return Err(Interrupted);
    }
    if !reach[d] {
        return Ok(Err(InfeasibleReason::Unreachable));
    }
    let mut relevant: Vec<bool> = (0..g.n_nodes())
        .map(|v| reach[v] && hopdist[v] != usize::MAX)
        .collect();
    let unbounded = problem.energy_budget_j().map(|_| relevant.clone());
    let energy = match problem.energy_budget_j() {
        None => None,
        Some(budget_j) => {
            let move_j: Vec<f64> = (0..g.n_moves()).map(|e| g.internal(e).energy_j).collect();
            let dist_j = distances_to_until(g, &[d], |e| move_j[e], until)?;
            if !within(dist_j[o], budget_j) {
                return Ok(Err(InfeasibleReason::BatteryCannotReachD));
            }
            // a node whose least energy from o plus to d exceeds the budget is on no route
            let opts = Opts {
                until: Some(until),
                ..Opts::ALL
            };
            let from_o = dijkstra(g, &[o], Dir::Forward, |e| move_j[e], |_| false, &opts);
            if from_o.interrupted {
                return Err(Interrupted);
            }
            for (v, r) in relevant.iter_mut().enumerate() {
                *r = *r && within(from_o.dist[v] + dist_j[v], budget_j);
            }
            Some(EnergyCtx {
                budget_j,
                dist_j,
                move_j,
            })
        }
    };
    let gap = match problem.max_gap_s() {
        None => None,
        Some(limit_s) => {
            let outage: Vec<bool> = (0..g.n_moves())
                .map(|e| is_outage(g.move_score(e), problem.outage_loss()))
                .collect();
            let need_s = gap_need(g, d, &outage, limit_s);
            if !within(need_s[o], limit_s) {
                return Ok(Err(InfeasibleReason::NoPathWithinGap));
            }
            Some(GapCtx {
                limit_s,
                need_s,
                outage,
            })
        }
    };
    Ok(Ok(Screened {
        relevant,
        unbounded,
        hopdist,
        energy,
        gap,
    }))
}

/// The pruning context of `problem` (its delta may be a tie-breaking threshold), or
/// `Interrupted` once `until` has passed (on a large graph its Dijkstra passes take seconds).
fn context<'a>(
    problem: Problem<'a>,
    sc: Screened,
    w: Vec<f64>,
    until: &Until,
) -> Result<Ctx<'a>, Interrupted> {
    let g = problem.graph();
    let (o, d) = (problem.o_index(), problem.d_index());
    let relevant = sc.relevant;
    let mut w_max = f64::NEG_INFINITY;
    let (mut cmin, mut cmax) = (f64::INFINITY, 0.0f64);
    for v in 0..g.n_nodes() {
        if !relevant[v] {
            continue;
        }
        for s in g.successors(v) {
            if relevant[s.to] {
                w_max = w_max.max(w[s.id]);
                cmin = cmin.min(s.cost_s);
                cmax = cmax.max(s.cost_s);
            }
        }
    }
    let costdist = distances_to_until(g, &[d], |e| g.move_cost(e), until)?;
    let table = HopTable::new(g, (o, d), &w, &relevant, &sc.hopdist);
    let lag = Lagrange::new(g, d, &w, w_max, until)?;
    let clusters = ClusterBound::new(g, o, d, &w, &relevant, until)?;
    let n_rel = relevant.iter().filter(|&&r| r).count();
    let n0 = g.moves().first().map(|m| m.messages);
    let flat =
        g.moves().iter().all(|m| Some(m.messages) == n0) && sc.energy.is_none() && sc.gap.is_none();
    let time_lag = if flat {
        None
    } else {
        let r: Vec<f64> = (0..g.n_moves()).map(|e| g.move_cost(e)).collect();
        ResourceLagrange::new(g, d, &w, &r, &relevant, until)?
    };
    let time_table = if flat {
        None
    } else {
        TimeTable::new(g, o, d, &w, &relevant, &costdist)
    };
    let energy_lag = match &sc.energy {
        Some(en) => ResourceLagrange::new(g, d, &w, &en.move_j, &relevant, until)?,
        None => None,
    };
    let cycle_s = least_cycle_s(g, &relevant);
    Ok(Ctx {
        problem,
        g,
        o,
        d,
        w,
        relevant,
        costdist,
        hopdist: sc.hopdist,
        cmin,
        cmax,
        n_rel,
        table,
        lag,
        clusters,
        energy: sc.energy,
        gap: sc.gap,
        time_lag,
        energy_lag,
        time_table,
        use_dominance: !flat,
        cycle_s,
        proven_lb_s: f64::NEG_INFINITY,
    })
}

/// Solves the problem exactly: the least-time elementary o-d path that meets delta, the energy
/// budget and the gap limit (and, with [`Ties::MostDelivered`], has the highest delivery ratio
/// among those), or a proof that none exists, within the budget. See the crate docs for the
/// method.
///
/// # Returns
/// A [`Solution`]; its `status` says what was proven. Deterministic for a given problem and a
/// label-only budget.
pub fn solve(problem: &Problem, budget: &Budget) -> Solution {
    solve_since(problem, budget, Instant::now())
}

/// [`solve`] with the time budget counted from `started` (an instant before the call) rather
/// than from the call: a caller that builds the graph first charges that work to the same
/// budget. The reported `solve_ms` is the solve's own time, from the call.
pub fn solve_since(problem: &Problem, budget: &Budget, started: Instant) -> Solution {
    let called = Instant::now();
    let deadline = budget
        .time_ms
        .map(|t| started + std::time::Duration::from_millis(t));
    let mut meter = Meter {
        start: started,
        labels: 0,
        until: Until::new(deadline, budget.cancel.clone()),
        max_labels: budget.max_labels,
        exhausted: false,
    };
    let mut searched = None;
    let mut sol = least_time(problem, &mut meter, &mut searched);
    if problem.ties() == Ties::MostDelivered
        && sol.status == Status::Optimal
        && sol.ties != TieProof::Proven
    {
        if let Some(p) = sol.path.take() {
            let (p, proven) = most_delivered(problem, p, &mut meter, searched);
            // the least time is proven either way: a cut tie pass leaves the path's time as
            // the lower bound, and the status says that the tie rule is not proven
            let status = if proven {
                Status::Optimal
            } else {
                Status::BudgetExhausted
            };
            sol = finish(
                problem,
                status,
                Some(p),
                sol.lower_bound_hops.zip(sol.lower_bound_cost_s),
                &meter,
                sol.stats.iterations,
            );
        }
    }
    sol.ties = match (problem.ties(), &sol.status) {
        (Ties::Any, _) => TieProof::NotAsked,
        (Ties::MostDelivered, Status::BudgetExhausted) => TieProof::Unproven,
        (Ties::MostDelivered, _) => TieProof::Proven,
    };
    sol.stats.solve_ms = called.elapsed().as_secs_f64() * 1000.0;
    sol
}

/// Largest raise of the threshold above the delta of the least-time search at which a tie pass
/// reuses that search's hop table: the shifted table is then looser than a fresh one by at most
/// this much per move (with equal message weights).
const REUSE_MAX_RAISE: f64 = 1e-6;

/// The tie-breaking passes: while some path of cost <= that of `path` has a delivery ratio
/// above `path`'s (by more than [`RATIO_TOL`]), take it. Each pass is one exact level with the
/// threshold raised to the current ratio, stopped at its first path (Dinkelbach's scheme for a
/// ratio objective, Dinkelbach 1967). Returns the path and whether the last pass completed.
///
/// When `path` takes the least o-d time of all, the tight-move DAG of [`crate::ties`] answers
/// exactly in a few linear passes, and the search runs only if its best path breaks the energy
/// budget or the gap limit.
///
/// `searched` is the grown hop table of the least-time search and the delta it was computed
/// for, if the search ended with one: while the threshold stays within [`REUSE_MAX_RAISE`] above
/// that delta, each pass takes it over, shifted ([`HopTable::raised`]), instead of computing it
/// again.
fn most_delivered<'a>(
    problem: &Problem<'a>,
    mut path: Path,
    meter: &mut Meter,
    mut searched: Option<(f64, HopTable)>,
) -> (Path, bool) {
    if path.hops() == 0 || path.delivery_ratio() + RATIO_TOL > 1.0 {
        // nothing can deliver more
        return (path, true);
    }
    if meter.check_clock() {
        return (path, false);
    }
    let tight = best_ratio_among_shortest(problem, &path, RATIO_TOL, meter.deadline());
    if let TightAnswer::Best(best) = tight {
        if best.feasible(problem) {
            return (best, true);
        }
    }
    let cap = path.cost_s;
    loop {
        if path.hops() == 0 {
            return (path, true);
        }
        let target = path.delivery_ratio() + RATIO_TOL;
        if target > 1.0 {
            return (path, true);
        }
        let raised = problem.with_delta_unchecked(target);
        let sc = match screen(&raised, meter.deadline()) {
            Ok(Ok(sc)) => sc,
            Ok(Err(_)) => return (path, true),
            Err(Interrupted) => return (path, false),
        };
        let w = weights(raised.graph(), target);
        let Ok(mut ctx) = context(raised, sc, w, meter.deadline()) else {
            return (path, false);
        };
        // the delta the pass's hop table is computed for
        let mut table_delta = target;
        if let Some((computed_for, table)) = searched.take() {
            // the raise counts from the delta the table was computed for (the search's, not
            // the last pass's)
            let by = target - computed_for;
            if (0.0..=REUSE_MAX_RAISE).contains(&by) {
                ctx.table = table.raised(by);
                table_delta = computed_for;
            }
        }
        let hneed = ctx.hops_allowed(cap) + 1;
        ctx.grow_table(hneed, meter.deadline());
        ctx.grow_time(cap, meter.deadline());
        if meter.check_clock() {
            return (path, false);
        }
        let mut visited = vec![false; ctx.g.n_nodes()];
        let mut best = None;
        run_level(&ctx, cap, &mut best, meter, &mut visited, Mode::First);
        if meter.exhausted {
            return (path, false);
        }
        match best {
            // a path of the raised threshold also meets the problem's own (target > delta)
            Some(p) if p.delivery_ratio() > path.delivery_ratio() => path = p,
            _ => return (path, true),
        }
        searched = Some((table_delta, ctx.table));
    }
}

/// The least-time search (steps 1-4 of the crate docs).
///
/// When the search proves a path optimal, its grown hop table and delta are left in `searched`
/// (for the tie pass); the rest of its context is dropped.
fn least_time<'a>(
    problem: &Problem<'a>,
    meter: &mut Meter,
    searched: &mut Option<(f64, HopTable)>,
) -> Solution {
    let g = problem.graph();
    let (o, d) = (problem.o_index(), problem.d_index());
    let done = |status, path, lb, meter: &Meter, it| finish(problem, status, path, lb, meter, it);
    if o == d {
        let p = Path::from_internal(problem, &[]);
        return done(Status::Optimal, Some(p), Some((0, 0.0)), meter, 0);
    }
    let sc = match screen(problem, meter.deadline()) {
        Ok(Ok(sc)) => sc,
        Ok(Err(why)) => return done(Status::Infeasible(why), None, None, meter, 0),
        Err(Interrupted) => return done(Status::BudgetExhausted, None, None, meter, 0),
    };
    let shortest = shortest_path(problem).expect("d is reachable");
    if shortest.feasible(problem) {
        let lbh = sc.hopdist[o];
        let lb = (lbh.max(shortest.hops().min(lbh)), shortest.cost_s);
        return done(Status::Optimal, Some(shortest), Some(lb), meter, 0);
    }
    // Another path of the shortest time may meet delta where this one does not: the best
    // delivery ratio among them (exact, on the DAG of tight moves) settles it, or proves that
    // every feasible path is slower, so that the search need not try the shortest time.
    let mut slower_than_shortest = false;
    let tight = best_ratio_among_shortest(problem, &shortest, RATIO_TOL, meter.deadline());
    if let TightAnswer::Best(best) = tight {
        if best.feasible(problem) {
            // the best ratio among all least-time paths: the tie rule holds already
            let lb = (sc.hopdist[o], shortest.cost_s);
            return Solution {
                ties: TieProof::Proven,
                ..done(Status::Optimal, Some(best), Some(lb), meter, 0)
            };
        }
        let n_min = g
            .moves()
            .iter()
            .map(|m| m.messages)
            .fold(f64::INFINITY, f64::min);
        slower_than_shortest =
            best.delivery_ratio() + RATIO_TOL + FEAS_TOL / n_min < problem.delta();
    }
    let w = weights(g, problem.delta());
    let sc_hops_o = sc.hopdist[o];
    match walk_feasible(g, o, d, &w, &sc.relevant, meter) {
        None => {
            let lb = (sc.hopdist[o], shortest.cost_s);
            return done(Status::BudgetExhausted, None, Some(lb), meter, 0);
        }
        Some(false) => {
            // the battery binds when a walk beyond it meets delta
            let beyond = match &sc.unbounded {
                Some(all) => walk_feasible(g, o, d, &w, all, meter),
                None => Some(false),
            };
            let why = match beyond {
                Some(true) => InfeasibleReason::NoWalkWithinBattery,
                Some(false) => InfeasibleReason::NoWalk,
                None => {
                    let lb = (sc.hopdist[o], shortest.cost_s);
                    return done(Status::BudgetExhausted, None, Some(lb), meter, 0);
                }
            };
            return done(Status::Infeasible(why), None, None, meter, 0);
        }
        Some(true) => {}
    }
    let Ok(mut ctx) = context(*problem, sc, w, meter.deadline()) else {
        let lb = (sc_hops_o, shortest.cost_s);
        return done(Status::BudgetExhausted, None, Some(lb), meter, 0);
    };
    let hops_lb = |cost_lb: f64, ctx: &Ctx| {
        ((cost_lb / ctx.cmax - 1e-6).ceil().max(0.0) as usize).max(ctx.hopdist[o])
    };
    // the battery at the root: no walk within the energy budget collects enough (the
    // Lagrangian bound; the energy-indexed walk bound runs only once infeasibility is proven,
    // to name the reason, since on every instance it would cost milliseconds)
    if let (Some(el), Some(en)) = (&ctx.energy_lag, &ctx.energy) {
        if el.bound(o, en.budget_j) < -PRUNE_TOL {
            let why = Status::Infeasible(InfeasibleReason::NoWalkWithinBattery);
            return done(why, None, None, meter, 0);
        }
    }
    // elementary bound at the root: no elementary path of any length can meet delta
    let t0 = ctx.clusters.bit(o);
    if ctx.clusters.cap_of(t0) + ctx.clusters.rest(o, t0) < -PRUNE_TOL {
        let why = Status::Infeasible(beyond_walks(&ctx, meter));
        return done(why, None, None, meter, 0);
    }
    // root lower bound from the layered DP (grown until it answers) or the Lagrangian bound
    let h0 = match root_hops(&mut ctx, meter) {
        Some(h) => h,
        None => {
            let lb = (ctx.hopdist[o], ctx.costdist[o]);
            return done(Status::BudgetExhausted, None, Some(lb), meter, 0);
        }
    };
    if h0 == usize::MAX || h0 > ctx.n_rel - 1 {
        // walks need more moves than an elementary path can have
        let why = Status::Infeasible(beyond_walks(&ctx, meter));
        return done(why, None, None, meter, 0);
    }
    let mut lb = ctx.costdist[o].max(h0 as f64 * ctx.cmin);
    if let Some(tl) = &ctx.time_lag {
        lb = lb.max(tl.least_resource(o, -FEAS_TOL));
    }
    lb = lb.max(ctx.root_time_lb(meter));
    // no path of the shortest time meets delta (above): the first level is past it
    let mut cap = if slower_than_shortest && lb <= shortest.cost_s {
        lb + 0.5 * ctx.cmin
    } else {
        lb
    };
    // primal heuristic: an incumbent before the exact search (prunes, and is returned if the
    // budget runs out): a quick pass first (one base path), the full one only if the probing
    // level does not settle the instance.
    let mut probing = true;
    let until_all = meter.deadline().clone();
    // `share`: the fraction of the remaining time the heuristic may use
    let heuristic = |quick: bool, ctx: &Ctx, lb: f64, share: f64| {
        let until = until_all.share_of_rest(share);
        heur::incumbent(
            problem,
            &ctx.w,
            &ctx.relevant,
            &ctx.clusters,
            lb,
            &until,
            quick,
        )
    };
    let mut best: Option<Path> = heuristic(probing, &ctx, lb, HEURISTIC_TIME_SHARE);
    let mut full_heuristic_done = false;
    if let Some(lbv) = meets_bound(&best, lb) {
        *searched = Some((problem.delta(), ctx.table));
        return done(Status::Optimal, best, Some(lbv), meter, 0);
    }
    let mut visited = vec![false; g.n_nodes()];
    let mut iterations = 0u64;
    // The first levels run under a probe limit; if it is hit, the full heuristic and (if still
    // without a path) a heuristic dive seek an incumbent (so that an exhausted budget still
    // returns a path), then the interrupted level is run again.
    loop {
        iterations += 1;
        // a little above the bound: the time table's bounds err low by its step's shrink, so a
        // level at exactly the bound could miss a path of that time (any completed level that
        // finds a path proves it optimal, whatever its cap); the tables cover it
        let level_cap = cap * (1.0 + LEVEL_CAP_SLACK);
        let hneed = ctx.hops_allowed(level_cap) + 1;
        ctx.grow_table(hneed, meter.deadline());
        ctx.grow_time(level_cap, meter.deadline());
        if meter.check_clock() {
            break;
        }
        let user_max = meter.max_labels;
        if probing {
            let probe = meter.labels + PROBE_LABELS;
            meter.max_labels = Some(user_max.map_or(probe, |m| m.min(probe)));
        }
        ctx.proven_lb_s = lb;
        let need = run_level(&ctx, level_cap, &mut best, meter, &mut visited, Mode::Exact);
        meter.max_labels = user_max;
        if meter.exhausted {
            meter.exhausted = false;
            let user_hit = user_max.is_some_and(|m| meter.labels >= m) || meter.check_clock();
            if probing && !user_hit {
                probing = false;
                full_heuristic_done = true;
                keep_cheaper(&mut best, heuristic(false, &ctx, lb, HEURISTIC_TIME_SHARE));
                if let Some(lbv) = meets_bound(&best, lb) {
                    *searched = Some((problem.delta(), ctx.table));
                    return done(Status::Optimal, best, Some(lbv), meter, iterations);
                }
                if best.is_none() {
                    let dive_labels = user_max.map_or(DIVE_LABELS, |m| {
                        (m.saturating_sub(meter.labels) / 10).min(DIVE_LABELS)
                    });
                    meter.labels +=
                        dive::run(&mut ctx, &mut best, meter, dive_labels, &mut visited);
                }
                continue;
            }
            meter.exhausted = true;
            break;
        }
        if let Some(p) = &best {
            let eps = 1e-9 * p.cost_s.max(1.0);
            if p.cost_s <= level_cap + eps || need >= p.cost_s - eps {
                let lbv = (p.hops(), p.cost_s);
                *searched = Some((problem.delta(), ctx.table));
                return done(Status::Optimal, best, Some(lbv), meter, iterations);
            }
        }
        if !need.is_finite() {
            let why = Status::Infeasible(beyond_walks(&ctx, meter));
            return done(why, None, None, meter, iterations);
        }
        lb = lb.max(need);
        cap = need.max(cap + 0.5 * ctx.cmin);
    }
    if !full_heuristic_done {
        // the budget ran out before the full heuristic (a label budget below the probe): run it
        // now (it creates no labels and stops at the deadline) so that a path is returned
        keep_cheaper(&mut best, heuristic(false, &ctx, lb, 1.0));
        if let Some(lbv) = meets_bound(&best, lb) {
            return done(Status::Optimal, best, Some(lbv), meter, iterations);
        }
    }
    let lbh = hops_lb(lb, &ctx);
    done(
        Status::BudgetExhausted,
        best,
        Some((lbh, lb)),
        meter,
        iterations,
    )
}

/// Whether the energy-indexed walk bound ([`battery_walk_best`], within `max_work`) proves that
/// no walk within the battery meets delta (false without a battery, or when it does not run).
fn no_walk_within_battery(ctx: &Ctx, max_work: usize, until: &Until) -> bool {
    let Some(en) = &ctx.energy else {
        return false;
    };
    let od = (ctx.o, ctx.d);
    let moves = (&en.move_j[..], &en.dist_j[..]);
    battery_walk_best(
        ctx.g,
        od,
        &ctx.w,
        &ctx.relevant,
        moves,
        en.budget_j,
        max_work,
        until,
    )
    .is_some_and(|b| b < -PRUNE_TOL)
}

/// The reason of an infeasibility the walk relaxation did not show (an elementary bound, or a
/// completed search): the battery when no walk within it meets delta, else elementarity.
fn beyond_walks(ctx: &Ctx, meter: &Meter) -> InfeasibleReason {
    if no_walk_within_battery(ctx, BATTERY_WALK_MAX_WORK, meter.deadline()) {
        InfeasibleReason::NoWalkWithinBattery
    } else {
        InfeasibleReason::NoElementaryPath
    }
}

/// The root's hop lower bound: the least h at which the layered DP (grown until it answers) or
/// the Lagrangian bound lets a walk meet delta; `None` when the clock runs out.
fn root_hops(ctx: &mut Ctx, meter: &mut Meter) -> Option<usize> {
    let o = ctx.o;
    loop {
        let h0 = ctx.first_h(o, 0.0, None);
        let ht = ctx.table.height();
        if h0 <= ht || ht >= ctx.table.max_height() {
            return Some(h0);
        }
        let grow = ht
            .saturating_mul(2)
            .max(ctx.hopdist[o] + 16)
            .min(h0.max(ht.saturating_add(1)));
        ctx.grow_table(grow, meter.deadline());
        if meter.check_clock() {
            return None;
        }
    }
}
