//! The joint-torque regressor `Y(q, qd, qdd)` with `tau = Y pi`.

use nalgebra::{DMatrix, Vector6};

use super::rnea::signum0;
use super::{DynamicModel, DynamicsError, coord, spatial, zeros};

impl DynamicModel {
    /// The regressor `Y` (n x p, p = [`Self::parameters`]`.len()`) of the inverse dynamics:
    /// `rnea(q, qd, qdd) = Y(q, qd, qdd) pi` for every parameter vector `pi` of this layout.
    ///
    /// Body `i`'s 10 columns are `J_i^T K_i`, `J_i` the body Jacobian of its frame and `K_i` the
    /// 6 x 10 map from its standard parameters to its Newton–Euler wrench
    /// `G(pi_i) A_i - ad(V_i)^T G(pi_i) V_i` (gravity in `A_i`); a joint term's column is its
    /// coordinate's gain vector `C` times `sign(xdot)`, `xdot`, `1` (friction), `xddot`
    /// (armature) or `x - x_rest` (spring). Computed through Jacobians, not the backward
    /// recursion of [`Self::rnea`], so the two check each other.
    pub fn joint_torque_regressor(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<DMatrix<f64>, DynamicsError> {
        self.check3(q, qd, qdd)?;
        let n = self.dof();
        let mut y = zeros(n, self.params.len());
        let fw = self.forward(q, qd, qdd, true, true);
        for (i, b) in self.bodies.iter().enumerate() {
            let Some(node) = b.node else { continue };
            let v = b.to_body * fw.v[node];
            let a = b.to_body * fw.a[node];
            let j = b.to_body * &fw.jac[node];
            for p in 0..10 {
                let mut unit = [0.0; 10];
                unit[p] = 1.0;
                let f: Vector6<f64> = spatial::wrench(&spatial::inertia(&unit), &v, &a);
                let col = j.transpose() * f;
                y.column_mut(10 * i + p).copy_from(&col);
            }
        }
        for a in &self.axes {
            let x = coord(&a.drive, q);
            let xd = coord(&a.drive, qd);
            let xdd = coord(&a.drive, qdd);
            let mut put = |col: usize, s: f64| {
                for g in &a.drive {
                    y[(g.joint, col)] += g.gain * s;
                }
            };
            if let Some(i) = a.friction {
                put(i, signum0(xd));
                put(i + 1, xd);
                put(i + 2, 1.0);
            }
            if let Some(i) = a.armature {
                put(i, xdd);
            }
            if let Some((i, rest)) = a.spring {
                put(i, x - rest);
            }
        }
        Ok(y)
    }
}
