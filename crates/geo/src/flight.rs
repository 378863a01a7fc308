//! Missions that fly the plan: take-off, per-waypoint altitude and speed, climb and descent
//! rates, landing (with a fixed-wing approach) or return to launch, geofences, and the firmware
//! parameters the mission relies on.
//!
//! [`plan_flight`] turns a flight path ([`FlightPoint`]s: local metres, altitude above ground,
//! the speed of the move that reaches each point) into one MAVLink mission item sequence plus
//! what goes beside it (the zones left out of the fence, the parameters to set), and the writers
//! put that very sequence into QGroundControl's `.plan` ([`to_qgc_plan_flight`]) and the
//! `QGC WPL 110` text ([`to_waypoints_flight`]), so both formats always say the same thing.
//!
//! The sequence:
//! 1. a take-off at `O` (`MAV_CMD_NAV_TAKEOFF` = 22; `MAV_CMD_NAV_VTOL_TAKEOFF` = 84 for a VTOL,
//!    which climbs in hover and then transitions to forward flight by itself, see **VTOL
//!    transitions**) to the top of the path's first climb at `O`: the points of that climb are
//!    flown by the take-off and are not repeated as waypoints (a fixed-wing would turn back to the
//!    launch point);
//! 2. `MAV_CMD_DO_CHANGE_SPEED` (178) before the first horizontal leg, and again before every
//!    waypoint whose horizontal leg has another speed (param1 speed type as QGroundControl's
//!    `SpeedSection` writes it: 1 = ground speed for a multirotor, 0 = airspeed otherwise;
//!    param2 the speed in m/s; param3 = -1, no throttle change; param4 = 0, absolute). On
//!    ArduPilot multirotors (ArduCopter `ModeAuto::do_change_speed`: type 2 sets
//!    `wp_nav->set_speed_up`, type 3 `set_speed_down`) the climb and descent rates are items too:
//!    type 2 before the take-off and before a climb, type 3 before a descent and before the
//!    landing, each only where the rate changes. PX4 (`MPC_Z_V_AUTO_UP`, `MPC_Z_V_AUTO_DN`) and
//!    ArduPlane (which ignores types 2 and 3) take them from parameters, listed in
//!    [`FlightPlan::parameters`]. A `DO_` item between two waypoints runs when the vehicle
//!    leaves the first of them on both firmwares (ArduPilot `AP_Mission::advance_current_nav_cmd`
//!    starts the `DO_` items it passes on its way to the next navigation item);
//! 3. one `MAV_CMD_NAV_WAYPOINT` (16) per airborne point, at its own altitude, in frame
//!    `MAV_FRAME_GLOBAL_RELATIVE_ALT` (3: metres above home, home on the ground at `O`), with
//!    param2 the acceptance radius;
//! 4. a landing at `D` (`MAV_CMD_NAV_LAND` = 21; `MAV_CMD_NAV_VTOL_LAND` = 85 for a VTOL, which
//!    flies to `D` in forward flight and transitions back to hover by itself) or, by option, `MAV_CMD_NAV_RETURN_TO_LAUNCH` (20), which flies back to the
//!    launch point `O` in a straight line at the last waypoint's altitude, raised to 10 m above
//!    the ceiling of a zone that line would cross ([`RTL_CLEARANCE_M`]; `RTL_RETURN_ALT` /
//!    `RTL_ALT` set to it); a zone it cannot clear below the maximum altitude refuses the return
//!    ([`MissionError::ReturnThroughZone`]).
//!
//! **Fixed-wing landing** (PX4 `FeasibilityChecker::checkFixedWindLandApproach` and
//! `checkFixedWingLanding`): `MAV_CMD_DO_LAND_START` (189), an approach waypoint, then
//! `NAV_LAND`. The approach starts at the altitude `h` of the leg that reaches `D`, a horizontal
//! distance `L = h / tan(slope)` from `D` (`slope` = [`MissionOptions::landing_slope_deg`], PX4's
//! `FW_LND_ANG`, default 5 degrees), so the glide slope is exactly the vehicle's setting. The
//! approach waypoint lies on the straight line from the last waypoint at least `L` from `D`
//! (the waypoints nearer `D` are dropped); that line must stay inside the planned AUs or else
//! inside the inclusion fence, and cross no no-fly zone below `h`. When no waypoint is that far,
//! the approach is the straight-in extension of the last leg, `L` behind `D`, if it lies inside
//! the fence. Otherwise the mission is refused ([`MissionError::NoRoomForApproach`]).
//!
//! Leading points on the ground (`z_m = 0`, the take-off) and trailing ones (the landing) are
//! flown by items 1 and 4; a ground point between airborne ones is refused.
//!
//! **VTOL transitions**: a VTOL mission has no `MAV_CMD_DO_VTOL_TRANSITION` (3000) item, because
//! neither firmware expects one around its VTOL take-off and landing:
//! - PX4, `src/modules/navigator/mission.cpp`, `Mission::handleTakeoff`: a `NAV_VTOL_TAKEOFF`
//!   climbs in multicopter mode (`WORK_ITEM_TYPE_CLIMB`), turns towards the item's position
//!   (`WORK_ITEM_TYPE_ALIGN_HEADING`), then issues the transition to fixed-wing itself
//!   (`set_vtol_transition_item(..., VEHICLE_VTOL_STATE_FW)`) and flies on as a fixed-wing.
//!   `Mission::handleLanding`: a `NAV_VTOL_LAND` first flies to the landing point as a fixed-wing
//!   (`WORK_ITEM_TYPE_MOVE_TO_LAND`, `vtol_back_transition`), then issues the back-transition
//!   (`set_vtol_transition_item(..., VEHICLE_VTOL_STATE_MC)`), then descends. A
//!   `DO_VTOL_TRANSITION` item is only needed to change mode between waypoints
//!   (`Mission::handleVtolTransition`), which these missions never do. The feasibility check
//!   (`src/modules/navigator/MissionFeasibility/FeasibilityChecker.cpp`, `doVtolChecks` ->
//!   `checkFixedWingLanding`) asks of a VTOL only that a `DO_LAND_START` come before the item
//!   before the landing; its glide-slope check is for fixed-wings only.
//! - ArduPlane, `ArduPlane/quadplane.cpp`: `QuadPlane::in_vtol_auto` is true while the current
//!   navigation command is `NAV_VTOL_TAKEOFF` or `NAV_VTOL_LAND` (or after a
//!   `DO_VTOL_TRANSITION` to `MAV_VTOL_STATE_MC`, which sets `auto_state.vtol_mode` for every
//!   later waypoint, `QuadPlane::handle_do_vtol_transition`); `QuadPlane::verify_vtol_takeoff`
//!   ends the take-off at its altitude and starts the forward transition
//!   (`TRANSITION_AIRSPEED_WAIT`), so the next `NAV_WAYPOINT` is flown as a fixed-wing
//!   (`ArduPlane/commands_logic.cpp`, `Plane::start_command` / `verify_command` hand both VTOL
//!   commands to the quad-plane). `NAV_VTOL_LAND` runs the quad-plane's landing controller
//!   (`QuadPlane::do_vtol_land`, `vtol_position_controller`), which slows down and transitions
//!   back on its own. A `DO_VTOL_TRANSITION` to hover before the landing would make ArduPlane fly
//!   the last legs in hover, away from the planned speeds.
//!
//! So every waypoint of a VTOL mission is flown in forward flight, as planned.
//!
//! **Yaw**, the same in every format: no heading is commanded. param4 of the take-off, waypoint
//! and landing items is NaN, MAVLink's "use the vehicle's yaw mode" (typically: face the next
//! waypoint), written `null` in `.plan` (JSON has no NaN; QGroundControl reads `null` as NaN) and
//! `nan` in `.waypoints` (what QGroundControl itself writes there, `QString::arg(NaN)`; pymavlink
//! reads it with `float`). NaN appears nowhere else. ArduCopter ignores param4 of `NAV_WAYPOINT`
//! and follows `WP_YAW_BEHAVIOR`.
//!
//! **Coordinates**: MAVLink carries latitude and longitude as integers of 1e-7 degrees
//! (`MISSION_ITEM_INT`). Each is rounded to that grid, `k = round(deg * 1e7)`, and written with
//! 8 decimals as `(10 k + sign(k)) / 1e8`: a tenth of a unit away from zero, so that a reader that
//! truncates (`int(deg * 1e7)`, as MAVProxy does) and one that rounds (MAVSDK) both get `k` back
//! ([`mavlink_deg`]). The offset is 1e-8 degrees, about a millimetre.
//!
//! **Geofence** (`.plan` only; `.waypoints` has no fence): an inclusion polygon (by default the
//! planning area, see [`area_fence_m`]) and one exclusion polygon per no-fly zone that the flight
//! never passes over. QGroundControl's fence polygons have no altitude band, so an exclusion is
//! for all altitudes: a zone the path overflies above its ceiling (or under its floor) is left out
//! of the fence and listed in [`FlightPlan::unfenced`] ("not fenced: stadium, overflown at 120 m
//! above its 100 m ceiling"). The altitude limit is a parameter (ArduPilot `FENCE_ALT_MAX` with
//! `FENCE_TYPE` = 5, altitude and polygon; PX4 `GF_MAX_VER_DIST`).
//!
//! References: MAVLink common message set (`MAV_CMD`, `MAV_FRAME`, `MAV_AUTOPILOT`, `MAV_TYPE`,
//! `SPEED_TYPE` enums), <https://mavlink.io/en/messages/common.html>; QGroundControl Dev Guide,
//! "Plan File Format"; QGroundControl source, `SpeedSection.cc`, `GeoFenceController.cc`,
//! `QGCFencePolygon.cc`, `MissionItem.cc`; PX4 `FeasibilityChecker.cpp`; ArduPilot
//! `AP_Mission.cpp`, `ArduCopter/mode_auto.cpp`, `ArduPlane/commands_logic.cpp`.

use std::fmt::Write as _;

use serde_json::{json, Value};

use crate::legs::{segment_inside, FlightPoint, SAME_POINT_M};
use crate::mission::{
    FlightMission, MissionError, MissionFormat, NoFlyZone, MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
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
/// `MAV_CMD_DO_VTOL_TRANSITION`: never written (see **VTOL transitions** in the module docs).
pub const MAV_CMD_DO_VTOL_TRANSITION: u16 = 3000;
/// `MAV_CMD_DO_LAND_START`: the start of a landing sequence.
pub const MAV_CMD_DO_LAND_START: u16 = 189;
/// `MAV_FRAME_MISSION`: the frame of items without a position.
pub const MAV_FRAME_MISSION: u8 = 2;
/// `SPEED_TYPE_CLIMB_SPEED` (`DO_CHANGE_SPEED` param1).
pub const SPEED_TYPE_CLIMB: f64 = 2.0;
/// `SPEED_TYPE_DESCENT_SPEED` (`DO_CHANGE_SPEED` param1).
pub const SPEED_TYPE_DESCENT: f64 = 3.0;
/// Fixed-wing take-off minimum pitch, degrees (QGroundControl's default).
pub const FIXED_WING_TAKEOFF_PITCH_DEG: f64 = 15.0;
/// Default steepest glide slope of a fixed-wing landing, degrees (PX4's `FW_LND_ANG` default).
pub const DEFAULT_LANDING_SLOPE_DEG: f64 = 5.0;
/// Steepest glide slope accepted, degrees.
pub const MAX_LANDING_SLOPE_DEG: f64 = 45.0;
/// Highest origin latitude, degrees (east and north are undefined at the poles).
pub const MAX_ORIGIN_LAT_DEG: f64 = 89.0;
/// Height above a zone's ceiling at which a return to launch crosses it, m.
pub const RTL_CLEARANCE_M: f64 = 10.0;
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
    /// Glide slope of a fixed-wing landing approach, degrees, in (0, 45] (PX4 `FW_LND_ANG`).
    pub landing_slope_deg: f64,
}

impl Default for MissionOptions {
    /// PX4, multirotor, land at `D`, acceptance radius 0 (the autopilot's default), a 5 degree
    /// landing slope.
    fn default() -> Self {
        MissionOptions {
            firmware: Firmware::Px4,
            vehicle: Vehicle::Multirotor,
            end: MissionEnd::Land,
            acceptance_radius_m: 0.0,
            landing_slope_deg: DEFAULT_LANDING_SLOPE_DEG,
        }
    }
}

/// The inclusion fence of a planning area `[0, width_m] x [0, height_m]` grown by `margin_m` on
/// every side, counter-clockwise from the south-west corner.
///
/// Rule: with `margin_m` = how far the AUs reach beyond the area (`a` when the AUs are the
/// hexagons whose centre is in the area, `2 a` when they cover it, a centre up to `a` outside),
/// every AU hexagon lies inside the fence.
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
    /// above home in frame 3), 0 for items without a position. Latitude and longitude are
    /// written as [`mavlink_deg`] gives them.
    pub params: [f64; 7],
    /// Whether the item has a position (a navigation item).
    pub has_position: bool,
}

/// A zone left out of the exclusion fence because the flight passes over (or under) it.
#[derive(Debug, Clone, PartialEq)]
pub struct UnfencedZone {
    /// The zone's name.
    pub name: String,
    /// Lowest altitude at which the flight passes over the zone's footprint, m above ground.
    pub altitude_m: f64,
    /// Its ceiling, if the flight passes above it.
    pub ceiling_m: Option<f64>,
    /// Its floor, if the flight passes below it.
    pub floor_m: Option<f64>,
}

impl std::fmt::Display for UnfencedZone {
    /// `not fenced: stadium, overflown at 120 m above its 100 m ceiling`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.ceiling_m, self.floor_m) {
            (Some(c), _) if self.altitude_m > c => write!(
                f,
                "not fenced: {}, overflown at {} m above its {} m ceiling",
                self.name, self.altitude_m, c
            ),
            (_, Some(fl)) => write!(
                f,
                "not fenced: {}, flown under at {} m below its {} m floor",
                self.name, self.altitude_m, fl
            ),
            _ => write!(
                f,
                "not fenced: {}, crossed at {} m",
                self.name, self.altitude_m
            ),
        }
    }
}

/// A firmware parameter the mission relies on, to be set on the vehicle beside the upload.
#[derive(Debug, Clone, PartialEq)]
pub struct FirmwareParameter {
    /// The parameter's name, e.g. `MPC_Z_V_AUTO_UP`.
    pub name: &'static str,
    /// Its value in the parameter's own unit.
    pub value: f64,
    /// What it does here.
    pub why: &'static str,
}

/// A mission and what goes beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightPlan {
    /// The items, home excluded.
    pub items: Vec<MissionItem>,
    /// Indices into [`FlightMission::no_fly`] of the zones written as exclusion fences.
    pub fenced: Vec<usize>,
    /// The zones left out of the fence, and why.
    pub unfenced: Vec<UnfencedZone>,
    /// Parameters to set for the vehicle to fly the mission as planned.
    pub parameters: Vec<FirmwareParameter>,
    /// The fixed-wing approach waypoint in local metres `(x, y, z)`, if there is one.
    pub approach_m: Option<(f64, f64, f64)>,
    /// Whether that approach stays inside the planned AUs (otherwise inside the fence only).
    pub approach_inside_aus: bool,
    /// Home's altitude above the datum when the items are in `MAV_FRAME_GLOBAL` over an
    /// elevation model ([`crate::altitude::to_amsl`]); `None`: the plane's origin altitude.
    pub home_alt_m: Option<f64>,
}

/// A latitude or longitude as a MAVLink reader should read it: rounded to the `1e-7` degree
/// grid of `MISSION_ITEM_INT`, `k = round(deg * 1e7)`, then moved a tenth of a unit away from
/// zero, `(10 k + sign(k)) / 1e8` (8 decimals), so that truncating and rounding readers both get
/// `k`. `sign(0)` is taken as +1.
pub fn mavlink_deg(deg: f64) -> f64 {
    let k = (deg * 1e7).round();
    let s = if k < 0.0 { -1.0 } else { 1.0 };
    (10.0 * k + s) / 1e8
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

/// Checks a flight: an origin within 89 degrees of the equator; points finite, altitudes >= 0,
/// speeds > 0 and finite after the first point, at least one airborne point and no ground point
/// between airborne ones; fence and zone polygons of at least 3 finite vertices, zone floors below
/// ceilings; names without XML-forbidden control characters; an acceptance radius finite and
/// >= 0; a landing slope in (0, 45] degrees; a maximum altitude finite and > 0.
///
/// # Errors
/// The [`MissionError`] naming the first bad field.
pub fn check_flight(m: &FlightMission, opts: &MissionOptions) -> Result<(), MissionError> {
    let lat0 = m.plane.origin_lat_deg();
    if lat0.abs() > MAX_ORIGIN_LAT_DEG {
        return Err(MissionError::PolarOrigin(lat0));
    }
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
    if let Some(h) = m.max_altitude_m {
        if !(h.is_finite() && h > 0.0) {
            return Err(MissionError::Polygon {
                field: "max_altitude_m".into(),
                reason: format!("{h} m must be finite and > 0"),
            });
        }
    }
    check_text("name", &m.name)?;
    if !(opts.acceptance_radius_m.is_finite() && opts.acceptance_radius_m >= 0.0) {
        return Err(MissionError::AcceptanceRadius(opts.acceptance_radius_m));
    }
    let s = opts.landing_slope_deg;
    if !(s.is_finite() && s > 0.0 && s <= MAX_LANDING_SLOPE_DEG) {
        return Err(MissionError::LandingSlope(s));
    }
    Ok(())
}

/// First and last airborne point.
fn airborne_span(points: &[FlightPoint]) -> Option<(usize, usize)> {
    let first = points.iter().position(|p| p.z_m > GROUND_Z_M)?;
    let last = points.iter().rposition(|p| p.z_m > GROUND_Z_M)?;
    Some((first, last))
}

fn same_xy(a: (f64, f64), b: (f64, f64)) -> bool {
    (a.0 - b.0).hypot(a.1 - b.1) < SAME_POINT_M
}

/// Twice the signed area of the triangle `a b c`.
fn cross(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

/// Whether the segments `a b` and `c d` meet (touching counts).
fn segments_meet(a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)) -> bool {
    let on = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
        r.0 >= p.0.min(q.0) && r.0 <= p.0.max(q.0) && r.1 >= p.1.min(q.1) && r.1 <= p.1.max(q.1)
    };
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

/// Whether `p` lies inside the polygon (even-odd rule; the boundary may go either way).
fn point_in_polygon(p: (f64, f64), poly: &[(f64, f64)]) -> bool {
    let mut inside = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < a.0 + (p.1 - a.1) * (b.0 - a.0) / (b.1 - a.1) {
            inside = !inside;
        }
    }
    inside
}

/// Whether the segment `a b` passes over the polygon (an end inside it, or an edge met).
fn segment_meets_polygon(a: (f64, f64), b: (f64, f64), poly: &[(f64, f64)]) -> bool {
    point_in_polygon(a, poly)
        || point_in_polygon(b, poly)
        || (0..poly.len()).any(|i| segments_meet(a, b, poly[i], poly[(i + 1) % poly.len()]))
}

/// Whether the segment `a b` stays inside the polygon: both ends inside and no edge properly
/// crossed (exact for the convex area fence).
fn segment_inside_polygon(a: (f64, f64), b: (f64, f64), poly: &[(f64, f64)]) -> bool {
    point_in_polygon(a, poly)
        && point_in_polygon(b, poly)
        && !(0..poly.len()).any(|i| {
            let (c, d) = (poly[i], poly[(i + 1) % poly.len()]);
            let (d1, d2) = (cross(c, d, a), cross(c, d, b));
            let (d3, d4) = (cross(a, b, c), cross(a, b, d));
            d1 * d2 < 0.0 && d3 * d4 < 0.0
        })
}

/// Whether a zone's altitude band meets `[lo, hi]` (m above ground).
fn band_meets(z: &NoFlyZone, lo: f64, hi: f64) -> bool {
    z.floor_m.unwrap_or(0.0) <= hi && z.ceiling_m.is_none_or(|c| c >= lo)
}

/// One navigation point of the mission in local metres, with the speed of the leg reaching it.
#[derive(Debug, Clone, Copy)]
struct Nav {
    xy: (f64, f64),
    z_m: f64,
    speed_m_per_s: f64,
}

/// The fixed-wing approach: the waypoints kept before it and the approach point.
fn fixed_wing_approach(
    m: &FlightMission,
    opts: &MissionOptions,
    origin: Nav,
    navs: &[Nav],
    land_xy: (f64, f64),
) -> Result<(Vec<Nav>, Nav, bool), MissionError> {
    // Waypoints above D (the arrival and a vertical descent) are flown by the approach.
    let mut keep: Vec<Nav> = navs.to_vec();
    let mut arrival_z = None;
    while let Some(n) = keep.last() {
        if !same_xy(n.xy, land_xy) {
            break;
        }
        arrival_z = Some(n.z_m);
        keep.pop();
    }
    let before = keep.last().copied().unwrap_or(origin);
    let h = arrival_z.unwrap_or(before.z_m);
    let tan = opts.landing_slope_deg.to_radians().tan();
    let need_m = h / tan;
    let no_room = |reason: String| MissionError::NoRoomForApproach {
        need_m,
        altitude_m: h,
        slope_deg: opts.landing_slope_deg,
        reason,
    };
    let zone_hit = |a: (f64, f64), b: (f64, f64), top: f64| {
        m.no_fly
            .iter()
            .find(|z| band_meets(z, 0.0, top) && segment_meets_polygon(a, b, &z.polygon_m))
    };
    let in_fence = |a: (f64, f64), b: (f64, f64)| {
        m.fence_m
            .as_ref()
            .is_none_or(|f| segment_inside_polygon(a, b, f))
    };
    // The last waypoint (the take-off point counts) at least L from D.
    let mut chain: Vec<Nav> = vec![origin];
    chain.extend(keep.iter().copied());
    let far = chain
        .iter()
        .rposition(|n| (n.xy.0 - land_xy.0).hypot(n.xy.1 - land_xy.1) >= need_m);
    if let Some(j) = far {
        let w = chain[j];
        let dist = (w.xy.0 - land_xy.0).hypot(w.xy.1 - land_xy.1);
        let t = need_m / dist;
        let a = (
            land_xy.0 + t * (w.xy.0 - land_xy.0),
            land_xy.1 + t * (w.xy.1 - land_xy.1),
        );
        let inside_aus = !m.aus.is_empty() && segment_inside(w.xy, land_xy, m.aus);
        if !inside_aus && !in_fence(w.xy, land_xy) {
            return Err(no_room(
                "leaves both the planned AUs and the fence".to_string(),
            ));
        }
        if let Some(z) = zone_hit(w.xy, land_xy, h.max(w.z_m)) {
            return Err(no_room(format!("crosses the no-fly zone {}", z.name)));
        }
        // The leg to the approach flies at the speed of the leg that left w.
        let speed = chain
            .get(j + 1)
            .map_or(before.speed_m_per_s, |n| n.speed_m_per_s);
        let approach = Nav {
            xy: a,
            z_m: h.min(w.z_m),
            speed_m_per_s: speed,
        };
        // chain[0] is the take-off point, not a waypoint.
        return Ok((chain[1..=j].to_vec(), approach, inside_aus));
    }
    // Straight in: the last leg extended L behind D.
    let dx = land_xy.0 - before.xy.0;
    let dy = land_xy.1 - before.xy.1;
    let len = dx.hypot(dy);
    if len < SAME_POINT_M {
        return Err(no_room("has no direction (the path never leaves D)".into()));
    }
    let a = (land_xy.0 - need_m * dx / len, land_xy.1 - need_m * dy / len);
    if !in_fence(a, land_xy) {
        return Err(no_room(format!(
            "does not fit: the path is at most {:.0} m from D and the straight-in approach leaves the fence",
            chain
                .iter()
                .map(|n| (n.xy.0 - land_xy.0).hypot(n.xy.1 - land_xy.1))
                .fold(0.0, f64::max)
        )));
    }
    if let Some(z) = zone_hit(a, land_xy, h) {
        return Err(no_room(format!("crosses the no-fly zone {}", z.name)));
    }
    let approach = Nav {
        xy: a,
        z_m: h,
        speed_m_per_s: before.speed_m_per_s,
    };
    let inside_aus = !m.aus.is_empty() && segment_inside(a, land_xy, m.aus);
    Ok((keep, approach, inside_aus))
}

/// The mission of a flight (see the module docs): items, fence choices, parameters.
///
/// # Errors
/// As [`check_flight`]; [`MissionError::NoRoomForApproach`] for a fixed-wing landing that does
/// not fit.
pub fn plan_flight(m: &FlightMission, opts: &MissionOptions) -> Result<FlightPlan, MissionError> {
    check_flight(m, opts)?;
    let pts = m.points;
    let (first, last) = airborne_span(pts).ok_or(MissionError::NoAirbornePoint)?;
    let o_xy = (pts[0].x_m, pts[0].y_m);
    // The first climb at O is the take-off's.
    let mut top = first;
    while top < last
        && same_xy((pts[top + 1].x_m, pts[top + 1].y_m), o_xy)
        && pts[top + 1].z_m >= pts[top].z_m
    {
        top += 1;
    }
    let takeoff_z = pts[top].z_m;
    // The take-off climbs from the ground only when the path starts there.
    let takeoff_rate = (first > 0).then_some(pts[first].speed_m_per_s);
    let navs: Vec<Nav> = pts[top + 1..=last]
        .iter()
        .map(|p| Nav {
            xy: (p.x_m, p.y_m),
            z_m: p.z_m,
            speed_m_per_s: p.speed_m_per_s,
        })
        .collect();
    let land_xy = (pts[pts.len() - 1].x_m, pts[pts.len() - 1].y_m);
    let landing_rate = (last + 1 < pts.len()).then(|| pts[last + 1].speed_m_per_s);
    let origin = Nav {
        xy: o_xy,
        z_m: takeoff_z,
        speed_m_per_s: pts[first].speed_m_per_s,
    };
    let fixed_wing_land = opts.vehicle == Vehicle::FixedWing && opts.end == MissionEnd::Land;
    let (navs, approach, approach_inside_aus) = if fixed_wing_land {
        let (keep, a, inside) = fixed_wing_approach(m, opts, origin, &navs, land_xy)?;
        (keep, Some(a), inside)
    } else {
        (navs, None, false)
    };
    let rate_items = opts.firmware == Firmware::ArduPilot && opts.vehicle == Vehicle::Multirotor;

    let geo = |xy: (f64, f64)| {
        let (lat, lon) = m.plane.to_geodetic(xy.0, xy.1);
        (mavlink_deg(lat), mavlink_deg(lon))
    };
    let nan = f64::NAN;
    let speed_item = |kind: f64, v: f64| MissionItem {
        command: MAV_CMD_DO_CHANGE_SPEED,
        frame: MAV_FRAME_MISSION,
        params: [kind, v, -1.0, 0.0, 0.0, 0.0, 0.0],
        has_position: false,
    };
    let waypoint = |n: &Nav| {
        let (lat, lon) = geo(n.xy);
        MissionItem {
            command: MAV_CMD_NAV_WAYPOINT,
            frame: MAV_FRAME_GLOBAL_RELATIVE_ALT,
            params: [0.0, opts.acceptance_radius_m, 0.0, nan, lat, lon, n.z_m],
            has_position: true,
        }
    };
    let mut items = Vec::new();
    let mut climb: Option<f64> = None;
    let mut descent: Option<f64> = None;
    if rate_items {
        if let Some(r) = takeoff_rate {
            climb = Some(r);
            items.push(speed_item(SPEED_TYPE_CLIMB, r));
        }
    }
    let (olat, olon) = geo(o_xy);
    let (takeoff_cmd, p1) = match opts.vehicle {
        Vehicle::Multirotor => (MAV_CMD_NAV_TAKEOFF, 0.0),
        Vehicle::FixedWing => (MAV_CMD_NAV_TAKEOFF, FIXED_WING_TAKEOFF_PITCH_DEG),
        Vehicle::Vtol => (MAV_CMD_NAV_VTOL_TAKEOFF, 0.0),
    };
    items.push(MissionItem {
        command: takeoff_cmd,
        frame: MAV_FRAME_GLOBAL_RELATIVE_ALT,
        params: [p1, 0.0, 0.0, nan, olat, olon, takeoff_z],
        has_position: true,
    });
    let mut speed: Option<f64> = None;
    let mut prev = origin;
    let mut route: Vec<Nav> = navs.clone();
    if let Some(a) = approach {
        route.push(a);
    }
    let n_route = route.len();
    for (k, n) in route.iter().enumerate() {
        let horizontal = !same_xy(n.xy, prev.xy);
        if horizontal && speed != Some(n.speed_m_per_s) {
            speed = Some(n.speed_m_per_s);
            items.push(speed_item(opts.vehicle.speed_type(), n.speed_m_per_s));
        }
        if rate_items && !horizontal {
            let (kind, setting) = if n.z_m > prev.z_m {
                (SPEED_TYPE_CLIMB, &mut climb)
            } else {
                (SPEED_TYPE_DESCENT, &mut descent)
            };
            if n.z_m != prev.z_m && *setting != Some(n.speed_m_per_s) {
                *setting = Some(n.speed_m_per_s);
                items.push(speed_item(kind, n.speed_m_per_s));
            }
        }
        if approach.is_some() && k + 1 == n_route {
            items.push(MissionItem {
                command: MAV_CMD_DO_LAND_START,
                frame: MAV_FRAME_MISSION,
                params: [0.0; 7],
                has_position: false,
            });
        }
        items.push(waypoint(n));
        prev = *n;
    }
    let last_z = prev.z_m;
    match opts.end {
        MissionEnd::Land => {
            if rate_items {
                if let Some(r) = landing_rate.filter(|&r| descent != Some(r)) {
                    descent = Some(r);
                    items.push(speed_item(SPEED_TYPE_DESCENT, r));
                }
            }
            let (dlat, dlon) = geo(land_xy);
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

    // The flown polyline, for the fence: O up to the take-off altitude, the route, then D or O.
    // (from, to, lowest altitude) of each leg.
    type Leg = ((f64, f64), (f64, f64), f64);
    let mut legs: Vec<Leg> = Vec::new();
    let mut at = origin;
    for n in &route {
        legs.push((at.xy, n.xy, at.z_m.min(n.z_m)));
        at = *n;
    }
    let rtl_z = match opts.end {
        MissionEnd::Land => {
            legs.push((at.xy, land_xy, 0.0));
            last_z
        }
        MissionEnd::ReturnToLaunch => {
            let z = return_altitude_m(m, at.xy, o_xy, last_z)?;
            legs.push((at.xy, o_xy, z));
            z
        }
    };
    let mut fenced = Vec::new();
    let mut unfenced = Vec::new();
    for (i, z) in m.no_fly.iter().enumerate() {
        let over: Option<f64> = legs
            .iter()
            .filter(|(a, b, _)| segment_meets_polygon(*a, *b, &z.polygon_m))
            .map(|l| l.2)
            .reduce(f64::min);
        match over {
            None => fenced.push(i),
            Some(alt) => unfenced.push(UnfencedZone {
                name: z.name.clone(),
                altitude_m: alt,
                ceiling_m: z.ceiling_m.filter(|&c| alt > c),
                floor_m: z.floor_m.filter(|&f| alt < f),
            }),
        }
    }

    let parameters = firmware_parameters(
        m,
        opts,
        takeoff_rate.or(climb),
        landing_rate.or(descent),
        rtl_z,
    );
    Ok(FlightPlan {
        items,
        fenced,
        unfenced,
        parameters,
        approach_m: approach.map(|a| (a.xy.0, a.xy.1, a.z_m)),
        approach_inside_aus,
        home_alt_m: None,
    })
}

/// The altitude of a return to launch from `from` at `z_m`: the straight line back to `O` must not
/// fly through a zone's band, so it rises to [`RTL_CLEARANCE_M`] above the ceiling of every zone
/// it would cross inside its band (up to the maximum altitude); a zone without a ceiling, or one
/// whose ceiling leaves no room below the maximum, refuses the return.
fn return_altitude_m(
    m: &FlightMission,
    from: (f64, f64),
    o_xy: (f64, f64),
    z_m: f64,
) -> Result<f64, MissionError> {
    let mut z = z_m;
    // Each pass rises above one more zone; as many passes as zones settle it.
    for _ in 0..=m.no_fly.len() {
        let Some(zone) = m
            .no_fly
            .iter()
            .find(|q| band_meets(q, z, z) && segment_meets_polygon(from, o_xy, &q.polygon_m))
        else {
            return Ok(z);
        };
        let up = zone.ceiling_m.map(|c| c + RTL_CLEARANCE_M);
        match up {
            Some(u) if m.max_altitude_m.is_none_or(|h| u <= h) => z = z.max(u),
            _ => {
                return Err(MissionError::ReturnThroughZone {
                    zone: zone.name.clone(),
                    altitude_m: z,
                })
            }
        }
    }
    Ok(z)
}

/// The parameters a vehicle needs beside the mission (see the module docs).
fn firmware_parameters(
    m: &FlightMission,
    opts: &MissionOptions,
    climb_m_per_s: Option<f64>,
    descent_m_per_s: Option<f64>,
    rtl_z_m: f64,
) -> Vec<FirmwareParameter> {
    let mut p = Vec::new();
    let mut add = |name, value, why| p.push(FirmwareParameter { name, value, why });
    match (opts.firmware, opts.vehicle) {
        (Firmware::Px4, Vehicle::Multirotor | Vehicle::Vtol) => {
            if let Some(c) = climb_m_per_s {
                add(
                    "MPC_Z_V_AUTO_UP",
                    c,
                    "climb rate of the take-off and climbs, m/s",
                );
            }
            if let Some(d) = descent_m_per_s {
                add("MPC_Z_V_AUTO_DN", d, "descent rate, m/s");
                add(
                    "MPC_LAND_SPEED",
                    d,
                    "landing descent rate down to the ground, m/s",
                );
            }
        }
        (Firmware::ArduPilot, Vehicle::Multirotor) => {
            if let Some(d) = descent_m_per_s {
                add(
                    "LAND_SPEED_HIGH",
                    (d * 100.0).round(),
                    "landing descent rate above LAND_ALT_LOW, cm/s",
                );
                add(
                    "LAND_SPEED",
                    (d * 100.0).round().clamp(30.0, 200.0),
                    "final landing descent rate, cm/s",
                );
            }
        }
        (Firmware::ArduPilot, Vehicle::Vtol) => {
            if let Some(c) = climb_m_per_s {
                add(
                    "Q_WP_SPEED_UP",
                    (c * 100.0).round(),
                    "VTOL climb rate, cm/s",
                );
            }
            if let Some(d) = descent_m_per_s {
                add(
                    "Q_WP_SPEED_DN",
                    (d * 100.0).round(),
                    "VTOL descent rate, cm/s",
                );
            }
        }
        (Firmware::Px4, Vehicle::FixedWing) => {
            if opts.end == MissionEnd::Land {
                add(
                    "FW_LND_ANG",
                    opts.landing_slope_deg,
                    "landing glide slope the approach is planned for, degrees",
                );
            }
        }
        (Firmware::ArduPilot, Vehicle::FixedWing) => {}
    }
    if opts.firmware == Firmware::Px4 && opts.acceptance_radius_m > 0.0 {
        add(
            "NAV_ACC_RAD",
            opts.acceptance_radius_m,
            "acceptance radius; PX4 also wants the take-off at least this plus 1 m high",
        );
    }
    if opts.end == MissionEnd::ReturnToLaunch {
        match opts.firmware {
            Firmware::Px4 => add(
                "RTL_RETURN_ALT",
                rtl_z_m,
                "return altitude, m (the last waypoint's, or above the zones on the way)",
            ),
            Firmware::ArduPilot => add(
                "RTL_ALT",
                (rtl_z_m * 100.0).round(),
                "return altitude, cm (the last waypoint's, or above the zones on the way)",
            ),
        }
    }
    if let Some(h) = m.max_altitude_m {
        match opts.firmware {
            Firmware::Px4 => add("GF_MAX_VER_DIST", h, "altitude fence above home, m"),
            Firmware::ArduPilot => {
                add("FENCE_ENABLE", 1.0, "fences on");
                add(
                    "FENCE_TYPE",
                    if m.fence_m.is_some() { 5.0 } else { 1.0 },
                    "fence kinds: 1 altitude + 4 polygon",
                );
                add("FENCE_ALT_MAX", h, "altitude fence above home, m");
            }
        }
    }
    p
}

/// The mission item sequence of a flight (see the module docs), home excluded.
///
/// # Errors
/// As [`plan_flight`].
pub fn flight_items(
    m: &FlightMission,
    opts: &MissionOptions,
) -> Result<Vec<MissionItem>, MissionError> {
    Ok(plan_flight(m, opts)?.items)
}

/// The speed of the first horizontal leg (the mission's first horizontal `DO_CHANGE_SPEED`), if
/// any.
fn first_speed(items: &[MissionItem]) -> Option<f64> {
    items
        .iter()
        .find(|it| it.command == MAV_CMD_DO_CHANGE_SPEED && it.params[0] < SPEED_TYPE_CLIMB)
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
/// [`plan_flight`] as `SimpleItem`s (`doJumpId` from 1), `plannedHomePosition` at `O` on the
/// ground (AMSL = the plane's origin altitude, `[geo] ground_alt_m`), `firmwareType` and
/// `vehicleType` from `opts`, `cruiseSpeed` and `hoverSpeed` both the speed of the first
/// horizontal leg (QGroundControl's time estimate uses `hoverSpeed` for multirotors and
/// `cruiseSpeed` for fixed wings, then follows the `DO_CHANGE_SPEED` items), and the `geoFence`
/// (version 2) with the inclusion fence and the fenced no-fly zones as exclusion polygons
/// (`[lat, lon]` vertices, QGroundControl's `QGCFencePolygon` version 1).
///
/// # Errors
/// As [`plan_flight`].
pub fn to_qgc_plan_flight(
    m: &FlightMission,
    opts: &MissionOptions,
) -> Result<String, MissionError> {
    let plan = plan_flight(m, opts)?;
    Ok(qgc_plan_text(m, opts, &plan))
}

/// The `.plan` text of a planned flight (see [`to_qgc_plan_flight`]).
pub fn qgc_plan_text(m: &FlightMission, opts: &MissionOptions, plan: &FlightPlan) -> String {
    let items = &plan.items;
    let speed = first_speed(items).unwrap_or(m.points[m.points.len() - 1].speed_m_per_s);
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
                o["AltitudeMode"] = json!(qgc_altitude_mode(it.frame));
            }
            o
        })
        .collect();
    let ring = |poly: &[(f64, f64)]| -> Vec<Value> {
        poly.iter()
            .map(|&(x, y)| {
                let (lat, lon) = m.plane.to_geodetic(x, y);
                json!([mavlink_deg(lat), mavlink_deg(lon)])
            })
            .collect()
    };
    let mut polygons = Vec::new();
    if let Some(f) = &m.fence_m {
        polygons.push(json!({ "inclusion": true, "polygon": ring(f), "version": 1 }));
    }
    for &i in &plan.fenced {
        polygons.push(
            json!({ "inclusion": false, "polygon": ring(&m.no_fly[i].polygon_m), "version": 1 }),
        );
    }
    let (olat, olon) = m.plane.to_geodetic(m.points[0].x_m, m.points[0].y_m);
    let home_alt_m = plan.home_alt_m.unwrap_or(m.plane.origin_alt_m());
    let global_mode = match plan.home_alt_m {
        Some(_) => QGC_ALTITUDE_MODE_ABSOLUTE,
        None => QGC_ALTITUDE_MODE_RELATIVE,
    };
    let doc = json!({
        "fileType": "Plan",
        "geoFence": { "circles": [], "polygons": polygons, "version": 2 },
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": speed,
            "firmwareType": opts.firmware.mav_autopilot(),
            "globalPlanAltitudeMode": global_mode,
            "hoverSpeed": speed,
            "items": json_items,
            "plannedHomePosition": [mavlink_deg(olat), mavlink_deg(olon), home_alt_m],
            "vehicleType": opts.vehicle.mav_type(),
            "version": 2
        },
        "rallyPoints": { "points": [], "version": 2 },
        "version": 1
    });
    let mut s = serde_json::to_string_pretty(&doc).unwrap_or_default();
    s.push('\n');
    s
}

/// QGroundControl's `AltitudeModeRelative` (`QGroundControlQmlGlobal::AltMode`): frame 3.
pub const QGC_ALTITUDE_MODE_RELATIVE: u8 = 1;
/// QGroundControl's `AltitudeModeAbsolute`: frame 0, altitudes above mean sea level.
pub const QGC_ALTITUDE_MODE_ABSOLUTE: u8 = 2;

/// The `.plan` `AltitudeMode` of an item in `frame`.
fn qgc_altitude_mode(frame: u8) -> u8 {
    if frame == MAV_FRAME_GLOBAL {
        QGC_ALTITUDE_MODE_ABSOLUTE
    } else {
        QGC_ALTITUDE_MODE_RELATIVE
    }
}

fn wpl_num(v: f64) -> String {
    if v.is_nan() {
        "nan".to_string()
    } else {
        format!("{v}")
    }
}

/// Mission Planner / MAVLink plain text (`QGC WPL 110`) of the flight: line 0 is home at `O`
/// (frame 0, ground altitude AMSL, command 16), then the items of [`plan_flight`],
/// tab-separated `index current frame command p1 p2 p3 p4 lat lon alt autocontinue`. NaN (unset
/// yaw) is written `nan`. No geofence (the format has none).
///
/// # Errors
/// As [`plan_flight`].
pub fn to_waypoints_flight(
    m: &FlightMission,
    opts: &MissionOptions,
) -> Result<String, MissionError> {
    let plan = plan_flight(m, opts)?;
    Ok(waypoints_text(m, &plan))
}

/// The `.waypoints` text of a planned flight (see [`to_waypoints_flight`]).
pub fn waypoints_text(m: &FlightMission, plan: &FlightPlan) -> String {
    let (olat, olon) = m.plane.to_geodetic(m.points[0].x_m, m.points[0].y_m);
    let mut s = String::from("QGC WPL 110\n");
    let _ = writeln!(
        s,
        "0\t1\t{MAV_FRAME_GLOBAL}\t{MAV_CMD_NAV_WAYPOINT}\t0\t0\t0\t0\t{}\t{}\t{}\t1",
        mavlink_deg(olat),
        mavlink_deg(olon),
        plan.home_alt_m.unwrap_or(m.plane.origin_alt_m())
    );
    for (i, it) in plan.items.iter().enumerate() {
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
    s
}

/// Writes the flight in `format`: `.plan` and `.waypoints` as above, KML and GeoJSON through
/// [`crate::gis::path_kml`] and [`crate::gis::path_geojson`] (3-D, with `O` and `D` as named
/// points and the no-fly zones).
///
/// # Errors
/// As [`plan_flight`].
pub fn write_flight_mission(
    format: MissionFormat,
    m: &FlightMission,
    opts: &MissionOptions,
) -> Result<String, MissionError> {
    Ok(write_flight_mission_planned(format, m, opts)?.0)
}

/// [`write_flight_mission`] with the [`FlightPlan`] behind the text (for every format, so that
/// the fence choices and the parameters are reported whatever is written).
///
/// # Errors
/// As [`plan_flight`].
pub fn write_flight_mission_planned(
    format: MissionFormat,
    m: &FlightMission,
    opts: &MissionOptions,
) -> Result<(String, FlightPlan), MissionError> {
    let plan = plan_flight(m, opts)?;
    let text = mission_text(format, m, opts, &plan)?;
    Ok((text, plan))
}

/// The text of `m`'s mission in `format`, from its planned items `plan` (the KML and GeoJSON
/// paths are drawn from the points themselves).
pub(crate) fn mission_text(
    format: MissionFormat,
    m: &FlightMission,
    opts: &MissionOptions,
    plan: &FlightPlan,
) -> Result<String, MissionError> {
    Ok(match format {
        MissionFormat::QgcPlan => qgc_plan_text(m, opts, plan),
        MissionFormat::Waypoints => waypoints_text(m, plan),
        MissionFormat::Kml => crate::gis::path_kml(m)?,
        MissionFormat::GeoJson => crate::gis::path_geojson(m)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltp::LocalTangentPlane;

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
            aus: &[],
            max_altitude_m: Some(120.0),
        }
    }

    #[test]
    fn items_take_off_change_speed_and_land() {
        let (p, pts) = (plane(), flight());
        let items = flight_items(&mission(&p, &pts), &MissionOptions::default()).unwrap();
        let cmds: Vec<u16> = items.iter().map(|i| i.command).collect();
        // No waypoint repeats the take-off point.
        assert_eq!(cmds, vec![22, 178, 16, 16, 16, 178, 16, 21]);
        assert_eq!(items[0].params[6], 30.0, "take-off to the first altitude");
        assert_eq!(items[1].params[..4], [1.0, 10.0, -1.0, 0.0]);
        assert_eq!(items[5].params[1], 7.0);
        let alts: Vec<f64> = items
            .iter()
            .filter(|i| i.command == 16)
            .map(|i| i.params[6])
            .collect();
        assert_eq!(alts, vec![30.0, 30.0, 60.0, 60.0]);
        for it in &items {
            assert_eq!(it.params[3].is_nan(), it.has_position, "NaN only as yaw");
        }
        let rtl = MissionOptions {
            end: MissionEnd::ReturnToLaunch,
            vehicle: Vehicle::Vtol,
            ..MissionOptions::default()
        };
        let items = flight_items(&mission(&p, &pts), &rtl).unwrap();
        assert_eq!(items[0].command, MAV_CMD_NAV_VTOL_TAKEOFF);
        assert_eq!(items.last().unwrap().command, MAV_CMD_NAV_RETURN_TO_LAUNCH);
        assert_eq!(items[1].params[0], 0.0, "airspeed for a VTOL");
    }

    #[test]
    fn a_vtol_mission_takes_off_and_lands_vtol_with_no_transition_item() {
        let p = plane();
        let pts = flight();
        for firmware in [Firmware::Px4, Firmware::ArduPilot] {
            let opts = MissionOptions {
                firmware,
                vehicle: Vehicle::Vtol,
                ..MissionOptions::default()
            };
            let items = flight_items(&mission(&p, &pts), &opts).unwrap();
            let cmds: Vec<u16> = items.iter().map(|i| i.command).collect();
            // Both firmwares transition inside NAV_VTOL_TAKEOFF and NAV_VTOL_LAND: the take-off
            // is the first item with a position, the landing the last item, and between them
            // only waypoints and speed changes, all flown in forward flight.
            let first = cmds.iter().position(|&c| c != MAV_CMD_DO_CHANGE_SPEED);
            assert_eq!(
                first.map(|i| cmds[i]),
                Some(MAV_CMD_NAV_VTOL_TAKEOFF),
                "{cmds:?}"
            );
            assert_eq!(cmds.last(), Some(&MAV_CMD_NAV_VTOL_LAND), "{cmds:?}");
            let between = &cmds[first.unwrap() + 1..cmds.len() - 1];
            assert!(
                between
                    .iter()
                    .all(|&c| c == MAV_CMD_NAV_WAYPOINT || c == MAV_CMD_DO_CHANGE_SPEED),
                "{cmds:?}"
            );
            assert!(!cmds.contains(&MAV_CMD_DO_VTOL_TRANSITION), "{cmds:?}");
        }
    }

    #[test]
    fn a_climb_at_the_origin_is_the_take_off() {
        let p = plane();
        let mut pts = flight();
        pts.insert(2, FlightPoint::new(0.0, 0.0, 60.0, 2.0));
        for q in &mut pts[3..5] {
            q.z_m = 60.0;
        }
        let items = flight_items(&mission(&p, &pts), &MissionOptions::default()).unwrap();
        assert_eq!(items[0].params[6], 60.0);
        let (lat0, lon0) = (items[0].params[4], items[0].params[5]);
        assert!(items[1..]
            .iter()
            .filter(|i| i.command == 16)
            .all(|i| (i.params[4], i.params[5]) != (lat0, lon0)));
    }

    #[test]
    fn ardupilot_copters_get_climb_and_descent_rates_as_items() {
        let (p, pts) = (plane(), flight());
        let opts = MissionOptions {
            firmware: Firmware::ArduPilot,
            ..MissionOptions::default()
        };
        let plan = plan_flight(&mission(&p, &pts), &opts).unwrap();
        let speeds: Vec<(f64, f64)> = plan
            .items
            .iter()
            .filter(|i| i.command == MAV_CMD_DO_CHANGE_SPEED)
            .map(|i| (i.params[0], i.params[1]))
            .collect();
        // Climb 2 m/s before the take-off (and not again for the same rate), 10 m/s, 7 m/s,
        // descent 1.5 m/s before the landing.
        assert_eq!(
            speeds,
            vec![(2.0, 2.0), (1.0, 10.0), (1.0, 7.0), (3.0, 1.5)]
        );
        assert_eq!(plan.items[0].command, MAV_CMD_DO_CHANGE_SPEED);
        assert!(plan
            .parameters
            .iter()
            .any(|q| q.name == "LAND_SPEED_HIGH" && q.value == 150.0));
        assert!(plan
            .parameters
            .iter()
            .any(|q| q.name == "FENCE_ALT_MAX" && q.value == 120.0));
        // PX4 takes them from parameters.
        let plan = plan_flight(&mission(&p, &pts), &MissionOptions::default()).unwrap();
        assert!(plan
            .items
            .iter()
            .all(|i| i.command != MAV_CMD_DO_CHANGE_SPEED || i.params[0] == 1.0));
        let up = plan.parameters.iter().find(|q| q.name == "MPC_Z_V_AUTO_UP");
        assert_eq!(up.map(|q| q.value), Some(2.0));
        assert!(plan.parameters.iter().any(|q| q.name == "GF_MAX_VER_DIST"));
    }

    /// A long straight flight east at 50 m, 2 km.
    fn long_flight() -> Vec<FlightPoint> {
        vec![
            FlightPoint::new(0.0, 100.0, 0.0, 0.0),
            FlightPoint::new(0.0, 100.0, 50.0, 3.0),
            FlightPoint::new(1000.0, 100.0, 50.0, 15.0),
            FlightPoint::new(1800.0, 100.0, 50.0, 15.0),
            FlightPoint::new(2000.0, 100.0, 50.0, 15.0),
            FlightPoint::new(2000.0, 100.0, 0.0, 2.0),
        ]
    }

    fn long_mission<'a>(
        plane: &'a LocalTangentPlane,
        pts: &'a [FlightPoint],
        zones: &'a [NoFlyZone],
    ) -> FlightMission<'a> {
        FlightMission {
            plane,
            points: pts,
            name: "long".into(),
            fence_m: Some(area_fence_m(2100.0, 200.0, 10.0)),
            no_fly: zones,
            aus: &[],
            max_altitude_m: None,
        }
    }

    #[test]
    fn a_fixed_wing_lands_along_a_glide_slope_within_the_setting() {
        let p = plane();
        let pts = long_flight();
        let opts = MissionOptions {
            vehicle: Vehicle::FixedWing,
            ..MissionOptions::default()
        };
        let plan = plan_flight(&long_mission(&p, &pts, &[]), &opts).unwrap();
        let cmds: Vec<u16> = plan.items.iter().map(|i| i.command).collect();
        assert_eq!(cmds, vec![22, 178, 16, 189, 16, 21]);
        let (ax, ay, az) = plan.approach_m.unwrap();
        let need = 50.0 / 5f64.to_radians().tan();
        assert!(
            (2000.0 - ax - need).abs() < 1e-6 && (ay - 100.0).abs() < 1e-9,
            "{ax}"
        );
        assert_eq!(az, 50.0);
        // The glide slope from the approach waypoint to the landing, as PX4 checks it.
        let (a, l) = (&plan.items[4], &plan.items[5]);
        let (x1, y1) = p.to_local(a.params[4], a.params[5]);
        let (x2, y2) = p.to_local(l.params[4], l.params[5]);
        let slope = (a.params[6] - l.params[6]) / (x2 - x1).hypot(y2 - y1);
        assert!(slope <= (5.1f64).to_radians().tan(), "{slope}");
        // Too steep a setting or a zone on the approach: refused with a reason.
        for bad in [0.0, -1.0, 46.0, f64::NAN] {
            let o = MissionOptions {
                landing_slope_deg: bad,
                ..opts
            };
            let e = plan_flight(&long_mission(&p, &pts, &[]), &o).unwrap_err();
            assert!(e.to_string().contains("landing_slope_deg"), "{e}");
        }
        let zone = [NoFlyZone {
            name: "school".into(),
            polygon_m: vec![
                (1700.0, 0.0),
                (1750.0, 0.0),
                (1750.0, 200.0),
                (1700.0, 200.0),
            ],
            floor_m: None,
            ceiling_m: Some(30.0),
        }];
        let e = plan_flight(&long_mission(&p, &pts, &zone), &opts).unwrap_err();
        assert!(e.to_string().contains("school"), "{e}");
        // A short flight has no room for its approach.
        let short: Vec<FlightPoint> = vec![
            FlightPoint::new(0.0, 100.0, 0.0, 0.0),
            FlightPoint::new(0.0, 100.0, 50.0, 3.0),
            FlightPoint::new(300.0, 100.0, 50.0, 15.0),
            FlightPoint::new(300.0, 100.0, 0.0, 2.0),
        ];
        let e = plan_flight(&long_mission(&p, &short, &[]), &opts).unwrap_err();
        assert!(matches!(e, MissionError::NoRoomForApproach { .. }), "{e}");
        assert!(e.to_string().contains("572 m"), "{e}");
    }

    #[test]
    fn an_overflown_zone_is_left_out_of_the_fence_and_said_so() {
        let p = plane();
        let pts = long_flight();
        let zones = [
            NoFlyZone {
                name: "stadium".into(),
                polygon_m: vec![(500.0, 50.0), (600.0, 50.0), (600.0, 150.0), (500.0, 150.0)],
                floor_m: None,
                ceiling_m: Some(40.0),
            },
            NoFlyZone {
                name: "aside".into(),
                polygon_m: vec![(500.0, 150.0), (600.0, 150.0), (600.0, 190.0)],
                floor_m: None,
                ceiling_m: None,
            },
        ];
        let plan =
            plan_flight(&long_mission(&p, &pts, &zones), &MissionOptions::default()).unwrap();
        assert_eq!(plan.fenced, vec![1]);
        assert_eq!(
            plan.unfenced[0].to_string(),
            "not fenced: stadium, overflown at 50 m above its 40 m ceiling"
        );
        let text = qgc_plan_text(
            &long_mission(&p, &pts, &zones),
            &MissionOptions::default(),
            &plan,
        );
        let v: Value = serde_json::from_str(&text).unwrap();
        let polys = v["geoFence"]["polygons"].as_array().unwrap();
        assert_eq!(polys.len(), 2, "the area and the zone aside");
        assert_eq!(polys[1]["polygon"].as_array().unwrap().len(), 3);
    }

    #[test]
    fn a_return_to_launch_rises_above_the_zones_on_its_way() {
        let p = plane();
        // Out east at 50 m around the zone, back west over it.
        let pts = vec![
            FlightPoint::new(0.0, 100.0, 0.0, 0.0),
            FlightPoint::new(0.0, 100.0, 50.0, 3.0),
            FlightPoint::new(0.0, 180.0, 50.0, 10.0),
            FlightPoint::new(1000.0, 180.0, 50.0, 10.0),
            FlightPoint::new(1000.0, 100.0, 50.0, 10.0),
        ];
        let mut zones = vec![NoFlyZone {
            name: "stadium".into(),
            polygon_m: vec![(500.0, 50.0), (600.0, 50.0), (600.0, 150.0), (500.0, 150.0)],
            floor_m: None,
            ceiling_m: Some(60.0),
        }];
        let opts = MissionOptions {
            end: MissionEnd::ReturnToLaunch,
            ..MissionOptions::default()
        };
        let mut m = long_mission(&p, &pts, &zones);
        m.max_altitude_m = Some(120.0);
        let plan = plan_flight(&m, &opts).unwrap();
        let rtl = plan.parameters.iter().find(|q| q.name == "RTL_RETURN_ALT");
        assert_eq!(rtl.map(|q| q.value), Some(70.0));
        assert_eq!(
            plan.unfenced[0].to_string(),
            "not fenced: stadium, overflown at 70 m above its 60 m ceiling"
        );
        zones[0].ceiling_m = None;
        let m = long_mission(&p, &pts, &zones);
        let e = plan_flight(&m, &opts).unwrap_err();
        assert!(e.to_string().contains("stadium"), "{e}");
    }

    #[test]
    fn coordinates_round_to_the_mavlink_grid_for_truncating_and_rounding_readers() {
        for deg in [
            48.849999999999994,
            -33.86879999999999,
            0.0,
            151.2093,
            -0.00000004,
            179.99999996,
        ] {
            let w = mavlink_deg(deg);
            let k = (deg * 1e7).round();
            assert_eq!((w * 1e7).trunc(), k, "{deg} -> {w}");
            assert_eq!((w * 1e7).round(), k, "{deg} -> {w}");
            let text = format!("{w}");
            let decimals = text.split('.').nth(1).map_or(0, str::len);
            assert!(decimals <= 8, "{text}");
            // Python's float() of the text, times 1e7, truncated: MAVProxy's reading.
            let back: f64 = text.parse().unwrap();
            assert_eq!((back * 1e7).trunc(), k, "{text}");
        }
        assert_eq!(
            format!("{}", mavlink_deg(48.849999999999994)),
            "48.85000001"
        );
    }

    #[test]
    fn an_origin_at_a_pole_is_refused() {
        let p = LocalTangentPlane::new(89.5, 0.0, 0.0).unwrap();
        let pts = flight();
        let e = check_flight(&mission(&p, &pts), &MissionOptions::default()).unwrap_err();
        assert_eq!(e, MissionError::PolarOrigin(89.5));
        assert!(e.to_string().contains("poles"));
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
        let speed: Vec<&str> = lines[3].split('\t').collect();
        assert_eq!((speed[2], speed[3], speed[5]), ("2", "178", "10"));
    }
}
