//! Base stations from files (OpenCelliD CSV, plain `x_m,y_m` CSV, GeoJSON points) into a scenario.
//!
//! The caller reads the file; [`apply_station_text`] parses its text with the readers of
//! [`trackplan_geo`] and replaces the raw scenario's stations, so the result is validated like any
//! scenario. [`apply_origin_and_size`] sets the area and the geographic origin first.

use trackplan_geo::{
    parse_geojson, parse_opencellid, parse_plain_csv, BadRowPolicy, GeoJsonOptions,
    LocalTangentPlane, OpenCellIdOptions, ParsedStations, PlainCsvOptions,
};

use crate::maps::count;
use crate::scenario::{RawGeo, RawScenario, RawStation};

/// The format of a station file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StationFormat {
    /// OpenCelliD's CSV export (`radio,mcc,net,area,cell,unit,lon,lat,...`).
    OpenCellId,
    /// Plain CSV: `x_m,y_m[,height_m,power_dbm,label]` in metres on the area's plane.
    PlainCsv,
    /// GeoJSON points (longitude, latitude).
    GeoJson,
}

impl StationFormat {
    /// The format a file is in, from its extension and its first line: `.geojson`/`.json` GeoJSON;
    /// otherwise OpenCelliD if the header (or the first row's radio type) says so, else plain CSV.
    pub fn detect(extension: &str, text: &str) -> StationFormat {
        match extension {
            "geojson" | "json" => StationFormat::GeoJson,
            _ => {
                let first = text
                    .trim_start_matches('\u{feff}')
                    .lines()
                    .next()
                    .unwrap_or("")
                    .to_ascii_lowercase();
                let radio = first.split(',').next().unwrap_or("").trim().to_string();
                if first.starts_with("radio,")
                    || ["gsm", "umts", "cdma", "lte", "nr"].contains(&radio.as_str())
                {
                    StationFormat::OpenCellId
                } else {
                    StationFormat::PlainCsv
                }
            }
        }
    }
}

/// How to read a station file.
#[derive(Clone, Debug)]
pub struct StationFileOptions {
    /// The file's format.
    pub format: StationFormat,
    /// Radio types kept from an OpenCelliD file (empty: all).
    pub radios: Vec<String>,
    /// Cells of an OpenCelliD file closer than this are merged into one site, m.
    pub merge_m: f64,
    /// Skip malformed rows (each reported) instead of rejecting the file.
    pub skip_bad_rows: bool,
}

/// Why a station file was refused.
#[derive(Debug, thiserror::Error)]
pub enum StationFileError {
    /// A latitude/longitude file without a geographic origin.
    #[error("latitude/longitude stations need --origin LAT,LON (or a [geo] table)")]
    NoOrigin,
    /// The origin is not a valid position.
    #[error("--origin: {0}")]
    Origin(trackplan_geo::GeoError),
    /// The file is malformed (the message gives the line and the field).
    #[error("{message}{}", if *.rejected { " (use --skip-bad-rows to skip malformed rows and report them)" } else { "" })]
    Parse {
        /// What the reader said.
        message: String,
        /// Whether the file was rejected for a bad row (rather than skipped).
        rejected: bool,
    },
    /// No station is left inside the area.
    #[error("no station left inside the area [0, {width_m}] x [0, {height_m}] m")]
    Empty {
        /// Width of the area, m.
        width_m: f64,
        /// Height of the area, m.
        height_m: f64,
    },
}

/// Sets the area's size (and D at its far corner) and the geographic origin of a raw scenario.
pub fn apply_origin_and_size(
    raw: &mut RawScenario,
    size_m: Option<(f64, f64)>,
    origin: Option<RawGeo>,
) {
    if let Some((w, h)) = size_m {
        raw.area.width_m = w;
        raw.area.height_m = h;
        raw.mission.destination_m = None;
    }
    if let Some(geo) = origin {
        raw.geo = Some(geo);
    }
}

/// Parses a station file's `text` and replaces the raw scenario's stations with its stations.
/// Returns notes for the user: a count of what was kept, merged and skipped, and one line per
/// skipped row. The scenario is named `name` (the file's stem) when given.
pub fn apply_station_text(
    raw: &mut RawScenario,
    text: &str,
    options: &StationFileOptions,
    name: Option<&str>,
) -> Result<Vec<String>, StationFileError> {
    let policy = if options.skip_bad_rows {
        BadRowPolicy::Skip
    } else {
        BadRowPolicy::Reject
    };
    let area_m = (raw.area.width_m, raw.area.height_m);
    let plane = || -> Result<LocalTangentPlane, StationFileError> {
        let g = raw.geo.as_ref().ok_or(StationFileError::NoOrigin)?;
        LocalTangentPlane::new(g.origin_lat_deg, g.origin_lon_deg, g.ground_alt_m)
            .map_err(StationFileError::Origin)
    };
    let parsed: ParsedStations = match options.format {
        StationFormat::OpenCellId => {
            let mut opts = OpenCellIdOptions::new(area_m);
            opts.radios = options.radios.clone();
            opts.merge_radius_m = options.merge_m;
            opts.on_bad_row = policy;
            parse_opencellid(text, &plane()?, &opts)
        }
        StationFormat::PlainCsv => parse_plain_csv(text, &PlainCsvOptions { on_bad_row: policy }),
        StationFormat::GeoJson => parse_geojson(
            text,
            &plane()?,
            &GeoJsonOptions {
                area_m: Some(area_m),
                on_bad_row: policy,
            },
        ),
    }
    .map_err(|e| StationFileError::Parse {
        message: e.to_string(),
        rejected: policy == BadRowPolicy::Reject,
    })?;
    let mut notes = vec![format!(
        "{} ({} cells merged into sites, {} outside the area, {} of other radio types, {} malformed rows skipped)",
        count(parsed.stations.len(), "station"),
        parsed.merged,
        parsed.outside_area,
        parsed.other_radio,
        parsed.skipped.len()
    )];
    for s in &parsed.skipped {
        notes.push(format!(
            "skipped line {} ({}): {}",
            s.line, s.field, s.reason
        ));
    }
    if parsed.stations.is_empty() {
        return Err(StationFileError::Empty {
            width_m: area_m.0,
            height_m: area_m.1,
        });
    }
    if let Some(name) = name {
        raw.name = name.to_string();
    }
    raw.stations.random = None;
    raw.stations.list = parsed
        .stations
        .into_iter()
        .map(|s| RawStation {
            x_m: Some(s.x_m),
            y_m: Some(s.y_m),
            height_m: s.height_m,
            power_dbm: s.power_dbm,
            label: s.label,
            ..RawStation::default()
        })
        .collect();
    Ok(notes)
}
