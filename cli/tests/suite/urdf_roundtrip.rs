//! `poekin import urdf` and `poekin export urdf` against an independent URDF evaluator: the
//! file re-read by `urdf-rs` and its chain multiplied out with nalgebra's own rotations
//! (`from_euler_angles`, `from_axis_angle`), a transcription of the URDF joint semantics that
//! shares no code with poekin's rows, screws or evaluators.

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

use nalgebra::{Matrix4, Rotation3, Translation3, Unit, Vector3};
use poekin::import::urdf::{UrdfOptions, import_file, import_str};
use poekin::{Engine, Robot};

const FIXTURES: &str = "tests/fixtures/urdf";

/// Reference FK of every link of a URDF, relative to `base`.
struct Reference {
    robot: urdf_rs::Robot,
}

impl Reference {
    fn new(text: &str) -> Reference {
        Reference {
            robot: urdf_rs::read_from_string(text).expect("urdf-rs reads it"),
        }
    }

    fn joint(&self, name: &str) -> &urdf_rs::Joint {
        self.robot.joints.iter().find(|j| j.name == name).unwrap()
    }

    /// Value of a URDF joint given the actuated joints' values (mimics resolved).
    fn value(&self, joint: &urdf_rs::Joint, q: &HashMap<String, f64>) -> f64 {
        match &joint.mimic {
            Some(m) => {
                m.multiplier.unwrap_or(1.0) * self.value(self.joint(&m.joint), q)
                    + m.offset.unwrap_or(0.0)
            }
            None => q.get(&joint.name).copied().unwrap_or(0.0),
        }
    }

    /// Pose of `link` in the root link's frame.
    fn fk_root(&self, link: &str, q: &HashMap<String, f64>) -> Matrix4<f64> {
        let Some(j) = self.robot.joints.iter().find(|j| j.child.link == link) else {
            return Matrix4::identity();
        };
        let o = &j.origin;
        let origin = Translation3::new(o.xyz[0], o.xyz[1], o.xyz[2]).to_homogeneous()
            * Rotation3::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]).to_homogeneous();
        let axis = Unit::new_normalize(Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]));
        let x = self.value(j, q);
        let motion = match j.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                Rotation3::from_axis_angle(&axis, x).to_homogeneous()
            }
            urdf_rs::JointType::Prismatic => {
                Translation3::from(axis.into_inner() * x).to_homogeneous()
            }
            urdf_rs::JointType::Fixed => Matrix4::identity(),
            ref t => panic!("joint type {t:?} in a test"),
        };
        self.fk_root(&j.parent.link, q) * origin * motion
    }

    fn fk(&self, base: &str, link: &str, q: &HashMap<String, f64>) -> Matrix4<f64> {
        self.fk_root(base, q).try_inverse().unwrap() * self.fk_root(link, q)
    }
}

/// Seeded configurations within the limits ([-pi, pi] for continuous joints).
fn configurations(robot: &Robot, n: usize) -> Vec<Vec<f64>> {
    let mut state = 0x1234_5678_9abc_def0u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            robot
                .model()
                .joints
                .iter()
                .map(|j| {
                    let (lo, hi) = if j.is_continuous() {
                        (-std::f64::consts::PI, std::f64::consts::PI)
                    } else {
                        (j.lower, j.upper)
                    };
                    lo + (hi - lo) * next()
                })
                .collect()
        })
        .collect()
}

fn by_name(robot: &Robot, q: &[f64]) -> HashMap<String, f64> {
    robot
        .model()
        .joints
        .iter()
        .zip(q)
        .map(|(j, x)| (j.name.clone(), *x))
        .collect()
}

/// Largest pose difference over frames named like URDF links (`renames`: frame -> link) and
/// configurations, for both of poekin's engines.
fn compare(
    robot: &Robot,
    reference: &Reference,
    base: &str,
    renames: &[(&str, &str)],
) -> (f64, usize) {
    let mut worst = 0.0f64;
    let mut compared = 0;
    for q in configurations(robot, 200) {
        let names = by_name(robot, &q);
        for (f, frame) in robot.model().frames.iter().enumerate() {
            let link = renames
                .iter()
                .find(|(a, _)| *a == frame.name)
                .map_or(frame.name.as_str(), |(_, b)| b);
            if !reference.robot.links.iter().any(|l| l.name == link) {
                continue;
            }
            let expect = reference.fk(base, link, &names);
            for engine in [Engine::Poe, Engine::Dh] {
                let t = robot.fk_with(engine, f, &q).unwrap();
                worst = worst.max((t - expect).abs().max());
            }
            compared += 1;
        }
    }
    (worst, compared)
}

fn import(name: &str, opts: &UrdfOptions) -> (String, Robot, Reference) {
    let path = Path::new(FIXTURES).join(name);
    let spec = import_file(&path, opts).unwrap_or_else(|e| panic!("{e}"));
    let robot = Robot::from_source(&spec, name).unwrap_or_else(|e| panic!("{e}\n{spec}"));
    let reference = Reference::new(&std::fs::read_to_string(&path).unwrap());
    (spec, robot, reference)
}

#[test]
fn ur5_matches_the_urdf_chain() {
    crate::common::at_root();
    let (spec, robot, reference) = import("ur5.urdf", &UrdfOptions::default());
    let (worst, compared) = compare(&robot, &reference, "base_link", &[("base_", "base")]);
    assert!(worst < 1e-12, "max |dT| = {worst:e}");
    // 10 links, every one a frame, 200 configurations.
    assert_eq!(robot.model().frames.len(), 10);
    assert_eq!(compared, 10 * 200);
    // Numbers as written, the source hash, the renamed link.
    assert!(spec.contains("rpy = [0.0, 1.570796325, 0.0]"), "{spec}");
    assert!(spec.contains("lower = -6.28318530718"), "{spec}");
    let bytes = std::fs::read(Path::new(FIXTURES).join("ur5.urdf")).unwrap();
    let hash: String = <sha2::Sha256 as sha2::Digest>::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert!(spec.contains(&format!("# sha256 of the source: {hash}")));
    assert!(
        spec.contains("# link \"base\" is named base_ here"),
        "{spec}"
    );
    assert!(
        spec.starts_with("# Imported by `poekin import urdf` from tests/fixtures/urdf/ur5.urdf")
    );
}

#[test]
fn ur5_matches_the_hand_written_dh_spec() {
    crate::common::at_root();
    // The published DH table (robots/ur5/ur5.toml) against the URDF: the DH base is the URDF's
    // `base` link (rotated by pi about z, a sibling of the arm, here frame `base_`) and the DH
    // flange is tool0 up to a constant rotation.
    let (_, robot, _) = import(
        "ur5.urdf",
        &UrdfOptions {
            base: None,
            tips: vec!["base".into(), "tool0".into()],
        },
    );
    let dh_base = robot.frame(Some("base_")).unwrap();
    let dh = Robot::from_file("robots/ur5/ur5.toml").unwrap();
    let flange = dh.frame(Some("flange")).unwrap();
    let tool0 = robot.frame(Some("tool0")).unwrap();
    assert_eq!(robot.dof(), 6);
    let mut constant: Option<Matrix4<f64>> = None;
    let mut worst = 0.0f64;
    for q in configurations(&robot, 100) {
        let a =
            robot.fk(dh_base, &q).unwrap().try_inverse().unwrap() * robot.fk(tool0, &q).unwrap();
        let b = dh.fk(flange, &q).unwrap();
        let c = b.try_inverse().unwrap() * a;
        // Same joint values, positions agree to the URDF's rounded 1.570796325 (~2e-9 rad).
        worst = worst.max(
            (a.fixed_view::<3, 1>(0, 3) - b.fixed_view::<3, 1>(0, 3))
                .abs()
                .max(),
        );
        match constant {
            None => constant = Some(c),
            Some(c0) => assert!((c - c0).abs().max() < 1e-8),
        }
    }
    assert!(worst < 1e-8, "max |dp| = {worst:e}");
}

#[test]
fn mixed_robot_matches_the_urdf_chain() {
    crate::common::at_root();
    let (spec, robot, reference) = import("mixed.urdf", &UrdfOptions::default());
    let (worst, compared) = compare(&robot, &reference, "world", &[]);
    assert!(worst < 1e-12, "max |dT| = {worst:e}\n{spec}");
    let m = robot.model();
    // Actuated joints only: the mimics are gains of `grip`.
    let names: Vec<&str> = m.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["slide", "turn", "shoulder", "elbow", "grip"]);
    assert!(m.joints[1].is_continuous());
    assert!(spec.contains("kind = \"continuous\""));
    // grip_right mimics grip_mirror, which mimics grip: gain 2, offset 0.005.
    assert!(
        spec.contains("drive = { grip = 2.0 }\noffset = 0.005"),
        "{spec}"
    );
    assert!(spec.contains("1.57079632679") && spec.contains("1.5707963267948966"));
    // Every link a frame; tips default to every leaf.
    assert_eq!(m.frames.len(), 10);
    assert_eq!(compared, 10 * 200);
    assert!(
        spec.contains("# base link: world; tips: finger_left, finger_right, tip_left, camera"),
        "{spec}"
    );
}

#[test]
fn tips_select_the_links_on_the_way() {
    crate::common::at_root();
    let (_, robot, reference) = import(
        "mixed.urdf",
        &UrdfOptions {
            base: Some("turret".into()),
            tips: vec!["palm".into()],
        },
    );
    let names: Vec<&str> = robot
        .model()
        .frames
        .iter()
        .map(|f| f.name.as_str())
        .collect();
    assert_eq!(names, ["turret", "arm", "wrist", "palm"]);
    let (worst, _) = compare(&robot, &reference, "turret", &[]);
    assert!(worst < 1e-12);
}

#[test]
fn poekin_check_accepts_imported_specs() {
    crate::common::at_root();
    // PoE (derived screws) against the row-by-row evaluator, continuous joints sampled too.
    for name in ["ur5.urdf", "mixed.urdf"] {
        let spec = import_file(Path::new(FIXTURES).join(name), &UrdfOptions::default()).unwrap();
        let path = std::env::temp_dir().join(format!(
            "poekin_urdf_check_{}_{name}.toml",
            std::process::id()
        ));
        std::fs::write(&path, spec).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_poekin"))
            .args([
                "check",
                path.to_str().unwrap(),
                "--samples",
                "200",
                "--tol",
                "1e-12",
            ])
            .output()
            .unwrap();
        let _ = std::fs::remove_file(&path);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
    }
}

#[test]
fn cli_import_prints_the_spec() {
    crate::common::at_root();
    let out = Command::new(env!("CARGO_BIN_EXE_poekin"))
        .args([
            "import",
            "urdf",
            "tests/fixtures/urdf/mixed.urdf",
            "--base",
            "turret",
            "--tip",
            "palm",
            "camera",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("# base link: turret; tips: palm, camera"),
        "{text}"
    );
    Robot::from_source(&text, "stdout").unwrap();
}

#[test]
fn bad_urdf_files_name_file_and_element() {
    crate::common::at_root();
    let cases: [(&str, &str, &str); 11] = [
        (
            "truncated.urdf",
            "<joint name=\"j\">",
            "not well-formed XML",
        ),
        (
            "unknown_type.urdf",
            "<joint name=\"j2\">",
            "unknown joint type \"hinge\"",
        ),
        ("floating.urdf", "<joint name=\"j2\">", "floating joints"),
        ("planar.urdf", "<joint name=\"j2\">", "planar joints"),
        (
            "cycle.urdf",
            "<joint name=\"j2\"> <child link=\"a\">",
            "already the child of joint \"j0\"",
        ),
        ("loop.urdf", "<joint name=", "cycle"),
        (
            "mimic_unknown.urdf",
            "<joint name=\"j2\"> <mimic joint=\"j9\">",
            "unknown joint \"j9\"",
        ),
        (
            "wrong_number.urdf",
            "<joint name=\"j2\"> <origin xyz>",
            "\"abc\" is not a finite number",
        ),
        (
            "wrong_count.urdf",
            "<joint name=\"j2\"> <origin xyz>",
            "expected 3 numbers, found 2",
        ),
        (
            "no_limits.urdf",
            "<joint name=\"j2\"> <limit>",
            "needs finite limits",
        ),
        ("zero_axis.urdf", "<joint name=\"j2\"> <axis> xyz", "zero"),
    ];
    for (file, element, part) in cases {
        let path = Path::new(FIXTURES).join("bad").join(file);
        let e = import_file(&path, &UrdfOptions::default()).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with(&path.display().to_string()), "{msg}");
        assert!(e.element.starts_with(element), "{file}: {msg}");
        assert!(e.message.contains(part), "{file}: {msg}");
    }
    let e = import_file(
        Path::new(FIXTURES).join("bad/not_robot.urdf"),
        &UrdfOptions::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("root element must be <robot>"),
        "{e}"
    );
    // Positions where the element is known.
    let e = import_file(
        Path::new(FIXTURES).join("bad/unknown_type.urdf"),
        &UrdfOptions::default(),
    )
    .unwrap_err();
    assert_eq!(e.location.map(|l| (l.line, l.column)), Some((12, 3)), "{e}");
    // Options naming links that are not there or not below the base.
    let mixed = Path::new(FIXTURES).join("mixed.urdf");
    let e = import_file(
        &mixed,
        &UrdfOptions {
            base: Some("arm".into()),
            tips: vec!["camera".into()],
        },
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("tip link \"camera\" is not below the base link \"arm\""),
        "{e}"
    );
    let e = import_file(
        &mixed,
        &UrdfOptions {
            base: Some("nope".into()),
            tips: vec![],
        },
    )
    .unwrap_err();
    assert_eq!(e.element, "--base");
    // Truncated and garbage input of every length never panics.
    let text = std::fs::read_to_string(&mixed).unwrap();
    for cut in (0..text.len()).step_by(37) {
        if text.is_char_boundary(cut) {
            let _ = import_str(&text[..cut], "cut.urdf", &UrdfOptions::default());
        }
    }
    assert!(import_str("", "empty.urdf", &UrdfOptions::default()).is_err());
}

/// Exports a shipped spec, re-reads it with urdf-rs and with `poekin import urdf`.
fn export_round_trip(spec: &str) -> String {
    let robot = Robot::from_file(spec).unwrap();
    let text = poekin::export::urdf::export(robot.model()).unwrap();
    let reference = Reference::new(&text);
    // The independent URDF evaluator against poekin, frame by frame.
    let (worst, compared) = compare(&robot, &reference, "base", &[]);
    assert!(
        worst < 1e-12,
        "{spec}: exported URDF vs poekin: max |dT| = {worst:e}"
    );
    assert_eq!(compared, robot.model().frames.len() * 200);
    // Import it back: the same FK on every frame.
    let back = import_str(&text, "exported.urdf", &UrdfOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let again = Robot::from_source(&back, "exported.toml").unwrap();
    let mut worst = 0.0f64;
    for q in configurations(&robot, 200) {
        let named = by_name(&robot, &q);
        let q2: Vec<f64> = again
            .model()
            .joints
            .iter()
            .map(|j| named[&j.name])
            .collect();
        for (f, frame) in robot.model().frames.iter().enumerate() {
            let g = again.frame(Some(&frame.name)).unwrap();
            let d = robot.fk(f, &q).unwrap() - again.fk(g, &q2).unwrap();
            worst = worst.max(d.abs().max());
        }
    }
    assert!(
        worst < 1e-12,
        "{spec}: export + import: max |dT| = {worst:e}"
    );
    text
}

#[test]
fn shipped_specs_survive_export_and_import() {
    crate::common::at_root();
    let classic = export_round_trip("psm-spec/psm-classic.toml");
    assert!(classic.contains("<link name=\"tool_tip\"/>"));
    let tree = export_round_trip("psm-spec/psm.toml");
    // The parallelogram: pitch drives three screws, two of them as mimics.
    assert!(
        tree.matches("<mimic joint=\"pitch\"").count() >= 2,
        "{tree}"
    );
}

#[test]
#[ignore = "needs check_urdf from Debian's liburdfdom-tools (apt-get install -y liburdfdom-tools)"]
fn urdfdom_accepts_the_export() {
    crate::common::at_root();
    for spec in ["psm-spec/psm-classic.toml", "psm-spec/psm.toml"] {
        let robot = Robot::from_file(spec).unwrap();
        let text = poekin::export::urdf::export(robot.model()).unwrap();
        let path = std::env::temp_dir().join(format!("poekin_export_{}.urdf", std::process::id()));
        std::fs::write(&path, &text).unwrap();
        let out = Command::new("check_urdf")
            .arg(&path)
            .output()
            .expect("check_urdf is not installed: apt-get install -y liburdfdom-tools");
        let _ = std::fs::remove_file(&path);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{spec}: {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains("root Link: base"), "{stdout}");
        assert!(stdout.contains("Successfully Parsed XML"), "{stdout}");
    }
}
