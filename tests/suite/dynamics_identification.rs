//! Synthetic ground truth: the PSM model of `psm-spec/psm-dynamics.toml` with its (known,
//! illustrative) parameters, driven along the reference paper's kind of excitation trajectory
//! (a 6-harmonic Fourier series per joint, f0 = 0.18 Hz, sampled at 200 Hz over one period),
//! gives joint torques by inverse dynamics; least squares on the base regressor recovers the
//! base parameters, exactly without noise and within the statistical bound with noise.
//!
//! Methods: OLS (stacked base regressor against stacked torques) and the paper's WLS (each
//! joint's rows divided by its torque range). The least-squares solves are written here
//! (nalgebra SVD), independent of the library.

use crate::common::*;
use nalgebra::{DMatrix, DVector};
use poekin::dynamics::{BaseParameters, DynamicModel};
use poekin::sample::SplitMix64;

const F0: f64 = 0.18; // Hz
const HARMONICS: usize = 6;
const RATE: f64 = 200.0; // Hz

struct Data {
    w: DMatrix<f64>,
    tau: DVector<f64>,
    base: BaseParameters,
    truth: DVector<f64>,
    n: usize,
}

/// q, qd, qdd of `q_i(t) = q0_i + sum_k a_ik/w_k sin(w_k t) - b_ik/w_k cos(w_k t)`.
fn excitation(a: &DMatrix<f64>, b: &DMatrix<f64>, q0: &[f64], t: f64) -> [Vec<f64>; 3] {
    let n = q0.len();
    let (mut q, mut qd, mut qdd) = (q0.to_vec(), vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        for k in 0..HARMONICS {
            let w = 2.0 * std::f64::consts::PI * (k + 1) as f64 * F0;
            let (s, c) = (w * t).sin_cos();
            q[i] += a[(i, k)] / w * s - b[(i, k)] / w * c;
            qd[i] += a[(i, k)] * c + b[(i, k)] * s;
            qdd[i] += -a[(i, k)] * w * s + b[(i, k)] * w * c;
        }
    }
    [q, qd, qdd]
}

fn data() -> Data {
    let d = DynamicModel::new(robot("psm-spec/psm-dynamics.toml").model()).unwrap();
    let n = d.dof();
    let base = d.base_parameters(300, 1);
    let (lo, hi) = d.limits();
    let mut rng = SplitMix64(2019);
    // Amplitudes: the series stays within 40 % of each joint's half range around its centre
    // (sum over k of (|a| + |b|) / w_k <= 0.4 (hi - lo) / 2).
    let mut a = DMatrix::zeros(n, HARMONICS);
    let mut b = DMatrix::zeros(n, HARMONICS);
    for i in 0..n {
        let budget = 0.4 * (hi[i] - lo[i]) / 2.0;
        for k in 0..HARMONICS {
            let w = 2.0 * std::f64::consts::PI * (k + 1) as f64 * F0;
            a[(i, k)] = budget * w / (2.0 * HARMONICS as f64) * (2.0 * rng.next_f64() - 1.0);
            b[(i, k)] = budget * w / (2.0 * HARMONICS as f64) * (2.0 * rng.next_f64() - 1.0);
        }
    }
    let q0: Vec<f64> = (0..n).map(|i| 0.5 * (lo[i] + hi[i])).collect();
    let samples = (RATE / F0).round() as usize; // one period
    let mut rows = Vec::new();
    let mut tau = Vec::new();
    for s in 0..samples {
        let [q, qd, qdd] = excitation(&a, &b, &q0, s as f64 / RATE);
        for i in 0..n {
            assert!(
                q[i] >= lo[i] && q[i] <= hi[i],
                "excitation leaves the limits"
            );
        }
        let y = d.joint_torque_regressor(&q, &qd, &qdd).unwrap();
        rows.push(base.base_regressor(&y));
        tau.extend(d.rnea(&q, &qd, &qdd).unwrap().iter());
    }
    let mut w = DMatrix::zeros(samples * n, base.len());
    for (s, r) in rows.iter().enumerate() {
        w.rows_mut(s * n, n).copy_from(r);
    }
    let truth = base.project(d.parameters());
    Data {
        w,
        tau: DVector::from_vec(tau),
        base,
        truth,
        n,
    }
}

/// Weighted least squares `argmin |D (W x - tau)|`, and for independent noise of standard
/// deviation `sigma` per row the distribution of its error `e = x - truth`: the Mahalanobis
/// distance `e^T Cov^-1 e` and each parameter's standard deviation. Computed through the SVD
/// `D W C^-1 = U S V^T` (`C` the column norms; `S V^T C e = U^T D noise`, covariance
/// `C_z = U^T D Sigma D U`), never through `(W^T W)^-1`: `W` has a condition number near 1e8 in
/// the parameters' units, and the normal equations would square it.
fn fit(
    w: &DMatrix<f64>,
    tau: &DVector<f64>,
    weight: &[f64],
    sigma: &[f64],
    truth: &DVector<f64>,
) -> (DVector<f64>, f64, DVector<f64>) {
    // Columns equilibrated to unit norm (the solution is scaled back): the parameters' units
    // alone give W a condition number near 1e8.
    let cs: Vec<f64> = (0..w.ncols())
        .map(|c| {
            (0..w.nrows())
                .map(|r| (w[(r, c)] * weight[r]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let dw = DMatrix::from_fn(w.nrows(), w.ncols(), |r, c| w[(r, c)] * weight[r] / cs[c]);
    let dt = DVector::from_fn(tau.len(), |r, _| tau[r] * weight[r]);
    let svd = dw.svd(true, true);
    let y = svd.solve(&dt, 0.0).unwrap();
    let x = DVector::from_fn(y.len(), |i, _| y[i] / cs[i]);
    let e_scaled = DVector::from_fn(y.len(), |i, _| (x[i] - truth[i]) * cs[i]);
    let (u, vt, s) = (svd.u.unwrap(), svd.v_t.unwrap(), svd.singular_values);
    let var = DVector::from_fn(w.nrows(), |r, _| (weight[r] * sigma[r]).powi(2));
    let cz = u.transpose() * DMatrix::from_fn(u.nrows(), u.ncols(), |r, c| u[(r, c)] * var[r]);
    let z = DVector::from_fn(s.len(), |i, _| s[i]).component_mul(&(&vt * e_scaled));
    let d2 = match cz.clone().cholesky() {
        Some(c) => z.dot(&c.solve(&z)),
        None => f64::INFINITY, // noise-free: no distribution
    };
    // Cov = V S^-1 C_z S^-1 V^T.
    let vs = DMatrix::from_fn(vt.ncols(), vt.nrows(), |i, k| vt[(k, i)] / s[k]);
    let cov = &vs * cz * vs.transpose();
    let sd = DVector::from_fn(cov.nrows(), |i, _| cov[(i, i)].sqrt() / cs[i]);
    (x, d2, sd)
}

fn weights(d: &Data, wls: bool) -> Vec<f64> {
    let rows = d.tau.len();
    if !wls {
        return vec![1.0; rows];
    }
    // The paper's WLS: joint i's rows divided by max tau_i - min tau_i over the data.
    let range: Vec<f64> = (0..d.n)
        .map(|i| {
            let v: Vec<f64> = (i..rows).step_by(d.n).map(|r| d.tau[r]).collect();
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        })
        .collect();
    (0..rows).map(|r| 1.0 / range[r % d.n]).collect()
}

#[test]
fn noise_free_torques_give_the_base_parameters_exactly() {
    let d = data();
    let s = d.w.clone().singular_values();
    eprintln!(
        "{} samples x {} joints, {} base parameters, cond(W_b) = {:.3e}",
        d.tau.len() / d.n,
        d.n,
        d.base.len(),
        s.max() / s.min()
    );
    for wls in [false, true] {
        let (x, _, _) = fit(
            &d.w,
            &d.tau,
            &weights(&d, wls),
            &vec![0.0; d.tau.len()],
            &d.truth,
        );
        let err = (&x - &d.truth).norm() / d.truth.norm();
        eprintln!(
            "{}: |pi_b - truth| / |truth| = {err:.3e}",
            if wls { "WLS" } else { "OLS" }
        );
        assert!(err < 1e-8, "{err:e}");
        // Per parameter, relative to its own size (a floor of 1e-3 of the largest for the
        // parameters that are zero in the truth, such as L_23.my). The trajectory is random,
        // not optimised for the condition number as in the paper, and the least excited
        // parameter (L_23.my, seen at 4e-7) carries the rounding of the whole fit: bound 1e-6.
        let floor = 1e-3 * d.truth.amax();
        let worst = (0..x.len())
            .map(|i| (x[i] - d.truth[i]).abs() / d.truth[i].abs().max(floor))
            .fold(0.0, f64::max);
        let (arg, _) = (0..x.len())
            .map(|i| (i, (x[i] - d.truth[i]).abs() / d.truth[i].abs().max(floor)))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        eprintln!(
            "  worst per-parameter relative error {worst:.3e} ({}: {} vs {})",
            d.base.names[arg], x[arg], d.truth[arg]
        );
        assert!(worst < 1e-6, "{worst:e}");
    }
}

#[test]
fn noisy_torques_give_the_base_parameters_within_the_statistical_bound() {
    let d = data();
    let rows = d.tau.len();
    // Gaussian noise (Box-Muller on the seeded generator), per joint 2 % of its RMS torque.
    let rms: Vec<f64> = (0..d.n)
        .map(|i| {
            let v: Vec<f64> = (i..rows)
                .step_by(d.n)
                .map(|r| d.tau[r] * d.tau[r])
                .collect();
            (v.iter().sum::<f64>() / v.len() as f64).sqrt()
        })
        .collect();
    let sigma: Vec<f64> = (0..rows).map(|r| 0.02 * rms[r % d.n]).collect();
    let mut rng = SplitMix64(77);
    let noisy = DVector::from_fn(rows, |r, _| {
        let (u1, u2) = (1.0 - rng.next_f64(), rng.next_f64());
        let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
        d.tau[r] + sigma[r] * z
    });
    let p = d.base.len();
    for wls in [false, true] {
        let (x, d2, sd) = fit(&d.w, &noisy, &weights(&d, wls), &sigma, &d.truth);
        let e = &x - &d.truth;
        // With Gaussian noise the Mahalanobis distance e^T Cov^-1 e is chi-square with p
        // degrees of freedom: mean p = 49, sd sqrt(2p) = 9.9. Bound: p + 6 sd (tail < 1e-6).
        let bound = p as f64 + 6.0 * (2.0 * p as f64).sqrt();
        // And every parameter within 5 of its own standard deviations.
        let worst = (0..p).map(|i| e[i].abs() / sd[i]).fold(0.0, f64::max);
        eprintln!(
            "{}: chi2 = {d2:.1} (bound {bound:.1}, {p} dof), worst |error| / sd = {worst:.2}",
            if wls { "WLS" } else { "OLS" }
        );
        assert!(d2 < bound, "chi2 {d2} >= {bound}");
        assert!(worst < 5.0, "{worst}");
        // The bound is not vacuous: the estimate moved with the noise.
        assert!(e.norm() > 0.0 && d2 > 1.0);
    }
}
