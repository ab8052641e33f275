//! The vector algebra of the symbolic dynamics on the expression [`Graph`]: cross products,
//! constant rotations and transforms of motion vectors, the Newton–Euler wrench, and the joint
//! steps (rotation about or translation along local z) of twists and wrenches.

use nalgebra::{Matrix3, Matrix4, Vector3};

use super::expr::{Graph, Id};
use poekin_model::geometry::se3;
use poekin_model::model::Gain;

/// A symbolic 3-vector.
pub type V3 = [Id; 3];

/// Small vector algebra on the graph.
pub struct Alg<'g> {
    /// The graph everything is built in.
    pub g: &'g mut Graph,
}

impl Alg<'_> {
    /// `a x b`.
    pub fn cross(&mut self, a: V3, b: V3) -> V3 {
        let mut c = [0; 3];
        for (i, ci) in c.iter_mut().enumerate() {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let x = self.g.mul(a[j], b[k]);
            let y = self.g.mul(a[k], b[j]);
            *ci = self.g.sub(x, y);
        }
        c
    }

    /// `a + b`.
    pub fn add(&mut self, a: V3, b: V3) -> V3 {
        [0, 1, 2].map(|i| self.g.add(a[i], b[i]))
    }

    /// `R v` (transpose: `R^T v`) for a constant matrix.
    pub fn rot(&mut self, r: &Matrix3<f64>, v: V3, transpose: bool) -> V3 {
        [0, 1, 2].map(|i| {
            let terms: Vec<(Id, Id)> = (0..3)
                .map(|j| {
                    let e = if transpose { r[(j, i)] } else { r[(i, j)] };
                    (self.g.konst(e), v[j])
                })
                .collect();
            self.g.dot(&terms)
        })
    }

    /// Constant vector.
    pub fn konst3(&mut self, v: &Vector3<f64>) -> V3 {
        [0, 1, 2].map(|i| self.g.konst(v[i]))
    }

    /// Twist (or acceleration) `[w; v]` given in frame `T`'s parent, expressed in frame `T`:
    /// `Ad(T^-1)`.
    pub fn twist_in(&mut self, t: &Matrix4<f64>, w: V3, v: V3) -> (V3, V3) {
        let r = se3::rotation(t);
        let p = self.konst3(&se3::translation(t));
        let wp = self.cross(w, p);
        let vs = self.add(v, wp);
        (self.rot(&r, w, true), self.rot(&r, vs, true))
    }

    /// Newton–Euler wrench `G A - ad_V^T (G V)` of the parameters `p` (10 standard ones,
    /// origin of the frame) for twist `[w; v]` and acceleration `[al; be]` in that frame.
    pub fn wrench(&mut self, p: &[Id; 10], w: V3, v: V3, al: V3, be: V3) -> [Id; 6] {
        let m = p[0];
        let h = [p[1], p[2], p[3]];
        let i = [[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]];
        let imul = |s: &mut Self, x: V3| {
            [0, 1, 2].map(|r| {
                s.g.dot(&[(i[r][0], x[0]), (i[r][1], x[1]), (i[r][2], x[2])])
            })
        };
        let scale = |s: &mut Self, x: V3| [0, 1, 2].map(|r| s.g.mul(m, x[r]));
        let sub = |s: &mut Self, a: V3, b: V3| [0, 1, 2].map(|r| s.g.sub(a[r], b[r]));
        let ia = imul(self, al);
        let hb = self.cross(h, be);
        let ga_top = self.add(ia, hb);
        let mb = scale(self, be);
        let ha = self.cross(h, al);
        let ga_bot = sub(self, mb, ha);
        let iw = imul(self, w);
        let hv = self.cross(h, v);
        let n = self.add(iw, hv);
        let mv = scale(self, v);
        let hw = self.cross(h, w);
        let f = sub(self, mv, hw);
        let wn = self.cross(w, n);
        let vf = self.cross(v, f);
        let wf = self.cross(w, f);
        let t1 = self.add(ga_top, wn);
        let top = self.add(t1, vf);
        let bot = self.add(ga_bot, wf);
        [top[0], top[1], top[2], bot[0], bot[1], bot[2]]
    }
}

/// The joint motion of a node.
#[derive(Clone, Copy)]
pub enum Joint {
    /// Rotation about z: `(sin theta, cos theta)`.
    Revolute(Id, Id),
    /// Translation `theta` along z.
    Prismatic(Id),
}

/// `sum gain x[joint]`.
pub fn coord(g: &mut Graph, drive: &[Gain], x: &[Id]) -> Id {
    let terms: Vec<(Id, Id)> = drive
        .iter()
        .map(|d| (g.konst(d.gain), x[d.joint]))
        .collect();
    g.dot(&terms)
}

/// The joint step of a motion vector, X frame to node frame.
pub fn joint_in(a: &mut Alg, j: Joint, w: V3, v: V3) -> (V3, V3) {
    match j {
        Joint::Revolute(s, c) => {
            let r = |a: &mut Alg, u: V3| {
                let x0 = a.g.dot(&[(c, u[0]), (s, u[1])]);
                let su = a.g.mul(s, u[0]);
                let cu = a.g.mul(c, u[1]);
                [x0, a.g.sub(cu, su), u[2]]
            };
            (r(a, w), r(a, v))
        }
        Joint::Prismatic(th) => {
            // v + w x (0, 0, theta).
            let x = a.g.mul(w[1], th);
            let y = a.g.mul(w[0], th);
            let v2 = [a.g.add(v[0], x), a.g.sub(v[1], y), v[2]];
            (w, v2)
        }
    }
}

/// The joint step of a wrench `[n; f]`, node frame to X frame.
pub fn joint_out(a: &mut Alg, j: Joint, n: V3, f: V3) -> (V3, V3) {
    match j {
        Joint::Revolute(s, c) => {
            let r = |a: &mut Alg, u: V3| {
                let cu = a.g.mul(c, u[0]);
                let su = a.g.mul(s, u[1]);
                let x0 = a.g.sub(cu, su);
                [x0, a.g.dot(&[(s, u[0]), (c, u[1])]), u[2]]
            };
            (r(a, n), r(a, f))
        }
        Joint::Prismatic(th) => {
            // n + (0, 0, theta) x f.
            let x = a.g.mul(th, f[1]);
            let y = a.g.mul(th, f[0]);
            ([a.g.sub(n[0], x), a.g.add(n[1], y), n[2]], f)
        }
    }
}
