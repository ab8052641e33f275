//! Damped least squares / Levenberg–Marquardt on the full pose.
//!
//! Error: the body twist `e = log(T(q)^-1 T_target)` (`[omega; v]`, `v` in m at the frame's
//! origin), angular rows weighted by [`DlsOptions::orientation_weight`]; model
//! `J_b dq = e`. Each iteration solves `(J^T J + mu I) h = J^T e` over the joints that are
//! not pinned at a limit by the gradient, projects `q + h` into the limits and, with
//! adaptive damping, accepts or rejects it by the gain ratio (Nielsen's update of `mu`).
//! Stops on tolerance, on step size, at the iteration cap or the time cap; optional seeded
//! random restarts. Allocation-free: every buffer lives in the solver's workspace.

#![allow(clippy::needless_range_loop)] // 6×6 kernels read best with indices.

use std::time::{Duration, Instant};

use nalgebra::{DMatrix, Matrix4, Vector6};

use super::log::{body_error, pose_error};
use super::{Failure, IkResult, Kinematics, Reach, SplitMix64, Workspace, clamp_into, translation};

/// How the damping `mu` of `(J^T J + mu I)` is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// Levenberg–Marquardt: starts at `initial * max diag(J^T J)`, adapted by the gain ratio;
    /// steps that do not reduce the error are rejected.
    Adaptive {
        /// Relative initial damping (tau).
        initial: f64,
    },
    /// Classic DLS: a fixed `lambda` added to the diagonal of `J^T J`; every step is taken.
    Fixed(f64),
}

/// Options of the DLS/LM solver.
#[derive(Debug, Clone, PartialEq)]
pub struct DlsOptions {
    /// Iteration cap per attempt (total cap: `(restarts + 1) * max_iterations`).
    pub max_iterations: usize,
    /// Wall-time cap over all attempts.
    pub max_time: Option<Duration>,
    /// Convergence: position error (m).
    pub position_tolerance: f64,
    /// Convergence: orientation error (rad).
    pub orientation_tolerance: f64,
    /// Stop as soon as both tolerances are met (otherwise only the step-size rule stops).
    pub stop_on_tolerance: bool,
    /// Stop when `|dq| <= step_tolerance * (|q| + step_tolerance)`.
    pub step_tolerance: f64,
    /// Damping rule.
    pub damping: Damping,
    /// Keep q within the joint limits (projection plus an active set of pinned joints).
    pub joint_limits: bool,
    /// Random restarts (uniform within the limits, seeded) after a failed attempt.
    pub restarts: usize,
    /// Seed of the restarts; the same seed gives the same result.
    pub seed: u64,
    /// Weight of the angular error rows (m/rad): 1 treats 1 rad like 1 m.
    pub orientation_weight: f64,
    /// Start from the closed-form solution nearest q0 when the closed form is available and
    /// finds one.
    pub closed_form_seed: bool,
    /// Call targets beyond the sampled workspace bound ([`Reach`]) unreachable at once.
    pub reach_check: bool,
    /// Largest step of one iteration, as a fraction of each joint's range (the whole step is
    /// scaled down to respect it); `f64::INFINITY` for none.
    pub max_step: f64,
}

impl Default for DlsOptions {
    fn default() -> Self {
        DlsOptions {
            max_iterations: 100,
            max_time: None,
            position_tolerance: 1e-9,
            orientation_tolerance: 1e-9,
            stop_on_tolerance: true,
            step_tolerance: 1e-14,
            damping: Damping::Adaptive { initial: 1e-3 },
            joint_limits: true,
            restarts: 8,
            seed: 1,
            orientation_weight: 0.1,
            closed_form_seed: false,
            reach_check: true,
            max_step: 0.25,
        }
    }
}

impl DlsOptions {
    /// Configured as the dVRK's own solver: fixed lambda 0.001, stop on step size 1e-12,
    /// 1000 iterations, no joint limits, no restarts, unweighted twist error.
    pub fn dvrk() -> DlsOptions {
        DlsOptions {
            max_iterations: 1000,
            step_tolerance: 1e-12,
            stop_on_tolerance: false,
            damping: Damping::Fixed(1e-3),
            joint_limits: false,
            restarts: 0,
            orientation_weight: 1.0,
            reach_check: false,
            max_step: f64::INFINITY,
            ..DlsOptions::default()
        }
    }
}

struct Attempt {
    cost: f64,
    converged: bool,
    iterations: usize,
    reason: Option<Failure>,
}

/// Weighted body error and the unweighted position (m) and orientation (rad) errors.
#[inline]
fn weighted_error(t: &Matrix4<f64>, target: &Matrix4<f64>, w: f64) -> (Vector6<f64>, f64, f64) {
    let (mut e, oe, pe) = body_error(t, target);
    e[0] *= w;
    e[1] *= w;
    e[2] *= w;
    (e, pe, oe)
}

/// Solves the 6×6 SPD system `b x = e` by Cholesky; `None` if `b` is not positive definite.
#[inline]
fn solve6(b: &[[f64; 6]; 6], e: &Vector6<f64>) -> Option<[f64; 6]> {
    let mut l = [[0.0f64; 6]; 6];
    for j in 0..6 {
        let mut d = b[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d <= 0.0 || !d.is_finite() {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..6 {
            let mut s = b[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / d;
        }
    }
    let mut x = [0.0f64; 6];
    for i in 0..6 {
        let mut s = e[i];
        for k in 0..i {
            s -= l[i][k] * x[k];
        }
        x[i] = s / l[i][i];
    }
    for i in (0..6).rev() {
        let mut s = x[i];
        for k in i + 1..6 {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    Some(x)
}

/// Whether the (weighted body) Jacobian in `jb` is rank-deficient: smallest singular value
/// below 1e-6 of the largest, over the columns that are not identically zero. Called only
/// when an attempt fails, so it may allocate.
fn is_singular(jb: &[[f64; 6]]) -> bool {
    let cols: Vec<&[f64; 6]> = jb.iter().filter(|c| c.iter().any(|x| *x != 0.0)).collect();
    if cols.is_empty() {
        return true;
    }
    let m = DMatrix::from_fn(6, cols.len(), |r, c| cols[c][r]);
    let s = m.singular_values();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for &x in s.iter().take(6.min(cols.len())) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    hi == 0.0 || lo < 1e-6 * hi
}

fn attempt<K: Kinematics>(
    kin: &K,
    ws: &mut Workspace,
    o: &DlsOptions,
    target: &Matrix4<f64>,
    deadline: Option<Instant>,
) -> Attempt {
    let n = kin.dof();
    let (lo, hi) = (kin.lower(), kin.upper());
    let w = o.orientation_weight;
    let mut t = kin.fk_jacobian(&ws.q, &mut ws.jac);
    let (mut e, mut pe, mut oe) = weighted_error(&t, target, w);
    let mut f = 0.5 * e.norm_squared();
    let mut mu = f64::NAN;
    let mut nu = 2.0;
    let mut iterations = 0;
    let done = |cost: f64, iterations: usize, reason: Option<Failure>| Attempt {
        cost,
        converged: reason.is_none(),
        iterations,
        reason,
    };
    loop {
        let within_tol = pe <= o.position_tolerance && oe <= o.orientation_tolerance;
        if within_tol && o.stop_on_tolerance {
            return done(f, iterations, None);
        }
        if iterations >= o.max_iterations {
            let r = if within_tol {
                None
            } else {
                Some(Failure::IterationCap)
            };
            return done(f, iterations, r);
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            let r = if within_tol {
                None
            } else {
                Some(Failure::TimeLimit)
            };
            return done(f, iterations, r);
        }
        // Weighted body Jacobian J_b = Ad(T^-1) J_s, then A = J^T J, g = J^T e.
        let r = t.fixed_view::<3, 3>(0, 0);
        let p = translation(&t);
        for (js, jb) in ws.jac.iter().zip(ws.jb.iter_mut()) {
            let om = nalgebra::Vector3::new(js[0], js[1], js[2]);
            let v = nalgebra::Vector3::new(js[3], js[4], js[5]);
            let ob = r.tr_mul(&om);
            let vb = r.tr_mul(&(v - p.cross(&om)));
            *jb = [ob.x * w, ob.y * w, ob.z * w, vb.x, vb.y, vb.z];
        }
        // g = J^T e (for the active set); zero columns (joints that do not move the frame)
        // and joints pinned at a limit by the gradient stay put.
        let mut max_diag = 0.0f64;
        ws.free.clear();
        let mut pinned = false;
        for i in 0..n {
            let c = &ws.jb[i];
            let g: f64 = (0..6).map(|k| c[k] * e[k]).sum();
            ws.g[i] = g;
            let d: f64 = c.iter().map(|x| x * x).sum();
            max_diag = max_diag.max(d);
            if d == 0.0 {
                continue;
            }
            if o.joint_limits && ((ws.q[i] <= lo[i] && g < 0.0) || (ws.q[i] >= hi[i] && g > 0.0)) {
                pinned = true;
            } else {
                ws.free.push(i);
            }
        }
        if mu.is_nan() {
            mu = match o.damping {
                Damping::Adaptive { initial } => initial * max_diag.max(1e-12),
                Damping::Fixed(l) => l,
            };
        }
        // h = J_f^T (J_f J_f^T + mu I)^-1 e = (J_f^T J_f + mu I)^-1 J_f^T e: always 6×6.
        let mut b = [[0.0f64; 6]; 6];
        for (k, row) in b.iter_mut().enumerate() {
            row[k] = mu;
        }
        for &i in &ws.free {
            let c = &ws.jb[i];
            for r in 0..6 {
                for k in 0..=r {
                    b[r][k] += c[r] * c[k];
                }
            }
        }
        for r in 0..6 {
            for k in r + 1..6 {
                b[r][k] = b[k][r];
            }
        }
        iterations += 1;
        let Some(y) = solve6(&b, &e) else {
            let reason = if pinned {
                Failure::JointLimits
            } else {
                Failure::Singular
            };
            return done(f, iterations, (!within_tol).then_some(reason));
        };
        let mut scale = 1.0f64;
        for &i in &ws.free {
            let c = &ws.jb[i];
            let h = (0..6).map(|k| c[k] * y[k]).sum::<f64>();
            ws.g[i] = h;
            let (l, u) = crate::sample::sampling_range(lo[i], hi[i]);
            let lim = o.max_step * (u - l);
            if h.abs() * scale > lim {
                scale = lim / h.abs();
            }
        }
        ws.q_try.copy_from_slice(&ws.q);
        for &i in &ws.free {
            ws.q_try[i] += ws.g[i] * scale;
        }
        if o.joint_limits {
            clamp_into(&mut ws.q_try, lo, hi);
        }
        let mut step2 = 0.0;
        let mut q2 = 0.0;
        let mut jh = Vector6::<f64>::zeros();
        for i in 0..n {
            let h = ws.q_try[i] - ws.q[i];
            step2 += h * h;
            q2 += ws.q[i] * ws.q[i];
            if h != 0.0 {
                jh += Vector6::from_column_slice(&ws.jb[i]) * h;
            }
        }
        if ws.free.is_empty() || step2.sqrt() <= o.step_tolerance * (q2.sqrt() + o.step_tolerance) {
            if within_tol {
                return done(f, iterations, None);
            }
            return done(f, iterations, Some(stall_reason(pinned, &ws.jb)));
        }
        let t_try = kin.fk_jacobian(&ws.q_try, &mut ws.jac_try);
        let (e_try, pe_try, oe_try) = weighted_error(&t_try, target, w);
        let f_try = 0.5 * e_try.norm_squared();
        let accept = match o.damping {
            Damping::Fixed(_) => f_try.is_finite(),
            Damping::Adaptive { .. } => {
                // Predicted reduction of the linear model for the step actually taken.
                let pred = jh.dot(&e) - 0.5 * jh.norm_squared();
                let rho = (f - f_try) / pred;
                if pred > 0.0 && rho > 0.0 {
                    let c = 2.0 * rho - 1.0;
                    mu *= (1.0f64 / 3.0).max(1.0 - c * c * c);
                    nu = 2.0;
                    true
                } else {
                    mu *= nu;
                    nu *= 2.0;
                    false
                }
            }
        };
        if accept {
            std::mem::swap(&mut ws.q, &mut ws.q_try);
            std::mem::swap(&mut ws.jac, &mut ws.jac_try);
            t = t_try;
            e = e_try;
            pe = pe_try;
            oe = oe_try;
            f = f_try;
        } else if mu > 1e12 * max_diag.max(1e-12) || !mu.is_finite() {
            // Damping has exhausted every direction: a stall.
            if within_tol {
                return done(f, iterations, None);
            }
            return done(f, iterations, Some(stall_reason(pinned, &ws.jb)));
        }
    }
}

/// Why a run that cannot make progress stopped: a joint pinned at a limit, a singular
/// Jacobian, or a local minimum of the pose error.
fn stall_reason(pinned: bool, jb: &[[f64; 6]]) -> Failure {
    if pinned {
        Failure::JointLimits
    } else if is_singular(jb) {
        Failure::Singular
    } else {
        Failure::LocalMinimum
    }
}

/// Refines `q` in place by a short limits-respecting LM run (the closed form's candidates
/// near a singularity, where rounding leaves them just above the verification tolerance).
/// Allocates its own workspace: for rare paths only. Returns whether it converged.
pub(crate) fn polish<K: Kinematics + ?Sized>(
    kin: &K,
    q: &mut [f64],
    target: &Matrix4<f64>,
    tolerance: f64,
) -> bool {
    let mut ws = Workspace::new(kin.dof());
    let o = DlsOptions {
        max_iterations: 30,
        position_tolerance: tolerance,
        orientation_tolerance: tolerance,
        restarts: 0,
        reach_check: false,
        ..DlsOptions::default()
    };
    ws.q.copy_from_slice(q);
    clamp_into(&mut ws.q, kin.lower(), kin.upper());
    let a = attempt(&kin, &mut ws, &o, target, None);
    if a.converged {
        q.copy_from_slice(&ws.q);
    }
    a.converged
}

/// Runs the solver from `q0` (already validated) for a validated `target`.
pub(crate) fn solve<K: Kinematics>(
    kin: &K,
    ws: &mut Workspace,
    o: &DlsOptions,
    reach: &Reach,
    target: &Matrix4<f64>,
    q0: &[f64],
) -> IkResult {
    let (lo, hi) = (kin.lower(), kin.upper());
    let deadline = o.max_time.map(|d| Instant::now() + d);
    ws.q.copy_from_slice(q0);
    if o.joint_limits {
        clamp_into(&mut ws.q, lo, hi);
    }
    if o.reach_check && reach.excludes(&translation(target)) {
        let (pe, oe) = pose_error(&kin.fk(&ws.q), target);
        return IkResult {
            q: ws.q.clone(),
            converged: false,
            iterations: 0,
            position_error: pe,
            orientation_error: oe,
            reason: Some(Failure::Unreachable),
        };
    }
    let mut rng = SplitMix64(o.seed);
    let mut iterations = 0;
    let mut best_cost = f64::INFINITY;
    let mut best_reason = None;
    let mut converged = false;
    for k in 0..=o.restarts {
        if k > 0 {
            rng.fill_within(lo, hi, &mut ws.q);
        }
        let a = attempt(kin, ws, o, target, deadline);
        iterations += a.iterations;
        if a.converged || a.cost < best_cost || k == 0 {
            best_cost = a.cost;
            best_reason = a.reason;
            ws.best.copy_from_slice(&ws.q);
        }
        if a.converged {
            converged = true;
            break;
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            best_reason = Some(Failure::TimeLimit);
            break;
        }
    }
    let (pe, oe) = pose_error(&kin.fk(&ws.best), target);
    IkResult {
        q: ws.best.clone(),
        converged,
        iterations,
        position_error: pe,
        orientation_error: oe,
        reason: if converged { None } else { best_reason },
    }
}
