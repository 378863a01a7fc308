//! Library errors as Python exceptions: refused input is a `ValueError` carrying the library's
//! message (which names the field); file errors are the matching `OSError` subclass.

use std::fmt::Display;
use std::path::Path;

use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

/// A `ValueError` with the library's message.
pub fn value_error(e: impl Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An `OSError` (of the subclass that matches the error kind) that names the file.
pub fn io_error(path: &Path, e: std::io::Error) -> PyErr {
    std::io::Error::new(e.kind(), format!("{}: {e}", path.display())).into()
}

/// A non-negative integer argument as `u64`, or a `ValueError` naming the argument.
pub fn non_negative(field: &str, value: i64) -> Result<u64, PyErr> {
    u64::try_from(value)
        .map_err(|_| PyValueError::new_err(format!("{field}: must be >= 0, got {value}")))
}
