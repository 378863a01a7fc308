//! `[buildings]` and `[radio] los_source`: the building footprints over the area, and what
//! decides the LoS state of the 3GPP models.
//!
//! The scenario names the file (`file = "b.geojson"`, relative to the scenario file) and its
//! frame (`crs = "wgs84"`, the default, or `"local"`: metres on the area's plane); the caller
//! reads the bytes and attaches the buildings with
//! [`Scenario::with_buildings`](super::Scenario::with_buildings).
//!
//! `los_source` is `"map"` (a covered link's LoS state from the terrain and buildings) or
//! `"statistical"` (the model's LoS probability). It defaults to `"map"` when the scenario has
//! `[terrain]` or `[buildings]`, else to `"statistical"`; `"map"` without either is refused.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{field_error, ScenarioError};
use crate::buildings::Buildings;
use crate::obstruction::LosSource;
use trackplan_geo::BuildingCrs;

/// `[buildings]` as written.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawBuildings {
    /// The footprints: a GeoJSON `FeatureCollection` of polygons with heights.
    pub file: String,
    /// `"wgs84"` (longitude, latitude; the default) or `"local"` (the area's metres).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crs: Option<String>,
}

/// `[buildings]` checked.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildingsSpec {
    /// The file, as written in the scenario.
    pub file: String,
    /// The frame of its coordinates.
    pub crs: BuildingCrs,
}

/// Checks `[buildings]`: a file name, a known frame, and an origin for WGS84 footprints.
pub(super) fn validate_buildings(
    raw: &RawBuildings,
    has_geo: bool,
) -> Result<BuildingsSpec, ScenarioError> {
    if raw.file.trim().is_empty() {
        return Err(field_error("buildings.file", "give the buildings' file"));
    }
    let crs = match raw.crs.as_deref() {
        None | Some("wgs84") | Some("WGS84") | Some("EPSG:4326") => BuildingCrs::Wgs84,
        Some("local") => BuildingCrs::Local,
        Some(other) => {
            return Err(field_error(
                "buildings.crs",
                format!("unknown CRS {other:?}: use \"wgs84\" (longitude, latitude) or \"local\" (metres on the area's plane); reproject other frames, e.g. ogr2ogr -t_srs EPSG:4326"),
            ))
        }
    };
    if crs == BuildingCrs::Wgs84 && !has_geo {
        return Err(field_error(
            "buildings.crs",
            "footprints in WGS84 need a [geo] origin to place them on the area (or crs = \"local\")",
        ));
    }
    Ok(BuildingsSpec {
        file: raw.file.clone(),
        crs,
    })
}

/// The `los_source` written: `[radio]`'s, or with `[[networks]]` the networks' (which must agree:
/// it applies to the whole map).
pub(super) fn los_source_of(
    radio: &super::RawRadio,
    networks: Option<&[super::RawNetwork]>,
) -> Result<Option<LosSource>, ScenarioError> {
    let mut found = radio.los_source;
    for (k, n) in networks.unwrap_or_default().iter().enumerate() {
        match (found, n.radio.los_source) {
            (Some(a), Some(b)) if a != b => {
                return Err(field_error(
                    format!("networks[{k}].radio.los_source"),
                    "every network must give the same los_source (it applies to the whole map)",
                ))
            }
            (None, b) => found = b,
            _ => {}
        }
    }
    Ok(found)
}

/// Checks `[radio] los_source` against the maps the scenario names.
pub(super) fn validate_los_source(
    raw: Option<LosSource>,
    has_map: bool,
) -> Result<LosSource, ScenarioError> {
    match raw {
        Some(LosSource::Map) if !has_map => Err(field_error(
            "radio.los_source",
            "\"map\" needs a [terrain] elevation model or [buildings]",
        )),
        Some(s) => Ok(s),
        None if has_map => Ok(LosSource::Map),
        None => Ok(LosSource::Statistical),
    }
}

/// The buildings attached to a scenario (shared, read once). Two are equal when they are the
/// same or read from the same file name.
#[derive(Clone, Debug)]
pub struct BuildingsModel(pub Arc<Buildings>);

impl PartialEq for BuildingsModel {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0.file() == other.0.file()
    }
}
