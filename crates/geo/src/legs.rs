//! Fewer legs, same guarantee: straight legs that stay inside the path's Area Units.
//!
//! A planned path is a list of AU centres. Flown point by point, a copter slows down at every one
//! of them; [`merge_legs`] replaces a run of consecutive points by one straight leg as long as
//! that leg stays inside the union of the path's AUs (so that the per-AU loss estimate still
//! describes every place the vehicle flies over), at one altitude and one speed.
//!
//! The inside test is exact, not sampled: the leg is clipped against every AU polygon (convex,
//! Cyrus-Beck parametric clipping: Cyrus and Beck, "Generalized two- and three-dimensional
//! clipping", Computers & Graphics 3(1), 1978), and the pieces must cover the whole leg. The same
//! clipping gives the time spent in each AU along each leg, from which [`LegReport`] computes the
//! delivery ratio of the flown legs exactly: `sum_k t_k (1 - P_k) / sum_k t_k` over the pieces `k`
//! of every leg, `t_k` the time in the piece (its length over the leg's speed) and `P_k` the loss
//! of its AU. On an unmerged path of equal-length moves this is the planner's mean of
//! `1 - P_ij = 1 - (P_i + P_j) / 2` (paper eq. 16 with equal message counts), since each move spends
//! half its time in each of its two AUs.
//!
//! The AU geometry is an input (a polygon per AU), so that this module holds no copy of the grid.
//! [`flat_top_hexagon_m`] is a small convenience for callers and tests, documented as such.

use thiserror::Error;

/// Two points closer than this (metres) are the same place.
pub const SAME_POINT_M: f64 = 1e-9;
/// Relative tolerance of the coverage test: gaps between clipped pieces shorter than this
/// fraction of the leg are rounding (pieces of adjacent AUs meet at a shared edge).
pub const COVER_TOLERANCE: f64 = 1e-9;

/// One point of a flight path in the local plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightPoint {
    /// East, metres from the area's south-west corner.
    pub x_m: f64,
    /// North, metres from the area's south-west corner.
    pub y_m: f64,
    /// Altitude above ground (flat ground at the origin's altitude), metres.
    pub z_m: f64,
    /// Speed of the move that reaches this point, m/s (horizontal speed for a horizontal move,
    /// climb or descent rate for a vertical one); the first point's is not used for time.
    pub speed_m_per_s: f64,
}

impl FlightPoint {
    /// A point at `z_m` reached at `speed_m_per_s`.
    pub fn new(x_m: f64, y_m: f64, z_m: f64, speed_m_per_s: f64) -> Self {
        FlightPoint {
            x_m,
            y_m,
            z_m,
            speed_m_per_s,
        }
    }

    fn xy(&self) -> (f64, f64) {
        (self.x_m, self.y_m)
    }
}

/// One Area Unit of the path: its polygon (convex, vertices in either orientation) and its loss.
#[derive(Debug, Clone, PartialEq)]
pub struct PathAu {
    /// Vertices in local metres (at least 3; the ring need not be closed).
    pub polygon_m: Vec<(f64, f64)>,
    /// Loss probability P_i of a position message sent from this AU, in [0, 1].
    pub p_loss: f64,
}

/// The six vertices of the flat-topped hexagon of circumradius `a_m` centred at `(x_m, y_m)`,
/// counter-clockwise from the east vertex: `(x + a, y)`, `(x + a/2, y + a sqrt(3)/2)`, ...
///
/// A convenience for building [`PathAu`] polygons; the grid itself (axial coordinates, ids) lives
/// in the root package. The same vertex rule as the coverage map's hexagons.
pub fn flat_top_hexagon_m(x_m: f64, y_m: f64, a_m: f64) -> Vec<(f64, f64)> {
    trackplan_hex::HexLayout::new(a_m)
        .vertices(trackplan_hex::PointM::new(x_m, y_m))
        .iter()
        .map(|v| (v.x_m, v.y_m))
        .collect()
}

/// Errors in the input of [`merge_legs`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LegError {
    /// No points.
    #[error("points: the path is empty")]
    EmptyPath,
    /// `au_of_point` does not have one entry per point.
    #[error("au_of_point: {got} entries for {want} points")]
    AuCount {
        /// Entries given.
        got: usize,
        /// Points given.
        want: usize,
    },
    /// An AU index out of range.
    #[error("au_of_point[{index}]: AU {au} is out of range (0..{len})")]
    AuIndex {
        /// Index in `au_of_point`.
        index: usize,
        /// The AU index given.
        au: usize,
        /// Number of AUs.
        len: usize,
    },
    /// A coordinate, altitude or speed that is not finite, or a negative altitude, or a speed
    /// <= 0 on a point after the first.
    #[error("points[{index}].{field}: {value} ({reason})")]
    BadPoint {
        /// Index in `points`.
        index: usize,
        /// `x_m`, `y_m`, `z_m` or `speed_m_per_s`.
        field: &'static str,
        /// The value.
        value: f64,
        /// The allowed range.
        reason: &'static str,
    },
    /// A polygon with fewer than 3 vertices, or a vertex not finite, or a loss outside [0, 1].
    #[error("aus[{index}]: {reason}")]
    BadAu {
        /// Index in `aus`.
        index: usize,
        /// What is wrong.
        reason: String,
    },
}

/// The merged path and what the merge changed.
#[derive(Debug, Clone, PartialEq)]
pub struct MergedPath {
    /// The kept points (the first and the last are always kept), each with the altitude and the
    /// speed of the leg that reaches it.
    pub points: Vec<FlightPoint>,
    /// For each kept point, its index in the input path.
    pub kept: Vec<usize>,
    /// Figures of the flown legs beside those of the planned path.
    pub report: LegReport,
}

/// Figures of a path flown along straight legs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathFigures {
    /// Number of waypoints (points of the polyline).
    pub waypoints: usize,
    /// Number of legs (`waypoints - 1`, 0 for one point).
    pub legs: usize,
    /// Longest leg, metres (3-D length); 0 without legs.
    pub longest_leg_m: f64,
    /// Shortest leg, metres (3-D length); 0 without legs.
    pub shortest_leg_m: f64,
    /// Flown length, metres (sum of the 3-D leg lengths).
    pub length_m: f64,
    /// Flight time, seconds: each leg's length over the speed of its end point.
    pub time_s: f64,
    /// Time-weighted mean of `1 - P` over the AUs flown through (see the module docs); 1 when
    /// no time is spent.
    pub delivery_ratio: f64,
}

/// The planned path's figures and the flown (merged) legs' figures, computed the same way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegReport {
    /// The planned path, point by point.
    pub planned: PathFigures,
    /// The merged legs.
    pub flown: PathFigures,
}

fn check_input(
    points: &[FlightPoint],
    au_of_point: &[usize],
    aus: &[PathAu],
) -> Result<(), LegError> {
    if points.is_empty() {
        return Err(LegError::EmptyPath);
    }
    if au_of_point.len() != points.len() {
        return Err(LegError::AuCount {
            got: au_of_point.len(),
            want: points.len(),
        });
    }
    for (index, &au) in au_of_point.iter().enumerate() {
        if au >= aus.len() {
            return Err(LegError::AuIndex {
                index,
                au,
                len: aus.len(),
            });
        }
    }
    for (index, p) in points.iter().enumerate() {
        let bad = |field, value, reason| LegError::BadPoint {
            index,
            field,
            value,
            reason,
        };
        for (field, v) in [("x_m", p.x_m), ("y_m", p.y_m)] {
            if !v.is_finite() {
                return Err(bad(field, v, "must be finite"));
            }
        }
        if !(p.z_m.is_finite() && p.z_m >= 0.0) {
            return Err(bad("z_m", p.z_m, "must be finite and >= 0"));
        }
        if index > 0 && !(p.speed_m_per_s.is_finite() && p.speed_m_per_s > 0.0) {
            return Err(bad(
                "speed_m_per_s",
                p.speed_m_per_s,
                "must be finite and > 0",
            ));
        }
    }
    for (index, au) in aus.iter().enumerate() {
        let bad = |reason: String| LegError::BadAu { index, reason };
        if au.polygon_m.len() < 3 {
            return Err(bad(format!(
                "{} vertices, at least 3 needed",
                au.polygon_m.len()
            )));
        }
        if au
            .polygon_m
            .iter()
            .any(|v| !(v.0.is_finite() && v.1.is_finite()))
        {
            return Err(bad("a vertex is not finite".into()));
        }
        if !(0.0..=1.0).contains(&au.p_loss) {
            return Err(bad(format!("p_loss {} is outside [0, 1]", au.p_loss)));
        }
    }
    Ok(())
}

/// The parameter interval `[t0, t1]` of the segment `a + t (b - a)`, `t` in [0, 1], inside the
/// convex polygon `poly` (Cyrus-Beck), or `None` when the segment misses it. Boundary points count
/// as inside.
fn clip_convex(a: (f64, f64), b: (f64, f64), poly: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = poly.len();
    // Orientation: sign of the signed area.
    let area2: f64 = (0..n)
        .map(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % n]);
            p.0 * q.1 - q.0 * p.1
        })
        .sum();
    let s = if area2 >= 0.0 { 1.0 } else { -1.0 };
    let d = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        let e = (q.0 - p.0, q.1 - p.1);
        // Inside when cross(e, x - p) * s >= 0; along the segment: num + t den >= 0.
        let num = s * (e.0 * (a.1 - p.1) - e.1 * (a.0 - p.0));
        let den = s * (e.0 * d.1 - e.1 * d.0);
        // Scale-aware tolerances: a point on the edge line, a segment parallel to the edge.
        let (el, dl) = (e.0.hypot(e.1), d.0.hypot(d.1));
        let tol = 1e-12 * el * (1.0 + (a.0 - p.0).hypot(a.1 - p.1) + dl);
        if den.abs() <= 1e-12 * el * dl {
            if num < -tol {
                return None;
            }
        } else {
            let t = -num / den;
            if den > 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
        if t0 > t1 + COVER_TOLERANCE {
            return None;
        }
    }
    Some((t0, t1.max(t0)))
}

/// The pieces of the segment `a -> b` by AU: `(t0, t1, au)` with the `[t0, t1]` a partition of
/// the covered part of [0, 1] in order; where AUs overlap (a shared edge), the piece goes to the
/// first candidate in `candidates` order. Returns `None` when a gap longer than
/// [`COVER_TOLERANCE`] is left uncovered.
fn pieces(
    a: (f64, f64),
    b: (f64, f64),
    candidates: &[usize],
    aus: &[PathAu],
) -> Option<Vec<(f64, f64, usize)>> {
    let bbox = (a.0.min(b.0), a.1.min(b.1), a.0.max(b.0), a.1.max(b.1));
    let mut intervals: Vec<(f64, f64, usize)> = Vec::new();
    for &k in candidates {
        let poly = &aus[k].polygon_m;
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for v in poly {
            x0 = x0.min(v.0);
            y0 = y0.min(v.1);
            x1 = x1.max(v.0);
            y1 = y1.max(v.1);
        }
        let m = 1e-9 * (1.0 + x1 - x0 + y1 - y0);
        if x1 + m < bbox.0 || x0 - m > bbox.2 || y1 + m < bbox.1 || y0 - m > bbox.3 {
            continue;
        }
        if let Some((t0, t1)) = clip_convex(a, b, poly) {
            intervals.push((t0, t1, k));
        }
    }
    // Breakpoints, then each elementary sub-interval goes to the first interval holding its middle.
    let mut cuts: Vec<f64> = vec![0.0, 1.0];
    for &(t0, t1, _) in &intervals {
        cuts.push(t0.clamp(0.0, 1.0));
        cuts.push(t1.clamp(0.0, 1.0));
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut out: Vec<(f64, f64, usize)> = Vec::new();
    for w in cuts.windows(2) {
        let (u0, u1) = (w[0], w[1]);
        if u1 - u0 <= 0.0 {
            continue;
        }
        let mid = 0.5 * (u0 + u1);
        match intervals.iter().find(|iv| iv.0 <= mid && mid <= iv.1) {
            Some(&(_, _, k)) => match out.last_mut() {
                Some(last) if last.2 == k && last.1 == u0 => last.1 = u1,
                _ => out.push((u0, u1, k)),
            },
            None => {
                if u1 - u0 > COVER_TOLERANCE {
                    return None;
                }
                // A rounding sliver: give it to the previous piece (or the next one).
                if let Some(last) = out.last_mut() {
                    last.1 = u1;
                }
            }
        }
    }
    if out.is_empty() {
        return None;
    }
    out[0].0 = 0.0;
    if let Some(last) = out.last_mut() {
        last.1 = 1.0;
    }
    Some(out)
}

/// Whether the segment `a -> b` lies inside the union of the AUs `candidates` (exact up to the
/// relative rounding tolerance [`COVER_TOLERANCE`]).
pub fn segment_inside(a: (f64, f64), b: (f64, f64), aus: &[PathAu]) -> bool {
    let all: Vec<usize> = (0..aus.len()).collect();
    if (a.0 - b.0).hypot(a.1 - b.1) < SAME_POINT_M {
        return aus
            .iter()
            .any(|au| clip_convex(a, a, &au.polygon_m).is_some());
    }
    pieces(a, b, &all, aus).is_some()
}

/// Time and success accumulated over one leg `from -> to` (`to`'s speed, 3-D length).
///
/// A vertical leg (one place, two altitudes) spends half its time at each end's AU, so its loss
/// is the mean of the two (as the planner's vertical moves).
fn leg_figures(
    (from, from_au): (&FlightPoint, usize),
    (to, to_au): (&FlightPoint, usize),
    candidates: &[usize],
    aus: &[PathAu],
) -> (f64, f64, f64) {
    let horiz = (to.x_m - from.x_m).hypot(to.y_m - from.y_m);
    let length = horiz.hypot(to.z_m - from.z_m);
    let time = length / to.speed_m_per_s;
    let success = if horiz < SAME_POINT_M {
        time * (1.0 - (aus[from_au].p_loss + aus[to_au].p_loss) / 2.0)
    } else {
        match pieces(from.xy(), to.xy(), candidates, aus) {
            Some(ps) => ps
                .iter()
                .map(|&(t0, t1, k)| (t1 - t0) * time * (1.0 - aus[k].p_loss))
                .sum(),
            // A leg that leaves the AUs (only possible on the caller's own path): the uncovered
            // part counts as lost, so the ratio never flatters.
            None => {
                let mut covered: Vec<(f64, f64, usize)> = Vec::new();
                for &k in candidates {
                    if let Some((t0, t1)) = clip_convex(from.xy(), to.xy(), &aus[k].polygon_m) {
                        if !covered.iter().any(|c| c.0 < t1 && t0 < c.1) {
                            covered.push((t0, t1, k));
                        }
                    }
                }
                covered
                    .iter()
                    .map(|&(t0, t1, k)| (t1 - t0) * time * (1.0 - aus[k].p_loss))
                    .sum()
            }
        }
    };
    (length, time, success)
}

/// The AUs of the points at altitude `z_m` (sorted, distinct): the candidates of a level leg at
/// that altitude, so that a leg is evaluated on the map of the layer it flies (the same AU at
/// another altitude is another entry, with another loss).
fn candidates_at(points: &[FlightPoint], au_of_point: &[usize], z_m: f64) -> Vec<usize> {
    let mut c: Vec<usize> = points
        .iter()
        .zip(au_of_point)
        .filter(|(p, _)| p.z_m == z_m)
        .map(|(_, &k)| k)
        .collect();
    c.sort_unstable();
    c.dedup();
    c
}

fn figures(
    points: &[FlightPoint],
    au_at: &[usize],
    all_points: (&[FlightPoint], &[usize]),
    aus: &[PathAu],
) -> PathFigures {
    let mut f = PathFigures {
        waypoints: points.len(),
        legs: points.len().saturating_sub(1),
        longest_leg_m: 0.0,
        shortest_leg_m: if points.len() > 1 { f64::INFINITY } else { 0.0 },
        length_m: 0.0,
        time_s: 0.0,
        delivery_ratio: 1.0,
    };
    let mut success_s = 0.0;
    for i in 1..points.len() {
        let candidates = candidates_at(all_points.0, all_points.1, points[i].z_m);
        let (len, t, s) = leg_figures(
            (&points[i - 1], au_at[i - 1]),
            (&points[i], au_at[i]),
            &candidates,
            aus,
        );
        f.longest_leg_m = f.longest_leg_m.max(len);
        f.shortest_leg_m = f.shortest_leg_m.min(len);
        f.length_m += len;
        f.time_s += t;
        success_s += s;
    }
    if f.time_s > 0.0 {
        f.delivery_ratio = success_s / f.time_s;
    }
    f
}

/// Merges consecutive path points into straight legs that stay inside the path's AUs.
///
/// `points` are the path in flight order (AU centres, `O` first), `au_of_point[i]` the index in
/// `aus` of the AU of `points[i]` (several points may share an AU: a vertical move), and `aus` the
/// AUs of the planned path with their loss. From each kept point `a`, the leg is extended to
/// `points[j]` for `j = a + 2, a + 3, ...` while every point from `a` to `j` has the same altitude,
/// every point after `a` up to `j` has the same speed, and the straight segment `a -> j` lies inside
/// the AUs the path visits from `a` to `j` (exact clipping, see the module docs), and while the
/// merged path's delivery ratio (time in each AU weighted by its loss) stays at least the planned
/// path's; the first `j` that fails ends the leg at `j - 1`. A merged leg is never longer than the
/// moves it replaces, so the mission flies no longer and delivers no less than the plan. Consecutive repeats (same place and altitude) are dropped. The first and last
/// points are always kept, so `O` and `D` stay the ends.
///
/// # Errors
/// [`LegError`] naming the field: an empty path, a count or index mismatch, a non-finite or
/// negative altitude, a speed <= 0 after the first point, a polygon with fewer than 3 vertices or
/// a loss outside [0, 1].
pub fn merge_legs(
    points: &[FlightPoint],
    au_of_point: &[usize],
    aus: &[PathAu],
) -> Result<MergedPath, LegError> {
    merge_legs_where(points, au_of_point, aus, &|_, _| true)
}

/// [`merge_legs`] where a leg from `points[a]` to `points[j]` must also satisfy
/// `may_span(a, j)`: over an elevation model, that the ground at the points it replaces lies
/// within a tolerance of the straight line between the ends' ground, so that the straight leg
/// above the datum keeps the planned height above the ground there.
///
/// # Errors
/// As [`merge_legs`].
pub fn merge_legs_where(
    points: &[FlightPoint],
    au_of_point: &[usize],
    aus: &[PathAu],
    may_span: &dyn Fn(usize, usize) -> bool,
) -> Result<MergedPath, LegError> {
    check_input(points, au_of_point, aus)?;
    // Drop consecutive repeats.
    let mut idx: Vec<usize> = Vec::with_capacity(points.len());
    for i in 0..points.len() {
        match idx.last() {
            Some(&k)
                if (points[k].x_m - points[i].x_m).hypot(points[k].y_m - points[i].y_m)
                    < SAME_POINT_M
                    && points[k].z_m == points[i].z_m => {}
            _ => idx.push(i),
        }
    }
    // The last input point is the last kept one or a repeat of it: it stands for D.
    if let Some(last) = idx.last_mut() {
        *last = points.len() - 1;
    }
    // Time and success time of every original move, as prefix sums over `idx`.
    let mut pre_t = vec![0.0; idx.len()];
    let mut pre_s = vec![0.0; idx.len()];
    for k in 1..idx.len() {
        let (_, t, s) = leg_figures(
            (&points[idx[k - 1]], au_of_point[idx[k - 1]]),
            (&points[idx[k]], au_of_point[idx[k]]),
            &candidates_at(points, au_of_point, points[idx[k]].z_m),
            aus,
        );
        pre_t[k] = pre_t[k - 1] + t;
        pre_s[k] = pre_s[k - 1] + s;
    }
    let planned_ratio = if pre_t[idx.len() - 1] > 0.0 {
        pre_s[idx.len() - 1] / pre_t[idx.len() - 1]
    } else {
        1.0
    };
    // Totals of the path as merged so far.
    let (mut total_t, mut total_s) = (pre_t[idx.len() - 1], pre_s[idx.len() - 1]);
    let mut kept = vec![idx[0]];
    let mut a = 0usize; // position in idx of the current anchor
    while a + 1 < idx.len() {
        let pa = &points[idx[a]];
        let mut end = a + 1;
        let mut end_leg = (pre_t[a + 1] - pre_t[a], pre_s[a + 1] - pre_s[a]);
        let first = &points[idx[a + 1]];
        if first.z_m == pa.z_m {
            let mut j = a + 2;
            while j < idx.len() {
                let pj = &points[idx[j]];
                if pj.z_m != pa.z_m
                    || pj.speed_m_per_s != first.speed_m_per_s
                    || !may_span(idx[a], idx[j])
                {
                    break;
                }
                let (p, q) = (pa.xy(), pj.xy());
                // The leg may only cross the AUs that the path visits between its two ends.
                let mut sub: Vec<usize> = idx[a..=j].iter().map(|&i| au_of_point[i]).collect();
                sub.sort_unstable();
                sub.dedup();
                if (p.0 - q.0).hypot(p.1 - q.1) < SAME_POINT_M || pieces(p, q, &sub, aus).is_none()
                {
                    break;
                }
                // And the merged path must deliver at least what the planned one does.
                let (_, t_leg, s_leg) = leg_figures(
                    (pa, au_of_point[idx[a]]),
                    (pj, au_of_point[idx[j]]),
                    &sub,
                    aus,
                );
                let (t_sub, s_sub) = (pre_t[j] - pre_t[a], pre_s[j] - pre_s[a]);
                let t_after = total_t - t_sub + t_leg;
                let s_after = total_s - s_sub + s_leg;
                if t_after > 0.0 && s_after / t_after < planned_ratio - 1e-12 {
                    break;
                }
                end = j;
                end_leg = (t_leg, s_leg);
                j += 1;
            }
        }
        total_t += end_leg.0 - (pre_t[end] - pre_t[a]);
        total_s += end_leg.1 - (pre_s[end] - pre_s[a]);
        kept.push(idx[end]);
        a = end;
    }
    let merged: Vec<FlightPoint> = kept.iter().map(|&i| points[i]).collect();
    let au_kept: Vec<usize> = kept.iter().map(|&i| au_of_point[i]).collect();
    let report = LegReport {
        planned: figures(points, au_of_point, (points, au_of_point), aus),
        flown: figures(&merged, &au_kept, (points, au_of_point), aus),
    };
    Ok(MergedPath {
        points: merged,
        kept,
        report,
    })
}

/// The acceptance radius for waypoints on a grid of AUs of circumradius `au_radius_m`:
/// `a / 2`.
///
/// Rule: the vehicle switches to the next leg once within this distance of a waypoint (an AU
/// centre), and `a / 2` is below the hexagon's inradius `a sqrt(3) / 2`, so the switch happens
/// inside the waypoint's own AU, at least `0.37 a` from its edges. From there the vehicle heads
/// for the next waypoint: a line that starts at most `a / 2` beside the planned leg and meets it at
/// the next waypoint. The loss estimate is for the planned legs; that offset is not checked.
/// ArduCopter ignores the per-waypoint value and uses its `WPNAV_RADIUS` parameter; PX4
/// multicopters use it.
pub fn acceptance_radius_m(au_radius_m: f64) -> f64 {
    au_radius_m / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: f64 = 10.0;

    /// Flat-topped hexagon centre of axial (q, r): x = 1.5 a q, y = sqrt(3) a (r + q/2).
    fn centre(q: i32, r: i32) -> (f64, f64) {
        (
            1.5 * A * f64::from(q),
            3f64.sqrt() * A * (f64::from(r) + f64::from(q) / 2.0),
        )
    }

    fn path(axial: &[(i32, i32)], p: &[f64]) -> (Vec<FlightPoint>, Vec<usize>, Vec<PathAu>) {
        let pts = axial
            .iter()
            .map(|&(q, r)| {
                let (x, y) = centre(q, r);
                FlightPoint::new(x, y, 30.0, 10.0)
            })
            .collect();
        let aus = axial
            .iter()
            .zip(p)
            .map(|(&(q, r), &p_loss)| {
                let (x, y) = centre(q, r);
                PathAu {
                    polygon_m: flat_top_hexagon_m(x, y, A),
                    p_loss,
                }
            })
            .collect();
        (pts, (0..axial.len()).collect(), aus)
    }

    #[test]
    fn clipping_is_exact_on_a_square() {
        let sq = vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        let (t0, t1) = clip_convex((-1.0, 0.5), (3.0, 0.5), &sq).unwrap();
        assert!((t0 - 0.25).abs() < 1e-12 && (t1 - 0.5).abs() < 1e-12);
        // Clockwise ring gives the same.
        let mut cw = sq.clone();
        cw.reverse();
        assert_eq!(clip_convex((-1.0, 0.5), (3.0, 0.5), &cw), Some((t0, t1)));
        assert!(clip_convex((-1.0, 2.0), (3.0, 2.0), &sq).is_none());
        // Along an edge: inside (boundary counts).
        assert!(clip_convex((0.0, 0.0), (1.0, 0.0), &sq).is_some());
    }

    #[test]
    fn staircase_becomes_one_leg_and_a_corner_cut_is_refused() {
        // A zig-zag NE, SE, NE, SE... along the x axis: all centres within one row band; the
        // straight line between the ends stays inside the union.
        let axial: Vec<(i32, i32)> = (0..9).map(|q| (q, -(q / 2))).collect();
        let (pts, au, aus) = path(&axial, &[0.1; 9]);
        let m = merge_legs(&pts, &au, &aus).unwrap();
        assert_eq!(m.kept, vec![0, 8], "{:?}", m.kept);
        assert_eq!(m.report.flown.waypoints, 2);
        // An L-shape (east run then north run): the diagonal leaves the AUs.
        let axial = [
            (0, 0),
            (1, 0),
            (2, -1),
            (3, -1),
            (4, -2),
            (4, -1),
            (4, 0),
            (4, 1),
        ];
        let (pts, au, aus) = path(&axial, &[0.2; 8]);
        let m = merge_legs(&pts, &au, &aus).unwrap();
        assert_eq!(*m.kept.first().unwrap(), 0);
        assert_eq!(*m.kept.last().unwrap(), 7);
        assert!(m.kept.contains(&4), "the corner is kept: {:?}", m.kept);
        for w in m.points.windows(2) {
            assert!(segment_inside(w[0].xy(), w[1].xy(), &aus));
        }
        assert!(!segment_inside(pts[0].xy(), pts[7].xy(), &aus));
    }

    #[test]
    fn a_detour_that_buys_delivery_is_not_cut_short() {
        // Up column 0 and back down column 1 (a U), then east: the straight line from the start to
        // the bottom of column 1 stays inside the path's AUs, but it would skip the lossless
        // detour the planner flew to meet delta.
        let mut axial: Vec<(i32, i32)> = (0..6).map(|r| (0, r)).collect();
        axial.extend((0..6).rev().map(|r| (1, r - 1)));
        axial.extend([(2, -2), (3, -2), (4, -3)]);
        let mut p = vec![0.0; axial.len()];
        let n = p.len();
        p[n - 3..].copy_from_slice(&[1.0, 1.0, 1.0]);
        let (pts, au, aus) = path(&axial, &p);
        let m = merge_legs(&pts, &au, &aus).unwrap();
        assert!(
            m.report.flown.delivery_ratio >= m.report.planned.delivery_ratio - 1e-12,
            "{:?}",
            m.report
        );
        assert!(m.report.flown.time_s <= m.report.planned.time_s + 1e-9);
        // The top of the U is kept.
        assert!(m.kept.contains(&5) || m.kept.contains(&6), "{:?}", m.kept);
    }

    #[test]
    fn delivery_of_an_unmerged_path_is_the_planner_mean() {
        // A straight run east-north-east (one direction): each move spends half its time in each AU.
        let axial = [(0, 0), (1, 0), (2, 0), (3, 0)];
        let p = [0.0, 0.4, 0.2, 0.6];
        let (pts, au, aus) = path(&axial, &p);
        let m = merge_legs(&pts, &au, &aus).unwrap();
        let want: f64 = (0..3).map(|i| 1.0 - (p[i] + p[i + 1]) / 2.0).sum::<f64>() / 3.0;
        assert!((m.report.planned.delivery_ratio - want).abs() < 1e-12);
        // Merged into one leg along the same line: the same time in each AU, the same ratio.
        assert_eq!(m.kept, vec![0, 3]);
        assert!((m.report.flown.delivery_ratio - want).abs() < 1e-12);
        let len = 3.0 * 3f64.sqrt() * A;
        assert!((m.report.flown.length_m - len).abs() < 1e-9);
        assert!((m.report.flown.time_s - len / 10.0).abs() < 1e-9);
        assert!((m.report.flown.longest_leg_m - len).abs() < 1e-9);
    }

    #[test]
    fn altitude_and_speed_changes_end_a_leg() {
        let axial = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)];
        let (mut pts, au, aus) = path(&axial, &[0.0; 5]);
        pts[3].speed_m_per_s = 5.0;
        pts[4].speed_m_per_s = 5.0;
        let m = merge_legs(&pts, &au, &aus).unwrap();
        assert_eq!(m.kept, vec![0, 2, 4]);
        // Time: 2 legs at 10 m/s, 2 at 5 m/s.
        let s = 3f64.sqrt() * A;
        assert!((m.report.flown.time_s - (2.0 * s / 10.0 + 2.0 * s / 5.0)).abs() < 1e-9);
        assert_eq!(m.report.flown.time_s, m.report.planned.time_s);
        let (mut pts, au, aus) = path(&axial, &[0.0; 5]);
        pts[2].z_m = 60.0;
        let m = merge_legs(&pts, &au, &aus).unwrap();
        assert_eq!(m.kept, vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn vertical_moves_count_in_their_au() {
        let (x, y) = centre(0, 0);
        let pts = [
            FlightPoint::new(x, y, 0.0, 0.0),
            FlightPoint::new(x, y, 40.0, 2.0),
            FlightPoint::new(x, y, 0.0, 4.0),
        ];
        let aus = [PathAu {
            polygon_m: flat_top_hexagon_m(x, y, A),
            p_loss: 0.25,
        }];
        let m = merge_legs(&pts, &[0, 0, 0], &aus).unwrap();
        assert_eq!(m.kept, vec![0, 1, 2]);
        assert!((m.report.flown.time_s - 30.0).abs() < 1e-12);
        assert!((m.report.flown.delivery_ratio - 0.75).abs() < 1e-12);
    }

    #[test]
    fn bad_input_names_the_field() {
        let (mut pts, au, aus) = path(&[(0, 0), (1, 0)], &[0.0, 0.0]);
        assert_eq!(merge_legs(&[], &[], &aus), Err(LegError::EmptyPath));
        assert!(matches!(
            merge_legs(&pts, &[0], &aus),
            Err(LegError::AuCount { .. })
        ));
        assert!(matches!(
            merge_legs(&pts, &[0, 5], &aus),
            Err(LegError::AuIndex { index: 1, .. })
        ));
        pts[1].speed_m_per_s = 0.0;
        let e = merge_legs(&pts, &au, &aus).unwrap_err();
        assert!(e.to_string().contains("points[1].speed_m_per_s"), "{e}");
        pts[1].speed_m_per_s = 1.0;
        pts[0].z_m = f64::NAN;
        assert!(merge_legs(&pts, &au, &aus)
            .unwrap_err()
            .to_string()
            .contains("z_m"));
        pts[0].z_m = 1.0;
        let mut bad = aus.clone();
        bad[1].p_loss = 1.5;
        assert!(merge_legs(&pts, &au, &bad)
            .unwrap_err()
            .to_string()
            .contains("aus[1]"));
    }

    #[test]
    fn acceptance_radius_is_inside_the_inradius() {
        assert_eq!(acceptance_radius_m(10.0), 5.0);
        assert!(acceptance_radius_m(10.0) < 10.0 * 3f64.sqrt() / 2.0);
    }
}
