//! The whole excitation job (`poekin::excitation::design`, what `poekin excite` and
//! `poekin.excite` run): the same trajectory as the optimiser called directly, given
//! coefficients evaluated by the functions it composes, the report's numbers from the checks,
//! and the measured-space samples against the coupling matrix applied by hand.

use crate::common::*;
use nalgebra::DVector;
use poekin::dynamics::DynamicModel;
use poekin::excitation::{
    CHECK_PER_HARMONIC, ExcitationError, Fourier, Limits, Options, Request, check_limits,
    condition_number, design, optimise, sample,
};

const PSM: &str = "psm-spec/psm-dynamics.toml";

fn small_options() -> Options {
    Options {
        harmonics: 2,
        evaluations: 20,
        random_starts: 2,
        seed: 7,
        ..Options::default()
    }
}

#[test]
fn design_is_the_optimiser_with_the_commands_defaults() {
    let r = robot(PSM);
    let model = r.model();
    let request = Request {
        options: small_options(),
        ..Request::default()
    };
    let got = design(model, &request).unwrap();
    // The CLI's defaults, spelled out: 1.5 rad/s revolute, 0.2 m/s prismatic where the spec
    // gives no velocity.
    let velocity: Vec<f64> = model
        .joints
        .iter()
        .map(|j| match j.kind {
            poekin_model::spec::JointKind::Revolute => 1.5,
            poekin_model::spec::JointKind::Prismatic => 0.2,
        })
        .collect();
    let limits = Limits::from_model(model, &velocity, None).unwrap();
    let d = DynamicModel::new(model).unwrap();
    let base = d.base_parameters(300, 1);
    let best = optimise(&d, &base, &limits, &request.options).unwrap();
    assert_eq!(got.trajectory, best.trajectory);
    assert_eq!(got.condition, best.condition);
    assert_eq!(got.condition_start, Some(best.condition_start));
    assert_eq!(got.limits, limits);
    assert_eq!(got.base_parameters, base.len());
    let steps = CHECK_PER_HARMONIC * 2;
    assert_eq!(got.checks, check_limits(&best.trajectory, &limits, steps));
    assert_eq!(got.checked_at, steps + 1);
    let within = got
        .checks
        .iter()
        .all(|c| c.position_margin >= 0.0 && c.velocity_margin >= 0.0);
    assert_eq!(got.within_limits, within);
    let report = got.report();
    assert_eq!(report.joints.len(), model.joints.len());
    for (j, (c, joint)) in report
        .joints
        .iter()
        .zip(got.checks.iter().zip(&model.joints))
    {
        assert_eq!(j.name, joint.name);
        assert_eq!((j.min, j.max, j.max_speed), (c.min, c.max, c.max_speed));
        assert_eq!((j.lower, j.upper), (joint.lower, joint.upper));
    }
    assert_eq!(report.coefficients, best.trajectory);
    assert_eq!((report.seed, report.random_starts), (7, 2));
}

#[test]
fn given_coefficients_are_evaluated_not_optimised() {
    let r = robot(PSM);
    let model = r.model();
    let n = model.joints.len();
    let mid: Vec<f64> = model
        .joints
        .iter()
        .map(|j| 0.5 * (j.lower + j.upper))
        .collect();
    let f = Fourier::new(
        0.2,
        mid,
        (0..n).map(|i| vec![0.01 * (i + 1) as f64, 0.005]).collect(),
        (0..n).map(|_| vec![0.002, -0.003]).collect(),
    )
    .unwrap();
    let request = Request {
        options: Options {
            samples: Some(30),
            ..Options::default()
        },
        acceleration: Some(vec![1e-6; n]),
        coefficients: Some((f.clone(), "given".into())),
        ..Request::default()
    };
    let got = design(model, &request).unwrap();
    let d = DynamicModel::new(model).unwrap();
    let base = d.base_parameters(300, 1);
    assert_eq!(got.trajectory, f);
    assert_eq!(got.condition, condition_number(&d, &base, &f, 30).unwrap());
    assert_eq!((got.condition_start, got.evaluations), (None, 0));
    assert_eq!(got.status, "given");
    // An acceleration limit of 1e-6 is crossed by any motion: reported, not hidden.
    assert!(!got.within_limits);
    let wrong = Fourier::new(0.2, vec![0.0; 2], vec![vec![0.0]; 2], vec![vec![0.0]; 2]).unwrap();
    let bad = Request {
        coefficients: Some((wrong, "given".into())),
        ..Request::default()
    };
    match design(model, &bad) {
        Err(ExcitationError::Coefficients(m)) => {
            assert!(m.contains("2 joints") && m.contains("has 7"), "{m}")
        }
        other => panic!("expected a coefficients error, got {other:?}"),
    }
}

#[test]
fn samples_in_the_measured_space_are_the_coupling_applied_to_the_model_space() {
    let r = robot(PSM);
    let model = r.model();
    let d = DynamicModel::new(model).unwrap();
    let c = d.coupling().expect("psm-dynamics.toml has a coupling");
    let n = model.joints.len();
    let mid: Vec<f64> = model
        .joints
        .iter()
        .map(|j| 0.5 * (j.lower + j.upper))
        .collect();
    let f = Fourier::new(
        0.17,
        mid,
        (0..n)
            .map(|i| vec![0.02 * (i + 1) as f64, -0.01, 0.004])
            .collect(),
        (0..n)
            .map(|i| vec![0.003, 0.001 * i as f64, -0.002])
            .collect(),
    )
    .unwrap();
    let times = [0.0, 0.3, 1.7, 4.2];
    let [q, qd, qdd] = sample(&f, None, &times);
    let [mq, mqd, mqdd] = sample(&f, Some(c), &times);
    for (k, &t) in times.iter().enumerate() {
        let (eq, eqd, eqdd) = f.state(t);
        let rows = k * n..(k + 1) * n;
        assert_eq!(&q[rows.clone()], eq.as_slice());
        assert_eq!(&qd[rows.clone()], eqd.as_slice());
        assert_eq!(&qdd[rows.clone()], eqdd.as_slice());
        for (model_space, measured) in [(&eq, &mq), (&eqd, &mqd), (&eqdd, &mqdd)] {
            let sub =
                DVector::from_iterator(c.joints.len(), c.joints.iter().map(|&j| model_space[j]));
            let mapped = &c.matrix * sub;
            for j in 0..n {
                let want = match c.joints.iter().position(|&cj| cj == j) {
                    Some(r) => mapped[r],
                    None => model_space[j],
                };
                let got = measured[k * n + j];
                assert!(
                    (got - want).abs() <= 1e-15 * (1.0 + want.abs()),
                    "{got} vs {want}"
                );
            }
        }
    }
}

/// `at_rest`: every joint at zero velocity and acceleration at t = 0 and at the period's end,
/// by construction, while the optimiser still improves the conditioning within the limits.
#[test]
fn at_rest_trajectories_start_and_end_at_rest() {
    let r = robot(PSM);
    let model = r.model();
    let request = Request {
        options: Options {
            harmonics: 3,
            evaluations: 40,
            random_starts: 3,
            at_rest: true,
            ..Options::default()
        },
        ..Request::default()
    };
    let got = design(model, &request).unwrap();
    let f = &got.trajectory;
    for t in [0.0, f.period(), 3.0 * f.period()] {
        let (_, qd, qdd) = f.state(t);
        for i in 0..f.dof() {
            assert!(
                qd[i].abs() < 1e-12 && qdd[i].abs() < 1e-12,
                "joint {i} at {t}: {} {}",
                qd[i],
                qdd[i]
            );
        }
    }
    // It moves, and the positions at both ends agree.
    let (q0, _, _) = f.state(0.0);
    let (q1, _, _) = f.state(f.period());
    for i in 0..f.dof() {
        assert!((q0[i] - q1[i]).abs() < 1e-12);
    }
    assert!(
        got.checks.iter().all(|c| c.max_speed > 1e-3),
        "every joint moves"
    );
    assert!(got.within_limits);
    assert!(got.condition <= got.condition_start.unwrap());
    assert!(got.report().at_rest);
    let one = Request {
        options: Options {
            harmonics: 1,
            at_rest: true,
            ..Options::default()
        },
        ..Request::default()
    };
    match design(model, &one) {
        Err(ExcitationError::Option {
            option: "at_rest",
            problem,
        }) => {
            assert!(problem.contains("at least 2 harmonics"), "{problem}")
        }
        other => panic!("expected the at_rest option error, got {other:?}"),
    }
}
