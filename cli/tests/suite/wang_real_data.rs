//! `poekin identify` on the reference paper's recorded PSM runs (Wang et al. 2019, RA-L,
//! "Convex optimization-based dynamic model identification package for the da Vinci Research
//! Kit"; package WPI-AIM/dvrk_dynamics_identification, `data/psm/measured_trajectory/`).
//! The package has no licence, so its data are not shipped: point `POEKIN_WANG_DATA` at a
//! directory holding its `one_results.csv` (training) and `two_results.csv` (validation) and run
//!
//! ```sh
//! POEKIN_WANG_DATA=/path/to/measured_trajectory cargo test --release --test suite wang_real_data -- --ignored
//! ```
//!
//! The paper's figures are the validation errors its `main_psm.ipynb` prints (cells 69, 83,
//! 101: trained on `one`, validated on `two`; `||tau_f - tau_p|| / ||tau_f||` per joint over the
//! first period of the validation run, 1111 samples after the 200-sample trim).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::identify_json::validation_errors;

/// Validation relative RMS error per joint as published (main_psm.ipynb), OLS, WLS, convex.
const PAPER_OLS: [f64; 7] = [0.1027, 0.1839, 0.1983, 0.1344, 0.2402, 0.2119, 0.2638];
const PAPER_WLS: [f64; 7] = [0.1028, 0.1828, 0.1976, 0.1344, 0.2399, 0.2111, 0.2662];
const PAPER_CONSISTENT: [f64; 7] = [0.0929, 0.1783, 0.1907, 0.1345, 0.2394, 0.2125, 0.2642];

fn data_dir() -> PathBuf {
    match std::env::var_os("POEKIN_WANG_DATA") {
        Some(d) => PathBuf::from(d),
        None => panic!(
            "POEKIN_WANG_DATA is not set: point it at the directory with the reference \
             package's one_results.csv and two_results.csv \
             (WPI-AIM/dvrk_dynamics_identification, data/psm/measured_trajectory)"
        ),
    }
}

fn file(dir: &Path, name: &str) -> String {
    let p = dir.join(name);
    assert!(
        p.is_file(),
        "POEKIN_WANG_DATA={}: no {name} there",
        dir.display()
    );
    p.display().to_string()
}

fn spec() -> String {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .join("psm-spec/psm-dynamics.toml")
        .display()
        .to_string()
}

/// The paper's cutoff as its code applies it: `fc = 5 * 6 * 0.18 = 5.4` "Hz" enters
/// `scipy.signal.butter(6, 2 pi fc h)`, whose `Wn` is relative to the Nyquist frequency, so the
/// -3 dB point is at `2 pi fc h * fs / 2 = pi fc` Hz (16.96 Hz at 200 Hz).
const PAPER_CUTOFF: f64 = 5.4 * std::f64::consts::PI;

/// The WLS weights the notebook prints (cell 72): the range of each filtered, trimmed training
/// torque, in the files' own (motor-side) space.
const PAPER_TORQUE_RANGE: [f64; 7] = [
    2.93727204, 3.01785995, 5.54867759, 0.01335894, 0.05668865, 0.0581864, 0.06459421,
];

/// Our preprocessing with the paper's settings (6th-order zero-phase Butterworth at its
/// effective cutoff, 200 samples trimmed, the columns as they are) gives the torque ranges the
/// notebook printed: the cutoff reading and the space of the files are the paper's.
#[test]
#[ignore = "needs the reference package's recorded data in POEKIN_WANG_DATA"]
fn paper_preprocessing_is_reproduced() {
    crate::common::at_root();
    use poekin::identify::{Butterworth, ColumnMap, read_csv};
    let dir = data_dir();
    let mut map = ColumnMap::dvrk(7);
    map.measured_space = false;
    let rec = read_csv(Path::new(&file(&dir, "one_results.csv")), &map, 200.0).unwrap();
    assert_eq!(rec.len(), 5999);
    let f = Butterworth::new(6, PAPER_CUTOFF, 200.0).unwrap();
    for (j, want) in PAPER_TORQUE_RANGE.iter().enumerate() {
        let t = f.filtfilt(&rec.tau[j]);
        let kept = &t[200..t.len() - 200];
        let (lo, hi) = kept
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        let range = hi - lo;
        assert!(
            ((range - want) / want).abs() < 1e-4,
            "joint {}: torque range {range}, the notebook printed {want}",
            j + 1
        );
    }
}

/// Validation error per method (ols, wls, consistent) and joint from `poekin identify --json`.
fn identify(dir: &Path, extra: &[&str]) -> Vec<Vec<f64>> {
    let mut args = vec![
        "identify".to_string(),
        spec(),
        file(dir, "one_results.csv"),
        "--validate".into(),
        file(dir, "two_results.csv"),
        "--json".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let out = Command::new(env!("CARGO_BIN_EXE_poekin"))
        .args(&args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "poekin {args:?}: {stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let methods = v["methods"].as_array().unwrap();
    assert_eq!(methods.len(), 3);
    assert_eq!(methods[2]["verification"]["feasible"], true);
    validation_errors(&v)
}

fn table(ours: &[Vec<f64>]) -> String {
    let mut s = String::new();
    for (name, (o, p)) in ["ols", "wls", "consistent"].iter().zip(ours.iter().zip([
        PAPER_OLS,
        PAPER_WLS,
        PAPER_CONSISTENT,
    ])) {
        s += &format!("{name:<11} ours  {o:.4?}\n{:<11} paper {p:.4?}\n", "");
    }
    s
}

/// The paper's pipeline (its effective cutoff, the torques filtered alone) on its training and
/// validation runs gives its validation errors: OLS and WLS within 0.02 of the published
/// figure on every joint (over the whole validation run; the paper's figure covers its first
/// period). The consistent fit within 0.02 on joints 1 to 5; on the wrist-yaw and jaw motors
/// (6, 7) it may be up to 0.05 higher: the published solution (SCS stopped at its iteration
/// limit) has negative motor inertias, which the exact optimum under `Ia >= 0` cannot use
/// (the unconstrained fit wants `rotor_6.ia`, `rotor_7.ia` about -3e-4 to -4e-4 kg m^2).
#[test]
#[ignore = "needs the reference package's recorded data in POEKIN_WANG_DATA"]
fn validation_errors_match_the_paper() {
    crate::common::at_root();
    let dir = data_dir();
    let cutoff = PAPER_CUTOFF.to_string();
    let ours = identify(
        &dir,
        &["--cutoff", &cutoff, "--torque-filter", "torque-only"],
    );
    let t = table(&ours);
    for (m, paper) in [PAPER_OLS, PAPER_WLS, PAPER_CONSISTENT].iter().enumerate() {
        for j in 0..7 {
            let d = ours[m][j] - paper[j];
            let ok = if m == 2 && j >= 5 {
                (-0.02..=0.05).contains(&d)
            } else {
                d.abs() <= 0.02
            };
            assert!(ok, "method {m}, joint {}: off by {d:.4}\n{t}", j + 1);
        }
    }
    eprintln!("{t}");
}

/// The defaults (5 Hz, the torques filtered in parallel with the regressor) on the same runs:
/// every joint's validation error at most 0.05 above the paper's figure (the 5 Hz reference
/// torque is smoother than the paper's 17 Hz one, so joints 1 to 5 come out lower).
#[test]
#[ignore = "needs the reference package's recorded data in POEKIN_WANG_DATA"]
fn defaults_are_no_worse_than_the_paper() {
    crate::common::at_root();
    let dir = data_dir();
    let ours = identify(&dir, &[]);
    let t = table(&ours);
    for (m, paper) in [PAPER_OLS, PAPER_WLS, PAPER_CONSISTENT].iter().enumerate() {
        for j in 0..7 {
            assert!(
                ours[m][j] <= paper[j] + 0.05,
                "method {m}, joint {}\n{t}",
                j + 1
            );
        }
    }
    eprintln!("{t}");
}
