//! The `ik`, `path` and `bench-ik` subcommands, run as a user would.

use std::process::Output;

use crate::common::spec_path;
use crate::process::poekin_with_stdin;
use serde_json::Value;

fn poekin(args: &[&str], stdin: Option<&str>) -> Output {
    poekin_with_stdin(args, stdin.unwrap_or(""))
}

fn spec(name: &str) -> String {
    spec_path(name).display().to_string()
}

fn lines(out: &Output) -> Vec<Value> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect()
}

/// Pose of the classic PSM's tool tip at q, as 16 numbers.
fn target(q: &str) -> String {
    let out = poekin(&["fk", &spec("psm-spec/psm-classic.toml"), "--q", q], None);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    v["T"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.to_string()))
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn ik_with_target_prints_one_result() {
    crate::common::at_root();
    let t = target("0.3,-0.2,0.12,0.7,0.4,0.5");
    for method in ["closed-form", "dls", "gd"] {
        let out = poekin(
            &[
                "ik",
                &spec("psm-spec/psm-classic.toml"),
                "--method",
                method,
                "--target",
                &t,
            ],
            None,
        );
        assert!(out.status.success(), "{method}: {out:?}");
        let v = &lines(&out)[0];
        assert_eq!(v["converged"], true, "{method}: {v}");
        for key in ["q", "iterations", "position_error", "orientation_error"] {
            assert!(v.get(key).is_some(), "{method}: no {key} in {v}");
        }
        assert!(v.get("reason").is_none());
        if method != "gd" {
            assert!(v["position_error"].as_f64().unwrap() < 1e-9);
            let q: Vec<f64> = v["q"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            let want = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5];
            assert!(
                q.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-6),
                "{q:?}"
            );
        }
    }
    let out = poekin(
        &[
            "ik",
            &spec("psm-spec/psm-classic.toml"),
            "--all",
            "--target",
            &t,
        ],
        None,
    );
    assert!(!lines(&out)[0]["solutions"].as_array().unwrap().is_empty());
}

#[test]
fn ik_stdin_answers_every_line_and_flags_bad_ones() {
    crate::common::at_root();
    let good = "[[0.6382893230823853,0.6530494346049124,0.4075698418691385,0.030643064706514712],[0.7677893624816944,-0.5018657520393557,-0.3982841470482165,0.019749906465803727],[-0.05555389184372117,0.5671483076693221,-0.8217399602117693,-0.10678578254369518],[0,0,0,1]]";
    let input = format!(
        "{{\"T\":{good}}}\n\nnot json\n{{\"T\":{good},\"q0\":[0,0,0.1,0,0,0]}}\n{{\"T\":[[1,0,0,2],[0,-1,0,0],[0,0,-1,0],[0,0,0,1]]}}\n{{\"T\":[[1,0.1,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}}\n{{\"T\":[[1,0,0]]}}\n{{\"T\":{good},\"q0\":[0,0]}}\n"
    );
    let out = poekin(&["ik", &spec("psm-spec/psm-classic.toml")], Some(&input));
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let v = lines(&out);
    assert_eq!(v.len(), 7, "{v:?}");
    assert_eq!(v[0]["converged"], true);
    assert!(v[1]["error"].as_str().unwrap().contains("line 3"));
    assert_eq!(v[2]["converged"], true);
    assert_eq!(v[3]["converged"], false);
    assert_eq!(v[3]["reason"], "unreachable");
    assert!(v[4]["error"].as_str().unwrap().contains("orthonormal"));
    assert!(v[5]["error"].as_str().unwrap().contains("4 rows"));
    assert!(v[6]["error"].as_str().unwrap().contains("q0"));
    // All good lines: exit 0.
    let out = poekin(
        &["ik", &spec("psm-spec/psm.toml"), "--method", "dls"],
        Some("{\"T\":[[1,0,0,0],[0,0,-1,0.516],[0,1,0,-0.1],[0,0,0,1]]}\n"),
    );
    assert!(out.status.success(), "{out:?}");
}

#[test]
fn ik_refuses_closed_form_where_the_structure_is_missing() {
    crate::common::at_root();
    let out = poekin(
        &[
            "ik",
            &spec("tests/fixtures/seed_poe.toml"),
            "--method",
            "closed-form",
            "--target",
            "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1",
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("remote centre of motion"), "{err}");
    let out = poekin(
        &["ik", &spec("psm-spec/psm.toml"), "--target", "1 2 3"],
        None,
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(
        lines(&out)[0]["error"]
            .as_str()
            .unwrap()
            .contains("16 numbers")
    );
}

#[test]
fn path_follows_an_arc_and_a_pose_file() {
    crate::common::at_root();
    let dir = std::env::temp_dir().join(format!("poekin-path-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("arc.csv");
    let svg = dir.join("arc.svg");
    for s in ["psm-spec/psm-classic.toml", "psm-spec/psm.toml"] {
        let out = poekin(
            &[
                "path",
                &spec(s),
                "--points",
                "12",
                "--csv",
                csv.to_str().unwrap(),
                "--svg",
                svg.to_str().unwrap(),
            ],
            None,
        );
        assert!(out.status.success(), "{out:?}");
        let text = std::fs::read_to_string(&csv).unwrap();
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(rows.len(), 13);
        assert!(rows[0].starts_with("point,x,y,z,"));
        assert!(rows[1..].iter().all(|r| r.contains(",true,")), "{text}");
        let pic = std::fs::read_to_string(&svg).unwrap();
        assert!(pic.starts_with("<svg") && pic.trim_end().ends_with("</svg>"));
        assert!(pic.matches("<polyline").count() >= 8);
    }
    // Poses from a file (with a header), solved by DLS, CSV to stdout.
    let poses = dir.join("poses.csv");
    let t = target("0.3,-0.2,0.12,0.7,0.4,0.5").replace(' ', ",");
    let t2 = target("0.31,-0.2,0.12,0.7,0.4,0.5").replace(' ', ",");
    std::fs::write(&poses, format!("T00,T01,...\n{t}\n{t2}\n")).unwrap();
    let out = poekin(
        &[
            "path",
            &spec("psm-spec/psm-classic.toml"),
            "--method",
            "dls",
            "--poses",
            poses.to_str().unwrap(),
        ],
        None,
    );
    assert!(out.status.success(), "{out:?}");
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 3);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_ik_reports_every_method() {
    crate::common::at_root();
    let out = poekin(
        &[
            "bench-ik",
            &spec("psm-spec/psm-classic.toml"),
            "--targets",
            "20",
            "--json",
        ],
        None,
    );
    assert!(out.status.success(), "{out:?}");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
    for m in ["closed-form", "dls", "dvrk-config", "gd"] {
        assert!(names.contains(&m), "{names:?}");
    }
    assert_eq!(rows[0]["success_percent"], 100.0);
    let out = poekin(
        &["bench-ik", &spec("psm-spec/psm.toml"), "--targets", "5"],
        None,
    );
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("| closed-form |"));
}

/// An option the chosen method does not use is an error, never silently dropped.
#[test]
fn options_of_another_method_are_refused() {
    crate::common::at_root();
    let classic = spec("psm-spec/psm-classic.toml");
    let t = target("0.3,-0.2,0.12,0.7,0.4,0.5");
    for extra in [
        ["--method", "closed-form", "--restarts", "2"],
        ["--method", "gd", "--restarts", "2"],
    ] {
        let mut args = vec!["ik", classic.as_str(), "--target", t.as_str()];
        args.extend(extra);
        let out = poekin(&args, None);
        assert_eq!(out.status.code(), Some(1));
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("--restarts"),
            "{extra:?}"
        );
    }
}
