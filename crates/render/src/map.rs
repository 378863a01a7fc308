//! Hexagonal coverage maps with base stations, O, D and flight paths (the SINR map and Fig. 3-4).
//!
//! The picture, from top to bottom: the title; the map, in metres, at equal scale on both axes (one
//! metre is the same number of pixels across and up), with the colour bar at its right; the legend.
//! Drawing order on the map: AU hexagons, no-fly zones, planned paths (a wide magenta line, with
//! an altitude-coloured core when the path has altitudes), shortest paths on top (a thin white line
//! with black dashes, so that both stay visible where they coincide), base stations, O and D.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::colour::{viridis, Rgb};
use crate::output::{check_size, drawing_err, font, render, text_size, tick_label, Painter};
use crate::{Format, RenderError};

/// Colour of AUs without a link (value `None`): light grey.
pub const NO_LINK_RGB: Rgb = (200, 200, 200);
/// Colour of a planned path: magenta, absent from viridis.
pub const PLANNED_RGB: Rgb = (255, 0, 255);
/// Colour of the solid line under a shortest path: white.
pub const SHORTEST_RGB: Rgb = (255, 255, 255);
/// Colour of the dashes on a shortest path: black.
pub const SHORTEST_DASH_RGB: Rgb = (0, 0, 0);
/// Fill of the base-station triangles: white, with a black outline.
pub const STATION_RGB: Rgb = (255, 255, 255);
/// Fill of the origin marker: light green (with a black outline and the letter O).
pub const ORIGIN_RGB: Rgb = (120, 230, 120);
/// Fill of the destination marker: orange (with a black outline and the letter D).
pub const DESTINATION_RGB: Rgb = (255, 165, 60);

const MARGIN_PX: i32 = 12;
const TITLE_H_PX: i32 = 36;
const X_LABEL_H_PX: i32 = 48;
const Y_LABEL_W_PX: i32 = 72;
const BAR_GAP_PX: i32 = 20;
const BAR_W_PX: i32 = 22;
const BAR_LABEL_W_PX: i32 = 76;
const LEGEND_ROW_H_PX: i32 = 22;
const LEGEND_SWATCH_W_PX: i32 = 30;
const TITLE_FONT_PX: u32 = 18;
const LABEL_FONT_PX: u32 = 14;
const TICK_FONT_PX: u32 = 12;
const LEGEND_FONT_PX: u32 = 13;
const PLANNED_WIDTH_PX: u32 = 8;
const ALTITUDE_CORE_WIDTH_PX: u32 = 4;
const SHORTEST_WIDTH_PX: u32 = 3;
/// Length of a colour-bar tick, pixels.
pub const BAR_TICK_PX: i32 = 6;
/// Gap between a colour-bar tick and its label, pixels.
pub const BAR_TICK_GAP_PX: i32 = 4;
/// Outline and hatch colour of no-fly zones: crimson.
pub const NO_FLY_RGB: Rgb = (220, 20, 60);
const STATION_HALF_PX: i32 = 7;
const OD_RADIUS_PX: i32 = 9;

/// One Area Unit: the centre of its hexagon and the value it is coloured by.
#[derive(Clone, Debug, PartialEq)]
pub struct HexCell {
    /// Centre, x in metres.
    pub x_m: f64,
    /// Centre, y in metres.
    pub y_m: f64,
    /// The value (SINR in dB, or loss P_i); `None` means no link, drawn in [`NO_LINK_RGB`].
    pub value: Option<f64>,
}

/// Which path a [`PathLayer`] is; decides its colour and style.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PathKind {
    /// The shortest (minimum-hop) path: a white line with black dashes.
    Shortest,
    #[default]
    /// The planned (trackable) path: a thick magenta line.
    Planned,
}

/// A path drawn over the map.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct PathLayer {
    /// Kind: colour and style.
    pub kind: PathKind,
    /// Legend text, e.g. `"planned: 412 m, delivery 0.93"`.
    pub label: String,
    /// The vertices in metres (AU centres, in flight order). Empty: listed in the legend, not drawn;
    /// one point: drawn as a dot.
    pub points_m: Vec<(f64, f64)>,
    /// Altitude of each point in metres, or empty. A planned path with altitudes gets a core
    /// coloured by altitude on [`altitude_colour`]'s scale, each segment by its mean altitude, and
    /// the legend an altitude scale.
    pub altitudes_m: Vec<f64>,
}

/// How the colour scale is fitted when [`HexMap::value_range`] is `None`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum ColourScale {
    /// From the least to the greatest value.
    #[default]
    MinMax,
    /// From the `lower` to the `upper` percentile of the values (in [0, 100], linear
    /// interpolation between order statistics, the "type 7" rule of Hyndman and Fan 1996); values
    /// beyond take the end colours, and the legend says the scale is clipped. 2 and 98 keep a few
    /// outliers (near a station, in a hole) from painting most of the area one shade.
    Percentile {
        /// Lower percentile.
        lower: f64,
        /// Upper percentile.
        upper: f64,
    },
}

/// A no-fly zone drawn on the map: a crimson outline over a light crimson veil.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ZoneLayer {
    /// Legend text, e.g. `"no-fly: hospital (0-90 m)"`.
    pub label: String,
    /// Vertices in metres (at least 3; the ring need not be closed).
    pub polygon_m: Vec<(f64, f64)>,
}

/// Everything a map shows.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct HexMap {
    /// Title above the map.
    pub title: String,
    /// Where the stations came from (e.g. `"towers.csv (OpenCelliD)"` or `"random, seed 7"`),
    /// written after the title as `"stations: ..."`; `None`: nothing written.
    pub stations_source: Option<String>,
    /// How the colour scale is fitted without `value_range`.
    pub scale: ColourScale,
    /// No-fly zones.
    pub zones: Vec<ZoneLayer>,
    /// Area width X in metres (the x axis shows at least [0, X]).
    pub width_m: f64,
    /// Area height Y in metres (the y axis shows at least [0, Y]).
    pub height_m: f64,
    /// Circumradius a of the flat-topped hexagons in metres: vertices at (x ± a, y) and
    /// (x ± a/2, y ± a·√3/2).
    pub au_radius_m: f64,
    /// The AUs.
    pub cells: Vec<HexCell>,
    /// Colour bar label, e.g. `"SINR (dB)"` or `"loss P_i"`.
    pub value_label: String,
    /// The colour scale's range; `None`: the min..max of the cells' values.
    pub value_range: Option<(f64, f64)>,
    /// Base stations in metres.
    pub stations_m: Vec<(f64, f64)>,
    /// Origin O in metres.
    pub origin_m: Option<(f64, f64)>,
    /// Destination D in metres.
    pub destination_m: Option<(f64, f64)>,
    /// The altitude scale of the paths' altitude colours, m: the scenario's whole range (ground to
    /// the top layer), so that every map of one scenario reads alike; `None`: the paths' own range.
    pub altitude_range_m: Option<(f64, f64)>,
    /// Paths, drawn shortest first, planned on top.
    pub paths: Vec<PathLayer>,
}

/// The picture size of a map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapLayout {
    /// Width in pixels (at least 300).
    pub width_px: u32,
    /// Height in pixels (at least 250).
    pub height_px: u32,
}

impl Default for MapLayout {
    /// 900 x 800 pixels.
    fn default() -> Self {
        MapLayout {
            width_px: 900,
            height_px: 800,
        }
    }
}

/// A pixel rectangle, `x0..x1` by `y0..y1` (ends exclusive), origin at the top left.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    /// Left column.
    pub x0: i32,
    /// Top row.
    pub y0: i32,
    /// One past the right column.
    pub x1: i32,
    /// One past the bottom row.
    pub y1: i32,
}

impl PixelRect {
    /// Whether pixel (x, y) lies inside.
    pub fn contains(&self, x: i32, y: i32) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }
}

/// Where things are on a map picture.
#[derive(Clone, Debug, PartialEq)]
pub struct MapGeometry {
    /// The map's plotting area.
    pub plot_px: PixelRect,
    /// The colour bar (top = the range's high end); `None` when no cell has a value.
    pub colour_bar_px: Option<PixelRect>,
    /// The colour bar's ticks: value and pixel row (the tick is that row, [`BAR_TICK_PX`] long
    /// from the bar's right edge, its label [`BAR_TICK_GAP_PX`] further right).
    pub colour_bar_ticks_px: Vec<(f64, i32)>,
    /// The legend band below the map.
    pub legend_px: PixelRect,
    /// The x range shown, metres: [0, X] widened to hold every hexagon and marker.
    pub x_range_m: (f64, f64),
    /// The y range shown, metres.
    pub y_range_m: (f64, f64),
}

/// The value range the colour bar shows: `value_range` if given, else the min..max of the cells'
/// values; `None` when neither exists (no cell has a value). A degenerate range (low = high = v) is
/// widened to (v − 0.5, v + 0.5), so that every cell takes the middle colour.
pub fn colour_bar_range(map: &HexMap) -> Option<(f64, f64)> {
    let (lo, hi) = match (map.value_range, map.scale) {
        (Some(r), _) => r,
        (None, ColourScale::Percentile { lower, upper }) => {
            let mut v: Vec<f64> = map
                .cells
                .iter()
                .filter_map(|c| c.value)
                .filter(|v| v.is_finite())
                .collect();
            if v.is_empty() {
                return None;
            }
            v.sort_by(f64::total_cmp);
            (percentile(&v, lower), percentile(&v, upper))
        }
        (None, ColourScale::MinMax) => {
            let mut it = map
                .cells
                .iter()
                .filter_map(|c| c.value)
                .filter(|v| v.is_finite());
            let first = it.next()?;
            it.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v)))
        }
    };
    if lo == hi {
        Some((lo - 0.5, hi + 0.5))
    } else {
        Some((lo, hi))
    }
}

/// The `p`-th percentile (p in [0, 100]) of sorted values: `h = (n - 1) p / 100`,
/// `v[floor h] + (h - floor h) (v[floor h + 1] - v[floor h])` (Hyndman and Fan 1996, type 7, the
/// default of R and NumPy).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * (p / 100.0).clamp(0.0, 1.0);
    let k = h.floor() as usize;
    if k + 1 >= n {
        return sorted[n - 1];
    }
    sorted[k] + (h - k as f64) * (sorted[k + 1] - sorted[k])
}

/// Whether the colour scale clips some cell values (a percentile scale or a given range narrower
/// than the data).
fn scale_clips(map: &HexMap, range: Option<(f64, f64)>) -> bool {
    let Some((lo, hi)) = range else { return false };
    map.cells
        .iter()
        .filter_map(|c| c.value)
        .any(|v| v < lo || v > hi)
}

/// The altitude colour of `t` in [0, 1] (clamped): matplotlib's `plasma` at five anchors
/// (t = 0, 0.25, 0.5, 0.75, 1: (13, 8, 135), (126, 3, 168), (204, 71, 120), (248, 149, 64),
/// (240, 249, 33)), linearly interpolated in sRGB. Distinct from the viridis cells underneath.
pub fn altitude_colour(t: f64) -> Rgb {
    const ANCHORS: [[f64; 3]; 5] = [
        [13.0, 8.0, 135.0],
        [126.0, 3.0, 168.0],
        [204.0, 71.0, 120.0],
        [248.0, 149.0, 64.0],
        [240.0, 249.0, 33.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let h = t * 4.0;
    let k = (h.floor() as usize).min(3);
    let f = h - k as f64;
    let c = |i: usize| (ANCHORS[k][i] + f * (ANCHORS[k + 1][i] - ANCHORS[k][i])).round() as u8;
    (c(0), c(1), c(2))
}

/// The altitude scale of the map: its `altitude_range_m` when set (and some path has altitudes),
/// else the range over every path's altitudes, widened by 0.5 m each way when flat; `None`
/// without altitudes.
pub fn altitude_range(map: &HexMap) -> Option<(f64, f64)> {
    let mut it = map.paths.iter().flat_map(|p| p.altitudes_m.iter().copied());
    let first = it.next()?;
    if let Some((lo, hi)) = map.altitude_range_m.filter(|(lo, hi)| hi > lo) {
        return Some((lo, hi));
    }
    let (lo, hi) = it.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v)));
    Some(if lo == hi {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    })
}

/// Nice tick values inside `[lo, hi]`: steps of 1, 2 or 5 times a power of ten, about `n` of them.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) || n == 0 {
        return Vec::new();
    }
    let raw = span / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    (start..=end).map(|k| k as f64 * step).collect()
}

/// The colour of a cell value on the colour bar `range`: `viridis((v − lo) / (hi − lo))`, clamped to
/// the ends; `None` (no link) gives [`NO_LINK_RGB`].
fn cell_colour(value: Option<f64>, range: Option<(f64, f64)>) -> Rgb {
    match (value, range) {
        (Some(v), Some((lo, hi))) => viridis((v - lo) / (hi - lo)),
        _ => NO_LINK_RGB,
    }
}

/// The six vertices of the flat-topped hexagon of circumradius `a_m` centred at (`x_m`, `y_m`),
/// counter-clockwise from the east vertex: (x + a, y), (x + a/2, y + a√3/2), (x − a/2, y + a√3/2),
/// (x − a, y), (x − a/2, y − a√3/2), (x + a/2, y − a√3/2) (`docs/model.md`, section 1).
fn hexagon_vertices_m(x_m: f64, y_m: f64, a_m: f64) -> [(f64, f64); 6] {
    trackplan_hex::HexLayout::new(a_m)
        .vertices(trackplan_hex::PointM::new(x_m, y_m))
        .map(|v| (v.x_m, v.y_m))
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> RenderError {
    RenderError::InvalidInput {
        field: field.into(),
        reason: reason.into(),
    }
}

fn check_point(field: &str, (x, y): (f64, f64)) -> Result<(), RenderError> {
    if x.is_finite() && y.is_finite() {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("coordinates must be finite, got ({x}, {y})"),
        ))
    }
}

/// Refuses control characters (other than none: labels are one line), which XML cannot hold.
pub(crate) fn check_text(field: &str, text: &str) -> Result<(), RenderError> {
    match text.chars().find(|c| c.is_control()) {
        Some(c) => Err(invalid(
            field,
            format!(
                "control character U+{:04X} cannot be drawn or written in SVG",
                c as u32
            ),
        )),
        None => Ok(()),
    }
}

fn validate(map: &HexMap) -> Result<(), RenderError> {
    check_text("title", &map.title)?;
    check_text("value_label", &map.value_label)?;
    if let Some(s) = &map.stations_source {
        check_text("stations_source", s)?;
    }
    for (i, p) in map.paths.iter().enumerate() {
        check_text(&format!("paths[{i}].label"), &p.label)?;
        if !p.altitudes_m.is_empty() && p.altitudes_m.len() != p.points_m.len() {
            return Err(invalid(
                format!("paths[{i}].altitudes_m"),
                format!(
                    "{} altitudes for {} points",
                    p.altitudes_m.len(),
                    p.points_m.len()
                ),
            ));
        }
        if let Some(z) = p.altitudes_m.iter().find(|z| !z.is_finite()) {
            return Err(invalid(
                format!("paths[{i}].altitudes_m"),
                format!("must be finite, got {z}"),
            ));
        }
    }
    for (i, z) in map.zones.iter().enumerate() {
        check_text(&format!("zones[{i}].label"), &z.label)?;
        if z.polygon_m.len() < 3 {
            return Err(invalid(
                format!("zones[{i}].polygon_m"),
                format!("{} vertices, at least 3 needed", z.polygon_m.len()),
            ));
        }
        for (j, &p) in z.polygon_m.iter().enumerate() {
            check_point(&format!("zones[{i}].polygon_m[{j}]"), p)?;
        }
    }
    if let ColourScale::Percentile { lower, upper } = map.scale {
        if !(lower.is_finite()
            && upper.is_finite()
            && 0.0 <= lower
            && lower < upper
            && upper <= 100.0)
        {
            return Err(invalid(
                "scale",
                format!(
                    "percentiles must satisfy 0 <= lower < upper <= 100, got ({lower}, {upper})"
                ),
            ));
        }
    }
    for (name, v) in [
        ("width_m", map.width_m),
        ("height_m", map.height_m),
        ("au_radius_m", map.au_radius_m),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(name, format!("must be finite and > 0, got {v}")));
        }
    }
    for (i, c) in map.cells.iter().enumerate() {
        check_point(&format!("cells[{i}]"), (c.x_m, c.y_m))?;
        if let Some(v) = c.value {
            if !v.is_finite() {
                return Err(invalid(
                    format!("cells[{i}].value"),
                    format!("must be finite (use None for no link), got {v}"),
                ));
            }
        }
    }
    if let Some((lo, hi)) = map.value_range {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(invalid(
                "value_range",
                format!("must be finite with low <= high, got ({lo}, {hi})"),
            ));
        }
    }
    for (i, &p) in map.stations_m.iter().enumerate() {
        check_point(&format!("stations_m[{i}]"), p)?;
    }
    if let Some(p) = map.origin_m {
        check_point("origin_m", p)?;
    }
    if let Some(p) = map.destination_m {
        check_point("destination_m", p)?;
    }
    for (i, path) in map.paths.iter().enumerate() {
        for (j, &p) in path.points_m.iter().enumerate() {
            check_point(&format!("paths[{i}].points_m[{j}]"), p)?;
        }
    }
    Ok(())
}

/// The x and y ranges shown: [0, X] x [0, Y] widened to hold every hexagon, station, O, D and path
/// vertex.
fn extent_m(map: &HexMap) -> ((f64, f64), (f64, f64)) {
    let a = map.au_radius_m;
    let h = a * 3f64.sqrt() / 2.0;
    let (mut x0, mut x1, mut y0, mut y1) = (0.0f64, map.width_m, 0.0f64, map.height_m);
    for c in &map.cells {
        x0 = x0.min(c.x_m - a);
        x1 = x1.max(c.x_m + a);
        y0 = y0.min(c.y_m - h);
        y1 = y1.max(c.y_m + h);
    }
    let points = map
        .stations_m
        .iter()
        .chain(map.origin_m.iter())
        .chain(map.destination_m.iter())
        .chain(map.paths.iter().flat_map(|p| p.points_m.iter()))
        .chain(map.zones.iter().flat_map(|z| z.polygon_m.iter()));
    for &(x, y) in points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    ((x0, x1), (y0, y1))
}

/// One legend entry: its sample and its text.
#[derive(Clone, Debug)]
enum LegendSample {
    Path(PathKind),
    Zone,
    Altitude,
    Clipped,
    Station,
    Origin,
    Destination,
    NoLink,
}

fn legend_entries(map: &HexMap) -> Vec<(LegendSample, String)> {
    let mut entries: Vec<(LegendSample, String)> = Vec::new();
    for kind in [PathKind::Planned, PathKind::Shortest] {
        for p in map.paths.iter().filter(|p| p.kind == kind) {
            entries.push((LegendSample::Path(kind), p.label.clone()));
        }
    }
    if !map.stations_m.is_empty() {
        entries.push((LegendSample::Station, "base station".to_string()));
    }
    if map.origin_m.is_some() {
        entries.push((LegendSample::Origin, "origin".to_string()));
    }
    if map.destination_m.is_some() {
        entries.push((LegendSample::Destination, "destination".to_string()));
    }
    if map.cells.iter().any(|c| c.value.is_none()) {
        entries.push((LegendSample::NoLink, "no link".to_string()));
    }
    for z in &map.zones {
        entries.push((LegendSample::Zone, z.label.clone()));
    }
    if let Some((lo, hi)) = altitude_range(map) {
        entries.push((
            LegendSample::Altitude,
            format!("altitude {lo:.0}-{hi:.0} m"),
        ));
    }
    let range = colour_bar_range(map);
    if scale_clips(map, range) {
        let (lo, hi) = range.unwrap_or((0.0, 0.0));
        let how = match (map.value_range, map.scale) {
            (None, ColourScale::Percentile { lower, upper }) => {
                format!("percentiles {lower}-{upper}")
            }
            _ => "the given range".to_string(),
        };
        let span = hi - lo;
        entries.push((
            LegendSample::Clipped,
            format!(
                "colour scale clipped to {how}: {} to {}",
                tick_label(lo, span),
                tick_label(hi, span)
            ),
        ));
    }
    entries
}

/// Flow layout of the legend: for each entry, its top-left pixel relative to the legend band's
/// top-left; and the band's height.
fn legend_flow(
    entries: &[(LegendSample, String)],
    band_w_px: i32,
) -> Result<(Vec<(i32, i32)>, i32), RenderError> {
    let mut pos = Vec::with_capacity(entries.len());
    let (mut x, mut row) = (0i32, 0i32);
    for (_, text) in entries {
        let (tw, _) = text_size(text, LEGEND_FONT_PX)?;
        let w = LEGEND_SWATCH_W_PX + 6 + tw as i32 + 22;
        if x > 0 && x + w > band_w_px {
            x = 0;
            row += 1;
        }
        pos.push((x, row * LEGEND_ROW_H_PX));
        x += w;
    }
    let rows = if entries.is_empty() { 0 } else { row + 1 };
    Ok((pos, rows * LEGEND_ROW_H_PX + 6))
}

/// Where the plotting area, colour bar and legend fall for `map` on a `layout` picture.
///
/// # Errors
/// Invalid map fields ([`RenderError::InvalidInput`]) or a picture too small
/// ([`RenderError::BadSize`]; at least 300 x 250 px, and room for a 40 x 40 px map).
pub fn map_geometry(map: &HexMap, layout: &MapLayout) -> Result<MapGeometry, RenderError> {
    crate::output::ensure_font()?;
    validate(map)?;
    check_size(layout.width_px, layout.height_px, (300, 250))?;
    let (w, h) = (layout.width_px as i32, layout.height_px as i32);
    let legend_w = w - 2 * MARGIN_PX;
    let (_, legend_h) = legend_flow(&legend_entries(map), legend_w)?;
    let avail_w = w - 2 * MARGIN_PX - Y_LABEL_W_PX - BAR_GAP_PX - BAR_W_PX - BAR_LABEL_W_PX;
    let avail_h = h - TITLE_H_PX - X_LABEL_H_PX - legend_h - MARGIN_PX;
    if avail_w < 40 || avail_h < 40 {
        return Err(RenderError::BadSize {
            width_px: layout.width_px,
            height_px: layout.height_px,
            reason: format!("leaves {avail_w} x {avail_h} px for the map, 40 x 40 px needed"),
        });
    }
    let (xr, yr) = extent_m(map);
    let scale = (f64::from(avail_w) / (xr.1 - xr.0)).min(f64::from(avail_h) / (yr.1 - yr.0));
    let pw = (((xr.1 - xr.0) * scale).floor() as i32).clamp(2, avail_w);
    let ph = (((yr.1 - yr.0) * scale).floor() as i32).clamp(2, avail_h);
    let x0 = MARGIN_PX + Y_LABEL_W_PX + (avail_w - pw) / 2;
    let y0 = TITLE_H_PX + (avail_h - ph) / 2;
    let plot_px = PixelRect {
        x0,
        y0,
        x1: x0 + pw,
        y1: y0 + ph,
    };
    let colour_bar_px = colour_bar_range(map).map(|_| PixelRect {
        x0: plot_px.x1 + BAR_GAP_PX,
        y0,
        x1: plot_px.x1 + BAR_GAP_PX + BAR_W_PX,
        y1: y0 + ph,
    });
    let colour_bar_ticks_px = match (colour_bar_px, colour_bar_range(map)) {
        (Some(bar), Some((lo, hi))) => nice_ticks(lo, hi, 6)
            .into_iter()
            .map(|v| {
                let t = (v - lo) / (hi - lo);
                let y = f64::from(bar.y1 - 1) - t * f64::from(bar.y1 - 1 - bar.y0);
                (v, y.round() as i32)
            })
            .collect(),
        _ => Vec::new(),
    };
    let ly0 = plot_px.y1 + X_LABEL_H_PX;
    let legend_px = PixelRect {
        x0: MARGIN_PX,
        y0: ly0,
        x1: MARGIN_PX + legend_w,
        y1: ly0 + legend_h,
    };
    Ok(MapGeometry {
        plot_px,
        colour_bar_px,
        colour_bar_ticks_px,
        legend_px,
        x_range_m: xr,
        y_range_m: yr,
    })
}

/// The plotters coordinate system of the map's plotting area (the same arithmetic the chart uses).
fn cartesian(geo: &MapGeometry) -> Cartesian2d<RangedCoordf64, RangedCoordf64> {
    let p = geo.plot_px;
    // plotters maps [start, end] onto the pixel range (x0 ..= x1 - 1) and, y up, (y1 - 1 ..= y0).
    Cartesian2d::new(
        geo.x_range_m.0..geo.x_range_m.1,
        geo.y_range_m.0..geo.y_range_m.1,
        (p.x0..p.x1 - 1, p.y1 - 1..p.y0),
    )
}

/// A function from metres (x, y) to the pixel (column, row) of the picture `render_map(map, _,
/// layout)` draws, the very arithmetic used to draw it (y grows upwards in metres, downwards in pixels).
///
/// # Errors
/// As [`map_geometry`].
pub fn map_transform(
    map: &HexMap,
    layout: &MapLayout,
) -> Result<impl Fn(f64, f64) -> (i32, i32), RenderError> {
    let coord = cartesian(&map_geometry(map, layout)?);
    Ok(move |x_m: f64, y_m: f64| coord.translate(&(x_m, y_m)))
}

/// Bytes of an SVG map ([`render_map`]) per hexagon: the largest measured, rounded up.
pub const SVG_BYTES_PER_CELL: u64 = 260;

/// Draws `map` as a PNG or SVG picture of `layout`'s size and returns the encoded bytes.
///
/// # Errors
/// Invalid input ([`RenderError::InvalidInput`], naming the field), an unusable size
/// ([`RenderError::BadSize`]), or a failure of the drawing or encoding library.
pub fn render_map(
    map: &HexMap,
    format: Format,
    layout: &MapLayout,
) -> Result<Vec<u8>, RenderError> {
    let geometry = map_geometry(map, layout)?;
    let painter = MapPainter {
        map,
        geometry,
        range: colour_bar_range(map),
    };
    render(&painter, format, layout.width_px, layout.height_px)
}

struct MapPainter<'a> {
    map: &'a HexMap,
    geometry: MapGeometry,
    range: Option<(f64, f64)>,
}

fn rgb((r, g, b): Rgb) -> RGBColor {
    RGBColor(r, g, b)
}

impl Painter for MapPainter<'_> {
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let map = self.map;
        let geo = &self.geometry;
        let (w, _) = root.dim_in_pixel();

        // Title, centred.
        let title_style = black_text(TITLE_FONT_PX, HPos::Center);
        root.draw_text(
            &full_title(map),
            &title_style,
            (w as i32 / 2, TITLE_H_PX / 2),
        )
        .map_err(drawing_err)?;

        // The map chart: its plotting area is exactly geo.plot_px.
        let p = geo.plot_px;
        let area = root.clone().shrink(
            (p.x0 - Y_LABEL_W_PX, p.y0),
            (
                (p.x1 - p.x0 + Y_LABEL_W_PX) as u32,
                (p.y1 - p.y0 + X_LABEL_H_PX) as u32,
            ),
        );
        let mut chart = ChartBuilder::on(&area)
            .set_label_area_size(LabelAreaPosition::Left, Y_LABEL_W_PX as u32)
            .set_label_area_size(LabelAreaPosition::Bottom, X_LABEL_H_PX as u32)
            .build_cartesian_2d(
                geo.x_range_m.0..geo.x_range_m.1,
                geo.y_range_m.0..geo.y_range_m.1,
            )
            .map_err(drawing_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(font(TICK_FONT_PX))
            .axis_desc_style(font(LABEL_FONT_PX))
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|v| tick_label(*v, geo.x_range_m.1 - geo.x_range_m.0))
            .y_label_formatter(&|v| tick_label(*v, geo.y_range_m.1 - geo.y_range_m.0))
            .draw()
            .map_err(drawing_err)?;

        // AUs.
        let a = map.au_radius_m;
        let range = self.range;
        chart
            .draw_series(map.cells.iter().map(|c| {
                Polygon::new(
                    hexagon_vertices_m(c.x_m, c.y_m, a).to_vec(),
                    rgb(cell_colour(c.value, range)).filled(),
                )
            }))
            .map_err(drawing_err)?;

        // No-fly zones: a light veil (the ring closed, so never a six-point polygon) and an outline.
        for z in &map.zones {
            let mut ring = z.polygon_m.clone();
            ring.push(ring[0]);
            chart
                .draw_series(std::iter::once(Polygon::new(
                    ring.clone(),
                    rgb(NO_FLY_RGB).mix(0.25).filled(),
                )))
                .map_err(drawing_err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    ring,
                    rgb(NO_FLY_RGB).stroke_width(3),
                )))
                .map_err(drawing_err)?;
        }

        // Paths: planned first (wide), shortest on top (thin), so both show where they coincide.
        let alt_range = altitude_range(map);
        for path in map.paths.iter().filter(|p| p.kind == PathKind::Planned) {
            draw_path(&mut chart, &path.points_m, &PLANNED_STYLE)?;
            if let (Some((lo, hi)), false) = (alt_range, path.altitudes_m.is_empty()) {
                for (w, z) in path.points_m.windows(2).zip(path.altitudes_m.windows(2)) {
                    let t = (0.5 * (z[0] + z[1]) - lo) / (hi - lo);
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![w[0], w[1]],
                            rgb(altitude_colour(t)).stroke_width(ALTITUDE_CORE_WIDTH_PX),
                        )))
                        .map_err(drawing_err)?;
                }
            }
        }
        for path in map.paths.iter().filter(|p| p.kind == PathKind::Shortest) {
            draw_path(&mut chart, &path.points_m, &SHORTEST_STYLE)?;
        }

        // Markers, in pixel space around the mapped points.
        let coord = cartesian(geo);
        for &s in &map.stations_m {
            let c = coord.translate(&s);
            draw_station(root, c)?;
        }
        if let Some(o) = map.origin_m {
            draw_od(root, coord.translate(&o), ORIGIN_RGB, "O")?;
        }
        if let Some(d) = map.destination_m {
            draw_od(root, coord.translate(&d), DESTINATION_RGB, "D")?;
        }

        // Colour bar.
        if let (Some(bar), Some((lo, hi))) = (geo.colour_bar_px, range) {
            // Ticks of BAR_TICK_PX outward from the bar's right edge, a gap, then the label.
            let tick_style = black_text(TICK_FONT_PX, HPos::Left);
            for &(v, y) in &geo.colour_bar_ticks_px {
                root.draw(&Rectangle::new(
                    [(bar.x1, y), (bar.x1 + BAR_TICK_PX, y + 1)],
                    BLACK.filled(),
                ))
                .map_err(drawing_err)?;
                root.draw_text(
                    &tick_label(v, hi - lo),
                    &tick_style,
                    (bar.x1 + BAR_TICK_PX + BAR_TICK_GAP_PX, y),
                )
                .map_err(drawing_err)?;
            }
            let desc = font(LABEL_FONT_PX)
                .color(&BLACK)
                .transform(FontTransform::Rotate90)
                .pos(Pos::new(HPos::Center, VPos::Center));
            root.draw_text(
                &map.value_label,
                &desc,
                (
                    bar.x1 + BAR_LABEL_W_PX - LABEL_FONT_PX as i32 / 2 - 2,
                    (bar.y0 + bar.y1) / 2,
                ),
            )
            .map_err(drawing_err)?;
            let rows = bar.y1 - bar.y0;
            for k in 0..rows {
                // Row k from the top shows t in [1 - (k+1)/rows, 1 - k/rows]; colour at its middle.
                let t = 1.0 - (f64::from(k) + 0.5) / f64::from(rows);
                root.draw(&Rectangle::new(
                    [(bar.x0, bar.y0 + k), (bar.x1, bar.y0 + k + 1)],
                    rgb(viridis(t)).filled(),
                ))
                .map_err(drawing_err)?;
            }
            root.draw(&Rectangle::new(
                [(bar.x0, bar.y0), (bar.x1, bar.y1)],
                BLACK.stroke_width(1),
            ))
            .map_err(drawing_err)?;
        }

        // Legend.
        let entries = legend_entries(map);
        let lg = geo.legend_px;
        let (pos, _) = legend_flow(&entries, lg.x1 - lg.x0)?;
        let text_style = black_text(LEGEND_FONT_PX, HPos::Left);
        for ((sample, text), (dx, dy)) in entries.iter().zip(pos) {
            let (x, yc) = (lg.x0 + dx, lg.y0 + dy + LEGEND_ROW_H_PX / 2);
            draw_legend_sample(root, sample, x, yc)?;
            root.draw_text(text, &text_style, (x + LEGEND_SWATCH_W_PX + 6, yc))
                .map_err(drawing_err)?;
        }
        Ok(())
    }
}

/// The title line: the title, then `stations: SOURCE` when the source is given.
fn full_title(map: &HexMap) -> String {
    match &map.stations_source {
        Some(src) if map.title.is_empty() => format!("stations: {src}"),
        Some(src) => format!("{} | stations: {src}", map.title),
        None => map.title.clone(),
    }
}

/// Black text of `size_px`, centred vertically and anchored at `h` horizontally.
fn black_text(size_px: u32, h: HPos) -> TextStyle<'static> {
    font(size_px).color(&BLACK).pos(Pos::new(h, VPos::Center))
}

/// How one kind of path is drawn: a dot for a one-point path, otherwise a line, with an optional
/// dashed line over it.
struct PathStyle {
    dot_rgb: Rgb,
    line_rgb: Rgb,
    line_width_px: u32,
    dash_rgb: Option<Rgb>,
}

/// The shortest path: a thin white line under a black dashed one, drawn over the planned path.
const SHORTEST_STYLE: PathStyle = PathStyle {
    dot_rgb: SHORTEST_DASH_RGB,
    line_rgb: SHORTEST_RGB,
    line_width_px: SHORTEST_WIDTH_PX,
    dash_rgb: Some(SHORTEST_DASH_RGB),
};

/// The planned path: a solid magenta line.
const PLANNED_STYLE: PathStyle = PathStyle {
    dot_rgb: PLANNED_RGB,
    line_rgb: PLANNED_RGB,
    line_width_px: PLANNED_WIDTH_PX,
    dash_rgb: None,
};

/// Draws one path in map coordinates (nothing for an empty one).
fn draw_path<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    points_m: &[(f64, f64)],
    style: &PathStyle,
) -> Result<(), RenderError> {
    if points_m.len() == 1 {
        chart
            .draw_series(std::iter::once(Circle::new(
                points_m[0],
                4,
                rgb(style.dot_rgb).filled(),
            )))
            .map_err(drawing_err)?;
    } else if points_m.len() > 1 {
        chart
            .draw_series(LineSeries::new(
                points_m.iter().copied(),
                rgb(style.line_rgb).stroke_width(style.line_width_px),
            ))
            .map_err(drawing_err)?;
        if let Some(dash) = style.dash_rgb {
            chart
                .draw_series(DashedLineSeries::new(
                    points_m.iter().copied(),
                    8,
                    6,
                    rgb(dash).stroke_width(1),
                ))
                .map_err(drawing_err)?;
        }
    }
    Ok(())
}

/// A base station: a white triangle (a three-point polygon) with a black outline.
fn draw_station<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
) -> Result<(), RenderError> {
    let s = STATION_HALF_PX;
    let pts = vec![(x, y - s), (x + s, y + s * 3 / 4), (x - s, y + s * 3 / 4)];
    root.draw(&Polygon::new(pts.clone(), rgb(STATION_RGB).filled()))
        .map_err(drawing_err)?;
    let mut outline = pts.clone();
    outline.push(pts[0]);
    root.draw(&PathElement::new(outline, BLACK.stroke_width(1)))
        .map_err(drawing_err)?;
    Ok(())
}

/// O or D: a filled circle with a black outline and its letter.
fn draw_od<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: (i32, i32),
    fill: Rgb,
    letter: &str,
) -> Result<(), RenderError> {
    root.draw(&Circle::new(c, OD_RADIUS_PX, rgb(fill).filled()))
        .map_err(drawing_err)?;
    root.draw(&Circle::new(c, OD_RADIUS_PX, BLACK.stroke_width(2)))
        .map_err(drawing_err)?;
    let style = black_text(LEGEND_FONT_PX, HPos::Center);
    root.draw_text(letter, &style, c).map_err(drawing_err)?;
    Ok(())
}

/// A legend sample at (x, row centre y). Path samples are rectangles, not polylines, so that the
/// SVG's polylines are the paths themselves.
fn draw_legend_sample<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    sample: &LegendSample,
    x: i32,
    y: i32,
) -> Result<(), RenderError> {
    let w = LEGEND_SWATCH_W_PX;
    match sample {
        LegendSample::Path(PathKind::Planned) => root
            .draw(&Rectangle::new(
                [(x, y - 2), (x + w, y + 2)],
                rgb(PLANNED_RGB).filled(),
            ))
            .map_err(drawing_err),
        LegendSample::Path(PathKind::Shortest) => {
            root.draw(&Rectangle::new(
                [(x, y - 3), (x + w, y + 3)],
                BLACK.stroke_width(1),
            ))
            .map_err(drawing_err)?;
            for k in 0..3 {
                let x0 = x + 2 + k * 10;
                root.draw(&Rectangle::new(
                    [(x0, y - 1), (x0 + 6, y + 1)],
                    rgb(SHORTEST_DASH_RGB).filled(),
                ))
                .map_err(drawing_err)?;
            }
            Ok(())
        }
        LegendSample::Zone => {
            root.draw(&Rectangle::new(
                [(x + 3, y - 7), (x + w - 3, y + 7)],
                rgb(NO_FLY_RGB).mix(0.25).filled(),
            ))
            .map_err(drawing_err)?;
            root.draw(&Rectangle::new(
                [(x + 3, y - 7), (x + w - 3, y + 7)],
                rgb(NO_FLY_RGB).stroke_width(2),
            ))
            .map_err(drawing_err)
        }
        LegendSample::Altitude => {
            for k in 0..w {
                let t = f64::from(k) / f64::from(w - 1);
                root.draw(&Rectangle::new(
                    [(x + k, y - 4), (x + k + 1, y + 4)],
                    rgb(altitude_colour(t)).filled(),
                ))
                .map_err(drawing_err)?;
            }
            Ok(())
        }
        LegendSample::Clipped => {
            // The bar's two ends with arrow heads: values beyond take the end colours.
            for (k, t) in [(0, 0.0), (1, 1.0)] {
                let x0 = x + k * (w / 2);
                root.draw(&Rectangle::new(
                    [(x0 + 2, y - 5), (x0 + w / 2 - 2, y + 5)],
                    rgb(viridis(t)).filled(),
                ))
                .map_err(drawing_err)?;
            }
            Ok(())
        }
        LegendSample::Station => draw_station(root, (x + w / 2, y)),
        LegendSample::Origin => draw_od(root, (x + w / 2, y), ORIGIN_RGB, "O"),
        LegendSample::Destination => draw_od(root, (x + w / 2, y), DESTINATION_RGB, "D"),
        LegendSample::NoLink => {
            root.draw(&Rectangle::new(
                [(x + 5, y - 8), (x + w - 5, y + 8)],
                rgb(NO_LINK_RGB).filled(),
            ))
            .map_err(drawing_err)?;
            root.draw(&Rectangle::new(
                [(x + 5, y - 8), (x + w - 5, y + 8)],
                BLACK.stroke_width(1),
            ))
            .map_err(drawing_err)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny_map() -> HexMap {
        HexMap {
            title: "t".into(),
            width_m: 100.0,
            height_m: 80.0,
            au_radius_m: 10.0,
            cells: vec![
                HexCell {
                    x_m: 10.0,
                    y_m: 10.0,
                    value: Some(-3.0),
                },
                HexCell {
                    x_m: 40.0,
                    y_m: 30.0,
                    value: Some(12.0),
                },
                HexCell {
                    x_m: 70.0,
                    y_m: 50.0,
                    value: None,
                },
            ],
            value_label: "SINR (dB)".into(),
            value_range: None,
            stations_m: vec![(50.0, 40.0)],
            origin_m: Some((10.0, 10.0)),
            destination_m: Some((70.0, 50.0)),
            altitude_range_m: None,
            paths: vec![],
            ..Default::default()
        }
    }

    #[test]
    fn hexagon_vertices_are_at_circumradius() {
        let v = hexagon_vertices_m(3.0, 4.0, 2.0);
        for (x, y) in v {
            let r = ((x - 3.0).powi(2) + (y - 4.0).powi(2)).sqrt();
            assert!((r - 2.0).abs() < 1e-12, "r = {r}");
        }
        assert_eq!(v[0], (5.0, 4.0));
        assert!((v[1].1 - (4.0 + 3f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn range_from_cells_and_degenerate() {
        let mut m = tiny_map();
        assert_eq!(colour_bar_range(&m), Some((-3.0, 12.0)));
        m.value_range = Some((-10.0, 30.0));
        assert_eq!(colour_bar_range(&m), Some((-10.0, 30.0)));
        m.value_range = None;
        for c in &mut m.cells {
            c.value = c.value.map(|_| 7.0);
        }
        assert_eq!(colour_bar_range(&m), Some((6.5, 7.5)));
        assert_eq!(cell_colour(Some(7.0), colour_bar_range(&m)), viridis(0.5));
        for c in &mut m.cells {
            c.value = None;
        }
        assert_eq!(colour_bar_range(&m), None);
        assert_eq!(cell_colour(None, Some((0.0, 1.0))), NO_LINK_RGB);
    }

    #[test]
    fn transform_matches_the_chart_plotters_builds() {
        // The plotting area plotters builds from our label areas must be geo.plot_px, and its
        // coordinate mapping must equal map_transform's.
        crate::output::ensure_font().unwrap();
        let m = tiny_map();
        let layout = MapLayout::default();
        let geo = map_geometry(&m, &layout).unwrap();
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, (layout.width_px, layout.height_px))
            .into_drawing_area();
        let p = geo.plot_px;
        let area = root.clone().shrink(
            (p.x0 - Y_LABEL_W_PX, p.y0),
            (
                (p.x1 - p.x0 + Y_LABEL_W_PX) as u32,
                (p.y1 - p.y0 + X_LABEL_H_PX) as u32,
            ),
        );
        let chart = ChartBuilder::on(&area)
            .set_label_area_size(LabelAreaPosition::Left, Y_LABEL_W_PX as u32)
            .set_label_area_size(LabelAreaPosition::Bottom, X_LABEL_H_PX as u32)
            .build_cartesian_2d(
                geo.x_range_m.0..geo.x_range_m.1,
                geo.y_range_m.0..geo.y_range_m.1,
            )
            .unwrap();
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        assert_eq!(
            (xs.start, xs.end, ys.start, ys.end),
            (p.x0, p.x1, p.y0, p.y1)
        );
        let f = map_transform(&m, &layout).unwrap();
        for &(x, y) in &[(0.0, 0.0), (100.0, 80.0), (37.5, 12.25), (10.0, 10.0)] {
            assert_eq!(f(x, y), chart.backend_coord(&(x, y)));
        }
        // Equal scale: 100 m across and 80 m up span pixel distances in the ratio 100 : 80 (±1 px).
        let (x0, y0) = f(0.0, 0.0);
        let (x1, y1) = f(80.0, 80.0);
        assert!(
            ((x1 - x0) - (y0 - y1)).abs() <= 1,
            "{:?} {:?}",
            (x0, y0),
            (x1, y1)
        );
    }

    #[test]
    fn invalid_input_names_the_field() {
        let mut m = tiny_map();
        m.cells[1].value = Some(f64::NAN);
        let e = render_map(&m, Format::Svg, &MapLayout::default()).unwrap_err();
        assert!(e.to_string().contains("cells[1].value"), "{e}");
        let mut m = tiny_map();
        m.au_radius_m = 0.0;
        let e = render_map(&m, Format::Png, &MapLayout::default()).unwrap_err();
        assert!(e.to_string().contains("au_radius_m"), "{e}");
        let mut m = tiny_map();
        m.value_range = Some((5.0, 1.0));
        assert!(render_map(&m, Format::Png, &MapLayout::default())
            .unwrap_err()
            .to_string()
            .contains("value_range"));
        let e = render_map(
            &tiny_map(),
            Format::Png,
            &MapLayout {
                width_px: 10,
                height_px: 10,
            },
        )
        .unwrap_err();
        assert!(matches!(e, RenderError::BadSize { .. }), "{e}");
    }
}
