//! `poekin identify` end to end on synthetic dVRK CSV files (tests/identify_support).

use std::path::PathBuf;
use std::process::Command;

use crate::identify_json::validation_errors;
use crate::identify_support::*;

/// A fresh directory under the system temp dir for one test's files.
fn workdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("poekin-identify-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn spec() -> String {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .join("psm-spec/psm-dynamics.toml")
        .display()
        .to_string()
}

fn poekin(dir: &PathBuf, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_poekin"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Training (seed 2019) and validation (seed 5) runs of `seconds`, written as CSV with the
/// wrist in the dVRK's joint space (read with `--csv-space measured`).
fn write_runs(dir: &std::path::Path, seconds: f64, tau_noise: f64) {
    let (_, d) = psm();
    for (file, seed) in [("train.csv", 2019), ("validate.csv", 5)] {
        let run = simulate(&d, &Excitation::new(&d, seed, 0.4), seconds);
        std::fs::write(dir.join(file), dvrk_csv(&run, tau_noise, 0.0, seed + 1)).unwrap();
    }
}

#[test]
fn identify_reports_every_method_with_validation_json_and_plot() {
    crate::common::at_root();
    let dir = workdir("json");
    write_runs(&dir, 12.0, 0.0);
    let (code, out, err) = poekin(
        &dir,
        &[
            "identify",
            &spec(),
            "train.csv",
            "--validate",
            "validate.csv",
            "--json",
            "--plot",
            "fit.svg",
            "--csv-space",
            "measured",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let methods = v["methods"].as_array().unwrap();
    let names: Vec<&str> = methods
        .iter()
        .map(|m| m["method"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["ols", "wls", "consistent"]);
    assert_eq!(v["train"]["samples"], 12 * 200 - 400);
    assert_eq!(v["torque_filter"], "parallel");
    for (m, val) in methods.iter().zip(validation_errors(&v)) {
        assert_eq!(val.len(), 7);
        // Noise-free data: the model is exact and the torques and regressor are filtered in
        // parallel, so a held-out trajectory is predicted to the filter and differentiation
        // error.
        assert!(val.iter().all(|&e| e < 1e-3), "{}: {val:?}", m["method"]);
    }
    assert_eq!(methods[0]["parameters"].as_array().unwrap().len(), 49);
    assert_eq!(methods[2]["parameters"].as_array().unwrap().len(), 115);
    // Relative standard deviations for the least-squares methods, one per base parameter;
    // NRMSE per joint for every method on both data sets.
    for m in &methods[..2] {
        let rs = m["relative_std"].as_array().unwrap();
        assert_eq!(rs.len(), 49);
        assert!(rs.iter().all(|x| x.as_f64().is_some_and(|x| x >= 0.0)));
    }
    assert!(methods[2].get("relative_std").is_none());
    for m in methods {
        for key in ["train_nrmse", "validation_nrmse"] {
            let e = m[key].as_array().unwrap();
            assert_eq!(e.len(), 7);
            assert!(
                e.iter()
                    .all(|x| x.as_f64().is_some_and(|x| (0.0..1e-3).contains(&x))),
                "{key}"
            );
        }
    }
    let ver = &methods[2]["verification"];
    assert_eq!(ver["feasible"], true);
    assert_eq!(ver["bodies"].as_array().unwrap().len(), 8);
    let svg = std::fs::read_to_string(dir.join("fit.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("measured vs predicted"));
    for j in ["yaw", "insertion", "motor_7"] {
        assert!(svg.contains(j), "{j} panel missing");
    }
}

#[test]
fn identify_table_prints_the_errors_and_the_verification_and_a_png() {
    crate::common::at_root();
    let dir = workdir("table");
    write_runs(&dir, 8.0, 0.02);
    let (code, out, err) = poekin(
        &dir,
        &[
            "identify",
            &spec(),
            "train.csv",
            "--validate",
            "validate.csv",
            "--plot",
            "fit.png",
            "--csv-space",
            "measured",
        ],
    );
    assert_eq!(code, 0, "{err}");
    for s in [
        "relative RMS torque error per joint",
        "ols train",
        "wls validation",
        "consistent validation",
        "verification (tolerance 1e-9, recomputed from the parameters): FEASIBLE",
        "pseudo-inertia L_1",
        "bound rotor_6.ia",
    ] {
        assert!(out.contains(s), "missing {s:?} in\n{out}");
    }
    let png = std::fs::read(dir.join("fit.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn identify_errors_are_clear() {
    crate::common::at_root();
    let dir = workdir("errors");
    let (_, d) = psm();
    let run = simulate(&d, &Excitation::new(&d, 2019, 0.4), 2.5);
    let good = dvrk_csv(&run, 0.0, 0.0, 0);
    let mut bad_lines: Vec<String> = good.lines().map(String::from).collect();
    bad_lines[3] = bad_lines[3].replacen(',', ",,", 1);
    std::fs::write(dir.join("columns.csv"), bad_lines.join("\n")).unwrap();
    let mut nan: Vec<String> = good.lines().map(String::from).collect();
    let mut f: Vec<&str> = nan[7].split(',').collect();
    f[4] = "nan";
    nan[7] = f.join(",");
    std::fs::write(dir.join("nan.csv"), nan.join("\n")).unwrap();
    std::fs::write(dir.join("good.csv"), &good).unwrap();
    std::fs::write(
        dir.join("short.csv"),
        good.lines().take(300).collect::<Vec<_>>().join("\n"),
    )
    .unwrap();
    // Only the yaw joint moves: the other joints' parameters are not excited.
    let mut still = String::new();
    for line in good.lines() {
        let mut f: Vec<String> = line.split(',').map(String::from).collect();
        for i in 1..7 {
            f[i] = "0.1".into();
            f[7 + i] = "0".into();
        }
        still.push_str(&f.join(","));
        still.push('\n');
    }
    std::fs::write(dir.join("still.csv"), still).unwrap();
    let spec = spec();
    let cases: [(&str, Vec<&str>); 7] = [
        ("wrong_columns", vec!["identify", &spec, "columns.csv"]),
        ("nan", vec!["identify", &spec, "nan.csv"]),
        ("missing_file", vec!["identify", &spec, "absent.csv"]),
        ("too_few_samples", vec!["identify", &spec, "short.csv"]),
        (
            "rank_deficient",
            vec![
                "identify",
                &spec,
                "still.csv",
                "--method",
                "ols",
                "--trim",
                "10",
            ],
        ),
        (
            "bad_bound",
            vec!["identify", &spec, "good.csv", "--bound", "L_1.mass=0:1"],
        ),
        (
            "bad_cutoff",
            vec![
                "identify",
                &spec,
                "still.csv",
                "--cutoff",
                "150",
                "--trim",
                "10",
            ],
        ),
    ];
    let mut all = String::new();
    for (name, args) in &cases {
        let (code, out, err) = poekin(&dir, args);
        assert_eq!(code, 1, "{name}: {out}{err}");
        assert!(out.is_empty());
        all.push_str(&format!("{name}: {err}"));
    }
    insta::assert_snapshot!("identify_cli_errors", all.replace(&spec, "SPEC"));
}

/// The reference package's recorded files have the wrist in the model's (motor-side)
/// coordinates: its logging script reverts the tool coupling before saving. That is the
/// default; the same file read as dVRK joint space fits the wrist joints badly.
#[test]
fn identify_reads_model_space_files_by_default() {
    crate::common::at_root();
    let dir = workdir("space");
    let (_, d) = psm();
    for (file, seed) in [("train.csv", 2019), ("validate.csv", 5)] {
        let run = simulate(&d, &Excitation::new(&d, seed, 0.4), 8.0);
        std::fs::write(dir.join(file), model_csv(&run)).unwrap();
    }
    let args = |extra: &[&'static str]| -> Vec<String> {
        let mut a: Vec<String> = [
            "identify",
            &spec(),
            "train.csv",
            "--validate",
            "validate.csv",
            "--method",
            "ols",
            "--json",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let (code, out, err) = poekin(&dir, &a);
        assert_eq!(code, 0, "{err}");
        validation_errors(&serde_json::from_str(&out).unwrap())[0].clone()
    };
    let default = run(args(&[]));
    assert!(default.iter().all(|&e| e < 1e-3), "{default:?}");
    let model = run(args(&["--csv-space", "model"]));
    assert_eq!(model, default);
    let measured = run(args(&["--csv-space", "measured"]));
    assert!(measured[..4].iter().all(|&e| e < 1e-3), "{measured:?}");
    assert!(measured[4..].iter().all(|&e| e > 1e-2), "{measured:?}");
}

/// `--validate-window` scores the validation rows it names and no others: a validation file
/// whose first half is the robot and whose second half is not (torques doubled) is predicted
/// well over the first half only; seconds and sample numbers name the same rows.
#[test]
fn validate_window_scores_only_its_rows() {
    crate::common::at_root();
    let dir = workdir("window");
    let (_, d) = psm();
    let train = simulate(&d, &Excitation::new(&d, 2019, 0.4), 12.0);
    std::fs::write(dir.join("train.csv"), dvrk_csv(&train, 0.0, 0.0, 0)).unwrap();
    let good = simulate(&d, &Excitation::new(&d, 5, 0.4), 10.0);
    let mut bad = simulate(&d, &Excitation::new(&d, 6, 0.4), 10.0);
    for t in &mut bad.tau {
        for x in t.iter_mut() {
            *x *= 2.0;
        }
    }
    let text = dvrk_csv(&good, 0.0, 0.0, 0) + &dvrk_csv(&bad, 0.0, 0.0, 0);
    std::fs::write(dir.join("validate.csv"), text).unwrap();
    let run = |window: Option<&str>| {
        let mut args = vec![
            "identify",
            &spec(),
            "train.csv",
            "--validate",
            "validate.csv",
            "--json",
            "--method",
            "ols",
            "--csv-space",
            "measured",
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
        if let Some(w) = window {
            args.extend(["--validate-window".to_string(), w.to_string()]);
        }
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        poekin(&dir, &refs)
    };
    let worst = |out: &str| -> (f64, serde_json::Value) {
        let v: serde_json::Value = serde_json::from_str(out).unwrap();
        let e = validation_errors(&v)[0].iter().copied().fold(0.0, f64::max);
        (e, v["validation"].clone())
    };
    let (code, out, err) = run(None);
    assert_eq!(code, 0, "{err}");
    let (all, summary) = worst(&out);
    assert!(all > 0.1, "the doubled half spoils the whole file: {all}");
    assert!(summary.get("window").is_none());
    let (code, out, err) = run(Some("200:1800"));
    assert_eq!(code, 0, "{err}");
    let (first, summary) = worst(&out);
    assert!(first < 1e-3, "the robot's half: {first}");
    assert_eq!(summary["window"], serde_json::json!([200, 1800]));
    let (_, out, _) = run(Some("1s:9s"));
    assert_eq!(
        worst(&out).0,
        first,
        "seconds at --rate 200 are the same rows"
    );
    let (_, out, _) = run(Some("2200:3800"));
    assert!(worst(&out).0 > 0.1, "the doubled half");
    for (w, want) in [
        ("100:1800", "reaches beyond rows 200:3800"),
        ("200:3900", "reaches beyond rows 200:3800"),
        ("900:800", "START must be before END"),
        ("1:x", "\"x\" is not a sample number"),
        ("1800", "no colon"),
        ("-1s:2s", "is not a time >= 0"),
    ] {
        let (code, _, err) = run(Some(w));
        assert_eq!(code, 1, "{w}");
        assert!(err.contains(want), "{w}: {err}");
    }
}
