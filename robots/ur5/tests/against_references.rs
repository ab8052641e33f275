//! The generated UR5 code against (1) an independent standard-DH product written out here,
//! (2) poekin's runtime evaluator on the same spec, (3) central finite differences.

use nalgebra::{Matrix4, Vector6};
use poekin_example_ur5::ur5;

const D: [f64; 6] = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823];
const A: [f64; 6] = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0];
const ALPHA: [f64; 6] = [
    std::f64::consts::FRAC_PI_2,
    0.0,
    0.0,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    0.0,
];

/// Standard DH, T_i = RotZ(theta) TransZ(d) TransX(a) RotX(alpha), written independently.
fn dh(q: &[f64; 6]) -> Matrix4<f64> {
    let mut t = Matrix4::identity();
    for i in 0..6 {
        let (st, ct) = q[i].sin_cos();
        let (sa, ca) = ALPHA[i].sin_cos();
        t *= Matrix4::new(
            ct,
            -st * ca,
            st * sa,
            A[i] * ct, //
            st,
            ct * ca,
            -ct * sa,
            A[i] * st, //
            0.0,
            sa,
            ca,
            D[i], //
            0.0,
            0.0,
            0.0,
            1.0,
        );
    }
    t
}

fn configs(n: usize) -> Vec<[f64; 6]> {
    let mut s: u64 = 42;
    (0..n)
        .map(|_| {
            std::array::from_fn(|j| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (s >> 11) as f64 / (1u64 << 53) as f64;
                ur5::LOWER[j] + (ur5::UPPER[j] - ur5::LOWER[j]) * u
            })
        })
        .collect()
}

#[test]
fn home_pose_is_the_published_one() {
    let t = ur5::fk_flange(&[0.0f64; 6]);
    // x = a2 + a3, y = -(d4 + d6), z = d1 - d5 at q = 0.
    let p = [t[(0, 3)], t[(1, 3)], t[(2, 3)]];
    let expected = [-0.81725, -0.19145, -0.005491];
    for k in 0..3 {
        assert!((p[k] - expected[k]).abs() < 1e-12, "{p:?}");
    }
}

#[test]
fn generated_fk_matches_independent_dh_product() {
    for q in configs(10_000) {
        let d = (ur5::fk_flange(&q) - dh(&q)).abs().max();
        assert!(d <= 1e-12, "{q:?}: {d:e}");
    }
}

#[test]
fn generated_code_matches_poekin_runtime_evaluator() {
    let robot = poekin::Robot::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/ur5.toml")).unwrap();
    for q in configs(10_000) {
        for (f, _) in ur5::FRAMES.iter().enumerate() {
            let (t, js) = ur5::fk_jacobian(f, &q).unwrap();
            assert!((t - robot.fk(f, &q).unwrap()).abs().max() <= 1e-12);
            let rj = robot.jacobian_space(f, &q).unwrap();
            assert!(
                (nalgebra::Matrix6xX::from_column_slice(js.as_slice()) - rj)
                    .abs()
                    .max()
                    <= 1e-12
            );
            let rb = robot.jacobian_body(f, &q).unwrap();
            let jb = ur5::jacobian_body(f, &q).unwrap();
            assert!(
                (nalgebra::Matrix6xX::from_column_slice(jb.as_slice()) - rb)
                    .abs()
                    .max()
                    <= 1e-12
            );
        }
    }
}

#[test]
fn space_jacobian_matches_finite_differences() {
    let h = 1e-6;
    for q in configs(200) {
        let (t, j) = ur5::fk_jacobian_flange(&q);
        let tinv = t.try_inverse().unwrap();
        for k in 0..6 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let dt = (ur5::fk_flange(&qp) - ur5::fk_flange(&qm)) / (2.0 * h);
            let x = dt * tinv; // [V_s] = Tdot T^-1
            let twist = Vector6::new(
                x[(2, 1)],
                x[(0, 2)],
                x[(1, 0)],
                x[(0, 3)],
                x[(1, 3)],
                x[(2, 3)],
            );
            assert!((twist - j.column(k)).abs().max() < 1e-8, "joint {k}");
        }
    }
}

// `poekin::include_robot!` from a dependent crate's own target (poekin is a dev-dependency
// here): the same generated file as the library's module, under the crate's OUT_DIR.
poekin::include_robot!(
    /// `ur5.toml`, included by the macro.
    #[allow(dead_code)]
    mod ur5_by_macro = "ur5"
);

#[test]
fn include_robot_macro_names_the_same_code() {
    assert_eq!(ur5_by_macro::FRAMES, ur5::FRAMES);
    let q = [0.1, -1.2, 1.0, -0.5, 1.4, 0.3];
    assert_eq!(ur5_by_macro::fk_flange(&q), ur5::fk_flange(&q));
}
