//! What the mission writers of [`crate::flight`] and [`crate::gis`] share: the flight to write
//! ([`FlightMission`], with its [`NoFlyZone`]s), the export formats ([`MissionFormat`], chosen by
//! extension), their errors ([`MissionError`]) and the MAVLink numbers they write.
//!
//! References: QGroundControl Dev Guide, "Plan File Format" (mission version 2, `SimpleItem`);
//! MAVLink "Mission Plain-Text File Format" (`QGC WPL 110`); OGC KML 2.2 (07-147r2); RFC 7946
//! (GeoJSON). MAVLink enums: `MAV_CMD_NAV_WAYPOINT` = 16, `MAV_FRAME_GLOBAL` = 0 (over an
//! elevation model, [`crate::altitude`]), `MAV_FRAME_GLOBAL_RELATIVE_ALT` = 3.

use std::path::Path;

use thiserror::Error;

use crate::legs::{FlightPoint, PathAu};
use crate::ltp::LocalTangentPlane;

/// `MAV_CMD_NAV_WAYPOINT`.
pub const MAV_CMD_NAV_WAYPOINT: u16 = 16;
/// `MAV_FRAME_GLOBAL`: altitude above mean sea level.
pub const MAV_FRAME_GLOBAL: u8 = 0;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT`: altitude relative to the home position.
pub const MAV_FRAME_GLOBAL_RELATIVE_ALT: u8 = 3;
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
    /// The landing glide slope is outside (0, 45] degrees.
    #[error("landing_slope_deg: {0} must be in (0, 45] degrees")]
    LandingSlope(f64),
    /// A fixed-wing landing approach that does not fit.
    #[error(
        "fixed-wing landing: an approach of {need_m:.0} m (from {altitude_m} m at a glide slope of \
         {slope_deg} degrees) {reason}; plan a longer path, a lower last altitude, a steeper \
         --landing-slope (uav.landing_slope_deg), or --end rtl"
    )]
    NoRoomForApproach {
        /// Horizontal length the approach needs, m.
        need_m: f64,
        /// Altitude at which the approach starts, m above ground.
        altitude_m: f64,
        /// The glide slope, degrees.
        slope_deg: f64,
        /// Why it does not fit.
        reason: String,
    },
    /// A return to launch whose straight line back to `O` crosses a no-fly zone it cannot clear.
    #[error(
        "return to launch: the straight line back to O at {altitude_m} m crosses the no-fly zone \
         {zone}, which has no ceiling to rise above below the maximum altitude; use --end land"
    )]
    ReturnThroughZone {
        /// The zone's name.
        zone: String,
        /// The return altitude, m above ground.
        altitude_m: f64,
    },
    /// The elevation model has no ground under a point the mission flies (altitudes AMSL).
    #[error("the elevation model has no data under the mission's point ({x_m:.1}, {y_m:.1}) m")]
    NoGround {
        /// East, m.
        x_m: f64,
        /// North, m.
        y_m: f64,
    },
    /// The origin is too close to a pole for east/north metres.
    #[error(
        "origin latitude {0}: the local plane is undefined at the poles; use |latitude| <= 89"
    )]
    PolarOrigin(f64),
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
    /// Inclusion geofence in local metres (`None`: none written); see [`crate::flight::area_fence_m`].
    pub fence_m: Option<Vec<(f64, f64)>>,
    /// No-fly zones, written as exclusion geofences where the flight never passes over them.
    pub no_fly: &'a [NoFlyZone],
    /// The planned AUs, inside which a fixed-wing's landing approach should stay (empty: the
    /// fence alone decides).
    pub aus: &'a [PathAu],
    /// Highest altitude above ground allowed, m: the altitude fence (`None`: none).
    pub max_altitude_m: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_by_extension_and_back() {
        for (name, format) in [
            ("m.plan", MissionFormat::QgcPlan),
            ("m.WAYPOINTS", MissionFormat::Waypoints),
            ("m.kml", MissionFormat::Kml),
            ("m.geojson", MissionFormat::GeoJson),
            ("m.json", MissionFormat::GeoJson),
        ] {
            assert_eq!(MissionFormat::from_path(Path::new(name)), Ok(format));
            let again = format!("x.{}", format.extension());
            assert_eq!(MissionFormat::from_path(Path::new(&again)), Ok(format));
        }
        let err = MissionFormat::from_path(Path::new("m.txt")).unwrap_err();
        assert_eq!(
            err.to_string(),
            "m.txt: unknown mission extension \"txt\" (use .plan, .waypoints, .kml, .geojson or .json)"
        );
        assert!(MissionFormat::from_path(Path::new("noext")).is_err());
    }
}
