//! The exact search: one level of depth-first branch and bound over elementary paths with a
//! cost cap (the pulse algorithm of Lozano and Medaglia 2013, with the completion bounds of
//! `bounds`), and the context it prunes with. `solve` runs the levels.

use crate::bounds::{ClusterBound, Lagrange, ResourceLagrange, TimeTable};
use crate::clock::Until;
use crate::graph::Graph;
use crate::hops::HopTable;
use crate::path::Path;
use crate::problem::{within, Problem, FEAS_TOL};
use std::time::Instant;

/// A bound prunes only when it is below `-PRUNE_TOL` (conservative against rounding).
pub(crate) const PRUNE_TOL: f64 = 1e-7;
/// Labels between two clock reads.
const CLOCK_EVERY: u64 = 1024;

/// The energy resource: budget, backward least-energy distances, energy per internal move.
pub(crate) struct EnergyCtx {
    pub(crate) budget_j: f64,
    pub(crate) dist_j: Vec<f64>,
    pub(crate) move_j: Vec<f64>,
}

/// The gap resource: limit, completion need ([`crate::bounds::gap_need`]), outage flags.
pub(crate) struct GapCtx {
    pub(crate) limit_s: f64,
    pub(crate) need_s: Vec<f64>,
    pub(crate) outage: Vec<bool>,
}

/// Everything a level prunes with.
pub(crate) struct Ctx<'a> {
    pub(crate) problem: Problem<'a>,
    pub(crate) g: &'a Graph,
    pub(crate) o: usize,
    pub(crate) d: usize,
    /// `w_e = (n_e / n_min) (s_e - delta)`, per internal move
    pub(crate) w: Vec<f64>,
    pub(crate) relevant: Vec<bool>,
    pub(crate) costdist: Vec<f64>,
    pub(crate) hopdist: Vec<usize>,
    pub(crate) cmin: f64,
    pub(crate) cmax: f64,
    pub(crate) n_rel: usize,
    pub(crate) table: HopTable,
    pub(crate) lag: Lagrange,
    pub(crate) clusters: ClusterBound,
    pub(crate) energy: Option<EnergyCtx>,
    pub(crate) gap: Option<GapCtx>,
    /// Lagrangian bound on time (outside the flat model, where the hop bounds are exact
    /// enough and the original search is kept)
    pub(crate) time_lag: Option<ResourceLagrange>,
    /// Lagrangian bound on energy (with an energy budget)
    pub(crate) energy_lag: Option<ResourceLagrange>,
    /// Time-indexed walk bound (outside the flat model, like `time_lag`)
    pub(crate) time_table: Option<TimeTable>,
    /// Whether levels skip dominated partial paths (outside the flat model)
    pub(crate) use_dominance: bool,
    /// A lower bound on the time of any cycle among relevant nodes (see [`least_cycle_s`])
    pub(crate) cycle_s: f64,
    /// The proven lower bound on the time of a feasible path when the level starts: an exact
    /// level stops at the first path within [`meets_lb`] of it, which is optimal
    pub(crate) proven_lb_s: f64,
}

/// Does a path of `cost_s` meet the proven lower bound `lb_s` (within `1e-9` relative)? Such a
/// path is optimal.
#[inline]
pub(crate) fn meets_lb(cost_s: f64, lb_s: f64) -> bool {
    cost_s <= lb_s + 1e-9 * lb_s.max(1.0)
}

/// A lower bound on the time of any cycle of `g` among `relevant` nodes: a cycle through `v`
/// leaves it by one move and enters it by another (there are no self-loops), so it lasts at
/// least `min_out(v) + min_in(v)`; the least of these over its nodes, hence over all nodes.
/// `INFINITY` without cycles.
pub(crate) fn least_cycle_s(g: &Graph, relevant: &[bool]) -> f64 {
    let n = g.n_nodes();
    let mut min_out = vec![f64::INFINITY; n];
    let mut min_in = vec![f64::INFINITY; n];
    for v in (0..n).filter(|&v| relevant[v]) {
        for s in g.successors(v).filter(|s| relevant[s.to]) {
            min_out[v] = min_out[v].min(s.cost_s);
            min_in[s.to] = min_in[s.to].min(s.cost_s);
        }
    }
    (0..n)
        .map(|v| min_out[v] + min_in[v])
        .fold(f64::INFINITY, f64::min)
}

impl Ctx<'_> {
    /// Upper bound on the w-sum of any elementary path from v to d with at most h moves.
    #[inline]
    pub(crate) fn bound(&self, v: usize, h: usize) -> f64 {
        self.bound_from(v, usize::MAX, h)
    }

    /// [`Ctx::bound`] for a remainder entering `v` from `prev` (`usize::MAX`: none), whose
    /// first move cannot go back to `prev`.
    #[inline]
    pub(crate) fn bound_from(&self, v: usize, prev: usize, h: usize) -> f64 {
        if h < self.hopdist[v] {
            f64::NEG_INFINITY
        } else {
            self.table
                .bound(v, prev, h)
                .unwrap_or_else(|| self.lag.bound(v, h))
        }
    }

    /// Smallest h > `after` (or >= 0 when `after` is None) with `s + bound(v, h) >= -PRUNE_TOL`.
    pub(crate) fn first_h(&self, v: usize, s: f64, after: Option<usize>) -> usize {
        self.first_h_from(v, usize::MAX, s, after)
    }

    /// [`Ctx::first_h`] with [`Ctx::bound_from`].
    pub(crate) fn first_h_from(
        &self,
        v: usize,
        prev: usize,
        s: f64,
        after: Option<usize>,
    ) -> usize {
        let lo = after.map_or(0, |a| a + 1).max(self.hopdist[v]);
        let need = -PRUNE_TOL - s;
        // hop budgets the table covers at v
        let covered = self.table.covered(v);
        if lo <= covered {
            if let Some(h) = self.table.first_at_least(v, prev, lo, need) {
                return h;
            }
            let h = self.lag.first_at_least(v, need);
            return h.max(covered.saturating_add(1));
        }
        self.lag.first_at_least(v, need).max(lo)
    }

    /// Hops allowed for a remainder with `rem` seconds left.
    #[inline]
    pub(crate) fn hops_allowed(&self, rem: f64) -> usize {
        if rem < 0.0 {
            return 0;
        }
        let h = (rem / self.cmin + 1e-9).floor();
        if h >= self.g.n_nodes() as f64 {
            self.g.n_nodes()
        } else {
            h as usize
        }
    }

    /// Grows the hop table to cover hop budget `h` (at most its maximum), stopping early past
    /// `until` (the table then covers less, and the Lagrangian bound answers beyond it).
    pub(crate) fn grow_table(&mut self, h: usize, until: &Until) {
        self.table.ensure_until(h, until);
    }

    /// Grows the time tables to cover paths of time `cap` (at most their maximum), stopping
    /// early once `until` has expired; beyond their height they do not prune.
    pub(crate) fn grow_time(&mut self, cap: f64, until: &Until) {
        let slack = cap - self.costdist[self.o];
        if let Some(tt) = self.time_table.as_mut() {
            tt.ensure(slack, until);
        }
    }

    /// A lower bound on the time of every feasible o-d path from the time table, grown
    /// (doubling, then by a quarter) until it answers or is full; 0 without the table. The
    /// slack it needs is first estimated with the table's widest configuration, so that the
    /// finer ones are not each built in turn. Stops early when the meter's clock runs out
    /// (the bound stays valid).
    pub(crate) fn root_time_lb(&mut self, meter: &mut Meter) -> f64 {
        let o = self.o;
        let tau_o = self.costdist[o];
        let Some(tt) = self.time_table.as_mut() else {
            return 0.0;
        };
        if tt.has_units() {
            // the exact table, grown a few layers at a time until it answers (its classes of
            // climbs cost nothing until the slack reaches them)
            tt.use_finest_for(0.0);
            let mut slack = 0.0f64;
            loop {
                tt.ensure(slack, &meter.until);
                let lb = tt.least_time_s(o, usize::MAX, -FEAS_TOL);
                if lb <= tau_o + slack || !tt.is_exact() || tt.is_full() || meter.check_clock() {
                    if tt.is_exact() || meter.check_clock() {
                        return lb;
                    }
                    // beyond the exact table's reach: the coarser ones, from this estimate
                    break;
                }
                slack = (lb - tau_o).max(slack) + 4.0 * tt.step_s();
            }
        }
        tt.use_widest();
        let mut slack = self.cmin;
        let estimate = loop {
            tt.ensure(slack, &meter.until);
            let lb = tt.least_time_s(o, usize::MAX, -FEAS_TOL);
            if lb <= tau_o + slack || tt.is_full() || meter.check_clock() {
                break lb;
            }
            slack *= 2.0;
        };
        if meter.check_clock() {
            return estimate;
        }
        // (a move more than the estimate: a bound read at the edge of the table is not final)
        let mut slack = (estimate - tau_o).max(0.0) + self.cmin;
        tt.use_finest_for(slack);
        loop {
            tt.ensure(slack, &meter.until);
            let lb = tt.least_time_s(o, usize::MAX, -FEAS_TOL);
            if lb <= tau_o + slack || tt.is_full() || meter.check_clock() {
                return lb;
            }
            // the exact table grows by a few layers at a time (the bound it gives is final);
            // others double up to the current configuration's reach, then grow by a quarter:
            // past it the table restarts with a coarser step or fewer classes, which round more
            let reach = tt.reach_s();
            slack = if tt.is_exact() {
                (lb - tau_o).max(slack) + 4.0 * tt.step_s()
            } else if slack < reach {
                (2.0 * slack).min(reach)
            } else {
                1.25 * slack
            };
        }
    }

    /// The time-table bound on what a remainder from `u` (entered from `prev`) with `rem_s`
    /// seconds can collect.
    #[inline]
    fn time_bound(&self, u: usize, prev: usize, rem_s: f64) -> f64 {
        self.time_table
            .as_ref()
            .map_or(f64::INFINITY, |tt| tt.bound(u, prev, rem_s))
    }

    /// Resources after entering `u` by move `e` from a state `(energy, run)`, or `None` when
    /// no completion from `u` can respect the energy budget or the gap limit.
    #[inline]
    fn resources(&self, e: usize, u: usize, energy_j: f64, run_s: f64) -> Option<(f64, f64)> {
        let mut e2 = energy_j;
        if let Some(en) = &self.energy {
            e2 += en.move_j[e];
            if !within(e2 + en.dist_j[u], en.budget_j) {
                return None;
            }
        }
        let mut r2 = run_s;
        if let Some(gp) = &self.gap {
            r2 = if gp.outage[e] {
                run_s + self.g.move_cost(e)
            } else {
                0.0
            };
            if !within(r2 + gp.need_s[u], gp.limit_s) {
                return None;
            }
        }
        Some((e2, r2))
    }
}

/// The search budget as it is spent.
pub(crate) struct Meter {
    pub(crate) start: Instant,
    pub(crate) labels: u64,
    /// the deadline of the time budget and the caller's cancel flag
    pub(crate) until: Until,
    pub(crate) max_labels: Option<u64>,
    pub(crate) exhausted: bool,
}

impl Meter {
    #[inline]
    fn tick(&mut self) -> bool {
        self.labels += 1;
        if let Some(m) = self.max_labels {
            if self.labels > m {
                self.exhausted = true;
            }
        }
        if self.labels % CLOCK_EVERY == 0 {
            self.check_clock();
        }
        self.exhausted
    }

    /// When the time budget runs out or the solve is cancelled.
    pub(crate) fn deadline(&self) -> &Until {
        &self.until
    }

    /// Reads the clock and the cancel flag; true (and exhausted) once the time budget is spent
    /// or the solve is cancelled.
    pub(crate) fn check_clock(&mut self) -> bool {
        if self.until.expired() {
            self.exhausted = true;
        }
        self.exhausted
    }
}

/// Most slots of the dominance cache of a level (`2^18`, about 12 MB), in sets of
/// [`DOMINANCE_WAYS`]; it starts at [`DOMINANCE_FIRST_SLOTS`] and grows (emptied) fourfold
/// whenever the labels stored exceed twice its size.
const DOMINANCE_SLOTS: usize = 1 << 18;
/// First size of the dominance cache.
const DOMINANCE_FIRST_SLOTS: usize = 1 << 10;
/// Slots per set of the dominance cache.
const DOMINANCE_WAYS: usize = 4;
/// Tolerance of a dominance comparison, relative to the compared values (at least 1): sums of
/// the same moves in another order differ by rounding.
const DOMINANCE_TOL: f64 = 1e-12;

/// A 64-bit mix (splitmix64, Steele, Lea and Flood 2014) for Zobrist keys.
#[inline]
fn mix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// The 128-bit Zobrist key of node `v` in a visited set (`end`: as the last node).
#[inline]
fn zobrist(v: usize, end: bool) -> u128 {
    let a = 4 * v as u64 + 2 * end as u64;
    ((mix64(a) as u128) << 64) | mix64(a + 1) as u128
}

/// The resources of a stored partial path.
#[derive(Clone, Copy)]
struct Label {
    cost: f64,
    s: f64,
    energy_j: f64,
    run_s: f64,
}

impl Label {
    /// Does `self` dominate `other` (no more time, energy or current gap, no less slack)?
    #[inline]
    fn dominates(&self, other: &Label) -> bool {
        let tol = |x: f64, y: f64| DOMINANCE_TOL * x.abs().max(y.abs()).max(1.0);
        // the slack's tolerance is also capped far below the feasibility tolerance, so that a
        // completion feasible from `other` stays feasible from `self` (within FEAS_TOL)
        let s_tol = tol(self.s, other.s).min(1e-3 * FEAS_TOL);
        self.cost <= other.cost + tol(self.cost, other.cost)
            && self.s >= other.s - s_tol
            && self.energy_j <= other.energy_j + tol(self.energy_j, other.energy_j)
            && self.run_s <= other.run_s + tol(self.run_s, other.run_s)
    }
}

/// Labels of one level by (visited set, last node), for dominance: a partial path whose set of
/// visited nodes and last node equal those of an explored one with no more time, energy and
/// current gap and no less slack has only completions that the explored one also had, at no
/// lower cost, so its subtree can be skipped (the label-setting dominance rule of Irnich and
/// Desaulniers 2005, restricted to equal node sets so that it holds for elementary paths).
/// With several speeds the same cells are reached by many speed orders with equal or dominated
/// resources, and this removes them. Sets are keyed by 128-bit Zobrist hashes (Zobrist 1970):
/// two different sets share a key with probability about `labels^2 / 2^128`. The store is a
/// fixed set-associative cache: a label pushed out only loses a chance to prune.
struct Dominance {
    inserts: usize,
    keys: Vec<u128>,
    labels: Vec<Label>,
    /// next slot to replace, per set
    clock: Vec<u8>,
}

impl Dominance {
    fn new() -> Dominance {
        Dominance::with_slots(DOMINANCE_FIRST_SLOTS)
    }

    fn with_slots(slots: usize) -> Dominance {
        Dominance {
            inserts: 0,
            keys: vec![0; slots],
            labels: vec![
                Label {
                    cost: 0.0,
                    s: 0.0,
                    energy_j: 0.0,
                    run_s: 0.0
                };
                slots
            ],
            clock: vec![0; slots / DOMINANCE_WAYS],
        }
    }

    /// True when `lab` at `key` (never 0) is dominated by a stored label; otherwise stores it,
    /// in place of a label of its key that it dominates, an empty slot, or the set's oldest.
    fn dominated_or_insert(&mut self, key: u128, lab: Label) -> bool {
        let slots = self.keys.len();
        if self.inserts > 2 * slots && slots < DOMINANCE_SLOTS {
            *self = Dominance::with_slots(4 * slots);
        }
        let set = (key as usize) & (self.keys.len() / DOMINANCE_WAYS - 1);
        let base = set * DOMINANCE_WAYS;
        let mut slot = None;
        for i in base..base + DOMINANCE_WAYS {
            if self.keys[i] == key {
                if self.labels[i].dominates(&lab) {
                    return true;
                }
                if slot.is_none() && lab.dominates(&self.labels[i]) {
                    slot = Some(i);
                }
            } else if self.keys[i] == 0 && slot.is_none() {
                slot = Some(i);
            }
        }
        let i = slot.unwrap_or_else(|| {
            let c = &mut self.clock[set];
            *c = (*c + 1) % DOMINANCE_WAYS as u8;
            base + *c as usize
        });
        self.keys[i] = key;
        self.labels[i] = lab;
        self.inserts += 1;
        false
    }
}

/// Most labels kept per node by [`Fronts`].
const FRONT_PER_NODE: usize = 32;
/// Most labels kept by [`Fronts`] in all (32 B each, in per-node vectors of at least four:
/// under 64 MiB with their headers).
const FRONT_TOTAL: usize = 1 << 18;

/// Labels of one level by last node only, for dominance in a level whose cap is below a lower
/// bound on the time of any o-d walk with a cycle (`tau(o)` plus [`Ctx::cycle_s`]): there every
/// walk within the cap is elementary, so a completion of a dominated partial path appended to
/// the dominating one is an elementary path too, whatever nodes the two have visited. The rule
/// then compares partial paths of different node sets at the same node, by (time, energy, gap,
/// slack) alone, as a label-setting search would (the level still runs depth first). A
/// completion that leaves the cap is cut by the cap in the dominating subtree, except one that
/// would revisit its nodes: that path lasts at least that bound, which a skip records as the
/// level's need.
/// Each node keeps at most [`FRONT_PER_NODE`] labels (the new one replaces one it dominates or,
/// round-robin, another: a label pushed out only loses a chance to prune).
struct Fronts {
    /// Position of a node's labels in `labels` (`u32::MAX`: none yet).
    slot: Vec<u32>,
    labels: Vec<Vec<Label>>,
    /// Next label to replace, per position.
    clock: Vec<u8>,
    total: usize,
}

impl Fronts {
    fn new(n: usize) -> Fronts {
        Fronts {
            slot: vec![u32::MAX; n],
            labels: Vec::new(),
            clock: Vec::new(),
            total: 0,
        }
    }

    /// True when a stored label of `v` dominates `lab`; otherwise stores `lab`.
    fn dominated_or_insert(&mut self, v: usize, lab: Label) -> bool {
        if self.slot[v] == u32::MAX {
            if self.total >= FRONT_TOTAL {
                return false;
            }
            self.slot[v] = self.labels.len() as u32;
            self.labels.push(Vec::new());
            self.clock.push(0);
        }
        let k = self.slot[v] as usize;
        let front = &mut self.labels[k];
        if front.iter().any(|l| l.dominates(&lab)) {
            return true;
        }
        if let Some(i) = front.iter().position(|l| lab.dominates(l)) {
            front[i] = lab;
            // drop the others it dominates
            let mut j = i + 1;
            while j < front.len() {
                if lab.dominates(&front[j]) {
                    front.swap_remove(j);
                    self.total -= 1;
                } else {
                    j += 1;
                }
            }
        } else if front.len() < FRONT_PER_NODE && self.total < FRONT_TOTAL {
            front.push(lab);
            self.total += 1;
        } else if !front.is_empty() {
            let c = &mut self.clock[k];
            let i = *c as usize % front.len();
            *c = c.wrapping_add(1);
            front[i] = lab;
        }
        false
    }
}

/// One node of the current partial path.
pub(crate) struct Frame {
    pub(crate) v: usize,
    /// move entering v (usize::MAX at o)
    pub(crate) e: usize,
    pub(crate) cost: f64,
    pub(crate) s: f64,
    pub(crate) energy_j: f64,
    pub(crate) run_s: f64,
    pub(crate) touched: u32,
    pub(crate) r_pre: f64,
    pub(crate) cap_t: f64,
    /// Zobrist key of the visited set
    key: u128,
    cand_start: usize,
    next: usize,
}

#[derive(Clone, Copy)]
struct Cand {
    u: usize,
    e: usize,
    key: f64,
    deg: u32,
}

/// How a level orders and admits its branches.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mode {
    /// The exact branch and bound: best bound first.
    Exact,
    /// The heuristic dive of `heur::dive`: stops at its first path.
    Dive,
    /// The exact order, stopping at the first path (the tie-breaking passes).
    First,
}

/// Slack the dive wants before heading for d.
const DIVE_MARGIN: f64 = 0.3;

/// The dive's branch key `(key, deg)` of the move `e` into `u` from the frame `top` (w-sum `s2` after
/// the move, `deg` free neighbours of `u`); larger keys first, then smaller `deg`.
pub(crate) fn dive_order(
    ctx: &Ctx,
    top: &Frame,
    e: usize,
    u: usize,
    s2: f64,
    deg: u32,
) -> (f64, u32) {
    let cb = &ctx.clusters;
    // value of the best least-hop route home (least-hop walks are elementary)
    let home = s2 + ctx.bound(u, ctx.hopdist[u]);
    if home < DIVE_MARGIN {
        let bit = cb.bit(u);
        let touched = top.touched | bit;
        let cap_t = if touched != top.touched {
            top.cap_t + cb.cap_of(bit)
        } else {
            top.cap_t
        };
        let full = (cap_t - top.r_pre - cb.r[e] + cb.rest(u, touched)).clamp(-1e5, 1e5);
        if ctx.w[e] > 0.0 {
            (1e9 - deg as f64 * 1e6 + full, 0)
        } else {
            (full, deg)
        }
    } else {
        (home, deg)
    }
}

/// Whether the dive may enter a node.
pub(crate) enum Admit {
    /// Yes.
    Yes,
    /// No: d would be walled off.
    No,
    /// The time budget ran out during the check.
    OutOfTime,
}

/// Scratch of the breadth-first "can d still be reached" check.
pub(crate) struct Walls {
    stamp: Vec<u32>,
    gen: u32,
    queue: Vec<usize>,
}

impl Walls {
    pub(crate) fn new(n: usize) -> Walls {
        Walls {
            stamp: vec![0; n],
            gen: 0,
            queue: Vec::new(),
        }
    }

    /// May the dive enter `u` (already marked visited) from `from`? The breadth-first check is
    /// needed only where `u` touches the path's own trail.
    pub(crate) fn admit(
        &mut self,
        ctx: &Ctx,
        u: usize,
        from: usize,
        visited: &[bool],
        meter: &mut Meter,
    ) -> Admit {
        let g = ctx.g;
        let touches_trail = g.successors(u).any(|x| x.to != from && visited[x.to])
            || g.predecessors(u).any(|(x, _)| x != from && visited[x]);
        if !touches_trail {
            return Admit::Yes;
        }
        let ok = self.reaches_d(ctx, u, visited);
        // a breadth-first pass can cost O(n): read the clock after each on big graphs
        if self.queue.len() > 4096 && meter.check_clock() {
            return Admit::OutOfTime;
        }
        if ok {
            Admit::Yes
        } else {
            Admit::No
        }
    }

    /// Can `d` be reached from `u` through unvisited nodes? (Breadth-first, stamped marks.)
    fn reaches_d(&mut self, ctx: &Ctx, u: usize, visited: &[bool]) -> bool {
        self.gen = self.gen.wrapping_add(1);
        if self.gen == 0 {
            self.stamp.iter_mut().for_each(|x| *x = 0);
            self.gen = 1;
        }
        let gen = self.gen;
        self.queue.clear();
        self.queue.push(u);
        self.stamp[u] = gen;
        let mut i = 0;
        while i < self.queue.len() {
            let v = self.queue[i];
            i += 1;
            for s in ctx.g.successors(v) {
                if s.to == ctx.d {
                    return true;
                }
                if !visited[s.to] && ctx.relevant[s.to] && self.stamp[s.to] != gen {
                    self.stamp[s.to] = gen;
                    self.queue.push(s.to);
                }
            }
        }
        false
    }
}

/// Labels a level runs before it tries to [`tighten`] its incumbent.
const TIGHTEN_AFTER_LABELS: u64 = 10_000;
/// Largest number of inner nodes [`tighten`] removes at once.
const TIGHTEN_MAX_SKIP: usize = 2;

/// Shortens a feasible path: while some run of at most [`TIGHTEN_MAX_SKIP`] consecutive inner
/// nodes can be skipped by a single move (`a -> b -> c` becomes `a -> c`) so that the path
/// stays feasible (delta, energy budget and gap limit, by [`Path::feasible`]) and gets
/// cheaper, applies the one leaving the largest slack `sum n_e s_e - delta sum n_e` (then the
/// cheapest, then the fewest nodes skipped, then the earliest). Removing nodes keeps the path
/// elementary. `None` when no such skip exists or `until` has passed before the first.
///
/// Each round scores every skip from the change of the path's sums (`O(L)` for a path of `L`
/// moves, without building it), then builds and checks the best ones in that order until one is
/// feasible (a skip can lengthen a tracking gap, which only the check sees); the clock is read
/// before each check.
///
/// The exact search uses it on the incumbent once a level has run [`TIGHTEN_AFTER_LABELS`]
/// labels: an incumbent that is one skip away from a path at the level's cap then closes the
/// level at once (on hex grids a sharp turn `a -> b -> c` with `a`, `c` adjacent inside coverage
/// is such a skip, trading two covered moves for one).
pub(crate) fn tighten(problem: &Problem, path: &Path, until: &Until) -> Option<Path> {
    let g = problem.graph();
    let o = problem.o();
    let delta = problem.delta();
    let budget_j = problem.energy_budget_j();
    let mut cur = path.clone();
    let mut changed = false;
    'round: loop {
        let nodes: Vec<usize> = cur.nodes.iter().map(|v| v.index()).collect();
        // (slack, cost, skip, position, internal move) of each skip that may be feasible
        let mut cands: Vec<(f64, f64, usize, usize, usize)> = Vec::new();
        for skip in 1..=TIGHTEN_MAX_SKIP {
            for i in 0..nodes.len().saturating_sub(skip + 1) {
                let (a, c) = (nodes[i], nodes[i + skip + 1]);
                let (mut cost, mut msgs, mut deliv, mut energy) =
                    (cur.cost_s, cur.messages, cur.delivered, cur.energy_j);
                for &id in &cur.moves[i..i + skip + 1] {
                    let m = g.get(id);
                    cost -= m.cost_s;
                    msgs -= m.messages;
                    deliv -= m.messages * m.score;
                    energy -= m.energy_j;
                }
                for e in g.moves_between(a, c) {
                    let m = g.internal(e.id);
                    let q_cost = cost + m.cost_s;
                    let (q_msgs, q_deliv) = (msgs + m.messages, deliv + m.messages * m.score);
                    // a little room for the rounding of sums taken in another order: the
                    // check below decides
                    let room = 1e-9 * cur.cost_s.max(1.0);
                    if q_cost >= cur.cost_s + room
                        || q_deliv - delta * q_msgs < -FEAS_TOL - room
                        || budget_j.is_some_and(|b| energy + m.energy_j > b * (1.0 + 1e-9) + room)
                    {
                        continue;
                    }
                    cands.push((q_deliv - delta * q_msgs, q_cost, skip, i, e.id));
                }
            }
        }
        cands.sort_by(|x, y| {
            y.0.total_cmp(&x.0)
                .then(x.1.total_cmp(&y.1))
                .then(x.2.cmp(&y.2))
                .then(x.3.cmp(&y.3))
                .then(x.4.cmp(&y.4))
        });
        for &(_, _, skip, i, e) in &cands {
            if until.expired() {
                break 'round;
            }
            let mut moves = Vec::with_capacity(cur.moves.len() - skip);
            moves.extend_from_slice(&cur.moves[..i]);
            moves.push(g.public_id(e));
            moves.extend_from_slice(&cur.moves[i + skip + 1..]);
            let Some(q) = Path::new(problem, o, moves) else {
                continue;
            };
            if q.cost_s < cur.cost_s && q.feasible(problem) {
                cur = q;
                changed = true;
                continue 'round;
            }
        }
        break;
    }
    changed.then_some(cur)
}

/// Depth-first branch and bound over elementary paths with cost <= `cap` (and < incumbent);
/// returns the least cost a feasible path not enumerated may have (`INFINITY` when none).
pub(crate) fn run_level(
    ctx: &Ctx,
    cap: f64,
    best: &mut Option<Path>,
    meter: &mut Meter,
    visited: &mut [bool],
    mode: Mode,
) -> f64 {
    let g = ctx.g;
    let is_dive = mode == Mode::Dive;
    let mut need = f64::INFINITY;
    let mut walls = if is_dive {
        Some(Walls::new(g.n_nodes()))
    } else {
        None
    };
    let eff = |best: &Option<Path>| match best {
        Some(p) => cap.min(p.cost_s - 1e-9 * p.cost_s.max(1.0)),
        None => cap,
    };
    let ctol = 1e-9 * cap.max(1.0);
    // the incumbent is tightened once the level has run a while (quick levels keep the path
    // their own search order finds)
    let tighten_at = (mode == Mode::Exact).then(|| meter.labels + TIGHTEN_AFTER_LABELS);
    let mut dominance = (!is_dive && ctx.use_dominance).then(Dominance::new);
    // every walk within the cap is elementary: dominance across node sets (see `Fronts`)
    let cyclic_s = ctx.costdist[ctx.o] + ctx.cycle_s;
    let mut fronts =
        (dominance.is_some() && cap + 2.0 * ctol < cyclic_s).then(|| Fronts::new(g.n_nodes()));
    let cb = &ctx.clusters;
    let mut frames: Vec<Frame> = Vec::new();
    let mut cands: Vec<Cand> = Vec::new();
    let t0 = cb.bit(ctx.o);
    visited[ctx.o] = true;
    frames.push(Frame {
        v: ctx.o,
        e: usize::MAX,
        cost: 0.0,
        s: 0.0,
        energy_j: 0.0,
        run_s: 0.0,
        touched: t0,
        r_pre: 0.0,
        cap_t: cb.cap_of(t0),
        key: zobrist(ctx.o, false),
        cand_start: 0,
        next: 0,
    });
    let mut fresh = true;
    loop {
        let depth = frames.len();
        let Some(top) = frames.last_mut() else { break };
        if fresh {
            // generate and order the candidates of the new top frame
            fresh = false;
            top.cand_start = cands.len();
            top.next = top.cand_start;
            let limit = eff(best);
            for sc in g.successors(top.v) {
                let u = sc.to;
                if visited[u] || !ctx.relevant[u] {
                    continue;
                }
                let c2 = top.cost + sc.cost_s;
                let s2 = top.s + ctx.w[sc.id];
                if u == ctx.d {
                    if s2 >= -FEAS_TOL && ctx.resources(sc.id, u, top.energy_j, top.run_s).is_some()
                    {
                        if c2 <= limit + ctol {
                            cands.push(Cand {
                                u,
                                e: sc.id,
                                key: f64::INFINITY,
                                deg: 0,
                            });
                        } else {
                            need = need.min(c2);
                        }
                    }
                    continue;
                }
                let hrem = ctx
                    .hops_allowed(limit - c2)
                    .min(ctx.n_rel.saturating_sub(depth + 1));
                let key = s2
                    + ctx
                        .bound_from(u, top.v, hrem)
                        .min(ctx.time_bound(u, top.v, limit - c2));
                let deg = g.successors(u).filter(|x| !visited[x.to]).count() as u32;
                let (key, deg) = if is_dive {
                    dive_order(ctx, top, sc.id, u, s2, deg)
                } else {
                    (key, deg)
                };
                cands.push(Cand {
                    u,
                    e: sc.id,
                    key,
                    deg,
                });
            }
            let slice = &mut cands[top.cand_start..];
            slice.sort_by(|a, b| {
                b.key
                    .total_cmp(&a.key)
                    .then(a.deg.cmp(&b.deg))
                    .then(a.u.cmp(&b.u))
            });
        }
        let top = frames.last_mut().expect("non-empty");
        if top.next >= cands.len() {
            // backtrack
            cands.truncate(top.cand_start);
            visited[top.v] = false;
            frames.pop();
            continue;
        }
        let c = cands[top.next];
        top.next += 1;
        let limit = eff(best);
        let c2 = top.cost + g.move_cost(c.e);
        let s2 = top.s + ctx.w[c.e];
        if c.u == ctx.d {
            // resources were checked when the candidate was made
            if c2 <= limit + ctol && s2 >= -FEAS_TOL {
                let mut moves: Vec<usize> = frames.iter().skip(1).map(|f| f.e).collect();
                moves.push(c.e);
                let p = Path::from_internal(&ctx.problem, &moves);
                if p.feasible(&ctx.problem) && best.as_ref().is_none_or(|b| p.cost_s < b.cost_s) {
                    // an exact level stops once its incumbent meets the proven bound
                    let stop = mode != Mode::Exact || meets_lb(p.cost_s, ctx.proven_lb_s);
                    *best = Some(p);
                    if stop {
                        break;
                    }
                }
            } else if c2 > limit + ctol && s2 >= -FEAS_TOL {
                need = need.min(c2);
            }
            continue;
        }
        // energy and gap completion bounds (independent of the cost cap)
        let Some((energy_j, run_s)) = ctx.resources(c.e, c.u, top.energy_j, top.run_s) else {
            continue;
        };
        if let (Some(el), Some(en)) = (&ctx.energy_lag, &ctx.energy) {
            if s2 + el.bound(c.u, en.budget_j - energy_j) < -PRUNE_TOL {
                continue;
            }
        }
        // elementary cluster bound (independent of the cost cap)
        let bit = cb.bit(c.u);
        let touched = top.touched | bit;
        let cap_t = if touched != top.touched {
            top.cap_t + cb.cap_of(bit)
        } else {
            top.cap_t
        };
        let r_pre = top.r_pre + cb.r[c.e];
        if cap_t - r_pre + cb.rest(c.u, touched) < -PRUNE_TOL {
            continue;
        }
        // cost bound
        let lb_cost = c2 + ctx.costdist[c.u];
        if lb_cost > limit + ctol {
            need = need.min(lb_cost);
            continue;
        }
        // time Lagrangian completion bound
        if let Some(tl) = &ctx.time_lag {
            if s2 + tl.bound(c.u, limit - c2) < -PRUNE_TOL {
                // a feasible completion collects >= -FEAS_TOL - s2 (> the prune's threshold)
                let rem = tl.least_resource(c.u, -FEAS_TOL - s2);
                need = need.min((c2 + rem).max(lb_cost));
                continue;
            }
        }
        // time-indexed completion bound
        if let Some(tt) = &ctx.time_table {
            if s2 + tt.bound(c.u, top.v, limit - c2) < -PRUNE_TOL {
                let rem = tt.least_time_s(c.u, top.v, -FEAS_TOL - s2);
                need = need.min((c2 + rem).max(lb_cost));
                continue;
            }
        }
        // hop-layered completion bound
        let h_cap = ctx.hops_allowed(limit - c2);
        let h_elem = ctx.n_rel.saturating_sub(depth + 1);
        let hrem = h_cap.min(h_elem);
        if s2 + ctx.bound_from(c.u, top.v, hrem) < -PRUNE_TOL {
            if h_cap < h_elem {
                let h = ctx.first_h_from(c.u, top.v, s2, Some(hrem));
                if h <= h_elem {
                    need = need.min((c2 + h as f64 * ctx.cmin).max(lb_cost));
                }
            }
            continue;
        }
        let key = top.key ^ zobrist(c.u, false);
        let lab = Label {
            cost: c2,
            s: s2,
            energy_j,
            run_s,
        };
        if let Some(fr) = fronts.as_mut() {
            if fr.dominated_or_insert(c.u, lab) {
                need = need.min(cyclic_s);
                continue;
            }
        } else if let Some(dom) = dominance.as_mut() {
            if dom.dominated_or_insert(key ^ zobrist(c.u, true), lab) {
                continue;
            }
        }
        if meter.tick() {
            break;
        }
        if tighten_at == Some(meter.labels) {
            let until = meter.deadline();
            if let Some(q) = best.as_ref().and_then(|p| tighten(&ctx.problem, p, until)) {
                // the move `c` stays admitted: its subtree is pruned against the new limit
                let stop = meets_lb(q.cost_s, ctx.proven_lb_s);
                *best = Some(q);
                if stop {
                    break;
                }
            }
        }
        visited[c.u] = true;
        if let Some(walls) = walls.as_mut() {
            match walls.admit(ctx, c.u, top.v, visited, meter) {
                Admit::Yes => {}
                Admit::No => {
                    visited[c.u] = false;
                    continue;
                }
                Admit::OutOfTime => {
                    visited[c.u] = false;
                    break;
                }
            }
        }
        frames.push(Frame {
            v: c.u,
            e: c.e,
            cost: c2,
            s: s2,
            energy_j,
            run_s,
            touched,
            r_pre,
            cap_t,
            key,
            cand_start: 0,
            next: 0,
        });
        fresh = true;
    }
    for f in &frames {
        visited[f.v] = false;
    }
    need
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lab(cost: f64, s: f64) -> Label {
        Label {
            cost,
            s,
            energy_j: 0.0,
            run_s: 0.0,
        }
    }

    #[test]
    fn dominance_skips_only_dominated_labels_of_the_same_set() {
        let mut dom = Dominance::new();
        let a = zobrist(1, false) ^ zobrist(2, false) ^ zobrist(2, true);
        let b = zobrist(1, false) ^ zobrist(3, false) ^ zobrist(3, true);
        assert!(!dom.dominated_or_insert(a, lab(2.0, 0.5)));
        // slower and less slack: dominated; the same up to rounding: dominated
        assert!(dom.dominated_or_insert(a, lab(2.5, 0.4)));
        assert!(dom.dominated_or_insert(a, lab(2.0 + 1e-15, 0.5 - 1e-15)));
        // faster or more slack: kept
        assert!(!dom.dominated_or_insert(a, lab(1.5, 0.1)));
        assert!(!dom.dominated_or_insert(a, lab(3.0, 0.9)));
        // another set or end node is never compared
        assert!(!dom.dominated_or_insert(b, lab(9.0, -1.0)));
        // a label using less energy is not dominated
        let mut e = lab(2.0, 0.5);
        e.energy_j = -1.0;
        assert!(!dom.dominated_or_insert(a, e));
    }

    #[test]
    fn fronts_compare_labels_of_a_node_and_keep_a_bounded_front() {
        let mut fr = Fronts::new(3);
        assert!(!fr.dominated_or_insert(1, lab(2.0, 0.5)));
        assert!(fr.dominated_or_insert(1, lab(2.5, 0.4)));
        // another node is never compared
        assert!(!fr.dominated_or_insert(2, lab(9.0, -1.0)));
        // a label that dominates the stored one replaces it (and the old one no longer prunes
        // what only it dominated)
        assert!(!fr.dominated_or_insert(1, lab(1.0, 0.6)));
        assert_eq!(fr.labels[fr.slot[1] as usize].len(), 1);
        assert!(fr.dominated_or_insert(1, lab(2.0, 0.5)));
        // incomparable labels fill the front up to its bound, then replace stored ones
        for k in 0..2 * FRONT_PER_NODE {
            let k = k as f64;
            assert!(!fr.dominated_or_insert(0, lab(1.0 + k, 0.1 * k)));
        }
        assert_eq!(fr.labels[fr.slot[0] as usize].len(), FRONT_PER_NODE);
    }

    #[test]
    fn least_cycle_time_bounds_every_cycle() {
        use crate::graph::{Graph, Move};
        // 0 <-> 1 (1 s there, 2 s back) and a directed triangle 1 -> 2 -> 3 -> 1 (4 s each): the
        // least cycle is 0 -> 1 -> 0 (3 s), and the bound (the least out- plus in-move of a node)
        // finds it
        let m = |a, b, t| Move::flat(a, b, t, 1.0);
        let moves = [
            m(0, 1, 1.0),
            m(1, 0, 2.0),
            m(1, 2, 4.0),
            m(2, 3, 4.0),
            m(3, 1, 4.0),
        ];
        let g = Graph::from_moves(4, &moves).unwrap();
        assert_eq!(least_cycle_s(&g, &[true; 4]), 3.0);
        // without node 0 only the triangle is left (12 s); the bound is a valid 8 s
        assert_eq!(least_cycle_s(&g, &[false, true, true, true]), 8.0);
        // no cycle at all
        let line = Graph::from_moves(2, &[m(0, 1, 1.0)]).unwrap();
        assert_eq!(least_cycle_s(&line, &[true; 2]), f64::INFINITY);
    }

    #[test]
    fn tighten_cuts_a_sharp_turn_only_while_the_path_stays_feasible() {
        use crate::graph::{Graph, Move, MoveId, NodeId};
        // a -> b -> c -> d, with a -> c one move: cutting b keeps the ratio above delta
        // when a -> c is covered, and breaks it when it is not
        for (score_ac, cut) in [(1.0, true), (0.0, false)] {
            let moves = [
                Move::flat(0, 1, 1.0, 1.0),
                Move::flat(1, 2, 1.0, 1.0),
                Move::flat(0, 2, 1.0, score_ac),
                Move::flat(2, 3, 1.0, 0.9),
            ];
            let g = Graph::from_moves(4, &moves).unwrap();
            let p = Problem::new(&g, NodeId(0), NodeId(3), 0.9).unwrap();
            let path = Path::new(&p, NodeId(0), vec![MoveId(0), MoveId(1), MoveId(3)]).unwrap();
            match tighten(&p, &path, &Until::NEVER) {
                Some(q) => {
                    assert!(cut);
                    assert_eq!(q.moves, vec![MoveId(2), MoveId(3)]);
                    assert!(q.feasible(&p));
                    assert!((q.cost_s - 2.0).abs() < 1e-12);
                }
                None => assert!(!cut, "the cut keeps the ratio at 0.95"),
            }
        }
    }

    #[test]
    fn tighten_keeps_the_gap_limit_and_the_energy_budget() {
        use crate::graph::{Graph, Move, MoveId, NodeId};
        // a -> c is quicker than a -> b -> c but an outage of 1.5 s, or costly in energy
        let with = |energy_j: f64| {
            let moves = [
                Move::flat(0, 1, 1.0, 1.0),
                Move::flat(1, 2, 1.0, 1.0),
                Move {
                    energy_j,
                    ..Move::flat(0, 2, 1.5, 0.0)
                },
                Move::flat(2, 3, 1.0, 1.0),
            ];
            Graph::from_moves(4, &moves).unwrap()
        };
        let path_of =
            |p: &Problem| Path::new(p, NodeId(0), vec![MoveId(0), MoveId(1), MoveId(3)]).unwrap();
        let g = with(0.0);
        let free = Problem::new(&g, NodeId(0), NodeId(3), 0.5).unwrap();
        assert!(tighten(&free, &path_of(&free), &Until::NEVER).is_some());
        let gap = free.with_gap_limit(0.5, 1.0).unwrap();
        assert!(tighten(&gap, &path_of(&gap), &Until::NEVER).is_none());
        let g = with(10.0);
        let battery = Problem::new(&g, NodeId(0), NodeId(3), 0.5)
            .unwrap()
            .with_energy_budget(5.0)
            .unwrap();
        assert!(tighten(&battery, &path_of(&battery), &Until::NEVER).is_none());
        // a deadline already past: nothing is tried
        let past = Until::at(Some(Instant::now()));
        assert!(tighten(&free, &path_of(&free), &past).is_none());
    }

    #[test]
    fn dominance_cache_grows_and_still_answers() {
        let mut dom = Dominance::new();
        for v in 0..20_000usize {
            let key = zobrist(v, false) ^ zobrist(v, true);
            assert!(!dom.dominated_or_insert(key, lab(1.0, 0.0)));
        }
        assert!(dom.keys.len() > DOMINANCE_FIRST_SLOTS);
        let key = zobrist(19_999, false) ^ zobrist(19_999, true);
        assert!(dom.dominated_or_insert(key, lab(1.0, 0.0)));
    }
}
