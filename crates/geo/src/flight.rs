//! Missions that fly the plan: take-off, per-waypoint altitude and speed, landing, geofences.
//!
//! [`flight_items`] turns a flight path ([`FlightPoint`]s: local metres, altitude above ground,
//! the speed of the move that reaches each point) into one MAVLink mission item sequence, and the
//! writers put that very sequence into QGroundControl's `.plan` ([`to_qgc_plan_flight`]) and the
//! `QGC WPL 110` text ([`to_waypoints_flight`]), so both formats always say the same thing.
//!
//! The sequence:
//! 1. a take-off at `O` (the first point) to the altitude of the first airborne point
//!    (`MAV_CMD_NAV_TAKEOFF` = 22; `MAV_CMD_NAV_VTOL_TAKEOFF` = 84 for a VTOL);
//! 2. `MAV_CMD_DO_CHANGE_SPEED` (178) before the first horizontal leg, and again before every
//!    waypoint whose horizontal leg has another speed (param1 speed type as QGroundControl's
//!    `SpeedSection` writes it: 1 = ground speed for a multirotor, 0 = airspeed otherwise;
//!    param2 the speed in m/s; param3 = -1, no throttle change; param4 = 0, absolute);
//!    vertical moves keep the vehicle's own climb and descent rates (ArduPilot `WPNAV_SPEED_UP`
//!    / `WPNAV_SPEED_DN`, PX4 `MPC_Z_V_AUTO_UP` / `MPC_Z_V_AUTO_DN`): no item sets them;
//! 3. one `MAV_CMD_NAV_WAYPOINT` (16) per airborne point, at its own altitude, in frame
//!    `MAV_FRAME_GLOBAL_RELATIVE_ALT` (3), with param2 the acceptance radius;
//! 4. a landing at `D` (`MAV_CMD_NAV_LAND` = 21; `MAV_CMD_NAV_VTOL_LAND` = 85 for a VTOL) or, by
//!    option, `MAV_CMD_NAV_RETURN_TO_LAUNCH` (20), which flies back to the launch point `O`.
//!
//! Leading points on the ground (`z_m = 0`, the take-off) and trailing ones (the landing) are
//! flown by items 1 and 4; a ground point between airborne ones is refused.
//!
//! **Yaw**, the same in every format: no heading is commanded. param4 of the take-off, waypoint
//! and landing items is NaN, MAVLink's "use the vehicle's yaw mode" (typically: face the next
//! waypoint), written `null` in `.plan` (JSON has no NaN; QGroundControl reads `null` as NaN) and
//! `nan` in `.waypoints` (what QGroundControl itself writes there, `QString::arg(NaN)`; pymavlink
//! reads it with `float`). ArduCopter ignores param4 of `NAV_WAYPOINT` and follows
//! `WP_YAW_BEHAVIOR`.
//!
//! **Fixed wings**: a fixed-wing take-off climbs out ahead of `O` (param1 = 15 degrees minimum
//! pitch, QGroundControl's default) and `NAV_LAND` without a landing pattern (QGroundControl's
//! `DO_LAND_START` and approach) is a straight descent to `D`: plan the approach in
//! QGroundControl, or use [`MissionEnd::ReturnToLaunch`].
//!
//! **Geofence** (`.plan` only; `.waypoints` has no fence): an inclusion polygon (by default the
//! planning area, see [`area_fence_m`]) and one exclusion polygon per no-fly zone. QGroundControl's
//! fence polygons have no altitude band, so a zone's floor and ceiling cannot be written there:
//! the exclusion is for all altitudes (stricter than the zone), and the band is kept in the
//! GeoJSON layers.
//!
//! References: MAVLink common message set (`MAV_CMD`, `MAV_FRAME`, `MAV_AUTOPILOT`, `MAV_TYPE`
//! enums), <https://mavlink.io/en/messages/common.html>; QGroundControl Dev Guide, "Plan File
//! Format"; QGroundControl source, `SpeedSection.cc`, `GeoFenceController.cc`,
//! `QGCFencePolygon.cc`, `MissionItem.cc`.

use std::fmt::Write as _;

use serde_json::{json, Value};

use crate::legs::{FlightPoint, SAME_POINT_M};
use crate::ltp::LocalTangentPlane;
use crate::mission::{
    MissionError, MissionFormat, MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_RELATIVE_ALT,
};

pub use crate::mission::MAV_CMD_NAV_WAYPOINT;
/// `MAV_CMD_NAV_RETURN_TO_LAUNCH`.
pub const MAV_CMD_NAV_RETURN_TO_LAUNCH: u16 = 20;
/// `MAV_CMD_NAV_LAND`.
pub const MAV_CMD_NAV_LAND: u16 = 21;
/// `MAV_CMD_NAV_TAKEOFF`.
pub const MAV_CMD_NAV_TAKEOFF: u16 = 22;
/// `MAV_CMD_NAV_VTOL_TAKEOFF`.
pub const MAV_CMD_NAV_VTOL_TAKEOFF: u16 = 84;
/// `MAV_CMD_NAV_VTOL_LAND`.
pub const MAV_CMD_NAV_VTOL_LAND: u16 = 85;
/// `MAV_CMD_DO_CHANGE_SPEED`.
pub const MAV_CMD_DO_CHANGE_SPEED: u16 = 178;
/// `MAV_FRAME_MISSION`: the frame of items without a position.
pub const MAV_FRAME_MISSION: u8 = 2;
/// Fixed-wing take-off minimum pitch, degrees (QGroundControl's default).
pub const FIXED_WING_TAKEOFF_PITCH_DEG: f64 = 15.0;
/// Altitudes at or below this (metres above ground) are on the ground.
pub const GROUND_Z_M: f64 = 1e-6;

/// The autopilot firmware, written as the `.plan` `firmwareType` (`MAV_AUTOPILOT`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Firmware {
    /// PX4: `MAV_AUTOPILOT_PX4` = 12.
    #[default]
    Px4,
    /// ArduPilot: `MAV_AUTOPILOT_ARDUPILOTMEGA` = 3.
    ArduPilot,
}

impl Firmware {
    /// The `MAV_AUTOPILOT` value.
    pub fn mav_autopilot(self) -> u8 {
        match self {
            Firmware::Px4 => 12,
            Firmware::ArduPilot => 3,
        }
    }
}

/// The airframe, written as the `.plan` `vehicleType` (`MAV_TYPE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Vehicle {
    /// A multirotor: `MAV_TYPE_QUADROTOR` = 2.
    #[default]
    Multirotor,
    /// A fixed wing: `MAV_TYPE_FIXED_WING` = 1.
    FixedWing,
    /// A VTOL with separate hover and cruise rotors (a quad-plane): `MAV_TYPE_VTOL_FIXEDROTOR` = 22.
    Vtol,
}

impl Vehicle {
    /// The `MAV_TYPE` value.
    pub fn mav_type(self) -> u8 {
        match self {
            Vehicle::Multirotor => 2,
            Vehicle::FixedWing => 1,
            Vehicle::Vtol => 22,
        }
    }

    /// `DO_CHANGE_SPEED` param1 as QGroundControl writes it: 1 (ground speed) for a multirotor,
    /// 0 (airspeed) otherwise.
    pub fn speed_type(self) -> f64 {
        match self {
            Vehicle::Multirotor => 1.0,
            Vehicle::FixedWing | Vehicle::Vtol => 0.0,
        }
    }
}

/// How the mission ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MissionEnd {
    /// Land at `D` (the last point).
    #[default]
    Land,
    /// Return to the launch point `O` and land there.
    ReturnToLaunch,
}

/// Choices of the mission writers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionOptions {
    /// `.plan` `firmwareType`.
    pub firmware: Firmware,
    /// `.plan` `vehicleType`; also picks the take-off and landing commands and the speed type.
    pub vehicle: Vehicle,
    /// Land at `D` or return to launch.
    pub end: MissionEnd,
    /// `NAV_WAYPOINT` param2, metres; see [`crate::legs::acceptance_radius_m`] for the rule from
    /// the AU size. 0 lets the autopilot use its default.
    pub acceptance_radius_m: f64,
}

impl Default for MissionOptions {
    /// PX4, multirotor, land at `D`, acceptance radius 0 (the autopilot's default).
    fn default() -> Self {
        MissionOptions {
            firmware: Firmware::Px4,
            vehicle: Vehicle::Multirotor,
            end: MissionEnd::Land,
            acceptance_radius_m: 0.0,
        }
    }
}

/// A no-fly zone: a simple polygon in local metres and its optional altitude band.
#[derive(Debug, Clone, PartialEq)]
pub struct NoFlyZone {
    /// The zone's name, written where the format has one.
    pub name: String,
    /// Vertices in local metres (at least 3; the ring need not be closed).
    pub polygon_m: Vec<(f64, f64)>,
    /// Lowest altitude of the zone above ground, metres (`None`: from the ground).
    pub floor_m: Option<f64>,
    /// Highest altitude of the zone above ground, metres (`None`: unlimited).
    pub ceiling_m: Option<f64>,
}

/// A flight to write.
#[derive(Debug, Clone)]
pub struct FlightMission<'a> {
    /// The scenario's plane (origin = south-west corner; its altitude is the ground's, AMSL).
    pub plane: &'a LocalTangentPlane,
    /// The flight in order, `O` first, `D` last (typically merged with
    /// [`crate::legs::merge_legs`]).
    pub points: &'a [FlightPoint],
    /// Mission name, written where the format has one.
    pub name: String,
    /// Inclusion geofence in local metres (`None`: none written); see [`area_fence_m`].
    pub fence_m: Option<Vec<(f64, f64)>>,
    /// No-fly zones, written as exclusion geofences.
    pub no_fly: &'a [NoFlyZone],
}

/// The inclusion fence of a planning area `[0, width_m] x [0, height_m]` grown by `margin_m` on
/// every side, counter-clockwise from the south-west corner.
///
/// Rule: with `margin_m` = the AU circumradius `a`, every AU hexagon (centre inside the area,
/// reaching `a` east-west and `a sqrt(3)/2` north-south) lies inside the fence.
pub fn area_fence_m(width_m: f64, height_m: f64, margin_m: f64) -> Vec<(f64, f64)> {
    let m = margin_m;
    vec![
        (-m, -m),
        (width_m + m, -m),
        (width_m + m, height_m + m),
        (-m, height_m + m),
    ]
}

/// One MAVLink mission item (`MISSION_ITEM_INT` fields), positions already geodetic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionItem {
    /// `MAV_CMD`.
    pub command: u16,
    /// `MAV_FRAME`.
    pub frame: u8,
    /// param1-4 (NaN = unset, e.g. yaw); param5-7 latitude (deg), longitude (deg), altitude (m,
    /// above home in frame 3), 0 for items without a position.
    pub params: [f64; 7],
    /// Whether the item has a position (a navigation item).
    pub has_position: bool,
}

fn check_text(field: &str, text: &str) -> Result<(), MissionError> {
    if let Some(c) = text.chars().find(|&c| crate::gis::xml_forbidden(c)) {
        return Err(MissionError::Text {
            field: field.to_string(),
            code: c as u32,
        });
    }
    Ok(())
}

fn check_polygon(field: &str, poly: &[(f64, f64)]) -> Result<(), MissionError> {
    if poly.len() < 3 {
        return Err(MissionError::Polygon {
            field: field.to_string(),
            reason: format!("{} vertices, at least 3 needed", poly.len()),
        });
    }
    if let Some(i) = poly
        .iter()
        .position(|v| !(v.0.is_finite() && v.1.is_finite()))
    {
        return Err(MissionError::Polygon {
            field: field.to_string(),
            reason: format!("vertex {i} is not finite"),
        });
    }
    Ok(())
}

/// Checks a flight: points finite, altitudes >= 0, speeds > 0 and finite after the first point,
/// at least one airborne point and no ground point between airborne ones; fence and zone polygons
/// of at least 3 finite vertices, zone floors below ceilings; names without XML-forbidden control
/// characters; an acceptance radius finite and >= 0.
///
/// # Errors
/// The [`MissionError`] naming the first bad field.
pub fn check_flight(m: &FlightMission, opts: &MissionOptions) -> Result<(), MissionError> {
    if m.points.is_empty() {
        return Err(MissionError::EmptyPath);
    }
    for (index, p) in m.points.iter().enumerate() {
        if !(p.x_m.is_finite() && p.y_m.is_finite()) {
            return Err(MissionError::NonFinitePoint {
                index,
                x_m: p.x_m,
                y_m: p.y_m,
            });
        }
        if !(p.z_m.is_finite() && p.z_m >= 0.0) {
            return Err(MissionError::PointAltitude { index, z_m: p.z_m });
        }
        if index > 0 && !(p.speed_m_per_s.is_finite() && p.speed_m_per_s > 0.0) {
            return Err(MissionError::Speed {
                index,
                speed_m_per_s: p.speed_m_per_s,
            });
        }
    }
    let (first, last) = airborne_span(m.points).ok_or(MissionError::NoAirbornePoint)?;
    if let Some(i) = (first..=last).find(|&i| m.points[i].z_m <= GROUND_Z_M) {
        return Err(MissionError::GroundPointMidPath { index: i });
    }
    if let Some(f) = &m.fence_m {
        check_polygon("fence_m", f)?;
    }
    for (i, z) in m.no_fly.iter().enumerate() {
        check_polygon(&format!("no_fly[{i}].polygon_m"), &z.polygon_m)?;
        check_text(&format!("no_fly[{i}].name"), &z.name)?;
        for (what, v) in [("floor_m", z.floor_m), ("ceiling_m", z.ceiling_m)] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(MissionError::Polygon {
                        field: format!("no_fly[{i}].{what}"),
                        reason: format!("{v} m must be finite and >= 0"),
                    });
                }
            }
        }
        if let (Some(lo), Some(hi)) = (z.floor_m, z.ceiling_m) {
            if lo >= hi {
                return Err(MissionError::Polygon {
                    field: format!("no_fly[{i}].floor_m"),
                    reason: format!("floor {lo} m must be below the ceiling {hi} m"),
                });
            }
        }
    }
    check_text("name", &m.name)?;
    if !(opts.acceptance_radius_m.is_finite() && opts.acceptance_radius_m >= 0.0) {
        return Err(MissionError::AcceptanceRadius(opts.acceptance_radius_m));
    }
    Ok(())
}

/// First and last airborne point.
fn airborne_span(points: &[FlightPoint]) -> Option<(usize, usize)> {
    let first = points.iter().position(|p| p.z_m > GROUND_Z_M)?;
    let last = points.iter().rposition(|p| p.z_m > GROUND_Z_M)?;
    Some((first, last))
}

/// The mission item sequence of a flight (see the module docs), home excluded.
///
/// # Errors
/// As [`check_flight`].
pub fn flight_items(
    m: &FlightMission,
    opts: &MissionOptions,
) -> Result<Vec<MissionItem>, MissionError> {
    check_flight(m, opts)?;
    let pts = m.points;
    let (first, last) = airborne_span(pts).ok_or(MissionError::NoAirbornePoint)?;
    let geo = |p: &FlightPoint| m.plane.to_geodetic(p.x_m, p.y_m);
    let nan = f64::NAN;
    let mut items = Vec::new();
    let (olat, olon) = geo(&pts[0]);
    let (takeoff_cmd, p1) = match opts.vehicle {
        Vehicle::Multirotor => (MAV_CMD_NAV_TAKEOFF, 0.0),
        Vehicle::FixedWing => (MAV_CMD_NAV_TAKEOFF, FIXED_WING_TAKEOFF_PITCH_DEG),
        Vehicle::Vtol => (MAV_CMD_NAV_VTOL_TAKEOFF, 0.0),
    };
    items.push(MissionItem {
        command: takeoff_cmd,
        frame: MAV_FRAME_GLOBAL_RELATIVE_ALT,
        params: [p1, 0.0, 0.0, nan, olat, olon, pts[first].z_m],
        has_position: true,
    });
    let mut speed: Option<f64> = None;
    for i in first..=last {
        let p = &pts[i];
        if i > 0 {
            let q = &pts[i - 1];
            let horizontal = (p.x_m - q.x_m).hypot(p.y_m - q.y_m) >= SAME_POINT_M;
            if horizontal && speed != Some(p.speed_m_per_s) {
                speed = Some(p.speed_m_per_s);
                items.push(MissionItem {
                    command: MAV_CMD_DO_CHANGE_SPEED,
                    frame: MAV_FRAME_MISSION,
                    params: [
                        opts.vehicle.speed_type(),
                        p.speed_m_per_s,
                        -1.0,
                        0.0,
                        0.0,
                        0.0,
                        0.0,
                    ],
                    has_position: false,
                });
            }
        }
        let (lat, lon) = geo(p);
        items.push(MissionItem {
            command: MAV_CMD_NAV_WAYPOINT,
            frame: MAV_FRAME_GLOBAL_RELATIVE_ALT,
            params: [0.0, opts.acceptance_radius_m, 0.0, nan, lat, lon, p.z_m],
            has_position: true,
        });
    }
    match opts.end {
        MissionEnd::Land => {
            let (dlat, dlon) = geo(&pts[pts.len() - 1]);
            let cmd = if opts.vehicle == Vehicle::Vtol {
                MAV_CMD_NAV_VTOL_LAND
            } else {
                MAV_CMD_NAV_LAND
            };
            items.push(MissionItem {
                command: cmd,
                frame: MAV_FRAME_GLOBAL_RELATIVE_ALT,
                params: [0.0, 0.0, 0.0, nan, dlat, dlon, 0.0],
                has_position: true,
            });
        }
        MissionEnd::ReturnToLaunch => items.push(MissionItem {
            command: MAV_CMD_NAV_RETURN_TO_LAUNCH,
            frame: MAV_FRAME_MISSION,
            params: [0.0; 7],
            has_position: false,
        }),
    }
    Ok(items)
}

/// The speed of the first horizontal leg (the mission's first `DO_CHANGE_SPEED`), if any.
fn first_speed(items: &[MissionItem]) -> Option<f64> {
    items
        .iter()
        .find(|it| it.command == MAV_CMD_DO_CHANGE_SPEED)
        .map(|it| it.params[1])
}

fn json_num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// QGroundControl `.plan` JSON (file version 1, mission version 2) of the flight: the items of
/// [`flight_items`] as `SimpleItem`s (`doJumpId` from 1), `plannedHomePosition` at `O` on the
/// ground (AMSL = the plane's origin altitude), `firmwareType` and `vehicleType` from `opts`,
/// `cruiseSpeed` and `hoverSpeed` both the speed of the first horizontal leg (QGroundControl's
/// time estimate uses `hoverSpeed` for multirotors and `cruiseSpeed` for fixed wings, then follows
/// the `DO_CHANGE_SPEED` items), and the `geoFence` (version 2) with the inclusion fence and the
/// no-fly zones as exclusion polygons (`[lat, lon]` vertices, QGroundControl's
/// `QGCFencePolygon` version 1).
///
/// # Errors
/// As [`check_flight`].
pub fn to_qgc_plan_flight(
    m: &FlightMission,
    opts: &MissionOptions,
) -> Result<String, MissionError> {
    let items = flight_items(m, opts)?;
    let speed = first_speed(&items).unwrap_or(m.points[m.points.len() - 1].speed_m_per_s);
    let json_items: Vec<Value> = items
        .iter()
        .enumerate()
        .map(|(i, it)| {
            let params: Vec<Value> = it.params.iter().map(|&v| json_num(v)).collect();
            let mut o = json!({
                "autoContinue": true,
                "command": it.command,
                "doJumpId": i + 1,
                "frame": it.frame,
                "params": params,
                "type": "SimpleItem"
            });
            if it.has_position {
                o["AMSLAltAboveTerrain"] = Value::Null;
                o["Altitude"] = json!(it.params[6]);
                o["AltitudeMode"] = json!(1);
            }
            o
        })
        .collect();
    let ring = |poly: &[(f64, f64)]| -> Vec<Value> {
        poly.iter()
            .map(|&(x, y)| {
                let (lat, lon) = m.plane.to_geodetic(x, y);
                json!([lat, lon])
            })
            .collect()
    };
    let mut polygons = Vec::new();
    if let Some(f) = &m.fence_m {
        polygons.push(json!({ "inclusion": true, "polygon": ring(f), "version": 1 }));
    }
    for z in m.no_fly {
        polygons.push(json!({ "inclusion": false, "polygon": ring(&z.polygon_m), "version": 1 }));
    }
    let (olat, olon) = m.plane.to_geodetic(m.points[0].x_m, m.points[0].y_m);
    let plan = json!({
        "fileType": "Plan",
        "geoFence": { "circles": [], "polygons": polygons, "version": 2 },
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": speed,
            "firmwareType": opts.firmware.mav_autopilot(),
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": speed,
            "items": json_items,
            "plannedHomePosition": [olat, olon, m.plane.origin_alt_m()],
            "vehicleType": opts.vehicle.mav_type(),
            "version": 2
        },
        "rallyPoints": { "points": [], "version": 2 },
        "version": 1
    });
    let mut s = serde_json::to_string_pretty(&plan).unwrap_or_default();
    s.push('\n');
    Ok(s)
}

fn wpl_num(v: f64) -> String {
    if v.is_nan() {
        "nan".to_string()
    } else {
        format!("{v}")
    }
}

/// Mission Planner / MAVLink plain text (`QGC WPL 110`) of the flight: line 0 is home at `O`
/// (frame 0, ground altitude AMSL, command 16), then the items of [`flight_items`], tab-separated
/// `index current frame command p1 p2 p3 p4 lat lon alt autocontinue`. NaN (unset yaw) is written
/// `nan`. No geofence (the format has none).
///
/// # Errors
/// As [`check_flight`].
pub fn to_waypoints_flight(
    m: &FlightMission,
    opts: &MissionOptions,
) -> Result<String, MissionError> {
    let items = flight_items(m, opts)?;
    let (olat, olon) = m.plane.to_geodetic(m.points[0].x_m, m.points[0].y_m);
    let mut s = String::from("QGC WPL 110\n");
    let _ = writeln!(
        s,
        "0\t1\t{MAV_FRAME_GLOBAL}\t{MAV_CMD_NAV_WAYPOINT}\t0\t0\t0\t0\t{olat}\t{olon}\t{}\t1",
        m.plane.origin_alt_m()
    );
    for (i, it) in items.iter().enumerate() {
        let p: Vec<String> = it.params.iter().map(|&v| wpl_num(v)).collect();
        let _ = writeln!(
            s,
            "{}\t0\t{}\t{}\t{}\t1",
            i + 1,
            it.frame,
            it.command,
            p.join("\t")
        );
    }
    Ok(s)
}

/// Writes the flight in `format`: `.plan` and `.waypoints` as above, KML and GeoJSON through
/// [`crate::gis::path_kml`] and [`crate::gis::path_geojson`] (3-D, with `O` and `D` as named
/// points and the no-fly zones).
///
/// # Errors
/// As [`check_flight`].
pub fn write_flight_mission(
    format: MissionFormat,
    m: &FlightMission,
    opts: &MissionOptions,
) -> Result<String, MissionError> {
    match format {
        MissionFormat::QgcPlan => to_qgc_plan_flight(m, opts),
        MissionFormat::Waypoints => to_waypoints_flight(m, opts),
        MissionFormat::Kml => {
            check_flight(m, opts)?;
            crate::gis::path_kml(m)
        }
        MissionFormat::GeoJson => {
            check_flight(m, opts)?;
            crate::gis::path_geojson(m)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane() -> LocalTangentPlane {
        LocalTangentPlane::new(45.0, 10.0, 100.0).unwrap()
    }

    fn flight() -> Vec<FlightPoint> {
        vec![
            FlightPoint::new(0.0, 0.0, 0.0, 0.0),
            FlightPoint::new(0.0, 0.0, 30.0, 2.0),
            FlightPoint::new(100.0, 0.0, 30.0, 10.0),
            FlightPoint::new(200.0, 0.0, 30.0, 10.0),
            FlightPoint::new(200.0, 0.0, 60.0, 2.0),
            FlightPoint::new(300.0, 100.0, 60.0, 7.0),
            FlightPoint::new(300.0, 100.0, 0.0, 1.5),
        ]
    }

    fn mission<'a>(plane: &'a LocalTangentPlane, pts: &'a [FlightPoint]) -> FlightMission<'a> {
        FlightMission {
            plane,
            points: pts,
            name: "t".into(),
            fence_m: Some(area_fence_m(400.0, 200.0, 10.0)),
            no_fly: &[],
        }
    }

    #[test]
    fn items_take_off_change_speed_and_land() {
        let (p, pts) = (plane(), flight());
        let items = flight_items(&mission(&p, &pts), &MissionOptions::default()).unwrap();
        let cmds: Vec<u16> = items.iter().map(|i| i.command).collect();
        assert_eq!(cmds, vec![22, 16, 178, 16, 16, 16, 178, 16, 21]);
        assert_eq!(items[0].params[6], 30.0, "take-off to the first altitude");
        assert_eq!(items[2].params[..4], [1.0, 10.0, -1.0, 0.0]);
        assert_eq!(items[6].params[1], 7.0);
        let alts: Vec<f64> = items
            .iter()
            .filter(|i| i.command == 16)
            .map(|i| i.params[6])
            .collect();
        assert_eq!(alts, vec![30.0, 30.0, 30.0, 60.0, 60.0]);
        for it in items.iter().filter(|i| i.has_position) {
            assert!(it.params[3].is_nan(), "yaw unset");
        }
        let rtl = MissionOptions {
            end: MissionEnd::ReturnToLaunch,
            vehicle: Vehicle::Vtol,
            ..MissionOptions::default()
        };
        let items = flight_items(&mission(&p, &pts), &rtl).unwrap();
        assert_eq!(items[0].command, MAV_CMD_NAV_VTOL_TAKEOFF);
        assert_eq!(items.last().unwrap().command, MAV_CMD_NAV_RETURN_TO_LAUNCH);
        assert_eq!(items[2].params[0], 0.0, "airspeed for a VTOL");
    }

    #[test]
    fn enums_map_to_mavlink() {
        assert_eq!(Firmware::Px4.mav_autopilot(), 12);
        assert_eq!(Firmware::ArduPilot.mav_autopilot(), 3);
        assert_eq!(Vehicle::Multirotor.mav_type(), 2);
        assert_eq!(Vehicle::FixedWing.mav_type(), 1);
        assert_eq!(Vehicle::Vtol.mav_type(), 22);
    }

    #[test]
    fn bad_flights_are_refused() {
        let p = plane();
        let mut pts = flight();
        pts[3].z_m = 0.0;
        let e = flight_items(&mission(&p, &pts), &MissionOptions::default()).unwrap_err();
        assert_eq!(e, MissionError::GroundPointMidPath { index: 3 });
        let ground = [FlightPoint::new(0.0, 0.0, 0.0, 1.0)];
        assert_eq!(
            check_flight(&mission(&p, &ground), &MissionOptions::default()),
            Err(MissionError::NoAirbornePoint)
        );
        let mut pts = flight();
        pts[2].speed_m_per_s = f64::NAN;
        let e = check_flight(&mission(&p, &pts), &MissionOptions::default()).unwrap_err();
        assert!(e.to_string().contains("points[2].speed_m_per_s"), "{e}");
        let pts = flight();
        let mut m = mission(&p, &pts);
        m.name = "a\u{1}b".into();
        assert!(check_flight(&m, &MissionOptions::default())
            .unwrap_err()
            .to_string()
            .contains("name"));
        let zones = [NoFlyZone {
            name: "z".into(),
            polygon_m: vec![(0.0, 0.0), (1.0, 0.0)],
            floor_m: None,
            ceiling_m: None,
        }];
        let mut m = mission(&p, &pts);
        m.no_fly = &zones;
        let e = check_flight(&m, &MissionOptions::default()).unwrap_err();
        assert!(e.to_string().contains("no_fly[0].polygon_m"), "{e}");
        let opts = MissionOptions {
            acceptance_radius_m: -1.0,
            ..MissionOptions::default()
        };
        assert!(check_flight(&mission(&p, &pts), &opts).is_err());
    }

    #[test]
    fn waypoints_write_nan_yaw() {
        let (p, pts) = (plane(), flight());
        let text = to_waypoints_flight(&mission(&p, &pts), &MissionOptions::default()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "QGC WPL 110");
        let takeoff: Vec<&str> = lines[2].split('\t').collect();
        assert_eq!(takeoff[3], "22");
        assert_eq!(takeoff[7], "nan");
        let speed: Vec<&str> = lines[4].split('\t').collect();
        assert_eq!((speed[2], speed[3], speed[5]), ("2", "178", "10"));
    }
}
