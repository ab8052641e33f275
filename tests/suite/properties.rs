//! Seeded property tests of the evaluators on both shipped PSM specs, every frame:
//! PoE against DH, space form against body form, the body Jacobian against `Ad(T^-1) J_s`,
//! Jacobians against central finite differences; the relation between the two PSM models;
//! the parallelogram's planar group; and the evaluators' error cases.

use crate::common::*;
use nalgebra::{Matrix3, Matrix4, Matrix6xX, Vector3};
use poekin::{Engine, EvalError, JacobianKind, Robot};
use poekin_model::geometry::se3;
use poekin_model::model::Origin;

const WANG: &str = "psm-spec/psm.toml";
const CLASSIC: &str = "psm-spec/psm-classic.toml";
const SAMPLES: usize = 1000;
const TOL: f64 = 1e-12;
/// Step and tolerance of the central finite differences.
const H: f64 = 1e-6;
const FD_TOL: f64 = 1e-8;

/// `SAMPLES` random configurations within the limits, plus q = 0 and both limit corners.
fn configurations(robot: &Robot, seed: u64) -> Vec<Vec<f64>> {
    let joints = &robot.model().joints;
    let mut qs = vec![
        vec![0.0; joints.len()],
        joints.iter().map(|j| j.lower).collect(),
        joints.iter().map(|j| j.upper).collect(),
    ];
    let mut rng = Rng(seed);
    qs.extend((0..SAMPLES).map(|_| rng.q_within_limits(robot)));
    qs
}

fn max_abs<'a>(m: impl IntoIterator<Item = &'a f64>) -> f64 {
    m.into_iter().fold(0.0, |acc: f64, x| {
        assert!(!x.is_nan(), "NaN in a compared matrix");
        acc.max(x.abs())
    })
}

fn diff<M>(a: M, b: M) -> f64
where
    M: std::ops::Sub<Output = M>,
    for<'a> &'a M: IntoIterator<Item = &'a f64>,
{
    let d = a - b;
    max_abs(&d)
}

/// The worst disagreement of one property, with where it happened.
struct Worst {
    what: &'static str,
    tol: f64,
    value: f64,
    at: String,
}

impl Worst {
    fn new(what: &'static str, tol: f64) -> Worst {
        Worst {
            what,
            tol,
            value: 0.0,
            at: String::new(),
        }
    }
    fn see(&mut self, value: f64, at: impl FnOnce() -> String) {
        if value > self.value {
            self.value = value;
            self.at = at();
        }
    }
}

fn report(spec: &str, worst: &[Worst]) {
    for w in worst {
        eprintln!(
            "{spec}: {}: max {:.2e} (tolerance {:.0e}){}",
            w.what,
            w.value,
            w.tol,
            if w.at.is_empty() {
                String::new()
            } else {
                format!(" at {}", w.at)
            }
        );
    }
    let bad: Vec<&Worst> = worst.iter().filter(|w| w.value > w.tol).collect();
    assert!(
        bad.is_empty(),
        "{spec}: {}",
        bad.iter()
            .map(|w| format!("{} {:e} > {:e} at {}", w.what, w.value, w.tol, w.at))
            .collect::<Vec<_>>()
            .join("; ")
    );
}

fn every_frame(robot: &Robot) -> Vec<(usize, String)> {
    let frames = &robot.model().frames;
    assert!(!frames.is_empty());
    frames
        .iter()
        .enumerate()
        .map(|(i, f)| (i, f.name.clone()))
        .collect()
}

/// PoE (runtime) and DH agree on the pose and both 6×n Jacobians of every frame.
fn poe_equals_dh(spec: &str, seed: u64) {
    let robot = robot(spec);
    let qs = configurations(&robot, seed);
    let mut worst = [
        Worst::new("|T_poe - T_dh|", TOL),
        Worst::new("|Js_poe - Js_dh|", TOL),
        Worst::new("|Jb_poe - Jb_dh|", TOL),
    ];
    let frames = every_frame(&robot);
    let dh = robot.model().dh.as_ref().expect("shipped specs have DH");
    for (f, name) in &frames {
        assert!(
            dh.row_index(name).is_some(),
            "{spec}: frame {name} has no DH row"
        );
        for q in &qs {
            let at = || format!("frame {name}, q {q:?}");
            let t = robot.fk_with(Engine::Poe, *f, q).unwrap();
            let t_dh = robot.fk_with(Engine::Dh, *f, q).unwrap();
            worst[0].see(diff(t, t_dh), at);
            for (k, kind) in [JacobianKind::Space, JacobianKind::Body]
                .into_iter()
                .enumerate()
            {
                let j = robot.jacobian_with(Engine::Poe, kind, *f, q).unwrap();
                let j_dh = robot.jacobian_with(Engine::Dh, kind, *f, q).unwrap();
                worst[k + 1].see(diff(j, j_dh), at);
            }
        }
    }
    eprintln!(
        "{spec}: {} frames x {} configurations",
        frames.len(),
        qs.len()
    );
    report(spec, &worst);
}

#[test]
fn poe_equals_dh_wang() {
    poe_equals_dh(WANG, 11);
}

#[test]
fn poe_equals_dh_classic() {
    poe_equals_dh(CLASSIC, 12);
}

/// The twist `[omega; v]` of a matrix of se(3) (skew part read from below the diagonal).
fn twist_of(m: &Matrix4<f64>) -> [f64; 6] {
    [
        m[(2, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(0, 3)],
        m[(1, 3)],
        m[(2, 3)],
    ]
}

/// Space and body forms of FK agree; the library's body Jacobian is `Ad(T^-1) J_s`; the space
/// Jacobian is the twist of the central difference `(T(q+h e_j) - T(q-h e_j)) / 2h · T^-1`;
/// the analytic Jacobian is the central difference of the origin. Frames `i` with
/// `i % parts == part` (the tests split the frames so that both cores share the work).
fn derivatives(spec: &str, seed: u64, part: usize, parts: usize) {
    let robot = robot(spec);
    let n = robot.dof();
    let qs = configurations(&robot, seed);
    let mut worst = [
        Worst::new("|fk_body - fk|", TOL),
        Worst::new("|J_body - Ad(T^-1) J_space|", TOL),
        Worst::new("|J_space - finite difference|", FD_TOL),
        Worst::new("|J_analytic - finite difference|", FD_TOL),
    ];
    let frames = every_frame(&robot);
    let mine: Vec<_> = frames.iter().filter(|(i, _)| i % parts == part).collect();
    assert!(!mine.is_empty());
    for &(f, ref name) in mine {
        for q in &qs {
            let at = || format!("frame {name}, q {q:?}");
            let t = robot.fk(f, q).unwrap();
            worst[0].see(diff(robot.fk_body(f, q).unwrap(), t), at);
            let js: Matrix6xX<f64> = robot.jacobian_space(f, q).unwrap();
            let jb = robot.jacobian_body(f, q).unwrap();
            let ad = se3::adjoint(&se3::inverse(&t));
            worst[1].see(diff(jb.clone(), ad * &js), at);
            let ja = robot.jacobian_analytic(f, q).unwrap();
            let t_inv = se3::inverse(&t);
            let (mut fd_s, mut fd_a) = (0.0f64, 0.0f64);
            for j in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[j] += H;
                qm[j] -= H;
                let tp = robot.fk(f, &qp).unwrap();
                let tm = robot.fk(f, &qm).unwrap();
                let dt = (tp - tm) / (2.0 * H);
                let tw = twist_of(&(dt * t_inv));
                for (r, x) in tw.iter().enumerate() {
                    fd_s = fd_s.max((js[(r, j)] - x).abs());
                }
                for r in 0..3 {
                    fd_a = fd_a.max((ja[(r, j)] - dt[(r, 3)]).abs());
                }
            }
            worst[2].see(fd_s, at);
            worst[3].see(fd_a, at);
        }
    }
    report(spec, &worst);
}

#[test]
fn derivatives_wang_even_frames() {
    derivatives(WANG, 21, 0, 2);
}

#[test]
fn derivatives_wang_odd_frames() {
    derivatives(WANG, 21, 1, 2);
}

#[test]
fn derivatives_classic() {
    derivatives(CLASSIC, 22, 0, 1);
}

fn trans(x: f64, y: f64, z: f64) -> Matrix4<f64> {
    se3::from_parts(&Matrix3::identity(), &Vector3::new(x, y, z))
}

fn rot_z(theta: f64) -> Matrix4<f64> {
    se3::from_parts(&se3::rot_axis(&Vector3::z(), theta), &Vector3::zeros())
}

/// The Wang tree and the dVRK's serial model are one mechanism (reference note
/// wang_tree_model.md): `T_tool(q ++ [jaw]) = Trans(0, 0.516, 0) · T_wrist_yaw(q) · RotZ(pi)`,
/// for any jaw; `wrist_yaw` is a frame psm-classic.toml derives from its DH rows.
#[test]
fn wang_tool_is_classic_wrist_yaw_moved_to_the_rcm() {
    let wang = robot(WANG);
    let classic = robot(CLASSIC);
    let tool = wang.frame(Some("tool")).unwrap();
    let wrist = classic.frame(Some("wrist_yaw")).unwrap();
    assert_eq!(classic.model().frames[wrist].origin, Origin::Dh);
    let jaw = &wang.model().joints[6];
    assert_eq!(jaw.name, "jaw");
    // RotZ(pi) exactly: diag(-1, -1, 1).
    let rz_pi = Matrix4::from_diagonal(&nalgebra::Vector4::new(-1.0, -1.0, 1.0, 1.0));
    let rcm = trans(0.0, 0.516, 0.0);
    let mut rng = Rng(31);
    let mut worst = Worst::new("|T_tool - Trans(0,0.516,0) T_wrist_yaw RotZ(pi)|", TOL);
    for _ in 0..SAMPLES {
        let q = rng.q_within_limits(&classic);
        let mut q7 = q.clone();
        q7.push(rng.uniform(jaw.lower, jaw.upper));
        for engine in [Engine::Poe, Engine::Dh] {
            let lhs = wang.fk_with(engine, tool, &q7).unwrap();
            let rhs = rcm * classic.fk_with(engine, wrist, &q).unwrap() * rz_pi;
            worst.see(diff(lhs, rhs), || format!("{engine:?}, q {q7:?}"));
        }
    }
    report("psm.toml vs psm-classic.toml", &[worst]);
}

/// jaw1 = tool · RotZ(-jaw/2) and jaw2 = tool · RotZ(+jaw/2) (wang_tree_model.md: L_6 is
/// driven by wrist_yaw - jaw/2, L_7 by wrist_yaw + jaw/2, TOOL is the bisector), by both
/// engines; the jaw moves neither `tool` nor `L_5`.
#[test]
fn jaws_are_the_tool_frame_rotated_by_half_the_jaw_angle() {
    let wang = robot(WANG);
    let [tool, jaw1, jaw2, l5] =
        ["tool", "jaw1", "jaw2", "L_5"].map(|n| wang.frame(Some(n)).unwrap());
    let mut rng = Rng(41);
    let mut worst = [
        Worst::new("|T_jaw1 - T_tool RotZ(-jaw/2)|", TOL),
        Worst::new("|T_jaw2 - T_tool RotZ(+jaw/2)|", TOL),
        Worst::new("tool and L_5 independent of jaw", TOL),
    ];
    for _ in 0..SAMPLES {
        let q = rng.q_within_limits(&wang);
        let jaw = q[6];
        let mut q_closed = q.clone();
        q_closed[6] = 0.0;
        for engine in [Engine::Poe, Engine::Dh] {
            let at = || format!("{engine:?}, q {q:?}");
            let t = wang.fk_with(engine, tool, &q).unwrap();
            let t1 = wang.fk_with(engine, jaw1, &q).unwrap();
            let t2 = wang.fk_with(engine, jaw2, &q).unwrap();
            worst[0].see(diff(t1, t * rot_z(-jaw / 2.0)), at);
            worst[1].see(diff(t2, t * rot_z(jaw / 2.0)), at);
            let moved = diff(t, wang.fk_with(engine, tool, &q_closed).unwrap()).max(diff(
                wang.fk_with(engine, l5, &q).unwrap(),
                wang.fk_with(engine, l5, &q_closed).unwrap(),
            ));
            worst[2].see(moved, at);
        }
    }
    report(WANG, &worst);
}

/// The parallelogram's three parallel screws L_20, L_22, L_24 (gains +1, -1, +1 on pitch)
/// compose to one rotation by `pitch` about the axis through (0, 0.516, 0), the RCM.
#[test]
fn parallelogram_is_one_rotation_about_the_rcm() {
    let wang = robot(WANG);
    let m = wang.model();
    let pitch = m.joint_index("pitch").unwrap();
    let group: Vec<_> = ["L_20", "L_22", "L_24"]
        .iter()
        .map(|n| m.screws.iter().find(|s| s.name == *n).expect("screw"))
        .collect();
    for (s, gain) in group.iter().zip([1.0, -1.0, 1.0]) {
        assert_eq!(s.drive.len(), 1, "{}", s.name);
        assert_eq!(
            (s.drive[0].joint, s.drive[0].gain),
            (pitch, gain),
            "{}",
            s.name
        );
        assert_eq!(s.offset, 0.0);
        assert_eq!(s.omega, group[0].omega, "parallel axes");
    }
    // The equivalent screw: axis omega through r, v = -omega x r.
    let w = group[0].omega;
    let r = Vector3::new(0.0, 0.516, 0.0);
    let v = -w.cross(&r);
    let mut rng = Rng(51);
    let mut worst = Worst::new("|exp(S20 p) exp(S22 (-p)) exp(S24 p) - exp(S_rcm p)|", TOL);
    let joint = &m.joints[pitch];
    let ps = [joint.lower, joint.upper, 0.0, std::f64::consts::PI];
    let random = (0..SAMPLES).map(|_| rng.uniform(-std::f64::consts::PI, std::f64::consts::PI));
    for p in ps.into_iter().chain(random) {
        let composed = group.iter().fold(Matrix4::identity(), |acc, s| {
            acc * se3::exp_screw(&s.omega, &s.v, s.drive[0].gain * p)
        });
        let single = se3::exp_screw(&w, &v, p);
        worst.see(diff(composed, single), || format!("pitch {p}"));
        // The RCM itself stays put.
        let rcm = composed * nalgebra::Vector4::new(r.x, r.y, r.z, 1.0);
        worst.see((rcm.xyz() - r).abs().max(), || {
            format!("RCM moved, pitch {p}")
        });
    }
    report(WANG, &[worst]);
}

fn assert_eval_err(r: Result<impl std::fmt::Debug, EvalError>, what: &str) -> EvalError {
    match r {
        Ok(v) => panic!("{what}: accepted: {v:?}"),
        Err(e) => e,
    }
}

/// Every evaluation entry point refuses a q of the wrong length or with NaN/infinity, by both
/// engines, with an [`EvalError`] (never a panic).
#[test]
fn bad_joint_vectors_are_eval_errors() {
    for spec in [WANG, CLASSIC] {
        let robot = robot(spec);
        let n = robot.dof();
        let good = vec![0.1; n];
        let mut bad: Vec<(Vec<f64>, &str)> = vec![
            (Vec::new(), "empty"),
            (vec![0.1; n - 1], "short"),
            (vec![0.1; n + 1], "long"),
        ];
        for (k, x) in [
            (0, f64::NAN),
            (n - 1, f64::INFINITY),
            (2, f64::NEG_INFINITY),
        ] {
            let mut q = good.clone();
            q[k] = x;
            bad.push((q, "not finite"));
        }
        for (f, name) in every_frame(&robot) {
            for (q, what) in &bad {
                let expect = |e: EvalError| match (e, *what) {
                    (
                        EvalError::WrongLength {
                            expected, found, ..
                        },
                        "empty" | "short" | "long",
                    ) => {
                        assert_eq!((expected, found), (n, q.len()))
                    }
                    (EvalError::NotFinite { index, value, .. }, "not finite") => {
                        assert!(q[index].to_bits() == value.to_bits() && !value.is_finite())
                    }
                    (e, w) => panic!("{spec} {name} {w}: unexpected {e:?}"),
                };
                let ctx = format!("{spec} {name} {what}");
                expect(assert_eval_err(robot.fk(f, q), &ctx));
                expect(assert_eval_err(robot.fk_body(f, q), &ctx));
                expect(assert_eval_err(robot.jacobian_space(f, q), &ctx));
                expect(assert_eval_err(robot.jacobian_body(f, q), &ctx));
                expect(assert_eval_err(robot.jacobian_analytic(f, q), &ctx));
                for engine in [Engine::Poe, Engine::Dh] {
                    expect(assert_eval_err(robot.fk_with(engine, f, q), &ctx));
                    for kind in [
                        JacobianKind::Space,
                        JacobianKind::Body,
                        JacobianKind::Analytic,
                    ] {
                        expect(assert_eval_err(
                            robot.jacobian_with(engine, kind, f, q),
                            &ctx,
                        ));
                    }
                }
            }
            // The good q is accepted everywhere.
            robot.fk_with(Engine::Dh, f, &good).unwrap();
        }
    }
}

#[test]
fn unknown_frames_are_eval_errors() {
    let robot = robot(CLASSIC);
    let e = robot.frame(Some("tool")).unwrap_err();
    assert!(
        matches!(&e, EvalError::UnknownFrame { name, .. } if name == "tool"),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("tool_tip"),
        "lists the known frames: {e}"
    );
    let q = [0.0; 6];
    let past_end = robot.model().frames.len();
    for f in [past_end, usize::MAX] {
        let is_unknown =
            |e: EvalError| assert!(matches!(e, EvalError::UnknownFrame { .. }), "{e:?}");
        is_unknown(robot.fk(f, &q).unwrap_err());
        is_unknown(robot.fk_body(f, &q).unwrap_err());
        is_unknown(robot.jacobian_space(f, &q).unwrap_err());
        is_unknown(robot.jacobian_body(f, &q).unwrap_err());
        is_unknown(robot.jacobian_analytic(f, &q).unwrap_err());
        for engine in [Engine::Poe, Engine::Dh] {
            is_unknown(robot.fk_with(engine, f, &q).unwrap_err());
            is_unknown(
                robot
                    .jacobian_with(engine, JacobianKind::Space, f, &q)
                    .unwrap_err(),
            );
        }
    }
}

#[test]
fn dh_engine_without_dh_is_an_eval_error() {
    let seed = robot("tests/fixtures/seed_poe.toml");
    assert!(seed.model().dh.is_none());
    let f = seed.frame(None).unwrap();
    let q = [0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0];
    seed.fk_with(Engine::Poe, f, &q).unwrap();
    let e = seed.fk_with(Engine::Dh, f, &q).unwrap_err();
    assert!(
        matches!(&e, EvalError::NoDh(m) if m.contains("no [dh] table")),
        "{e:?}"
    );
    for kind in [
        JacobianKind::Space,
        JacobianKind::Body,
        JacobianKind::Analytic,
    ] {
        let e = seed.jacobian_with(Engine::Dh, kind, f, &q).unwrap_err();
        assert!(matches!(e, EvalError::NoDh(_)), "{e:?}");
    }
    // A spec with DH, and a declared frame that has no DH row of its name.
    let text = std::fs::read_to_string(spec_path(CLASSIC)).unwrap();
    let renamed = text.replacen(
        "[[frames]]\nname = \"tool_tip\"",
        "[[frames]]\nname = \"tip2\"",
        1,
    );
    assert_ne!(renamed, text);
    let robot = Robot::from_source(&renamed, "renamed.toml").unwrap();
    let f = robot.frame(Some("tip2")).unwrap();
    let e = robot.fk_with(Engine::Dh, f, &[0.0; 6]).unwrap_err();
    assert!(
        matches!(&e, EvalError::NoDh(m) if m.contains("\"tip2\" has no DH row")),
        "{e:?}"
    );
    // Its DH twin, now a derived frame, is the same pose.
    let twin = robot.frame(Some("tool_tip")).unwrap();
    let d = diff(
        robot.fk(f, &Q_TEST).unwrap(),
        robot.fk_with(Engine::Dh, twin, &Q_TEST).unwrap(),
    );
    assert!(d <= TOL, "{d:e}");
}

const Q_TEST: [f64; 6] = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5];

/// `fk_isometry` is the same pose as `fk`.
#[test]
fn isometry_form_is_the_same_pose() {
    let robot = robot("psm-spec/psm-classic.toml");
    let tip = robot.frame(None).unwrap();
    let mut rng = Rng(5);
    for _ in 0..1000 {
        let q = rng.q_within_limits(&robot);
        let iso = robot.fk_isometry(tip, &q).unwrap();
        assert!(
            (iso.to_homogeneous() - robot.fk(tip, &q).unwrap())
                .abs()
                .max()
                < 1e-14
        );
    }
    assert!(robot.fk_isometry(tip, &[f64::NAN; 6]).is_err());
}
