//! The DH evaluator: link-by-link FK and the geometric Jacobian of any row of the DH tree,
//! independent of the screws (it is what the PoE model is checked against).

use nalgebra::{Matrix4, Matrix6xX, Vector6};
use poekin_model::dh;
use poekin_model::model::{DhKind, Model};

fn rows_world(model: &Model, row: usize, q: &[f64]) -> Vec<(usize, Matrix4<f64>, Matrix4<f64>)> {
    let Some(table) = model.dh.as_ref() else {
        return Vec::new();
    };
    let mut t = Matrix4::<f64>::identity();
    let mut out = Vec::new();
    for k in table.chain(row) {
        let r = &table.rows[k];
        let x: f64 = r.drive.iter().map(|g| g.gain * q[g.joint]).sum();
        let parent = t;
        t = parent * dh::row_transform(table.convention, r, x);
        out.push((k, parent, t));
    }
    out
}

/// Base-frame pose of DH row `row`.
pub fn fk(model: &Model, row: usize, q: &[f64]) -> Matrix4<f64> {
    rows_world(model, row, q)
        .last()
        .map_or(Matrix4::identity(), |r| r.2)
}

/// Pose and space Jacobian of DH row `row`: each jointed row on the chain contributes the world
/// screw of its current axis, times its gains.
pub fn fk_jacobian_space(model: &Model, row: usize, q: &[f64]) -> (Matrix4<f64>, Matrix6xX<f64>) {
    let mut j = Matrix6xX::zeros(model.dof());
    let Some(table) = model.dh.as_ref() else {
        return (Matrix4::identity(), j);
    };
    let chain = rows_world(model, row, q);
    for (k, parent, own) in &chain {
        let r = &table.rows[*k];
        if r.kind == DhKind::Fixed {
            continue;
        }
        let (z, p) = dh::row_axis(table.convention, r, parent, own);
        let (w, v) = dh::screw_of_axis(r.kind, &z, &p);
        let col = Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z);
        for g in &r.drive {
            let mut c = j.column_mut(g.joint);
            c += col * g.gain;
        }
    }
    (chain.last().map_or(Matrix4::identity(), |r| r.2), j)
}
