//! Rigid-body dynamics of a spec's `[dynamics]` section on the kinematic tree, planar groups
//! and couplings included: inverse dynamics ([`DynamicModel::rnea`]), the mass matrix, the
//! Coriolis/centrifugal and gravity terms, energies, the joint-torque regressor and the base
//! parameters.
//!
//! # Model
//!
//! Every body hangs on an output frame whose pose is `T(q) = prod exp([S_k] theta_k) M`, with
//! `theta_k = sum_j C_kj q_j + offset_k`. A body on a dependent frame (the PSM's parallelogram
//! links, driven by `-pitch` or `+pitch`, or its counterweight, driven by `insertion`) moves
//! with the joints through those gains, and its wrench reaches the joints by virtual work:
//! `tau = sum_i J_i^T F_i`, `J_i` the body Jacobian of its frame with respect to `q`. This is
//! the exact Lagrangian dynamics of the tree of bodies (the parallelogram closure is not a
//! constraint: the model is the open tree whose dependent angles are functions of `q`).
//!
//! The full inverse dynamics is
//! `tau = M(q) qdd + c(q, qd) + g(q) + tau_spring(q) + tau_friction(qd)`, where `M` includes the
//! reflected motor inertias (`armature`) and, for each `[[dynamics.axes]]` entry on a screw with
//! coordinate `x = sum_j C_j q_j`, the joint terms are
//! `C (sign(xdot) F_c + F_v xdot + F_o)` (friction, `sign(0) = 0`), `C I_a xddot` (armature)
//! and `C K (x - x_rest)` (spring).
//!
//! # Parameters
//!
//! The parameter vector `pi` ([`DynamicModel::parameters`], names in
//! [`DynamicModel::parameter_names`]) is, in spec order, for each body the 10 standard
//! parameters in Pinocchio's order
//! `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` (kg, kg m, kg m^2): first
//! moment and inertia tensor **about the origin of the body's frame, in that frame's axes**
//! (`I = I_com + m S(c)^T S(c)`); then for each axis entry, when given, `[F_c, F_v, F_o]`,
//! `[I_a]`, `[K]`. Spring rest positions are constants of the model, not parameters.
//! `tau = Y(q, qd, qdd) pi` exactly ([`DynamicModel::joint_torque_regressor`]).
//!
//! Conventions: twists `[omega; v]`, wrenches `[moment; force]`, m, rad, kg, s, N, N m.

mod base;
mod regressor;
mod rnea;
mod spatial;

pub use base::{BASE_TOL, BaseParameters, ZERO_COLUMN_TOL};

use nalgebra::{DMatrix, DVector, Matrix4, Matrix6, Vector3, Vector6};
use poekin_model::Model;
use poekin_model::dynamics_spec::Coupling;
use poekin_model::geometry::se3;
use poekin_model::model::Gain;

use crate::EvalError;

/// Why a dynamics model or evaluation was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// The spec has no `[dynamics]` section.
    #[error("spec of {0} has no [dynamics] section")]
    NoDynamics(String),
    /// A joint-space input (`q`, `qd`, `qdd`, `tau`) has the wrong length or a non-finite entry.
    #[error("{what}: {source}")]
    Input {
        /// Which input.
        what: &'static str,
        /// The problem.
        source: EvalError,
    },
    /// A parameter vector has the wrong length or a non-finite entry.
    #[error("parameter vector: {0}")]
    Parameters(String),
    /// The spec has no `[dynamics.coupling]`.
    #[error("spec of {0} has no [dynamics.coupling]")]
    NoCoupling(String),
    /// The coupling matrix is singular (only possible for a model not built from a spec).
    #[error("coupling matrix of {0} is singular")]
    SingularCoupling(String),
}

/// One screw occurrence of the kinematic tree: node `k` moves relative to its parent by
/// `exp([S] theta)`, `S` the space screw at home. Node frames are the partial products
/// `exp([S_1] theta_1) ... exp([S_k] theta_k)` (the base frame at home), so a node's screw in its
/// own frame is `S` itself.
#[derive(Debug, Clone)]
pub(crate) struct Node {
    pub(crate) parent: Option<usize>,
    pub(crate) screw: Vector6<f64>,
    pub(crate) drive: Vec<Gain>,
    pub(crate) offset: f64,
}

/// A body placed on the tree: its frame is `T_node M`.
#[derive(Debug, Clone)]
pub(crate) struct PlacedBody {
    pub(crate) node: Option<usize>,
    /// `M`: the body frame in its node's frame.
    pub(crate) home: Matrix4<f64>,
    /// `Ad(M^-1)`: node-frame twists to body-frame twists.
    pub(crate) to_body: Matrix6<f64>,
}

/// Joint terms of one `[[dynamics.axes]]` entry; each `Some` is its parameter index.
#[derive(Debug, Clone)]
pub(crate) struct AxisTerms {
    pub(crate) drive: Vec<Gain>,
    pub(crate) friction: Option<usize>,
    pub(crate) armature: Option<usize>,
    pub(crate) spring: Option<(usize, f64)>,
}

/// The dynamics of a validated model with a `[dynamics]` section, for one parameter vector.
#[derive(Debug, Clone)]
pub struct DynamicModel {
    robot: String,
    joint_names: Vec<String>,
    pub(crate) nodes: Vec<Node>,
    pub(crate) bodies: Vec<PlacedBody>,
    pub(crate) axes: Vec<AxisTerms>,
    /// Base frame, m/s^2.
    pub(crate) gravity: Vector3<f64>,
    pub(crate) params: DVector<f64>,
    /// Spatial inertia of each node in its own frame (sum of its bodies'), from `params`.
    pub(crate) node_inertia: Vec<Option<Matrix6<f64>>>,
    names: Vec<String>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    coupling: Option<Coupling>,
}

impl DynamicModel {
    /// Builds the dynamics of `model` with the parameters written in its spec.
    pub fn new(model: &Model) -> Result<DynamicModel, DynamicsError> {
        let dynamics = model
            .dynamics
            .as_ref()
            .ok_or_else(|| DynamicsError::NoDynamics(model.robot.clone()))?;
        // The tree of screw occurrences: frames sharing a path prefix share its nodes.
        let mut nodes: Vec<Node> = Vec::new();
        let mut key: Vec<(Option<usize>, usize)> = Vec::new();
        let mut frame_node = Vec::new();
        for f in &model.frames {
            let mut cur = None;
            for &s in &f.path {
                cur = Some(match key.iter().position(|k| *k == (cur, s)) {
                    Some(k) => k,
                    None => {
                        let sc = &model.screws[s];
                        key.push((cur, s));
                        nodes.push(Node {
                            parent: cur,
                            screw: Vector6::new(
                                sc.omega.x, sc.omega.y, sc.omega.z, sc.v.x, sc.v.y, sc.v.z,
                            ),
                            drive: sc.drive.clone(),
                            offset: sc.offset,
                        });
                        nodes.len() - 1
                    }
                });
            }
            frame_node.push(cur);
        }
        let mut names = Vec::new();
        let mut params = Vec::new();
        let mut bodies = Vec::new();
        for b in &dynamics.bodies {
            let frame = &model.frames[b.frame];
            let home = frame.home;
            bodies.push(PlacedBody {
                node: frame_node[b.frame],
                home,
                to_body: se3::adjoint(&se3::inverse(&home)),
            });
            params.extend_from_slice(&b.parameters());
            for p in BODY_PARAMETER_NAMES {
                names.push(format!("{}.{p}", frame.name));
            }
        }
        let mut axes = Vec::new();
        for a in &dynamics.axes {
            let screw = &model.screws[a.screw].name;
            let mut t = AxisTerms {
                drive: a.drive.clone(),
                friction: None,
                armature: None,
                spring: None,
            };
            if let Some(f) = a.friction {
                t.friction = Some(params.len());
                params.extend_from_slice(&[f.coulomb, f.viscous, f.offset]);
                for p in ["fc", "fv", "fo"] {
                    names.push(format!("{screw}.{p}"));
                }
            }
            if let Some(ia) = a.armature {
                t.armature = Some(params.len());
                params.push(ia);
                names.push(format!("{screw}.ia"));
            }
            if let Some(s) = a.spring {
                t.spring = Some((params.len(), s.rest));
                params.push(s.stiffness);
                names.push(format!("{screw}.k"));
            }
            axes.push(t);
        }
        let mut m = DynamicModel {
            robot: model.robot.clone(),
            joint_names: model.joints.iter().map(|j| j.name.clone()).collect(),
            node_inertia: vec![None; nodes.len()],
            nodes,
            bodies,
            axes,
            gravity: dynamics.gravity,
            params: DVector::from_vec(params),
            names,
            lower: model.joints.iter().map(|j| j.lower).collect(),
            upper: model.joints.iter().map(|j| j.upper).collect(),
            coupling: dynamics.coupling.clone(),
        };
        m.update_inertias();
        Ok(m)
    }

    /// The same robot with another parameter vector (layout of [`Self::parameter_names`]),
    /// e.g. identified values. Any finite values are accepted: an identified set need not be
    /// physically consistent.
    pub fn with_parameters(&self, pi: &DVector<f64>) -> Result<DynamicModel, DynamicsError> {
        if pi.len() != self.params.len() {
            return Err(DynamicsError::Parameters(format!(
                "{} entries, the model of {} has {} parameters",
                pi.len(),
                self.robot,
                self.params.len()
            )));
        }
        if let Some(i) = pi.iter().position(|x| !x.is_finite()) {
            return Err(DynamicsError::Parameters(format!(
                "entry {i} ({}) is not finite: {}",
                self.names[i], pi[i]
            )));
        }
        let mut m = self.clone();
        m.params = pi.clone();
        m.update_inertias();
        Ok(m)
    }

    fn update_inertias(&mut self) {
        let mut g = vec![None; self.nodes.len()];
        for (i, b) in self.bodies.iter().enumerate() {
            let Some(n) = b.node else { continue };
            let gb = spatial::inertia(&self.body_parameters(i));
            let gn = b.to_body.transpose() * gb * b.to_body;
            g[n] = Some(g[n].unwrap_or_else(Matrix6::zeros) + gn);
        }
        self.node_inertia = g;
    }

    pub(crate) fn body_parameters(&self, body: usize) -> [f64; 10] {
        let mut p = [0.0; 10];
        p.copy_from_slice(&self.params.as_slice()[10 * body..10 * body + 10]);
        p
    }

    /// Robot name.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// Number of joints (length of q).
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Joint lower and upper limits (rad or m), as in the spec.
    pub fn limits(&self) -> (&[f64], &[f64]) {
        (&self.lower, &self.upper)
    }

    /// Number of bodies.
    pub fn num_bodies(&self) -> usize {
        self.bodies.len()
    }

    /// The parameter vector `pi` (see the module documentation for the layout and units).
    pub fn parameters(&self) -> &DVector<f64> {
        &self.params
    }

    /// Names of the entries of `pi`: `<frame>.m`, `.mx`, `.my`, `.mz`, `.Ixx`, `.Ixy`, `.Iyy`,
    /// `.Ixz`, `.Iyz`, `.Izz` per body, `<screw>.fc`, `.fv`, `.fo`, `.ia`, `.k` per axis entry.
    pub fn parameter_names(&self) -> &[String] {
        &self.names
    }

    /// Gravitational acceleration in the base frame (m/s^2).
    pub fn gravity_acceleration(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The spec's `[dynamics.coupling]`, if any.
    pub fn coupling(&self) -> Option<&Coupling> {
        self.coupling.as_ref()
    }

    /// Joint positions (or velocities, accelerations: the map is linear) from measured ones:
    /// `q[joints] = matrix^-1 measured[joints]` on the coupled joints, the other entries as given.
    pub fn joints_from_measured(&self, measured: &[f64]) -> Result<DVector<f64>, DynamicsError> {
        let c = self.coupling_checked(measured, "measured")?;
        let sub = DVector::from_iterator(c.joints.len(), c.joints.iter().map(|&j| measured[j]));
        // Invertibility is checked when a spec is loaded; a hand-built model may still hold a
        // singular matrix.
        let x = c
            .matrix
            .clone()
            .lu()
            .solve(&sub)
            .ok_or_else(|| DynamicsError::SingularCoupling(self.robot.clone()))?;
        let mut q = DVector::from_column_slice(measured);
        for (k, &j) in c.joints.iter().enumerate() {
            q[j] = x[k];
        }
        Ok(q)
    }

    /// Joint forces from measured ones by virtual work: `tau[joints] = matrix^T
    /// tau_measured[joints]`, the other entries as given.
    pub fn torques_from_measured(&self, measured: &[f64]) -> Result<DVector<f64>, DynamicsError> {
        let c = self.coupling_checked(measured, "measured torque")?;
        let sub = DVector::from_iterator(c.joints.len(), c.joints.iter().map(|&j| measured[j]));
        let x = c.matrix.transpose() * sub;
        let mut t = DVector::from_column_slice(measured);
        for (k, &j) in c.joints.iter().enumerate() {
            t[j] = x[k];
        }
        Ok(t)
    }

    fn coupling_checked(&self, v: &[f64], what: &'static str) -> Result<&Coupling, DynamicsError> {
        let c = self
            .coupling
            .as_ref()
            .ok_or_else(|| DynamicsError::NoCoupling(self.robot.clone()))?;
        self.check(v, what)?;
        Ok(c)
    }

    /// Checks one joint-space input.
    pub(crate) fn check(&self, v: &[f64], what: &'static str) -> Result<(), DynamicsError> {
        let source = if v.len() != self.dof() {
            EvalError::WrongLength {
                robot: self.robot.clone(),
                expected: self.dof(),
                found: v.len(),
                names: self.joint_names.join(", "),
            }
        } else if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            EvalError::NotFinite {
                index: i,
                joint: self.joint_names[i].clone(),
                value: v[i],
            }
        } else {
            return Ok(());
        };
        Err(DynamicsError::Input { what, source })
    }

    pub(crate) fn check3(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<(), DynamicsError> {
        self.check(q, "q")?;
        self.check(qd, "qd")?;
        self.check(qdd, "qdd")
    }
}

/// Suffixes of the 10 standard parameters of a body, Pinocchio's order.
pub const BODY_PARAMETER_NAMES: [&str; 10] = [
    "m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
];

/// `sum gain * v[joint]`.
pub(crate) fn coord(drive: &[Gain], v: &[f64]) -> f64 {
    drive.iter().map(|g| g.gain * v[g.joint]).sum()
}

/// A matrix of `rows` x `cols` zeros (shorthand).
pub(crate) fn zeros(rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::zeros(rows, cols)
}
