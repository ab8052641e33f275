//! poekin's regressor of `psm-spec/psm-dynamics.toml` against the regressor of the reference
//! paper's own package (Wang et al. 2019, WPI-AIM/dvrk_dynamics_identification), evaluated by
//! that package's SymPy model at seeded states: `tests/reference/dynamics/wang_regressor_public.json`
//! (provenance and regeneration: tests/reference/README.md). Both the runtime
//! `joint_torque_regressor` and the generated `psm_dynamics::regressor` are compared, column by
//! column, after mapping the package's parameter names onto ours by name.
#![deny(warnings)]

use std::collections::BTreeMap;

use crate::common::*;
use nalgebra::DMatrix;
use poekin::dynamics::DynamicModel;
use serde_json::Value;

use crate::golden_psm_dynamics;

/// Agreement required per entry: `|ours - theirs| <= ATOL + RTOL |theirs|`.
const ATOL: f64 = 1e-10;
const RTOL: f64 = 1e-10;

const FILE: &str = "dynamics/wang_regressor_public.json";

fn reference() -> Value {
    let path = reference_dir().join(FILE);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{} not readable ({e}): restore it from git", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: not JSON: {e}", path.display()))
}

/// Our frame for the package's name of it (its notebook's variables `L_1 = 1`, ...): the same
/// name except for the jaws and the motor-side frames, which psm-dynamics.toml names after
/// what they are.
fn our_frame(theirs: &str) -> &str {
    match theirs {
        "L_6" => "jaw1",
        "L_7" => "jaw2",
        "M_6" => "rotor_6",
        "M_7" => "rotor_7",
        "F_67" => "jaw_coupling",
        other => other,
    }
}

/// Our parameter name for one of the package's (`L4xx`, `l4x`, `m4`, `Fc10`, `Ia11`, `K10`):
/// its `L` (inertia about the frame origin, frame axes) is our `I`, its `l = m r_c` our `m c`.
fn our_name(theirs: &str, frames: &BTreeMap<String, String>) -> String {
    const KINDS: [(&str, &[(&str, &str)]); 8] = [
        ("Fc", &[("", "fc")]),
        ("Fv", &[("", "fv")]),
        ("Fo", &[("", "fo")]),
        ("Ia", &[("", "ia")]),
        ("K", &[("", "k")]),
        ("m", &[("", "m")]),
        ("l", &[("x", "mx"), ("y", "my"), ("z", "mz")]),
        (
            "L",
            &[
                ("xx", "Ixx"),
                ("xy", "Ixy"),
                ("xz", "Ixz"),
                ("yy", "Iyy"),
                ("yz", "Iyz"),
                ("zz", "Izz"),
            ],
        ),
    ];
    for (prefix, suffixes) in KINDS {
        let Some(rest) = theirs.strip_prefix(prefix) else {
            continue;
        };
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        if digits.is_empty() {
            continue;
        }
        let tail = &rest[digits.len()..];
        let frame = frames
            .get(&digits)
            .unwrap_or_else(|| panic!("{theirs}: frame {digits} not in frame_names"));
        let (_, ours) = suffixes
            .iter()
            .find(|(s, _)| *s == tail)
            .unwrap_or_else(|| panic!("{theirs}: unknown parameter kind {prefix}..{tail}"));
        return format!("{}.{ours}", our_frame(frame));
    }
    panic!("{theirs}: not a parameter name of the package")
}

/// The one documented column transformation: the package adds a motor inertia as
/// `tau[j] += Ia * xddot` on the row of the frame's coordinate `q_j` (dynamics.py, "Add motor
/// inertia"), without the gain `c` of `x = c q_j` that its friction and spring terms do apply
/// (`dq_da`), while the reference sheet maps every frame torque to `q` through `C^T` (virtual
/// work: a rotor turning at `xdot` has energy `Ia xdot^2 / 2`, so `tau_j = c^2 Ia qddot_j`),
/// which is what poekin computes. Only frame 11 (`L_5`, `x = qm5 = 1.0186 q5`) has a motor
/// inertia on a coordinate with `c != 1`: our column is the package's times `c`.
fn virtual_work_factor(theirs: &str) -> f64 {
    match theirs {
        "Ia11" => 1.0186,
        _ => 1.0,
    }
}

fn their_names(r: &Value) -> Vec<&str> {
    r["parameter_names"]
        .as_array()
        .expect("parameter_names")
        .iter()
        .map(|v| v.as_str().expect("name"))
        .collect()
}

/// For each of the package's columns, in its order, the index of our column with that meaning;
/// asserts that this is a bijection onto our parameters.
fn column_map(r: &Value, ours: &[String]) -> Vec<usize> {
    let frames: BTreeMap<String, String> = r["frame_names"]
        .as_object()
        .expect("frame_names")
        .iter()
        .map(|(k, v)| (k.clone(), v.as_str().expect("frame name").to_string()))
        .collect();
    let theirs = their_names(r);
    assert_eq!(theirs.len(), ours.len(), "parameter counts differ");
    let map: Vec<usize> = theirs
        .iter()
        .map(|t| {
            let n = our_name(t, &frames);
            ours.iter()
                .position(|o| *o == n)
                .unwrap_or_else(|| panic!("{t} -> {n}: no such parameter in psm-dynamics.toml"))
        })
        .collect();
    let mut used = vec![0usize; ours.len()];
    for &k in &map {
        used[k] += 1;
    }
    for (k, u) in used.iter().enumerate() {
        assert_eq!(*u, 1, "our parameter {} is mapped {u} times", ours[k]);
    }
    map
}

struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// The package's 7 x 115 regressor, its column order.
    y: DMatrix<f64>,
}

fn states(r: &Value) -> Vec<State> {
    r["states"]
        .as_array()
        .expect("states")
        .iter()
        .map(|s| State {
            q: vec_f64(&s["q"]),
            qd: vec_f64(&s["qd"]),
            qdd: vec_f64(&s["qdd"]),
            y: matrix(&s["regressor"]),
        })
        .collect()
}

fn model() -> DynamicModel {
    DynamicModel::new(robot("psm-spec/psm-dynamics.toml").model()).unwrap()
}

/// Compares our regressor `ours(state)` (our column order) with the package's at every state,
/// its columns scaled by [`virtual_work_factor`] when `transform`; returns the failures
/// (`name: state, row, ours, theirs`) and the largest absolute difference.
fn compare(
    r: &Value,
    d: &DynamicModel,
    transform: bool,
    ours: impl Fn(&State) -> DMatrix<f64>,
) -> (Vec<String>, f64) {
    let names = d.parameter_names();
    let map = column_map(r, names);
    let factor: Vec<f64> = their_names(r)
        .iter()
        .map(|t| {
            if transform {
                virtual_work_factor(t)
            } else {
                1.0
            }
        })
        .collect();
    let (mut bad, mut worst) = (Vec::new(), 0.0f64);
    for (s, st) in states(r).iter().enumerate() {
        let y = ours(st);
        assert_eq!(y.shape(), (d.dof(), names.len()));
        assert_eq!(st.y.shape(), y.shape(), "state {s}: shape of the reference");
        for (c, &k) in map.iter().enumerate() {
            for i in 0..d.dof() {
                let (a, b) = (y[(i, k)], factor[c] * st.y[(i, c)]);
                worst = worst.max((a - b).abs());
                if (a - b).abs() > ATOL + RTOL * b.abs() {
                    bad.push(format!(
                        "{}: state {s}, row {i}: ours {a:e}, theirs {b:e}",
                        names[k]
                    ));
                }
            }
        }
    }
    (bad, worst)
}

fn assert_agree(what: &str, bad: &[String], worst: f64) {
    eprintln!("{what}: max |ours - theirs| = {worst:e}");
    assert!(
        bad.is_empty(),
        "{what}: {} entries differ from the reference package beyond {ATOL:e} + {RTOL:e}|theirs|:\n{}",
        bad.len(),
        bad.iter().take(40).cloned().collect::<Vec<_>>().join("\n")
    );
}

#[test]
fn reference_covers_the_model() {
    let r = reference();
    let d = model();
    let map = column_map(&r, d.parameter_names());
    assert_eq!(map.len(), 115);
    let st = states(&r);
    assert!(st.len() >= 10);
    // Rest states (Coulomb sign(0) = 0) and moving states are both present.
    assert!(st.iter().filter(|s| s.qd.iter().all(|v| *v == 0.0)).count() >= 2);
    assert!(st.iter().filter(|s| s.qd.iter().all(|v| *v != 0.0)).count() >= 8);
    let (lo, hi) = d.limits();
    for s in &st {
        assert!(
            s.q.iter()
                .zip(lo.iter().zip(hi))
                .all(|(q, (l, h))| l <= q && q <= h)
        );
    }
    assert_eq!(
        r["coordinates"],
        serde_json::json!(["q1", "q2", "q3", "q4", "q5", "q6", "q7"])
    );
}

#[test]
fn runtime_regressor_equals_the_packages() {
    let r = reference();
    let d = model();
    let (bad, worst) = compare(&r, &d, true, |s| {
        d.joint_torque_regressor(&s.q, &s.qd, &s.qdd).unwrap()
    });
    assert_agree("runtime", &bad, worst);
}

#[test]
fn generated_regressor_equals_the_packages() {
    use golden_psm_dynamics as g;
    let r = reference();
    let d = model();
    assert_eq!(g::PARAMETER_NAMES.to_vec(), d.parameter_names().to_vec());
    let (bad, worst) = compare(&r, &d, true, |s| {
        let a = |v: &[f64]| -> [f64; g::N] { v.try_into().unwrap() };
        let y = g::regressor(&a(&s.q), &a(&s.qd), &a(&s.qdd));
        DMatrix::from_fn(g::N, g::NUM_PARAMETERS, |i, k| y[i][k])
    });
    assert_agree("generated", &bad, worst);
}

/// The comparison can fail: one column with its sign flipped is caught.
#[test]
fn a_flipped_column_is_detected() {
    let r = reference();
    let d = model();
    let k = d
        .parameter_names()
        .iter()
        .position(|n| n == "L_24.mx")
        .unwrap();
    let (bad, _) = compare(&r, &d, true, |s| {
        let mut y = d.joint_torque_regressor(&s.q, &s.qd, &s.qdd).unwrap();
        y.column_mut(k).neg_mut();
        y
    });
    assert!(!bad.is_empty() && bad.iter().all(|b| b.starts_with("L_24.mx:")));
}

/// Without the transformation of [`virtual_work_factor`], exactly the motor-inertia column of
/// `L_5` differs, by the factor 1.0186, in the rows where `qddot_5 != 0`: the convention
/// difference is that one, not something else hidden by it.
#[test]
fn only_the_l5_motor_inertia_differs_untransformed() {
    let r = reference();
    let d = model();
    let (bad, _) = compare(&r, &d, false, |s| {
        d.joint_torque_regressor(&s.q, &s.qd, &s.qdd).unwrap()
    });
    assert_eq!(bad.len(), states(&r).len(), "{bad:#?}");
    assert!(
        bad.iter()
            .all(|b| b.starts_with("L_5.ia:") && b.contains("row 4"))
    );
}

/// The package's base-parameter count (its column-pivoted QR) is the rank of our regressor on
/// its states, and its base columns are independent columns of ours.
#[test]
fn base_parameters_agree_in_number() {
    let r = reference();
    let d = model();
    let map = column_map(&r, d.parameter_names());
    let st = states(&r);
    let n = d.dof();
    let mut w = DMatrix::zeros(st.len() * n, map.len());
    for (s, x) in st.iter().enumerate() {
        let y = d.joint_torque_regressor(&x.q, &x.qd, &x.qdd).unwrap();
        w.rows_mut(s * n, n).copy_from(&y);
    }
    let rank = |m: &DMatrix<f64>| {
        let sv = m.clone().svd(false, false).singular_values;
        let tol = 1e-9 * sv.max();
        sv.iter().filter(|s| **s > tol).count()
    };
    let base_num = r["base_num"].as_u64().unwrap() as usize;
    assert_eq!(base_num, 49, "the reference sheet's 49 base parameters");
    assert_eq!(rank(&w), base_num);
    let cols: Vec<usize> = r["base_columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| map[c.as_u64().unwrap() as usize])
        .collect();
    assert_eq!(cols.len(), base_num);
    assert_eq!(rank(&w.select_columns(&cols)), base_num);
}
