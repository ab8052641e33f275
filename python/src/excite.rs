//! `poekin.excite` and `poekin.excitation_samples`: the excitation design of `poekin excite`
//! (one library call, `poekin::excitation::design`) returning the report the CLI prints with
//! `--json`, and the trajectory's samples as arrays (the CLI's `--csv` values).

use poekin::excitation::{Fourier, Options, Request};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::arrays;
use crate::robot::Robot;

/// Designs an excitation trajectory for dynamic identification of `robot` (a spec with
/// `[dynamics]`): a finite Fourier series per joint (`harmonics` harmonics of `f0` Hz) whose
/// coefficients minimise the condition number of the stacked base regressor within the joint
/// limits, the spec's speed limits, and `velocity` (one number for all joints or one per
/// joint, rad/s or m/s; default 1.5 rad/s revolute, 0.2 m/s prismatic) where the spec has
/// none, and `acceleration` limits (rad/s^2, m/s^2; default none). `seed`, `starts` (random
/// candidates for the start), `iterations` (COBYLA evaluations) and `samples` (regressor
/// instants per period, default 12 per harmonic) and `at_rest` (zero velocity and
/// acceleration at t = 0 and at every period's end) as `poekin excite`'s options. With
/// `coefficients` (a dict `{f0, q0, a, b}`, as this function returns under "coefficients"),
/// nothing is optimised: those are evaluated.
///
/// Returns the dict that `poekin excite --json` prints: the condition numbers, the optimiser's
/// status, the sampled limit check per joint ("joints") and "within_limits", and the
/// coefficients. The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (robot, *, harmonics=6, f0=0.18, seed=1, iterations=300, starts=16, samples=None, velocity=None, acceleration=None, coefficients=None, at_rest=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn excite<'py>(
    py: Python<'py>,
    robot: &Robot,
    harmonics: usize,
    f0: f64,
    seed: u64,
    iterations: usize,
    starts: usize,
    samples: Option<usize>,
    velocity: Option<&Bound<'py, PyAny>>,
    acceleration: Option<&Bound<'py, PyAny>>,
    coefficients: Option<&Bound<'py, PyAny>>,
    at_rest: bool,
) -> PyResult<Bound<'py, PyAny>> {
    crate::dynamics::model(robot)?;
    let model = robot.robot().model();
    let n = model.joints.len();
    let coefficients = coefficients
        .map(|c| fourier(py, c).map(|f| (f, "given coefficients".to_string())))
        .transpose()?;
    let request = Request {
        options: Options {
            harmonics,
            base_frequency: f0,
            samples,
            seed,
            random_starts: starts,
            evaluations: iterations,
            at_rest,
        },
        velocity: velocity.map(|v| per_joint(v, n, "velocity")).transpose()?,
        acceleration: acceleration
            .map(|v| per_joint(v, n, "acceleration"))
            .transpose()?,
        coefficients,
    };
    let json = py
        .detach(|| -> Result<String, String> {
            let design = poekin::excitation::design(model, &request).map_err(|e| e.to_string())?;
            serde_json::to_string(&design.report()).map_err(|e| e.to_string())
        })
        .map_err(PyValueError::new_err)?;
    py.import("json")?
        .call_method1("loads", (json,))
        .map_err(|e| PyRuntimeError::new_err(format!("internal: {e}")))
}

/// Positions, velocities and accelerations of the excitation `coefficients` (a dict
/// `{f0, q0, a, b}`, as `excite` returns under "coefficients") at the instants `t` (s, shape
/// (N,)): a tuple `(q, qd, qdd)` of (N, n) arrays in rad, m and their derivatives per second.
/// `space="measured"` (default) replaces the coupled joints of the spec's
/// `[dynamics.coupling]` by the measured coordinates (for the PSM `[wrist_pitch, wrist_yaw,
/// jaw] = M [motor_5, motor_6, motor_7]`), as the robot is commanded and as `poekin.identify`
/// reads its logs with `csv_space="measured"`; `"model"` gives the model's coordinates. The
/// values of `poekin excite --csv`.
#[pyfunction]
#[pyo3(signature = (robot, coefficients, t, *, space="measured"))]
pub(crate) fn excitation_samples<'py>(
    py: Python<'py>,
    robot: &Robot,
    coefficients: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    space: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let d = crate::dynamics::model(robot)?;
    let coupling = match space {
        "measured" => d.coupling(),
        "model" => None,
        other => {
            return Err(PyValueError::new_err(format!(
                "space: expected \"measured\" or \"model\", got {other:?}"
            )));
        }
    };
    let f = fourier(py, coefficients)?;
    let n = robot.n();
    if f.dof() != n {
        return Err(PyValueError::new_err(format!(
            "coefficients: for {} joints, {} has {n}",
            f.dof(),
            robot.robot().model().robot
        )));
    }
    let ta = arrays::float_array(t, "t")?;
    if ta.shape().len() != 1 {
        return Err(PyValueError::new_err(format!(
            "t: expected shape (N,) (instants, s), got {}",
            arrays::shape_text(ta.shape())
        )));
    }
    arrays::check_finite(ta.as_slice(), 1, false, "t")?;
    let times = ta.as_slice();
    let [q, qd, qdd] = py.detach(|| poekin::excitation::sample(&f, coupling, times));
    let shape = [times.len(), n];
    Ok((
        arrays::to_array(py, q, &shape)?.into_any(),
        arrays::to_array(py, qd, &shape)?.into_any(),
        arrays::to_array(py, qdd, &shape)?.into_any(),
    ))
}

/// Fourier coefficients from a dict `{f0, q0, a, b}` (through JSON, the format of
/// `poekin excite --coefficients`), checked by the library.
fn fourier(py: Python<'_>, c: &Bound<'_, PyAny>) -> PyResult<Fourier> {
    let text: String = py
        .import("json")?
        .call_method1("dumps", (c,))
        .map_err(|e| {
            PyTypeError::new_err(format!(
                "coefficients: expected a dict {{f0, q0, a, b}} of numbers and lists ({e})"
            ))
        })?
        .extract()?;
    serde_json::from_str(&text).map_err(|e| PyValueError::new_err(format!("coefficients: {e}")))
}

/// One number for every joint, or one per joint.
fn per_joint(v: &Bound<'_, PyAny>, n: usize, name: &str) -> PyResult<Vec<f64>> {
    if let Ok(x) = v.extract::<f64>() {
        return Ok(vec![x; n]);
    }
    let a = arrays::float_array(v, name)?;
    match a.shape() {
        [k] if *k == n => Ok(a.as_slice().to_vec()),
        shape => Err(PyValueError::new_err(format!(
            "{name}: expected one number or shape ({n},) (one per joint), got {}",
            arrays::shape_text(shape)
        ))),
    }
}
