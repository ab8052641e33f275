//! Recursive Newton–Euler inverse dynamics over the tree of screw occurrences, and the terms
//! derived from it (mass matrix, Coriolis/centrifugal and gravity vectors, energies).

use nalgebra::{DMatrix, DVector, Matrix4, Matrix6, Matrix6xX, Vector3, Vector6};
use poekin_model::geometry::se3;

use super::{DynamicModel, DynamicsError, coord, spatial, zeros};

/// Per-node quantities of one forward pass, all in the node's own frame.
pub(crate) struct Forward {
    /// `Ad(exp(-[S] theta))`: parent-node twists to this node's frame.
    pub(crate) ad: Vec<Matrix6<f64>>,
    /// Body twist of the node frame.
    pub(crate) v: Vec<Vector6<f64>>,
    /// Its time derivative, plus the base acceleration `[0; -g]` carried along when gravity is on.
    pub(crate) a: Vec<Vector6<f64>>,
    /// Pose in the base frame.
    pub(crate) pose: Vec<Matrix4<f64>>,
    /// Body Jacobian of the node frame with respect to q (6 x n), when asked for.
    pub(crate) jac: Vec<Matrix6xX<f64>>,
}

impl DynamicModel {
    /// Forward pass: twists `V_k = Ad_k V_parent + S theta_dot`, accelerations
    /// `A_k = Ad_k A_parent + ad(V_k) S theta_dot + S theta_ddot` (theta affine in q, so no
    /// gain derivative terms), poses and optionally Jacobians `J_k = Ad_k J_parent + S C_k`.
    pub(crate) fn forward(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: bool,
        jacobians: bool,
    ) -> Forward {
        let n = self.nodes.len();
        let root_a = if gravity {
            Vector6::new(
                0.0,
                0.0,
                0.0,
                -self.gravity.x,
                -self.gravity.y,
                -self.gravity.z,
            )
        } else {
            Vector6::zeros()
        };
        let mut f = Forward {
            ad: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
            a: Vec::with_capacity(n),
            pose: Vec::with_capacity(n),
            jac: Vec::new(),
        };
        for (k, node) in self.nodes.iter().enumerate() {
            let s = &node.screw;
            let th = node.offset + coord(&node.drive, q);
            let thd = coord(&node.drive, qd);
            let thdd = coord(&node.drive, qdd);
            let (w, v) = (
                s.fixed_rows::<3>(0).into_owned(),
                s.fixed_rows::<3>(3).into_owned(),
            );
            let e = se3::exp_screw(&w, &v, th);
            let ad = se3::adjoint(&se3::inverse(&e));
            let (vp, ap, tp) = match node.parent {
                Some(p) => (f.v[p], f.a[p], f.pose[p]),
                None => (Vector6::zeros(), root_a, Matrix4::identity()),
            };
            let vk = ad * vp + s * thd;
            let ak = ad * ap + spatial::ad(&vk, s) * thd + s * thdd;
            if jacobians {
                let mut j = match node.parent {
                    Some(p) => ad * &f.jac[p],
                    None => Matrix6xX::zeros(self.dof()),
                };
                for g in &node.drive {
                    for r in 0..6 {
                        j[(r, g.joint)] += s[r] * g.gain;
                    }
                }
                f.jac.push(j);
            }
            f.ad.push(ad);
            f.v.push(vk);
            f.a.push(ak);
            f.pose.push(tp * e);
            debug_assert_eq!(f.v.len(), k + 1);
        }
        f
    }

    /// Rigid-body part only (no armature, friction or spring).
    pub(crate) fn rigid(&self, q: &[f64], qd: &[f64], qdd: &[f64], gravity: bool) -> DVector<f64> {
        let fw = self.forward(q, qd, qdd, gravity, false);
        let n = self.nodes.len();
        let mut wrench: Vec<Vector6<f64>> = (0..n)
            .map(|k| match &self.node_inertia[k] {
                Some(g) => spatial::wrench(g, &fw.v[k], &fw.a[k]),
                None => Vector6::zeros(),
            })
            .collect();
        let mut tau = DVector::zeros(self.dof());
        // Children have larger indices than their parents: one reverse sweep accumulates
        // every subtree's wrench into its root before the root is read.
        for k in (0..n).rev() {
            let node = &self.nodes[k];
            let t = node.screw.dot(&wrench[k]);
            for g in &node.drive {
                tau[g.joint] += g.gain * t;
            }
            if let Some(p) = node.parent {
                let back = fw.ad[k].transpose() * wrench[k];
                wrench[p] += back;
            }
        }
        tau
    }

    /// Armature, friction and spring forces for `q`, `qd`, `qdd`.
    pub(crate) fn joint_terms(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
        let p = &self.params;
        let mut tau = DVector::zeros(self.dof());
        for a in &self.axes {
            let xd = coord(&a.drive, qd);
            let mut t = 0.0;
            if let Some(i) = a.friction {
                t += signum0(xd) * p[i] + p[i + 1] * xd + p[i + 2];
            }
            if let Some(i) = a.armature {
                t += p[i] * coord(&a.drive, qdd);
            }
            if let Some((i, rest)) = a.spring {
                t += p[i] * (coord(&a.drive, q) - rest);
            }
            for g in &a.drive {
                tau[g.joint] += g.gain * t;
            }
        }
        tau
    }

    /// Inverse dynamics: the joint forces (N m or N, one per joint) that produce `qdd` at `q`,
    /// `qd` (rad, m; per s, per s^2) against gravity, with every body on the tree and every
    /// armature, friction and spring term:
    /// `tau = M(q) qdd + c(q, qd) + g(q) + tau_spring(q) + tau_friction(qd)`.
    ///
    /// Recursive Newton–Euler: one forward sweep of twists and accelerations over the tree of
    /// screw occurrences, one backward sweep of wrenches, each screw's force `S^T F` spread to
    /// the joints by its drive gains (virtual work).
    pub fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<DVector<f64>, DynamicsError> {
        self.check3(q, qd, qdd)?;
        Ok(self.rigid(q, qd, qdd, true) + self.joint_terms(q, qd, qdd))
    }

    /// Joint-space mass matrix `M(q)` (n x n, symmetric): `sum_i J_i^T G_i J_i` over the bodies
    /// (body Jacobian `J_i` of the body's frame, spatial inertia `G_i` about its origin) plus
    /// `I_a C C^T` for each armature on a coordinate `x = C q`.
    pub fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, DynamicsError> {
        self.check(q, "q")?;
        let z = vec![0.0; self.dof()];
        let fw = self.forward(q, &z, &z, false, true);
        let mut m = zeros(self.dof(), self.dof());
        for (k, g) in self.node_inertia.iter().enumerate() {
            if let Some(g) = g {
                m += fw.jac[k].transpose() * g * &fw.jac[k];
            }
        }
        for a in &self.axes {
            if let Some(i) = a.armature {
                for x in &a.drive {
                    for y in &a.drive {
                        m[(x.joint, y.joint)] += self.params[i] * x.gain * y.gain;
                    }
                }
            }
        }
        Ok(m)
    }

    /// Coriolis and centrifugal forces `c(q, qd) = C(q, qd) qd` (N m or N): the rigid-body
    /// inverse dynamics at zero acceleration without gravity (no friction, no spring).
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> Result<DVector<f64>, DynamicsError> {
        self.check(q, "q")?;
        self.check(qd, "qd")?;
        Ok(self.rigid(q, qd, &vec![0.0; self.dof()], false))
    }

    /// Generalized gravity forces `g(q)` (N m or N): the gradient of the bodies' potential
    /// energy; the springs are separate ([`Self::spring_forces`]).
    pub fn gravity(&self, q: &[f64]) -> Result<DVector<f64>, DynamicsError> {
        self.check(q, "q")?;
        let z = vec![0.0; self.dof()];
        Ok(self.rigid(q, &z, &z, true))
    }

    /// Spring forces `sum C K (C q - x_rest)` (N m or N).
    pub fn spring_forces(&self, q: &[f64]) -> Result<DVector<f64>, DynamicsError> {
        self.check(q, "q")?;
        let mut tau = DVector::zeros(self.dof());
        for a in &self.axes {
            if let Some((i, rest)) = a.spring {
                let t = self.params[i] * (coord(&a.drive, q) - rest);
                for g in &a.drive {
                    tau[g.joint] += g.gain * t;
                }
            }
        }
        Ok(tau)
    }

    /// Friction forces `sum C (sign(xdot) F_c + F_v xdot + F_o)` (N m or N), `sign(0) = 0`.
    pub fn friction(&self, qd: &[f64]) -> Result<DVector<f64>, DynamicsError> {
        self.check(qd, "qd")?;
        let mut tau = DVector::zeros(self.dof());
        for a in &self.axes {
            if let Some(i) = a.friction {
                let xd = coord(&a.drive, qd);
                let p = &self.params;
                let t = signum0(xd) * p[i] + p[i + 1] * xd + p[i + 2];
                for g in &a.drive {
                    tau[g.joint] += g.gain * t;
                }
            }
        }
        Ok(tau)
    }

    /// Kinetic energy (J): `sum_i V_i^T G_i V_i / 2` plus `I_a xdot^2 / 2` per armature.
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> Result<f64, DynamicsError> {
        self.check(q, "q")?;
        self.check(qd, "qd")?;
        let z = vec![0.0; self.dof()];
        let fw = self.forward(q, qd, &z, false, false);
        let mut e = 0.0;
        for (k, g) in self.node_inertia.iter().enumerate() {
            if let Some(g) = g {
                e += 0.5 * fw.v[k].dot(&(g * fw.v[k]));
            }
        }
        for a in &self.axes {
            if let Some(i) = a.armature {
                e += 0.5 * self.params[i] * coord(&a.drive, qd).powi(2);
            }
        }
        Ok(e)
    }

    /// Potential energy (J): `-g . (m p_com)` over the bodies (base frame, zero at the base
    /// origin) plus `K (x - x_rest)^2 / 2` per spring.
    pub fn potential_energy(&self, q: &[f64]) -> Result<f64, DynamicsError> {
        self.check(q, "q")?;
        let z = vec![0.0; self.dof()];
        let fw = self.forward(q, &z, &z, false, false);
        let mut e = 0.0;
        for (i, b) in self.bodies.iter().enumerate() {
            let t = match b.node {
                Some(n) => fw.pose[n] * b.home,
                None => b.home,
            };
            let p = self.body_parameters(i);
            let h = Vector3::new(p[1], p[2], p[3]);
            let first_moment = se3::rotation(&t) * h + se3::translation(&t) * p[0];
            e -= self.gravity.dot(&first_moment);
        }
        for a in &self.axes {
            if let Some((i, rest)) = a.spring {
                e += 0.5 * self.params[i] * (coord(&a.drive, q) - rest).powi(2);
            }
        }
        Ok(e)
    }
}

/// `sign(x)` with `sign(0) = 0` (the friction model's convention).
pub(crate) fn signum0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
