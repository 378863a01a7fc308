//! Picture formats and rendering at the default size. The maps' contents come from
//! `trackplan::maps`.

use std::path::Path;

use anyhow::Result;
use trackplan::render::{render_map, Format, HexMap, MapLayout};

use super::files::bad;

pub const PNG: Format = Format::Png;
pub const SVG: Format = Format::Svg;

/// The picture format named by a path's extension.
pub fn format_of(path: &Path) -> Result<Format> {
    Format::from_path(path).map_err(bad)
}

/// Renders a map at the default size.
pub fn render(map: &HexMap, format: Format) -> Result<Vec<u8>> {
    Ok(render_map(map, format, &MapLayout::default())?)
}
