//! `poekin_codegen::Config` for a crate's needs: frame selection, module names, the build-time
//! PoE-vs-DH cross-check, the generated module index and `poekin::include_robot!`.
#![deny(warnings)]

use crate::common::*;
use nalgebra::{DMatrix, SMatrix};
use poekin::{Engine, JacobianKind};
use poekin_codegen::{Config, Error, SpecOptions, SpecSource};

// The compiled-in fixtures (tests/fixtures-gen): the deep chain in full and with two frame
// selections.
use poekin_test_fixtures as fixtures;
use poekin_test_fixtures::deep_chain as deep;

fn source(rel: &str) -> SpecSource {
    SpecSource::new(rel, std::fs::read_to_string(spec_path(rel)).unwrap())
}

fn dyn_j<const N: usize>(j: &SMatrix<f64, 6, N>) -> DMatrix<f64> {
    DMatrix::from_column_slice(6, N, j.as_slice())
}

/// `(name, text)` of every `pub fn` of generated code: from `pub fn` to the closing `}` line.
fn functions(code: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("pub fn ") {
        let after = &rest[i + 7..];
        let name: String = after
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let end = after.find("\n}\n").map_or(after.len(), |e| e + 3);
        out.push((name, after[..end].to_string()));
        rest = &after[end..];
    }
    out
}

#[test]
fn selected_frames_get_the_code_of_the_full_module() {
    let spec = source("psm-spec/psm.toml");
    let config = Config::new();
    let full = config.generate_to_string(&spec).unwrap();
    let some = config
        .generate_to_string_with(&spec, &SpecOptions::new().frames(["jaw2", "tool"]))
        .unwrap();
    assert!(
        some.len() * 2 < full.len(),
        "{} vs {}",
        some.len(),
        full.len()
    );
    assert!(some.contains("pub const FRAMES: [&str; 2] = [\"tool\", \"jaw2\"];"));
    assert!(some.contains("pub const DEFAULT_FRAME: usize = 0;"));
    let robot = robot("psm-spec/psm.toml");
    let (tool, jaw2) = (
        robot.frame(Some("tool")).unwrap(),
        robot.frame(Some("jaw2")).unwrap(),
    );
    assert!(some.contains(&format!(
        "pub const SPEC_FRAMES: [usize; 2] = [{tool}, {jaw2}];"
    )));
    let full_fns = functions(&full);
    let some_fns = functions(&some);
    let mut per_frame = 0;
    for (name, text) in &some_fns {
        let dispatcher =
            ["fk", "fk_jacobian", "jacobian_space", "jacobian_body"].contains(&name.as_str());
        let frame_fn = !dispatcher
            && ["fk_", "jacobian_space_", "jacobian_body_", "fk_jacobian_"]
                .iter()
                .any(|p| name.starts_with(p));
        if frame_fn {
            assert!(name.ends_with("_tool") || name.ends_with("_jaw2"), "{name}");
            let same = full_fns.iter().find(|(n, _)| n == name).unwrap();
            assert_eq!(*text, same.1, "{name} differs from the full module's");
            per_frame += 1;
        }
    }
    assert_eq!(per_frame, 8);
}

/// Composed frames whose ancestors are not selected: `r29` alone is written out in full, and
/// with `r20` selected it is composed from `r20`, which is then written out in full. Both equal
/// the full module and the runtime evaluator.
#[test]
fn selected_deep_frames_equal_the_full_module_and_the_runtime() {
    use fixtures::{deep_chain_sparse as sparse, deep_chain_tip as tip};
    let spec = "tests/fixtures/codegen/deep_chain.toml";
    let robot = robot(spec);
    let m = robot.model();
    assert_eq!(tip::FRAMES, ["r29"]);
    assert_eq!(sparse::FRAMES, ["r20", "r29"]);
    for (module_frames, spec_frames) in [
        (&tip::FRAMES[..], &tip::SPEC_FRAMES[..]),
        (&sparse::FRAMES[..], &sparse::SPEC_FRAMES[..]),
    ] {
        for (name, &f) in module_frames.iter().zip(spec_frames) {
            assert_eq!(m.frames[f].name, *name);
        }
    }
    let code =
        std::fs::read_to_string(std::path::Path::new(fixtures::DIR).join("deep_chain_sparse.rs"))
            .unwrap();
    let r29_fk = &functions(&code)
        .into_iter()
        .find(|(n, _)| n == "fk_r29")
        .unwrap()
        .1;
    assert!(
        r29_fk.contains("compose(") && r29_fk.contains("fk_r20(q)"),
        "r29 is composed from r20: {r29_fk}"
    );
    let tip_code =
        std::fs::read_to_string(std::path::Path::new(fixtures::DIR).join("deep_chain_tip.rs"))
            .unwrap();
    assert!(!tip_code.contains("compose("), "r29 alone is straight-line");
    let r29 = robot.frame(Some("r29")).unwrap();
    let r20 = robot.frame(Some("r20")).unwrap();
    let mut rng = Rng(11);
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        let qv = rng.q_within_limits(&robot);
        let q: [f64; deep::N] = qv.clone().try_into().unwrap();
        for (f, mine) in [
            (r29, tip::fk_jacobian(0, &q).unwrap()),
            (r20, sparse::fk_jacobian(0, &q).unwrap()),
            (r29, sparse::fk_jacobian(1, &q).unwrap()),
        ] {
            let t = robot.fk(f, &qv).unwrap();
            let js = robot
                .jacobian_with(Engine::Poe, JacobianKind::Space, f, &qv)
                .unwrap();
            let (ft, fj) = deep::fk_jacobian(f, &q).unwrap();
            let d = [
                (mine.0 - t).abs().max(),
                max_diff(&dyn_j(&mine.1), &js),
                (mine.0 - ft).abs().max(),
                (mine.1 - fj).abs().max(),
            ];
            let w = d.iter().copied().fold(0.0, f64::max);
            assert!(w <= 1e-12, "frame {} q {qv:?}: {d:?}", m.frames[f].name);
            worst = worst.max(w);
        }
        let jb = robot
            .jacobian_with(Engine::Poe, JacobianKind::Body, r29, &qv)
            .unwrap();
        assert!(max_diff(&dyn_j(&tip::jacobian_body(0, &q).unwrap()), &jb) <= 1e-12);
        assert!(max_diff(&dyn_j(&sparse::jacobian_body(1, &q).unwrap()), &jb) <= 1e-12);
    }
    eprintln!("selected deep frames vs runtime and full module: max {worst:.2e}");
}

#[test]
fn bad_frame_selections_are_errors() {
    let spec = source("psm-spec/psm.toml");
    let config = Config::new();
    let err = |frames: &[&str]| {
        config
            .generate_to_string_with(&spec, &SpecOptions::new().frames(frames.iter().copied()))
            .unwrap_err()
    };
    let e = err(&["tool", "tool_tip"]);
    assert!(
        matches!(&e, Error::UnknownFrame { file, frame, .. }
            if file == "psm-spec/psm.toml" && frame == "tool_tip"),
        "{e}"
    );
    insta::assert_snapshot!("unknown_frame", e.to_string());
    let e = err(&["jaw1"]).to_string();
    assert!(e.contains("default frame \"tool\" is not selected"), "{e}");
    let e = err(&["tool", "tool"]).to_string();
    assert!(e.contains("\"tool\" is listed twice"), "{e}");
    let e = err(&[]).to_string();
    assert!(e.contains("no frames selected"), "{e}");
}

/// A spec with `[dynamics]` keeps every body's frame in a frame selection, unless only its
/// kinematics are generated; then the module is the kinematic module of those frames.
#[test]
fn kinematics_only_frees_the_frame_selection_from_the_bodies() {
    let spec = source("robots/dvrk/psm-si.toml");
    let config = Config::new();
    let tip = SpecOptions::new().frames(["tool_tip"]);
    let e = config
        .generate_to_string_with(&spec, &tip)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("dynamics.bodies[0] hangs on frame \"insertion\", which is not selected"),
        "{e}"
    );
    let code = config
        .generate_to_string_with(&spec, &tip.kinematics_only())
        .unwrap();
    let names: Vec<String> = functions(&code).into_iter().map(|(n, _)| n).collect();
    assert!(names.iter().any(|n| n == "fk_tool_tip"), "{names:?}");
    assert!(
        names
            .iter()
            .all(|n| n.ends_with("tool_tip") || !n.contains("insertion")),
        "{names:?}"
    );
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("poekin-cfg-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Two specs of one robot live in one crate under two module names; the index declares both.
#[test]
fn module_names_let_two_specs_of_one_robot_share_a_crate() {
    let dir = temp_dir("modules");
    let spec = spec_path("psm-spec/psm.toml");
    let written = Config::new()
        .spec(&spec)
        .module("psm_full")
        .spec(&spec)
        .frames(["tool"])
        .module("psm_tool")
        .out_dir(&dir)
        .rerun_if_changed(false)
        .compile()
        .unwrap();
    assert_eq!(written, [dir.join("psm_full.rs"), dir.join("psm_tool.rs")]);
    let full = std::fs::read_to_string(dir.join("psm_full.rs")).unwrap();
    assert_eq!(
        full,
        poekin_codegen::generate_to_string(&SpecSource::read(&spec).unwrap()).unwrap()
    );
    let index = std::fs::read_to_string(dir.join("poekin_robots.rs")).unwrap();
    assert!(
        index.contains("pub mod psm_full {\n    include!(\"psm_full.rs\");\n}"),
        "{index}"
    );
    assert!(
        index.contains("pub mod psm_tool {\n    include!(\"psm_tool.rs\");\n}"),
        "{index}"
    );
    assert!(index.contains("(1 selected frame(s))"), "{index}");
    // An unchanged module is not rewritten (its mtime stays), so Cargo does not rebuild.
    let before = std::fs::metadata(dir.join("psm_full.rs"))
        .unwrap()
        .modified()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    Config::new()
        .spec(&spec)
        .module("psm_full")
        .out_dir(&dir)
        .rerun_if_changed(false)
        .compile()
        .unwrap();
    let after = std::fs::metadata(dir.join("psm_full.rs"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after);

    let clash = Config::new()
        .spec(&spec)
        .module("arm")
        .spec(spec_path("psm-spec/psm-classic.toml"))
        .module("arm")
        .out_dir(&dir)
        .rerun_if_changed(false)
        .compile()
        .unwrap_err();
    assert!(
        matches!(&clash, Error::DuplicateModule { module, .. } if module == "arm"),
        "{clash}"
    );
    let same_robot = Config::new()
        .spec(&spec)
        .spec(&spec)
        .out_dir(&dir)
        .rerun_if_changed(false)
        .compile()
        .unwrap_err();
    assert!(matches!(&same_robot, Error::DuplicateRobot { robot, .. } if robot == "psm"));
    for (bad, why) in [
        ("fn", "keyword"),
        ("Psm", "lower case"),
        ("poekin_robots", "index"),
        ("psm-tool", "invalid name"),
    ] {
        let e = Config::new()
            .spec(&spec)
            .module(bad)
            .out_dir(&dir)
            .rerun_if_changed(false)
            .compile()
            .unwrap_err();
        assert!(
            matches!(&e, Error::BadModule { module, .. } if module == bad)
                && e.to_string().contains(why),
            "{bad}: {e}"
        );
    }
    let e = Config::new()
        .frames(["tool"])
        .spec(&spec)
        .compile()
        .unwrap_err();
    assert!(matches!(e, Error::NoSpec { setting: "frames" }), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A planar two-link arm whose declared elbow screw sits 10 mm from where its DH row puts the
/// elbow: valid (the drives match), but the two models are different robots.
const INCONSISTENT: &str = r#"
format_version = 1
robot = "arm"
default_frame = "tip"

[[joints]]
name = "shoulder"
kind = "revolute"
lower = -1.5
upper = 1.5

[[joints]]
name = "elbow"
kind = "revolute"
lower = -1.5
upper = 1.5

[[screws]]
name = "l1"
kind = "revolute"
omega = [0, 0, 1]
v = [0, 0, 0]
drive = { shoulder = 1 }

[[screws]]
name = "l2"
kind = "revolute"
omega = [0, 0, 1]
v = [0, -0.31, 0]
drive = { elbow = 1 }

[[frames]]
name = "tip"
screws = ["l1", "l2"]
home = [[1, 0, 0, 0.55], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]

[dh]
convention = "modified"

[[dh.rows]]
name = "l1"
parent = "base"
kind = "revolute"
drive = { shoulder = 1 }

[[dh.rows]]
name = "l2"
parent = "l1"
kind = "revolute"
a = 0.3
drive = { elbow = 1 }

[[dh.rows]]
name = "tip"
parent = "l2"
kind = "fixed"
a = 0.25
"#;

#[test]
fn inconsistent_spec_fails_the_cross_check() {
    let spec = SpecSource::new("robots/arm.toml", INCONSISTENT);
    let e = Config::new().generate_to_string(&spec).unwrap_err();
    let Error::ModelsDisagree {
        file,
        frame,
        position,
        rotation,
        ..
    } = &e
    else {
        panic!("{e}")
    };
    assert_eq!((file.as_str(), frame.as_str()), ("robots/arm.toml", "tip"));
    // The elbow axis is 10 mm off: at elbow angle x the tip moves by 2 * 0.01 * sin(x / 2)
    // (at most 13.6 mm within +-1.5 rad); rotations agree.
    let bound = 2.0 * 0.01 * (0.75f64).sin();
    assert!(
        *position > 0.5 * bound && *position <= bound + 1e-12,
        "{position}"
    );
    assert!(*rotation < 1e-12, "{rotation}");
    // The rotation error is rounding (about 1e-16, platform-dependent): not in the snapshot.
    let msg = e.to_string();
    let shown = format!("{rotation:.3e} rad (");
    assert!(msg.contains(&shown), "{msg}");
    insta::assert_snapshot!("models_disagree", msg.replace(&shown, "<rounding> rad ("));
    // The same spec made consistent passes; the check can be turned off or loosened.
    let fixed = SpecSource::new("robots/arm.toml", INCONSISTENT.replace("-0.31", "-0.3"));
    assert!(Config::new().generate_to_string(&fixed).is_ok());
    assert!(
        Config::new()
            .cross_check(false)
            .generate_to_string(&spec)
            .is_ok()
    );
    assert!(
        Config::new()
            .cross_check_tolerance(0.02)
            .generate_to_string(&spec)
            .is_ok()
    );
}

/// Every shipped spec passes the check (so it can stay on by default).
#[test]
fn shipped_specs_pass_the_cross_check() {
    let mut specs = vec![
        "psm-spec/psm.toml".to_string(),
        "psm-spec/psm-classic.toml".into(),
    ];
    for e in std::fs::read_dir(spec_path("robots/dvrk")).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".toml") {
            specs.push(format!("robots/dvrk/{name}"));
        }
    }
    for rel in specs {
        let spec = source(&rel);
        let m = poekin_model::Model::from_source(&spec.text, &rel).unwrap();
        let all: Vec<usize> = (0..m.frames.len()).collect();
        let worst = poekin_model::check::compare(&m, &all)
            .into_iter()
            .map(|d| d.position.max(d.rotation))
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{rel}: {worst:e}");
    }
}

#[test]
fn include_robot_macro_includes_the_generated_module() {
    // The macro, from the crate that uses it (the fixtures crate): the same file as the
    // index's module.
    use fixtures::{deep_chain, deep_chain_by_macro};
    assert_eq!(deep_chain_by_macro::FRAMES, deep_chain::FRAMES);
    let q = [0.1; deep_chain::N];
    for f in 0..deep_chain::FRAMES.len() {
        assert_eq!(deep_chain_by_macro::fk(f, &q), deep_chain::fk(f, &q));
    }
}
