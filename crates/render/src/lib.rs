//! trackplan-render: the pictures of trackplan, drawn in memory as PNG or SVG bytes.
//!
//! * [`render_map`]: a hexagonal coverage map (the SINR map of the paper, or the loss map P_i) with
//!   every Area Unit drawn as its flat-topped hexagon, coloured with the [`viridis`] perceptual colour
//!   map and a labelled colour bar; AUs without a link in light grey; base stations, the origin O and
//!   destination D, and the shortest and planned paths (Fig. 3 and 4 of the paper), with a legend.
//! * [`render_chart`]: line charts with markers and interval error bars (Fig. 5 and 6 of the paper:
//!   path length and feasible share against the number of base stations, one curve per delta).
//!
//! * [`render_profile`]: a profile along a flight path, stacked panels (altitude, SINR or loss,
//!   energy left) against the distance flown.
//!
//! The library prints nothing and touches no files: it returns the encoded bytes and the caller writes
//! them. Text is set in DejaVu Sans, embedded in the library (`assets/DejaVuSans.ttf`, licence in
//! `assets/DejaVu-LICENSE.txt`) and registered with plotters' `ab_glyph` font table, so no system font
//! is looked up and the same input gives the same picture on every machine. Output is deterministic:
//! the same input gives the same bytes, in PNG (RGB, 8 bits, encoded with the `png` crate) and in SVG
//! (text kept as `<text>` elements with `font-family="DejaVu Sans"`).
//!
//! How to find things in the SVG output (a stable contract, used by the tests):
//! * each AU is exactly one `<polygon>` with six points; no other element of a map is a six-point
//!   polygon (station markers are three-point polygons; the colour bar and legend swatches are `<rect>`);
//! * each non-empty path of kind [`PathKind::Planned`] is one `<polyline>` with
//!   `stroke="#FF00FF"` ([`PLANNED_RGB`]); each non-empty [`PathKind::Shortest`] path is one
//!   `<polyline>` with `stroke="#FFFFFF"` ([`SHORTEST_RGB`], a white line under black dashes).
//!
//! Rendering is built on `plotters` 0.3 (bitmap and SVG backends) with its coordinate arithmetic, so
//! [`map_transform`] maps metres to the very pixels the map is drawn on.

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

mod chart;
mod colour;
mod map;
mod output;
mod profile;

use std::path::Path;

pub use chart::{render_chart, LineChart, Series, SERIES_PALETTE};
pub use colour::{viridis, Rgb};
pub use map::{
    altitude_colour, colour_bar_range, map_geometry, map_transform, percentile, render_map,
    ColourScale, HexCell, HexMap, MapGeometry, MapLayout, PathKind, PathLayer, PixelRect,
    ZoneLayer, BAR_TICK_GAP_PX, BAR_TICK_PX, DESTINATION_RGB, NO_FLY_RGB, NO_LINK_RGB, ORIGIN_RGB,
    PLANNED_RGB, SHORTEST_DASH_RGB, SHORTEST_RGB, STATION_RGB, SVG_BYTES_PER_CELL,
};
pub use profile::{render_profile, Profile, ProfileGround, ProfilePanel, GROUND_FILL, GROUND_LINE};

/// The largest picture side accepted, in pixels (guards against huge allocations).
pub const MAX_SIDE_PX: u32 = 16_384;

/// The output format of a picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Portable Network Graphics: 8-bit RGB raster.
    Png,
    /// Scalable Vector Graphics: vector shapes, text as `<text>`.
    Svg,
}

impl Format {
    /// The format named by a file's extension: `.png` or `.svg` (case-insensitive).
    ///
    /// # Errors
    /// [`RenderError::UnknownFormat`] naming the extension (empty if the path has none).
    pub fn from_path(path: &Path) -> Result<Format, RenderError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_default();
        match ext.to_ascii_lowercase().as_str() {
            "png" => Ok(Format::Png),
            "svg" => Ok(Format::Svg),
            _ => Err(RenderError::UnknownFormat {
                path: path.display().to_string(),
                extension: ext,
            }),
        }
    }
}

/// What can go wrong while drawing a picture.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The file extension names no supported format.
    #[error("cannot tell the picture format of {path:?}: extension {extension:?} is neither .png nor .svg")]
    UnknownFormat {
        /// The path as given.
        path: String,
        /// The extension found (empty if none).
        extension: String,
    },
    /// An input field holds a value that cannot be drawn (NaN, a non-positive size, ...).
    #[error("invalid {field}: {reason}")]
    InvalidInput {
        /// The field, e.g. `cells[12].value` or `width_m`.
        field: String,
        /// What is wrong with it, with the value.
        reason: String,
    },
    /// The picture is too small (or too large) for its content.
    #[error("picture size {width_px} x {height_px} px is unusable: {reason}")]
    BadSize {
        /// Requested width in pixels.
        width_px: u32,
        /// Requested height in pixels.
        height_px: u32,
        /// Why.
        reason: String,
    },
    /// The embedded font could not be registered.
    #[error("cannot register the embedded font: {0}")]
    Font(String),
    /// The drawing library failed.
    #[error("drawing failed: {0}")]
    Drawing(String),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Png(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_from_extension() {
        assert_eq!(
            Format::from_path(Path::new("a/b.png")).unwrap(),
            Format::Png
        );
        assert_eq!(
            Format::from_path(Path::new("MAP.SVG")).unwrap(),
            Format::Svg
        );
        let err = Format::from_path(Path::new("map.jpeg")).unwrap_err();
        assert!(err.to_string().contains("\"jpeg\""), "{err}");
        let err = Format::from_path(Path::new("map")).unwrap_err();
        assert!(
            matches!(err, RenderError::UnknownFormat { ref extension, .. } if extension.is_empty())
        );
    }
}
