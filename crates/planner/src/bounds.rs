//! Completion bounds used by the exact search (see the crate docs for the argument).
//!
//! With `w_e = s_e - delta` for each move:
//! - [`TimeTable`]: the walk DP by time slack without 2-cycles (outside the flat model), exact
//!   where the move times are whole counts of a few units ([`Config::Units`]); the flat
//!   model's walk DP by hop slack is [`crate::hops::HopTable`].
//! - [`Lagrange`]: for `lambda >= max_e w_e`, `pen_lambda(v)` = least sum of `(lambda - w_e)` over
//!   walks `v -> d` (Dijkstra); every walk with at most `h` moves has w-sum
//!   `<= h * lambda - pen_lambda(v)`. Used beyond the table's height.
//! - [`ClusterBound`]: a bound valid for elementary paths of any length: each node's positive
//!   capacity `cap(v) = max(0, max_out w)` is collected at most once, clusters of positive nodes
//!   must be reached by paying the reduced weights `r_e = cap(tail) - w_e >= 0`, and a Held-Karp
//!   dynamic program over clusters gives the best prize-collecting order.
//! - [`gap_need`]: for the gap limit, the least outage time a walk from `v` to `d` must spend
//!   before its first covered move (label-correcting, since a covered move resets the run).

use crate::clock::Until;
use crate::dijkstra::{distances_to_until, Interrupted};
use crate::graph::Graph;

/// Maximum number of entries of the time table (20 bytes each: 120 MB): on the city flight
/// (62 000 nodes) 48 layers of two classes, the 25 s of slack of a climb at `c_min / 2`.
const TIME_TABLE_MAX_ENTRIES: usize = 6_000_000;
/// Maximum number of entries of the time table in its exact configuration ([`Config::Units`],
/// 20 bytes each: 640 MB, touched only as far as the table grows): on the paper's area with 3
/// layers and 3 speeds (2960 nodes) 1800 layers of the level unit (130 s of slack) with up to
/// five climbs; its delta-0.9 flights need up to 102 s.
const UNIT_TABLE_MAX_ENTRIES: usize = 32_000_000;
/// Step divisors of [`TimeTable`], finest first: the time step is `c_min / m` (`m >= 2`, so that
/// a move of zero units always leads to a node strictly nearer to d, see [`TimeTable`]). The table
/// starts with the finest step and is rebuilt with a coarser one when the slack asked of it is
/// beyond what [`TIME_TABLE_MAX_ENTRIES`] layers of the current step cover.
const TIME_STEP_DIVISORS: [u32; 4] = [8, 6, 4, 2];
/// Share of a step below which a move's residue `t'_e - q_e step` is not counted as off the
/// lattice.
const TIME_RESIDUE_MIN_SHARE: f64 = 0.01;

/// The configurations of [`TimeTable`] in the order they are tried: (index in
/// [`TIME_STEP_DIVISORS`], most classes of moves off the step's lattice). Finer steps and more
/// classes first; each class multiplies the table's size per layer, so the last ones give up
/// classes for reach.
const TIME_CONFIGS: [(usize, usize); 6] = [(0, 2), (1, 2), (2, 2), (3, 2), (3, 1), (3, 0)];

/// A configuration of [`TimeTable`]: its step and how it counts the time of moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Config {
    /// Exact: the reduced times are whole counts of at most three units ([`UnitLattice`]).
    Units,
    /// The step `c_min / TIME_STEP_DIVISORS[divisor]`, with at most `classes` classes of moves
    /// off its lattice.
    Lattice { divisor: usize, classes: usize },
}

/// The reduced move times as whole counts of a few units (module [`crate::units`]): a move's
/// reduced time is `q_e step + sum_j digits_e[j] extra_s[j]` exactly (up to rounding), with
/// `step` the least of the units. Tables of this configuration count time without rounding:
/// the classes of walks are their counts `(c_1, c_2)` of the other units, each up to
/// `caps[j]`, the least count whose time exceeds the table's reach.
struct UnitLattice {
    step_s: f64,
    /// the other units (0 for a unit not used)
    extra_s: [f64; 2],
    /// per table move, its count of `step`
    q: Vec<u32>,
    /// per table move, its counts of the other units
    digits: Vec<[u32; 2]>,
    /// most layers worth building: the largest reduced time of an elementary path, in steps
    k_cap: usize,
    /// most counts of the other units kept
    caps: [u32; 2],
    /// the most layers
    max_k: usize,
}

impl UnitLattice {
    /// The lattice of the table's moves (`start`, `head`, `ids` as in [`TableMoves`], the
    /// graph's move ids in `ids`), when every move time of `g` is a whole count of at most
    /// three units, every reduced move time is a non-negative whole count of them, and a table
    /// of `max_entries` covers at least one layer beyond the first; `None` otherwise.
    fn new(
        g: &Graph,
        tau: &[f64],
        (start, head, ids): (&[usize], &[u32], &[usize]),
        reduced_s: &[f64],
        max_entries: usize,
        slack_cap_s: f64,
    ) -> Option<UnitLattice> {
        use crate::units::{gcd, tau_counts, time_units, MAX_UNITS};
        let times: Vec<f64> = (0..g.n_moves()).map(|e| g.move_cost(e)).collect();
        let (units, of) = time_units(&times)?;
        let counts = tau_counts(g, tau, &of)?;
        let n = g.n_nodes();
        let mut red: Vec<[u64; MAX_UNITS]> = Vec::with_capacity(head.len());
        let mut div = [0u64; MAX_UNITS];
        for v in 0..n {
            for i in start[v]..start[v + 1] {
                let u = head[i] as usize;
                let (j, k) = of[ids[i]];
                let mut r = [0u64; MAX_UNITS];
                let mut t = 0.0;
                for x in 0..units.len() {
                    let c = counts[u][x] - counts[v][x] + if x == j { k as i64 } else { 0 };
                    // a move that trades one unit for another: no exact lattice
                    r[x] = u64::try_from(c).ok()?;
                    div[x] = gcd(div[x], r[x]);
                    t += c as f64 * units[x];
                }
                if (t - reduced_s[i]).abs() > 1e-6 * (1.0 + tau[v].abs()) {
                    return None;
                }
                red.push(r);
            }
        }
        // the units the reduced times use, each times the gcd of its counts; the least first
        let mut used: Vec<(f64, usize)> = (0..units.len())
            .filter(|&x| div[x] > 0)
            .map(|x| (units[x] * div[x] as f64, x))
            .collect();
        used.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (&(step_s, x0), rest) = used.split_first()?;
        let mut extra_s = [0.0; 2];
        for (slot, &(u, _)) in extra_s.iter_mut().zip(rest) {
            *slot = u;
        }
        let q = red
            .iter()
            .map(|r| u32::try_from(r[x0] / div[x0]).ok())
            .collect::<Option<Vec<u32>>>()?;
        let digits = red
            .iter()
            .map(|r| {
                let mut d = [0u32; 2];
                for (slot, &(_, x)) in d.iter_mut().zip(rest) {
                    *slot = u32::try_from(r[x] / div[x]).unwrap_or(u32::MAX);
                }
                d
            })
            .collect();
        let mut ul = UnitLattice {
            step_s,
            extra_s,
            q,
            digits,
            k_cap: (slack_cap_s / step_s).ceil() as usize + 1,
            caps: [0; 2],
            max_k: 1,
        };
        ul.fit(max_entries, n, usize::MAX).then_some(ul)
    }

    /// Sets the layout to [`UnitLattice::layout`]'s; false when even two layers do not fit.
    fn fit(&mut self, max_entries: usize, n: usize, want_k: usize) -> bool {
        let (caps, k, fits) = self.layout(max_entries, n, want_k);
        self.caps = caps;
        self.max_k = k;
        fits
    }

    /// The most layers `k <= want_k` (and no more than an elementary path's slack needs), and
    /// the counts of the other units that `k + 1` layers need, such that every class of
    /// those layers for `n` nodes fits in `max_entries` (at least one layer past the first);
    /// and whether that one fits.
    fn layout(&self, max_entries: usize, n: usize, want_k: usize) -> ([u32; 2], usize, bool) {
        let (step_s, extra_s) = (self.step_s, self.extra_s);
        let caps_of = |k: usize| {
            let mut caps = [0u32; 2];
            for (c, &u) in caps.iter_mut().zip(&extra_s) {
                if u > 0.0 {
                    let x = ((k + 1) as f64 * step_s / u * (1.0 + 1e-9)).floor();
                    *c = x.min(u32::MAX as f64 / 2.0) as u32;
                }
            }
            caps
        };
        let size = |k: usize| {
            let c = caps_of(k);
            (k as f64 + 1.0) * (c[0] as f64 + 1.0) * (c[1] as f64 + 1.0)
        };
        let per_node = (max_entries / n.max(1)) as f64;
        let (mut lo, mut hi) = (1usize, self.k_cap.min(want_k).max(1));
        while lo < hi {
            let mid = lo + (hi - lo).div_ceil(2);
            if size(mid) <= per_node {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        (caps_of(lo), lo, size(1) <= per_node)
    }

    /// Classes of walks per layer and node.
    fn ways(&self) -> usize {
        (self.caps[0] as usize + 1) * (self.caps[1] as usize + 1)
    }
}

/// Slack added to a unit count before rounding down: `1e-9` units plus `1e-11` relative to
/// the times involved. It covers the floating-point error of the sums of move times (relative
/// error below `1e-11` for up to `1e4` moves), so the bound only errs high, and it is far below
/// the search's strictness margin (`1e-9` relative on the incumbent's time), so a path of the
/// incumbent's time does not count as an improvement.
const TIME_UNIT_SLACK: f64 = 1e-9;
/// The relative part of [`TIME_UNIT_SLACK`].
const TIME_REL_SLACK: f64 = 1e-11;
/// The step is `c_min / m` shrunk by this relative amount, so that a reduced time that is a
/// multiple of the step in exact arithmetic keeps its full count of units despite rounding
/// (margin `1e-10` units per unit, above the rounding of the reduced times).
const TIME_STEP_SHRINK: f64 = 1e-10;

/// The time-indexed walk DP, indexed by *slack*: with `tau(v)` the least time from `v` to `d`
/// and the reduced time `t'_e = t_e - tau(tail) + tau(head) >= 0` of a move, every walk from
/// `v` to `d` lasts `tau(v) + sum t'_e`. `F[k][v]` = the largest w-sum of a walk from `v` to
/// `d` whose *slack units* `q_e = floor(t'_e / step)` sum to at most `k`, grown on demand.
///
/// Since `q_e <= t'_e / step`, a walk lasting `<= R` has `sum q_e <= floor((R - tau(v)) / step)`,
/// so `F[floor((R - tau(v)) / step)][v]` bounds the w-sum of every walk without 2-cycles,
/// hence of every elementary path, from `v` to `d` within `R` seconds. The recursion is
/// `F[k][v] = max(F[k-1][v], max_{e = (v,u), q_e <= k} w_e + F[k - q_e][u])`, `F[k][d] = 0`
/// (a path ends when it reaches d; moves into `o` are left out, since o is on every partial
/// path), with 2-cycle elimination (Christofides, Mingozzi and Toth 1981): each entry keeps
/// the best value, the first node after `v` of its walk and the best value of walks starting
/// towards another node, and a move `v -> u` only continues with walks from `u` that do not go
/// straight back to `v`; a query for a partial path entering `v` from `p` excludes `p` too.
/// A move of `q_e = 0` has `t'_e < step < t_e`, so `tau(head) < tau(tail)`: within a
/// layer the nodes are taken by increasing `tau`, and the recursion is well founded.
///
/// Indexing by slack rather than by time makes the rounding exact on every move of a least-time
/// route (`t'_e = 0`), whatever its duration (a climb of 10 s among horizontal moves of
/// 0.577 s), and the table small: its height is `(cap - tau(o)) / step`, and never more than
/// the largest reduced time of an elementary path (`slack_cap_s`).
///
/// *Moves off the lattice.* A move whose residue `rho_e = t'_e - q_e step` is at least
/// [`TIME_RESIDUE_MIN_SHARE`] of a step (a climb of 25 s of reduced time among moves of 1.15 s)
/// is put in one of up to two classes by residue (cut at the widest gap between the distinct
/// residues); class `c` is charged `rho_c`, the least residue of its moves. The class of a walk
/// is the largest class of its moves, and the table keeps one entry per class: `F[k][j][v]` =
/// the best walk of class `j` with `sum q_e <= k`. A walk of class `j` has a move with residue
/// at least `rho_j`, so it spends `sum t'_e >= k step + rho_j`, and a remainder with slack `S`
/// reads `max_j F[floor((S - rho_j) / step)][j][v]`. Rounding down alone let a partial path
/// with 24.83 s of slack believe it could still climb (25 s); with classes the climb is
/// charged in full, which is what proves the city and the paper-area flights at delta 0.9.
///
/// *Configurations.* [`TIME_CONFIGS`] lists (step divisor `m`, classes) from the finest step
/// with classes to the coarsest without; the table takes the first whose
/// [`TIME_TABLE_MAX_ENTRIES`] entries cover the slack asked for, and restarts with a later one
/// when a level needs more: beyond its height the table prunes nothing, so a coarse bound is
/// better than none. On a graph of 4000 nodes `m = 8` with two classes covers 500 layers
/// (36 s); on one of 62 000 nodes `m = 2` with one class covers 48 (27.7 s; with speeds in
/// ratios such as 10 : 15 m/s, `m = 2` is still exact on the horizontal moves).
///
/// Unlike [`HopTable`](crate::hops::HopTable), which must charge every move the least duration `c_min` while crediting
/// it the weight of the slowest parallel move, this charges each move its own time: with
/// several speeds (`n_e = t_e / T`, so a slow move's larger weight costs a longer time) it is the
/// bound that is nearly tight. Cost: `O(m)` per layer.
pub(crate) struct TimeTable {
    n: usize,
    d: usize,
    /// least move time `c_min`
    cmin_s: f64,
    /// the largest reduced time of an elementary path (the table never grows beyond it)
    slack_cap_s: f64,
    /// most entries (per layer: nodes times classes)
    max_entries: usize,
    /// most entries with [`Config::Units`]
    unit_max_entries: usize,
    /// the configurations tried in turn, and the current one
    configs: Vec<Config>,
    /// per configuration, its number of classes of walks once computed
    ways_of: Vec<std::cell::OnceCell<usize>>,
    config: usize,
    /// the exact unit lattice of the reduced times, when they have one ([`UnitLattice`])
    unit: Option<UnitLattice>,
    /// whether the current configuration is [`Config::Units`]
    exact: bool,
    /// with [`Config::Units`]: per class of walks its counts of the two other units
    way_digits: Vec<[u32; 2]>,
    /// with [`Config::Units`]: per move its counts of the two other units, and its offset in
    /// classes (`u32::MAX` when beyond the table's counts)
    move_digits: Vec<[u32; 2]>,
    move_off: Vec<u32>,
    /// entries per layer and node: the number of classes of walks
    ways: usize,
    /// per class, the layers computed (class `j` lags `lag[j]` layers behind class 0)
    class_top: Vec<usize>,
    /// per class, `floor(rho_j / step)`: layers of class `j` above `height - lag[j]` are read
    /// by no query within the table's height
    lag: Vec<usize>,
    /// per class, the least residue `t'_e - q_e step` of its moves (0 for class 0); with
    /// [`Config::Units`], the time of its counts of the other units
    rho_s: Vec<f64>,
    step_s: f64,
    max_k: usize,
    /// error allowance of the reduced times (subtracted before rounding down)
    err_s: f64,
    /// least time to d per node
    tau: Vec<f64>,
    /// relevant nodes by increasing `tau`
    order: Vec<u32>,
    /// CSR over relevant tails: moves of node v are `start[v]..start[v + 1]`
    start: Vec<usize>,
    head: Vec<u32>,
    /// reduced time `t'_e` per move
    reduced: Vec<f64>,
    /// slack units `floor(t'_e / step)` per move
    units: Vec<u32>,
    /// class of a move: 0 on the step's lattice (residue below [`TIME_RESIDUE_MIN_SHARE`] of
    /// a step), else its residue's group
    class: Vec<u8>,
    weight: Vec<f64>,
    /// `F[k][v]`, layer-major: the best value,
    table: Vec<f64>,
    /// the first node after v of a walk reaching it (`NO_HOP` at d),
    hop: Vec<u32>,
    /// and the best value of walks whose first node after v is another one
    second: Vec<f64>,
}

/// The moves a walk table recurses on, as a CSR over their tails (the moves of `v` are
/// `start[v]..start[v + 1]`): those between relevant nodes of finite `potential`, not out of `d`
/// (a walk stops there) and not into `o` (it is on every partial path), each with its
/// `per_move(tail, move)` value and its weight; and the relevant nodes of finite potential by
/// increasing potential, then index (the order in which a layer is computed).
pub(crate) struct TableMoves<T> {
    pub(crate) start: Vec<usize>,
    pub(crate) head: Vec<u32>,
    pub(crate) value: Vec<T>,
    pub(crate) weight: Vec<f64>,
    pub(crate) order: Vec<u32>,
}

/// Builds the [`TableMoves`] of `g` for target `d`, with `potential(v)` the least time or hop
/// count from `v` to d (infinite when out of reach).
pub(crate) fn table_moves<T>(
    g: &Graph,
    (o, d): (usize, usize),
    w: &[f64],
    relevant: &[bool],
    potential: impl Fn(usize) -> f64,
    mut per_move: impl FnMut(usize, &crate::graph::Succ) -> T,
) -> TableMoves<T> {
    let n = g.n_nodes();
    let reached = |v: usize| relevant[v] && potential(v).is_finite();
    let mut start = Vec::with_capacity(n + 1);
    let (mut head, mut value, mut weight) = (Vec::new(), Vec::new(), Vec::new());
    for v in 0..n {
        start.push(head.len());
        if v == d || !reached(v) {
            continue;
        }
        for s in g.successors(v).filter(|s| s.to != o && reached(s.to)) {
            head.push(s.to as u32);
            value.push(per_move(v, &s));
            weight.push(w[s.id]);
        }
    }
    start.push(head.len());
    let mut order: Vec<u32> = (0..n).filter(|&v| reached(v)).map(|v| v as u32).collect();
    order.sort_by(|&a, &b| {
        potential(a as usize)
            .total_cmp(&potential(b as usize))
            .then(a.cmp(&b))
    });
    TableMoves {
        start,
        head,
        value,
        weight,
        order,
    }
}

/// "No first node" (at d).
pub(crate) const NO_HOP: u32 = u32::MAX;

impl TimeTable {
    /// The table for target `d` over the relevant nodes, with `tau` the least time to d;
    /// `None` when no move joins two of them.
    pub(crate) fn new(
        g: &Graph,
        o: usize,
        d: usize,
        w: &[f64],
        relevant: &[bool],
        tau: &[f64],
    ) -> Option<TimeTable> {
        let n = g.n_nodes();
        let mut cmin = f64::INFINITY;
        let tm = table_moves(
            g,
            (o, d),
            w,
            relevant,
            |v| tau[v],
            |v, s| {
                cmin = cmin.min(s.cost_s);
                ((s.cost_s - tau[v] + tau[s.to]).max(0.0), s.id)
            },
        );
        if !cmin.is_finite() || cmin <= 0.0 {
            return None;
        }
        // the reduced times carry a rounding error of a few ulps of the largest tau: a unit
        // count errs low by it rather than high
        let tau_max = (0..n)
            .filter(|&v| relevant[v] && tau[v].is_finite())
            .map(|v| tau[v])
            .fold(0.0f64, f64::max);
        let err_s = 8.0 * f64::EPSILON * tau_max.max(cmin);
        let TableMoves {
            start,
            head,
            value,
            weight,
            order,
        } = tm;
        let (reduced_s, ids): (Vec<f64>, Vec<usize>) = value.into_iter().unzip();
        // an elementary path leaves each node once: its reduced time is at most the sum over
        // nodes of their largest reduced move time
        let slack_cap_s = (0..n)
            .map(|v| {
                reduced_s[start[v]..start[v + 1]]
                    .iter()
                    .fold(0.0f64, |a, &b| a.max(b))
            })
            .sum();
        let unit = UnitLattice::new(
            g,
            tau,
            (&start, &head, &ids),
            &reduced_s,
            UNIT_TABLE_MAX_ENTRIES,
            slack_cap_s,
        );
        let configs: Vec<Config> = unit
            .as_ref()
            .map(|_| Config::Units)
            .into_iter()
            .chain(
                TIME_CONFIGS
                    .iter()
                    .map(|&(divisor, classes)| Config::Lattice { divisor, classes }),
            )
            .collect();
        let mut tt = TimeTable {
            slack_cap_s,
            max_entries: TIME_TABLE_MAX_ENTRIES,
            unit_max_entries: UNIT_TABLE_MAX_ENTRIES,
            n,
            d,
            cmin_s: cmin,
            ways_of: vec![std::cell::OnceCell::new(); configs.len()],
            configs,
            config: 0,
            unit,
            exact: false,
            way_digits: Vec::new(),
            move_digits: Vec::new(),
            move_off: Vec::new(),
            ways: 1,
            class_top: Vec::new(),
            lag: Vec::new(),
            rho_s: vec![0.0],
            step_s: 0.0,
            max_k: TIME_TABLE_MAX_ENTRIES / n.max(1),
            err_s,
            tau: tau.to_vec(),
            order,
            start,
            head,
            units: Vec::new(),
            class: Vec::new(),
            reduced: reduced_s,
            weight,
            table: Vec::new(),
            hop: Vec::new(),
            second: Vec::new(),
        };
        tt.rebuild(0);
        Some(tt)
    }

    /// The step of divisor `TIME_STEP_DIVISORS[i]`: `c_min / m`, shrunk by
    /// [`TIME_STEP_SHRINK`].
    fn step_of(&self, i: usize) -> f64 {
        self.cmin_s / TIME_STEP_DIVISORS[i] as f64 * (1.0 - TIME_STEP_SHRINK)
    }

    /// The classes of the moves for a step and at most `classes` classes off the lattice: per
    /// move its class (0 on the lattice), and per class the least residue it is charged.
    fn classify(&self, step: f64, classes: usize) -> (Vec<u8>, Vec<f64>) {
        let err = self.err_s;
        let units = |t: f64| ((t - err) / step).floor().max(0.0);
        // residues below this share of a step are rounding of exact multiples, or too small
        // to matter
        let floor_s = TIME_RESIDUE_MIN_SHARE * step;
        let residue: Vec<f64> = self.reduced.iter().map(|&t| t - units(t) * step).collect();
        // the distinct residues, to `floor_s` (the least of each bucket): few on these graphs,
        // so no sort of all the moves
        let mut buckets = std::collections::BTreeMap::new();
        for &r in residue.iter().filter(|&&r| r >= floor_s) {
            let low = buckets.entry((r / floor_s) as u64).or_insert(r);
            *low = r.min(*low);
        }
        let values: Vec<f64> = buckets.into_values().collect();
        // at most `classes` groups, cut at the widest gaps between sorted residues; each group
        // is charged its least residue
        let mut cuts: Vec<usize> = (1..values.len()).collect();
        cuts.sort_by(|&x, &y| (values[y] - values[y - 1]).total_cmp(&(values[x] - values[x - 1])));
        cuts.truncate(classes.saturating_sub(1));
        cuts.sort_unstable();
        let mut lows = Vec::new();
        if classes > 0 && !values.is_empty() {
            lows.push(values[0]);
            lows.extend(cuts.iter().map(|&c| values[c]));
        }
        let class: Vec<u8> = residue
            .iter()
            .map(|&r| {
                if r < floor_s {
                    0
                } else {
                    lows.iter()
                        .rposition(|&l| r >= l)
                        .map_or(0, |c| c as u8 + 1)
                }
            })
            .collect();
        // each class is charged the least residue of its moves; the computed residues err by
        // the reduced times' error at most
        let mut least = vec![f64::INFINITY; lows.len() + 1];
        for (&c, &r) in class.iter().zip(&residue) {
            least[c as usize] = least[c as usize].min(r);
        }
        let rho_s = std::iter::once(0.0)
            .chain(
                least[1..]
                    .iter()
                    .map(|&r| (r - 2.0 * err).max(0.0) * (1.0 - 1e-9)),
            )
            .collect();
        (class, rho_s)
    }

    /// Empties the table and restarts it (layer 0) with configuration `c` of
    /// [`TimeTable::configs`]: its step, and how many classes of moves off the step's lattice
    /// are told apart.
    fn rebuild(&mut self, c: usize) {
        self.config = c;
        self.table.clear();
        self.hop.clear();
        self.second.clear();
        let (i, classes) = match self.configs[c] {
            Config::Lattice { divisor, classes } => (divisor, classes),
            Config::Units => {
                self.rebuild_units();
                self.start_classes();
                return;
            }
        };
        self.exact = false;
        self.step_s = self.step_of(i);
        let (step, err) = (self.step_s, self.err_s);
        self.units = self
            .reduced
            .iter()
            .map(|&t| ((t - err) / step).floor().max(0.0) as u32)
            .collect();
        let (class, rho_s) = self.classify(step, classes);
        self.class = class;
        self.rho_s = rho_s;
        self.ways = self.rho_s.len();
        self.max_k = self.max_entries / (self.n * self.ways).max(1);
        self.start_classes();
    }

    /// Starts the classes' layers and computes the seed layer (always complete).
    fn start_classes(&mut self) {
        self.class_top = vec![0; self.ways];
        let step = self.step_s;
        self.lag = self
            .rho_s
            .iter()
            .map(|&r| (r / step).floor().max(0.0) as usize)
            .collect();
        self.push_layer(0, &Until::NEVER);
    }

    /// The fields of [`Config::Units`]: the step is the least unit (shrunk by
    /// [`TIME_STEP_SHRINK`]), class `(c_1, c_2)` (index `c_1 + (caps_1 + 1) c_2`) holds the walks
    /// with exactly those counts of the other units and is charged their time (less `1e-9`
    /// relative), and a move's offset in classes is its own counts.
    fn rebuild_units(&mut self) {
        let (max_entries, n) = (self.unit_max_entries, self.n);
        let ul = self.unit.as_mut().expect("a unit lattice");
        ul.fit(max_entries, n, usize::MAX);
        let ul = self.unit.as_ref().expect("a unit lattice");
        self.exact = true;
        self.step_s = ul.step_s * (1.0 - TIME_STEP_SHRINK);
        self.units = ul.q.clone();
        self.class = vec![0; ul.q.len()];
        let [c0, c1] = ul.caps;
        let ways = ul.ways();
        self.way_digits = (0..ways)
            .map(|j| {
                [
                    (j % (c0 as usize + 1)) as u32,
                    (j / (c0 as usize + 1)) as u32,
                ]
            })
            .collect();
        self.rho_s = self
            .way_digits
            .iter()
            .map(|d| (d[0] as f64 * ul.extra_s[0] + d[1] as f64 * ul.extra_s[1]) * (1.0 - 1e-9))
            .collect();
        self.move_digits = ul.digits.clone();
        self.move_off = ul
            .digits
            .iter()
            .map(|d| {
                if d[0] > c0 || d[1] > c1 {
                    u32::MAX
                } else {
                    d[0] + (c0 + 1) * d[1]
                }
            })
            .collect();
        self.ways = ways;
        self.max_k = ul.max_k;
        // the whole table at once: its pages are touched only as layers are computed, and
        // growing by doubling would hold up to twice the cap
        let reserve = ((self.max_k + 1) * ways * self.n).saturating_sub(self.table.len());
        self.table.reserve_exact(reserve);
        self.hop.reserve_exact(reserve);
        self.second.reserve_exact(reserve);
    }

    /// The step of configuration `c` (seconds).
    fn config_step(&self, c: usize) -> f64 {
        match self.configs[c] {
            Config::Units => self.unit.as_ref().map_or(f64::NAN, |u| u.step_s),
            Config::Lattice { divisor, .. } => self.step_of(divisor),
        }
    }

    /// The most layers configuration `c` may have.
    fn config_layers(&self, c: usize) -> usize {
        match self.configs[c] {
            Config::Units => self
                .unit
                .as_ref()
                .map_or(0, |u| u.layout(self.unit_max_entries, self.n, usize::MAX).1),
            Config::Lattice { divisor, classes } => {
                let ways = *self.ways_of[c]
                    .get_or_init(|| self.classify(self.step_of(divisor), classes).1.len());
                self.max_entries / (self.n * ways)
            }
        }
    }

    /// Index of entry `(k, j, v)`: walks of class `j` (the largest class of their moves).
    #[inline]
    fn at(&self, k: usize, j: usize, v: usize) -> usize {
        (k * self.ways + j) * self.n + v
    }

    /// The best value at entry `at` of walks whose first node after its node is not `x`.
    #[inline]
    fn value_avoiding(&self, at: usize, x: u32) -> f64 {
        if x != NO_HOP && self.hop[at] == x {
            self.second[at]
        } else {
            self.table[at]
        }
    }

    /// Appends layer `k` (the seed for k = 0, else starting from layer `k - 1`): for each
    /// class `j` the best two values with distinct first nodes, the second among walks whose
    /// first node differs from the best's (2-cycle elimination: a move `v -> u` continues only
    /// with walks from `u` whose first node is not `v`). The class of a walk is the largest
    /// class of its moves (0 on the lattice): a move of class `j` followed by a walk of class
    /// at most `j`, or a move of a lower class followed by a walk of class `j`. With
    /// [`Config::Units`] the class of a walk is its counts of the other units: a move followed
    /// by a walk of the class's counts less the move's.
    ///
    /// Gives up (false) once `until` has expired, read every
    /// [`LAYER_CLOCK_NODES`](crate::clock::LAYER_CLOCK_NODES) nodes, dropping the incomplete
    /// layer.
    fn push_layer(&mut self, k: usize, until: &Until) -> bool {
        let n = self.n;
        let len = self.ways * n;
        while self.table.len() < (k + 1) * len {
            let seed = self.table.is_empty();
            self.table.resize(self.table.len() + len, f64::NEG_INFINITY);
            self.hop.resize(self.hop.len() + len, NO_HOP);
            self.second
                .resize(self.second.len() + len, f64::NEG_INFINITY);
            if seed {
                self.table[self.d] = 0.0;
            }
        }
        let mut read = 0usize;
        for j in 0..self.ways {
            // class j is read only `lag[j]` layers below the top (its walks spend `rho_j` more)
            let Some(target) = k.checked_sub(self.lag[j]) else {
                continue;
            };
            while self.class_top[j] <= target {
                let kj = self.class_top[j];
                if kj > 0 {
                    // walks with fewer units
                    let (from, to) = (self.at(kj - 1, j, 0), self.at(kj, j, 0));
                    self.table.copy_within(from..from + n, to);
                    self.hop.copy_within(from..from + n, to);
                    self.second.copy_within(from..from + n, to);
                }
                for oi in 0..self.order.len() {
                    read += 1;
                    if read % crate::clock::LAYER_CLOCK_NODES == 0 && until.expired() {
                        // (the layer of this class stays unread until computed again)
                        return false;
                    }
                    let v = self.order[oi] as usize;
                    if v != self.d {
                        self.relax(kj, j, v);
                    }
                }
                self.class_top[j] += 1;
            }
        }
        true
    }

    /// Computes entry `(k, j, v)` from the entries it was started with (layer `k - 1`) and the
    /// moves out of `v` (see [`TimeTable::push_layer`]).
    #[inline]
    fn relax(&mut self, k: usize, j: usize, v: usize) {
        let here = self.at(k, j, v);
        let (mut b1, mut h1, mut b2) = (self.table[here], self.hop[here], self.second[here]);
        for i in self.start[v]..self.start[v + 1] {
            let q = self.units[i] as usize;
            let c = self.class[i] as usize;
            if q > k || c > j {
                continue;
            }
            let u = self.head[i];
            let next = |c: usize| self.value_avoiding(self.at(k - q, c, u as usize), v as u32);
            let rest = if self.exact {
                // the rest of the walk has the class's counts less the move's
                let (dw, dm) = (self.way_digits[j], self.move_digits[i]);
                if self.move_off[i] == u32::MAX || dm[0] > dw[0] || dm[1] > dw[1] {
                    continue;
                }
                next(j - self.move_off[i] as usize)
            } else if c == j {
                // the class of a walk is the largest class of its moves
                (0..=j).map(next).fold(f64::NEG_INFINITY, f64::max)
            } else {
                next(j)
            };
            keep_best_two((&mut b1, &mut h1, &mut b2), u, self.weight[i] + rest);
        }
        self.table[here] = b1;
        self.hop[here] = h1;
        self.second[here] = b2;
    }

    /// Number of computed layers minus one (of class 0; class `j` has `lag[j]` fewer).
    pub(crate) fn height(&self) -> usize {
        self.class_top[0].saturating_sub(1)
    }

    /// Layer index covering every walk of slack `<= slack_s` (`None` for negative slack), for
    /// times of magnitude `scale_s`.
    #[inline]
    fn layer_of(&self, slack_s: f64, scale_s: f64) -> Option<usize> {
        let k =
            ((slack_s + TIME_REL_SLACK * scale_s.abs()) / self.step_s + TIME_UNIT_SLACK).floor();
        if k < 0.0 {
            None
        } else if k >= usize::MAX as f64 {
            Some(usize::MAX)
        } else {
            Some(k as usize)
        }
    }

    /// The first configuration from `from` on whose maximum height covers `slack_s` (or the
    /// last).
    fn first_fit(&self, from: usize, slack_s: f64) -> usize {
        let last = self.configs.len() - 1;
        (from..=last)
            .find(|&c| ((slack_s / self.config_step(c)) as usize) < self.config_layers(c))
            .unwrap_or(last)
    }

    /// Restarts the table with its last configuration (the widest reach), unless it has it.
    pub(crate) fn use_widest(&mut self) {
        let last = self.configs.len() - 1;
        if self.config != last {
            self.rebuild(last);
        }
    }

    /// Restarts the table with the first configuration whose maximum height covers `slack_s`
    /// (or the last), unless it has it.
    pub(crate) fn use_finest_for(&mut self, slack_s: f64) {
        let c = self.first_fit(0, slack_s.min(self.slack_cap_s));
        if c != self.config {
            self.rebuild(c);
        }
    }

    /// Extends the table to cover slacks up to `slack_s` (at most its maximum size), first
    /// restarting it with the next configuration whose maximum height covers `slack_s` (or the
    /// last, coarsest one) when the current one cannot. Stops after the first layer at which
    /// `until` has expired (the table stays valid and covers less).
    pub(crate) fn ensure(&mut self, slack_s: f64, until: &Until) {
        if until.expired() {
            return;
        }
        // no elementary path has more slack than `slack_cap_s`
        let slack_s = slack_s.min(self.slack_cap_s);
        let beyond = self.layer_of(slack_s, 0.0).unwrap_or(0) > self.max_k;
        if self.config + 1 < self.configs.len() && beyond {
            let fits = self.first_fit(self.config + 1, slack_s);
            self.rebuild(fits);
        }
        let target = self.layer_of(slack_s, 0.0).unwrap_or(0).min(self.max_k);
        while self.height() < target {
            if !self.push_layer(self.height() + 1, until) {
                return;
            }
        }
    }

    /// Upper bound on the w-sum of any walk from `v` to `d` without 2-cycles lasting at most
    /// `rem_s` seconds whose first node after `v` is not `prev` (the node before `v`, or
    /// `usize::MAX`) (`INFINITY` beyond the computed height, `NEG_INFINITY` below the least
    /// time to d).
    #[inline]
    pub(crate) fn bound(&self, v: usize, prev: usize, rem_s: f64) -> f64 {
        let slack = rem_s - self.tau[v];
        let scale = rem_s.abs() + self.tau[v];
        let x = hop_of(prev);
        match self.layer_of(slack, scale) {
            None => f64::NEG_INFINITY,
            Some(k) if k > self.height() => f64::INFINITY,
            Some(k) => {
                let mut b = self.value_avoiding(self.at(k, 0, v), x);
                // a walk of class j spends at least `rho_j` more than its units
                for j in 1..self.ways {
                    if let Some(kj) = self.layer_of(slack - self.rho_s[j], scale) {
                        if kj >= self.class_top[j] {
                            return f64::INFINITY;
                        }
                        b = b.max(self.value_avoiding(self.at(kj, j, v), x));
                    }
                }
                b
            }
        }
    }

    /// A lower bound on the duration of any elementary path (and any walk without 2-cycles
    /// whose slack is within the table's cap) from `v` to `d` with w-sum `>= need`: the least
    /// over classes `j` of `tau(v) + k_j * step + rho_j`, for the least layer `k_j` with
    /// `F[k_j][j][v] >= need` (`k_j = height + 1` when no computed layer reaches it).
    pub(crate) fn least_time_s(&self, v: usize, prev: usize, need: f64) -> f64 {
        let x = hop_of(prev);
        let mut least = f64::INFINITY;
        for j in 0..self.ways {
            let get = |k: usize| self.value_avoiding(self.at(k, j, v), x);
            let Some(hi) = self.class_top[j].checked_sub(1) else {
                // a walk of this class spends at least `rho_j`
                least = least.min(self.tau[v] * (1.0 - TIME_REL_SLACK) + self.rho_s[j]);
                continue;
            };
            let k = if get(hi) < need {
                // every walk of this class collecting `need` has more than `hi` units
                hi + 1
            } else {
                first_layer_reaching(0, hi, get, need)
            };
            // inverse of `layer_of`: a walk of time R with layer k has
            // R - tau + 1e-11 (R + tau) >= (k - 1e-9) step + rho_j
            let spent = (k as f64 - TIME_UNIT_SLACK) * self.step_s + self.rho_s[j];
            let r = (self.tau[v] * (1.0 - TIME_REL_SLACK) + spent) / (1.0 + TIME_REL_SLACK);
            least = least.min(r);
        }
        least.max(self.tau[v] * (1.0 - 2.0 * TIME_REL_SLACK))
    }

    /// Whether the table counts time exactly ([`Config::Units`]).
    pub(crate) fn is_exact(&self) -> bool {
        self.exact
    }

    /// Whether the table has an exact configuration ([`Config::Units`]).
    pub(crate) fn has_units(&self) -> bool {
        self.unit.is_some()
    }

    /// The table's step (seconds).
    pub(crate) fn step_s(&self) -> f64 {
        self.step_s
    }

    /// The largest slack the current configuration can cover (in seconds).
    pub(crate) fn reach_s(&self) -> f64 {
        (self.max_k as f64 * self.step_s).min(self.slack_cap_s)
    }

    /// Whether the table has reached its maximum size with its coarsest step, or covers the
    /// slack of every elementary path.
    pub(crate) fn is_full(&self) -> bool {
        let covers = self
            .layer_of(self.slack_cap_s, 0.0)
            .is_none_or(|k| self.height() >= k);
        covers || (self.height() >= self.max_k && self.config == self.configs.len() - 1)
    }
}

/// One step of the 2-cycle elimination (Christofides, Mingozzi and Toth 1981): folds the value
/// `val` of a walk whose first node is `u` into an entry's best value, the first node of its
/// walk, and the best value of walks whose first node is another one.
#[inline]
pub(crate) fn keep_best_two((best, hop, second): (&mut f64, &mut u32, &mut f64), u: u32, val: f64) {
    if u == *hop {
        *best = best.max(val);
    } else if val > *best {
        *second = *best;
        *best = val;
        *hop = u;
    } else if val > *second {
        *second = val;
    }
}

/// The hop marker of node `prev` (`NO_HOP` for `usize::MAX`).
#[inline]
pub(crate) fn hop_of(prev: usize) -> u32 {
    u32::try_from(prev).unwrap_or(NO_HOP)
}

/// The least layer `k` in `lo..=hi` with `value(k) >= need`, for a table whose values do not
/// fall with the layer (more slack collects no less); `hi` when none below it does.
pub(crate) fn first_layer_reaching(
    lo: usize,
    hi: usize,
    value: impl Fn(usize) -> f64,
    need: f64,
) -> usize {
    let (mut a, mut b) = (lo, hi);
    while a < b {
        let mid = (a + b) / 2;
        if value(mid) >= need {
            b = mid;
        } else {
            a = mid + 1;
        }
    }
    a
}

/// Lagrangian hop bounds `h * lambda - pen_lambda(v)` for a few multipliers.
pub(crate) struct Lagrange {
    lambdas: Vec<f64>,
    pens: Vec<Vec<f64>>,
}

impl Lagrange {
    pub(crate) fn new(
        g: &Graph,
        d: usize,
        w: &[f64],
        w_max: f64,
        until: &Until,
    ) -> Result<Lagrange, Interrupted> {
        let base = w_max.max(0.0) + 1e-9;
        let lambdas: Vec<f64> = [0.0, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0]
            .iter()
            .map(|x| base + x)
            .collect();
        let pens = lambdas
            .iter()
            .map(|&l| distances_to_until(g, &[d], |e| l - w[e], until))
            .collect::<Result<_, _>>()?;
        Ok(Lagrange { lambdas, pens })
    }

    /// Upper bound on the w-sum of any walk from `v` to `d` with at most `h` moves.
    #[inline]
    pub(crate) fn bound(&self, v: usize, h: usize) -> f64 {
        let mut b = f64::INFINITY;
        for (l, pen) in self.lambdas.iter().zip(&self.pens) {
            b = b.min(h as f64 * l - pen[v]);
        }
        b
    }

    /// Smallest `h` for which `bound(v, h) >= need` (`usize::MAX` if `v` cannot reach `d`).
    pub(crate) fn first_at_least(&self, v: usize, need: f64) -> usize {
        let mut h = 0usize;
        for (l, pen) in self.lambdas.iter().zip(&self.pens) {
            if !pen[v].is_finite() {
                return usize::MAX;
            }
            let x = ((need + pen[v]) / l - 1e-9).ceil();
            if x > 0.0 {
                h = h.max(if x >= usize::MAX as f64 {
                    usize::MAX
                } else {
                    x as usize
                });
            }
        }
        h
    }
}

/// Lagrangian bounds on a resource (time or energy): for a resource `r_e > 0` per move and
/// `mu >= max_e w_e / r_e`, `pen_mu(v)` = least `sum (mu r_e - w_e)` over walks `v -> d`
/// (Dijkstra), so every walk from `v` to `d` spending at most `R` has
/// `sum w = mu sum r - sum (mu r - w) <= mu R - pen_mu(v)`. With several speeds this is much
/// tighter than a bound by hop count, since a slow move's larger weight comes with its larger
/// time; with an energy budget it bounds what the remaining energy can still collect, for
/// paths of any length.
pub(crate) struct ResourceLagrange {
    mus: Vec<f64>,
    pens: Vec<Vec<f64>>,
}

/// Multiplier factors of [`ResourceLagrange`] above the smallest admissible one.
const RESOURCE_MU_FACTORS: [f64; 7] = [1.0, 1.02, 1.1, 1.3, 1.7, 2.5, 4.0];

impl ResourceLagrange {
    /// The bound for resource `r` (per internal move); `None` if a move between relevant nodes
    /// has `r_e = 0` and `w_e > 0` (the bound would be void).
    pub(crate) fn new(
        g: &Graph,
        d: usize,
        w: &[f64],
        r: &[f64],
        relevant: &[bool],
        until: &Until,
    ) -> Result<Option<ResourceLagrange>, Interrupted> {
        let (mut ratio, mut scale) = (0.0f64, 0.0f64);
        for v in (0..g.n_nodes()).filter(|&v| relevant[v]) {
            for s in g.successors(v).filter(|s| relevant[s.to]) {
                if r[s.id] <= 0.0 {
                    if w[s.id] > 0.0 {
                        return Ok(None);
                    }
                    continue;
                }
                ratio = ratio.max(w[s.id] / r[s.id]);
                scale = scale.max(w[s.id].abs() / r[s.id]);
            }
        }
        // a floor keeps `least_resource` well conditioned when no move has w > 0
        let base = ratio.max(1e-3 * scale) * (1.0 + 1e-9) + 1e-12;
        let mus: Vec<f64> = RESOURCE_MU_FACTORS.iter().map(|f| base * f).collect();
        let pens = mus
            .iter()
            .map(|&mu| distances_to_until(g, &[d], |e| mu * r[e] - w[e], until))
            .collect::<Result<_, _>>()?;
        Ok(Some(ResourceLagrange { mus, pens }))
    }

    /// Upper bound on the w-sum of any walk from `v` to `d` spending at most `rem`.
    #[inline]
    pub(crate) fn bound(&self, v: usize, rem: f64) -> f64 {
        let mut b = f64::INFINITY;
        for (mu, pen) in self.mus.iter().zip(&self.pens) {
            b = b.min(mu * rem - pen[v]);
        }
        b
    }

    /// Least `rem` with `bound(v, rem) >= need` (`INFINITY` if `v` cannot reach `d`).
    pub(crate) fn least_resource(&self, v: usize, need: f64) -> f64 {
        let mut rem = 0.0f64;
        for (mu, pen) in self.mus.iter().zip(&self.pens) {
            rem = rem.max((need + pen[v]) / mu);
        }
        // a relative cushion against rounding: a lower bound may only err low
        (rem - 1e-9 * rem.max(1.0)).max(0.0)
    }
}

/// Most node-layer entries the battery walk bound computes ([`battery_walk_best`]): 400 M, about
/// a second of work.
pub(crate) const BATTERY_WALK_MAX_WORK: usize = 400_000_000;

/// The best w-sum of a walk from `o` to `d` within the energy budget, revisits allowed (a walk
/// stops at its first visit of `d`, never re-enters `o` and never goes straight back to the
/// node it came from): an upper bound on what any elementary path within the battery collects,
/// so a value below `-FEAS_TOL` proves that *no route within the battery reaches delta*.
///
/// An energy-indexed walk DP with 2-cycle elimination, like [`TimeTable`] on time: with
/// `e_min` the least energy of a move, each move counts `u_e = max(1, floor(x_e (1 + eps)))`
/// units, `x_e = e_e / e_min`, `eps = 1e-12` (against rounding), so a walk within the budget
/// `E` has `sum u_e <= (1 + eps) sum x_e <= K = floor((1 + eps) E / e_min)`: a relaxation. And `F[k][v] = max(F[k-1][v], max_{e=(v,u)} w_e + F[k - u_e][u])`,
/// `F[k][d] = 0`. Every move has at least one unit, so the layers are well founded; only the
/// last `max u_e + 1` layers are kept. `O(K m)` for `K = E / e_min` layers.
///
/// `None` when a move has no energy, when the work `K m` exceeds `max_work` (at most
/// [`BATTERY_WALK_MAX_WORK`]), or when `until` expires (read after each layer).
#[allow(clippy::too_many_arguments)]
pub(crate) fn battery_walk_best(
    g: &Graph,
    (o, d): (usize, usize),
    w: &[f64],
    relevant: &[bool],
    (move_j, dist_j): (&[f64], &[f64]),
    budget_j: f64,
    max_work: usize,
    until: &Until,
) -> Option<f64> {
    let mut e_min = f64::INFINITY;
    for v in (0..g.n_nodes()).filter(|&v| relevant[v]) {
        for s in g.successors(v).filter(|s| relevant[s.to]) {
            e_min = e_min.min(move_j[s.id]);
        }
    }
    if !(e_min.is_finite() && e_min > 0.0) {
        return None;
    }
    let TableMoves {
        start,
        head,
        value: units,
        weight,
        order,
    } = table_moves(
        g,
        (o, d),
        w,
        relevant,
        |v| dist_j[v],
        |_, s| ((move_j[s.id] / e_min) * (1.0 + 1e-12)).floor().max(1.0) as usize,
    );
    // the energy tolerance of the budget, and a hair more against rounding
    let limit = budget_j + crate::problem::RESOURCE_TOL * budget_j.abs().max(1.0);
    let k_max = ((limit / e_min) * (1.0 + 1e-12)).floor();
    let n = g.n_nodes();
    if k_max * (head.len().max(n) as f64) > max_work.min(BATTERY_WALK_MAX_WORK) as f64 {
        return None;
    }
    let k_max = k_max as usize;
    let depth = units.iter().copied().max().unwrap_or(1) + 1;
    // ring of the last `depth` layers: (best, first node, best avoiding that first node)
    let mut best = vec![f64::NEG_INFINITY; depth * n];
    let mut hop = vec![NO_HOP; depth * n];
    let mut second = vec![f64::NEG_INFINITY; depth * n];
    for k in 0..=k_max {
        let at = (k % depth) * n;
        if k == 0 {
            best[at + d] = 0.0;
        } else {
            let prev = ((k - 1) % depth) * n;
            best.copy_within(prev..prev + n, at);
            hop.copy_within(prev..prev + n, at);
            second.copy_within(prev..prev + n, at);
        }
        for &v in &order {
            let v = v as usize;
            if v == d {
                continue;
            }
            let (mut b1, mut h1, mut b2) = (best[at + v], hop[at + v], second[at + v]);
            for i in start[v]..start[v + 1] {
                let q = units[i];
                if q > k {
                    continue;
                }
                let u = head[i] as usize;
                let from = ((k - q) % depth) * n + u;
                let rest = if hop[from] == v as u32 {
                    second[from]
                } else {
                    best[from]
                };
                if rest > f64::NEG_INFINITY {
                    keep_best_two((&mut b1, &mut h1, &mut b2), u as u32, weight[i] + rest);
                }
            }
            best[at + v] = b1;
            hop[at + v] = h1;
            second[at + v] = b2;
        }
        if until.expired() {
            return None;
        }
    }
    Some(best[(k_max % depth) * n + o])
}

/// Gap completion bound: `need[v]` = least time of consecutive outage moves a walk from `v` to
/// `d` must fly first (before its first non-outage move, or until `d`), over walks whose every
/// later run stays within `limit`; `INFINITY` if no such walk exists. A partial path arriving at
/// `v` with a current run of `r` seconds can be completed within the limit only if
/// `r + need[v] <= limit`: a relaxation (walks), hence valid for elementary paths.
///
/// Label-correcting (FIFO): labels only decrease, and each is a sum of move durations along a
/// simple chain, so the pass ends; O(n m) in the worst case, near-linear on grids.
pub(crate) fn gap_need(g: &Graph, d: usize, outage: &[bool], limit: f64) -> Vec<f64> {
    let n = g.n_nodes();
    let mut need = vec![f64::INFINITY; n];
    let mut queued = vec![false; n];
    let mut queue = std::collections::VecDeque::new();
    need[d] = 0.0;
    queue.push_back(d);
    queued[d] = true;
    let lim = limit + crate::problem::RESOURCE_TOL * limit.max(1.0);
    while let Some(u) = queue.pop_front() {
        queued[u] = false;
        for (v, e) in g.predecessors(u) {
            if v == d {
                continue;
            }
            let cand = if outage[e] {
                need[u] + g.move_cost(e)
            } else {
                0.0
            };
            if cand <= lim && cand < need[v] {
                need[v] = cand;
                if !queued[v] {
                    queued[v] = true;
                    queue.push_back(v);
                }
            }
        }
    }
    need
}

/// Maximum number of clusters in the Held-Karp bound (smaller ones are merged).
const MAX_CLUSTERS: usize = 12;
/// "No cluster" marker.
pub(crate) const NO_CLUSTER: u8 = u8::MAX;

/// The elementary prize-collecting bound over clusters of positive capacity.
pub(crate) struct ClusterBound {
    /// cluster id of each node, or NO_CLUSTER
    pub(crate) cluster: Vec<u8>,
    /// capacity of each cluster
    pub(crate) cap: Vec<f64>,
    /// reduced weight r_e = cap(tail) - w_e >= 0 of each move
    pub(crate) r: Vec<f64>,
    k: usize,
    /// `dist_c[j][v]`: least r-sum of a walk from v into cluster j
    dist_c: Vec<Vec<f64>>,
    /// least r-sum from v to d
    dist_d: Vec<f64>,
    /// `dcc[j][i]`: least r-sum from cluster j into cluster i
    dcc: Vec<Vec<f64>>,
    /// `dcd[j]`: least r-sum from cluster j to d
    dcd: Vec<f64>,
    /// m[mask * k + j]: best prize-collecting value starting on arrival in cluster j and visiting a
    /// subset of `mask` (containing j) before d
    m: Vec<f64>,
}

impl ClusterBound {
    pub(crate) fn new(
        g: &Graph,
        o: usize,
        d: usize,
        w: &[f64],
        relevant: &[bool],
        until: &Until,
    ) -> Result<ClusterBound, Interrupted> {
        let n = g.n_nodes();
        let mut node_cap = vec![0.0f64; n];
        for (v, cap_v) in node_cap.iter_mut().enumerate() {
            if v == d || !relevant[v] {
                continue;
            }
            for s in g.successors(v) {
                if s.to != o && relevant[s.to] {
                    *cap_v = cap_v.max(w[s.id]);
                }
            }
        }
        let mut r = vec![0.0; g.n_moves()];
        for (v, &cap_v) in node_cap.iter().enumerate() {
            for s in g.successors(v) {
                r[s.id] = (cap_v - w[s.id]).max(0.0);
            }
        }
        // connected components of positive nodes (undirected adjacency)
        let positive = |v: usize| node_cap[v] > 1e-12;
        let mut comp = vec![usize::MAX; n];
        let mut comps: Vec<(f64, usize, Vec<usize>)> = Vec::new();
        for s0 in 0..n {
            if !positive(s0) || comp[s0] != usize::MAX {
                continue;
            }
            let id = comps.len();
            let mut members = vec![s0];
            comp[s0] = id;
            let mut i = 0;
            while i < members.len() {
                let v = members[i];
                i += 1;
                let nbrs: Vec<usize> = g
                    .successors(v)
                    .map(|s| s.to)
                    .chain(g.predecessors(v).map(|p| p.0))
                    .collect();
                for u in nbrs {
                    if positive(u) && comp[u] == usize::MAX {
                        comp[u] = id;
                        members.push(u);
                    }
                }
            }
            let total: f64 = members.iter().map(|&v| node_cap[v]).sum();
            comps.push((total, s0, members));
        }
        comps.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let k = comps.len().min(MAX_CLUSTERS);
        let mut cluster = vec![NO_CLUSTER; n];
        let mut cap = vec![0.0; k];
        let mut groups: Vec<Vec<usize>> = vec![Vec::new(); k];
        for (i, (total, _, members)) in comps.into_iter().enumerate() {
            let j = i.min(k.saturating_sub(1));
            cap[j] += total;
            for &v in &members {
                cluster[v] = j as u8;
            }
            groups[j].extend(members);
        }
        let dist_c: Vec<Vec<f64>> = groups
            .iter()
            .map(|gr| distances_to_until(g, gr, |e| r[e], until))
            .collect::<Result<_, _>>()?;
        let dist_d = distances_to_until(g, &[d], |e| r[e], until)?;
        // inter-cluster distances
        let min_over = |gr: &Vec<usize>, dist: &Vec<f64>| {
            gr.iter().map(|&v| dist[v]).fold(f64::INFINITY, f64::min)
        };
        let dcc: Vec<Vec<f64>> = (0..k)
            .map(|j| {
                (0..k)
                    .map(|i| {
                        if i == j {
                            0.0
                        } else {
                            min_over(&groups[j], &dist_c[i])
                        }
                    })
                    .collect()
            })
            .collect();
        let dcd: Vec<f64> = (0..k).map(|j| min_over(&groups[j], &dist_d)).collect();
        // Held-Karp: hk[S][j] = best value starting on arrival in j, visiting exactly S, ending at d
        let full = 1usize << k;
        let mut hk = vec![f64::NEG_INFINITY; full * k];
        for mask in 1..full {
            for j in 0..k {
                if mask & (1 << j) == 0 {
                    continue;
                }
                let rest = mask & !(1 << j);
                let mut best = if rest == 0 {
                    -dcd[j]
                } else {
                    f64::NEG_INFINITY
                };
                let mut bits = rest;
                while bits != 0 {
                    let i = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let v = hk[rest * k + i];
                    if v > f64::NEG_INFINITY {
                        best = best.max(v - dcc[j][i]);
                    }
                }
                hk[mask * k + j] = cap[j] + best;
            }
        }
        // m[U][j] = max over S subset of U containing j of hk[S][j]
        let mut m = hk;
        for mask in 1..full {
            for j in 0..k {
                if mask & (1 << j) == 0 {
                    continue;
                }
                let mut best = m[mask * k + j];
                let mut bits = mask & !(1 << j);
                while bits != 0 {
                    let b = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    best = best.max(m[(mask & !(1 << b)) * k + j]);
                }
                m[mask * k + j] = best;
            }
        }
        Ok(ClusterBound {
            cluster,
            cap,
            r,
            k,
            dist_c,
            dist_d,
            dcc,
            dcd,
            m,
        })
    }

    /// Number of clusters.
    pub(crate) fn len(&self) -> usize {
        self.k
    }

    /// Least r-sum of a walk from `v` into cluster `j`.
    pub(crate) fn dist_to_cluster(&self, j: usize, v: usize) -> f64 {
        self.dist_c[j][v]
    }

    /// Least r-sum of a walk from cluster `j` into cluster `i`.
    pub(crate) fn cluster_to_cluster(&self, j: usize, i: usize) -> f64 {
        self.dcc[j][i]
    }

    /// Least r-sum of a walk from `v` to d.
    pub(crate) fn dist_to_d(&self, v: usize) -> f64 {
        self.dist_d[v]
    }

    /// Least r-sum of a walk from cluster `j` to d.
    pub(crate) fn cluster_to_d(&self, j: usize) -> f64 {
        self.dcd[j]
    }

    /// Bit of the cluster of `v` (0 if none).
    #[inline]
    pub(crate) fn bit(&self, v: usize) -> u32 {
        let c = self.cluster[v];
        if c == NO_CLUSTER {
            0
        } else {
            1 << c
        }
    }

    /// Capacity of the clusters in `mask`.
    pub(crate) fn cap_of(&self, mask: u32) -> f64 {
        (0..self.k)
            .filter(|j| mask & (1 << j) != 0)
            .map(|j| self.cap[j])
            .sum()
    }

    /// Upper bound on `(capacities collected in clusters not in `touched`) - (r-cost)` of the
    /// remainder of an elementary path from `v` to `d`.
    #[inline]
    pub(crate) fn rest(&self, v: usize, touched: u32) -> f64 {
        let mut best = -self.dist_d[v];
        let free = ((1usize << self.k) - 1) & !(touched as usize);
        for j in 0..self.k {
            if free & (1 << j) != 0 {
                let val = self.m[free * self.k + j] - self.dist_c[j][v];
                best = best.max(val);
            }
        }
        best
    }
}

#[cfg(test)]
pub(crate) mod tests {
    //! Each bound against brute force on small random graphs.
    use super::*;
    use crate::graph::Move;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A random graph on `n` nodes, some parallel moves, integer costs 1..=3, scores in
    /// {0, 0.25, 0.5, 1}, weights 1..=2.
    pub(crate) fn random_graph(rng: &mut ChaCha8Rng, n: usize) -> Graph {
        let mut moves = Vec::new();
        for a in 0..n {
            for b in 0..n {
                if a != b && rng.random_range(0..3) == 0 {
                    for _ in 0..rng.random_range(1..=2) {
                        moves.push(Move {
                            messages: rng.random_range(1..=2) as f64,
                            ..Move::flat(
                                a,
                                b,
                                rng.random_range(1..=3) as f64,
                                [0.0, 0.25, 0.5, 1.0][rng.random_range(0..4)],
                            )
                        });
                    }
                }
            }
        }
        Graph::from_moves(n, &moves).unwrap()
    }

    pub(crate) fn weights(g: &Graph, delta: f64) -> Vec<f64> {
        (0..g.n_moves())
            .map(|e| g.internal(e).messages * (g.move_score(e) - delta))
            .collect()
    }

    /// Max w-sum of a walk `v -> d` with at most `h` moves (brute force).
    pub(crate) fn best_walk(g: &Graph, w: &[f64], v: usize, d: usize, h: usize) -> f64 {
        let mut best = if v == d { 0.0 } else { f64::NEG_INFINITY };
        if h > 0 {
            for s in g.successors(v) {
                let b = best_walk(g, w, s.to, d, h - 1);
                if b > f64::NEG_INFINITY {
                    best = best.max(w[s.id] + b);
                }
            }
        }
        best
    }

    /// Max w-sum of an elementary path `v -> d` avoiding `seen` (brute force).
    pub(crate) fn best_path(g: &Graph, w: &[f64], v: usize, d: usize, seen: &mut [bool]) -> f64 {
        if v == d {
            return 0.0;
        }
        let mut best = f64::NEG_INFINITY;
        for s in g.successors(v) {
            if !seen[s.to] {
                seen[s.to] = true;
                let b = best_path(g, w, s.to, d, seen);
                seen[s.to] = false;
                if b > f64::NEG_INFINITY {
                    best = best.max(w[s.id] + b);
                }
            }
        }
        best
    }

    /// Max w-sum of an elementary path `v -> d` with at most `h` moves avoiding `seen`
    /// (brute force).
    pub(crate) fn best_path_within(
        g: &Graph,
        w: &[f64],
        v: usize,
        d: usize,
        seen: &mut [bool],
        h: usize,
    ) -> f64 {
        if v == d {
            return 0.0;
        }
        let mut best = f64::NEG_INFINITY;
        if h == 0 {
            return best;
        }
        for s in g.successors(v) {
            if !seen[s.to] {
                seen[s.to] = true;
                let b = best_path_within(g, w, s.to, d, seen, h - 1);
                seen[s.to] = false;
                if b > f64::NEG_INFINITY {
                    best = best.max(w[s.id] + b);
                }
            }
        }
        best
    }

    #[test]
    fn lagrange_bounds_every_walk() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..40 {
            let g = random_graph(&mut rng, 5);
            let d = 4;
            let w = weights(&g, [0.3, 0.6, 0.9][rng.random_range(0..3)]);
            let w_max = w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let lag = Lagrange::new(&g, d, &w, w_max, &Until::NEVER).unwrap();
            for v in 0..5 {
                for h in 0..7 {
                    let brute = best_walk(&g, &w, v, d, h);
                    assert!(lag.bound(v, h) >= brute - 1e-9, "v {v} h {h}");
                    if brute > f64::NEG_INFINITY {
                        // with the search's prune tolerance
                        let f = lag.first_at_least(v, brute - 1e-7);
                        assert!(
                            f <= h,
                            "v {v} h {h} brute {brute} first {f} bound {}",
                            lag.bound(v, h)
                        );
                    }
                }
            }
        }
    }

    /// Max w-sum of a walk `v -> d` spending at most `rem` of resource `r` (brute force).
    fn best_walk_within(g: &Graph, w: &[f64], r: &[f64], v: usize, d: usize, rem: f64) -> f64 {
        let mut best = if v == d { 0.0 } else { f64::NEG_INFINITY };
        for s in g.successors(v) {
            if r[s.id] <= rem + 1e-12 {
                let b = best_walk_within(g, w, r, s.to, d, rem - r[s.id]);
                if b > f64::NEG_INFINITY {
                    best = best.max(w[s.id] + b);
                }
            }
        }
        best
    }

    #[test]
    fn resource_lagrange_bounds_every_walk_within_the_resource() {
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        for _ in 0..40 {
            let g = random_graph(&mut rng, 5);
            let d = 4;
            let w = weights(&g, [0.3, 0.6, 0.9][rng.random_range(0..3)]);
            let r: Vec<f64> = (0..g.n_moves()).map(|e| g.move_cost(e)).collect();
            let lag = ResourceLagrange::new(&g, d, &w, &r, &[true; 5], &Until::NEVER)
                .unwrap()
                .unwrap();
            for v in 0..5 {
                for rem in 0..=6 {
                    let brute = best_walk_within(&g, &w, &r, v, d, rem as f64);
                    assert!(lag.bound(v, rem as f64) >= brute - 1e-9, "v {v} rem {rem}");
                    if brute > f64::NEG_INFINITY {
                        let least = lag.least_resource(v, brute);
                        assert!(
                            least <= rem as f64 + 1e-9,
                            "v {v} rem {rem} brute {brute} least {least}"
                        );
                    }
                }
            }
        }
    }

    /// Max w-sum of a walk `v -> d` lasting at most `rem` seconds that stops at its first visit
    /// of `d`, never enters `o` and never returns to the node it just left (the first move
    /// avoids `prev`) (brute force).
    fn best_walk_to_d(
        g: &Graph,
        w: &[f64],
        v: usize,
        prev: usize,
        (o, d): (usize, usize),
        rem: f64,
    ) -> f64 {
        if v == d {
            return 0.0;
        }
        let mut best = f64::NEG_INFINITY;
        for s in g.successors(v) {
            if s.to != o && s.to != prev && s.cost_s <= rem + 1e-12 {
                let b = best_walk_to_d(g, w, s.to, v, (o, d), rem - s.cost_s);
                if b > f64::NEG_INFINITY {
                    best = best.max(w[s.id] + b);
                }
            }
        }
        best
    }

    /// `g` with the move times `cost(e)` (to test times off the step's lattice).
    fn with_costs(g: &Graph, cost: impl Fn(usize) -> f64) -> Graph {
        let moves: Vec<Move> = (0..g.n_moves())
            .map(|e| Move {
                cost_s: cost(e),
                ..*g.internal(e)
            })
            .collect();
        Graph::from_moves(g.n_nodes(), &moves).unwrap()
    }

    #[test]
    fn time_table_bounds_every_walk_without_2_cycles_within_the_time_and_is_exact_on_a_lattice() {
        // (also when it had to coarsen its step, rounds 2 and 3 of every 4; off the lattice,
        // with classes of moves by residue)
        let mut rng = ChaCha8Rng::seed_from_u64(15);
        let mut classed = 0;
        for round in 0..80 {
            let g0 = random_graph(&mut rng, 5);
            // integer times (a lattice: the table is exact), or times in [0.7, 3.1] off it
            let g = if round % 2 == 0 {
                g0
            } else {
                let c: Vec<f64> = (0..g0.n_moves())
                    .map(|_| rng.random_range(0.7..3.1))
                    .collect();
                with_costs(&g0, |e| c[e])
            };
            let (o, d) = (0, 4);
            let w = weights(&g, [0.3, 0.6, 0.9][rng.random_range(0..3)]);
            let tau = crate::dijkstra::distances_to(&g, &[d], |e| g.move_cost(e));
            let Some(mut tt) = TimeTable::new(&g, o, d, &w, &[true; 5], &tau) else {
                continue;
            };
            if round % 4 >= 2 {
                // a small table (12 layers of one class): asked for 7 s of slack, it restarts
                // with coarser steps or fewer classes
                tt.max_entries = 12 * 5;
                tt.unit_max_entries = 12 * 5;
                tt.rebuild(0);
            }
            tt.ensure(7.0, &Until::NEVER);
            classed += usize::from(tt.ways > 1);
            let want = 7.0f64.min(tt.slack_cap_s);
            let covered = (tt.height() + 1) as f64 * tt.step_s;
            assert!(tt.is_full() || covered > want, "covers {covered} s");
            for v in 1..5 {
                // entered from nowhere, or from another node
                for prev in [usize::MAX, 0, 1, 2, 3, 4] {
                    if prev == v {
                        continue;
                    }
                    for tenth in 0..=70 {
                        let rem = tenth as f64 / 10.0;
                        let brute = best_walk_to_d(&g, &w, v, prev, (o, d), rem);
                        let b = tt.bound(v, prev, rem);
                        assert!(
                            b >= brute - 1e-9,
                            "round {round} v {v} rem {rem}: {b} < {brute}"
                        );
                        // exact on the lattice, within the table's reach
                        if round % 2 == 0 && rem - tt.tau[v] < tt.height() as f64 * tt.step_s {
                            assert_eq!(b, brute, "round {round} v {v} prev {prev} rem {rem}");
                        }
                        if brute > f64::NEG_INFINITY {
                            // no walk collecting `brute` is shorter than the table's least time
                            let least = tt.least_time_s(v, prev, brute);
                            assert!(least <= rem + 1e-9, "v {v} rem {rem} least {least}");
                        }
                    }
                }
            }
        }
        assert!(classed > 0, "some table tells classes of moves apart");
    }

    #[test]
    fn unit_table_is_exact_when_times_share_two_units() {
        // level moves of sqrt(3) s or 1.5 times it (two speeds), climbs of 4 s and 6 s: two
        // incommensurable units; the table counts them exactly
        let mut rng = ChaCha8Rng::seed_from_u64(16);
        let h = 3f64.sqrt();
        let kinds = [h, 1.5 * h, 4.0, 6.0];
        let mut exact = 0;
        for round in 0..60 {
            let g0 = random_graph(&mut rng, 5);
            let c: Vec<f64> = (0..g0.n_moves())
                .map(|_| kinds[rng.random_range(0..if round % 2 == 0 { 4 } else { 2 })])
                .collect();
            let g = with_costs(&g0, |e| c[e]);
            let (o, d) = (0, 4);
            let w = weights(&g, [0.3, 0.6, 0.9][rng.random_range(0..3)]);
            let tau = crate::dijkstra::distances_to(&g, &[d], |e| g.move_cost(e));
            let Some(mut tt) = TimeTable::new(&g, o, d, &w, &[true; 5], &tau) else {
                continue;
            };
            tt.ensure(12.0, &Until::NEVER);
            if !tt.exact {
                // (a reduced time that trades one unit for another)
                continue;
            }
            exact += 1;
            for v in 1..5 {
                for prev in [usize::MAX, 0, 1, 2, 3] {
                    if prev == v {
                        continue;
                    }
                    for quarter in 0..=48 {
                        let rem = quarter as f64 / 4.0 + 1e-9;
                        if rem - tt.tau[v] >= tt.height() as f64 * tt.step_s {
                            break;
                        }
                        let brute = best_walk_to_d(&g, &w, v, prev, (o, d), rem);
                        let b = tt.bound(v, prev, rem);
                        assert!(
                            (b - brute).abs() <= 1e-9 || b == brute,
                            "round {round} v {v} prev {prev} rem {rem}: {b} against {brute}"
                        );
                        if brute > f64::NEG_INFINITY {
                            let least = tt.least_time_s(v, prev, brute);
                            assert!(least <= rem + 1e-9, "v {v} rem {rem} least {least}");
                        }
                    }
                }
            }
        }
        assert!(exact > 10, "{exact} exact tables");
    }

    /// Two layers: o -> a -> b -> c -> d at an uncovered 30 m, or a climb (10 s up, 15 s down)
    /// to a covered layer between a and c; hexagon moves of 1.1547 s, messages equal to the
    /// time. The climb's 25 s of slack is no multiple of the step, so a table without classes
    /// believes a climb fits in slightly less; with classes it does not.
    #[test]
    fn classes_of_moves_off_the_lattice_charge_a_climb_in_full() {
        let h = 20.0 / 3f64.sqrt() / 10.0; // 1.1547 s
        let mv = |a: usize, b: usize, t: f64, score: f64| Move {
            messages: t,
            ..Move::flat(a, b, t, score)
        };
        let (o, d) = (0, 7);
        let moves = [
            mv(0, 1, h, 0.0),
            mv(1, 2, h, 0.0),
            mv(2, 3, h, 0.0),
            mv(3, 7, h, 0.0),
            mv(1, 4, 10.0, 1.0),
            mv(4, 5, h, 1.0),
            mv(5, 6, h, 1.0),
            mv(6, 3, 15.0, 1.0),
        ];
        let g = Graph::from_moves(8, &moves).unwrap();
        let w = weights(&g, 0.5);
        let tau = crate::dijkstra::distances_to(&g, &[d], |e| g.move_cost(e));
        let climb_s = 4.0 * h + 25.0; // the only feasible path
        let table = |configs: Vec<(usize, usize)>| {
            let configs: Vec<Config> = configs
                .into_iter()
                .map(|(divisor, classes)| Config::Lattice { divisor, classes })
                .collect();
            let mut tt = TimeTable::new(&g, o, d, &w, &[true; 8], &tau).unwrap();
            tt.configs = configs;
            tt.ways_of = vec![std::cell::OnceCell::new(); tt.configs.len()];
            tt.rebuild(0);
            tt.ensure(30.0, &Until::NEVER);
            tt
        };
        for i in 0..TIME_STEP_DIVISORS.len() {
            let plain = table(vec![(i, 0)]);
            let classed = table(vec![(i, 2)]);
            assert_eq!(classed.ways, 2, "one residue: one class");
            let residue = 25.0 - (25.0 / plain.step_s).floor() * plain.step_s;
            let short = climb_s - 0.5 * residue;
            // rounded down, the climb fits in `short`; charged its residue, it does not
            assert!(plain.bound(o, usize::MAX, short) >= 0.0, "m index {i}");
            assert!(classed.bound(o, usize::MAX, short) < 0.0, "m index {i}");
            assert!(classed.bound(o, usize::MAX, climb_s + 1e-9) >= 0.0);
            let least = classed.least_time_s(o, usize::MAX, 0.0);
            assert!(least <= climb_s && least > climb_s - 1e-6, "least {least}");
        }
    }

    #[test]
    fn cluster_bound_holds_for_every_elementary_path() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for _ in 0..60 {
            let g = random_graph(&mut rng, 6);
            let (o, d) = (0, 5);
            let w = weights(&g, [0.3, 0.6, 0.9][rng.random_range(0..3)]);
            let cb = ClusterBound::new(&g, o, d, &w, &[true; 6], &Until::NEVER).unwrap();
            let mut seen = vec![false; 6];
            seen[o] = true;
            let brute = best_path(&g, &w, o, d, &mut seen);
            let t0 = cb.bit(o);
            let bound = cb.cap_of(t0) + cb.rest(o, t0);
            assert!(bound >= brute - 1e-9, "bound {bound} < best path {brute}");
        }
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn gap_need_equals_a_state_search() {
        // exact check on the finite state space (node, current run) with integer costs
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        for _ in 0..60 {
            let g = random_graph(&mut rng, 6);
            let d = 5;
            let limit = rng.random_range(0..=4) as f64;
            let outage: Vec<bool> = (0..g.n_moves()).map(|e| g.move_score(e) <= 0.5).collect();
            let need = gap_need(&g, d, &outage, limit);
            let lim = limit as usize;
            // ok[v][r]: from v with current run r (<= limit) some walk reaches d within the limit
            let mut ok = vec![vec![false; lim + 1]; 6];
            ok[d] = vec![true; lim + 1];
            loop {
                let mut changed = false;
                for v in 0..6 {
                    for r in 0..=lim {
                        if ok[v][r] {
                            continue;
                        }
                        let reach = g.successors(v).any(|s| {
                            let r2 = if outage[s.id] {
                                r + s.cost_s as usize
                            } else {
                                0
                            };
                            r2 <= lim && ok[s.to][r2]
                        });
                        if reach {
                            ok[v][r] = true;
                            changed = true;
                        }
                    }
                }
                if !changed {
                    break;
                }
            }
            for v in 0..6 {
                for r in 0..=lim {
                    let by_bound = r as f64 + need[v] <= limit;
                    assert_eq!(by_bound, ok[v][r], "v {v} r {r} need {}", need[v]);
                }
            }
        }
    }
}
