//! Symbolic PoE kinematics of one frame on the expression [`Graph`]: FK, space and body
//! Jacobians, with every constant of the screws and the home pose folded in.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Matrix4, Vector3};

use super::expr::{Graph, Id};
use poekin_model::geometry::se3;
use poekin_model::ir::fold::Link;
use poekin_model::model::{JointKind, Model};

/// A symbolic rigid transform: rotation entries and translation (bottom row implicit).
#[derive(Debug, Clone, Copy)]
pub struct SymPose {
    /// Rotation, row-major.
    pub r: [[Id; 3]; 3],
    /// Translation (m).
    pub p: [Id; 3],
}

/// A symbolic twist column `[omega; v]`.
pub type SymTwist = [Id; 6];

/// Distance below which an axis counts as passing through a point (m).
const THROUGH_TOL: f64 = 1e-12;

/// A frame's effective chain written about a centre `c`:
/// `T(q) = Trans(c) · prod exp([S'_i] theta_i) · Trans(-c) M` with `S'_i = Ad(Trans(-c)) S_i`.
///
/// Choosing for `c` the point the most revolute axes pass through (the PSM's remote centre of
/// motion when the base frame is elsewhere) zeroes their linear parts, so their exponentials
/// are pure rotations and the translation work shrinks to three additions at the end.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Links with screws about the centre.
    pub links: Vec<Link>,
    /// `Trans(-c) M`.
    pub home: Matrix4<f64>,
    /// The centre c (m, base frame).
    pub center: Vector3<f64>,
}

impl Chain {
    /// Picks the centre among the points on the revolute axes nearest the origin (exact for
    /// axis-aligned screws), keeping the origin unless another point lies on more axes.
    pub fn new(links: Vec<Link>, home: &Matrix4<f64>) -> Chain {
        let revolute: Vec<&Link> = links
            .iter()
            .filter(|l| l.kind == JointKind::Revolute)
            .collect();
        let through = |c: &Vector3<f64>| {
            revolute
                .iter()
                .filter(|l| {
                    let w = l.omega / l.omega.norm();
                    let foot = l.omega.cross(&l.v) / l.omega.norm_squared();
                    let d = c - foot;
                    (d - w * w.dot(&d)).norm() <= THROUGH_TOL
                })
                .count()
        };
        let mut center = Vector3::zeros();
        let mut best = through(&center);
        for l in &revolute {
            let foot = l.omega.cross(&l.v) / l.omega.norm_squared();
            let n = through(&foot);
            if n > best {
                best = n;
                center = foot;
            }
        }
        let links = links
            .into_iter()
            .map(|l| Link {
                v: l.v + l.omega.cross(&center),
                ..l
            })
            .collect();
        let mut home = *home;
        for i in 0..3 {
            home[(i, 3)] -= center[i];
        }
        Chain {
            links,
            home,
            center,
        }
    }
}

/// Builds the kinematics of one frame into a graph and remembers the names of its angles.
pub struct Kin<'m> {
    /// The expression graph.
    pub g: Graph,
    /// Display names of angle nodes (for `s_<name>`, `c_<name>` in emitted code).
    pub angle_names: BTreeMap<Id, String>,
    model: &'m Model,
}

impl<'m> Kin<'m> {
    /// An empty builder for `model`.
    pub fn new(model: &'m Model) -> Kin<'m> {
        Kin {
            g: Graph::canonical(),
            angle_names: BTreeMap::new(),
            model,
        }
    }

    /// `sum gain * q + offset` with the first gain made positive; returns the node and whether
    /// it was negated (so that `theta` and `-theta` share one sin/cos).
    fn value(&mut self, link: &Link) -> (Id, bool) {
        let flip = link.drive.first().is_some_and(|g| g.gain < 0.0);
        let sign = if flip { -1.0 } else { 1.0 };
        let mut acc = self.g.konst(sign * link.offset);
        for gain in &link.drive {
            let q = self.g.joint(gain.joint);
            let term = self.g.scale(sign * gain.gain, q);
            acc = self.g.add(acc, term);
        }
        (acc, flip)
    }

    fn angle_name(&self, link: &Link) -> String {
        match link.drive.as_slice() {
            [g] if g.gain.abs() == 1.0 && link.offset == 0.0 => {
                self.model.joints[g.joint].name.to_lowercase()
            }
            _ => self.model.screws[link.screws[0]].name.to_lowercase(),
        }
    }

    /// A constant pose.
    pub fn constant(&mut self, m: &Matrix4<f64>) -> SymPose {
        let r = [0, 1, 2].map(|i| [0, 1, 2].map(|j| self.g.konst(m[(i, j)])));
        let p = [0, 1, 2].map(|i| self.g.konst(m[(i, 3)]));
        SymPose { r, p }
    }

    /// `exp([S] theta)` of one link, in closed form with constant coefficients:
    /// `R = (I + W²) + s W - c W²`, `p = theta (v + W² v) + W v - c W v - s W² v`.
    pub fn exp(&mut self, link: &Link) -> SymPose {
        let (x, flip) = self.value(link);
        match link.kind {
            JointKind::Prismatic => {
                let theta = if flip { self.g.neg(x) } else { x };
                let one = Matrix3::identity();
                let r = [0, 1, 2].map(|i| [0, 1, 2].map(|j| self.g.konst(one[(i, j)])));
                let p = [0, 1, 2].map(|i| self.g.scale(link.v[i], theta));
                SymPose { r, p }
            }
            JointKind::Revolute => {
                let name = self.angle_name(link);
                self.angle_names.entry(x).or_insert(name);
                let (s0, c) = self.g.sin_cos(x);
                let s = if flip { self.g.neg(s0) } else { s0 };
                let theta = if flip { self.g.neg(x) } else { x };
                let w = se3::skew(&link.omega);
                let w2 = w * w;
                let base = Matrix3::identity() + w2;
                let mut r = [[0; 3]; 3];
                for (i, row) in r.iter_mut().enumerate() {
                    for (j, e) in row.iter_mut().enumerate() {
                        *e = self.lin(base[(i, j)], &[(w[(i, j)], s), (-w2[(i, j)], c)]);
                    }
                }
                let wv = w * link.v;
                let w2v = w2 * link.v;
                let tv: Vector3<f64> = link.v + w2v;
                let p = [0, 1, 2]
                    .map(|i| self.lin(wv[i], &[(tv[i], theta), (-wv[i], c), (-w2v[i], s)]));
                SymPose { r, p }
            }
        }
    }

    /// `k0 + sum k_i x_i` with constant `k`s.
    fn lin(&mut self, k0: f64, terms: &[(f64, Id)]) -> Id {
        let mut acc = self.g.konst(k0);
        for &(k, x) in terms {
            let t = self.g.scale(k, x);
            acc = self.g.add(acc, t);
        }
        acc
    }

    /// `a * b`.
    pub fn compose(&mut self, a: &SymPose, b: &SymPose) -> SymPose {
        let mut r = [[0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                *e = self.g.dot(&[
                    (a.r[i][0], b.r[0][j]),
                    (a.r[i][1], b.r[1][j]),
                    (a.r[i][2], b.r[2][j]),
                ]);
            }
        }
        let p = [0, 1, 2].map(|i| {
            let d = self.g.dot(&[
                (a.r[i][0], b.p[0]),
                (a.r[i][1], b.p[1]),
                (a.r[i][2], b.p[2]),
            ]);
            self.g.add(d, a.p[i])
        });
        SymPose { r, p }
    }

    /// FK of a chain: the pose, and the pose before each link about the chain's centre (for
    /// [`Kin::jacobian_space`]).
    pub fn fk(&mut self, chain: &Chain) -> (SymPose, Vec<SymPose>) {
        let mut prefixes = Vec::with_capacity(chain.links.len());
        let mut t: Option<SymPose> = None;
        for link in &chain.links {
            let e = self.exp(link);
            let id = self.constant(&Matrix4::identity());
            prefixes.push(t.unwrap_or(id));
            t = Some(match t {
                None => e,
                Some(t) => self.compose(&t, &e),
            });
        }
        let m = self.constant(&chain.home);
        let mut pose = match t {
            None => m,
            Some(t) => self.compose(&t, &m),
        };
        for i in 0..3 {
            let c = self.g.konst(chain.center[i]);
            pose.p[i] = self.g.add(pose.p[i], c);
        }
        (pose, prefixes)
    }

    fn mat_vec(&mut self, r: &[[Id; 3]; 3], x: [Id; 3]) -> [Id; 3] {
        [0, 1, 2].map(|i| {
            self.g
                .dot(&[(r[i][0], x[0]), (r[i][1], x[1]), (r[i][2], x[2])])
        })
    }

    fn mat_t_vec(&mut self, r: &[[Id; 3]; 3], x: [Id; 3]) -> [Id; 3] {
        [0, 1, 2].map(|i| {
            self.g
                .dot(&[(r[0][i], x[0]), (r[1][i], x[1]), (r[2][i], x[2])])
        })
    }

    fn cross(&mut self, a: [Id; 3], b: [Id; 3]) -> [Id; 3] {
        [(1, 2), (2, 0), (0, 1)].map(|(i, j)| {
            let x = self.g.mul(a[i], b[j]);
            let y = self.g.mul(a[j], b[i]);
            self.g.sub(x, y)
        })
    }

    /// Joint-space space Jacobian: link column `Ad(T_prefix) S`, joint column the gain-weighted
    /// sum of its links' columns.
    /// The columns are computed about the centre and moved to the base frame once, by
    /// `v += c × omega`.
    pub fn jacobian_space(&mut self, chain: &Chain, prefixes: &[SymPose]) -> Vec<SymTwist> {
        let zero = self.g.konst(0.0);
        let mut cols = vec![[zero; 6]; self.model.dof()];
        let center = chain.center.map(|x| self.g.konst(x));
        for (link, pre) in chain.links.iter().zip(prefixes) {
            let w = link.omega.map(|x| self.g.konst(x));
            let v = link.v.map(|x| self.g.konst(x));
            let ws = self.mat_vec(&pre.r, [w[0], w[1], w[2]]);
            let rv = self.mat_vec(&pre.r, [v[0], v[1], v[2]]);
            let p = [0, 1, 2].map(|i| self.g.add(pre.p[i], center[i]));
            let pw = self.cross(p, ws);
            let vs = [0, 1, 2].map(|i| self.g.add(rv[i], pw[i]));
            let col = [ws[0], ws[1], ws[2], vs[0], vs[1], vs[2]];
            for gain in &link.drive {
                for (k, &e) in col.iter().enumerate() {
                    let t = self.g.scale(gain.gain, e);
                    let c = &mut cols[gain.joint];
                    c[k] = self.g.add(c[k], t);
                }
            }
        }
        cols
    }

    /// Body Jacobian from the suffix products `Y_k = E_k … E_n · Trans(-c) M` (built right to
    /// left): link k's column is `Ad(Y_{k+1}^-1) S'_k` (its own exponential leaves its screw
    /// unchanged), i.e. `[R^T omega; R^T (v - p × omega)]` with `(R, p)` of `Y_{k+1}` and the
    /// constant, sparse screw `S'_k` about the centre.
    pub fn jacobian_body(&mut self, chain: &Chain) -> Vec<SymTwist> {
        let zero = self.g.konst(0.0);
        let mut cols = vec![[zero; 6]; self.model.dof()];
        let mut suffix = self.constant(&chain.home);
        for link in chain.links.iter().rev() {
            let w = link.omega.map(|x| self.g.konst(x));
            let v = link.v.map(|x| self.g.konst(x));
            let wb = self.mat_t_vec(&suffix.r, [w[0], w[1], w[2]]);
            let pw = self.cross(suffix.p, [w[0], w[1], w[2]]);
            let d = [0, 1, 2].map(|i| self.g.sub(v[i], pw[i]));
            let vb = self.mat_t_vec(&suffix.r, d);
            let col = [wb[0], wb[1], wb[2], vb[0], vb[1], vb[2]];
            for gain in &link.drive {
                for (k, &e) in col.iter().enumerate() {
                    let t = self.g.scale(gain.gain, e);
                    let c = &mut cols[gain.joint];
                    c[k] = self.g.add(c[k], t);
                }
            }
            let e = self.exp(link);
            suffix = self.compose(&e, &suffix);
        }
        cols
    }
}

/// A symbolic output of a generated function.
pub enum SymPoseOrJ {
    /// A pose, returned as `Matrix4`.
    Pose(SymPose),
    /// Jacobian columns, returned as `SMatrix<T, 6, N>`.
    Jacobian(Vec<SymTwist>),
}

impl SymPoseOrJ {
    /// The node ids, in the order [`SymPoseOrJ::assemble`] consumes them.
    pub fn ids(&self) -> Vec<Id> {
        match self {
            SymPoseOrJ::Pose(p) => {
                let mut v = Vec::with_capacity(12);
                for i in 0..3 {
                    v.extend_from_slice(&p.r[i]);
                    v.push(p.p[i]);
                }
                v
            }
            SymPoseOrJ::Jacobian(cols) => cols.iter().flatten().copied().collect(),
        }
    }

    /// The Rust expression of this output from the lowered node expressions.
    pub fn assemble(
        &self,
        it: &mut impl Iterator<Item = proc_macro2::TokenStream>,
    ) -> proc_macro2::TokenStream {
        use quote::quote;
        match self {
            SymPoseOrJ::Pose(_) => {
                let e: Vec<_> = it.take(12).collect();
                let (r0, r1, r2) = (&e[0..4], &e[4..8], &e[8..12]);
                quote!(::nalgebra::Matrix4::new(
                    #(#r0),*,
                    #(#r1),*,
                    #(#r2),*,
                    ::nalgebra::zero::<T>(), ::nalgebra::zero::<T>(), ::nalgebra::zero::<T>(), ::nalgebra::one::<T>()
                ))
            }
            SymPoseOrJ::Jacobian(cols) => {
                let cols: Vec<proc_macro2::TokenStream> = cols
                    .iter()
                    .map(|_| {
                        let e: Vec<_> = it.take(6).collect();
                        quote!([#(#e),*])
                    })
                    .collect();
                quote!(Jacobian::from_data(::nalgebra::ArrayStorage([#(#cols),*])))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use poekin_model::ir::fold;

    fn model(rel: &str) -> Model {
        Model::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../").to_string() + rel).unwrap()
    }

    /// The PSM's tool chain is written about the remote centre of motion, where yaw, the
    /// folded pitch and roll meet; the classic model's base is already there.
    #[test]
    fn chains_are_written_about_the_rcm() {
        let m = model("psm-spec/psm.toml");
        let tool = m.frames.iter().position(|f| f.name == "tool").unwrap();
        let about = Chain::new(fold::chain(&m, tool), &m.frames[tool].home);
        assert_eq!(about.center, Vector3::new(0.0, 0.516, 0.0));
        let classic = model("psm-spec/psm-classic.toml");
        let tip = classic
            .frames
            .iter()
            .position(|f| f.name == "tool_tip")
            .unwrap();
        let home = classic.frames[tip].home;
        assert_eq!(
            Chain::new(fold::chain(&classic, tip), &home).center,
            Vector3::zeros()
        );
    }
}
