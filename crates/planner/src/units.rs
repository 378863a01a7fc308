//! Time units: when every move time is a whole number of one of a few units, the time-indexed
//! walk bound can count time exactly ([`crate::bounds::TimeTable`]'s unit configuration).
//!
//! On a layered hex grid a level move lasts `L / v_k` for the hexagon step `L` and a few speeds
//! `v_k`, whose ratios are small fractions (8 : 10 : 15 m/s gives `L/8 = 15 u`, `L/10 = 12 u`,
//! `L/15 = 8 u` for `u = L/120`), and a climb or descent lasts `dz / v_climb` or
//! `dz / v_descent`, again small fractions of one another (10 s and 15 s: `u' = 5 s`). The two
//! groups are incommensurable (`L` carries a `sqrt 3`), so a walk's time is `a u + b u'` for
//! whole `a, b >= 0`, and a table indexed by `(a, b)` counts it without rounding.
//!
//! [`time_units`] finds such units: it takes the distinct times in increasing order and puts
//! each in the first group one of whose units, divided by a whole `q <=` [`MAX_SPLIT`], it is
//! a whole multiple of (within [`WHOLE_TOL`] units), else in a new group; more than
//! [`MAX_UNITS`] groups, or a count above [`MAX_COUNT`], and there are no units.
//! [`tau_counts`] writes each node's least time to the destination as whole counts of the
//! units, along the tight moves of the Dijkstra tree.

use crate::graph::Graph;

/// Most units (groups of commensurable move times).
pub(crate) const MAX_UNITS: usize = 3;
/// Largest whole divisor of a group's unit tried when a time joins the group.
const MAX_SPLIT: u64 = 24;
/// Most distinct move times.
const MAX_DISTINCT: usize = 64;
/// Most units in one move time.
const MAX_COUNT: f64 = 100_000.0;
/// A time `t` is a whole multiple `n` of a unit `u` when `|t / u - n| <=` this.
const WHOLE_TOL: f64 = 1e-7;

/// The units (seconds) and each move time as `(unit index, count)`.
pub(crate) type Units = (Vec<f64>, Vec<(usize, u64)>);

/// The units of a set of move times and each time as `(unit index, count)` with
/// `time = count * unit` (within [`WHOLE_TOL`] units), or `None` when more than [`MAX_UNITS`]
/// groups are needed, a time is not positive and finite, a count exceeds [`MAX_COUNT`], or
/// there are more than [`MAX_DISTINCT`] distinct times.
pub(crate) fn time_units(times: &[f64]) -> Option<Units> {
    // the distinct times (few on a layered grid: a linear scan, no sort of all the moves)
    let mut distinct: Vec<f64> = Vec::new();
    for &t in times {
        if !(t.is_finite() && t > 0.0) {
            return None;
        }
        if !distinct.contains(&t) {
            if distinct.len() == MAX_DISTINCT {
                return None;
            }
            distinct.push(t);
        }
    }
    distinct.sort_by(f64::total_cmp);
    let whole = |t: f64, u: f64| {
        let x = t / u;
        (x <= MAX_COUNT && (x - x.round()).abs() <= WHOLE_TOL).then(|| x.round() as u64)
    };
    // per group: its unit and the largest count of its times
    let mut groups: Vec<(f64, u64)> = Vec::new();
    'times: for &t in &distinct {
        for (unit, most) in groups.iter_mut() {
            for q in 1..=MAX_SPLIT {
                let u = *unit / q as f64;
                if let Some(n) = whole(t, u) {
                    if (*most * q) as f64 > MAX_COUNT {
                        break;
                    }
                    *unit = u;
                    *most = (*most * q).max(n);
                    continue 'times;
                }
            }
        }
        if groups.len() == MAX_UNITS {
            return None;
        }
        groups.push((t, 1));
    }
    let units: Vec<f64> = groups.iter().map(|g| g.0).collect();
    let of_distinct = distinct
        .iter()
        .map(|&t| {
            units
                .iter()
                .enumerate()
                .find_map(|(i, &u)| whole(t, u).map(|n| (i, n)))
        })
        .collect::<Option<Vec<_>>>()?;
    let of = times
        .iter()
        .map(|t| {
            let i = distinct
                .iter()
                .position(|x| x == t)
                .expect("a distinct time");
            of_distinct[i]
        })
        .collect();
    Some((units, of))
}

/// Each node's least time to d, `tau`, as whole counts of the units (`N(v)` with
/// `tau(v) = sum_j N_j(v) unit_j`), following for each node a tight move `v -> u`
/// (`t_e + tau(u) = tau(v)` within `1e-9` relative) from the nodes nearest d outwards; `of[e]`
/// is move `e`'s `(unit, count)`. Nodes out of reach get zeros. `None` when some node in reach
/// has no tight move (a `tau` that is not from these moves).
pub(crate) fn tau_counts(
    g: &Graph,
    tau: &[f64],
    of: &[(usize, u64)],
) -> Option<Vec<[i64; MAX_UNITS]>> {
    let n = g.n_nodes();
    let mut order: Vec<usize> = (0..n).filter(|&v| tau[v].is_finite()).collect();
    order.sort_by(|&a, &b| tau[a].total_cmp(&tau[b]).then(a.cmp(&b)));
    let mut counts = vec![[0i64; MAX_UNITS]; n];
    for &v in &order {
        if tau[v] == 0.0 {
            continue;
        }
        let tol = 1e-9 * tau[v].max(1.0);
        let tight = g
            .successors(v)
            .filter(|s| tau[s.to] < tau[v])
            .map(|s| (s, (s.cost_s + tau[s.to] - tau[v]).abs()))
            .filter(|&(_, gap)| gap <= tol)
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.id.cmp(&b.0.id)))?;
        let s = tight.0;
        let mut c = counts[s.to];
        let (j, k) = of[s.id];
        c[j] += k as i64;
        counts[v] = c;
    }
    Some(counts)
}

/// Greatest common divisor.
pub(crate) fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Move;

    #[test]
    fn hex_speeds_and_climbs_share_two_units() {
        let l = 5.0 * 3f64.sqrt();
        let times = [
            l / 8.0,
            l / 10.0,
            l / 15.0,
            10.0,
            15.0,
            30.0 / 3.0,
            30.0 / 2.0,
        ];
        let (units, of) = time_units(&times).unwrap();
        assert_eq!(units.len(), 2);
        assert!((units[0] - l / 120.0).abs() < 1e-12, "{units:?}");
        assert!((units[1] - 5.0).abs() < 1e-12, "{units:?}");
        let counts: Vec<(usize, u64)> = of;
        assert_eq!(
            counts,
            vec![(0, 15), (0, 12), (0, 8), (1, 2), (1, 3), (1, 2), (1, 3)]
        );
        for (t, (j, n)) in times.iter().zip(&counts) {
            assert!((units[*j] * *n as f64 - t).abs() < 1e-12);
        }
    }

    #[test]
    fn unrelated_times_have_no_units() {
        // four incommensurable groups
        let times = [1.0, 2f64.sqrt(), 3f64.sqrt(), 5f64.sqrt()];
        assert!(time_units(&times).is_none());
        assert!(time_units(&[1.0, 0.0]).is_none());
        // a ratio beyond MAX_SPLIT in one step: a group of its own
        let (units, _) = time_units(&[1.0, 1.0 + 1.0 / 29.0]).unwrap();
        assert_eq!(units.len(), 2);
    }

    #[test]
    fn least_times_are_whole_counts_along_tight_moves() {
        // 0 -> 1 -> 2 (d) with times 1.5 and 10, and a slow 0 -> 2 of 12
        let g = Graph::from_moves(
            3,
            &[
                Move::flat(0, 1, 1.5, 1.0),
                Move::flat(1, 2, 10.0, 1.0),
                Move::flat(0, 2, 12.0, 1.0),
            ],
        )
        .unwrap();
        let times: Vec<f64> = (0..g.n_moves()).map(|e| g.move_cost(e)).collect();
        let (units, of) = time_units(&times).unwrap();
        let tau = crate::dijkstra::distances_to(&g, &[2], |e| g.move_cost(e));
        let counts = tau_counts(&g, &tau, &of).unwrap();
        for v in 0..3 {
            let t: f64 = (0..MAX_UNITS.min(units.len()))
                .map(|j| counts[v][j] as f64 * units[j])
                .sum();
            assert!((t - tau[v]).abs() < 1e-12, "node {v}");
        }
        assert_eq!(gcd(12, 18), 6);
    }
}
