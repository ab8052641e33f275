//! The generic product-of-exponentials evaluator: FK (space and body form) and Jacobians of
//! any frame of any validated model. Inputs are assumed checked by [`crate::Robot`].

use nalgebra::{Matrix3xX, Matrix4, Matrix6xX, Vector3, Vector6};
use poekin_model::geometry::se3;
use poekin_model::model::{Model, Screw};

/// `theta = sum gain * q[joint] + offset` (rad or m).
pub fn screw_value(screw: &Screw, q: &[f64]) -> f64 {
    screw
        .drive
        .iter()
        .fold(screw.offset, |acc, g| acc + g.gain * q[g.joint])
}

fn screw_twist(s: &Screw) -> Vector6<f64> {
    Vector6::new(s.omega.x, s.omega.y, s.omega.z, s.v.x, s.v.y, s.v.z)
}

/// Space-form FK of `frame`: base-frame pose.
pub fn fk_space(model: &Model, frame: usize, q: &[f64]) -> Matrix4<f64> {
    let f = &model.frames[frame];
    let mut t = Matrix4::<f64>::identity();
    for &i in &f.path {
        let s = &model.screws[i];
        t *= se3::exp_screw(&s.omega, &s.v, screw_value(s, q));
    }
    t * f.home
}

/// Body-form FK of `frame`: `M prod exp([B_i] theta_i)`, `B_i = Ad(M^-1) S_i`; the same pose as
/// [`fk_space`], computed independently.
pub fn fk_body(model: &Model, frame: usize, q: &[f64]) -> Matrix4<f64> {
    let f = &model.frames[frame];
    let minv = se3::inverse(&f.home);
    let mut t = f.home;
    for &i in &f.path {
        let s = &model.screws[i];
        let b = se3::adjoint_apply(&minv, &screw_twist(s));
        let w = Vector3::new(b[0], b[1], b[2]);
        let v = Vector3::new(b[3], b[4], b[5]);
        t *= se3::exp_screw(&w, &v, screw_value(s, q));
    }
    t
}

/// FK and the joint-space space Jacobian of `frame`. Each screw's column is `Ad(T_prefix) S_i`;
/// a joint's column is the sum of its screws' columns times their gains (the planar group rule).
pub fn fk_jacobian_space(model: &Model, frame: usize, q: &[f64]) -> (Matrix4<f64>, Matrix6xX<f64>) {
    let f = &model.frames[frame];
    let mut j = Matrix6xX::zeros(model.dof());
    let mut t = Matrix4::<f64>::identity();
    for &i in &f.path {
        let s = &model.screws[i];
        let col = se3::adjoint_apply(&t, &screw_twist(s));
        for g in &s.drive {
            let mut c = j.column_mut(g.joint);
            c += col * g.gain;
        }
        t *= se3::exp_screw(&s.omega, &s.v, screw_value(s, q));
    }
    (t * f.home, j)
}

/// Body Jacobian from the space one: `J_b = Ad(T^-1) J_s`.
pub fn space_to_body(t: &Matrix4<f64>, js: &Matrix6xX<f64>) -> Matrix6xX<f64> {
    let ad = se3::adjoint(&se3::inverse(t));
    ad * js
}

/// Origin-velocity Jacobian from the space one: `pdot = v_s + omega_s × p`.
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
