//! Identification against synthetic ground truth (tests/identify_support): the PSM of
//! psm-spec/psm-dynamics.toml with known parameters along a Fourier excitation at 200 Hz.

use crate::identify_support::*;
use nalgebra::DVector;
use poekin::identify::{
    Butterworth, ColumnMap, ConsistentOptions, Preprocess, Stacked, TorqueFilter, Trajectory,
    consistent_fit, default_bounds, derivative, least_squares, parse_csv, preprocess, relative_rms,
    stack, verify, wls_weights,
};

fn exact_trajectory(run: &Run) -> Trajectory {
    Trajectory {
        source: "exact".into(),
        q: run.q.clone(),
        qd: run.qd.clone(),
        qdd: run.qdd.clone(),
        tau: run.tau.clone(),
    }
}

#[test]
fn ols_and_wls_recover_the_base_parameters_from_exact_samples() {
    let (_, d) = psm();
    let run = simulate(&d, &Excitation::new(&d, 2019, 0.4), 1.0 / F0);
    let data = Stacked::new(&d, &exact_trajectory(&run)).unwrap();
    let base = d.base_parameters(300, 1);
    let truth = base.project(d.parameters());
    for (label, w) in [("ols", vec![1.0; 7]), ("wls", wls_weights(&data).unwrap())] {
        let fit = least_squares(&data, &base, &w).unwrap();
        let err = (&fit.params - &truth).norm() / truth.norm();
        eprintln!(
            "{label}: relative error {err:.3e}, condition {:.3e}",
            fit.condition
        );
        assert!(err < 1e-8, "{label}: {err:e}");
    }
}

/// `y ~ A sin(w t) + B cos(w t)` by least squares over `range`.
fn sin_cos_fit(y: &[f64], w: f64, dt: f64, range: std::ops::Range<usize>) -> (f64, f64) {
    let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for k in range {
        let (s, c) = (w * k as f64 * dt).sin_cos();
        ss += s * s;
        sc += s * c;
        cc += c * c;
        ys += y[k] * s;
        yc += y[k] * c;
    }
    let det = ss * cc - sc * sc;
    ((ys * cc - yc * sc) / det, (yc * ss - ys * sc) / det)
}

#[test]
fn filtfilt_has_the_squared_butterworth_magnitude_and_zero_phase() {
    let (fs, fc, order) = (200.0, 5.0, 6);
    let f = Butterworth::new(order, fc, fs).unwrap();
    let dt = 1.0 / fs;
    let len = 4000;
    // The analytic magnitude of a digital Butterworth low-pass designed by the bilinear
    // transform with pre-warping: |H|^2 = 1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^(2N)).
    let analytic = |x: f64| {
        1.0 / (1.0
            + ((std::f64::consts::PI * x / fs).tan() / (std::f64::consts::PI * fc / fs).tan())
                .powi(2 * order as i32))
    };
    for freq in [0.3, 1.0, 2.5, 4.0, 5.0, 6.0, 8.0, 12.0] {
        let w = 2.0 * std::f64::consts::PI * freq;
        let x: Vec<f64> = (0..len).map(|k| (w * k as f64 * dt).sin()).collect();
        let y = f.filtfilt(&x);
        let (a, b) = sin_cos_fit(&y, w, dt, 1000..3000);
        let h2 = analytic(freq);
        eprintln!("{freq} Hz: gain {a:.9} (analytic {h2:.9}), quadrature {b:.2e}");
        assert!((a - h2).abs() < 1e-7, "{freq} Hz: {a} vs {h2}");
        // Zero phase: no quadrature component.
        assert!(b.abs() < 1e-7, "{freq} Hz: phase component {b}");
    }
    // One pass is -3 dB at the cutoff.
    assert!((f.magnitude(fc) - 0.5f64.sqrt()).abs() < 1e-12);
    // A constant and a ramp pass unchanged (steady-state start, odd extension), edges included.
    let ramp: Vec<f64> = (0..500).map(|k| 0.3 + 0.01 * k as f64).collect();
    let y = f.filtfilt(&ramp);
    // The start-up transient of a ramp decays within the padding; what is left at the very
    // ends is what the preprocessing trims (200 samples by default).
    let worst = |r: std::ops::Range<usize>| r.map(|k| (y[k] - ramp[k]).abs()).fold(0.0, f64::max);
    eprintln!(
        "ramp: worst {:.2e} overall, {:.2e} beyond 50 samples from the ends",
        worst(0..500),
        worst(50..450)
    );
    assert!(worst(50..450) < 1e-4 && worst(0..500) < 1e-3);
    let flat = f.filtfilt(&[0.7; 300]);
    assert!(flat.iter().all(|v| (v - 0.7).abs() < 1e-12));
}

#[test]
fn filtfilt_matches_scipy_butter_and_sosfiltfilt() {
    // tests/reference/filter: scipy's `butter(order, fc, fs=200, output="sos")` and
    // `sosfiltfilt(sos, x, padtype="odd", padlen)` of a signal with a square wave, a component
    // above the cutoff and a ramp; padlen as poekin pads. An odd and an even order.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference/filter/scipy_sosfiltfilt.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let nums = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let x = nums(&v["x"]);
    let rate = v["rate"].as_f64().unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for c in cases {
        let order = c["order"].as_u64().unwrap() as usize;
        let cutoff = c["cutoff"].as_f64().unwrap();
        let f = Butterworth::new(order, cutoff, rate).unwrap();
        assert_eq!(
            f.pad_length(x.len()),
            c["padlen"].as_u64().unwrap() as usize
        );
        let y = f.filtfilt(&x);
        let want = nums(&c["y"]);
        let worst = y
            .iter()
            .zip(&want)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!("order {order}, {cutoff} Hz: worst difference from scipy {worst:.2e}");
        // Rounding only (the signal is of order 1-6): the two differ in how the gain is spread
        // over the sections and in the order of the sections.
        assert!(worst < 1e-11, "order {order}: {worst:e}");
    }
}

#[test]
fn derivative_matches_the_analytic_derivative() {
    let dt = 1.0 / 200.0;
    let w = 2.0 * std::f64::consts::PI * 1.0;
    let x: Vec<f64> = (0..400)
        .map(|k| (w * k as f64 * dt).sin() + 0.3 * (k as f64 * dt).powi(2))
        .collect();
    let d = derivative(&x, dt);
    let exact = |k: usize| w * (w * k as f64 * dt).cos() + 0.6 * k as f64 * dt;
    // Truncation errors: 5-point central h^4/30 |f'''''| (f''''' = w^5 cos), 3-point central
    // h^2/6 |f'''|, one-sided h^2/3 |f'''| (f''' = -w^3 cos).
    let inner = dt.powi(4) / 30.0 * w.powi(5) * 1.01;
    let edge = dt * dt / 3.0 * w.powi(3) * 1.01;
    assert_eq!(d.len(), 400);
    for (k, dk) in d.iter().enumerate() {
        let e = (dk - exact(k)).abs();
        let bound = if (2..398).contains(&k) { inner } else { edge };
        assert!(e <= bound, "sample {k}: error {e:e} > {bound:e}");
    }
    assert!(inner < 2.1e-7);
}

fn dvrk_map() -> ColumnMap {
    ColumnMap::dvrk(7)
}

/// The CSV of a run through the whole preprocessing path (filter, differentiation, coupling,
/// stacking).
fn through_csv(
    d: &poekin::dynamics::DynamicModel,
    csv: &str,
    cutoff: f64,
    torque_filter: TorqueFilter,
) -> Stacked {
    let rec = parse_csv("synthetic.csv", csv.as_bytes(), &dvrk_map(), RATE).unwrap();
    let opts = Preprocess {
        cutoff: Some(cutoff),
        torque_filter,
        ..Preprocess::default()
    };
    stack(d, &rec, true, &opts).unwrap()
}

#[test]
fn the_csv_path_recovers_the_base_parameters_within_the_filter_error() {
    let (_, d) = psm();
    let run = simulate(&d, &Excitation::new(&d, 2019, 0.4), 30.0);
    let csv = dvrk_csv(&run, 0.0, 0.0, 0);
    let data = through_csv(&d, &csv, 5.0, TorqueFilter::Off);
    assert_eq!(data.samples(), 6000 - 400);
    let base = d.base_parameters(300, 1);
    let truth = base.project(d.parameters());
    // The coupling round trip and the filter (|H|^2 >= 1 - 1e-8 below 1.08 Hz, the highest
    // harmonic, at 5 Hz cutoff) are near exact; the 5-point acceleration has a truncation error
    // of h^4/30 w^5 ~ 3e-7 of the amplitude at the top harmonic: torques are predicted to
    // 1e-7 relative, and the condition number (~4e7) of the base regressor amplifies that
    // into the least excited base parameters. Bounds: 1e-6 on the torques, 1e-2 on the
    // parameters (seen: 2.5e-3).
    for (label, w) in [("ols", vec![1.0; 7]), ("wls", wls_weights(&data).unwrap())] {
        let fit = least_squares(&data, &base, &w).unwrap();
        let err = (&fit.params - &truth).norm() / truth.norm();
        let rms = relative_rms(&data.tau, &data.predict_base(&base, &fit.params), 7);
        eprintln!("{label} via CSV + filter: relative error {err:.3e}, rms {rms:?}");
        assert!(err < 1e-2, "{label}: {err:e}");
        assert!(rms.iter().all(|&e| e < 1e-6), "{rms:?}");
    }
}

/// Relative error of the OLS base parameters against the truth and the worst joint's relative
/// RMS torque error of the fit.
fn ols_errors(d: &poekin::dynamics::DynamicModel, data: &Stacked) -> (f64, f64) {
    let base = d.base_parameters(300, 1);
    let truth = base.project(d.parameters());
    let fit = least_squares(data, &base, &[1.0; 7]).unwrap();
    let err = (&fit.params - &truth).norm() / truth.norm();
    let rms = relative_rms(&data.tau, &data.predict_base(&base, &fit.params), 7);
    (err, rms.iter().copied().fold(0.0, f64::max))
}

#[test]
fn parallel_filtering_recovers_the_base_parameters_that_torque_only_filtering_misses() {
    let (_, d) = psm();
    let run = simulate(&d, &Excitation::new(&d, 2019, 0.4), 30.0);
    // Noise-free: every error left is the preprocessing's.
    let csv = dvrk_csv(&run, 0.0, 0.0, 0);
    let mut seen = Vec::new();
    for tf in [TorqueFilter::Parallel, TorqueFilter::TorqueOnly] {
        let data = through_csv(&d, &csv, 5.0, tf);
        assert_eq!(data.samples(), 6000 - 400);
        let (err, rms) = ols_errors(&d, &data);
        eprintln!(
            "{}: base parameter error {err:.3e}, worst joint rms {rms:.3e}",
            tf.name()
        );
        seen.push((err, rms));
    }
    let [(par_err, par_rms), (tor_err, tor_rms)] = seen[..] else {
        unreachable!()
    };
    // Parallel: F(tau) = F(Y) pi holds exactly, so what is left is the filtered-signal error
    // of the regressor's arguments (as unfiltered, see the test above). Seen: 3.8e-3, 2.5e-6.
    assert!(par_err < 1e-2, "parallel: {par_err:e}");
    assert!(par_rms < 1e-5, "parallel: {par_rms:e}");
    // Torque-only, the paper's path: the smeared Coulomb jumps are a model error that the fit
    // spreads over the parameters. Seen: 1.5e4, 0.18. The bounds above reject it by far:
    // they can fail.
    assert!(tor_err > 10.0 * 1e-2, "torque-only: {tor_err:e}");
    assert!(tor_rms > 100.0 * 1e-5, "torque-only: {tor_rms:e}");
}

/// The independent physical-consistency criterion: mass positive, the rotational inertia about
/// the centre of mass positive semidefinite and its principal moments satisfying the triangle
/// inequalities (equivalent to a PSD pseudo-inertia for m > 0; not computed from it).
fn physically_valid(p: &[f64], tol: f64) -> Result<(), String> {
    let m = p[0];
    if m <= 0.0 {
        return Err(format!("mass {m}"));
    }
    let c = nalgebra::Vector3::new(p[1], p[2], p[3]) / m;
    let io = nalgebra::Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]);
    let sc = c.cross_matrix();
    let ic = io - m * sc.transpose() * sc;
    let e = nalgebra::SymmetricEigen::new(ic).eigenvalues;
    let scale = e.amax().max(1e-12);
    for k in 0..3 {
        if e[k] < -tol * scale {
            return Err(format!("principal moment {}", e[k]));
        }
        let (a, b, cc) = (e[k], e[(k + 1) % 3], e[(k + 2) % 3]);
        if a + b < cc - tol * scale {
            return Err(format!("triangle inequality {a} + {b} < {cc}"));
        }
    }
    Ok(())
}

#[test]
fn consistent_fit_on_exact_data_recovers_the_base_parameters_and_is_physical() {
    let (_, d) = psm();
    let run = simulate(&d, &Excitation::new(&d, 2019, 0.4), 1.0 / F0);
    let data = Stacked::new(&d, &exact_trajectory(&run)).unwrap();
    let base = d.base_parameters(300, 1);
    let truth = base.project(d.parameters());
    let opts = ConsistentOptions {
        bounds: default_bounds(&d),
        weights: wls_weights(&data).unwrap(),
        tolerance: 1e-9,
        max_rounds: 100,
        // A prior that is not the truth (every parameter 1.5 times it), so that the
        // regularisation cannot be what finds the answer.
        prior: Some((d.parameters() * 1.5, 1e-6)),
    };
    let fit = consistent_fit(&d, &data, &opts).unwrap();
    let err = (base.project(&fit.params) - &truth).norm() / truth.norm();
    eprintln!(
        "consistent: base error {err:.3e}, {} rounds, {} cuts, {} iterations, clip {:.1e}",
        fit.rounds, fit.cuts, fit.iterations, fit.clipped
    );
    assert!(fit.verification.feasible, "{:#?}", fit.verification);
    // The cuts close the loop: seen 4 rounds (17 with the plane cuts before the 2x2 cones).
    assert!(fit.converged && fit.rounds <= 20, "{} rounds", fit.rounds);
    assert!(fit.clipped <= opts.tolerance, "{:e}", fit.clipped);
    // The interior-point solves stop at a duality gap of ~1e-8 of the (normalised) residual;
    // the base regressor's condition number (~4e7) turns that into up to a few 1e-3 of error
    // in the least excited base parameters, while the torques are fitted to ~1e-5. Bounds:
    // 2e-2 on the parameters (seen 6.6e-3), 1e-4 relative RMS on every joint's torque.
    assert!(err < 2e-2, "{err:e}");
    let rms = relative_rms(&data.tau, &data.predict_full(&fit.params), 7);
    eprintln!("consistent: relative RMS torque error {rms:?}");
    assert!(rms.iter().all(|&e| e < 1e-4), "{rms:?}");
    for b in 0..d.num_bodies() {
        physically_valid(&fit.params.as_slice()[10 * b..10 * b + 10], 1e-6)
            .unwrap_or_else(|e| panic!("body {b}: {e}"));
    }
}

#[test]
fn with_strong_noise_on_a_short_run_ols_is_unphysical_and_the_consistent_fit_is_not() {
    let (_, d) = psm();
    // 3 s (less than a period of 5.6 s), torque noise 30 % of each joint's RMS.
    let run = simulate(&d, &Excitation::new(&d, 7, 0.4), 3.0);
    let mut noise = Noise(poekin::sample::SplitMix64(99));
    let r = rms(&run);
    let mut t = exact_trajectory(&run);
    for tau in &mut t.tau {
        for i in 0..7 {
            tau[i] += 0.3 * r[i] * noise.gauss();
        }
    }
    let data = Stacked::new(&d, &t).unwrap();
    let base = d.base_parameters(300, 1);
    let ols = least_squares(&data, &base, &[1.0; 7]).unwrap();
    // Base parameters that are a single bounded full parameter (a friction coefficient or a
    // motor inertia alone): OLS gives some of them negative, which no physical model has.
    let bounds = default_bounds(&d);
    let names = d.parameter_names();
    let negative: Vec<(String, f64)> = base
        .names
        .iter()
        .zip(ols.params.iter())
        .filter(|(n, v)| **v < 0.0 && bounds.iter().any(|b| &names[b.index] == *n))
        .map(|(n, v)| (n.clone(), *v))
        .collect();
    eprintln!("OLS base parameters that violate a bound: {negative:?}");
    assert!(!negative.is_empty(), "OLS happened to be physical here");
    let opts = ConsistentOptions {
        bounds: bounds.clone(),
        weights: wls_weights(&data).unwrap(),
        tolerance: 1e-9,
        max_rounds: 100,
        prior: Some((d.parameters().clone(), 1e-6)),
    };
    let fit = consistent_fit(&d, &data, &opts).unwrap();
    eprintln!(
        "consistent: {} rounds, {} cuts, clip {:.1e}",
        fit.rounds, fit.cuts, fit.clipped
    );
    // Seen 15 rounds, 159 cuts (the plane cuts before the 2x2 cones: the 100-round limit,
    // 516 cuts, still 4.8e-9 of a trace outside).
    assert!(
        fit.converged && fit.rounds <= 40,
        "{} rounds, clip {:e}",
        fit.rounds,
        fit.clipped
    );
    assert!(fit.clipped <= opts.tolerance, "{:e}", fit.clipped);
    let v = verify(&d, &fit.params, &bounds, 1e-9);
    assert!(v.feasible, "{v:#?}");
    // This run needs more than one round, so stopped after one the fit must say it did not
    // converge, and still be projected to a feasible model.
    assert!(fit.rounds > 1);
    let limited = consistent_fit(
        &d,
        &data,
        &ConsistentOptions {
            max_rounds: 1,
            ..opts.clone()
        },
    )
    .unwrap();
    eprintln!("one round: clip {:.1e}", limited.clipped);
    assert_eq!(limited.rounds, 1);
    assert!(!limited.converged);
    assert!(limited.clipped > fit.clipped);
    assert!(verify(&d, &limited.params, &bounds, 1e-9).feasible);
    for b in 0..d.num_bodies() {
        physically_valid(&fit.params.as_slice()[10 * b..10 * b + 10], 1e-6)
            .unwrap_or_else(|e| panic!("body {b}: {e}"));
    }
    // The same bounded base parameters of the consistent fit are non-negative.
    let pb = base.project(&fit.params);
    for (n, _) in &negative {
        let k = base.names.iter().position(|x| x == n).unwrap();
        assert!(pb[k] >= -1e-9, "{n}: {}", pb[k]);
    }
    // And it is still a least-squares fit: its residual is within a few percent of OLS's.
    let res = |p: DVector<f64>| (&data.tau - p).norm();
    let (r_ols, r_con) = (
        res(data.predict_base(&base, &ols.params)),
        res(data.predict_full(&fit.params)),
    );
    eprintln!("residual: OLS {r_ols:.4}, consistent {r_con:.4}");
    assert!(r_con >= r_ols * (1.0 - 1e-9) && r_con < 1.1 * r_ols);
}

#[test]
fn csv_errors_name_file_line_column_and_problem() {
    let (_, d) = psm();
    let run = simulate(&d, &Excitation::new(&d, 2019, 0.4), 1.0);
    let good = dvrk_csv(&run, 0.0, 0.0, 0);
    let lines: Vec<&str> = good.lines().collect();
    let with_line = |k: usize, text: &str| {
        let mut l = lines.clone();
        l[k] = text;
        l.join("\n")
    };
    let fields: Vec<&str> = lines[2].split(',').collect();
    let mut nan = fields.clone();
    nan[9] = "NaN";
    let mut word = fields.clone();
    word[16] = "tau";
    let mut inf = fields.clone();
    inf[0] = "-inf";
    let cases = [
        ("wrong_column_count", with_line(2, &fields[..20].join(","))),
        ("nan", with_line(2, &nan.join(","))),
        ("not_a_number", with_line(2, &word.join(","))),
        ("infinite", with_line(2, &inf.join(","))),
        ("empty", String::new()),
    ];
    let mut out = String::new();
    for (name, text) in &cases {
        let e = parse_csv("data.csv", text.as_bytes(), &dvrk_map(), RATE).unwrap_err();
        out.push_str(&format!("{name}: {e}\n"));
    }
    // Too few samples for the trimming and the fit.
    let rec = parse_csv("data.csv", good.as_bytes(), &dvrk_map(), RATE).unwrap();
    let e = preprocess(&d, &rec, true, &Preprocess::default()).unwrap_err();
    out.push_str(&format!("too_few_samples: {e}\n"));
    // A time column that is not uniform.
    let map = ColumnMap {
        columns: 3,
        header: true,
        time: Some(0),
        q: vec![1],
        qd: None,
        tau: vec![2],
        measured_space: false,
    };
    let e = parse_csv(
        "timed.csv",
        b"t,q,tau\n0,1,2\n0.005,1,2\n0.010,1,2\n0.020,1,2\n",
        &map,
        0.0,
    )
    .unwrap_err();
    out.push_str(&format!("non_uniform_time: {e}\n"));
    // Rank-deficient data: only the yaw joint moves.
    let mut t = exact_trajectory(&run);
    for k in 0..t.len() {
        for i in 1..7 {
            t.q[k][i] = 0.1;
            t.qd[k][i] = 0.0;
            t.qdd[k][i] = 0.0;
        }
        t.tau[k] = d
            .rnea(&t.q[k], &t.qd[k], &t.qdd[k])
            .unwrap()
            .iter()
            .copied()
            .collect();
    }
    t.source = "yaw_only.csv".into();
    let data = Stacked::new(&d, &t).unwrap();
    let e = least_squares(&data, &d.base_parameters(300, 1), &[1.0; 7]).unwrap_err();
    out.push_str(&format!("rank_deficient: {e}\n"));
    insta::assert_snapshot!("identify_csv_errors", out);
}
