//! The dVRK files' mass data become the imported spec's `[dynamics]` bodies: the gravity
//! torque of the imported model (poekin's RNEA) equals the gradient of the potential energy
//! computed independently here from the file's masses and centres of mass placed by the
//! kinematics (forward kinematics, central differences); rotated principal axes follow cisst's
//! `Vᵀ D V`; axes that are not a rotation are an error naming the element.

use std::path::PathBuf;

use jsonc_parser::{JsonValue, ParseOptions};
use nalgebra::{Matrix3, Vector3, Vector4};
use poekin::Robot;
use poekin::dynamics::DynamicModel;
use poekin::import::dvrk::{self, Options, Source};
use poekin::sample::SplitMix64;

fn fixture(name: &str) -> Source {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/dvrk")
        .join(name);
    Source::read(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// (mass, com) of every link with a non-zero mass, read from the JSON here.
fn masses(src: &Source) -> Vec<(f64, Vector3<f64>)> {
    let v = jsonc_parser::parse_to_value(&src.text, &ParseOptions::default())
        .unwrap()
        .unwrap();
    let JsonValue::Object(top) = v else { panic!() };
    let dh = top.get_object("DH").unwrap();
    let num = |o: &jsonc_parser::JsonObject<'_>, k: &str| {
        o.get_number(k).map(|s| s.parse::<f64>().unwrap())
    };
    dh.get_array("links")
        .or_else(|| dh.get_array("joints"))
        .unwrap()
        .iter()
        .filter_map(|l| {
            let JsonValue::Object(o) = l else { panic!() };
            let m = num(o, "mass")?;
            let g = |k: &str| num(o, k).unwrap_or(0.0);
            (m != 0.0).then(|| (m, Vector3::new(g("cx"), g("cy"), g("cz"))))
        })
        .collect()
}

/// Potential energy `-sum m g·p` with gravity -9.81 along base z, from the kinematics alone.
fn potential(robot: &Robot, bodies: &[(f64, Vector3<f64>, &str)], q: &[f64]) -> f64 {
    bodies
        .iter()
        .map(|(m, c, frame)| {
            let f = robot.frame(Some(frame)).unwrap();
            let p = robot.fk(f, q).unwrap() * Vector4::new(c.x, c.y, c.z, 1.0);
            m * 9.81 * p.z
        })
        .sum()
}

fn check_gravity(arm: &str, limits: Option<&str>, coupling: Option<&str>) {
    let src = fixture(arm);
    let opts = Options {
        limits: limits.map(fixture),
        coupling: coupling.map(|c| dvrk::parse_coupling(c).unwrap()),
        ..Options::default()
    };
    let imp = dvrk::import(&src, None, &opts).unwrap_or_else(|e| panic!("{e}"));
    let robot = Robot::from_source(&imp.toml, arm).unwrap_or_else(|e| panic!("{e}"));
    let dynamics = DynamicModel::new(robot.model()).unwrap_or_else(|e| panic!("{e}"));
    let read = masses(&src);
    assert!(!read.is_empty(), "{arm} has mass data");
    // Masses and centres from the JSON; the frame each hangs on by the importer's row names.
    let named: Vec<_> = imp.masses.iter().filter(|m| m.mass != 0.0).collect();
    assert_eq!(named.len(), read.len(), "{arm}");
    let bodies: Vec<(f64, Vector3<f64>, &str)> = read
        .iter()
        .zip(&named)
        .map(|((m, c), n)| {
            assert_eq!(*m, n.mass);
            (*m, *c, n.row.as_str())
        })
        .collect();
    assert_eq!(dynamics.num_bodies(), bodies.len(), "{arm}");
    let (lo, hi) = dynamics.limits();
    let mut rng = SplitMix64(7);
    for _ in 0..50 {
        let mut q = vec![0.0; lo.len()];
        rng.fill_within(lo, hi, &mut q);
        let g = dynamics.gravity(&q).unwrap();
        for i in 0..q.len() {
            let h = 1e-6;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += h;
            qm[i] -= h;
            let dv =
                (potential(&robot, &bodies, &qp) - potential(&robot, &bodies, &qm)) / (2.0 * h);
            assert!(
                (g[i] - dv).abs() < 1e-7 * (1.0 + dv.abs()),
                "{arm} joint {i}: rnea gravity {} vs dV/dq {dv}",
                g[i]
            );
        }
    }
}

#[test]
fn gravity_of_imported_masses_is_the_potential_gradient() {
    check_gravity("PSM_Si.json", None, None);
    check_gravity(
        "PSM_Si_physical.json",
        Some("PSM_Si.json"),
        Some(
            "yaw=yaw,pitch1=pitch,pitch2=-pitch,pitch3=pitch,insertion1=0.5*insertion,insertion2=0.5*insertion",
        ),
    );
    check_gravity(
        "ECM_Si_physical.json",
        Some("ECM_Si.json"),
        Some("yaw=yaw,pitch1=pitch,pitch2=-pitch,pitch3=pitch,insertion=insertion"),
    );
}

/// A two-link arm file with the given extra mass fields on its second link.
fn arm_with_mass(fields: &str) -> Source {
    Source {
        file: "mass_arm.json".into(),
        text: format!(
            r#"{{ "DH": {{ "convention": "modified", "joints": [
                {{ "name": "a", "alpha": 0.0, "A": 0.0, "theta": 0.0, "D": 0.0, "type": "revolute", "qmin": -1, "qmax": 1 }},
                {{ "name": "b", "alpha": 1.5708, "A": 0.1, "theta": 0.0, "D": 0.0, "type": "revolute", "qmin": -1, "qmax": 1, {fields} }},
            ] }} }}"#
        ),
    }
}

#[test]
fn rotated_principal_axes_follow_cisst() {
    // e1 = (0.6, 0.8, 0), e2 = (-0.8, 0.6, 0), e3 = z; cisst: I = Vᵀ D V, V = [e1 e2 e3].
    let src = arm_with_mass(
        r#""mass": 0.5, "cx": 0.01, "cy": 0.02, "cz": 0.03, "Ixx": 1e-3, "Iyy": 2e-3, "Izz": 2.5e-3,
           "x1": 0.6, "x2": 0.8, "x3": 0.0, "y1": -0.8, "y2": 0.6, "y3": 0.0"#,
    );
    let imp = dvrk::import(&src, None, &Options::default()).unwrap_or_else(|e| panic!("{e}"));
    let v = Matrix3::new(0.6, -0.8, 0.0, 0.8, 0.6, 0.0, 0.0, 0.0, 1.0);
    let i = v.transpose() * Matrix3::from_diagonal(&Vector3::new(1e-3, 2e-3, 2.5e-3)) * v;
    // The model's standard parameters of the body (about the frame origin, Pinocchio's order)
    // against the parallel-axis theorem applied here.
    let (m, c) = (0.5, Vector3::new(0.01, 0.02, 0.03));
    let io: Matrix3<f64> = i + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
    let want = [
        m,
        m * c.x,
        m * c.y,
        m * c.z,
        io[(0, 0)],
        io[(0, 1)],
        io[(1, 1)],
        io[(0, 2)],
        io[(1, 2)],
        io[(2, 2)],
    ];
    let robot = Robot::from_source(&imp.toml, "mass_arm.json").unwrap_or_else(|e| panic!("{e}"));
    let d = DynamicModel::new(robot.model()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(d.num_bodies(), 1);
    assert_eq!(d.parameter_names()[0], "b.m");
    for (k, w) in want.iter().enumerate() {
        let got = d.parameters()[k];
        assert!(
            (got - w).abs() < 1e-15,
            "{}: {got} vs {w}",
            d.parameter_names()[k]
        );
    }
}

#[test]
fn zero_mass_links_are_listed_not_bodies() {
    let imp = dvrk::import(
        &arm_with_mass(r#""mass": 0.0, "cz": -0.1"#),
        None,
        &Options::default(),
    )
    .unwrap();
    assert!(
        imp.toml
            .contains("# b: mass 0 kg in the dVRK file (com = [0.0, 0.0, -0.1] m"),
        "{}",
        imp.toml
    );
    assert!(!imp.toml.contains("[dynamics"), "{}", imp.toml);
}

#[test]
fn axes_that_are_not_a_rotation_are_an_error() {
    let e = dvrk::import(
        &arm_with_mass(r#""mass": 1.0, "x1": 1.0, "x2": 0.0, "x3": 0.0, "y1": 1.0, "y2": 1.0"#),
        None,
        &Options::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("mass_arm.json:")
            && e.contains("DH.joints[1].x1")
            && e.contains("orthonormal"),
        "{e}"
    );
}
