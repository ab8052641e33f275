//! The emitter: validated model → symbolic kinematics → formatted Rust source.

pub mod compose;
pub mod dynamics;
pub mod dynamics_alg;
pub mod dynamics_base;
pub mod dynamics_sym;
pub mod expr;
pub mod kinematics;
pub mod poly;
pub mod rust;

use std::collections::BTreeMap;

use proc_macro2::{Ident, Span, TokenStream};
use quote::quote;

use kinematics::Kin;
use poekin_model::ir::fold;
use poekin_model::model::{JointKind, Model};
use rust::{Counts, f64_tokens, looks_like_std_constant, lower};

/// The generator's version, written into every generated header.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// What can stop code generation for a valid model.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum EmitError {
    /// Two names map to the same Rust identifier.
    #[error("{what} names {a:?} and {b:?} both become the Rust identifier `{ident}`")]
    NameClash {
        /// joint or frame.
        what: &'static str,
        /// First name.
        a: String,
        /// Second name.
        b: String,
        /// The identifier.
        ident: String,
    },
    /// Two generated items would have the same name.
    #[error("frames {a:?} and {b:?} both generate the function `{ident}`; rename one")]
    FunctionClash {
        /// First frame.
        a: String,
        /// Second frame.
        b: String,
        /// The function name.
        ident: String,
    },
    /// A constant of the generated code is not finite (the spec's numbers overflow).
    #[error("a constant of `{function}` is not finite (the spec's numbers overflow f64)")]
    NotFinite {
        /// The generated function.
        function: String,
    },
}

fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

/// Whether an item's tokens hold a lower-case identifier that rustc's `non_snake_case` lint
/// rejects: spec names are kept (lower-cased), so `A__B` gives `q_a__b`, which needs the
/// item-scoped `#[allow(non_snake_case)]` this decides.
fn has_non_snake_ident(ts: &TokenStream) -> bool {
    ts.clone().into_iter().any(|tt| match tt {
        proc_macro2::TokenTree::Ident(i) => {
            let s = i.to_string();
            !s.chars().any(|c| c.is_ascii_uppercase()) && s.trim_matches('_').contains("__")
        }
        proc_macro2::TokenTree::Group(g) => has_non_snake_ident(&g.stream()),
        _ => false,
    })
}

/// Item attributes that scope a lint exception to the one item that needs it.
fn lint_allows(approx_constant: bool, non_snake: bool) -> TokenStream {
    let mut t = TokenStream::new();
    if approx_constant {
        // The spec's rounded number (e.g. 1.5708) is kept exactly as written.
        t.extend(quote!(#[allow(clippy::approx_constant)]));
    }
    if non_snake {
        t.extend(quote!(#[allow(non_snake_case)]));
    }
    t
}

fn check_names<'a>(
    what: &'static str,
    names: impl Iterator<Item = &'a str>,
) -> Result<(), EmitError> {
    let mut seen: BTreeMap<String, &str> = BTreeMap::new();
    for n in names {
        let id = n.to_lowercase();
        if let Some(first) = seen.insert(id.clone(), n) {
            return Err(EmitError::NameClash {
                what,
                a: first.to_string(),
                b: n.to_string(),
                ident: id,
            });
        }
    }
    Ok(())
}

/// One generated function's name and what it executes.
#[derive(Debug, Clone)]
pub struct FnCounts {
    /// Function name.
    pub name: String,
    /// Its operation counts.
    pub counts: Counts,
}

/// Generated items (unformatted) and per-function counts.
pub struct Generated {
    /// The items.
    pub tokens: TokenStream,
    /// Counts, in emission order.
    pub counts: Vec<FnCounts>,
}

/// Emits the module body for `model`; `sha256` is the spec file's digest. `fast_sin_cos`: see
/// [`rust::lower`]; it also adds the bound `T: poekin_math::SinCos`.
pub fn generate(model: &Model, sha256: &str, fast_sin_cos: bool) -> Result<Generated, EmitError> {
    check_names("joint", model.joints.iter().map(|j| j.name.as_str()))?;
    check_names("frame", model.frames.iter().map(|f| f.name.as_str()))?;
    // The dispatchers are generated too: a frame called `jacobian` would define a second
    // `fk_jacobian`.
    let mut fns: BTreeMap<String, &str> = poekin_model::validate::FRAME_FUNCTIONS
        .iter()
        .map(|d| (d.to_string(), "(the dispatcher)"))
        .collect();
    for f in &model.frames {
        for kind in ["fk", "jacobian_space", "jacobian_body", "fk_jacobian"] {
            let ident = format!("{kind}_{}", f.name.to_lowercase());
            if let Some(a) = fns.insert(ident.clone(), &f.name) {
                return Err(EmitError::FunctionClash {
                    a: a.to_string(),
                    b: f.name.clone(),
                    ident,
                });
            }
        }
    }
    let mut overflow: Option<EmitError> = None;
    let n = model.dof();
    let joint_names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
    let robot = &model.robot;
    let names = model.joints.iter().map(|j| j.name.as_str());
    let lower_limits = model.joints.iter().map(|j| f64_tokens(j.lower));
    let upper_limits = model.joints.iter().map(|j| f64_tokens(j.upper));
    let lower_allow = lint_allows(
        model
            .joints
            .iter()
            .any(|j| looks_like_std_constant(j.lower)),
        false,
    );
    let upper_allow = lint_allows(
        model
            .joints
            .iter()
            .any(|j| looks_like_std_constant(j.upper)),
        false,
    );
    let frames = model.frames.iter().map(|f| f.name.as_str());
    let nf = proc_macro2::Literal::usize_unsuffixed(model.frames.len());
    let default = proc_macro2::Literal::usize_unsuffixed(model.default_frame);
    let n_lit = proc_macro2::Literal::usize_unsuffixed(n);
    let units = model
        .joints
        .iter()
        .map(|j| {
            format!(
                "`{}` ({})",
                j.name,
                if j.kind == JointKind::Revolute {
                    "rad"
                } else {
                    "m"
                }
            )
        })
        .collect::<Vec<_>>()
        .join(", ");
    let q_doc = format!(" Joint values `q` are, in order: {units}.");
    let mut items = quote! {
        /// Robot name from the spec.
        pub const ROBOT: &str = #robot;
        /// SHA-256 of the spec file this code was generated from.
        pub const SPEC_SHA256: &str = #sha256;
        /// Number of joints.
        pub const N: usize = #n_lit;
        /// Joint names, in the order of `q`.
        pub const JOINT_NAMES: [&str; N] = [#(#names),*];
        /// Lower joint limits (rad for revolute, m for prismatic joints), in the order of `q`.
        #lower_allow
        pub const LOWER: [f64; N] = [#(#lower_limits),*];
        /// Upper joint limits (rad for revolute, m for prismatic joints), in the order of `q`.
        #upper_allow
        pub const UPPER: [f64; N] = [#(#upper_limits),*];
        /// Output frames; the index of a name is its `frame` in [`fk_jacobian`].
        pub const FRAMES: [&str; #nf] = [#(#frames),*];
        /// Index of the spec's default frame in [`FRAMES`].
        pub const DEFAULT_FRAME: usize = #default;
        /// A 6 x N Jacobian: rows are the twist `[omega; v]`, columns the joints in the order of `q`.
        pub type Jacobian<T> = ::nalgebra::SMatrix<T, 6, N>;
    };
    let mut dispatch_fk = Vec::new();
    let mut dispatch_fkj = Vec::new();
    let mut dispatch_body = Vec::new();
    let mut dispatch_space = Vec::new();
    let generic = if fast_sin_cos {
        quote!(<T: ::nalgebra::SimdRealField + Copy + ::poekin_math::SinCos>)
    } else {
        quote!(<T: ::nalgebra::SimdRealField + Copy>)
    };
    let jac_ty = quote!(Jacobian<T>);
    let plan = compose::plan(model);
    let mut frame_items: Vec<TokenStream> = vec![TokenStream::new(); model.frames.len()];
    let mut frame_counts: Vec<Vec<FnCounts>> = vec![Vec::new(); model.frames.len()];
    // Ancestors before the frames composed from them, which need their operation counts.
    let mut order: Vec<usize> = (0..model.frames.len()).collect();
    let depth = |mut f: usize| {
        let mut d = 0;
        while let Some(b) = &plan[f] {
            f = b.ancestor;
            d += 1;
        }
        d
    };
    let depths: Vec<usize> = order.iter().map(|&f| depth(f)).collect();
    order.sort_by_key(|&f| depths[f]);
    for fi in order {
        let frame = &model.frames[fi];
        let fname = frame.name.to_lowercase();
        if let Some(base) = &plan[fi] {
            let anc = &frame_counts[base.ancestor];
            let (tokens, fn_counts) = compose::emit_frame(model, fi, base, anc, fast_sin_cos)
                .map_err(|function| EmitError::NotFinite { function })?;
            frame_items[fi] = tokens;
            frame_counts[fi] = fn_counts;
            continue;
        }
        let chain = kinematics::Chain::new(fold::chain(model, fi), &frame.home);
        let mut counts: Vec<FnCounts> = Vec::new();
        let folded = chain.links.iter().filter(|l| l.screws.len() > 1).count();
        let fold_doc = if folded > 0 {
            format!(
                " {folded} planar joint group(s) on this path are folded into single screws (exact)."
            )
        } else {
            String::new()
        };
        let mut emit =
            |kind: &str,
             doc: String,
             ret: TokenStream,
             build: &dyn Fn(&mut Kin) -> Vec<kinematics::SymPoseOrJ>| {
                let mut kin = Kin::new(model);
                let outs = build(&mut kin);
                let flat: Vec<usize> = outs.iter().flat_map(|o| o.ids()).collect();
                let body = lower(&kin.g, &flat, &joint_names, &kin.angle_names, fast_sin_cos);
                let pattern = (0..n).map(|j| {
                    if body.joints.contains(&j) {
                        let id = ident(&format!("q_{}", joint_names[j].to_lowercase()));
                        quote!(#id)
                    } else {
                        quote!(_)
                    }
                });
                let mut it = body.outputs.into_iter();
                let values: Vec<TokenStream> = outs.iter().map(|o| o.assemble(&mut it)).collect();
                let result = if values.len() == 1 {
                    values[0].clone()
                } else {
                    quote!((#(#values),*))
                };
                let name = format!("{kind}_{fname}");
                if body.non_finite {
                    overflow.get_or_insert(EmitError::NotFinite {
                        function: name.clone(),
                    });
                }
                let fn_ident = ident(&name);
                let stmts = body.stmts;
                let doc = format!("{doc}{q_doc}{fold_doc}");
                counts.push(FnCounts {
                    name,
                    counts: body.counts,
                });
                let func = quote! {
                    pub fn #fn_ident #generic (q: &[T; N]) -> #ret {
                        let [#(#pattern),*] = *q;
                        #stmts
                        #result
                    }
                };
                let allows = lint_allows(body.approx_constant, has_non_snake_ident(&func));
                // Forced, not `#[inline]`: a caller compiled with more instructions (the AVX2
                // loop of `poekin::batch`, a `#[target_feature]` or `multiversion` function)
                // gets its own build of the body only when it is inlined, and the compiler's
                // heuristic declines these bodies at lane types (four inlined sin/cos). A
                // straight-line function calls no other frame's, so forcing it costs one copy
                // per call site: the by-index dispatchers below carry no inline attribute and
                // hold the one copy the registry calls, and neither do the composed frames of
                // deep chains (compose.rs), so the code stays linear in the spec.
                quote! {
                    #[doc = #doc]
                    #[inline(always)]
                    #allows
                    #func
                }
            };
        let fr = &frame.name;
        let f_fk = emit(
            "fk",
            format!(
                " Pose of frame `{fr}` in the base frame: 4x4 homogeneous transform, translation in m."
            ),
            quote!(::nalgebra::Matrix4<T>),
            &|k: &mut Kin| vec![kinematics::SymPoseOrJ::Pose(k.fk(&chain).0)],
        );
        let f_js = emit(
            "jacobian_space",
            format!(
                " Space Jacobian (6 x N) of frame `{fr}`: maps qdot to the twist `[omega; v]` in the base frame, `[V_s] = Tdot T^-1`."
            ),
            jac_ty.clone(),
            &|k: &mut Kin| {
                let (_, pre) = k.fk(&chain);
                vec![kinematics::SymPoseOrJ::Jacobian(
                    k.jacobian_space(&chain, &pre),
                )]
            },
        );
        let f_jb = emit(
            "jacobian_body",
            format!(
                " Body Jacobian (6 x N) of frame `{fr}`: maps qdot to the twist `[omega; v]` in frame `{fr}` itself, `[V_b] = T^-1 Tdot`."
            ),
            jac_ty.clone(),
            &|k: &mut Kin| vec![kinematics::SymPoseOrJ::Jacobian(k.jacobian_body(&chain))],
        );
        let f_fkj = emit(
            "fk_jacobian",
            format!(
                " Pose of frame `{fr}` in the base frame (m) and its space Jacobian (6 x N, `[omega; v]` in the base frame), sharing one evaluation of the trigonometry."
            ),
            quote!((::nalgebra::Matrix4<T>, #jac_ty)),
            &|k: &mut Kin| {
                let (pose, pre) = k.fk(&chain);
                let js = k.jacobian_space(&chain, &pre);
                vec![
                    kinematics::SymPoseOrJ::Pose(pose),
                    kinematics::SymPoseOrJ::Jacobian(js),
                ]
            },
        );
        if let Some(e) = overflow.take() {
            return Err(e);
        }
        frame_items[fi] = quote!(#f_fk #f_js #f_jb #f_fkj);
        frame_counts[fi] = counts;
    }
    let mut counts = Vec::new();
    for (fi, frame) in model.frames.iter().enumerate() {
        items.extend(std::mem::take(&mut frame_items[fi]));
        counts.append(&mut frame_counts[fi]);
        let fname = frame.name.to_lowercase();
        let i_fk = ident(&format!("fk_{fname}"));
        let i_fkj = ident(&format!("fk_jacobian_{fname}"));
        let i_jb = ident(&format!("jacobian_body_{fname}"));
        let i_js = ident(&format!("jacobian_space_{fname}"));
        let fi = proc_macro2::Literal::usize_unsuffixed(fi);
        dispatch_fk.push(quote!(#fi => Some(#i_fk(q)),));
        dispatch_fkj.push(quote!(#fi => Some(#i_fkj(q)),));
        dispatch_body.push(quote!(#fi => Some(#i_jb(q)),));
        dispatch_space.push(quote!(#fi => Some(#i_js(q)),));
    }
    if plan.iter().any(Option::is_some) {
        items.extend(compose::helpers());
    }
    items.extend(quote! {
        /// Pose (base frame, m) of frame number `frame` of [`FRAMES`]; `None` if there is no such frame.
        // Inlined where `frame` is a constant (a batch loop per frame), the match folds away.
        #[inline(always)]
        pub fn fk #generic (frame: usize, q: &[T; N]) -> Option<::nalgebra::Matrix4<T>> {
            match frame { #(#dispatch_fk)* _ => None }
        }
        /// Pose (base frame, m) and space Jacobian of frame number `frame` of [`FRAMES`]; `None` if there is no such frame.
        #[inline(always)]
        pub fn fk_jacobian #generic (frame: usize, q: &[T; N]) -> Option<(::nalgebra::Matrix4<T>, #jac_ty)> {
            match frame { #(#dispatch_fkj)* _ => None }
        }
        /// Space Jacobian of frame number `frame` of [`FRAMES`]; `None` if there is no such frame.
        pub fn jacobian_space #generic (frame: usize, q: &[T; N]) -> Option<#jac_ty> {
            match frame { #(#dispatch_space)* _ => None }
        }
        /// Body Jacobian of frame number `frame` of [`FRAMES`]; `None` if there is no such frame.
        pub fn jacobian_body #generic (frame: usize, q: &[T; N]) -> Option<#jac_ty> {
            match frame { #(#dispatch_body)* _ => None }
        }
    });
    if model.dynamics.is_some() {
        let (tokens, mut fn_counts) = dynamics::emit(model, fast_sin_cos)?;
        items.extend(tokens);
        counts.append(&mut fn_counts);
    }
    Ok(Generated {
        tokens: items,
        counts,
    })
}
