//! `Robot.inverse_dynamics`, `regressor`, `gravity`, `mass_matrix`: the library's dynamics
//! (recursive Newton-Euler and the regressor over the standard inertial parameters) of a
//! spec with `[dynamics]`, batched like the kinematics.

use poekin::dynamics::DynamicModel;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::batch;
use crate::robot::{self, Robot};

#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum What {
    Tau,
    Regressor,
    Gravity,
    Mass,
}

/// The robot's dynamics, built once; a `ValueError` for a spec without `[dynamics]`.
pub(crate) fn model(robot: &Robot) -> PyResult<&DynamicModel> {
    let d = robot.inner.dynamics.get_or_init(|| {
        if robot.robot().model().dynamics.is_none() {
            return Err(format!(
                "the spec of {} has no [dynamics] section",
                robot.robot().model().robot
            ));
        }
        DynamicModel::new(robot.robot().model()).map_err(|e| e.to_string())
    });
    d.as_ref().map_err(|e| PyValueError::new_err(e.clone()))
}

pub(crate) fn evaluate<'py>(
    py: Python<'py>,
    robot: &Robot,
    what: What,
    args: [&Bound<'py, PyAny>; 3],
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let d = model(robot)?;
    let n = robot.n();
    let names = ["q", "qd", "qdd"];
    let used = if matches!(what, What::Tau | What::Regressor) {
        3
    } else {
        1
    };
    let mut arrays = Vec::with_capacity(used);
    let mut batch = None;
    for k in 0..used {
        let (a, b) = robot.joint_vectors(args[k], names[k])?;
        if k > 0 && b != batch {
            return Err(PyValueError::new_err(format!(
                "{}: shape differs from q's (give q, qd, qdd of one shape, (n,) or (N, n))",
                names[k]
            )));
        }
        batch = b;
        arrays.push(a);
    }
    let slices: Vec<&[f64]> = arrays.iter().map(|a| a.as_slice()).collect();
    let p = d.parameters().len();
    let (per, item_shape): (usize, Vec<usize>) = match what {
        What::Tau | What::Gravity => (n, vec![n]),
        What::Regressor => (n * p, vec![n, p]),
        What::Mass => (n * n, vec![n, n]),
    };
    let items = batch.unwrap_or(1);
    let threads = batch::thread_count(threads, items)?;
    let mut out = vec![0.0; items * per];
    let failed = std::sync::Mutex::new(None::<String>);
    let work = |out: &mut [f64]| {
        batch::fill(
            out,
            per,
            threads,
            || (),
            |_, i, v| {
                let at = |k: usize| &slices[k.min(slices.len() - 1)][i * n..(i + 1) * n];
                let r = match what {
                    What::Tau => d
                        .rnea(at(0), at(1), at(2))
                        .map(|t| v.copy_from_slice(t.as_slice())),
                    What::Gravity => d.gravity(at(0)).map(|t| v.copy_from_slice(t.as_slice())),
                    What::Regressor => d.joint_torque_regressor(at(0), at(1), at(2)).map(|y| {
                        for r in 0..n {
                            for c in 0..p {
                                v[r * p + c] = y[(r, c)];
                            }
                        }
                    }),
                    What::Mass => d.mass_matrix(at(0)).map(|m| {
                        for r in 0..n {
                            for c in 0..n {
                                v[r * n + c] = m[(r, c)];
                            }
                        }
                    }),
                };
                if let Err(e) = r
                    && let Ok(mut slot) = failed.lock()
                {
                    slot.get_or_insert_with(|| e.to_string());
                }
            },
        )
    };
    if items > 1 {
        py.detach(|| work(&mut out));
    } else {
        work(&mut out);
    }
    if let Some(e) = failed
        .into_inner()
        .map_err(|_| PyRuntimeError::new_err("poisoned"))?
    {
        return Err(PyValueError::new_err(e));
    }
    let mut shape = Vec::new();
    if let Some(b) = batch {
        shape.push(b);
    }
    shape.extend(item_shape);
    robot::array(py, out, &shape)
}
