//! SO(3): the rotation angle, the logarithm and Rodrigues' exponential of rotations about axes
//! through the origin (unit direction vectors, angles in rad).
//!
//! The SE(3) logarithm built on these is [`super::se3::log`]. [`super::se3::exp_screw`] and
//! [`super::se3::rot_axis`] evaluate the same exponential as the matrix polynomial
//! `I + [w] s + [w]^2 (1 - c)`, whose entries round differently from [`rot_sc`]'s written-out
//! ones: the model's derived poses, the runtime evaluator and `poekin export urdf` print those
//! bits, the IK prints the ones of [`rot_sc`], so each keeps its evaluation.

use nalgebra::{Matrix3, Vector3};

/// `vee((R - R^T) / 2) = sin(theta) * axis`.
#[inline]
pub fn skew_part(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (r[(2, 1)] - r[(1, 2)]),
        0.5 * (r[(0, 2)] - r[(2, 0)]),
        0.5 * (r[(1, 0)] - r[(0, 1)]),
    )
}

/// Rotation angle of `r` in `[0, pi]` (rad): `atan2` of the skew part's norm and
/// `(tr R - 1) / 2`, accurate near 0 and near pi (where `acos` of the trace is not).
#[inline]
pub fn rotation_angle(r: &Matrix3<f64>) -> f64 {
    let s = skew_part(r).norm();
    let c = 0.5 * (r.trace() - 1.0);
    // The angles of verified IK solutions are ~1e-15: atan(t) = t - t^3/3 + t^5/5 - ...,
    // whose t^5 term is below 2^-53 relative for t < 1e-5 (no libm call on that hot path).
    if c > 0.0 && s < 1e-5 * c {
        let t = s / c;
        return t - t * t * t * (1.0 / 3.0);
    }
    s.atan2(c)
}

/// `log(R)` as the rotation vector `axis * theta` (rad), `theta` in `[0, pi]`.
#[inline]
pub fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    let a = skew_part(r);
    let s = a.norm();
    let c = 0.5 * (r.trace() - 1.0);
    log_from(r, &a, s, c, s.atan2(c))
}

/// [`log`] of `r` given its skew part `a`, `s = |a|`, `c = (tr R - 1) / 2` and the angle
/// `theta = atan2(s, c)` (shared with [`super::se3::log_parts`], which needs them too).
#[inline]
pub(crate) fn log_from(
    r: &Matrix3<f64>,
    a: &Vector3<f64>,
    s: f64,
    c: f64,
    theta: f64,
) -> Vector3<f64> {
    if c > -0.9 {
        // Away from pi: the skew part carries the axis accurately.
        if s < 1e-300 {
            return Vector3::zeros();
        }
        let k = if theta < 1e-6 {
            1.0 + theta * theta / 6.0
        } else {
            theta / s
        };
        return a * k;
    }
    log_near_pi(r, a, c, theta)
}

/// Near pi the skew part vanishes with `sin(theta)`; the symmetric part
/// `B = (1 - c) w w^T` carries the axis, the skew part only its sign.
#[cold]
fn log_near_pi(r: &Matrix3<f64>, a: &Vector3<f64>, c: f64, theta: f64) -> Vector3<f64> {
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * c;
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let denom = ((1.0 - c) * b[(k, k)].max(0.0)).sqrt();
    if denom == 0.0 {
        return Vector3::zeros();
    }
    let mut w = b.column(k).into_owned() / denom;
    if w.dot(a) < 0.0 {
        w = -w;
    }
    w.normalize() * theta
}

/// `exp` of the rotation vector `w` (rad): the rotation about `w / |w|` by `|w|` ([`rot`]),
/// the identity for `w = 0`. The inverse of [`log`].
pub fn exp(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta = w.norm();
    if theta == 0.0 {
        return Matrix3::identity();
    }
    rot(&(w / theta), theta)
}

/// Rotation about the unit axis `w` by `theta` rad (Rodrigues, [`rot_sc`]).
#[inline]
pub fn rot(w: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    rot_sc(w, s, c)
}

/// Rotation about the unit axis `w` by the angle whose sine and cosine are `s`, `c`:
/// `I + [w] s + [w]^2 (1 - c)` entry by entry (no trigonometric call).
#[inline]
pub fn rot_sc(w: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let k = 1.0 - c;
    let (x, y, z) = (w.x, w.y, w.z);
    Matrix3::new(
        c + k * x * x,
        k * x * y - s * z,
        k * x * z + s * y,
        k * x * y + s * z,
        c + k * y * y,
        k * y * z - s * x,
        k * x * z - s * y,
        k * y * z + s * x,
        c + k * z * z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_inverts_rot() {
        let cases = [
            (Vector3::new(0.3, -0.5, 0.81), 1e-9),
            (Vector3::new(0.3, -0.5, 0.81), 0.4),
            (Vector3::new(0.0, 0.0, 1.0), 3.0),
            (Vector3::new(1.0, 2.0, -2.0), std::f64::consts::PI - 1e-9),
            (Vector3::new(1.0, 2.0, -2.0), std::f64::consts::PI),
        ];
        for (axis, theta) in cases {
            let w = axis.normalize();
            let r = rot(&w, theta);
            let back = log(&r);
            assert!((back - w * theta).norm() < 1e-9, "theta {theta}: {back}");
            assert!((rotation_angle(&r) - theta).abs() < 1e-12);
        }
        assert_eq!(log(&Matrix3::identity()), Vector3::zeros());
    }

    #[test]
    fn exp_inverts_log_and_agrees_with_nalgebra() {
        assert_eq!(exp(&Vector3::zeros()), Matrix3::identity());
        for w in [
            Vector3::new(0.3, -0.5, 0.81),
            Vector3::new(1e-9, 0.0, -2e-9),
            Vector3::new(0.0, 3.0, 0.1),
        ] {
            let r = exp(&w);
            // nalgebra's Rodrigues, an independent implementation.
            let n = nalgebra::Rotation3::new(w).into_inner();
            assert!((r - n).abs().max() < 1e-15, "{w:?}");
            assert!((log(&r) - w).norm() < 1e-15 * (1.0 + w.norm()), "{w:?}");
        }
    }

    #[test]
    fn small_rotation_angles_match_atan2() {
        let w = Vector3::new(0.3, -0.5, 0.81).normalize();
        // Not below ~1e-154: the skew part's norm squares its entries, which underflow there
        // (the plain atan2 form returns 0 as well).
        for theta in [
            0.0, 1e-150, 1e-15, 3e-12, 1e-9, 2e-7, 1e-6, 9e-6, 1.1e-5, 1e-3,
        ] {
            let r = rot(&w, theta);
            let s = skew_part(&r).norm();
            let c = 0.5 * (r.trace() - 1.0);
            let got = rotation_angle(&r);
            assert!(
                (got - s.atan2(c)).abs() <= 2.0 * f64::EPSILON * got,
                "{theta}: {got:e} vs {:e}",
                s.atan2(c)
            );
            assert!((got - theta).abs() <= 4e-15 * theta, "{theta}: {got:e}");
        }
    }

    /// The matrix polynomial of `se3::rot_axis` and the written-out entries agree to rounding.
    #[test]
    fn rot_matches_the_matrix_polynomial() {
        let z = Vector3::z();
        for theta in [0.0, 1e-12, 1e-6, 0.3, 3.0] {
            let r = super::super::se3::rot_axis(&z, theta);
            assert!((rot(&z, theta) - r).abs().max() <= 4.0 * f64::EPSILON);
            let got = rotation_angle(&r);
            assert!(
                (got - theta).abs() <= 1e-15 * theta.max(1.0),
                "{theta}: {got}"
            );
        }
        let w = Vector3::new(1.0, 2.0, -2.0).normalize();
        for theta in [-2.5, 0.4, 3.1] {
            let d = rot(&w, theta) - super::super::se3::rot_axis(&w, theta);
            assert!(d.abs().max() <= 4.0 * f64::EPSILON, "{theta}: {d}");
        }
    }
}
