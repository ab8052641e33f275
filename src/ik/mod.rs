//! Inverse kinematics: the original work's gradient descent, a damped-least-squares /
//! Levenberg–Marquardt solver on the full pose, and the closed-form solution of the PSM.
//!
//! Everything runs over the [`Kinematics`] trait of the kinematics core (FK and space Jacobian
//! of one frame plus the joint limits), whichever engine implements it: the runtime PoE
//! ([`PoeKinematics`], any spec), the generated code ([`GeneratedKinematics`]), or a user's
//! own. [`Ik`] owns a kinematics, the
//! preallocated workspaces and (where the structure allows it) a [`ClosedForm`] solver;
//! [`Ik::solve`] takes a [`Method`] and a target pose.
//!
//! ```
//! use poekin::ik::{Ik, Method};
//! use poekin::Robot;
//!
//! let psm = Robot::from_file("psm-spec/psm-classic.toml")?;
//! let mut ik = Ik::for_robot(&psm, psm.frame(None)?)?;
//! let q = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5];
//! let target = psm.fk(psm.frame(None)?, &q)?;
//! let r = ik.solve(&Method::ClosedForm, &target, None)?;
//! assert!(r.converged && r.position_error < 1e-9 && r.orientation_error < 1e-9);
//! let r = ik.solve(&Method::dls(), &target, Some(&[0.0, 0.0, 0.1, 0.0, 0.0, 0.0]))?;
//! assert!(r.converged);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Conventions: poses 4×4 in the base frame, m and rad; twists `[omega; v]`. Every solver
//! that enforces limits returns a q within them; a failure is a result with
//! `converged = false` and a [`Failure`] reason, never a hang or a panic. Bad targets (NaN,
//! infinity, a rotation block that is not orthonormal) are [`IkError`]s.

mod atan;
pub mod closed_form;
pub mod dls;
pub mod gd;
pub mod log;

use std::fmt;

use nalgebra::{Matrix3, Matrix4, Vector3};

pub use crate::sample::SplitMix64;
pub use closed_form::ClosedForm;
pub use dls::{Damping, DlsOptions};
pub use gd::GdOptions;

use crate::error::EvalError;
use crate::kinematics::{Engine, GeneratedKinematics, Kinematics, PoeKinematics, Robot};

/// Why a solve did not converge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Failure {
    /// The target is outside the workspace (closed form: no solution, or only with the
    /// insertion out of its range; any method: farther than the sampled workspace bound).
    Unreachable,
    /// Solutions exist only outside the joint limits, or the solver stalled with a joint
    /// pinned at a limit.
    JointLimits,
    /// The solver stalled at a singular configuration (rank-deficient Jacobian), or the closed
    /// form met a degenerate configuration.
    Singular,
    /// The iteration cap was reached.
    IterationCap,
    /// The wall-time cap was reached.
    TimeLimit,
    /// The numeric solver stalled at a local minimum of the error with a full-rank Jacobian.
    LocalMinimum,
}

impl Failure {
    /// Short snake_case name (used in JSON output).
    pub fn as_str(self) -> &'static str {
        match self {
            Failure::Unreachable => "unreachable",
            Failure::JointLimits => "joint_limits",
            Failure::Singular => "singular",
            Failure::IterationCap => "iteration_cap",
            Failure::TimeLimit => "time_limit",
            Failure::LocalMinimum => "local_minimum",
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The outcome of one solve.
#[derive(Debug, Clone, PartialEq)]
pub struct IkResult {
    /// Joint values (rad, m); within the limits unless the method was told to ignore them.
    pub q: Vec<f64>,
    /// Whether the method's own criterion was met (full pose within tolerance; position only
    /// for gradient descent).
    pub converged: bool,
    /// Linear solves / gradient steps taken, over all restarts (0 for the closed form, unless
    /// it handed over to DLS at a degenerate configuration).
    pub iterations: usize,
    /// `|p_target - p(q)|` (m).
    pub position_error: f64,
    /// Angle of `R(q)^T R_target` (rad).
    pub orientation_error: f64,
    /// Why not, when `converged` is false.
    pub reason: Option<Failure>,
}

impl IkResult {
    /// Whether every entry of `q` lies within `[lower, upper]`.
    pub fn within(&self, lower: &[f64], upper: &[f64]) -> bool {
        within_limits(&self.q, lower, upper)
    }
}

/// Whether `q` lies within `[lower, upper]` entry by entry.
pub fn within_limits(q: &[f64], lower: &[f64], upper: &[f64]) -> bool {
    q.iter()
        .zip(lower.iter().zip(upper))
        .all(|(x, (l, u))| *x >= *l && *x <= *u)
}

/// Why a solve was refused (bad input or a method the kinematics does not support).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// The target has a NaN or infinite entry.
    #[error("target pose has a NaN or infinite entry at row {row}, column {col}")]
    NotFinite {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
    },
    /// The target is not a rigid transform.
    #[error("target is not a rigid transform: {0}")]
    NotRigid(String),
    /// q0 has the wrong length or a non-finite entry.
    #[error("q0: {0}")]
    BadQ0(String),
    /// The closed form is not available for this spec/frame (the reason says why).
    #[error("closed-form IK unavailable: {0}")]
    Unsupported(String),
    /// Frame lookup and similar evaluation errors.
    #[error(transparent)]
    Eval(#[from] EvalError),
}

/// Largest accepted `|R^T R - I|` entry of a target's rotation block. Targets within it are
/// re-orthonormalised before solving (so printed matrices with 7+ digits are accepted).
pub const TARGET_ORTHO_TOL: f64 = 1e-6;

/// Validates a target pose: finite, bottom row `0 0 0 1` (within 1e-9), rotation block
/// orthonormal within [`TARGET_ORTHO_TOL`] with det +1. Returns it with the rotation projected
/// onto SO(3).
pub fn check_target(t: &Matrix4<f64>) -> Result<Matrix4<f64>, IkError> {
    // One branch-free pass (`x - x` is 0 for a finite x, NaN for NaN and infinities; every
    // closed-form solve validates its target); the entry is located only on failure.
    #[allow(clippy::eq_op)] // `x - x` is the test, not a mistake (see above).
    let nonfinite = t.iter().fold(0.0, |acc, x| acc + (x - x));
    if nonfinite != 0.0 {
        for row in 0..4 {
            for col in 0..4 {
                if !t[(row, col)].is_finite() {
                    return Err(IkError::NotFinite { row, col });
                }
            }
        }
    }
    let bottom = [t[(3, 0)], t[(3, 1)], t[(3, 2)], t[(3, 3)]];
    if bottom
        .iter()
        .zip([0.0, 0.0, 0.0, 1.0])
        .any(|(a, b)| (a - b).abs() > 1e-9)
    {
        return Err(IkError::NotRigid(format!(
            "bottom row must be [0, 0, 0, 1], found {bottom:?}"
        )));
    }
    let mut r: Matrix3<f64> = t.fixed_view::<3, 3>(0, 0).into_owned();
    let err = ortho_error(&r);
    if err > TARGET_ORTHO_TOL {
        return Err(IkError::NotRigid(format!(
            "rotation block is not orthonormal: max |R^T R - I| = {err:.3e} > {TARGET_ORTHO_TOL:e}"
        )));
    }
    if r.determinant() <= 0.0 {
        return Err(IkError::NotRigid(
            "rotation block has det -1 (a reflection)".into(),
        ));
    }
    // Polar projection by Newton steps R <- (R + R^-T) / 2 (quadratic convergence); a
    // rotation already orthonormal to rounding is left as it is.
    let mut e = err;
    let mut k = 0;
    while e > 1e-14 && k < 8 {
        let Some(inv) = r.try_inverse() else { break };
        r = (r + inv.transpose()) * 0.5;
        e = ortho_error(&r);
        k += 1;
    }
    let mut out = *t;
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    out[(3, 0)] = 0.0;
    out[(3, 1)] = 0.0;
    out[(3, 2)] = 0.0;
    out[(3, 3)] = 1.0;
    Ok(out)
}

/// `max |R^T R - I|` over its entries, from the six distinct ones (it is symmetric): the
/// column dot products (every solve validates its target, so this is on the IK's hot path).
fn ortho_error(r: &Matrix3<f64>) -> f64 {
    let (a, b, c) = (r.column(0), r.column(1), r.column(2));
    let e = [
        a.dot(&a) - 1.0,
        b.dot(&b) - 1.0,
        c.dot(&c) - 1.0,
        a.dot(&b),
        a.dot(&c),
        b.dot(&c),
    ];
    e.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

/// A solver and its options.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Closed form (the PSM's RCM structure); the solution nearest q0 (where the solutions
    /// form a continuum, the member nearest q0). Should the construction fail at or near a
    /// degenerate configuration, DLS (default options) takes over from the closed form's
    /// nearest candidate; such a result has `iterations > 0`.
    ClosedForm,
    /// Damped least squares / Levenberg–Marquardt on the full pose.
    Dls(DlsOptions),
    /// The original work's position-only Jacobian-transpose gradient descent.
    GradientDescent(GdOptions),
}

impl Method {
    /// DLS/LM with default options.
    pub fn dls() -> Method {
        Method::Dls(DlsOptions::default())
    }

    /// Gradient descent with the original work's parameters (and an iteration cap).
    pub fn gd() -> Method {
        Method::GradientDescent(GdOptions::default())
    }
}

/// Preallocated buffers of the numeric solvers (sized once for the dof).
#[derive(Debug, Clone)]
pub(crate) struct Workspace {
    pub q: Vec<f64>,
    pub q_try: Vec<f64>,
    pub best: Vec<f64>,
    pub jac: Vec<[f64; 6]>,
    pub jac_try: Vec<[f64; 6]>,
    pub jb: Vec<[f64; 6]>,
    pub g: Vec<f64>,
    pub free: Vec<usize>,
    /// The closed form's buffers.
    pub cf: closed_form::Scratch,
}

impl Workspace {
    pub(crate) fn new(n: usize) -> Workspace {
        Workspace {
            q: vec![0.0; n],
            q_try: vec![0.0; n],
            best: vec![0.0; n],
            jac: vec![[0.0; 6]; n],
            jac_try: vec![[0.0; 6]; n],
            jb: vec![[0.0; 6]; n],
            g: vec![0.0; n],
            free: Vec::with_capacity(n),
            cf: closed_form::Scratch::default(),
        }
    }
}

/// A bounding sphere of the frame's reachable positions, sampled once (see [`Ik::reach`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// Centre (m, base frame).
    pub centre: Vector3<f64>,
    /// Largest sampled distance from the centre (m).
    pub radius: f64,
}

impl Reach {
    /// Margin factor applied to the sampled radius before a target is called unreachable.
    pub const MARGIN: f64 = 1.25;

    /// Whether `p` is treated as out of reach: farther from the centre than
    /// `MARGIN * radius + 1 mm` of the sampled radius (a heuristic with a margin, not a proof).
    pub fn excludes(&self, p: &Vector3<f64>) -> bool {
        (p - self.centre).norm() > Self::MARGIN * self.radius + 1e-3
    }

    /// Samples `fk` at every corner of the limit box (up to 2^10) and at `samples` seeded
    /// random configurations within the limits.
    pub fn sample<K: Kinematics + ?Sized>(kin: &K, samples: usize) -> Reach {
        let n = kin.dof();
        let (lo, hi) = (kin.lower(), kin.upper());
        let mut q = vec![0.0; n];
        let mut pts = Vec::new();
        let corners = if n <= 10 { 1usize << n } else { 0 };
        for c in 0..corners {
            for (i, x) in q.iter_mut().enumerate() {
                let (l, h) = crate::sample::sampling_range(lo[i], hi[i]);
                *x = if c >> i & 1 == 1 { h } else { l };
            }
            pts.push(translation(&kin.fk(&q)));
        }
        let mut rng = SplitMix64(0x5eed);
        for _ in 0..samples {
            rng.fill_within(lo, hi, &mut q);
            pts.push(translation(&kin.fk(&q)));
        }
        let centre = pts.iter().fold(Vector3::zeros(), |a, p| a + p) / pts.len().max(1) as f64;
        let radius = pts.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max);
        Reach { centre, radius }
    }
}

pub(crate) fn translation(t: &Matrix4<f64>) -> Vector3<f64> {
    Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)])
}

/// Projects `q` into `[lo, hi]` joint by joint.
#[inline]
pub(crate) fn clamp_into(q: &mut [f64], lo: &[f64], hi: &[f64]) {
    for ((x, l), u) in q.iter_mut().zip(lo).zip(hi) {
        *x = x.clamp(*l, *u);
    }
}

/// The default q0: the middle of every joint's range (0 for a continuous joint).
pub fn mid_limits(lower: &[f64], upper: &[f64]) -> Vec<f64> {
    lower
        .iter()
        .zip(upper)
        .map(|(l, u)| {
            let (l, u) = crate::sample::sampling_range(*l, *u);
            0.5 * (l + u)
        })
        .collect()
}

/// An IK solver over a [`Kinematics`]: workspaces, the workspace bound and (where available)
/// the closed form. Not thread-safe by design (`&mut self`): give each thread its own.
#[derive(Debug, Clone)]
pub struct Ik<K: Kinematics> {
    kin: K,
    closed: Result<ClosedForm, String>,
    reach: Reach,
    ws: Workspace,
    mid: Vec<f64>,
}

impl Ik<PoeKinematics> {
    /// The solver for `frame` of `robot` through the runtime PoE engine, with the closed form
    /// attached when the spec has the PSM structure (see [`ClosedForm::new`]).
    pub fn for_robot(robot: &Robot, frame: usize) -> Result<Ik<PoeKinematics>, IkError> {
        Ok(Ik::for_model(robot, frame, robot.poe(frame)?.clone()))
    }
}

impl Ik<GeneratedKinematics> {
    /// The solver for `frame` of `robot` through its compiled-in generated code (the fast
    /// path), with the closed form attached when available. An error unless poekin has code
    /// compiled in from exactly the spec text `robot` was loaded from (see
    /// [`Robot::generated`]), so an edited spec never runs on stale generated kinematics.
    pub fn for_generated(robot: &Robot, frame: usize) -> Result<Ik<GeneratedKinematics>, IkError> {
        let compiled = robot.generated(frame)?;
        Ok(Ik::for_model(
            robot,
            frame,
            GeneratedKinematics::of_checked(compiled, frame),
        ))
    }
}

impl Ik<Box<dyn Kinematics + Send + Sync>> {
    /// The solver for `frame` of `robot` through the engine `engine` (see
    /// [`Robot::kinematics`]), with the closed form attached when available.
    pub fn for_engine(
        robot: &Robot,
        engine: Engine,
        frame: usize,
    ) -> Result<Ik<Box<dyn Kinematics + Send + Sync>>, IkError> {
        Ok(Ik::for_model(
            robot,
            frame,
            robot.kinematics(engine, frame)?,
        ))
    }
}

impl<K: Kinematics> Ik<K> {
    /// The solver over `kin` (which must evaluate `frame` of `robot`), with the closed form of
    /// that frame attached when the spec has the PSM structure.
    pub fn for_model(robot: &Robot, frame: usize, kin: K) -> Ik<K> {
        let mut ik = Ik::new(kin);
        ik.closed = ClosedForm::new(robot.model(), frame).map_err(|e| match e {
            IkError::Unsupported(m) => m,
            other => other.to_string(),
        });
        ik
    }
}

impl<K: Kinematics> Ik<K> {
    /// A solver without closed form (attach one with [`Ik::with_closed_form`]). Samples the
    /// workspace bound (about 4000 FK evaluations).
    pub fn new(kin: K) -> Ik<K> {
        let reach = Reach::sample(&kin, 4096);
        let ws = Workspace::new(kin.dof());
        let mid = default_q0(&kin);
        Ik {
            kin,
            closed: Err("no closed form attached to this solver".into()),
            reach,
            ws,
            mid,
        }
    }

    /// Attaches a closed-form solver (built for the same frame of the same model).
    pub fn with_closed_form(mut self, closed: ClosedForm) -> Ik<K> {
        self.closed = Ok(closed);
        self
    }

    /// The kinematics.
    pub fn kinematics(&self) -> &K {
        &self.kin
    }

    /// The closed form, or why it is unavailable.
    pub fn closed_form(&self) -> Result<&ClosedForm, &str> {
        self.closed.as_ref().map_err(|s| s.as_str())
    }

    /// The sampled workspace bound used to call far targets unreachable without iterating.
    pub fn reach(&self) -> Reach {
        self.reach
    }

    /// The default q0: the middle of the limits for the joints that move the frame, 0
    /// (clamped into the limits) for those that do not (the PSM jaw for frame `tool`).
    pub fn default_q0(&self) -> Vec<f64> {
        self.mid.clone()
    }

    /// Solves for `target` (4×4, base frame) from `q0` (default: [`Ik::default_q0`]).
    pub fn solve(
        &mut self,
        method: &Method,
        target: &Matrix4<f64>,
        q0: Option<&[f64]>,
    ) -> Result<IkResult, IkError> {
        let target = check_target(target)?;
        let q0 = check_q0(self.kin.dof(), &self.mid, q0)?;
        Ok(match method {
            Method::ClosedForm => {
                let cf = self
                    .closed
                    .as_ref()
                    .map_err(|m| IkError::Unsupported(m.clone()))?;
                let (mut r, seed) = cf.solve_or_handover(&self.kin, &target, q0, &mut self.ws.cf);
                if !r.converged && self.reach.excludes(&translation(&target)) {
                    // Far outside the workspace, whatever the geometry says of the branch.
                    r.reason = Some(Failure::Unreachable);
                } else if let Some(seed) = seed {
                    // At or near a degenerate configuration the closed form could not close
                    // the solution: hand over to DLS from its nearest candidate.
                    let o = DlsOptions::default();
                    let d = dls::solve(&self.kin, &mut self.ws, &o, &self.reach, &target, &seed);
                    if d.converged {
                        r = d;
                    } else {
                        r.iterations = d.iterations;
                    }
                }
                r
            }
            Method::Dls(opts) => {
                let seed = match &self.closed {
                    Ok(cf) if opts.closed_form_seed => {
                        let (r, _) = cf.solve_or_handover(&self.kin, &target, q0, &mut self.ws.cf);
                        r.converged.then_some(r.q)
                    }
                    _ => None,
                };
                let start = seed.as_deref().unwrap_or(q0);
                dls::solve(&self.kin, &mut self.ws, opts, &self.reach, &target, start)
            }
            Method::GradientDescent(opts) => {
                gd::solve(&self.kin, &mut self.ws, opts, &self.reach, &target, q0)
            }
        })
    }

    /// Every closed-form solution within the limits, nearest to `q0` first (empty when the
    /// target is unreachable within the limits).
    pub fn solve_all(
        &mut self,
        target: &Matrix4<f64>,
        q0: Option<&[f64]>,
    ) -> Result<Vec<Vec<f64>>, IkError> {
        let target = check_target(target)?;
        let q0 = check_q0(self.kin.dof(), &self.mid, q0)?;
        let cf = self
            .closed
            .as_ref()
            .map_err(|m| IkError::Unsupported(m.clone()))?;
        Ok(cf.solve_all(&self.kin, &target, q0).solutions)
    }
}

/// Middle of the limits, and 0 clamped into the limits for joints whose Jacobian column is
/// zero at a few sampled configurations (joints that do not move the frame).
fn default_q0<K: Kinematics + ?Sized>(kin: &K) -> Vec<f64> {
    let (lo, hi) = (kin.lower(), kin.upper());
    let mut q0 = mid_limits(lo, hi);
    let mut moves = vec![false; kin.dof()];
    let mut j = vec![[0.0; 6]; kin.dof()];
    let mut q = q0.clone();
    let mut rng = SplitMix64(0xd0f);
    for k in 0..4 {
        if k > 0 {
            rng.fill_within(lo, hi, &mut q);
        }
        kin.fk_jacobian(&q, &mut j);
        for (m, c) in moves.iter_mut().zip(&j) {
            *m |= c.iter().any(|x| *x != 0.0);
        }
    }
    for (i, m) in moves.iter().enumerate() {
        if !m {
            q0[i] = 0.0f64.clamp(lo[i], hi[i]);
        }
    }
    q0
}

/// q0 (checked: length, finite) or the default.
fn check_q0<'a>(dof: usize, mid: &'a [f64], q0: Option<&'a [f64]>) -> Result<&'a [f64], IkError> {
    let Some(q) = q0 else { return Ok(mid) };
    if q.len() != dof {
        return Err(IkError::BadQ0(format!(
            "expected {dof} joint values, got {}",
            q.len()
        )));
    }
    if let Some(i) = q.iter().position(|x| !x.is_finite()) {
        return Err(IkError::BadQ0(format!("q0[{i}] is not finite: {}", q[i])));
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_are_validated() {
        let mut t = Matrix4::identity();
        assert!(check_target(&t).is_ok());
        t[(1, 2)] = f64::NAN;
        assert_eq!(check_target(&t), Err(IkError::NotFinite { row: 1, col: 2 }));
        let mut t = Matrix4::identity();
        t[(0, 0)] = 1.1;
        assert!(matches!(check_target(&t), Err(IkError::NotRigid(_))));
        let mut t = Matrix4::identity();
        t[(0, 0)] = -1.0;
        assert!(matches!(check_target(&t), Err(IkError::NotRigid(_))));
        let mut t = Matrix4::identity();
        t[(0, 1)] = 1e-7;
        let c = check_target(&t).unwrap();
        let r = c.fixed_view::<3, 3>(0, 0);
        assert!((r.transpose() * r - Matrix3::identity()).abs().max() <= 1e-14);
    }

    #[test]
    fn ortho_error_is_the_largest_entry_of_rt_r_minus_i() {
        let mut rng = SplitMix64(5);
        for _ in 0..1000 {
            let r = Matrix3::from_fn(|_, _| 2.0 * rng.next_f64() - 1.0);
            let want = (r.transpose() * r - Matrix3::identity()).abs().max();
            assert_eq!(ortho_error(&r), want, "{r}");
        }
    }
}
