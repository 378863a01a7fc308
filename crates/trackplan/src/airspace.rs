//! Restricted airspace: no-fly zones as polygons on the area's plane, each with an optional floor and
//! ceiling, and the test of whether a straight move enters one.
//!
//! A move enters a zone when its altitude range meets the zone's `[floor, ceiling]` and its ground
//! segment touches the polygon: an end point inside or on the boundary, or a crossing of any edge.
//! Touching counts as entering, so a plan never grazes a zone's edge.

use trackplan_hex::PointM;

/// Why a zone was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZoneError {
    /// Fewer than three distinct vertices.
    #[error("a polygon needs at least 3 distinct vertices, got {0}")]
    TooFewVertices(usize),
    /// A vertex is not a finite number.
    #[error("vertex {0} is not a finite position")]
    NotFinite(usize),
    /// Two edges cross: the polygon is not simple.
    #[error("edges {0} and {1} cross: the polygon must not intersect itself")]
    SelfIntersecting(usize, usize),
    /// The polygon has no area.
    #[error("the polygon has no area (its vertices are collinear)")]
    Degenerate,
    /// The floor is above the ceiling, or negative.
    #[error("floor_m {floor_m} and ceiling_m {ceiling_m}: need 0 <= floor_m < ceiling_m")]
    BadLimits {
        /// Floor, m.
        floor_m: f64,
        /// Ceiling, m.
        ceiling_m: f64,
    },
}

/// A no-fly zone: a simple polygon (validated) between a floor and a ceiling above ground.
#[derive(Clone, Debug, PartialEq)]
pub struct NoFlyZone {
    name: String,
    polygon: Vec<PointM>,
    floor_m: f64,
    ceiling_m: f64,
}

impl NoFlyZone {
    /// A zone over `polygon` (closed or not: a repeated last vertex is dropped) from `floor_m` to
    /// `ceiling_m` above ground (`0` and `+inf` for a zone of every altitude).
    pub fn new(
        name: impl Into<String>,
        polygon: &[PointM],
        floor_m: f64,
        ceiling_m: f64,
    ) -> Result<NoFlyZone, ZoneError> {
        let mut pts: Vec<PointM> = polygon.to_vec();
        for (k, p) in pts.iter().enumerate() {
            if !(p.x_m.is_finite() && p.y_m.is_finite()) {
                return Err(ZoneError::NotFinite(k));
            }
        }
        if pts.len() > 1 && pts.first() == pts.last() {
            pts.pop();
        }
        pts.dedup();
        if pts.len() < 3 {
            return Err(ZoneError::TooFewVertices(pts.len()));
        }
        if !(floor_m >= 0.0 && floor_m < ceiling_m) || floor_m.is_nan() || ceiling_m.is_nan() {
            return Err(ZoneError::BadLimits { floor_m, ceiling_m });
        }
        let n = pts.len();
        for i in 0..n {
            for j in i + 1..n {
                // Adjacent edges share a vertex; only non-adjacent ones may not meet.
                if j == i + 1 || (i == 0 && j == n - 1) {
                    continue;
                }
                let (a, b) = (pts[i], pts[(i + 1) % n]);
                let (c, d) = (pts[j], pts[(j + 1) % n]);
                if segments_touch(a, b, c, d) {
                    return Err(ZoneError::SelfIntersecting(i, j));
                }
            }
        }
        if signed_area_m2(&pts).abs() < 1e-9 {
            return Err(ZoneError::Degenerate);
        }
        Ok(NoFlyZone {
            name: name.into(),
            polygon: pts,
            floor_m,
            ceiling_m,
        })
    }

    /// The zone's name (for messages and maps).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The vertices, counter-clockwise or clockwise as given, not closed.
    pub fn polygon(&self) -> &[PointM] {
        &self.polygon
    }

    /// Floor above ground, m.
    pub fn floor_m(&self) -> f64 {
        self.floor_m
    }

    /// Ceiling above ground, m (`+inf`: no ceiling).
    pub fn ceiling_m(&self) -> f64 {
        self.ceiling_m
    }

    /// Whether the point lies inside the polygon or on its boundary (any altitude).
    pub fn contains_ground(&self, p: PointM) -> bool {
        point_in_polygon(p, &self.polygon)
    }

    /// Whether the altitude range `[z0, z1]` (in either order) meets `[floor, ceiling]`.
    pub fn meets_altitudes(&self, z0_m: f64, z1_m: f64) -> bool {
        let (lo, hi) = if z0_m <= z1_m {
            (z0_m, z1_m)
        } else {
            (z1_m, z0_m)
        };
        lo <= self.ceiling_m && hi >= self.floor_m
    }

    /// Whether a straight move from `a` to `b`, between altitudes `z0_m` and `z1_m`, enters the zone.
    pub fn blocks(&self, a: PointM, b: PointM, z0_m: f64, z1_m: f64) -> bool {
        if !self.meets_altitudes(z0_m, z1_m) {
            return false;
        }
        if self.contains_ground(a) || self.contains_ground(b) {
            return true;
        }
        let n = self.polygon.len();
        (0..n).any(|i| segments_touch(a, b, self.polygon[i], self.polygon[(i + 1) % n]))
    }
}

/// The signed area of a polygon by the shoelace formula, m^2 (positive counter-clockwise).
pub fn signed_area_m2(pts: &[PointM]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| {
            let (p, q) = (pts[i], pts[(i + 1) % n]);
            p.x_m * q.y_m - q.x_m * p.y_m
        })
        .sum::<f64>()
        / 2.0
}

/// Whether `p` lies inside the polygon or on its boundary (crossing-number test; the boundary by an
/// explicit on-segment check).
pub fn point_in_polygon(p: PointM, pts: &[PointM]) -> bool {
    let n = pts.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        if on_segment(a, b, p) {
            return true;
        }
        if (a.y_m > p.y_m) != (b.y_m > p.y_m) {
            let x = a.x_m + (p.y_m - a.y_m) * (b.x_m - a.x_m) / (b.y_m - a.y_m);
            if p.x_m < x {
                inside = !inside;
            }
        }
    }
    inside
}

fn cross(o: PointM, a: PointM, b: PointM) -> f64 {
    (a.x_m - o.x_m) * (b.y_m - o.y_m) - (a.y_m - o.y_m) * (b.x_m - o.x_m)
}

/// Whether `p` lies on the closed segment `ab` (to a relative tolerance).
fn on_segment(a: PointM, b: PointM, p: PointM) -> bool {
    let scale = a.distance_m(b).max(1.0);
    cross(a, b, p).abs() <= 1e-12 * scale * scale
        && p.x_m >= a.x_m.min(b.x_m) - 1e-12 * scale
        && p.x_m <= a.x_m.max(b.x_m) + 1e-12 * scale
        && p.y_m >= a.y_m.min(b.y_m) - 1e-12 * scale
        && p.y_m <= a.y_m.max(b.y_m) + 1e-12 * scale
}

/// Whether the closed segments `ab` and `cd` share a point.
pub fn segments_touch(a: PointM, b: PointM, c: PointM, d: PointM) -> bool {
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    on_segment(c, d, a) || on_segment(c, d, b) || on_segment(a, b, c) || on_segment(a, b, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> PointM {
        PointM::new(x, y)
    }

    fn square() -> NoFlyZone {
        NoFlyZone::new(
            "sq",
            &[p(10.0, 10.0), p(20.0, 10.0), p(20.0, 20.0), p(10.0, 20.0)],
            0.0,
            f64::INFINITY,
        )
        .unwrap()
    }

    #[test]
    fn moves_that_cross_touch_or_start_inside_are_blocked() {
        let z = square();
        assert!(z.blocks(p(0.0, 15.0), p(30.0, 15.0), 50.0, 50.0), "crosses");
        assert!(
            z.blocks(p(15.0, 15.0), p(40.0, 40.0), 50.0, 50.0),
            "starts inside"
        );
        assert!(
            z.blocks(p(0.0, 10.0), p(30.0, 10.0), 50.0, 50.0),
            "runs along an edge"
        );
        assert!(
            z.blocks(p(5.0, 5.0), p(10.0, 10.0), 50.0, 50.0),
            "ends on a vertex"
        );
        assert!(
            !z.blocks(p(0.0, 0.0), p(30.0, 5.0), 50.0, 50.0),
            "passes below"
        );
        assert!(
            !z.blocks(p(0.0, 25.0), p(25.0, 30.0), 50.0, 50.0),
            "passes above"
        );
    }

    #[test]
    fn floor_and_ceiling_limit_the_zone() {
        let z = NoFlyZone::new(
            "band",
            &[p(10.0, 10.0), p(20.0, 10.0), p(20.0, 20.0), p(10.0, 20.0)],
            30.0,
            60.0,
        )
        .unwrap();
        let (a, b) = (p(0.0, 15.0), p(30.0, 15.0));
        assert!(!z.blocks(a, b, 10.0, 10.0));
        assert!(z.blocks(a, b, 30.0, 30.0));
        assert!(!z.blocks(a, b, 90.0, 90.0));
        // A climb from 10 m to 90 m passes through the band.
        assert!(z.blocks(p(15.0, 15.0), p(15.0, 15.0), 10.0, 90.0));
    }

    #[test]
    fn concave_polygons_and_bad_polygons() {
        // An L shape: the notch at (15..20, 15..20) is outside.
        let l = NoFlyZone::new(
            "L",
            &[
                p(10.0, 10.0),
                p(20.0, 10.0),
                p(20.0, 15.0),
                p(15.0, 15.0),
                p(15.0, 20.0),
                p(10.0, 20.0),
                p(10.0, 10.0),
            ],
            0.0,
            f64::INFINITY,
        )
        .unwrap();
        assert_eq!(l.polygon().len(), 6, "the closing vertex is dropped");
        assert!(l.contains_ground(p(12.0, 18.0)));
        assert!(!l.contains_ground(p(18.0, 18.0)));
        assert!((signed_area_m2(l.polygon()) - 75.0).abs() < 1e-9);
        assert_eq!(
            NoFlyZone::new("x", &[p(0.0, 0.0), p(1.0, 1.0)], 0.0, 1.0).unwrap_err(),
            ZoneError::TooFewVertices(2)
        );
        let bow = [p(0.0, 0.0), p(10.0, 10.0), p(10.0, 0.0), p(0.0, 10.0)];
        assert!(matches!(
            NoFlyZone::new("bow", &bow, 0.0, 1.0),
            Err(ZoneError::SelfIntersecting(_, _))
        ));
        let line = [p(0.0, 0.0), p(1.0, 1.0), p(2.0, 2.0)];
        assert_eq!(
            NoFlyZone::new("l", &line, 0.0, 1.0).unwrap_err(),
            ZoneError::Degenerate
        );
        let sq = [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)];
        assert!(matches!(
            NoFlyZone::new("s", &sq, 5.0, 1.0),
            Err(ZoneError::BadLimits { .. })
        ));
        assert_eq!(
            NoFlyZone::new("n", &[p(0.0, f64::NAN), p(1.0, 0.0), p(1.0, 1.0)], 0.0, 1.0)
                .unwrap_err(),
            ZoneError::NotFinite(0)
        );
    }
}
