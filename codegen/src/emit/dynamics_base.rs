//! Base parameters at build time: the generated regressor graph evaluated numerically at the
//! runtime's random states, ranked by the runtime's algorithm.
//!
//! This mirrors `poekin::dynamics::DynamicModel::base_parameters(BASE_SAMPLES, BASE_SEED)`
//! step by step (SplitMix64 sampling of `q` within the limits and `qd`, `qdd` in [-1, 1], unit
//! column scaling with the same zero-column rule, Householder QR with pivoting on the largest
//! remaining column norm, the same rank tolerance), with one difference: candidates whose
//! norms tie to [`TIE`] go to the lowest parameter index. The runtime takes the first of the
//! largest in its current column order, which among structurally equal columns is decided by
//! rounding, so two evaluations of the same `Y` (the runtime's and this graph's) can keep
//! different but equivalent columns. [`base`] takes any regressor closure so the runtime can
//! call it and agree by construction. `tests/generated_dynamics.rs` checks the rank, that the
//! kept columns span the regressor, and the names when the sets coincide.

use nalgebra::DMatrix;

use super::expr::{Graph, Id, Node};

/// Number of random states stacked (the runtime's callers use 300 for the PSM).
pub const BASE_SAMPLES: usize = 300;
/// Seed of the states.
pub const BASE_SEED: u64 = 1;
/// The runtime's `BASE_TOL`.
const BASE_TOL: f64 = 1e-9;
/// The runtime's `ZERO_COLUMN_TOL`.
const ZERO_COLUMN_TOL: f64 = 1e-11;
/// Relative difference of squared column norms below which two pivot candidates are tied.
pub const TIE: f64 = 1e-9;
/// The runtime's tolerance for naming a coefficient.
const NAME_TOL: f64 = 1e-9;

/// Values of every node of `g` for the input values `inputs` (indexed like `Node::Joint`).
pub fn eval(g: &Graph, inputs: &[f64]) -> Vec<f64> {
    let mut x = vec![0.0; g.len()];
    for id in 0..g.len() {
        x[id] = match g.node(id) {
            Node::Const(b) => f64::from_bits(b),
            Node::Joint(j) => inputs[j],
            Node::Sin(a) => x[a].sin(),
            Node::Cos(a) => x[a].cos(),
            Node::Add(a, b) => x[a] + x[b],
            Node::Sub(a, b) => x[a] - x[b],
            Node::Mul(a, b) => x[a] * x[b],
            Node::Neg(a) => -x[a],
        };
    }
    x
}

/// The runtime's SplitMix64.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn fill(&mut self, lower: &[f64], upper: &[f64], out: &mut [f64]) {
        for ((x, &l), &u) in out.iter_mut().zip(lower).zip(upper) {
            let (l, u) = if l.is_finite() && u.is_finite() {
                (l, u)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            *x = l + (u - l) * self.next_f64();
        }
    }
}

/// The independent columns and the name of each base parameter.
pub struct Base {
    /// Indices of the independent parameters, ascending.
    pub independent: Vec<usize>,
    /// `pi_independent + beta pi_dependent`, as the runtime names it.
    pub names: Vec<String>,
}

/// Ranks the regressor columns. `regressor(q, qd, qdd)` returns `Y` (n x p).
pub fn base(
    n: usize,
    lower: &[f64],
    upper: &[f64],
    names: &[String],
    mut regressor: impl FnMut(&[f64], &[f64], &[f64]) -> DMatrix<f64>,
) -> Base {
    let p = names.len();
    if p == 0 || n == 0 {
        return Base {
            independent: Vec::new(),
            names: Vec::new(),
        };
    }
    let mut rng = SplitMix64(BASE_SEED);
    let mut w = DMatrix::zeros(BASE_SAMPLES * n, p);
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
    for s in 0..BASE_SAMPLES {
        rng.fill(lower, upper, &mut q);
        rng.fill(&lo, &hi, &mut qd);
        rng.fill(&lo, &hi, &mut qdd);
        w.rows_mut(s * n, n).copy_from(&regressor(&q, &qd, &qdd));
    }
    let norms: Vec<f64> = (0..p).map(|j| w.column(j).norm()).collect();
    let largest = norms.iter().cloned().fold(0.0, f64::max);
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
    let rank = (0..steps)
        .take_while(|&k| r[(k, k)].abs() / r00 > BASE_TOL)
        .count();
    let r11 = r.view((0, 0), (rank, rank)).upper_triangle();
    let r12 = r.view((0, rank), (rank, p - rank)).into_owned();
    let beta_scaled = r11
        .solve_upper_triangular(&r12)
        .expect("pivots above BASE_TOL are non-zero");
    let mut ind: Vec<(usize, usize)> = (0..rank).map(|k| (perm[k], k)).collect();
    let mut dep: Vec<(usize, usize)> = (rank..p).map(|k| (perm[k], k - rank)).collect();
    ind.sort();
    dep.sort();
    let names = ind
        .iter()
        .map(|&(pi, ki)| {
            let mut s = names[pi].clone();
            for &(pd, kd) in &dep {
                let c = beta_scaled[(ki, kd)] * scale[pd] / scale[pi];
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
    Base {
        independent: ind.iter().map(|x| x.0).collect(),
        names,
    }
}

/// `x` with 6 significant digits, shortest form (the runtime's naming).
fn significant(x: f64) -> String {
    let e = x.log10().floor() as i32;
    let f = 10f64.powi(5 - e);
    let r = (x * f).round() / f;
    format!("{r}")
}

/// The runtime's Householder QR with pivoting on the largest remaining column norm, ties
/// broken by the lowest parameter index (see [`TIE`]).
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

/// Evaluates the outputs `y` (row-major n x p) of `g` as a matrix.
pub fn regressor_matrix(g: &Graph, y: &[Id], n: usize, inputs: &[f64]) -> DMatrix<f64> {
    let x = eval(g, inputs);
    let p = y.len() / n;
    DMatrix::from_fn(n, p, |i, k| x[y[i * p + k]])
}
