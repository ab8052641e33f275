//! A hash-consed scalar expression graph with constant folding.
//!
//! Every node is built through the smart constructors below, which fold the zeros and ones of
//! screws and home poses away (`0 * x`, `1 * x`, `x + 0`, `-(-x)`) and reuse an existing node
//! for an identical expression (common-subexpression elimination for free). Signs are pulled
//! out of products so that `-1` costs a negation, not a multiplication.
//!
//! A graph made with [`Graph::canonical`] also gives every node its canonical polynomial
//! ([`super::poly`]) and returns, for a node equal to an existing one as a polynomial, that
//! node (or its negation), and for a node that is exactly a constant, the constant: entries
//! that are identically zero become literal zeros and identical ones share one name.

use std::collections::HashMap;
use std::rc::Rc;

use super::poly::{Dyadic, Poly};

/// Index of a node in a [`Graph`].
pub type Id = usize;

/// One node of the expression graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Node {
    /// A non-negative constant, stored as f64 bits (negative constants are `Neg(Const)`).
    Const(u64),
    /// Joint value `q[j]`.
    Joint(usize),
    /// Sine of the angle node.
    Sin(Id),
    /// Cosine of the angle node.
    Cos(Id),
    /// Sum (operands ordered).
    Add(Id, Id),
    /// Difference.
    Sub(Id, Id),
    /// Product (operands ordered).
    Mul(Id, Id),
    /// Negation.
    Neg(Id),
}

/// The graph: nodes in creation order, so operands always precede their users.
#[derive(Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    memo: HashMap<Node, Id>,
    canon: Option<Box<Canon>>,
}

/// The polynomial side of a canonicalising graph.
#[derive(Debug, Default)]
struct Canon {
    /// Polynomial of every node (an atom for nodes too large to expand).
    polys: Vec<Rc<Poly>>,
    /// First node of each normalised polynomial, and whether the node is its negation.
    table: HashMap<Rc<Poly>, (Id, bool)>,
    /// Cosine node of each sine node (for `sin^2 = 1 - cos^2`).
    cos_of: HashMap<Id, Id>,
    /// Set while a node is being built from its polynomial (which must not recurse).
    rebuilding: bool,
}

/// How a new node's polynomial is formed.
enum Form {
    /// The node is an atom (joint, sine, cosine, or too large to expand).
    Atom,
    /// The node's polynomial.
    Poly(Poly),
}

impl Graph {
    /// An empty graph that keeps every node in canonical polynomial form (module docs): exact
    /// cancellation and sharing of equal values, at a bounded cost per node.
    pub fn canonical() -> Graph {
        Graph {
            canon: Some(Box::default()),
            ..Graph::default()
        }
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> Node {
        self.nodes[id]
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    fn intern(&mut self, n: Node) -> Id {
        if let Some(&id) = self.memo.get(&n) {
            return id;
        }
        if self.canon.is_none() {
            self.nodes.push(n);
            self.memo.insert(n, self.nodes.len() - 1);
            return self.nodes.len() - 1;
        }
        self.intern_canonical(n)
    }

    /// Adds `n` with its polynomial (or as an atom), recording it as the table entry of its
    /// polynomial if it is the first.
    fn push(&mut self, n: Node, form: Form) -> Id {
        let id = self.nodes.len();
        self.nodes.push(n);
        self.memo.insert(n, id);
        let c = self.canon.as_mut().expect("canonical graph");
        let p = match form {
            Form::Atom => Poly::atom(id),
            Form::Poly(p) => p,
        };
        let (np, negated) = p.normalized();
        c.polys.push(Rc::new(p));
        c.table.entry(Rc::new(np)).or_insert((id, negated));
        id
    }

    fn poly(&self, id: Id) -> &Poly {
        &self.canon.as_ref().expect("canonical graph").polys[id]
    }

    /// The polynomial of a node about to be made, from its operands'; `Atom` when it is an
    /// atom or too large.
    fn form(&self, n: Node) -> Form {
        let c = self.canon.as_ref().expect("canonical graph");
        let cos_of = |a: Id| c.cos_of.get(&a).copied();
        let p = match n {
            Node::Const(b) => Dyadic::from_f64(f64::from_bits(b)).map(Poly::constant),
            Node::Joint(_) | Node::Sin(_) | Node::Cos(_) => None,
            Node::Add(a, b) => self.poly(a).add(self.poly(b), false),
            Node::Sub(a, b) => self.poly(a).add(self.poly(b), true),
            Node::Mul(a, b) => self.poly(a).mul(self.poly(b), &cos_of),
            Node::Neg(a) => Some(self.poly(a).neg()),
        };
        p.map_or(Form::Atom, Form::Poly)
    }

    fn intern_canonical(&mut self, n: Node) -> Id {
        let p = match self.form(n) {
            Form::Atom => {
                let id = self.push(n, Form::Atom);
                if let Node::Sin(x) = n {
                    let c = self.intern(Node::Cos(x));
                    self.canon.as_mut().expect("canonical").cos_of.insert(id, c);
                }
                return id;
            }
            Form::Poly(p) => p,
        };
        let constant_node = match n {
            Node::Const(_) => true,
            Node::Neg(a) => matches!(self.nodes[a], Node::Const(_)),
            _ => false,
        };
        if constant_node {
            return self.push(n, Form::Poly(p));
        }
        // An exact constant (only when the exact value is an f64: nothing is rounded).
        if let Some(v) = p.as_constant().and_then(Dyadic::to_f64) {
            let k = self.konst(v);
            self.memo.insert(n, k);
            return k;
        }
        let (np, negated) = p.normalized();
        let c = self.canon.as_ref().expect("canonical");
        if let Some(&(id, first_negated)) = c.table.get(&np) {
            if first_negated == negated {
                self.memo.insert(n, id);
                return id;
            }
            if n != Node::Neg(id) {
                let r = self.neg(id);
                self.memo.insert(n, r);
                return r;
            }
            // `-id` itself: made below.
        } else if let Some(r) = self.cheaper_from_poly(n, &p) {
            self.memo.insert(n, r);
            return r;
        } else if let Some((k, a)) = p.as_scaled_atom() {
            // `k * a` (|k| != 1: `a` and `-a` are in the table) as one multiplication.
            if let Some(kv) = k.to_f64() {
                let simple = matches!(n, Node::Mul(x, y) if (x == a && self.value(y).is_some())
                    || (y == a && self.value(x).is_some()))
                    || n == Node::Neg(a);
                if !simple {
                    let r = self.scale(kv, a);
                    self.memo.insert(n, r);
                    return r;
                }
            }
        }
        self.push(n, Form::Poly(p))
    }

    /// The constant `x` (finite).
    pub fn konst(&mut self, x: f64) -> Id {
        if x < 0.0 {
            let c = self.konst(-x);
            return self.intern(Node::Neg(c));
        }
        // -0.0 and 0.0 are the same constant.
        let x = if x == 0.0 { 0.0 } else { x };
        self.intern(Node::Const(x.to_bits()))
    }

    /// Joint value `q[j]`.
    pub fn joint(&mut self, j: usize) -> Id {
        self.intern(Node::Joint(j))
    }

    /// `(sin x, cos x)`.
    pub fn sin_cos(&mut self, x: Id) -> (Id, Id) {
        (self.intern(Node::Sin(x)), self.intern(Node::Cos(x)))
    }

    /// Value of a constant node (`Const` or `Neg(Const)`).
    pub fn value(&self, id: Id) -> Option<f64> {
        match self.nodes[id] {
            Node::Const(b) => Some(f64::from_bits(b)),
            Node::Neg(a) => match self.nodes[a] {
                Node::Const(b) => Some(-f64::from_bits(b)),
                _ => None,
            },
            _ => None,
        }
    }

    fn is(&self, id: Id, x: f64) -> bool {
        self.value(id) == Some(x)
    }

    fn negated(&self, id: Id) -> Option<Id> {
        match self.nodes[id] {
            Node::Neg(a) => Some(a),
            _ => None,
        }
    }

    /// Operations of `n` and of its operands that are not atoms or constants: a lower bound
    /// of what `n` costs beyond what is shared.
    fn local_cost(&self, n: Node) -> usize {
        let inner = |x: Id| match self.nodes[x] {
            Node::Add(..) | Node::Sub(..) | Node::Mul(..) => 1,
            Node::Neg(a) => usize::from(self.value(a).is_none()),
            _ => 0,
        };
        match n {
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) => 1 + inner(a) + inner(b),
            _ => 0,
        }
    }

    /// `n` built term by term from its polynomial, when that takes at most two operations
    /// and fewer than `n`'s own (`0.2 s^2 + c (0.3 - 0.3 c + 0.5 c)` is `0.2 + 0.3 c`).
    fn cheaper_from_poly(&mut self, n: Node, p: &Poly) -> Option<Id> {
        if self.canon.as_ref().is_none_or(|c| c.rebuilding) {
            return None;
        }
        let mut cost = p.term_count().saturating_sub(1);
        let mut terms = Vec::with_capacity(p.term_count());
        for (m, k) in p.terms() {
            let k = k.to_f64()?;
            let degree: u32 = m.iter().map(|&(_, e)| e).sum();
            cost += degree.saturating_sub(1) as usize + usize::from(k.abs() != 1.0 && degree > 0);
            terms.push((m.clone(), k));
        }
        if cost > 2 || cost >= self.local_cost(n) {
            return None;
        }
        self.canon.as_mut().expect("canonical").rebuilding = true;
        let mut acc = self.konst(0.0);
        for (m, k) in terms {
            let mut t = self.konst(k);
            for (a, e) in m {
                for _ in 0..e {
                    t = self.mul(t, a);
                }
            }
            acc = self.add(acc, t);
        }
        self.canon.as_mut().expect("canonical").rebuilding = false;
        Some(acc)
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        if let Some(x) = self.value(a) {
            return self.konst(-x);
        }
        match self.nodes[a] {
            Node::Neg(inner) => inner,
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `a + b`.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        if self.is(a, 0.0) {
            return b;
        }
        if self.is(b, 0.0) {
            return a;
        }
        if let (Some(x), Some(y)) = (self.value(a), self.value(b)) {
            return self.konst(x + y);
        }
        if let Some(nb) = self.negated(b) {
            return self.sub(a, nb);
        }
        if let Some(na) = self.negated(a) {
            return self.sub(b, na);
        }
        if self.is_pythagorean(a, b) {
            // cos² x + sin² x: rotations about one axis by x and -x cancel exactly.
            return self.konst(1.0);
        }
        self.intern(Node::Add(a.min(b), a.max(b)))
    }

    /// Whether `a + b` is `cos(x)·cos(x) + sin(x)·sin(x)` (in either order).
    fn is_pythagorean(&self, a: Id, b: Id) -> bool {
        let square_of = |id: Id| match self.nodes[id] {
            Node::Mul(x, y) if x == y => Some(self.nodes[x]),
            _ => None,
        };
        matches!(
            (square_of(a), square_of(b)),
            (Some(Node::Cos(x)), Some(Node::Sin(y))) | (Some(Node::Sin(y)), Some(Node::Cos(x))) if x == y
        )
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        if self.is(b, 0.0) {
            return a;
        }
        if self.is(a, 0.0) {
            return self.neg(b);
        }
        if a == b {
            return self.konst(0.0);
        }
        if let (Some(x), Some(y)) = (self.value(a), self.value(b)) {
            return self.konst(x - y);
        }
        if let Some(nb) = self.negated(b) {
            return self.add(a, nb);
        }
        if let Some(na) = self.negated(a) {
            let s = self.add(na, b);
            return self.neg(s);
        }
        self.intern(Node::Sub(a, b))
    }

    /// `a * b`.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        if self.is(a, 0.0) || self.is(b, 0.0) {
            return self.konst(0.0);
        }
        if self.is(a, 1.0) {
            return b;
        }
        if self.is(b, 1.0) {
            return a;
        }
        if let (Some(x), Some(y)) = (self.value(a), self.value(b)) {
            return self.konst(x * y);
        }
        if let Some(na) = self.negated(a) {
            let m = self.mul(na, b);
            return self.neg(m);
        }
        if let Some(nb) = self.negated(b) {
            let m = self.mul(a, nb);
            return self.neg(m);
        }
        self.intern(Node::Mul(a.min(b), a.max(b)))
    }

    /// `sum_k a_k * b_k`, folded term by term.
    pub fn dot(&mut self, terms: &[(Id, Id)]) -> Id {
        let mut acc = self.konst(0.0);
        for &(a, b) in terms {
            let m = self.mul(a, b);
            acc = self.add(acc, m);
        }
        acc
    }

    /// `c * x` for a constant `c`.
    pub fn scale(&mut self, c: f64, x: Id) -> Id {
        let k = self.konst(c);
        self.mul(k, x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_identities_and_shares_nodes() {
        let mut g = Graph::default();
        let q = g.joint(0);
        let zero = g.konst(0.0);
        let one = g.konst(1.0);
        let m1 = g.konst(-1.0);
        assert_eq!(g.mul(one, q), q);
        assert_eq!(g.mul(zero, q), zero);
        assert_eq!(g.add(q, zero), q);
        let nq = g.mul(m1, q);
        assert_eq!(g.node(nq), Node::Neg(q));
        assert_eq!(g.neg(nq), q);
        let (s, c) = g.sin_cos(q);
        assert_eq!(g.mul(s, c), g.mul(c, s));
        assert_eq!(g.sub(s, s), zero);
        let a = g.add(s, nq);
        assert_eq!(g.node(a), Node::Sub(s, q));
        let (cc, ss) = (g.mul(c, c), g.mul(s, s));
        assert_eq!(g.add(ss, cc), one);
    }
}
