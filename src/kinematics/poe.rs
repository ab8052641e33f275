//! [`PoeKinematics`]: the runtime product-of-exponentials engine. One frame of any validated
//! model, evaluated over the frame's folded chain (a planar group that composes to one screw
//! is that screw, as in the generated code) in plain arrays; allocation-free per call.

use nalgebra::{Matrix4, Vector3};
use poekin_model::geometry::so3;
use poekin_model::ir::fold;
use poekin_model::model::{JointKind, Model};

use super::{Kinematics, nan_pose};
use crate::error::EvalError;
use poekin_model::model::Frame;

#[derive(Debug, Clone)]
struct Term {
    revolute: bool,
    /// Axis direction (revolute) or zero.
    w: [f64; 3],
    /// Linear part of the screw `[w; v]`.
    v: [f64; 3],
    /// A point on the axis (revolute): `w × v`.
    a: [f64; 3],
    /// `Some((k, sign))` when the axis is exactly `sign * e_k` (a cheaper rotation).
    basis: Option<(usize, f64)>,
    offset: f64,
    drive: Vec<(usize, f64)>,
}

/// `Some((k, ±1))` when `w` is exactly `±e_k`.
fn basis_axis(w: &[f64; 3]) -> Option<(usize, f64)> {
    let k = (0..3).find(|&k| w[k] == 1.0 || w[k] == -1.0)?;
    ((0..3).all(|i| i == k || w[i] == 0.0)).then_some((k, w[k]))
}

/// One frame of a model as a [`Kinematics`]: FK and space Jacobian by the screws of the
/// frame's path, with the model's joint limits. A q or Jacobian buffer of the wrong length
/// evaluates to an all-NaN pose. [`crate::Robot`] holds one per frame
/// ([`crate::Robot::poe`]).
#[derive(Debug, Clone)]
pub struct PoeKinematics {
    terms: Vec<Term>,
    home_r: [f64; 9],
    home_p: [f64; 3],
    lower: Vec<f64>,
    upper: Vec<f64>,
    names: Vec<String>,
    frame: usize,
    frame_name: String,
}

impl PoeKinematics {
    /// The kinematics of `frame` of a validated model (an index of `model.frames`).
    pub fn from_model(model: &Model, frame: usize) -> Result<PoeKinematics, EvalError> {
        let f = model
            .frames
            .get(frame)
            .ok_or_else(|| EvalError::UnknownFrame {
                robot: model.robot.clone(),
                name: format!("#{frame}"),
                known: model.frame_names(),
            })?;
        Ok(Self::of_frame(model, frame, f))
    }

    /// The kinematics of `f`, the frame `frame` of `model`.
    pub(crate) fn of_frame(model: &Model, frame: usize, f: &Frame) -> PoeKinematics {
        // The same effective chain the code generator emits: a planar joint group whose
        // screws compose exactly to one screw (the parallelogram) is evaluated as that screw.
        let terms = fold::chain(model, frame)
            .iter()
            .map(|l| {
                let revolute = l.kind == JointKind::Revolute;
                let w: [f64; 3] = l.omega.into();
                Term {
                    revolute,
                    w,
                    v: l.v.into(),
                    a: if revolute {
                        l.omega.cross(&l.v).into()
                    } else {
                        [0.0; 3]
                    },
                    basis: if revolute { basis_axis(&w) } else { None },
                    offset: l.offset,
                    drive: l.drive.iter().map(|g| (g.joint, g.gain)).collect(),
                }
            })
            .collect();
        PoeKinematics {
            terms,
            home_r: [
                f.home[(0, 0)],
                f.home[(0, 1)],
                f.home[(0, 2)],
                f.home[(1, 0)],
                f.home[(1, 1)],
                f.home[(1, 2)],
                f.home[(2, 0)],
                f.home[(2, 1)],
                f.home[(2, 2)],
            ],
            home_p: [f.home[(0, 3)], f.home[(1, 3)], f.home[(2, 3)]],
            lower: model.joints.iter().map(|j| j.lower).collect(),
            upper: model.joints.iter().map(|j| j.upper).collect(),
            names: model.joints.iter().map(|j| j.name.clone()).collect(),
            frame,
            frame_name: f.name.clone(),
        }
    }

    /// The frame's index in the model.
    pub fn frame(&self) -> usize {
        self.frame
    }

    /// The frame's name.
    pub fn frame_name(&self) -> &str {
        &self.frame_name
    }

    /// Joint names in joint-vector order.
    pub fn joint_names(&self) -> &[String] {
        &self.names
    }

    #[inline]
    fn run<const JAC: bool>(&self, q: &[f64], mut j: Option<&mut [[f64; 6]]>) -> Matrix4<f64> {
        if let Some(j) = j.as_deref_mut() {
            for c in j.iter_mut() {
                *c = [0.0; 6];
            }
        }
        // Prefix transform (R row-major, p), kept in plain arrays.
        let mut r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let mut p = [0.0f64; 3];
        for t in &self.terms {
            let theta = if t.drive.len() == 1 {
                t.offset + t.drive[0].1 * q[t.drive[0].0]
            } else {
                t.drive.iter().fold(t.offset, |acc, &(k, g)| acc + g * q[k])
            };
            if let (true, Some(j)) = (JAC, j.as_deref_mut()) {
                // Ad(T_prefix) [w; v] = [R w; R v + p × R w].
                let w = match t.basis {
                    Some((k, sign)) => [sign * r[k], sign * r[3 + k], sign * r[6 + k]],
                    None => mul3(&r, &t.w),
                };
                let rv = mul3(&r, &t.v);
                let v = [
                    rv[0] + p[1] * w[2] - p[2] * w[1],
                    rv[1] + p[2] * w[0] - p[0] * w[2],
                    rv[2] + p[0] * w[1] - p[1] * w[0],
                ];
                for &(k, g) in &t.drive {
                    let c = &mut j[k];
                    c[0] += g * w[0];
                    c[1] += g * w[1];
                    c[2] += g * w[2];
                    c[3] += g * v[0];
                    c[4] += g * v[1];
                    c[5] += g * v[2];
                }
            }
            if let Some((k, sign)) = t.basis {
                // Rotation about ±e_k, cheaper than the general one below: only the two other
                // columns of R change.
                let (s, c) = theta.sin_cos();
                let s = s * sign;
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                if t.a != [0.0; 3] {
                    let a = &t.a;
                    let mut d = [0.0; 3];
                    d[i] = a[i] - (c * a[i] - s * a[j]);
                    d[j] = a[j] - (s * a[i] + c * a[j]);
                    let d = mul3(&r, &d);
                    p = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
                }
                for row in 0..3 {
                    let (ri, rj) = (r[3 * row + i], r[3 * row + j]);
                    r[3 * row + i] = c * ri + s * rj;
                    r[3 * row + j] = c * rj - s * ri;
                }
            } else if t.revolute {
                let (s, c) = theta.sin_cos();
                let m = so3::rot_sc(&Vector3::from(t.w), s, c);
                // Row-major, as the products here take it.
                let re: [f64; 9] = std::array::from_fn(|i| m[(i / 3, i % 3)]);
                if t.a != [0.0; 3] {
                    // Translation of a rotation about an axis through a: a - Re a.
                    let ra = mul3(&re, &t.a);
                    let d = mul3(&r, &[t.a[0] - ra[0], t.a[1] - ra[1], t.a[2] - ra[2]]);
                    p = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
                }
                r = mat3(&r, &re);
            } else {
                let d = mul3(&r, &[t.v[0] * theta, t.v[1] * theta, t.v[2] * theta]);
                p = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
            }
        }
        let hr = &self.home_r;
        let rr = mat3(&r, hr);
        let hp = mul3(&r, &self.home_p);
        Matrix4::new(
            rr[0],
            rr[1],
            rr[2],
            hp[0] + p[0],
            rr[3],
            rr[4],
            rr[5],
            hp[1] + p[1],
            rr[6],
            rr[7],
            rr[8],
            hp[2] + p[2],
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }
}

#[inline(always)]
fn mul3(m: &[f64; 9], v: &[f64; 3]) -> [f64; 3] {
    [
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
    ]
}

#[inline(always)]
fn mat3(a: &[f64; 9], b: &[f64; 9]) -> [f64; 9] {
    let mut o = [0.0; 9];
    for i in 0..3 {
        for k in 0..3 {
            o[3 * i + k] = a[3 * i] * b[k] + a[3 * i + 1] * b[3 + k] + a[3 * i + 2] * b[6 + k];
        }
    }
    o
}

impl Kinematics for PoeKinematics {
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
        self.run::<false>(q, None)
    }

    fn fk_jacobian(&self, q: &[f64], j_space: &mut [[f64; 6]]) -> Matrix4<f64> {
        if q.len() != self.dof() || j_space.len() != self.dof() {
            return nan_pose();
        }
        self.run::<true>(q, Some(j_space))
    }
}
