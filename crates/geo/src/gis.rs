//! GIS layers out: coverage hexagons, stations, and the flight path, in WGS84 GeoJSON and KML.
//!
//! Every writer returns the text; none reads or writes files.
//!
//! GeoJSON follows RFC 7946: positions are `[longitude, latitude]` or `[longitude, latitude,
//! altitude]` in WGS84 degrees (section 3.1.1); polygon rings are closed (first position repeated
//! last) and exterior rings are counter-clockwise, the right-hand rule of section 3.1.6; a line
//! or polygon crossing the 180th meridian is cut there into a `MultiLineString` / `MultiPolygon`
//! (section 3.1.9). Positions are rounded to 1e-7 degrees (about a centimetre). The third
//! coordinate, where there is one (the path, stations with a height), is the origin's ground
//! altitude (`[geo] ground_alt_m`, above mean sea level) plus the height above ground: the
//! flat-ground model of the whole crate. RFC 7946 asks for ellipsoidal heights; the geoid
//! separation (up to about 100 m) is not applied, and every layer with a third coordinate says so
//! in its `altitude_reference` member; the coverage layer (2-D polygons) has none.
//!
//! Properties are what GIS tools read without warnings (GDAL's GeoJSON and GeoPackage drivers):
//! integers as integers ([`GisValue::Int`]), reals, text, `null`; no arrays (a per-point list
//! is one `;`-joined string). Documents are compact unless `pretty` is asked for.
//!
//! KML follows OGC KML 2.2 (07-147r2): `lon,lat,alt` tuples, `altitudeMode` `relativeToGround`
//! for the path (heights above ground, no geoid question) and `clampToGround` for `O`, `D` and the
//! zones. XML text is escaped (`& < > " '`); control characters that XML 1.0 cannot hold at all
//! (U+0000-U+001F except tab, line feed and carriage return) are refused with an error naming the
//! field.
//!
//! The cut at the antimeridian interpolates linearly in longitude and latitude between the two
//! positions on either side; over the short legs of a flight (kilometres) this is the geodesic to
//! well under a millimetre of latitude.

use std::fmt::Write as _;

use serde_json::{json, Map, Value};
use thiserror::Error;

use crate::ltp::LocalTangentPlane;
use crate::mission::{FlightMission, MissionError};

/// The `altitude_reference` member written into every GeoJSON document with a third coordinate.
pub const ALTITUDE_REFERENCE: &str =
    "third coordinate = ground altitude AMSL at the origin + height above ground (m); geoid separation not applied";

/// Errors writing a GIS layer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GisError {
    /// A property name that is empty or appears twice.
    #[error("columns[{index}]: property name {name:?} is empty or repeated")]
    Column {
        /// Index in `columns`.
        index: usize,
        /// The name.
        name: String,
    },
    /// A feature with another number of values than there are columns.
    #[error("{layer}[{index}].values: {got} values for {want} columns")]
    ValueCount {
        /// `cells` or `stations`.
        layer: &'static str,
        /// Index of the feature.
        index: usize,
        /// Values given.
        got: usize,
        /// Columns given.
        want: usize,
    },
    /// A polygon with fewer than 3 vertices or a coordinate that is not finite.
    #[error("{field}: {reason}")]
    Geometry {
        /// The field, e.g. `cells[3].polygon_m`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// Text with a control character that XML 1.0 cannot hold.
    #[error("{field}: control character U+{code:04X} cannot be written in XML")]
    Text {
        /// The field.
        field: String,
        /// The character's code point.
        code: u32,
    },
}

/// Whether XML 1.0 forbids `c` outright (C0 controls other than tab, line feed, carriage return;
/// also U+FFFE and U+FFFF), so that it cannot be written even as a character reference.
pub fn xml_forbidden(c: char) -> bool {
    (c < '\u{20}' && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{FFFE}' | '\u{FFFF}')
}

/// Escapes `& < > " '` for XML text and attributes. Callers refuse [`xml_forbidden`] characters
/// first.
pub fn xml_escape(text: &str) -> String {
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

/// One property value of a GIS feature.
#[derive(Debug, Clone, PartialEq)]
pub enum GisValue {
    /// An integer (ids, axial coordinates, MCS indices, counts), written without a decimal point.
    Int(i64),
    /// A real; a non-finite one is written `null`.
    Real(f64),
    /// Text.
    Text(String),
    /// No value: `null`.
    Null,
}

impl GisValue {
    fn to_json(&self) -> Value {
        match self {
            GisValue::Int(i) => json!(i),
            GisValue::Real(x) if x.is_finite() => json!(x),
            GisValue::Text(t) => json!(t),
            _ => Value::Null,
        }
    }
}

/// One AU of a coverage layer: its polygon in local metres and one value per column.
#[derive(Debug, Clone, PartialEq)]
pub struct GisCell {
    /// Vertices in local metres (at least 3, either orientation, ring not closed).
    pub polygon_m: Vec<(f64, f64)>,
    /// One value per column.
    pub values: Vec<GisValue>,
}

/// One station of a station layer.
#[derive(Debug, Clone, PartialEq)]
pub struct GisStation {
    /// East, metres.
    pub x_m: f64,
    /// North, metres.
    pub y_m: f64,
    /// Antenna height above ground, metres: gives the position a third coordinate.
    pub height_m: Option<f64>,
    /// Written as the `name` property when given.
    pub label: Option<String>,
    /// One value per column.
    pub values: Vec<GisValue>,
}

/// A position `[lon, lat]` or `[lon, lat, alt]` as (lon, lat, alt).
type Pos = (f64, f64, Option<f64>);

/// A degree value rounded to 1e-7 (its shortest decimal form has at most 7 decimals).
pub fn round_deg(deg: f64) -> f64 {
    (deg * 1e7).round() / 1e7
}

fn pos_json(p: Pos) -> Value {
    match p.2 {
        Some(a) => json!([round_deg(p.0), round_deg(p.1), a]),
        None => json!([round_deg(p.0), round_deg(p.1)]),
    }
}

/// Splits a line of positions where it crosses the 180th meridian (a step of more than 180
/// degrees of longitude), adding the crossing point at `±180` to both sides (RFC 7946 section
/// 3.1.9). One part when it does not cross. Altitudes, when given, are interpolated too.
pub fn split_at_antimeridian(
    line: &[(f64, f64, Option<f64>)],
) -> Vec<Vec<(f64, f64, Option<f64>)>> {
    let mut parts: Vec<Vec<Pos>> = vec![Vec::new()];
    for (i, &p) in line.iter().enumerate() {
        if i > 0 {
            let q = line[i - 1];
            let d = p.0 - q.0;
            if d.abs() > 180.0 {
                // Unwrap p next to q, then cut at the meridian on q's side.
                let side = if q.0 >= 0.0 { 180.0 } else { -180.0 };
                let p_lon = if d < 0.0 { p.0 + 360.0 } else { p.0 - 360.0 };
                let t = (side - q.0) / (p_lon - q.0);
                let lat = q.1 + t * (p.1 - q.1);
                let alt = match (q.2, p.2) {
                    (Some(a), Some(b)) => Some(a + t * (b - a)),
                    _ => None,
                };
                if let Some(last) = parts.last_mut() {
                    last.push((side, lat, alt));
                }
                parts.push(vec![(-side, lat, alt)]);
            }
        }
        if let Some(last) = parts.last_mut() {
            last.push(p);
        }
    }
    parts
}

/// The geodetic ring of a local polygon: counter-clockwise (in unwrapped longitude, latitude),
/// closed, cut at the antimeridian into one ring per side (Sutherland-Hodgman against the
/// meridian, exact for the convex AU hexagons; for a concave zone that straddles the meridian the
/// pieces may share an edge along it).
fn geodetic_rings(plane: &LocalTangentPlane, poly: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut ring: Vec<(f64, f64)> = poly
        .iter()
        .map(|&(x, y)| {
            let (lat, lon) = plane.to_geodetic(x, y);
            (lon, lat)
        })
        .collect();
    // Unwrap longitudes next to the first vertex.
    let lon0 = ring[0].0;
    for v in &mut ring {
        while v.0 - lon0 > 180.0 {
            v.0 -= 360.0;
        }
        while v.0 - lon0 < -180.0 {
            v.0 += 360.0;
        }
    }
    let area2: f64 = (0..ring.len())
        .map(|i| {
            let (p, q) = (ring[i], ring[(i + 1) % ring.len()]);
            p.0 * q.1 - q.0 * p.1
        })
        .sum();
    if area2 < 0.0 {
        ring.reverse();
    }
    let (lo, hi) = ring.iter().fold((f64::MAX, f64::MIN), |(lo, hi), v| {
        (lo.min(v.0), hi.max(v.0))
    });
    let mut rings = Vec::new();
    if hi > 180.0 || lo < -180.0 {
        let m = if hi > 180.0 { 180.0 } else { -180.0 };
        for keep_west in [true, false] {
            let piece = clip_at_meridian(&ring, m, keep_west);
            if piece.len() >= 3 {
                // East of +180 moves by -360, west of -180 by +360; the other piece stays.
                let shift = match (m > 0.0, keep_west) {
                    (true, false) => -360.0,
                    (false, true) => 360.0,
                    _ => 0.0,
                };
                rings.push(piece.into_iter().map(|(x, y)| (x + shift, y)).collect());
            }
        }
    } else {
        rings.push(ring);
    }
    for r in &mut rings {
        let first = r[0];
        r.push(first);
    }
    rings
}

/// Sutherland-Hodgman clip of a ring against `lon <= m` (`keep_west`) or `lon >= m`.
fn clip_at_meridian(ring: &[(f64, f64)], m: f64, keep_west: bool) -> Vec<(f64, f64)> {
    let inside = |p: (f64, f64)| if keep_west { p.0 <= m } else { p.0 >= m };
    let mut out = Vec::new();
    for i in 0..ring.len() {
        let (p, q) = (ring[i], ring[(i + 1) % ring.len()]);
        if inside(p) {
            out.push(p);
        }
        if inside(p) != inside(q) {
            let t = (m - p.0) / (q.0 - p.0);
            out.push((m, p.1 + t * (q.1 - p.1)));
        }
    }
    out
}

fn polygon_geometry(plane: &LocalTangentPlane, poly: &[(f64, f64)]) -> Value {
    let rings = geodetic_rings(plane, poly);
    let ring_json = |r: &Vec<(f64, f64)>| -> Value {
        Value::Array(
            r.iter()
                .map(|&(lon, lat)| json!([round_deg(lon), round_deg(lat)]))
                .collect(),
        )
    };
    if rings.len() == 1 {
        json!({ "type": "Polygon", "coordinates": [ring_json(&rings[0])] })
    } else {
        let polys: Vec<Value> = rings.iter().map(|r| json!([ring_json(r)])).collect();
        json!({ "type": "MultiPolygon", "coordinates": polys })
    }
}

fn check_columns(columns: &[&str]) -> Result<(), GisError> {
    for (index, name) in columns.iter().enumerate() {
        if name.is_empty() || columns[..index].contains(name) {
            return Err(GisError::Column {
                index,
                name: name.to_string(),
            });
        }
    }
    Ok(())
}

fn check_poly(field: String, poly: &[(f64, f64)]) -> Result<(), GisError> {
    if poly.len() < 3 {
        return Err(GisError::Geometry {
            field,
            reason: format!("{} vertices, at least 3 needed", poly.len()),
        });
    }
    if let Some(i) = poly
        .iter()
        .position(|v| !(v.0.is_finite() && v.1.is_finite()))
    {
        return Err(GisError::Geometry {
            field,
            reason: format!("vertex {i} is not finite"),
        });
    }
    Ok(())
}

fn properties(columns: &[&str], values: &[GisValue]) -> Map<String, Value> {
    columns
        .iter()
        .zip(values)
        .map(|(c, v)| (c.to_string(), v.to_json()))
        .collect()
}

/// A `FeatureCollection`; `three_d` adds the `altitude_reference` member.
fn collection(name: &str, features: Vec<Value>, three_d: bool, pretty: bool) -> String {
    let mut doc = Map::new();
    doc.insert("type".into(), json!("FeatureCollection"));
    doc.insert("name".into(), json!(name));
    if three_d {
        doc.insert("altitude_reference".into(), json!(ALTITUDE_REFERENCE));
    }
    doc.insert("features".into(), Value::Array(features));
    let doc = Value::Object(doc);
    let mut s = if pretty {
        serde_json::to_string_pretty(&doc)
    } else {
        serde_json::to_string(&doc)
    }
    .unwrap_or_default();
    s.push('\n');
    s
}

/// Numbers joined with `;` (a per-point list as one text property).
fn joined(values: impl Iterator<Item = f64>) -> String {
    values.map(|v| format!("{v}")).collect::<Vec<_>>().join(";")
}

/// The coverage layer: one `Polygon` feature per AU (its hexagon in WGS84, counter-clockwise,
/// closed; a `MultiPolygon` if it straddles the antimeridian) with the properties `columns[k] =
/// values[k]`, in a `FeatureCollection` named `name`; indented when `pretty`.
///
/// # Errors
/// [`GisError::Column`] for an empty or repeated column name, [`GisError::ValueCount`] and
/// [`GisError::Geometry`] naming the cell.
pub fn coverage_geojson(
    plane: &LocalTangentPlane,
    name: &str,
    columns: &[&str],
    cells: &[GisCell],
    pretty: bool,
) -> Result<String, GisError> {
    check_columns(columns)?;
    let mut features = Vec::with_capacity(cells.len());
    for (index, c) in cells.iter().enumerate() {
        if c.values.len() != columns.len() {
            return Err(GisError::ValueCount {
                layer: "cells",
                index,
                got: c.values.len(),
                want: columns.len(),
            });
        }
        check_poly(format!("cells[{index}].polygon_m"), &c.polygon_m)?;
        features.push(json!({
            "type": "Feature",
            "geometry": polygon_geometry(plane, &c.polygon_m),
            "properties": properties(columns, &c.values)
        }));
    }
    Ok(collection(name, features, false, pretty))
}

/// The station layer: one `Point` feature per station, `[lon, lat]` or, with a height,
/// `[lon, lat, ground AMSL + height]`; properties `name` (the label, when given), `height_m`
/// (when given) and the columns; indented when `pretty`.
///
/// # Errors
/// As [`coverage_geojson`]; [`GisError::Geometry`] for a position or height that is not finite.
pub fn stations_geojson(
    plane: &LocalTangentPlane,
    name: &str,
    columns: &[&str],
    stations: &[GisStation],
    pretty: bool,
) -> Result<String, GisError> {
    check_columns(columns)?;
    let mut features = Vec::with_capacity(stations.len());
    for (index, s) in stations.iter().enumerate() {
        if s.values.len() != columns.len() {
            return Err(GisError::ValueCount {
                layer: "stations",
                index,
                got: s.values.len(),
                want: columns.len(),
            });
        }
        let finite =
            s.x_m.is_finite() && s.y_m.is_finite() && s.height_m.is_none_or(f64::is_finite);
        if !finite {
            return Err(GisError::Geometry {
                field: format!("stations[{index}]"),
                reason: "position or height is not finite".into(),
            });
        }
        let (lat, lon) = plane.to_geodetic(s.x_m, s.y_m);
        let alt = s.height_m.map(|h| plane.origin_alt_m() + h);
        let mut props = Map::new();
        if let Some(l) = &s.label {
            props.insert("name".into(), json!(l));
        }
        if let Some(h) = s.height_m {
            props.insert("height_m".into(), json!(h));
        }
        props.extend(properties(columns, &s.values));
        features.push(json!({
            "type": "Feature",
            "geometry": { "type": "Point", "coordinates": pos_json((lon, lat, alt)) },
            "properties": props
        }));
    }
    let three_d = stations.iter().any(|s| s.height_m.is_some());
    Ok(collection(name, features, three_d, pretty))
}

/// The flight's positions `(lon, lat, ground AMSL + z)`.
fn path_positions(m: &FlightMission) -> Vec<Pos> {
    m.points
        .iter()
        .map(|p| {
            let (lat, lon) = m.plane.to_geodetic(p.x_m, p.y_m);
            (lon, lat, Some(m.plane.origin_alt_m() + p.z_m))
        })
        .collect()
}

/// The flight as a GeoJSON `FeatureCollection`: the path (`LineString` of 3-D positions, a
/// `MultiLineString` when it crosses the antimeridian, a `Point` for a one-point path) with the
/// properties `name`, `role` = `"path"`, `waypoints`, `altitudes_agl_m` and `speeds_m_per_s` (per
/// point, `;`-joined); `O` and `D` as `Point` features on the ground with `name` `"O"` / `"D"` and `role`
/// `"origin"` / `"destination"`; each no-fly zone as a `Polygon` with `name`, `role` =
/// `"no_fly"`, `floor_m` and `ceiling_m` (`null` when open).
///
/// # Errors
/// As [`crate::flight::check_flight`] (the caller checks; this only refuses empty paths).
pub fn path_geojson(m: &FlightMission) -> Result<String, MissionError> {
    if m.points.is_empty() {
        return Err(MissionError::EmptyPath);
    }
    let pos = path_positions(m);
    let geometry = if pos.len() == 1 {
        json!({ "type": "Point", "coordinates": pos_json(pos[0]) })
    } else {
        let parts = split_at_antimeridian(&pos);
        let line = |p: &Vec<Pos>| Value::Array(p.iter().map(|&q| pos_json(q)).collect());
        if parts.len() == 1 {
            json!({ "type": "LineString", "coordinates": line(&parts[0]) })
        } else {
            let lines: Vec<Value> = parts.iter().map(line).collect();
            json!({ "type": "MultiLineString", "coordinates": lines })
        }
    };
    let ground = m.plane.origin_alt_m();
    let end_point = |p: Pos, name: &str, role: &str| {
        json!({
            "type": "Feature",
            "geometry": { "type": "Point", "coordinates": pos_json((p.0, p.1, Some(ground))) },
            "properties": { "name": name, "role": role }
        })
    };
    let mut features = vec![
        json!({
            "type": "Feature",
            "geometry": geometry,
            "properties": {
                "name": m.name,
                "role": "path",
                "waypoints": m.points.len(),
                "altitudes_agl_m": joined(m.points.iter().map(|p| p.z_m)),
                "speeds_m_per_s": joined(m.points.iter().map(|p| p.speed_m_per_s)),
            }
        }),
        end_point(pos[0], "O", "origin"),
        end_point(pos[pos.len() - 1], "D", "destination"),
    ];
    for z in m.no_fly {
        features.push(json!({
            "type": "Feature",
            "geometry": polygon_geometry(m.plane, &z.polygon_m),
            "properties": {
                "name": z.name,
                "role": "no_fly",
                "floor_m": z.floor_m,
                "ceiling_m": z.ceiling_m
            }
        }));
    }
    Ok(collection(&m.name, features, true, false))
}

/// The flight as KML 2.2: a `Document` named after the mission with a `Placemark` for the path
/// (`LineString`, `relativeToGround`, `lon,lat,z` with `z` the height above ground; a `Point` for a
/// one-point path), `Placemark`s `O` and `D` (`Point`, `clampToGround`), and one `Placemark` per
/// no-fly zone (`Polygon`, `clampToGround`, its band in the `description`).
///
/// # Errors
/// [`MissionError::Text`] when a name holds a character XML cannot hold; an empty path.
pub fn path_kml(m: &FlightMission) -> Result<String, MissionError> {
    if m.points.is_empty() {
        return Err(MissionError::EmptyPath);
    }
    let text = |field: &str, t: &str| -> Result<String, MissionError> {
        match t.chars().find(|&c| xml_forbidden(c)) {
            Some(c) => Err(MissionError::Text {
                field: field.to_string(),
                code: c as u32,
            }),
            None => Ok(xml_escape(t)),
        }
    };
    let name = text("name", &m.name)?;
    let coords: Vec<String> = m
        .points
        .iter()
        .map(|p| {
            let (lat, lon) = m.plane.to_geodetic(p.x_m, p.y_m);
            format!("{},{},{}", round_deg(lon), round_deg(lat), p.z_m)
        })
        .collect();
    let geometry = if coords.len() >= 2 {
        "LineString"
    } else {
        "Point"
    };
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str("<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n");
    let _ = writeln!(s, "  <name>{name}</name>");
    let _ = writeln!(
        s,
        "  <Placemark>\n    <name>{name}</name>\n    <{geometry}>"
    );
    s.push_str("      <altitudeMode>relativeToGround</altitudeMode>\n");
    let _ = writeln!(s, "      <coordinates>{}</coordinates>", coords.join(" "));
    let _ = writeln!(s, "    </{geometry}>\n  </Placemark>");
    let ends = [
        (&m.points[0], "O", "origin (take-off)"),
        (&m.points[m.points.len() - 1], "D", "destination (landing)"),
    ];
    for (p, n, what) in ends {
        let (lat, lon) = m.plane.to_geodetic(p.x_m, p.y_m);
        let (lat, lon) = (round_deg(lat), round_deg(lon));
        let _ = writeln!(
            s,
            "  <Placemark>\n    <name>{n}</name>\n    <description>{what}</description>\n    <Point>\n      <altitudeMode>clampToGround</altitudeMode>\n      <coordinates>{lon},{lat},0</coordinates>\n    </Point>\n  </Placemark>"
        );
    }
    for (i, z) in m.no_fly.iter().enumerate() {
        let zname = text(&format!("no_fly[{i}].name"), &z.name)?;
        let band = |v: Option<f64>, open: &str| v.map_or(open.to_string(), |x| format!("{x} m"));
        let rings = geodetic_rings(m.plane, &z.polygon_m);
        let _ = writeln!(
            s,
            "  <Placemark>\n    <name>{zname}</name>\n    <description>no-fly zone, floor {}, ceiling {} (above ground)</description>\n    <MultiGeometry>",
            band(z.floor_m, "ground"),
            band(z.ceiling_m, "none")
        );
        for r in rings {
            let c: Vec<String> = r
                .iter()
                .map(|&(lon, lat)| format!("{},{},0", round_deg(lon), round_deg(lat)))
                .collect();
            let _ = writeln!(
                s,
                "      <Polygon>\n        <altitudeMode>clampToGround</altitudeMode>\n        <outerBoundaryIs><LinearRing><coordinates>{}</coordinates></LinearRing></outerBoundaryIs>\n      </Polygon>",
                c.join(" ")
            );
        }
        s.push_str("    </MultiGeometry>\n  </Placemark>\n");
    }
    s.push_str("</Document>\n</kml>\n");
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_adds_the_crossing_on_both_sides() {
        let line = [(179.0, 10.0, Some(0.0)), (-179.0, 12.0, Some(20.0))];
        let parts = split_at_antimeridian(&line);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0].len(), 2);
        assert_eq!(parts[0][1].0, 180.0);
        assert_eq!(parts[1][0].0, -180.0);
        assert!((parts[0][1].1 - 11.0).abs() < 1e-12);
        assert_eq!(parts[0][1].2, Some(10.0));
        let westward = [(-179.5, 0.0, None), (179.5, 1.0, None)];
        let parts = split_at_antimeridian(&westward);
        assert_eq!(parts[0][1].0, -180.0);
        assert_eq!(parts[1][0].0, 180.0);
        assert!((parts[0][1].1 - 0.5).abs() < 1e-12);
        assert_eq!(
            split_at_antimeridian(&[(1.0, 1.0, None), (2.0, 2.0, None)]).len(),
            1
        );
    }

    #[test]
    fn forbidden_characters() {
        assert!(xml_forbidden('\u{1}') && xml_forbidden('\u{1F}') && xml_forbidden('\u{FFFF}'));
        assert!(!xml_forbidden('\t') && !xml_forbidden('\n') && !xml_forbidden('é'));
        assert_eq!(xml_escape("a<b>&\"'"), "a&lt;b&gt;&amp;&quot;&apos;");
    }

    #[test]
    fn rings_are_counter_clockwise_and_closed() {
        let plane = LocalTangentPlane::new(10.0, 20.0, 0.0).unwrap();
        // Clockwise input.
        let rings = geodetic_rings(
            &plane,
            &[(0.0, 0.0), (0.0, 10.0), (10.0, 10.0), (10.0, 0.0)],
        );
        assert_eq!(rings.len(), 1);
        let r = &rings[0];
        assert_eq!(r.first(), r.last());
        let area2: f64 = r
            .windows(2)
            .map(|w| w[0].0 * w[1].1 - w[1].0 * w[0].1)
            .sum();
        assert!(area2 > 0.0);
    }

    #[test]
    fn a_hexagon_on_the_antimeridian_is_cut_in_two() {
        let plane = LocalTangentPlane::new(0.0, 179.9995, 0.0).unwrap();
        let hex = crate::legs::flat_top_hexagon_m(55.0, 0.0, 20.0);
        let rings = geodetic_rings(&plane, &hex);
        assert_eq!(rings.len(), 2, "{rings:?}");
        for r in &rings {
            assert!(r.iter().all(|v| (-180.0..=180.0).contains(&v.0)), "{r:?}");
            let area2: f64 = r
                .windows(2)
                .map(|w| w[0].0 * w[1].1 - w[1].0 * w[0].1)
                .sum();
            assert!(area2 > 0.0);
        }
    }
}
