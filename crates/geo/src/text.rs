//! Text helpers shared by the readers.

/// The UTF-8 byte-order mark, which some spreadsheet programs write at the start of a CSV.
pub(crate) const UTF8_BOM: char = '\u{FEFF}';

/// `text` without a leading UTF-8 byte-order mark.
pub(crate) fn strip_bom(text: &str) -> &str {
    text.strip_prefix(UTF8_BOM).unwrap_or(text)
}
