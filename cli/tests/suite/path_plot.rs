//! `poekin path`: its figures (SVG and PNG, path and joints) and its input checks, run as a
//! user would.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::spec_path;
use serde_json::Value;

fn poekin(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_poekin"))
        .args(args)
        .output()
        .expect("run poekin")
}

fn spec(name: &str) -> String {
    spec_path(name).display().to_string()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A fresh directory per test (tests run in parallel).
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("poekin-path-plot-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Pose of the classic PSM's tool tip at q, as 16 comma-separated numbers (from `poekin fk`).
fn pose(q: &str) -> Vec<f64> {
    let out = poekin(&["fk", &spec("psm-spec/psm-classic.toml"), "--q", q]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    v["T"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .collect()
}

fn csv_line(t: &[f64]) -> String {
    t.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Checks that `text` is well-formed XML as far as tags go: every element opened is closed in
/// order, one root `<svg>`, nothing after it.
fn assert_well_formed_svg(text: &str) {
    let body = text.trim();
    let body = body
        .strip_prefix("<?xml")
        .map_or(body, |r| &r[r.find("?>").unwrap() + 2..])
        .trim_start();
    assert!(body.starts_with("<svg"), "{}", &body[..body.len().min(200)]);
    let mut stack: Vec<&str> = Vec::new();
    let mut rest = body;
    let mut roots = 0;
    while let Some(open) = rest.find('<') {
        let close = rest[open..].find('>').expect("unclosed tag") + open;
        let tag = &rest[open + 1..close];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop(), Some(name.trim()), "mismatched </{name}>");
        } else if !tag.ends_with('/') && !tag.starts_with('!') && !tag.starts_with('?') {
            let name = tag.split_whitespace().next().unwrap();
            if stack.is_empty() {
                roots += 1;
            }
            stack.push(name);
        } else if stack.is_empty() {
            roots += 1;
        }
        rest = &rest[close + 1..];
    }
    assert!(stack.is_empty(), "unclosed elements {stack:?}");
    assert_eq!(roots, 1, "one root element");
    assert!(rest.trim().is_empty(), "text after </svg>");
}

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 33, "PNG too short: {} bytes", bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

/// Polylines stroked in the not-converged red: each cross is two of them.
fn red_strokes(svg: &str) -> usize {
    svg.matches("stroke=\"#D60000\"").count()
}

#[test]
fn figures_of_an_arc_in_svg_and_png() {
    crate::common::at_root();
    let dir = scratch("arc");
    for (name, joints) in [
        (
            "psm-spec/psm-classic.toml",
            &[
                "yaw",
                "pitch",
                "insertion",
                "roll",
                "wrist_pitch",
                "wrist_yaw",
            ][..],
        ),
        (
            "psm-spec/psm.toml",
            &[
                "yaw",
                "pitch",
                "insertion",
                "roll",
                "wrist_pitch",
                "wrist_yaw",
                "jaw",
            ][..],
        ),
    ] {
        let f = |n: &str| dir.join(n);
        let out = poekin(&[
            "path",
            &spec(name),
            "--points",
            "12",
            "--csv",
            s(&f("a.csv")),
            "--svg",
            s(&f("a.svg")),
            "--png",
            s(&f("a.png")),
            "--joints-svg",
            s(&f("j.svg")),
            "--joints-png",
            s(&f("j.png")),
        ]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let svg = std::fs::read_to_string(f("a.svg")).unwrap();
        assert_well_formed_svg(&svg);
        for label in [
            "IK method closed form",
            "12 points, 0 of 12 not converged",
            "arc, radius 30 mm, sweep 180.0°",
            "x–y projection (top)",
            "x–z projection (front)",
            "y–z projection (side)",
            "path detail",
            "x (mm)",
            "y (mm)",
            "z (mm)",
            "base origin",
            "RCM",
            "remote centre of motion (RCM)",
            "arm @ point 0",
            "arm @ point 4",
            "arm @ point 8",
            "arm @ point 11",
            "target path",
            "not converged: 0 of 12 not converged",
        ] {
            assert!(svg.contains(label), "{name}: path figure lacks {label:?}");
        }
        // Only the legend's sample cross is red when every point converged.
        assert_eq!(red_strokes(&svg), 2, "{name}");
        let joints_svg = std::fs::read_to_string(f("j.svg")).unwrap();
        assert_well_formed_svg(&joints_svg);
        for j in joints {
            assert!(
                joints_svg.contains(&format!("{j} (")),
                "{name}: no panel for {j}"
            );
        }
        for label in [
            "IK method closed form",
            "0 of 12 not converged",
            "insertion (mm)",
            "position error (mm, log scale)",
            "orientation error (rad, log scale)",
            "path point",
        ] {
            assert!(
                joints_svg.contains(label),
                "{name}: joints figure lacks {label:?}"
            );
        }
        let png = std::fs::read(f("a.png")).unwrap();
        assert_eq!(png_size(&png), (1400, 1250));
        assert!(
            (20_000..2_000_000).contains(&png.len()),
            "{} bytes",
            png.len()
        );
        let png = std::fs::read(f("j.png")).unwrap();
        let (w, h) = png_size(&png);
        // Two or three rows of panels: 6 or 7 joints plus two error panels, three a row.
        assert_eq!((w, h), (1400, 110 + 300 * 3));
        assert!(
            (20_000..2_000_000).contains(&png.len()),
            "{} bytes",
            png.len()
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Two of five poses lie 10 m away, out of any reach: both figures count them, mark them, and
/// the CSV and the exit code agree.
#[test]
fn unconverged_points_are_marked_and_counted() {
    crate::common::at_root();
    let dir = scratch("fail");
    let near = pose("0.3,-0.2,0.12,0.7,0.4,0.5");
    let mut far = near.clone();
    far[3] += 10.0;
    let lines = [
        &near,
        &far,
        &pose("0.31,-0.2,0.12,0.7,0.4,0.5"),
        &far,
        &near,
    ];
    let poses = dir.join("poses.csv");
    let text: String = lines.iter().map(|t| csv_line(t) + "\n").collect();
    std::fs::write(&poses, text).unwrap();
    for (method, title) in [
        ("closed-form", "IK method closed form"),
        ("dls", "IK method DLS (Levenberg–Marquardt)"),
    ] {
        let (svg, jsvg, csv) = (dir.join("a.svg"), dir.join("j.svg"), dir.join("a.csv"));
        let out = poekin(&[
            "path",
            &spec("psm-spec/psm-classic.toml"),
            "--method",
            method,
            "--poses",
            s(&poses),
            "--csv",
            s(&csv),
            "--svg",
            s(&svg),
            "--joints-svg",
            s(&jsvg),
        ]);
        assert_eq!(out.status.code(), Some(1), "{method}: {}", stderr(&out));
        let rows = std::fs::read_to_string(&csv).unwrap();
        let failed: Vec<usize> = rows
            .lines()
            .skip(1)
            .enumerate()
            .filter(|(_, r)| r.contains(",false,"))
            .map(|(k, _)| k)
            .collect();
        assert_eq!(failed, [1, 3], "{method}: {rows}");
        let svg = std::fs::read_to_string(&svg).unwrap();
        assert!(svg.contains(title), "{method}");
        assert!(svg.contains("5 points, 2 of 5 not converged"), "{method}");
        assert!(
            svg.contains(&format!("poses from {}", s(&poses))),
            "{method}"
        );
        // Two crosses of two strokes in each of the four views, plus the legend's sample.
        assert_eq!(red_strokes(&svg), 2 * 2 * 4 + 2, "{method}");
        let jsvg = std::fs::read_to_string(&jsvg).unwrap();
        assert!(jsvg.contains("2 of 5 not converged"), "{method}");
        // Two crosses in each of the 6 joint panels and the 2 error panels.
        assert_eq!(red_strokes(&jsvg), 2 * 2 * 8, "{method}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_robot_without_rcm_says_so_in_the_legend() {
    crate::common::at_root();
    let dir = scratch("ur5");
    let svg = dir.join("u.svg");
    let out = poekin(&[
        "path",
        &spec("robots/ur5/ur5.toml"),
        "--points",
        "3",
        "--radius",
        "0.01",
        "--csv",
        s(&dir.join("u.csv")),
        "--svg",
        s(&svg),
    ]);
    let svg = std::fs::read_to_string(&svg).unwrap_or_else(|e| panic!("{e}: {}", stderr(&out)));
    assert!(svg.contains("ur5, frame flange: IK method DLS"));
    assert!(svg.contains("no RCM drawn"));
    assert!(!svg.contains("remote centre of motion (RCM)"));
    std::fs::remove_dir_all(&dir).ok();
}

/// A negative radius puts the centre on the other side: every target is the point reflection
/// through the start of the positive-radius arc's target.
#[test]
fn negative_radius_mirrors_the_arc_through_its_start() {
    crate::common::at_root();
    let dir = scratch("radius");
    let targets = |r: &str| -> Vec<[f64; 3]> {
        let csv = dir.join(format!("r{r}.csv"));
        let out = poekin(&[
            "path",
            &spec("psm-spec/psm-classic.toml"),
            "--points",
            "7",
            "--radius",
            r,
            "--csv",
            s(&csv),
        ]);
        assert!(out.status.success(), "--radius {r}: {}", stderr(&out));
        std::fs::read_to_string(&csv)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| {
                let v: Vec<f64> = l
                    .split(',')
                    .skip(1)
                    .take(3)
                    .map(|x| x.parse().unwrap())
                    .collect();
                [v[0], v[1], v[2]]
            })
            .collect()
    };
    let (pos, neg) = (targets("0.02"), targets("-0.02"));
    assert_eq!(pos.len(), 7);
    let p0 = pos[0];
    for (a, b) in pos.iter().zip(&neg) {
        for i in 0..3 {
            assert!(
                ((a[i] - p0[i]) + (b[i] - p0[i])).abs() < 1e-12,
                "{a:?} {b:?}"
            );
        }
    }
    // The far ends of the two half turns are two diameters (8 cm) apart.
    let d = (0..3)
        .map(|i| (pos[6][i] - neg[6][i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!((d - 0.08).abs() < 1e-12, "{d}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_numbers_and_output_paths_are_clear_errors() {
    crate::common::at_root();
    let classic = spec("psm-spec/psm-classic.toml");
    let dir = scratch("bad");
    let cases: Vec<(Vec<String>, i32, String)> = vec![
        (
            vec!["--points".into(), "18446744073709551615".into()],
            2,
            "1..=1000000".into(),
        ),
        (
            vec!["--points".into(), "1000001".into()],
            2,
            "1..=1000000".into(),
        ),
        (vec!["--points".into(), "0".into()], 2, "1..=1000000".into()),
        (
            vec!["--radius".into(), "nan".into()],
            1,
            "--radius must be a finite number, got NaN".into(),
        ),
        (
            vec!["--sweep".into(), "inf".into()],
            1,
            "--sweep must be a finite number, got inf".into(),
        ),
        (
            vec!["--normal".into(), "0,0,nan".into()],
            1,
            "--normal: NaN is not a finite number".into(),
        ),
        (
            vec!["--svg".into(), "/nonexistent-dir/a.svg".into()],
            1,
            "cannot write /nonexistent-dir/a.svg: No such file or directory".into(),
        ),
        (
            vec!["--png".into(), s(&dir).into()],
            1,
            format!("cannot write {}: Is a directory", s(&dir)),
        ),
        (
            vec!["--joints-png".into(), "/nonexistent-dir/j.png".into()],
            1,
            "cannot write /nonexistent-dir/j.png".into(),
        ),
    ];
    for (extra, code, want) in cases {
        let mut args = vec![
            "path".to_string(),
            classic.clone(),
            "--csv".into(),
            s(&dir.join("x.csv")).into(),
        ];
        args.extend(extra.iter().cloned());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = poekin(&args);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(code), "{extra:?}: {err}");
        assert!(err.contains(&want), "{extra:?}: {err}");
        assert!(!err.contains("panicked"), "{extra:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_pose_files_name_file_and_line() {
    crate::common::at_root();
    let classic = spec("psm-spec/psm-classic.toml");
    let dir = scratch("poses");
    let good = csv_line(&pose("0.3,-0.2,0.12,0.7,0.4,0.5"));
    let mut not_rotation = pose("0.3,-0.2,0.12,0.7,0.4,0.5");
    not_rotation[0] *= 2.0;
    let cases: Vec<(&str, Vec<u8>, String)> = vec![
        (
            "truncated",
            format!("{good}\n1,2,3").into_bytes(),
            ":2: expected 16 numbers (a 4x4 pose, row-major), got 3".into(),
        ),
        (
            "nan",
            format!("{good}\n{}\n", good.replacen("0.", "NaN", 1)).into_bytes(),
            ":2:".into(),
        ),
        (
            "inf",
            format!("{}\n", good.replacen(",", ",inf,", 1)).into_bytes(),
            ":1:".into(),
        ),
        (
            "word",
            format!("{good}\n{good},x\n").into_bytes(),
            ":2:".into(),
        ),
        (
            "binary",
            [good.as_bytes(), b"\n\xff\xfe\x00\n"].concat(),
            ":2:1: not UTF-8 text".into(),
        ),
        ("empty", Vec::new(), ": no pose found".into()),
        (
            "rotation",
            format!("{}\n", csv_line(&not_rotation)).into_bytes(),
            ":1: ".into(),
        ),
    ];
    for (name, bytes, want) in cases {
        let file = dir.join(format!("{name}.csv"));
        std::fs::write(&file, bytes).unwrap();
        let out = poekin(&["path", &classic, "--poses", s(&file)]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        let want = format!("{}{want}", s(&file));
        assert!(err.contains(&want), "{name}: want {want:?} in {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    // A directory and a missing file.
    for (path, want) in [
        (s(&dir).to_string(), "is a directory".to_string()),
        (
            s(&dir.join("missing.csv")).to_string(),
            "No such file or directory".to_string(),
        ),
    ] {
        let out = poekin(&["path", &classic, "--poses", &path]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains(&format!("cannot read {path}")) && err.contains(&want),
            "{err}"
        );
    }
    // A byte order mark, a header, CRLF line ends and comments are fine.
    let file = dir.join("crlf.csv");
    std::fs::write(
        &file,
        format!("\u{feff}T00,T01,T02\r\n# comment\r\n{good}\r\n\r\n{good}\r\n"),
    )
    .unwrap();
    let out = poekin(&["path", &classic, "--poses", s(&file)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 3);
    std::fs::remove_dir_all(&dir).ok();
}
