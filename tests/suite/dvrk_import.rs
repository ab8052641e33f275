//! `poekin import dvrk` against an independent transcription of cisst's DH formulas, computed
//! directly from the JSON numbers (tests/fixtures/dvrk/, see its README), in both angle
//! readings; the classic PSM against psm-spec/psm-classic.toml.

use std::f64::consts::FRAC_PI_2;
use std::path::PathBuf;

use jsonc_parser::{JsonValue, ParseOptions};
use nalgebra::Matrix4;
use poekin::import::dvrk::{self, Options, Source};
use poekin::sample::SplitMix64;
use poekin::{Engine, Robot};

fn fixture(name: &str) -> Source {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/dvrk")
        .join(name);
    Source::read(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// One link as cisst reads it.
struct RefLink {
    name: String,
    alpha: f64,
    a: f64,
    theta: f64,
    d: f64,
    offset: f64,
    prismatic: bool,
    passive: bool,
}

fn num(o: &jsonc_parser::JsonObject<'_>, k: &str) -> f64 {
    o.get_number(k).map_or(0.0, |s| s.parse().unwrap())
}

fn links(src: &Source) -> (bool, Vec<RefLink>, Option<Matrix4<f64>>) {
    let v = jsonc_parser::parse_to_value(&src.text, &ParseOptions::default())
        .unwrap()
        .unwrap();
    let JsonValue::Object(top) = v else { panic!() };
    let dh = top.get_object("DH").unwrap();
    let modified = dh.get_string("convention").unwrap() == "modified";
    let arr = dh
        .get_array("links")
        .or_else(|| dh.get_array("joints"))
        .unwrap();
    let links = arr
        .iter()
        .map(|l| {
            let JsonValue::Object(o) = l else { panic!() };
            RefLink {
                name: o.get_string("name").unwrap().replace(' ', "_"),
                alpha: num(o, "alpha"),
                a: num(o, "A"),
                theta: num(o, "theta"),
                d: num(o, "D"),
                offset: num(o, "offset"),
                prismatic: o.get_string("type").is_some_and(|t| t == "prismatic"),
                passive: o.get_string("mode").is_some_and(|m| m == "passive"),
            }
        })
        .collect();
    let tip = top.get_array("tooltip_offset").map(|rows| {
        let mut m = Matrix4::zeros();
        for (i, r) in rows.iter().enumerate() {
            let JsonValue::Array(r) = r else { panic!() };
            for (j, x) in r.iter().enumerate() {
                let JsonValue::Number(x) = x else { panic!() };
                m[(i, j)] = x.parse().unwrap();
            }
        }
        m
    });
    (modified, links, tip)
}

/// cisst: `if (alpha == ±1.5708) alpha = ±cmnPI_2`; the ideal reading does it for theta and
/// offset too.
#[allow(clippy::approx_constant)] // 1.5708 is the dVRK's literal, not an approximation
fn read(x: f64, exact: bool) -> f64 {
    if exact && x == 1.5708 {
        FRAC_PI_2
    } else if exact && x == -1.5708 {
        -FRAC_PI_2
    } else {
        x
    }
}

/// robModifiedDH / robDH::ForwardKinematics, verbatim.
fn cisst_link(modified: bool, l: &RefLink, q: f64, ideal: bool) -> Matrix4<f64> {
    let alpha = read(l.alpha, true);
    let (mut theta, mut d) = (read(l.theta, ideal), l.d);
    if l.prismatic {
        d = d + l.offset + q;
    } else {
        theta = theta + read(l.offset, ideal) + q;
    }
    let (ca, sa, ct, st) = (alpha.cos(), alpha.sin(), theta.cos(), theta.sin());
    if modified {
        Matrix4::new(
            ct,
            -st,
            0.0,
            l.a,
            st * ca,
            ct * ca,
            -sa,
            -sa * d,
            st * sa,
            ct * sa,
            ca,
            ca * d,
            0.0,
            0.0,
            0.0,
            1.0,
        )
    } else {
        Matrix4::new(
            ct,
            -st * ca,
            st * sa,
            l.a * ct,
            st,
            ct * ca,
            -ct * sa,
            l.a * st,
            0.0,
            sa,
            ca,
            d,
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }
}

/// Every row's pose: `link_q(q)` gives the value of each link's joint (0 for passive links).
fn reference(
    modified: bool,
    chain: &[RefLink],
    tip: Option<Matrix4<f64>>,
    link_q: &[f64],
    ideal: bool,
) -> Vec<(String, Matrix4<f64>)> {
    let mut t = Matrix4::identity();
    let mut out = Vec::new();
    for (l, q) in chain.iter().zip(link_q) {
        t *= cisst_link(modified, l, if l.passive { 0.0 } else { *q }, ideal);
        out.push((l.name.clone(), t));
    }
    if let Some(m) = tip {
        out.push(("tool_tip".into(), t * m));
    }
    out
}

/// Imports, then compares every frame of both engines with the reference at 1e-12.
fn check(
    arm: &str,
    tool: Option<&str>,
    opts: &Options,
    link_q: impl Fn(&[f64]) -> Vec<f64>,
) -> Robot {
    let a = fixture(arm);
    let t = tool.map(fixture);
    let imported = dvrk::import(&a, t.as_ref(), opts).unwrap_or_else(|e| panic!("{e}"));
    let robot = Robot::from_source(&imported.toml, arm)
        .unwrap_or_else(|e| panic!("{e}\n{}", imported.toml));
    let (modified, mut chain, mut tip) = links(&a);
    if let Some(t) = &t {
        let (_, tl, tt) = links(t);
        chain.truncate(3);
        chain.extend(tl);
        tip = tt;
    }
    let m = robot.model();
    let lower: Vec<f64> = m.joints.iter().map(|j| j.lower).collect();
    let upper: Vec<f64> = m.joints.iter().map(|j| j.upper).collect();
    let mut rng = SplitMix64(7);
    let mut q = vec![0.0; m.dof()];
    let mut worst = 0.0f64;
    for _ in 0..200 {
        rng.fill_within(&lower, &upper, &mut q);
        for (name, want) in reference(modified, &chain, tip, &link_q(&q), opts.ideal_angles) {
            let f = robot.frame(Some(&name)).unwrap();
            for engine in [Engine::Poe, Engine::Dh] {
                let got = robot.fk_with(engine, f, &q).unwrap();
                let e = (got - want).abs().max();
                worst = worst.max(e);
                assert!(e < 1e-12, "{arm} frame {name} {engine:?} q={q:?}: {e:e}");
            }
        }
    }
    assert!(worst > 0.0 || m.dof() > 0);
    robot
}

fn both(ideal: bool) -> Options {
    Options {
        ideal_angles: ideal,
        screws: true,
        ..Options::default()
    }
}

#[test]
fn arms_and_tools_match_cisst_in_both_readings() {
    for ideal in [false, true] {
        let id = |q: &[f64]| q.to_vec();
        for (arm, tool) in [
            ("PSM.json", Some("LARGE_NEEDLE_DRIVER_400006.json")),
            ("PSM_Si.json", Some("LARGE_NEEDLE_DRIVER_420006.json")),
            ("PSM.json", None),
            ("ECM.json", None),
            ("ECM_Si.json", None),
            ("MTML.json", None),
            ("MTMR.json", None),
        ] {
            check(arm, tool, &both(ideal), id);
            // Without screws (DH only, screws derived by poekin) the same holds.
            check(
                arm,
                tool,
                &Options {
                    ideal_angles: ideal,
                    ..Options::default()
                },
                id,
            );
        }
    }
}

#[test]
fn physical_models_with_their_coupling_match_cisst() {
    let psm = "yaw=yaw, pitch1=pitch, pitch2=-pitch, pitch3=pitch, insertion1=0.5*insertion, insertion2=0.5*insertion";
    let ecm = "yaw=yaw, pitch1=pitch, pitch2=-pitch, pitch3=pitch, insertion=insertion";
    for ideal in [false, true] {
        let opts = |c: &str, limits: &str| Options {
            ideal_angles: ideal,
            coupling: Some(dvrk::parse_coupling(c).unwrap()),
            limits: Some(fixture(limits)),
            screws: true,
            robot: None,
        };
        // The dVRK's GravityCompensationPSM: q = (j0, 0, j1, -j1, j1, j2/2, j2/2).
        let r = check(
            "PSM_Si_physical.json",
            None,
            &opts(psm, "PSM_Si.json"),
            |q| vec![q[0], 0.0, q[1], -q[1], q[1], 0.5 * q[2], 0.5 * q[2]],
        );
        let names: Vec<&str> = r.model().joints.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, ["yaw", "pitch", "insertion"]);
        assert_eq!(r.model().joints[1].upper, 1.301, "limits from PSM_Si.json");
        check(
            "ECM_Si_physical.json",
            None,
            &opts(ecm, "ECM_Si.json"),
            |q| vec![q[0], 0.0, q[1], -q[1], q[1], q[2]],
        );
    }
}

#[test]
fn snake_tool_keeps_cisst_normalised_tooltip() {
    let a = fixture("PSM.json");
    let t = fixture("NEEDLE_DRIVER_400117.json");
    let imp = dvrk::import(&a, Some(&t), &both(false)).unwrap();
    let robot = Robot::from_source(&imp.toml, "snake").unwrap();
    assert_eq!(robot.dof(), 8);
    let tip = robot.frame(None).unwrap();
    assert_eq!(robot.model().frames[tip].name, "tool_tip");
    // The written rotation has 4 decimals; the imported one is orthonormal and within 1e-4.
    let last = robot.frame(Some("wrist_pitch2")).unwrap();
    let q = [0.1, 0.2, 0.1, 0.3, 0.1, -0.1, 0.2, 0.05];
    let rel = robot.fk(last, &q).unwrap().try_inverse().unwrap() * robot.fk(tip, &q).unwrap();
    let (_, _, written) = links(&t);
    assert!((rel - written.unwrap()).abs().max() < 1e-4);
    let r = rel.fixed_view::<3, 3>(0, 0).into_owned();
    assert!(
        (r.transpose() * r - nalgebra::Matrix3::identity())
            .abs()
            .max()
            < 1e-14
    );
}

#[test]
fn classic_psm_ideal_reading_equals_psm_classic_toml() {
    let a = fixture("PSM.json");
    let t = fixture("LARGE_NEEDLE_DRIVER_400006.json");
    let classic = Robot::from_file(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("psm-spec/psm-classic.toml"),
    )
    .unwrap();
    for (ideal, expect_equal) in [(true, true), (false, false)] {
        let imp = dvrk::import(&a, Some(&t), &both(ideal)).unwrap();
        let robot = Robot::from_source(&imp.toml, "PSM.json").unwrap();
        let mut rng = SplitMix64(3);
        let m = classic.model();
        let lower: Vec<f64> = m.joints.iter().map(|j| j.lower).collect();
        let upper: Vec<f64> = m.joints.iter().map(|j| j.upper).collect();
        let mut q = vec![0.0; 6];
        let mut worst = 0.0f64;
        for _ in 0..500 {
            rng.fill_within(&lower, &upper, &mut q);
            for f in &m.frames {
                let a = classic
                    .fk(classic.frame(Some(&f.name)).unwrap(), &q)
                    .unwrap();
                let b = robot.fk(robot.frame(Some(&f.name)).unwrap(), &q).unwrap();
                worst = worst.max((a - b).abs().max());
            }
        }
        if expect_equal {
            assert!(
                worst < 1e-12,
                "ideal reading vs psm-classic.toml: {worst:e}"
            );
        } else {
            // The dVRK's own reading keeps the literal 1.5708 offsets: off by micrometres.
            assert!(
                worst > 1e-7 && worst < 1e-4,
                "dVRK reading vs psm-classic.toml: {worst:e}"
            );
        }
    }
}

#[test]
fn mass_data_is_kept() {
    let imp = dvrk::import(&fixture("PSM_Si.json"), None, &Options::default()).unwrap();
    assert_eq!(imp.masses.len(), 1);
    let m = &imp.masses[0];
    assert_eq!(
        (m.row.as_str(), m.mass, m.com),
        ("insertion", 0.1, [0.0, 0.0, -0.01])
    );
    assert_eq!(m.moments, [0.0001; 3]);
    assert!(imp.toml.contains(
        "# mass data (dVRK, at the end of this file): mass = 0.1 kg, com = [0.0, 0.0, -0.01] m"
    ));
    let mtm = dvrk::import(&fixture("MTML.json"), None, &Options::default()).unwrap();
    assert!(
        mtm.toml
            .contains("# MTML.json: coupling ActuatorToJointPosition (7x7, row-major):")
    );
    assert!(
        mtm.toml
            .contains("[0.0, 0.6697, -0.6697, 1.0, 0.0, 0.0, 0.0]")
    );
}
