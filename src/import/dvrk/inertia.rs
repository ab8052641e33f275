//! The dVRK files' mass data as the spec's `[dynamics]` section.
//!
//! cisst's `robMass::ReadMass` reads per link a mass, a centre of mass in the link's DH frame,
//! principal moments `D = diag(Ixx, Iyy, Izz)` and principal axes `e1 = (x1, x2, x3)`,
//! `e2 = (y1, y2, y3)`, `e3 = (z1, z2, z3)`, normalised, as the columns of `V`; its
//! `MomentOfInertiaAtCOM` is `Vᵀ D V`. The spec gets that tensor, about the centre of mass, so
//! that poekin's dynamics use the inertia the dVRK's own code uses. (For the identity axes of
//! every published file both readings agree; for other axes cisst's `Vᵀ D V` is the tensor
//! whose principal axes are the rows of `V`, and that is what is kept.)
//!
//! Gravity is cisst's `robManipulator::RNE` convention: the base accelerates by `g = 9.81` m/s²
//! along its z axis, i.e. gravity `[0, 0, -9.81]` in the base frame. A mounted arm's base is
//! rarely level, so the section says to set it.

use super::read::LinkMass;
use crate::import::spec_writer::{SpecWriter, Value, floats};

/// Largest admitted `|VᵀV - I|` entry of the normalised principal axes: cisst builds a
/// rotation matrix from them, which must be orthonormal.
pub(crate) const AXES_TOL: f64 = 1e-6;

/// The normalised principal axes as the columns of `V`, or `None` if one is zero or they are
/// not orthonormal (to [`AXES_TOL`]) with positive determinant.
pub(crate) fn principal_axes(axes: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let mut e = [[0.0; 3]; 3];
    for (k, a) in axes.iter().enumerate() {
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if !n.is_finite() || n <= 0.0 {
            return None;
        }
        e[k] = [a[0] / n, a[1] / n, a[2] / n];
    }
    for i in 0..3 {
        for j in 0..3 {
            let d: f64 = (0..3).map(|r| e[i][r] * e[j][r]).sum();
            let want = if i == j { 1.0 } else { 0.0 };
            if (d - want).abs() > AXES_TOL {
                return None;
            }
        }
    }
    let det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1])
        - e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0])
        + e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
    if det <= 0.0 {
        return None;
    }
    // V[r][c] = e_c[r]: the axes are columns.
    let mut v = [[0.0; 3]; 3];
    for (c, ec) in e.iter().enumerate() {
        for r in 0..3 {
            v[r][c] = ec[r];
        }
    }
    Some(v)
}

/// cisst's inertia about the centre of mass, `Vᵀ D V` (kg m²), in the link's frame axes.
pub(crate) fn inertia_at_com(m: &LinkMass) -> Option<[[f64; 3]; 3]> {
    let v = principal_axes(&m.axes)?;
    let mut i = [[0.0; 3]; 3];
    for (r, row) in i.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| v[k][r] * m.moments[k] * v[k][c]).sum();
        }
    }
    Some(i)
}

/// The `[dynamics]` section for the links with mass data (empty if none). A link whose mass
/// is 0 is no body (cisst's default for a link without data); it is listed in a comment so
/// that nothing in the file is dropped unseen, and if no link has mass there is no table.
pub(crate) fn dynamics_section(masses: &[LinkMass]) -> String {
    if masses.is_empty() {
        return String::new();
    }
    let mut out = SpecWriter::new();
    let no_body = |out: &mut SpecWriter, m: &LinkMass| {
        out.blank().comment(&format!(
            "{}: mass 0 kg in the dVRK file (com = {} m, moments = {} kg m^2): no body",
            m.row,
            floats(&m.com),
            floats(&m.moments)
        ));
    };
    if masses.iter().all(|m| m.mass == 0.0) {
        // No body: no `[dynamics]` table (a spec with one is a dynamics spec), only the record.
        for m in masses {
            no_body(&mut out, m);
        }
        return out.finish();
    }
    out.blank()
        .comment("Mass data of the dVRK file (cisst robMass: centre of mass in the link's DH frame,")
        .comment("inertia about it = V^T diag(Ixx, Iyy, Izz) V). Gravity is cisst's convention, -9.81 m/s^2")
        .comment("along the base z axis: set it to your arm's mounting.")
        .table("dynamics")
        .key("gravity", &[0.0, 0.0, -9.81]);
    for m in masses {
        if m.mass == 0.0 {
            no_body(&mut out, m);
            continue;
        }
        // The reader refuses axes that are not a rotation, so this is Some.
        let Some(i) = inertia_at_com(m) else { continue };
        out.blank()
            .array_table("dynamics.bodies")
            .key("frame", &m.row)
            .key("mass", m.mass)
            .key("com", &m.com)
            .key(
                "inertia",
                Value::inline([
                    ("xx", i[0][0]),
                    ("yy", i[1][1]),
                    ("zz", i[2][2]),
                    ("xy", i[0][1]),
                    ("xz", i[0][2]),
                    ("yz", i[1][2]),
                ]),
            )
            .key("inertia_about", "com")
            .key(
                "description",
                format!(
                    "dVRK mass data: principal moments {} kg m^2, axes {}, {}, {}",
                    floats(&m.moments),
                    floats(&m.axes[0]),
                    floats(&m.axes[1]),
                    floats(&m.axes[2]),
                ),
            );
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(moments: [f64; 3], axes: [[f64; 3]; 3]) -> LinkMass {
        LinkMass {
            row: "l".into(),
            mass: 1.0,
            com: [0.0; 3],
            moments,
            axes,
        }
    }

    #[test]
    fn identity_axes_give_the_diagonal() {
        let i = inertia_at_com(&link(
            [1.0, 2.0, 3.0],
            [[1., 0., 0.], [0., 1., 0.], [0., 0., 1.]],
        ))
        .unwrap();
        assert_eq!(i, [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]);
    }

    #[test]
    fn rotated_axes_follow_cisst() {
        // e1 = y, e2 = -x, e3 = z: V = [[0,-1,0],[1,0,0],[0,0,1]]; Vᵀ D V = diag(D2, D1, D3).
        let i = inertia_at_com(&link(
            [1.0, 2.0, 3.0],
            [[0., 2., 0.], [-1., 0., 0.], [0., 0., 1.]],
        ))
        .unwrap();
        assert_eq!(i, [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]);
    }

    #[test]
    fn bad_axes_are_refused() {
        assert!(principal_axes(&[[1., 0., 0.], [1., 1., 0.], [0., 0., 1.]]).is_none());
        assert!(principal_axes(&[[1., 0., 0.], [0., 1., 0.], [0., 0., -1.]]).is_none());
        assert!(principal_axes(&[[0., 0., 0.], [0., 1., 0.], [0., 0., 1.]]).is_none());
    }
}
