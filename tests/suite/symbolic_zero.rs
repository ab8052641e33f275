//! Exact cancellation in the emitter (codegen/src/emit/poly.rs): every FK and Jacobian entry
//! that the runtime evaluator finds zero at every sampled configuration is emitted as a literal
//! zero, no entry emitted as zero is ever non-zero, and entries that are equal (or opposite)
//! everywhere are emitted as one shared expression. The runtime evaluator (src/) is independent
//! of the emitter's algebra; the generated code is read back with syn.

use std::collections::BTreeMap;

use crate::common::*;
use nalgebra::DMatrix;
use poekin::{Engine, JacobianKind, Robot};
use poekin_codegen::{SpecSource, generate_to_string};
use quote::ToTokens;
use syn::{Expr, Item};

/// Entries of one generated function's result, as token strings, with the runtime value
/// they must equal: `(expression, value at each configuration)`.
type Entries = Vec<(String, Vec<f64>)>;

/// Below this at every configuration, the runtime evaluator's value counts as zero. The
/// evaluator multiplies 4x4 matrices of values of order 1 in f64, so an exactly zero entry
/// comes out within a few 1e-16; a non-zero entry of a Jacobian of the PSM is not this small
/// at every one of the sampled configurations.
const ZERO: f64 = 1e-13;

const SAMPLES: usize = 200;

fn tail_expr(f: &syn::ItemFn) -> &Expr {
    match f.block.stmts.last() {
        Some(syn::Stmt::Expr(e, None)) => e,
        _ => panic!("{}: no tail expression", f.sig.ident),
    }
}

fn call_args(e: &Expr) -> (String, Vec<&Expr>) {
    match e {
        Expr::Call(c) => {
            let Expr::Path(p) = &*c.func else {
                panic!("call of {}", c.func.to_token_stream())
            };
            let last = p.path.segments.last().unwrap().ident.to_string();
            (last, c.args.iter().collect())
        }
        other => panic!("not a call: {}", other.to_token_stream()),
    }
}

/// The 12 pose entries (row-major 3x4) of a `Matrix4::new(..)`.
fn pose_entries(e: &Expr) -> Vec<&Expr> {
    let (name, args) = call_args(e);
    assert_eq!(name, "new");
    assert_eq!(args.len(), 16);
    args[..12].to_vec()
}

/// The 6 x N entries (column-major) of a `Jacobian::from_data(ArrayStorage([..]))`.
fn jacobian_entries(e: &Expr) -> Vec<&Expr> {
    let (name, args) = call_args(e);
    assert_eq!(name, "from_data");
    let (storage, inner) = call_args(args[0]);
    assert_eq!(storage, "ArrayStorage");
    let Expr::Array(cols) = inner[0] else {
        panic!("columns")
    };
    cols.elems
        .iter()
        .flat_map(|c| match c {
            Expr::Array(col) => col.elems.iter().collect::<Vec<_>>(),
            other => panic!("column {}", other.to_token_stream()),
        })
        .collect()
}

/// Runtime values of frame `f` at the configurations: pose (row-major 3x4), space and body
/// Jacobians (column-major).
fn runtime(robot: &Robot, f: usize, qs: &[Vec<f64>]) -> [Vec<Vec<f64>>; 3] {
    let mut pose = vec![Vec::new(); 12];
    let mut js = vec![Vec::new(); 6 * robot.dof()];
    let mut jb = js.clone();
    for q in qs {
        let t = robot.fk(f, q).unwrap();
        for i in 0..3 {
            for j in 0..4 {
                pose[4 * i + j].push(t[(i, j)]);
            }
        }
        let fill = |out: &mut Vec<Vec<f64>>, m: DMatrix<f64>| {
            for (k, x) in m.as_slice().iter().enumerate() {
                out[k].push(*x);
            }
        };
        fill(
            &mut js,
            robot
                .jacobian_with(Engine::Poe, JacobianKind::Space, f, q)
                .unwrap(),
        );
        fill(
            &mut jb,
            robot
                .jacobian_with(Engine::Poe, JacobianKind::Body, f, q)
                .unwrap(),
        );
    }
    [pose, js, jb]
}

fn zip(exprs: Vec<&Expr>, values: &[Vec<f64>]) -> Entries {
    assert_eq!(exprs.len(), values.len());
    exprs
        .into_iter()
        .map(|e| e.to_token_stream().to_string())
        .zip(values.iter().cloned())
        .collect()
}

/// Whether the expression `e` (through the `let`s of its function) reads a constant of
/// magnitude below 1e-12, such as the 3.5e-18 left in the classic PSM's home pose by the
/// spec's frames composed in f64 (0.015600000000000003 - 0.0156): the model's value of such an
/// entry is not exactly zero, and exact cancellation never rounds it away.
fn reads_tiny_constant(e: &str, lets: &BTreeMap<String, String>) -> bool {
    let idents = |s: &str| -> Vec<String> {
        s.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .filter(|t| !t.is_empty())
            .map(String::from)
            .collect()
    };
    let mut stack = idents(e);
    let mut seen = std::collections::BTreeSet::new();
    while let Some(tok) = stack.pop() {
        if !seen.insert(tok.clone()) {
            continue;
        }
        // `k_<mantissa>e_<n>` is the constant <mantissa> * 10^-n (rust.rs `const_name`).
        let tiny = tok
            .strip_prefix("k_")
            .and_then(|k| k.rsplit_once("e_"))
            .is_some_and(|(_, n)| n.parse::<u32>().is_ok_and(|n| n >= 12));
        if tiny {
            return true;
        }
        if let Some(def) = lets.get(&tok) {
            stack.extend(idents(def));
        }
    }
    false
}

/// Checks one function's entries; returns (entries zero at runtime, emitted as literal 0).
fn check(func: &str, entries: &Entries, lets: &BTreeMap<String, String>) -> (usize, usize) {
    let (mut zero_rt, mut zero_lit) = (0, 0);
    let zero_everywhere = |v: &[f64]| v.iter().all(|x| x.abs() <= ZERO);
    for (k, (e, v)) in entries.iter().enumerate() {
        let lit = e == "zero" || e.ends_with("zero :: < T > ()");
        if zero_everywhere(v) {
            zero_rt += 1;
            assert!(
                lit || reads_tiny_constant(e, lets),
                "{func} entry {k} is zero at all {SAMPLES} configurations but emitted as `{e}`"
            );
        }
        if lit {
            zero_lit += 1;
            assert!(zero_everywhere(v), "{func} entry {k} emitted as 0 is {v:?}");
        }
    }
    // Equal (or opposite) non-constant entries: one shared expression (up to a sign).
    let strip = |e: &str| e.trim_start_matches("- ").to_string();
    for (a, (ea, va)) in entries.iter().enumerate() {
        for (eb, vb) in &entries[a + 1..] {
            let spread = va.iter().fold(0.0f64, |m, x| m.max((x - va[0]).abs()));
            if spread <= ZERO {
                continue; // a constant: literals, compared by value already
            }
            let same = va.iter().zip(vb).all(|(x, y)| (x - y).abs() <= ZERO);
            let opposite = va.iter().zip(vb).all(|(x, y)| (x + y).abs() <= ZERO);
            if same || opposite {
                assert_eq!(
                    strip(ea),
                    strip(eb),
                    "{func}: entries equal{} everywhere emitted differently",
                    if same { "" } else { " up to sign" }
                );
            }
        }
    }
    (zero_rt, zero_lit)
}

fn symbolic_zeros_are_literal(spec: &str) {
    let robot = robot(spec);
    let code = generate_to_string(&SpecSource::read(spec_path(spec)).unwrap()).unwrap();
    let file = syn::parse_file(&code).unwrap();
    let fns: BTreeMap<String, &syn::ItemFn> = file
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Fn(f) => Some((f.sig.ident.to_string(), f)),
            _ => None,
        })
        .collect();
    let mut rng = Rng(0x2e60);
    let qs: Vec<Vec<f64>> = (0..SAMPLES).map(|_| rng.q_within_limits(&robot)).collect();
    let (mut total_rt, mut total_lit) = (0, 0);
    for (f, frame) in robot.model().frames.iter().enumerate() {
        let name = frame.name.to_lowercase();
        let [pose, js, jb] = runtime(&robot, f, &qs);
        let get = |kind: &str| {
            let n = format!("{kind}_{name}");
            let func = fns.get(&n).unwrap_or_else(|| panic!("no function {n}"));
            (n, tail_expr(func))
        };
        let lets_of = |n: &str| -> BTreeMap<String, String> {
            fns[n]
                .block
                .stmts
                .iter()
                .filter_map(|s| match s {
                    syn::Stmt::Local(l) => Some((
                        l.pat.to_token_stream().to_string(),
                        l.init.as_ref()?.expr.to_token_stream().to_string(),
                    )),
                    _ => None,
                })
                .collect()
        };
        let mut all: Vec<(String, Entries)> = Vec::new();
        let (n, e) = get("fk");
        all.push((n, zip(pose_entries(e), &pose)));
        let (n, e) = get("jacobian_space");
        all.push((n, zip(jacobian_entries(e), &js)));
        let (n, e) = get("jacobian_body");
        all.push((n, zip(jacobian_entries(e), &jb)));
        let (n, e) = get("fk_jacobian");
        let Expr::Tuple(t) = e else {
            panic!("{n}: not a tuple")
        };
        let mut both = zip(pose_entries(&t.elems[0]), &pose);
        both.extend(zip(jacobian_entries(&t.elems[1]), &js));
        all.push((n, both));
        for (n, entries) in &all {
            let (rt, lit) = check(n, entries, &lets_of(n));
            total_rt += rt;
            total_lit += lit;
        }
    }
    eprintln!("{spec}: {total_rt} entries zero at runtime, {total_lit} emitted as literal 0");
    assert!(total_rt > 0);
}

#[test]
fn psm_symbolic_zeros_are_literal() {
    symbolic_zeros_are_literal("psm-spec/psm.toml");
}

#[test]
fn psm_classic_symbolic_zeros_are_literal() {
    symbolic_zeros_are_literal("psm-spec/psm-classic.toml");
}
