//! File helpers of the binary: bounded text inputs, input errors that exit with code 2, output
//! folders. Output files are written by [`super::output`].

use std::fmt;
use std::path::Path;

use anyhow::Result;

/// An error caused by the user's input (a file, a flag, a value): the binary exits with code 2.
#[derive(Debug)]
pub struct BadInput(pub String);

impl fmt::Display for BadInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// Wraps any displayable error as bad input.
pub fn bad(e: impl fmt::Display) -> anyhow::Error {
    anyhow::Error::new(BadInput(e.to_string()))
}

/// Largest text input read (scenario, instance, station file), bytes (1 GiB). A larger file is
/// refused while it is read, before it fills the memory.
pub const MAX_TEXT_INPUT_BYTES: u64 = 1 << 30;

/// Reads a text file: UTF-8, without NUL bytes (a binary file or a device such as `/dev/zero` is
/// refused at its first NUL), at most [`MAX_TEXT_INPUT_BYTES`], a leading byte-order mark dropped.
/// A missing, unreadable, binary or oversized input is bad input; any other I/O failure (a read
/// error of the device) is an I/O failure naming the file.
pub fn read_text(path: &Path) -> Result<String> {
    read_text_limited(path, MAX_TEXT_INPUT_BYTES)
}

/// [`read_text`] with another size limit.
pub fn read_text_limited(path: &Path, limit: u64) -> Result<String> {
    use std::io::{ErrorKind, Read};
    let shown = path.display();
    // A file that is missing or may not be read is an I/O failure (exit 1, as the README's table
    // says); a folder given as a file is bad input.
    let open_error = |e: std::io::Error| match e.kind() {
        ErrorKind::IsADirectory => bad(format!("cannot read {shown}: {e}")),
        _ => anyhow::Error::new(e).context(format!("cannot read {shown}")),
    };
    if path.is_dir() {
        return Err(bad(format!("cannot read {shown}: it is a folder")));
    }
    let mut file = std::fs::File::open(path).map_err(open_error)?;
    let mut bytes = Vec::new();
    let mut chunk = vec![0u8; 1 << 20];
    loop {
        let n = match file.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(e) => return Err(open_error(e)),
        };
        if let Some(k) = chunk[..n].iter().position(|&b| b == 0) {
            return Err(bad(format!(
                "{shown}: not a text file (a NUL byte at byte {})",
                bytes.len() + k
            )));
        }
        if bytes.len() as u64 + n as u64 > limit {
            return Err(bad(format!(
                "{shown}: larger than {} MiB, the most a text input may be",
                limit >> 20
            )));
        }
        bytes.extend_from_slice(&chunk[..n]);
    }
    let mut text = String::from_utf8(bytes).map_err(|e| {
        bad(format!(
            "{shown}: not UTF-8 text (invalid byte at byte {})",
            e.utf8_error().valid_up_to()
        ))
    })?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

/// Largest binary input read (an elevation model), bytes (4 GiB).
pub const MAX_BINARY_INPUT_BYTES: u64 = 1 << 32;

/// Reads a binary file (an elevation model) of at most [`MAX_BINARY_INPUT_BYTES`]; a missing,
/// unreadable or oversized file is bad input naming it.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    use std::io::Read;
    let shown = path.display();
    if path.is_dir() {
        return Err(bad(format!("cannot read {shown}: it is a folder")));
    }
    let file = std::fs::File::open(path).map_err(|e| bad(format!("cannot read {shown}: {e}")))?;
    let mut bytes = Vec::new();
    file.take(MAX_BINARY_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| bad(format!("cannot read {shown}: {e}")))?;
    if bytes.len() as u64 > MAX_BINARY_INPUT_BYTES {
        return Err(bad(format!(
            "{shown}: larger than {} GiB, the most an elevation model may be",
            MAX_BINARY_INPUT_BYTES >> 30
        )));
    }
    Ok(bytes)
}

/// The lower-case extension of a path, if any.
pub fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Creates the output folder of a command that writes several files; an existing file there is bad
/// input.
pub fn create_folder(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(bad(format!(
            "--out {}: it is a file, not a folder",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_inputs_are_bounded_utf8_without_nul_and_lose_their_bom() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.txt");
        std::fs::write(&p, "\u{feff}abc").unwrap();
        assert_eq!(read_text(&p).unwrap(), "abc");
        std::fs::write(&p, "0123456789ab").unwrap();
        let e = read_text_limited(&p, 10).unwrap_err();
        assert!(e.chain().any(|c| c.is::<BadInput>()) && e.to_string().contains("larger"));
        assert_eq!(read_text_limited(&p, 12).unwrap(), "0123456789ab");
        std::fs::write(&p, b"ab\0c").unwrap();
        assert!(read_text(&p)
            .unwrap_err()
            .to_string()
            .contains("NUL byte at byte 2"));
        std::fs::write(&p, b"ab\xffc").unwrap();
        assert!(read_text(&p).unwrap_err().to_string().contains("UTF-8"));
    }
}
