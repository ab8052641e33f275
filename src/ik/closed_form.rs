//! Closed-form IK of remote-centre-of-motion (RCM) arms such as the dVRK PSM, derived from
//! the model's screws (no PSM numbers are built in).
//!
//! Structure required (checked by [`ClosedForm::new`]): the frame's path is six groups of
//! screws, each driven by one joint with one gain, of kinds R R P R R R:
//!
//! 1. two revolute axes (u1, u2) meeting at a point C, the RCM; a group of parallel screws
//!    (the parallelogram's L_20, L_22, L_24 with gains +1, -1, +1) counts as one axis when its
//!    product is a pure rotation about one fixed axis, which is verified numerically;
//! 2. a prismatic insertion along d;
//! 3. a roll axis parallel to d through C (the shaft);
//! 4. a wrist-pitch axis perpendicular to the shaft, meeting it at the wrist point W0
//!    (W0 = C + lambda0 d at home);
//! 5. a wrist-yaw axis perpendicular to the wrist-pitch axis, their common normal (length a,
//!    from W0 to its foot Y0 on the yaw axis) starting on the shaft.
//!
//! Solution (rotations `R_k = rot(u_k, theta_k)` about the home axes; `R_T = R1 R2 R4 R5 R6
//! R_M`): the wrist-yaw axis and Y are fixed in the tool frame, so the target gives them; the
//! common normal lies in the plane of the yaw axis and C, perpendicular to the yaw axis, so
//! `W = Y ± a n`; `W - C = (lambda0 + theta3) R1 R2 d` gives the insertion (both signs) and,
//! by Paden–Kahan subproblem 2 on d, yaw and pitch; R4 R5 must map the wrist-yaw direction
//! and the common normal to their targets, so R4 u5 is their cross product and subproblem 1
//! gives roll, then wrist pitch (subproblem 2 on the wrist-yaw direction when a = 0);
//! subproblem 1 gives wrist yaw. Every branch and every 2π-shifted copy within the limits is
//! kept, checked by FK (pose error <= 1e-9; a candidate within 1e-6 that misses it through
//! rounding near the singularity is refined by a short LM run first) and sorted by distance
//! to q0. Where the construction degenerates (W = C, PSM insertion 0.0156 m; or the
//! wrist-yaw axis through C, e.g. wrist pitch 0 with the tool tip at the RCM) the solutions
//! form a continuum and the member nearest q0 is returned (`closed_form/degenerate.rs`);
//! should the construction still fail at or near such a configuration, [`super::Ik::solve`]
//! hands over to DLS. Joints that do not move the frame (the PSM jaw for frame `tool`) keep
//! q0's value, clamped into their limits.

//!
//! Cost: every angle is solved as its sine and cosine (one square root each; the rotations
//! applied to vectors, no matrix products, with a shortcut about coordinate axes), and a
//! branch whose sine and cosine put a joint outside its limits is dropped before its `atan2`;
//! so [`ClosedForm::solve`] makes one `atan2` per revolute joint of the branches within the
//! limits (5 on a typical PSM target), one FK check of the candidate nearest q0, and through
//! [`super::Ik::solve`] no heap allocation besides the returned `q`. What depends only on
//! the model is precomputed (the subproblems' fixed halves, `kernels`; which joints have a
//! single copy within their limits), and a candidate is six numbers until it is checked.
//!
//! Layout: `structure` (structure detection, [`ClosedForm::new`]), `construct` (the
//! analytic construction of the branches), `select` (nearest-first selection, FK
//! verification, failure reasons), `degenerate` (the two continua), `kernels` (the
//! subproblems with their fixed inputs precomputed).

use nalgebra::{Matrix4, Vector3};

use super::log::pose_error;
use super::{Failure, IkResult, Kinematics};

mod construct;
mod degenerate;
mod kernels;
mod select;
mod structure;

use structure::Axis;

/// Tolerance of the structural checks (m for distances, dimensionless for angles' cosines).
pub const STRUCTURE_TOL: f64 = 1e-9;
/// Largest pose error (m and rad) of an accepted solution, checked by FK.
pub const VERIFY_TOL: f64 = 1e-9;
/// Slack on the joint limits for computed values (then clamped into the limits and checked
/// by FK). Near a degenerate configuration rounding moves a solution at a limit by ~1e-7;
/// the clamped candidate is then polished within the limits, or rejected by the FK check.
const LIMIT_SLACK: f64 = 1e-6;
/// Below this distance (m) of the wrist point from C, or of the wrist-yaw axis from C, the
/// construction degenerates and the solutions are a continuum (handled by `degenerate`).
const DEGENERATE_TOL: f64 = 1e-12;
/// Below this distance (m), if the construction found nothing, a member of the continuum is
/// polished numerically (rounding near the degeneracy), and a failure hands over to DLS.
const NEAR_TOL: f64 = 1e-7;

/// The closed-form solver of one frame of a model with the RCM structure.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedForm {
    axes: [Axis; 6],
    c: Vector3<f64>,
    lambda0: f64,
    /// Ranges of `cos` of the angle between shaft and common normal that some wrist pitch
    /// within the limits produces (a slightly permissive prefilter).
    pitch_cos: Vec<(f64, f64)>,
    /// Sign of `u5 · (n0 × u6)` at home.
    s0: f64,
    n0: Vector3<f64>,
    a: f64,
    /// `1 / a` (0 when `a` is 0, where it is unused).
    inv_a: f64,
    /// The foot of the common normal on the wrist-yaw axis, the wrist-pitch and wrist-yaw
    /// directions at home, in the tool frame.
    y0_tool: Vector3<f64>,
    u5_tool: Vector3<f64>,
    u6_tool: Vector3<f64>,
    passive: Vec<usize>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Per axis: the sampling range of its joint (rad) and the joint's period `2π / |gain|`
    /// (unused for the insertion).
    turns: [(f64, f64, f64); 6],
    /// Per revolute axis with a range under a turn: the limit prefilter on sine and cosine
    /// (`structure::limit_arc`).
    arcs: [Option<[f64; 3]>; 6],
    /// Per axis: the joint range within which a computed value is its only copy
    /// (`Search::copies`' fast path): the insertion's limits, and the range of a revolute
    /// joint whose range (with twice the slack) is shorter than its period.
    single: [Option<(f64, f64)>; 6],
    /// The subproblems with fixed inputs: yaw and pitch mapping the insertion direction d
    /// onto the shaft; pitch `rot(u2) d`, roll `rot(u4) u5`, wrist pitch `rot(u5) u6`,
    /// wrist yaw `rot(u6) u5`.
    sp_shaft: kernels::Sp2,
    sp_pitch: kernels::Sp1,
    sp_roll: kernels::Sp1,
    sp_wrist_pitch: kernels::Sp1,
    sp_wrist_yaw: kernels::Sp1,
    /// The six axes' directions, for the rotations applied to vectors.
    dirs: [kernels::Dir; 6],
    /// `1 / gain` per axis (joint value from effective value by a multiplication).
    inv_gain: [f64; 6],
}

/// All closed-form solutions of one target.
#[derive(Debug, Clone, PartialEq)]
pub struct Solutions {
    /// Every verified solution within the limits, nearest to q0 first.
    pub solutions: Vec<Vec<f64>>,
    /// Why there is none (when `solutions` is empty).
    pub failure: Option<Failure>,
}

/// The buffers of a search, reused from solve to solve (kept by [`super::Ik`]) so that a
/// solve does not allocate besides its result.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    /// Solutions found, `dof` values each.
    found: Vec<f64>,
    /// Pose errors (m, rad) of `found`.
    errors: Vec<(f64, f64)>,
    /// Pose error (m + rad) and joint values of the candidate that came nearest without
    /// passing the check (within the limits): the seed of the numeric hand-over.
    nearest: Option<f64>,
    nearest_q: Vec<f64>,
    /// Scratch joint vector.
    buf: Vec<f64>,
    /// The candidates of a deferred search.
    pending: Vec<Pending>,
}

impl Scratch {
    fn clear(&mut self) {
        self.found.clear();
        self.errors.clear();
        self.nearest = None;
        self.nearest_q.clear();
        self.pending.clear();
    }
}

/// A candidate collected by a deferred search.
#[derive(Debug, Clone, Copy)]
struct Pending {
    /// Squared joint-space distance to q0 over the six axes' joints (the passive joints,
    /// the same in every candidate, left out).
    dist: f64,
    /// The values of the six axes' joints (yaw, pitch, insertion, roll, wrist pitch, wrist
    /// yaw).
    v: [f64; 6],
    /// Order of collection (breaks ties of `dist`).
    index: u32,
    /// The `emit` call it came from: its 2π copies share one pose.
    group: u32,
    /// Some value was outside the limits (within the slack) and clamped into them: not the
    /// pose of its group, checked on its own.
    clamped: bool,
}

/// Joint values of one axis: every 2π copy within the limits (at most 4).
#[derive(Clone, Copy)]
struct Copies {
    v: [f64; 4],
    n: usize,
    /// Bit i: `v[i]` was outside the limits (within the slack) and clamped into them.
    clamped: u8,
}

const NO_COPIES: Copies = Copies {
    v: [0.0; 4],
    n: 0,
    clamped: 0,
};

/// One search for the solutions of one target.
struct Search<'a, K: Kinematics + ?Sized> {
    cf: &'a ClosedForm,
    kin: &'a K,
    target: &'a Matrix4<f64>,
    q0: &'a [f64],
    /// q0's values of the six axes' joints.
    q0_axes: [f64; 6],
    /// Prune by the joint limits (otherwise: raw joint values, stop at the first solution).
    limits: bool,
    /// A degenerate configuration was met.
    degenerate: bool,
    /// A configuration near a degenerate one was met (rounding may defeat the construction).
    near: bool,
    /// Collecting candidates without the FK check (a family's members are exact by
    /// construction; the member finally kept is checked).
    probing: bool,
    /// Collect candidates unchecked, then FK-check them nearest to q0 first and keep the
    /// first that passes (`Search::check_nearest_first`); off in the degenerate families,
    /// which need every candidate checked as it is made.
    defer: bool,
    s: &'a mut Scratch,
}

/// What a search concluded (the solutions are in its [`Scratch`]).
struct Found {
    /// Index of the solution nearest q0.
    best: Option<usize>,
    failure: Option<Failure>,
    /// No solution, and a degenerate or nearly degenerate configuration was met.
    handover: bool,
}

impl ClosedForm {
    /// The remote centre of motion (m, base frame).
    pub fn rcm(&self) -> Vector3<f64> {
        self.c
    }

    /// Joint indices of yaw, pitch, insertion, roll, wrist pitch, wrist yaw (in that order).
    pub fn joints(&self) -> [usize; 6] {
        self.axes.map(|a| a.joint)
    }

    /// The insertion at which the wrist point reaches the RCM (the singularity).
    pub fn singular_insertion(&self) -> f64 {
        let a3 = &self.axes[2];
        (-self.lambda0 - a3.offset) / a3.gain
    }

    /// Length of the common normal of the wrist axes (m; 0.0091 on the PSM).
    pub fn wrist_offset(&self) -> f64 {
        self.a
    }

    /// The solution nearest `q0` as an [`IkResult`] (`iterations` = 0). Inputs are assumed
    /// validated (see [`super::Ik::solve`]). Where the solutions form a continuum (see the
    /// module documentation) it is the member nearest `q0`.
    pub fn solve<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        target: &Matrix4<f64>,
        q0: &[f64],
    ) -> IkResult {
        self.solve_or_handover(kin, target, q0, &mut Scratch::default())
            .0
    }

    /// [`ClosedForm::solve`] in the buffers `s`, and when it failed at or near a degenerate
    /// configuration, the seed for a numeric solver (the candidate that came nearest, or q0
    /// within the limits).
    pub(crate) fn solve_or_handover<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        target: &Matrix4<f64>,
        q0: &[f64],
        s: &mut Scratch,
    ) -> (IkResult, Option<Vec<f64>>) {
        let all = self.search(kin, target, q0, true, s);
        let dof = self.lower.len();
        let clamped = || -> Vec<f64> {
            q0.iter()
                .zip(self.lower.iter().zip(&self.upper))
                .map(|(x, (l, u))| x.clamp(*l, *u))
                .collect()
        };
        let (q, reason, (pe, oe)) = match all.best {
            Some(k) => (s.found[k * dof..(k + 1) * dof].to_vec(), None, s.errors[k]),
            None => {
                let q = clamped();
                let e = pose_error(&kin.fk(&q), target);
                (q, Some(all.failure.unwrap_or(Failure::Unreachable)), e)
            }
        };
        let seed = match (reason, all.handover) {
            (Some(_), true) if s.nearest.is_some() => Some(s.nearest_q.clone()),
            (Some(_), true) => Some(clamped()),
            _ => None,
        };
        let r = IkResult {
            q,
            converged: reason.is_none(),
            iterations: 0,
            position_error: pe,
            orientation_error: oe,
            reason,
        };
        (r, seed)
    }

    /// Every verified solution within the limits, nearest to `q0` first.
    pub fn solve_all<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        target: &Matrix4<f64>,
        q0: &[f64],
    ) -> Solutions {
        let mut s = Scratch::default();
        let out = self.search(kin, target, q0, false, &mut s);
        let dof = self.lower.len();
        let mut solutions: Vec<Vec<f64>> = match out.best {
            Some(_) => s.found.chunks_exact(dof).map(<[f64]>::to_vec).collect(),
            None => Vec::new(),
        };
        let dist = |q: &[f64]| -> f64 { q.iter().zip(q0).map(|(a, b)| (a - b) * (a - b)).sum() };
        solutions.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        Solutions {
            solutions,
            failure: out.failure,
        }
    }
}
