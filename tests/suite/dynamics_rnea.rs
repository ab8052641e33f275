//! Inverse dynamics, mass matrix, Coriolis and gravity terms of `poekin::dynamics` against
//! independent sources: a textbook closed form (planar 2R), a second implementation of the
//! Lagrangian form built here from the kinematic evaluator's body Jacobians and poses, finite
//! differences of it (Christoffel symbols, the potential's gradient) and energy balance along a
//! simulated motion.

use crate::common::*;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3};
use poekin::Robot;
use poekin::dynamics::DynamicModel;
use poekin::sample::SplitMix64;
use poekin_model::geometry::se3;

const PSM: &str = "psm-spec/psm-dynamics.toml";
const PLANAR: &str = "tests/fixtures/dynamics/planar_2r.toml";

fn load(spec: &str) -> (Robot, DynamicModel) {
    let r = robot(spec);
    let d = DynamicModel::new(r.model()).unwrap_or_else(|e| panic!("{e}"));
    (r, d)
}

/// A random state: q within the limits, qd and qdd in [-2, 2].
fn state(rng: &mut SplitMix64, d: &DynamicModel) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = d.dof();
    let (lo, hi) = d.limits();
    let mut q = vec![0.0; n];
    rng.fill_within(lo, hi, &mut q);
    let b = (vec![-2.0; n], vec![2.0; n]);
    let (mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n]);
    rng.fill_within(&b.0, &b.1, &mut qd);
    rng.fill_within(&b.0, &b.1, &mut qdd);
    (q, qd, qdd)
}

/// Spatial inertia about the frame origin, written out here from the spec's validated body
/// data (not from the library's parameter vector).
fn body_inertia(mass: f64, com: &Vector3<f64>, i_origin: &Matrix3<f64>) -> Matrix6<f64> {
    let s = se3::skew(&(com * mass));
    let mut g = Matrix6::zeros();
    g.fixed_view_mut::<3, 3>(0, 0).copy_from(i_origin);
    g.fixed_view_mut::<3, 3>(0, 3).copy_from(&s);
    g.fixed_view_mut::<3, 3>(3, 0).copy_from(&s.transpose());
    g.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * mass));
    g
}

/// The Lagrangian form, independently: `M = sum J_b^T G J_b` with the PoE evaluator's body
/// Jacobians, plus the armatures `I_a C C^T`.
fn mass_matrix_lagrange(r: &Robot, q: &[f64]) -> DMatrix<f64> {
    let m = r.model();
    let dynm = m.dynamics.as_ref().unwrap();
    let n = r.dof();
    let mut out = DMatrix::zeros(n, n);
    for b in &dynm.bodies {
        let j = r.jacobian_body(b.frame, q).unwrap();
        let g = body_inertia(b.mass, &b.com, &b.inertia_origin);
        out += j.transpose() * g * j;
    }
    for a in &dynm.axes {
        if let Some(ia) = a.armature {
            let c: DVector<f64> = DVector::from_fn(n, |k, _| {
                a.drive
                    .iter()
                    .filter(|g| g.joint == k)
                    .map(|g| g.gain)
                    .sum::<f64>()
            });
            out += &c * c.transpose() * ia;
        }
    }
    out
}

/// Potential energy, independently: `-g . (m p_com)` from the evaluator's poses, plus springs.
fn potential_lagrange(r: &Robot, q: &[f64]) -> f64 {
    let dynm = r.model().dynamics.as_ref().unwrap();
    let mut e = 0.0;
    for b in &dynm.bodies {
        let t = r.fk(b.frame, q).unwrap();
        let p = se3::rotation(&t) * b.com + se3::translation(&t);
        e -= b.mass * dynm.gravity.dot(&p);
    }
    for a in &dynm.axes {
        if let Some(s) = a.spring {
            let x: f64 = a.drive.iter().map(|g| g.gain * q[g.joint]).sum();
            e += 0.5 * s.stiffness * (x - s.rest).powi(2);
        }
    }
    e
}

fn kinetic_lagrange(r: &Robot, q: &[f64], qd: &[f64]) -> f64 {
    let v = DVector::from_column_slice(qd);
    0.5 * v.dot(&(mass_matrix_lagrange(r, q) * &v))
}

fn rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / a.amax().max(b.amax()).max(1.0)
}

#[test]
fn regressor_times_parameters_is_rnea() {
    for spec in [PSM, PLANAR] {
        let (_, d) = load(spec);
        let mut rng = SplitMix64(11);
        let mut worst = 0.0f64;
        for k in 0..200 {
            let (q, qd, qdd) = state(&mut rng, &d);
            // The shipped parameters, and arbitrary (non-physical) ones: tau is linear in pi.
            let model = if k % 2 == 0 {
                d.clone()
            } else {
                let pi = DVector::from_fn(d.parameters().len(), |_, _| 2.0 * rng.next_f64() - 1.0);
                d.with_parameters(&pi).unwrap()
            };
            let y = model.joint_torque_regressor(&q, &qd, &qdd).unwrap();
            let tau = model.rnea(&q, &qd, &qdd).unwrap();
            worst = worst.max(rel(&(y * model.parameters()), &tau));
        }
        assert!(worst < 1e-10, "{spec}: |Y pi - rnea| {worst:e}");
    }
}

#[test]
fn each_body_alone_matches_its_regressor_columns() {
    let (_, d) = load(PSM);
    let p = d.parameters().len();
    let mut rng = SplitMix64(5);
    for b in 0..d.num_bodies() {
        let mut pi = DVector::zeros(p);
        for k in 10 * b..10 * b + 10 {
            pi[k] = d.parameters()[k];
        }
        let only = d.with_parameters(&pi).unwrap();
        for _ in 0..20 {
            let (q, qd, qdd) = state(&mut rng, &d);
            let y = d.joint_torque_regressor(&q, &qd, &qdd).unwrap();
            let cols = y.columns(10 * b, 10) * pi.rows(10 * b, 10);
            let tau = only.rnea(&q, &qd, &qdd).unwrap();
            assert!(rel(&cols, &tau) < 1e-10, "body {b}: {:e}", rel(&cols, &tau));
        }
    }
}

#[test]
fn mass_matrix_is_spd_and_agrees_with_rnea_and_the_lagrangian_form() {
    for spec in [PSM, PLANAR] {
        let (r, d) = load(spec);
        let n = d.dof();
        let mut rng = SplitMix64(7);
        for _ in 0..100 {
            let (q, _, _) = state(&mut rng, &d);
            let z = vec![0.0; n];
            let m = d.mass_matrix(&q).unwrap();
            // Columns by the backward recursion: tau(q, 0, e_j) - tau(q, 0, 0) (gravity, spring
            // and constant friction cancel; nothing moves, so no velocity terms).
            let base = d.rnea(&q, &z, &z).unwrap();
            let m_rnea = DMatrix::from_fn(n, n, |i, j| {
                let mut e = z.clone();
                e[j] = 1.0;
                d.rnea(&q, &z, &e).unwrap()[i] - base[i]
            });
            let m_lag = mass_matrix_lagrange(&r, &q);
            let scale = m.amax();
            assert!(
                (&m - &m_rnea).amax() < 1e-11 * scale.max(1.0),
                "{spec}: M vs RNEA"
            );
            assert!(
                (&m - &m_lag).amax() < 1e-11 * scale.max(1.0),
                "{spec}: M vs J^T G J"
            );
            assert!((&m_rnea - m_rnea.transpose()).amax() < 1e-11 * scale.max(1.0));
            let eig = m.clone().symmetric_eigen().eigenvalues;
            assert!(eig.min() > 0.0, "{spec}: M not positive definite: {eig}");
            assert!(m.cholesky().is_some());
        }
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential() {
    for spec in [PSM, PLANAR] {
        let (r, d) = load(spec);
        let mut rng = SplitMix64(9);
        for _ in 0..50 {
            let (q, _, _) = state(&mut rng, &d);
            let g = d.gravity(&q).unwrap() + d.spring_forces(&q).unwrap();
            let h = 1e-6;
            let fd = DVector::from_fn(d.dof(), |k, _| {
                let (mut a, mut b) = (q.clone(), q.clone());
                a[k] += h;
                b[k] -= h;
                (potential_lagrange(&r, &a) - potential_lagrange(&r, &b)) / (2.0 * h)
            });
            assert!(rel(&g, &fd) < 1e-8, "{spec}: {:e}", rel(&g, &fd));
            let pe = d.potential_energy(&q).unwrap();
            assert!((pe - potential_lagrange(&r, &q)).abs() < 1e-12 * pe.abs().max(1.0));
        }
    }
}

/// `c = C(q, qd) qd` with the Christoffel symbols of the independent `M(q)` by central
/// differences, on the PSM (the parallelogram's dependent links and the counterweight carry
/// mass) and on the planar arm.
#[test]
fn coriolis_matches_christoffel_symbols_of_the_lagrangian_mass_matrix() {
    for spec in [PSM, PLANAR] {
        let (r, d) = load(spec);
        let n = d.dof();
        let mut rng = SplitMix64(13);
        for _ in 0..20 {
            let (q, qd, _) = state(&mut rng, &d);
            let h = 1e-6;
            let dm: Vec<DMatrix<f64>> = (0..n)
                .map(|k| {
                    let (mut a, mut b) = (q.clone(), q.clone());
                    a[k] += h;
                    b[k] -= h;
                    (mass_matrix_lagrange(&r, &a) - mass_matrix_lagrange(&r, &b)) / (2.0 * h)
                })
                .collect();
            let c = DVector::from_fn(n, |i, _| {
                let mut s = 0.0;
                for j in 0..n {
                    for k in 0..n {
                        let gamma = 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]);
                        s += gamma * qd[j] * qd[k];
                    }
                }
                s
            });
            let ours = d.coriolis(&q, &qd).unwrap();
            assert!(
                rel(&ours, &c) < 1e-7,
                "{spec}: {:e}\n{ours}\n{c}",
                rel(&ours, &c)
            );
        }
    }
}

#[test]
fn rnea_is_the_sum_of_its_terms() {
    let (_, d) = load(PSM);
    let mut rng = SplitMix64(17);
    for _ in 0..50 {
        let (q, qd, qdd) = state(&mut rng, &d);
        let sum = d.mass_matrix(&q).unwrap() * DVector::from_column_slice(&qdd)
            + d.coriolis(&q, &qd).unwrap()
            + d.gravity(&q).unwrap()
            + d.spring_forces(&q).unwrap()
            + d.friction(&qd).unwrap();
        let tau = d.rnea(&q, &qd, &qdd).unwrap();
        assert!(rel(&sum, &tau) < 1e-11, "{:e}", rel(&sum, &tau));
    }
}

/// Spong, Hutchinson & Vidyasagar, "Robot Modeling and Control" (2006), eq. 7.87-7.89 for the
/// planar elbow arm, with the fixture's numbers.
#[test]
fn planar_arm_matches_the_textbook_closed_form() {
    let (_, d) = load(PLANAR);
    let (m1, m2, l1, lc1, lc2, i1, i2, g) = (1.3, 0.8, 0.7, 0.3, 0.25, 0.052, 0.031, 9.81);
    let mut rng = SplitMix64(19);
    for _ in 0..200 {
        let (q, qd, qdd) = state(&mut rng, &d);
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let d11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2;
        let d12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let d22 = m2 * lc2 * lc2 + i2;
        let h = -m2 * l1 * lc2 * s2;
        let g1 = (m1 * lc1 + m2 * l1) * g * q[0].cos() + m2 * lc2 * g * (q[0] + q[1]).cos();
        let g2 = m2 * lc2 * g * (q[0] + q[1]).cos();
        let tau1 = d11 * qdd[0] + d12 * qdd[1] + h * qd[1] * qd[1] + 2.0 * h * qd[0] * qd[1] + g1;
        let tau2 = d12 * qdd[0] + d22 * qdd[1] - h * qd[0] * qd[0] + g2;
        let ours = d.rnea(&q, &qd, &qdd).unwrap();
        let want = DVector::from_vec(vec![tau1, tau2]);
        assert!(rel(&ours, &want) < 1e-12, "{ours} vs {want}");
        let m = d.mass_matrix(&q).unwrap();
        let mw = DMatrix::from_row_slice(2, 2, &[d11, d12, d12, d22]);
        assert!((m - mw).amax() < 1e-12);
    }
}

/// Frictionless motion under a smooth input torque, RK4: the change of kinetic plus potential
/// energy equals the work `int qd . tau dt`, with both energies from the independent
/// Lagrangian form.
#[test]
fn energy_balance_along_a_simulated_motion() {
    for spec in [PSM, PLANAR] {
        let (r, d0) = load(spec);
        // Friction off (it dissipates): every fc, fv, fo to zero.
        let mut pi = d0.parameters().clone();
        for (k, name) in d0.parameter_names().iter().enumerate() {
            if name.ends_with(".fc") || name.ends_with(".fv") || name.ends_with(".fo") {
                pi[k] = 0.0;
            }
        }
        let d = d0.with_parameters(&pi).unwrap();
        let n = d.dof();
        let (lo, hi) = d.limits();
        let q0: Vec<f64> = lo
            .iter()
            .zip(hi)
            .map(|(l, h)| 0.5 * (l + h) + 0.1 * (h - l))
            .collect();
        // Input torque scaled to each joint's inertia so that every joint moves visibly.
        let m0 = d.mass_matrix(&q0).unwrap();
        let amp: Vec<f64> = (0..n).map(|k| 2.0 * m0[(k, k)]).collect();
        let tau = |t: f64| -> DVector<f64> {
            DVector::from_fn(n, |k, _| amp[k] * (1.3 * t + 0.7 * k as f64).sin())
        };
        // State [q; qd; work].
        let f = |t: f64, x: &DVector<f64>| -> DVector<f64> {
            let q: Vec<f64> = x.rows(0, n).iter().copied().collect();
            let qd: Vec<f64> = x.rows(n, n).iter().copied().collect();
            let u = tau(t);
            let rhs = &u
                - d.coriolis(&q, &qd).unwrap()
                - d.gravity(&q).unwrap()
                - d.spring_forces(&q).unwrap();
            let qdd = d.mass_matrix(&q).unwrap().cholesky().unwrap().solve(&rhs);
            let mut dx = DVector::zeros(2 * n + 1);
            dx.rows_mut(0, n).copy_from(&x.rows(n, n));
            dx.rows_mut(n, n).copy_from(&qdd);
            dx[2 * n] = x.rows(n, n).dot(&u);
            dx
        };
        let mut x = DVector::zeros(2 * n + 1);
        x.rows_mut(0, n).copy_from(&DVector::from_column_slice(&q0));
        let energy = |x: &DVector<f64>| {
            let q: Vec<f64> = x.rows(0, n).iter().copied().collect();
            let qd: Vec<f64> = x.rows(n, n).iter().copied().collect();
            kinetic_lagrange(&r, &q, &qd) + potential_lagrange(&r, &q)
        };
        let e0 = energy(&x);
        let dt = 1e-3;
        let mut worst = 0.0f64;
        let mut scale = 0.0f64;
        for step in 0..500 {
            let t = step as f64 * dt;
            let k1 = f(t, &x);
            let k2 = f(t + dt / 2.0, &(&x + &k1 * (dt / 2.0)));
            let k3 = f(t + dt / 2.0, &(&x + &k2 * (dt / 2.0)));
            let k4 = f(t + dt, &(&x + &k3 * dt));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
            let gap = energy(&x) - e0 - x[2 * n];
            worst = worst.max(gap.abs());
            scale = scale.max(x[2 * n].abs());
            // Our own energies agree with the independent ones along the way.
            let q: Vec<f64> = x.rows(0, n).iter().copied().collect();
            let qd: Vec<f64> = x.rows(n, n).iter().copied().collect();
            let ours = d.kinetic_energy(&q, &qd).unwrap() + d.potential_energy(&q).unwrap();
            assert!((ours - energy(&x)).abs() < 1e-10 * ours.abs().max(1.0));
        }
        assert!(scale > 1e-3, "{spec}: the input did no work ({scale:e} J)");
        assert!(
            worst < 1e-8 * scale.max(1.0),
            "{spec}: energy gap {worst:e} J, work {scale:e} J"
        );
        eprintln!("{spec}: energy balance gap {worst:e} J over work up to {scale:e} J");
    }
}

#[test]
fn bad_inputs_are_errors() {
    let (_, d) = load(PSM);
    let q = vec![0.0; 7];
    let e = d.rnea(&q[..6], &q, &q).unwrap_err().to_string();
    assert!(e.starts_with("q: wrong number of joint values"), "{e}");
    let mut bad = q.clone();
    bad[2] = f64::NAN;
    let e = d.rnea(&q, &bad, &q).unwrap_err().to_string();
    assert!(
        e.starts_with("qd: joint value q[2] (insertion) is not finite"),
        "{e}"
    );
    let e = d
        .with_parameters(&DVector::zeros(3))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("3 entries") && e.contains("115 parameters"),
        "{e}"
    );
    let kin = robot("psm-spec/psm.toml");
    let e = DynamicModel::new(kin.model()).unwrap_err().to_string();
    assert_eq!(e, "spec of psm has no [dynamics] section");
}
