//! The dVRK's own arithmetic, transcribed from cisst: link transforms (robModifiedDH /
//! robDH::ForwardKinematics) and the re-normalisation of a configured rotation
//! (vctMatrixRotation3Base::NormalizedSelf: matrix → quaternion → unit quaternion → matrix).
//!
//! The importer uses these, not poekin's DH evaluator, to write a spec's screws and home pose,
//! so that `poekin check` compares two computations rather than one with itself.

use poekin_model::angle::Angle;

pub(crate) type M4 = [[f64; 4]; 4];

pub(crate) const IDENTITY: M4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

pub(crate) fn mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// cisst's link transform at joint angle `theta` (already `theta + offset + q`) and length `d`.
pub(crate) fn link(modified: bool, alpha: Angle, a: f64, theta: Angle, d: f64) -> M4 {
    let (sa, ca) = alpha.sin_cos();
    let (st, ct) = theta.sin_cos();
    if modified {
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    } else {
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }
}

/// cisst's NormalizedSelf of a 3x3 rotation: the quaternion of the largest of
/// `1 ± r00 ± r11 ± r22` (vctQuaternionRotation3BaseFromRaw), normalised, back to a matrix.
/// `None` when the quaternion has no length (not a rotation at all).
pub(crate) fn normalized_rotation(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let a = [
        1.0 + m[0][0] + m[1][1] + m[2][2],
        1.0 + m[0][0] - m[1][1] - m[2][2],
        1.0 - m[0][0] + m[1][1] - m[2][2],
        1.0 - m[0][0] - m[1][1] + m[2][2],
    ];
    let mut index = 0;
    let mut max = a[0];
    for (i, x) in a.iter().enumerate().skip(1) {
        if *x > max {
            max = *x;
            index = i;
        }
    }
    if max.is_nan() || max <= 0.0 {
        return None;
    }
    let (r, x, y, z);
    let s = a[index].sqrt() * 0.5;
    let ratio = 0.25 / s;
    match index {
        0 => {
            r = s;
            x = (m[2][1] - m[1][2]) * ratio;
            y = (m[0][2] - m[2][0]) * ratio;
            z = (m[1][0] - m[0][1]) * ratio;
        }
        1 => {
            x = s;
            r = (m[2][1] - m[1][2]) * ratio;
            y = (m[1][0] + m[0][1]) * ratio;
            z = (m[2][0] + m[0][2]) * ratio;
        }
        2 => {
            y = s;
            r = (m[0][2] - m[2][0]) * ratio;
            x = (m[1][0] + m[0][1]) * ratio;
            z = (m[2][1] + m[1][2]) * ratio;
        }
        _ => {
            z = s;
            r = (m[1][0] - m[0][1]) * ratio;
            x = (m[0][2] + m[2][0]) * ratio;
            y = (m[2][1] + m[1][2]) * ratio;
        }
    }
    let n = (r * r + x * x + y * y + z * z).sqrt();
    if !n.is_finite() || n <= 0.0 {
        return None;
    }
    let (r, x, y, z) = (r / n, x / n, y / n, z / n);
    Some([
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - r * z),
            2.0 * (x * z + r * y),
        ],
        [
            2.0 * (x * y + r * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - r * x),
        ],
        [
            2.0 * (x * z - r * y),
            2.0 * (y * z + r * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_rotations_survive_normalisation() {
        let tip = [[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]];
        assert_eq!(normalized_rotation(&tip), Some(tip));
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(normalized_rotation(&id), Some(id));
        assert_eq!(normalized_rotation(&[[0.0; 3]; 3]).map(|_| ()), Some(()));
    }

    #[test]
    #[allow(clippy::approx_constant)] // 0.7071 is what the tool files write
    fn rounded_rotation_becomes_orthonormal() {
        // The snake tools' tooltip rotation, written with 4 decimals.
        let s = 0.7071;
        let m = [[s, s, 0.0], [0.0, 0.0, -1.0], [-s, s, 0.0]];
        let n = normalized_rotation(&m).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| n[k][i] * n[k][j]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-15);
                assert!((n[i][j] - m[i][j]).abs() < 1e-4);
            }
        }
    }
}
