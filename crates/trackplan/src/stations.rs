//! Base stations from files (OpenCelliD CSV, plain `x_m,y_m` CSV, GeoJSON points) into a scenario.
//!
//! The caller opens the file; [`apply_station_file`] reads and parses it with the readers of
//! [`trackplan_geo`] (bounded while they read) and replaces the raw scenario's stations, so the
//! result is validated like any scenario. [`apply_origin_and_size`] sets the area and the geographic origin first.

use trackplan_geo::{
    read_station_file, BadRowPolicy, BsFileError, LocalTangentPlane, ParsedStations,
    StationFileOptions as GeoOptions,
};

pub use trackplan_geo::StationFormat;

use crate::maps::count;
use crate::scenario::{RawGeo, RawScenario, RawStation};

/// How to read a station file.
#[derive(Clone, Debug)]
pub struct StationFileOptions {
    /// The file's format; `None`: from its extension and first line
    /// ([`StationFormat::detect`]).
    pub format: Option<StationFormat>,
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
    /// The origin is not a valid position.
    #[error("--origin: {0}")]
    Origin(trackplan_geo::GeoError),
    /// An option cannot be used (`--radio`, `--merge-m`).
    #[error("{flag}: {reason}")]
    Option {
        /// The command-line flag the option comes from.
        flag: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The file is malformed (the message gives the line and the field).
    #[error("{error}{}", if *.rejected_row { " (use --skip-bad-rows to skip malformed rows and report them)" } else { "" })]
    Parse {
        /// What the reader said.
        error: BsFileError,
        /// Whether a malformed row rejected the file (then skipping it is an option).
        rejected_row: bool,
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

impl From<BsFileError> for StationFileError {
    fn from(error: BsFileError) -> StationFileError {
        match error {
            BsFileError::InvalidOption { field, reason } => StationFileError::Option {
                flag: match field.as_str() {
                    "radios" | "radio" => "--radio",
                    "merge_radius_m" | "merge_m" => "--merge-m",
                    _ => "--bs-file",
                },
                reason,
            },
            BsFileError::NeedsOrigin { .. } => StationFileError::Option {
                flag: "--bs-file",
                reason: format!(
                    "{error}: give --origin LAT,LON (or a [geo] table in the scenario)"
                ),
            },
            e @ (BsFileError::BadRow { .. } | BsFileError::BadFeature { .. }) => {
                StationFileError::Parse {
                    error: e,
                    rejected_row: true,
                }
            }
            e => StationFileError::Parse {
                error: e,
                rejected_row: false,
            },
        }
    }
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

/// Reads a station file (its bytes, or a reader over them: plain or gzip-compressed, with or
/// without a byte-order mark, bounded in size and rows while it is read) and replaces the raw scenario's stations with its stations. `extension` is the file's (for the
/// format). Returns notes for the user: a count of what was kept, merged and skipped, and one line
/// per skipped row. The scenario is named `name` (the file's stem) when given.
pub fn apply_station_file<R: std::io::Read>(
    raw: &mut RawScenario,
    input: R,
    extension: &str,
    options: &StationFileOptions,
    name: Option<&str>,
) -> Result<Vec<String>, StationFileError> {
    let policy = if options.skip_bad_rows {
        BadRowPolicy::Skip
    } else {
        BadRowPolicy::Reject
    };
    let area_m = (raw.area.width_m, raw.area.height_m);
    let plane = raw
        .geo
        .as_ref()
        .map(|g| {
            LocalTangentPlane::new(g.origin_lat_deg, g.origin_lon_deg, g.ground_alt_m)
                .map_err(StationFileError::Origin)
        })
        .transpose()?;
    let geo_options = GeoOptions {
        radios: options.radios.clone(),
        area_m,
        merge_radius_m: options.merge_m,
        on_bad_row: policy,
    };
    let (format, parsed): (StationFormat, ParsedStations) = read_station_file(
        input,
        extension,
        options.format,
        plane.as_ref(),
        &geo_options,
    )?;
    let mut notes = vec![format!(
        "{} ({} cells merged into sites, {} outside the area, {} of other radio types, {} malformed rows skipped)",
        count(parsed.stations.len(), "station"),
        parsed.merged,
        parsed.outside_area,
        parsed.other_radio,
        parsed.skipped.len()
    )];
    if let Some(first) = parsed.first_too_far {
        let row = match format {
            StationFormat::GeoJson => format!("feature {first}"),
            _ => format!("line {first}"),
        };
        notes.push(format!(
            "{} farther than {:.0} km from the origin left out (the first: {row})",
            count(parsed.too_far, "row"),
            trackplan_geo::MAX_PLANE_DISTANCE_M / 1e3
        ));
    }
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
            azimuths_deg: s.azimuths_deg,
            ..RawStation::default()
        })
        .collect();
    Ok(notes)
}
