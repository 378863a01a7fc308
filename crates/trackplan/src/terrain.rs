//! Terrain: the ground elevation over the area from a GeoTIFF elevation model, and the
//! obstruction of the straight line between a station and the drone.
//!
//! - Ground elevation: the model's value at a point of the area, interpolated bilinearly in the
//!   model's own CRS (EPSG:4326 or a WGS84 UTM zone; [`trackplan_geo::ElevationModel`]) after the
//!   point's latitude and longitude on the scenario's frame ([`LocalTangentPlane`]). Heights are
//!   the model's (usually above mean sea level).
//! - The surface for obstruction: the model's own bilinear surface, reached without a projection
//!   per sample: the map from the area's metres to the model's pixel coordinates is tabulated once
//!   on a 50 m grid over the area and a margin given by the caller (so that stations outside the
//!   area are covered too) and interpolated, which holds it to far below a pixel. A link's profile
//!   is sampled every half pixel along the ground track.
//! - Earth curvature: each profile point is raised by the bulge `d1 d2 / (2 k R)` with the
//!   effective radius factor `k = 4/3` and `R = 6371 km` (ITU-R P.452 and P.526 convention), so that
//!   the straight line between the ends is compared with the curved ground.
//! - A link is blocked ([`Terrain::los_blocked`]) when some profile point is above the straight
//!   line; its diffraction loss ([`Terrain::link`]) is the Deygout loss of the profile
//!   ([`trackplan_radio::deygout_loss`]), which is also positive for a clear line
//!   whose first Fresnel zone is cut (`v > -0.78`).
//!
//! Points are `[x_m, y_m, z_m]` with `z_m` above the model's datum (AMSL for most models):
//! [`Terrain::above_ground`] converts a height above ground.

use thiserror::Error;
use trackplan_geo::{ElevationModel, LocalTangentPlane, RasterError};
use trackplan_hex::{HexGrid, PointM};
use trackplan_radio::{deygout_loss, ProfilePoint};

/// Effective Earth radius factor of the bulge (standard atmosphere).
pub const EFFECTIVE_EARTH_FACTOR: f64 = 4.0 / 3.0;
/// Mean Earth radius, m.
pub const EARTH_RADIUS_M: f64 = 6_371_000.0;
/// Most nodes of the tabulated pixel map (16 Mi nodes of 16 bytes, 800 km x 800 km at 50 m).
pub const MAX_SURFACE_NODES: usize = 1 << 24;

/// Why an elevation model cannot be used for a scenario.
#[derive(Debug, Error)]
pub enum TerrainError {
    /// The file is not an elevation model the reader accepts.
    #[error("{file}: {source}")]
    Raster {
        /// The file, as named in the scenario.
        file: String,
        /// What is wrong.
        source: RasterError,
    },
    /// The model does not cover a point of the area.
    #[error("{file}: the elevation model does not cover the area: the point ({x_m:.1}, {y_m:.1}) m ({lat_deg:.6}, {lon_deg:.6}) is outside it")]
    NotCovered {
        /// The file.
        file: String,
        /// The point, m east.
        x_m: f64,
        /// The point, m north.
        y_m: f64,
        /// Its latitude.
        lat_deg: f64,
        /// Its longitude.
        lon_deg: f64,
    },
    /// The model has no data under O or D.
    #[error("{file}: the elevation model has no data under {what} ({x_m:.1}, {y_m:.1}) m")]
    NoData {
        /// The file.
        file: String,
        /// `O` or `D`.
        what: &'static str,
        /// The point, m east.
        x_m: f64,
        /// The point, m north.
        y_m: f64,
    },
    /// The resampled surface would be too large.
    #[error(
        "{file}: {nodes} grid nodes over the area and its margin at {spacing_m:.1} m is over {max}"
    )]
    TooLarge {
        /// The file.
        file: String,
        /// Nodes needed.
        nodes: usize,
        /// Their spacing, m.
        spacing_m: f64,
        /// The limit.
        max: usize,
    },
}

/// A rectangle of the area's plane, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent {
    /// West edge.
    pub x_min_m: f64,
    /// South edge.
    pub y_min_m: f64,
    /// East edge.
    pub x_max_m: f64,
    /// North edge.
    pub y_max_m: f64,
}

/// The obstruction of one link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkObstruction {
    /// Whether the terrain rises above the straight line.
    pub blocked: bool,
    /// The diffraction loss of the profile (Deygout), dB; 0 for a clear first Fresnel zone.
    pub obstruction_db: f64,
}

/// The map from the area's metres to the model's pixel coordinates, tabulated on a square grid
/// and interpolated bilinearly: the map is smooth (a projection), so that a coarse grid holds it
/// to far below a pixel, and the height is then the model's own bilinear value.
#[derive(Clone, Debug)]
struct PixelMap {
    x0_m: f64,
    y0_m: f64,
    spacing_m: f64,
    nx: usize,
    ny: usize,
    /// Node `(i, j)` (east `i`, north `j` spacings from the corner) at `j * nx + i`.
    uv: Vec<(f64, f64)>,
}

impl PixelMap {
    /// The model's pixel coordinates of `(x, y)`; `None` outside the grid.
    fn pixel_of(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let u = (x - self.x0_m) / self.spacing_m;
        let v = (y - self.y0_m) / self.spacing_m;
        if !(u >= 0.0 && v >= 0.0 && u <= (self.nx - 1) as f64 && v <= (self.ny - 1) as f64) {
            return None;
        }
        let i = (u.floor() as usize).min(self.nx - 2);
        let j = (v.floor() as usize).min(self.ny - 2);
        let (fu, fv) = (u - i as f64, v - j as f64);
        let at = |i: usize, j: usize| self.uv[j * self.nx + i];
        let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        let w = [
            (1.0 - fu) * (1.0 - fv),
            fu * (1.0 - fv),
            (1.0 - fu) * fv,
            fu * fv,
        ];
        Some((
            w[0] * a.0 + w[1] * b.0 + w[2] * c.0 + w[3] * d.0,
            w[0] * a.1 + w[1] * b.1 + w[2] * c.1 + w[3] * d.1,
        ))
    }
}

/// Spacing of the pixel map's grid, m.
const PIXEL_MAP_SPACING_M: f64 = 50.0;

/// The terrain of a scenario: its elevation model on the scenario's frame.
#[derive(Clone, Debug)]
pub struct Terrain {
    file: String,
    dem: ElevationModel,
    plane: LocalTangentPlane,
    pixels: PixelMap,
    /// Profile sample spacing: half the model's pixel size, at least 0.5 m.
    step_m: f64,
}

/// The ground size of the model's pixels, m (the smaller side, at `lat_deg` for EPSG:4326).
fn pixel_size_m(dem: &ElevationModel, lat_deg: f64) -> f64 {
    let t = dem.transform();
    match dem.crs() {
        trackplan_geo::RasterCrs::Wgs84 => {
            let m_per_deg = EARTH_RADIUS_M.to_radians();
            (t.dy * m_per_deg).min(t.dx * m_per_deg * lat_deg.to_radians().cos())
        }
        _ => t.dx.min(t.dy),
    }
}

impl Terrain {
    /// Reads the elevation model `bytes` (named `file` in messages) for an area of `width_m` x
    /// `height_m` on `plane`, with its obstruction surface over `extent` (which must hold the
    /// area; the caller adds the stations). Fails when the model does not cover the area's
    /// boundary (sampled every pixel or 64 times per side).
    pub fn from_geotiff(
        file: &str,
        bytes: &[u8],
        plane: LocalTangentPlane,
        width_m: f64,
        height_m: f64,
        extent: Extent,
    ) -> Result<Terrain, TerrainError> {
        let dem = ElevationModel::from_geotiff(bytes).map_err(|source| TerrainError::Raster {
            file: file.to_string(),
            source,
        })?;
        let (lat_c, _) = plane.to_geodetic(width_m / 2.0, height_m / 2.0);
        let pixel_m = pixel_size_m(&dem, lat_c).max(1e-3);
        let per_side = ((width_m.max(height_m) / pixel_m).ceil() as usize).clamp(64, 4096);
        for k in 0..=per_side {
            let f = k as f64 / per_side as f64;
            for (x, y) in [
                (f * width_m, 0.0),
                (f * width_m, height_m),
                (0.0, f * height_m),
                (width_m, f * height_m),
            ] {
                let (lat, lon) = plane.to_geodetic(x, y);
                let covered = dem
                    .model_of(lat, lon)
                    .is_some_and(|(mx, my)| dem.covers(mx, my));
                if !covered {
                    return Err(TerrainError::NotCovered {
                        file: file.to_string(),
                        x_m: x,
                        y_m: y,
                        lat_deg: lat,
                        lon_deg: lon,
                    });
                }
            }
        }
        let spacing_m = PIXEL_MAP_SPACING_M;
        let nx = ((extent.x_max_m - extent.x_min_m) / spacing_m).ceil() as usize + 2;
        let ny = ((extent.y_max_m - extent.y_min_m) / spacing_m).ceil() as usize + 2;
        let nodes = nx.saturating_mul(ny);
        if nodes > MAX_SURFACE_NODES {
            return Err(TerrainError::TooLarge {
                file: file.to_string(),
                nodes,
                spacing_m,
                max: MAX_SURFACE_NODES,
            });
        }
        let uv = (0..nodes)
            .map(|k| {
                let (i, j) = (k % nx, k / nx);
                let x = extent.x_min_m + i as f64 * spacing_m;
                let y = extent.y_min_m + j as f64 * spacing_m;
                let (lat, lon) = plane.to_geodetic(x, y);
                let (mx, my) = dem.model_of(lat, lon).unwrap_or((f64::NAN, f64::NAN));
                dem.pixel_coordinates(mx, my)
            })
            .collect();
        Ok(Terrain {
            file: file.to_string(),
            dem,
            plane,
            pixels: PixelMap {
                x0_m: extent.x_min_m,
                y0_m: extent.y_min_m,
                spacing_m,
                nx,
                ny,
                uv,
            },
            step_m: (pixel_m / 2.0).max(0.5),
        })
    }

    /// The ground height at `(x, y)` through the tabulated pixel map (the obstruction surface);
    /// `None` outside the map's extent or where the model has no data.
    pub(crate) fn surface_m(&self, x: f64, y: f64) -> Option<f64> {
        let (u, v) = self.pixels.pixel_of(x, y)?;
        self.dem.sample_pixel(u, v)
    }

    /// The elevation model's file, as named in the scenario.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The ground elevation at a point of the area, m (bilinear in the model's CRS); `None` where
    /// the model has no data or does not reach.
    pub fn ground_m(&self, x_m: f64, y_m: f64) -> Option<f64> {
        let (lat, lon) = self.plane.to_geodetic(x_m, y_m);
        self.dem.sample_lat_lon(lat, lon)
    }

    /// The ground elevation at every AU's centre, in AU id order.
    pub fn ground_per_au(&self, grid: &HexGrid) -> Vec<Option<f64>> {
        use rayon::prelude::*;
        let ids: Vec<_> = grid.ids().collect();
        ids.par_iter()
            .map(|&id| {
                let c = grid.centre(id);
                self.ground_m(c.x_m, c.y_m)
            })
            .collect()
    }

    /// Checks that the model has data under O and D.
    pub fn check_endpoints(&self, o: PointM, d: PointM) -> Result<(), TerrainError> {
        for (what, p) in [("O", o), ("D", d)] {
            if self.ground_m(p.x_m, p.y_m).is_none() {
                return Err(TerrainError::NoData {
                    file: self.file.clone(),
                    what,
                    x_m: p.x_m,
                    y_m: p.y_m,
                });
            }
        }
        Ok(())
    }

    /// The point `h_agl_m` above the ground at `(x_m, y_m)`; `None` where there is no ground.
    pub fn above_ground(&self, x_m: f64, y_m: f64, h_agl_m: f64) -> Option<[f64; 3]> {
        Some([x_m, y_m, self.ground_m(x_m, y_m)? + h_agl_m])
    }

    /// The ground profile between two points, each point raised by the Earth's bulge, as
    /// distances from `a` along the ground track and heights, ends excluded; samples without data
    /// are left out. The model's bilinear surface has its ridges on the lines through pixel
    /// centres: the samples are the track's crossings of those lines (found on the straight
    /// track in pixel coordinates between the ends) and the midpoints between crossings.
    pub fn profile(&self, a: [f64; 3], b: [f64; 3]) -> (f64, Vec<ProfilePoint>) {
        let (mut ts, mut points) = (Vec::new(), Vec::new());
        let length_m = self.profile_into(a, b, &mut ts, &mut points);
        (length_m, points)
    }

    /// [`Terrain::profile`] into the caller's buffers (`ts` is work space): the length, with the
    /// points in `points`. The same points, without an allocation per link.
    pub fn profile_into(
        &self,
        a: [f64; 3],
        b: [f64; 3],
        ts: &mut Vec<f64>,
        points: &mut Vec<ProfilePoint>,
    ) -> f64 {
        let length_m = (b[0] - a[0]).hypot(b[1] - a[1]);
        ts.clear();
        ts.extend([0.0, 1.0]);
        let ends = self
            .pixels
            .pixel_of(a[0], a[1])
            .zip(self.pixels.pixel_of(b[0], b[1]));
        match ends {
            Some(((ua, va), (ub, vb))) => {
                for (p, q) in [(ua, ub), (va, vb)] {
                    let (lo, hi) = (p.min(q), p.max(q));
                    let mut k = lo.floor() + 1.0;
                    while k < hi {
                        ts.push((k - p) / (q - p));
                        k += 1.0;
                    }
                }
            }
            // An end outside the map: samples every half pixel.
            None => {
                let n = (length_m / self.step_m).ceil().max(1.0) as usize;
                ts.extend((1..n).map(|k| k as f64 / n as f64));
            }
        }
        ts.sort_by(f64::total_cmp);
        ts.dedup();
        points.clear();
        let mut push = |f: f64| {
            // Within the map the track is straight in pixel coordinates too (the map from metres
            // to pixels is smooth, and affine to far below a pixel over a link).
            let h = match ends {
                Some(((ua, va), (ub, vb))) => self
                    .dem
                    .sample_pixel(ua + f * (ub - ua), va + f * (vb - va)),
                None => self.surface_m(a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])),
            };
            if let Some(h) = h {
                let d1 = f * length_m;
                let d2 = length_m - d1;
                let bulge = d1 * d2 / (2.0 * EFFECTIVE_EARTH_FACTOR * EARTH_RADIUS_M);
                points.push(ProfilePoint {
                    d_m: d1,
                    h_m: h + bulge,
                });
            }
        };
        for (k, &t) in ts.iter().enumerate() {
            if k > 0 {
                push((ts[k - 1] + t) / 2.0);
            }
            if k > 0 && k + 1 < ts.len() {
                push(t);
            }
        }
        length_m
    }

    /// Whether the terrain rises above the straight line from `station` to `drone` (both
    /// `[x_m, y_m, z_m]` above the model's datum): the map's answer to "line of sight?".
    pub fn los_blocked(&self, station: [f64; 3], drone: [f64; 3]) -> bool {
        let (length_m, points) = self.profile(station, drone);
        line_blocked(&points, station[2], drone[2], length_m)
    }

    /// Whether the link is blocked and its diffraction loss at `wavelength_m`.
    pub fn link(&self, station: [f64; 3], drone: [f64; 3], wavelength_m: f64) -> LinkObstruction {
        let (length_m, points) = self.profile(station, drone);
        profile_obstruction(&points, station[2], drone[2], length_m, wavelength_m)
    }
}

/// Whether a profile point of a link `length_m` long rises above the straight line from the
/// station at `station_z_m` to the drone at `drone_z_m` (heights above the datum, points as
/// [`Terrain::profile`] gives them). A link of no length is clear.
pub(crate) fn line_blocked(
    points: &[ProfilePoint],
    station_z_m: f64,
    drone_z_m: f64,
    length_m: f64,
) -> bool {
    length_m > 0.0
        && points.iter().any(|p| {
            let line = station_z_m + (drone_z_m - station_z_m) * p.d_m / length_m;
            p.h_m > line
        })
}

/// A link's obstruction from its profile: blocked ([`line_blocked`]) and the Deygout loss at
/// `wavelength_m`; a link of no length is clear, with no loss.
pub(crate) fn profile_obstruction(
    points: &[ProfilePoint],
    station_z_m: f64,
    drone_z_m: f64,
    length_m: f64,
    wavelength_m: f64,
) -> LinkObstruction {
    if length_m <= 0.0 {
        return LinkObstruction {
            blocked: false,
            obstruction_db: 0.0,
        };
    }
    let loss = deygout_loss(points, station_z_m, drone_z_m, length_m, wavelength_m);
    LinkObstruction {
        blocked: line_blocked(points, station_z_m, drone_z_m, length_m),
        obstruction_db: loss.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trackplan_geo::{write_geotiff, GeoTransform, RasterBand, RasterCrs, RasterImage};

    const ORIGIN: (f64, f64) = (45.5, 7.25);

    /// A ridge running north-south at 600 m east of the origin, 40 m high over a 200 m plain,
    /// on 1 arc-second pixels, nodata in one pixel near the north-east corner.
    fn ridge_dem() -> Vec<u8> {
        let cell = 1.0 / 3600.0;
        let (w, h) = (60, 50);
        let (x0, y0) = (ORIGIN.1 - 5.0 * cell, ORIGIN.0 + 45.0 * cell);
        let plane = LocalTangentPlane::new(ORIGIN.0, ORIGIN.1, 0.0).unwrap();
        let mut values = Vec::with_capacity(w * h);
        for row in 0..h {
            for col in 0..w {
                let lon = x0 + (col as f64 + 0.5) * cell;
                let lat = y0 - (row as f64 + 0.5) * cell;
                let (x, _) = plane.to_local(lat, lon);
                let ridge = 40.0 * (-((x - 600.0) / 60.0).powi(2)).exp();
                values.push((200.0 + ridge) as f32);
            }
        }
        values[w + (w - 2)] = -9999.0;
        write_geotiff(&RasterImage {
            width: w,
            height: h,
            transform: GeoTransform {
                x0,
                y0,
                dx: cell,
                dy: cell,
            },
            crs: RasterCrs::Wgs84,
            nodata: -9999.0,
            bands: vec![RasterBand {
                description: "elevation".into(),
                metadata: vec![],
                values,
            }],
        })
        .unwrap()
    }

    fn terrain(width_m: f64, height_m: f64) -> Result<Terrain, TerrainError> {
        let plane = LocalTangentPlane::new(ORIGIN.0, ORIGIN.1, 0.0).unwrap();
        Terrain::from_geotiff(
            "ridge.tif",
            &ridge_dem(),
            plane,
            width_m,
            height_m,
            Extent {
                x_min_m: 0.0,
                y_min_m: 0.0,
                x_max_m: width_m,
                y_max_m: height_m,
            },
        )
    }

    #[test]
    fn ground_follows_the_model_and_the_area_must_be_covered() {
        let t = terrain(1000.0, 1000.0).unwrap();
        let ridge = t.ground_m(600.0, 500.0).unwrap();
        let plain = t.ground_m(100.0, 500.0).unwrap();
        assert!((ridge - 240.0).abs() < 2.0, "{ridge}");
        assert!((plain - 200.0).abs() < 0.5, "{plain}");
        let grid = HexGrid::new(1000.0, 1000.0, 50.0);
        let per_au = t.ground_per_au(&grid);
        assert_eq!(per_au.len(), grid.len());
        for (k, g) in per_au.iter().enumerate() {
            let c = grid.centre(trackplan_hex::AuId::new(k));
            assert!(
                g.is_some_and(|g| (199.999..=240.001).contains(&g)),
                "AU {k} at {c:?}: {g:?}"
            );
        }
        let e = terrain(2000.0, 1000.0).unwrap_err();
        assert!(
            e.to_string().contains("ridge.tif") && e.to_string().contains("does not cover"),
            "{e}"
        );
        // The nodata pixel near the north-east corner, under D.
        let plane = LocalTangentPlane::new(ORIGIN.0, ORIGIN.1, 0.0).unwrap();
        let cell = 1.0 / 3600.0;
        let (dx, dy) = plane.to_local(
            ORIGIN.0 + 45.0 * cell - 1.5 * cell,
            ORIGIN.1 - 5.0 * cell + 58.5 * cell,
        );
        let e = t
            .check_endpoints(PointM::new(10.0, 10.0), PointM::new(dx, dy))
            .unwrap_err();
        assert!(e.to_string().contains("no data under D"), "{e}");
        assert!(t
            .check_endpoints(PointM::new(10.0, 10.0), PointM::new(900.0, 900.0))
            .is_ok());
    }

    /// An independent ray march: the straight line sampled every 0.5 m, the ground read from the
    /// model itself (bilinear in degrees, no resampled grid) plus the same bulge.
    fn ray_march_blocked(t: &Terrain, a: [f64; 3], b: [f64; 3]) -> Option<bool> {
        let length = (b[0] - a[0]).hypot(b[1] - a[1]);
        let n = (length / 0.5).ceil() as usize;
        let mut min_clearance = f64::INFINITY;
        for k in 1..n {
            let f = k as f64 / n as f64;
            let (x, y, z) = (
                a[0] + f * (b[0] - a[0]),
                a[1] + f * (b[1] - a[1]),
                a[2] + f * (b[2] - a[2]),
            );
            let (lat, lon) = t.plane.to_geodetic(x, y);
            let ground = t.dem.sample_lat_lon(lat, lon)?;
            let d1 = f * length;
            let bulge = d1 * (length - d1) / (2.0 * EFFECTIVE_EARTH_FACTOR * EARTH_RADIUS_M);
            min_clearance = min_clearance.min(z - (ground + bulge));
        }
        // Near-grazing lines (within 0.5 m) are not decided by a coarse comparison.
        (min_clearance.abs() > 0.5).then_some(min_clearance < 0.0)
    }

    #[test]
    fn obstruction_agrees_with_an_independent_ray_march() {
        let t = terrain(1000.0, 1000.0).unwrap();
        let mut decided = 0;
        let mut blocked = 0;
        for k in 0..200 {
            let f = |m: f64| (k as f64 * m).fract();
            let station = [
                50.0 + 300.0 * f(0.618_034),
                50.0 + 900.0 * f(0.414_214),
                200.0 + 10.0 + 60.0 * f(0.732_051),
            ];
            let drone = t
                .above_ground(
                    750.0 + 200.0 * f(0.236_068),
                    50.0 + 900.0 * f(0.162_278),
                    10.0 + 60.0 * f(0.316_625),
                )
                .unwrap();
            if let Some(expected) = ray_march_blocked(&t, station, drone) {
                assert_eq!(
                    t.los_blocked(station, drone),
                    expected,
                    "{station:?} -> {drone:?}"
                );
                let link = t.link(station, drone, 0.125);
                assert_eq!(link.blocked, expected);
                if expected {
                    assert!(link.obstruction_db > 6.0, "{link:?}");
                }
                decided += 1;
                blocked += usize::from(expected);
            }
        }
        assert!(
            decided > 150 && blocked > 20 && decided - blocked > 20,
            "{decided} {blocked}"
        );
        // High above the ridge: clear, and no loss once the Fresnel zone is clear.
        let high = t.link([100.0, 500.0, 500.0], [900.0, 500.0, 500.0], 0.125);
        assert_eq!(
            high,
            LinkObstruction {
                blocked: false,
                obstruction_db: 0.0
            }
        );
    }
}
