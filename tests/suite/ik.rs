//! Inverse kinematics: round trips, joint limits, singularities, unreachable targets, bad
//! input, the closed form's structural checks and the `Kinematics` trait. Seeded; sample
//! counts are kept small so that the debug build runs in seconds.

use std::time::{Duration, Instant};

use crate::common::*;
use nalgebra::Matrix4;
use poekin::ik::{
    ClosedForm, DlsOptions, Failure, GdOptions, Ik, IkError, IkResult, Method, within_limits,
};
use poekin::kinematics::PoeKinematics;
use poekin::{Kinematics, Robot};

const SPECS: [(&str, &str); 2] = [
    ("psm-spec/psm-classic.toml", "tool_tip"),
    ("psm-spec/psm.toml", "tool"),
];

fn solver(spec: &str, frame: &str) -> (Robot, usize, Ik<PoeKinematics>) {
    let robot = robot(spec);
    let f = robot.frame(Some(frame)).unwrap();
    let ik = Ik::for_robot(&robot, f).unwrap();
    (robot, f, ik)
}

/// Pads a 6-joint configuration with the jaw (0) for the 7-joint spec.
fn pad(robot: &Robot, q: &[f64]) -> Vec<f64> {
    let mut v = q.to_vec();
    v.resize(robot.dof(), 0.0);
    v
}

fn assert_within(ik: &Ik<PoeKinematics>, r: &IkResult, what: &str) {
    let k = ik.kinematics();
    assert!(
        within_limits(&r.q, k.lower(), k.upper()),
        "{what}: q outside the limits: {:?}",
        r.q
    );
}

fn success(ik: &Ik<PoeKinematics>, r: &IkResult) -> bool {
    r.position_error <= 1e-6
        && r.orientation_error <= 1e-6
        && r.within(ik.kinematics().lower(), ik.kinematics().upper())
}

#[test]
fn runtime_kinematics_matches_the_evaluator() {
    for (spec, frame) in [
        SPECS[0],
        SPECS[1],
        ("tests/fixtures/seed_poe.toml", "tool"),
        ("psm-spec/psm.toml", "jaw2"),
    ] {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let kin = robot.poe(f).unwrap().clone();
        let mut rng = Rng(3);
        let mut j = vec![[0.0; 6]; robot.dof()];
        for _ in 0..50 {
            let q = rng.q_within_limits(&robot);
            let t = kin.fk_jacobian(&q, &mut j);
            assert!((t - robot.fk(f, &q).unwrap()).abs().max() < 1e-14, "{spec}");
            assert!((kin.fk(&q) - t).abs().max() == 0.0);
            let js = robot.jacobian_space(f, &q).unwrap();
            for (c, col) in j.iter().enumerate() {
                for r in 0..6 {
                    assert!((col[r] - js[(r, c)]).abs() < 1e-14, "{spec} J[{r},{c}]");
                }
            }
        }
    }
}

#[test]
fn closed_form_round_trip_finds_the_true_configuration() {
    for (spec, frame) in SPECS {
        let (robot, f, mut ik) = solver(spec, frame);
        let joints = ik.closed_form().unwrap().joints();
        let mut rng = Rng(11);
        for n in 0..300 {
            let q = rng.q_within_limits(&robot);
            let t = robot.fk(f, &q).unwrap();
            let all = ik.solve_all(&t, Some(&q)).unwrap();
            assert!(!all.is_empty(), "{spec} #{n}: no solution for {q:?}");
            assert!(
                all.iter()
                    .any(|s| joints.iter().all(|&j| (s[j] - q[j]).abs() < 1e-7)),
                "{spec} #{n}: true q {q:?} not among {all:?}"
            );
            for s in &all {
                assert!(within_limits(
                    s,
                    ik.kinematics().lower(),
                    ik.kinematics().upper()
                ));
                let d = max_diff(&dyn4(&robot.fk(f, s).unwrap()), &dyn4(&t));
                assert!(d < 1e-9, "{spec} #{n}: solution off by {d:e}");
            }
            let r = ik.solve(&Method::ClosedForm, &t, None).unwrap();
            assert!(r.converged && r.reason.is_none(), "{spec} #{n}");
            assert!(r.position_error <= 1e-9 && r.orientation_error <= 1e-9);
            assert_eq!(r.iterations, 0);
            assert_within(&ik, &r, spec);
        }
    }
}

#[test]
fn closed_form_solutions_are_sorted_by_distance_to_q0() {
    let (robot, f, mut ik) = solver(SPECS[0].0, SPECS[0].1);
    // Roll 4 rad has a 2π copy at 4 - 2π, also within the ±4.54 limits.
    let q = [0.3, -0.2, 0.12, 4.0, 0.4, 0.5];
    let t = robot.fk(f, &q).unwrap();
    let all = ik.solve_all(&t, Some(&q)).unwrap();
    assert!(all.len() >= 2, "{all:?}");
    assert!((all[0][3] - 4.0).abs() < 1e-9);
    assert!(
        all.iter()
            .any(|s| (s[3] - (4.0 - std::f64::consts::TAU)).abs() < 1e-9)
    );
    let far = [0.3, -0.2, 0.12, -2.0, 0.4, 0.5];
    let r = ik.solve(&Method::ClosedForm, &t, Some(&far)).unwrap();
    assert!(
        (r.q[3] - (4.0 - std::f64::consts::TAU)).abs() < 1e-9,
        "{:?}",
        r.q
    );
}

#[test]
fn dls_round_trip_cold_start() {
    for (spec, frame) in SPECS {
        let (robot, f, mut ik) = solver(spec, frame);
        let mut rng = Rng(5);
        let n = 150;
        let mut ok = 0;
        for _ in 0..n {
            let q = rng.q_within_limits(&robot);
            let t = robot.fk(f, &q).unwrap();
            let r = ik.solve(&Method::dls(), &t, None).unwrap();
            assert_within(&ik, &r, spec);
            assert!(r.iterations <= 9 * 100);
            if r.converged {
                assert!(r.position_error <= 1e-9 && r.orientation_error <= 1e-9);
            }
            ok += success(&ik, &r) as usize;
        }
        eprintln!("{spec}: DLS cold start {ok}/{n}");
        assert!(ok as f64 >= 0.99 * n as f64, "{spec}: {ok}/{n}");
    }
}

#[test]
fn dls_is_deterministic_and_warm_starts_converge_fast() {
    let (robot, f, mut ik) = solver(SPECS[1].0, SPECS[1].1);
    let mut rng = Rng(8);
    for _ in 0..30 {
        let q = rng.q_within_limits(&robot);
        let t = robot.fk(f, &q).unwrap();
        let a = ik.solve(&Method::dls(), &t, None).unwrap();
        let b = ik.solve(&Method::dls(), &t, None).unwrap();
        assert_eq!(a, b);
        // Warm start a little away from the answer: a few iterations, no restart.
        let q0: Vec<f64> = q.iter().map(|x| x + 0.01).collect();
        let w = ik.solve(&Method::dls(), &t, Some(&q0)).unwrap();
        assert!(w.converged && w.iterations <= 15, "{w:?}");
    }
}

#[test]
fn gradient_descent_is_the_original_method_with_a_cap() {
    let (robot, f, mut ik) = solver(SPECS[0].0, SPECS[0].1);
    let mut rng = Rng(21);
    let mut converged = 0;
    let n = 40;
    for _ in 0..n {
        let q = rng.q_within_limits(&robot);
        let t = robot.fk(f, &q).unwrap();
        let r = ik.solve(&Method::gd(), &t, None).unwrap();
        assert_within(&ik, &r, "gd");
        assert!(r.iterations <= GdOptions::default().max_iterations);
        if r.converged {
            converged += 1;
            assert!(r.position_error <= 1e-3);
        } else {
            assert!(r.reason.is_some());
        }
    }
    assert!(converged >= n / 2, "gd converged on {converged}/{n}");
    // Exactly the original (no limits): a short cap is reported, not looped on.
    let o = GdOptions {
        joint_limits: false,
        max_iterations: 3,
        tolerance: 1e-12,
        ..GdOptions::default()
    };
    let t = robot.fk(f, &[0.3, -0.2, 0.12, 0.7, 0.4, 0.5]).unwrap();
    let r = ik.solve(&Method::GradientDescent(o), &t, None).unwrap();
    assert_eq!(
        (r.converged, r.iterations, r.reason),
        (false, 3, Some(Failure::IterationCap))
    );
}

#[test]
fn targets_at_joint_limits() {
    let edge: [[f64; 6]; 8] = [
        [-1.588, -0.925025, 0.0, -4.53786, -1.39626, -1.39626],
        [1.588, 0.925025, 0.24, 4.53786, 1.39626, 1.39626],
        [-1.588, 0.925025, 0.0, 4.53786, -1.39626, 1.39626],
        [1.588, -0.2, 0.12, 0.7, 0.4, 0.5],
        [0.3, 0.925025, 0.12, 0.7, 0.4, 0.5],
        [0.3, -0.2, 0.24, 0.7, 0.4, 0.5],
        [0.3, -0.2, 0.12, -4.53786, 0.4, 0.5],
        [0.3, -0.2, 0.12, 0.7, 1.39626, -1.39626],
    ];
    for (spec, frame) in SPECS {
        let (robot, f, mut ik) = solver(spec, frame);
        for q6 in &edge {
            let q = pad(&robot, q6);
            let t = robot.fk(f, &q).unwrap();
            let all = ik.solve_all(&t, None).unwrap();
            assert!(
                all.iter()
                    .any(|s| (0..6).all(|j| (s[j] - q[j]).abs() < 1e-7)),
                "{spec} {q6:?}: {all:?}"
            );
            for m in [Method::ClosedForm, Method::dls()] {
                let r = ik.solve(&m, &t, None).unwrap();
                assert!(r.converged, "{spec} {q6:?} {m:?}: {r:?}");
                assert_within(&ik, &r, spec);
            }
        }
    }
}

#[test]
fn near_singularities() {
    let cases: [[f64; 6]; 5] = [
        // Wrist straight (not singular for this wrist).
        [0.3, -0.2, 0.12, 0.7, 0.0, 0.0],
        [0.0, 0.0, 0.12, 0.0, 0.0, 0.0],
        // Wrist centre at the remote centre of motion, and just past it.
        [0.3, -0.2, 0.0156, 0.7, 0.4, 0.5],
        [0.3, -0.2, 0.0156 + 1e-9, 0.7, 0.4, 0.5],
        [0.3, -0.2, 0.0156 + 1e-6, 0.7, 0.4, 0.5],
    ];
    for (spec, frame) in SPECS {
        let (robot, f, mut ik) = solver(spec, frame);
        let cf = ik.closed_form().unwrap();
        assert!((cf.singular_insertion() - 0.0156).abs() < 1e-12);
        assert!((cf.wrist_offset() - 0.0091).abs() < 1e-12);
        for q6 in &cases {
            let q = pad(&robot, q6);
            let t = robot.fk(f, &q).unwrap();
            let r = ik.solve(&Method::ClosedForm, &t, None).unwrap();
            assert!(r.converged, "{spec} {q6:?}: {r:?}");
            assert!(r.position_error <= 1e-9 && r.orientation_error <= 1e-9);
            assert_within(&ik, &r, spec);
            // Seeded by the closed form, LM is immediately done; cold, it gets there within
            // the success tolerance, within the limits and the iteration budget.
            let seeded = DlsOptions {
                closed_form_seed: true,
                ..DlsOptions::default()
            };
            let r = ik.solve(&Method::Dls(seeded), &t, None).unwrap();
            assert!(r.converged && r.iterations == 0, "{spec} {q6:?}: {r:?}");
            let t0 = Instant::now();
            let r = ik.solve(&Method::dls(), &t, None).unwrap();
            assert!(success(&ik, &r), "{spec} {q6:?}: {r:?}");
            assert!(r.iterations <= 900);
            assert!(t0.elapsed() < Duration::from_secs(5));
        }
    }
}

#[test]
fn at_the_singularity_the_closed_form_returns_the_member_nearest_q0() {
    let (robot, f, mut ik) = solver(SPECS[0].0, SPECS[0].1);
    let q = [0.3, -0.2, 0.0156, 0.7, 0.4, 0.5];
    let t = robot.fk(f, &q).unwrap();
    // The solutions form a continuum (the arm turns about the wrist-pitch axis, which then
    // passes through the RCM); q0 = q picks q itself.
    let r = ik.solve(&Method::ClosedForm, &t, Some(&q)).unwrap();
    assert!(r.converged && r.iterations == 0);
    assert!((0..6).all(|j| (r.q[j] - q[j]).abs() < 1e-6), "{:?}", r.q);
    // From elsewhere: a member at least as near q0 as q (q is one of them).
    let dist =
        |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum() };
    let mut rng = Rng(17);
    for q0 in [vec![0.0, 0.0, 0.1, 1.0, 0.0, 0.0], ik.default_q0()]
        .into_iter()
        .chain((0..20).map(|_| rng.q_within_limits(&robot)))
    {
        let r = ik.solve(&Method::ClosedForm, &t, Some(&q0)).unwrap();
        assert!(r.converged && r.iterations == 0, "q0 {q0:?}: {r:?}");
        assert!(r.position_error <= 1e-9 && r.orientation_error <= 1e-9);
        assert_within(&ik, &r, "singular");
        let d = max_diff(&dyn4(&robot.fk(f, &r.q).unwrap()), &dyn4(&t));
        assert!(d < 1e-9, "q0 {q0:?}: off by {d:e}");
        assert!(
            dist(&r.q, &q0) <= dist(&q, &q0) + 1e-6,
            "q0 {q0:?}: {:?} farther than {q:?}",
            r.q
        );
    }
}

#[test]
fn unreachable_targets_fail_quickly() {
    for (spec, frame) in SPECS {
        let (robot, f, mut ik) = solver(spec, frame);
        let q = pad(&robot, &[0.3, -0.2, 0.12, 0.7, 0.4, 0.5]);
        let home = robot.fk(f, &q).unwrap();
        let mut far = home;
        far[(0, 3)] += 2.0;
        let mut deep = home;
        deep[(2, 3)] -= 0.15;
        // Reachable position, impossible orientation (the tool pointing back at the RCM).
        let mut flipped = home;
        for r in 0..3 {
            flipped[(r, 2)] = -home[(r, 2)];
            flipped[(r, 1)] = -home[(r, 1)];
        }
        for (what, t) in [("2 m away", far), ("too deep", deep), ("flipped", flipped)] {
            for m in [Method::ClosedForm, Method::dls(), Method::gd()] {
                let t0 = Instant::now();
                let r = ik.solve(&m, &t, None).unwrap();
                let dt = t0.elapsed();
                assert!(
                    !r.converged || matches!(m, Method::GradientDescent(_)) && what == "flipped",
                    "{spec} {what} {m:?}: {r:?}"
                );
                if !r.converged {
                    assert!(r.reason.is_some());
                }
                assert_within(&ik, &r, what);
                assert!(dt < Duration::from_secs(5), "{spec} {what}: {dt:?}");
                if what == "2 m away" {
                    assert_eq!(r.reason, Some(Failure::Unreachable), "{spec} {m:?}");
                    assert_eq!(r.iterations, 0);
                }
            }
        }
        let r = ik.solve(&Method::ClosedForm, &deep, None).unwrap();
        assert_eq!(r.reason, Some(Failure::Unreachable));
        let r = ik.solve(&Method::ClosedForm, &flipped, None).unwrap();
        assert!(matches!(
            r.reason,
            Some(Failure::JointLimits | Failure::Unreachable)
        ));
    }
}

#[test]
fn caps_bound_the_work() {
    let (robot, f, mut ik) = solver(SPECS[0].0, SPECS[0].1);
    let mut t = robot.fk(f, &[0.3, -0.2, 0.12, 0.7, 0.4, 0.5]).unwrap();
    t[(2, 3)] -= 0.15;
    let timed = DlsOptions {
        max_time: Some(Duration::ZERO),
        ..DlsOptions::default()
    };
    let r = ik.solve(&Method::Dls(timed), &t, None).unwrap();
    assert_eq!(r.reason, Some(Failure::TimeLimit));
    let capped = DlsOptions {
        max_iterations: 2,
        restarts: 3,
        ..DlsOptions::default()
    };
    let r = ik.solve(&Method::Dls(capped), &t, None).unwrap();
    assert!(!r.converged && r.iterations <= 8, "{r:?}");
}

#[test]
fn bad_targets_and_q0_are_errors() {
    let (robot, f, mut ik) = solver(SPECS[0].0, SPECS[0].1);
    let good = robot.fk(f, &[0.3, -0.2, 0.12, 0.7, 0.4, 0.5]).unwrap();
    let mut nan = good;
    nan[(0, 3)] = f64::NAN;
    let mut inf = good;
    inf[(1, 1)] = f64::INFINITY;
    let mut skew = good;
    skew[(0, 0)] += 1e-3;
    let mut mirror = good;
    for r in 0..3 {
        mirror[(r, 0)] = -good[(r, 0)];
    }
    let mut bottom = good;
    bottom[(3, 0)] = 0.5;
    for m in [Method::ClosedForm, Method::dls(), Method::gd()] {
        assert!(matches!(
            ik.solve(&m, &nan, None),
            Err(IkError::NotFinite { row: 0, col: 3 })
        ));
        assert!(matches!(
            ik.solve(&m, &inf, None),
            Err(IkError::NotFinite { .. })
        ));
        for bad in [skew, mirror, bottom] {
            let e = ik.solve(&m, &bad, None).unwrap_err();
            assert!(matches!(e, IkError::NotRigid(_)), "{e}");
        }
        assert!(matches!(
            ik.solve(&m, &good, Some(&[0.0; 5])),
            Err(IkError::BadQ0(_))
        ));
        assert!(matches!(
            ik.solve(&m, &good, Some(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0])),
            Err(IkError::BadQ0(_))
        ));
    }
    // Printed matrices with 9 digits are fine (re-orthonormalised).
    let rounded = good.map(|x| (x * 1e9).round() / 1e9);
    let r = ik.solve(&Method::ClosedForm, &rounded, None).unwrap();
    assert!(r.converged && r.position_error < 1e-8, "{r:?}");
}

#[test]
fn closed_form_refuses_other_structures_with_a_reason() {
    let cases = [
        (
            "tests/fixtures/seed_poe.toml",
            "tool",
            "misses the remote centre of motion",
        ),
        ("psm-spec/psm.toml", "jaw1", "driven by 2 joints"),
        ("psm-spec/psm.toml", "L_5", "R R P R R R"),
        (
            "tests/fixtures/psm_classic_literal.toml",
            "tool_tip",
            "not perpendicular",
        ),
    ];
    for (spec, frame, why) in cases {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        match ClosedForm::new(robot.model(), f) {
            Err(IkError::Unsupported(m)) => assert!(m.contains(why), "{spec} {frame}: {m}"),
            other => panic!("{spec} {frame}: {other:?}"),
        }
        let mut ik = Ik::for_robot(&robot, f).unwrap();
        let t = robot.fk(f, &vec![0.1; robot.dof()]).unwrap();
        assert!(matches!(
            ik.solve(&Method::ClosedForm, &t, None),
            Err(IkError::Unsupported(_))
        ));
        // The numeric solver still works there.
        let r = ik.solve(&Method::dls(), &t, None).unwrap();
        assert!(r.converged, "{spec} {frame}: {r:?}");
    }
}

#[test]
fn the_jaw_keeps_q0s_value() {
    let (robot, f, mut ik) = solver(SPECS[1].0, SPECS[1].1);
    let q = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5, 0.9];
    let t = robot.fk(f, &q).unwrap();
    let mut q0 = q;
    q0[6] = 0.5;
    let r = ik.solve(&Method::ClosedForm, &t, Some(&q0)).unwrap();
    assert_eq!(r.q[6], 0.5);
    q0[6] = 5.0;
    let r = ik.solve(&Method::ClosedForm, &t, Some(&q0)).unwrap();
    assert_eq!(r.q[6], 1.39626);
    let r = ik.solve(&Method::dls(), &t, Some(&q0)).unwrap();
    assert!(r.converged && r.q[6] == 1.39626, "{r:?}");
}

#[test]
fn dvrk_configuration_is_expressible_and_ignores_limits() {
    let o = DlsOptions::dvrk();
    assert_eq!(o.damping, poekin::ik::Damping::Fixed(1e-3));
    assert_eq!((o.max_iterations, o.step_tolerance), (1000, 1e-12));
    assert!(!o.joint_limits && o.restarts == 0);
    let (robot, f, mut ik) = solver(SPECS[0].0, SPECS[0].1);
    let mut t = robot.fk(f, &[0.3, -0.2, 0.12, 0.7, 0.4, 0.5]).unwrap();
    t[(2, 3)] -= 0.15;
    // Too deep for the insertion limit: without limits it "converges" outside them.
    let r = ik.solve(&Method::Dls(o), &t, None).unwrap();
    assert!(r.converged && r.q[2] > 0.24, "{r:?}");
    assert!(!r.within(ik.kinematics().lower(), ik.kinematics().upper()));
}

/// A stand-in for generated code: any type implementing the trait gets every solver.
struct Wrapped(PoeKinematics);

impl Kinematics for Wrapped {
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn lower(&self) -> &[f64] {
        self.0.lower()
    }
    fn upper(&self) -> &[f64] {
        self.0.upper()
    }
    fn fk(&self, q: &[f64]) -> Matrix4<f64> {
        self.0.fk(q)
    }
    fn fk_jacobian(&self, q: &[f64], j: &mut [[f64; 6]]) -> Matrix4<f64> {
        self.0.fk_jacobian(q, j)
    }
}

#[test]
fn any_kinematics_implementation_gets_every_solver() {
    let robot = robot(SPECS[0].0);
    let f = robot.frame(None).unwrap();
    let cf = ClosedForm::new(robot.model(), f).unwrap();
    let mut ik = Ik::new(Wrapped(robot.poe(f).unwrap().clone())).with_closed_form(cf);
    let q = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5];
    let t = robot.fk(f, &q).unwrap();
    for m in [Method::ClosedForm, Method::dls()] {
        let r = ik.solve(&m, &t, None).unwrap();
        assert!(r.converged, "{m:?}");
    }
    // A borrowed kinematics works too, without a closed form.
    let kin = robot.poe(f).unwrap().clone();
    let mut by_ref = Ik::new(&kin);
    assert!(by_ref.closed_form().is_err());
    assert!(by_ref.solve(&Method::dls(), &t, None).unwrap().converged);
    // And a trait object (the trait is object-safe).
    let boxed: Box<dyn Kinematics> = Box::new(Wrapped(kin.clone()));
    let mut dynamic = Ik::new(boxed);
    assert!(dynamic.solve(&Method::gd(), &t, None).unwrap().converged);
}

#[test]
fn warm_started_arc_is_continuous() {
    for (spec, frame) in SPECS {
        let (robot, f, mut ik) = solver(spec, frame);
        let k = ik.kinematics();
        let q_start = poekin::ik::mid_limits(k.lower(), k.upper());
        let t0 = robot.fk(f, &q_start).unwrap();
        for m in [Method::ClosedForm, Method::dls()] {
            let mut prev = q_start.clone();
            for i in 0..40 {
                let phi = std::f64::consts::PI * i as f64 / 39.0;
                let mut t = t0;
                t[(0, 3)] += 0.03 * (phi.cos() - 1.0);
                t[(1, 3)] += 0.03 * phi.sin();
                let r = ik.solve(&m, &t, Some(&prev)).unwrap();
                assert!(r.converged, "{spec} {m:?} point {i}");
                let jump =
                    r.q.iter()
                        .zip(&prev)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                assert!(jump < 0.1, "{spec} {m:?} point {i}: jump {jump}");
                prev = r.q;
            }
        }
    }
}

/// The generated fast path: the same answers as the runtime evaluator, and the solvers over it
/// solve random reachable targets within the limits.
#[test]
fn generated_kinematics_is_the_fast_path() {
    use poekin::kinematics::GeneratedKinematics;
    for (spec, frame) in SPECS {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let runtime = robot.poe(f).unwrap().clone();
        // The same robot from edited text (one more comment line): another spec's code must be
        // refused.
        let text = std::fs::read_to_string(spec_path(spec)).unwrap();
        let edited = Robot::from_source(&format!("{text}\n# edited\n"), spec).unwrap();
        match Ik::for_generated(&edited, f) {
            Err(IkError::Eval(poekin::EvalError::OtherSpec { .. })) => {}
            other => panic!("edited spec: {:?}", other.map(|_| ())),
        }
        // A robot built from a model has no spec text to match.
        let bare = Robot::new(robot.model().clone());
        assert!(matches!(
            Ik::for_generated(&bare, f),
            Err(IkError::Eval(poekin::EvalError::NoSpecText { .. }))
        ));
        let mut ik = Ik::for_generated(&robot, f).expect("compiled in");
        assert!(ik.kinematics().is_generated());
        let gen_kin: &GeneratedKinematics = ik.kinematics();
        let (lo, hi) = (runtime.lower().to_vec(), runtime.upper().to_vec());
        assert_eq!(
            (gen_kin.lower(), gen_kin.upper()),
            (lo.as_slice(), hi.as_slice())
        );
        let mut rng = Rng(11);
        let n = robot.dof();
        let (mut ja, mut jb) = (vec![[0.0; 6]; n], vec![[0.0; 6]; n]);
        for _ in 0..500 {
            let q = rng.q_within_limits(&robot);
            let ta = runtime.fk_jacobian(&q, &mut ja);
            let tb = gen_kin.fk_jacobian(&q, &mut jb);
            assert!((ta - tb).abs().max() <= 1e-12);
            assert!(
                ja.iter()
                    .flatten()
                    .zip(jb.iter().flatten())
                    .all(|(a, b)| (a - b).abs() <= 1e-12)
            );
            assert!((gen_kin.fk(&q) - ta).abs().max() <= 1e-12);
        }
        // A wrong-length q is a caller bug: NaN out, never a panic.
        assert!(gen_kin.fk(&[0.0; 2]).iter().all(|x| x.is_nan()));
        for method in [Method::ClosedForm, Method::Dls(DlsOptions::default())] {
            for _ in 0..100 {
                let q = rng.q_within_limits(&robot);
                let target = runtime.fk(&q);
                let r = ik.solve(&method, &target, None).unwrap();
                assert!(
                    r.converged && r.position_error <= 1e-9 && r.orientation_error <= 1e-9,
                    "{spec} {method:?}: {r:?}"
                );
                assert!(within_limits(&r.q, &lo, &hi));
            }
        }
    }
}

#[test]
fn closed_form_names_the_joint_limit_in_the_way() {
    // Wrist pitch beyond its limit (1.39626): every branch of this pose has |wrist pitch|
    // 1.6 or yaw beyond its range, while the insertion (0.12) is in range.
    for (spec, frame) in SPECS {
        let (robot, f, mut ik) = solver(spec, frame);
        let t = robot
            .fk(f, &pad(&robot, &[0.3, -0.2, 0.12, 0.7, 1.6, 0.5]))
            .unwrap();
        let r = ik.solve(&Method::ClosedForm, &t, None).unwrap();
        assert!(!r.converged, "{spec}: {r:?}");
        assert_eq!(r.reason, Some(Failure::JointLimits), "{spec}: {r:?}");
        assert_within(&ik, &r, spec);
        // The reported errors are those of the returned q, measured by FK.
        let (pe, _) = pose_errors(&robot.fk(f, &r.q).unwrap(), &t);
        assert!((pe - r.position_error).abs() < 1e-12, "{spec}: {r:?}");
        assert!(ik.solve_all(&t, None).unwrap().is_empty());
    }
}

/// Position error (m) and the trace-based rotation angle (rad) between two poses, written
/// independently of the library's.
fn pose_errors(a: &Matrix4<f64>, b: &Matrix4<f64>) -> (f64, f64) {
    let dp = (0..3)
        .map(|i| (a[(i, 3)] - b[(i, 3)]).powi(2))
        .sum::<f64>()
        .sqrt();
    let tr: f64 = (0..3)
        .map(|i| (0..3).map(|k| a[(k, i)] * b[(k, i)]).sum::<f64>())
        .sum();
    (dp, (0.5 * (tr - 1.0)).clamp(-1.0, 1.0).acos())
}

/// A kinematics whose pose is the model's times a fixed offset `T * off` (or NaN): the
/// closed form constructs its candidates from the model, so only its FK check can tell that
/// they do not reproduce the target through this kinematics.
struct Offset(PoeKinematics, Option<Matrix4<f64>>);

impl Kinematics for Offset {
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn lower(&self) -> &[f64] {
        self.0.lower()
    }
    fn upper(&self) -> &[f64] {
        self.0.upper()
    }
    fn fk(&self, q: &[f64]) -> Matrix4<f64> {
        match self.1 {
            Some(off) => self.0.fk(q) * off,
            None => Matrix4::from_element(f64::NAN),
        }
    }
    fn fk_jacobian(&self, q: &[f64], j: &mut [[f64; 6]]) -> Matrix4<f64> {
        let t = self.0.fk_jacobian(q, j);
        match self.1 {
            Some(off) => t * off,
            None => Matrix4::from_element(f64::NAN),
        }
    }
}

#[test]
fn the_fk_check_rejects_candidates_the_kinematics_does_not_reproduce() {
    for (spec, frame) in SPECS {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let cf = ClosedForm::new(robot.model(), f).unwrap();
        let q0 = vec![0.0; robot.dof()];
        let kin = || robot.poe(f).unwrap().clone();
        // Rotation about the tool's z axis through its origin (position unchanged), and a
        // translation alone: each is seen by one half of the pose error only.
        let (s, c) = 1e-4f64.sin_cos();
        let mut rot = Matrix4::identity();
        rot[(0, 0)] = c;
        rot[(0, 1)] = -s;
        rot[(1, 0)] = s;
        rot[(1, 1)] = c;
        let mut shift = Matrix4::identity();
        shift[(1, 3)] = 1e-4;
        for q in [
            [0.3, -0.2, 0.12, 0.7, 0.4, 0.5],
            [-0.9, 0.5, 0.2, -2.0, -1.0, 1.2],
        ] {
            let q = pad(&robot, &q);
            let t = robot.fk(f, &q).unwrap();
            // The check itself passes the true kinematics.
            let r = cf.solve(&kin(), &t, &q0);
            assert!(r.converged, "{spec}: {r:?}");
            for (what, off) in [
                ("orientation", Some(rot)),
                ("position", Some(shift)),
                ("NaN", None),
            ] {
                let r = cf.solve(&Offset(kin(), off), &t, &q0);
                assert!(!r.converged, "{spec} {what}: {r:?}");
                assert!(r.reason.is_some(), "{spec} {what}: {r:?}");
                assert!(
                    cf.solve_all(&Offset(kin(), off), &t, &q0)
                        .solutions
                        .is_empty(),
                    "{spec} {what}"
                );
            }
        }
    }
}
