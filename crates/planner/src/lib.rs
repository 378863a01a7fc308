//! # trackplan-planner: the fastest tracked path, exact and proven
//!
//! The planning problem of `docs/model.md` on a graph that knows nothing of radio: a directed
//! multigraph ([`Graph`]) whose moves carry a duration `t_e` in seconds (> 0), a success score
//! `s_e = 1 - P_e` in [0, 1], a message weight `n_e > 0` (`n_e = t_e / T` for a message period
//! T) and an energy `energy_j >= 0`; several moves may join two nodes (one per speed). A
//! [`Problem`] adds an origin `o`, a destination `d`, a threshold `delta` in (0, 1] and,
//! optionally, an energy budget `E` and a gap limit `G` with an outage threshold `L`. Among
//! **elementary** o-d paths (each node at most once), find one of least total time with
//!
//! - `sum n_e ((1 - P_e) - delta) >= 0` (the expected delivery ratio `sum n_e s_e / sum n_e` is
//!   at least delta; with equal `n_e` this is the paper's mean-score constraint, eq. 1f),
//! - `sum energy_j <= E`,
//! - every run of consecutive moves with loss `1 - s_e >= L` lasting at most `G` seconds (an
//!   outage-duration constraint after Zhang and Zhang, "Trajectory design for
//!   cellular-connected UAV under outage duration constraint", arXiv:1901.04286),
//!
//! or prove that none exists. Every answer reports its time, delivery ratio, energy and
//! longest gap ([`Path`]).
//!
//! - [`shortest_path`]: Dijkstra on time, the paper's baseline (deterministic tie-breaks).
//! - [`solve()`]: the exact search, answering [`Status::Optimal`], [`Status::Infeasible`] with an
//!   [`InfeasibleReason`], or [`Status::BudgetExhausted`] with the best path found and a proven
//!   lower bound.
//! - [`check_path`]: an independent checker of every constraint of any returned path.
//! - [`Instance`]: a planning instance as plain data (node ids, moves, o, d, delta, budgets),
//!   validated and turned into a [`Graph`] and [`Problem`]; its JSON file is the domain
//!   library's. [`write_lp`] / [`write_lp_paper`]: the ILPs of an instance.
//! - [`memory`]: the sizes of the planner's graph and tables, for callers that refuse work too
//!   large for the machine.
//!
//! Seeded synthetic instances (flat hex grids; layered grids with several speeds and a battery)
//! for the tests and benchmarks are the dev-only crate `trackplan-synth`.
//!
//! ## The method, and why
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
//! **Exactness**: every prune uses an upper bound on what any elementary completion can
//! collect, or a lower bound on what it must spend; the cap levels are lower bounds; hence
//! `Optimal` and `Infeasible` are proofs (up to the tolerances [`FEAS_TOL`] = 1e-9 on the
//! delivery constraint, 1e-9 relative on energy and gap, and 1e-7 on prunes, which only make
//! pruning more cautious; dominance compares with 1e-12 relative, for sums of the same moves
//! in another order). With equal message weights, no energy budget and no gap limit the
//! search is the original single-resource one, with the same answers.
//!
//! **Complexity**: preprocessing O(k (n + m) log n) for the Dijkstra passes, O(H m) for H DP
//! layers (hop table) or K layers (time table, `K = (cap - tau(o)) / step`), O(2^12 * 144) for
//! Held-Karp; the search is exponential in the worst case (the
//! problem is strongly NP-hard: a Hamiltonian path reduces to it). It is fast when the walk
//! bound is nearly tight, slow when coverage comes in small patches far apart (delta near 1):
//! then the budget returns the heuristic's path and a bound. What is still hard: detours at
//! delta 0.9 whose near-optimal partial paths are legion (many equally good hex routes, which
//! the walk bounds cannot tell apart since they do not see the visited cells), and a tight
//! battery with them, when the heuristic finds no path at the bound: the search must then
//! close a level in which walks meet delta, time and battery at once. On the layered
//! benchmark's 35 stations at delta 0.9 (seed 35) the search alone found no path in 240 s (160 M
//! labels), and none of an energy-indexed walk table, a joint time-energy table, Lagrangian time
//! tables on `w_e - lambda e'_e` or an ng-route energy table (Baldacci, Mingozzi and Roberti
//! 2011) pruned enough; yet a path at the root bound (32.04 s) existed all along (a MIP solver on
//! the flow model with subtour cuts found it in a minute): the heuristic had flown every covered
//! step of its routes at the slowest speed, over the battery. Choosing the speeds along each
//! route (step 3) finds that path in 36 ms, at the bound, so it is proven at once.
//!
//! Architecture invariant: the library prints nothing and touches no files; single-threaded.

// Libraries print nothing and touch no files (ARCHITECTURE.md); `crates/clippy.toml` lists the
// file functions these deny.
#![deny(
    clippy::print_stdout,
    clippy::print_stderr,
    clippy::disallowed_methods,
    clippy::disallowed_types
)]
#![deny(missing_docs)]

mod bounds;
mod clock;
mod dijkstra;
mod graph;
mod heur;
mod hops;
mod instance;
mod lp;
pub mod memory;
mod path;
mod problem;
mod search;
mod solve;
mod ties;
mod units;

// The unit tests build grids with the dev-only crate `trackplan-synth`, compiled from its source
// into this crate so that its instances are this crate's `Instance` (a dev-dependency would be a
// second copy of the planner's types); in that file `trackplan_planner` names this crate.
#[cfg(test)]
extern crate self as trackplan_planner;
#[cfg(test)]
#[allow(dead_code)]
#[path = "../../synth/src/lib.rs"]
mod synth;

pub use clock::CancelFlag;
pub use dijkstra::shortest_path;
pub use graph::{Graph, Move, MoveId, NodeId, PlanError};
pub use instance::{Instance, InstanceError, InstanceGap, InstanceMove, InstanceNode};
pub use lp::{write_lp, write_lp_paper};
pub use path::{check_path, Path, PathDefect};
pub use problem::{Problem, Ties, DEFAULT_OUTAGE_LOSS, FEAS_TOL};
pub use solve::{solve, solve_since, Budget, InfeasibleReason, Solution, Stats, Status, TieProof};
