//! `poekin compare`: a known base and tool transform is recovered; the dVRK's virtual and
//! physical PSM Si and ECM Si disagree by the figures an independent computation found.

use std::path::PathBuf;

use nalgebra::{Matrix4, Rotation3, Vector3};
use poekin::Robot;
use poekin::compare::{CompareOptions, compare};
use poekin::import::dvrk::{self, Options, Source};

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn shipped(name: &str) -> Robot {
    Robot::from_file(root().join("robots/dvrk").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn fit(both: bool) -> CompareOptions {
    CompareOptions {
        fit_base: true,
        fit_tool: both,
        ..CompareOptions::default()
    }
}

fn iso(axis: [f64; 3], angle: f64, p: [f64; 3]) -> Matrix4<f64> {
    let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle);
    let mut t = Matrix4::identity();
    t.fixed_view_mut::<3, 3>(0, 0).copy_from(r.matrix());
    t.fixed_view_mut::<3, 1>(0, 3).copy_from(&Vector3::from(p));
    t
}

fn json_frame(t: &Matrix4<f64>) -> String {
    let rows: Vec<String> = (0..4)
        .map(|i| {
            format!(
                "[{}]",
                (0..4)
                    .map(|j| format!("{:?}", t[(i, j)]))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

#[test]
fn recovers_a_known_base_and_tool() {
    crate::common::at_root();
    // B is A with a base offset Bo and another tooltip T2: T_B = Bo C T2, T_A = C T1, so
    // T_A = X T_B Y with X = Bo^-1 and Y = T2^-1 T1.
    let arm = Source::read(root().join("tests/fixtures/dvrk/PSM.json")).unwrap();
    let tool =
        Source::read(root().join("tests/fixtures/dvrk/LARGE_NEEDLE_DRIVER_400006.json")).unwrap();
    let a = Robot::from_source(
        &dvrk::import(&arm, Some(&tool), &Options::default())
            .unwrap()
            .toml,
        "a",
    )
    .unwrap();
    let bo = iso([0.3, -1.0, 0.2], 0.7, [0.1, -0.25, 0.4]);
    let t2 = iso([1.0, 0.5, -0.3], -1.1, [0.002, 0.01, -0.03]);
    let t1 = a
        .model()
        .dh
        .as_ref()
        .unwrap()
        .rows
        .last()
        .unwrap()
        .transform
        .unwrap();
    let mut arm_b = arm.clone();
    let body = arm
        .text
        .trim_end()
        .strip_suffix('}')
        .unwrap()
        .trim_end()
        .trim_end_matches(',');
    arm_b.text = format!("{body}, \"base-offset\": {} }}\n", json_frame(&bo));
    let mut tool_b = tool.clone();
    let start = tool.text.find("\"tooltip_offset\"").unwrap();
    // The fixture writes the matrix over lines ending "\n    ],".
    let end = start + tool.text[start..].find("\n    ],").unwrap() + "\n    ]".len();
    tool_b.text = format!(
        "{}\"tooltip_offset\": {}{}",
        &tool.text[..start],
        json_frame(&t2),
        &tool.text[end..]
    );
    let b = Robot::from_source(
        &dvrk::import(&arm_b, Some(&tool_b), &Options::default())
            .unwrap()
            .toml,
        "b",
    )
    .unwrap();
    let (fa, fb) = (a.frame(None).unwrap(), b.frame(None).unwrap());
    let c = compare(&a, fa, &b, fb, &fit(true)).unwrap();
    assert!(c.raw.max_position > 0.1, "the models differ before the fit");
    let f = c.fitted.unwrap();
    assert!(f.max_position < 1e-10 && f.max_rotation < 1e-10, "{f:?}");
    let x_want = bo.try_inverse().unwrap();
    let y_want = t2.try_inverse().unwrap() * t1;
    assert!(
        (c.base.unwrap() - x_want).abs().max() < 1e-9,
        "{} vs {x_want}",
        c.base.unwrap()
    );
    assert!((c.tool.unwrap() - y_want).abs().max() < 1e-9);
    // Base only cannot absorb the tool: the residual stays.
    let c = compare(&a, fa, &b, fb, &fit(false)).unwrap();
    assert!(c.fitted.unwrap().max_position > 1e-3);
}

#[test]
fn a_model_agrees_with_itself() {
    crate::common::at_root();
    let r = shipped("psm-si.toml");
    let f = r.frame(None).unwrap();
    let c = compare(&r, f, &r, f, &CompareOptions::default()).unwrap();
    assert_eq!((c.raw.max_position, c.raw.max_rotation), (0.0, 0.0));
    assert_eq!(c.samples, 1000);
}

#[test]
fn virtual_and_physical_psm_si() {
    crate::common::at_root();
    let v = shipped("psm-si.toml");
    let p = shipped("psm-si-physical.toml");
    let (fv, fp) = (
        v.frame(Some("insertion")).unwrap(),
        p.frame(Some("insertion2")).unwrap(),
    );
    // The physical model's base is the yaw axis, 0.63 m from the virtual one's RCM.
    let base = compare(&v, fv, &p, fp, &fit(false)).unwrap();
    assert!(
        (base.raw.max_position - 0.63).abs() < 0.01,
        "{:?}",
        base.raw
    );
    // Base alone: the insertion axis stays about 0.1 mm apart (independent figure: 0.11 mm).
    let b = base.fitted.unwrap();
    assert!(
        b.max_position > 0.08e-3 && b.max_position < 0.12e-3,
        "{b:?}"
    );
    // Base and tool: what is left is the parallelogram's own disagreement, about 1 µm.
    let both = compare(&v, fv, &p, fp, &fit(true)).unwrap().fitted.unwrap();
    assert!(
        both.max_position > 0.3e-6 && both.max_position < 3e-6,
        "{both:?}"
    );
    assert!(both.max_rotation < 1e-6);
}

#[test]
fn virtual_and_physical_ecm_si() {
    crate::common::at_root();
    let v = shipped("ecm-si.toml");
    let p = shipped("ecm-si-physical.toml");
    let (fv, fp) = (
        v.frame(Some("insertion")).unwrap(),
        p.frame(Some("insertion")).unwrap(),
    );
    // Independent figure: about 1.4 µm.
    for both in [false, true] {
        let e = compare(&v, fv, &p, fp, &fit(both)).unwrap().fitted.unwrap();
        assert!(
            e.max_position > 0.3e-6 && e.max_position < 3e-6,
            "{both}: {e:?}"
        );
    }
    // The default frames (roll, insertion) differ: the virtual one moves with roll, which the
    // physical model lacks.
    let e = compare(
        &v,
        v.frame(None).unwrap(),
        &p,
        p.frame(None).unwrap(),
        &fit(true),
    )
    .unwrap_err();
    assert!(e.contains("roll") && e.contains("--frame"), "{e}");
}

#[test]
fn cli_compare_json() {
    crate::common::at_root();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_poekin"))
        .arg("compare")
        .arg(root().join("robots/dvrk/psm-si.toml"))
        .arg(root().join("robots/dvrk/psm-si-physical.toml"))
        .args([
            "--frame",
            "insertion:insertion2",
            "--fit-base",
            "--fit-tool",
            "--json",
            "--samples",
            "200",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let max = v["fitted"]["max_position_m"].as_f64().unwrap();
    assert!(max > 0.1e-6 && max < 3e-6, "{v}");
    assert_eq!(v["base"].as_array().unwrap().len(), 4);
    assert_eq!(v["joints"].as_array().unwrap().len(), 6);
}
