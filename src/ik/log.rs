//! Pose errors and the Paden–Kahan subproblems used by the solvers, and the SE(3)/SO(3)
//! logarithms and Rodrigues' formula they are built on (`poekin_model::geometry`'s, under the
//! names the solvers have always used).
//!
//! Twists are `[omega; v]`; rotations about axes through the origin (directions only).

use nalgebra::{Matrix3, Matrix4, Vector3, Vector6};

pub use poekin_model::geometry::se3::{log as se3_log, log_parts as se3_log_parts};
pub use poekin_model::geometry::so3::{log as rotation_log, rot_sc, rotation_angle};

/// The body error of `t` (pose `(r, p)`) with respect to `target`: `log(T^-1 T_target)`,
/// the position error `|p_target - p|` (m) and the orientation error (rad).
#[inline]
pub fn body_error(t: &Matrix4<f64>, target: &Matrix4<f64>) -> (Vector6<f64>, f64, f64) {
    let r = t.fixed_view::<3, 3>(0, 0);
    let rt = target.fixed_view::<3, 3>(0, 0);
    let dp = target.fixed_view::<3, 1>(0, 3) - t.fixed_view::<3, 1>(0, 3);
    let rr = r.tr_mul(&rt);
    let pp = r.tr_mul(&dp);
    se3_log_parts(&rr, &Vector3::new(pp[0], pp[1], pp[2]))
}

/// Position error (m) and orientation error (rad) between two poses: `|p_a - p_b|` and the
/// angle of `R_a^T R_b`.
///
/// For rotations `|R_a - R_b|_F^2 = 2 (3 - tr(R_a^T R_b)) = 8 sin^2(theta / 2)`, so a small
/// angle (every accepted solution's, checked once per closed-form solve) comes from the nine
/// differences, with no matrix product: `theta = 2 asin(x)`, `x = |R_a - R_b|_F / sqrt(8)`,
/// whose series `2x (1 + x^2/6)` is exact to below 2^-53 relative for `x < 1e-5` (the next
/// term is `3x^4/40`). Larger angles go through [`rotation_angle`] of `R_a^T R_b`.
#[inline]
pub fn pose_error(a: &Matrix4<f64>, b: &Matrix4<f64>) -> (f64, f64) {
    let (dx, dy, dz) = (
        a[(0, 3)] - b[(0, 3)],
        a[(1, 3)] - b[(1, 3)],
        a[(2, 3)] - b[(2, 3)],
    );
    let pe = (dx * dx + dy * dy + dz * dz).sqrt();
    let mut f2 = 0.0;
    for j in 0..3 {
        for i in 0..3 {
            let d = a[(i, j)] - b[(i, j)];
            f2 += d * d;
        }
    }
    // x < 1e-5, i.e. f2 / 8 < 1e-10.
    if f2 < 8e-10 {
        let x = (0.125 * f2).sqrt();
        return (pe, 2.0 * x * (1.0 + x * x * (1.0 / 6.0)));
    }
    let ra = a.fixed_view::<3, 3>(0, 0);
    let rb = b.fixed_view::<3, 3>(0, 0);
    (pe, rotation_angle(&(ra.transpose() * rb)))
}

/// Rotation about the unit axis `w` by `theta` (Rodrigues, [`rot_sc`]), with the fused sin/cos
/// of the generated code that the solvers use throughout.
#[inline]
pub fn rot(w: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    let (s, c) = poekin_math::sin_cos(theta);
    rot_sc(w, s, c)
}

/// An angle with its sine and cosine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Angle {
    /// rad, in `(-pi, pi]`.
    pub theta: f64,
    /// `sin(theta)`.
    pub sin: f64,
    /// `cos(theta)`.
    pub cos: f64,
}

impl Angle {
    /// The rotation about `w` by this angle.
    #[inline]
    pub fn rot(&self, w: &Vector3<f64>) -> Matrix3<f64> {
        rot_sc(w, self.sin, self.cos)
    }
}

/// Paden–Kahan subproblem 1: the angle `theta` with `rot(w, theta) u = v` (`w` unit), for
/// vectors with equal components along `w` and equal lengths. `None` when `u` (or `v`) is
/// parallel to `w` (any angle works: a singular configuration).
pub fn subproblem1(w: &Vector3<f64>, u: &Vector3<f64>, v: &Vector3<f64>) -> Option<f64> {
    subproblem1_sc(w, u, v).map(|a| a.theta)
}

/// [`subproblem1`] with the sine and cosine of the angle (no trigonometric call for them).
#[inline]
pub fn subproblem1_sc(w: &Vector3<f64>, u: &Vector3<f64>, v: &Vector3<f64>) -> Option<Angle> {
    subproblem1_xy(w, u, v).map(|a| a.angle())
}

/// An angle solved as its sine and cosine; the angle itself (one `atan2`) only on demand,
/// so that a branch pruned by its sine and cosine costs no inverse-trigonometric call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SinCos {
    /// `h sin(theta)`, `h cos(theta)` for some `h > 0` (the angle is `atan2(y, x)`).
    y: f64,
    x: f64,
    pub sin: f64,
    pub cos: f64,
}

impl SinCos {
    /// The angle (rad, in `[-pi, pi]`): one `atan2` (poekin's, see `ik::atan`).
    #[inline]
    pub fn theta(&self) -> f64 {
        super::atan::atan2(self.y, self.x)
    }

    /// As an [`Angle`] (the angle by libm's `atan2`, as the public subproblems have it).
    #[inline]
    pub fn angle(&self) -> Angle {
        Angle {
            theta: self.y.atan2(self.x),
            sin: self.sin,
            cos: self.cos,
        }
    }

    /// `rot(w, theta)^T v` (`w` unit; Rodrigues on the vector, no matrix).
    #[inline]
    pub fn rot_t(&self, w: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        v * self.cos - w.cross(v) * self.sin + w * (w.dot(v) * (1.0 - self.cos))
    }
}

/// [`subproblem1_sc`] without the angle: its sine and cosine (one square root).
#[inline]
pub(crate) fn subproblem1_xy(
    w: &Vector3<f64>,
    u: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Option<SinCos> {
    let up = u - w * w.dot(u);
    subproblem1_xy_projected(w, &up, up.norm_squared(), v)
}

/// [`subproblem1_xy`] with `u` given by its part `up` perpendicular to `w` and `nu = |up|^2`
/// (precomputed where `u` is fixed, as in the closed form; the same arithmetic).
#[inline]
pub(crate) fn subproblem1_xy_projected(
    w: &Vector3<f64>,
    up: &Vector3<f64>,
    nu: f64,
    v: &Vector3<f64>,
) -> Option<SinCos> {
    let vp = v - w * w.dot(v);
    let nv = vp.norm_squared();
    if nu < 1e-24 || nv < 1e-24 {
        return None;
    }
    let y = w.dot(&up.cross(&vp));
    let x = up.dot(&vp);
    let h = (x * x + y * y).sqrt();
    if h == 0.0 {
        return None;
    }
    // One division instead of two (a solve runs about ten of these; a division's latency
    // is several multiplications').
    let inv = 1.0 / h;
    Some(SinCos {
        y,
        x,
        sin: y * inv,
        cos: x * inv,
    })
}

/// Paden–Kahan subproblem 2: every `(theta1, theta2)` with
/// `rot(w1, theta1) rot(w2, theta2) p = q` for unit, non-parallel `w1`, `w2` and `|p| = |q|`.
/// Writes up to two solutions into `out` and returns how many. A tangent case (gamma^2 within
/// `-1e-12` of 0) gives one solution.
pub fn subproblem2(
    w1: &Vector3<f64>,
    w2: &Vector3<f64>,
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    out: &mut [(f64, f64); 2],
) -> usize {
    let mut sc = [(ZERO, ZERO); 2];
    let n = subproblem2_sc(w1, w2, p, q, &mut sc);
    for k in 0..n {
        out[k] = (sc[k].0.theta, sc[k].1.theta);
    }
    n
}

const ZERO: Angle = Angle {
    theta: 0.0,
    sin: 0.0,
    cos: 1.0,
};

/// [`subproblem2`] with sines and cosines.
#[inline]
pub fn subproblem2_sc(
    w1: &Vector3<f64>,
    w2: &Vector3<f64>,
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    out: &mut [(Angle, Angle); 2],
) -> usize {
    let mut xy = [None; 2];
    let n = subproblem2_xy(w1, w2, p, q, &mut xy);
    for (o, t) in out.iter_mut().zip(&xy[..n]) {
        if let Some((t1, t2)) = t {
            *o = (t1.angle(), t2.angle());
        }
    }
    n
}

/// [`subproblem2_sc`] without the angles (written as `Some`, up to two).
#[inline]
pub(crate) fn subproblem2_xy(
    w1: &Vector3<f64>,
    w2: &Vector3<f64>,
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    out: &mut [Option<(SinCos, SinCos)>; 2],
) -> usize {
    let mut zs = [Vector3::zeros(); 2];
    let nz = subproblem2_z(w1, w2, p, q, &mut zs);
    let mut n = 0;
    for z in &zs[..nz] {
        let (Some(t2), Some(t1)) = (subproblem1_xy(w2, p, z), subproblem1_xy(w1, z, q)) else {
            continue;
        };
        out[n] = Some((t1, t2));
        n += 1;
    }
    n
}

/// The intermediate points of subproblem 2: every `z` with `z = rot(w2, theta2) p` and
/// `rot(w1, theta1) z = q` (up to two; one in the tangent case).
#[inline]
pub fn subproblem2_z(
    w1: &Vector3<f64>,
    w2: &Vector3<f64>,
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    out: &mut [Vector3<f64>; 2],
) -> usize {
    let c12 = w1.dot(w2);
    let den = c12 * c12 - 1.0;
    if den.abs() < 1e-12 {
        return 0;
    }
    // (Reciprocals, as `closed_form::kernels::Sp2` precomputes them: the same roundings.)
    let inv_den = 1.0 / den;
    let alpha = (c12 * w2.dot(p) - w1.dot(q)) * inv_den;
    let beta = (c12 * w1.dot(q) - w2.dot(p)) * inv_den;
    let x = w1.cross(w2);
    let inv_x2 = 1.0 / x.norm_squared();
    let g2 = (p.norm_squared() - alpha * alpha - beta * beta - 2.0 * alpha * beta * c12) * inv_x2;
    if g2 < -1e-12 {
        return 0;
    }
    let g = g2.max(0.0).sqrt();
    let base = w1 * alpha + w2 * beta;
    out[0] = base + x * g;
    if g == 0.0 {
        return 1;
    }
    out[1] = base - x * g;
    2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The difference form of `pose_error` agrees with the angle of `R_a^T R_b` (and with
    /// the angle the rotations were built with) on both sides of its threshold.
    #[test]
    fn pose_error_matches_the_relative_rotation_angle() {
        let mut rng = crate::sample::SplitMix64(5);
        let mut unit = || {
            let v = Vector3::new(
                2.0 * rng.next_f64() - 1.0,
                2.0 * rng.next_f64() - 1.0,
                2.0 * rng.next_f64() - 1.0,
            );
            (v.normalize(), rng.next_f64())
        };
        let mut small = 0;
        for k in 0..20_000 {
            let (w1, a) = unit();
            let (w2, e) = unit();
            // Relative angles from 1e-13 to 3 rad (the threshold is 2e-5).
            let theta = 10f64.powf(-13.0 + 13.5 * e).min(3.0);
            let ra = rot(&w1, 6.0 * a - 3.0);
            let rb = ra * rot(&w2, theta);
            let mut ta = Matrix4::identity();
            let mut tb = Matrix4::identity();
            ta.fixed_view_mut::<3, 3>(0, 0).copy_from(&ra);
            tb.fixed_view_mut::<3, 3>(0, 0).copy_from(&rb);
            let p = Vector3::new(0.1, -0.2, 0.3) * (k as f64 / 20_000.0);
            tb.fixed_view_mut::<3, 1>(0, 3).copy_from(&p);
            let (pe, oe) = pose_error(&ta, &tb);
            assert_eq!(pe, p.norm());
            let want = rotation_angle(&(ra.transpose() * rb));
            // Both are rounding-limited at ~1e-16 absolute; relative agreement above that.
            let tol = 2e-15 + 1e-12 * want;
            assert!((oe - want).abs() <= tol, "{theta:e}: {oe:e} vs {want:e}");
            assert!((oe - theta).abs() <= tol + 1e-15, "{theta:e}: {oe:e}");
            small += usize::from(theta < 2e-5);
        }
        assert!(small > 5_000 && small < 18_000, "{small}");
        // A NaN pose fails every tolerance.
        let nan = Matrix4::from_element(f64::NAN);
        let (pe, oe) = pose_error(&nan, &Matrix4::identity());
        assert!(pe.is_nan() && oe.is_nan());
    }

    #[test]
    fn subproblems_recover_angles() {
        let w1 = Vector3::new(0.0, -1.0, 0.0);
        let w2 = Vector3::new(-1.0, 0.0, 0.0);
        let p = Vector3::new(0.0, 0.0, -1.0);
        let (t1, t2) = (0.7, -0.4);
        let q = rot(&w1, t1) * rot(&w2, t2) * p;
        let mut out = [(0.0, 0.0); 2];
        let n = subproblem2(&w1, &w2, &p, &q, &mut out);
        assert!(n >= 1);
        assert!(
            out[..n]
                .iter()
                .any(|&(a, b)| (a - t1).abs() < 1e-12 && (b - t2).abs() < 1e-12)
        );
        for &(a, b) in &out[..n] {
            assert!((rot(&w1, a) * rot(&w2, b) * p - q).norm() < 1e-12);
        }
    }
}
