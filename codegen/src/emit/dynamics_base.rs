//! The build-time half of base-parameter selection: the generated regressor graph evaluated
//! numerically and handed to [`poekin_model::ir::base::select_base`], the one selection that the
//! runtime (`poekin::dynamics::DynamicModel::base_parameters`) also runs on its own regressor,
//! so that both keep the same columns under the same names.

use nalgebra::DMatrix;
use poekin_model::ir::base::select_base;

use super::expr::{Graph, Id, Node};

/// Number of random states stacked at build time (the runtime's callers use 300 for the PSM).
pub const BASE_SAMPLES: usize = 300;
/// SplitMix64 seed of the build-time states.
pub const BASE_SEED: u64 = 1;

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
/// The independent columns and the name of each base parameter, as the emitter uses them.
pub struct Base {
    /// Indices of the independent parameters, ascending.
    pub independent: Vec<usize>,
    /// `pi_independent + beta pi_dependent`, as the runtime names it.
    pub names: Vec<String>,
}

/// [`select_base`] at the build-time states ([`BASE_SAMPLES`] from [`BASE_SEED`]).
/// `regressor(q, qd, qdd)` returns `Y` (n x p).
pub fn base(
    n: usize,
    lower: &[f64],
    upper: &[f64],
    names: &[String],
    regressor: impl FnMut(&[f64], &[f64], &[f64]) -> DMatrix<f64>,
) -> Base {
    let s = select_base(n, lower, upper, names, BASE_SAMPLES, BASE_SEED, regressor);
    Base {
        independent: s.independent,
        names: s.names,
    }
}
/// Evaluates the outputs `y` (row-major n x p) of `g` as a matrix.
pub fn regressor_matrix(g: &Graph, y: &[Id], n: usize, inputs: &[f64]) -> DMatrix<f64> {
    let x = eval(g, inputs);
    let p = y.len() / n;
    DMatrix::from_fn(n, p, |i, k| x[y[i * p + k]])
}
