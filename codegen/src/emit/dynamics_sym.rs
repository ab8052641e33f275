//! Symbolic rigid-body dynamics of a model's `[dynamics]` section on the expression [`Graph`]:
//! the forward sweep of twists, accelerations and body Jacobians over the tree of screw
//! occurrences, the Newton–Euler wrench, the backward sweep of inverse dynamics and the
//! joint-torque regressor.
//!
//! Every node of the tree gets a constant local frame `H_k` whose z axis is its screw (the
//! spec's own frame when one fits, so a DH chain keeps its sparse DH transforms): the motion of
//! a node relative to its parent is then a constant transform `X_k = H_parent^-1 H_k` followed
//! by a rotation about, or a translation along, z by `theta`. That is the same dynamics as the
//! runtime's (which works in frames at the home pose of the base) in a form whose constants
//! are mostly 0 and ±1, which the graph folds away.

use nalgebra::{Matrix3, Matrix4, Matrix6, Vector3};

pub use super::dynamics_alg::{Alg, Joint, V3, coord};
use super::dynamics_alg::{joint_in, joint_out};
use super::expr::{Graph, Id};
use poekin_model::geometry::se3;
use poekin_model::model::{Gain, JointKind, Model};

/// Entries this close to 0 or ±1 in the constant transforms are rounding of exact values
/// (products of right-angle rotations) and are snapped to them so they fold.
const SNAP: f64 = 1e-14;

/// Inertia parameters of a node smaller than this times its largest are rounding noise of
/// the frame change (an exact zero of the body frame) and are dropped.
const INERTIA_SNAP: f64 = 1e-15;

/// One screw occurrence of the tree.
pub struct TreeNode {
    /// Parent node.
    pub parent: Option<usize>,
    /// Revolute: rotation about local z; prismatic: translation along local z.
    pub kind: JointKind,
    /// `theta = sum gain q + offset`.
    pub drive: Vec<Gain>,
    /// Constant offset of theta.
    pub offset: f64,
    /// `X_k = H_parent^-1 H_k` (H of the base: identity).
    pub x: Matrix4<f64>,
    /// Name of the screw (names the sine and cosine).
    pub name: String,
}

/// A body on a node: its frame is `H_k M` in local terms.
pub struct TreeBody {
    /// Node it moves with (`None`: fixed to the base, no force on the joints).
    pub node: Option<usize>,
    /// `M = H_k^-1 T_body` at home, `None` when it is the identity.
    pub m: Option<Matrix4<f64>>,
}

/// The tree of a model with dynamics.
pub struct Tree {
    /// Nodes, parents first.
    pub nodes: Vec<TreeNode>,
    /// Bodies in spec order.
    pub bodies: Vec<TreeBody>,
    /// Each node's 10 inertia parameters in its local frame (sum of its bodies'), if any.
    pub node_params: Vec<Option<[f64; 10]>>,
    /// Base-frame gravity (m/s^2).
    pub gravity: Vector3<f64>,
}

fn snap(x: f64) -> f64 {
    for t in [0.0, 1.0, -1.0] {
        if (x - t).abs() <= SNAP {
            return t;
        }
    }
    x
}

fn snap4(t: &Matrix4<f64>) -> Matrix4<f64> {
    t.map(snap)
}

/// A rotation whose third column is the unit vector `z`.
fn basis_with_z(z: &Vector3<f64>) -> Matrix3<f64> {
    let e = [Vector3::x(), Vector3::y(), Vector3::z()]
        .into_iter()
        .min_by(|a, b| a.dot(z).abs().total_cmp(&b.dot(z).abs()))
        .expect("three axes");
    let x = (e - z * e.dot(z)).normalize();
    let y = z.cross(&x);
    Matrix3::from_columns(&[x, y, *z])
}

impl Tree {
    /// Builds the tree of `model` (which must have a `[dynamics]` section).
    pub fn new(model: &Model) -> Tree {
        let dynamics = model.dynamics.as_ref().expect("caller checks [dynamics]");
        // The same tree of screw occurrences as the runtime: frames sharing a path prefix share
        // its nodes.
        let mut key: Vec<(Option<usize>, usize)> = Vec::new();
        let mut frame_node = Vec::new();
        for f in &model.frames {
            let mut cur = None;
            for &s in &f.path {
                cur = Some(match key.iter().position(|k| *k == (cur, s)) {
                    Some(k) => k,
                    None => {
                        key.push((cur, s));
                        key.len() - 1
                    }
                });
            }
            frame_node.push(cur);
        }
        let mut h: Vec<Matrix4<f64>> = Vec::with_capacity(key.len());
        let mut nodes = Vec::with_capacity(key.len());
        for (k, &(parent, s)) in key.iter().enumerate() {
            let sc = &model.screws[s];
            let hp = parent.map_or_else(Matrix4::identity, |p| h[p]);
            let (z, point) = match sc.kind {
                JointKind::Revolute => (sc.omega, sc.omega.cross(&sc.v)),
                JointKind::Prismatic => (sc.v, se3::translation(&hp)),
            };
            let on_axis = |t: &Matrix4<f64>| {
                let zt = se3::rotation(t).column(2).into_owned();
                let d = se3::translation(t) - point;
                (zt - z).abs().max() <= SNAP
                    && (sc.kind == JointKind::Prismatic || (d - z * z.dot(&d)).norm() <= SNAP)
            };
            // A frame of the spec on this node whose z is the axis, else the parent's axes
            // when they fit, else a constructed basis.
            let own = model
                .frames
                .iter()
                .enumerate()
                .find(|(f, fr)| frame_node[*f] == Some(k) && on_axis(&fr.home))
                .map(|(_, fr)| fr.home);
            let hk = own.unwrap_or_else(|| {
                let rp = se3::rotation(&hp);
                let r = if (rp.column(2) - z).abs().max() <= SNAP {
                    rp
                } else {
                    basis_with_z(&z)
                };
                se3::from_parts(&r, &point)
            });
            nodes.push(TreeNode {
                parent,
                kind: sc.kind,
                drive: sc.drive.clone(),
                offset: sc.offset,
                x: snap4(&(se3::inverse(&hp) * hk)),
                name: sc.name.to_lowercase(),
            });
            h.push(hk);
        }
        let mut bodies = Vec::new();
        let mut inertia: Vec<Option<Matrix6<f64>>> = vec![None; nodes.len()];
        for b in &dynamics.bodies {
            let frame = &model.frames[b.frame];
            let node = frame_node[b.frame];
            let hk = node.map_or_else(Matrix4::identity, |n| h[n]);
            let m = snap4(&(se3::inverse(&hk) * frame.home));
            let identity = m == Matrix4::identity();
            if let Some(n) = node {
                // Spatial inertia in the node frame: Ad(M^-1)^T G_body Ad(M^-1).
                let ad = se3::adjoint(&se3::inverse(&m));
                let g = ad.transpose() * spatial_inertia(&b.parameters()) * ad;
                inertia[n] = Some(inertia[n].unwrap_or_else(Matrix6::zeros) + g);
            }
            bodies.push(TreeBody {
                node,
                m: (!identity).then_some(m),
            });
        }
        let node_params = inertia
            .iter()
            .map(|g| {
                g.map(|g| {
                    let p = [
                        g[(3, 3)],
                        g[(2, 4)],
                        g[(0, 5)],
                        g[(1, 3)],
                        g[(0, 0)],
                        g[(0, 1)],
                        g[(1, 1)],
                        g[(0, 2)],
                        g[(1, 2)],
                        g[(2, 2)],
                    ];
                    let big = p.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                    p.map(|x| {
                        if x.abs() <= INERTIA_SNAP * big {
                            0.0
                        } else {
                            x
                        }
                    })
                })
            })
            .collect();
        Tree {
            nodes,
            bodies,
            node_params,
            gravity: dynamics.gravity,
        }
    }
}

/// `G = [[I, [h]], [[h]^T, m 1]]` from `[m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`.
fn spatial_inertia(p: &[f64; 10]) -> Matrix6<f64> {
    let h = Vector3::new(p[1], p[2], p[3]);
    let i = Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]);
    let s = se3::skew(&h);
    let mut g = Matrix6::zeros();
    g.fixed_view_mut::<3, 3>(0, 0).copy_from(&i);
    g.fixed_view_mut::<3, 3>(0, 3).copy_from(&s);
    g.fixed_view_mut::<3, 3>(3, 0).copy_from(&s.transpose());
    g.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * p[0]));
    g
}

/// Symbolic joint-space inputs: `q`, `qd`, `qdd` (each `n` nodes, constant zeros allowed).
pub struct Inputs {
    /// Positions.
    pub q: Vec<Id>,
    /// Velocities.
    pub qd: Vec<Id>,
    /// Accelerations.
    pub qdd: Vec<Id>,
}

/// Per-node results of the forward sweep, in the node's local frame.
pub struct Forward {
    /// `(sin, cos)` of a revolute node's theta, or a prismatic node's theta.
    pub joint: Vec<Joint>,
    /// Twist `[w; v]`.
    pub v: Vec<(V3, V3)>,
    /// Acceleration `[al; be]`, gravity included as the base acceleration `[0; -g]`.
    pub a: Vec<(V3, V3)>,
    /// Body Jacobian columns (one per joint, `[w; v]`), when asked for.
    pub jac: Vec<Vec<[Id; 6]>>,
}

impl Tree {
    /// Forward sweep. `angle_names` receives the screw name of every theta with a sine.
    pub fn forward(
        &self,
        g: &mut Graph,
        inp: &Inputs,
        gravity: bool,
        jacobians: bool,
        angle_names: &mut std::collections::BTreeMap<Id, String>,
    ) -> Forward {
        let n = inp.q.len();
        let zero = g.konst(0.0);
        let z3 = [zero; 3];
        let mut out = Forward {
            joint: Vec::new(),
            v: Vec::new(),
            a: Vec::new(),
            jac: Vec::new(),
        };
        let mut a = Alg { g };
        let root_a = if gravity {
            a.konst3(&(-self.gravity))
        } else {
            z3
        };
        for node in &self.nodes {
            let coord_q = coord(a.g, &node.drive, &inp.q);
            let off = a.g.konst(node.offset);
            let th = a.g.add(coord_q, off);
            let thd = coord(a.g, &node.drive, &inp.qd);
            let thdd = coord(a.g, &node.drive, &inp.qdd);
            let joint = match node.kind {
                JointKind::Revolute => {
                    angle_names.entry(th).or_insert_with(|| node.name.clone());
                    let (s, c) = a.g.sin_cos(th);
                    Joint::Revolute(s, c)
                }
                JointKind::Prismatic => Joint::Prismatic(th),
            };
            let ((wp, vp), (alp, bep)) = match node.parent {
                Some(p) => (out.v[p], out.a[p]),
                None => ((z3, z3), (z3, root_a)),
            };
            let (w1, v1) = a.twist_in(&node.x, wp, vp);
            let (mut w, mut v) = joint_in(&mut a, joint, w1, v1);
            let (al1, be1) = a.twist_in(&node.x, alp, bep);
            let (mut al, mut be) = joint_in(&mut a, joint, al1, be1);
            // V += S thd; A += ad(V) S thd + S thdd, S = [e_z; 0] or [0; e_z].
            let rev = node.kind == JointKind::Revolute;
            if rev {
                w[2] = a.g.add(w[2], thd);
            } else {
                v[2] = a.g.add(v[2], thd);
            }
            // w x e_z = (w1, -w0, 0); v x e_z likewise.
            let cross_z = |a: &mut Alg, u: V3| {
                let x = a.g.mul(u[1], thd);
                let y = a.g.mul(u[0], thd);
                (x, a.g.neg(y))
            };
            if rev {
                let (x, y) = cross_z(&mut a, w);
                al[0] = a.g.add(al[0], x);
                al[1] = a.g.add(al[1], y);
                let (x, y) = cross_z(&mut a, v);
                be[0] = a.g.add(be[0], x);
                be[1] = a.g.add(be[1], y);
                al[2] = a.g.add(al[2], thdd);
            } else {
                let (x, y) = cross_z(&mut a, w);
                be[0] = a.g.add(be[0], x);
                be[1] = a.g.add(be[1], y);
                be[2] = a.g.add(be[2], thdd);
            }
            if jacobians {
                let mut cols: Vec<[Id; 6]> = match node.parent {
                    Some(p) => out.jac[p]
                        .clone()
                        .into_iter()
                        .map(|c| {
                            let (w1, v1) =
                                a.twist_in(&node.x, [c[0], c[1], c[2]], [c[3], c[4], c[5]]);
                            let (w, v) = joint_in(&mut a, joint, w1, v1);
                            [w[0], w[1], w[2], v[0], v[1], v[2]]
                        })
                        .collect(),
                    None => vec![[zero; 6]; n],
                };
                for d in &node.drive {
                    let r = if rev { 2 } else { 5 };
                    let k = a.g.konst(d.gain);
                    cols[d.joint][r] = a.g.add(cols[d.joint][r], k);
                }
                out.jac.push(cols);
            }
            out.joint.push(joint);
            out.v.push((w, v));
            out.a.push((al, be));
        }
        out
    }

    /// Rigid-body joint forces by the backward sweep (RNEA) over the forward results.
    pub fn backward(&self, g: &mut Graph, fw: &Forward, n: usize) -> Vec<Id> {
        let zero = g.konst(0.0);
        let mut a = Alg { g };
        let mut wrench: Vec<[Id; 6]> = self
            .node_params
            .iter()
            .enumerate()
            .map(|(k, p)| match p {
                Some(p) => {
                    let p = p.map(|x| a.g.konst(x));
                    let ((w, v), (al, be)) = (fw.v[k], fw.a[k]);
                    a.wrench(&p, w, v, al, be)
                }
                None => [zero; 6],
            })
            .collect();
        let mut tau = vec![zero; n];
        for k in (0..self.nodes.len()).rev() {
            let node = &self.nodes[k];
            let f = wrench[k];
            let t = if node.kind == JointKind::Revolute {
                f[2]
            } else {
                f[5]
            };
            for d in &node.drive {
                let c = a.g.scale(d.gain, t);
                tau[d.joint] = a.g.add(tau[d.joint], c);
            }
            if let Some(p) = node.parent {
                let (n1, f1) =
                    joint_out(&mut a, fw.joint[k], [f[0], f[1], f[2]], [f[3], f[4], f[5]]);
                let r = se3::rotation(&node.x);
                let fp = a.rot(&r, f1, false);
                let rn = a.rot(&r, n1, false);
                let pos = a.konst3(&se3::translation(&node.x));
                let pf = a.cross(pos, fp);
                let np = a.add(rn, pf);
                let back = [np[0], np[1], np[2], fp[0], fp[1], fp[2]];
                for i in 0..6 {
                    wrench[p][i] = a.g.add(wrench[p][i], back[i]);
                }
            }
        }
        tau
    }

    /// The 10 regressor columns of body `i` (`n` joint rows each): `J_b^T K(V_b, A_b)` in the
    /// body's own frame; zero for a body fixed to the base.
    pub fn body_columns(&self, g: &mut Graph, fw: &Forward, i: usize, n: usize) -> Vec<Vec<Id>> {
        let zero = g.konst(0.0);
        let b = &self.bodies[i];
        let Some(k) = b.node else {
            return vec![vec![zero; n]; 10];
        };
        let mut a = Alg { g };
        let ((mut w, mut v), (mut al, mut be)) = (fw.v[k], fw.a[k]);
        let mut jac = fw.jac[k].clone();
        if let Some(m) = &b.m {
            (w, v) = a.twist_in(m, w, v);
            (al, be) = a.twist_in(m, al, be);
            for c in &mut jac {
                let (w, v) = a.twist_in(m, [c[0], c[1], c[2]], [c[3], c[4], c[5]]);
                *c = [w[0], w[1], w[2], v[0], v[1], v[2]];
            }
        }
        let one = a.g.konst(1.0);
        (0..10)
            .map(|p| {
                let mut unit = [zero; 10];
                unit[p] = one;
                let f = a.wrench(&unit, w, v, al, be);
                jac.iter()
                    .map(|c| {
                        let terms: Vec<(Id, Id)> = (0..6).map(|r| (c[r], f[r])).collect();
                        a.g.dot(&terms)
                    })
                    .collect()
            })
            .collect()
    }
}
