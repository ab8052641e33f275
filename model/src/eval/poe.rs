//! Product of exponentials over the model's raw screws (every screw of a planar group on its
//! own, unlike the folded chains of [`crate::ir::fold`] that the runtime engine and the
//! generated code evaluate).

use nalgebra::{Matrix4, Matrix6xX, Vector3, Vector6};

use crate::geometry::se3;
use crate::model::{Model, Screw};

/// `theta = offset + sum gain * q[joint]` (rad or m).
pub fn screw_value(screw: &Screw, q: &[f64]) -> f64 {
    screw
        .drive
        .iter()
        .fold(screw.offset, |acc, g| acc + g.gain * q[g.joint])
}

fn screw_twist(s: &Screw) -> Vector6<f64> {
    Vector6::new(s.omega.x, s.omega.y, s.omega.z, s.v.x, s.v.y, s.v.z)
}

/// Space-form FK of `frame`: `exp([S_1] theta_1) … exp([S_m] theta_m) M`, base frame.
pub fn fk_space(model: &Model, frame: usize, q: &[f64]) -> Matrix4<f64> {
    let f = &model.frames[frame];
    let mut t = Matrix4::<f64>::identity();
    for &i in &f.path {
        let s = &model.screws[i];
        t *= se3::exp_screw(&s.omega, &s.v, screw_value(s, q));
    }
    t * f.home
}

/// Body-form FK of `frame`: `M exp([B_1] theta_1) … exp([B_m] theta_m)` with
/// `B_i = Ad(M^-1) S_i`; the same pose as [`fk_space`], computed independently.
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

/// FK and the joint-space space Jacobian (6×dof) of `frame`. Each screw's column is
/// `Ad(T_prefix) S_i`; a joint's column is the sum of its screws' columns times their gains
/// (the planar group rule).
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
