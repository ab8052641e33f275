//! Excitation trajectories: the Fourier series against an independent implementation and
//! finite differences, periodicity, the optimiser's result checked by dense sampling, the
//! condition number lowered, determinism, and the errors.

use std::f64::consts::PI;

use crate::common::*;
use nalgebra::DMatrix;
use poekin::dynamics::{BaseParameters, DynamicModel};
use poekin::excitation::{
    ExcitationError, Fourier, Limits, Options, check_limits, condition_number, optimise,
};
use poekin::sample::SplitMix64;

const PSM: &str = "psm-spec/psm-dynamics.toml";
/// Speed limits per PSM joint (rad/s, m/s for the insertion).
const PSM_VELOCITY: [f64; 7] = [1.5, 1.5, 0.2, 2.0, 2.0, 2.0, 2.0];

fn psm() -> (poekin::Robot, DynamicModel, BaseParameters) {
    let r = robot(PSM);
    let d = DynamicModel::new(r.model()).unwrap_or_else(|e| panic!("{e}"));
    let base = d.base_parameters(300, 1);
    (r, d, base)
}

fn random_fourier(n: usize, h: usize, f0: f64, seed: u64) -> Fourier {
    let mut rng = SplitMix64(seed);
    let mut u = || 2.0 * rng.next_f64() - 1.0;
    let q0 = (0..n).map(|_| u()).collect();
    let a = (0..n).map(|_| (0..h).map(|_| u()).collect()).collect();
    let b = (0..n).map(|_| (0..h).map(|_| u()).collect()).collect();
    Fourier::new(f0, q0, a, b).unwrap()
}

/// The paper's formula written out again, term by term, for the positions only.
fn position_by_formula(f: &Fourier, t: f64) -> Vec<f64> {
    (0..f.dof())
        .map(|i| {
            let mut q = f.q0()[i];
            for k in 1..=f.harmonics() {
                let w = 2.0 * PI * k as f64 * f.base_frequency();
                q += f.a()[i][k - 1] / w * (w * t).sin() - f.b()[i][k - 1] / w * (w * t).cos();
            }
            q
        })
        .collect()
}

#[test]
fn positions_match_the_formula_and_derivatives_match_finite_differences() {
    let f = random_fourier(4, 6, 0.18, 7);
    let h = 1e-4;
    for s in 0..50 {
        let t = 0.37 * s as f64 + 0.011;
        let (q, qd, qdd) = f.state(t);
        let formula = position_by_formula(&f, t);
        let p = |t: f64| f.state(t).0;
        let v = |t: f64| f.state(t).1;
        // Fourth-order central differences of the positions (truncation ~h^4 * |q^(5)|).
        let fd = |g: &dyn Fn(f64) -> Vec<f64>, i: usize| {
            (-g(t + 2.0 * h)[i] + 8.0 * g(t + h)[i] - 8.0 * g(t - h)[i] + g(t - 2.0 * h)[i])
                / (12.0 * h)
        };
        // Second derivative straight from the positions, without the velocities.
        let fd2 = |i: usize| {
            (-p(t + 2.0 * h)[i] + 16.0 * p(t + h)[i] - 30.0 * p(t)[i] + 16.0 * p(t - h)[i]
                - p(t - 2.0 * h)[i])
                / (12.0 * h * h)
        };
        for i in 0..4 {
            assert!((q[i] - formula[i]).abs() < 1e-12, "q[{i}] at t = {t}");
            assert!(
                (qd[i] - fd(&p, i)).abs() < 1e-8,
                "qd[{i}] at t = {t}: {} vs FD {}",
                qd[i],
                fd(&p, i)
            );
            assert!(
                (qdd[i] - fd(&v, i)).abs() < 1e-8,
                "qdd[{i}] at t = {t}: {} vs FD of qd {}",
                qdd[i],
                fd(&v, i)
            );
            assert!(
                (qdd[i] - fd2(i)).abs() < 1e-4,
                "qdd[{i}] at t = {t}: {} vs FD2 of q {}",
                qdd[i],
                fd2(i)
            );
        }
    }
}

#[test]
fn trajectory_is_periodic() {
    let f = random_fourier(3, 5, 0.25, 3);
    assert_eq!(f.period(), 4.0);
    for s in 0..20 {
        let t = 0.123 * s as f64;
        let (q, qd, qdd) = f.state(t);
        let (q2, qd2, qdd2) = f.state(t + f.period());
        let (q3, _, _) = f.state(t + 10.0 * f.period());
        // Against the unreduced formula, one period later.
        let formula = position_by_formula(&f, t + f.period());
        for i in 0..3 {
            assert!((q[i] - q2[i]).abs() < 1e-12);
            assert!((q[i] - q3[i]).abs() < 1e-12);
            assert!((qd[i] - qd2[i]).abs() < 1e-12);
            assert!((qdd[i] - qdd2[i]).abs() < 1e-11);
            assert!((q[i] - formula[i]).abs() < 1e-12);
        }
    }
}

#[test]
fn bounds_are_never_exceeded_and_are_reached_by_a_single_harmonic() {
    let f = random_fourier(3, 6, 0.18, 11);
    for i in 0..3 {
        let b = f.bounds(i);
        for s in 0..=4000 {
            let t = f.period() * s as f64 / 4000.0;
            let (q, qd, qdd) = f.state(t);
            assert!((q[i] - f.q0()[i]).abs() <= b.position + 1e-12);
            assert!(qd[i].abs() <= b.velocity + 1e-12);
            assert!(qdd[i].abs() <= b.acceleration + 1e-12);
        }
    }
    // One harmonic k = 2, a = 3, b = 4: amplitude 5 of the velocity, 5 / w of the position.
    let f = Fourier::new(0.5, vec![0.1], vec![vec![0.0, 3.0]], vec![vec![0.0, 4.0]]).unwrap();
    let w = 2.0 * PI * 2.0 * 0.5;
    let (mut qmax, mut vmax) = (0.0f64, 0.0f64);
    for s in 0..=100_000 {
        let (q, qd, _) = f.state(f.period() * s as f64 / 100_000.0);
        qmax = qmax.max((q[0] - 0.1).abs());
        vmax = vmax.max(qd[0].abs());
    }
    assert!((f.bounds(0).velocity - 5.0).abs() < 1e-12);
    assert!((f.bounds(0).position - 5.0 / w).abs() < 1e-12);
    assert!((vmax - 5.0).abs() < 1e-6, "{vmax}");
    assert!((qmax - 5.0 / w).abs() < 1e-6, "{qmax}");
}

#[test]
fn coefficients_round_trip_through_json() {
    let f = random_fourier(7, 6, 0.18, 5);
    let text = serde_json::to_string(&f).unwrap();
    let back: Fourier = serde_json::from_str(&text).unwrap();
    assert_eq!(back, f);
    let bad = text.replacen("\"f0\":0.18", "\"f0\":-1", 1);
    let e = serde_json::from_str::<Fourier>(&bad)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("base frequency f0 must be finite and > 0 Hz"),
        "{e}"
    );
}

/// The stacked, column-normalised base regressor's condition number, computed here through the
/// eigenvalues of the Gram matrix (a different route from the library's SVD).
fn condition_by_gram(d: &DynamicModel, base: &BaseParameters, f: &Fourier, samples: usize) -> f64 {
    let n = d.dof();
    let mut w = DMatrix::zeros(samples * n, base.len());
    for s in 0..samples {
        let t = f.period() * s as f64 / samples as f64;
        let (q, qd, qdd) = position_by_formula_state(f, t);
        let y = d.joint_torque_regressor(&q, &qd, &qdd).unwrap();
        w.rows_mut(s * n, n)
            .copy_from(&y.select_columns(&base.independent));
    }
    for mut c in w.column_iter_mut() {
        let norm = c.norm();
        c /= norm;
    }
    let ev = (w.transpose() * &w).symmetric_eigenvalues();
    (ev.max() / ev.min()).sqrt()
}

/// Positions, velocities, accelerations written out independently of the library.
fn position_by_formula_state(f: &Fourier, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = f.dof();
    let (mut q, mut qd, mut qdd) = (position_by_formula(f, t), vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        for k in 1..=f.harmonics() {
            let w = 2.0 * PI * k as f64 * f.base_frequency();
            let (a, b) = (f.a()[i][k - 1], f.b()[i][k - 1]);
            qd[i] += a * (w * t).cos() + b * (w * t).sin();
            qdd[i] += -a * w * (w * t).sin() + b * w * (w * t).cos();
        }
    }
    let _ = &mut q;
    (q, qd, qdd)
}

fn psm_limits(r: &poekin::Robot) -> Limits {
    Limits::from_model(r.model(), &PSM_VELOCITY, None).unwrap()
}

fn small_options(seed: u64) -> Options {
    Options {
        seed,
        random_starts: 8,
        evaluations: 250,
        ..Options::default()
    }
}

#[test]
fn optimised_psm_trajectory_is_within_limits_and_better_conditioned() {
    let (r, d, base) = psm();
    let limits = psm_limits(&r);
    let best = optimise(&d, &base, &limits, &small_options(1)).unwrap();
    eprintln!(
        "cond {} -> {} in {} evaluations ({})",
        best.condition_start, best.condition, best.evaluations, best.status
    );
    assert!(best.condition < best.condition_start);
    assert!(best.condition.is_finite());
    // The library's condition number agrees with the Gram route.
    let gram = condition_by_gram(&d, &base, &best.trajectory, best.samples);
    assert!(
        (gram - best.condition).abs() < 1e-6 * best.condition,
        "{gram} vs {}",
        best.condition
    );
    // Dense sampling by the test's own formula: 50 instants per period of the top harmonic.
    let f = &best.trajectory;
    let steps = 50 * 6 * 10;
    for s in 0..=steps {
        let t = f.period() * s as f64 / steps as f64;
        let (q, qd, _) = position_by_formula_state(f, t);
        for i in 0..7 {
            assert!(
                q[i] >= limits.lower[i] && q[i] <= limits.upper[i],
                "joint {i} at t = {t}: {} outside [{}, {}]",
                q[i],
                limits.lower[i],
                limits.upper[i]
            );
            assert!(
                qd[i].abs() <= limits.velocity[i],
                "joint {i} speed {}",
                qd[i]
            );
        }
    }
    // check_limits sees the same.
    for c in check_limits(f, &limits, steps) {
        assert!(
            c.position_margin >= 0.0 && c.velocity_margin >= 0.0,
            "{c:?}"
        );
    }
}

#[test]
fn optimiser_is_deterministic_and_the_seed_matters() {
    let (r, d, base) = psm();
    let limits = psm_limits(&r);
    let opts = Options {
        evaluations: 40,
        random_starts: 4,
        ..Options::default()
    };
    let a = optimise(&d, &base, &limits, &opts).unwrap();
    let b = optimise(&d, &base, &limits, &opts).unwrap();
    assert_eq!(a.trajectory, b.trajectory);
    assert_eq!(a.condition, b.condition);
    let c = optimise(&d, &base, &limits, &Options { seed: 2, ..opts }).unwrap();
    assert_ne!(a.trajectory, c.trajectory);
}

#[test]
fn acceleration_limits_are_respected() {
    let (r, d, base) = psm();
    let acc = [3.0; 7];
    let limits = Limits::from_model(r.model(), &PSM_VELOCITY, Some(&acc)).unwrap();
    let opts = Options {
        evaluations: 60,
        random_starts: 4,
        ..Options::default()
    };
    let best = optimise(&d, &base, &limits, &opts).unwrap();
    let f = &best.trajectory;
    for s in 0..=3000 {
        let (_, _, qdd) = position_by_formula_state(f, f.period() * s as f64 / 3000.0);
        for (i, a) in qdd.iter().enumerate() {
            assert!(a.abs() <= acc[i], "joint {i}: |qdd| = {a}");
        }
    }
}

#[test]
fn condition_number_of_a_motionless_trajectory_is_infinite() {
    let (_, d, base) = psm();
    let still = Fourier::new(
        0.18,
        vec![0.1; 7],
        vec![vec![0.0; 2]; 7],
        vec![vec![0.0; 2]; 7],
    )
    .unwrap();
    let c = condition_number(&d, &base, &still, 24).unwrap();
    assert!(c.is_infinite() || c > 1e12, "{c}");
}

#[test]
fn bad_inputs_are_clear_errors() {
    let (r, d, base) = psm();
    let limits = psm_limits(&r);
    let msg = |e: ExcitationError| e.to_string();
    let mut errors = Vec::new();
    errors.push(msg(optimise(
        &d,
        &base,
        &limits,
        &Options {
            harmonics: 0,
            ..Options::default()
        },
    )
    .unwrap_err()));
    for f0 in [0.0, -1.0, f64::NAN] {
        errors.push(msg(optimise(
            &d,
            &base,
            &limits,
            &Options {
                base_frequency: f0,
                ..Options::default()
            },
        )
        .unwrap_err()));
    }
    let mut bad = limits.clone();
    bad.upper[2] = bad.lower[2];
    errors.push(msg(
        optimise(&d, &base, &bad, &Options::default()).unwrap_err()
    ));
    let mut bad = limits.clone();
    bad.velocity[0] = 0.0;
    errors.push(msg(
        optimise(&d, &base, &bad, &Options::default()).unwrap_err()
    ));
    let mut bad = limits.clone();
    bad.lower[3] = f64::NEG_INFINITY;
    errors.push(msg(
        optimise(&d, &base, &bad, &Options::default()).unwrap_err()
    ));
    errors.push(msg(
        Limits::from_model(r.model(), &[1.0; 3], None).unwrap_err()
    ));
    errors.push(msg(Fourier::new(
        0.18,
        vec![0.0; 2],
        vec![vec![1.0]; 2],
        vec![vec![1.0, 2.0]; 2],
    )
    .unwrap_err()));
    let wrong = random_fourier(3, 2, 0.18, 1);
    errors.push(msg(condition_number(&d, &base, &wrong, 10).unwrap_err()));
    let plain = robot("psm-spec/psm-classic.toml");
    errors.push(msg(DynamicModel::new(plain.model())
        .map_err(ExcitationError::from)
        .unwrap_err()));
    insta::assert_snapshot!(errors.join("\n"));
}
