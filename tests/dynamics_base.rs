//! Base parameters: the count the reference sheet gives for the PSM model (49 of 115), the
//! count of the textbook planar arm, the rank gap, and `Y pi = Y_b pi_b` on fresh samples.

mod common;

use common::*;
use nalgebra::DVector;
use poekin::dynamics::{BASE_TOL, DynamicModel};
use poekin::rng::SplitMix64;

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
