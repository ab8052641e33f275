//! `poekin excite`, run as a user would: the summary, the CSV read back and checked against
//! the coefficients it prints, the figure files, reproduction with --from, and the errors.

use std::f64::consts::PI;
use std::path::PathBuf;
use std::process::{Command, Output};

use crate::common::spec_path;
use poekin::identify::{ColumnMap, parse_csv};
use serde_json::Value;

/// Joint vector in the dVRK's joint space: the wrist `[wrist_pitch, wrist_yaw, jaw] = M [q5,
/// q6, q7]` with the tool matrix of tests/reference/dynamics/wang_psm_dynamics.md.
fn dvrk_space(x: &[f64]) -> Vec<f64> {
    let m = [
        [1.0186, 0.0, 0.0],
        [-0.8306, 0.6089, 0.6089],
        [0.0, -1.2177, 1.2177],
    ];
    let mut o = x.to_vec();
    for r in 0..3 {
        o[4 + r] = (0..3).map(|c| m[r][c] * x[4 + c]).sum();
    }
    o
}

fn poekin(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_poekin"))
        .args(args)
        .output()
        .expect("run poekin")
}

fn spec(name: &str) -> String {
    spec_path(name).display().to_string()
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("excite_cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small, quick run of the PSM with every output.
#[test]
fn psm_run_writes_csv_figures_and_coefficients() {
    crate::common::at_root();
    let (csv, svg, png, coef) = (
        tmp("psm.csv"),
        tmp("psm.svg"),
        tmp("psm.png"),
        tmp("psm.json"),
    );
    let out = poekin(&[
        "excite",
        &spec("psm-spec/psm-dynamics.toml"),
        "--harmonics",
        "3",
        "--iterations",
        "80",
        "--starts",
        "4",
        "--rate",
        "50",
        "--json",
        "--csv",
        csv.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--coefficients",
        coef.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["harmonics"], 3);
    assert_eq!(v["within_limits"], true);
    let (c0, c) = (
        v["condition_start"].as_f64().unwrap(),
        v["condition"].as_f64().unwrap(),
    );
    assert!(c < c0, "{c} !< {c0}");
    assert_eq!(v["joints"].as_array().unwrap().len(), 7);

    // The coefficients file equals the printed coefficients.
    let file: Value = serde_json::from_str(&std::fs::read_to_string(&coef).unwrap()).unwrap();
    assert_eq!(file, v["coefficients"]);
    let f0 = file["f0"].as_f64().unwrap();
    let q0: Vec<f64> = serde_json::from_value(file["q0"].clone()).unwrap();
    let a: Vec<Vec<f64>> = serde_json::from_value(file["a"].clone()).unwrap();
    let b: Vec<Vec<f64>> = serde_json::from_value(file["b"].clone()).unwrap();

    // The CSV: header with joints and units, one period at 50 Hz, values equal to the
    // paper's formula evaluated here from the printed coefficients, the wrist in the dVRK's
    // joint space through the tool matrix of the reference sheet
    // (tests/reference/dynamics/wang_psm_dynamics.md).
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 3 * 7);
    assert_eq!(header[0], "t [s]");
    assert_eq!(header[1], "q.yaw [rad]");
    assert_eq!(header[3], "q.insertion [m]");
    assert_eq!(
        header[5..8],
        ["q.wrist_pitch [rad]", "q.wrist_yaw [rad]", "q.jaw [rad]"]
    );
    assert_eq!(header[8], "qd.yaw [rad/s]");
    assert_eq!(header[10], "qd.insertion [m/s]");
    assert_eq!(header[14], "qd.jaw [rad/s]");
    assert_eq!(header[15], "qdd.yaw [rad/s^2]");
    assert_eq!(header[21], "qdd.jaw [rad/s^2]");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), (50.0 / f0).round() as usize);
    let (lo, hi) = (
        [-1.588, -0.925025, 0.0, -4.53786, -1.3708, -1.6, -1.6],
        [1.588, 0.925025, 0.24, 4.53786, 1.3708, 1.6, 1.6],
    );
    let speed = [1.5, 1.5, 0.2, 1.5, 1.5, 1.5, 1.5];
    let model_state = |t: f64| {
        let (mut q, mut qd, mut qdd) = (q0.clone(), vec![0.0; 7], vec![0.0; 7]);
        for i in 0..7 {
            for h in 0..3 {
                let w = 2.0 * PI * (h + 1) as f64 * f0;
                let (s, c) = (w * t).sin_cos();
                q[i] += (a[i][h] * s - b[i][h] * c) / w;
                qd[i] += a[i][h] * c + b[i][h] * s;
                qdd[i] += w * (b[i][h] * c - a[i][h] * s);
            }
        }
        [q, qd, qdd]
    };
    for (k, r) in rows.iter().enumerate() {
        let t = r[0];
        assert_eq!(t, k as f64 / 50.0);
        let [q, qd, qdd] = model_state(t);
        let [mq, mqd, mqdd] = [&q, &qd, &qdd].map(|x| dvrk_space(x));
        for i in 0..7 {
            assert!((r[1 + i] - mq[i]).abs() < 1e-12, "row {k} q[{i}]");
            assert!((r[8 + i] - mqd[i]).abs() < 1e-12, "row {k} qd[{i}]");
            assert!((r[15 + i] - mqdd[i]).abs() < 1e-11, "row {k} qdd[{i}]");
            assert!(q[i] >= lo[i] && q[i] <= hi[i], "row {k} joint {i}");
            assert!(qd[i].abs() <= speed[i], "row {k} joint {i} speed");
        }
    }

    // Round trip into `poekin identify`'s reader: the CSV read with a column map in the
    // measured space and mapped by the spec's coupling gives back the model coordinates.
    let robot = poekin::Robot::from_file(spec("psm-spec/psm-dynamics.toml")).unwrap();
    let d = poekin::dynamics::DynamicModel::new(robot.model()).unwrap();
    let map = ColumnMap {
        columns: 22,
        header: true,
        time: Some(0),
        q: (1..8).collect(),
        qd: Some((8..15).collect()),
        // The accelerations stand in for the torques, which an excitation has not.
        tau: (15..22).collect(),
        measured_space: true,
    };
    let rec = parse_csv("excite.csv", text.as_bytes(), &map, 0.0).unwrap();
    assert!((rec.rate - 50.0).abs() < 1e-9, "{}", rec.rate);
    assert_eq!(rec.len(), rows.len());
    let qd_rec = rec.qd.as_ref().unwrap();
    for k in 0..rec.len() {
        let [q, qd, qdd] = model_state(k as f64 / 50.0);
        let back = |s: &[Vec<f64>]| {
            let m: Vec<f64> = s.iter().map(|x| x[k]).collect();
            d.joints_from_measured(&m).unwrap()
        };
        let (bq, bqd, bqdd) = (back(&rec.q), back(qd_rec), back(&rec.tau));
        for i in 0..7 {
            assert!((bq[i] - q[i]).abs() < 1e-12, "sample {k} q[{i}]");
            assert!((bqd[i] - qd[i]).abs() < 1e-12, "sample {k} qd[{i}]");
            assert!((bqdd[i] - qdd[i]).abs() < 1e-11, "sample {k} qdd[{i}]");
        }
    }

    // --csv-space model writes the model's coordinates, as optimised.
    let model_csv = tmp("psm_model.csv");
    let out = poekin(&[
        "excite",
        &spec("psm-spec/psm-dynamics.toml"),
        "--from",
        coef.to_str().unwrap(),
        "--rate",
        "50",
        "--csv",
        model_csv.to_str().unwrap(),
        "--csv-space",
        "model",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&model_csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header[5..8],
        ["q.motor_5 [rad]", "q.motor_6 [rad]", "q.motor_7 [rad]"]
    );
    for (k, l) in lines.enumerate() {
        let r: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let [q, qd, _] = model_state(k as f64 / 50.0);
        for i in 0..7 {
            assert!((r[1 + i] - q[i]).abs() < 1e-12, "row {k} q[{i}]");
            assert!((r[8 + i] - qd[i]).abs() < 1e-12, "row {k} qd[{i}]");
        }
    }

    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg"), "{}", &svg_text[..40]);
    assert!(svg_text.contains("insertion (mm)"));
    let png_bytes = std::fs::read(&png).unwrap();
    assert_eq!(&png_bytes[..8], b"\x89PNG\r\n\x1a\n");

    // --from reproduces the condition number without optimising.
    let again = poekin(&[
        "excite",
        &spec("psm-spec/psm-dynamics.toml"),
        "--from",
        coef.to_str().unwrap(),
        "--json",
    ]);
    assert!(again.status.success(), "{}", stderr(&again));
    let w: Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(w["coefficients"], v["coefficients"]);
    assert_eq!(w["condition"], v["condition"]);
    assert_eq!(w["evaluations"], 0);
}

#[test]
fn text_summary_names_conditions_and_limits() {
    crate::common::at_root();
    let out = poekin(&[
        "excite",
        &spec("psm-spec/psm-dynamics.toml"),
        "--harmonics",
        "2",
        "--iterations",
        "30",
        "--starts",
        "2",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(s.contains("condition number: "), "{s}");
    assert!(s.contains("limits respected at 401 instants"), "{s}");
    assert!(s.contains("\ncoefficients: {"), "{s}");
    for j in ["yaw", "pitch", "insertion", "motor_7"] {
        assert!(s.contains(&format!("\n{j} ")), "{j}: {s}");
    }
}

#[test]
fn same_seed_same_output() {
    crate::common::at_root();
    let run = |seed: &str| {
        let out = poekin(&[
            "excite",
            &spec("psm-spec/psm-dynamics.toml"),
            "--harmonics",
            "2",
            "--iterations",
            "20",
            "--starts",
            "3",
            "--seed",
            seed,
            "--json",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        (v["coefficients"].clone(), v["condition"].clone())
    };
    assert_eq!(run("5"), run("5"));
    assert_ne!(run("5").0, run("6").0);
}

/// Error messages for bad input: exit 1 (or 2 for usage), one clear line, no panic.
#[test]
fn bad_input_errors() {
    crate::common::at_root();
    let psm = spec("psm-spec/psm-dynamics.toml");
    let bad_coef = tmp("bad.json");
    std::fs::write(
        &bad_coef,
        r#"{"f0": 0.2, "q0": [0, 0], "a": [[1], [1]], "b": [[1], [1]]}"#,
    )
    .unwrap();
    let cases: Vec<(&str, Vec<String>)> = vec![
        (
            "no dynamics",
            vec!["excite".into(), spec("psm-spec/psm-classic.toml")],
        ),
        (
            "harmonics 0",
            vec![
                "excite".into(),
                psm.clone(),
                "--harmonics".into(),
                "0".into(),
            ],
        ),
        (
            "f0 0",
            vec!["excite".into(), psm.clone(), "--f0".into(), "0".into()],
        ),
        (
            "f0 negative",
            vec!["excite".into(), psm.clone(), "--f0".into(), "-0.1".into()],
        ),
        (
            "velocity 0",
            vec![
                "excite".into(),
                psm.clone(),
                "--velocity".into(),
                "0".into(),
            ],
        ),
        (
            "velocity count",
            vec![
                "excite".into(),
                psm.clone(),
                "--velocity".into(),
                "1,2".into(),
            ],
        ),
        (
            "velocity text",
            vec![
                "excite".into(),
                psm.clone(),
                "--velocity".into(),
                "fast".into(),
            ],
        ),
        (
            "acceleration negative",
            vec![
                "excite".into(),
                psm.clone(),
                "--acceleration".into(),
                "-1".into(),
            ],
        ),
        (
            "rate 0",
            vec!["excite".into(), psm.clone(), "--rate".into(), "0".into()],
        ),
        (
            "coefficients for another robot",
            vec![
                "excite".into(),
                psm.clone(),
                "--from".into(),
                bad_coef.display().to_string(),
            ],
        ),
    ];
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let tmpdir = env!("CARGO_TARGET_TMPDIR");
    let mut report = String::new();
    for (name, args) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = poekin(&args);
        let err = stderr(&out);
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert_eq!(err.lines().count(), 1, "{name}: {err}");
        let err = err.replace(tmpdir, "<tmp>").replace(dir, "<repo>");
        report.push_str(&format!("{name}: {err}"));
    }
    insta::assert_snapshot!(report);
}
