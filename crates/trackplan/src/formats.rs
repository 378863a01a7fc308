//! The output files as strings: the coverage table (CSV, JSON) and the plan (JSON).
//!
//! These formats are a compatibility promise (the README documents them): the serialisation structs
//! live here, at the edge, and the domain types do not change them.

use rayon::prelude::*;
use serde::Serialize;

use crate::coverage::CoverageMap;
use crate::missions::LegSummary;
use crate::plan::{FlightFigures, PathPoint, PathReport, Plan};
use crate::probe::Probe;
use crate::simulate::SimulationReport;

/// The header of the coverage CSV.
pub const COVERAGE_CSV_HEADER: &str =
    "id,q,r,x_m,y_m,serving_bs,rx_power_dbm,sinr_db,mcs,ber,frame_success,p_loss";

/// The coverage CSV: one row per AU, in id order, with the columns of [`COVERAGE_CSV_HEADER`].
/// Positions and dB values have 4 decimals; probabilities are in shortest exponent form; `mcs` is
/// empty where there is no link.
///
/// A cellular map adds the columns `serving_sector` (the sector of the most frequent server),
/// `p_los` (the LoS probability of its link), `sinr_p10_db` and `sinr_p50_db` (the 10th and 50th
/// percentiles of the SINR over the large-scale states), `serving_share` (the share of the states
/// the server serves) and `p_loss_se` (the Monte Carlo standard error of `p_loss`); for it, `mcs`
/// and `ber` are the CQI and first-transmission BLER at the median SINR, and `p_loss` the expected
/// loss over the joint large-scale states.
///
/// A map over an elevation model (`[terrain]`) adds `obstruction_db`: the diffraction loss of the
/// serving link over the terrain, dB (4 decimals).
///
/// A map of several networks (`[[networks]]`) has the columns above for the networks together:
/// `p_loss` and `frame_success` combined (the product of the networks' losses), `p_loss_se` its
/// standard error, every other column the best network's (the lowest loss at the AU); then
/// `network`, the best network's name, and for each network `<name>` in order
/// `p_loss_<name>,serving_bs_<name>,sinr_db_<name>`, with for a cellular network
/// `serving_sector_<name>,sinr_p50_db_<name>,p_loss_se_<name>` and over an elevation model
/// `obstruction_db_<name>`. Station indices count every network's stations in order.
pub fn coverage_csv(coverage: &CoverageMap) -> String {
    let mut out = String::from(COVERAGE_CSV_HEADER);
    let cellular = coverage.is_cellular();
    if cellular {
        out.push_str(",serving_sector,p_los,sinr_p10_db,sinr_p50_db,serving_share,p_loss_se");
    }
    let obstruction = coverage.obstruction_db();
    if obstruction.is_some() {
        out.push_str(",obstruction_db");
    }
    let networks = coverage.networks();
    if !networks.is_empty() {
        out.push_str(",network");
        for n in networks {
            let name = n.name();
            out.push_str(&format!(",p_loss_{name},serving_bs_{name},sinr_db_{name}"));
            if n.is_cellular() {
                out.push_str(&format!(
                    ",serving_sector_{name},sinr_p50_db_{name},p_loss_se_{name}"
                ));
            }
            if n.obstruction_db().is_some() {
                out.push_str(&format!(",obstruction_db_{name}"));
            }
        }
    }
    out.push('\n');
    for c in coverage.cells() {
        out.push_str(&format!(
            "{},{},{},{:.4},{:.4},{},{:.4},{:.4},{},{:e},{:e},{:e}",
            c.id,
            c.q,
            c.r,
            c.x_m,
            c.y_m,
            c.serving_bs,
            c.rx_power_dbm,
            c.sinr_db,
            c.mcs.map(|m| m.to_string()).unwrap_or_default(),
            c.ber,
            c.frame_success,
            c.p_loss
        ));
        if cellular {
            out.push_str(&format!(
                ",{},{}",
                c.serving_sector.map(|m| m.to_string()).unwrap_or_default(),
                c.p_los.map(|p| format!("{p:.4}")).unwrap_or_default(),
            ));
            if let Some(st) = &c.states {
                out.push_str(&format!(
                    ",{:.4},{:.4},{:.4},{:e}",
                    st.sinr_p10_db, st.sinr_p50_db, st.serving_share, st.p_loss_se
                ));
            } else {
                out.push_str(",,,,");
            }
        }
        if let Some(o) = obstruction {
            out.push_str(&format!(",{:.4}", o[c.id.index()]));
        }
        if let Some(best) = coverage.best_network(c.id) {
            out.push_str(&format!(",{}", networks[best].name()));
            for n in networks {
                let k = c.id.index();
                let nc = &n.cells()[k];
                out.push_str(&format!(
                    ",{:e},{},{:.4}",
                    nc.p_loss, nc.serving_bs, nc.sinr_db
                ));
                if n.is_cellular() {
                    out.push_str(&format!(
                        ",{},",
                        nc.serving_sector.map(|m| m.to_string()).unwrap_or_default()
                    ));
                    if let Some(st) = &nc.states {
                        out.push_str(&format!("{:.4},{:e}", st.sinr_p50_db, st.p_loss_se));
                    } else {
                        out.push(',');
                    }
                }
                if let Some(o) = n.obstruction_db() {
                    out.push_str(&format!(",{:.4}", o[k]));
                }
            }
        }
        out.push('\n');
    }
    out
}

/// The coverage CSV of a flight with several altitude layers: the columns of [`coverage_csv`]
/// after an `altitude_m` column, one block of rows per layer, lowest first. With one layer it is
/// [`coverage_csv`].
pub fn coverage_csv_layers(layers: &[(f64, &CoverageMap)]) -> String {
    if layers.len() == 1 {
        return coverage_csv(layers[0].1);
    }
    let mut out = String::new();
    for (k, (z, map)) in layers.iter().enumerate() {
        let text = coverage_csv(map);
        for (i, line) in text.lines().enumerate() {
            if i == 0 {
                if k == 0 {
                    out.push_str("altitude_m,");
                    out.push_str(line);
                    out.push('\n');
                }
                continue;
            }
            out.push_str(&format!("{z},{line}\n"));
        }
    }
    out
}

/// The coverage JSON: an array of objects with the CSV's columns (`mcs` null where there is no link).
/// With several networks each object also has `network` (the best network's name) and
/// `networks`: one object per network, its `name` and its own values of the columns.
pub fn coverage_json(coverage: &CoverageMap) -> String {
    if coverage.networks().is_empty() {
        return pretty(&coverage.cells());
    }
    #[derive(Serialize)]
    struct NetworkRow<'a> {
        name: &'a str,
        #[serde(flatten)]
        cell: &'a crate::coverage::AuCoverage,
    }
    #[derive(Serialize)]
    struct Row<'a> {
        #[serde(flatten)]
        cell: &'a crate::coverage::AuCoverage,
        network: &'a str,
        networks: Vec<NetworkRow<'a>>,
    }
    let nets = coverage.networks();
    let rows: Vec<Row> = coverage
        .cells()
        .iter()
        .map(|c| Row {
            cell: c,
            network: nets[coverage.best_network(c.id).unwrap_or(0)].name(),
            networks: nets
                .iter()
                .map(|n| NetworkRow {
                    name: n.name(),
                    cell: &n.cells()[c.id.index()],
                })
                .collect(),
        })
        .collect();
    pretty(&rows)
}

/// The plan as written to JSON: the planned path's fields flattened beside the status, then the
/// shortest path and the statistics.
#[derive(Serialize)]
struct PlanJson<'a> {
    status: &'static str,
    /// With `status = "budget"`: whether the planned path's time is proven least (the budget ran
    /// out in the tie pass) ...
    #[serde(skip_serializing_if = "Option::is_none")]
    least_time_proven: Option<bool>,
    /// ... and that the tie rule (the most delivering least-time path) is not: `"unproven"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    ties: Option<&'static str>,
    reason: Option<String>,
    delta: f64,
    path: &'a [PathPoint],
    hops: Option<usize>,
    length_m: Option<f64>,
    delay_s: Option<f64>,
    delivery_ratio: Option<f64>,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    flight: Option<FlightFigures>,
    lower_bound_hops: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    lower_bound_s: Option<f64>,
    shortest: Option<&'a PathReport>,
    stats: StatsJson,
    seed: Option<u64>,
}

#[derive(Serialize)]
struct StatsJson {
    /// `None` where the output must be reproducible byte for byte.
    solve_ms: Option<f64>,
    labels: u64,
    iterations: u64,
}

impl<'a> PlanJson<'a> {
    fn new(plan: &'a Plan, timing: bool) -> PlanJson<'a> {
        let planned = plan.planned();
        let stats = plan.stats();
        let cut = plan.status() == crate::plan::PlanStatus::Budget;
        PlanJson {
            status: plan.status().as_str(),
            least_time_proven: cut.then_some(plan.least_time_proven()),
            ties: cut.then_some("unproven"),
            reason: plan.reason().map(|r| r.to_string()),
            delta: plan.delta(),
            path: planned.map(|p| p.path.as_slice()).unwrap_or_default(),
            hops: planned.map(|p| p.hops),
            length_m: planned.map(|p| p.length_m),
            delay_s: planned.map(|p| p.delay_s),
            delivery_ratio: planned.map(|p| p.delivery_ratio),
            flight: planned.and_then(|p| p.flight),
            lower_bound_hops: plan.lower_bound_hops(),
            // The time bound is the objective's; it is written for 3-D flights, whose moves differ
            // in time (a hop bound says little there).
            lower_bound_s: plan
                .lower_bound_s()
                .filter(|_| planned.is_some() && plan.is_flight()),
            shortest: plan.shortest(),
            stats: StatsJson {
                solve_ms: timing.then_some(stats.solve_ms),
                labels: stats.labels,
                iterations: stats.iterations,
            },
            seed: plan.seed(),
        }
    }
}

/// What `trackplan plan --out` records beside the plan.
#[derive(Clone, Copy, Debug, Default)]
pub struct PlanFileOptions<'a> {
    /// Record the wall-clock solve time (`false`: `stats.solve_ms` is null, for reproducible bytes).
    pub timing: bool,
    /// The scenario's name, when planning a scenario (not an instance file).
    pub scenario: Option<&'a str>,
    /// The Monte Carlo check of the plan, if one was run.
    pub simulation: Option<&'a SimulationReport>,
    /// The mission's legs, when a mission file was written.
    pub legs: Option<&'a LegSummary>,
}

/// The plan file of `trackplan plan --out`: the plan's fields with `scenario` and `simulation`
/// added, keys in alphabetical order at every level, pretty-printed, with a final newline.
pub fn plan_file_json(plan: &Plan, options: &PlanFileOptions) -> String {
    let mut value = serde_json::to_value(PlanJson::new(plan, options.timing))
        .expect("a plan serialises to JSON");
    if let Some(name) = options.scenario {
        value["scenario"] = serde_json::Value::String(name.to_string());
    }
    if let Some(legs) = options.legs {
        value["legs"] = serde_json::to_value(legs).expect("legs serialise to JSON");
    }
    if let Some(sim) = options.simulation {
        value["simulation"] = serde_json::to_value(sim).expect("a simulation serialises to JSON");
    }
    pretty(&value)
}

/// A plan as the demo writes it: the plan's fields in their documented order, no timing,
/// pretty-printed, with a final newline.
pub fn plan_json(plan: &Plan) -> String {
    pretty(&PlanJson::new(plan, false))
}

fn pretty<T: Serialize + ?Sized>(value: &T) -> String {
    let mut text = serde_json::to_string_pretty(value).expect("outputs serialise to JSON");
    text.push('\n');
    text
}

/// The link budget of `trackplan probe` as a table for the terminal. With several networks:
/// each network's budget under its name, then the combined loss at the point and the AU.
pub fn probe_text(p: &Probe) -> String {
    let mut out = format!(
        "point ({:.1}, {:.1}) m at {:.1} m, model {}\n",
        p.x_m, p.y_m, p.altitude_m, p.model
    );
    if p.networks.is_empty() {
        budget_text(&mut out, &p.budget);
    }
    for n in &p.networks {
        out.push_str(&format!("network {} (model {}):\n", n.name, n.model));
        budget_text(&mut out, &n.budget);
        out.push_str(&format!(
            "  AU {}: serving station {}, SINR {:.2} dB, loss {:.4}\n",
            n.au.id, n.au.serving_bs, n.au.sinr_db, n.au.p_loss
        ));
    }
    if !p.networks.is_empty() {
        out.push_str(&format!(
            "expected loss over the {} networks (product, independent networks): {:.4}\n",
            p.networks.len(),
            p.budget.p_loss
        ));
    }
    out.push_str(&format!(
        "AU {} (centre {:.1}, {:.1}): serving station {}, SINR {:.2} dB, loss P_i {:.4}\n",
        p.au.id, p.au.x_m, p.au.y_m, p.au.serving_bs, p.au.sinr_db, p.au.p_loss
    ));
    out
}

/// One link budget's table and figures, into `out`.
fn budget_text(out: &mut String, b: &crate::cellular::LinkBudget) {
    out.push_str(&format!(
        "{:>7} {:>6} {:>8} {:>10} {:>6} {:>9} {:>9} {:>8} {:>9}\n",
        "station", "sector", "az_deg", "dist_m", "p_los", "pl_los", "pl_nlos", "gain_db", "rx_dbm"
    ));
    for (i, s) in b.sectors.iter().enumerate() {
        out.push_str(&format!(
            "{:>7} {:>6} {:>8.1} {:>10.1} {:>6.3} {:>9.2} {:>9} {:>8.2} {:>9.2}{}\n",
            s.station,
            s.sector,
            s.azimuth_deg,
            s.distance_m,
            s.p_los,
            s.pathloss_los_db,
            s.pathloss_nlos_db
                .map_or("-".to_string(), |v| format!("{v:.2}")),
            s.antenna_gain_db,
            s.rx_power_dbm,
            if b.serving == Some(i) {
                "  <- serving"
            } else {
                ""
            }
        ));
    }
    out.push_str(&format!("noise: {:.2} dBm\n", b.noise_dbm));
    if let Some(i) = b.interference_dbm {
        out.push_str(&format!("interference: {i:.2} dBm\n"));
    }
    out.push_str(&format!(
        "sinr: {:.2} dB, mcs: {}, expected loss: {:.4}\n",
        b.sinr_db,
        b.mcs.map_or("none".to_string(), |m| m.to_string()),
        b.p_loss
    ));
    if let Some(st) = &b.states {
        out.push_str(&format!(
            "over {} large-scale states (seed {}): loss {:.4} +- {:.4} (standard error)",
            st.draws, st.seed, b.p_loss, st.p_loss_se
        ));
        if let Some(i) = st.server {
            let s = &b.sectors[i];
            out.push_str(&format!(
                ", most frequent server station {} sector {} ({:.1}% of the states)",
                s.station,
                s.sector,
                100.0 * st.serving_share
            ));
        }
        out.push('\n');
        for (name, spread, loss) in [
            ("downlink", st.downlink, st.p_loss_downlink),
            ("uplink", st.uplink, st.p_loss_uplink),
        ] {
            if let (Some(d), Some(l)) = (spread, loss) {
                out.push_str(&format!(
                    "{name} SINR p10 {:.2} / p50 {:.2} / p90 {:.2} dB, loss {:.4}\n",
                    d.p10_db, d.p50_db, d.p90_db, l
                ));
            }
        }
    }
}

/// Nodata value of the coverage GeoTIFF: pixels outside the area or its AUs.
pub const COVERAGE_GEOTIFF_NODATA: f32 = -9999.0;

/// Most samples (pixels times bands) of a coverage GeoTIFF: 1 GiB of floats.
pub const COVERAGE_GEOTIFF_MAX_SAMPLES: u64 = 1 << 28;

/// Why a coverage GeoTIFF could not be made.
#[derive(Debug, thiserror::Error)]
pub enum CoverageRasterError {
    /// A pixel size that is not positive and finite.
    #[error("pixel size {0} m: use a positive number of metres")]
    PixelSize(f64),
    /// Too many pixels for the bands.
    #[error(
        "{width} x {height} pixels x {bands} bands is over {max} samples; use a larger pixel size"
    )]
    TooLarge {
        /// Pixels per row.
        width: u64,
        /// Rows.
        height: u64,
        /// Bands.
        bands: u64,
        /// The limit.
        max: u64,
    },
    /// The encoder refused the raster.
    #[error(transparent)]
    Raster(#[from] trackplan_geo::RasterError),
}

/// The coverage map as a GeoTIFF: for every altitude layer (lowest first) a band of the loss
/// `P_i` named `p_loss <z> m`, then for every layer a band of the SINR named `sinr_db <z> m`
/// (with several networks, then for each network and layer its own loss, `p_loss_<name> <z> m`);
/// each band also carries the metadata items `quantity` and `altitude_m`. A pixel takes the value
/// of the AU containing its centre; pixels whose centre is outside the area (or in no AU) are
/// [`COVERAGE_GEOTIFF_NODATA`].
///
/// With a geographic frame `plane`, the raster is in EPSG:4326 (longitude, latitude): its extent
/// is the bounding box of the area's boundary, its pixels `pixel_m` metres at the area's centre
/// (in degrees of longitude and latitude there). Without one, it is in the area's own metres
/// (`x` east, `y` north of the south-west corner, pixels of `pixel_m`).
pub fn coverage_geotiff(
    layers: &[(f64, &CoverageMap)],
    grid: &trackplan_hex::HexGrid,
    plane: Option<&trackplan_geo::LocalTangentPlane>,
    pixel_m: f64,
) -> Result<Vec<u8>, CoverageRasterError> {
    use trackplan_geo::{GeoTransform, RasterBand, RasterCrs, RasterImage};
    use trackplan_hex::PointM;
    if !(pixel_m > 0.0 && pixel_m.is_finite()) {
        return Err(CoverageRasterError::PixelSize(pixel_m));
    }
    let (w_m, h_m) = (grid.width_m(), grid.height_m());
    let (transform, crs) = match plane {
        Some(plane) => {
            let lon0 = plane.origin_lon_deg();
            // Longitudes relative to the origin's, so that an area across the antimeridian has
            // one continuous extent.
            let lon_of = |x: f64, y: f64| {
                let (lat, lon) = plane.to_geodetic(x, y);
                let rel = (lon - lon0 + 540.0).rem_euclid(360.0) - 180.0;
                (lat, lon0 + rel)
            };
            let (mut lat_min, mut lat_max) = (f64::INFINITY, f64::NEG_INFINITY);
            let (mut lon_min, mut lon_max) = (f64::INFINITY, f64::NEG_INFINITY);
            let steps = 16;
            for k in 0..=steps {
                let f = k as f64 / steps as f64;
                for (x, y) in [
                    (f * w_m, 0.0),
                    (f * w_m, h_m),
                    (0.0, f * h_m),
                    (w_m, f * h_m),
                ] {
                    let (lat, lon) = lon_of(x, y);
                    lat_min = lat_min.min(lat);
                    lat_max = lat_max.max(lat);
                    lon_min = lon_min.min(lon);
                    lon_max = lon_max.max(lon);
                }
            }
            let (cx, cy) = (w_m / 2.0, h_m / 2.0);
            let (lat_c, lon_c) = lon_of(cx, cy);
            let (_, lon_e) = lon_of(cx + pixel_m, cy);
            let (lat_n, _) = lon_of(cx, cy + pixel_m);
            let t = GeoTransform {
                x0: lon_min,
                y0: lat_max,
                dx: (lon_e - lon_c).abs(),
                dy: (lat_n - lat_c).abs(),
            };
            let width = ((lon_max - lon_min) / t.dx).ceil().max(1.0);
            let height = ((lat_max - lat_min) / t.dy).ceil().max(1.0);
            ((t, width, height), RasterCrs::Wgs84)
        }
        None => {
            let t = GeoTransform {
                x0: 0.0,
                y0: h_m,
                dx: pixel_m,
                dy: pixel_m,
            };
            let width = (w_m / pixel_m).ceil().max(1.0);
            let height = (h_m / pixel_m).ceil().max(1.0);
            ((t, width, height), RasterCrs::Local)
        }
    };
    let (transform, width, height) = transform;
    let networks = layers.first().map_or(0, |(_, m)| m.networks().len());
    let bands = (2 + networks as u64) * layers.len() as u64;
    if width * height * bands as f64 > COVERAGE_GEOTIFF_MAX_SAMPLES as f64 {
        return Err(CoverageRasterError::TooLarge {
            width: width as u64,
            height: height as u64,
            bands,
            max: COVERAGE_GEOTIFF_MAX_SAMPLES,
        });
    }
    let (width, height) = (width as usize, height as usize);
    // The AU under each pixel centre, once for every band.
    let aus: Vec<Option<trackplan_hex::AuId>> = (0..width * height)
        .into_par_iter()
        .map(|k| {
            let (mx, my) = transform.pixel_centre(k % width, k / width);
            let (x, y) = match plane {
                Some(plane) => plane.to_local(my, mx),
                None => (mx, my),
            };
            let inside = (0.0..=w_m).contains(&x) && (0.0..=h_m).contains(&y);
            inside
                .then(|| grid.au_containing(PointM { x_m: x, y_m: y }))
                .flatten()
        })
        .collect();
    let band = |z: f64,
                quantity: &str,
                value: &dyn Fn(&crate::coverage::AuCoverage) -> f64,
                map: &CoverageMap| RasterBand {
        description: format!("{quantity} {z} m"),
        metadata: vec![
            ("altitude_m".to_string(), format!("{z}")),
            ("quantity".to_string(), quantity.to_string()),
        ],
        values: aus
            .iter()
            .map(|au| au.map_or(COVERAGE_GEOTIFF_NODATA, |id| value(map.cell(id)) as f32))
            .collect(),
    };
    let mut out = Vec::with_capacity(2 * layers.len());
    for (z, map) in layers {
        out.push(band(*z, "p_loss", &|c| c.p_loss, map));
    }
    for (z, map) in layers {
        out.push(band(*z, "sinr_db", &|c| c.sinr_db, map));
    }
    for k in 0..networks {
        for (z, map) in layers {
            let n = &map.networks()[k];
            let quantity = format!("p_loss_{}", n.name());
            out.push(RasterBand {
                description: format!("{quantity} {z} m"),
                metadata: vec![
                    ("altitude_m".to_string(), format!("{z}")),
                    ("quantity".to_string(), quantity),
                ],
                values: aus
                    .iter()
                    .map(|au| {
                        au.map_or(COVERAGE_GEOTIFF_NODATA, |id| {
                            n.cells()[id.index()].p_loss as f32
                        })
                    })
                    .collect(),
            });
        }
    }
    let image = RasterImage {
        width,
        height,
        transform,
        crs,
        nodata: COVERAGE_GEOTIFF_NODATA,
        bands: out,
    };
    Ok(trackplan_geo::write_geotiff(&image)?)
}
