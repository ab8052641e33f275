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

use std::f64::consts::PI;

use nalgebra::{Matrix3, Matrix4, Vector3};
use poekin_codegen::model::{Gain, JointKind, Model};
use poekin_codegen::se3;

use super::log::{Angle, pose_error, rot, subproblem1_sc, subproblem2_sc, subproblem2_z};
use super::{Failure, IkError, IkResult, Kinematics, translation};

mod degenerate;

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

/// One effective joint of the six: `theta = gain * q[joint] + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Axis {
    pub joint: usize,
    pub gain: f64,
    pub offset: f64,
    /// Direction (revolute: axis; prismatic: translation direction).
    pub u: Vector3<f64>,
    /// A point on the axis (revolute).
    pub p: Vector3<f64>,
}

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
    y0_tool: Vector3<f64>,
    u6_tool: Vector3<f64>,
    rm: Matrix3<f64>,
    passive: Vec<usize>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Per axis: the sampling range of its joint (rad) and the joint's period `2π / |gain|`
    /// (unused for the insertion).
    turns: [(f64, f64, f64); 6],
}

/// All closed-form solutions of one target.
#[derive(Debug, Clone, PartialEq)]
pub struct Solutions {
    /// Every verified solution within the limits, nearest to q0 first.
    pub solutions: Vec<Vec<f64>>,
    /// Why there is none (when `solutions` is empty).
    pub failure: Option<Failure>,
}

fn unsupported<T>(msg: impl Into<String>) -> Result<T, IkError> {
    Err(IkError::Unsupported(msg.into()))
}

/// Closest points of two lines `(p1, u1)`, `(p2, u2)` (unit directions, not parallel).
fn closest(
    p1: &Vector3<f64>,
    u1: &Vector3<f64>,
    p2: &Vector3<f64>,
    u2: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let r = p2 - p1;
    let b = u1.dot(u2);
    let den = 1.0 - b * b;
    let (d1, d2) = (u1.dot(&r), u2.dot(&r));
    let s = (d1 - b * d2) / den;
    let t = (b * d1 - d2) / den;
    (p1 + u1 * s, p2 + u2 * t)
}

fn line_distance(x: &Vector3<f64>, p: &Vector3<f64>, u: &Vector3<f64>) -> f64 {
    let r = x - p;
    (r - u * u.dot(&r)).norm()
}

/// The value of a screw group of parallel revolute screws at joint value `q`.
fn group_transform(model: &Model, screws: &[usize], q: f64) -> Matrix4<f64> {
    let mut t = Matrix4::identity();
    for &i in screws {
        let s = &model.screws[i];
        let theta = s.offset + s.drive[0].gain * q;
        t *= se3::exp_screw(&s.omega, &s.v, theta);
    }
    t
}

/// The one axis a group of consecutive screws driven by one joint amounts to: for revolute
/// screws, parallel axes whose product is verified (within `tol`, at 9 joint values) to be one
/// rotation about a fixed axis.
pub(crate) fn effective_axis(
    model: &Model,
    screws: &[usize],
    name: &str,
    tol: f64,
) -> Result<Axis, IkError> {
    let first = &model.screws[screws[0]];
    let joint = first.drive[0].joint;
    let (lo, hi) = (model.joints[joint].lower, model.joints[joint].upper);
    if first.kind == JointKind::Prismatic {
        let mut dv = Vector3::zeros();
        let mut ov = Vector3::zeros();
        for &i in screws {
            let s = &model.screws[i];
            dv += s.v * s.drive[0].gain;
            ov += s.v * s.offset;
        }
        let g = dv.norm();
        if g < 1e-12 {
            return unsupported(format!("the {name} screws cancel out (no net translation)"));
        }
        let u = dv / g;
        if (ov - u * u.dot(&ov)).norm() > tol {
            return unsupported(format!(
                "the {name} offsets translate off the insertion direction"
            ));
        }
        return Ok(Axis {
            joint,
            gain: g,
            offset: u.dot(&ov),
            u,
            p: Vector3::zeros(),
        });
    }
    let u = first.omega;
    let (mut gain, mut offset) = (0.0, 0.0);
    for &i in screws {
        let s = &model.screws[i];
        let sigma = s.omega.dot(&u);
        if (s.omega - u * sigma).norm() > tol {
            return unsupported(format!(
                "the screws of the {name} group ({}) are not parallel",
                names(model, screws)
            ));
        }
        gain += sigma * s.drive[0].gain;
        offset += sigma * s.offset;
    }
    if gain.abs() < 1e-12 {
        return unsupported(format!(
            "the {name} group ({}) has no net rotation",
            names(model, screws)
        ));
    }
    if screws.len() == 1 {
        return Ok(Axis {
            joint,
            gain,
            offset,
            u,
            p: first.omega.cross(&first.v),
        });
    }
    // The group must be one rotation about a fixed axis: find the axis from the product at
    // net angle 1 rad, then check it at other joint values.
    let t = group_transform(model, screws, (1.0 - offset) / gain);
    let tr = translation(&t);
    if u.dot(&tr).abs() > tol {
        return unsupported(format!(
            "the {name} group ({}) is not a pure rotation (it translates along its axis)",
            names(model, screws)
        ));
    }
    let r = t.fixed_view::<3, 3>(0, 0).into_owned();
    let a = Matrix3::identity() - r + u * u.transpose();
    let Some(ainv) = a.try_inverse() else {
        return unsupported(format!("the {name} group axis cannot be found"));
    };
    let p = ainv * tr;
    for k in 0..=8 {
        let q = lo + (hi - lo) * k as f64 / 8.0;
        let th = gain * q + offset;
        let expect = se3::exp_screw(&u, &(-u.cross(&p)), th);
        let got = group_transform(model, screws, q);
        let d = (expect - got).abs().max();
        if d > tol {
            return unsupported(format!(
                "the {name} group ({}) is not one rotation about a fixed axis (off by {d:.2e} at q = {q})",
                names(model, screws)
            ));
        }
    }
    Ok(Axis {
        joint,
        gain,
        offset,
        u,
        p,
    })
}

/// The angle phi in [0, pi] between shaft and common normal is |theta5 + beta0| (mod 2π):
/// the cos ranges of the phi that wrist-pitch values within the limits produce.
fn pitch_cos_ranges(
    a5: &Axis,
    joint: &poekin_codegen::model::Joint,
    beta0: f64,
) -> Vec<(f64, f64)> {
    let (t1, t2) = (
        a5.gain * joint.lower + a5.offset + beta0,
        a5.gain * joint.upper + a5.offset + beta0,
    );
    let (a, b) = (t1.min(t2) - 1e-6, t1.max(t2) + 1e-6);
    if b - a >= 2.0 * PI {
        return vec![(-1.0, 1.0)];
    }
    let mut out = Vec::new();
    for k in -3..=3 {
        let sh = 2.0 * PI * k as f64;
        for (lo, hi) in [(a + sh, b + sh), (-(b + sh), -(a + sh))] {
            let (lo, hi) = (lo.max(0.0), hi.min(PI));
            if lo <= hi {
                out.push((hi.cos() - 1e-12, lo.cos() + 1e-12));
            }
        }
    }
    out
}

fn names(model: &Model, screws: &[usize]) -> String {
    screws
        .iter()
        .map(|&i| model.screws[i].name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

impl ClosedForm {
    /// Analyses `frame` of `model`; fails with [`IkError::Unsupported`] and the reason when
    /// the frame does not have the RCM structure described in the module documentation.
    pub fn new(model: &Model, frame: usize) -> Result<ClosedForm, IkError> {
        let Some(f) = model.frames.get(frame) else {
            return unsupported(format!("no frame #{frame}"));
        };
        let fname = &f.name;
        // Consecutive screws with the same drive form one group.
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut drives: Vec<&Vec<Gain>> = Vec::new();
        for &i in &f.path {
            let s = &model.screws[i];
            if s.drive.len() != 1 {
                return unsupported(format!(
                    "screw {:?} on the path of frame {fname:?} is driven by {} joints; the closed form needs one joint per axis",
                    s.name,
                    s.drive.len()
                ));
            }
            let same = groups.last().is_some()
                && drives
                    .last()
                    .is_some_and(|d| d[0].joint == s.drive[0].joint)
                && model.screws[*groups.last().unwrap().last().unwrap()].kind == s.kind;
            if same {
                groups.last_mut().unwrap().push(i);
            } else {
                groups.push(vec![i]);
                drives.push(&s.drive);
            }
        }
        let kinds: Vec<JointKind> = groups.iter().map(|g| model.screws[g[0]].kind).collect();
        use JointKind::{Prismatic as P, Revolute as R};
        let shape = || -> Result<ClosedForm, IkError> {
            let k: Vec<&str> = kinds
                .iter()
                .map(|k| if *k == R { "R" } else { "P" })
                .collect();
            unsupported(format!(
                "frame {fname:?} has joint axes {} along its path; the closed form needs R R P R R R (yaw, pitch, insertion, roll, wrist pitch, wrist yaw)",
                k.join(" ")
            ))
        };
        if kinds.len() < 4 || kinds[..4] != [R, R, P, R] {
            return shape();
        }
        let roles = [
            "yaw",
            "pitch",
            "insertion",
            "roll",
            "wrist pitch",
            "wrist yaw",
        ];
        let axis = |k: usize| effective_axis(model, &groups[k], roles[k], STRUCTURE_TOL);
        let (a1, a2, a3, a4) = (axis(0)?, axis(1)?, axis(2)?, axis(3)?);
        let tol = STRUCTURE_TOL;
        if a1.u.cross(&a2.u).norm() < 1e-6 {
            return unsupported("the yaw and pitch axes are parallel");
        }
        let (c1, c2) = closest(&a1.p, &a1.u, &a2.p, &a2.u);
        if (c1 - c2).norm() > tol {
            return unsupported(format!(
                "the yaw and pitch axes do not intersect (they pass {:.3e} m apart): no remote centre of motion",
                (c1 - c2).norm()
            ));
        }
        let c = (c1 + c2) * 0.5;
        let d = a3.u;
        if a4.u.cross(&d).norm() > tol {
            return unsupported("the roll axis is not parallel to the insertion");
        }
        let miss = line_distance(&c, &a4.p, &a4.u);
        if miss > tol {
            return unsupported(format!(
                "the shaft (roll axis) misses the remote centre of motion by {miss:.3e} m"
            ));
        }
        // The remote centre of motion is there; now the wrist.
        if kinds != [R, R, P, R, R, R] {
            return shape();
        }
        let (a5, a6) = (axis(4)?, axis(5)?);
        let axes = [a1, a2, a3, a4, a5, a6];
        for i in 0..6 {
            for j in 0..i {
                if axes[i].joint == axes[j].joint {
                    return unsupported(format!(
                        "joint {:?} drives two of the six axes",
                        model.joints[axes[i].joint].name
                    ));
                }
            }
        }
        if a5.u.dot(&a4.u).abs() > tol {
            return unsupported("the wrist-pitch axis is not perpendicular to the shaft");
        }
        let (w5, w4) = closest(&a5.p, &a5.u, &c, &a4.u);
        if (w5 - w4).norm() > tol {
            return unsupported(format!(
                "the wrist-pitch axis does not meet the shaft (misses by {:.3e} m)",
                (w5 - w4).norm()
            ));
        }
        let w0 = w4;
        let lambda0 = (w0 - c).dot(&d);
        if a6.u.dot(&a5.u).abs() > tol {
            return unsupported("the wrist-yaw axis is not perpendicular to the wrist-pitch axis");
        }
        let (f5, y0) = closest(&a5.p, &a5.u, &a6.p, &a6.u);
        if (f5 - w0).norm() > tol {
            return unsupported(format!(
                "the common normal of the wrist axes does not start on the shaft (off by {:.3e} m)",
                (f5 - w0).norm()
            ));
        }
        let n0 = y0 - w0;
        let a = n0.norm();
        let (a, n0) = if a < tol {
            (0.0, Vector3::zeros())
        } else {
            (a, n0)
        };
        let beta0 = a5.u.dot(&d.cross(&n0)).atan2(d.dot(&n0));
        let s0 = if a5.u.dot(&n0.cross(&a6.u)) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let rm = f.home.fixed_view::<3, 3>(0, 0).into_owned();
        let pm = translation(&f.home);
        let used: Vec<usize> = axes.iter().map(|x| x.joint).collect();
        let turns = axes.map(|ax| {
            let j = &model.joints[ax.joint];
            let (lo, hi) = crate::rng::sampling_range(j.lower, j.upper);
            (lo, hi, 2.0 * PI / ax.gain.abs())
        });
        Ok(ClosedForm {
            axes,
            c,
            lambda0,
            pitch_cos: pitch_cos_ranges(&a5, &model.joints[a5.joint], beta0),
            s0,
            n0,
            a,
            y0_tool: rm.transpose() * (y0 - pm),
            u6_tool: rm.transpose() * a6.u,
            rm,
            passive: (0..model.dof()).filter(|j| !used.contains(j)).collect(),
            lower: model.joints.iter().map(|j| j.lower).collect(),
            upper: model.joints.iter().map(|j| j.upper).collect(),
            turns,
        })
    }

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
        self.solve_or_handover(kin, target, q0).0
    }

    /// [`ClosedForm::solve`], and when it failed at or near a degenerate configuration, the
    /// seed for a numeric solver (the candidate that came nearest, or q0 within the limits).
    pub(crate) fn solve_or_handover<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        target: &Matrix4<f64>,
        q0: &[f64],
    ) -> (IkResult, Option<Vec<f64>>) {
        let all = self.search(kin, target, q0, true);
        let clamped = || -> Vec<f64> {
            q0.iter()
                .zip(self.lower.iter().zip(&self.upper))
                .map(|(x, (l, u))| x.clamp(*l, *u))
                .collect()
        };
        let (q, reason, (pe, oe)) = match all.best {
            Some(k) => {
                let mut found = all.found;
                (found.swap_remove(k), None, all.errors[k])
            }
            None => {
                let q = clamped();
                let e = pose_error(&kin.fk(&q), target);
                (q, Some(all.failure.unwrap_or(Failure::Unreachable)), e)
            }
        };
        let seed = match (reason, all.handover) {
            (Some(_), true) => Some(all.nearest.unwrap_or_else(clamped)),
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
        let mut out = self.search(kin, target, q0, false);
        let dist = |q: &[f64]| -> f64 { q.iter().zip(q0).map(|(a, b)| (a - b) * (a - b)).sum() };
        out.found.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        Solutions {
            solutions: out.found,
            failure: out.failure,
        }
    }

    /// Every solution (`nearest_only`: the one nearest q0, which then is the only one
    /// FK-checked when it passes), or why there is none.
    fn search<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        target: &Matrix4<f64>,
        q0: &[f64],
        nearest_only: bool,
    ) -> Found {
        let mut st = Search {
            cf: self,
            kin,
            target,
            q0,
            limits: true,
            found: Vec::new(),
            errors: Vec::new(),
            degenerate: false,
            near: false,
            probing: false,
            nearest: None,
            buf: Vec::with_capacity(q0.len()),
            defer: nearest_only,
            // One allocation each (a PSM target has at most 16 candidates before 2π copies).
            pending: if nearest_only {
                Vec::with_capacity(16)
            } else {
                Vec::new()
            },
            pending_q: if nearest_only {
                Vec::with_capacity(16 * q0.len())
            } else {
                Vec::new()
            },
        };
        st.run();
        if st.defer {
            if st.degenerate || st.near {
                // The families need every candidate checked as it is made: start over.
                st.defer = false;
                st.pending.clear();
                st.pending_q.clear();
                st.found.clear();
                st.errors.clear();
                st.nearest = None;
                st.run();
            } else {
                st.check_nearest_first();
            }
        }
        if !st.found.is_empty() {
            let dist =
                |q: &[f64]| -> f64 { q.iter().zip(q0).map(|(a, b)| (a - b) * (a - b)).sum() };
            let best = (0..st.found.len())
                .min_by(|&a, &b| dist(&st.found[a]).total_cmp(&dist(&st.found[b])));
            return Found {
                found: st.found,
                errors: st.errors,
                best,
                failure: None,
                handover: false,
                nearest: None,
            };
        }
        let handover = st.degenerate || st.near;
        let nearest = st.nearest.take().map(|n| n.1);
        // Nothing within the limits: is there a solution without them?
        st.limits = false;
        st.run();
        let ins = self.axes[2].joint;
        let (lo, hi) = (self.lower[ins], self.upper[ins]);
        let failure = if st
            .found
            .iter()
            .any(|q| q[ins] >= lo - LIMIT_SLACK && q[ins] <= hi + LIMIT_SLACK)
        {
            // Reachable with the insertion in range: a rotary joint's limit is in the way.
            Failure::JointLimits
        } else if !st.found.is_empty() {
            // Only with an insertion outside its range: outside the workspace.
            Failure::Unreachable
        } else if st.degenerate {
            Failure::Singular
        } else {
            Failure::Unreachable
        };
        Found {
            found: Vec::new(),
            errors: Vec::new(),
            best: None,
            failure: Some(failure),
            handover,
            nearest,
        }
    }
}

struct Found {
    found: Vec<Vec<f64>>,
    errors: Vec<(f64, f64)>,
    best: Option<usize>,
    failure: Option<Failure>,
    /// No solution, and a degenerate or nearly degenerate configuration was met.
    handover: bool,
    /// The failed candidate that came nearest (see [`Search::nearest`]).
    nearest: Option<Vec<f64>>,
}

const ZERO: Angle = Angle {
    theta: 0.0,
    sin: 0.0,
    cos: 1.0,
};

struct Search<'a, K: Kinematics + ?Sized> {
    cf: &'a ClosedForm,
    kin: &'a K,
    target: &'a Matrix4<f64>,
    q0: &'a [f64],
    /// Prune by the joint limits (otherwise: raw joint values, stop at the first solution).
    limits: bool,
    found: Vec<Vec<f64>>,
    /// Pose errors (m, rad) of `found`.
    errors: Vec<(f64, f64)>,
    /// A degenerate configuration was met.
    degenerate: bool,
    /// A configuration near a degenerate one was met (rounding may defeat the construction).
    near: bool,
    /// Collecting candidates without the FK check (a family's members are exact by
    /// construction; the member finally kept is checked).
    probing: bool,
    /// The candidate with the smallest pose error (m + rad) that failed the check, within
    /// the limits: the seed of the numeric hand-over.
    nearest: Option<(f64, Vec<f64>)>,
    /// Scratch joint vector.
    buf: Vec<f64>,
    /// Collect candidates unchecked, then FK-check them nearest to q0 first and keep the
    /// first that passes ([`Search::check_nearest_first`]); off in the degenerate families,
    /// which need every candidate checked as it is made.
    defer: bool,
    /// The deferred candidates (their joint values are `pending_q[k * dof..]`).
    pending: Vec<Pending>,
    pending_q: Vec<f64>,
}

/// A candidate collected by a deferred search.
#[derive(Clone, Copy)]
struct Pending {
    /// Squared joint-space distance to q0.
    dist: f64,
    /// Its joint values are `pending_q[index * dof..]`.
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

impl<K: Kinematics + ?Sized> Search<'_, K> {
    /// Joint values of axis `k` for the effective value `theta`.
    fn copies(&self, k: usize, theta: f64) -> Copies {
        let ax = &self.cf.axes[k];
        let q = (theta - ax.offset) / ax.gain;
        let mut c = Copies {
            v: [q; 4],
            n: 1,
            clamped: 0,
        };
        if !self.limits {
            return c;
        }
        let (lo, hi) = (self.cf.lower[ax.joint], self.cf.upper[ax.joint]);
        if k == 2 {
            if q < lo - LIMIT_SLACK || q > hi + LIMIT_SLACK {
                c.n = 0;
            }
            c.v[0] = q.clamp(lo, hi);
            c.clamped = u8::from(c.v[0] != q);
            return c;
        }
        // A continuous joint: the copies within one turn around 0.
        let (lo, hi, period) = self.cf.turns[k];
        // The first copy at or above lo - slack: ceil by truncation (|t| is small; `ceil`
        // is a library call on baseline x86-64).
        let t = (lo - LIMIT_SLACK - q) / period;
        let mut s = t as i64;
        if (s as f64) < t {
            s += 1;
        }
        c.n = 0;
        loop {
            let x = q + s as f64 * period;
            // (Also stops at a NaN.)
            if c.n == 4 || x.is_nan() || x > hi + LIMIT_SLACK {
                break;
            }
            s += 1;
            c.v[c.n] = x.clamp(lo, hi);
            if c.v[c.n] != x {
                c.clamped |= 1 << c.n;
            }
            c.n += 1;
        }
        c
    }

    fn run(&mut self) {
        let cf = self.cf;
        let rt = self.target.fixed_view::<3, 3>(0, 0).into_owned();
        let pt = translation(self.target);
        let y = rt * cf.y0_tool + pt;
        let u6c = rt * cf.u6_tool;
        let rtm = rt * cf.rm.transpose();
        if cf.a == 0.0 {
            self.wrist_point(&y, &y, &u6c, &rtm);
            return;
        }
        // The common normal lies in the plane of the wrist-yaw axis and C: its direction is
        // C - Y without the component along the axis, unless the axis passes through C.
        let cv = cf.c - y;
        let cp = cv - u6c * u6c.dot(&cv);
        let l = cp.norm();
        let before = self.found.len();
        if l >= DEGENERATE_TOL {
            let nh = cp / l;
            self.wrist_point(&(y + nh * cf.a), &y, &u6c, &rtm);
            self.wrist_point(&(y - nh * cf.a), &y, &u6c, &rtm);
        }
        if l < DEGENERATE_TOL {
            // The axis passes through C: the common normal is any direction perpendicular
            // to it, a continuum of solutions.
            self.degenerate = true;
            self.normal_family(&y, &u6c, &rtm, true);
        } else if l < NEAR_TOL {
            self.near = true;
            if self.found.len() == before {
                // Rounding near the degeneracy: a member of the family seeds the polish.
                self.normal_family(&y, &u6c, &rtm, false);
            }
        }
    }

    /// The solutions with wrist point `w` (and common-normal foot `y`): insertion, yaw and
    /// pitch from `w - C`, then the wrist.
    fn wrist_point(
        &mut self,
        w: &Vector3<f64>,
        y: &Vector3<f64>,
        u6c: &Vector3<f64>,
        rtm: &Matrix3<f64>,
    ) {
        let cf = self.cf;
        let y = *y;
        let [a1, a2, a3, a4, a5, a6] = cf.axes;
        let d = a3.u;
        let mut zs = [Vector3::zeros(); 2];
        let mut rw = [(ZERO, ZERO); 2];
        let mut c = [Copies {
            v: [0.0; 4],
            n: 0,
            clamped: 0,
        }; 6];
        let before = self.found.len();
        let dw = w - cf.c;
        let r = dw.norm();
        if r >= DEGENERATE_TOL {
            for sigma in [1.0, -1.0] {
                c[2] = self.copies(2, sigma * r - cf.lambda0);
                if c[2].n == 0 {
                    continue;
                }
                let s = dw * (sigma / r);
                if cf.a > 0.0 && self.limits && r >= NEAR_TOL {
                    // The wrist pitch is fixed up to its sign by the angle between the shaft
                    // and the common normal: prune the branch if neither sign is in limits
                    // (not near W = C, where rounding blurs the shaft direction).
                    let cos_phi = (y - w).dot(&s) / cf.a;
                    if !cf
                        .pitch_cos
                        .iter()
                        .any(|&(lo, hi)| cos_phi >= lo && cos_phi <= hi)
                    {
                        continue;
                    }
                }
                let nz = subproblem2_z(&a1.u, &a2.u, &d, &s, &mut zs);
                for z in &zs[..nz] {
                    let Some(t2) = subproblem1_sc(&a2.u, &d, z) else {
                        continue;
                    };
                    c[1] = self.copies(1, t2.theta);
                    if c[1].n == 0 {
                        continue;
                    }
                    let Some(t1) = subproblem1_sc(&a1.u, z, &s) else {
                        self.degenerate = true;
                        continue;
                    };
                    c[0] = self.copies(0, t1.theta);
                    if c[0].n == 0 {
                        continue;
                    }
                    let r12 = t1.rot(&a1.u) * t2.rot(&a2.u);
                    let x = r12.transpose() * *rtm;
                    let xu6 = x * a6.u;
                    if cf.a > 0.0 {
                        // Roll and wrist pitch at once: R4 R5 maps u6 to x u6 and n0 to the
                        // common normal n2 (link-2 coordinates), so R4 u5 is their cross
                        // product (with the home sign), then subproblem 1 twice.
                        let n2 = r12.tr_mul(&(y - w)) / cf.a;
                        let u5c = n2.cross(&xu6) * cf.s0;
                        let Some(t4) = subproblem1_sc(&a4.u, &a5.u, &u5c) else {
                            self.degenerate = true;
                            continue;
                        };
                        c[3] = self.copies(3, t4.theta);
                        if c[3].n == 0 {
                            continue;
                        }
                        let r4 = t4.rot(&a4.u);
                        let Some(t5) = subproblem1_sc(&a5.u, &a6.u, &r4.tr_mul(&xu6)) else {
                            self.degenerate = true;
                            continue;
                        };
                        self.finish(&mut c, &x, &(r4 * t5.rot(&a5.u)), t4.theta, t5.theta);
                        continue;
                    }
                    let n45 = subproblem2_sc(&a4.u, &a5.u, &a6.u, &xu6, &mut rw);
                    for &(t4, t5) in &rw[..n45] {
                        let r45 = t4.rot(&a4.u) * t5.rot(&a5.u);
                        self.finish(&mut c, &x, &r45, t4.theta, t5.theta);
                    }
                }
            }
        }
        if r < DEGENERATE_TOL {
            self.degenerate = true;
        }
        if cf.a == 0.0 {
            return;
        }
        if r < DEGENERATE_TOL {
            // W = C: the shaft is any direction perpendicular to the wrist-pitch axis.
            self.shaft_family(&y, u6c, rtm, true);
        } else if r < NEAR_TOL {
            self.near = true;
            if self.found.len() == before {
                self.shaft_family(&y, u6c, rtm, false);
            }
        }
    }

    /// Given roll and wrist pitch (`r45 = R4 R5`, `x = R4 R5 R6`), finds the wrist yaw and
    /// emits the solution if every joint has a value within the limits.
    fn finish(
        &mut self,
        c: &mut [Copies; 6],
        x: &Matrix3<f64>,
        r45: &Matrix3<f64>,
        th4: f64,
        th5: f64,
    ) {
        let [_, _, _, _, a5, a6] = self.cf.axes;
        c[3] = self.copies(3, th4);
        c[4] = self.copies(4, th5);
        if c[3].n == 0 || c[4].n == 0 {
            return;
        }
        let r6 = r45.tr_mul(x);
        let Some(t6) = subproblem1_sc(&a6.u, &a5.u, &(r6 * a5.u)) else {
            self.degenerate = true;
            return;
        };
        c[5] = self.copies(5, t6.theta);
        if c[5].n == 0 {
            return;
        }
        self.emit(c);
    }

    /// Keeps `q` unless it duplicates a solution already found.
    fn push(&mut self, q: &[f64], pe: f64, oe: f64) {
        if !self
            .found
            .iter()
            .any(|f| f.iter().zip(q).all(|(a, b)| (a - b).abs() <= 1e-9))
        {
            self.found.push(q.to_vec());
            self.errors.push((pe, oe));
        }
    }

    /// Checks the first combination by FK (2π copies give the same pose) and keeps every
    /// combination of copies that is new.
    fn emit(&mut self, c: &[Copies; 6]) {
        let buf = std::mem::take(&mut self.buf);
        let q = self.emit_into(c, buf);
        self.buf = q;
    }

    /// [`Search::emit`] with `q` as the scratch buffer (returned for reuse).
    fn emit_into(&mut self, c: &[Copies; 6], mut q: Vec<f64>) -> Vec<f64> {
        let cf = self.cf;
        q.resize(cf.lower.len(), 0.0);
        for &j in &cf.passive {
            q[j] = self.q0[j].clamp(cf.lower[j], cf.upper[j]);
        }
        let mut idx = [0usize; 6];
        let mut checked = None;
        let group = self.pending.last().map_or(0, |p| p.group + 1);
        loop {
            for k in 0..6 {
                q[cf.axes[k].joint] = c[k].v[idx[k]];
            }
            // A copy moved into the limits is not the same pose: check it like the first.
            let clamped = (0..6).any(|k| c[k].clamped >> idx[k] & 1 == 1);
            if self.probing {
                checked = Some((0.0, 0.0));
            }
            if self.defer && !self.probing {
                let dist = q.iter().zip(self.q0).map(|(a, b)| (a - b) * (a - b)).sum();
                self.pending.push(Pending {
                    dist,
                    index: self.pending.len() as u32,
                    group,
                    clamped,
                });
                self.pending_q.extend_from_slice(&q);
            } else {
                match checked {
                    Some((pe, oe)) if !clamped => self.push(&q, pe, oe),
                    _ => match self.check(&mut q) {
                        // Copies share the pose of values that passed as computed (not
                        // polished).
                        Some((pe, oe, false)) if !clamped => checked = Some((pe, oe)),
                        // The computed values fail: so do their 2π copies.
                        None if !clamped => return q,
                        _ => {}
                    },
                }
            }
            let mut k = 0;
            loop {
                if k == 6 {
                    return q;
                }
                idx[k] += 1;
                if idx[k] < c[k].n {
                    break;
                }
                idx[k] = 0;
                k += 1;
            }
        }
    }

    /// The deferred candidates in order of distance to q0, FK-checked (as in
    /// [`Search::emit`], the 2π copies of values that failed fail too) until one passes, which is then the one found. Every
    /// solution is among the candidates, so it is the solution nearest q0; one FK check
    /// instead of one per branch when the nearest candidate passes.
    fn check_nearest_first(&mut self) {
        let dof = self.cf.lower.len();
        let mut pending = std::mem::take(&mut self.pending);
        let pending_q = std::mem::take(&mut self.pending_q);
        pending.sort_unstable_by(|a, b| a.dist.total_cmp(&b.dist).then(a.index.cmp(&b.index)));
        // Groups (below 64; later ones are always checked) whose values as computed failed:
        // so do their unclamped copies.
        let mut failed = 0u64;
        let bit = |g: u32| 1u64.checked_shl(g).unwrap_or(0);
        let mut q = std::mem::take(&mut self.buf);
        for p in &pending {
            if failed & bit(p.group) != 0 && !p.clamped {
                continue;
            }
            let k = p.index as usize;
            q.clear();
            q.extend_from_slice(&pending_q[k * dof..(k + 1) * dof]);
            if self.check(&mut q).is_some() {
                break;
            }
            if !p.clamped {
                failed |= bit(p.group);
            }
        }
        self.buf = q;
    }

    /// Checks `q` by FK (polishing it when it misses by rounding) and keeps it if it passes;
    /// its pose errors (m, rad) then, and whether it was polished.
    fn check(&mut self, q: &mut [f64]) -> Option<(f64, f64, bool)> {
        let (mut pe, mut oe) = pose_error(&self.kin.fk(q), self.target);
        let polished = pe > VERIFY_TOL || oe > VERIFY_TOL;
        if polished {
            if self.limits && self.nearest.as_ref().is_none_or(|n| pe + oe < n.0) {
                self.nearest = Some((pe + oe, q.to_vec()));
            }
            // Near a degenerate configuration rounding can leave a true solution just above
            // the tolerance: refine it numerically (within the limits) and check it again.
            if !(self.limits && pe < 1e-6 && oe < 1e-6) {
                return None;
            }
            if !super::dls::polish(self.kin, q, self.target, VERIFY_TOL * 0.1) {
                return None;
            }
            (pe, oe) = pose_error(&self.kin.fk(q), self.target);
            if pe > VERIFY_TOL || oe > VERIFY_TOL {
                return None;
            }
        }
        self.push(q, pe, oe);
        Some((pe, oe, polished))
    }
}
