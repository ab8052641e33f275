//! The finite Fourier series trajectory of the reference paper, evaluated analytically.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::ExcitationError;

/// A periodic joint trajectory, per joint `i` (rad or m, t in s):
///
/// `q_i(t) = q0_i + sum_{k=1..N} [a_ik / w_k sin(w_k t) - b_ik / w_k cos(w_k t)]`,
/// `w_k = 2 pi k f0`,
///
/// so `qd_i(t) = sum_k [a_ik cos(w_k t) + b_ik sin(w_k t)]` and
/// `qdd_i(t) = sum_k w_k [-a_ik sin(w_k t) + b_ik cos(w_k t)]`. `a` and `b` are in joint units
/// per second (rad/s, m/s), `q0` in joint units. The period is `1 / f0`.
///
/// Serialised (JSON) as `{"f0": .., "q0": [..], "a": [[..]; n], "b": [[..]; n]}`, row `i` of
/// `a` and `b` holding joint `i`'s coefficients of harmonics `1..=N`; reading one back checks
/// the shapes and values like [`Fourier::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Coefficients")]
pub struct Fourier {
    /// Base frequency (Hz).
    f0: f64,
    q0: Vec<f64>,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
}

/// The serialised form, validated into a [`Fourier`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Coefficients {
    f0: f64,
    q0: Vec<f64>,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
}

impl TryFrom<Coefficients> for Fourier {
    type Error = ExcitationError;
    fn try_from(c: Coefficients) -> Result<Fourier, ExcitationError> {
        Fourier::new(c.f0, c.q0, c.a, c.b)
    }
}

/// Conservative bounds on one joint's motion over all time (triangle inequality over the
/// harmonics, each harmonic `a sin + b cos` having amplitude `sqrt(a^2 + b^2)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmplitudeBounds {
    /// `max_t |q_i(t) - q0_i| <= sum_k sqrt(a_ik^2 + b_ik^2) / w_k` (rad or m).
    pub position: f64,
    /// `max_t |qd_i(t)| <= sum_k sqrt(a_ik^2 + b_ik^2)` (rad/s or m/s).
    pub velocity: f64,
    /// `max_t |qdd_i(t)| <= sum_k w_k sqrt(a_ik^2 + b_ik^2)` (rad/s^2 or m/s^2).
    pub acceleration: f64,
}

impl Fourier {
    /// A trajectory from its coefficients: `f0` (Hz) finite and > 0, `q0` one entry per joint,
    /// `a` and `b` one row per joint, each with the same number `N >= 1` of harmonics, all
    /// finite.
    pub fn new(
        f0: f64,
        q0: Vec<f64>,
        a: Vec<Vec<f64>>,
        b: Vec<Vec<f64>>,
    ) -> Result<Fourier, ExcitationError> {
        if !(f0.is_finite() && f0 > 0.0) {
            return Err(ExcitationError::BaseFrequency(f0));
        }
        let n = q0.len();
        let shape = |what: &str, m: &[Vec<f64>]| -> Result<(), ExcitationError> {
            if m.len() != n {
                return Err(ExcitationError::Coefficients(format!(
                    "{what} has {} rows, q0 has {n} joints",
                    m.len()
                )));
            }
            Ok(())
        };
        shape("a", &a)?;
        shape("b", &b)?;
        let harmonics = a.first().map_or(1, Vec::len);
        if harmonics == 0 {
            return Err(ExcitationError::Harmonics);
        }
        for (what, m) in [("a", &a), ("b", &b)] {
            for (i, row) in m.iter().enumerate() {
                if row.len() != harmonics {
                    return Err(ExcitationError::Coefficients(format!(
                        "{what}[{i}] has {} harmonics, a[0] has {harmonics}",
                        row.len()
                    )));
                }
                if let Some(k) = row.iter().position(|x| !x.is_finite()) {
                    return Err(ExcitationError::Coefficients(format!(
                        "{what}[{i}][{k}] is not finite: {}",
                        row[k]
                    )));
                }
            }
        }
        if let Some(i) = q0.iter().position(|x| !x.is_finite()) {
            return Err(ExcitationError::Coefficients(format!(
                "q0[{i}] is not finite: {}",
                q0[i]
            )));
        }
        Ok(Fourier { f0, q0, a, b })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q0.len()
    }

    /// Number of harmonics `N`.
    pub fn harmonics(&self) -> usize {
        self.a.first().map_or(0, Vec::len)
    }

    /// Base frequency `f0` (Hz).
    pub fn base_frequency(&self) -> f64 {
        self.f0
    }

    /// Period `1 / f0` (s).
    pub fn period(&self) -> f64 {
        1.0 / self.f0
    }

    /// Offsets `q0` (rad or m).
    pub fn q0(&self) -> &[f64] {
        &self.q0
    }

    /// Sine coefficients, `a()[i][k - 1]` for joint `i` and harmonic `k` (rad/s or m/s).
    pub fn a(&self) -> &[Vec<f64>] {
        &self.a
    }

    /// Cosine coefficients, `b()[i][k - 1]` (rad/s or m/s).
    pub fn b(&self) -> &[Vec<f64>] {
        &self.b
    }

    /// `w_k = 2 pi k f0` (rad/s), `k >= 1`.
    pub fn angular_frequency(&self, k: usize) -> f64 {
        2.0 * PI * k as f64 * self.f0
    }

    /// Positions, velocities and accelerations at time `t` (s), each of length [`Self::dof`],
    /// written into `q`, `qd`, `qdd` (units of the joints, per s, per s^2).
    ///
    /// # Panics
    /// If a slice is shorter than [`Self::dof`].
    pub fn state_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        // The phase is reduced to one period first: sin(w t) of a large t loses digits, and the
        // trajectory is periodic anyway.
        let tau = t.rem_euclid(self.period());
        let (sc, w): (Vec<(f64, f64)>, Vec<f64>) = (1..=self.harmonics())
            .map(|k| {
                let w = self.angular_frequency(k);
                ((w * tau).sin_cos(), w)
            })
            .unzip();
        for i in 0..self.dof() {
            let (mut p, mut v, mut acc) = (self.q0[i], 0.0, 0.0);
            for (k, (&(s, c), &wk)) in sc.iter().zip(&w).enumerate() {
                let (a, b) = (self.a[i][k], self.b[i][k]);
                p += (a * s - b * c) / wk;
                v += a * c + b * s;
                acc += wk * (b * c - a * s);
            }
            q[i] = p;
            qd[i] = v;
            qdd[i] = acc;
        }
    }

    /// `(q, qd, qdd)` at time `t` (s); see [`Self::state_into`].
    pub fn state(&self, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = self.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.state_into(t, &mut q, &mut qd, &mut qdd);
        (q, qd, qdd)
    }

    /// Conservative bounds on joint `i`'s motion over all time (see [`AmplitudeBounds`]).
    ///
    /// # Panics
    /// If `i >= self.dof()`.
    pub fn bounds(&self, i: usize) -> AmplitudeBounds {
        let mut out = AmplitudeBounds {
            position: 0.0,
            velocity: 0.0,
            acceleration: 0.0,
        };
        for k in 0..self.harmonics() {
            let amp = self.a[i][k].hypot(self.b[i][k]);
            let w = self.angular_frequency(k + 1);
            out.position += amp / w;
            out.velocity += amp;
            out.acceleration += amp * w;
        }
        out
    }
}
