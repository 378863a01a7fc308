//! Measurement logs: the text of a drive-test or flight log into validated positions in metres.
//!
//! Two formats:
//!
//! - **trackplan CSV** (comma-separated, a header line): one row per logged cell per position,
//!   `time_s, lat_deg, lon_deg, alt_m, cell, rsrp_dbm, serving`, optional `sinr_db`, `rsrq_db`.
//!   `x_m, y_m` (metres on the area's plane) may stand for `lat_deg, lon_deg`. The rows of one
//!   `time_s` are one position. `cell` is `<station>:<sector>`: the station by its label, else by
//!   its index in the scenario (from 0), the sector by its index (from 0). `alt_m` is above ground.
//! - **G-NetTrack Pro** (tab-separated export, one row per position): `Timestamp`
//!   (`YYYY.MM.DD_HH.MM.SS`), `Longitude`, `Latitude`, `Altitude` (GPS, above sea level: the
//!   scenario's ground altitude is subtracted), the serving cell `CellID` with `Level` (RSRP, dBm),
//!   `Qual` (RSRQ) and `SNR` (SINR), and the neighbours `NCellid<k>` with `NRxLev<k>` (or
//!   `NLevel<k>`) and `NQual<k>`. Empty or `-` neighbour fields are absent neighbours. The cell
//!   identifiers (the serving cell ID, the neighbours' PCIs) are looked up in a cell map (`id,cell`
//!   lines, `cell` as in the CSV format), or read as `<station>:<sector>` without one. Other
//!   columns are ignored.
//!
//! Every row is checked: a missing column, an unknown cell, a position outside the area or its
//! grid, an altitude outside the model's range, NaN or absurd RSRP (outside -160..-20 dBm), a
//! duplicated row (same position, same cell) or a position without exactly one serving cell is
//! refused with its line.

use std::collections::HashMap;

use trackplan_geo::LocalTangentPlane;
use trackplan_hex::PointM;

use super::CalibrationError;
use crate::scenario::Scenario;

/// The RSRP a log may hold, dBm (TS 36.133 reports -156..-31 dBm; wider here for other loggers).
pub const RSRP_RANGE_DBM: (f64, f64) = (-160.0, -20.0);

/// The text formats of a log.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogFormat {
    /// trackplan's CSV: one row per logged cell per position.
    Csv,
    /// The G-NetTrack Pro tab-separated export: one row per position.
    GNetTrack,
}

impl LogFormat {
    /// The format of a log: G-NetTrack when the header line is tab-separated and names
    /// `Timestamp` and `Level`, else the CSV.
    pub fn detect(text: &str) -> LogFormat {
        let header = text
            .trim_start_matches('\u{feff}')
            .lines()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("");
        let cols: Vec<&str> = header.split('\t').map(str::trim).collect();
        if cols.len() > 1 && cols.contains(&"Timestamp") && cols.contains(&"Level") {
            LogFormat::GNetTrack
        } else {
            LogFormat::Csv
        }
    }
}

/// One logged cell at a position.
#[derive(Clone, Debug, PartialEq)]
pub struct LoggedCell {
    /// Index of the station in the scenario.
    pub station: usize,
    /// Index of the sector in the station.
    pub sector: usize,
    /// Reference signal received power, dBm.
    pub rsrp_dbm: f64,
    /// Whether this is the serving cell.
    pub serving: bool,
    /// SINR, dB, if logged.
    pub sinr_db: Option<f64>,
    /// RSRQ, dB, if logged.
    pub rsrq_db: Option<f64>,
    /// Line of the log (from 1).
    pub line: usize,
}

/// One position of a log with its logged cells.
#[derive(Clone, Debug, PartialEq)]
pub struct LoggedPosition {
    /// Time of the position, s.
    pub time_s: f64,
    /// Metres east of the area's south-west corner.
    pub x_m: f64,
    /// Metres north of the area's south-west corner.
    pub y_m: f64,
    /// Altitude above ground, m.
    pub alt_m: f64,
    /// The logged cells (exactly one serving).
    pub cells: Vec<LoggedCell>,
    /// First line of the position in the log.
    pub line: usize,
}

/// A validated log: positions in the scenario's area, cells of its stations.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationLog {
    pub(crate) positions: Vec<LoggedPosition>,
}

impl CalibrationLog {
    /// The positions, in the order of the log.
    pub fn positions(&self) -> &[LoggedPosition] {
        &self.positions
    }

    /// Number of logged cells over all positions.
    pub fn cell_count(&self) -> usize {
        self.positions.iter().map(|p| p.cells.len()).sum()
    }
}

/// Where a position is, before it is checked.
#[derive(Clone, Copy, Debug)]
enum Place {
    Geodetic { lat_deg: f64, lon_deg: f64 },
    Plane { x_m: f64, y_m: f64 },
}

struct RawCell<'a> {
    cell: &'a str,
    rsrp_dbm: f64,
    serving: bool,
    sinr_db: Option<f64>,
    rsrq_db: Option<f64>,
    line: usize,
}

struct RawPosition<'a> {
    time_s: f64,
    place: Place,
    alt_m: f64,
    line: usize,
    cells: Vec<RawCell<'a>>,
}

fn line_error(line: usize, message: impl Into<String>) -> CalibrationError {
    CalibrationError::Line {
        line,
        message: message.into(),
    }
}

/// The non-empty lines of `text` with their numbers (from 1), a byte-order mark dropped.
fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.trim_start_matches('\u{feff}')
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty())
}

fn number(line: usize, column: &str, text: &str) -> Result<f64, CalibrationError> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| line_error(line, format!("{column}: not a number: {text:?}")))?;
    if !v.is_finite() {
        return Err(line_error(
            line,
            format!("{column}: must be finite, got {text}"),
        ));
    }
    Ok(v)
}

fn optional_number(line: usize, column: &str, text: &str) -> Result<Option<f64>, CalibrationError> {
    let t = text.trim();
    if t.is_empty() || t == "-" {
        Ok(None)
    } else {
        number(line, column, t).map(Some)
    }
}

/// Parses and validates a log of `scenario`. `plane` converts latitudes and longitudes (the
/// scenario's `[geo]` origin or one given by the caller); `cell_map` is the text of an
/// `id,cell` map for the G-NetTrack identifiers.
///
/// # Errors
/// [`CalibrationError::Line`] naming the line and the column for any bad row (module docs);
/// [`CalibrationError::Input`] for an empty log or a log in latitude and longitude without a
/// plane.
pub fn parse_log(
    scenario: &Scenario,
    text: &str,
    format: LogFormat,
    plane: Option<&LocalTangentPlane>,
    cell_map: Option<&str>,
) -> Result<CalibrationLog, CalibrationError> {
    let map = cell_map.map(parse_cell_map).transpose()?;
    let raw = match format {
        LogFormat::Csv => read_csv(text)?,
        LogFormat::GNetTrack => {
            let ground = scenario.geo().map_or(0.0, |g| g.ground_alt_m);
            read_gnettrack(text, ground)?
        }
    };
    if raw.is_empty() {
        return Err(CalibrationError::Input("the log has no rows".into()));
    }
    validate(scenario, raw, plane, map.as_ref())
}

/// `id,cell` lines (a header `id,cell` first) into a map.
fn parse_cell_map(text: &str) -> Result<HashMap<String, String>, CalibrationError> {
    let mut lines = numbered_lines(text);
    let map_error =
        |line: usize, m: String| CalibrationError::Input(format!("cell map line {line}: {m}"));
    match lines.next() {
        Some((_, h)) if h.split(',').map(str::trim).eq(["id", "cell"]) => {}
        Some((n, h)) => {
            return Err(map_error(
                n,
                format!("the header must be `id,cell`, got {h:?}"),
            ))
        }
        None => return Err(CalibrationError::Input("the cell map is empty".into())),
    }
    let mut map = HashMap::new();
    for (n, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != 2 || f[0].is_empty() || f[1].is_empty() {
            return Err(map_error(n, format!("expected `id,cell`, got {l:?}")));
        }
        if map.insert(f[0].to_string(), f[1].to_string()).is_some() {
            return Err(map_error(n, format!("id {} is given twice", f[0])));
        }
    }
    Ok(map)
}

const CSV_COLUMNS: [&str; 11] = [
    "time_s", "lat_deg", "lon_deg", "x_m", "y_m", "alt_m", "cell", "rsrp_dbm", "serving",
    "sinr_db", "rsrq_db",
];

fn read_csv(text: &str) -> Result<Vec<RawPosition<'_>>, CalibrationError> {
    let mut lines = numbered_lines(text);
    let Some((header_line, header)) = lines.next() else {
        return Ok(Vec::new());
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    for name in &names {
        if !CSV_COLUMNS.contains(name) {
            return Err(line_error(
                header_line,
                format!(
                    "unknown column {name:?} (columns: {})",
                    CSV_COLUMNS.join(", ")
                ),
            ));
        }
    }
    let col = |name: &str| names.iter().position(|n| *n == name);
    let need = |name: &str| {
        col(name).ok_or_else(|| line_error(header_line, format!("missing column `{name}`")))
    };
    let (time, alt, cell, rsrp, serving) = (
        need("time_s")?,
        need("alt_m")?,
        need("cell")?,
        need("rsrp_dbm")?,
        need("serving")?,
    );
    let geodetic = match (col("lat_deg"), col("lon_deg"), col("x_m"), col("y_m")) {
        (Some(_), Some(_), None, None) => true,
        (None, None, Some(_), Some(_)) => false,
        _ => {
            return Err(line_error(
                header_line,
                "give the position as `lat_deg, lon_deg` or as `x_m, y_m` (one pair)",
            ))
        }
    };
    let (pa, pb) = if geodetic {
        (need("lat_deg")?, need("lon_deg")?)
    } else {
        (need("x_m")?, need("y_m")?)
    };
    let (sinr, rsrq) = (col("sinr_db"), col("rsrq_db"));
    let mut positions: Vec<RawPosition> = Vec::new();
    let mut by_time: HashMap<u64, usize> = HashMap::new();
    for (n, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != names.len() {
            return Err(line_error(
                n,
                format!("expected {} fields, got {}", names.len(), f.len()),
            ));
        }
        let time_s = number(n, "time_s", f[time])?;
        let (a, b) = (number(n, names[pa], f[pa])?, number(n, names[pb], f[pb])?);
        let place = if geodetic {
            Place::Geodetic {
                lat_deg: a,
                lon_deg: b,
            }
        } else {
            Place::Plane { x_m: a, y_m: b }
        };
        let alt_m = number(n, "alt_m", f[alt])?;
        let serving = match f[serving] {
            "1" => true,
            "0" => false,
            other => {
                return Err(line_error(
                    n,
                    format!("serving: must be 1 or 0, got {other:?}"),
                ))
            }
        };
        let c = RawCell {
            cell: f[cell],
            rsrp_dbm: number(n, "rsrp_dbm", f[rsrp])?,
            serving,
            sinr_db: sinr
                .map(|i| optional_number(n, "sinr_db", f[i]))
                .transpose()?
                .flatten(),
            rsrq_db: rsrq
                .map(|i| optional_number(n, "rsrq_db", f[i]))
                .transpose()?
                .flatten(),
            line: n,
        };
        // -0.0 and 0.0 are one time.
        let key = (time_s + 0.0).to_bits();
        match by_time.get(&key) {
            Some(&i) => {
                let p = &mut positions[i];
                let same = match (p.place, place) {
                    (
                        Place::Geodetic {
                            lat_deg: a0,
                            lon_deg: b0,
                        },
                        Place::Geodetic { lat_deg, lon_deg },
                    ) => a0 == lat_deg && b0 == lon_deg,
                    (Place::Plane { x_m: a0, y_m: b0 }, Place::Plane { x_m, y_m }) => {
                        a0 == x_m && b0 == y_m
                    }
                    _ => false,
                };
                if !same || p.alt_m != alt_m {
                    return Err(line_error(
                        n,
                        format!(
                            "time_s {time_s} is the position of line {}, but the position or altitude differs",
                            p.line
                        ),
                    ));
                }
                p.cells.push(c);
            }
            None => {
                by_time.insert(key, positions.len());
                positions.push(RawPosition {
                    time_s,
                    place,
                    alt_m,
                    line: n,
                    cells: vec![c],
                });
            }
        }
    }
    Ok(positions)
}

/// Seconds since 0000-03-01 of a G-NetTrack timestamp `YYYY.MM.DD_HH.MM.SS`.
fn gnettrack_time_s(line: usize, text: &str) -> Result<f64, CalibrationError> {
    let bad = || {
        line_error(
            line,
            format!("Timestamp: expected YYYY.MM.DD_HH.MM.SS, got {text:?}"),
        )
    };
    let (date, time) = text.trim().split_once('_').ok_or_else(bad)?;
    let parse3 = |s: &str| -> Option<[i64; 3]> {
        let v: Vec<i64> = s
            .split('.')
            .map(|x| x.parse().ok())
            .collect::<Option<_>>()?;
        <[i64; 3]>::try_from(v).ok()
    };
    let [y, m, d] = parse3(date).ok_or_else(bad)?;
    let [hh, mm, ss] = parse3(time).ok_or_else(bad)?;
    if !(1..=12).contains(&m)
        || !(1..=31).contains(&d)
        || hh > 23
        || mm > 59
        || ss > 60
        || hh < 0
        || mm < 0
        || ss < 0
    {
        return Err(bad());
    }
    // Days from the civil date (H. Hinnant's algorithm, proleptic Gregorian).
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe;
    Ok((days * 86_400 + hh * 3600 + mm * 60 + ss) as f64)
}

fn read_gnettrack(text: &str, ground_alt_m: f64) -> Result<Vec<RawPosition<'_>>, CalibrationError> {
    let mut lines = numbered_lines(text);
    let Some((header_line, header)) = lines.next() else {
        return Ok(Vec::new());
    };
    let names: Vec<&str> = header.split('\t').map(str::trim).collect();
    let col = |name: &str| names.iter().position(|n| *n == name);
    let need = |name: &str| {
        col(name)
            .ok_or_else(|| line_error(header_line, format!("missing G-NetTrack column `{name}`")))
    };
    let (ts, lon, lat, alt, cell, level) = (
        need("Timestamp")?,
        need("Longitude")?,
        need("Latitude")?,
        need("Altitude")?,
        need("CellID")?,
        need("Level")?,
    );
    let (qual, snr) = (col("Qual"), col("SNR"));
    // Neighbours 1, 2, ... while `NCellid<k>` exists.
    let mut neighbours = Vec::new();
    for k in 1.. {
        let Some(id) = col(&format!("NCellid{k}")) else {
            break;
        };
        let lev = col(&format!("NRxLev{k}"))
            .or_else(|| col(&format!("NLevel{k}")))
            .ok_or_else(|| {
                line_error(
                    header_line,
                    format!("NCellid{k} without NRxLev{k} or NLevel{k}"),
                )
            })?;
        neighbours.push((k, id, lev, col(&format!("NQual{k}"))));
    }
    let mut positions = Vec::new();
    for (n, l) in lines {
        let f: Vec<&str> = l.split('\t').map(str::trim).collect();
        if f.len() < names.len() {
            return Err(line_error(
                n,
                format!(
                    "expected {} tab-separated fields, got {}",
                    names.len(),
                    f.len()
                ),
            ));
        }
        let mut cells = vec![RawCell {
            cell: f[cell],
            rsrp_dbm: number(n, "Level", f[level])?,
            serving: true,
            sinr_db: snr
                .map(|i| optional_number(n, "SNR", f[i]))
                .transpose()?
                .flatten(),
            rsrq_db: qual
                .map(|i| optional_number(n, "Qual", f[i]))
                .transpose()?
                .flatten(),
            line: n,
        }];
        for &(k, id, lev, q) in &neighbours {
            if f[id].is_empty() || f[id] == "-" {
                continue;
            }
            cells.push(RawCell {
                cell: f[id],
                rsrp_dbm: number(n, &format!("NRxLev{k}"), f[lev])?,
                serving: false,
                sinr_db: None,
                rsrq_db: q
                    .map(|i| optional_number(n, &format!("NQual{k}"), f[i]))
                    .transpose()?
                    .flatten(),
                line: n,
            });
        }
        positions.push(RawPosition {
            time_s: gnettrack_time_s(n, f[ts])?,
            place: Place::Geodetic {
                lat_deg: number(n, "Latitude", f[lat])?,
                lon_deg: number(n, "Longitude", f[lon])?,
            },
            alt_m: number(n, "Altitude", f[alt])? - ground_alt_m,
            line: n,
            cells,
        });
    }
    Ok(positions)
}

/// `<station>:<sector>` of `scenario` (the station by label, else by index).
fn resolve_cell(scenario: &Scenario, text: &str) -> Result<(usize, usize), String> {
    let (st, sec) = text
        .rsplit_once(':')
        .ok_or_else(|| format!("cell {text:?}: expected <station>:<sector>"))?;
    let stations = scenario.stations();
    let station = stations
        .iter()
        .position(|s| s.label.as_deref() == Some(st))
        .or_else(|| st.parse::<usize>().ok().filter(|&i| i < stations.len()))
        .ok_or_else(|| {
            format!(
                "cell {text:?}: unknown station {st:?} (labels or indices 0..{})",
                stations.len()
            )
        })?;
    let n = stations[station].sectors.len();
    let sector = sec
        .parse::<usize>()
        .ok()
        .filter(|&j| j < n)
        .ok_or_else(|| {
            format!("cell {text:?}: unknown sector {sec:?} (station {station} has sectors 0..{n})")
        })?;
    Ok((station, sector))
}

fn validate(
    scenario: &Scenario,
    raw: Vec<RawPosition<'_>>,
    plane: Option<&LocalTangentPlane>,
    map: Option<&HashMap<String, String>>,
) -> Result<CalibrationLog, CalibrationError> {
    let area = scenario.area();
    let grid = area.grid();
    let cellular = scenario
        .radio()
        .cellular
        .as_ref()
        .ok_or(CalibrationError::NotCellular)?;
    let max_d = cellular.channel.scenario.aerial_max_distance_m();
    let mut positions = Vec::with_capacity(raw.len());
    for p in raw {
        let (x_m, y_m) = match p.place {
            Place::Plane { x_m, y_m } => (x_m, y_m),
            Place::Geodetic { lat_deg, lon_deg } => {
                let plane = plane.ok_or_else(|| {
                    CalibrationError::Input(
                        "the log gives latitudes and longitudes: the scenario needs a [geo] origin (or give one)"
                            .into(),
                    )
                })?;
                trackplan_geo::check_lat_deg("lat_deg", lat_deg)
                    .and_then(|_| trackplan_geo::check_lon_deg("lon_deg", lon_deg))
                    .and_then(|_| plane.try_to_local(lat_deg, lon_deg))
                    .map_err(|e| line_error(p.line, e.to_string()))?
            }
        };
        if !(0.0..=area.width_m).contains(&x_m) || !(0.0..=area.height_m).contains(&y_m) {
            return Err(line_error(
                p.line,
                format!(
                    "the position ({x_m:.1}, {y_m:.1}) m is outside the area (0..{}, 0..{} m)",
                    area.width_m, area.height_m
                ),
            ));
        }
        let point = PointM::new(x_m, y_m);
        if grid.au_containing(point).is_none() {
            return Err(line_error(
                p.line,
                format!("the position ({x_m:.1}, {y_m:.1}) m is in no AU of the grid"),
            ));
        }
        cellular
            .channel
            .at_height(p.alt_m)
            .map_err(|e| line_error(p.line, format!("alt_m: {e}")))?;
        let mut cells: Vec<LoggedCell> = Vec::with_capacity(p.cells.len());
        for c in p.cells {
            let name = match map {
                Some(m) => m.get(c.cell).map(String::as_str).ok_or_else(|| {
                    line_error(c.line, format!("cell {:?} is not in the cell map", c.cell))
                })?,
                None => c.cell,
            };
            let (station, sector) =
                resolve_cell(scenario, name).map_err(|m| line_error(c.line, m))?;
            let (lo, hi) = RSRP_RANGE_DBM;
            if !(lo..=hi).contains(&c.rsrp_dbm) {
                return Err(line_error(
                    c.line,
                    format!(
                        "RSRP {} dBm of cell {name} is outside {lo}..{hi} dBm",
                        c.rsrp_dbm
                    ),
                ));
            }
            let st = &scenario.stations()[station];
            if PointM::new(st.x_m, st.y_m).distance_m(point) > max_d {
                return Err(line_error(
                    c.line,
                    format!("cell {name} is beyond the model's range ({max_d} m) of the position"),
                ));
            }
            if let Some(prev) = cells
                .iter()
                .find(|o| (o.station, o.sector) == (station, sector))
            {
                return Err(line_error(
                    c.line,
                    format!(
                        "cell {name} is logged twice at this position (line {})",
                        prev.line
                    ),
                ));
            }
            cells.push(LoggedCell {
                station,
                sector,
                rsrp_dbm: c.rsrp_dbm,
                serving: c.serving,
                sinr_db: c.sinr_db,
                rsrq_db: c.rsrq_db,
                line: c.line,
            });
        }
        let serving = cells.iter().filter(|c| c.serving).count();
        if serving != 1 {
            return Err(line_error(
                p.line,
                format!(
                    "the position at time_s {} has {serving} serving cells (needs exactly 1)",
                    p.time_s
                ),
            ));
        }
        positions.push(LoggedPosition {
            time_s: p.time_s,
            x_m,
            y_m,
            alt_m: p.alt_m,
            cells,
            line: p.line,
        });
    }
    Ok(CalibrationLog { positions })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gnettrack_timestamps_count_seconds() {
        let a = gnettrack_time_s(1, "2019.08.21_14.38.45").unwrap();
        let b = gnettrack_time_s(1, "2019.08.22_00.00.01").unwrap();
        assert_eq!(b - a, (24 * 3600 - (14 * 3600 + 38 * 60 + 45) + 1) as f64);
        // 1970-01-01 is 719 468 days after 0000-03-01.
        assert_eq!(
            gnettrack_time_s(1, "1970.01.01_00.00.00").unwrap(),
            719_468.0 * 86_400.0
        );
        assert!(gnettrack_time_s(3, "2019-08-21 14:38:45").is_err());
    }

    #[test]
    fn formats_are_detected_by_their_header() {
        assert_eq!(
            LogFormat::detect("Timestamp\tLongitude\tLatitude\tLevel\n"),
            LogFormat::GNetTrack
        );
        assert_eq!(LogFormat::detect("time_s,x_m,y_m\n"), LogFormat::Csv);
    }
}
