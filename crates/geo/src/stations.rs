//! Base-station files in: OpenCelliD CSV, a plain local-metres CSV, and GeoJSON points.
//!
//! Each parser takes the file's text and returns the stations in the scenario's local plane
//! ([`crate::LocalTangentPlane`], `x` east, `y` north, metres from the south-west corner), the rows
//! it could not read ([`SkippedRow`], only under [`BadRowPolicy::Skip`]) and counts of rows left out
//! on purpose (other radio, outside the area, merged into a site). No row disappears uncounted.
//!
//! Formats:
//! - OpenCelliD cell export (`cell_towers.csv` and the per-country files), columns
//!   `radio,mcc,net,area,cell,unit,lon,lat,range,samples,changeable,created,updated,averageSignal`
//!   (longitude before latitude), with or without that header row
//!   (<https://wiki.opencellid.org/wiki/Menu_map_view#database>).
//! - A plain CSV with header `x_m,y_m` and optional `height_m`, `power_dbm`, `label` columns.
//! - GeoJSON (RFC 7946) `FeatureCollection` of `Point` features, `[lon, lat]` or `[lon, lat, alt]`.

use std::collections::BTreeSet;
use std::io::Read;

use serde_json::Value;
use thiserror::Error;

use crate::ltp::{check_lat_deg, check_lon_deg, LocalTangentPlane};

/// Default radius within which OpenCelliD cells are merged into one site (50 m).
pub const DEFAULT_MERGE_RADIUS_M: f64 = 50.0;

/// The OpenCelliD columns in export order.
pub const OPENCELLID_COLUMNS: [&str; 14] = [
    "radio",
    "mcc",
    "net",
    "area",
    "cell",
    "unit",
    "lon",
    "lat",
    "range",
    "samples",
    "changeable",
    "created",
    "updated",
    "averageSignal",
];

/// The radio types OpenCelliD uses.
pub const OPENCELLID_RADIOS: [&str; 5] = ["GSM", "UMTS", "CDMA", "LTE", "NR"];

/// One base station (site) in local coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct StationRecord {
    /// East coordinate, metres from the area's south-west corner.
    pub x_m: f64,
    /// North coordinate, metres from the area's south-west corner.
    pub y_m: f64,
    /// Antenna height above ground in metres, when the file gives it.
    pub height_m: Option<f64>,
    /// Transmit power in dBm, when the file gives it.
    pub power_dbm: Option<f64>,
    /// A human-readable name (OpenCelliD: radio and cell identity; merged sites say how many).
    pub label: Option<String>,
    /// Sector azimuths, degrees clockwise from north, when the file gives them (GeoJSON
    /// `azimuths_deg`); checked with the scenario's sectors.
    pub azimuths_deg: Option<Vec<f64>>,
}

/// A row that could not be read and was skipped ([`BadRowPolicy::Skip`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SkippedRow {
    /// CSV: 1-based line number (the header is line 1). GeoJSON: the 0-based feature index.
    pub line: usize,
    /// The column, property or part that was wrong (e.g. `lat`, `geometry`).
    pub field: String,
    /// What was wrong with it.
    pub reason: String,
}

/// What a parser read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParsedStations {
    /// The stations (sites), in file order of their first cell.
    pub stations: Vec<StationRecord>,
    /// Rows that were malformed and skipped (never under [`BadRowPolicy::Reject`]).
    pub skipped: Vec<SkippedRow>,
    /// Cells merged into an earlier site (cells read = `stations.len() + merged` after filtering).
    pub merged: usize,
    /// Well-formed rows left out because they lie outside the area.
    pub outside_area: usize,
    /// Well-formed rows left out because their radio type was not asked for.
    pub other_radio: usize,
    /// Well-formed rows left out because they lie farther from the origin than the local plane
    /// holds ([`crate::ltp::MAX_PLANE_DISTANCE_M`]; also counted in `outside_area`).
    pub too_far: usize,
    /// The first of them: CSV line (1-based) or GeoJSON feature index (0-based).
    pub first_too_far: Option<usize>,
}

impl ParsedStations {
    /// Counts a row beyond the plane's reach (see [`ParsedStations::too_far`]).
    fn count_too_far(&mut self, line: usize) {
        self.too_far += 1;
        self.outside_area += 1;
        self.first_too_far.get_or_insert(line);
    }
}

/// What to do with a malformed row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BadRowPolicy {
    /// Skip it and record it in [`ParsedStations::skipped`].
    Skip,
    /// Fail on the first one with an error naming its line and column.
    #[default]
    Reject,
}

/// Options for [`parse_opencellid`].
#[derive(Debug, Clone, PartialEq)]
pub struct OpenCellIdOptions {
    /// Radio types to keep (case-insensitive: GSM, UMTS, CDMA, LTE, NR); empty keeps all.
    pub radios: Vec<String>,
    /// The area `(width_m, height_m)`: cells outside `[0, width_m] x [0, height_m]` are left out.
    pub area_m: (f64, f64),
    /// Cells within this distance of a site's centroid are merged into it; `0` disables merging.
    pub merge_radius_m: f64,
    /// What to do with a malformed row.
    pub on_bad_row: BadRowPolicy,
}

impl OpenCellIdOptions {
    /// All radios, merge radius [`DEFAULT_MERGE_RADIUS_M`], reject bad rows.
    pub fn new(area_m: (f64, f64)) -> Self {
        Self {
            radios: Vec::new(),
            area_m,
            merge_radius_m: DEFAULT_MERGE_RADIUS_M,
            on_bad_row: BadRowPolicy::Reject,
        }
    }
}

/// Options for [`parse_plain_csv`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PlainCsvOptions {
    /// What to do with a malformed row.
    pub on_bad_row: BadRowPolicy,
}

/// Options for [`parse_geojson`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GeoJsonOptions {
    /// When set, points outside `[0, width_m] x [0, height_m]` are left out (counted).
    pub area_m: Option<(f64, f64)>,
    /// What to do with a malformed feature.
    pub on_bad_row: BadRowPolicy,
}

/// Errors reading a base-station file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BsFileError {
    /// A malformed row under [`BadRowPolicy::Reject`].
    #[error("line {line}, column `{field}`: {reason}")]
    BadRow {
        /// 1-based line number (header = line 1).
        line: usize,
        /// The column that was wrong.
        field: String,
        /// What was wrong.
        reason: String,
    },
    /// A malformed GeoJSON feature under [`BadRowPolicy::Reject`].
    #[error("feature {index}, `{field}`: {reason}")]
    BadFeature {
        /// 0-based index in `features`.
        index: usize,
        /// The member that was wrong.
        field: String,
        /// What was wrong.
        reason: String,
    },
    /// A header column this format does not know.
    #[error("line 1: unknown column `{column}` (known: {known})")]
    UnknownColumn {
        /// The column as written.
        column: String,
        /// The known columns.
        known: String,
    },
    /// A required column is missing from the header.
    #[error("line 1: missing column `{column}`")]
    MissingColumn {
        /// The missing column.
        column: String,
    },
    /// A column appears twice in the header.
    #[error("line 1: column `{column}` appears twice")]
    DuplicateColumn {
        /// The repeated column.
        column: String,
    },
    /// The text is not JSON, or not a GeoJSON `FeatureCollection`.
    #[error("GeoJSON line {line}, column {column}: {reason}")]
    Json {
        /// 1-based line of the problem (0 when it concerns the whole document).
        line: usize,
        /// 1-based column of the problem (0 when it concerns the whole document).
        column: usize,
        /// What was wrong.
        reason: String,
    },
    /// Reading the input failed.
    #[error("line {line}: read error: {reason}")]
    Io {
        /// The line being read (0 when unknown).
        line: usize,
        /// The underlying error.
        reason: String,
    },
    /// The file is gzip-compressed and could not be decompressed.
    #[error("the file is gzip-compressed and its stream is broken ({reason}); gunzip it first to check it")]
    Compressed {
        /// The decompressor's message.
        reason: String,
    },
    /// The file (after decompression) is not UTF-8 text.
    #[error("byte {offset}: not UTF-8 text (is it a spreadsheet, or in another encoding? save it as UTF-8 CSV or GeoJSON)")]
    NotUtf8 {
        /// Offset of the first invalid byte.
        offset: usize,
    },
    /// The input passes one of the bounds of [`decode_station_reader`] or [`MAX_STATION_ROWS`].
    #[error("the file is too large: {reason}")]
    TooLarge {
        /// The bound passed, with its value.
        reason: String,
    },
    /// The input holds a NUL byte: it is not a text file.
    #[error("byte {offset}: a NUL byte: not a text file (is it compressed in another format than gzip?)")]
    NotText {
        /// Offset of the NUL byte in the text (after decompression).
        offset: usize,
    },
    /// Longitude/latitude stations without a geographic origin.
    #[error("{format} stations are in latitude/longitude: a geographic origin is needed")]
    NeedsOrigin {
        /// The format read.
        format: &'static str,
    },
    /// An option value that cannot be used.
    #[error("option `{field}`: {reason}")]
    InvalidOption {
        /// The option.
        field: String,
        /// What was wrong.
        reason: String,
    },
}

/// One problem with one row, before the policy decides.
struct RowProblem {
    field: String,
    reason: String,
}

fn problem(field: &str, reason: impl Into<String>) -> RowProblem {
    RowProblem {
        field: field.to_string(),
        reason: reason.into(),
    }
}

/// Applies the policy to a CSV row problem: `Ok(())` when skipped, `Err` when rejected.
fn handle_csv_problem(
    policy: BadRowPolicy,
    line: usize,
    p: RowProblem,
    out: &mut ParsedStations,
) -> Result<(), BsFileError> {
    match policy {
        BadRowPolicy::Skip => {
            out.skipped.push(SkippedRow {
                line,
                field: p.field,
                reason: p.reason,
            });
            Ok(())
        }
        BadRowPolicy::Reject => Err(BsFileError::BadRow {
            line,
            field: p.field,
            reason: p.reason,
        }),
    }
}

fn check_area(field: &str, area_m: (f64, f64)) -> Result<(), BsFileError> {
    let (w, h) = area_m;
    if w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 {
        Ok(())
    } else {
        Err(BsFileError::InvalidOption {
            field: field.to_string(),
            reason: format!("area ({w}, {h}) m must be positive and finite"),
        })
    }
}

fn inside_area(x_m: f64, y_m: f64, area_m: (f64, f64)) -> bool {
    (0.0..=area_m.0).contains(&x_m) && (0.0..=area_m.1).contains(&y_m)
}

fn parse_f64_field(field: &str, text: &str) -> Result<f64, RowProblem> {
    let v: f64 = text
        .parse()
        .map_err(|_| problem(field, format!("{text:?} is not a number")))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(problem(field, format!("{text:?} is not finite")))
    }
}

fn csv_reader<R: Read>(input: R) -> csv::Reader<R> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(input)
}

/// A read error is fatal; a malformed record (e.g. invalid UTF-8) is a row problem.
fn csv_record_error(e: csv::Error) -> Result<(usize, RowProblem), BsFileError> {
    let line = csv_error_line(&e);
    if let csv::ErrorKind::Io(io) = e.kind() {
        return Err(BsFileError::Io {
            line,
            reason: io.to_string(),
        });
    }
    Ok((line, problem("record", e.to_string())))
}

/// A record and its line, or `Ok(None)` for a malformed record that the policy skips (see
/// [`csv_record_error`] and [`handle_csv_problem`]).
fn checked_record(
    rec: Result<csv::StringRecord, csv::Error>,
    policy: BadRowPolicy,
    out: &mut ParsedStations,
) -> Result<Option<(csv::StringRecord, usize)>, BsFileError> {
    match rec {
        Ok(r) => {
            let line = record_line(&r);
            Ok(Some((r, line)))
        }
        Err(e) => {
            let (line, p) = csv_record_error(e)?;
            handle_csv_problem(policy, line, p, out)?;
            Ok(None)
        }
    }
}

fn record_line(rec: &csv::StringRecord) -> usize {
    rec.position().map_or(0, |p| p.line() as usize)
}

fn csv_error_line(e: &csv::Error) -> usize {
    e.position().map_or(0, |p| p.line() as usize)
}

/// One OpenCelliD cell after validation.
struct Cell {
    x_m: f64,
    y_m: f64,
    radio: String,
    label: String,
}

/// Greedy clustering of cells into sites, in file order.
///
/// Each cell joins the first existing site (in creation order) whose current centroid lies within
/// `radius_m` (Euclidean, local metres), which then moves to the mean of its cells; otherwise it
/// starts a new site. Deterministic for a given file order. Returns the sites and the number of
/// cells merged into an earlier site.
///
/// The sites' centroids are kept in square buckets of side `2 radius_m`: a centroid within
/// `radius_m` of a cell lies in the cell's bucket or one of its eight neighbours, so each cell
/// looks at the sites near it only, and the first of them is the first of all sites.
fn merge_cells(cells: Vec<Cell>, radius_m: f64) -> (Vec<StationRecord>, usize) {
    use std::collections::HashMap;
    struct Site {
        sum_x_m: f64,
        sum_y_m: f64,
        n: usize,
        first_label: String,
        radios: BTreeSet<String>,
    }
    impl Site {
        fn centroid(&self) -> (f64, f64) {
            (self.sum_x_m / self.n as f64, self.sum_y_m / self.n as f64)
        }
    }
    let side_m = 2.0 * radius_m;
    // Saturating casts: far or non-finite keys share an edge bucket, which only costs time.
    let key = |x: f64, y: f64| ((x / side_m).floor() as i64, (y / side_m).floor() as i64);
    let mut buckets: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let mut sites: Vec<Site> = Vec::new();
    let mut merged = 0;
    for c in cells {
        let hit = if radius_m > 0.0 {
            let (kx, ky) = key(c.x_m, c.y_m);
            let mut best: Option<usize> = None;
            for dx in -1..=1i64 {
                for dy in -1..=1i64 {
                    let k = (kx.saturating_add(dx), ky.saturating_add(dy));
                    for &i in buckets.get(&k).into_iter().flatten() {
                        let (cx, cy) = sites[i].centroid();
                        if (c.x_m - cx).hypot(c.y_m - cy) <= radius_m && best.is_none_or(|b| i < b)
                        {
                            best = Some(i);
                        }
                    }
                }
            }
            best
        } else {
            None
        };
        match hit {
            Some(i) => {
                let s = &mut sites[i];
                let before = {
                    let (cx, cy) = s.centroid();
                    key(cx, cy)
                };
                s.sum_x_m += c.x_m;
                s.sum_y_m += c.y_m;
                s.n += 1;
                s.radios.insert(c.radio);
                merged += 1;
                let after = {
                    let (cx, cy) = s.centroid();
                    key(cx, cy)
                };
                if before != after {
                    if let Some(v) = buckets.get_mut(&before) {
                        v.retain(|&j| j != i);
                    }
                    buckets.entry(after).or_default().push(i);
                }
            }
            None => {
                if radius_m > 0.0 {
                    buckets
                        .entry(key(c.x_m, c.y_m))
                        .or_default()
                        .push(sites.len());
                }
                sites.push(Site {
                    sum_x_m: c.x_m,
                    sum_y_m: c.y_m,
                    n: 1,
                    first_label: c.label,
                    radios: BTreeSet::from([c.radio]),
                })
            }
        }
    }
    let stations = sites
        .into_iter()
        .map(|s| {
            let label = if s.n == 1 {
                s.first_label
            } else {
                let radios: Vec<&str> = s.radios.iter().map(String::as_str).collect();
                format!(
                    "{} +{} merged ({})",
                    s.first_label,
                    s.n - 1,
                    radios.join("/")
                )
            };
            StationRecord {
                x_m: s.sum_x_m / s.n as f64,
                y_m: s.sum_y_m / s.n as f64,
                height_m: None,
                power_dbm: None,
                label: Some(label),
                azimuths_deg: None,
            }
        })
        .collect();
    (stations, merged)
}

/// Reads an OpenCelliD cell export.
///
/// A first row whose first field is `radio` is taken as the header (columns then found by name:
/// `radio`, `lon`, `lat` are required, the rest are kept for the label); without it the 14 columns
/// are in export order. Each row needs `radio` (one of [`OPENCELLID_RADIOS`]), `lon` in
/// `[-180, 180]` and `lat` in `[-90, 90]`, and as many fields as the header (14 without one).
/// Then, in order: rows farther than [`crate::ltp::MAX_PLANE_DISTANCE_M`] from the origin are
/// counted in `too_far` (and `outside_area`: the plane cannot place them, and they are outside any
/// area); rows of another radio type in `other_radio`; rows outside the area in `outside_area`; the rest are merged into sites by greedy clustering in file order (see
/// `merge_radius_m`: a cell joins the first site whose centroid is within the radius, the site
/// moves to the centroid of its cells), counted in `merged`. Height and power stay `None`
/// (OpenCelliD gives neither; `averageSignal` is what phones received).
///
/// # Errors
/// [`BsFileError::InvalidOption`] for an unknown radio name, a bad area or merge radius;
/// [`BsFileError::MissingColumn`] for a header without `radio`, `lon` or `lat`;
/// [`BsFileError::BadRow`] for the first malformed row under [`BadRowPolicy::Reject`].
pub fn parse_opencellid(
    text: &str,
    plane: &LocalTangentPlane,
    opts: &OpenCellIdOptions,
) -> Result<ParsedStations, BsFileError> {
    parse_opencellid_reader(text.as_bytes(), plane, opts)
}

/// [`parse_opencellid`] from a reader (e.g. a decompressing stream over a large export), read
/// record by record.
///
/// # Errors
/// As [`parse_opencellid`], plus [`BsFileError::Io`] when reading fails.
pub fn parse_opencellid_reader<R: Read>(
    input: R,
    plane: &LocalTangentPlane,
    opts: &OpenCellIdOptions,
) -> Result<ParsedStations, BsFileError> {
    check_area("area_m", opts.area_m)?;
    check_merge_radius_m(opts.merge_radius_m)?;
    let mut wanted = BTreeSet::new();
    for r in &opts.radios {
        let up = r.trim().to_ascii_uppercase();
        if !OPENCELLID_RADIOS.contains(&up.as_str()) {
            return Err(BsFileError::InvalidOption {
                field: "radios".to_string(),
                reason: format!(
                    "unknown radio type {r:?} (known: {})",
                    OPENCELLID_RADIOS.join(", ")
                ),
            });
        }
        wanted.insert(up);
    }

    let mut out = ParsedStations::default();
    let mut cells = Vec::new();
    // Column positions: radio, mcc, net, area, cell, lon, lat; and the expected field count.
    let mut cols: Option<([Option<usize>; 7], usize)> = None;
    let mut reader = csv_reader(input);
    for (i, rec) in reader.records().enumerate() {
        if i > MAX_STATION_ROWS {
            return Err(too_many_rows());
        }
        let Some((rec, line)) = checked_record(rec, opts.on_bad_row, &mut out)? else {
            continue;
        };
        if i == 0 && rec.get(0).is_some_and(|f| f.eq_ignore_ascii_case("radio")) {
            let find = |name: &str| rec.iter().position(|f| f.eq_ignore_ascii_case(name));
            for required in ["radio", "lon", "lat"] {
                if find(required).is_none() {
                    return Err(BsFileError::MissingColumn {
                        column: required.to_string(),
                    });
                }
            }
            let names = ["radio", "mcc", "net", "area", "cell", "lon", "lat"];
            cols = Some((names.map(find), rec.len()));
            continue;
        }
        let (pos, n_fields) = *cols.get_or_insert(([0, 1, 2, 3, 4, 6, 7].map(Some), 14));
        match read_cell(&rec, &pos, n_fields, plane) {
            Err(p) => handle_csv_problem(opts.on_bad_row, line, p, &mut out)?,
            Ok(None) => out.count_too_far(line),
            Ok(Some(cell)) => {
                if !wanted.is_empty() && !wanted.contains(&cell.radio) {
                    out.other_radio += 1;
                } else if !inside_area(cell.x_m, cell.y_m, opts.area_m) {
                    out.outside_area += 1;
                } else {
                    cells.push(cell);
                }
            }
        }
    }
    let (stations, merged) = merge_cells(cells, opts.merge_radius_m);
    out.stations = stations;
    out.merged = merged;
    Ok(out)
}

fn read_cell(
    rec: &csv::StringRecord,
    pos: &[Option<usize>; 7],
    n_fields: usize,
    plane: &LocalTangentPlane,
) -> Result<Option<Cell>, RowProblem> {
    if rec.len() != n_fields {
        return Err(problem(
            "record",
            format!("{} fields, expected {n_fields}", rec.len()),
        ));
    }
    let get = |k: usize| pos[k].and_then(|p| rec.get(p)).unwrap_or("");
    let radio = get(0).to_ascii_uppercase();
    if !OPENCELLID_RADIOS.contains(&radio.as_str()) {
        return Err(problem(
            "radio",
            format!(
                "{:?} is not one of {}",
                get(0),
                OPENCELLID_RADIOS.join(", ")
            ),
        ));
    }
    let lon = parse_f64_field("lon", get(5))?;
    check_lon_deg("lon", lon).map_err(|e| problem("lon", e.to_string()))?;
    let lat = parse_f64_field("lat", get(6))?;
    check_lat_deg("lat", lat).map_err(|e| problem("lat", e.to_string()))?;
    let Ok((x_m, y_m)) = plane.to_local_near("lat/lon", lat, lon) else {
        return Ok(None);
    };
    let label = format!("{radio} {}-{}-{}-{}", get(1), get(2), get(3), get(4));
    Ok(Some(Cell {
        x_m,
        y_m,
        radio,
        label,
    }))
}

/// The columns [`parse_plain_csv`] knows.
pub const PLAIN_CSV_COLUMNS: [&str; 5] = ["x_m", "y_m", "height_m", "power_dbm", "label"];

/// Reads a plain CSV of stations in local metres.
///
/// The header (line 1) must name `x_m` and `y_m`; `height_m` (antenna height above ground, >= 0),
/// `power_dbm` and `label` are optional, in any order, and an empty optional cell means "not
/// given". Positions are not filtered by area (the file is already in the scenario's plane).
///
/// # Errors
/// [`BsFileError::UnknownColumn`], [`BsFileError::MissingColumn`] (also for an empty file),
/// [`BsFileError::DuplicateColumn`] for the header; [`BsFileError::BadRow`] for the first malformed
/// row under [`BadRowPolicy::Reject`].
pub fn parse_plain_csv(text: &str, opts: &PlainCsvOptions) -> Result<ParsedStations, BsFileError> {
    parse_plain_csv_reader(text.as_bytes(), opts)
}

/// [`parse_plain_csv`] from a reader.
///
/// # Errors
/// As [`parse_plain_csv`], plus [`BsFileError::Io`] when reading fails.
pub fn parse_plain_csv_reader<R: Read>(
    input: R,
    opts: &PlainCsvOptions,
) -> Result<ParsedStations, BsFileError> {
    let mut reader = csv_reader(input);
    let mut records = reader.records();
    let header = match records.next() {
        None => {
            return Err(BsFileError::MissingColumn {
                column: "x_m".to_string(),
            })
        }
        Some(Err(e)) => {
            let (line, p) = csv_record_error(e)?;
            return Err(BsFileError::BadRow {
                line,
                field: "header".to_string(),
                reason: p.reason,
            });
        }
        Some(Ok(h)) => h,
    };
    // index in PLAIN_CSV_COLUMNS -> position in the row
    let mut pos: [Option<usize>; 5] = [None; 5];
    for (p, name) in header.iter().enumerate() {
        let Some(k) = PLAIN_CSV_COLUMNS.iter().position(|c| *c == name) else {
            return Err(BsFileError::UnknownColumn {
                column: name.to_string(),
                known: PLAIN_CSV_COLUMNS.join(", "),
            });
        };
        if pos[k].is_some() {
            return Err(BsFileError::DuplicateColumn {
                column: name.to_string(),
            });
        }
        pos[k] = Some(p);
    }
    for k in 0..2 {
        if pos[k].is_none() {
            return Err(BsFileError::MissingColumn {
                column: PLAIN_CSV_COLUMNS[k].to_string(),
            });
        }
    }
    let mut out = ParsedStations::default();
    for (i, rec) in records.enumerate() {
        if i >= MAX_STATION_ROWS {
            return Err(too_many_rows());
        }
        let Some((rec, line)) = checked_record(rec, opts.on_bad_row, &mut out)? else {
            continue;
        };
        match read_plain_row(&rec, &pos, header.len()) {
            Ok(s) => out.stations.push(s),
            Err(p) => handle_csv_problem(opts.on_bad_row, line, p, &mut out)?,
        }
    }
    Ok(out)
}

fn read_plain_row(
    rec: &csv::StringRecord,
    pos: &[Option<usize>; 5],
    n_fields: usize,
) -> Result<StationRecord, RowProblem> {
    if rec.len() != n_fields {
        return Err(problem(
            "record",
            format!("{} fields, expected {n_fields}", rec.len()),
        ));
    }
    let get = |k: usize| pos[k].and_then(|p| rec.get(p));
    let opt_num = |k: usize| -> Result<Option<f64>, RowProblem> {
        match get(k) {
            None | Some("") => Ok(None),
            Some(t) => parse_f64_field(PLAIN_CSV_COLUMNS[k], t).map(Some),
        }
    };
    let x_m = parse_f64_field("x_m", get(0).unwrap_or(""))?;
    let y_m = parse_f64_field("y_m", get(1).unwrap_or(""))?;
    let height_m = opt_num(2)?;
    if let Some(h) = height_m {
        if h < 0.0 {
            return Err(problem("height_m", format!("{h} m is negative")));
        }
    }
    let power_dbm = opt_num(3)?;
    let label = get(4).filter(|s| !s.is_empty()).map(str::to_string);
    Ok(StationRecord {
        x_m,
        y_m,
        height_m,
        power_dbm,
        label,
        azimuths_deg: None,
    })
}

/// Reads a GeoJSON `FeatureCollection` of `Point` features (RFC 7946).
///
/// Positions are `[lon, lat]` or `[lon, lat, alt]` (degrees, metres); a `crs` member other than
/// WGS84 (CRS84, EPSG:4326) is refused. Properties, all optional: `height_m` (antenna height
/// above ground, >= 0), `power_dbm`, `azimuths_deg` (sector azimuths) and `label` or `name`. When
/// `height_m` is absent and the position has an altitude, the height is `alt - origin altitude`
/// (flat ground at the origin's altitude), which must then be >= 0. A feature that is not a
/// `Point` feature, or has a bad position or property, is a bad row with its 0-based index. A
/// point farther than [`crate::ltp::MAX_PLANE_DISTANCE_M`] from the origin is left out and counted
/// in `too_far` and `outside_area`.
///
/// # Errors
/// [`BsFileError::Json`] when the text is not JSON or not a `FeatureCollection`;
/// [`BsFileError::BadFeature`] for the first bad feature under [`BadRowPolicy::Reject`];
/// [`BsFileError::InvalidOption`] for a bad area.
pub fn parse_geojson(
    text: &str,
    plane: &LocalTangentPlane,
    opts: &GeoJsonOptions,
) -> Result<ParsedStations, BsFileError> {
    if let Some(a) = opts.area_m {
        check_area("area_m", a)?;
    }
    let json = |f: crate::geojson::JsonFault| BsFileError::Json {
        line: f.line,
        column: f.column,
        reason: f.reason,
    };
    let collection = crate::geojson::feature_collection(text).map_err(json)?;
    if let Some(crs) = collection.foreign_crs() {
        return Err(BsFileError::Json {
            line: 0,
            column: 0,
            reason: format!(
                "\"crs\" is {crs}: only WGS84 longitude/latitude (RFC 7946, CRS84 or EPSG:4326) is read; reproject the file, e.g. ogr2ogr -t_srs EPSG:4326 out.geojson in.geojson"
            ),
        });
    }
    let features = collection.features().map_err(json)?;
    if features.len() > MAX_STATION_ROWS {
        return Err(too_many_rows());
    }
    let mut out = ParsedStations::default();
    for (index, raw) in features.iter().enumerate() {
        // Checked JSON already: parsing one feature cannot fail.
        let f: Value = serde_json::from_str(raw.get()).unwrap_or(Value::Null);
        match read_feature(&f, plane) {
            Ok(None) => out.count_too_far(index),
            Ok(Some(s)) => {
                if opts.area_m.is_some_and(|a| !inside_area(s.x_m, s.y_m, a)) {
                    out.outside_area += 1;
                } else {
                    out.stations.push(s);
                }
            }
            Err(p) => match opts.on_bad_row {
                BadRowPolicy::Skip => out.skipped.push(SkippedRow {
                    line: index,
                    field: p.field,
                    reason: p.reason,
                }),
                BadRowPolicy::Reject => {
                    return Err(BsFileError::BadFeature {
                        index,
                        field: p.field,
                        reason: p.reason,
                    })
                }
            },
        }
    }
    Ok(out)
}

fn read_feature(f: &Value, plane: &LocalTangentPlane) -> Result<Option<StationRecord>, RowProblem> {
    if f.get("type").and_then(Value::as_str) != Some("Feature") {
        return Err(problem("type", "not a Feature"));
    }
    let geom = f
        .get("geometry")
        .filter(|g| g.is_object())
        .ok_or_else(|| problem("geometry", "missing or null"))?;
    let gtype = geom.get("type").and_then(Value::as_str).unwrap_or("");
    if gtype != "Point" {
        return Err(problem(
            "geometry",
            format!("type {gtype:?} is not \"Point\""),
        ));
    }
    let coords = geom
        .get("coordinates")
        .and_then(Value::as_array)
        .ok_or_else(|| problem("coordinates", "missing or not an array"))?;
    if !(2..=3).contains(&coords.len()) {
        return Err(problem(
            "coordinates",
            format!(
                "{} numbers, expected [lon, lat] or [lon, lat, alt]",
                coords.len()
            ),
        ));
    }
    let num = |i: usize, name: &str| {
        coords[i]
            .as_f64()
            .ok_or_else(|| problem("coordinates", format!("{name} is not a number")))
    };
    let lon = num(0, "longitude")?;
    let lat = num(1, "latitude")?;
    check_lon_deg("longitude", lon).map_err(|e| problem("coordinates", e.to_string()))?;
    check_lat_deg("latitude", lat).map_err(|e| problem("coordinates", e.to_string()))?;
    let alt_m = if coords.len() == 3 {
        Some(num(2, "altitude")?)
    } else {
        None
    };
    let props = match f.get("properties") {
        None | Some(Value::Null) => None,
        Some(Value::Object(m)) => Some(m),
        Some(_) => return Err(problem("properties", "not an object")),
    };
    let prop_num = |name: &str| -> Result<Option<f64>, RowProblem> {
        match props.and_then(|p| p.get(name)) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => v
                .as_f64()
                .map(Some)
                .ok_or_else(|| problem(name, format!("{v} is not a number"))),
        }
    };
    let mut height_m = prop_num("height_m")?;
    if height_m.is_none() {
        height_m = alt_m.map(|a| a - plane.origin_alt_m());
    }
    if let Some(h) = height_m {
        if h < 0.0 {
            return Err(problem(
                "height_m",
                format!("{h} m above the origin's ground is negative"),
            ));
        }
    }
    let power_dbm = prop_num("power_dbm")?;
    let label = props
        .and_then(|p| p.get("label").or_else(|| p.get("name")))
        .and_then(Value::as_str)
        .map(str::to_string);
    let azimuths_deg = match props.and_then(|p| p.get("azimuths_deg")) {
        None | Some(Value::Null) => None,
        Some(Value::Array(a)) => Some(
            a.iter()
                .map(|v| {
                    v.as_f64().ok_or_else(|| {
                        problem("azimuths_deg", format!("{v} is not a number of degrees"))
                    })
                })
                .collect::<Result<Vec<f64>, RowProblem>>()?,
        ),
        Some(v) => {
            return Err(problem(
                "azimuths_deg",
                format!("{v} is not an array of degrees"),
            ))
        }
    };
    let Ok((x_m, y_m)) = plane.to_local_near("coordinates", lat, lon) else {
        return Ok(None);
    };
    Ok(Some(StationRecord {
        x_m,
        y_m,
        height_m,
        power_dbm,
        label,
        azimuths_deg,
    }))
}

/// Checks a merge radius: finite and >= 0 metres (0 disables merging). Every reader applies this
/// same check ([`read_station_file`]), whether or not its format merges.
///
/// # Errors
/// [`BsFileError::InvalidOption`] naming `merge_radius_m`.
pub fn check_merge_radius_m(merge_radius_m: f64) -> Result<f64, BsFileError> {
    if merge_radius_m.is_finite() && merge_radius_m >= 0.0 {
        Ok(merge_radius_m)
    } else {
        Err(BsFileError::InvalidOption {
            field: "merge_radius_m".to_string(),
            reason: format!("{merge_radius_m} m must be finite and >= 0"),
        })
    }
}

/// The gzip magic bytes (RFC 1952 section 2.3.1: ID1 = 0x1f, ID2 = 0x8b).
pub const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// Most bytes of text a station file may hold, after decompression (1 GiB).
pub const MAX_STATION_TEXT_BYTES: u64 = 1 << 30;

/// Most bytes of text a GeoJSON station file may hold (128 MiB, over a million points): its
/// features are read one by one from the checked text (a 116 MB file of a million points takes
/// 135 MB and 5 s), but JSON is read twice over and a point takes over 100 bytes.
pub const MAX_GEOJSON_TEXT_BYTES: u64 = 128 << 20;

/// Most data rows a station file may have: CSV lines after the header, GeoJSON features. The
/// OpenCelliD export of a large country has a few million; crop a larger file to the area first.
pub const MAX_STATION_ROWS: usize = 5_000_000;

/// Largest ratio of decompressed to compressed bytes of a gzip-compressed station file once its
/// text passes [`GZIP_RATIO_FLOOR_BYTES`]: CSV and GeoJSON compress 3 to 20 times; a stream that
/// expands further is a decompression bomb, stopped as soon as it passes the ratio.
pub const MAX_GZIP_RATIO: u64 = 100;

/// Decompressed size below which [`MAX_GZIP_RATIO`] is not applied (16 MiB).
pub const GZIP_RATIO_FLOOR_BYTES: u64 = 16 << 20;

/// A reader that counts the bytes it has read.
struct Counting<R> {
    inner: R,
    bytes: u64,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.bytes += n as u64;
        Ok(n)
    }
}

/// The text of a station file's bytes: gunzipped when they start with [`GZIP_MAGIC`] (OpenCelliD
/// ships `.csv.gz`), then checked as UTF-8, without a leading byte-order mark.
///
/// # Errors
/// As [`decode_station_reader`] (a CSV file).
pub fn decode_station_bytes(bytes: &[u8]) -> Result<String, BsFileError> {
    decode_station_reader(bytes, false)
}

/// The text of a station file read from `input`, bounded while it is read: gunzipped when it
/// starts with [`GZIP_MAGIC`], at most [`MAX_STATION_TEXT_BYTES`] of text
/// ([`MAX_GEOJSON_TEXT_BYTES`] when `geojson`), at most [`MAX_STATION_ROWS`] rows after the header
/// line (CSV only: GeoJSON features are counted by [`parse_geojson`]), a compressed stream no
/// more than [`MAX_GZIP_RATIO`] times its input, no NUL byte; then UTF-8, without a leading
/// byte-order mark. Each bound stops the reading at once, so an endless or expanding input never
/// fills the memory.
///
/// # Errors
/// [`BsFileError::TooLarge`] naming the bound passed, [`BsFileError::Compressed`] for a broken gzip
/// stream, [`BsFileError::Io`] for a read error, [`BsFileError::NotText`] at a NUL byte,
/// [`BsFileError::NotUtf8`] with the offset of the first invalid byte.
pub fn decode_station_reader<R: Read>(input: R, geojson: bool) -> Result<String, BsFileError> {
    let mut input = std::io::BufReader::with_capacity(1 << 16, input);
    let head = loop {
        match std::io::BufRead::fill_buf(&mut input) {
            Ok(b) => break b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => {
                return Err(BsFileError::Io {
                    line: 0,
                    reason: e.to_string(),
                })
            }
        }
    };
    let compressed = head.starts_with(&GZIP_MAGIC);
    let counting = Counting {
        inner: input,
        bytes: 0,
    };
    let text_limit = if geojson {
        MAX_GEOJSON_TEXT_BYTES
    } else {
        MAX_STATION_TEXT_BYTES
    };
    let mut bytes = Vec::new();
    if compressed {
        let mut decoder = flate2::read::MultiGzDecoder::new(counting);
        read_bounded(&mut decoder, &mut bytes, text_limit, geojson, |out, r| {
            let inp = r.get_ref().bytes;
            if inp > MAX_STATION_TEXT_BYTES {
                return Some(format!(
                    "more than {} MiB of compressed input",
                    MAX_STATION_TEXT_BYTES >> 20
                ));
            }
            (out > GZIP_RATIO_FLOOR_BYTES && out > MAX_GZIP_RATIO * inp.max(1)).then(|| {
                format!(
                    "{inp} compressed bytes expand to more than {out}, over {MAX_GZIP_RATIO} times: \
                     a decompression bomb, or gunzip it first to check it"
                )
            })
        })
        .map_err(|e| match e {
            BsFileError::Io { reason, .. } => BsFileError::Compressed { reason },
            e => e,
        })?;
    } else {
        let mut raw = counting;
        read_bounded(&mut raw, &mut bytes, text_limit, geojson, |_, _| None)?;
    }
    let mut text = String::from_utf8(bytes).map_err(|e| BsFileError::NotUtf8 {
        offset: e.utf8_error().valid_up_to(),
    })?;
    if text.starts_with(crate::text::UTF8_BOM) {
        text.drain(..crate::text::UTF8_BOM.len_utf8());
    }
    Ok(text)
}

/// Reads `r` to its end into `out`, stopping with [`BsFileError::TooLarge`] past `limit` bytes,
/// past [`MAX_STATION_ROWS`] lines after the first (unless `geojson`), or when `check` (given the
/// bytes so far and the reader) names a reason; with [`BsFileError::NotText`] at a NUL byte.
fn read_bounded<R: Read>(
    r: &mut R,
    out: &mut Vec<u8>,
    limit: u64,
    geojson: bool,
    check: impl Fn(u64, &R) -> Option<String>,
) -> Result<(), BsFileError> {
    let mut chunk = vec![0u8; 1 << 20];
    let mut lines: usize = 0;
    loop {
        let n = match r.read(&mut chunk) {
            Ok(0) => return Ok(()),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => {
                return Err(BsFileError::Io {
                    line: 0,
                    reason: e.to_string(),
                })
            }
        };
        let part = &chunk[..n];
        if let Some(k) = part.iter().position(|&b| b == 0) {
            return Err(BsFileError::NotText {
                offset: out.len() + k,
            });
        }
        if out.len() as u64 + n as u64 > limit {
            return Err(BsFileError::TooLarge {
                reason: format!(
                    "more than {} MiB of text, the most a{} station file may hold",
                    limit >> 20,
                    if geojson { " GeoJSON" } else { "" }
                ),
            });
        }
        if !geojson {
            lines += part.iter().filter(|&&b| b == b'\n').count();
            if lines > MAX_STATION_ROWS + 1 {
                return Err(too_many_rows());
            }
        }
        out.extend_from_slice(part);
        if let Some(reason) = check(out.len() as u64, r) {
            return Err(BsFileError::TooLarge { reason });
        }
    }
}

fn too_many_rows() -> BsFileError {
    BsFileError::TooLarge {
        reason: format!(
            "more than {MAX_STATION_ROWS} rows, the most a station file may have; crop it to the area first"
        ),
    }
}

/// The station file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StationFormat {
    /// OpenCelliD cell export ([`parse_opencellid`]).
    OpenCellId,
    /// Plain `x_m,y_m` CSV ([`parse_plain_csv`]).
    PlainCsv,
    /// GeoJSON points ([`parse_geojson`]).
    GeoJson,
}

impl StationFormat {
    /// The format of a file by its extension (without the dot, case-insensitive, a trailing `.gz`
    /// ignored) and its text: `geojson` / `json` are GeoJSON; otherwise OpenCelliD when the first
    /// line starts with the header `radio,` or with a radio type (`GSM`, `UMTS`, `CDMA`, `LTE`,
    /// `NR`) as its first field, else plain CSV.
    pub fn detect(extension: &str, text: &str) -> StationFormat {
        let ext = extension.to_ascii_lowercase();
        let ext = ext.strip_suffix(".gz").unwrap_or(&ext);
        if matches!(ext, "geojson" | "json") {
            return StationFormat::GeoJson;
        }
        let first = crate::text::strip_bom(text)
            .lines()
            .next()
            .unwrap_or("")
            .to_ascii_uppercase();
        let field = first.split(',').next().unwrap_or("").trim();
        if first.starts_with("RADIO,") || OPENCELLID_RADIOS.contains(&field) {
            StationFormat::OpenCellId
        } else {
            StationFormat::PlainCsv
        }
    }

    /// The format's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            StationFormat::OpenCellId => "OpenCelliD",
            StationFormat::PlainCsv => "plain CSV",
            StationFormat::GeoJson => "GeoJSON",
        }
    }
}

/// Options of [`read_station_file`], for every format.
#[derive(Debug, Clone, PartialEq)]
pub struct StationFileOptions {
    /// OpenCelliD radio types to keep (empty: all); other formats have no radio column.
    pub radios: Vec<String>,
    /// The area `(width_m, height_m)`; OpenCelliD and GeoJSON stations outside it are left out.
    pub area_m: (f64, f64),
    /// OpenCelliD cells within this distance are merged into sites; checked for every format.
    pub merge_radius_m: f64,
    /// What to do with a malformed row.
    pub on_bad_row: BadRowPolicy,
}

/// Reads a station file from `input` (its bytes, or a reader over the file), whatever its format:
/// [`decode_station_reader`] (gzip, the bounds of size and rows, UTF-8, byte-order mark), the format given or [`StationFormat::detect`]ed from `extension`,
/// [`check_merge_radius_m`] and the area for every format, then the format's parser. Returns the
/// format read and the stations.
///
/// # Errors
/// As [`decode_station_reader`], [`check_merge_radius_m`] and the parsers;
/// [`BsFileError::NeedsOrigin`] for OpenCelliD or GeoJSON without `plane`.
pub fn read_station_file<R: Read>(
    input: R,
    extension: &str,
    format: Option<StationFormat>,
    plane: Option<&LocalTangentPlane>,
    opts: &StationFileOptions,
) -> Result<(StationFormat, ParsedStations), BsFileError> {
    check_merge_radius_m(opts.merge_radius_m)?;
    check_area("area_m", opts.area_m)?;
    let geojson =
        format.unwrap_or_else(|| StationFormat::detect(extension, "")) == StationFormat::GeoJson;
    let text = decode_station_reader(input, geojson)?;
    let format = format.unwrap_or_else(|| StationFormat::detect(extension, &text));
    let need_plane = || {
        plane.ok_or(BsFileError::NeedsOrigin {
            format: format.name(),
        })
    };
    let parsed = match format {
        StationFormat::OpenCellId => {
            let o = OpenCellIdOptions {
                radios: opts.radios.clone(),
                area_m: opts.area_m,
                merge_radius_m: opts.merge_radius_m,
                on_bad_row: opts.on_bad_row,
            };
            parse_opencellid(&text, need_plane()?, &o)?
        }
        StationFormat::PlainCsv => parse_plain_csv(
            &text,
            &PlainCsvOptions {
                on_bad_row: opts.on_bad_row,
            },
        )?,
        StationFormat::GeoJson => parse_geojson(
            &text,
            need_plane()?,
            &GeoJsonOptions {
                area_m: Some(opts.area_m),
                on_bad_row: opts.on_bad_row,
            },
        )?,
    };
    Ok((format, parsed))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane() -> LocalTangentPlane {
        LocalTangentPlane::new(10.0, 20.0, 100.0).unwrap()
    }

    #[test]
    fn headerless_opencellid_rows_are_read() {
        let p = plane();
        let (lat, lon) = p.to_geodetic(300.0, 400.0);
        let text = format!("LTE,001,01,7,42,,{lon},{lat},500,3,1,0,0,0\n");
        let got = parse_opencellid(&text, &p, &OpenCellIdOptions::new((1000.0, 1000.0))).unwrap();
        assert_eq!(got.stations.len(), 1);
        let s = &got.stations[0];
        assert!((s.x_m - 300.0).abs() < 1e-6 && (s.y_m - 400.0).abs() < 1e-6);
        assert_eq!(s.label.as_deref(), Some("LTE 001-01-7-42"));
    }

    #[test]
    fn merge_is_greedy_with_centroid() {
        let cell = |x: f64, y: f64| Cell {
            x_m: x,
            y_m: y,
            radio: "LTE".into(),
            label: format!("c{x}"),
        };
        // 0 and 40 merge (centroid 20); 90 is 70 from it: new site; 60 is 40 from 20: joins first.
        let (sites, merged) = merge_cells(
            vec![
                cell(0.0, 0.0),
                cell(40.0, 0.0),
                cell(90.0, 0.0),
                cell(60.0, 0.0),
            ],
            50.0,
        );
        assert_eq!(merged, 2);
        assert_eq!(sites.len(), 2);
        assert!((sites[0].x_m - 100.0 / 3.0).abs() < 1e-12);
        assert_eq!(sites[1].x_m, 90.0);
        assert_eq!(sites[0].label.as_deref(), Some("c0 +2 merged (LTE)"));
        let (sites, merged) = merge_cells(vec![cell(0.0, 0.0), cell(0.0, 0.0)], 0.0);
        assert_eq!((sites.len(), merged), (2, 0));
    }

    #[test]
    fn options_are_validated() {
        let p = plane();
        let mut o = OpenCellIdOptions::new((100.0, 100.0));
        o.radios = vec!["WIFI".into()];
        let e = parse_opencellid("", &p, &o).unwrap_err();
        assert!(e.to_string().contains("radios"), "{e}");
        let mut o = OpenCellIdOptions::new((100.0, -1.0));
        assert!(parse_opencellid("", &p, &o).is_err());
        o.area_m = (100.0, 100.0);
        o.merge_radius_m = f64::NAN;
        let e = parse_opencellid("", &p, &o).unwrap_err();
        assert!(e.to_string().contains("merge_radius_m"), "{e}");
    }

    fn gzip(bytes: &[u8]) -> Vec<u8> {
        use std::io::Write;
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(bytes).unwrap();
        enc.finish().unwrap()
    }

    fn file_opts(merge_radius_m: f64) -> StationFileOptions {
        StationFileOptions {
            radios: Vec::new(),
            area_m: (1000.0, 1000.0),
            merge_radius_m,
            on_bad_row: BadRowPolicy::Reject,
        }
    }

    #[test]
    fn gzip_and_byte_order_marks_are_read() {
        let p = plane();
        let (lat, lon) = p.to_geodetic(300.0, 400.0);
        let csv = format!("\u{FEFF}radio,mcc,net,area,cell,unit,lon,lat,range,samples,changeable,created,updated,averageSignal\nLTE,001,01,7,42,,{lon},{lat},500,3,1,0,0,0\n");
        let (f, got) = read_station_file(
            &gzip(csv.as_bytes())[..],
            "csv.gz",
            None,
            Some(&p),
            &file_opts(50.0),
        )
        .unwrap();
        assert_eq!(f, StationFormat::OpenCellId);
        assert_eq!(got.stations.len(), 1);
        // BOM through the direct parser too (the csv reader strips it).
        let got = parse_opencellid(&csv, &p, &OpenCellIdOptions::new((1000.0, 1000.0))).unwrap();
        assert_eq!(got.stations.len(), 1);
        let gj = format!("\u{FEFF}{{\"type\":\"FeatureCollection\",\"features\":[{{\"type\":\"Feature\",\"geometry\":{{\"type\":\"Point\",\"coordinates\":[{lon},{lat}]}},\"properties\":{{}}}}]}}");
        assert_eq!(
            parse_geojson(&gj, &p, &GeoJsonOptions::default())
                .unwrap()
                .stations
                .len(),
            1
        );
        let (f, _) =
            read_station_file(gj.as_bytes(), "geojson", None, Some(&p), &file_opts(0.0)).unwrap();
        assert_eq!(f, StationFormat::GeoJson);
        let plain = "\u{FEFF}x_m,y_m\n1,2\n";
        assert_eq!(
            parse_plain_csv(plain, &PlainCsvOptions::default())
                .unwrap()
                .stations
                .len(),
            1
        );
    }

    #[test]
    fn broken_gzip_and_binary_files_say_what_they_are() {
        let mut bad = gzip(b"x_m,y_m\n1,2\n");
        bad.truncate(12);
        let e = decode_station_bytes(&bad).unwrap_err();
        assert!(
            e.to_string().contains("gzip") && e.to_string().contains("gunzip"),
            "{e}"
        );
        let e = decode_station_bytes(b"x_m\xff,y").unwrap_err();
        assert_eq!(e, BsFileError::NotUtf8 { offset: 3 });
    }

    #[test]
    fn merge_radius_is_checked_by_every_reader() {
        let p = plane();
        for (text, ext) in [
            ("x_m,y_m\n1,2\n", "csv"),
            (
                "{\"type\":\"FeatureCollection\",\"features\":[]}",
                "geojson",
            ),
            ("radio,lon,lat\n", "csv"),
        ] {
            for bad in [-1.0, f64::NAN, f64::INFINITY] {
                let e = read_station_file(text.as_bytes(), ext, None, Some(&p), &file_opts(bad))
                    .unwrap_err();
                assert!(
                    matches!(&e, BsFileError::InvalidOption { field, .. } if field == "merge_radius_m"),
                    "{ext}: {e}"
                );
            }
            assert!(
                read_station_file(text.as_bytes(), ext, None, Some(&p), &file_opts(0.0)).is_ok()
            );
        }
        let e = read_station_file(&b"radio,lon,lat\n"[..], "csv", None, None, &file_opts(1.0))
            .unwrap_err();
        assert!(e.to_string().contains("origin"), "{e}");
    }

    /// An endless reader repeating `unit`.
    struct Endless(&'static [u8], usize);

    impl Read for Endless {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            for b in buf.iter_mut() {
                *b = self.0[self.1 % self.0.len()];
                self.1 += 1;
            }
            Ok(buf.len())
        }
    }

    #[test]
    fn endless_inputs_stop_at_the_row_limit_and_bombs_at_the_ratio() {
        let p = plane();
        // `yes | trackplan scenario --bs-file /dev/stdin`: stopped at the row limit, a few MB in.
        let e =
            read_station_file(Endless(b"y\n", 0), "", None, Some(&p), &file_opts(0.0)).unwrap_err();
        assert!(
            matches!(&e, BsFileError::TooLarge { reason } if reason.contains("5000000 rows")),
            "{e}"
        );
        // Endless GeoJSON: stopped at its text limit.
        let e = decode_station_reader(Endless(b" ", 0), true).unwrap_err();
        assert!(e.to_string().contains("128 MiB"), "{e}");
        // A gzip stream of 40 MiB of one letter (about 1000:1) stops at the ratio.
        let bomb = gzip(&vec![b'a'; 40 << 20]);
        assert!(bomb.len() < 200_000);
        let e = decode_station_reader(&bomb[..], false).unwrap_err();
        assert!(
            matches!(&e, BsFileError::TooLarge { reason } if reason.contains("100 times")),
            "{e}"
        );
        // A NUL byte (e.g. /dev/zero) stops at once.
        let e = decode_station_reader(Endless(b"\0", 0), false).unwrap_err();
        assert_eq!(e, BsFileError::NotText { offset: 0 });
        // The CSV readers count their rows too.
        let rows = format!("x_m,y_m\n{}", "1,2\n".repeat(MAX_STATION_ROWS + 1));
        let e = parse_plain_csv(&rows, &PlainCsvOptions::default()).unwrap_err();
        assert!(matches!(e, BsFileError::TooLarge { .. }), "{e}");
    }

    #[test]
    fn rows_beyond_the_plane_are_left_out_and_the_first_is_named() {
        // The origin at (45, 10); a cell at its antipode would fold to a few km from it.
        let p = LocalTangentPlane::new(45.0, 10.0, 0.0).unwrap();
        let (lat, lon) = p.to_geodetic(3000.0, 4000.0);
        let text = format!(
            "LTE,1,1,1,1,,{lon},{lat},0,0,0,0,0,0\nLTE,1,1,1,2,,-170.05,-45.3,0,0,0,0,0,0\n"
        );
        let mut o = OpenCellIdOptions::new((20_000.0, 20_000.0));
        o.merge_radius_m = 0.0;
        let got = parse_opencellid(&text, &p, &o).unwrap();
        assert_eq!(got.stations.len(), 1);
        assert_eq!(
            (got.too_far, got.first_too_far, got.outside_area),
            (1, Some(2), 1)
        );
        let gj = format!("{{\"type\":\"FeatureCollection\",\"features\":[{{\"type\":\"Feature\",\"geometry\":{{\"type\":\"Point\",\"coordinates\":[-170.05,-45.3]}}}},{{\"type\":\"Feature\",\"geometry\":{{\"type\":\"Point\",\"coordinates\":[{lon},{lat}]}}}}]}}");
        let got = parse_geojson(&gj, &p, &GeoJsonOptions::default()).unwrap();
        assert_eq!(got.stations.len(), 1);
        assert_eq!((got.too_far, got.first_too_far), (1, Some(0)));
    }

    #[test]
    fn the_bucketed_merge_is_the_greedy_merge() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for (n, side, r) in [(2000, 1000.0, 50.0), (500, 100.0, 30.0), (300, 10.0, 0.5)] {
            let xy: Vec<(f64, f64)> = (0..n).map(|_| (side * next(), side * next())).collect();
            let cells = xy
                .iter()
                .enumerate()
                .map(|(k, &(x, y))| Cell {
                    x_m: x,
                    y_m: y,
                    radio: "LTE".into(),
                    label: format!("c{k}"),
                })
                .collect();
            let (sites, merged) = merge_cells(cells, r);
            // The scan over every site in creation order, as the bucketed merge must behave.
            let mut first_of_site = Vec::new();
            let mut scan_sites: Vec<(f64, f64, usize)> = Vec::new();
            for (k, &(x, y)) in xy.iter().enumerate() {
                match scan_sites
                    .iter()
                    .position(|s| (x - s.0 / s.2 as f64).hypot(y - s.1 / s.2 as f64) <= r)
                {
                    Some(i) => {
                        scan_sites[i].0 += x;
                        scan_sites[i].1 += y;
                        scan_sites[i].2 += 1;
                    }
                    None => {
                        first_of_site.push(k);
                        scan_sites.push((x, y, 1));
                    }
                }
            }
            assert_eq!(sites.len(), scan_sites.len());
            assert_eq!(merged, n - scan_sites.len());
            for (s, (&first, want)) in sites.iter().zip(first_of_site.iter().zip(&scan_sites)) {
                let label = s.label.as_deref().unwrap();
                assert!(
                    label.starts_with(&format!("c{first}")),
                    "{label} vs c{first}"
                );
                assert_eq!(s.x_m, want.0 / want.2 as f64);
                assert_eq!(s.y_m, want.1 / want.2 as f64);
            }
        }
    }

    #[test]
    fn geojson_crs_other_than_wgs84_is_refused_and_azimuths_are_read() {
        let p = plane();
        let (lat, lon) = p.to_geodetic(300.0, 400.0);
        let doc = |crs: &str, props: &str| {
            format!("{{\"type\":\"FeatureCollection\",{crs}\"features\":[{{\"type\":\"Feature\",\"geometry\":{{\"type\":\"Point\",\"coordinates\":[{lon},{lat}]}},\"properties\":{{{props}}}}}]}}")
        };
        let mercator =
            "\"crs\":{\"type\":\"name\",\"properties\":{\"name\":\"urn:ogc:def:crs:EPSG::3857\"}},";
        let e = parse_geojson(&doc(mercator, ""), &p, &GeoJsonOptions::default()).unwrap_err();
        assert!(
            e.to_string().contains("EPSG::3857") && e.to_string().contains("ogr2ogr"),
            "{e}"
        );
        let crs84 = "\"crs\":{\"type\":\"name\",\"properties\":{\"name\":\"urn:ogc:def:crs:OGC:1.3:CRS84\"}},";
        let got = parse_geojson(
            &doc(crs84, "\"azimuths_deg\":[0,120,240]"),
            &p,
            &GeoJsonOptions::default(),
        )
        .unwrap();
        assert_eq!(got.stations[0].azimuths_deg, Some(vec![0.0, 120.0, 240.0]));
        let e = parse_geojson(
            &doc("", "\"azimuths_deg\":\"north\""),
            &p,
            &GeoJsonOptions::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("azimuths_deg"), "{e}");
    }

    #[test]
    fn formats_are_detected() {
        assert_eq!(StationFormat::detect("GeoJSON", ""), StationFormat::GeoJson);
        assert_eq!(StationFormat::detect("json.gz", ""), StationFormat::GeoJson);
        assert_eq!(
            StationFormat::detect("csv", "radio,mcc"),
            StationFormat::OpenCellId
        );
        assert_eq!(
            StationFormat::detect("csv", "\u{FEFF}LTE,1,2"),
            StationFormat::OpenCellId
        );
        assert_eq!(
            StationFormat::detect("csv", "x_m,y_m"),
            StationFormat::PlainCsv
        );
    }
}
