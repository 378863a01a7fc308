//! The altitude frame of a mission over an elevation model.
//!
//! [`crate::plan_flight`] writes heights above home (`MAV_FRAME_GLOBAL_RELATIVE_ALT`), which over
//! flat ground (home on it) are heights above the ground under the vehicle. Over terrain they are
//! not, so [`to_amsl`] puts every item with a position into `MAV_FRAME_GLOBAL` (0: altitude above
//! mean sea level; QGroundControl's `AltitudeModeAbsolute`, 2) with the ground of the elevation
//! model the plan was made on ([`Ground`]):
//!
//! - the take-off at `O`: `ground(O) + h`; each waypoint: `ground(x, y) + z`, the planned height
//!   above the ground at that point; the landing at `D`: `ground(D)`;
//! - a fixed-wing approach waypoint: `ground(D) + h`, so that the glide slope down to `D` is the
//!   one the approach was placed for;
//! - home (`plannedHomePosition`, line 0 of `.waypoints`): `ground(O)`.
//!
//! The parameters that count from home follow the ground: the return altitude (`RTL_RETURN_ALT`,
//! `RTL_ALT`) rises so that the straight line back to `O` keeps the last waypoint's height above
//! the highest ground on it, and the altitude fence (`GF_MAX_VER_DIST`, `FENCE_ALT_MAX`) becomes
//! the maximum height plus the rise of the highest ground under the flight above `ground(O)`, so
//! that it does not trip over a ridge (a fence above home cannot follow the ground: over low
//! ground it allows more). Lines are sampled every [`GROUND_SAMPLE_M`].
//!
//! Why not `MAV_FRAME_GLOBAL_TERRAIN_ALT` (10): that frame makes the vehicle follow its own terrain
//! data (ArduPilot's terrain tiles from the ground station; PX4 missions do not accept it), not
//! the model the plan and its radio maps were computed on. AMSL altitudes from that same model
//! make every firmware fly the planned altitudes.

use crate::flight::{
    mission_text, plan_flight, FlightPlan, MAV_CMD_NAV_LAND, MAV_CMD_NAV_VTOL_LAND,
};
use crate::mission::FlightMission;
use crate::mission::{MissionError, MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_RELATIVE_ALT};

/// Spacing of the ground samples along a line, m.
pub const GROUND_SAMPLE_M: f64 = 5.0;
/// Most samples along one line.
const MAX_LINE_SAMPLES: usize = 20_000;
/// An item within this distance of a flight point is at that point, m (the items' latitude and
/// longitude are on MAVLink's 1e-7 degree grid, about 1 cm).
const SNAP_M: f64 = 0.05;

/// The ground under a flight: m above the datum of the mission's altitudes (mean sea level for
/// most elevation models) at a point of the local plane; `None` where unknown.
pub trait Ground {
    /// The ground at `(x_m, y_m)`.
    fn ground_m(&self, x_m: f64, y_m: f64) -> Option<f64>;
}

/// The highest ground on the segment `a b` (ends included), sampled every [`GROUND_SAMPLE_M`].
fn highest_on(ground: &dyn Ground, a: (f64, f64), b: (f64, f64)) -> Option<f64> {
    let n = (((b.0 - a.0).hypot(b.1 - a.1) / GROUND_SAMPLE_M).ceil() as usize)
        .clamp(1, MAX_LINE_SAMPLES);
    (0..=n)
        .filter_map(|k| {
            let f = k as f64 / n as f64;
            ground.ground_m(a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
        })
        .reduce(f64::max)
}

/// Puts a planned flight's altitudes above the datum (see the module docs).
///
/// # Errors
/// [`MissionError::NoGround`] where the model has no ground under `O`, `D` or an item.
pub fn to_amsl(
    plan: &mut FlightPlan,
    m: &FlightMission,
    ground: &dyn Ground,
) -> Result<(), MissionError> {
    let at = |x: f64, y: f64| {
        ground
            .ground_m(x, y)
            .ok_or(MissionError::NoGround { x_m: x, y_m: y })
    };
    let o = (m.points[0].x_m, m.points[0].y_m);
    let d = (
        m.points[m.points.len() - 1].x_m,
        m.points[m.points.len() - 1].y_m,
    );
    let (home_m, ground_d) = (at(o.0, o.1)?, at(d.0, d.1)?);
    // An item's place: the flight point it stands on (its ground exactly the planner's).
    let snap = |x: f64, y: f64| {
        m.points
            .iter()
            .map(|p| (p.x_m, p.y_m))
            .find(|p| (p.0 - x).hypot(p.1 - y) < SNAP_M)
            .unwrap_or((x, y))
    };
    let approach = plan.approach_m.map(|(x, y, _)| (x, y));
    let mut route: Vec<(f64, f64)> = Vec::new();
    let mut last_xy = o;
    for it in plan.items.iter_mut() {
        if !it.has_position || it.frame != MAV_FRAME_GLOBAL_RELATIVE_ALT {
            continue;
        }
        let (x, y) = m.plane.to_local(it.params[4], it.params[5]);
        let is_approach = approach.is_some_and(|a| (a.0 - x).hypot(a.1 - y) < SNAP_M);
        let (x, y) = if is_approach {
            approach.unwrap_or((x, y))
        } else {
            snap(x, y)
        };
        let g =
            if is_approach || it.command == MAV_CMD_NAV_LAND || it.command == MAV_CMD_NAV_VTOL_LAND
            {
                ground_d
            } else {
                at(x, y)?
            };
        it.params[6] += g;
        it.frame = MAV_FRAME_GLOBAL;
        if it.command != MAV_CMD_NAV_LAND && it.command != MAV_CMD_NAV_VTOL_LAND {
            last_xy = (x, y);
        }
        route.push((x, y));
    }
    plan.home_alt_m = Some(home_m);
    // The highest ground under the flight, and on the way back to O.
    let highest = route
        .windows(2)
        .filter_map(|w| highest_on(ground, w[0], w[1]))
        .fold(home_m.max(ground_d), f64::max);
    let back = highest_on(ground, last_xy, o).unwrap_or(home_m);
    let last_z = m
        .points
        .iter()
        .rev()
        .find(|p| p.z_m > 0.0)
        .map_or(0.0, |p| p.z_m);
    for p in plan.parameters.iter_mut() {
        match p.name {
            "RTL_RETURN_ALT" => p.value = p.value.max(back - home_m + last_z),
            "RTL_ALT" => p.value = p.value.max(((back - home_m + last_z) * 100.0).round()),
            "GF_MAX_VER_DIST" | "FENCE_ALT_MAX" => p.value += (highest - home_m).max(0.0),
            _ => {}
        }
    }
    Ok(())
}

/// [`crate::write_flight_mission_planned`] over an elevation model: `.plan` and `.waypoints` in
/// `MAV_FRAME_GLOBAL` ([`to_amsl`]); KML keeps `relativeToGround` heights (the viewer's terrain)
/// and GeoJSON its third coordinate as [`crate::path_geojson`] documents it.
///
/// # Errors
/// As [`crate::plan_flight`] and [`to_amsl`].
pub fn write_flight_mission_amsl(
    format: crate::MissionFormat,
    m: &FlightMission,
    opts: &crate::MissionOptions,
    ground: &dyn Ground,
) -> Result<(String, FlightPlan), MissionError> {
    let mut plan = plan_flight(m, opts)?;
    to_amsl(&mut plan, m, ground)?;
    let text = mission_text(format, m, opts, &plan)?;
    Ok((text, plan))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::{
        plan_flight, Firmware, MissionEnd, MissionOptions, Vehicle, MAV_CMD_NAV_TAKEOFF,
        MAV_CMD_NAV_WAYPOINT,
    };
    use crate::legs::FlightPoint;
    use crate::LocalTangentPlane;

    /// Ground rising 0.1 m per metre east from 200 m, with a 50 m bump at x = 150 m.
    struct Slope;

    impl Ground for Slope {
        fn ground_m(&self, x_m: f64, _: f64) -> Option<f64> {
            Some(
                200.0
                    + 0.1 * x_m
                    + if (140.0..=160.0).contains(&x_m) {
                        50.0
                    } else {
                        0.0
                    },
            )
        }
    }

    #[test]
    fn items_go_above_the_datum_and_the_home_relative_parameters_clear_the_ground() {
        let plane = LocalTangentPlane::new(45.0, 10.0, 0.0).unwrap();
        let pts = vec![
            FlightPoint::new(0.0, 0.0, 0.0, 0.0),
            FlightPoint::new(0.0, 0.0, 30.0, 2.0),
            FlightPoint::new(100.0, 0.0, 30.0, 10.0),
            FlightPoint::new(300.0, 0.0, 30.0, 10.0),
            FlightPoint::new(300.0, 0.0, 0.0, 1.5),
        ];
        let m = FlightMission {
            plane: &plane,
            points: &pts,
            name: "t".into(),
            fence_m: None,
            no_fly: &[],
            aus: &[],
            max_altitude_m: Some(120.0),
        };
        for end in [MissionEnd::Land, MissionEnd::ReturnToLaunch] {
            let opts = MissionOptions {
                firmware: Firmware::Px4,
                vehicle: Vehicle::Multirotor,
                end,
                ..MissionOptions::default()
            };
            let mut plan = plan_flight(&m, &opts).unwrap();
            to_amsl(&mut plan, &m, &Slope).unwrap();
            assert_eq!(plan.home_alt_m, Some(200.0));
            let alts: Vec<(u16, u8, f64)> = plan
                .items
                .iter()
                .filter(|it| it.has_position)
                .map(|it| (it.command, it.frame, it.params[6]))
                .collect();
            let mut want = vec![
                (MAV_CMD_NAV_TAKEOFF, MAV_FRAME_GLOBAL, 230.0),
                (MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL, 240.0),
                (MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL, 260.0),
            ];
            if end == MissionEnd::Land {
                want.push((MAV_CMD_NAV_LAND, MAV_FRAME_GLOBAL, 230.0));
            }
            assert_eq!(alts.len(), want.len());
            for (got, want) in alts.iter().zip(&want) {
                assert_eq!((got.0, got.1), (want.0, want.1));
                assert!((got.2 - want.2).abs() < 1e-6, "{got:?} vs {want:?}");
            }
            let param = |name: &str| {
                plan.parameters
                    .iter()
                    .find(|p| p.name == name)
                    .map(|p| p.value)
            };
            // The fence above home: 120 m plus the highest ground (the bump's east edge, 266 m at
            // x = 160 m) less home's 200 m.
            let fence = param("GF_MAX_VER_DIST").unwrap();
            assert!((fence - 186.0).abs() < 1e-6, "{fence}");
            if end == MissionEnd::ReturnToLaunch {
                // Back from x = 300 m over the bump: 30 m above 266 m, 96 m above home.
                let rtl = param("RTL_RETURN_ALT").unwrap();
                assert!((rtl - 96.0).abs() < 1e-6, "{rtl}");
            }
        }
        // No ground under D: refused, naming the point.
        struct Holes;
        impl Ground for Holes {
            fn ground_m(&self, x_m: f64, _: f64) -> Option<f64> {
                (x_m < 250.0).then_some(100.0)
            }
        }
        let mut plan = plan_flight(&m, &MissionOptions::default()).unwrap();
        let e = to_amsl(&mut plan, &m, &Holes).unwrap_err();
        assert!(e.to_string().contains("(300.0, 0.0)"), "{e}");
    }
}
