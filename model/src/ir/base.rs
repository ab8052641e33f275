//! Base parameters: the one selection of the independent regressor columns, used at build
//! time (on the generated regressor graph, `poekin-codegen`) and by the runtime
//! (`poekin::dynamics::DynamicModel::base_parameters`, on its own regressor), so that both keep
//! the same columns under the same names.
//!
//! [`select_base`] stacks the regressor at seeded random states ([`SplitMix64`]: `q` uniform within
//! the limits, `qd` and `qdd` uniform in [-1, 1], per state), scales every column to unit norm
//! (a column that is rounding noise becomes exactly zero, see [`ZERO_COLUMN_TOL`]), ranks the
//! columns by a Householder QR with pivoting on the largest remaining column norm
//! (Businger–Golub), ends the independent set at the first pivot below [`BASE_TOL`], and solves
//! `R_11 beta = R_12` for the dependent columns. Candidates whose remaining norms tie to
//! [`TIE`] go to the lowest parameter index: structurally equal columns (such as the `Izz` of
//! two bodies turning about parallel axes) differ only by rounding, which differs between two
//! evaluations of the same `Y` (the runtime's and the generated graph's), and must not decide.
//! `tests/suite/generated_dynamics.rs` checks that the generated and runtime selections are equal.

use nalgebra::DMatrix;

use crate::sample::SplitMix64;

/// Rank tolerance of the base-parameter search: after scaling every regressor column to unit
/// norm, a pivot `|R_kk| <= BASE_TOL * |R_00|` of the column-pivoted QR ends the independent
/// set. Structurally dependent columns give pivots at rounding level (~1e-15); independent ones
/// of the shipped models stay above 1e-6 (`tests/suite/dynamics_base.rs` checks the gap).
pub const BASE_TOL: f64 = 1e-9;
/// A regressor column whose norm is at most this times the largest column norm is rounding
/// noise of a structurally zero column (a parameter that cannot act on the joints).
pub const ZERO_COLUMN_TOL: f64 = 1e-11;
/// Relative difference of squared remaining column norms below which two pivot candidates are
/// tied (the lowest parameter index wins).
pub const TIE: f64 = 1e-9;
/// Coefficients of a base parameter smaller than this (in the parameters' own units) are taken
/// as rounding noise and left out of its name (they are kept in [`Selection::beta`]).
const NAME_TOL: f64 = 1e-9;
/// The result of [`select_base`]: `Y pi = Y_b pi_b` for every state, with `Y_b` the
/// independent columns of `Y` and `pi_b = pi_independent + beta pi_dependent`.
#[derive(Debug, Clone)]
pub struct Selection {
    /// Indices into the parameter vector of the independent columns, ascending.
    pub independent: Vec<usize>,
    /// Indices of the other columns, ascending.
    pub dependent: Vec<usize>,
    /// `Y_dependent = Y_independent beta` (rows: independent, columns: dependent), in the
    /// parameters' own units.
    pub beta: DMatrix<f64>,
    /// Each base parameter as the combination it stands for, e.g.
    /// `L_22.Izz + 0.266256 L_24.m` (coefficients to 6 significant digits, those below 1e-9
    /// left out).
    pub names: Vec<String>,
    /// `|R_kk| / |R_00|` of the column-pivoted QR of the column-normalised stacked regressor, in
    /// pivot order (the first `independent.len()` are above [`BASE_TOL`]).
    pub pivots: Vec<f64>,
}

/// Selects the base parameters of a regressor: stacks `regressor(q, qd, qdd)` (an `n x p`
/// matrix, `p = names.len()`, columns named by `names`) at `samples` SplitMix64 states from
/// `seed` (`q` uniform within `[lower, upper]`, or [-pi, pi] where a limit is infinite; `qd`
/// and `qdd` uniform in [-1, 1] per s and per s^2; drawn in that order per state) and ranks its
/// columns as the module documentation says. Deterministic for given inputs; the runtime and
/// the build time call it with their own regressors and get the same columns.
pub fn select_base(
    n: usize,
    lower: &[f64],
    upper: &[f64],
    names: &[String],
    samples: usize,
    seed: u64,
    mut regressor: impl FnMut(&[f64], &[f64], &[f64]) -> DMatrix<f64>,
) -> Selection {
    let p = names.len();
    if p == 0 || n == 0 || samples == 0 {
        return Selection {
            independent: Vec::new(),
            dependent: (0..p).collect(),
            beta: DMatrix::zeros(0, p),
            names: Vec::new(),
            pivots: Vec::new(),
        };
    }
    let mut rng = SplitMix64(seed);
    let mut w = DMatrix::zeros(samples * n, p);
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
    for s in 0..samples {
        rng.fill_within(lower, upper, &mut q);
        rng.fill_within(&lo, &hi, &mut qd);
        rng.fill_within(&lo, &hi, &mut qdd);
        w.rows_mut(s * n, n).copy_from(&regressor(&q, &qd, &qdd));
    }
    let norms: Vec<f64> = (0..p).map(|j| w.column(j).norm()).collect();
    let largest = norms.iter().cloned().fold(0.0, f64::max);
    // A column that is rounding noise (a parameter that cannot act) must not be scaled up to
    // unit norm, where it would look independent: it becomes exactly zero.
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
    let mut ind: Vec<(usize, usize)> = (0..rank).map(|k| (perm[k], k)).collect();
    let mut dep: Vec<(usize, usize)> = (rank..p).map(|k| (perm[k], k - rank)).collect();
    ind.sort();
    dep.sort();
    // Back to the parameters' units: beta = D_ind^-1 beta_scaled D_dep (scale[pi] > 0: a zero
    // column has a zero pivot and is never independent).
    let beta = DMatrix::from_fn(rank, p - rank, |i, j| {
        let (pi, ki) = ind[i];
        let (pd, kd) = dep[j];
        beta_scaled[(ki, kd)] * scale[pd] / scale[pi]
    });
    let base_names = ind
        .iter()
        .enumerate()
        .map(|(i, &(pi, _))| {
            let mut s = names[pi].clone();
            for (j, &(pd, _)) in dep.iter().enumerate() {
                let c = beta[(i, j)];
                if c.abs() > NAME_TOL {
                    let mag = significant(c.abs());
                    let sign = if c < 0.0 { '-' } else { '+' };
                    if mag == "1" {
                        s.push_str(&format!(" {sign} {}", names[pd]));
                    } else {
                        s.push_str(&format!(" {sign} {mag} {}", names[pd]));
                    }
                }
            }
            s
        })
        .collect();
    Selection {
        independent: ind.iter().map(|x| x.0).collect(),
        dependent: dep.iter().map(|x| x.0).collect(),
        beta,
        names: base_names,
        pivots,
    }
}
/// `x` with 6 significant digits, shortest form.
fn significant(x: f64) -> String {
    let e = x.log10().floor() as i32;
    let f = 10f64.powi(5 - e);
    let r = (x * f).round() / f;
    format!("{r}")
}

/// Householder QR with pivoting on the largest remaining column norm, ties broken by the lowest
/// parameter index (see [`TIE`]). Returns the triangularised matrix (R in its upper triangle)
/// and the permutation: column `k` of R is column `perm[k]` of the input.
fn pivoted_qr(mut a: DMatrix<f64>) -> (DMatrix<f64>, Vec<usize>) {
    let (m, p) = a.shape();
    let mut perm: Vec<usize> = (0..p).collect();
    for k in 0..m.min(p) {
        let norms: Vec<f64> = (k..p)
            .map(|j| a.view((k, j), (m - k, 1)).norm_squared())
            .collect();
        let top = norms.iter().cloned().fold(0.0, f64::max);
        // Columns within TIE of the largest norm are tied (structurally equal columns, such as
        // the Izz of two bodies turning about parallel axes, differ only by rounding): the
        // lowest parameter index wins, so the choice does not depend on how Y was rounded.
        let best = (k..p)
            .filter(|&j| norms[j - k] >= top * (1.0 - TIE))
            .min_by_key(|&j| perm[j])
            .expect("the largest norm is within TIE of itself");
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
