//! `poekin.Robot`: a validated robot model with its engines, seen from Python.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use numpy::PyArray1;
use poekin::{Engine, Kinematics};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};

use crate::arrays::{self, float_array};
use crate::errors;

/// The kinematics behind one frame: the generated code where poekin has it for this spec,
/// else the runtime PoE engine.
pub(crate) type DynKin = Box<dyn Kinematics + Send + Sync>;

/// What evaluates one frame.
pub(crate) struct FrameKin {
    pub(crate) engine: Engine,
    pub(crate) kin: DynKin,
    /// The compiled-in code, when its SIMD lanes give the bits of its scalar code (frames
    /// whose FK takes two or more angles: both then run the same array sin/cos kernel; a
    /// single angle takes the scalar `sin_cos`, a few ulps from the lanes'), so that a batch
    /// can run in lanes and still equal the single calls bit for bit.
    pub(crate) lanes: Option<&'static poekin::generated::Compiled>,
}

pub(crate) struct Inner {
    pub(crate) robot: poekin::Robot,
    /// The spec text (what pickling ships) and the name it is reported under.
    pub(crate) spec_text: String,
    pub(crate) file: String,
    /// Whether the spec came from a string (a `SpecError` then has `path = None`).
    pub(crate) from_text: bool,
    kin: Vec<OnceLock<FrameKin>>,
    pub(crate) ik: crate::ik::Pools,
    pub(crate) dynamics: OnceLock<Result<poekin::dynamics::DynamicModel, String>>,
}

/// A robot model: FK, Jacobians, IK and (for specs with `[dynamics]`) dynamics of any of
/// its frames. Poses are 4×4 homogeneous transforms in the base frame (m); joint values in
/// the spec's order (rad for revolute joints, m for prismatic ones). Every method takes one
/// configuration (`q` of shape `(n,)`) or a batch (`(N, n)`) and answers in kind.
///
/// The shipped robots (`Robot.shipped(name)`, `poekin.shipped_robots()`) run on the code
/// generated from their specs; any other spec runs on the runtime product-of-exponentials
/// engine. Both agree to about 1e-15.
#[pyclass(frozen, module = "poekin", name = "Robot")]
pub struct Robot {
    pub(crate) inner: Arc<Inner>,
}

impl Robot {
    pub(crate) fn load(
        py: Python<'_>,
        text: String,
        file: String,
        from_text: bool,
    ) -> PyResult<Robot> {
        let robot = poekin::Robot::from_source(&text, &file)
            .map_err(|e| errors::spec_error(py, &e, from_text))?;
        let frames = robot.model().frames.len();
        Ok(Robot {
            inner: Arc::new(Inner {
                robot,
                spec_text: text,
                file,
                from_text,
                kin: (0..frames).map(|_| OnceLock::new()).collect(),
                ik: crate::ik::Pools::new(frames),
                dynamics: OnceLock::new(),
            }),
        })
    }

    pub(crate) fn robot(&self) -> &poekin::Robot {
        &self.inner.robot
    }

    pub(crate) fn n(&self) -> usize {
        self.robot().dof()
    }

    /// The frame index for `frame`: None (the spec's default frame), a name or an index.
    pub(crate) fn frame_index(&self, frame: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
        let Some(frame) = frame else {
            return Ok(self.robot().model().default_frame);
        };
        if let Ok(name) = frame.cast::<PyString>() {
            let name = name.to_cow()?;
            return self.robot().frame(Some(&name)).map_err(errors::eval_error);
        }
        if let Ok(i) = frame.extract::<i64>() {
            let count = self.robot().model().frames.len();
            return usize::try_from(i)
                .ok()
                .filter(|&i| i < count)
                .ok_or_else(|| errors::frame_index_error(i, count));
        }
        Err(PyTypeError::new_err(format!(
            "frame: expected a frame name (str), an index (int) or None, got {}",
            frame.get_type().name()?
        )))
    }

    /// The engine and kinematics serving frame `f` (made once per frame).
    pub(crate) fn kin(&self, f: usize) -> PyResult<&FrameKin> {
        let cell = &self.inner.kin[f];
        if let Some(k) = cell.get() {
            return Ok(k);
        }
        let robot = self.robot();
        let compiled = robot.generated(f).ok();
        let engine = if compiled.is_some() {
            Engine::Generated
        } else {
            Engine::Poe
        };
        let kin = robot.kinematics(engine, f).map_err(errors::eval_error)?;
        let angles = poekin_model::ir::fold::trig_angles(robot.model(), f, &[vec![0.0; self.n()]]);
        let lanes = compiled.filter(|_| angles.first().is_some_and(|a| a.len() >= 2));
        let _ = cell.set(FrameKin { engine, kin, lanes });
        Ok(cell.get().expect("set just above"))
    }

    /// `q` checked: a batch of joint vectors (data, batch length or None for one).
    pub(crate) fn joint_vectors<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        name: &str,
    ) -> PyResult<(arrays::Floats<'py>, Option<usize>)> {
        let a = float_array(q, name)?;
        let n = self.n();
        let batch = arrays::batch_of_vectors(&a, n, name, || {
            format!("joint values in the order {}", self.joint_list())
        })?;
        arrays::check_finite(a.as_slice(), n, batch.is_some(), name)?;
        Ok((a, batch))
    }

    fn joint_list(&self) -> String {
        self.robot()
            .model()
            .joints
            .iter()
            .map(|j| j.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[pymethods]
impl Robot {
    /// Loads and validates a spec file (TOML). Raises `poekin.SpecError` (with `path`,
    /// `line`, `column`) for a spec that does not parse or validate.
    #[staticmethod]
    fn from_spec(py: Python<'_>, path: PathBuf) -> PyResult<Robot> {
        let src =
            poekin_model::SpecSource::read(&path).map_err(|e| errors::spec_error(py, &e, false))?;
        Robot::load(py, src.text, src.name, false)
    }

    /// Validates spec text; `name` names it in error messages (default `<string>`).
    #[staticmethod]
    #[pyo3(signature = (text, name=None))]
    fn from_toml(py: Python<'_>, text: String, name: Option<String>) -> PyResult<Robot> {
        Robot::load(py, text, name.unwrap_or_else(|| "<string>".into()), true)
    }

    /// Imports a URDF file: the chain from `base` (default: the root link) to each of `tips`
    /// (default: every leaf link), as `poekin import urdf` does. Raises
    /// `poekin.RobotFileError` naming the file, line, column and element.
    #[staticmethod]
    #[pyo3(signature = (path, base=None, tips=None))]
    fn from_urdf(
        py: Python<'_>,
        path: PathBuf,
        base: Option<String>,
        tips: Option<Vec<String>>,
    ) -> PyResult<Robot> {
        let opts = poekin::import::urdf::UrdfOptions {
            base,
            tips: tips.unwrap_or_default(),
        };
        let text = poekin::import::urdf::import_file(&path, &opts)
            .map_err(|e| errors::import_error(py, &e))?;
        Robot::load(py, text, format!("{} (imported)", path.display()), false)
    }

    /// Imports a dVRK arm configuration (e.g. `PSM.json`), optionally with a tool file, as
    /// `poekin import dvrk` does. `ideal_angles` reads every alpha, theta and revolute offset
    /// of exactly ±1.5708 as ±pi/2 (the dVRK console does so for alpha only).
    #[staticmethod]
    #[pyo3(signature = (arm_json, tool_json=None, ideal_angles=false))]
    fn from_dvrk(
        py: Python<'_>,
        arm_json: PathBuf,
        tool_json: Option<PathBuf>,
        ideal_angles: bool,
    ) -> PyResult<Robot> {
        use poekin::import::dvrk;
        let read = |p: &PathBuf| dvrk::Source::read(p).map_err(|e| errors::import_error(py, &e));
        let arm = read(&arm_json)?;
        let tool = tool_json.as_ref().map(read).transpose()?;
        let opts = dvrk::Options {
            ideal_angles,
            ..Default::default()
        };
        let imported =
            dvrk::import(&arm, tool.as_ref(), &opts).map_err(|e| errors::import_error(py, &e))?;
        let name = match &tool_json {
            Some(t) => format!("{} + {} (imported)", arm_json.display(), t.display()),
            None => format!("{} (imported)", arm_json.display()),
        };
        Robot::load(py, imported.toml, name, false)
    }

    /// A robot shipped with poekin, by name (`poekin.shipped_robots()`: `psm`,
    /// `psm_classic`, the dVRK arms `ecm`, `ecm_si`, `mtml`, `mtmr`, `psm_si`, ...); it runs
    /// on the code generated from its spec.
    #[staticmethod]
    fn shipped(py: Python<'_>, name: &str) -> PyResult<Robot> {
        let c = poekin::generated::by_robot(name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "no shipped robot {name:?}; shipped: {}",
                shipped_names().join(", ")
            ))
        })?;
        Robot::load(py, c.spec_text.to_string(), c.spec_path.to_string(), false)
    }

    /// For pickling: the robot from its spec text.
    #[staticmethod]
    fn _from_state(py: Python<'_>, text: String, file: String, from_text: bool) -> PyResult<Robot> {
        Robot::load(py, text, file, from_text)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let ctor = slf.get_type().getattr("_from_state")?;
        let args = (
            me.inner.spec_text.clone(),
            me.inner.file.clone(),
            me.inner.from_text,
        );
        PyTuple::new(py, [ctor.into_any(), args.into_pyobject(py)?.into_any()])
    }

    fn __repr__(&self) -> String {
        let m = self.robot().model();
        format!(
            "Robot({:?}, dof={}, frames={}, default_frame={:?})",
            m.robot,
            m.dof(),
            m.frames.len(),
            m.frames[m.default_frame].name
        )
    }

    /// The spec's robot name.
    #[getter]
    fn name(&self) -> String {
        self.robot().model().robot.clone()
    }

    /// The spec file (or the name given to `from_toml`).
    #[getter]
    fn file(&self) -> String {
        self.inner.file.clone()
    }

    /// The spec text (TOML).
    #[getter]
    fn spec(&self) -> String {
        self.inner.spec_text.clone()
    }

    /// Number of joints, the length of q.
    #[getter]
    fn dof(&self) -> usize {
        self.robot().dof()
    }

    /// Joint names, in joint-vector order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.robot()
            .model()
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    /// Frame names, in index order.
    #[getter]
    fn frames(&self) -> Vec<String> {
        self.robot()
            .model()
            .frames
            .iter()
            .map(|f| f.name.clone())
            .collect()
    }

    /// The frame `frame=None` means.
    #[getter]
    fn default_frame(&self) -> String {
        let m = self.robot().model();
        m.frames[m.default_frame].name.clone()
    }

    /// Lower joint limits (rad or m), shape (n,); -inf for a continuous joint.
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .robot()
            .model()
            .joints
            .iter()
            .map(|j| j.lower)
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Upper joint limits (rad or m), shape (n,); inf for a continuous joint.
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .robot()
            .model()
            .joints
            .iter()
            .map(|j| j.upper)
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Whether the spec has a `[dynamics]` section (inverse dynamics and friends).
    #[getter]
    fn has_dynamics(&self) -> bool {
        self.robot().model().dynamics.is_some()
    }

    /// Which engine evaluates `frame`: "generated" (the code generated from this exact spec)
    /// or "poe" (the runtime product of exponentials).
    #[pyo3(signature = (frame=None))]
    fn engine(&self, frame: Option<&Bound<'_, PyAny>>) -> PyResult<&'static str> {
        let f = self.frame_index(frame)?;
        Ok(self.kin(f)?.engine.as_str())
    }

    /// Pose of `frame` (default: the spec's default frame) in the base frame: `q` of shape
    /// (n,) gives a (4, 4) array, (N, n) gives (N, 4, 4). Translation in m.
    ///
    /// `out`: a C-contiguous float64 array of the result's shape to write into (then
    /// returned); `threads`: threads for a batch (default: all cores from 8192
    /// configurations, else 1). The GIL is released for batches.
    #[pyo3(signature = (q, frame=None, *, out=None, threads=None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::kinematics::fk(self, py, q, frame, out, threads)
    }

    /// Jacobian of `frame`: `kind="space"` (6×n, twist `[omega; v]` in the base frame),
    /// `"body"` (6×n, in the frame itself) or `"analytic"` (3×n, velocity of the frame's
    /// origin in base axes, m/s); `order="v_omega"` puts the linear rows first (as crtk and
    /// the dVRK report them). Batches as `fk`: (N, n) gives (N, 6, n).
    #[pyo3(signature = (q, frame=None, kind="space", order="omega_v", *, out=None, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&Bound<'py, PyAny>>,
        kind: &str,
        order: &str,
        out: Option<&Bound<'py, PyAny>>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::kinematics::jacobian(self, py, q, frame, kind, order, out, threads)
    }

    /// Pose and Jacobian in one call (cheaper than both): a tuple `(T, J)` with the shapes
    /// of `fk` and `jacobian`. `out`: a tuple `(T_out, J_out)` of two C-contiguous float64
    /// arrays of those shapes to write into (then returned), as `fk`'s `out`.
    #[pyo3(signature = (q, frame=None, kind="space", order="omega_v", *, out=None, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn fk_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&Bound<'py, PyAny>>,
        kind: &str,
        order: &str,
        out: Option<&Bound<'py, PyAny>>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        crate::kinematics::fk_jacobian(self, py, q, frame, kind, order, out, threads)
    }

    /// Inverse kinematics of `frame` for `target` (a (4, 4) pose in the base frame, m, or a
    /// batch (N, 4, 4)); see `poekin.IkResult` for what comes back.
    ///
    /// `method`: "auto" (the closed form where the spec has the PSM structure, else "dls"),
    /// "closed_form", "dls" (damped least squares on the full pose, with random restarts) or
    /// "gd" (the original work's position-only gradient descent). `q0`: the seed, (n,) or one
    /// per target (N, n), within the joint limits (default: the middle of the limits); the
    /// closed form returns the solution nearest it.
    #[pyo3(signature = (target, q0=None, method="auto", frame=None, *, max_iterations=None, restarts=None, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
        q0: Option<&Bound<'py, PyAny>>,
        method: &str,
        frame: Option<&Bound<'py, PyAny>>,
        max_iterations: Option<usize>,
        restarts: Option<usize>,
        threads: Option<usize>,
    ) -> PyResult<Py<crate::ik::IkResult>> {
        let f = self.frame_index(frame)?;
        let opts = crate::ik::Options {
            method: method.to_string(),
            max_iterations,
            restarts,
        };
        crate::ik::solve(py, self, f, target, q0, &opts, threads)
    }

    /// Joint torques (N m, or N for a prismatic joint) `tau = M(q) qdd + c(q, qd) + g(q)`
    /// plus friction and armature, by recursive Newton-Euler; (n,) each, or batches (N, n).
    #[pyo3(signature = (q, qd, qdd, *, threads=None))]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::dynamics::evaluate(py, self, crate::dynamics::What::Tau, [q, qd, qdd], threads)
    }

    /// The joint-torque regressor `Y(q, qd, qdd)` (n × p): `inverse_dynamics = Y @
    /// dynamics_parameters`; batches (N, n, p).
    #[pyo3(signature = (q, qd, qdd, *, threads=None))]
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::dynamics::evaluate(
            py,
            self,
            crate::dynamics::What::Regressor,
            [q, qd, qdd],
            threads,
        )
    }

    /// The gravity torques `g(q)` (n,); batches (N, n).
    #[pyo3(signature = (q, *, threads=None))]
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::dynamics::evaluate(py, self, crate::dynamics::What::Gravity, [q, q, q], threads)
    }

    /// The joint-space mass matrix `M(q)` (n × n, symmetric positive definite); batches
    /// (N, n, n).
    #[pyo3(signature = (q, *, threads=None))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::dynamics::evaluate(py, self, crate::dynamics::What::Mass, [q, q, q], threads)
    }

    /// The dynamics parameters of the spec (p,), in the order of `dynamics_parameter_names`.
    #[getter]
    fn dynamics_parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let d = crate::dynamics::model(self)?;
        Ok(PyArray1::from_slice(py, d.parameters().as_slice()))
    }

    /// Names of the dynamics parameters (`link.m`, `link.mx`, ..., friction, armature).
    #[getter]
    fn dynamics_parameter_names(&self) -> PyResult<Vec<String>> {
        Ok(crate::dynamics::model(self)?.parameter_names().to_vec())
    }
}

fn shipped_names() -> Vec<&'static str> {
    poekin::generated::ALL.iter().map(|c| c.robot).collect()
}

/// Names of the robots shipped with poekin (`Robot.shipped(name)`), which run on their
/// generated code.
#[pyfunction]
pub(crate) fn shipped_robots() -> Vec<&'static str> {
    shipped_names()
}

/// The array of `v` (owned) with `shape`, for the other modules.
pub(crate) fn array<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    Ok(arrays::to_array(py, v, shape)?.into_any())
}
