//! Columns as numpy arrays, and the pure-Python `trackplan.Table` that holds them.
//!
//! Conventions (the stubs and the README say the same): integer columns are `int64` (`uint64` for
//! seeds), where a missing integer (no MCS, no path) is `-1`; float columns are `float64`, where a
//! missing value is NaN; text columns are numpy unicode arrays.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList};

/// A float column; `None` becomes NaN.
pub fn f64_opt<'py>(
    py: Python<'py>,
    values: impl IntoIterator<Item = Option<f64>>,
) -> Bound<'py, PyArray1<f64>> {
    f64s(py, values.into_iter().map(|v| v.unwrap_or(f64::NAN)))
}

/// A float column.
pub fn f64s<'py>(
    py: Python<'py>,
    values: impl IntoIterator<Item = f64>,
) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, values.into_iter().collect())
}

/// An integer column; `None` becomes -1.
pub fn i64_opt<'py>(
    py: Python<'py>,
    values: impl IntoIterator<Item = Option<usize>>,
) -> Bound<'py, PyArray1<i64>> {
    i64s(py, values.into_iter().map(|v| v.map_or(-1, |v| v as i64)))
}

/// An integer column.
pub fn i64s<'py>(
    py: Python<'py>,
    values: impl IntoIterator<Item = i64>,
) -> Bound<'py, PyArray1<i64>> {
    PyArray1::from_vec(py, values.into_iter().collect())
}

/// An unsigned integer column (seeds).
pub fn u64s<'py>(
    py: Python<'py>,
    values: impl IntoIterator<Item = u64>,
) -> Bound<'py, PyArray1<u64>> {
    PyArray1::from_vec(py, values.into_iter().collect())
}

/// A text column: a numpy unicode array (`numpy.asarray(list, dtype=str)`).
pub fn strs<'py>(py: Python<'py>, values: Vec<&str>) -> PyResult<Bound<'py, PyAny>> {
    static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    let asarray = ASARRAY.get_or_try_init(py, || -> PyResult<Py<PyAny>> {
        Ok(py.import("numpy")?.getattr("asarray")?.unbind())
    })?;
    let list = PyList::new(py, values)?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "str")?;
    asarray.bind(py).call((list,), Some(&kwargs))
}

/// Columns, in order, as a `trackplan.Table` (a `dict` of column name to array).
pub struct Columns<'py> {
    dict: Bound<'py, PyDict>,
}

impl<'py> Columns<'py> {
    /// No column yet.
    pub fn new(py: Python<'py>) -> Columns<'py> {
        Columns {
            dict: PyDict::new(py),
        }
    }

    /// Adds a column.
    pub fn add(&mut self, name: &str, column: impl IntoPyObject<'py>) -> PyResult<()> {
        self.dict.set_item(name, column)
    }

    /// The columns as a `trackplan.Table`.
    pub fn into_table(self) -> PyResult<Bound<'py, PyAny>> {
        static TABLE: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
        let py = self.dict.py();
        let table = TABLE.get_or_try_init(py, || -> PyResult<Py<PyAny>> {
            Ok(py.import("trackplan._table")?.getattr("Table")?.unbind())
        })?;
        table.bind(py).call1((self.dict,))
    }
}

/// Makes an array read-only, so that a cached column cannot be changed behind its owner's back.
pub fn frozen<T: numpy::Element>(array: Bound<'_, PyArray1<T>>) -> Bound<'_, PyArray1<T>> {
    drop(array.readwrite().make_nonwriteable());
    array
}
