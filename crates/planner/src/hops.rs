//! The hop table: the completion bound of the flat model (one speed, equal message weights), a
//! walk DP by hop slack without 2-cycles; see the crate docs for the argument.

use crate::bounds::{first_layer_reaching, hop_of, keep_best_two, table_moves, TableMoves, NO_HOP};
use crate::clock::Until;
use crate::clock::LAYER_CLOCK_NODES;
use crate::graph::Graph;

/// Most bytes of the hop table (256 MiB). It grows by layers of slack as the levels need
/// them; with at least [`HOP_EXACT_MIN_LAYERS`] slack layers within it, it stores f64 values
/// (20 bytes an entry), otherwise f32 values rounded up (12 bytes): 4 km x 4 km at 5 m
/// (246,708 cells) then gets 90 slack layers instead of 54.
const HOP_TABLE_MAX_BYTES: usize = 1 << 28;
/// Least number of slack layers the exact (f64) hop table must fit in
/// [`HOP_TABLE_MAX_BYTES`]: the least hop count from o to d, but at least this.
const HOP_EXACT_MIN_LAYERS: usize = 128;

/// The table of a [`HopTable`], exact or compact.
enum HopCore {
    Exact(UnitTable<f64>),
    Compact(UnitTable<f32>),
}

impl HopCore {
    #[inline]
    fn height(&self) -> usize {
        match self {
            HopCore::Exact(t) => t.height(),
            HopCore::Compact(t) => t.height(),
        }
    }

    fn max_k(&self) -> usize {
        match self {
            HopCore::Exact(t) => t.max_k,
            HopCore::Compact(t) => t.max_k,
        }
    }

    fn ensure_layers(&mut self, k: usize, until: &Until) {
        match self {
            HopCore::Exact(t) => t.ensure_layers(k, until),
            HopCore::Compact(t) => t.ensure_layers(k, until),
        }
    }

    /// `F[k][v]` over walks whose first node after `v` is not `x`.
    #[inline]
    fn value(&self, k: usize, v: usize, x: u32) -> f64 {
        match self {
            HopCore::Exact(t) => t.value_avoiding(k * t.n + v, x),
            HopCore::Compact(t) => t.value_avoiding(k * t.n + v, x),
        }
    }
}

/// The layered DP by hop count, indexed by *hop slack* and without 2-cycles: with `hd(v)` the
/// least number of moves from `v` to `d`, `F[k][v]` = the largest w-sum of a walk from `v` to
/// `d` with at most `hd(v) + k` moves that never goes straight back to the node it just left,
/// never enters `o` and stops at its first visit of `d`. Every elementary completion of a
/// partial path is such a walk, so `F[h - hd(v)][v]` (with the node before `v` excluded as the
/// first move) bounds what it collects with at most `h` moves.
///
/// It is the recursion of [`crate::bounds::TimeTable`] with every move lasting one unit
/// ([`UnitTable`]: reduced hop counts `1 - hd(v) + hd(u)` in {0, 1, 2}, integers), so it keeps
/// that table's 2-cycle elimination (Christofides, Mingozzi and Toth 1981: per entry the best
/// value, its first node and the best value of walks starting towards another node). Compared with the
/// plain walk DP `P[h][v]` it is tighter (a walk bouncing between two covered cells is not
/// counted) and smaller: a search whose hop budget at `o` is `H` needs only the slacks up to
/// `H - hd(o)` (a partial path at `v` has used at least `ho(v)` moves and
/// `ho(v) + hd(v) >= hd(o)`), not `H` layers. Beyond its height the caller falls back on
/// [`crate::bounds::Lagrange`].
pub(crate) struct HopTable {
    core: Option<HopCore>,
    hd: Vec<usize>,
    hd_o: usize,
    d: usize,
    /// how far the threshold was raised above the delta the table was computed for (see
    /// [`HopTable::raised`])
    raise: f64,
}

impl HopTable {
    /// The table for the walks from the relevant nodes to `d` (avoiding `o`), with `hd` the
    /// least hop counts to d (`usize::MAX` when d is out of reach).
    pub(crate) fn new(
        g: &Graph,
        (o, d): (usize, usize),
        w: &[f64],
        relevant: &[bool],
        hd: &[usize],
    ) -> HopTable {
        let n = g.n_nodes().max(1);
        // an elementary path has fewer moves than there are relevant nodes: slacks beyond that
        // are never asked for by the search
        let n_rel = relevant.iter().filter(|&&r| r).count();
        let needed = (n_rel + 1).saturating_mul(n);
        let exact_layers = HOP_TABLE_MAX_BYTES / (n * <f64 as Stored>::ENTRY_BYTES);
        let core = if exact_layers >= hd[o].max(HOP_EXACT_MIN_LAYERS).min(n_rel) {
            let max_entries = (HOP_TABLE_MAX_BYTES / <f64 as Stored>::ENTRY_BYTES).min(needed);
            UnitTable::<f64>::build(g, (o, d), w, relevant, hd, max_entries).map(HopCore::Exact)
        } else {
            let max_entries = (HOP_TABLE_MAX_BYTES / <f32 as Stored>::ENTRY_BYTES).min(needed);
            UnitTable::<f32>::build(g, (o, d), w, relevant, hd, max_entries).map(HopCore::Compact)
        };

        HopTable {
            core,
            hd: hd.to_vec(),
            hd_o: hd[o],
            d,
            raise: 0.0,
        }
    }

    /// The table for the threshold `delta + by` (`by >= 0`; any earlier raise is replaced),
    /// from this one computed for `delta`: every move's weight `(n_e / n_min)(s_e - delta)`
    /// drops by at least `by`, and a walk from `v` has at least `hd(v)` moves, so each bound
    /// drops by `by * hd(v)`. With equal message weights it is looser than a table computed
    /// afresh by at most `by` per move beyond `hd(v)`, and it costs nothing.
    pub(crate) fn raised(mut self, by: f64) -> HopTable {
        debug_assert!(
            by >= 0.0,
            "a table bounds only thresholds at or above its own"
        );
        self.raise = by.max(0.0);
        self
    }

    /// Hop budget at `o` currently covered: `hd(o)` plus the computed slack layers.
    pub(crate) fn height(&self) -> usize {
        self.hd_o
            .saturating_add(self.core.as_ref().map_or(usize::MAX, |c| c.height()))
    }

    /// Largest hop budget at `o` the table may cover.
    pub(crate) fn max_height(&self) -> usize {
        self.hd_o
            .saturating_add(self.core.as_ref().map_or(usize::MAX, |c| c.max_k()))
    }

    /// Largest hop budget at `v` the computed layers cover (`hd(v)` plus their height).
    pub(crate) fn covered(&self, v: usize) -> usize {
        self.hd[v].saturating_add(self.core.as_ref().map_or(usize::MAX, |c| c.height()))
    }

    /// Extends the table to cover hop budgets up to `min(h, max_height)` at `o`, stopping at
    /// the first layer at which `until` has expired (the table stays valid and covers less). A layer costs `O(m)`: on 20 km x 20 km at a = 10 m, 1.5 M nodes, about
    /// 0.1 s, so the clock is read after each.
    pub(crate) fn ensure_until(&mut self, h: usize, until: &Until) {
        let k = h.saturating_sub(self.hd_o);
        let Some(c) = self.core.as_mut() else {
            return;
        };
        c.ensure_layers(k, until);
    }

    /// Upper bound on the w-sum of a walk as above from `v` (entered from `prev`, or
    /// `usize::MAX`) with at most `h` moves; `None` beyond the computed height.
    #[inline]
    pub(crate) fn bound(&self, v: usize, prev: usize, h: usize) -> Option<f64> {
        if self.hd[v] == usize::MAX || h < self.hd[v] {
            return Some(f64::NEG_INFINITY);
        }
        let k = h - self.hd[v];
        match &self.core {
            // no move joins two relevant nodes: only d itself reaches d
            None => Some(if v == self.d { 0.0 } else { f64::NEG_INFINITY }),
            Some(c) if k > c.height() => None,
            Some(c) => Some(c.value(k, v, hop_of(prev)) - self.raise * self.hd[v] as f64),
        }
    }

    /// Smallest `h >= lo` (with `h <= hd(v)` plus the computed height) whose bound from `v`
    /// (entered from `prev`) is `>= need`, by binary search (the bound is nondecreasing in h).
    pub(crate) fn first_at_least(
        &self,
        v: usize,
        prev: usize,
        lo: usize,
        need: f64,
    ) -> Option<usize> {
        let hv = self.hd[v];
        if hv == usize::MAX {
            return None;
        }
        let Some(c) = &self.core else {
            return (v == self.d && need <= 0.0).then_some(lo.max(hv));
        };
        let x = hop_of(prev);
        let shift = self.raise * hv as f64;
        let get = |k: usize| c.value(k, v, x) - shift;
        let (a, b) = (lo.saturating_sub(hv), c.height());
        if a > b || get(b) < need {
            return None;
        }
        Some(hv + first_layer_reaching(a, b, get, need))
    }
}

/// How a table stores its values: exactly (`f64`, 20 bytes an entry), or rounded up to `f32`
/// (12 bytes; still an upper bound, since every stored value is at least the exact one and the recursion
/// is monotone).
pub(crate) trait Stored: Copy {
    /// Bytes per entry of a table with this storage (two values and a `u32`).
    const ENTRY_BYTES: usize;
    /// The stored value of `x`: `x` itself or the least representable value `>= x`.
    fn up(x: f64) -> Self;
    /// The value as f64.
    fn get(self) -> f64;
}

impl Stored for f64 {
    const ENTRY_BYTES: usize = 20;
    #[inline]
    fn up(x: f64) -> f64 {
        x
    }
    #[inline]
    fn get(self) -> f64 {
        self
    }
}

impl Stored for f32 {
    const ENTRY_BYTES: usize = 12;
    #[inline]
    fn up(x: f64) -> f32 {
        let y = x as f32;
        if (y as f64) >= x || x.is_nan() {
            y
        } else if y == 0.0 {
            // the least positive f32
            f32::from_bits(1)
        } else if y > 0.0 {
            f32::from_bits(y.to_bits() + 1)
        } else {
            // negative (-inf becomes f32::MIN)
            f32::from_bits(y.to_bits() - 1)
        }
    }
    #[inline]
    fn get(self) -> f64 {
        self as f64
    }
}

/// The hop table's recursion on unit moves, stored as `V`: `F[k][v]` (layer-major over the
/// slack `k`), with per entry the best value, the first node after `v` of its walk (`NO_HOP` at
/// d) and the best value of walks whose first node after `v` is another one.
///
/// A move `v -> u` takes `q = 1 + hd(u) - hd(v)` units of slack (an integer in {0, 1, 2}); the
/// recursion is `F[k][v] = max(F[k-1][v], max_{e = (v,u), q_e <= k} w_e + F[k - q_e][u]
/// avoiding v)`, `F[k][d] = 0`. A move of 0 units leads to a node of smaller `hd`, so within a
/// layer the nodes are taken by increasing `hd` and the recursion is well founded.
pub(crate) struct UnitTable<V: Stored> {
    n: usize,
    d: usize,
    max_k: usize,
    /// relevant nodes by increasing `hd`
    order: Vec<u32>,
    /// CSR over relevant tails: moves of node v are `start[v]..start[v + 1]`
    start: Vec<usize>,
    head: Vec<u32>,
    units: Vec<u32>,
    weight: Vec<f64>,
    table: Vec<V>,
    hop: Vec<u32>,
    second: Vec<V>,
}

impl<V: Stored> UnitTable<V> {
    /// The table for the walks from the relevant nodes to `d` that never enter `o`, with `hd`
    /// the least hop counts to d (`usize::MAX` when out of reach) and at most `max_entries`
    /// entries; `None` when no move joins two relevant nodes.
    pub(crate) fn build(
        g: &Graph,
        (o, d): (usize, usize),
        w: &[f64],
        relevant: &[bool],
        hd: &[usize],
        max_entries: usize,
    ) -> Option<UnitTable<V>> {
        let n = g.n_nodes();
        let hops = |v: usize| {
            if hd[v] == usize::MAX {
                f64::INFINITY
            } else {
                hd[v] as f64
            }
        };
        // hd(v) <= 1 + hd(u) along any move
        let TableMoves {
            start,
            head,
            value: units,
            weight,
            order,
        } = table_moves(g, (o, d), w, relevant, hops, |v, s| {
            (1 + hd[s.to]).saturating_sub(hd[v]) as u32
        });
        if head.is_empty() {
            return None;
        }
        let max_k = max_entries / n.max(1);
        // room for the largest table at once: growing never copies it, and the pages are only
        // committed as the layers are computed
        let cap = (max_k + 1) * n;
        let mut t = UnitTable {
            n,
            d,
            max_k,
            order,
            start,
            head,
            units,
            weight,
            table: Vec::with_capacity(cap),
            hop: Vec::with_capacity(cap),
            second: Vec::with_capacity(cap),
        };
        t.table.resize(n, V::up(f64::NEG_INFINITY));
        t.table[d] = V::up(0.0);
        t.hop.resize(n, NO_HOP);
        t.second.resize(n, V::up(f64::NEG_INFINITY));
        t.compute_layer(0, &Until::NEVER);
        Some(t)
    }

    /// The best value at `(k, u)` of walks whose first node after `u` is not `x`.
    #[inline]
    fn value_avoiding(&self, at: usize, x: u32) -> f64 {
        if x != NO_HOP && self.hop[at] == x {
            self.second[at].get()
        } else {
            self.table[at].get()
        }
    }

    /// Computes layer `k` in place, its entries holding layer `k - 1` (or the seed): the best
    /// two values with distinct first nodes, the second among walks whose first node differs
    /// from the best's (2-cycle elimination: a move `v -> u` continues only with walks from `u`
    /// whose first node is not `v`). Gives up (false) once `until` has expired, read every
    /// [`LAYER_CLOCK_NODES`] nodes: the layer is then incomplete, and the caller drops it.
    fn compute_layer(&mut self, k: usize, until: &Until) -> bool {
        let n = self.n;
        let base = k * n;
        for (i, &v) in self.order.iter().enumerate() {
            if i % LAYER_CLOCK_NODES == LAYER_CLOCK_NODES - 1 && until.expired() {
                return false;
            }
            let v = v as usize;
            if v == self.d {
                continue;
            }
            let (mut b1, mut h1, mut b2) = (
                self.table[base + v].get(),
                self.hop[base + v],
                self.second[base + v].get(),
            );
            for i in self.start[v]..self.start[v + 1] {
                let q = self.units[i] as usize;
                if q > k {
                    continue;
                }
                let u = self.head[i];
                let val = self.weight[i] + self.value_avoiding((k - q) * n + u as usize, v as u32);
                keep_best_two((&mut b1, &mut h1, &mut b2), u, val);
            }
            self.table[base + v] = V::up(b1);
            self.hop[base + v] = h1;
            self.second[base + v] = V::up(b2);
        }
        true
    }

    /// Number of computed layers minus one.
    pub(crate) fn height(&self) -> usize {
        self.table.len() / self.n.max(1) - 1
    }

    /// Extends the table to `min(k, max_k)` layers above layer 0, stopping once `until` has
    /// expired (within a layer: the table then keeps its complete layers).
    fn ensure_layers(&mut self, k: usize, until: &Until) {
        let target = k.min(self.max_k);
        if self.height() >= target {
            return;
        }
        let more = (target - self.height()) * self.n;
        self.table.reserve_exact(more);
        self.hop.reserve_exact(more);
        self.second.reserve_exact(more);
        while self.height() < target {
            let k = self.height() + 1;
            let layer = (k - 1) * self.n..k * self.n;
            self.table.extend_from_within(layer.clone());
            self.hop.extend_from_within(layer.clone());
            self.second.extend_from_within(layer);
            if !self.compute_layer(k, until) {
                self.table.truncate(k * self.n);
                self.hop.truncate(k * self.n);
                self.second.truncate(k * self.n);
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! The hop table against brute force on small random graphs.
    use super::*;
    use crate::bounds::tests::{best_path_within, best_walk, random_graph, weights};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn hop_table_lies_between_the_best_elementary_path_and_the_best_walk() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut tighter = 0usize;
        for _ in 0..60 {
            let n = 6;
            let g = random_graph(&mut rng, n);
            let (o, d) = (0, n - 1);
            let w = weights(&g, [0.3, 0.6, 0.9][rng.random_range(0..3)]);
            let relevant = vec![true; n];
            let hd = crate::dijkstra::hops_to(&g, d);
            if hd[o] == usize::MAX {
                continue;
            }
            let mut table = HopTable::new(&g, (o, d), &w, &relevant, &hd);
            table.ensure_until(hd[o] + n, &Until::NEVER);
            // the compact storage bounds the exact one from above, within f32 rounding
            let build32 = UnitTable::<f32>::build(&g, (o, d), &w, &relevant, &hd, 1000);
            if let (Some(mut t32), Some(HopCore::Exact(t64))) = (build32, table.core.as_ref()) {
                t32.ensure_layers(t64.height(), &Until::NEVER);
                for at in 0..t64.table.len() {
                    for x in [NO_HOP, 0, 1, 2] {
                        let (a, b) = (t32.value_avoiding(at, x), t64.value_avoiding(at, x));
                        let close = a == b || (a > b && a <= b + 1e-5 * b.abs().max(1.0));
                        assert!(close, "{a} vs {b}");
                    }
                }
            }
            for v in 1..n {
                for prev in [usize::MAX, 0, 1, 2, 3, 4] {
                    if prev == v {
                        continue;
                    }
                    for h in 0..=n {
                        let Some(b) = table.bound(v, prev, h) else {
                            assert!(h > table.covered(v), "v {v} h {h}");
                            continue;
                        };
                        // the completion of a partial path o .. prev -> v
                        let mut seen = vec![false; n];
                        seen[o] = true;
                        seen[v] = true;
                        if prev != usize::MAX {
                            seen[prev] = true;
                        }
                        let path = best_path_within(&g, &w, v, d, &mut seen, h);
                        assert!(b >= path - 1e-9, "v {v} prev {prev} h {h}: {b} < {path}");
                        let walk = best_walk(&g, &w, v, d, h);
                        assert!(b <= walk + 1e-9, "v {v} prev {prev} h {h}: {b} > {walk}");
                        tighter += usize::from(b < walk - 1e-9);
                        if path > f64::NEG_INFINITY {
                            let f = table.first_at_least(v, prev, 0, path).expect("covered");
                            assert!(f <= h, "v {v} prev {prev} h {h}: first {f}");
                        }
                    }
                }
            }
        }
        // the 2-cycle elimination and the exclusion of o bite on these graphs
        assert!(tighter > 0);
    }

    #[test]
    fn a_raised_hop_table_bounds_the_table_of_the_raised_threshold() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut checked = 0usize;
        for _ in 0..60 {
            let n = 6;
            let g = random_graph(&mut rng, n);
            let (o, d) = (0, n - 1);
            let delta = [0.3, 0.6, 0.9][rng.random_range(0..3)];
            let by = [1e-8, 0.01, 0.1][rng.random_range(0..3)];
            let relevant = vec![true; n];
            let hd = crate::dijkstra::hops_to(&g, d);
            if hd[o] == usize::MAX {
                continue;
            }
            let mut table = HopTable::new(&g, (o, d), &weights(&g, delta), &relevant, &hd);
            table.ensure_until(hd[o] + n, &Until::NEVER);
            let raised = table.raised(by);
            let w = weights(&g, delta + by);
            let mut fresh = HopTable::new(&g, (o, d), &w, &relevant, &hd);
            fresh.ensure_until(hd[o] + n, &Until::NEVER);
            for v in 1..n {
                for prev in [usize::MAX, 0, 1, 2] {
                    if prev == v {
                        continue;
                    }
                    for h in 0..=n {
                        let (Some(a), Some(b)) =
                            (raised.bound(v, prev, h), fresh.bound(v, prev, h))
                        else {
                            continue;
                        };
                        assert!(a >= b - 1e-9, "v {v} prev {prev} h {h}: {a} < {b}");
                        // and looser by at most `by` per message weight beyond hd(v) moves
                        // (weights 1..=2 here)
                        let slack = (2 * h).saturating_sub(hd[v]) as f64;
                        assert!(
                            a <= b + by * slack + 1e-9,
                            "v {v} prev {prev} h {h}: {a} > {b}"
                        );
                        let mut seen = vec![false; n];
                        seen[o] = true;
                        seen[v] = true;
                        if prev != usize::MAX {
                            seen[prev] = true;
                        }
                        let path = best_path_within(&g, &w, v, d, &mut seen, h);
                        assert!(a >= path - 1e-9, "v {v} prev {prev} h {h}: {a} < {path}");
                        if path > f64::NEG_INFINITY {
                            let f = raised
                                .first_at_least(v, prev, 0, path - 1e-9)
                                .expect("covered");
                            assert!(f <= h, "v {v} prev {prev} h {h}: first {f}");
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(checked > 100);
    }

    #[test]
    fn compact_values_round_up_to_the_next_f32() {
        for x in [
            0.1,
            -0.1,
            1.0 / 3.0,
            -2.0 / 3.0,
            1e-50,
            -1e-50,
            0.0,
            5.0,
            -1e300,
            1e300,
        ] {
            let y = <f32 as Stored>::up(x).get();
            assert!(y >= x, "{x} -> {y}");
            // within one f32 ulp (in the f32 range)
            if x.abs() < 1e30 {
                assert!(y - x <= (x.abs() * 1.2e-7).max(1.5e-45), "{x} -> {y}");
            }
        }
        assert_eq!(<f32 as Stored>::up(f64::NEG_INFINITY), f32::NEG_INFINITY);
        assert_eq!(<f32 as Stored>::up(-1e300), f32::MIN);
        assert_eq!(<f32 as Stored>::up(0.25), 0.25);
    }
}
