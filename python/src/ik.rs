//! `Robot.ik` and its result. Solvers are built once per frame (they sample the workspace
//! bound, about 4000 FK evaluations) and kept in a pool, one per thread that has used them.

use std::sync::Mutex;

use nalgebra::Matrix4;
use numpy::PyArray1;
use poekin::ik::{Ik, IkError, Method};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString};

use crate::arrays::{self, float_array};
use crate::batch;
use crate::robot::{DynKin, Robot};

/// Idle solvers, per frame.
pub(crate) struct Pools(Vec<Mutex<Vec<Ik<DynKin>>>>);

impl Pools {
    pub(crate) fn new(frames: usize) -> Pools {
        Pools((0..frames).map(|_| Mutex::new(Vec::new())).collect())
    }
}

/// A solver of frame `f` from the pool, or a new one.
fn take(robot: &Robot, f: usize) -> PyResult<Ik<DynKin>> {
    if let Some(ik) = robot.inner.ik.0[f]
        .lock()
        .map_err(|_| PyRuntimeError::new_err("poisoned IK solver pool"))?
        .pop()
    {
        return Ok(ik);
    }
    // The engine that answers FK for this frame, so that IK agrees with it.
    let engine = robot.kin(f)?.engine;
    Ik::for_engine(robot.robot(), engine, f).map_err(|e| PyValueError::new_err(e.to_string()))
}

fn give_back(robot: &Robot, f: usize, ik: Ik<DynKin>) {
    if let Ok(mut pool) = robot.inner.ik.0[f].lock() {
        pool.push(ik);
    }
}

/// A solver taken from the pool for one thread's run of a batch, given back when dropped.
struct Lease<'a> {
    robot: &'a Robot,
    frame: usize,
    ik: Option<Ik<DynKin>>,
}

impl Drop for Lease<'_> {
    fn drop(&mut self) {
        if let Some(ik) = self.ik.take() {
            give_back(self.robot, self.frame, ik);
        }
    }
}

pub(crate) struct Options {
    pub(crate) method: String,
    pub(crate) max_iterations: Option<usize>,
    pub(crate) restarts: Option<usize>,
}

fn method(ik: &Ik<DynKin>, opts: &Options) -> PyResult<Method> {
    let mut m = match opts.method.as_str() {
        "auto" if ik.closed_form().is_ok() => Method::ClosedForm,
        "auto" | "dls" => Method::dls(),
        "closed_form" => {
            if let Err(why) = ik.closed_form() {
                return Err(PyValueError::new_err(format!(
                    "method=\"closed_form\": unavailable for this frame: {why}"
                )));
            }
            Method::ClosedForm
        }
        "gd" => Method::gd(),
        other => {
            return Err(PyValueError::new_err(format!(
                "method: expected \"auto\", \"closed_form\", \"dls\" or \"gd\", got {other:?}"
            )));
        }
    };
    match &mut m {
        Method::Dls(o) => {
            if let Some(k) = opts.max_iterations {
                o.max_iterations = k;
            }
            if let Some(r) = opts.restarts {
                o.restarts = r;
            }
        }
        Method::GradientDescent(o) => {
            if let Some(k) = opts.max_iterations {
                o.max_iterations = k;
            }
            if opts.restarts.is_some() {
                return Err(PyValueError::new_err(
                    "restarts: an option of method=\"dls\"",
                ));
            }
        }
        Method::ClosedForm => {
            if opts.max_iterations.is_some() || opts.restarts.is_some() {
                return Err(PyValueError::new_err(
                    "max_iterations and restarts are options of the numeric methods (dls, gd)",
                ));
            }
        }
    }
    Ok(m)
}

/// Values of one solve, packed in a row for the batch: q, converged, iterations, position
/// error, orientation error, reason code (-1: none).
const EXTRA: usize = 5;

const REASONS: [poekin::ik::Failure; 6] = [
    poekin::ik::Failure::Unreachable,
    poekin::ik::Failure::JointLimits,
    poekin::ik::Failure::Singular,
    poekin::ik::Failure::IterationCap,
    poekin::ik::Failure::TimeLimit,
    poekin::ik::Failure::LocalMinimum,
];

fn message(code: f64) -> &'static str {
    if code < 0.0 {
        "converged"
    } else {
        REASONS[code as usize].as_str()
    }
}

pub(crate) fn solve(
    py: Python<'_>,
    robot: &Robot,
    f: usize,
    target: &Bound<'_, PyAny>,
    q0: Option<&Bound<'_, PyAny>>,
    opts: &Options,
    threads: Option<usize>,
) -> PyResult<Py<IkResult>> {
    let n = robot.n();
    let ta = float_array(target, "target")?;
    let batch = arrays::batch_of_poses(&ta, "target")?;
    let items = batch.unwrap_or(1);
    let data = ta.as_slice();
    arrays::check_finite(data, 16, false, "target")?;
    let targets: Vec<Matrix4<f64>> = data.chunks_exact(16).map(Matrix4::from_row_slice).collect();
    for (i, t) in targets.iter().enumerate() {
        poekin::ik::check_target(t).map_err(|e| {
            let at = if batch.is_some() {
                format!("[{i}]")
            } else {
                String::new()
            };
            PyValueError::new_err(format!("target{at}: {e}"))
        })?;
    }
    // Seeds: none, one for all, or one per target; within the limits.
    let seeds: Option<(Vec<f64>, bool)> = match q0 {
        None => None,
        Some(q0) => {
            let (qa, qb) = robot.joint_vectors(q0, "q0")?;
            if let (Some(k), Some(b)) = (qb, batch) {
                if k != b {
                    return Err(PyValueError::new_err(format!(
                        "q0: {k} seeds for {b} targets (give one seed, or one per target)"
                    )));
                }
            } else if qb.is_some() && batch.is_none() {
                return Err(PyValueError::new_err(
                    "q0: a batch of seeds for one target (give shape (n,))",
                ));
            }
            let v = qa.as_slice().to_vec();
            let m = robot.robot().model();
            for (k, q) in v.chunks_exact(n).enumerate() {
                for (j, (x, jt)) in q.iter().zip(&m.joints).enumerate() {
                    if *x < jt.lower || *x > jt.upper {
                        let at = if qb.is_some() {
                            format!("[{k}, {j}]")
                        } else {
                            format!("[{j}]")
                        };
                        return Err(PyValueError::new_err(format!(
                            "q0{at} ({}) = {x:?} is outside the joint limits [{:?}, {:?}]",
                            jt.name, jt.lower, jt.upper
                        )));
                    }
                }
            }
            Some((v, qb.is_some()))
        }
    };
    let first = take(robot, f)?;
    let m = method(&first, opts)?;
    give_back(robot, f, first);
    let threads = batch::thread_count(threads, items)?;
    let stride = n + EXTRA;
    let mut rows = vec![0.0; items * stride];
    let failed: Mutex<Option<String>> = Mutex::new(None);
    let work = |rows: &mut [f64]| {
        batch::fill(
            rows,
            stride,
            threads,
            || Lease {
                robot,
                frame: f,
                ik: take(robot, f).ok(),
            },
            |lease, i, row| {
                let Some(ik) = lease.ik.as_mut() else {
                    if let Ok(mut slot) = failed.lock() {
                        slot.get_or_insert_with(|| "internal error: no IK solver".into());
                    }
                    return;
                };
                let seed = seeds.as_ref().map(|(v, per)| {
                    let k = if *per { i } else { 0 };
                    &v[k * n..(k + 1) * n]
                });
                match ik.solve(&m, &targets[i], seed) {
                    Ok(r) => {
                        row[..n].copy_from_slice(&r.q);
                        row[n] = f64::from(u8::from(r.converged));
                        row[n + 1] = r.iterations as f64;
                        row[n + 2] = r.position_error;
                        row[n + 3] = r.orientation_error;
                        row[n + 4] = r
                            .reason
                            .and_then(|x| REASONS.iter().position(|y| *y == x))
                            .map_or(-1.0, |k| k as f64);
                    }
                    Err(e) => {
                        if let Ok(mut slot) = failed.lock() {
                            slot.get_or_insert_with(|| ik_error_text(&e, i, batch.is_some()));
                        }
                    }
                }
            },
        );
    };
    if items > 1 {
        py.detach(|| work(&mut rows));
    } else {
        work(&mut rows);
    }
    if let Some(e) = failed.into_inner().ok().flatten() {
        return Err(PyValueError::new_err(e));
    }
    IkResult::from_rows(py, &rows, n, batch)
}

fn ik_error_text(e: &IkError, i: usize, batched: bool) -> String {
    let at = if batched {
        format!(" (target {i})")
    } else {
        String::new()
    };
    format!("{e}{at}")
}

/// The outcome of `Robot.ik`. For one target the fields are scalars and `q` is (n,); for a
/// batch of N targets every field is an array: `q` (N, n), `converged` (N,) bool,
/// `iterations` (N,) int, the errors (N,) float, `message` a list of N strings.
#[pyclass(frozen, module = "poekin", name = "IkResult")]
pub struct IkResult {
    /// Joint values (rad, m), within the limits for every method that enforces them.
    #[pyo3(get)]
    q: Py<PyAny>,
    /// Whether the method's criterion was met (full pose within tolerance; position only for
    /// "gd").
    #[pyo3(get)]
    converged: Py<PyAny>,
    /// `|p_target - p(q)|` (m).
    #[pyo3(get)]
    position_error: Py<PyAny>,
    /// Angle of `R(q)^T R_target` (rad).
    #[pyo3(get)]
    orientation_error: Py<PyAny>,
    /// Linear solves or gradient steps taken (0 for the closed form).
    #[pyo3(get)]
    iterations: Py<PyAny>,
    /// "converged", or why not: unreachable, joint_limits, singular, iteration_cap,
    /// time_limit, local_minimum.
    #[pyo3(get)]
    message: Py<PyAny>,
}

impl IkResult {
    fn from_rows(
        py: Python<'_>,
        rows: &[f64],
        n: usize,
        batch: Option<usize>,
    ) -> PyResult<Py<IkResult>> {
        let stride = n + EXTRA;
        let col = |k: usize| -> Vec<f64> { rows.chunks_exact(stride).map(|r| r[k]).collect() };
        let r = match batch {
            None => {
                let r = &rows[..stride];
                IkResult {
                    q: PyArray1::from_slice(py, &r[..n]).into_any().unbind(),
                    converged: (r[n] == 1.0)
                        .into_pyobject(py)?
                        .to_owned()
                        .into_any()
                        .unbind(),
                    iterations: (r[n + 1] as u64).into_pyobject(py)?.into_any().unbind(),
                    position_error: r[n + 2].into_pyobject(py)?.into_any().unbind(),
                    orientation_error: r[n + 3].into_pyobject(py)?.into_any().unbind(),
                    message: message(r[n + 4]).into_pyobject(py)?.into_any().unbind(),
                }
            }
            Some(b) => {
                let mut q = Vec::with_capacity(b * n);
                for r in rows.chunks_exact(stride) {
                    q.extend_from_slice(&r[..n]);
                }
                let converged: Vec<bool> = col(n).iter().map(|x| *x == 1.0).collect();
                let iterations: Vec<u64> = col(n + 1).iter().map(|x| *x as u64).collect();
                // One Python string per distinct message, shared by the list's entries.
                let texts: Vec<Bound<'_, PyString>> = std::iter::once("converged")
                    .chain(REASONS.iter().map(|r| r.as_str()))
                    .map(|t| PyString::intern(py, t))
                    .collect();
                let messages = PyList::new(
                    py,
                    rows.chunks_exact(stride)
                        .map(|r| &texts[(r[n + 4] + 1.0) as usize]),
                )?;
                IkResult {
                    q: arrays::to_array(py, q, &[b, n])?.into_any().unbind(),
                    converged: PyArray1::from_vec(py, converged).into_any().unbind(),
                    iterations: PyArray1::from_vec(py, iterations).into_any().unbind(),
                    position_error: PyArray1::from_vec(py, col(n + 2)).into_any().unbind(),
                    orientation_error: PyArray1::from_vec(py, col(n + 3)).into_any().unbind(),
                    message: messages.into_any().unbind(),
                }
            }
        };
        Py::new(py, r)
    }
}

#[pymethods]
impl IkResult {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "IkResult(converged={}, position_error={}, orientation_error={}, iterations={}, message={}, q={})",
            self.converged.bind(py).repr()?,
            self.position_error.bind(py).repr()?,
            self.orientation_error.bind(py).repr()?,
            self.iterations.bind(py).repr()?,
            self.message.bind(py).repr()?,
            self.q.bind(py).repr()?,
        ))
    }
}
