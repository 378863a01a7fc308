//! trackplan-geo: geography and file formats for trackplan.
//!
//! - [`LocalTangentPlane`]: WGS84 latitude/longitude <-> local east/north metres around the
//!   scenario's south-west corner, through ECEF and ENU (`ltp` module docs give the formulas).
//! - Base stations in (`stations`): OpenCelliD CSV, a plain `x_m,y_m` CSV, GeoJSON points, plain
//!   or gzip-compressed, with or without a byte-order mark ([`read_station_file`]); every
//!   malformed row is either rejected with its line and column or skipped and counted.
//! - Missions out: `flight` writes missions that fly the plan (take-off at `O`, per-waypoint
//!   altitude and speed changes, landing at `D` or return to launch, geofence and no-fly zones,
//!   firmware and vehicle) as QGroundControl `.plan` and `.waypoints`; `mission` has the
//!   formats, their errors and the MAVLink numbers.
//! - Fewer legs (`legs`): consecutive path points merged into straight legs that stay inside the
//!   path's AUs (exact clipping), with the flown legs' length, time and delivery ratio.
//! - GIS layers (`gis`): coverage hexagons and stations as GeoJSON in WGS84, the path with `O`
//!   and `D` in GeoJSON and KML, in 3-D, cut at the antimeridian.
//! - Rasters (`raster`): GeoTIFF bands written with their georeferencing, band descriptions
//!   and nodata; single-band elevation models read in EPSG:4326 or a WGS84 UTM zone.
//! - Buildings ([`buildings`]): GeoJSON footprints with a height (`height_m`, OpenStreetMap's
//!   `height` or `building:levels`), in WGS84 or the area's metres.
//! - Command-line values: [`parse_lat_lon`] (`"LAT,LON"`), [`parse_size`] (`"2000x2000"`).
//!
//! The library works on strings and returns strings: it reads and writes no files and prints
//! nothing.

// Libraries print nothing and touch no files (ARCHITECTURE.md); `crates/clippy.toml` lists the
// file functions these deny.
#![deny(
    clippy::print_stdout,
    clippy::print_stderr,
    clippy::disallowed_methods,
    clippy::disallowed_types
)]
#![deny(missing_docs)]
// Every type a public item mentions can be named by its callers.
#![warn(unnameable_types)]

mod altitude;
mod buildings;
mod flight;
mod geojson;
mod gis;
mod legs;
mod ltp;
mod mission;
mod raster;
mod stations;
mod text;

pub use altitude::{to_amsl, write_flight_mission_amsl, Ground, GROUND_SAMPLE_M};
pub use buildings::{parse_buildings_geojson, BuildingCrs, BuildingRecord, BuildingsError};
pub use flight::{
    area_fence_m, flight_items, to_qgc_plan_flight, to_waypoints_flight, write_flight_mission,
    write_flight_mission_planned, Firmware, FirmwareParameter, FlightPlan, MissionEnd, MissionItem,
    MissionOptions, UnfencedZone, Vehicle, DEFAULT_LANDING_SLOPE_DEG, MAV_CMD_DO_VTOL_TRANSITION,
    MAX_LANDING_SLOPE_DEG,
};
pub use gis::{
    coverage_geojson, path_geojson, path_kml, stations_geojson, GisCell, GisError, GisStation,
    GisValue,
};
pub use legs::{
    acceptance_radius_m, flat_top_hexagon_m, merge_legs, merge_legs_where, FlightPoint, LegError,
    LegReport, MergedPath, PathAu, PathFigures,
};
pub use ltp::{
    check_lat_deg, check_lon_deg, parse_lat_lon, parse_size, GeoError, LocalTangentPlane,
    MAX_PLANE_DISTANCE_M,
};
pub use mission::{FlightMission, MissionError, MissionFormat, NoFlyZone};
pub use raster::{
    utm_forward, write_geotiff, ElevationModel, GeoTransform, RasterBand, RasterCrs, RasterError,
    RasterImage,
};
pub use stations::{
    decode_station_bytes, decode_station_reader, read_station_file, StationFileOptions,
    StationFormat,
};
pub use stations::{
    parse_geojson, parse_opencellid, parse_opencellid_reader, parse_plain_csv,
    parse_plain_csv_reader, BadRowPolicy, BsFileError, GeoJsonOptions, OpenCellIdOptions,
    ParsedStations, PlainCsvOptions, SkippedRow, StationRecord, OPENCELLID_COLUMNS,
};
