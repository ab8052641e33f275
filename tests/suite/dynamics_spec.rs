//! The `[dynamics]` section: `psm-spec/psm-dynamics.toml` is the model of the reference sheet
//! (tests/reference/dynamics/wang_psm_dynamics.md), its kinematics is the PSM of `psm.toml`,
//! and bad dynamic data is refused with file, field, line and column.

use crate::common::*;
use nalgebra::{DVector, Matrix3, Vector3};
use poekin::Robot;
use poekin::dynamics::DynamicModel;
use poekin::sample::SplitMix64;

const PSM: &str = "psm-spec/psm-dynamics.toml";

fn text() -> String {
    std::fs::read_to_string(spec_path(PSM)).unwrap()
}

/// Loads `PSM` with `from` replaced by `to` (which must occur) and returns the error message.
fn error_with(from: &str, to: &str) -> String {
    let t = text();
    assert!(t.contains(from), "{from:?} not in the spec");
    match Robot::from_source(&t.replacen(from, to, 1), "d.toml") {
        Ok(_) => panic!("{from:?} -> {to:?} accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn psm_model_has_the_sheets_shape() {
    let r = robot(PSM);
    let m = r.model();
    // 16 frames, 7 coordinates; bodies on frames 1, 2, 4-9.
    assert_eq!(m.frames.len(), 16);
    assert_eq!(m.dof(), 7);
    let d = DynamicModel::new(m).unwrap();
    assert_eq!(d.num_bodies(), 8);
    // 80 body parameters + 10 x 3 friction + 4 motor inertias + 1 spring = 115 (the sheet).
    assert_eq!(d.parameters().len(), 115);
    assert_eq!(&d.parameter_names()[..3], ["L_1.m", "L_1.mx", "L_1.my"]);
    assert_eq!(d.gravity_acceleration(), Vector3::new(0.0, 0.0, -9.81));
    // The sheet's modelling angles are the drives of rows L_5, jaw1, jaw2.
    let screw = |n: &str| &m.screws[m.screws.iter().position(|s| s.name == n).unwrap()];
    let gains = |n: &str| {
        screw(n)
            .drive
            .iter()
            .map(|g| (g.joint, g.gain))
            .collect::<Vec<_>>()
    };
    assert_eq!(gains("L_5"), [(4, 1.0186)]);
    assert_eq!(gains("jaw1"), [(4, -0.8306), (5, 1.2178)]);
    assert_eq!(gains("jaw2"), [(4, -0.8306), (6, 1.2178)]);
    assert_eq!(gains("jaw_coupling"), [(5, -1.2178), (6, 1.2178)]);
}

/// Same-named frames of `psm-dynamics.toml` (motor-space wrist) and `psm.toml` (dVRK joint
/// space, its wrist frames in PoE form) coincide when the wrist coordinates are mapped:
/// wrist_pitch = qm5, wrist_yaw = (qm6 + qm7)/2, jaw = qm7 - qm6.
#[test]
fn psm_kinematics_is_the_psm_of_psm_toml() {
    let dynr = robot(PSM);
    let kin = robot("psm-spec/psm.toml");
    let mut rng = SplitMix64(23);
    let (lo, hi) = (
        dynr.model()
            .joints
            .iter()
            .map(|j| j.lower)
            .collect::<Vec<_>>(),
        dynr.model()
            .joints
            .iter()
            .map(|j| j.upper)
            .collect::<Vec<_>>(),
    );
    let mut compared = 0;
    for _ in 0..200 {
        let mut q = vec![0.0; 7];
        rng.fill_within(&lo, &hi, &mut q);
        let qm5 = 1.0186 * q[4];
        let qm6 = -0.8306 * q[4] + 1.2178 * q[5];
        let qm7 = -0.8306 * q[4] + 1.2178 * q[6];
        let qk = [q[0], q[1], q[2], q[3], qm5, 0.5 * (qm6 + qm7), qm7 - qm6];
        compared = 0;
        for (f, frame) in dynr.model().frames.iter().enumerate() {
            let Some(g) = kin.model().frame_index(&frame.name) else {
                continue;
            };
            let a = dyn4(&dynr.fk(f, &q).unwrap());
            let b = dyn4(&kin.fk(g, &qk).unwrap());
            assert!(
                max_diff(&a, &b) < 1e-12,
                "{}: {:e}",
                frame.name,
                max_diff(&a, &b)
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 13, "frames 1-13 of the sheet are in psm.toml");
}

#[test]
fn inertia_about_the_origin_is_converted_by_the_parallel_axis_theorem() {
    let r = robot(PSM);
    let b = &r.model().dynamics.as_ref().unwrap().bodies[2]; // L_22, given about the COM
    let c = Vector3::new(0.258, 0.004, 0.0);
    let m = 0.6;
    let want: Matrix3<f64> = Matrix3::new(0.00007, 0.0, 0.0, 0.0, 0.0133, 0.0, 0.0, 0.0, 0.0133)
        + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
    assert!((b.inertia_origin - want).amax() < 1e-15);
    // The same body written about the origin loads to the same tensor.
    let t = text().replacen(
        "inertia = { xx = 0.00007, yy = 0.0133, zz = 0.0133 }\ninertia_about = \"com\"",
        &format!(
            "inertia = {{ xx = {:e}, yy = {:e}, zz = {:e}, xy = {:e} }}\ninertia_about = \"origin\"",
            want[(0, 0)],
            want[(1, 1)],
            want[(2, 2)],
            want[(0, 1)]
        ),
        1,
    );
    assert_ne!(t, text());
    let r2 = Robot::from_source(&t, "o.toml").unwrap();
    let b2 = &r2.model().dynamics.as_ref().unwrap().bodies[2];
    assert!((b2.inertia_origin - b.inertia_origin).amax() < 1e-15);
}

#[test]
fn coupling_maps_measured_coordinates_and_torques_by_virtual_work() {
    let d = DynamicModel::new(robot(PSM).model()).unwrap();
    let mut rng = SplitMix64(29);
    for _ in 0..100 {
        let meas: Vec<f64> = (0..7).map(|_| rng.next_f64() - 0.5).collect();
        let q = d.joints_from_measured(&meas).unwrap();
        // The sheet's matrix, written out: measured wrist = M q_wrist.
        let back = [
            1.0186 * q[4],
            -0.8306 * q[4] + 0.6089 * (q[5] + q[6]),
            -1.2177 * q[5] + 1.2177 * q[6],
        ];
        for k in 0..3 {
            assert!((back[k] - meas[4 + k]).abs() < 1e-14);
        }
        assert_eq!(&q.as_slice()[..4], &meas[..4]);
        // Power is the same in both coordinate sets.
        let tau_meas: Vec<f64> = (0..7).map(|_| rng.next_f64() - 0.5).collect();
        let tau = d.torques_from_measured(&tau_meas).unwrap();
        let qd_meas = DVector::from_column_slice(&meas);
        let power_meas = qd_meas.dot(&DVector::from_column_slice(&tau_meas));
        assert!((q.dot(&tau) - power_meas).abs() < 1e-14);
    }
}

#[test]
fn bad_dynamic_data_is_refused_with_its_place() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "mass = 2.0",
            "mass = -2.0",
            "d.toml:218:8: dynamics.bodies[0].mass: must be > 0 kg, found -2",
        ),
        (
            "frame = \"L_1\"",
            "frame = \"L_99\"",
            "d.toml:217:9: dynamics.bodies[0].frame: unknown frame \"L_99\"; known: L_1, L_20",
        ),
        (
            "inertia = { xx = 0.02, yy = 0.018, zz = 0.006, xy = 0.0005 }",
            "inertia = { xx = 0.02, yy = 0.002, zz = 0.006, xy = 0.0005 }",
            "d.toml:220:11: dynamics.bodies[0].inertia: the principal moments about the centre of mass violate the triangle inequality",
        ),
        (
            "inertia = { xx = 0.02, yy = 0.018, zz = 0.006, xy = 0.0005 }",
            "inertia = { xx = 0.02, yy = 0.018, zz = 0.006, xy = 0.05 }",
            "d.toml:220:11: dynamics.bodies[0].inertia: the inertia about the centre of mass must be positive semidefinite",
        ),
        (
            "com = [0.0, -0.03, 0.08]",
            "com = [0.0, nan, 0.08]",
            "d.toml:219:13: dynamics.bodies[0].com[1]: value must be finite, found NaN",
        ),
        (
            "screw = \"L_1\"",
            "screw = \"L_2\"",
            "d.toml:283:9: dynamics.axes[0].screw: unknown screw \"L_2\"; known: L_1, L_20",
        ),
        (
            "screw = \"L_20\"",
            "screw = \"L_1\"",
            "d.toml:287:9: dynamics.axes[1].screw: screw \"L_1\" already has joint terms in dynamics.axes[0]",
        ),
        (
            "coulomb = 0.25",
            "coulomb = -0.25",
            "d.toml:284:24: dynamics.axes[0].friction.coulomb: must be >= 0, found -0.25",
        ),
        (
            "armature = 0.0004",
            "armature = -0.0004",
            "d.toml:297:12: dynamics.axes[3].armature: must be >= 0, found -0.0004",
        ),
        (
            "friction = { coulomb = 0.25, viscous = 0.2, offset = 0.02 }",
            "frition = 1",
            "d.toml:284:1: dynamics.axes[0].frition: unknown field `frition`",
        ),
        (
            "[-0.8306, 0.6089, 0.6089]",
            "[-0.8306, 0.6089]",
            "d.toml:336:3: dynamics.coupling.matrix[1]: 2 entries: the matrix must be 3x3",
        ),
        (
            "[0, -1.2177, 1.2177]",
            "[-0.8306, 0.6089, 0.6089]",
            "d.toml:334:10: dynamics.coupling.matrix: must be invertible",
        ),
        (
            "joints = [\"motor_5\", \"motor_6\", \"motor_7\"]",
            "joints = [\"motor_5\", \"motor_5\", \"motor_7\"]",
            "d.toml:332:22: dynamics.coupling.joints[1]: joint \"motor_5\" listed twice",
        ),
        (
            "frame = \"L_20\"",
            "frame = \"L_1\"",
            "d.toml:225:9: dynamics.bodies[1].frame: frame \"L_1\" already carries dynamics.bodies[0]",
        ),
        (
            "inertia_about = \"com\"",
            "inertia_about = \"centre\"",
            "d.toml:221:17: dynamics.bodies[0].inertia_about: unknown variant `centre`, expected `com` or `origin`",
        ),
        (
            "friction = { coulomb = 0.3, viscous = 0.25, offset = -0.05 }",
            "",
            "d.toml:287:9: dynamics.axes[1]: an axis entry needs at least one of friction, armature, spring",
        ),
        (
            "measured = [\"wrist_pitch\", \"wrist_yaw\", \"jaw\"]",
            "measured = [\"wrist_pitch\"]",
            "d.toml:333:12: dynamics.coupling.measured: 1 names for 3 joints",
        ),
        (
            "gravity = [0, 0, -9.81]",
            "gravity = [0, 0]",
            "d.toml:211:11: dynamics.gravity",
        ),
    ];
    for (from, to, want) in cases {
        let e = error_with(from, to);
        assert!(
            e.starts_with(want),
            "{from:?} -> {to:?}:\n  got  {e}\n  want {want}"
        );
    }
}
