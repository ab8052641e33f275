//! The scores and uncertainties identification reports, against independent computations:
//! the standard deviations of the least-squares base parameters against the spread of the
//! estimates over many noise realisations (Monte Carlo), and the normalised RMS error against
//! its definition applied to the predictions.

use crate::identify_support::*;
use poekin::identify::{Stacked, Trajectory, least_squares, normalised_rms, relative_rms};
use poekin::sample::SplitMix64;

#[test]
fn least_squares_standard_deviations_match_the_spread_of_the_estimates() {
    let (_, d) = psm();
    let run = simulate(&d, &Excitation::new(&d, 2019, 0.4), 1.0 / F0);
    let exact = Stacked::new(
        &d,
        &Trajectory {
            source: "exact".into(),
            q: run.q.clone(),
            qd: run.qd.clone(),
            qdd: run.qdd.clone(),
            tau: run.tau.clone(),
        },
    )
    .unwrap();
    let base = d.base_parameters(300, 1);
    // One noise level for every row, the model OLS's covariance assumes (a per-joint level
    // makes its pooled variance an overestimate for the quietly measured joints).
    let r = rms(&run);
    let sigma = 0.01 * r.iter().sum::<f64>() / r.len() as f64;
    let realisations = 60;
    let mut noise = Noise(SplitMix64(77));
    let mut estimates = Vec::new();
    let mut predicted = vec![0.0; base.len()];
    for _ in 0..realisations {
        let mut data = exact.clone();
        for x in data.tau.iter_mut() {
            *x += sigma * noise.gauss();
        }
        let fit = least_squares(&data, &base, &[1.0; 7]).unwrap();
        for (p, s) in predicted.iter_mut().zip(fit.std.iter()) {
            *p += s / realisations as f64;
        }
        estimates.push(fit.params);
    }
    // 60 realisations estimate each std to about 9 %: the median within 15 %, every one
    // within a factor 1.5.
    let mut ratios = Vec::new();
    for i in 0..base.len() {
        let mean = estimates.iter().map(|e| e[i]).sum::<f64>() / realisations as f64;
        let var = estimates.iter().map(|e| (e[i] - mean).powi(2)).sum::<f64>()
            / (realisations - 1) as f64;
        ratios.push(predicted[i] / var.sqrt());
    }
    let median = {
        let mut r = ratios.clone();
        r.sort_by(f64::total_cmp);
        r[r.len() / 2]
    };
    eprintln!(
        "predicted / empirical std: median {median:.3}, range {:?}",
        (
            ratios.iter().copied().fold(f64::INFINITY, f64::min),
            ratios.iter().copied().fold(0.0, f64::max)
        )
    );
    assert!((0.85..1.15).contains(&median), "median ratio {median}");
    assert!(
        ratios.iter().all(|&x| (0.67..1.5).contains(&x)),
        "{ratios:?}"
    );
}

#[test]
fn normalised_rms_is_the_rms_error_over_the_torque_range() {
    let measured = nalgebra::DVector::from_vec(vec![1.0, 10.0, 3.0, 20.0, -1.0, 30.0]);
    let predicted = nalgebra::DVector::from_vec(vec![1.5, 10.0, 3.0, 19.0, -1.0, 31.0]);
    let got = normalised_rms(&measured, &predicted, 2);
    // Joint 0: errors 0.5, 0, 0 over a range 4; joint 1: 0, 1, 1 over a range 20.
    let want = [(0.25f64 / 3.0).sqrt() / 4.0, (2.0f64 / 3.0).sqrt() / 20.0];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-15, "{g} vs {w}");
    }
    assert_eq!(normalised_rms(&measured, &measured, 2), [0.0, 0.0]);
    // And the relative RMS of the same data, for contrast: normalised by the signal's size.
    let rel = relative_rms(&measured, &predicted, 2);
    assert!((rel[0] - (0.25f64 / 11.0).sqrt()).abs() < 1e-15);
}
