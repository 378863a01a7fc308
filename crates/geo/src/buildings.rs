//! Building footprints from GeoJSON: polygons and multipolygons with a height.
//!
//! - **Geometry**: `Polygon` or `MultiPolygon` features; each polygon's outer ring is a footprint
//!   (inner rings, courtyards, are read and left out: the footprint is built over its holes).
//!   Other geometry types are refused.
//! - **Height above the ground**, m, from the first of the feature's properties that is present:
//!   `height_m` (a number), OpenStreetMap's `height` (a number or a string `"12"`, `"12 m"`,
//!   `"12.5m"`), `building:levels` (a number or numeric string) times [`METRES_PER_LEVEL`].
//!   Missing, negative, non-finite or unreadable heights are refused.
//! - **Coordinates**: longitude and latitude (WGS84, RFC 7946; a `crs` member must name CRS84 or
//!   EPSG:4326), or, with [`BuildingCrs::Local`], metres east and north on the area's plane (a
//!   `crs` member is then not read: the caller states the frame).
//! - **Bounds**: at most [`MAX_BUILDINGS`] features, [`MAX_RING_VERTICES`] vertices per ring and
//!   [`MAX_TOTAL_VERTICES`] in all; the text itself is bounded by the caller's reader
//!   ([`crate::stations::decode_station_reader`]).
//!
//! Each refusal names the feature by its 0-based index and its `id` (the feature's `id` member,
//! else an `id`, `@id` or `osm_id` property) when it has one.

use serde_json::Value;

/// Metres per storey for `building:levels`.
pub const METRES_PER_LEVEL: f64 = 3.0;
/// Most building features in one file.
pub const MAX_BUILDINGS: usize = 1_000_000;
/// Most vertices of one ring.
pub const MAX_RING_VERTICES: usize = 5_000;
/// Most vertices of all rings together.
pub const MAX_TOTAL_VERTICES: usize = 20_000_000;

/// The frame of the coordinates of a buildings file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BuildingCrs {
    /// Longitude and latitude in degrees, WGS84.
    Wgs84,
    /// Metres east and north on the scenario's plane.
    Local,
}

/// One footprint read from the file, before it is placed on the area.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildingRecord {
    /// 0-based index of the feature in the file.
    pub index: usize,
    /// The feature's id, if it has one.
    pub id: Option<String>,
    /// The outer ring of each polygon, `[lon, lat]` or `[x_m, y_m]`, closing vertex kept as given.
    pub rings: Vec<Vec<[f64; 2]>>,
    /// Height above the ground, m.
    pub height_m: f64,
}

/// Why a buildings file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildingsError {
    /// Not JSON, or not a `FeatureCollection`.
    #[error("line {line}, column {column}: {reason}")]
    Json {
        /// 1-based line (0: the whole file).
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        reason: String,
    },
    /// The file names a coordinate system that is not WGS84.
    #[error("\"crs\" is {0}: only WGS84 longitude/latitude (CRS84 or EPSG:4326) is read, or metres on the area's plane with crs = \"local\" in [buildings]; reproject the file, e.g. ogr2ogr -t_srs EPSG:4326 out.geojson in.geojson")]
    UnknownCrs(String),
    /// One feature is malformed.
    #[error("feature {index}{}: {field}: {reason}", id.as_ref().map(|i| format!(" (id {i:?})")).unwrap_or_default())]
    BadFeature {
        /// 0-based index.
        index: usize,
        /// Its id, if any.
        id: Option<String>,
        /// The member or property at fault.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A bound is passed.
    #[error("the file is too large: {0}")]
    TooLarge(String),
}

/// Reads the footprints of a GeoJSON `FeatureCollection` (module docs).
///
/// # Errors
/// [`BuildingsError`]: the first problem found, naming the feature.
pub fn parse_buildings_geojson(
    text: &str,
    crs: BuildingCrs,
) -> Result<Vec<BuildingRecord>, BuildingsError> {
    let json = |f: crate::geojson::JsonFault| BuildingsError::Json {
        line: f.line,
        column: f.column,
        reason: f.reason,
    };
    let collection = crate::geojson::feature_collection(text).map_err(json)?;
    if crs == BuildingCrs::Wgs84 {
        if let Some(name) = collection.foreign_crs() {
            return Err(BuildingsError::UnknownCrs(name));
        }
    }
    let features = collection.features().map_err(json)?;
    if features.len() > MAX_BUILDINGS {
        return Err(BuildingsError::TooLarge(format!(
            "{} features; at most {MAX_BUILDINGS}",
            features.len()
        )));
    }
    let mut out = Vec::with_capacity(features.len());
    let mut total = 0usize;
    for (index, raw) in features.iter().enumerate() {
        let f: Value = serde_json::from_str(raw.get()).unwrap_or(Value::Null);
        let id = feature_id(&f);
        let bad = |field: &str, reason: String| BuildingsError::BadFeature {
            index,
            id: id.clone(),
            field: field.to_string(),
            reason,
        };
        let record = read_feature(&f, crs).map_err(|(field, reason)| bad(field, reason))?;
        total += record.rings.iter().map(Vec::len).sum::<usize>();
        if total > MAX_TOTAL_VERTICES {
            return Err(BuildingsError::TooLarge(format!(
                "more than {MAX_TOTAL_VERTICES} vertices in all"
            )));
        }
        out.push(BuildingRecord {
            index,
            id,
            ..record
        });
    }
    Ok(out)
}

/// The feature's `id` member, else its `id`, `@id` or `osm_id` property.
fn feature_id(f: &Value) -> Option<String> {
    let text = |v: &Value| match v {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        _ => None,
    };
    f.get("id").and_then(text).or_else(|| {
        let props = f.get("properties")?;
        ["id", "@id", "osm_id"]
            .iter()
            .find_map(|k| props.get(*k).and_then(text))
    })
}

type Problem = (&'static str, String);

fn read_feature(f: &Value, crs: BuildingCrs) -> Result<BuildingRecord, Problem> {
    if f.get("type").and_then(Value::as_str) != Some("Feature") {
        return Err(("type", "not a Feature".into()));
    }
    let geom = f
        .get("geometry")
        .filter(|g| g.is_object())
        .ok_or(("geometry", "missing or null".to_string()))?;
    let coords = geom
        .get("coordinates")
        .and_then(Value::as_array)
        .ok_or(("coordinates", "missing or not an array".to_string()))?;
    let polygons: Vec<&Value> = match geom.get("type").and_then(Value::as_str).unwrap_or("") {
        "Polygon" => vec![geom.get("coordinates").expect("checked")],
        "MultiPolygon" => coords.iter().collect(),
        other => {
            return Err((
                "geometry",
                format!("type {other:?} is not \"Polygon\" or \"MultiPolygon\""),
            ))
        }
    };
    if polygons.is_empty() {
        return Err(("coordinates", "a MultiPolygon without polygons".into()));
    }
    let mut rings = Vec::with_capacity(polygons.len());
    for (p, poly) in polygons.iter().enumerate() {
        let outer = poly
            .as_array()
            .and_then(|r| r.first())
            .ok_or(("coordinates", format!("polygon {p} has no ring")))?;
        rings
            .push(read_ring(outer, crs).map_err(|r| ("coordinates", format!("polygon {p}: {r}")))?);
    }
    let height_m = height_of(f.get("properties").unwrap_or(&Value::Null))?;
    Ok(BuildingRecord {
        index: 0,
        id: None,
        rings,
        height_m,
    })
}

fn read_ring(ring: &Value, crs: BuildingCrs) -> Result<Vec<[f64; 2]>, String> {
    let pts = ring.as_array().ok_or("the ring is not an array")?;
    if pts.len() > MAX_RING_VERTICES + 1 {
        return Err(format!(
            "{} vertices; a ring may have at most {MAX_RING_VERTICES} (simplify it, e.g. to 0.5 m)",
            pts.len()
        ));
    }
    if pts.len() < 4 {
        return Err(format!(
            "{} positions; a ring needs at least 4 (3 vertices and the closing one)",
            pts.len()
        ));
    }
    let mut out = Vec::with_capacity(pts.len());
    for (k, p) in pts.iter().enumerate() {
        let xy = p
            .as_array()
            .filter(|a| (2..=3).contains(&a.len()))
            .and_then(|a| Some([a[0].as_f64()?, a[1].as_f64()?]))
            .ok_or(format!("position {k} is not [x, y] numbers"))?;
        if crs == BuildingCrs::Wgs84 {
            crate::ltp::check_lon_deg("longitude", xy[0])
                .and_then(|_| crate::ltp::check_lat_deg("latitude", xy[1]))
                .map_err(|e| format!("position {k}: {e}"))?;
        } else if !(xy[0].is_finite() && xy[1].is_finite()) {
            return Err(format!("position {k} is not finite"));
        }
        out.push(xy);
    }
    Ok(out)
}

/// The height above the ground (module docs).
fn height_of(props: &Value) -> Result<f64, Problem> {
    let checked = |field: &'static str, h: f64| -> Result<f64, Problem> {
        if !h.is_finite() || h < 0.0 {
            return Err((
                field,
                format!("{h} m: a height must be a finite number >= 0"),
            ));
        }
        Ok(h)
    };
    if let Some(v) = props.get("height_m").filter(|v| !v.is_null()) {
        let h = v
            .as_f64()
            .ok_or(("height_m", format!("{v} is not a number")))?;
        return checked("height_m", h);
    }
    if let Some(v) = props.get("height").filter(|v| !v.is_null()) {
        let h = match v {
            Value::Number(n) => n.as_f64(),
            Value::String(s) => parse_metres(s),
            _ => None,
        }
        .ok_or((
            "height",
            format!("{v} is not a height in metres (a number, \"12\" or \"12 m\")"),
        ))?;
        return checked("height", h);
    }
    if let Some(v) = props.get("building:levels").filter(|v| !v.is_null()) {
        let n = match v {
            Value::Number(n) => n.as_f64(),
            Value::String(s) => s.trim().parse::<f64>().ok(),
            _ => None,
        }
        .ok_or(("building:levels", format!("{v} is not a number of storeys")))?;
        return checked("building:levels", n * METRES_PER_LEVEL);
    }
    Err((
        "properties",
        "no height: give height_m, height or building:levels".into(),
    ))
}

/// `"12"`, `"12 m"`, `"12.5m"` -> metres; anything else (feet, ranges) -> `None`.
fn parse_metres(s: &str) -> Option<f64> {
    let t = s.trim();
    let t = t.strip_suffix('m').map(str::trim_end).unwrap_or(t);
    t.parse::<f64>().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fc(features: &str) -> String {
        format!(r#"{{"type":"FeatureCollection","features":[{features}]}}"#)
    }

    const SQUARE: &str = r#"{"type":"Polygon","coordinates":[[[0,0],[10,0],[10,10],[0,10],[0,0]],[[2,2],[3,2],[3,3],[2,2]]]}"#;

    #[test]
    fn heights_from_each_property_and_polygons_of_both_kinds() {
        let text = fc(&[
            format!(r#"{{"type":"Feature","id":7,"geometry":{SQUARE},"properties":{{"height_m":12.5}}}}"#),
            format!(r#"{{"type":"Feature","geometry":{SQUARE},"properties":{{"height":"20 m"}}}}"#),
            format!(r#"{{"type":"Feature","geometry":{SQUARE},"properties":{{"height":"7.5m"}}}}"#),
            format!(r#"{{"type":"Feature","geometry":{SQUARE},"properties":{{"height":9}}}}"#),
            format!(r#"{{"type":"Feature","geometry":{SQUARE},"properties":{{"building:levels":"4"}}}}"#),
            r#"{"type":"Feature","geometry":{"type":"MultiPolygon","coordinates":[[[[0,0],[1,0],[1,1],[0,0]]],[[[5,5],[6,5],[6,6],[5,5]]]]},"properties":{"building:levels":2,"osm_id":"w1"}}"#.to_string(),
        ]
        .join(","));
        let b = parse_buildings_geojson(&text, BuildingCrs::Local).unwrap();
        let h: Vec<f64> = b.iter().map(|r| r.height_m).collect();
        assert_eq!(h, vec![12.5, 20.0, 7.5, 9.0, 12.0, 6.0]);
        assert_eq!(b[0].id.as_deref(), Some("7"));
        assert_eq!(b[5].id.as_deref(), Some("w1"));
        // The hole is left out; each polygon of a multipolygon is a footprint.
        assert_eq!(b[0].rings.len(), 1);
        assert_eq!(b[0].rings[0].len(), 5);
        assert_eq!(b[5].rings.len(), 2);
    }

    #[test]
    fn bad_features_are_named_by_index_and_id() {
        let cases = [
            (
                r#""properties":{"height_m":-3}"#,
                "feature 0 (id \"b1\"): height_m: -3 m",
            ),
            (
                r#""properties":{}"#,
                "feature 0 (id \"b1\"): properties: no height",
            ),
            (
                r#""properties":{"height":"40'"}"#,
                "height: \"40'\" is not a height",
            ),
            (
                r#""properties":{"building:levels":"many"}"#,
                "building:levels",
            ),
        ];
        for (props, want) in cases {
            let text = fc(&format!(
                r#"{{"type":"Feature","id":"b1","geometry":{SQUARE},{props}}}"#
            ));
            let e = parse_buildings_geojson(&text, BuildingCrs::Local).unwrap_err();
            assert!(e.to_string().contains(want), "{e} / {want}");
        }
        let point = fc(
            r#"{"type":"Feature","geometry":{"type":"Point","coordinates":[1,2]},"properties":{"height_m":3}}"#,
        );
        let e = parse_buildings_geojson(&point, BuildingCrs::Wgs84).unwrap_err();
        assert!(e.to_string().contains("feature 0: geometry"), "{e}");
        let far = fc(
            r#"{"type":"Feature","geometry":{"type":"Polygon","coordinates":[[[0,95],[1,0],[1,1],[0,95]]]},"properties":{"height_m":3}}"#,
        );
        let e = parse_buildings_geojson(&far, BuildingCrs::Wgs84).unwrap_err();
        assert!(e.to_string().contains("position 0"), "{e}");
        let mercator = r#"{"type":"FeatureCollection","crs":{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::3857"}},"features":[]}"#;
        let e = parse_buildings_geojson(mercator, BuildingCrs::Wgs84).unwrap_err();
        assert!(matches!(e, BuildingsError::UnknownCrs(_)), "{e}");
        assert!(parse_buildings_geojson(mercator, BuildingCrs::Local).is_ok());
        assert!(parse_buildings_geojson("[1]", BuildingCrs::Local).is_err());
    }
}
