//! Spatial algebra with twists `[omega; v]` and wrenches `[moment; force]` in one frame.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use poekin_model::geometry::se3::skew;

fn ang(x: &Vector6<f64>) -> Vector3<f64> {
    x.fixed_rows::<3>(0).into_owned()
}

fn lin(x: &Vector6<f64>) -> Vector3<f64> {
    x.fixed_rows::<3>(3).into_owned()
}

fn join(a: Vector3<f64>, b: Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// `ad_V X = [w x w_x; v x w_x + w x v_x]` (the Lie bracket `[V, X]`).
pub(crate) fn ad(v: &Vector6<f64>, x: &Vector6<f64>) -> Vector6<f64> {
    let (w, u) = (ang(v), lin(v));
    let (wx, ux) = (ang(x), lin(x));
    join(w.cross(&wx), u.cross(&wx) + w.cross(&ux))
}

/// `ad_V^T F = -[w x n + v x f; w x f]` for a wrench `F = [n; f]`.
pub(crate) fn ad_transpose(v: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (w, u) = (ang(v), lin(v));
    let (n, fl) = (ang(f), lin(f));
    -join(w.cross(&n) + u.cross(&fl), w.cross(&fl))
}

/// Spatial inertia about the frame origin from the 10 standard parameters
/// `[m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` (`h = m c`, `I` about the origin):
/// `G = [[I, [h]], [[h]^T, m 1]]`, so that `V^T G V / 2` is the kinetic energy.
pub(crate) fn inertia(p: &[f64; 10]) -> Matrix6<f64> {
    let h = Vector3::new(p[1], p[2], p[3]);
    let i = Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]);
    let s = skew(&h);
    let mut g = Matrix6::zeros();
    g.fixed_view_mut::<3, 3>(0, 0).copy_from(&i);
    g.fixed_view_mut::<3, 3>(0, 3).copy_from(&s);
    g.fixed_view_mut::<3, 3>(3, 0).copy_from(&s.transpose());
    g.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * p[0]));
    g
}

/// Newton–Euler wrench of a body: `F = G A - ad_V^T (G V)` with body twist `V` and its time
/// derivative `A` (gravity included as a base acceleration), all in one frame.
pub(crate) fn wrench(g: &Matrix6<f64>, v: &Vector6<f64>, a: &Vector6<f64>) -> Vector6<f64> {
    g * a - ad_transpose(v, &(g * v))
}
