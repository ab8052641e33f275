//! Frames deep in a chain, emitted from an ancestor's functions instead of straight-line.
//!
//! A straight-line function of a frame whose path has `d` screws is `O(d)` code, so a chain
//! whose every link is a frame (every DH row is one) would get `O(d^2)` code in all: 104 MB for
//! 300 frames. A frame whose path is longer than [`MAX_STRAIGHT`] screws is therefore written
//! as `T_f(q) = T_a(q) · L(q)`, where `a` is an ancestor whose path is a prefix of `f`'s and
//! `L(q) = prod exp([S'_i] theta_i) · M_a^-1 M_f` is the straight-line product of the (at most
//! [`MAX_LOCAL`] where the tree allows) remaining screws moved into `a`'s home frame, `S'_i = Ad(M_a^-1) S_i`
//! (since `M_a^-1 exp([S] t) = exp([Ad(M_a^-1) S] t) M_a^-1`). Its space Jacobian is
//! `J_f = J_a + Ad(T_a) J_L`, only the columns of the remaining screws' joints changing. Every
//! frame then costs `O(MAX_LOCAL)` code and the module grows linearly with the spec. Shorter
//! paths (every shipped spec) keep their straight-line functions.

use nalgebra::Matrix4;
use proc_macro2::{Literal, TokenStream};
use quote::quote;

use super::kinematics::{Chain, Kin, SymPoseOrJ, SymTwist};
use super::rust::{Counts, lower};
use super::{FnCounts, ident};
use poekin_model::geometry::se3;
use poekin_model::ir::fold::{self, Link};
use poekin_model::model::Model;

/// Longest path (in screws) emitted straight-line.
pub const MAX_STRAIGHT: usize = 12;
/// Screws between checkpoints: a composed frame with at least this many screws of its own is
/// a checkpoint, and a frame composes from its nearest checkpoint ancestor. Code per frame
/// grows with it (`MAX_LOCAL / 2` screws on average), calls deep (and the stack, one Jacobian
/// per level) shrink with it.
pub const MAX_LOCAL: usize = 4;

/// How a frame is composed from an ancestor.
#[derive(Debug, Clone)]
pub struct Base {
    /// The ancestor frame whose functions are called.
    pub ancestor: usize,
    /// The remaining links, folded, with screws in the ancestor's home frame.
    pub links: Vec<Link>,
    /// `M_a^-1 M_f`.
    pub home: Matrix4<f64>,
}

/// For every frame, `Some` when it is composed from an ancestor (see the module docs).
pub fn plan(model: &Model) -> Vec<Option<Base>> {
    let frames = &model.frames;
    // Whether a frame's parent's path is a prefix of its own: only then may it be composed
    // from the parent (a declared frame named after a DH row may have any path).
    let prefix_ok: Vec<bool> = frames
        .iter()
        .map(|f| {
            f.parent.is_some_and(|p| {
                let pp = &frames[p].path;
                pp.len() <= f.path.len() && f.path[..pp.len()] == pp[..]
            })
        })
        .collect();
    // Ancestors first (parents are acyclic): depth in the frame tree.
    let mut depth = vec![0usize; frames.len()];
    for (fi, d) in depth.iter_mut().enumerate() {
        let mut cur = fi;
        while let Some(p) = frames[cur].parent {
            *d += 1;
            cur = p;
        }
    }
    let mut order: Vec<usize> = (0..frames.len()).collect();
    order.sort_by_key(|&f| depth[f]);
    let mut checkpoint = vec![false; frames.len()];
    let mut plan: Vec<Option<Base>> = vec![None; frames.len()];
    for fi in order {
        let f = &frames[fi];
        if f.path.len() <= MAX_STRAIGHT {
            checkpoint[fi] = true;
            continue;
        }
        // The nearest checkpoint up the chain of frames whose paths are prefixes.
        let mut cur = fi;
        let mut base = None;
        while prefix_ok[cur] {
            let Some(p) = frames[cur].parent else { break };
            if checkpoint[p] && !frames[p].path.is_empty() {
                base = Some(p);
                break;
            }
            cur = p;
        }
        let Some(a) = base else {
            checkpoint[fi] = true;
            continue;
        };
        checkpoint[fi] = f.path.len() - frames[a].path.len() >= MAX_LOCAL;
        plan[fi] = Some(compose_from(model, fi, a));
    }
    plan
}

/// Frame `fi` composed from its ancestor `a`.
fn compose_from(model: &Model, fi: usize, a: usize) -> Base {
    let frames = &model.frames;
    let f = &frames[fi];
    {
        {
            let ma_inv = se3::inverse(&frames[a].home);
            let links = fold::links(model, &f.path[frames[a].path.len()..])
                .into_iter()
                .map(|l| {
                    // S' = Ad(M_a^-1) S: omega' = R^T omega... written as Ad of the inverse.
                    let r = se3::rotation(&ma_inv);
                    let p = se3::translation(&ma_inv);
                    let omega = r * l.omega;
                    let v = p.cross(&omega) + r * l.v;
                    Link { omega, v, ..l }
                })
                .collect();
            Base {
                ancestor: a,
                links,
                home: ma_inv * f.home,
            }
        }
    }
}

fn lit(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

/// `t[(i, j)]` of the 4x4 named `t`.
fn at(t: &TokenStream, i: usize, j: usize) -> TokenStream {
    let (i, j) = (lit(i), lit(j));
    quote!(#t[(#i, #j)])
}

/// Operation counts of the helpers, for the header.
pub mod cost {
    /// `compose`: muls, adds.
    pub const COMPOSE: (usize, usize) = (36, 27);
    /// `add_moved_column`: muls, adds.
    pub const MOVED_COLUMN: (usize, usize) = (24, 24);
    /// `to_body`, per Jacobian column: muls, adds.
    pub const TO_BODY_COLUMN: (usize, usize) = (24, 18);
}

/// The private helpers composed frames call: `compose` (product of two rigid transforms),
/// `add_moved_column` (adds `Ad(T) S` to a Jacobian column) and `to_body` (`Ad(T^-1) J`).
pub fn helpers() -> TokenStream {
    let (a, b) = (quote!(a), quote!(b));
    let mut entries = Vec::new();
    for i in 0..3 {
        for j in 0..4 {
            let terms = (0..3).map(|k| {
                let (x, y) = (at(&a, i, k), at(&b, k, j));
                quote!(#x * #y)
            });
            let e = if j == 3 {
                let p = at(&a, i, 3);
                quote!(#(#terms)+* + #p)
            } else {
                quote!(#(#terms)+*)
            };
            entries.push(e);
        }
    }
    let t = quote!(t);
    let r = |i: usize, j: usize| at(&t, i, j);
    let (r00, r01, r02, r10, r11, r12, r20, r21, r22) = (
        r(0, 0),
        r(0, 1),
        r(0, 2),
        r(1, 0),
        r(1, 1),
        r(1, 2),
        r(2, 0),
        r(2, 1),
        r(2, 2),
    );
    let (p0, p1, p2) = (r(0, 3), r(1, 3), r(2, 3));
    quote! {
        /// `a * b` of two rigid transforms (bottom rows `[0, 0, 0, 1]`).
        #[inline]
        fn compose<T: ::nalgebra::SimdRealField + Copy>(
            a: &::nalgebra::Matrix4<T>,
            b: &::nalgebra::Matrix4<T>,
        ) -> ::nalgebra::Matrix4<T> {
            ::nalgebra::Matrix4::new(
                #(#entries),*,
                ::nalgebra::zero::<T>(), ::nalgebra::zero::<T>(), ::nalgebra::zero::<T>(), ::nalgebra::one::<T>()
            )
        }
        /// Adds `Ad(t) s` (the twist `s = [omega; v]` moved by the pose `t`) to column `col`.
        #[inline]
        fn add_moved_column<T: ::nalgebra::SimdRealField + Copy>(
            jac: &mut Jacobian<T>,
            col: usize,
            t: &::nalgebra::Matrix4<T>,
            s: [T; 6],
        ) {
            let w0 = #r00 * s[0] + #r01 * s[1] + #r02 * s[2];
            let w1 = #r10 * s[0] + #r11 * s[1] + #r12 * s[2];
            let w2 = #r20 * s[0] + #r21 * s[1] + #r22 * s[2];
            let v0 = #r00 * s[3] + #r01 * s[4] + #r02 * s[5];
            let v1 = #r10 * s[3] + #r11 * s[4] + #r12 * s[5];
            let v2 = #r20 * s[3] + #r21 * s[4] + #r22 * s[5];
            jac[(0, col)] += w0;
            jac[(1, col)] += w1;
            jac[(2, col)] += w2;
            jac[(3, col)] += v0 + (#p1 * w2 - #p2 * w1);
            jac[(4, col)] += v1 + (#p2 * w0 - #p0 * w2);
            jac[(5, col)] += v2 + (#p0 * w1 - #p1 * w0);
        }
        /// `Ad(t^-1) j`: the body Jacobian of the frame at pose `t` from its space Jacobian.
        #[inline]
        fn to_body<T: ::nalgebra::SimdRealField + Copy>(
            t: &::nalgebra::Matrix4<T>,
            j: &Jacobian<T>,
        ) -> Jacobian<T> {
            let mut b = *j;
            for c in 0..N {
                let (w0, w1, w2) = (j[(0, c)], j[(1, c)], j[(2, c)]);
                let d0 = j[(3, c)] - (#p1 * w2 - #p2 * w1);
                let d1 = j[(4, c)] - (#p2 * w0 - #p0 * w2);
                let d2 = j[(5, c)] - (#p0 * w1 - #p1 * w0);
                b[(0, c)] = #r00 * w0 + #r10 * w1 + #r20 * w2;
                b[(1, c)] = #r01 * w0 + #r11 * w1 + #r21 * w2;
                b[(2, c)] = #r02 * w0 + #r12 * w1 + #r22 * w2;
                b[(3, c)] = #r00 * d0 + #r10 * d1 + #r20 * d2;
                b[(4, c)] = #r01 * d0 + #r11 * d1 + #r21 * d2;
                b[(5, c)] = #r02 * d0 + #r12 * d1 + #r22 * d2;
            }
            b
        }
    }
}

fn plus(a: Counts, b: Counts) -> Counts {
    Counts {
        adds: a.adds + b.adds,
        muls: a.muls + b.muls,
        negs: a.negs + b.negs,
        sincos: a.sincos + b.sincos,
    }
}

fn ops((muls, adds): (usize, usize), times: usize) -> Counts {
    Counts {
        adds: adds * times,
        muls: muls * times,
        ..Counts::default()
    }
}

/// The four functions of composed frame `fi` and their counts, which include the ancestor's
/// (`ancestor` holds its functions' counts). `Err(function)` when a constant is not finite.
pub fn emit_frame(
    model: &Model,
    fi: usize,
    base: &Base,
    ancestor: &[FnCounts],
    fast_sin_cos: bool,
) -> Result<(TokenStream, Vec<FnCounts>), String> {
    let frame = &model.frames[fi];
    let fname = frame.name.to_lowercase();
    let aname = model.frames[base.ancestor].name.to_lowercase();
    let joint_names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
    let n = model.dof();
    let counts_of = |kind: &str| {
        let name = format!("{kind}_{aname}");
        ancestor
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.counts)
            .unwrap_or_default()
    };
    let chain = Chain::new(base.links.clone(), &base.home);
    let mut kin = Kin::new(model);
    let (pose, pre) = kin.fk(&chain);
    let cols = kin.jacobian_space(&chain, &pre);
    let moved: Vec<(usize, SymTwist)> = cols
        .into_iter()
        .enumerate()
        .filter(|(_, c)| c.iter().any(|&e| kin.g.value(e) != Some(0.0)))
        .collect();
    let pose_out = SymPoseOrJ::Pose(pose);
    let pose_ids = pose_out.ids();
    // `let q_x = q[3];` per joint read: a `let [..] = *q` pattern is O(N) per function, which
    // over O(frames) functions is quadratic.
    let reads = |used: &std::collections::BTreeSet<usize>| -> Vec<TokenStream> {
        used.iter()
            .map(|&j| {
                let id = ident(&format!("q_{}", joint_names[j].to_lowercase()));
                let j = lit(j);
                quote!(let #id = q[#j];)
            })
            .collect()
    };
    let generic = if fast_sin_cos {
        quote!(<T: ::nalgebra::SimdRealField + Copy + ::poekin_math::SinCos>)
    } else {
        quote!(<T: ::nalgebra::SimdRealField + Copy>)
    };
    let fr = &frame.name;
    let an = &model.frames[base.ancestor].name;
    // Short docs: the joint list of every function would be O(N) per frame.
    let note = format!(
        " Joint values `q` as in [`JOINT_NAMES`] (rad, m). Composed from frame `{an}`'s \
         function (its path is a prefix of this frame's) and the {} remaining screw(s); the \
         operation counts include the call.",
        base.links.iter().map(|l| l.screws.len()).sum::<usize>()
    );

    // fk_<frame>
    let fk_body = lower(
        &kin.g,
        &pose_ids,
        &joint_names,
        &kin.angle_names,
        fast_sin_cos,
    );
    let fk_name = format!("fk_{fname}");
    if fk_body.non_finite {
        return Err(fk_name);
    }
    let fk_pat = reads(&fk_body.joints);
    let fk_allow = super::lint_allows(fk_body.approx_constant, false);
    let fk_stmts = fk_body.stmts;
    let local = pose_out.assemble(&mut fk_body.outputs.into_iter());
    let fk_ident = ident(&fk_name);
    let anc_fk = ident(&format!("fk_{aname}"));
    let doc = format!(
        " Pose of frame `{fr}` in the base frame: 4x4 homogeneous transform, translation in m.{note}"
    );
    let fk_counts = plus(plus(counts_of("fk"), fk_body.counts), ops(cost::COMPOSE, 1));

    // fk_jacobian_<frame>
    let mut flat = pose_ids.clone();
    for (_, c) in &moved {
        flat.extend_from_slice(c);
    }
    let fkj_body = lower(&kin.g, &flat, &joint_names, &kin.angle_names, fast_sin_cos);
    let fkj_name = format!("fk_jacobian_{fname}");
    if fkj_body.non_finite {
        return Err(fkj_name);
    }
    let fkj_pat = reads(&fkj_body.joints);
    let fkj_allow = super::lint_allows(fkj_body.approx_constant, false);
    let fkj_stmts = fkj_body.stmts;
    let mut outs = fkj_body.outputs.into_iter();
    let fkj_local = pose_out.assemble(&mut outs);
    let updates: Vec<TokenStream> = moved
        .iter()
        .map(|(j, _)| {
            let e: Vec<TokenStream> = outs.by_ref().take(6).collect();
            let j = lit(*j);
            quote!(add_moved_column(&mut jac, #j, &t_a, [#(#e),*]);)
        })
        .collect();
    let jac_binding = if moved.is_empty() {
        quote!(jac)
    } else {
        quote!(mut jac)
    };
    let fkj_ident = ident(&fkj_name);
    let anc_fkj = ident(&format!("fk_jacobian_{aname}"));
    let fkj_counts = plus(
        plus(
            plus(counts_of("fk_jacobian"), fkj_body.counts),
            ops(cost::COMPOSE, 1),
        ),
        ops(cost::MOVED_COLUMN, moved.len()),
    );
    let js_ident = ident(&format!("jacobian_space_{fname}"));
    let jb_ident = ident(&format!("jacobian_body_{fname}"));
    let fkj_doc = format!(
        " Pose of frame `{fr}` in the base frame (m) and its space Jacobian (6 x N, `[omega; v]` in the base frame), sharing one evaluation of the trigonometry.{note}"
    );
    let js_doc = format!(
        " Space Jacobian (6 x N) of frame `{fr}`: maps qdot to the twist `[omega; v]` in the base frame, `[V_s] = Tdot T^-1`.{note}"
    );
    let jb_doc = format!(
        " Body Jacobian (6 x N) of frame `{fr}`: maps qdot to the twist `[omega; v]` in frame `{fr}` itself, `[V_b] = T^-1 Tdot`.{note}"
    );
    let tokens = quote! {
        #[doc = #doc]
        #fk_allow
        pub fn #fk_ident #generic (q: &[T; N]) -> ::nalgebra::Matrix4<T> {
            #(#fk_pat)*
            #fk_stmts
            compose(&#anc_fk(q), &#local)
        }
        #[doc = #js_doc]
        pub fn #js_ident #generic (q: &[T; N]) -> Jacobian<T> {
            #fkj_ident(q).1
        }
        #[doc = #jb_doc]
        pub fn #jb_ident #generic (q: &[T; N]) -> Jacobian<T> {
            let (t, jac) = #fkj_ident(q);
            to_body(&t, &jac)
        }
        #[doc = #fkj_doc]
        #fkj_allow
        pub fn #fkj_ident #generic (q: &[T; N]) -> (::nalgebra::Matrix4<T>, Jacobian<T>) {
            #(#fkj_pat)*
            #fkj_stmts
            let (t_a, #jac_binding) = #anc_fkj(q);
            #(#updates)*
            (compose(&t_a, &#fkj_local), jac)
        }
    };
    let counts = vec![
        FnCounts {
            name: fk_name,
            counts: fk_counts,
        },
        FnCounts {
            name: format!("jacobian_space_{fname}"),
            counts: fkj_counts,
        },
        FnCounts {
            name: format!("jacobian_body_{fname}"),
            counts: plus(fkj_counts, ops(cost::TO_BODY_COLUMN, n)),
        },
        FnCounts {
            name: fkj_name,
            counts: fkj_counts,
        },
    ];
    Ok((tokens, counts))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The deep-chain fixture exercises what it is for: many composed frames, nested several
    /// levels (its generated code is checked against the runtime in tests/suite/generated_deep.rs).
    #[test]
    fn deep_chain_composes_many_frames_several_levels_deep() {
        let m = Model::from_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../tests/fixtures/codegen/deep_chain.toml"
        ))
        .unwrap();
        let plan = plan(&m);
        let composed = plan.iter().filter(|p| p.is_some()).count();
        let deepest = |mut f: usize| {
            let mut levels = 0;
            while let Some(b) = &plan[f] {
                f = b.ancestor;
                levels += 1;
            }
            levels
        };
        let levels = (0..plan.len()).map(deepest).max().unwrap_or(0);
        assert!(
            composed >= 15 && levels >= 3,
            "{composed} composed, {levels} levels"
        );
    }
}
