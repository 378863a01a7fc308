//! Mission files out: QGroundControl `.plan`, Mission Planner `.waypoints`, KML and GeoJSON.
//!
//! These are the first writers: waypoints only, at one altitude, no take-off, landing, speed or
//! fence. [`crate::flight`] has the writers that fly the plan (take-off, per-waypoint altitude
//! and speed, landing, geofence); the helpers here ([`MissionFormat`], [`simplify_legs`]) serve both.
//!
//! A planned path is a list of AU centres in the local plane, `O` first. [`simplify_legs`] keeps
//! only the ends and the points where the direction changes (a straight run of AUs is one leg);
//! each writer converts those through [`LocalTangentPlane::to_geodetic`] and writes them at the
//! flight altitude above ground. The ground is taken flat at the origin's altitude, so the home
//! position `O` is at `plane.origin_alt_m()` above mean sea level and "above ground" equals
//! "relative to home".
//!
//! References: QGroundControl Dev Guide, "Plan File Format" (mission version 2, `SimpleItem`);
//! MAVLink "Mission Plain-Text File Format" (`QGC WPL 110`); OGC KML 2.2 (07-147r2), `LineString`,
//! `altitudeMode`; RFC 7946 (GeoJSON), section 3.1.4 `LineString`. MAVLink enums: `MAV_CMD_NAV_WAYPOINT`
//! = 16, `MAV_FRAME_GLOBAL` = 0, `MAV_FRAME_GLOBAL_RELATIVE_ALT` = 3, `MAV_AUTOPILOT_PX4` = 12,
//! `MAV_TYPE_QUADROTOR` = 2.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{json, Value};
use thiserror::Error;

use crate::ltp::LocalTangentPlane;

/// `MAV_CMD_NAV_WAYPOINT`.
pub const MAV_CMD_NAV_WAYPOINT: u16 = 16;
/// `MAV_FRAME_GLOBAL`: altitude above mean sea level.
pub const MAV_FRAME_GLOBAL: u8 = 0;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT`: altitude relative to the home position.
pub const MAV_FRAME_GLOBAL_RELATIVE_ALT: u8 = 3;
/// `MAV_AUTOPILOT_PX4`, written as the `.plan` `firmwareType`.
pub const QGC_FIRMWARE_TYPE: u8 = 12;
/// `MAV_TYPE_QUADROTOR`, written as the `.plan` `vehicleType`.
pub const QGC_VEHICLE_TYPE: u8 = 2;
/// `.plan` `cruiseSpeed` (m/s), the QGroundControl default.
pub const QGC_CRUISE_SPEED_M_PER_S: f64 = 15.0;
/// `.plan` `hoverSpeed` (m/s), the QGroundControl default.
pub const QGC_HOVER_SPEED_M_PER_S: f64 = 5.0;
/// Two moves are collinear when the sine of the angle between them is at most this.
pub const COLLINEAR_SIN_TOLERANCE: f64 = 1e-6;

/// What the mission writers need.
#[derive(Debug, Clone)]
pub struct MissionInput<'a> {
    /// The scenario's plane (origin = south-west corner).
    pub plane: &'a LocalTangentPlane,
    /// AU centres along the path in local metres, `O` first.
    pub points_m: &'a [(f64, f64)],
    /// Flight altitude above ground in metres.
    pub altitude_m: f64,
    /// Mission name, written where the format has one.
    pub name: String,
}

/// Errors choosing or checking a mission export.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MissionError {
    /// The export path's extension is not one we write.
    #[error("{path}: unknown mission extension {ext:?} (use .plan, .waypoints, .kml, .geojson or .json)")]
    UnknownExtension {
        /// The path as given.
        path: String,
        /// Its extension ("" when none).
        ext: String,
    },
    /// The path has no waypoints.
    #[error("points_m: the path is empty")]
    EmptyPath,
    /// A point is not finite.
    #[error("points_m[{index}]: ({x_m}, {y_m}) is not finite")]
    NonFinitePoint {
        /// Index in `points_m`.
        index: usize,
        /// East coordinate.
        x_m: f64,
        /// North coordinate.
        y_m: f64,
    },
    /// The altitude is not finite or negative.
    #[error("altitude_m: {0} m must be finite and >= 0")]
    Altitude(f64),
    /// A flight point's altitude is not finite or negative.
    #[error("points[{index}].z_m: {z_m} m must be finite and >= 0")]
    PointAltitude {
        /// Index in `points`.
        index: usize,
        /// The altitude above ground.
        z_m: f64,
    },
    /// A flight point's speed is not finite or not > 0 (every point after the first).
    #[error("points[{index}].speed_m_per_s: {speed_m_per_s} must be finite and > 0")]
    Speed {
        /// Index in `points`.
        index: usize,
        /// The speed.
        speed_m_per_s: f64,
    },
    /// Every point is on the ground: nothing to fly.
    #[error("points: every point is on the ground (z_m = 0); a mission needs an airborne point")]
    NoAirbornePoint,
    /// A point on the ground between airborne ones (only the take-off and the landing are).
    #[error("points[{index}].z_m: on the ground between airborne points; only the ends may be")]
    GroundPointMidPath {
        /// Index in `points`.
        index: usize,
    },
    /// A fence or zone polygon, or a zone's altitude band, that cannot be written.
    #[error("{field}: {reason}")]
    Polygon {
        /// The field, e.g. `no_fly[2].polygon_m`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// Text with a control character that XML 1.0 cannot hold (not even as a reference).
    #[error("{field}: control character U+{code:04X} cannot be written in XML (KML, SVG)")]
    Text {
        /// The field.
        field: String,
        /// The character's code point.
        code: u32,
    },
    /// The acceptance radius is not finite or negative.
    #[error("acceptance_radius_m: {0} m must be finite and >= 0")]
    AcceptanceRadius(f64),
}

/// The export formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionFormat {
    /// QGroundControl `.plan` JSON.
    QgcPlan,
    /// Mission Planner / MAVLink plain text, `QGC WPL 110`.
    Waypoints,
    /// KML 2.2.
    Kml,
    /// GeoJSON (RFC 7946).
    GeoJson,
}

impl MissionFormat {
    /// The format for a file name by its extension (case-insensitive): `.plan`, `.waypoints`,
    /// `.kml`, `.geojson` or `.json`.
    ///
    /// # Errors
    /// [`MissionError::UnknownExtension`] otherwise.
    pub fn from_path(path: &Path) -> Result<MissionFormat, MissionError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "plan" => Ok(MissionFormat::QgcPlan),
            "waypoints" => Ok(MissionFormat::Waypoints),
            "kml" => Ok(MissionFormat::Kml),
            "geojson" | "json" => Ok(MissionFormat::GeoJson),
            _ => Err(MissionError::UnknownExtension {
                path: path.display().to_string(),
                ext,
            }),
        }
    }

    /// The usual extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            MissionFormat::QgcPlan => "plan",
            MissionFormat::Waypoints => "waypoints",
            MissionFormat::Kml => "kml",
            MissionFormat::GeoJson => "geojson",
        }
    }
}

/// Checks a mission input: at least one point, all finite, altitude finite and >= 0.
pub fn check_mission(input: &MissionInput) -> Result<(), MissionError> {
    if input.points_m.is_empty() {
        return Err(MissionError::EmptyPath);
    }
    for (index, &(x_m, y_m)) in input.points_m.iter().enumerate() {
        if !(x_m.is_finite() && y_m.is_finite()) {
            return Err(MissionError::NonFinitePoint { index, x_m, y_m });
        }
    }
    if !(input.altitude_m.is_finite() && input.altitude_m >= 0.0) {
        return Err(MissionError::Altitude(input.altitude_m));
    }
    Ok(())
}

/// Keeps the ends of the path and the points where its direction changes.
///
/// Consecutive repeats (closer than 1e-9 m) are dropped first. A point `b` between the last kept
/// point `a` and the next point `c` is dropped when `c` continues straight on:
/// `(b - a) . (c - b) > 0` and `|(b - a) x (c - b)| <= COLLINEAR_SIN_TOLERANCE |b - a| |c - b|`.
/// A reversal (dot product <= 0) is kept as a turn.
pub fn simplify_legs(points_m: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = Vec::with_capacity(points_m.len());
    for &p in points_m {
        match pts.last() {
            Some(&q) if (p.0 - q.0).hypot(p.1 - q.1) < 1e-9 => {}
            _ => pts.push(p),
        }
    }
    if pts.len() <= 2 {
        return pts;
    }
    let mut out = vec![pts[0]];
    for i in 1..pts.len() - 1 {
        let a = out[out.len() - 1];
        let (b, c) = (pts[i], pts[i + 1]);
        let (ux, uy) = (b.0 - a.0, b.1 - a.1);
        let (vx, vy) = (c.0 - b.0, c.1 - b.1);
        let cross = ux * vy - uy * vx;
        let dot = ux * vx + uy * vy;
        let straight =
            dot > 0.0 && cross.abs() <= COLLINEAR_SIN_TOLERANCE * ux.hypot(uy) * vx.hypot(vy);
        if !straight {
            out.push(b);
        }
    }
    out.push(pts[pts.len() - 1]);
    out
}

/// The simplified waypoints as `(lat_deg, lon_deg)`, and the home `O` (the first point, or the
/// plane origin when the path is empty).
fn geodetic_waypoints(input: &MissionInput) -> (Vec<(f64, f64)>, (f64, f64)) {
    let wps: Vec<(f64, f64)> = simplify_legs(input.points_m)
        .into_iter()
        .map(|(x, y)| input.plane.to_geodetic(x, y))
        .collect();
    let home = wps
        .first()
        .copied()
        .unwrap_or((input.plane.origin_lat_deg(), input.plane.origin_lon_deg()));
    (wps, home)
}

/// QGroundControl `.plan` JSON: one `SimpleItem` `NAV_WAYPOINT` (command 16, frame 3 = relative
/// to home) per simplified waypoint at `altitude_m`, `plannedHomePosition` `[lat, lon, alt AMSL]`
/// at `O`, empty geofence and rally points.
///
/// Expects a checked input ([`check_mission`]); an empty path gives an empty item list.
pub fn to_qgc_plan(input: &MissionInput) -> String {
    let (wps, home) = geodetic_waypoints(input);
    let alt = input.altitude_m;
    let items: Vec<Value> = wps
        .iter()
        .enumerate()
        .map(|(i, &(lat, lon))| {
            json!({
                "AMSLAltAboveTerrain": null,
                "Altitude": alt,
                "AltitudeMode": 1,
                "autoContinue": true,
                "command": MAV_CMD_NAV_WAYPOINT,
                "doJumpId": i + 1,
                "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
                "params": [0, 0, 0, null, lat, lon, alt],
                "type": "SimpleItem"
            })
        })
        .collect();
    let plan = json!({
        "fileType": "Plan",
        "geoFence": { "circles": [], "polygons": [], "version": 2 },
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": QGC_CRUISE_SPEED_M_PER_S,
            "firmwareType": QGC_FIRMWARE_TYPE,
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": QGC_HOVER_SPEED_M_PER_S,
            "items": items,
            "plannedHomePosition": [home.0, home.1, input.plane.origin_alt_m()],
            "vehicleType": QGC_VEHICLE_TYPE,
            "version": 2
        },
        "rallyPoints": { "points": [], "version": 2 },
        "version": 1
    });
    let mut s = serde_json::to_string_pretty(&plan).unwrap_or_default();
    s.push('\n');
    s
}

/// Mission Planner `.waypoints` text (`QGC WPL 110`), tab-separated
/// `index current frame command p1 p2 p3 p4 lat lon alt autocontinue`: line 0 is home at `O`
/// (frame 0, altitude AMSL), then one `NAV_WAYPOINT` per simplified waypoint (frame 3, altitude
/// above home).
///
/// Expects a checked input ([`check_mission`]); an empty path gives only the home line.
pub fn to_mission_planner_waypoints(input: &MissionInput) -> String {
    let (wps, home) = geodetic_waypoints(input);
    let mut s = String::from("QGC WPL 110\n");
    let _ = writeln!(
        s,
        "0\t1\t{MAV_FRAME_GLOBAL}\t{MAV_CMD_NAV_WAYPOINT}\t0\t0\t0\t0\t{}\t{}\t{}\t1",
        home.0,
        home.1,
        input.plane.origin_alt_m()
    );
    for (i, &(lat, lon)) in wps.iter().enumerate() {
        let _ = writeln!(
            s,
            "{}\t0\t{MAV_FRAME_GLOBAL_RELATIVE_ALT}\t{MAV_CMD_NAV_WAYPOINT}\t0\t0\t0\t0\t{lat}\t{lon}\t{}\t1",
            i + 1,
            input.altitude_m
        );
    }
    s
}

fn xml_escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            c => s.push(c),
        }
    }
    s
}

/// KML 2.2: a `Placemark` with a `LineString` through the simplified waypoints
/// (`relativeToGround`, `lon,lat,alt` tuples) and a `Placemark` `Point` at the home `O` on the
/// ground. A one-waypoint path is written as a `Point` (a `LineString` needs two).
pub fn to_kml(input: &MissionInput) -> String {
    let (wps, home) = geodetic_waypoints(input);
    let name = xml_escape(&input.name);
    let alt = input.altitude_m;
    let coords: Vec<String> = wps
        .iter()
        .map(|&(lat, lon)| format!("{lon},{lat},{alt}"))
        .collect();
    let geometry = if wps.len() >= 2 {
        "LineString"
    } else {
        "Point"
    };
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str("<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n");
    let _ = writeln!(s, "  <name>{name}</name>");
    let _ = writeln!(s, "  <Placemark>\n    <name>{name}</name>");
    let _ = writeln!(s, "    <{geometry}>");
    s.push_str("      <altitudeMode>relativeToGround</altitudeMode>\n");
    let _ = writeln!(s, "      <coordinates>{}</coordinates>", coords.join(" "));
    let _ = writeln!(s, "    </{geometry}>\n  </Placemark>");
    s.push_str("  <Placemark>\n    <name>O (home)</name>\n    <Point>\n");
    s.push_str("      <altitudeMode>clampToGround</altitudeMode>\n");
    let _ = writeln!(
        s,
        "      <coordinates>{},{},0</coordinates>",
        home.1, home.0
    );
    s.push_str("    </Point>\n  </Placemark>\n</Document>\n</kml>\n");
    s
}

/// GeoJSON (RFC 7946) `Feature` whose `LineString` runs through the simplified waypoints as 2-D
/// `[lon, lat]` positions; `properties` carry `name`, `altitude_agl_m` (flight altitude above
/// ground), `home_amsl_m` (ground altitude at `O`) and `waypoints`. A one-waypoint path is a `Point`.
pub fn to_geojson(input: &MissionInput) -> String {
    let (wps, _) = geodetic_waypoints(input);
    let positions: Vec<Value> = wps.iter().map(|&(lat, lon)| json!([lon, lat])).collect();
    let geometry = if positions.len() == 1 {
        json!({ "type": "Point", "coordinates": positions[0] })
    } else {
        json!({ "type": "LineString", "coordinates": positions })
    };
    let feature = json!({
        "type": "Feature",
        "geometry": geometry,
        "properties": {
            "name": input.name,
            "altitude_agl_m": input.altitude_m,
            "home_amsl_m": input.plane.origin_alt_m(),
            "waypoints": wps.len()
        }
    });
    let mut s = serde_json::to_string_pretty(&feature).unwrap_or_default();
    s.push('\n');
    s
}

/// Writes the mission in `format` (see the writers for what each contains).
pub fn write_mission(format: MissionFormat, input: &MissionInput) -> String {
    match format {
        MissionFormat::QgcPlan => to_qgc_plan(input),
        MissionFormat::Waypoints => to_mission_planner_waypoints(input),
        MissionFormat::Kml => to_kml(input),
        MissionFormat::GeoJson => to_geojson(input),
    }
}

/// [`check_mission`], then [`write_mission`].
pub fn try_write_mission(
    format: MissionFormat,
    input: &MissionInput,
) -> Result<String, MissionError> {
    check_mission(input)?;
    Ok(write_mission(format, input))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_runs_become_one_leg() {
        let s3 = 3f64.sqrt();
        // Hexagonal-grid style steps: 4 steps one way, 3 another, back on the first heading.
        let mut pts = vec![(0.0, 0.0)];
        let step_a = (30.0 * s3 / 2.0, 45.0);
        let step_b = (30.0 * s3, 0.0);
        for _ in 0..4 {
            let p = *pts.last().unwrap();
            pts.push((p.0 + step_a.0, p.1 + step_a.1));
        }
        for _ in 0..3 {
            let p = *pts.last().unwrap();
            pts.push((p.0 + step_b.0, p.1 + step_b.1));
        }
        let legs = simplify_legs(&pts);
        assert_eq!(legs, vec![pts[0], pts[4], pts[7]]);
    }

    #[test]
    fn simplify_edge_cases() {
        assert!(simplify_legs(&[]).is_empty());
        assert_eq!(simplify_legs(&[(1.0, 2.0)]), vec![(1.0, 2.0)]);
        assert_eq!(
            simplify_legs(&[(0.0, 0.0), (0.0, 0.0), (5.0, 0.0)]),
            vec![(0.0, 0.0), (5.0, 0.0)]
        );
        // A reversal is a turn.
        let back = [(0.0, 0.0), (10.0, 0.0), (5.0, 0.0)];
        assert_eq!(simplify_legs(&back), back.to_vec());
        // A right angle is kept, a nearly straight point (1e-9 rad) is not.
        let corner = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)];
        assert_eq!(simplify_legs(&corner), corner.to_vec());
        let nearly = [(0.0, 0.0), (10.0, 0.0), (20.0, 1e-8)];
        assert_eq!(simplify_legs(&nearly), vec![(0.0, 0.0), (20.0, 1e-8)]);
    }

    #[test]
    fn format_by_extension() {
        let f = |p: &str| MissionFormat::from_path(Path::new(p));
        assert_eq!(f("a.plan").unwrap(), MissionFormat::QgcPlan);
        assert_eq!(f("dir/a.WAYPOINTS").unwrap(), MissionFormat::Waypoints);
        assert_eq!(f("a.kml").unwrap(), MissionFormat::Kml);
        assert_eq!(f("a.geojson").unwrap(), MissionFormat::GeoJson);
        assert_eq!(f("a.json").unwrap(), MissionFormat::GeoJson);
        let e = f("a.txt").unwrap_err();
        assert!(e.to_string().contains("a.txt"), "{e}");
        assert!(f("noext").is_err());
    }

    #[test]
    fn mission_input_is_checked() {
        let plane = LocalTangentPlane::new(0.0, 0.0, 0.0).unwrap();
        let mut input = MissionInput {
            plane: &plane,
            points_m: &[],
            altitude_m: 50.0,
            name: "m".into(),
        };
        assert_eq!(check_mission(&input), Err(MissionError::EmptyPath));
        let bad = [(0.0, 0.0), (f64::NAN, 1.0)];
        input.points_m = &bad;
        assert!(matches!(
            try_write_mission(MissionFormat::Kml, &input),
            Err(MissionError::NonFinitePoint { index: 1, .. })
        ));
        let ok = [(0.0, 0.0)];
        input.points_m = &ok;
        input.altitude_m = -1.0;
        assert_eq!(check_mission(&input), Err(MissionError::Altitude(-1.0)));
        input.altitude_m = 10.0;
        assert!(try_write_mission(MissionFormat::GeoJson, &input).is_ok());
    }

    #[test]
    fn xml_is_escaped() {
        assert_eq!(xml_escape("a<b>&\"'"), "a&lt;b&gt;&amp;&quot;&apos;");
    }
}
