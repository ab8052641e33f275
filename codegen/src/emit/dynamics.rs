//! Emits the dynamics of a spec with a `[dynamics]` section: unrolled `inverse_dynamics`,
//! `regressor`, `base_regressor` and `gravity`, with the constants that describe their
//! parameter layout.
//!
//! The symbolic model is [`super::dynamics_sym`]; the base-parameter columns are found at build
//! time by [`super::dynamics_base`], which reproduces the runtime's numerical search.
//!
//! Graph inputs (`Node::Joint` indices): `q` is `0..n`, `qd` is `n..2n`, `qdd` is `2n..3n`, and
//! `sign(xdot)` of the `a`-th friction term is `3n + a` (computed by `friction_sign` before the
//! straight-line body, since a sign is not a polynomial).

use std::collections::{BTreeMap, BTreeSet};

use proc_macro2::{Literal, TokenStream};
use quote::quote;

mod store;

use super::dynamics_base::{self, BASE_SAMPLES, BASE_SEED};
use super::dynamics_sym::{Inputs, Tree, coord};
use super::expr::{Graph, Id};
use super::rust::{f64_tokens, looks_like_std_constant, lower};
use super::{EmitError, FnCounts, ident, lint_allows};
use poekin_model::model::{Gain, Model};

/// Suffixes of a body's 10 standard parameters (the runtime's `BODY_PARAMETER_NAMES`).
const BODY_PARAMETERS: [&str; 10] = [
    "m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
];

/// Which term a non-body parameter column is.
#[derive(Clone, Copy)]
enum Term {
    /// Coulomb friction of friction term `k`: `C sign(xdot)`.
    Coulomb(usize),
    Viscous,
    Offset,
    Armature,
    Spring(f64),
}

/// The parameter layout of the runtime (`parameter_names`, `parameters`).
struct Layout {
    names: Vec<String>,
    values: Vec<f64>,
    /// Joint-term columns: parameter index, the axis drive, the term.
    terms: Vec<(usize, Vec<Gain>, Term)>,
    /// Drive of each friction term (its `sign(xdot)` input).
    friction: Vec<Vec<Gain>>,
}

fn layout(model: &Model) -> Layout {
    let d = model.dynamics.as_ref().expect("caller checks [dynamics]");
    let mut l = Layout {
        names: Vec::new(),
        values: Vec::new(),
        terms: Vec::new(),
        friction: Vec::new(),
    };
    for b in &d.bodies {
        let frame = &model.frames[b.frame].name;
        l.values.extend_from_slice(&b.parameters());
        l.names
            .extend(BODY_PARAMETERS.iter().map(|p| format!("{frame}.{p}")));
    }
    for a in &d.axes {
        let screw = &model.screws[a.screw].name;
        let push = |l: &mut Layout, suffix: &str, value: f64, term: Term| {
            l.terms.push((l.names.len(), a.drive.clone(), term));
            l.names.push(format!("{screw}.{suffix}"));
            l.values.push(value);
        };
        if let Some(f) = a.friction {
            let k = l.friction.len();
            push(&mut l, "fc", f.coulomb, Term::Coulomb(k));
            push(&mut l, "fv", f.viscous, Term::Viscous);
            push(&mut l, "fo", f.offset, Term::Offset);
            l.friction.push(a.drive.clone());
        }
        if let Some(ia) = a.armature {
            push(&mut l, "ia", ia, Term::Armature);
        }
        if let Some(s) = a.spring {
            push(&mut l, "k", s.stiffness, Term::Spring(s.rest));
        }
    }
    l
}

/// The symbolic inputs of one function; `velocities`: whether `qd`, `qdd` are inputs (else 0).
fn inputs(g: &mut Graph, n: usize, velocities: bool) -> Inputs {
    let zero = g.konst(0.0);
    let mut v = |off: usize, on: bool| -> Vec<Id> {
        (0..n)
            .map(|j| if on { g.joint(off + j) } else { zero })
            .collect()
    };
    Inputs {
        q: v(0, true),
        qd: v(n, velocities),
        qdd: v(2 * n, velocities),
    }
}

/// The value of joint term `term` per unit parameter: `sign(xdot)`, `xdot`, 1, `xddot` or
/// `x - rest`.
fn term_value(g: &mut Graph, inp: &Inputs, n: usize, drive: &[Gain], term: Term) -> Id {
    match term {
        Term::Coulomb(k) => g.joint(3 * n + k),
        Term::Viscous => coord(g, drive, &inp.qd),
        Term::Offset => g.konst(1.0),
        Term::Armature => coord(g, drive, &inp.qdd),
        Term::Spring(rest) => {
            let x = coord(g, drive, &inp.q);
            let r = g.konst(rest);
            g.sub(x, r)
        }
    }
}

/// Adds `C * value` (the term's force spread over its drive) to `tau`.
fn spread(g: &mut Graph, tau: &mut [Id], drive: &[Gain], value: Id) {
    for d in drive {
        let c = g.scale(d.gain, value);
        tau[d.joint] = g.add(tau[d.joint], c);
    }
}

/// `(graph, rows)`: the regressor, row-major `n x p`.
fn regressor_graph(
    tree: &Tree,
    l: &Layout,
    n: usize,
    angle_names: &mut BTreeMap<Id, String>,
) -> (Graph, Vec<Id>) {
    let mut g = Graph::canonical();
    let inp = inputs(&mut g, n, true);
    let fw = tree.forward(&mut g, &inp, true, true, angle_names);
    let p = l.names.len();
    let zero = g.konst(0.0);
    let mut y = vec![zero; n * p];
    for i in 0..tree.bodies.len() {
        for (c, col) in tree.body_columns(&mut g, &fw, i, n).into_iter().enumerate() {
            for (row, v) in col.into_iter().enumerate() {
                y[row * p + 10 * i + c] = v;
            }
        }
    }
    for (k, drive, term) in &l.terms {
        let v = term_value(&mut g, &inp, n, drive, *term);
        let mut col: Vec<Id> = (0..n).map(|r| y[r * p + k]).collect();
        spread(&mut g, &mut col, drive, v);
        for (r, c) in col.into_iter().enumerate() {
            y[r * p + k] = c;
        }
    }
    (g, y)
}

/// Emits the dynamics items of `model` (which has a `[dynamics]` section).
pub fn emit(model: &Model, fast_sin_cos: bool) -> Result<(TokenStream, Vec<FnCounts>), EmitError> {
    let n = model.dof();
    let tree = Tree::new(model);
    let l = layout(model);
    let p = l.names.len();
    // Names of the graph inputs; `lower` writes input j as `q_<name>`.
    let mut input_names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
    for suffix in ["dot", "ddot"] {
        for j in &model.joints {
            input_names.push(format!("{}_{suffix}", j.name));
        }
    }
    let d = model.dynamics.as_ref().expect("caller checks [dynamics]");
    for a in d.axes.iter().filter(|a| a.friction.is_some()) {
        input_names.push(format!("sign_{}", model.screws[a.screw].name));
    }
    super::check_names(
        "joint or dynamics input",
        input_names.iter().map(|s| s.as_str()),
    )?;
    let generic = if fast_sin_cos {
        quote!(<T: ::nalgebra::SimdRealField + Copy + ::poekin_math::SinCos>)
    } else {
        quote!(<T: ::nalgebra::SimdRealField + Copy>)
    };
    let var = |j: usize| ident(&format!("q_{}", input_names[j].to_lowercase()));
    let mut counts = Vec::new();
    let mut items = TokenStream::new();
    let mut needs_sign = false;
    // One function from a graph and its outputs, shaped by `assemble`.
    let mut function = |name: &str,
                        doc: String,
                        velocities: bool,
                        out: Option<TokenStream>,
                        ret: Option<TokenStream>,
                        g: &Graph,
                        angle_names: &BTreeMap<Id, String>,
                        outs: &[Id],
                        assemble: &dyn Fn(TokenStream, Vec<TokenStream>) -> TokenStream|
     -> Result<TokenStream, EmitError> {
        let body = lower(g, outs, &input_names, angle_names, fast_sin_cos);
        if body.non_finite {
            return Err(EmitError::NotFinite {
                function: name.to_string(),
            });
        }
        let mut used: BTreeSet<usize> = body.joints.clone();
        let mut signs = TokenStream::new();
        for (k, drive) in l.friction.iter().enumerate() {
            if !body.joints.contains(&(3 * n + k)) {
                continue;
            }
            needs_sign = true;
            let terms = drive.iter().map(|gn| {
                used.insert(n + gn.joint);
                let x = var(n + gn.joint);
                if gn.gain == 1.0 {
                    quote!(#x)
                } else {
                    let c = f64_tokens(gn.gain);
                    quote!(#x * ::nalgebra::convert::<f64, T>(#c))
                }
            });
            let s = var(3 * n + k);
            signs.extend(quote!(let #s = friction_sign(#(#terms)+*);));
        }
        let pattern = |off: usize| -> Vec<TokenStream> {
            (0..n)
                .map(|j| {
                    if used.contains(&(off + j)) {
                        let v = var(off + j);
                        quote!(#v)
                    } else {
                        quote!(_)
                    }
                })
                .collect()
        };
        let (pq, pqd, pqdd) = (pattern(0), pattern(n), pattern(2 * n));
        let out = out.map(|t| quote!(, y: &mut #t));
        let args = if velocities {
            quote!((q: &[T; N], qd: &[T; N], qdd: &[T; N] #out))
        } else {
            quote!((q: &[T; N] #out))
        };
        let ret = ret.map(|t| quote!(-> #t));
        let lets = if velocities {
            quote!(let [#(#pq),*] = *q; let [#(#pqd),*] = *qd; let [#(#pqdd),*] = *qdd;)
        } else {
            quote!(let [#(#pq),*] = *q;)
        };
        let result = assemble(body.stmts, body.outputs);
        let fn_ident = ident(name);
        let func = quote! {
            pub fn #fn_ident #generic #args #ret {
                #lets
                #signs
                #result
            }
        };
        let allows = lint_allows(body.approx_constant, super::has_non_snake_ident(&func));
        counts.push(FnCounts {
            name: name.to_string(),
            counts: body.counts,
        });
        // An `_into` body is inlined into its by-value and f64 forms (the f64 one compiles it
        // for AVX2), which `#[inline]` alone does not get for a function this long.
        let inline = if name.ends_with("_into") {
            quote!(#[inline(always)])
        } else {
            quote!(#[inline])
        };
        Ok(quote! { #[doc = #doc] #inline #allows #func })
    };
    let vector = |s: TokenStream, o: Vec<TokenStream>| quote!(#s [#(#o),*]);
    let mut state_doc = String::from(
        " Inputs `q`, `qd`, `qdd` in the order of [`JOINT_NAMES`] (rad or m, per s, per s^2).",
    );
    if !l.friction.is_empty() {
        state_doc.push_str(
            " Coulomb friction uses `sign(xdot)` with `sign(0) = 0` (one `friction_sign` per term, not in the operation counts).",
        );
    }

    // inverse_dynamics
    let mut angles = BTreeMap::new();
    let mut g = Graph::canonical();
    let inp = inputs(&mut g, n, true);
    let fw = tree.forward(&mut g, &inp, true, false, &mut angles);
    let mut tau = tree.backward(&mut g, &fw, n);
    for (k, drive, term) in &l.terms {
        let v = term_value(&mut g, &inp, n, drive, *term);
        let pv = g.konst(l.values[*k]);
        let f = g.mul(pv, v);
        spread(&mut g, &mut tau, drive, f);
    }
    let f_id = function(
        "inverse_dynamics",
        format!(
            " Inverse dynamics (N m or N per joint) with the spec's parameters [`PARAMETERS`]: `tau = M(q) qdd + c(q, qd) + g(q)` plus every friction, armature and spring term.{state_doc}"
        ),
        true,
        None,
        Some(quote!([T; N])),
        &g,
        &angles,
        &tau,
        &vector,
    )?;

    // regressor and base_regressor
    let mut angles = BTreeMap::new();
    let (g, y) = regressor_graph(&tree, &l, n, &mut angles);
    let lower_lim: Vec<f64> = model.joints.iter().map(|j| j.lower).collect();
    let upper_lim: Vec<f64> = model.joints.iter().map(|j| j.upper).collect();
    let base = dynamics_base::base(n, &lower_lim, &upper_lim, &l.names, |q, qd, qdd| {
        let mut x = Vec::with_capacity(3 * n + l.friction.len());
        x.extend_from_slice(q);
        x.extend_from_slice(qd);
        x.extend_from_slice(qdd);
        for drive in &l.friction {
            let xd: f64 = drive.iter().map(|d| d.gain * qd[d.joint]).sum();
            x.push(if xd > 0.0 {
                1.0
            } else if xd < 0.0 {
                -1.0
            } else {
                0.0
            });
        }
        dynamics_base::regressor_matrix(&g, &y, n, &x)
    });
    let nb = base.independent.len();
    // The non-zero entries of a row-major `n x width` matrix, their positions, and the body
    // that stores them into `y` (module `store`).
    let sparse = |m: &[Id], width: usize| {
        let (outs, at): (Vec<Id>, Vec<(usize, usize)>) = m
            .iter()
            .enumerate()
            .filter(|&(_, &id)| g.value(id) != Some(0.0))
            .map(|(k, &id)| (id, (k / width, k % width)))
            .unzip();
        let assemble = move |s: TokenStream, o: Vec<TokenStream>| store::store_into(s, o, &at);
        (outs, assemble)
    };
    // The by-value form over the `_into` one.
    let by_value = |name: &str, doc: String, width: TokenStream| {
        let (f, into) = (ident(name), ident(&format!("{name}_into")));
        quote! {
            #[doc = #doc]
            #[inline]
            pub fn #f #generic(q: &[T; N], qd: &[T; N], qdd: &[T; N]) -> [[T; #width]; N] {
                let mut y = [[::nalgebra::zero::<T>(); #width]; N];
                #into(q, qd, qdd, &mut y);
                y
            }
        }
    };
    // The f64 form that runs the `_into` body compiled for AVX2 + FMA where the CPU has them
    // (the unsafe call is sound: the CPU was just checked for both; a comment saying so would
    // not survive the token stream). SSE2's two-operand instructions need a register copy
    // before most operations; the three-operand AVX forms take about a quarter of the
    // instructions of the classic PSM's regressor off.
    let dispatch = |name: &str, width: TokenStream| {
        let (f, inner) = (ident(&format!("{name}_f64")), ident(name));
        let doc = format!(
            " [`{name}`] for `f64`, run as a build for AVX2 and FMA when the CPU has them (checked by `poekin_math::has_avx2_fma`, at compile time or once at run time), else as the portable build. Both execute the same IEEE operations (no `mul_add`, and Rust never contracts `a * b + c`), so the results are bit-identical; the AVX2 build needs fewer register moves. Same contract on `y` as [`{name}`]."
        );
        quote! {
            #[doc = #doc]
            #[inline]
            pub fn #f(q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], y: &mut [[f64; #width]; N]) {
                #[cfg(target_arch = "x86_64")]
                {
                    #[target_feature(enable = "avx2,fma")]
                    fn avx2_fma(q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], y: &mut [[f64; #width]; N]) {
                        #inner(q, qd, qdd, y)
                    }
                    if ::poekin_math::has_avx2_fma() {
                        unsafe { avx2_fma(q, qd, qdd, y) };
                        return;
                    }
                }
                #inner(q, qd, qdd, y)
            }
        }
    };
    let into_doc = " Writes only the entries that are not structurally zero (zero at every state) and leaves the others as they are: `y` must hold zeros there, as a matrix created zeroed (`[[T::zero(); _]; N]`) does; every call keeps them zero, so one matrix serves a whole loop. Skipping those stores is what makes it faster than the by-value form.";
    let (y_outs, y_assemble) = sparse(&y, p);
    let y_doc = format!(
        " Joint-torque regressor `Y(q, qd, qdd)`, `y[i][k] = d tau_i / d pi_k`: `inverse_dynamics = Y pi` for every parameter vector `pi` of the layout [`PARAMETER_NAMES`] (the runtime's `parameter_names`).{state_doc}"
    );
    let f_y_into = function(
        "regressor_into",
        format!(" [`regressor`] written into `y`.{into_doc}{state_doc}"),
        true,
        Some(quote!([[T; NUM_PARAMETERS]; N])),
        None,
        &g,
        &angles,
        &y_outs,
        &y_assemble,
    )?;
    let f_y_f64 = dispatch("regressor_into", quote!(NUM_PARAMETERS));
    let f_y = by_value(
        "regressor",
        format!("{y_doc} Returns a new matrix; [`regressor_into`] fills a caller's."),
        quote!(NUM_PARAMETERS),
    );
    let yb: Vec<Id> = (0..n)
        .flat_map(|r| base.independent.iter().map(move |&k| (r, k)))
        .map(|(r, k)| y[r * p + k])
        .collect();
    let (yb_outs, yb_assemble) = sparse(&yb, nb);
    let f_yb_into = function(
        "base_regressor_into",
        format!(" [`base_regressor`] written into `y`.{into_doc}{state_doc}"),
        true,
        Some(quote!([[T; NUM_BASE_PARAMETERS]; N])),
        None,
        &g,
        &angles,
        &yb_outs,
        &yb_assemble,
    )?;
    let f_yb_f64 = dispatch("base_regressor_into", quote!(NUM_BASE_PARAMETERS));
    let f_yb = by_value(
        "base_regressor",
        format!(
            " Base regressor `Y_b`: the columns [`BASE_PARAMETERS`] of [`regressor`], so that `Y pi = Y_b pi_b` with `pi_b` the combinations [`BASE_PARAMETER_NAMES`].{state_doc} Returns a new matrix; [`base_regressor_into`] fills a caller's."
        ),
        quote!(NUM_BASE_PARAMETERS),
    );

    // gravity
    let mut angles = BTreeMap::new();
    let mut g = Graph::canonical();
    let inp = inputs(&mut g, n, false);
    let fw = tree.forward(&mut g, &inp, true, false, &mut angles);
    let tau = tree.backward(&mut g, &fw, n);
    let f_g = function(
        "gravity",
        " Generalized gravity forces `g(q)` (N m or N per joint): the gradient of the bodies' potential energy (springs excluded). Input `q` in the order of [`JOINT_NAMES`].".to_string(),
        false,
        None,
        Some(quote!([T; N])),
        &g,
        &angles,
        &tau,
        &vector,
    )?;

    let p_lit = Literal::usize_unsuffixed(p);
    let nb_lit = Literal::usize_unsuffixed(nb);
    let names = &l.names;
    let values = l.values.iter().map(|&x| f64_tokens(x));
    let values_allow = lint_allows(l.values.iter().any(|&x| looks_like_std_constant(x)), false);
    let grav = d.gravity.iter().map(|&x| f64_tokens(x));
    let grav_allow = lint_allows(d.gravity.iter().any(|&x| looks_like_std_constant(x)), false);
    let ind = base
        .independent
        .iter()
        .map(|&k| Literal::usize_unsuffixed(k));
    let base_names = &base.names;
    let samples = Literal::usize_unsuffixed(BASE_SAMPLES);
    let seed = Literal::u64_unsuffixed(BASE_SEED);
    items.extend(quote! {
        /// Number of dynamic parameters (length of `pi`).
        pub const NUM_PARAMETERS: usize = #p_lit;
        /// Names of the entries of `pi`, the runtime's `parameter_names`: per body (spec order) `<frame>.m`, `.mx`, `.my`, `.mz`, `.Ixx`, `.Ixy`, `.Iyy`, `.Ixz`, `.Iyz`, `.Izz` (kg, kg m, kg m^2; first moment and inertia about the frame origin, in the frame's axes), then per axis entry `<screw>.fc`, `.fv`, `.fo` (friction), `.ia` (armature), `.k` (spring), when given.
        pub const PARAMETER_NAMES: [&str; NUM_PARAMETERS] = [#(#names),*];
        /// The spec's parameter values, in the order of [`PARAMETER_NAMES`] (what [`inverse_dynamics`] uses).
        #values_allow
        pub const PARAMETERS: [f64; NUM_PARAMETERS] = [#(#values),*];
        /// Gravitational acceleration in the base frame (m/s^2).
        #grav_allow
        pub const GRAVITY: [f64; 3] = [#(#grav),*];
        /// Number of base parameters.
        pub const NUM_BASE_PARAMETERS: usize = #nb_lit;
        /// Indices into [`PARAMETER_NAMES`] of the independent regressor columns (ascending): the runtime's `base_parameters(BASE_SAMPLES, BASE_SEED).independent`.
        pub const BASE_PARAMETERS: [usize; NUM_BASE_PARAMETERS] = [#(#ind),*];
        /// Each base parameter as the combination of full parameters it stands for (coefficients to 6 significant digits), the runtime's `BaseParameters::names`.
        pub const BASE_PARAMETER_NAMES: [&str; NUM_BASE_PARAMETERS] = [#(#base_names),*];
        /// Number of random states the base parameters were found from.
        pub const BASE_SAMPLES: usize = #samples;
        /// SplitMix64 seed of those states.
        pub const BASE_SEED: u64 = #seed;
    });
    items.extend(quote!(#f_id #f_y_into #f_y_f64 #f_y #f_yb_into #f_yb_f64 #f_yb #f_g));
    // The by-value and f64 forms execute what their `_into` forms do (the by-value ones and
    // the fill of the result).
    for name in ["base_regressor", "regressor"] {
        let into = format!("{name}_into");
        let at = counts
            .iter()
            .position(|c| c.name == into)
            .expect("emitted above");
        let c = counts[at].counts;
        for (k, f) in [format!("{into}_f64"), name.to_string()]
            .into_iter()
            .enumerate()
        {
            counts.insert(at + 1 + k, FnCounts { name: f, counts: c });
        }
    }
    if needs_sign {
        items.extend(quote! {
            /// `sign(x)` with `sign(0) = 0`, lane by lane.
            #[inline]
            fn friction_sign<T: ::nalgebra::SimdRealField + Copy>(x: T) -> T {
                let zero: T = ::nalgebra::convert::<f64, T>(0.0);
                let one: T = ::nalgebra::convert::<f64, T>(1.0);
                ::nalgebra::SimdValue::select(one, ::nalgebra::SimdPartialOrd::simd_gt(x, zero), zero)
                    - ::nalgebra::SimdValue::select(one, ::nalgebra::SimdPartialOrd::simd_lt(x, zero), zero)
            }
        });
    }
    Ok((items, counts))
}
