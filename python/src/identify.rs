//! `poekin.identify`: dynamic parameters from measured trajectories, through the library's
//! identification pipeline with the options and defaults of `poekin identify`, returning the
//! report the CLI prints with `--json`, as a dict.

use std::path::PathBuf;

use poekin::identify::{
    Bound as ParameterBound, ColumnMap, Method, Options, Preprocess, TorqueFilter,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::robot::Robot;

/// Identifies the dynamic parameters of `robot` (a spec with `[dynamics]`) from `data`, a
/// CSV file in the dVRK format (no header, 3n columns: q, qdot, tau, one line per sample at
/// `rate` Hz), and reports the relative RMS torque error per joint on it and on `validate`.
///
/// Options as `poekin identify`'s: `method` "ols", "wls", "consistent" or "all";
/// `cutoff` (Hz) of the zero-phase Butterworth filter, 0 for none; `torque_filter`
/// "parallel", "torque_only" or "off"; `csv_space` "model" or "measured"; `trim` samples
/// dropped at each end; `bounds` of the consistent fit, `{parameter name: (lower, upper)}`
/// (either may be None); `tolerance` of the pseudo-inertia check; `validate_window` a pair
/// `(start, end)` of rows of the validation file (0-based, end excluded, before trimming) to
/// score the validation errors over, as `--validate-window` does. Returns the dict that
/// `poekin identify --json` prints.
#[pyfunction]
#[pyo3(signature = (robot, data, validate=None, *, method="all", cutoff=5.0, torque_filter="parallel", csv_space="model", rate=200.0, trim=200, bounds=None, tolerance=1e-9, validate_window=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn identify<'py>(
    py: Python<'py>,
    robot: &Robot,
    data: PathBuf,
    validate: Option<PathBuf>,
    method: &str,
    cutoff: f64,
    torque_filter: &str,
    csv_space: &str,
    rate: f64,
    trim: usize,
    bounds: Option<&Bound<'py, PyDict>>,
    tolerance: f64,
    validate_window: Option<(usize, usize)>,
) -> PyResult<Bound<'py, PyAny>> {
    let model = crate::dynamics::model(robot)?.clone();
    let joints: Vec<String> = robot
        .robot()
        .model()
        .joints
        .iter()
        .map(|j| j.name.clone())
        .collect();
    let methods = match method {
        "ols" => vec![Method::Ols],
        "wls" => vec![Method::Wls],
        "consistent" => vec![Method::Consistent],
        "all" => vec![Method::Ols, Method::Wls, Method::Consistent],
        other => {
            return Err(PyValueError::new_err(format!(
                "method: expected \"ols\", \"wls\", \"consistent\" or \"all\", got {other:?}"
            )));
        }
    };
    let torque_filter = match torque_filter {
        "parallel" => TorqueFilter::Parallel,
        "torque_only" => TorqueFilter::TorqueOnly,
        "off" => TorqueFilter::Off,
        other => {
            return Err(PyValueError::new_err(format!(
                "torque_filter: expected \"parallel\", \"torque_only\" or \"off\", got {other:?}"
            )));
        }
    };
    let measured = match csv_space {
        "model" => false,
        "measured" => true,
        other => {
            return Err(PyValueError::new_err(format!(
                "csv_space: expected \"model\" or \"measured\", got {other:?}"
            )));
        }
    };
    if cutoff.is_nan() || cutoff < 0.0 {
        return Err(PyValueError::new_err(format!(
            "cutoff: {cutoff}: must be 0 or positive"
        )));
    }
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(PyValueError::new_err(format!(
            "tolerance: {tolerance}: must be in (0, 1)"
        )));
    }
    let mut all_bounds = poekin::identify::default_bounds(&model);
    if let Some(b) = bounds {
        for (name, range) in b.iter() {
            let name: String = name.extract()?;
            let (lower, upper): (Option<f64>, Option<f64>) = range.extract().map_err(|_| {
                PyValueError::new_err(format!(
                    "bounds[{name:?}]: expected (lower, upper), each a number or None"
                ))
            })?;
            let index = model
                .parameter_names()
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| {
                    PyValueError::new_err(format!("bounds: no parameter named {name:?}"))
                })?;
            if lower.is_some_and(|x| !x.is_finite()) || upper.is_some_and(|x| !x.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "bounds[{name:?}]: not finite"
                )));
            }
            if let (Some(l), Some(u)) = (lower, upper)
                && l > u
            {
                return Err(PyValueError::new_err(format!(
                    "bounds[{name:?}]: lower above upper"
                )));
            }
            all_bounds.push(ParameterBound {
                index,
                name,
                lower,
                upper,
            });
        }
    }
    let mut map = ColumnMap::dvrk(model.dof());
    map.measured_space = measured && model.coupling().is_some();
    let options = Options {
        preprocess: Preprocess {
            cutoff: (cutoff > 0.0).then_some(cutoff),
            torque_filter,
            trim,
            ..Preprocess::default()
        },
        map_measured: map.measured_space,
        methods,
        bounds: all_bounds,
        tolerance,
        // As `poekin identify`.
        regularization: 1e-6,
        base_samples: 300,
        base_seed: 1,
        validation_window: validate_window,
    };
    let json = py
        .detach(|| -> Result<String, String> {
            let read =
                |p: &PathBuf| poekin::identify::read_csv(p, &map, rate).map_err(|e| e.to_string());
            let train = read(&data)?;
            let validation = validate.as_ref().map(read).transpose()?;
            let id =
                poekin::identify::identify(&model, &joints, &train, validation.as_ref(), &options)
                    .map_err(|e| e.to_string())?;
            serde_json::to_string(&id.report).map_err(|e| e.to_string())
        })
        .map_err(PyValueError::new_err)?;
    py.import("json")?
        .call_method1("loads", (json,))
        .map_err(|e| PyRuntimeError::new_err(format!("internal: {e}")))
}
