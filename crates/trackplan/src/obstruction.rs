//! The map of obstacles between a station and the drone: the terrain, the buildings, or both.
//!
//! - **Ground**: the elevation model's ([`Terrain::ground_m`]) if the scenario has one, else the
//!   flat ground at 0. Stations and the drone stand at the ground under them plus their heights;
//!   buildings rise `height_m` above the ground under their walls.
//! - **Profile**: the terrain's profile of the link ([`Terrain::profile`], with the Earth's bulge),
//!   plus two knife edges per building the ground track crosses, at the roof where the track enters
//!   and leaves the footprint ([`Buildings::edges`]), raised by the same bulge.
//! - **Blocked** ([`LinkObstruction::blocked`]): some profile point above the straight line; the
//!   map's answer to "line of sight?", which decides the LoS state of the 3GPP models
//!   ([`LosSource::Map`]).
//! - **Loss**: the Deygout loss of the whole profile (ITU-R P.526), the `obstruction_db` of the
//!   paper's WiFi model. A building is thus two edges, its front and back roof lines, and the
//!   Deygout construction takes the principal one and the highest on each side of it.
//! - **Coverage** ([`Obstacles::covers`]): with an elevation model, a link is on the map when the
//!   model has data under both ends; with buildings alone, every link is (the file is taken as
//!   all the buildings of the area).

use crate::buildings::{BuildingEdge, Buildings};
use crate::terrain::{
    line_blocked, profile_obstruction, LinkObstruction, Terrain, EARTH_RADIUS_M,
    EFFECTIVE_EARTH_FACTOR,
};
use serde::{Deserialize, Serialize};
use trackplan_hex::PointM;
use trackplan_radio::ProfilePoint;

/// What decides whether a link of a 3GPP model is in line of sight.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LosSource {
    /// The map of terrain and buildings: a covered link is LoS (`p_los = 1`) when nothing rises
    /// above the straight line, else NLoS (`p_los = 0`).
    Map,
    /// The model's LoS probability (TR 38.901 / TR 36.777).
    Statistical,
}

impl LosSource {
    /// The name written in outputs.
    pub fn name(self) -> &'static str {
        match self {
            LosSource::Map => "map",
            LosSource::Statistical => "statistical",
        }
    }
}

/// The obstacles of a scenario (at least one of the two).
#[derive(Clone, Copy, Debug)]
pub struct Obstacles<'a> {
    /// The elevation model, if any.
    pub terrain: Option<&'a Terrain>,
    /// The buildings, if any.
    pub buildings: Option<&'a Buildings>,
}

/// Buffers reused from link to link (one per thread).
#[derive(Default)]
pub struct LinkScratch {
    edges: Vec<BuildingEdge>,
    index: (Vec<u32>, Vec<f64>),
    /// The profile's crossing parameters and points, reused from link to link.
    ts: Vec<f64>,
    points: Vec<ProfilePoint>,
}

impl Obstacles<'_> {
    /// The ground height at a point, m: the elevation model's (`None` without data there), or 0.
    pub fn ground_m(&self, x_m: f64, y_m: f64) -> Option<f64> {
        match self.terrain {
            Some(t) => t.ground_m(x_m, y_m),
            None => Some(0.0),
        }
    }

    /// The point `h_m` above the ground at `(x, y)`; `None` where there is no ground.
    pub fn above_ground(&self, x_m: f64, y_m: f64, h_m: f64) -> Option<[f64; 3]> {
        Some([x_m, y_m, self.ground_m(x_m, y_m)? + h_m])
    }

    /// Whether the map covers the link between ground points `a` and `b` (module docs).
    pub fn covers(&self, a: PointM, b: PointM) -> bool {
        self.ground_m(a.x_m, a.y_m).is_some() && self.ground_m(b.x_m, b.y_m).is_some()
    }

    /// The profile of the link from `station` to `drone` (both above the datum): the terrain's
    /// and the buildings' edges, with the Earth's bulge, as distances from the station.
    pub fn profile(
        &self,
        station: [f64; 3],
        drone: [f64; 3],
        scratch: &mut LinkScratch,
    ) -> (f64, Vec<ProfilePoint>) {
        let length_m = self.profile_in(station, drone, scratch);
        (length_m, scratch.points.clone())
    }

    /// [`Obstacles::profile`] into `scratch.points`, without an allocation per link.
    fn profile_in(&self, station: [f64; 3], drone: [f64; 3], scratch: &mut LinkScratch) -> f64 {
        let LinkScratch {
            edges,
            index,
            ts,
            points,
        } = scratch;
        let length_m = match self.terrain {
            Some(t) => t.profile_into(station, drone, ts, points),
            None => {
                points.clear();
                (drone[0] - station[0]).hypot(drone[1] - station[1])
            }
        };
        if let Some(b) = self.buildings {
            let (a, z) = (
                PointM::new(station[0], station[1]),
                PointM::new(drone[0], drone[1]),
            );
            b.edges(a, z, index, edges);
            for e in edges.iter() {
                // The obstruction surface (the model's bilinear surface through the tabulated
                // pixel map, as the terrain's own profile samples), else the flat ground.
                let ground = match self.terrain {
                    Some(t) => t
                        .surface_m(e.at.x_m, e.at.y_m)
                        .or_else(|| t.ground_m(e.at.x_m, e.at.y_m)),
                    None => Some(0.0),
                };
                let Some(ground) = ground else {
                    continue;
                };
                let d1 = e.t * length_m;
                let bulge = d1 * (length_m - d1) / (2.0 * EFFECTIVE_EARTH_FACTOR * EARTH_RADIUS_M);
                points.push(ProfilePoint {
                    d_m: d1,
                    h_m: ground + e.height_m + bulge,
                });
            }
        }
        length_m
    }

    /// Whether the link is blocked and its diffraction loss at `wavelength_m`.
    pub fn link(
        &self,
        station: [f64; 3],
        drone: [f64; 3],
        wavelength_m: f64,
        scratch: &mut LinkScratch,
    ) -> LinkObstruction {
        let length_m = self.profile_in(station, drone, scratch);
        profile_obstruction(
            &scratch.points,
            station[2],
            drone[2],
            length_m,
            wavelength_m,
        )
    }

    /// Whether the straight line from `station` to `drone` is blocked (above the datum).
    pub fn los_blocked(
        &self,
        station: [f64; 3],
        drone: [f64; 3],
        scratch: &mut LinkScratch,
    ) -> bool {
        let length_m = self.profile_in(station, drone, scratch);
        line_blocked(&scratch.points, station[2], drone[2], length_m)
    }

    /// The map's LoS probability of a link between a station `station_h_m` above the ground at
    /// `station` and the drone `drone_h_m` above the ground at `drone`: `Some(1)` clear,
    /// `Some(0)` blocked, `None` where the map does not cover the link.
    pub fn p_los(
        &self,
        station: PointM,
        station_h_m: f64,
        drone: PointM,
        drone_h_m: f64,
        scratch: &mut LinkScratch,
    ) -> Option<f64> {
        let s = self.above_ground(station.x_m, station.y_m, station_h_m)?;
        let d = self.above_ground(drone.x_m, drone.y_m, drone_h_m)?;
        Some(if self.los_blocked(s, d, scratch) {
            0.0
        } else {
            1.0
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trackplan_geo::{BuildingCrs, BuildingRecord};

    fn block(x0: f64, y0: f64, w: f64, d: f64, h: f64, index: usize) -> BuildingRecord {
        BuildingRecord {
            index,
            id: None,
            rings: vec![vec![
                [x0, y0],
                [x0 + w, y0],
                [x0 + w, y0 + d],
                [x0, y0 + d],
                [x0, y0],
            ]],
            height_m: h,
        }
    }

    /// The line from `a` to `b` against axis-aligned boxes `[x0, x1] x [y0, y1] x [0, h]`, by
    /// the slab method (an independent line-box intersection, no profile, no Earth bulge).
    fn ray_hits_a_box(a: [f64; 3], b: [f64; 3], boxes: &[[f64; 5]]) -> bool {
        boxes.iter().any(|bx| {
            let lo = [bx[0], bx[2], 0.0];
            let hi = [bx[1], bx[3], bx[4]];
            let (mut t0, mut t1) = (0.0f64, 1.0f64);
            for k in 0..3 {
                let d = b[k] - a[k];
                if d.abs() < 1e-12 {
                    if a[k] < lo[k] || a[k] > hi[k] {
                        return false;
                    }
                } else {
                    let (mut u, mut v) = ((lo[k] - a[k]) / d, (hi[k] - a[k]) / d);
                    if u > v {
                        std::mem::swap(&mut u, &mut v);
                    }
                    t0 = t0.max(u);
                    t1 = t1.min(v);
                }
            }
            t0 < t1
        })
    }

    #[test]
    fn blocking_by_buildings_agrees_with_a_line_box_intersection() {
        // Boxes on a 1 km square, seeded positions.
        let mut records = Vec::new();
        let mut boxes = Vec::new();
        let mut rng = trackplan_radio::SplitMix64::new(11);
        let mut next = || rng.uniform();
        for k in 0..40 {
            let (x, y) = (100.0 + 800.0 * next(), 100.0 + 800.0 * next());
            let (w, d, h) = (
                10.0 + 40.0 * next(),
                10.0 + 40.0 * next(),
                5.0 + 45.0 * next(),
            );
            records.push(block(x, y, w, d, h, k));
            boxes.push([x, x + w, y, y + d, h]);
        }
        let b = Buildings::new("b.geojson", &records, BuildingCrs::Local, None).unwrap();
        let map = Obstacles {
            terrain: None,
            buildings: Some(&b),
        };
        let mut scratch = LinkScratch::default();
        let (mut hit, mut clear) = (0, 0);
        for _ in 0..3000 {
            let a = [1000.0 * next(), 1000.0 * next(), 10.0 + 30.0 * next()];
            let z = [1000.0 * next(), 1000.0 * next(), 20.0 + 100.0 * next()];
            if records.iter().any(|r| {
                let p = r.rings[0][0];
                let q = r.rings[0][2];
                let inside = |x: f64, y: f64| x >= p[0] && x <= q[0] && y >= p[1] && y <= q[1];
                inside(a[0], a[1]) || inside(z[0], z[1])
            }) {
                continue;
            }
            let expected = ray_hits_a_box(a, z, &boxes);
            // The bulge over 1.4 km is at most 3 cm: margins are far larger on almost every line;
            // a near-grazing line is skipped.
            let mut up = z;
            up[2] += 0.1;
            let mut down = z;
            down[2] -= 0.1;
            if ray_hits_a_box(a, up, &boxes) != ray_hits_a_box(a, down, &boxes) {
                continue;
            }
            assert_eq!(
                map.los_blocked(a, z, &mut scratch),
                expected,
                "{a:?} -> {z:?}"
            );
            let link = map.link(a, z, 0.125, &mut scratch);
            assert_eq!(link.blocked, expected);
            if expected {
                assert!(link.obstruction_db > 6.0, "{link:?}");
                hit += 1;
            } else {
                clear += 1;
            }
        }
        assert!(hit > 300 && clear > 300, "{hit} {clear}");
    }

    #[test]
    fn one_wall_across_a_link_is_a_knife_edge() {
        // A thin slab 10 m high half-way along a 200 m link at 5 m: a knife edge 5 m above the
        // line at d1 = d2 = 100 m.
        let b = Buildings::new(
            "b.geojson",
            &[block(99.95, -50.0, 0.1, 100.0, 10.0, 0)],
            BuildingCrs::Local,
            None,
        )
        .unwrap();
        let map = Obstacles {
            terrain: None,
            buildings: Some(&b),
        };
        let mut scratch = LinkScratch::default();
        let wl = 0.125;
        let link = map.link([0.0, 0.0, 5.0], [200.0, 0.0, 5.0], wl, &mut scratch);
        let bulge = 100.0 * 100.0 / (2.0 * EFFECTIVE_EARTH_FACTOR * EARTH_RADIUS_M);
        // Two edges 0.1 m apart: the principal one and the other beside it.
        let v = trackplan_radio::fresnel_parameter(5.0 + bulge, 99.95, 100.05, wl);
        let j = trackplan_radio::knife_edge_loss(v).0;
        assert!(link.blocked);
        assert!(
            link.obstruction_db >= j - 1e-6 && link.obstruction_db < j + 8.0,
            "{link:?} {j}"
        );
        assert_eq!(
            map.p_los(
                PointM::new(0.0, 0.0),
                5.0,
                PointM::new(200.0, 0.0),
                5.0,
                &mut scratch
            ),
            Some(0.0)
        );
        assert_eq!(
            map.p_los(
                PointM::new(0.0, 0.0),
                5.0,
                PointM::new(200.0, 0.0),
                30.0,
                &mut scratch
            ),
            Some(1.0)
        );
    }
}
