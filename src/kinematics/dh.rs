//! [`DhKinematics`]: the [`Kinematics`] of one row of a spec's DH table, through the model
//! crate's DH evaluator (the chain of rows resolved once, so each call is allocation-free).

use nalgebra::Matrix4;
use poekin_model::eval;
use poekin_model::model::{Dh, Model};

use super::{Kinematics, nan_pose};

/// One row of a DH table as a [`Kinematics`]: the product of the row transforms from the base,
/// and the geometric Jacobian of the rows' axes, with the model's joint limits. A q or Jacobian
/// buffer of the wrong length evaluates to an all-NaN pose.
#[derive(Debug, Clone)]
pub struct DhKinematics {
    table: Dh,
    chain: Vec<usize>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl DhKinematics {
    /// Row `row` (an index of `model.dh`'s rows), or `None` if the model has no DH table or no
    /// such row.
    pub fn new(model: &Model, row: usize) -> Option<DhKinematics> {
        let table = model.dh.as_ref().filter(|t| row < t.rows.len())?;
        Some(DhKinematics {
            chain: table.chain(row),
            table: table.clone(),
            lower: model.joints.iter().map(|j| j.lower).collect(),
            upper: model.joints.iter().map(|j| j.upper).collect(),
        })
    }
}

impl Kinematics for DhKinematics {
    fn dof(&self) -> usize {
        self.lower.len()
    }
    fn lower(&self) -> &[f64] {
        &self.lower
    }
    fn upper(&self) -> &[f64] {
        &self.upper
    }
    fn fk(&self, q: &[f64]) -> Matrix4<f64> {
        if q.len() != self.dof() {
            return nan_pose();
        }
        eval::dh::chain_fk_jacobian(&self.table, &self.chain, q, None)
    }
    fn fk_jacobian(&self, q: &[f64], j_space: &mut [[f64; 6]]) -> Matrix4<f64> {
        if q.len() != self.dof() || j_space.len() != self.dof() {
            return nan_pose();
        }
        eval::dh::chain_fk_jacobian(&self.table, &self.chain, q, Some(j_space))
    }
}
