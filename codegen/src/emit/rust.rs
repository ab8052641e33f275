//! Lowering of expression graphs to Rust tokens: one straight-line function per output.
//!
//! Bound names: joints `q_<joint>`, sines/cosines `s_<angle>`/`c_<angle>`, constants
//! `k_<value>` (0 and 1 as `zero`, `one`), shared subexpressions `t<k>`. A node used once is
//! written inline, so every node is evaluated exactly once and the operation counts in the
//! header are exactly what the function executes.

use std::collections::{BTreeMap, BTreeSet};

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;

use super::expr::{Graph, Id, Node};

/// Operations a generated function executes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications.
    pub muls: usize,
    /// Negations.
    pub negs: usize,
    /// `sin_cos` calls (a lone `sin` or `cos` counts as one).
    pub sincos: usize,
}

/// A function body: statements, the output expressions, its counts and the joints it reads.
pub struct Body {
    /// `let` statements.
    pub stmts: TokenStream,
    /// One expression per requested output.
    pub outputs: Vec<TokenStream>,
    /// What it executes.
    pub counts: Counts,
    /// Joint indices read.
    pub joints: BTreeSet<usize>,
    /// Whether a constant is NaN or infinite (then the body must not be emitted).
    pub non_finite: bool,
    /// Whether a literal looks like a rounded `std` constant to clippy's `approx_constant`
    /// (then the item carries a narrowly scoped `#[allow]`).
    pub approx_constant: bool,
}

fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

/// The `std::f64::consts` name of `mag` (non-negative) when it is exactly one of them.
fn named_constant(mag: f64) -> Option<&'static str> {
    use std::f64::consts as c;
    let named: [(f64, &str); 12] = [
        (c::PI, "PI"),
        (c::FRAC_PI_2, "FRAC_PI_2"),
        (c::FRAC_PI_3, "FRAC_PI_3"),
        (c::FRAC_PI_4, "FRAC_PI_4"),
        (c::FRAC_PI_6, "FRAC_PI_6"),
        (c::FRAC_PI_8, "FRAC_PI_8"),
        (c::TAU, "TAU"),
        (c::FRAC_1_PI, "FRAC_1_PI"),
        (c::FRAC_2_PI, "FRAC_2_PI"),
        (c::SQRT_2, "SQRT_2"),
        (c::FRAC_1_SQRT_2, "FRAC_1_SQRT_2"),
        (c::E, "E"),
    ];
    named.iter().find(|(v, _)| *v == mag).map(|(_, n)| *n)
}

/// A constant as a Rust expression of type f64: named `std` constants where the value is
/// exactly one, else the shortest literal that reads back as the same f64 (a rounded value
/// such as 1.5708 stays 1.5708; see [`looks_like_std_constant`]).
pub fn f64_tokens(x: f64) -> TokenStream {
    let mag = x.abs();
    if mag == f64::INFINITY {
        // The limits of a continuous joint.
        return if x < 0.0 {
            quote!(::core::f64::NEG_INFINITY)
        } else {
            quote!(::core::f64::INFINITY)
        };
    }
    let body = match named_constant(mag) {
        Some(n) => {
            let n = ident(n);
            quote!(::core::f64::consts::#n)
        }
        None => {
            let lit = Literal::f64_unsuffixed(mag);
            quote!(#lit)
        }
    };
    if x < 0.0 { quote!(-#body) } else { body }
}

/// Whether clippy's `approx_constant` lint would take the literal written for `x` (as
/// [`f64_tokens`] writes it) for a rounded or truncated `std::f64::consts` value, such as the
/// 3.14 or 1.5708 of a spec. The rule is clippy's own: a literal with more digits than the
/// constant's minimum that is a prefix of the constant's decimal form, or equal to it rounded
/// to the literal's length. The spec's number is kept as written; the caller scopes an
/// `#[allow(clippy::approx_constant)]` to the item that holds it.
pub fn looks_like_std_constant(x: f64) -> bool {
    use std::f64::consts as c;
    const KNOWN: [(f64, usize); 19] = [
        (c::E, 4),
        (c::FRAC_1_PI, 4),
        (c::FRAC_1_SQRT_2, 5),
        (c::FRAC_2_PI, 5),
        (c::FRAC_2_SQRT_PI, 5),
        (c::FRAC_PI_2, 5),
        (c::FRAC_PI_3, 5),
        (c::FRAC_PI_4, 5),
        (c::FRAC_PI_6, 5),
        (c::FRAC_PI_8, 5),
        (c::LN_2, 5),
        (c::LN_10, 5),
        (c::LOG2_10, 5),
        (c::LOG2_E, 5),
        (c::LOG10_2, 5),
        (c::LOG10_E, 5),
        (c::PI, 3),
        (c::SQRT_2, 5),
        (c::TAU, 3),
    ];
    if !x.is_finite() || named_constant(x.abs()).is_some() {
        return false; // written as a named constant itself (infinite: a continuous joint)
    }
    let lit = Literal::f64_unsuffixed(x.abs()).to_string();
    KNOWN.iter().any(|&(k, min_digits)| {
        if lit.len() <= min_digits {
            false
        } else if k.to_string().starts_with(&lit) {
            true
        } else {
            lit == format!("{k:.*}", lit.len() - 2)
        }
    })
}

fn const_name(x: f64) -> String {
    match x {
        0.0 => "zero".into(),
        1.0 => "one".into(),
        -1.0 => "minus_one".into(),
        _ => {
            let sign = if x < 0.0 { "m" } else { "" };
            let s: String = format!("{:?}", x.abs())
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            format!("k_{sign}{s}")
        }
    }
}

/// Lowers the graph nodes needed for `outputs`. With `fast_sin_cos`, sines and cosines are
/// `poekin_math::SinCos::sin_cos_fast` (one reduction for both, within 1 ulp), and a function
/// with two or more angles evaluates them all in one `SinCos::sin_cos_array` call; without,
/// nalgebra's `SimdComplexField` methods.
pub fn lower(
    g: &Graph,
    outputs: &[Id],
    joint_names: &[String],
    angle_names: &BTreeMap<Id, String>,
    fast_sin_cos: bool,
) -> Body {
    let mut reach = vec![false; g.len()];
    let mut uses = vec![0usize; g.len()];
    let mut stack: Vec<Id> = outputs.to_vec();
    for &o in outputs {
        uses[o] += 1;
    }
    while let Some(id) = stack.pop() {
        if reach[id] {
            continue;
        }
        reach[id] = true;
        if g.value(id).is_some() {
            // A negative constant is one named constant, not a negation of a positive one.
            continue;
        }
        for a in operands(g.node(id)) {
            uses[a] += 1;
            stack.push(a);
        }
    }
    let mut names: BTreeMap<Id, TokenStream> = BTreeMap::new();
    let mut counts = Counts::default();
    let mut joints = BTreeSet::new();
    let mut consts = TokenStream::new();
    let mut stmts = TokenStream::new();
    let mut temp = 0;
    let mut taken_angle_names: BTreeSet<String> = BTreeSet::new();
    let mut non_finite = false;
    let mut approx_constant = false;
    // Sin and cos node of each angle, found in one pass (a scan per angle is quadratic in
    // the size of the graph).
    let mut trig: BTreeMap<Id, (Option<Id>, Option<Id>)> = BTreeMap::new();
    for id in (0..g.len()).filter(|&i| reach[i]) {
        match g.node(id) {
            Node::Sin(x) => trig.entry(x).or_default().0 = Some(id),
            Node::Cos(x) => trig.entry(x).or_default().1 = Some(id),
            _ => {}
        }
    }
    // With the fused kernel, the angles of a function are evaluated by one call over lanes
    // (`SinCos::sin_cos_array`, vectorised for f64), so their arguments (sums of joint
    // values, free of trigonometry) are lowered first and the call comes right after them.
    let mut pre: BTreeSet<Id> = BTreeSet::new();
    let mut group = fast_sin_cos && trig.len() >= 2;
    if group {
        let mut stack: Vec<Id> = trig.keys().copied().collect();
        while let Some(id) = stack.pop() {
            if pre.insert(id) {
                if matches!(g.node(id), Node::Sin(_) | Node::Cos(_)) {
                    group = false;
                    break;
                }
                if g.value(id).is_none() {
                    stack.extend(operands(g.node(id)));
                }
            }
        }
    }
    if !group {
        pre.clear();
    }
    let mut order: Vec<Option<Id>> = pre.iter().map(|&i| Some(i)).collect();
    if group {
        order.push(None); // the grouped call
    }
    order.extend(
        (0..g.len())
            .filter(|&i| reach[i] && !pre.contains(&i))
            .map(Some),
    );
    for slot in order {
        let Some(id) = slot else {
            let (mut sins, mut coss, mut args) = (Vec::new(), Vec::new(), Vec::new());
            for (&x, &(sin, cos)) in &trig {
                let stem = angle_stem(angle_names, &mut taken_angle_names, x);
                let (sn, cn) = (ident(&format!("s_{stem}")), ident(&format!("c_{stem}")));
                args.push(expr(g, x, &names));
                sins.push(if sin.is_some() {
                    quote!(#sn)
                } else {
                    quote!(_)
                });
                coss.push(if cos.is_some() {
                    quote!(#cn)
                } else {
                    quote!(_)
                });
                if let Some(s) = sin {
                    names.insert(s, quote!(#sn));
                }
                if let Some(c) = cos {
                    names.insert(c, quote!(#cn));
                }
                counts.sincos += 1;
            }
            // No padding lane: poekin-math pads the f64 array where its SSE2 code wants an
            // even count, and a padding lane in SIMD lane types would be a whole vector.
            // `sines`/`cosines` cannot clash: every other binding has a `q_`, `s_`, `c_`, `k_`
            // or `t` prefix or is `zero`, `one`, `minus_one`.
            stmts.extend(quote!(
                let (sines, cosines) = <T as ::poekin_math::SinCos>::sin_cos_array([#(#args),*]);
                let [#(#sins),*] = sines;
                let [#(#coss),*] = cosines;
            ));
            continue;
        };
        if let Some(x) = g.value(id) {
            if !x.is_finite() {
                // Reported by the caller; the body is never emitted.
                non_finite = true;
                names.insert(id, quote!(non_finite));
                continue;
            }
            let n = ident(&const_name(x));
            approx_constant |= looks_like_std_constant(x);
            let v = f64_tokens(x);
            consts.extend(quote!(let #n: T = ::nalgebra::convert::<f64, T>(#v);));
            names.insert(id, quote!(#n));
            continue;
        }
        match g.node(id) {
            Node::Joint(j) => {
                joints.insert(j);
                let n = ident(&format!("q_{}", joint_names[j].to_lowercase()));
                names.insert(id, quote!(#n));
            }
            Node::Sin(x) | Node::Cos(x) => {
                if names.contains_key(&id) {
                    continue;
                }
                let stem = angle_stem(angle_names, &mut taken_angle_names, x);
                let arg = expr(g, x, &names);
                let (sin, cos) = trig[&x];
                let s_used = sin.is_some();
                let c_used = cos.is_some();
                let sn = ident(&format!("s_{stem}"));
                let cn = ident(&format!("c_{stem}"));
                counts.sincos += 1;
                match (s_used, c_used) {
                    (true, true) if fast_sin_cos => stmts.extend(
                        quote!(let (#sn, #cn) = ::poekin_math::SinCos::sin_cos_fast(#arg);),
                    ),
                    (true, false) if fast_sin_cos => {
                        stmts.extend(quote!(let #sn = ::poekin_math::SinCos::sin_cos_fast(#arg).0;))
                    }
                    (false, _) if fast_sin_cos => {
                        stmts.extend(quote!(let #cn = ::poekin_math::SinCos::sin_cos_fast(#arg).1;))
                    }
                    (true, true) => stmts.extend(
                        quote!(let (#sn, #cn) = ::nalgebra::SimdComplexField::simd_sin_cos(#arg);),
                    ),
                    (true, false) => stmts
                        .extend(quote!(let #sn = ::nalgebra::SimdComplexField::simd_sin(#arg);)),
                    _ => stmts
                        .extend(quote!(let #cn = ::nalgebra::SimdComplexField::simd_cos(#arg);)),
                }
                if let Some(s) = sin.filter(|_| s_used) {
                    names.insert(s, quote!(#sn));
                }
                if let Some(c) = cos.filter(|_| c_used) {
                    names.insert(c, quote!(#cn));
                }
            }
            n => {
                match n {
                    Node::Add(..) | Node::Sub(..) => counts.adds += 1,
                    Node::Mul(..) => counts.muls += 1,
                    Node::Neg(..) => counts.negs += 1,
                    _ => {}
                }
                if uses[id] >= 2 {
                    let e = inline(g, id, &names);
                    let t = ident(&format!("t{temp}"));
                    temp += 1;
                    stmts.extend(quote!(let #t = #e;));
                    names.insert(id, quote!(#t));
                }
            }
        }
    }
    let outputs = outputs.iter().map(|&o| expr(g, o, &names)).collect();
    consts.extend(stmts);
    Body {
        stmts: consts,
        outputs,
        counts,
        joints,
        non_finite,
        approx_constant,
    }
}

/// The `<stem>` of `s_<stem>`, `c_<stem>` for angle node `x`: its display name, numbered when
/// taken.
fn angle_stem(angle_names: &BTreeMap<Id, String>, taken: &mut BTreeSet<String>, x: Id) -> String {
    let base = angle_names
        .get(&x)
        .cloned()
        .unwrap_or_else(|| format!("a{x}"));
    let mut stem = base.clone();
    let mut k = 1;
    while !taken.insert(stem.clone()) {
        k += 1;
        stem = format!("{base}_{k}");
    }
    stem
}

fn operands(n: Node) -> Vec<Id> {
    match n {
        Node::Const(_) | Node::Joint(_) => vec![],
        Node::Sin(a) | Node::Cos(a) | Node::Neg(a) => vec![a],
        Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) => vec![a, b],
    }
}

fn expr(g: &Graph, id: Id, names: &BTreeMap<Id, TokenStream>) -> TokenStream {
    match names.get(&id) {
        Some(n) => n.clone(),
        None => inline(g, id, names),
    }
}

/// Whether `id` is written inline as a sum or difference (needs parentheses as an operand).
fn is_sum(g: &Graph, id: Id, names: &BTreeMap<Id, TokenStream>) -> bool {
    !names.contains_key(&id) && matches!(g.node(id), Node::Add(..) | Node::Sub(..))
}

fn is_inline(g: &Graph, id: Id, names: &BTreeMap<Id, TokenStream>, pred: fn(Node) -> bool) -> bool {
    !names.contains_key(&id) && pred(g.node(id))
}

fn inline(g: &Graph, id: Id, names: &BTreeMap<Id, TokenStream>) -> TokenStream {
    let paren = |e: TokenStream, yes: bool| if yes { quote!((#e)) } else { e };
    match g.node(id) {
        Node::Add(a, b) => {
            let (x, y) = (
                expr(g, a, names),
                paren(expr(g, b, names), is_sum(g, b, names)),
            );
            quote!(#x + #y)
        }
        Node::Sub(a, b) => {
            let (x, y) = (
                expr(g, a, names),
                paren(expr(g, b, names), is_sum(g, b, names)),
            );
            quote!(#x - #y)
        }
        Node::Mul(a, b) => {
            let x = paren(expr(g, a, names), is_sum(g, a, names));
            let y = paren(
                expr(g, b, names),
                is_sum(g, b, names)
                    || is_inline(g, b, names, |n| matches!(n, Node::Mul(..) | Node::Neg(_))),
            );
            quote!(#x * #y)
        }
        Node::Neg(a) => {
            let x = paren(
                expr(g, a, names),
                is_inline(g, a, names, |n| {
                    matches!(n, Node::Add(..) | Node::Sub(..) | Node::Mul(..))
                }),
            );
            quote!(-#x)
        }
        _ => expr(g, id, names),
    }
}

#[cfg(test)]
mod tests {
    use super::looks_like_std_constant;

    #[test]
    // Clippy flags every literal of the first list itself: the lint and this replica agree.
    #[allow(clippy::approx_constant)]
    fn rounded_constants_are_recognised_as_clippy_does() {
        // The numbers the users write, and their negatives (the sign is not part of
        // the literal clippy reads).
        for x in [
            3.14, 1.5708, 0.7854, 2.718, 3.1416, 6.2832, -3.14, 0.70711, 1.41421,
        ] {
            assert!(looks_like_std_constant(x), "{x}");
        }
        // Exact constants are written by name; ordinary numbers and short ones stay plain.
        for x in [
            std::f64::consts::PI,
            std::f64::consts::FRAC_PI_2,
            0.4318,
            1.0,
            3.1,
            1.57,
            0.0156,
            0.516,
        ] {
            assert!(!looks_like_std_constant(x), "{x}");
        }
    }
}
