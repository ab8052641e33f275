//! The `poekin` binary: exit codes, messages, one JSON answer per query, exact floats.

use std::io::Write;
use std::process::{Command, Output, Stdio};

use crate::common::*;
use nalgebra::DMatrix;
use poekin::{Engine, JacobianKind, Robot};
use serde_json::Value;

const CLASSIC: &str = "psm-spec/psm-classic.toml";
const WANG: &str = "psm-spec/psm.toml";
const Q6: [f64; 6] = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5];

fn poekin(args: &[&str], stdin: Option<&str>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_poekin"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run poekin");
    {
        let mut input = child.stdin.take().expect("stdin");
        if let Some(text) = stdin {
            input.write_all(text.as_bytes()).expect("write stdin");
        }
    }
    child.wait_with_output().expect("poekin output")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).expect("UTF-8 output")
}

fn assert_no_panic(out: &Output) {
    let err = text(&out.stderr);
    assert!(!err.contains("panicked"), "poekin panicked: {err}");
}

/// The numbers of a JSON text, read with `str::parse::<f64>` (correctly rounded), in order.
fn numbers(json: &str) -> Vec<f64> {
    json.split(|c: char| "[]{},:\"".contains(c))
        .filter_map(|t| t.trim().parse::<f64>().ok())
        .collect()
}

/// Checks that `line` is `{key: rows}` with exactly the entries of `m`, bit for bit.
fn assert_exact(line: &str, key: &str, m: &DMatrix<f64>) {
    let v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"));
    let obj = v.as_object().expect("one JSON object");
    assert_eq!(obj.len(), 1, "{line}");
    let rows = obj[key].as_array().expect("rows");
    assert_eq!(rows.len(), m.nrows(), "{line}");
    assert!(
        rows.iter()
            .all(|r| r.as_array().map(Vec::len) == Some(m.ncols()))
    );
    let printed = numbers(line);
    assert_eq!(printed.len(), m.len(), "{line}");
    for (k, x) in printed.iter().enumerate() {
        let expected = m[(k / m.ncols(), k % m.ncols())];
        assert_eq!(
            x.to_bits(),
            expected.to_bits(),
            "entry {k}: printed {x:e}, library {expected:e}"
        );
    }
}

fn q_arg(q: &[f64]) -> String {
    let parts: Vec<String> = q.iter().map(|x| format!("{x:?}")).collect();
    format!("--q={}", parts.join(","))
}

fn bad_fixtures() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(spec_path("tests/fixtures/bad"))
        .expect("tests/fixtures/bad")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            format!(
                "tests/fixtures/bad/{}",
                p.file_name().unwrap().to_string_lossy()
            )
        })
        .collect();
    names.sort();
    names
}

#[test]
fn check_rejects_every_bad_fixture() {
    crate::common::at_root();
    let fixtures = bad_fixtures();
    assert!(fixtures.len() >= 30);
    for path in &fixtures {
        let expected = Robot::from_file(path).expect_err("bad fixture");
        let out = poekin(&["check", path], None);
        assert_no_panic(&out);
        assert_eq!(out.status.code(), Some(1), "{path}");
        let err = text(&out.stderr);
        assert_eq!(err, format!("error: {expected}\n"), "{path}");
        // A file that is not UTF-8 is refused before it has fields.
        let unreadable = matches!(expected.kind, poekin_model::SpecErrorKind::Io(_));
        assert!(unreadable || (!expected.field.is_empty() && err.contains(&expected.field)));
        assert!(text(&out.stdout).is_empty(), "{path}: stdout not empty");
    }
}

#[test]
fn check_accepts_the_shipped_specs() {
    crate::common::at_root();
    for spec in [WANG, CLASSIC] {
        let out = poekin(&["check", spec], None);
        assert_no_panic(&out);
        let stdout = text(&out.stdout);
        assert_eq!(out.status.code(), Some(0), "{spec}: {stdout}");
        assert!(stdout.starts_with(&format!("{spec}: valid: ")), "{stdout}");
        assert!(stdout.contains("over 1000 configurations"));
        assert!(!stdout.contains("DISAGREE"), "{stdout}");
    }
}

#[test]
fn check_reports_poe_dh_disagreement() {
    crate::common::at_root();
    let out = poekin(&["check", "tests/fixtures/disagree.toml"], None);
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    let stdout = text(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("frame tool_tip:"))
        .expect("tool_tip line");
    assert!(line.ends_with("DISAGREE"), "{line}");
    // Frames above the moved wrist_pitch screw still agree.
    let yaw = stdout
        .lines()
        .find(|l| l.starts_with("frame yaw:"))
        .unwrap();
    assert!(!yaw.contains("DISAGREE"), "{yaw}");
    assert!(text(&out.stderr).contains("disagree beyond 1e-9"));
}

#[test]
fn check_rejects_bad_options_and_missing_files() {
    crate::common::at_root();
    let out = poekin(&["check", CLASSIC, "--tol", "NaN"], None);
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("--tol"));
    let out = poekin(&["check", "tests/fixtures/no_such_spec.toml"], None);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).starts_with("error: tests/fixtures/no_such_spec.toml: cannot read file")
    );
    let out = poekin(&["check"], None);
    assert_eq!(out.status.code(), Some(2), "usage error");
}

#[test]
fn fk_and_jacobian_with_q_print_one_exact_object() {
    crate::common::at_root();
    let classic = robot(CLASSIC);
    let wang = robot(WANG);
    let q7 = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5, 0.25];
    let cases: [(&str, &Robot, &[f64], Option<&str>); 3] = [
        (CLASSIC, &classic, &Q6, None),
        (WANG, &wang, &q7, None),
        (WANG, &wang, &q7, Some("jaw2")),
    ];
    for (spec, robot, q, frame) in cases {
        let f = robot.frame(frame).unwrap();
        for (engine, name) in [(Engine::Poe, "runtime"), (Engine::Dh, "dh")] {
            let qv = q.to_vec();
            let q = q_arg(q);
            let mut args = vec!["fk", spec, "--engine", name, &q];
            if let Some(fr) = frame {
                args.extend(["--frame", fr]);
            }
            let out = poekin(&args, None);
            assert_no_panic(&out);
            assert_eq!(out.status.code(), Some(0), "{args:?}");
            let stdout = text(&out.stdout);
            assert_eq!(stdout.lines().count(), 1, "{stdout}");
            assert_exact(&stdout, "T", &dyn4(&robot.fk_with(engine, f, &qv).unwrap()));
            for (kind, k) in [
                (JacobianKind::Space, "space"),
                (JacobianKind::Body, "body"),
                (JacobianKind::Analytic, "analytic"),
            ] {
                let mut jargs = args.clone();
                jargs[0] = "jacobian";
                jargs.extend(["--kind", k]);
                let out = poekin(&jargs, None);
                assert_no_panic(&out);
                assert_eq!(out.status.code(), Some(0), "{jargs:?}");
                let stdout = text(&out.stdout);
                assert_eq!(stdout.lines().count(), 1);
                let j = robot.jacobian_with(engine, kind, f, &qv).unwrap();
                assert_exact(&stdout, "J", &j);
            }
        }
    }
}

#[test]
fn q_of_wrong_length_or_not_finite_is_an_error() {
    crate::common::at_root();
    for q in [
        "--q=0.1,0.2",
        "--q=0.3,-0.2,0.12,0.7,0.4,0.5,0.1",
        "--q=0.3,-0.2,NaN,0.7,0.4,0.5",
    ] {
        for cmd in ["fk", "jacobian"] {
            let out = poekin(&[cmd, CLASSIC, q], None);
            assert_no_panic(&out);
            assert_eq!(out.status.code(), Some(1), "{cmd} {q}");
            let stdout = text(&out.stdout);
            let v: Value = serde_json::from_str(&stdout).expect("one JSON object");
            assert!(v["error"].is_string(), "{stdout}");
        }
    }
    let out = poekin(&["fk", CLASSIC, "--q=0.3,x,0.12,0.7,0.4,0.5"], None);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stdout).contains("cannot read \\\"x\\\""));
}

#[test]
fn stdin_lines_are_answered_in_order_and_bad_lines_get_errors() {
    crate::common::at_root();
    let classic = robot(CLASSIC);
    let f = classic.frame(None).unwrap();
    let mut rng = Rng(7);
    let mut qs: Vec<Vec<f64>> = (0..3).map(|_| rng.q_within_limits(&classic)).collect();
    // A number serde_json's default (non-float_roundtrip) parser reads one ulp off.
    qs[1][3] = -0.19171566189954858;
    let line = |q: &[f64]| serde_json::json!({ "q": q }).to_string();
    let input = [
        line(&qs[0]),
        r#"{"q": [0.1, 0.2]}"#.to_string(),
        String::new(),
        r#"{"q": [0.3, -0.2, "0.12", 0.7, 0.4, 0.5]}"#.to_string(),
        line(&qs[1]),
        "q = [0.3, -0.2]".to_string(),
        r#"{"x": [0.3]}"#.to_string(),
        line(&qs[2]),
    ]
    .join("\n");
    for cmd in ["fk", "jacobian"] {
        let out = poekin(&[cmd, CLASSIC], Some(&input));
        assert_no_panic(&out);
        assert_eq!(
            out.status.code(),
            Some(1),
            "a bad line makes the exit code 1"
        );
        let stdout = text(&out.stdout);
        let lines: Vec<&str> = stdout.lines().collect();
        assert_eq!(
            lines.len(),
            7,
            "one line per non-blank input line: {stdout}"
        );
        for (k, bad_line) in [(1, 2), (2, 4), (4, 6), (5, 7)] {
            let v: Value = serde_json::from_str(lines[k]).expect("JSON");
            let e = v["error"]
                .as_str()
                .unwrap_or_else(|| panic!("{}", lines[k]));
            assert!(e.starts_with(&format!("line {bad_line}: ")), "{e}");
            assert_eq!(v.as_object().unwrap().len(), 1);
        }
        for (k, q) in [(0, &qs[0]), (3, &qs[1]), (6, &qs[2])] {
            if cmd == "fk" {
                assert_exact(lines[k], "T", &dyn4(&classic.fk(f, q).unwrap()));
            } else {
                let j = classic.jacobian_with(Engine::Poe, JacobianKind::Space, f, q);
                assert_exact(lines[k], "J", &j.unwrap());
            }
        }
    }
    // All lines good: exit code 0.
    let good = qs.iter().map(|q| line(q)).collect::<Vec<_>>().join("\n") + "\n";
    let out = poekin(&["fk", CLASSIC], Some(&good));
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(text(&out.stdout).lines().count(), 3);
}

#[test]
fn evaluation_errors_exit_1() {
    crate::common::at_root();
    let out = poekin(&["fk", CLASSIC, "--frame", "tool", &q_arg(&Q6)], None);
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("unknown frame \"tool\""));
    let q7 = q_arg(&[0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]);
    let out = poekin(
        &["fk", "tests/fixtures/seed_poe.toml", "--engine", "dh", &q7],
        None,
    );
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stdout).contains("has no [dh] table"));
    // The generated engine refuses a spec whose bytes are not the compiled-in ones, and a
    // robot that has no compiled-in code.
    let edited = std::env::temp_dir().join(format!("poekin-edited-{}.toml", std::process::id()));
    let classic = std::fs::read_to_string(format!(
        "{}/{CLASSIC}",
        concat!(env!("CARGO_MANIFEST_DIR"), "/..")
    ))
    .unwrap();
    std::fs::write(&edited, classic.replace("0.0065]", "0.0066]")).unwrap();
    let out = poekin(
        &[
            "fk",
            edited.to_str().unwrap(),
            "--engine",
            "generated",
            &q_arg(&Q6),
        ],
        None,
    );
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("is not the spec the compiled-in code"),
        "{}",
        text(&out.stderr)
    );
    let out = poekin(
        &[
            "fk",
            "tests/fixtures/seed_poe.toml",
            "--engine",
            "generated",
            &q7,
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("no compiled-in code for robot \"seed_poe\""),
        "{}",
        text(&out.stderr)
    );
}

/// `--engine generated` answers like the runtime evaluator for the compiled-in specs.
#[test]
fn generated_engine_matches_runtime() {
    crate::common::at_root();
    for (spec, q) in [
        (CLASSIC, Q6.to_vec()),
        (
            "psm-spec/psm.toml",
            vec![0.3, -0.2, 0.12, 0.7, 0.4, 0.5, 0.2],
        ),
    ] {
        for cmd in [
            vec!["fk"],
            vec!["jacobian", "--kind", "space"],
            vec!["jacobian", "--kind", "body"],
            vec!["jacobian", "--kind", "analytic"],
        ] {
            let run = |engine: &str| {
                let mut args = cmd.clone();
                args.extend([spec, "--engine", engine]);
                let qa = q_arg(&q);
                args.push(&qa);
                let out = poekin(&args, None);
                assert_eq!(
                    out.status.code(),
                    Some(0),
                    "{args:?}: {}",
                    text(&out.stderr)
                );
                let v: serde_json::Value = serde_json::from_str(text(&out.stdout).trim()).unwrap();
                let key = if cmd[0] == "fk" { "T" } else { "J" };
                v[key]
                    .as_array()
                    .unwrap()
                    .iter()
                    .flat_map(|r| {
                        r.as_array()
                            .unwrap()
                            .iter()
                            .map(|x| x.as_f64().unwrap())
                            .collect::<Vec<_>>()
                    })
                    .collect::<Vec<f64>>()
            };
            let (a, b) = (run("runtime"), run("generated"));
            assert_eq!(a.len(), b.len());
            assert!(
                a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 1e-12),
                "{spec} {cmd:?}"
            );
        }
    }
}

/// `poekin check … | head -1`: a closed stdout is an error (exit 1), not a panic.
#[test]
fn closed_stdout_is_not_a_panic() {
    crate::common::at_root();
    for args in [
        vec!["check", CLASSIC, "--samples", "20"],
        vec!["fk", CLASSIC],
        vec!["gen", CLASSIC],
        vec!["bench", CLASSIC, "--configs", "8", "--passes", "1"],
        vec!["bench-ik", CLASSIC, "--targets", "4"],
    ] {
        // The read end is closed before the child starts, so its first write fails for sure.
        let (reader, writer) = std::io::pipe().expect("pipe");
        drop(reader);
        let mut child = Command::new(env!("CARGO_BIN_EXE_poekin"))
            .args(&args)
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
            .stdin(Stdio::piped())
            .stdout(writer)
            .stderr(Stdio::piped())
            .spawn()
            .expect("run poekin");
        if let Some(mut input) = child.stdin.take() {
            let line = format!("{{\"q\": {:?}}}\n", Q6);
            // Many lines, so that some write surely meets the closed pipe.
            let _ = input.write_all(line.repeat(2000).as_bytes());
        }
        let out = child.wait_with_output().expect("poekin output");
        assert_no_panic(&out);
        assert_eq!(
            out.status.code(),
            Some(1),
            "{args:?}: {}",
            text(&out.stderr)
        );
    }
}

/// `check --samples 0` would compare nothing and pass: it is refused.
#[test]
fn check_needs_samples() {
    crate::common::at_root();
    let out = poekin(&["check", CLASSIC, "--samples", "0"], None);
    assert_no_panic(&out);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("--samples must be at least 1"));
}

/// `poekin bench --json` reports every engine and the sin/cos cost (a smoke test of the
/// benchmark plumbing; timings are not asserted).
#[test]
fn bench_json_has_every_engine() {
    crate::common::at_root();
    let out = poekin(
        &[
            "bench",
            CLASSIC,
            "--configs",
            "16",
            "--passes",
            "3",
            "--json",
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(text(&out.stdout).trim()).unwrap();
    let engines: Vec<&str> = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["engine"].as_str().unwrap())
        .collect();
    for e in [
        "runtime",
        "dh",
        "generated",
        "simd_x4",
        "simd_x4_fn",
        "simd_frame",
        "simd_frame_fn",
        "memory",
        "libm",
    ] {
        assert!(engines.contains(&e), "{engines:?}");
    }
    assert_eq!(v["interleaved"], true);
    // Every row's ratio is the median of per-round ratios, within its quartiles; the floor's
    // is 1 in every round.
    for r in v["rows"].as_array().unwrap() {
        let over = r["over_libm_sin_cos"].as_f64().unwrap();
        let (q1, q3) = (
            r["ratio_spread"]["q1"].as_f64().unwrap(),
            r["ratio_spread"]["q3"].as_f64().unwrap(),
        );
        assert!(q1 <= over && over <= q3, "{r}");
        if r["engine"] == "libm" {
            assert_eq!((q1, over, q3), (1.0, 1.0, 1.0), "{r}");
        }
        let simd = r["engine"].as_str().unwrap().starts_with("simd");
        let batch = simd || r["engine"] == "memory";
        assert_eq!(
            r["per"],
            if batch { "configuration" } else { "call" },
            "{r}"
        );
        assert_eq!(r["lanes"].is_u64(), simd, "{r}");
    }
    let generated_fk = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["engine"] == "generated" && r["function"] == "fk")
        .unwrap();
    assert_eq!(
        v["generated_fk_over_sin_cos"],
        generated_fk["over_libm_sin_cos"]
    );
    assert!(v["generated_fk_over_sin_cos"].as_f64().unwrap() > 0.0);
    // The text table says that its rows are interleaved.
    let out = poekin(&["bench", CLASSIC, "--configs", "4", "--passes", "1"], None);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("rows interleaved"),
        "{}",
        text(&out.stdout)
    );
}
