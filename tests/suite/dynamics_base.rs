//! Base parameters: the count the reference sheet gives for the PSM model (49 of 115), the
//! count of the textbook planar arm, the rank gap, and `Y pi = Y_b pi_b` on fresh samples.

use crate::common::*;
use nalgebra::DVector;
use poekin::dynamics::{BASE_TOL, DynamicModel};
use poekin::sample::SplitMix64;

fn model(spec: &str) -> DynamicModel {
    DynamicModel::new(robot(spec).model()).unwrap_or_else(|e| panic!("{e}"))
}

/// `Y pi == Y_b pi_b` at states the search did not see, for the spec's and for random `pi`.
fn check_projection(d: &DynamicModel, samples: usize) -> usize {
    let base = d.base_parameters(samples, 1);
    let n = d.dof();
    let mut rng = SplitMix64(99);
    let (lo, hi) = d.limits();
    for k in 0..100 {
        let mut q = vec![0.0; n];
        rng.fill_within(lo, hi, &mut q);
        let qd: Vec<f64> = (0..n).map(|_| 3.0 * rng.next_f64() - 1.5).collect();
        let qdd: Vec<f64> = (0..n).map(|_| 3.0 * rng.next_f64() - 1.5).collect();
        let pi = if k % 2 == 0 {
            d.parameters().clone()
        } else {
            DVector::from_fn(d.parameters().len(), |_, _| rng.next_f64() - 0.5)
        };
        let y = d.joint_torque_regressor(&q, &qd, &qdd).unwrap();
        let full = &y * &pi;
        let reduced = base.base_regressor(&y) * base.project(&pi);
        let err = (&full - &reduced).amax() / full.amax().max(1.0);
        assert!(err < 1e-9, "{}: Y pi - Y_b pi_b = {err:e}", d.robot());
    }
    base.len()
}

#[test]
fn psm_has_the_sheets_49_base_parameters() {
    let d = model("psm-spec/psm-dynamics.toml");
    let base = d.base_parameters(300, 1);
    let r = base.len();
    eprintln!(
        "pivots around the rank: {:e} | {:e} {:e} {:e}",
        base.pivots[r - 1],
        base.pivots[r],
        base.pivots[r + 1],
        base.pivots[r + 2]
    );
    for name in &base.names {
        eprintln!("  {name}");
    }
    assert_eq!(r, 49, "the sheet: 115 parameters, 49 base parameters");
    // A clear gap between the independent and the dependent columns, on both sides of BASE_TOL.
    assert!(
        base.pivots[r - 1] > 1e3 * BASE_TOL,
        "{:e}",
        base.pivots[r - 1]
    );
    assert!(base.pivots[r] < 1e-3 * BASE_TOL, "{:e}", base.pivots[r]);
    assert_eq!(check_projection(&d, 300), 49);
    // Deterministic: the same seed gives the same answer.
    let again = d.base_parameters(300, 1);
    assert_eq!(again.independent, base.independent);
    assert_eq!(again.names, base.names);
}

/// The planar 2R arm with gravity in its plane: 6 base parameters (Gautier & Khalil: ZZ1R,
/// MX1R, MY1, ZZ2, MX2, MY2); the 20 parameters about the x and y axes, the z first moments and
/// the masses fold into them or drop out.
#[test]
fn planar_arm_has_six_base_parameters() {
    let d = model("tests/fixtures/dynamics/planar_2r.toml");
    assert_eq!(check_projection(&d, 100), 6);
    let base = d.base_parameters(100, 1);
    // Parameters that cannot act on a planar arm project to zero: I_xx, I_yy, I_xz, I_yz of
    // both links, and m c_z.
    let names = d.parameter_names();
    for (k, name) in names.iter().enumerate() {
        // link1's mass acts only through its first moment (its frame origin is fixed).
        let out_of_plane = ["Ixx", "Iyy", "Ixz", "Iyz", "Ixy", "mz"]
            .iter()
            .any(|s| name.ends_with(&format!(".{s}")))
            || name == "link1.m";
        if out_of_plane {
            let mut e = DVector::zeros(names.len());
            e[k] = 1.0;
            assert!(
                base.project(&e).amax() < 1e-9,
                "{name} reaches a base parameter"
            );
        }
    }
    eprintln!("{:?}", base.names);
}

/// The shared selection on a synthetic regressor with structurally equal columns: `[a, b, a,
/// 2b]` and `[2b, a, b, a]`. Every column scaled to unit norm ties with its twin, and the tie
/// goes to the lower index whatever the rounding, so the kept columns are `[0, 1]` both times,
/// named by their exact combinations.
#[test]
fn ties_go_to_the_lowest_parameter_index() {
    use nalgebra::DMatrix;
    use poekin_model::ir::base::select_base;
    let names: Vec<String> = (0..4).map(|k| format!("c{k}")).collect();
    // Two independent functions of the state (2 joints): a = (q0 qdd0, sin q1), b = (qd0, qd1^2).
    let ab = |q: &[f64], qd: &[f64], qdd: &[f64]| {
        (
            [q[0] * qdd[0], q[1].sin()],
            [qd[0], qd[1] * qd[1] + 0.1 * q[0]],
        )
    };
    let first = select_base(2, &[-1.0; 2], &[1.0; 2], &names, 50, 3, |q, qd, qdd| {
        let (a, b) = ab(q, qd, qdd);
        DMatrix::from_fn(2, 4, |i, k| [a[i], b[i], a[i], 2.0 * b[i]][k])
    });
    assert_eq!(first.independent, [0, 1]);
    assert_eq!(first.names, ["c0 + c2", "c1 + 2 c3"]);
    let second = select_base(2, &[-1.0; 2], &[1.0; 2], &names, 50, 3, |q, qd, qdd| {
        let (a, b) = ab(q, qd, qdd);
        DMatrix::from_fn(2, 4, |i, k| [2.0 * b[i], a[i], b[i], a[i]][k])
    });
    assert_eq!(second.independent, [0, 1]);
    assert_eq!(second.names, ["c0 + 0.5 c2", "c1 + c3"]);
    assert!(
        second.pivots[1] > 1e-3 && second.pivots[2] < 1e-12,
        "{:?}",
        second.pivots
    );
}

/// On the PSM, whenever a dependent column equals an independent one up to sign (structurally
/// equal columns, equal to rounding over the samples), the independent one has the lower index: the
/// tie rule of the shared selection, seen from outside it.
#[test]
fn psm_keeps_the_lower_index_of_equal_columns() {
    let d = model("psm-spec/psm-dynamics.toml");
    let base = d.base_parameters(300, 1);
    let n = d.dof();
    let mut rng = SplitMix64(5);
    let (lo, hi) = d.limits();
    let mut w = nalgebra::DMatrix::zeros(40 * n, d.parameters().len());
    for s in 0..40 {
        let mut q = vec![0.0; n];
        rng.fill_within(lo, hi, &mut q);
        let qd: Vec<f64> = (0..n).map(|_| 2.0 * rng.next_f64() - 1.0).collect();
        let qdd: Vec<f64> = (0..n).map(|_| 2.0 * rng.next_f64() - 1.0).collect();
        let y = d.joint_torque_regressor(&q, &qd, &qdd).unwrap();
        w.rows_mut(s * n, n).copy_from(&y);
    }
    let mut equal_pairs = 0;
    for &i in &base.independent {
        for &k in &base.dependent {
            let (ci, ck) = (w.column(i), w.column(k));
            let apart = (ci - ck).norm().min((ci + ck).norm());
            if ci.norm() > 1e-9 && apart <= 1e-12 * ci.norm() {
                equal_pairs += 1;
                assert!(
                    i < k,
                    "kept {} over the equal, lower {}",
                    d.parameter_names()[i],
                    d.parameter_names()[k]
                );
            }
        }
    }
    eprintln!("{equal_pairs} independent/dependent pairs of equal columns");
    assert!(equal_pairs > 0, "the PSM has structurally equal columns");
}
