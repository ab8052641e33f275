//! `Robot.fk`, `jacobian` and `fk_jacobian`: one configuration or a batch, through the frame's
//! engine (the generated code, in SIMD lanes for batches where that keeps its bits, or the
//! runtime PoE), written row-major into new NumPy arrays or a caller's `out=`.

use numpy::PyArrayMethods;
use poekin::Kinematics;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::arrays;
use crate::batch;
use crate::robot::Robot;

/// Row-major 4×4 of a pose.
pub(crate) fn write_pose(t: &nalgebra::Matrix4<f64>, out: &mut [f64]) {
    for i in 0..4 {
        for j in 0..4 {
            out[4 * i + j] = t[(i, j)];
        }
    }
}

/// Which Jacobian, and the order of its twist rows.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Space,
    Body,
    Analytic,
}

pub(crate) fn parse_kind(kind: &str, order: &str) -> PyResult<(Kind, bool)> {
    let k = match kind {
        "space" => Kind::Space,
        "body" => Kind::Body,
        "analytic" => Kind::Analytic,
        other => {
            return Err(PyValueError::new_err(format!(
                "kind: expected \"space\", \"body\" or \"analytic\", got {other:?}"
            )));
        }
    };
    let v_first = match order {
        "omega_v" => false,
        "v_omega" => true,
        other => {
            return Err(PyValueError::new_err(format!(
                "order: expected \"omega_v\" or \"v_omega\", got {other:?}"
            )));
        }
    };
    Ok((k, v_first))
}

/// Rows of the Jacobian of kind `kind` from the pose `t` and the space Jacobian's columns
/// `cols` (`[omega; v]` each), written row-major into `out` (rows × n).
///
/// - space: `[omega_s; v_s]` in the base frame;
/// - body: `J_b = Ad(T^-1) J_s`: `omega_b = R^T omega_s`, `v_b = R^T (v_s - p × omega_s)`;
/// - analytic: the origin's velocity in base axes, `v_s + omega_s × p` (3 rows).
pub(crate) fn write_jacobian(
    t: &nalgebra::Matrix4<f64>,
    cols: &[[f64; 6]],
    kind: Kind,
    v_first: bool,
    out: &mut [f64],
) {
    let n = cols.len();
    let p = [t[(0, 3)], t[(1, 3)], t[(2, 3)]];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    for (c, col) in cols.iter().enumerate() {
        let w = [col[0], col[1], col[2]];
        let v = [col[3], col[4], col[5]];
        let (w, v) = match kind {
            Kind::Space => (w, v),
            Kind::Body => {
                let pw = cross(p, w);
                let d = [v[0] - pw[0], v[1] - pw[1], v[2] - pw[2]];
                let rt = |x: [f64; 3]| {
                    std::array::from_fn::<f64, 3, _>(|i| {
                        t[(0, i)] * x[0] + t[(1, i)] * x[1] + t[(2, i)] * x[2]
                    })
                };
                (rt(w), rt(d))
            }
            Kind::Analytic => {
                let wp = cross(w, p);
                for r in 0..3 {
                    out[r * n + c] = v[r] + wp[r];
                }
                continue;
            }
        };
        let (first, second) = if v_first { (v, w) } else { (w, v) };
        for r in 0..3 {
            out[r * n + c] = first[r];
            out[(r + 3) * n + c] = second[r];
        }
    }
}

/// [`Robot::fk`].
pub(crate) fn fk<'py>(
    robot: &Robot,
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    frame: Option<&Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let f = robot.frame_index(frame)?;
    let (qa, batch) = robot.joint_vectors(q, "q")?;
    let qs = qa.as_slice();
    let n = robot.n();
    let kin = &robot.kin(f)?.kin;
    let shape = Shape::poses(batch);
    let shape = shape.dims();
    let items = batch.unwrap_or(1);
    let threads = batch::thread_count(threads, items)?;
    // A batch on generated code runs in SIMD lanes (`Compiled::fk_rows`), four
    // configurations per evaluation of the generated function.
    let lanes = batch.and(robot.kin(f)?.lanes);
    let work = |data: &mut [f64]| match lanes {
        Some(c) => batch::runs(data, 16, threads, |first, run| {
            let count = run.len() / 16;
            // The lengths match and q was checked finite: the lanes answer.
            let _ = c.fk_rows(f, &qs[first * n..(first + count) * n], run);
        }),
        None => batch::fill(
            data,
            16,
            threads,
            || (),
            |_, i, v| write_pose(&kin.fk(&qs[i * n..(i + 1) * n]), v),
        ),
    };
    run_into(py, out, shape, items, qa.is_copy(), work)
}

/// [`Robot::jacobian`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn jacobian<'py>(
    robot: &Robot,
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    frame: Option<&Bound<'py, PyAny>>,
    kind: &str,
    order: &str,
    out: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let (kind, v_first) = parse_kind(kind, order)?;
    let f = robot.frame_index(frame)?;
    let (qa, batch) = robot.joint_vectors(q, "q")?;
    let qs = qa.as_slice();
    let n = robot.n();
    let rows = if kind == Kind::Analytic { 3 } else { 6 };
    let kin = &robot.kin(f)?.kin;
    let shape = Shape::matrices(batch, rows, n);
    let shape = shape.dims();
    let items = batch.unwrap_or(1);
    let threads = batch::thread_count(threads, items)?;
    let lanes = batch.and(robot.kin(f)?.lanes);
    let work = |data: &mut [f64]| match lanes {
        Some(c) => batch::runs(data, rows * n, threads, |first, run| {
            in_lanes(
                c,
                f,
                n,
                &qs[first * n..],
                run.len() / (rows * n),
                |k, t, cols| {
                    write_jacobian(
                        t,
                        cols,
                        kind,
                        v_first,
                        &mut run[k * rows * n..(k + 1) * rows * n],
                    );
                },
            )
        }),
        None => batch::fill(
            data,
            rows * n,
            threads,
            || Columns::new(n),
            |cols, i, v| {
                let t = kin.fk_jacobian(&qs[i * n..(i + 1) * n], cols);
                write_jacobian(&t, cols, kind, v_first, v);
            },
        ),
    };
    run_into(py, out, shape, items, qa.is_copy(), work)
}

/// The shape of a result, one item or a batch, without allocating.
pub(crate) struct Shape([usize; 3], usize);

impl Shape {
    /// `(4, 4)` or `(N, 4, 4)`.
    pub(crate) fn poses(batch: Option<usize>) -> Shape {
        Shape::matrices(batch, 4, 4)
    }

    /// `(rows, cols)` or `(N, rows, cols)`.
    pub(crate) fn matrices(batch: Option<usize>, rows: usize, cols: usize) -> Shape {
        match batch {
            Some(b) => Shape([b, rows, cols], 3),
            None => Shape([rows, cols, 0], 2),
        }
    }

    pub(crate) fn dims(&self) -> &[usize] {
        &self.0[..self.1]
    }
}

/// Most joints whose Jacobian columns [`Columns`] holds on the stack.
const STACK_COLUMNS: usize = 8;

/// Scratch for one configuration's space-Jacobian columns (`[omega; v]` each): on the stack
/// up to [`STACK_COLUMNS`] joints, so that a single call allocates nothing for it.
#[allow(
    clippy::large_enum_variant,
    reason = "stack storage is the point: a single call allocates nothing"
)]
pub(crate) enum Columns {
    Stack([[f64; 6]; STACK_COLUMNS], usize),
    Heap(Vec<[f64; 6]>),
}

impl Columns {
    pub(crate) fn new(n: usize) -> Columns {
        if n <= STACK_COLUMNS {
            Columns::Stack([[0.0; 6]; STACK_COLUMNS], n)
        } else {
            Columns::Heap(vec![[0.0; 6]; n])
        }
    }
}

impl std::ops::Deref for Columns {
    type Target = [[f64; 6]];
    fn deref(&self) -> &[[f64; 6]] {
        match self {
            Columns::Stack(c, n) => &c[..*n],
            Columns::Heap(v) => v,
        }
    }
}

impl std::ops::DerefMut for Columns {
    fn deref_mut(&mut self) -> &mut [[f64; 6]] {
        match self {
            Columns::Stack(c, n) => &mut c[..*n],
            Columns::Heap(v) => v,
        }
    }
}

/// Configurations per call of the lanes in [`in_lanes`].
const LANE_CHUNK: usize = 256;

/// Poses and space Jacobians of the first `count` configurations of `qs` through the
/// compiled-in code's SIMD lanes, handed to `each(k, pose, columns)` in order.
fn in_lanes(
    c: &'static poekin::generated::Compiled,
    frame: usize,
    n: usize,
    qs: &[f64],
    count: usize,
    mut each: impl FnMut(usize, &nalgebra::Matrix4<f64>, &[[f64; 6]]),
) {
    let mut poses = vec![0.0; LANE_CHUNK * 16];
    let mut cols = vec![[0.0; 6]; LANE_CHUNK * n];
    for k0 in (0..count).step_by(LANE_CHUNK) {
        let m = LANE_CHUNK.min(count - k0);
        // The lengths match and q was checked finite: the lanes answer.
        let _ = c.fk_jacobian_rows(
            frame,
            &qs[k0 * n..(k0 + m) * n],
            &mut poses[..m * 16],
            &mut cols[..m * n],
        );
        for k in 0..m {
            let t = nalgebra::Matrix4::from_row_slice(&poses[k * 16..(k + 1) * 16]);
            each(k0 + k, &t, &cols[k * n..(k + 1) * n]);
        }
    }
}

/// [`Robot::fk_jacobian`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn fk_jacobian<'py>(
    robot: &Robot,
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    frame: Option<&Bound<'py, PyAny>>,
    kind: &str,
    order: &str,
    out: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyTuple>> {
    let (kind, v_first) = parse_kind(kind, order)?;
    let f = robot.frame_index(frame)?;
    let (qa, batch) = robot.joint_vectors(q, "q")?;
    let qs = qa.as_slice();
    let n = robot.n();
    let rows = if kind == Kind::Analytic { 3 } else { 6 };
    let kin = &robot.kin(f)?.kin;
    let items = batch.unwrap_or(1);
    let threads = batch::thread_count(threads, items)?;
    let (ts, js) = (Shape::poses(batch), Shape::matrices(batch, rows, n));
    let (ts, js) = (ts.dims(), js.dims());
    let lanes = batch.and(robot.kin(f)?.lanes);
    let work = |tv: &mut [f64], jv: &mut [f64]| match lanes {
        Some(c) => batch::runs_pair(tv, 16, jv, rows * n, threads, |first, tr, jr| {
            in_lanes(c, f, n, &qs[first * n..], tr.len() / 16, |k, t, cols| {
                write_pose(t, &mut tr[k * 16..(k + 1) * 16]);
                write_jacobian(
                    t,
                    cols,
                    kind,
                    v_first,
                    &mut jr[k * rows * n..(k + 1) * rows * n],
                );
            })
        }),
        None => batch::fill_pair(
            tv,
            16,
            jv,
            rows * n,
            threads,
            || Columns::new(n),
            |cols, i, tv, jv| {
                let t = kin.fk_jacobian(&qs[i * n..(i + 1) * n], cols);
                write_pose(&t, tv);
                write_jacobian(&t, cols, kind, v_first, jv);
            },
        ),
    };
    let run = |tv: &mut [f64], jv: &mut [f64]| {
        if items > 1 {
            py.detach(|| work(tv, jv));
        } else {
            work(tv, jv);
        }
    };
    let (t, j) = match out {
        Some(o) => {
            let (t, j) = arrays::out_pair(o)?;
            if items == 1 && qa.is_copy() {
                // One item from copied inputs (the outputs alias none of them), under the GIL.
                arrays::fill_out_pair_single(&t, ts, &j, js, run)?;
            } else {
                let (t, mut tw) = arrays::out_array(&t, ts)?;
                let (j, mut jw) = arrays::out_array(&j, js)?;
                run(tw.as_slice_mut()?, jw.as_slice_mut()?);
                drop((tw, jw));
                return PyTuple::new(py, [t.into_any(), j.into_any()]);
            }
            (t, j)
        }
        None => {
            let t = numpy::PyArrayDyn::<f64>::zeros(py, ts, false);
            let j = numpy::PyArrayDyn::<f64>::zeros(py, js, false);
            let internal = |e: numpy::AsSliceError| {
                pyo3::exceptions::PyRuntimeError::new_err(format!("internal: {e}"))
            };
            // SAFETY: both arrays were created just above and no Python code has seen them,
            // so nothing else reads or writes their (C-contiguous) data while they are filled.
            let (tv, jv) = unsafe {
                (
                    t.as_slice_mut().map_err(internal)?,
                    j.as_slice_mut().map_err(internal)?,
                )
            };
            run(tv, jv);
            (t.into_any(), j.into_any())
        }
    };
    PyTuple::new(py, [t, j])
}

/// Runs `work` over the result's data: into `out` when given (returned), else into a new
/// array; with the GIL released for a batch.
fn run_into<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    shape: &[usize],
    items: usize,
    copied: bool,
    work: impl FnOnce(&mut [f64]) + Send,
) -> PyResult<Bound<'py, PyAny>> {
    let run = |data: &mut [f64]| {
        if items > 1 {
            py.detach(|| work(data));
        } else {
            work(data);
        }
    };
    match out {
        // One item from copied inputs (`out` aliases none of them), written under the GIL.
        Some(o) if items == 1 && copied => Ok(arrays::fill_out_single(o, shape, run)?.into_any()),
        Some(o) => {
            let (arr, mut rw) = arrays::out_array(o, shape)?;
            run(rw.as_slice_mut()?);
            Ok(arr.into_any())
        }
        None => {
            let arr = numpy::PyArrayDyn::<f64>::zeros(py, shape, false);
            // SAFETY: the array was created just above and no Python code has seen it, so
            // nothing else reads or writes its (C-contiguous) data while `work` fills it.
            let data = unsafe { arr.as_slice_mut() }
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("internal: {e}")))?;
            run(data);
            Ok(arr.into_any())
        }
    }
}
