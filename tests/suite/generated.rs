//! The generated code: fresh, deterministic, straight-line, and numerically equal to the
//! runtime evaluator and to the reference vectors. The committed `generated/*.rs` files are
//! compiled here with warnings denied.
#![deny(warnings)]

use crate::common::*;
use nalgebra::{DMatrix, Matrix4, SMatrix};
use poekin::{JacobianKind, Robot};
use poekin_codegen::{Config, SpecOptions, SpecSource, generate_to_string};

// rustfmt must not touch the golden files: they are prettyplease output, byte for byte.
#[rustfmt::skip]
#[path = "../../generated/psm.rs"]
mod golden_psm;
#[rustfmt::skip]
#[path = "../../generated/psm_classic.rs"]
mod golden_psm_classic;

/// The dVRK arms compiled into poekin (build.rs): spec, module, the one frame selected.
const DVRK: [(&str, &str, &str); 7] = [
    ("robots/dvrk/ecm.toml", "ecm", "roll"),
    ("robots/dvrk/ecm-si.toml", "ecm_si", "roll"),
    ("robots/dvrk/mtml.toml", "mtml", "wrist_roll"),
    ("robots/dvrk/mtmr.toml", "mtmr", "wrist_roll"),
    ("robots/dvrk/psm-si.toml", "psm_si", "tool_tip"),
    (
        "robots/dvrk/psm-si-physical.toml",
        "psm_si_physical",
        "insertion2",
    ),
    (
        "robots/dvrk/ecm-si-physical.toml",
        "ecm_si_physical",
        "insertion",
    ),
];

// The committed dVRK modules, compiled with warnings denied.
#[rustfmt::skip]
#[path = "../../generated/ecm.rs"]
mod golden_ecm;
#[rustfmt::skip]
#[path = "../../generated/ecm_si.rs"]
mod golden_ecm_si;
#[rustfmt::skip]
#[path = "../../generated/mtml.rs"]
mod golden_mtml;
#[rustfmt::skip]
#[path = "../../generated/mtmr.rs"]
mod golden_mtmr;
#[rustfmt::skip]
#[path = "../../generated/psm_si.rs"]
mod golden_psm_si;
#[rustfmt::skip]
#[path = "../../generated/psm_si_physical.rs"]
mod golden_psm_si_physical;
#[rustfmt::skip]
#[path = "../../generated/ecm_si_physical.rs"]
mod golden_ecm_si_physical;

// The fixture specs' generated code (tests/fixtures-gen).
use poekin_test_fixtures as fixtures;

const TOL: f64 = 1e-12;

fn dyn_j<const N: usize>(j: &SMatrix<f64, 6, N>) -> DMatrix<f64> {
    DMatrix::from_column_slice(6, N, j.as_slice())
}

/// Generated functions of module `$m` against the runtime evaluator on `$samples` seeded
/// configurations within limits, every frame.
macro_rules! agree {
    ($m:path, $spec:expr, $samples:expr) => {{
        use $m as g;
        let all: Vec<usize> = (0..g::FRAMES.len()).collect();
        assert_eq!(g::FRAMES.len(), robot($spec).model().frames.len());
        agree!($m, $spec, $samples, &all)
    }};
    // `$spec_frames[i]`: the index in the spec's frames of the module's frame `i`.
    ($m:path, $spec:expr, $samples:expr, $spec_frames:expr) => {{
        use $m as g;
        let spec_frames: &[usize] = $spec_frames;
        let robot = robot($spec);
        assert_eq!(g::N, robot.dof());
        assert_eq!(g::FRAMES.len(), spec_frames.len());
        assert_eq!(g::ROBOT, robot.model().robot);
        assert_eq!(spec_frames[g::DEFAULT_FRAME], robot.model().default_frame);
        assert_eq!(
            g::SPEC_SHA256,
            SpecSource::read(spec_path($spec)).unwrap().sha256()
        );
        for (j, joint) in robot.model().joints.iter().enumerate() {
            assert_eq!(
                (g::JOINT_NAMES[j], g::LOWER[j], g::UPPER[j]),
                (joint.name.as_str(), joint.lower, joint.upper)
            );
        }
        let mut rng = Rng(0x5eed);
        let mut worst = 0.0f64;
        for _ in 0..$samples {
            let qv = rng.q_within_limits(&robot);
            let q: [f64; g::N] = qv.clone().try_into().unwrap();
            for (f, name) in g::FRAMES.iter().enumerate() {
                let sf = spec_frames[f];
                assert_eq!(robot.model().frames[sf].name, *name);
                let t = robot.fk(sf, &qv).unwrap();
                let js = robot
                    .jacobian_with(poekin::Engine::Poe, JacobianKind::Space, sf, &qv)
                    .unwrap();
                let jb = robot
                    .jacobian_with(poekin::Engine::Poe, JacobianKind::Body, sf, &qv)
                    .unwrap();
                let (gt, gj) = g::fk_jacobian(f, &q).unwrap();
                let d = [
                    (g::fk(f, &q).unwrap() - t).abs().max(),
                    (gt - t).abs().max(),
                    max_diff(&dyn_j(&gj), &js),
                    max_diff(&dyn_j(&g::jacobian_space(f, &q).unwrap()), &js),
                    max_diff(&dyn_j(&g::jacobian_body(f, &q).unwrap()), &jb),
                ];
                let m = d.iter().cloned().fold(0.0, f64::max);
                assert!(m <= TOL, "{} frame {name} q {qv:?}: {d:?}", $spec);
                worst = worst.max(m);
            }
        }
        eprintln!(
            "{}: generated vs runtime, {} configurations x {} frames: max {worst:.2e}",
            $spec,
            $samples,
            g::FRAMES.len()
        );
    }};
}

#[test]
fn golden_psm_equals_runtime() {
    agree!(golden_psm, "psm-spec/psm.toml", 10_000);
}

#[test]
fn golden_psm_classic_equals_runtime() {
    agree!(golden_psm_classic, "psm-spec/psm-classic.toml", 10_000);
}

/// Every committed dVRK module, and the same code as compiled into poekin, against the runtime
/// evaluator; the registry answers for the selected frame only.
#[test]
fn golden_dvrk_equal_runtime() {
    agree!(golden_ecm, DVRK[0].0, 10_000, &golden_ecm::SPEC_FRAMES);
    agree!(
        golden_ecm_si,
        DVRK[1].0,
        10_000,
        &golden_ecm_si::SPEC_FRAMES
    );
    agree!(golden_mtml, DVRK[2].0, 10_000, &golden_mtml::SPEC_FRAMES);
    agree!(golden_mtmr, DVRK[3].0, 10_000, &golden_mtmr::SPEC_FRAMES);
    agree!(
        golden_psm_si,
        DVRK[4].0,
        10_000,
        &golden_psm_si::SPEC_FRAMES
    );
    agree!(
        golden_psm_si_physical,
        DVRK[5].0,
        10_000,
        &golden_psm_si_physical::SPEC_FRAMES
    );
    agree!(
        golden_ecm_si_physical,
        DVRK[6].0,
        10_000,
        &golden_ecm_si_physical::SPEC_FRAMES
    );
    for (spec, module, frame) in DVRK {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let c = poekin::generated::by_robot(&robot.model().robot).unwrap();
        assert_eq!(c.frames, [frame], "{module}");
        assert_eq!(c.spec_frames, [f], "{module}");
        assert!(c.has_frame(f));
        let mut rng = Rng(0xd1);
        for _ in 0..1000 {
            let q = rng.q_within_limits(&robot);
            let (t, j) = c.fk_jacobian(f, &q).unwrap();
            assert!(
                (t - robot.fk(f, &q).unwrap()).abs().max() <= TOL,
                "{module}"
            );
            let js = robot
                .jacobian_with(poekin::Engine::Poe, JacobianKind::Space, f, &q)
                .unwrap();
            assert!(max_diff(&DMatrix::from_column_slice(6, j.ncols(), j.as_slice()), &js) <= TOL);
        }
        // Another frame of the spec is not compiled in, and says so instead of answering
        // for the wrong frame.
        if let Some(other) = (0..robot.model().frames.len()).find(|&o| o != f) {
            assert!(!c.has_frame(other) && c.fk(other, &vec![0.0; robot.dof()]).is_none());
        }
    }
}

#[test]
fn fixtures_equal_runtime() {
    agree!(
        fixtures::planar2,
        "tests/fixtures/codegen/planar2.toml",
        10_000
    );
    agree!(
        fixtures::gantry,
        "tests/fixtures/codegen/prismatic.toml",
        10_000
    );
    agree!(
        fixtures::parallelogram,
        "tests/fixtures/codegen/planar_group.toml",
        10_000
    );
    agree!(
        fixtures::gripper_tree,
        "tests/fixtures/codegen/tree.toml",
        10_000
    );
    agree!(
        fixtures::rrp_dh,
        "tests/fixtures/codegen/dh_only.toml",
        10_000
    );
    agree!(fixtures::seed_poe, "tests/fixtures/seed_poe.toml", 10_000);
    agree!(
        fixtures::psm_classic_literal,
        "tests/fixtures/psm_classic_literal.toml",
        10_000
    );
}

/// The generated code against the independent reference vectors (pose, both Jacobians).
macro_rules! reference {
    ($m:path, $frame:expr, $file:expr, $pad:expr) => {{
        use $m as g;
        let f = g::FRAMES.iter().position(|n| *n == $frame).unwrap();
        let mut worst = 0.0f64;
        for e in load_reference($file) {
            let mut qv = vec_f64(&e["q"]);
            let n = qv.len();
            qv.extend(std::iter::repeat_n(0.0, $pad));
            let q: [f64; g::N] = qv.try_into().unwrap();
            let (t, js) = g::fk_jacobian(f, &q).unwrap();
            let jb = g::jacobian_body(f, &q).unwrap();
            let t = DMatrix::from_fn(4, 4, |i, j| t[(i, j)]);
            worst = worst
                .max(max_diff(&t, &matrix(&e["T"])))
                .max(max_diff(
                    &dyn_j(&js).columns(0, n).into_owned(),
                    &matrix(&e["J_space"]),
                ))
                .max(max_diff(
                    &dyn_j(&jb).columns(0, n).into_owned(),
                    &matrix(&e["J_body"]),
                ));
        }
        eprintln!("{}: generated vs reference max {worst:.2e}", $file);
        assert!(worst <= TOL, "{}: {worst:e}", $file);
    }};
}

#[test]
fn golden_files_match_reference_vectors() {
    reference!(
        golden_psm_classic,
        "tool_tip",
        "dvrk_classic_public.json",
        0
    );
    reference!(golden_psm, "tool", "wang_tree_public.json", 1);
    reference!(fixtures::seed_poe, "tool", "seed_poe_public.json", 0);
    reference!(
        fixtures::psm_classic_literal,
        "tool_tip",
        "dvrk_classic_literal_public.json",
        0
    );
}

#[test]
fn golden_psm_every_frame_matches_reference() {
    use golden_psm as g;
    for e in load_reference("wang_tree_allframes_public.json") {
        let q: [f64; g::N] = vec_f64(&e["q"]).try_into().unwrap();
        for (name, t_ref) in e["frames"].as_object().unwrap() {
            let ours = wang_frame_in_psm_toml(name);
            let f = g::FRAMES.iter().position(|n| *n == ours).unwrap();
            let t: Matrix4<f64> = g::fk(f, &q).unwrap();
            assert!(max_diff(&dyn4(&t), &matrix(t_ref)) <= TOL, "{name}");
        }
    }
}

/// Every shipped spec has a committed, up-to-date `generated/<robot>.rs`.
#[test]
fn committed_generated_files_are_fresh() {
    let bless = std::env::var_os("POEKIN_BLESS").is_some();
    let mut specs: Vec<_> = std::fs::read_dir(spec_path("psm-spec"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    specs.sort();
    assert!(specs.len() >= 2);
    let mut stale = Vec::new();
    let mut checked: Vec<String> = Vec::new();
    let mut all: Vec<(String, Option<&str>)> = specs
        .into_iter()
        .map(|name| (format!("psm-spec/{name}"), None))
        .collect();
    all.extend(
        DVRK.iter()
            .map(|&(spec, _, frame)| (spec.to_string(), Some(frame))),
    );
    for (rel, frame) in all {
        let spec = SpecSource::new(&rel, std::fs::read_to_string(spec_path(&rel)).unwrap());
        let options = match frame {
            Some(f) => SpecOptions::new().frames([f]).kinematics_only(),
            None => SpecOptions::new(),
        };
        let code = Config::new()
            .generate_to_string_with(&spec, &options)
            .unwrap();
        if frame.is_none() {
            assert_eq!(code, generate_to_string(&spec).unwrap());
        }
        assert_eq!(
            code,
            Config::new()
                .generate_to_string_with(&spec, &options)
                .unwrap(),
            "generation is not deterministic"
        );
        let robot = Robot::from_source(&spec.text, &rel)
            .unwrap()
            .model()
            .robot
            .clone();
        let out = spec_path(&format!("generated/{robot}.rs"));
        checked.push(robot.clone());
        if std::fs::read_to_string(&out).ok().as_deref() != Some(code.as_str()) {
            if bless {
                std::fs::write(&out, &code).unwrap();
            } else {
                stale.push(format!(
                    "POEKIN_BLESS=1 cargo test --test suite generated ({rel})"
                ));
            }
        }
    }
    // What poekin compiles is what this test keeps fresh: every `#[path]` module of
    // src/generated.rs is a committed file checked above, and its registry lists each of them
    // (the settings above and the library's file list cannot drift apart).
    let lib = std::fs::read_to_string(spec_path("src/generated.rs")).unwrap();
    let compiled: Vec<&str> = lib
        .lines()
        .filter_map(|l| {
            l.strip_prefix("#[path = \"../generated/")?
                .strip_suffix(".rs\"]")
        })
        .collect();
    assert_eq!(compiled.len(), 9, "{compiled:?}");
    for m in &compiled {
        assert!(
            checked.iter().any(|c| c == m),
            "generated/{m}.rs is compiled into poekin but not checked fresh"
        );
        assert!(
            poekin::generated::by_robot(m).is_some(),
            "generated/{m}.rs is not in poekin::generated::ALL"
        );
    }
    assert!(
        stale.is_empty(),
        "generated/ is stale; regenerate and review the diff:\n  {}\n(or run the tests with POEKIN_BLESS=1)",
        stale.join("\n  ")
    );
}

fn function_bodies(code: &str) -> Vec<(String, String)> {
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

/// Straight-line code only: no loops, no heap, no panics, no arithmetic on the constants 0 and 1.
#[test]
fn generated_code_is_straight_line_and_folded() {
    let dvrk = DVRK.map(|(_, module, _)| format!("generated/{module}.rs"));
    let files = ["generated/psm.rs", "generated/psm_classic.rs"]
        .into_iter()
        .chain(dvrk.iter().map(String::as_str));
    for file in files {
        let code = std::fs::read_to_string(spec_path(file)).unwrap();
        let bodies = function_bodies(&code);
        // One frame: its 4 functions and the 4 dispatchers.
        assert!(bodies.len() >= 8, "{file}");
        for (name, body) in &bodies {
            for banned in [
                "for ", "while ", "loop ", "loop{", "Vec", "Box", "unwrap", "expect(", "panic!",
                "[0]", "unsafe",
            ] {
                assert!(!body.contains(banned), "{file}: {name} contains {banned:?}");
            }
            for c in ["zero", "one", "minus_one"] {
                for op in ["*", "+", "-"] {
                    // The imported dVRK screws have components like 4e-20 where the
                    // published numbers are rounded, so `one + c * 4e-20` is real (if
                    // sub-ulp) arithmetic, not a constant left unfolded.
                    if c == "one" && op == "+" && file.contains("_physical") {
                        continue;
                    }
                    assert!(
                        !body.contains(&format!("{c} {op} ")),
                        "{file}: {name}: `{c} {op}`"
                    );
                    assert!(
                        !body.contains(&format!(" {op} {c}\n"))
                            && !body.contains(&format!(" {op} {c},"))
                            && !body.contains(&format!(" {op} {c};"))
                            && !body.contains(&format!(" {op} {c})")),
                        "{file}: {name}: `{op} {c}`"
                    );
                }
            }
            for lit in ["0.0)", "1.0)"] {
                // Only the typed constant definitions may name 0 and 1.
                for line in body.lines().filter(|l| l.contains(lit)) {
                    assert!(
                        line.contains("convert::<f64, T>("),
                        "{file}: {name}: {line}"
                    );
                }
            }
        }
    }
}

/// One sin/cos per distinct revolute angle on the frame's path (theta and -theta are one angle).
#[test]
fn one_sin_cos_per_distinct_angle() {
    for (file, spec) in [
        ("generated/psm.rs", "psm-spec/psm.toml"),
        ("generated/psm_classic.rs", "psm-spec/psm-classic.toml"),
    ] {
        let code = std::fs::read_to_string(spec_path(file)).unwrap();
        let bodies = function_bodies(&code);
        let robot = robot(spec);
        let m = robot.model();
        for frame in &m.frames {
            let mut angles: Vec<Vec<(usize, i64)>> = Vec::new();
            for &s in &frame.path {
                let sc = &m.screws[s];
                if sc.kind != poekin_model::model::JointKind::Revolute {
                    continue;
                }
                assert_eq!(sc.offset, 0.0);
                let sign = if sc.drive[0].gain < 0.0 { -1.0 } else { 1.0 };
                let key: Vec<(usize, i64)> = sc
                    .drive
                    .iter()
                    .map(|g| (g.joint, (sign * g.gain * 1e9).round() as i64))
                    .collect();
                if !angles.contains(&key) {
                    angles.push(key);
                }
            }
            let fk = format!("fk_{}", frame.name.to_lowercase());
            let body = &bodies.iter().find(|(n, _)| *n == fk).unwrap().1;
            // One `sin_cos_array([..])` evaluates several angles (padded with a zero lane).
            let lanes: usize = body
                .split("sin_cos_array([")
                .skip(1)
                .map(|rest| {
                    let args = &rest[..rest.find("])").unwrap()];
                    args.split(',').filter(|a| !a.trim().is_empty()).count()
                        - args.matches("zero::<T>()").count()
                })
                .sum();
            let calls = lanes
                + body.matches("sin_cos_fast(").count()
                + body.matches("simd_sin_cos(").count()
                + body.matches("simd_sin(").count()
                + body.matches("simd_cos(").count();
            assert_eq!(calls, angles.len(), "{file}: {fk}");
        }
    }
}

/// The parallelogram fold is exact: the folded chain of `tool` has one screw standing for
/// L_20, L_22, L_24, about the axis through the RCM (0, 0.516, 0), and evaluates to the same
/// pose as the unfolded product on random configurations.
#[test]
fn parallelogram_fold_is_exact() {
    use poekin_model::geometry::se3;
    use poekin_model::ir::fold;
    let robot = robot("psm-spec/psm.toml");
    let m = robot.model();
    let tool = robot.frame(Some("tool")).unwrap();
    let chain = fold::chain(m, tool);
    assert_eq!(chain.len(), m.frames[tool].path.len() - 2);
    let folded: Vec<_> = chain.iter().filter(|l| l.screws.len() > 1).collect();
    assert_eq!(folded.len(), 1);
    let names: Vec<&str> = folded[0]
        .screws
        .iter()
        .map(|&s| m.screws[s].name.as_str())
        .collect();
    assert_eq!(names, ["L_20", "L_22", "L_24"]);
    let foot = folded[0].omega.cross(&folded[0].v);
    assert!(
        (foot - nalgebra::Vector3::new(0.0, 0.516, 0.0)).norm() < 1e-15,
        "{foot:?}"
    );
    // The emitter writes that chain about the RCM (codegen's unit test
    // `chains_are_written_about_the_rcm`).
    let mut rng = Rng(7);
    for _ in 0..1000 {
        let q = rng.q_within_limits(&robot);
        let mut t = Matrix4::identity();
        for l in &chain {
            let theta = l.drive.iter().map(|g| g.gain * q[g.joint]).sum::<f64>() + l.offset;
            t *= se3::exp_screw(&l.omega, &l.v, theta);
        }
        t *= m.frames[tool].home;
        assert!((t - robot.fk(tool, &q).unwrap()).abs().max() < 1e-13);
    }
}

/// The same generated code runs on f32: a coarser but consistent answer.
#[test]
fn generated_code_runs_on_f32() {
    let robot = robot("psm-spec/psm-classic.toml");
    let mut rng = Rng(3);
    for _ in 0..1000 {
        let q = rng.q_within_limits(&robot);
        let q64: [f64; 6] = q.clone().try_into().unwrap();
        let q32: [f32; 6] = q64.map(|x| x as f32);
        let (t32, j32) = golden_psm_classic::fk_jacobian_tool_tip(&q32);
        let (t64, j64) = golden_psm_classic::fk_jacobian_tool_tip(&q64);
        assert!((t32.map(f64::from) - t64).abs().max() < 1e-5);
        assert!((j32.map(f64::from) - j64).abs().max() < 1e-5);
    }
}
