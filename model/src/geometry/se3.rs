//! SE(3) helpers shared by the model builder, the runtime evaluator and the emitter's tests.
//!
//! Conventions: twists are `[omega; v]` (angular first, Lynch & Park); poses are homogeneous
//! 4x4 matrices in metres; angles are radians.

use nalgebra::{Matrix3, Matrix4, Matrix6, Vector3, Vector6};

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
    let r = Matrix3::identity() + w * s + w2 * (1.0 - c);
    let g = Matrix3::identity() * theta + w * (1.0 - c) + w2 * (theta - s);
    from_parts(&r, &(g * v))
}

/// Rotation about the unit axis `axis` by `theta` rad (Rodrigues).
pub fn rot_axis(axis: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    let w = skew(axis);
    Matrix3::identity() + w * s + w * w * (1.0 - c)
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
