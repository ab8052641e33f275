//! Jacobians of other kinds from the space Jacobian (what every engine computes).

use nalgebra::{Matrix3xX, Matrix4, Matrix6xX, Vector3};
use poekin_model::geometry::se3;

/// Body Jacobian from the space one: `J_b = Ad(T^-1) J_s`, columns `[omega_b; v_b]` in the
/// frame itself; `t` is the frame's pose in the base frame (m).
pub fn space_to_body(t: &Matrix4<f64>, js: &Matrix6xX<f64>) -> Matrix6xX<f64> {
    let ad = se3::adjoint(&se3::inverse(t));
    ad * js
}

/// Origin-velocity Jacobian (3×n, m/s per unit joint velocity, base coordinates) from the
/// space one: `pdot = v_s + omega_s × p`, `p` the frame's origin in the base frame (m).
pub fn space_to_analytic(t: &Matrix4<f64>, js: &Matrix6xX<f64>) -> Matrix3xX<f64> {
    let p = se3::translation(t);
    let mut ja = Matrix3xX::zeros(js.ncols());
    for c in 0..js.ncols() {
        let w = Vector3::new(js[(0, c)], js[(1, c)], js[(2, c)]);
        let v = Vector3::new(js[(3, c)], js[(4, c)], js[(5, c)]);
        ja.set_column(c, &(v + w.cross(&p)));
    }
    ja
}
