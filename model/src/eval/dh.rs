//! The DH table link by link: FK and the geometric Jacobian of any row of the DH tree,
//! independent of the screws (it is what the PoE model is checked against).

use nalgebra::{Matrix4, Matrix6xX};

use crate::dh;
use crate::model::{Dh, DhKind, Model};

/// Pose of the last row of `chain` (row indices from the base outwards, as
/// [`Dh::chain`] gives them) and, when `jacobian` is given, its space Jacobian written column
/// by column (`[omega; v]` per joint, overwritten; one column per joint of the model). Each
/// jointed row contributes the world screw of its current axis, times its gains.
/// Allocation-free, for engines that evaluate one row many times.
pub fn chain_fk_jacobian(
    table: &Dh,
    chain: &[usize],
    q: &[f64],
    mut jacobian: Option<&mut [[f64; 6]]>,
) -> Matrix4<f64> {
    if let Some(j) = jacobian.as_deref_mut() {
        j.fill([0.0; 6]);
    }
    let mut t = Matrix4::<f64>::identity();
    for &k in chain {
        let r = &table.rows[k];
        let x: f64 = r.drive.iter().map(|g| g.gain * q[g.joint]).sum();
        let parent = t;
        t = parent * dh::row_transform(table.convention, r, x);
        let Some(j) = jacobian.as_deref_mut() else {
            continue;
        };
        if r.kind == DhKind::Fixed {
            continue;
        }
        let (z, p) = dh::row_axis(table.convention, r, &parent, &t);
        let (w, v) = dh::screw_of_axis(r.kind, &z, &p);
        let col = [w.x, w.y, w.z, v.x, v.y, v.z];
        for g in &r.drive {
            for (c, x) in j[g.joint].iter_mut().zip(col) {
                *c += x * g.gain;
            }
        }
    }
    t
}

/// Base-frame pose of DH row `row`; the identity for a model without a DH table.
pub fn fk(model: &Model, row: usize, q: &[f64]) -> Matrix4<f64> {
    match model.dh.as_ref() {
        Some(table) => chain_fk_jacobian(table, &table.chain(row), q, None),
        None => Matrix4::identity(),
    }
}

/// Pose and space Jacobian (6×dof) of DH row `row`; identity and zeros for a model without a
/// DH table.
pub fn fk_jacobian_space(model: &Model, row: usize, q: &[f64]) -> (Matrix4<f64>, Matrix6xX<f64>) {
    let mut cols = vec![[0.0; 6]; model.dof()];
    let t = match model.dh.as_ref() {
        Some(table) => chain_fk_jacobian(table, &table.chain(row), q, Some(&mut cols)),
        None => Matrix4::identity(),
    };
    (t, Matrix6xX::from_fn(model.dof(), |i, c| cols[c][i]))
}
