//! How far two models of the same robot disagree: the pose of one frame of each, over seeded
//! random configurations within the joint limits, optionally after fitting the constant base
//! and tool transforms that best align them.
//!
//! The model compared is `T_A(q) ≈ X · T_B(q) · Y`, with `X` the base transform (the pose of
//! B's base frame in A's base frame) and `Y` the tool transform (the pose of A's frame in B's
//! frame), both identity unless fitted. Joints
//! are matched by name; the configurations are drawn within the intersection of both models'
//! limits.

use std::collections::BTreeSet;

use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Vector3};

use poekin_model::geometry::{se3, so3};

use crate::Robot;
use crate::sample::SplitMix64;

/// What to compare and fit.
#[derive(Debug, Clone)]
pub struct CompareOptions {
    /// Number of random configurations (at least 1).
    pub samples: usize,
    /// Seed of the configurations (SplitMix64).
    pub seed: u64,
    /// Fit the base transform `X`.
    pub fit_base: bool,
    /// Fit the tool transform `Y`.
    pub fit_tool: bool,
    /// Weight of rotation residuals against position residuals in the fit (m per rad).
    pub rotation_weight: f64,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            samples: 1000,
            seed: 1,
            fit_base: false,
            fit_tool: false,
            rotation_weight: 0.1,
        }
    }
}

/// Disagreement statistics over the configurations.
#[derive(Debug, Clone)]
pub struct Errors {
    /// Largest distance between the two frames' origins (m).
    pub max_position: f64,
    /// Root mean square of that distance (m).
    pub rms_position: f64,
    /// Configuration (A's joint order) of the largest position error.
    pub max_position_q: Vec<f64>,
    /// Largest rotation angle between the two frames (rad).
    pub max_rotation: f64,
    /// Configuration of the largest rotation error.
    pub max_rotation_q: Vec<f64>,
}

/// The result of [`compare`].
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Names of the joints of A, the order of the configurations reported.
    pub joints: Vec<String>,
    /// Number of configurations.
    pub samples: usize,
    /// Errors before any fit (`X = Y = I`).
    pub raw: Errors,
    /// Errors after the fit, when one was asked for (fitted on, and evaluated over, the same
    /// configurations).
    pub fitted: Option<Errors>,
    /// Fitted base transform `X`: pose of B's base frame in A's (m), if fitted.
    pub base: Option<Matrix4<f64>>,
    /// Fitted tool transform `Y`: pose of A's frame in B's frame (m), if fitted.
    pub tool: Option<Matrix4<f64>>,
    /// Levenberg–Marquardt iterations of the fit.
    pub iterations: usize,
}

/// Joints (indices) that move frame `f` of `robot`.
fn moving_joints(robot: &Robot, f: usize) -> BTreeSet<usize> {
    let m = robot.model();
    m.frames[f]
        .path
        .iter()
        .flat_map(|s| m.screws[*s].drive.iter().map(|g| g.joint))
        .collect()
}

/// Compares frame `fa` of `a` with frame `fb` of `b`.
pub fn compare(
    a: &Robot,
    fa: usize,
    b: &Robot,
    fb: usize,
    opts: &CompareOptions,
) -> Result<Comparison, String> {
    if opts.samples == 0 {
        return Err("--samples must be at least 1".into());
    }
    if !(opts.rotation_weight.is_finite() && opts.rotation_weight > 0.0) {
        return Err("the rotation weight must be a finite number > 0".into());
    }
    let (ma, mb) = (a.model(), b.model());
    let (fa_name, fb_name) = (&ma.frames[fa].name, &mb.frames[fb].name);
    // Every joint moving either frame must exist in both models, with one kind.
    let mut lower: Vec<f64> = ma.joints.iter().map(|j| j.lower).collect();
    let mut upper: Vec<f64> = ma.joints.iter().map(|j| j.upper).collect();
    let mut b_of_a = vec![None; ma.dof()];
    for (i, j) in ma.joints.iter().enumerate() {
        if let Some(k) = mb.joint_index(&j.name) {
            let jb = &mb.joints[k];
            if jb.kind != j.kind {
                return Err(format!(
                    "joint {} is {} in {} but {} in {}",
                    j.name,
                    j.kind.as_str(),
                    ma.robot,
                    jb.kind.as_str(),
                    mb.robot
                ));
            }
            lower[i] = lower[i].max(jb.lower);
            upper[i] = upper[i].min(jb.upper);
            if lower[i] > upper[i] {
                return Err(format!(
                    "joint {}: the limits of {} and {} do not overlap",
                    j.name, ma.robot, mb.robot
                ));
            }
            b_of_a[i] = Some(k);
        }
    }
    let missing_in_b: Vec<&str> = moving_joints(a, fa)
        .into_iter()
        .filter(|i| b_of_a[*i].is_none())
        .map(|i| ma.joints[i].name.as_str())
        .collect();
    let missing_in_a: Vec<&str> = moving_joints(b, fb)
        .into_iter()
        .filter(|k| ma.joint_index(&mb.joints[*k].name).is_none())
        .map(|k| mb.joints[k].name.as_str())
        .collect();
    if !missing_in_b.is_empty() || !missing_in_a.is_empty() {
        return Err(format!(
            "joints are matched by name: frame {fa_name} of {} moves with {} that {} lacks, frame {fb_name} of {} with {} that {} lacks; choose frames moved by shared joints (--frame A_FRAME:B_FRAME)",
            ma.robot,
            list(&missing_in_b),
            mb.robot,
            mb.robot,
            list(&missing_in_a),
            ma.robot
        ));
    }
    // B's joints that A lacks move neither frame: hold them mid-range.
    let b_rest: Vec<f64> = mb
        .joints
        .iter()
        .map(|j| 0.5 * (j.lower + j.upper))
        .collect();
    let mut rng = SplitMix64(opts.seed);
    let mut poses = Vec::with_capacity(opts.samples);
    let mut qs = Vec::with_capacity(opts.samples);
    for _ in 0..opts.samples {
        let mut q = vec![0.0; ma.dof()];
        rng.fill_within(&lower, &upper, &mut q);
        let mut qb = b_rest.clone();
        for (i, k) in b_of_a.iter().enumerate() {
            if let Some(k) = k {
                qb[*k] = q[i];
            }
        }
        let ta = a.fk(fa, &q).map_err(|e| e.to_string())?;
        let tb = b.fk(fb, &qb).map_err(|e| e.to_string())?;
        if !(ta.iter().all(|x| x.is_finite()) && tb.iter().all(|x| x.is_finite())) {
            return Err(format!("pose not finite at q = {q:?}"));
        }
        poses.push((ta, tb));
        qs.push(q);
    }
    let id = Matrix4::identity();
    let raw = errors(&poses, &qs, &id, &id);
    let (fitted, base, tool, iterations) = if opts.fit_base || opts.fit_tool {
        let (x0, y0) = initial(&poses, opts.fit_base, opts.fit_tool);
        let (x, y, it) = refine(&poses, x0, y0, opts);
        (
            Some(errors(&poses, &qs, &x, &y)),
            opts.fit_base.then_some(x),
            opts.fit_tool.then_some(y),
            it,
        )
    } else {
        (None, None, None, 0)
    };
    Ok(Comparison {
        joints: ma.joints.iter().map(|j| j.name.clone()).collect(),
        samples: opts.samples,
        raw,
        fitted,
        base,
        tool,
        iterations,
    })
}

fn list(v: &[&str]) -> String {
    if v.is_empty() {
        "no joint".into()
    } else {
        v.join(", ")
    }
}

/// Nearest rotation to `m` (Frobenius), by SVD.
fn project(m: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u.unwrap_or_default(), svd.v_t.unwrap_or_default());
    let d = (u * vt).determinant().signum();
    u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * vt
}

fn errors(
    poses: &[(Matrix4<f64>, Matrix4<f64>)],
    qs: &[Vec<f64>],
    x: &Matrix4<f64>,
    y: &Matrix4<f64>,
) -> Errors {
    let mut e = Errors {
        max_position: 0.0,
        rms_position: 0.0,
        max_position_q: qs[0].clone(),
        max_rotation: 0.0,
        max_rotation_q: qs[0].clone(),
    };
    let mut sum = 0.0;
    for ((ta, tb), q) in poses.iter().zip(qs) {
        let p = x * tb * y;
        let dp = (se3::translation(&p) - se3::translation(ta)).norm();
        let dr = so3::log(&(se3::rotation(&p) * se3::rotation(ta).transpose())).norm();
        sum += dp * dp;
        if dp > e.max_position {
            e.max_position = dp;
            e.max_position_q = q.clone();
        }
        if dr > e.max_rotation {
            e.max_rotation = dr;
            e.max_rotation_q = q.clone();
        }
    }
    e.rms_position = (sum / poses.len() as f64).sqrt();
    e
}

/// A closed-form start for the fit. Base only: `X = mean(T_A T_B^-1)`; tool only:
/// `Y = mean(T_B^-1 T_A)`; both: `R_X` aligns the rotation vectors of relative motions
/// (`T_A,i T_A,0^-1 = X T_B,i T_B,0^-1 X^-1`, Park–Martin), then `R_Y` and the translations
/// by least squares.
fn initial(
    poses: &[(Matrix4<f64>, Matrix4<f64>)],
    fit_base: bool,
    fit_tool: bool,
) -> (Matrix4<f64>, Matrix4<f64>) {
    let n = poses.len() as f64;
    let id = Matrix4::identity();
    if fit_base && !fit_tool {
        let r = project(
            &poses
                .iter()
                .map(|(a, b)| se3::rotation(a) * se3::rotation(b).transpose())
                .sum(),
        );
        let p = poses
            .iter()
            .map(|(a, b)| se3::translation(a) - r * se3::translation(b))
            .sum::<Vector3<f64>>()
            / n;
        return (se3::from_parts(&r, &p), id);
    }
    if fit_tool && !fit_base {
        let r = project(
            &poses
                .iter()
                .map(|(a, b)| se3::rotation(b).transpose() * se3::rotation(a))
                .sum(),
        );
        let p = poses
            .iter()
            .map(|(a, b)| {
                se3::rotation(b).transpose() * (se3::translation(a) - se3::translation(b))
            })
            .sum::<Vector3<f64>>()
            / n;
        return (id, se3::from_parts(&r, &p));
    }
    let (a0, b0) = (se3::rotation(&poses[0].0), se3::rotation(&poses[0].1));
    let mut h = Matrix3::zeros();
    for (a, b) in poses.iter().skip(1) {
        let va = so3::log(&(se3::rotation(a) * a0.transpose()));
        let vb = so3::log(&(se3::rotation(b) * b0.transpose()));
        h += va * vb.transpose();
    }
    let rx = project(&h);
    let ry = project(
        &poses
            .iter()
            .map(|(a, b)| se3::rotation(b).transpose() * rx.transpose() * se3::rotation(a))
            .sum(),
    );
    // p_A = p_X + R_X R_B p_Y + R_X p_B.
    let mut ata = DMatrix::<f64>::zeros(6, 6);
    let mut atb = DVector::<f64>::zeros(6);
    for (a, b) in poses {
        let mut m = DMatrix::<f64>::zeros(3, 6);
        m.view_mut((0, 0), (3, 3)).copy_from(&Matrix3::identity());
        m.view_mut((0, 3), (3, 3))
            .copy_from(&(rx * se3::rotation(b)));
        let rhs = se3::translation(a) - rx * se3::translation(b);
        let rhs = DVector::from_column_slice(rhs.as_slice());
        ata += m.transpose() * &m;
        atb += m.transpose() * rhs;
    }
    let sol = ata
        .svd(true, true)
        .solve(&atb, 1e-12)
        .unwrap_or_else(|_| DVector::zeros(6));
    let px = Vector3::new(sol[0], sol[1], sol[2]);
    let py = Vector3::new(sol[3], sol[4], sol[5]);
    (se3::from_parts(&rx, &px), se3::from_parts(&ry, &py))
}

/// Levenberg–Marquardt on `X ← exp(ξ) X`, `Y ← Y exp(η)` minimising, over the samples,
/// `|p_pred - p_A|^2 + w^2 |log(R_pred R_A^T)|^2`.
fn refine(
    poses: &[(Matrix4<f64>, Matrix4<f64>)],
    mut x: Matrix4<f64>,
    mut y: Matrix4<f64>,
    opts: &CompareOptions,
) -> (Matrix4<f64>, Matrix4<f64>, usize) {
    let w = opts.rotation_weight;
    let cols: Vec<usize> = (0..12)
        .filter(|c| if *c < 6 { opts.fit_base } else { opts.fit_tool })
        .collect();
    let residuals = |x: &Matrix4<f64>, y: &Matrix4<f64>| -> f64 {
        poses
            .iter()
            .map(|(a, b)| {
                let p = x * b * y;
                (se3::translation(&p) - se3::translation(a)).norm_squared()
                    + w * w
                        * so3::log(&(se3::rotation(&p) * se3::rotation(a).transpose()))
                            .norm_squared()
            })
            .sum()
    };
    let mut cost = residuals(&x, &y);
    let mut lambda = 1e-6;
    let mut iterations = 0;
    for _ in 0..200 {
        iterations += 1;
        let k = cols.len();
        let mut jtj = DMatrix::<f64>::zeros(k, k);
        let mut jtr = DVector::<f64>::zeros(k);
        for (a, b) in poses {
            let p = x * b * y;
            let (rp, pp) = (se3::rotation(&p), se3::translation(&p));
            let mut r = [0.0; 6];
            let dp = pp - se3::translation(a);
            let dr = so3::log(&(rp * se3::rotation(a).transpose())) * w;
            r[..3].copy_from_slice(dp.as_slice());
            r[3..].copy_from_slice(dr.as_slice());
            // Full 6x12 Jacobian: columns ξ_w, ξ_v, η_w, η_v.
            let mut j = nalgebra::SMatrix::<f64, 6, 12>::zeros();
            j.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(-pp.cross_matrix()));
            j.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&Matrix3::identity());
            j.fixed_view_mut::<3, 3>(3, 0)
                .copy_from(&(Matrix3::identity() * w));
            j.fixed_view_mut::<3, 3>(0, 9).copy_from(&rp);
            j.fixed_view_mut::<3, 3>(3, 6).copy_from(&(rp * w));
            for (ci, &c) in cols.iter().enumerate() {
                jtr[ci] += (0..6).map(|i| j[(i, c)] * r[i]).sum::<f64>();
                for (cj, &d) in cols.iter().enumerate() {
                    jtj[(ci, cj)] += (0..6).map(|i| j[(i, c)] * j[(i, d)]).sum::<f64>();
                }
            }
        }
        let scale = (0..k)
            .map(|i| jtj[(i, i)])
            .fold(0.0f64, f64::max)
            .max(1e-300);
        let mut improved = false;
        while lambda < 1e12 {
            let mut m = jtj.clone();
            for i in 0..k {
                m[(i, i)] += lambda * scale;
            }
            let Some(step) = m.cholesky().map(|c| c.solve(&(-&jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let mut full = [0.0; 12];
            for (ci, &c) in cols.iter().enumerate() {
                full[c] = step[ci];
            }
            let xi_w = Vector3::new(full[0], full[1], full[2]);
            let xi_v = Vector3::new(full[3], full[4], full[5]);
            let eta_w = Vector3::new(full[6], full[7], full[8]);
            let eta_v = Vector3::new(full[9], full[10], full[11]);
            let ex = se3::from_parts(&so3::exp(&xi_w), &xi_v);
            let ey = se3::from_parts(&so3::exp(&eta_w), &eta_v);
            let (nx, ny) = (ex * x, y * ey);
            let new_cost = residuals(&nx, &ny);
            if new_cost <= cost {
                let done = cost - new_cost <= 1e-15 * cost.max(1e-300) || step.norm() < 1e-15;
                x = reorthonormalize(&nx);
                y = reorthonormalize(&ny);
                cost = new_cost;
                lambda = (lambda * 0.1).max(1e-12);
                improved = true;
                if done {
                    return (x, y, iterations);
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (x, y, iterations)
}

fn reorthonormalize(t: &Matrix4<f64>) -> Matrix4<f64> {
    se3::from_parts(&project(&se3::rotation(t)), &se3::translation(t))
}
