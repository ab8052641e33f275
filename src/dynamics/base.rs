//! Base parameters: the independent columns of the regressor, found numerically, and the
//! linear combinations of the full parameters they stand for.

use nalgebra::{DMatrix, DVector};

use super::{DynamicModel, zeros};
use crate::rng::SplitMix64;

/// Rank tolerance of the base-parameter search: after scaling every regressor column to unit
/// norm, a pivot `|R_kk| <= BASE_TOL * |R_00|` of the column-pivoted QR ends the independent
/// set. Structurally dependent columns give pivots at rounding level (~1e-15); independent ones
/// of the shipped models stay above 1e-6 (`tests/dynamics_base.rs` checks the gap).
pub const BASE_TOL: f64 = 1e-9;

/// A regressor column whose norm is at most this times the largest column norm is rounding
/// noise of a structurally zero column (a parameter that cannot act on the joints).
pub const ZERO_COLUMN_TOL: f64 = 1e-11;

/// Coefficients of a base parameter smaller than this (in the parameters' own units) are taken
/// as rounding noise and left out of its name (they are kept in [`BaseParameters::beta`]).
const NAME_TOL: f64 = 1e-9;

/// The base parameters of a model: `Y pi = Y_b pi_b` for every `q, qd, qdd`, with `Y_b` the
/// independent columns of `Y` and `pi_b = pi_independent + beta pi_dependent`.
#[derive(Debug, Clone)]
pub struct BaseParameters {
    /// Indices into the full parameter vector of the independent columns, ascending.
    pub independent: Vec<usize>,
    /// Indices of the other columns, ascending.
    pub dependent: Vec<usize>,
    /// `Y_dependent = Y_independent beta` (rows: independent, columns: dependent).
    pub beta: DMatrix<f64>,
    /// Each base parameter as the combination it stands for, e.g. `L_22.Izz + 0.266256 L_24.m`.
    pub names: Vec<String>,
    /// `|R_kk| / |R_00|` of the column-pivoted QR of the column-normalised stacked regressor, in
    /// pivot order (the first `independent.len()` are above [`BASE_TOL`]).
    pub pivots: Vec<f64>,
    /// Number of random samples stacked.
    pub samples: usize,
    /// Seed of the samples (SplitMix64).
    pub seed: u64,
}

impl BaseParameters {
    /// Number of base parameters.
    pub fn len(&self) -> usize {
        self.independent.len()
    }

    /// Whether there are none (a model without parameters).
    pub fn is_empty(&self) -> bool {
        self.independent.is_empty()
    }

    /// `pi_b = pi_independent + beta pi_dependent`.
    pub fn project(&self, pi: &DVector<f64>) -> DVector<f64> {
        let ind = DVector::from_iterator(self.len(), self.independent.iter().map(|&i| pi[i]));
        let dep =
            DVector::from_iterator(self.dependent.len(), self.dependent.iter().map(|&i| pi[i]));
        ind + &self.beta * dep
    }

    /// `Y_b`: the independent columns of a regressor (any number of stacked rows).
    pub fn base_regressor(&self, y: &DMatrix<f64>) -> DMatrix<f64> {
        y.select_columns(&self.independent)
    }
}

impl DynamicModel {
    /// Finds the base parameters from `samples` random states (q uniform within the joint limits,
    /// qd and qdd uniform in [-1, 1] per s and per s^2, SplitMix64 from `seed`): the stacked
    /// regressor's columns are scaled to unit norm, a Householder QR with column pivoting on the
    /// largest remaining column norm (Businger–Golub; nalgebra's `ColPivQR` pivots on the largest
    /// entry instead) ranks them, and `beta` solves `R_11 beta = R_12` back in the parameters'
    /// units. Deterministic for a given model, `samples` and `seed`.
    pub fn base_parameters(&self, samples: usize, seed: u64) -> BaseParameters {
        let n = self.dof();
        let p = self.params.len();
        if p == 0 || samples == 0 || n == 0 {
            return BaseParameters {
                independent: Vec::new(),
                dependent: (0..p).collect(),
                beta: zeros(0, p),
                names: Vec::new(),
                pivots: Vec::new(),
                samples,
                seed,
            };
        }
        let mut rng = SplitMix64(seed);
        let mut w = zeros(samples * n, p);
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
        for s in 0..samples {
            rng.fill_within(&self.lower, &self.upper, &mut q);
            rng.fill_within(&lo, &hi, &mut qd);
            rng.fill_within(&lo, &hi, &mut qdd);
            let y = self
                .joint_torque_regressor(&q, &qd, &qdd)
                .expect("sampled inputs are finite and of the right length");
            w.rows_mut(s * n, n).copy_from(&y);
        }
        let norms: Vec<f64> = (0..p).map(|j| w.column(j).norm()).collect();
        let largest = norms.iter().cloned().fold(0.0, f64::max);
        // A column that is rounding noise (a parameter that cannot act) must not be scaled up
        // to unit norm, where it would look independent: it becomes exactly zero.
        let scale: Vec<f64> = norms
            .iter()
            .map(|&c| {
                if c > ZERO_COLUMN_TOL * largest {
                    c
                } else {
                    0.0
                }
            })
            .collect();
        for (j, &c) in scale.iter().enumerate() {
            if c > 0.0 {
                w.column_mut(j).scale_mut(1.0 / c);
            } else {
                w.column_mut(j).fill(0.0);
            }
        }
        let (r, perm) = pivoted_qr(w);
        let steps = r.nrows().min(p);
        let r00 = r[(0, 0)].abs().max(f64::MIN_POSITIVE);
        let pivots: Vec<f64> = (0..steps).map(|k| r[(k, k)].abs() / r00).collect();
        let rank = pivots.iter().take_while(|&&x| x > BASE_TOL).count();
        let r11 = r.view((0, 0), (rank, rank)).upper_triangle();
        let r12 = r.view((0, rank), (rank, p - rank)).into_owned();
        let beta_scaled = r11
            .solve_upper_triangular(&r12)
            .expect("pivots above BASE_TOL are non-zero");
        // Back to the parameters' units: beta = D_ind^-1 beta_scaled D_dep.
        let mut pairs_ind: Vec<(usize, usize)> = (0..rank).map(|k| (perm[k], k)).collect();
        let mut pairs_dep: Vec<(usize, usize)> = (rank..p).map(|k| (perm[k], k - rank)).collect();
        pairs_ind.sort();
        pairs_dep.sort();
        let beta = DMatrix::from_fn(rank, p - rank, |i, j| {
            let (pi, ki) = pairs_ind[i];
            let (pd, kd) = pairs_dep[j];
            // scale[pi] > 0: a zero column has a zero pivot and is never independent.
            beta_scaled[(ki, kd)] * scale[pd] / scale[pi]
        });
        let independent: Vec<usize> = pairs_ind.iter().map(|x| x.0).collect();
        let dependent: Vec<usize> = pairs_dep.iter().map(|x| x.0).collect();
        let names = independent
            .iter()
            .enumerate()
            .map(|(i, &k)| {
                let mut s = self.parameter_names()[k].clone();
                for (j, &d) in dependent.iter().enumerate() {
                    let c = beta[(i, j)];
                    if c.abs() > NAME_TOL {
                        let name = &self.parameter_names()[d];
                        let mag = significant(c.abs());
                        let sign = if c < 0.0 { '-' } else { '+' };
                        if mag == "1" {
                            s.push_str(&format!(" {sign} {name}"));
                        } else {
                            s.push_str(&format!(" {sign} {mag} {name}"));
                        }
                    }
                }
                s
            })
            .collect();
        BaseParameters {
            independent,
            dependent,
            beta,
            names,
            pivots,
            samples,
            seed,
        }
    }
}

/// `x` with 6 significant digits, shortest form.
fn significant(x: f64) -> String {
    let e = x.log10().floor() as i32;
    let f = 10f64.powi(5 - e);
    let r = (x * f).round() / f;
    format!("{r}")
}

/// Householder QR with column pivoting on the largest remaining column norm. Returns the
/// triangularised matrix (R in its upper triangle) and the permutation: column `k` of R is
/// column `perm[k]` of the input.
fn pivoted_qr(mut a: DMatrix<f64>) -> (DMatrix<f64>, Vec<usize>) {
    let (m, p) = a.shape();
    let mut perm: Vec<usize> = (0..p).collect();
    for k in 0..m.min(p) {
        // Remaining norms recomputed exactly (no downdating drift); O(m p) per step like the
        // update itself.
        let mut best = k;
        let mut best_norm = -1.0;
        for j in k..p {
            let c = a.view((k, j), (m - k, 1)).norm_squared();
            if c > best_norm {
                best_norm = c;
                best = j;
            }
        }
        a.swap_columns(k, best);
        perm.swap(k, best);
        let x = a.view((k, k), (m - k, 1)).into_owned();
        let norm = x.norm();
        if norm == 0.0 {
            break;
        }
        let alpha = if x[0] > 0.0 { -norm } else { norm };
        let mut v = x;
        v[0] -= alpha;
        let vn = v.norm();
        if vn == 0.0 {
            continue;
        }
        v /= vn;
        let mut sub = a.view_mut((k, k), (m - k, p - k));
        let vt_a = v.transpose() * &sub;
        sub -= (&v * vt_a) * 2.0;
    }
    (a, perm)
}
