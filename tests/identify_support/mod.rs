//! Synthetic ground truth for the identification tests: the PSM model of
//! `psm-spec/psm-dynamics.toml` with its known (illustrative) parameters, driven along a
//! 6-harmonic Fourier excitation (f0 = 0.18 Hz, the paper's form) sampled at 200 Hz, joint
//! torques by inverse dynamics, written in the dVRK logging format (21 columns, no header,
//! wrist columns in dVRK joint space through the tool matrix of the reference sheet).
#![allow(dead_code)]

use std::fmt::Write as _;

use nalgebra::{DMatrix, Matrix3, Vector3};
use poekin::Robot;
use poekin::dynamics::DynamicModel;
use poekin::sample::SplitMix64;

pub const F0: f64 = 0.18; // Hz
pub const HARMONICS: usize = 6;
pub const RATE: f64 = 200.0; // Hz

/// The dVRK tool matrix of tests/reference/dynamics/wang_psm_dynamics.md:
/// `[wrist_pitch, wrist_yaw, jaw] = M [q5, q6, q7]`, `tau_motor = M^T tau_dvrk`.
pub fn tool_matrix() -> Matrix3<f64> {
    Matrix3::new(
        1.0186, 0.0, 0.0, -0.8306, 0.6089, 0.6089, 0.0, -1.2177, 1.2177,
    )
}

pub fn psm() -> (Robot, DynamicModel) {
    let path = crate::common::spec_path("psm-spec/psm-dynamics.toml");
    let robot = Robot::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let d = DynamicModel::new(robot.model()).unwrap();
    (robot, d)
}

/// Fourier coefficients: amplitudes keep each joint within `fraction` of its half range around
/// the centre of its limits.
pub struct Excitation {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub q0: Vec<f64>,
}

impl Excitation {
    pub fn new(d: &DynamicModel, seed: u64, fraction: f64) -> Excitation {
        let n = d.dof();
        let (lo, hi) = d.limits();
        let mut rng = SplitMix64(seed);
        let mut a = DMatrix::zeros(n, HARMONICS);
        let mut b = DMatrix::zeros(n, HARMONICS);
        for i in 0..n {
            let budget = fraction * (hi[i] - lo[i]) / 2.0;
            for k in 0..HARMONICS {
                let w = 2.0 * std::f64::consts::PI * (k + 1) as f64 * F0;
                a[(i, k)] = budget * w / (2.0 * HARMONICS as f64) * (2.0 * rng.next_f64() - 1.0);
                b[(i, k)] = budget * w / (2.0 * HARMONICS as f64) * (2.0 * rng.next_f64() - 1.0);
            }
        }
        let q0 = (0..n).map(|i| 0.5 * (lo[i] + hi[i])).collect();
        Excitation { a, b, q0 }
    }

    /// Exact q, qd, qdd at `t` (s).
    pub fn at(&self, t: f64) -> [Vec<f64>; 3] {
        let n = self.q0.len();
        let (mut q, mut qd, mut qdd) = (self.q0.clone(), vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            for k in 0..HARMONICS {
                let w = 2.0 * std::f64::consts::PI * (k + 1) as f64 * F0;
                let (s, c) = (w * t).sin_cos();
                let (a, b) = (self.a[(i, k)], self.b[(i, k)]);
                q[i] += a / w * s - b / w * c;
                qd[i] += a * c + b * s;
                qdd[i] += -a * w * s + b * w * c;
            }
        }
        [q, qd, qdd]
    }
}

/// Exact samples of a simulated run: per sample q, qd, qdd (model coordinates), tau.
pub struct Run {
    pub q: Vec<Vec<f64>>,
    pub qd: Vec<Vec<f64>>,
    pub qdd: Vec<Vec<f64>>,
    pub tau: Vec<Vec<f64>>,
}

pub fn simulate(d: &DynamicModel, ex: &Excitation, seconds: f64) -> Run {
    let samples = (seconds * RATE).round() as usize;
    let mut run = Run {
        q: vec![],
        qd: vec![],
        qdd: vec![],
        tau: vec![],
    };
    for s in 0..samples {
        let [q, qd, qdd] = ex.at(s as f64 / RATE);
        let tau = d.rnea(&q, &qd, &qdd).unwrap();
        run.tau.push(tau.iter().copied().collect());
        run.q.push(q);
        run.qd.push(qd);
        run.qdd.push(qdd);
    }
    run
}

/// Gaussian noise (Box-Muller on the seeded generator).
pub struct Noise(pub SplitMix64);

impl Noise {
    pub fn gauss(&mut self) -> f64 {
        let (u1, u2) = (1.0 - self.0.next_f64(), self.0.next_f64());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// RMS torque per joint of a run.
pub fn rms(run: &Run) -> Vec<f64> {
    let n = run.tau[0].len();
    (0..n)
        .map(|i| (run.tau.iter().map(|t| t[i] * t[i]).sum::<f64>() / run.tau.len() as f64).sqrt())
        .collect()
}

/// The run as dVRK CSV text: q, qd in dVRK joint space (`M` times the motor-side wrist),
/// tau in dVRK joint space (`M^-T` times the motor-side wrist torques); torque noise of
/// `tau_noise` times each joint's RMS torque, position noise `q_noise` (rad, m) when non-zero.
pub fn dvrk_csv(run: &Run, tau_noise: f64, q_noise: f64, seed: u64) -> String {
    let m = tool_matrix();
    let mt_inv = m.transpose().try_inverse().unwrap();
    let r = rms(run);
    let mut noise = Noise(SplitMix64(seed));
    let mut out = String::new();
    for k in 0..run.q.len() {
        let wrist = |v: &[f64], mat: &Matrix3<f64>| -> Vec<f64> {
            let x = mat * Vector3::new(v[4], v[5], v[6]);
            let mut o = v.to_vec();
            o[4] = x[0];
            o[5] = x[1];
            o[6] = x[2];
            o
        };
        let mut q = wrist(&run.q[k], &m);
        let qd = wrist(&run.qd[k], &m);
        let mut tau = wrist(&run.tau[k], &mt_inv);
        for i in 0..7 {
            if q_noise > 0.0 {
                q[i] += q_noise * noise.gauss();
            }
            if tau_noise > 0.0 {
                tau[i] += tau_noise * r[i] * noise.gauss();
            }
        }
        let fields: Vec<String> = q
            .iter()
            .chain(&qd)
            .chain(&tau)
            .map(|x| format!("{x:e}"))
            .collect();
        writeln!(out, "{}", fields.join(",")).unwrap();
    }
    out
}

/// The run in the model's coordinates (the wrist motor-side, as the reference package's logging
/// script saves it after reverting the coupling): 21 columns q, qdot, tau, no noise.
pub fn model_csv(run: &Run) -> String {
    let mut out = String::new();
    for k in 0..run.q.len() {
        let fields: Vec<String> = run.q[k]
            .iter()
            .chain(&run.qd[k])
            .chain(&run.tau[k])
            .map(|x| format!("{x:e}"))
            .collect();
        writeln!(out, "{}", fields.join(",")).unwrap();
    }
    out
}
