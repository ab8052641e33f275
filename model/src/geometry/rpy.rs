//! URDF's roll-pitch-yaw angles (`R = Rz(yaw) Ry(pitch) Rx(roll)`, fixed axes, rad) and
//! rotations about a unit axis, both exact where the angles are whole quarter turns about
//! coordinate axes: `cos(pi/2)` in `f64` is `6.1e-17`, not 0, and that noise would survive
//! into derived screws and defeat constant folding in generated code.

use nalgebra::{Matrix3, Vector3};

use super::se3;
use crate::angle::Angle;

/// `R = Rz(yaw) * Ry(pitch) * Rx(roll)` for `[roll, pitch, yaw]`, with exact entries where the
/// angles are whole quarter turns.
pub fn rpy_rotation(rpy: &[Angle; 3]) -> Matrix3<f64> {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Roll, pitch, yaw (rad) of a rotation: the inverse of [`rpy_rotation`], pitch in
/// `[-pi/2, pi/2]`.
pub fn rpy_of(r: &Matrix3<f64>) -> [f64; 3] {
    let cp = r[(0, 0)].hypot(r[(1, 0)]);
    let pitch = (-r[(2, 0)]).atan2(cp);
    if cp > 1e-10 {
        [
            r[(2, 1)].atan2(r[(2, 2)]),
            pitch,
            r[(1, 0)].atan2(r[(0, 0)]),
        ]
    } else {
        // Gimbal lock (pitch = ±pi/2): only roll ∓ yaw is determined; take yaw = 0, so that
        // R = Ry(pitch) Rx(roll) with R[1][1] = cos roll, R[1][2] = -sin roll.
        [(-r[(1, 2)]).atan2(r[(1, 1)]), pitch, 0.0]
    }
}

/// Rotation by the constant angle `a` about the unit `axis`, exact for quarter turns about a
/// coordinate axis.
pub fn angle_rotation(axis: &Vector3<f64>, a: &Angle) -> Matrix3<f64> {
    match coordinate_axis(axis) {
        Some(k) => {
            let (s, c) = a.sin_cos();
            elementary(k, axis[k] * s, c)
        }
        None => se3::rot_axis(axis, a.rad),
    }
}

/// Rotation by `x` rad about the unit `axis`: the elementary rotation when the axis is a
/// coordinate axis (so `x = 0` is the identity and no rounding enters), else Rodrigues.
pub fn axis_rotation(axis: &Vector3<f64>, x: f64) -> Matrix3<f64> {
    if x == 0.0 {
        return Matrix3::identity();
    }
    match coordinate_axis(axis) {
        Some(k) => {
            let (s, c) = (axis[k] * x).sin_cos();
            elementary(k, s, c)
        }
        None => se3::rot_axis(axis, x),
    }
}

/// `Some(k)` when `axis` is exactly plus or minus the k-th coordinate axis.
fn coordinate_axis(axis: &Vector3<f64>) -> Option<usize> {
    (0..3).find(|&k| axis[k].abs() == 1.0 && (0..3).all(|i| i == k || axis[i] == 0.0))
}

/// The rotation about coordinate axis `k` with sine `s` and cosine `c`.
fn elementary(k: usize, s: f64, c: f64) -> Matrix3<f64> {
    match k {
        0 => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turns_are_exact() {
        // rpy = [pi/2, 0, pi/2]: x -> z, y -> x, z -> y (a cyclic permutation).
        let r = rpy_rotation(&[Angle::quarter(1), Angle::quarter(0), Angle::quarter(1)]);
        assert_eq!(r, Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0));
        // Against the generic product of elementary rotations.
        let (rr, p, y) = (0.3, -0.7, 1.1);
        let r = rpy_rotation(&[Angle::from_rad(rr), Angle::from_rad(p), Angle::from_rad(y)]);
        let expect = se3::rot_axis(&Vector3::z(), y)
            * se3::rot_axis(&Vector3::y(), p)
            * se3::rot_axis(&Vector3::x(), rr);
        assert!((r - expect).abs().max() < 1e-15);
        assert_eq!(
            angle_rotation(&-Vector3::y(), &Angle::quarter(1)),
            Matrix3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0)
        );
    }

    #[test]
    fn rpy_round_trip() {
        let rot = |r: f64, p: f64, y: f64| {
            se3::rot_axis(&Vector3::z(), y)
                * se3::rot_axis(&Vector3::y(), p)
                * se3::rot_axis(&Vector3::x(), r)
        };
        for (r, p, y) in [
            (0.3, -0.7, 1.1),
            (0.0, 0.0, 0.0),
            (3.0, 1.2, -2.9),
            (0.4, std::f64::consts::FRAC_PI_2, 0.0),
            (-1.0, -std::f64::consts::FRAC_PI_2, 0.5),
        ] {
            let m = rot(r, p, y);
            let [r2, p2, y2] = rpy_of(&m);
            assert!((rot(r2, p2, y2) - m).abs().max() < 1e-14, "{r} {p} {y}");
        }
    }

    #[test]
    fn axis_rotation_matches_rodrigues() {
        for axis in [
            Vector3::x(),
            -Vector3::y(),
            Vector3::z(),
            Vector3::new(0.6, 0.0, -0.8),
        ] {
            for x in [0.0, 0.4, -2.5] {
                let a = axis_rotation(&axis, x);
                let b = se3::rot_axis(&axis, x);
                assert!((a - b).abs().max() < 1e-15, "{axis:?} {x}");
            }
        }
        assert_eq!(
            axis_rotation(&Vector3::new(0.6, 0.0, -0.8), 0.0),
            Matrix3::identity()
        );
    }
}
