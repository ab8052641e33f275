//! The shipped dVRK specs (robots/dvrk/): each is what the importer makes of its dVRK file
//! (freshness), validates, and its screws agree with its DH table; bad dVRK files are clear
//! errors naming the file, the element and line:column.

use std::path::PathBuf;

use poekin::import::dvrk::{self, Options, Source};
use poekin::sample::SplitMix64;
use poekin::{Engine, JacobianKind, Robot};

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn fixture(name: &str) -> Source {
    Source::read(root().join("tests/fixtures/dvrk").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

const PSM_PHYSICAL: &str = "yaw=yaw,pitch1=pitch,pitch2=-pitch,pitch3=pitch,insertion1=0.5*insertion,insertion2=0.5*insertion";
const ECM_PHYSICAL: &str = "yaw=yaw,pitch1=pitch,pitch2=-pitch,pitch3=pitch,insertion=insertion";

/// (shipped spec, arm, tool, coupling, limits, robot): the commands of robots/dvrk/README.md.
type Shipped = (
    &'static str,
    &'static str,
    Option<&'static str>,
    Option<&'static str>,
    Option<&'static str>,
    &'static str,
);
const SHIPPED: &[Shipped] = &[
    ("ecm.toml", "ECM.json", None, None, None, "ecm"),
    ("ecm-si.toml", "ECM_Si.json", None, None, None, "ecm_si"),
    ("mtml.toml", "MTML.json", None, None, None, "mtml"),
    ("mtmr.toml", "MTMR.json", None, None, None, "mtmr"),
    (
        "psm-si.toml",
        "PSM_Si.json",
        Some("LARGE_NEEDLE_DRIVER_420006.json"),
        None,
        None,
        "psm_si",
    ),
    (
        "psm-si-physical.toml",
        "PSM_Si_physical.json",
        None,
        Some(PSM_PHYSICAL),
        Some("PSM_Si.json"),
        "psm_si_physical",
    ),
    (
        "ecm-si-physical.toml",
        "ECM_Si_physical.json",
        None,
        Some(ECM_PHYSICAL),
        Some("ECM_Si.json"),
        "ecm_si_physical",
    ),
];

#[test]
fn shipped_specs_are_fresh_and_cross_checked() {
    crate::common::at_root();
    for (spec, arm, tool, coupling, limits, robot) in SHIPPED {
        let opts = Options {
            ideal_angles: false,
            coupling: coupling.map(|c| dvrk::parse_coupling(c).unwrap()),
            limits: limits.map(fixture),
            screws: true,
            robot: Some(robot.to_string()),
        };
        let imported = dvrk::import(&fixture(arm), tool.map(fixture).as_ref(), &opts).unwrap();
        let path = root().join("robots/dvrk").join(spec);
        let shipped = std::fs::read_to_string(&path).unwrap();
        assert!(
            imported.toml == shipped,
            "{} is stale: regenerate it with the command in its header (robots/dvrk/README.md)",
            path.display()
        );
        assert!(shipped.contains(&format!("# Imported from the dVRK configuration {arm}")));
        let r = Robot::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let m = r.model();
        assert_eq!(
            m.screws.len(),
            m.frames.iter().map(|f| f.path.len()).max().unwrap()
        );
        let lower: Vec<f64> = m.joints.iter().map(|j| j.lower).collect();
        let upper: Vec<f64> = m.joints.iter().map(|j| j.upper).collect();
        let mut q = vec![0.0; m.dof()];
        let mut rng = SplitMix64(11);
        for _ in 0..300 {
            rng.fill_within(&lower, &upper, &mut q);
            for f in 0..m.frames.len() {
                let dt = (r.fk_with(Engine::Poe, f, &q).unwrap()
                    - r.fk_with(Engine::Dh, f, &q).unwrap())
                .abs()
                .max();
                let dj = (r
                    .jacobian_with(Engine::Poe, JacobianKind::Space, f, &q)
                    .unwrap()
                    - r.jacobian_with(Engine::Dh, JacobianKind::Space, f, &q)
                        .unwrap())
                .abs()
                .max();
                assert!(
                    dt < 1e-12 && dj < 1e-12,
                    "{spec} frame {}: {dt:e} {dj:e}",
                    m.frames[f].name
                );
            }
        }
    }
}

fn err(file: &str, text: &str) -> String {
    let s = Source {
        file: file.into(),
        text: text.into(),
    };
    dvrk::import(&s, None, &Options::default())
        .unwrap_err()
        .to_string()
}

const GOOD_LINK: &str =
    r#"{ "name": "yaw", "alpha": 1.5708, "type": "revolute", "qmin": -1, "qmax": 1 }"#;

#[test]
fn bad_files_name_file_element_and_place() {
    crate::common::at_root();
    let truncated = fixture("PSM.json").text[..400].to_string();
    let e = err("trunc.json", &truncated);
    assert!(
        e.starts_with("trunc.json:") && e.contains("JSON syntax"),
        "{e}"
    );
    let cases = [
        (
            "{\n  \"DH\": {\n    \"convention\": \"modified\",\n    \"joints\": [\n      { \"name\": \"yaw\", \"alpha\": \"1.5708\" }\n    ]\n  }\n}\n",
            "t.json:5:33: DH.joints[0].alpha: expected a number, found a string",
        ),
        (
            "{ \"DH\": { \"convention\": \"modified\", \"joints\": [ { \"name\": \"yaw\", \"type\": \"helical\" } ] } }",
            "t.json:1:74: DH.joints[0].type: unknown joint type \"helical\"; expected \"revolute\" or \"prismatic\"",
        ),
        (
            "{ \"DH\": { \"convention\": \"modified\", \"joints\": [ { \"name\": \"yaw\", \"type\": \"universal\" } ] } }",
            "t.json:1:74: DH.joints[0].type: joint type \"universal\" is not supported",
        ),
        (
            "{ \"DH\": { \"convention\": \"modified\", \"joints\": [ { \"name\": \"yaw\", \"ofset\": 1 } ] } }",
            "t.json:1:66: DH.joints[0].ofset: unknown field \"ofset\"",
        ),
        (
            "{ \"DH\": { \"convention\": \"craig\", \"joints\": [] } }",
            "t.json:1:25: DH.convention: unknown convention \"craig\"",
        ),
        (
            "{ \"DH\": { \"convention\": \"modified\", \"joints\": [] } }",
            "DH.joints: empty array of links",
        ),
        (
            "[1, 2]",
            "t.json:1:1: (top level): expected an object, found an array",
        ),
        ("", "t.json: JSON syntax: the file holds no JSON value"),
        (
            "{ \"DH\": { \"convention\": \"modified\", \"links\": [ {} ], \"joints\": [ {} ] } }",
            "t.json:1:54: DH.joints: both \"links\" and \"joints\" given",
        ),
        ("{ \"kinematics\": 1 }", "kinematics: unknown field"),
        ("{ \"coupling\": {} }", "DH: no \"DH\" object"),
        (
            "{ \"DH\": { \"convention\": \"modified\", \"joints\": [ { \"name\": \"yaw\", \"qmin\": 1e999 } ] } }",
            "DH.joints[0].qmin: number 1e999 is not a finite double",
        ),
        (
            "{ \"DH\": { \"convention\": \"modified\", \"joints\": [ { \"name\": \"yaw\", \"mode\": \"lazy\" } ] } }",
            "DH.joints[0].mode: unknown joint mode \"lazy\"",
        ),
        (
            "{ \"DH\": { \"convention\": \"modified\", \"joints\": [ { \"name\": \"yaw\" } ] } }",
            "joint yaw: no joint limits (qmin and qmax) for joint yaw",
        ),
        (
            "{ \"DH\": { \"convention\": \"modified\", \"joints\": [ { \"name\": \"yaw\", \"qmin\": 1, \"qmax\": 0 } ] } }",
            "DH.joints[0].qmin: qmin 1 must be below qmax 0",
        ),
        (
            &format!(
                "{{ \"DH\": {{ \"convention\": \"modified\", \"joints\": [ {GOOD_LINK}, {GOOD_LINK} ] }} }}"
            ),
            "DH.joints[1].name: link name \"yaw\" (spec name yaw) is already used by DH.joints[0]",
        ),
        (
            &format!(
                "{{ \"DH\": {{ \"convention\": \"modified\", \"joints\": [ {GOOD_LINK} ] }}, \"tooltip_offset\": [[1, 0, 0, 0], [0, 1, 0, 0]] }}"
            ),
            "tooltip_offset: expected 4 rows, found 2",
        ),
        (
            &format!(
                "{{ \"DH\": {{ \"convention\": \"modified\", \"joints\": [ {GOOD_LINK} ] }}, \"tooltip_offset\": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]] }}"
            ),
            "tooltip_offset[3]: bottom row of a homogeneous transform must be [0, 0, 0, 1]",
        ),
    ];
    for (text, want) in cases {
        let e = err("t.json", text);
        assert!(e.contains(want), "got:  {e}\nwant: {want}");
        assert!(e.starts_with("t.json"), "{e}");
    }
    // A good file with a trailing comma and comments of both kinds imports.
    let ok = format!(
        "/* c */ {{ // c\n \"DH\": {{ \"convention\": \"modified\", \"joints\": [ {GOOD_LINK}, ], }}, }}"
    );
    let s = Source {
        file: "ok.json".into(),
        text: ok,
    };
    let imp = dvrk::import(&s, None, &Options::default()).unwrap();
    assert!(imp.toml.contains("alpha = \"pi/2\""));
}

#[test]
fn coupling_mistakes_are_named() {
    crate::common::at_root();
    let arm = fixture("PSM_Si_physical.json");
    let limits = Some(fixture("PSM_Si.json"));
    let run = |c: &str| {
        let opts = Options {
            coupling: Some(dvrk::parse_coupling(c).unwrap()),
            limits: limits.clone(),
            ..Options::default()
        };
        dvrk::import(&arm, None, &opts).unwrap_err().to_string()
    };
    let e = run("yaw=yaw,pitch1=pitch,pitch2=-pitch,pitch3=pitch,insertion1=0.5*insertion");
    assert!(
        e.contains("active row insertion2") && e.contains("is not listed"),
        "{e}"
    );
    let e = run(
        "yaw=yaw,intermediate_yaw=yaw,pitch1=pitch,pitch2=-pitch,pitch3=pitch,insertion1=insertion,insertion2=insertion",
    );
    assert!(e.contains("passive") && e.starts_with("--coupling"), "{e}");
    let e = run(
        "yaw=yaw,pitch1=pitch,pitch2=-pitch,pitch3=pitch,insertion1=insertion,insertion2=insertion,pitch4=pitch",
    );
    assert!(e.contains("pitch4: no row of that name"), "{e}");
    let e = run(
        "yaw=yaw,pitch1=pitch,pitch2=-pitch,pitch3=pitch,insertion1=pitch,insertion2=insertion",
    );
    assert!(e.contains("both revolute and prismatic"), "{e}");
    // Without --limits the physical model has none.
    let opts = Options {
        coupling: Some(dvrk::parse_coupling(PSM_PHYSICAL).unwrap()),
        ..Options::default()
    };
    let e = dvrk::import(&arm, None, &opts).unwrap_err().to_string();
    assert!(
        e.contains("no joint limits") && e.contains("--limits"),
        "{e}"
    );
}

#[test]
fn cli_imports_and_reports_errors() {
    crate::common::at_root();
    let exe = env!("CARGO_BIN_EXE_poekin");
    let dir = root().join("tests/fixtures/dvrk");
    let out = std::process::Command::new(exe)
        .args(["import", "dvrk"])
        .arg(dir.join("PSM.json"))
        .arg(dir.join("LARGE_NEEDLE_DRIVER_400006.json"))
        .arg("--ideal-angles")
        .output()
        .unwrap();
    assert!(out.status.success());
    let toml = String::from_utf8(out.stdout).unwrap();
    let r = Robot::from_source(&toml, "stdout").unwrap();
    assert_eq!(r.model().frames[r.model().default_frame].name, "tool_tip");
    let tmp = std::env::temp_dir().join(format!("poekin_bad_{}.json", std::process::id()));
    std::fs::write(
        &tmp,
        "{ \"DH\": { \"convention\": \"modified\", \"joints\": [ { \"A\": true } ] } }",
    )
    .unwrap();
    let out = std::process::Command::new(exe)
        .args(["import", "dvrk"])
        .arg(&tmp)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&tmp);
    assert_eq!(out.status.code(), Some(1));
    let e = String::from_utf8(out.stderr).unwrap();
    assert!(
        e.contains(":1:56: DH.joints[0].A: expected a number, found a boolean"),
        "{e}"
    );
}
