//! Mission files an autopilot flies as planned, and the GIS layers of a scenario.
//!
//! A planned path becomes flight points (local metres, altitude above ground, the speed of the move
//! that reaches each point); consecutive points are merged into straight legs as long as a leg stays
//! inside the path's AUs, so the per-AU loss estimate still holds for what is flown
//! ([`trackplan_geo::merge_legs`]); the legs are written with a take-off at O, speed changes, a
//! landing at D (or a return to launch), the planning area as an inclusion geofence and the no-fly
//! zones the path never passes over as exclusion polygons
//! ([`trackplan_geo::write_flight_mission_planned`]). The acceptance radius is half the AU radius,
//! so a waypoint is reached inside its own AU. What goes beside the file (zones left out of the
//! fence, the firmware parameters the mission relies on) comes back as [`MissionFile::notes`].

use serde::Serialize;
use trackplan_geo::{
    acceptance_radius_m, area_fence_m, coverage_geojson, merge_legs, stations_geojson,
    write_flight_mission_planned, FlightMission, FlightPoint, GisCell, GisStation, GisValue,
    LegReport, LocalTangentPlane, MissionFormat, MissionOptions, NoFlyZone as GeoZone, PathAu,
    PathFigures,
};
use trackplan_hex::{Axial, PointM};

use crate::pipeline::Prepared;
use crate::plan::PathReport;

/// Why a mission or a layer could not be written.
#[derive(Debug, thiserror::Error)]
pub enum MissionFileError {
    /// The plan has no path to fly.
    #[error("there is no planned path to export")]
    NoPath,
    /// The legs could not be merged.
    #[error("{0}")]
    Legs(#[from] trackplan_geo::LegError),
    /// The mission writer refused the path.
    #[error("{0}")]
    Mission(#[from] trackplan_geo::MissionError),
    /// A GIS layer could not be written.
    #[error("{0}")]
    Gis(#[from] trackplan_geo::GisError),
}

/// The planned and the flown figures of a mission, as reported.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LegFigures {
    /// Waypoints (path points kept).
    pub waypoints: usize,
    /// Straight legs between them.
    pub legs: usize,
    /// Longest leg, m.
    pub longest_leg_m: f64,
    /// Shortest leg, m.
    pub shortest_leg_m: f64,
    /// Length, m.
    pub length_m: f64,
    /// Time, s.
    pub time_s: f64,
    /// Expected delivery ratio: the time spent in each AU along the legs, weighted by its loss.
    pub delivery_ratio: f64,
}

impl From<PathFigures> for LegFigures {
    fn from(f: PathFigures) -> LegFigures {
        LegFigures {
            waypoints: f.waypoints,
            legs: f.legs,
            longest_leg_m: f.longest_leg_m,
            shortest_leg_m: f.shortest_leg_m,
            length_m: f.length_m,
            time_s: f.time_s,
            delivery_ratio: f.delivery_ratio,
        }
    }
}

/// What merging the legs changed: the path as planned (AU by AU) and as flown (merged legs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LegSummary {
    /// The path AU by AU.
    pub planned: LegFigures,
    /// The merged legs, as the mission flies them.
    pub flown: LegFigures,
    /// The acceptance radius written in the mission, m.
    pub acceptance_radius_m: f64,
}

impl LegSummary {
    fn new(report: &LegReport, acceptance_radius_m: f64) -> LegSummary {
        LegSummary {
            planned: report.planned.into(),
            flown: report.flown.into(),
            acceptance_radius_m,
        }
    }
}

/// A mission file and what its legs fly.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionFile {
    /// The file's text.
    pub text: String,
    /// The planned and the flown figures.
    pub legs: LegSummary,
    /// What goes beside the file: each zone left out of the fence ("not fenced: stadium,
    /// overflown at 120 m above its 100 m ceiling"), then each firmware parameter to set
    /// ("set MPC_Z_V_AUTO_UP = 3: climb rate ...").
    pub notes: Vec<String>,
}

/// The flight points of a planned path, the AU of each, and the path's AUs (hexagon and loss).
///
/// An AU is one entry per node of the path (an AU at one layer), with the loss of that node's
/// layer, so that the legs are evaluated on the maps the path flies through; a point on the ground
/// carries the lowest layer's loss, as its take-off or landing move does.
fn flight_points(
    prepared: &Prepared,
    planned: &PathReport,
) -> (Vec<FlightPoint>, Vec<usize>, Vec<PathAu>) {
    let uav = prepared.scenario().uav();
    let layout = prepared.grid().layout();
    let mut aus: Vec<(u64, PathAu)> = Vec::new();
    let mut au_of_point = Vec::with_capacity(planned.path.len());
    let points = planned
        .path
        .iter()
        .zip(&planned.node_losses)
        .map(|(p, &p_loss)| {
            let k = match aus.iter().position(|(id, _)| *id == p.id) {
                Some(k) => k,
                None => {
                    let centre = layout.centre(Axial::new(p.q, p.r));
                    let polygon_m = layout
                        .vertices(centre)
                        .iter()
                        .map(|v| (v.x_m, v.y_m))
                        .collect();
                    aus.push((p.id, PathAu { polygon_m, p_loss }));
                    aus.len() - 1
                }
            };
            au_of_point.push(k);
            match p.flight {
                Some(f) => FlightPoint {
                    x_m: p.x_m,
                    y_m: p.y_m,
                    z_m: f.z_m,
                    speed_m_per_s: f.speed_m_per_s,
                },
                None => FlightPoint {
                    x_m: p.x_m,
                    y_m: p.y_m,
                    z_m: uav.altitude_m,
                    speed_m_per_s: uav.speed_m_per_s,
                },
            }
        })
        .collect();
    (
        points,
        au_of_point,
        aus.into_iter().map(|(_, a)| a).collect(),
    )
}

/// The mission options of a scenario: the defaults (PX4, multirotor, landing at D) with the
/// scenario's `uav.landing_slope_deg`. Front ends set the firmware, vehicle and end over these.
pub fn mission_options(scenario: &crate::scenario::Scenario) -> MissionOptions {
    MissionOptions {
        landing_slope_deg: scenario.uav().landing_slope_deg,
        ..MissionOptions::default()
    }
}

/// The mission file of a planned path in `format`, with the legs merged.
pub fn mission_file(
    prepared: &Prepared,
    planned: &PathReport,
    plane: &LocalTangentPlane,
    format: MissionFormat,
    options: MissionOptions,
    name: String,
) -> Result<MissionFile, MissionFileError> {
    if planned.path.is_empty() {
        return Err(MissionFileError::NoPath);
    }
    let (points, au_of_point, aus) = flight_points(prepared, planned);
    let merged = merge_legs(&points, &au_of_point, &aus)?;
    let area = prepared.scenario().area();
    let options = MissionOptions {
        acceptance_radius_m: acceptance_radius_m(area.au_radius_m),
        ..options
    };
    let zones: Vec<GeoZone> = prepared
        .scenario()
        .flight()
        .zones
        .iter()
        .map(|z| GeoZone {
            name: z.name().to_string(),
            polygon_m: z.polygon().iter().map(|p| (p.x_m, p.y_m)).collect(),
            floor_m: (z.floor_m() > 0.0).then_some(z.floor_m()),
            ceiling_m: z.ceiling_m().is_finite().then_some(z.ceiling_m()),
        })
        .collect();
    let mission = FlightMission {
        plane,
        points: &merged.points,
        name,
        // Every hexagon of the grid lies inside the fence.
        fence_m: Some(area_fence_m(
            area.width_m,
            area.height_m,
            prepared.grid().reach_m(),
        )),
        no_fly: &zones,
        aus: &aus,
        max_altitude_m: Some(prepared.scenario().flight().max_altitude_m),
    };
    let (text, plan) = write_flight_mission_planned(format, &mission, &options)?;
    let mut notes: Vec<String> = plan.unfenced.iter().map(ToString::to_string).collect();
    if plan.approach_m.is_some() && !plan.approach_inside_aus {
        notes.push(
            "the fixed-wing approach leaves the planned AUs (it stays inside the fence)".into(),
        );
    }
    notes.extend(
        plan.parameters
            .iter()
            .map(|p| format!("set {} = {}: {}", p.name, p.value, p.why)),
    );
    Ok(MissionFile {
        text,
        legs: LegSummary::new(&merged.report, options.acceptance_radius_m),
        notes,
    })
}

/// The loss map as GeoJSON: one hexagon polygon per AU in WGS84 with every column of the coverage
/// table as a property (ids, axial coordinates, server and MCS as integers); with several
/// networks also `network` (the best one's name) and each network's `p_loss_<name>`,
/// `serving_bs_<name>` and `sinr_db_<name>`; indented when `pretty`.
pub fn coverage_layer(
    prepared: &Prepared,
    plane: &LocalTangentPlane,
    pretty: bool,
) -> Result<String, MissionFileError> {
    let layout = prepared.grid().layout();
    let columns = [
        "id",
        "q",
        "r",
        "x_m",
        "y_m",
        "serving_bs",
        "rx_power_dbm",
        "sinr_db",
        "mcs",
        "ber",
        "frame_success",
        "p_loss",
    ];
    let int = |v: i64| GisValue::Int(v);
    let real = GisValue::Real;
    let map = prepared.coverage();
    let nets = map.networks();
    let mut names: Vec<String> = Vec::new();
    if !nets.is_empty() {
        names.push("network".into());
        for n in nets {
            for c in ["p_loss", "serving_bs", "sinr_db"] {
                names.push(format!("{c}_{}", n.name()));
            }
        }
    }
    let columns: Vec<&str> = columns
        .iter()
        .copied()
        .chain(names.iter().map(String::as_str))
        .collect();
    let per_network = |c: &crate::coverage::AuCoverage| {
        let mut v = Vec::new();
        if let Some(best) = map.best_network(c.id) {
            v.push(GisValue::Text(nets[best].name().to_string()));
            for n in nets {
                let nc = &n.cells()[c.id.index()];
                v.extend([real(nc.p_loss), int(nc.serving_bs as i64), real(nc.sinr_db)]);
            }
        }
        v
    };
    let cells: Vec<GisCell> = map
        .cells()
        .iter()
        .map(|c| GisCell {
            polygon_m: layout
                .vertices(PointM::new(c.x_m, c.y_m))
                .iter()
                .map(|v| (v.x_m, v.y_m))
                .collect(),
            values: vec![
                int(c.id.index() as i64),
                int(i64::from(c.q)),
                int(i64::from(c.r)),
                real(c.x_m),
                real(c.y_m),
                int(c.serving_bs as i64),
                real(c.rx_power_dbm),
                real(c.sinr_db),
                c.mcs.map_or(GisValue::Null, |m| int(m as i64)),
                real(c.ber),
                real(c.frame_success),
                real(c.p_loss),
            ]
            .into_iter()
            .chain(per_network(c))
            .collect(),
        })
        .collect();
    Ok(coverage_geojson(
        plane,
        prepared.scenario().name(),
        &columns,
        &cells,
        pretty,
    )?)
}

/// The stations as a GeoJSON point layer in WGS84, with their height, label, power and gain;
/// indented when `pretty`.
pub fn stations_layer(
    prepared: &Prepared,
    plane: &LocalTangentPlane,
    pretty: bool,
) -> Result<String, MissionFileError> {
    let sc = prepared.scenario();
    let stations: Vec<GisStation> = sc
        .stations()
        .iter()
        .enumerate()
        .map(|(k, s)| GisStation {
            x_m: s.x_m,
            y_m: s.y_m,
            height_m: Some(s.height_m),
            label: s.label.clone(),
            values: vec![
                GisValue::Int(k as i64),
                GisValue::Real(s.power.unwrap_or(sc.uav().tx_power).0),
                GisValue::Real(s.antenna_gain.0),
                GisValue::Int(s.sectors.len() as i64),
            ],
        })
        .collect();
    Ok(stations_geojson(
        plane,
        sc.name(),
        &["index", "power_dbm", "antenna_gain_dbi", "sectors"],
        &stations,
        pretty,
    )?)
}
