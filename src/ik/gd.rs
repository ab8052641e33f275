//! The original work's inverse kinematics: Jacobian-transpose gradient descent on the
//! position only, `dq = alpha * J_a^T (x - p)`, with `J_a` the analytic (origin-velocity)
//! Jacobian. The original used `alpha = 1`, a 1 mm tolerance and no iteration cap; here the
//! cap is an option and non-convergence is reported instead of looping forever.

use std::time::{Duration, Instant};

use nalgebra::{Matrix4, Vector3};

use super::log::pose_error;
use super::{Failure, IkResult, Kinematics, Reach, Workspace, clamp_into, translation};

/// Options of the gradient descent.
#[derive(Debug, Clone, PartialEq)]
pub struct GdOptions {
    /// Step size alpha (1 in the original).
    pub step: f64,
    /// Position tolerance (m); 1 mm in the original.
    pub tolerance: f64,
    /// Iteration cap (the original had none).
    pub max_iterations: usize,
    /// Wall-time cap.
    pub max_time: Option<Duration>,
    /// Project every iterate into the joint limits (the original did not; `false` reproduces
    /// it exactly, and the returned q may then leave the limits).
    pub joint_limits: bool,
    /// Call targets beyond the sampled workspace bound unreachable at once.
    pub reach_check: bool,
}

impl Default for GdOptions {
    fn default() -> Self {
        GdOptions {
            step: 1.0,
            tolerance: 1e-3,
            max_iterations: 10_000,
            max_time: None,
            joint_limits: true,
            reach_check: true,
        }
    }
}

/// Runs gradient descent from `q0` (validated) for a validated `target` (position only:
/// `converged` means position error <= tolerance; the orientation error is still reported).
pub(crate) fn solve<K: Kinematics>(
    kin: &K,
    ws: &mut Workspace,
    o: &GdOptions,
    reach: &Reach,
    target: &Matrix4<f64>,
    q0: &[f64],
) -> IkResult {
    let (lo, hi) = (kin.lower(), kin.upper());
    let deadline = o.max_time.map(|d| Instant::now() + d);
    let x = translation(target);
    ws.q.copy_from_slice(q0);
    if o.joint_limits {
        clamp_into(&mut ws.q, lo, hi);
    }
    let finish = |q: &[f64], iterations: usize, reason: Option<Failure>| {
        let (pe, oe) = pose_error(&kin.fk(q), target);
        IkResult {
            q: q.to_vec(),
            converged: reason.is_none(),
            iterations,
            position_error: pe,
            orientation_error: oe,
            reason,
        }
    };
    if o.reach_check && reach.excludes(&x) {
        return finish(&ws.q, 0, Some(Failure::Unreachable));
    }
    let mut iterations = 0;
    loop {
        let t = kin.fk_jacobian(&ws.q, &mut ws.jac);
        let p = translation(&t);
        let e = x - p;
        if e.norm() <= o.tolerance {
            return finish(&ws.q, iterations, None);
        }
        if iterations >= o.max_iterations {
            return finish(&ws.q, iterations, Some(Failure::IterationCap));
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            return finish(&ws.q, iterations, Some(Failure::TimeLimit));
        }
        // J_a column = v_s + omega_s × p; dq_i = alpha * J_a_i · e.
        let mut moved = 0.0f64;
        for (i, c) in ws.jac.iter().enumerate() {
            let om = Vector3::new(c[0], c[1], c[2]);
            let ja = Vector3::new(c[3], c[4], c[5]) + om.cross(&p);
            let before = ws.q[i];
            let mut v = before + o.step * ja.dot(&e);
            if o.joint_limits {
                v = v.clamp(lo[i], hi[i]);
            }
            ws.q[i] = v;
            moved = moved.max((v - before).abs());
        }
        iterations += 1;
        if !ws.q.iter().all(|v| v.is_finite()) {
            ws.q.copy_from_slice(q0);
            return finish(&ws.q, iterations, Some(Failure::Singular));
        }
        if moved == 0.0 {
            // No joint moves: pinned at limits, or a zero gradient (J_a^T e = 0, e != 0).
            let pinned =
                ws.q.iter()
                    .zip(lo.iter().zip(hi))
                    .any(|(v, (l, u))| v <= l || v >= u);
            let reason = if o.joint_limits && pinned {
                Failure::JointLimits
            } else {
                Failure::Singular
            };
            return finish(&ws.q, iterations, Some(reason));
        }
    }
}
