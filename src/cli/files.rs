//! File helpers of the binary: whole-or-nothing writes, input errors that exit with code 2.

use std::fmt;
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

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

/// Reads a text file; a missing or unreadable input file is bad input.
pub fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read {}: {e}", path.display())))
}

/// The folder `path` will be written in, which must exist, while `path` must not be a folder (bad
/// input otherwise).
fn existing_folder(path: &Path) -> Result<&Path> {
    if path.is_dir() {
        return Err(bad(format!(
            "cannot write {}: it is a folder",
            path.display()
        )));
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(bad(format!(
            "cannot write {}: folder {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    Ok(dir)
}

/// Writes `bytes` to `path` whole or not at all: a temporary file in the same folder, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = existing_folder(path)?;
    let mut builder = tempfile::Builder::new();
    builder.prefix(".trackplan-").suffix(".tmp");
    // Temporary files are private (0600) by default; an output file gets the mode of an ordinary new
    // file (0666 less the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
    tmp.write_all(bytes)
        .and_then(|_| tmp.as_file().sync_all())
        .with_context(|| format!("cannot write {}", path.display()))?;
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// The lower-case extension of a path, if any.
pub fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Output files of one command, collected as bytes and written only once all of them are ready, so
/// that a command refused half-way leaves no file behind.
#[derive(Default)]
pub struct Outputs {
    files: Vec<(std::path::PathBuf, Vec<u8>)>,
}

impl Outputs {
    /// Queues `bytes` for `path`.
    pub fn add(&mut self, path: &Path, bytes: Vec<u8>) {
        self.files.push((path.to_path_buf(), bytes));
    }

    /// Checks that every folder exists, then writes every file (each whole or not at all).
    pub fn write(self) -> Result<()> {
        for (path, _) in &self.files {
            existing_folder(path)?;
        }
        for (path, bytes) in &self.files {
            write_atomic(path, bytes)?;
        }
        Ok(())
    }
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
