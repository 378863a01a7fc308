//! Buildings: footprints with a height above the ground, on the area's plane.
//!
//! - Each polygon of a feature ([`trackplan_geo::buildings`]) is a footprint: a simple polygon
//!   (checked as a no-fly zone's is: at least 3 distinct vertices, no crossing edges, an area),
//!   extruded from the ground (the elevation model's, else the flat ground) to `height_m` above
//!   it.
//! - **Obstruction.** The straight ground track of a link meets a footprint in intervals (the
//!   track's crossings of the footprint's edges, each span between two crossings kept when its
//!   midpoint is inside). Each interval is two knife edges at the roof: where the track enters
//!   the footprint and where it leaves it ([`Buildings::edges`]), which
//!   [`crate::obstruction`] adds to the terrain's profile. An end of the link inside a
//!   footprint (a station on a roof) gives only the wall on the far side.
//! - **A no-fly volume.** Each footprint is a no-fly zone from the ground to its height
//!   ([`Buildings::zones`]), tested by the zone machinery of [`crate::airspace`]: a move at a
//!   layer at or below the roof whose ground segment touches the footprint is left out, so an AU
//!   whose centre is inside a footprint has no move at that layer.
//! - **Index.** Footprints are bucketed on a square grid by their boxes; a link visits only the
//!   buckets its track crosses (a grid walk), so a link costs the buildings near its track.

use trackplan_geo::{BuildingCrs, BuildingRecord, LocalTangentPlane};
use trackplan_hex::PointM;

use crate::airspace::{point_in_polygon, NoFlyZone, ZoneError};

/// Most buckets of the index.
const MAX_BUCKETS: usize = 1 << 22;

/// Why a buildings file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum BuildingsError {
    /// The file did not parse, or a feature is malformed.
    #[error("{file}: {source}")]
    Parse {
        /// The file, as named in the scenario.
        file: String,
        /// What the reader said.
        source: trackplan_geo::BuildingsError,
    },
    /// The bytes are not a bounded UTF-8 text.
    #[error("{file}: {source}")]
    Text {
        /// The file.
        file: String,
        /// What the reader said.
        source: trackplan_geo::BsFileError,
    },
    /// A footprint is not a simple polygon.
    #[error("{file}: feature {index}{}, polygon {polygon}: {source}", id.as_ref().map(|i| format!(" (id {i:?})")).unwrap_or_default())]
    Footprint {
        /// The file.
        file: String,
        /// 0-based index of the feature.
        index: usize,
        /// Its id, if any.
        id: Option<String>,
        /// 0-based polygon of the feature.
        polygon: usize,
        /// What is wrong.
        source: ZoneError,
    },
    /// O or D lies inside a footprint.
    #[error("{file}: {what} ({x_m:.1}, {y_m:.1}) m is inside building feature {index}{}", id.as_ref().map(|i| format!(" (id {i:?})")).unwrap_or_default())]
    EndpointInside {
        /// The file.
        file: String,
        /// `O` or `D`.
        what: &'static str,
        /// m east.
        x_m: f64,
        /// m north.
        y_m: f64,
        /// The feature.
        index: usize,
        /// Its id.
        id: Option<String>,
    },
}

/// One footprint on the plane.
#[derive(Clone, Debug)]
pub struct Footprint {
    /// 0-based index of its feature in the file.
    pub feature: usize,
    /// The feature's id, if any.
    pub id: Option<String>,
    /// Height above the ground, m.
    pub height_m: f64,
    zone: NoFlyZone,
    bbox: [f64; 4],
}

impl Footprint {
    /// The vertices, not closed.
    pub fn polygon(&self) -> &[PointM] {
        self.zone.polygon()
    }
}

/// A knife edge of a building on a link's track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuildingEdge {
    /// Fraction of the track from its start, in `(0, 1)`.
    pub t: f64,
    /// The point on the ground.
    pub at: PointM,
    /// The roof's height above the ground there, m.
    pub height_m: f64,
}

/// The buildings of a scenario, indexed.
#[derive(Clone, Debug)]
pub struct Buildings {
    file: String,
    items: Vec<Footprint>,
    x0_m: f64,
    y0_m: f64,
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Footprint indices per bucket `(i, j)` at `j * nx + i`.
    buckets: Vec<Vec<u32>>,
}

impl Buildings {
    /// Reads a GeoJSON buildings file's `bytes` (named `file` in messages; gzip accepted, at most
    /// `MAX_GEOJSON_TEXT_BYTES` (`trackplan_geo`) of text, bounded while decoded) and
    /// places its footprints ([`Buildings::new`]).
    pub fn from_geojson(
        file: &str,
        bytes: &[u8],
        crs: BuildingCrs,
        plane: Option<&LocalTangentPlane>,
    ) -> Result<Buildings, BuildingsError> {
        let text = trackplan_geo::decode_station_reader(bytes, true).map_err(|source| {
            BuildingsError::Text {
                file: file.to_string(),
                source,
            }
        })?;
        let records = trackplan_geo::parse_buildings_geojson(&text, crs).map_err(|source| {
            BuildingsError::Parse {
                file: file.to_string(),
                source,
            }
        })?;
        Buildings::new(file, &records, crs, plane)
    }

    /// Places the footprints read from `file` on the area's plane: WGS84 records through `plane`,
    /// local ones as they are. Footprints of zero height are left out (they obstruct nothing).
    pub fn new(
        file: &str,
        records: &[BuildingRecord],
        crs: BuildingCrs,
        plane: Option<&LocalTangentPlane>,
    ) -> Result<Buildings, BuildingsError> {
        let mut items = Vec::new();
        for r in records {
            for (p, ring) in r.rings.iter().enumerate() {
                let pts: Vec<PointM> = ring
                    .iter()
                    .map(|&[a, b]| match (crs, plane) {
                        (BuildingCrs::Wgs84, Some(plane)) => {
                            let (x, y) = plane.to_local(b, a);
                            PointM::new(x, y)
                        }
                        _ => PointM::new(a, b),
                    })
                    .collect();
                let name = match &r.id {
                    Some(id) => format!("building {id}"),
                    None => format!("building {}", r.index),
                };
                let height = if r.height_m > 0.0 { r.height_m } else { 1.0 };
                let zone = NoFlyZone::new(name, &pts, 0.0, height).map_err(|source| {
                    BuildingsError::Footprint {
                        file: file.to_string(),
                        index: r.index,
                        id: r.id.clone(),
                        polygon: p,
                        source,
                    }
                })?;
                if r.height_m <= 0.0 {
                    continue;
                }
                let mut bbox = [
                    f64::INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                ];
                for q in zone.polygon() {
                    bbox[0] = bbox[0].min(q.x_m);
                    bbox[1] = bbox[1].min(q.y_m);
                    bbox[2] = bbox[2].max(q.x_m);
                    bbox[3] = bbox[3].max(q.y_m);
                }
                items.push(Footprint {
                    feature: r.index,
                    id: r.id.clone(),
                    height_m: r.height_m,
                    zone,
                    bbox,
                });
            }
        }
        Ok(Buildings::index(file, items))
    }

    fn index(file: &str, items: Vec<Footprint>) -> Buildings {
        let mut ext = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for f in &items {
            ext[0] = ext[0].min(f.bbox[0]);
            ext[1] = ext[1].min(f.bbox[1]);
            ext[2] = ext[2].max(f.bbox[2]);
            ext[3] = ext[3].max(f.bbox[3]);
        }
        if items.is_empty() {
            ext = [0.0, 0.0, 1.0, 1.0];
        }
        let (w, h) = ((ext[2] - ext[0]).max(1.0), (ext[3] - ext[1]).max(1.0));
        // About one footprint per bucket, at least 10 m, at most MAX_BUCKETS buckets.
        let cell_m = (w * h / items.len().max(1) as f64)
            .sqrt()
            .max(10.0)
            .max((w * h / MAX_BUCKETS as f64).sqrt());
        let nx = ((w / cell_m).ceil() as usize).max(1);
        let ny = ((h / cell_m).ceil() as usize).max(1);
        let mut buckets = vec![Vec::new(); nx * ny];
        let bucket =
            |v: f64, v0: f64, n: usize| (((v - v0) / cell_m).floor().max(0.0) as usize).min(n - 1);
        for (k, f) in items.iter().enumerate() {
            for j in bucket(f.bbox[1], ext[1], ny)..=bucket(f.bbox[3], ext[1], ny) {
                for i in bucket(f.bbox[0], ext[0], nx)..=bucket(f.bbox[2], ext[0], nx) {
                    buckets[j * nx + i].push(k as u32);
                }
            }
        }
        Buildings {
            file: file.to_string(),
            items,
            x0_m: ext[0],
            y0_m: ext[1],
            cell_m,
            nx,
            ny,
            buckets,
        }
    }

    /// The file, as named in the scenario.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The footprints (zero heights left out).
    pub fn footprints(&self) -> &[Footprint] {
        &self.items
    }

    /// Each footprint as a no-fly zone from the ground to its height.
    pub fn zones(&self) -> Vec<NoFlyZone> {
        self.items.iter().map(|f| f.zone.clone()).collect()
    }

    /// The first footprint that holds `p` (inside or on its boundary), if any.
    pub fn containing(&self, p: PointM) -> Option<&Footprint> {
        let i = ((p.x_m - self.x0_m) / self.cell_m).floor();
        let j = ((p.y_m - self.y0_m) / self.cell_m).floor();
        if i < 0.0 || j < 0.0 || i >= self.nx as f64 || j >= self.ny as f64 {
            return None;
        }
        self.buckets[j as usize * self.nx + i as usize]
            .iter()
            .map(|&k| &self.items[k as usize])
            .find(|f| f.zone.contains_ground(p))
    }

    /// Checks that O and D are outside every footprint.
    pub fn check_endpoints(&self, o: PointM, d: PointM) -> Result<(), BuildingsError> {
        for (what, p) in [("O", o), ("D", d)] {
            if let Some(f) = self.containing(p) {
                return Err(BuildingsError::EndpointInside {
                    file: self.file.clone(),
                    what,
                    x_m: p.x_m,
                    y_m: p.y_m,
                    index: f.feature,
                    id: f.id.clone(),
                });
            }
        }
        Ok(())
    }

    /// The footprints whose buckets the segment `ab` crosses, in ascending order, into `out`.
    fn candidates(&self, a: PointM, b: PointM, out: &mut Vec<u32>) {
        out.clear();
        // Clip the segment to the index's extent (Liang-Barsky).
        let (x1, y1) = (
            self.x0_m + self.nx as f64 * self.cell_m,
            self.y0_m + self.ny as f64 * self.cell_m,
        );
        let (dx, dy) = (b.x_m - a.x_m, b.y_m - a.y_m);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a.x_m - self.x0_m),
            (dx, x1 - a.x_m),
            (-dy, a.y_m - self.y0_m),
            (dy, y1 - a.y_m),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if t0 > t1 {
            return;
        }
        // Grid walk (Amanatides and Woo) from the clipped start to the clipped end.
        let (sx, sy) = (
            (a.x_m + t0 * dx - self.x0_m) / self.cell_m,
            (a.y_m + t0 * dy - self.y0_m) / self.cell_m,
        );
        let (ex, ey) = (
            (a.x_m + t1 * dx - self.x0_m) / self.cell_m,
            (a.y_m + t1 * dy - self.y0_m) / self.cell_m,
        );
        let clampi = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n - 1);
        let (mut i, mut j) = (clampi(sx, self.nx), clampi(sy, self.ny));
        let (ie, je) = (clampi(ex, self.nx), clampi(ey, self.ny));
        let (gx, gy) = (ex - sx, ey - sy);
        let step_i: isize = if gx > 0.0 { 1 } else { -1 };
        let step_j: isize = if gy > 0.0 { 1 } else { -1 };
        let next = |c: usize, s: isize, v: f64, g: f64| {
            if g == 0.0 {
                f64::INFINITY
            } else {
                let edge = if s > 0 { c as f64 + 1.0 } else { c as f64 };
                ((edge - v) / g).max(0.0)
            }
        };
        let (mut tx, mut ty) = (next(i, step_i, sx, gx), next(j, step_j, sy, gy));
        let (dtx, dty) = (
            if gx == 0.0 {
                f64::INFINITY
            } else {
                1.0 / gx.abs()
            },
            if gy == 0.0 {
                f64::INFINITY
            } else {
                1.0 / gy.abs()
            },
        );
        let most = self.nx + self.ny + 2;
        for _ in 0..most {
            out.extend_from_slice(&self.buckets[j * self.nx + i]);
            if i == ie && j == je {
                break;
            }
            if tx <= ty {
                let n = i as isize + step_i;
                if n < 0 || n >= self.nx as isize {
                    break;
                }
                i = n as usize;
                tx += dtx;
            } else {
                let n = j as isize + step_j;
                if n < 0 || n >= self.ny as isize {
                    break;
                }
                j = n as usize;
                ty += dty;
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// The knife edges of the buildings on the ground track from `a` to `b` (module docs), in
    /// increasing `t`, into `out`; `scratch` is reused between calls.
    pub fn edges(
        &self,
        a: PointM,
        b: PointM,
        scratch: &mut (Vec<u32>, Vec<f64>),
        out: &mut Vec<BuildingEdge>,
    ) {
        out.clear();
        if self.items.is_empty() {
            return;
        }
        let (cands, ts) = scratch;
        self.candidates(a, b, cands);
        let at = |t: f64| PointM::new(a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m));
        for &k in cands.iter() {
            let f = &self.items[k as usize];
            if !segment_meets_box(a, b, &f.bbox) {
                continue;
            }
            let poly = f.polygon();
            ts.clear();
            ts.push(0.0);
            ts.push(1.0);
            let n = poly.len();
            for e in 0..n {
                if let Some(t) = crossing_t(a, b, poly[e], poly[(e + 1) % n]) {
                    ts.push(t);
                }
            }
            if ts.len() == 2 && !point_in_polygon(at(0.5), poly) {
                continue;
            }
            ts.sort_by(f64::total_cmp);
            ts.dedup();
            let mut inside_from: Option<f64> = None;
            for w in 0..ts.len() - 1 {
                let (t0, t1) = (ts[w], ts[w + 1]);
                let inside = t1 > t0 && point_in_polygon(at((t0 + t1) / 2.0), poly);
                match (inside, inside_from) {
                    (true, None) => inside_from = Some(t0),
                    (false, Some(s)) => {
                        push_interval(out, s, t0, f.height_m, at);
                        inside_from = None;
                    }
                    _ => {}
                }
            }
            if let Some(s) = inside_from {
                push_interval(out, s, 1.0, f.height_m, at);
            }
        }
        out.sort_by(|x, y| x.t.total_cmp(&y.t));
    }
}

/// The two knife edges of one interval `[t0, t1]` of the track inside a footprint, ends of the
/// track left out.
fn push_interval(
    out: &mut Vec<BuildingEdge>,
    t0: f64,
    t1: f64,
    height_m: f64,
    at: impl Fn(f64) -> PointM,
) {
    for t in [t0, t1] {
        if t > 0.0 && t < 1.0 {
            out.push(BuildingEdge {
                t,
                at: at(t),
                height_m,
            });
        }
    }
}

/// Whether the segment `ab` meets the box `[x0, y0, x1, y1]` (slabs, widened by 1e-9 m).
fn segment_meets_box(a: PointM, b: PointM, bbox: &[f64; 4]) -> bool {
    let (dx, dy) = (b.x_m - a.x_m, b.y_m - a.y_m);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, lo, hi, d) in [
        (a.x_m, bbox[0] - 1e-9, bbox[2] + 1e-9, dx),
        (a.y_m, bbox[1] - 1e-9, bbox[3] + 1e-9, dy),
    ] {
        if d == 0.0 {
            if p < lo || p > hi {
                return false;
            }
        } else {
            let (u, v) = ((lo - p) / d, (hi - p) / d);
            t0 = t0.max(u.min(v));
            t1 = t1.min(u.max(v));
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// The parameter `t` along `ab` where it crosses the segment `cd`, if they cross (collinear
/// overlaps give none: the midpoint test of the spans decides them).
fn crossing_t(a: PointM, b: PointM, c: PointM, d: PointM) -> Option<f64> {
    let (rx, ry) = (b.x_m - a.x_m, b.y_m - a.y_m);
    let (sx, sy) = (d.x_m - c.x_m, d.y_m - c.y_m);
    let den = rx * sy - ry * sx;
    if den == 0.0 {
        return None;
    }
    let (qx, qy) = (c.x_m - a.x_m, c.y_m - a.y_m);
    let t = (qx * sy - qy * sx) / den;
    let u = (qx * ry - qy * rx) / den;
    ((0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, side: f64, h: f64, index: usize) -> BuildingRecord {
        BuildingRecord {
            index,
            id: Some(format!("b{index}")),
            rings: vec![vec![
                [x0, y0],
                [x0 + side, y0],
                [x0 + side, y0 + side],
                [x0, y0 + side],
                [x0, y0],
            ]],
            height_m: h,
        }
    }

    #[test]
    fn a_track_through_a_square_has_its_two_walls() {
        let b = Buildings::new(
            "b.geojson",
            &[
                square(100.0, 100.0, 20.0, 15.0, 0),
                square(300.0, 300.0, 10.0, 5.0, 1),
            ],
            BuildingCrs::Local,
            None,
        )
        .unwrap();
        let mut scratch = Default::default();
        let mut out = Vec::new();
        b.edges(
            PointM::new(0.0, 110.0),
            PointM::new(200.0, 110.0),
            &mut scratch,
            &mut out,
        );
        assert_eq!(out.len(), 2, "{out:?}");
        assert!((out[0].at.x_m - 100.0).abs() < 1e-9 && (out[1].at.x_m - 120.0).abs() < 1e-9);
        assert_eq!(out[0].height_m, 15.0);
        // From inside (a roof station): only the far wall.
        b.edges(
            PointM::new(110.0, 110.0),
            PointM::new(200.0, 110.0),
            &mut scratch,
            &mut out,
        );
        assert_eq!(out.len(), 1);
        // Missing every building.
        b.edges(
            PointM::new(0.0, 0.0),
            PointM::new(400.0, 0.0),
            &mut scratch,
            &mut out,
        );
        assert!(out.is_empty());
        assert_eq!(b.containing(PointM::new(305.0, 305.0)).unwrap().feature, 1);
        let e = b
            .check_endpoints(PointM::new(0.0, 0.0), PointM::new(110.0, 110.0))
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("D (110.0, 110.0) m is inside building feature 0 (id \"b0\")"),
            "{e}"
        );
    }

    #[test]
    fn a_bow_tie_is_refused_naming_the_feature() {
        let mut r = square(0.0, 0.0, 10.0, 5.0, 3);
        r.rings[0] = vec![
            [0.0, 0.0],
            [10.0, 10.0],
            [10.0, 0.0],
            [0.0, 10.0],
            [0.0, 0.0],
        ];
        let e = Buildings::new("b.geojson", &[r], BuildingCrs::Local, None).unwrap_err();
        assert!(
            e.to_string()
                .contains("b.geojson: feature 3 (id \"b3\"), polygon 0: edges"),
            "{e}"
        );
    }
}
