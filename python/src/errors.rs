//! The package's exceptions, and the library's errors turned into them.

use poekin::SpecError as RustSpecError;
use pyo3::exceptions::{PyIndexError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    poekin,
    SpecError,
    PyValueError,
    "A spec that does not parse or validate. Attributes: `path` (the file, None for text), \
     `line` and `column` (1-based, None when unknown), `field` (e.g. `frames[0].home`) and \
     `message` (what `poekin check` prints)."
);

pyo3::create_exception!(
    poekin,
    RobotFileError,
    PyValueError,
    "A URDF or dVRK file that cannot be imported. Attributes: `path`, `line`, `column` (None \
     when unknown), `element` (e.g. `<joint name=\"elbow\"> <axis>`) and `message`."
);

/// A [`SpecError`] with its attributes; `from_text` when the spec came from a string.
pub(crate) fn spec_error(py: Python<'_>, e: &RustSpecError, from_text: bool) -> PyErr {
    let err = SpecError::new_err(e.to_string());
    let value = err.value(py);
    let (line, column) = match e.location {
        Some(l) => (Some(l.line), Some(l.column)),
        None => (None, None),
    };
    let path = (!from_text).then(|| e.file.clone());
    // Setting attributes on a fresh exception instance cannot fail short of memory.
    let _ = value.setattr("path", path);
    let _ = value.setattr("line", line);
    let _ = value.setattr("column", column);
    let _ = value.setattr("field", e.field.clone());
    let _ = value.setattr("message", e.to_string());
    err
}

/// A [`RobotFileError`] with its attributes.
pub(crate) fn import_error(py: Python<'_>, e: &poekin::import::ImportError) -> PyErr {
    let err = RobotFileError::new_err(e.to_string());
    let value = err.value(py);
    let _ = value.setattr("path", e.file.clone());
    let _ = value.setattr("line", e.location.map(|l| l.line));
    let _ = value.setattr("column", e.location.map(|l| l.column));
    let _ = value.setattr("element", e.element.clone());
    let _ = value.setattr("message", e.to_string());
    err
}

/// An evaluation error: unknown frames are `IndexError`-like lookups but named, so
/// `ValueError`; an internal error is a `RuntimeError` (a bug to report).
pub(crate) fn eval_error(e: poekin::EvalError) -> PyErr {
    match e {
        poekin::EvalError::Internal(_) => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// `IndexError` for a frame index out of range.
pub(crate) fn frame_index_error(index: i64, count: usize) -> PyErr {
    PyIndexError::new_err(format!(
        "frame: index {index} out of range (the robot has {count} frames)"
    ))
}
