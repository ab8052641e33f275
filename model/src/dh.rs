//! Denavit–Hartenberg link transforms (modified and standard) and the screws they imply.

use nalgebra::{Matrix4, Vector3};

use crate::model::DhRow;
use crate::spec::{DhConvention, DhKind};

/// Transform from a row's parent frame to its own frame, for a joint contribution
/// `x = sum gain * q` (rad added to theta for revolute rows, m added to d for prismatic rows).
///
/// Constant angles keep exact sines/cosines: `cos(theta0 + x)` is expanded as
/// `c0 cos x - s0 sin x`, so a right-angle offset contributes no rounding noise.
pub fn row_transform(conv: DhConvention, row: &DhRow, x: f64) -> Matrix4<f64> {
    if let Some(t) = row.transform {
        // A URDF-shaped jointed row moves about/along its axis after its origin.
        return match &row.axis {
            Some(axis) if x != 0.0 => t * crate::origin::motion(row.kind, axis, x),
            _ => t,
        };
    }
    let (st0, ct0) = row.theta.sin_cos();
    let (st, ct, d) = match row.kind {
        DhKind::Revolute if x != 0.0 => {
            let (sx, cx) = x.sin_cos();
            (st0 * cx + ct0 * sx, ct0 * cx - st0 * sx, row.d)
        }
        DhKind::Prismatic => (st0, ct0, row.d + x),
        _ => (st0, ct0, row.d),
    };
    let (sa, ca) = row.alpha.sin_cos();
    let a = row.a;
    match conv {
        DhConvention::Modified => Matrix4::new(
            ct,
            -st,
            0.0,
            a, //
            st * ca,
            ct * ca,
            -sa,
            -sa * d, //
            st * sa,
            ct * sa,
            ca,
            ca * d, //
            0.0,
            0.0,
            0.0,
            1.0,
        ),
        DhConvention::Standard => Matrix4::new(
            ct,
            -st * ca,
            st * sa,
            a * ct, //
            st,
            ct * ca,
            -ct * sa,
            a * st, //
            0.0,
            sa,
            ca,
            d, //
            0.0,
            0.0,
            0.0,
            1.0,
        ),
    }
}

/// The world-frame joint axis `(z, p)` of a row, given the world pose of its parent and of
/// itself: a modified-DH joint moves about/along its own z axis, a standard-DH joint about/along
/// its parent's z axis.
pub fn joint_axis(
    conv: DhConvention,
    parent: &Matrix4<f64>,
    own: &Matrix4<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let t = match conv {
        DhConvention::Modified => own,
        DhConvention::Standard => parent,
    };
    (
        Vector3::new(t[(0, 2)], t[(1, 2)], t[(2, 2)]),
        Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]),
    )
}

/// The world-frame joint axis `(z, p)` of any row: a URDF-shaped row's `axis` mapped by the
/// rotation of its own world pose (through its origin), else the DH convention's z axis.
pub fn row_axis(
    conv: DhConvention,
    row: &DhRow,
    parent: &Matrix4<f64>,
    own: &Matrix4<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    match &row.axis {
        Some(axis) => (
            own.fixed_view::<3, 3>(0, 0) * axis,
            Vector3::new(own[(0, 3)], own[(1, 3)], own[(2, 3)]),
        ),
        None => joint_axis(conv, parent, own),
    }
}

/// Space screw `(omega, v)` of a jointed row from its world axis: revolute `[z; p × z]`,
/// prismatic `[0; z]`.
pub fn screw_of_axis(
    kind: DhKind,
    z: &Vector3<f64>,
    p: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    match kind {
        DhKind::Prismatic => (Vector3::zeros(), *z),
        _ => (*z, p.cross(z)),
    }
}
