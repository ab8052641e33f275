//! `poekin dynamics`, run as a user would: every `--what` against the committed generated
//! dynamics of the reference paper's PSM (a second implementation, `generated/psm_dynamics.rs`)
//! and against identities between the quantities (Y pi = tau, M e_k from inverse dynamics,
//! Coriolis from inverse dynamics at zero acceleration), JSON lines with their line numbers,
//! `--describe`, and the errors.

use std::process::Output;

use crate::common::spec_path;
use crate::golden_psm_dynamics as g;
use crate::process::poekin_with_stdin;
use poekin::dynamics::DynamicModel;
use poekin::sample::SplitMix64;
use serde_json::Value;

const SPEC: &str = "psm-spec/psm-dynamics.toml";

fn poekin(args: &[&str], stdin: &str) -> Output {
    poekin_with_stdin(args, stdin)
}

fn model() -> DynamicModel {
    let robot = poekin::Robot::from_file(spec_path(SPEC)).unwrap();
    DynamicModel::new(robot.model()).unwrap()
}

/// Seeded states within the limits, velocities and accelerations in [-1, 1].
fn states(count: usize) -> Vec<[[f64; 7]; 3]> {
    let d = model();
    let (lo, hi) = d.limits();
    let mut rng = SplitMix64(42);
    (0..count)
        .map(|_| {
            let mut s = [[0.0; 7]; 3];
            rng.fill_within(lo, hi, &mut s[0]);
            for x in s[1..].as_flattened_mut() {
                *x = 2.0 * rng.next_f64() - 1.0;
            }
            s
        })
        .collect()
}

fn join(x: &[f64]) -> String {
    x.iter()
        .map(|v| format!("{v:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// The CLI's answers to one JSON line per state.
fn answers(what: &str, states: &[[[f64; 7]; 3]]) -> Vec<Value> {
    let input: String = states
        .iter()
        .map(|[q, qd, qdd]| {
            format!(
                "{{\"q\":[{}],\"qd\":[{}],\"qdd\":[{}]}}\n",
                join(q),
                join(qd),
                join(qdd)
            )
        })
        .collect();
    let out = poekin(
        &[
            "dynamics",
            &spec_path(SPEC).display().to_string(),
            "--what",
            what,
        ],
        &input,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn vector(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(vector).collect()
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * scale.max(1.0)
}

#[test]
fn every_quantity_equals_the_generated_code_and_the_identities() {
    let d = model();
    let states = states(20);
    let tau = answers("tau", &states);
    let y = answers("regressor", &states);
    let yb = answers("base-regressor", &states);
    let gravity = answers("gravity", &states);
    let mass = answers("mass", &states);
    let coriolis = answers("coriolis", &states);
    let pi = d.parameters();
    for (k, [q, qd, qdd]) in states.iter().enumerate() {
        let t = vector(&tau[k]["tau"]);
        // The generated code, a second implementation.
        let gt = g::inverse_dynamics(q, qd, qdd);
        let scale = gt.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for j in 0..7 {
            assert!(
                close(t[j], gt[j], scale),
                "state {k} tau[{j}]: {} vs {}",
                t[j],
                gt[j]
            );
        }
        let gg = g::gravity(q);
        for (j, x) in vector(&gravity[k]["gravity"]).iter().enumerate() {
            assert!(close(*x, gg[j], scale), "state {k} gravity[{j}]");
        }
        let gyb = g::base_regressor(q, qd, qdd);
        for (r, row) in matrix(&yb[k]["base_regressor"]).iter().enumerate() {
            assert_eq!(row.len(), g::NUM_BASE_PARAMETERS);
            for (c, x) in row.iter().enumerate() {
                assert!(
                    close(*x, gyb[r][c], gyb[r][c].abs()),
                    "state {k} Y_b[{r}][{c}]"
                );
            }
        }
        // Y pi = tau.
        let y = matrix(&y[k]["regressor"]);
        for j in 0..7 {
            let ypi: f64 = y[j].iter().zip(pi.iter()).map(|(a, b)| a * b).sum();
            assert!(
                close(ypi, t[j], scale),
                "state {k} (Y pi)[{j}] = {ypi} vs {}",
                t[j]
            );
        }
        // M e_c = tau(q, 0, e_c) - tau(q, 0, 0), symmetric to rounding.
        let m = matrix(&mass[k]["mass"]);
        let zero = [0.0; 7];
        let rest = d.rnea(q, &zero, &zero).unwrap();
        for c in 0..7 {
            let mut e = [0.0; 7];
            e[c] = 1.0;
            let col = d.rnea(q, &zero, &e).unwrap() - &rest;
            for r in 0..7 {
                assert!(close(m[r][c], col[r], 1.0), "state {k} M[{r}][{c}]");
                assert!(close(m[r][c], m[c][r], 1.0), "state {k}: M not symmetric");
            }
        }
        let mm = nalgebra::DMatrix::from_fn(7, 7, |r, c| m[r][c]);
        assert!(
            mm.cholesky().is_some(),
            "state {k}: M not positive definite"
        );
        // c(q, qd) = tau(q, qd, 0) - g(q) - springs(q) - friction(qd).
        let c = vector(&coriolis[k]["coriolis"]);
        let want = d.rnea(q, qd, &zero).unwrap()
            - d.gravity(q).unwrap()
            - d.spring_forces(q).unwrap()
            - d.friction(qd).unwrap();
        for j in 0..7 {
            assert!(
                close(c[j], want[j], scale),
                "state {k} coriolis[{j}]: {} vs {}",
                c[j],
                want[j]
            );
        }
    }
}

#[test]
fn one_query_from_flags_and_errors_by_line() {
    let spec = spec_path(SPEC).display().to_string();
    let [q, qd, qdd] = states(1)[0];
    let out = poekin(
        &[
            "dynamics",
            &spec,
            "--q",
            &join(&q),
            "--qd",
            &join(&qd),
            "--qdd",
            &join(&qdd),
        ],
        "",
    );
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        vector(&v["tau"]),
        model().rnea(&q, &qd, &qdd).unwrap().as_slice()
    );
    let cases: [(&[&str], &str); 4] = [
        (
            &["--what", "coriolis", "--q", "0,0,0.1,0,0,0,0"],
            "--what coriolis: --qd is missing (it takes --q, --qd)",
        ),
        (
            &[
                "--what",
                "gravity",
                "--q",
                "0,0,0.1,0,0,0,0",
                "--qd",
                "0,0,0,0,0,0,0",
            ],
            "--qd: not used by --what gravity (it takes --q)",
        ),
        (
            &["--what", "mass", "--q", "0,0,nan,0,0,0,0"],
            "--q: NaN is not a finite number",
        ),
        (
            &["--what", "gravity", "--q", "0,0"],
            "wrong number of joint values",
        ),
    ];
    for (args, want) in cases {
        let mut all = vec!["dynamics", spec.as_str()];
        all.extend_from_slice(args);
        let out = poekin(&all, "");
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(text.contains(want), "{args:?}: {text}");
    }
    let lines = "{\"q\":[0,0,0.1,0,0,0,0]}\n\nnot json\n{\"q\":[0,0,0.1,0,0,0,\"x\"]}\n{\"qd\":[1]}\n{\"q\":[0,0,0.1,0,0,0,0]}\n";
    let out = poekin(&["dynamics", &spec, "--what", "gravity"], lines);
    assert_eq!(out.status.code(), Some(1));
    let got: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(got.len(), 5, "one answer per non-empty line");
    assert!(got[0].get("gravity").is_some() && got[4].get("gravity").is_some());
    for (k, n, text) in [
        (1, 3, "not JSON"),
        (2, 4, "\"q\"[6] is not a number"),
        (3, 5, "an array \"q\""),
    ] {
        let e = got[k]["error"].as_str().unwrap();
        assert!(
            e.starts_with(&format!("line {n}: ")) && e.contains(text),
            "{e}"
        );
    }
    let out = poekin(
        &[
            "dynamics",
            &spec_path("psm-spec/psm-classic.toml").display().to_string(),
            "--q",
            "0",
        ],
        "",
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no [dynamics] section"));
}

#[test]
fn describe_names_joints_units_coupling_and_parameters() {
    let d = model();
    let out = poekin(
        &[
            "dynamics",
            &spec_path(SPEC).display().to_string(),
            "--describe",
        ],
        "",
    );
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 7);
    assert_eq!(joints[2]["name"], "insertion");
    assert_eq!(
        (
            joints[2]["unit"].as_str(),
            joints[2]["torque_unit"].as_str()
        ),
        (Some("m"), Some("N"))
    );
    assert_eq!(joints[4]["name"], "motor_5");
    assert_eq!(
        v["coupling"]["measured"],
        serde_json::json!(["wrist_pitch", "wrist_yaw", "jaw"])
    );
    assert_eq!(
        v["coupling"]["joints"],
        serde_json::json!(["motor_5", "motor_6", "motor_7"])
    );
    assert_eq!(v["coupling"]["matrix"][1][0].as_f64(), Some(-0.8306));
    let names: Vec<&str> = v["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert_eq!(names, d.parameter_names());
    assert_eq!(
        v["base_parameters"].as_array().unwrap().len(),
        g::NUM_BASE_PARAMETERS
    );
}

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("dynamics_cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Rows of a CSV the command wrote: the header and the numbers.
fn read_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn a_trajectory_from_excite_in_either_joint_space() {
    let spec = spec_path(SPEC).display().to_string();
    let d = model();
    let mut outputs = Vec::new();
    for space in ["model", "measured"] {
        let file = tmp(&format!("excite-{space}.csv"));
        let file = file.display().to_string();
        let ex = poekin(
            &[
                "excite",
                &spec,
                "--harmonics",
                "2",
                "--iterations",
                "10",
                "--starts",
                "2",
                "--rate",
                "40",
                "--csv",
                &file,
                "--csv-space",
                space,
            ],
            "",
        );
        assert!(
            ex.status.code().is_some_and(|c| c <= 1),
            "{}",
            String::from_utf8_lossy(&ex.stderr)
        );
        let out = poekin(&["dynamics", &spec, "--csv", &file], "");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (header, rows) = read_csv(&String::from_utf8(out.stdout).unwrap());
        assert_eq!(header[0], "t [s]");
        assert_eq!(header[3], "tau.insertion [N]");
        assert_eq!(header[5], "tau.motor_5 [N m]");
        // Model space: the library's inverse dynamics of each row, bit for bit.
        if space == "model" {
            let (_, input) = read_csv(&std::fs::read_to_string(&file).unwrap());
            for (row, got) in input.iter().zip(&rows) {
                let (q, qd, qdd) = (&row[1..8], &row[8..15], &row[15..22]);
                let tau = d.rnea(q, qd, qdd).unwrap();
                assert_eq!(&got[1..], tau.as_slice());
                assert_eq!(got[0], row[0]);
            }
        }
        outputs.push(rows);
    }
    // The measured coordinates are converted back through the coupling: the same torques.
    assert_eq!(outputs[0].len(), outputs[1].len());
    assert!(outputs[0].len() > 100);
    for (a, b) in outputs[0].iter().zip(&outputs[1]) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0), "{x} vs {y}");
        }
    }
}

#[test]
fn bad_trajectory_files_name_the_line_and_column() {
    let spec = spec_path(SPEC).display().to_string();
    let joints = [
        "yaw",
        "pitch",
        "insertion",
        "roll",
        "motor_5",
        "motor_6",
        "motor_7",
    ];
    let header = |prefix: &str| {
        joints
            .iter()
            .map(|j| format!("{prefix}.{j}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let good_row = "0.1,0.2,0.1,0.3,0.1,0.2,0.3";
    let cases = [
        (
            format!("{}\n{good_row}\n0.1,0.2,abc,0.3,0.1,0.2,0.3\n", header("q")),
            vec!["gravity"],
            "line 3: column 3 (q.insertion): \"abc\" is not a finite number",
        ),
        (
            format!("{}\n{good_row}\n0.1,0.2,inf,0.3,0.1,0.2,0.3\n", header("q")),
            vec!["gravity"],
            "line 3: column 3 (q.insertion): \"inf\" is not a finite number",
        ),
        (
            format!("{}\n{good_row}\n0.1,0.2\n", header("q")),
            vec!["gravity"],
            "line 3: 2 fields, the header has 7",
        ),
        (
            format!("{}\n{good_row}\n", header("q")),
            vec!["tau"],
            "line 1: no column qd.yaw (--what tau takes q, qd, qdd)",
        ),
        (
            format!("{},q.yaw\n{good_row},0\n", header("q")),
            vec!["gravity"],
            "joint yaw has two q columns",
        ),
        (
            "q.yaw,q.pitch,q.insertion,q.roll,q.wrist_pitch,q.motor_6,q.motor_7\n0,0,0.1,0,0,0,0\n"
                .to_string(),
            vec!["gravity"],
            "mix measured and model coordinates",
        ),
        (
            format!("{},speed\n{good_row},1\n", header("q")),
            vec!["gravity"],
            "unknown columns [\"speed\"]",
        ),
        (
            format!("{}\n{good_row}\n", header("q")),
            vec!["mass"],
            "--csv writes one vector per row",
        ),
    ];
    for (k, (text, what, want)) in cases.iter().enumerate() {
        let file = tmp(&format!("bad-{k}.csv"));
        std::fs::write(&file, text).unwrap();
        let file = file.display().to_string();
        let out = poekin(&["dynamics", &spec, "--csv", &file, "--what", what[0]], "");
        assert_eq!(out.status.code(), Some(1), "case {k}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "case {k}: {err}");
        assert!(
            want.starts_with("--csv") || err.contains(&file),
            "case {k} names the file: {err}"
        );
    }
    // Not UTF-8: the line, not a panic.
    let file = tmp("bad-bytes.csv");
    let mut bytes = format!("{}\n{good_row}\n", header("q")).into_bytes();
    bytes.extend_from_slice(b"\xff,0,0.1,0,0,0,0\n");
    std::fs::write(&file, bytes).unwrap();
    let out = poekin(
        &[
            "dynamics",
            &spec,
            "--csv",
            &file.display().to_string(),
            "--what",
            "gravity",
        ],
        "",
    );
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("line 3: ") && err.contains("invalid utf-8"),
        "{err}"
    );
}
