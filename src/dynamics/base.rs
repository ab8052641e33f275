//! Base parameters: the independent columns of the regressor, found numerically, and the
//! linear combinations of the full parameters they stand for. The selection itself is
//! `poekin_model::ir::base::select_base`, the one the code generator runs on the
//! generated regressor, so the runtime and the generated `BASE_PARAMETERS` keep the same
//! columns under the same names (ties between structurally equal columns are broken by
//! parameter index, not by rounding).

use nalgebra::{DMatrix, DVector};
use poekin_model::ir::base::select_base;

use super::DynamicModel;

pub use poekin_model::ir::base::{BASE_TOL, ZERO_COLUMN_TOL};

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
    /// largest remaining column norm (Businger–Golub; ties to 1e-9 go to the lowest parameter
    /// index) ranks them, and `beta` solves `R_11 beta = R_12` back in the parameters' units.
    /// Deterministic for a given model, `samples` and `seed`; the code generator's
    /// `BASE_PARAMETERS` is this selection at its `BASE_SAMPLES` and `BASE_SEED`.
    pub fn base_parameters(&self, samples: usize, seed: u64) -> BaseParameters {
        let s = select_base(
            self.dof(),
            &self.lower,
            &self.upper,
            self.parameter_names(),
            samples,
            seed,
            |q, qd, qdd| {
                self.joint_torque_regressor(q, qd, qdd)
                    .expect("sampled inputs are finite and of the right length")
            },
        );
        BaseParameters {
            independent: s.independent,
            dependent: s.dependent,
            beta: s.beta,
            names: s.names,
            pivots: s.pivots,
            samples,
            seed,
        }
    }
}
