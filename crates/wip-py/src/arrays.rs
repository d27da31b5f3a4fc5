//! Between Rust's rows and NumPy's arrays.
//!
//! Results move into NumPy: a `Vec<[f64; N]>` is flattened in place
//! ([`Vec::into_flattened`]) and handed to the array as its buffer, so a
//! plan's states are not copied on the way out. They are made read-only:
//! the document they came from (saved, tracked, reported) is rebuilt from
//! them, so what a user reads is what those calls use. Arguments are read
//! through `numpy.asarray` (lists, other dtypes and non-contiguous arrays
//! are converted; a C-contiguous float64 array is read in place).

use numpy::ndarray::{Array1, Array2};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayMethods,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Rows of N numbers as a read-only (rows, N) array owning their buffer.
pub fn rows_array<const N: usize>(py: Python<'_>, rows: Vec<[f64; N]>) -> Py<PyArray2<f64>> {
    let n = rows.len();
    let flat = rows.into_flattened();
    let array = match Array2::from_shape_vec((n, N), flat) {
        Ok(a) => a.into_pyarray(py),
        // Unreachable: n rows of N numbers are n × N numbers.
        Err(_) => PyArray2::zeros(py, [n, N], false),
    };
    read_only(array)
}

/// Numbers as a read-only 1-D array owning their buffer.
pub fn vector_array(py: Python<'_>, v: Vec<f64>) -> Py<PyArray1<f64>> {
    read_only(Array1::from_vec(v).into_pyarray(py))
}

fn read_only<D: numpy::ndarray::Dimension>(
    array: Bound<'_, numpy::PyArray<f64, D>>,
) -> Py<numpy::PyArray<f64, D>> {
    // A fresh array has no other borrow: taking it for writing cannot fail.
    if let Ok(rw) = array.try_readwrite() {
        rw.make_nonwriteable();
    }
    array.unbind()
}

/// The rows of an (n, N) array this module made (C-contiguous), copied.
pub fn rows_of<const N: usize>(array: &Bound<'_, PyArray2<f64>>) -> PyResult<Vec<[f64; N]>> {
    let ro = array.readonly();
    let slice = ro
        .as_slice()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(slice
        .chunks_exact(N)
        .map(|c| std::array::from_fn(|i| c[i]))
        .collect())
}

/// The numbers of a 1-D array, copied.
pub fn vector_of(array: &Bound<'_, PyArray1<f64>>) -> PyResult<Vec<f64>> {
    Ok(array.readonly().as_array().to_vec())
}

/// One vector of exactly N numbers from any array-like (`what` names it in errors).
pub fn fixed<const N: usize>(
    x: PyArrayLike1<'_, f64, AllowTypeChange>,
    what: &str,
) -> PyResult<[f64; N]> {
    let v = x.as_array();
    if v.len() != N {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {N} numbers, got an array of shape {:?}",
            x.shape()
        )));
    }
    Ok(std::array::from_fn(|i| v[i]))
}

/// Rows of exactly N numbers from any (n, N) array-like; `rows`, when
/// given, is the number of rows required.
pub fn table<const N: usize>(
    x: PyArrayLike2<'_, f64, AllowTypeChange>,
    what: &str,
    rows: Option<usize>,
) -> PyResult<Vec<[f64; N]>> {
    let a = x.as_array();
    let (n, m) = a.dim();
    if m != N || rows.is_some_and(|r| r != n) {
        let want = rows.map_or("n".to_string(), |r| r.to_string());
        return Err(PyValueError::new_err(format!(
            "{what}: expected an array of shape ({want}, {N}), got ({n}, {m})"
        )));
    }
    Ok(a.rows()
        .into_iter()
        .map(|r| std::array::from_fn(|i| r[i]))
        .collect())
}
