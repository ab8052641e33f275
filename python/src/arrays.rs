//! Arguments in, arrays out. An argument that already is a C-contiguous float64 NumPy array is
//! read in place; anything else `numpy.asarray` reads as real numbers (lists, integer or
//! float32 arrays, non-contiguous views) is converted once (copied) to one. Shapes and finite
//! values are checked here, with messages that name the argument.

use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Arguments up to this many values (one configuration, one pose) are copied while the GIL is
/// held; longer ones (batches, read with the GIL released) are borrowed through rust-numpy's
/// borrow checking, which refuses, say, an `out=` array that is also the input.
const COPY_UP_TO: usize = 64;

/// A checked float64 argument, C-contiguous (see [`COPY_UP_TO`]).
pub(crate) enum Floats<'py> {
    Copied(Vec<f64>, Vec<usize>),
    Borrowed(PyReadonlyArrayDyn<'py, f64>),
}

impl Floats<'_> {
    pub(crate) fn as_slice(&self) -> &[f64] {
        match self {
            Floats::Copied(v, _) => v,
            // A C-contiguous array (checked by `float_array`) is a slice.
            Floats::Borrowed(a) => a.as_slice().unwrap_or(&[]),
        }
    }

    pub(crate) fn shape(&self) -> &[usize] {
        match self {
            Floats::Copied(_, s) => s,
            Floats::Borrowed(a) => a.shape(),
        }
    }
}

/// `obj` as a C-contiguous float64 argument (see the module docs).
pub(crate) fn float_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Floats<'py>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>()
        && a.is_c_contiguous()
    {
        return floats(a, name);
    }
    float_array_converted(obj, name)
}

fn floats<'py>(a: &Bound<'py, PyArrayDyn<f64>>, name: &str) -> PyResult<Floats<'py>> {
    if a.len() <= COPY_UP_TO {
        // SAFETY: a C-contiguous float64 array, copied at once while this thread holds the
        // GIL and runs no Python code (NumPy's own functions read their arguments so).
        let v = unsafe { a.as_slice() }
            .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?
            .to_vec();
        return Ok(Floats::Copied(v, a.shape().to_vec()));
    }
    a.try_readonly()
        .map(Floats::Borrowed)
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

fn float_array_converted<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Floats<'py>> {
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
    floats(&arr, name)
}

/// A batch of `width`-vectors: `(width,)` is one (`None`), `(N, width)` is `Some(N)`.
pub(crate) fn batch_of_vectors(
    a: &Floats<'_>,
    width: usize,
    name: &str,
    what: impl FnOnce() -> String,
) -> PyResult<Option<usize>> {
    match a.shape() {
        [w] if *w == width => Ok(None),
        [n, w] if *w == width => Ok(Some(*n)),
        shape => Err(PyValueError::new_err(format!(
            "{name}: expected shape ({width},) or (N, {width}) ({}), got {}",
            what(),
            shape_text(shape)
        ))),
    }
}

/// A batch of 4×4 matrices: `(4, 4)` is one (`None`), `(N, 4, 4)` is `Some(N)`.
pub(crate) fn batch_of_poses(a: &Floats<'_>, name: &str) -> PyResult<Option<usize>> {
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
    // One NumPy array over the vector itself: no copy, no reshaped view.
    let a = numpy::ndarray::ArrayD::from_shape_vec(shape, data)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("internal: {e}")))?;
    Ok(PyArrayDyn::from_owned_array(py, a))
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
