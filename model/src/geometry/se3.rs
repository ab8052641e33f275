//! SE(3) helpers shared by the model builder, the runtime evaluator, the IK and the emitter's
//! tests: the exponential of a screw, the logarithm, inverses and adjoints.
//!
//! Conventions: twists are `[omega; v]` (angular first, Lynch & Park); poses are homogeneous
//! 4x4 matrices in metres; angles are radians.

use nalgebra::{Matrix3, Matrix4, Matrix6, Vector3, Vector6};

use super::so3;

/// Skew-symmetric matrix `[w]` with `[w] x = w × x`.
pub fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Builds a homogeneous transform from a rotation and a translation (metres).
pub fn from_parts(r: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix4<f64> {
    let mut t = Matrix4::identity();
    t.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    t.fixed_view_mut::<3, 1>(0, 3).copy_from(p);
    t
}

/// Rotation block of a homogeneous transform.
pub fn rotation(t: &Matrix4<f64>) -> Matrix3<f64> {
    t.fixed_view::<3, 3>(0, 0).into_owned()
}

/// Translation column of a homogeneous transform (metres).
pub fn translation(t: &Matrix4<f64>) -> Vector3<f64> {
    t.fixed_view::<3, 1>(0, 3).into_owned()
}

/// Exact inverse of a rigid transform: `[R^T, -R^T p; 0, 1]`.
pub fn inverse(t: &Matrix4<f64>) -> Matrix4<f64> {
    let rt = rotation(t).transpose();
    from_parts(&rt, &(-(rt * translation(t))))
}

/// Adjoint `Ad(T) = [[R, 0], [[p] R, R]]`, mapping twists `[omega; v]` from the frame of `T`
/// to the frame `T` is expressed in.
pub fn adjoint(t: &Matrix4<f64>) -> Matrix6<f64> {
    let r = rotation(t);
    let pr = skew(&translation(t)) * r;
    let mut ad = Matrix6::zeros();
    ad.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    ad.fixed_view_mut::<3, 3>(3, 0).copy_from(&pr);
    ad.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    ad
}

/// `exp([S] theta)` for a screw `S = [omega; v]` with `|omega| = 1` (revolute, `theta` in rad)
/// or `omega = 0, |v| = 1` (prismatic, `theta` in m).
pub fn exp_screw(omega: &Vector3<f64>, v: &Vector3<f64>, theta: f64) -> Matrix4<f64> {
    if omega.x == 0.0 && omega.y == 0.0 && omega.z == 0.0 {
        return from_parts(&Matrix3::identity(), &(v * theta));
    }
    let (s, c) = theta.sin_cos();
    let w = skew(omega);
    let w2 = w * w;
    let r = rodrigues(&w, &w2, s, c);
    let g = Matrix3::identity() * theta + w * (1.0 - c) + w2 * (theta - s);
    from_parts(&r, &(g * v))
}

/// Rotation about the unit axis `axis` by `theta` rad: the rotation block of [`exp_screw`]
/// (Rodrigues as a matrix polynomial; see [`so3`] for why [`so3::rot`] is evaluated apart).
pub fn rot_axis(axis: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    let w = skew(axis);
    rodrigues(&w, &(w * w), s, c)
}

/// `I + [w] s + [w]^2 (1 - c)` from `[w]` and `[w]^2`.
fn rodrigues(w: &Matrix3<f64>, w2: &Matrix3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::identity() + w * s + w2 * (1.0 - c)
}

/// `log(T)` as the twist `[omega * theta; v * theta]` with `exp([S]) = T`.
pub fn log(t: &Matrix4<f64>) -> Vector6<f64> {
    log_parts(&rotation(t), &translation(t)).0
}

/// `log` of the rigid transform `(r, p)`, with `theta` (the rotation angle, rad) and `|p|`.
/// No trigonometric call besides one `atan2`.
#[inline]
pub fn log_parts(r: &Matrix3<f64>, p: &Vector3<f64>) -> (Vector6<f64>, f64, f64) {
    let a = so3::skew_part(r);
    let s = a.norm();
    let c = 0.5 * (r.trace() - 1.0);
    let theta = s.atan2(c);
    let phi = so3::log_from(r, &a, s, c, theta);
    // V^-1 = I - [phi]/2 + k [phi]^2, k = (1 - (theta/2) cot(theta/2)) / theta^2, with
    // cot(theta/2) = (1 + c) / s = s / (1 - c).
    let k = if theta < 1e-3 {
        let t2 = theta * theta;
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    } else {
        let cot = if c > 0.0 {
            (1.0 + c) / s
        } else {
            s / (1.0 - c)
        };
        (1.0 - 0.5 * theta * cot) / (theta * theta)
    };
    let pxp = phi.cross(p);
    let v = p - pxp * 0.5 + phi.cross(&pxp) * k;
    (
        Vector6::new(phi.x, phi.y, phi.z, v.x, v.y, v.z),
        theta,
        p.norm(),
    )
}

/// Maps a twist through `Ad(T)`.
pub fn adjoint_apply(t: &Matrix4<f64>, twist: &Vector6<f64>) -> Vector6<f64> {
    let r = rotation(t);
    let w = r * twist.fixed_rows::<3>(0);
    let v = r * twist.fixed_rows::<3>(3) + translation(t).cross(&w);
    Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z)
}

/// Checks that `t` is in SE(3): finite, orthonormal rotation (each entry of `R^T R - I` within
/// `tol`), `det R = +1` within `tol`, bottom row exactly `0 0 0 1`. Returns the problem found.
pub fn check_se3(t: &Matrix4<f64>, tol: f64) -> Result<(), String> {
    if t.iter().any(|x| !x.is_finite()) {
        return Err("contains NaN or infinity".into());
    }
    let bottom = [t[(3, 0)], t[(3, 1)], t[(3, 2)], t[(3, 3)]];
    if bottom != [0.0, 0.0, 0.0, 1.0] {
        return Err(format!("bottom row must be [0, 0, 0, 1], found {bottom:?}"));
    }
    let r = rotation(t);
    let err = (r.transpose() * r - Matrix3::identity()).abs().max();
    if err > tol {
        return Err(format!(
            "rotation block is not orthonormal: max |R^T R - I| = {err:.3e} > {tol:e}"
        ));
    }
    let det = r.determinant();
    if (det - 1.0).abs() > tol {
        return Err(format!("rotation block has det {det:.6} (must be +1)"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_inverts_exp() {
        let cases = [
            (Vector3::new(0.3, -0.5, 0.81), 1e-9),
            (Vector3::new(0.3, -0.5, 0.81), 0.4),
            (Vector3::new(0.0, 0.0, 1.0), 3.0),
            (Vector3::new(1.0, 2.0, -2.0), std::f64::consts::PI - 1e-9),
            (Vector3::new(1.0, 2.0, -2.0), std::f64::consts::PI),
        ];
        for (axis, theta) in cases {
            let w = axis.normalize();
            let v = Vector3::new(0.1, -0.2, 0.05);
            let v = v - w * w.dot(&v) + w * 0.03;
            let t = exp_screw(&w, &v, theta);
            let s = log(&t);
            let back = exp_screw(
                &(s.fixed_rows::<3>(0) / theta),
                &(s.fixed_rows::<3>(3) / theta),
                theta,
            );
            assert!(
                (back - t).abs().max() < 1e-12,
                "theta {theta}: {back} vs {t}"
            );
            assert_eq!(log_parts(&rotation(&t), &translation(&t)).0, s);
        }
        assert_eq!(log(&Matrix4::identity()), Vector6::zeros());
    }
}
