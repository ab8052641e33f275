//! Arguments in, arrays out. An argument that already is a C-contiguous float64 NumPy array is
//! read in place; anything else `numpy.asarray` reads as real numbers (lists, integer or
//! float32 arrays, non-contiguous views) is converted once (copied) to one. Shapes and finite
//! values are checked here, with messages that name the argument.

use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `obj` as a readonly C-contiguous float64 array (see the module docs).
pub(crate) fn float_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>()
        && a.is_c_contiguous()
    {
        return a
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("{name}: {e}")));
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let type_name = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    let arr = np.call_method1("asarray", (obj,)).map_err(|_| {
        PyTypeError::new_err(format!(
            "{name}: expected an array of real numbers, got {type_name}"
        ))
    })?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected real numbers, got {type_name} of dtype {}",
            dtype.str()?
        )));
    }
    // `asarray(order="C")`, not `ascontiguousarray`, which makes a 0-d array 1-d.
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    kwargs.set_item("order", "C")?;
    let arr = np.call_method("asarray", (arr,), Some(&kwargs))?;
    let arr = arr
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| PyTypeError::new_err(format!("{name}: not convertible to float64")))?;
    arr.try_readonly()
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

/// A batch of `width`-vectors: `(width,)` is one (`None`), `(N, width)` is `Some(N)`.
pub(crate) fn batch_of_vectors(
    a: &PyReadonlyArrayDyn<'_, f64>,
    width: usize,
    name: &str,
    what: &str,
) -> PyResult<Option<usize>> {
    match a.shape() {
        [w] if *w == width => Ok(None),
        [n, w] if *w == width => Ok(Some(*n)),
        shape => Err(PyValueError::new_err(format!(
            "{name}: expected shape ({width},) or (N, {width}) ({what}), got {}",
            shape_text(shape)
        ))),
    }
}

/// A batch of 4×4 matrices: `(4, 4)` is one (`None`), `(N, 4, 4)` is `Some(N)`.
pub(crate) fn batch_of_poses(
    a: &PyReadonlyArrayDyn<'_, f64>,
    name: &str,
) -> PyResult<Option<usize>> {
    match a.shape() {
        [4, 4] => Ok(None),
        [n, 4, 4] => Ok(Some(*n)),
        shape => Err(PyValueError::new_err(format!(
            "{name}: expected shape (4, 4) or (N, 4, 4) (homogeneous transforms, m), got {}",
            shape_text(shape)
        ))),
    }
}

/// `(3,)`, `(2, 6)`, `()` for a 0-d array.
pub(crate) fn shape_text(shape: &[usize]) -> String {
    match shape {
        [] => "a 0-d array ()".into(),
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Every entry finite, else a `ValueError` naming the first bad one (`q[2, 3]`).
pub(crate) fn check_finite(data: &[f64], width: usize, batched: bool, name: &str) -> PyResult<()> {
    if let Some(k) = data.iter().position(|x| !x.is_finite()) {
        let at = if batched {
            format!("[{}, {}]", k / width, k % width)
        } else {
            format!("[{k}]")
        };
        return Err(PyValueError::new_err(format!(
            "{name}{at} is not finite: {}",
            data[k]
        )));
    }
    Ok(())
}

/// `data` (row-major) as a NumPy array of `shape`, without copying it.
pub(crate) fn to_array<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    numpy::PyArray1::from_vec(py, data)
        .reshape(shape)
        .map(|a| a.to_dyn().clone())
}

/// The caller's `out=` array: float64, C-contiguous, writeable, of exactly `shape`.
pub(crate) fn out_array<'py>(
    out: &Bound<'py, PyAny>,
    shape: &[usize],
) -> PyResult<(
    Bound<'py, PyArrayDyn<f64>>,
    numpy::PyReadwriteArrayDyn<'py, f64>,
)> {
    let a = out.cast::<PyArrayDyn<f64>>().map_err(|_| {
        PyTypeError::new_err("out: expected a float64 numpy.ndarray (np.empty(shape))")
    })?;
    if a.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "out: expected shape {}, got {}",
            shape_text(shape),
            shape_text(a.shape())
        )));
    }
    if !a.is_c_contiguous() {
        return Err(PyValueError::new_err("out: must be C-contiguous"));
    }
    let rw = a
        .try_readwrite()
        .map_err(|e| PyValueError::new_err(format!("out: {e}")))?;
    Ok((a.clone(), rw))
}
