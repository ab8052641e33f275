//! Arguments in, arrays out. An argument that already is a C-contiguous float64 NumPy array is
//! read in place; anything else `numpy.asarray` reads as real numbers (lists, integer or
//! float32 arrays, non-contiguous views) is converted once (copied) to one. Shapes and finite
//! values are checked here, with messages that name the argument.

use numpy::{
    PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// Arguments up to this many values (one configuration, one pose) are copied while the GIL is
/// held; longer ones (batches, read with the GIL released) are borrowed through rust-numpy's
/// borrow checking, which refuses, say, an `out=` array that is also the input.
const COPY_UP_TO: usize = 64;

/// Most values and dimensions of an argument copied inline (one pose, a pose batch's
/// `(N, 4, 4)`, up to 16 joints); a small argument beyond these is copied into a vector.
/// Inline storage is moved as the argument moves, so it stays small.
const INLINE_VALUES: usize = 16;
const INLINE_DIMS: usize = 3;

/// A checked float64 argument, C-contiguous (see [`COPY_UP_TO`]).
#[allow(
    clippy::large_enum_variant,
    reason = "inline storage is the point: a single call allocates nothing"
)]
pub(crate) enum Floats<'py> {
    /// Up to [`INLINE_VALUES`] values and [`INLINE_DIMS`] dimensions, held inline: a single
    /// call allocates nothing for its arguments.
    Inline {
        data: [f64; INLINE_VALUES],
        len: usize,
        shape: [usize; INLINE_DIMS],
        ndim: usize,
    },
    /// Any other small argument (more dimensions), copied.
    Copied(Vec<f64>, Vec<usize>),
    Borrowed(PyReadonlyArrayDyn<'py, f64>),
}

impl Floats<'_> {
    pub(crate) fn as_slice(&self) -> &[f64] {
        match self {
            Floats::Inline { data, len, .. } => &data[..*len],
            Floats::Copied(v, _) => v,
            // A C-contiguous array (checked by `float_array`) is a slice.
            Floats::Borrowed(a) => a.as_slice().unwrap_or(&[]),
        }
    }

    /// Whether this is a copy of the caller's argument (nothing the caller holds aliases it).
    pub(crate) fn is_copy(&self) -> bool {
        !matches!(self, Floats::Borrowed(_))
    }

    pub(crate) fn shape(&self) -> &[usize] {
        match self {
            Floats::Inline { shape, ndim, .. } => &shape[..*ndim],
            Floats::Copied(_, s) => s,
            Floats::Borrowed(a) => a.shape(),
        }
    }
}

/// `obj` as a C-contiguous float64 argument (see the module docs).
pub(crate) fn float_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Floats<'py>> {
    if let Some(a) = native_f64(obj)
        && a.is_c_contiguous()
        && a.is_aligned()
    {
        return floats(a, name);
    }
    float_array_converted(obj, name)
}

/// `obj` as a float64 array in native byte order, if it is one. The dtype's type number and
/// byte order are read directly: rust-numpy's own check (`cast`) builds a float64 descriptor
/// and calls `PyArray_EquivTypes` on every call, which costs a fifth of a single FK.
fn native_f64<'a, 'py>(obj: &'a Bound<'py, PyAny>) -> Option<&'a Bound<'py, PyArrayDyn<f64>>> {
    let untyped = obj.cast::<PyUntypedArray>().ok()?;
    let dtype = untyped.dtype();
    if dtype.num() != numpy::npyffi::NPY_TYPES::NPY_DOUBLE as i32
        || !dtype.is_native_byteorder().unwrap_or(true)
    {
        return None;
    }
    // SAFETY: an ndarray (checked by the cast above) whose dtype is float64 in native byte
    // order (checked just above) is what `PyArrayDyn<f64>` describes.
    Some(unsafe { obj.cast_unchecked::<PyArrayDyn<f64>>() })
}

fn floats<'py>(a: &Bound<'py, PyArrayDyn<f64>>, name: &str) -> PyResult<Floats<'py>> {
    if a.len() <= COPY_UP_TO {
        // SAFETY: a C-contiguous float64 array, copied at once while this thread holds the
        // GIL and runs no Python code (NumPy's own functions read their arguments so).
        let v =
            unsafe { a.as_slice() }.map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
        let dims = a.shape();
        if dims.len() <= INLINE_DIMS && v.len() <= INLINE_VALUES {
            let mut data = [0.0; INLINE_VALUES];
            data[..v.len()].copy_from_slice(v);
            let mut shape = [0; INLINE_DIMS];
            shape[..dims.len()].copy_from_slice(dims);
            return Ok(Floats::Inline {
                data,
                len: v.len(),
                shape,
                ndim: dims.len(),
            });
        }
        return Ok(Floats::Copied(v.to_vec(), dims.to_vec()));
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
    // `require`, not `ascontiguousarray`, which makes a 0-d array 1-d; aligned too, which
    // `asarray` of a float64 view into a byte buffer is not.
    let arr = np.call_method1("require", (arr, "float64", ("C", "A")))?;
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
    // Blocks first, whose test the compiler vectorises (a search that stops at the first
    // non-finite value is a scalar loop that costs a twentieth of a batch FK); the search
    // only to name the culprit.
    let finite = data
        .chunks(64)
        .all(|c| c.iter().fold(true, |ok, x| ok & x.is_finite()));
    if finite {
        return Ok(());
    }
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

/// The caller's `out=` array for one configuration's result, checked as [`out_array`] checks
/// it (and writeable), and filled by `fill` here, with the GIL held, without rust-numpy's
/// borrow tracking (a lookup in a table shared across extension modules that costs more than
/// the evaluation it guards). Only for calls whose inputs are copies ([`Floats::is_copy`]), which
/// `out` cannot alias; no Python code runs while `fill` writes.
pub(crate) fn fill_out_single<'py>(
    out: &Bound<'py, PyAny>,
    shape: &[usize],
    fill: impl FnOnce(&mut [f64]),
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let a = writeable_out(out, shape)?;
    // SAFETY: a C-contiguous, writeable float64 array of `shape` (checked above), written
    // while this thread holds the GIL and runs no Python code, aliasing no argument (above).
    let data =
        unsafe { a.as_slice_mut() }.map_err(|e| PyValueError::new_err(format!("out: {e}")))?;
    fill(data);
    Ok(a.clone())
}

/// `fk_jacobian`'s `out`: a tuple of two arrays (checked by what writes them).
pub(crate) fn out_pair<'py>(
    out: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    out.extract::<(Bound<'py, PyAny>, Bound<'py, PyAny>)>()
        .map_err(|_| {
            PyTypeError::new_err(
                "out: expected a tuple (T_out, J_out) of two float64 numpy.ndarray",
            )
        })
}

/// [`fill_out_single`] for two outputs at once, `a` of `a_shape` and `b` of `b_shape`,
/// which must not overlap in memory (two views of one buffer are refused).
pub(crate) fn fill_out_pair_single(
    a: &Bound<'_, PyAny>,
    a_shape: &[usize],
    b: &Bound<'_, PyAny>,
    b_shape: &[usize],
    fill: impl FnOnce(&mut [f64], &mut [f64]),
) -> PyResult<()> {
    let a = writeable_out(a, a_shape)?;
    let b = writeable_out(b, b_shape)?;
    // SAFETY: C-contiguous, writeable float64 arrays of their shapes (checked above),
    // written while this thread holds the GIL and runs no Python code; disjoint (checked
    // below before any write), and aliasing no argument (the caller's copied inputs).
    let (x, y) = unsafe { (a.as_slice_mut(), b.as_slice_mut()) };
    let (x, y) = (
        x.map_err(|e| PyValueError::new_err(format!("out: {e}")))?,
        y.map_err(|e| PyValueError::new_err(format!("out: {e}")))?,
    );
    let range = |s: &[f64]| s.as_ptr_range();
    let (rx, ry) = (range(x), range(y));
    if rx.start < ry.end && ry.start < rx.end {
        return Err(PyValueError::new_err(
            "out: the two arrays overlap in memory; give two separate arrays",
        ));
    }
    fill(x, y);
    Ok(())
}

/// [`checked_out`] and writeable.
fn writeable_out<'a, 'py>(
    out: &'a Bound<'py, PyAny>,
    shape: &[usize],
) -> PyResult<&'a Bound<'py, PyArrayDyn<f64>>> {
    let a = checked_out(out, shape)?;
    // SAFETY: a NumPy array's fields are readable while the GIL is held.
    let flags = unsafe { (*numpy::npyffi::_PyArray_GET_ITEM_DATA(a.as_array_ptr())).flags };
    if flags & numpy::npyffi::NPY_ARRAY_WRITEABLE == 0 {
        return Err(PyValueError::new_err("out: the array is not writeable"));
    }
    Ok(a)
}

/// `out` as a float64 array of exactly `shape`, C-contiguous.
fn checked_out<'a, 'py>(
    out: &'a Bound<'py, PyAny>,
    shape: &[usize],
) -> PyResult<&'a Bound<'py, PyArrayDyn<f64>>> {
    let a = native_f64(out).ok_or_else(|| {
        PyTypeError::new_err("out: expected a float64 numpy.ndarray (np.empty(shape))")
    })?;
    if a.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "out: expected shape {}, got {}",
            shape_text(shape),
            shape_text(a.shape())
        )));
    }
    if !(a.is_c_contiguous() && a.is_aligned()) {
        return Err(PyValueError::new_err(
            "out: must be C-contiguous and aligned",
        ));
    }
    Ok(a)
}

/// The caller's `out=` array: float64, C-contiguous, writeable, of exactly `shape`.
pub(crate) fn out_array<'py>(
    out: &Bound<'py, PyAny>,
    shape: &[usize],
) -> PyResult<(
    Bound<'py, PyArrayDyn<f64>>,
    numpy::PyReadwriteArrayDyn<'py, f64>,
)> {
    let a = checked_out(out, shape)?;
    let rw = a
        .try_readwrite()
        .map_err(|e| PyValueError::new_err(format!("out: {e}")))?;
    Ok((a.clone(), rw))
}
