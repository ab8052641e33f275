//! poekin's rigid-body dynamics of the classic serial PSM with inertias
//! (`tests/fixtures/psm_classic_dynamics.toml`) against Pinocchio 4.1 on the same arm:
//! `tests/reference/dynamics/pinocchio_psm_classic.json`, written by
//! `pinocchio_psm_classic_gen.py` next to it, which builds the arm in Pinocchio from the
//! fixture's DH rows and bodies without running any poekin code (provenance in
//! tests/reference/README.md).
//!
//! Compared, per reference state, for the runtime (`poekin::dynamics`) and the generated module
//! (build.rs, `OUT_DIR/fixtures/psm_classic_dynamics.rs`): the torque (`rnea`), the joint-torque
//! regressor (`computeJointTorqueRegressor`) and `Y pi`, the mass matrix (`crba`), gravity
//! (`computeGeneralizedGravity`) and `c + g` (`nonLinearEffects`). The generated code has no
//! mass-matrix function: its `M` is read off its inverse dynamics, column `j` being
//! `inverse_dynamics(q, 0, e_j) - gravity(q)`.
//!
//! Parameter mapping: Pinocchio's 10 parameters per joint are
//! `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` of the body on that joint,
//! about the joint frame's origin in its axes. The fixture hangs each body on the DH frame of
//! the row with the joint's name, which is Pinocchio's joint frame (the generator places the
//! joint at the end of that row's modified-DH transform), and poekin's 10 per body are the same
//! quantities in the same order about the same frame (src/dynamics/mod.rs, "Parameters"). So
//! the columns map one to one by name, `<joint>.mc_x` to `<frame>.mx` (and `.mc_y`, `.mc_z`
//! likewise), every other suffix unchanged; the mapping is looked up by name, not assumed, and
//! poekin's parameter vector must equal Pinocchio's `toDynamicParameters()` under it (which
//! checks poekin's COM-to-origin shift of the spec's tensors against Pinocchio's).
//!
//! The fixture has no friction, armature or spring (`[[dynamics.axes]]`), which Pinocchio's
//! rnea does not model; the generator refuses a fixture that has them, so everything compared
//! here is rigid-body dynamics.
#![deny(warnings)]

use crate::common::*;
use nalgebra::{DMatrix, DVector};
use poekin::dynamics::DynamicModel;
use serde_json::Value;

use poekin_test_fixtures::psm_classic_dynamics;
use psm_classic_dynamics as g;

const SPEC: &str = "tests/fixtures/psm_classic_dynamics.toml";
const REFERENCE: &str = "dynamics/pinocchio_psm_classic.json";

/// Agreement required: `1e-10` relative to the larger of 1 and the largest reference entry (of
/// the vector or matrix compared).
const TOL: f64 = 1e-10;

fn reference() -> Value {
    let path = reference_dir().join(REFERENCE);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{} not readable ({e}): it is part of the repository; restore it from git or \
             regenerate it (tests/reference/README.md)",
            path.display()
        )
    });
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn field<'a>(v: &'a Value, key: &str) -> &'a Value {
    v.get(key)
        .unwrap_or_else(|| panic!("{REFERENCE}: missing field `{key}`"))
}

/// Largest `|a - b|` over the largest of 1 and `max |b|`.
fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    max_diff(a, b) / b.amax().max(1.0)
}

fn col(v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(v.len(), 1, v)
}

fn rows<const P: usize, const N: usize>(y: &[[f64; P]; N]) -> DMatrix<f64> {
    DMatrix::from_fn(N, P, |i, k| y[i][k])
}

/// poekin's name of a Pinocchio parameter name (`<joint>.<parameter>`).
fn poekin_name(pin: &str) -> String {
    let (body, p) = pin
        .split_once('.')
        .unwrap_or_else(|| panic!("{REFERENCE}: parameter name `{pin}` has no `.`"));
    let p = match p {
        "mc_x" => "mx",
        "mc_y" => "my",
        "mc_z" => "mz",
        "m" | "Ixx" | "Ixy" | "Iyy" | "Ixz" | "Iyz" | "Izz" => p,
        other => panic!("{REFERENCE}: unknown Pinocchio parameter `{other}`"),
    };
    format!("{body}.{p}")
}

/// For each poekin parameter `k`, the Pinocchio column holding it: a bijection, by name.
fn column_map(d: &DynamicModel, reference: &Value) -> Vec<usize> {
    let pin: Vec<String> = field(reference, "parameter_names")
        .as_array()
        .expect("parameter_names is an array")
        .iter()
        .map(|s| poekin_name(s.as_str().expect("a name")))
        .collect();
    assert_eq!(pin.len(), d.parameters().len(), "parameter counts differ");
    let map: Vec<usize> = d
        .parameter_names()
        .iter()
        .map(|name| {
            pin.iter()
                .position(|p| p == name)
                .unwrap_or_else(|| panic!("poekin's `{name}` has no Pinocchio column"))
        })
        .collect();
    let mut sorted = map.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(
        sorted.len(),
        map.len(),
        "two poekin parameters map to one column"
    );
    map
}

#[test]
fn parameters_equal_pinocchios_dynamic_parameters() {
    let r = reference();
    let d = DynamicModel::new(robot(SPEC).model()).unwrap();
    let map = column_map(&d, &r);
    let pin = vec_f64(field(&r, "parameters"));
    let mapped = DVector::from_iterator(map.len(), map.iter().map(|&j| pin[j]));
    let err = (d.parameters() - &mapped).amax();
    eprintln!("parameters: max |poekin - Pinocchio| = {err:e}");
    assert!(err < 1e-15, "parameters differ by {err:e}");
    assert_eq!(g::PARAMETERS.to_vec(), d.parameters().as_slice().to_vec());
    assert_eq!(
        vec_f64(field(&r, "gravity")),
        d.gravity_acceleration().as_slice().to_vec()
    );
    let joints: Vec<&str> = field(&r, "joints")
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert_eq!(joints, g::JOINT_NAMES.to_vec());
}

/// The first reference state is the one benches/pinocchio/psm_dynamics.cpp prints, and the
/// file holds the torque that program printed (its README), so the C++ bench and the Python
/// reference build the same Pinocchio model.
#[test]
fn first_state_is_the_cpp_benchs_fixed_state() {
    let r = reference();
    let s = &field(&r, "states").as_array().unwrap()[0];
    assert_eq!(vec_f64(field(s, "q")), [0.3, -0.2, 0.12, 0.7, 0.4, 0.5]);
    assert_eq!(vec_f64(field(s, "qd")), [0.5, -0.4, 0.1, 1.0, -0.7, 0.3]);
    assert_eq!(vec_f64(field(s, "qdd")), [1.0, 0.5, -0.2, -1.0, 0.4, 0.8]);
    // psm_dynamics.cpp's output (its %.17g digits 0.65196439901636927, 0.20055056418894709
    // and -5.4269175891284185 for the first three joints, written here as the same doubles'
    // shortest forms; 3 digits for the wrist).
    let printed: [f64; 6] = [
        0.651_964_399_016_369_3,
        0.200_550_564_188_947_1,
        -5.426_917_589_128_418_5,
        8.96e-6,
        1.026e-4,
        -3.52e-4,
    ];
    let tau = vec_f64(field(s, "tau"));
    for (j, (a, b)) in tau.iter().zip(printed).enumerate() {
        let tol = if j < 3 { 1e-15 } else { 5e-3 * b.abs() };
        assert!((a - b).abs() <= tol, "joint {j}: {a} vs printed {b}");
    }
}

#[test]
fn runtime_and_generated_dynamics_equal_pinocchio() {
    let r = reference();
    let d = DynamicModel::new(robot(SPEC).model()).unwrap();
    let map = column_map(&d, &r);
    let n = d.dof();
    assert_eq!(n, g::N);
    let pi = col(d.parameters().as_slice());
    // Pinocchio's parameter vector in poekin's column order is `pi` (checked above); Pinocchio's
    // own Y, permuted to poekin's columns, times `pi` must give Pinocchio's torque.
    let states = field(&r, "states").as_array().unwrap();
    assert!(states.len() >= 20, "{} states", states.len());
    let names = [
        "tau rt", "tau gen", "Y rt", "Y gen", "Y pi rt", "Y pi gen", "Y_pin pi", "M rt", "M gen",
        "g rt", "g gen", "nle rt", "nle gen",
    ];
    let mut worst = [0.0f64; 13];
    let mut worst_abs = [0.0f64; 13];
    let (mut rest, mut no_acc) = (0, 0);
    for s in states {
        let label = field(s, "label").as_str().unwrap();
        let (q, qd, qdd) = (
            vec_f64(field(s, "q")),
            vec_f64(field(s, "qd")),
            vec_f64(field(s, "qdd")),
        );
        rest += qd.iter().all(|&x| x == 0.0) as usize;
        no_acc += qdd.iter().all(|&x| x == 0.0) as usize;
        let (qa, qda, qdda): ([f64; g::N], [f64; g::N], [f64; g::N]) = (
            q.clone().try_into().unwrap(),
            qd.clone().try_into().unwrap(),
            qdd.clone().try_into().unwrap(),
        );
        let tau = col(&vec_f64(field(s, "tau")));
        let y_pin = matrix(field(s, "regressor"));
        assert_eq!(y_pin.shape(), (n, map.len()), "{label}: regressor shape");
        let y_ref = DMatrix::from_fn(n, map.len(), |i, k| y_pin[(i, map[k])]);
        let m_ref = matrix(field(s, "mass_matrix"));
        let g_ref = col(&vec_f64(field(s, "gravity")));
        let nle_ref = col(&vec_f64(field(s, "nonlinear_effects")));

        let tau_rt = col(d.rnea(&q, &qd, &qdd).unwrap().as_slice());
        let tau_gen = col(&g::inverse_dynamics(&qa, &qda, &qdda));
        let y_rt = d.joint_torque_regressor(&q, &qd, &qdd).unwrap();
        let y_gen = rows(&g::regressor(&qa, &qda, &qdda));
        let m_rt = d.mass_matrix(&q).unwrap();
        let g_gen_v = g::gravity(&qa);
        let m_gen = DMatrix::from_fn(n, n, |i, j| {
            let mut e = [0.0; g::N];
            e[j] = 1.0;
            g::inverse_dynamics(&qa, &[0.0; g::N], &e)[i] - g_gen_v[i]
        });
        let g_rt = col(d.gravity(&q).unwrap().as_slice());
        let nle_rt = col(d.coriolis(&q, &qd).unwrap().as_slice()) + &g_rt;
        let nle_gen = col(&g::inverse_dynamics(&qa, &qda, &[0.0; g::N]));
        let pairs = [
            (&tau_rt, &tau),
            (&tau_gen, &tau),
            (&y_rt, &y_ref),
            (&y_gen, &y_ref),
            (&(&y_rt * &pi), &tau),
            (&(&y_gen * &pi), &tau),
            (&(&y_ref * &pi), &tau),
            (&m_rt, &m_ref),
            (&m_gen, &m_ref),
            (&g_rt, &g_ref),
            (&col(&g_gen_v), &g_ref),
            (&nle_rt, &nle_ref),
            (&nle_gen, &nle_ref),
        ];
        for (k, (a, b)) in pairs.iter().enumerate() {
            let e = rel(a, b);
            assert!(
                e <= TOL,
                "{label}: {} differs from Pinocchio by {e:e}",
                names[k]
            );
            worst[k] = worst[k].max(e);
            worst_abs[k] = worst_abs[k].max(max_diff(a, b));
        }
    }
    assert!(
        rest >= 2 && no_acc >= 1,
        "the states include rest and zero acceleration"
    );
    for k in 0..names.len() {
        eprintln!(
            "{:>9}: max relative {:.2e}, max abs {:.2e}",
            names[k], worst[k], worst_abs[k]
        );
    }
}

/// The generated base regressor is Pinocchio's regressor at the base columns, and with the
/// runtime's base parameters `Y_b pi_b` is Pinocchio's torque.
#[test]
fn base_regressor_equals_pinocchios_columns() {
    let r = reference();
    let d = DynamicModel::new(robot(SPEC).model()).unwrap();
    let map = column_map(&d, &r);
    let base = d.base_parameters(g::BASE_SAMPLES, g::BASE_SEED);
    assert_eq!(base.independent, g::BASE_PARAMETERS.to_vec());
    let pi_b = col(base.project(d.parameters()).as_slice());
    let mut worst = [0.0f64; 2];
    for s in field(&r, "states").as_array().unwrap() {
        let (q, qd, qdd): ([f64; g::N], [f64; g::N], [f64; g::N]) = (
            vec_f64(field(s, "q")).try_into().unwrap(),
            vec_f64(field(s, "qd")).try_into().unwrap(),
            vec_f64(field(s, "qdd")).try_into().unwrap(),
        );
        let y_pin = matrix(field(s, "regressor"));
        let yb_ref = DMatrix::from_fn(g::N, g::NUM_BASE_PARAMETERS, |i, k| {
            y_pin[(i, map[g::BASE_PARAMETERS[k]])]
        });
        let yb = rows(&g::base_regressor(&q, &qd, &qdd));
        let tau = col(&vec_f64(field(s, "tau")));
        worst[0] = worst[0].max(rel(&yb, &yb_ref));
        worst[1] = worst[1].max(rel(&(&yb * &pi_b), &tau));
    }
    eprintln!(
        "Y_b vs Pinocchio {:.2e}, Y_b pi_b vs tau {:.2e}",
        worst[0], worst[1]
    );
    assert!(worst[0] <= TOL, "Y_b differs by {:e}", worst[0]);
    assert!(worst[1] <= TOL, "Y_b pi_b differs by {:e}", worst[1]);
}
