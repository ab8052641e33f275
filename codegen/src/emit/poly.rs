//! Canonical polynomial form of expression nodes, for exact cancellation.
//!
//! A canonicalising [`Graph`](super::expr::Graph) gives every node a polynomial over *atoms*:
//! joint values, sines, cosines, and nodes whose expansion would be too large (see
//! [`MAX_TERMS`]), which then stand for themselves. Two rules make the form canonical:
//!
//! - every `sin(x)^k` with `k >= 2` is rewritten with `sin(x)^2 = 1 - cos(x)^2`, so the
//!   monomials left are a basis of the polynomials modulo `sin^2 + cos^2 = 1`, and two
//!   polynomials are equal as functions of independent angles exactly when their term lists
//!   are equal;
//! - coefficients are exact dyadic rationals `m * 2^e` (every finite f64 is one), added and
//!   multiplied without rounding. A term cancels only when its exact coefficient is exactly
//!   zero: there is no tolerance, so no term that is not exactly zero is ever dropped. When an
//!   exact coefficient does not fit ([`Dyadic`] overflows), the node is not expanded and stays
//!   an atom, which only loses cancellations, never values.
//!
//! Treating a large node as an atom is sound: a polynomial identity in more independent
//! variables still holds once they are replaced by what they stand for.

use std::collections::BTreeMap;

/// A polynomial with more terms than this is not formed; its node becomes an atom. Keeps
/// each node's work bounded, so generation stays linear in the size of the graph.
pub const MAX_TERMS: usize = 64;

/// A product of two polynomials with more term pairs than this is not formed.
const MAX_PAIRS: usize = 2048;

/// An atom: the id of the node it stands for.
pub type Atom = usize;

/// The exact number `m * 2^e`, with `m` odd (or `m = 0, e = 0`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Dyadic {
    m: i128,
    e: i32,
}

impl Dyadic {
    /// Zero.
    pub const ZERO: Dyadic = Dyadic { m: 0, e: 0 };
    /// One.
    pub const ONE: Dyadic = Dyadic { m: 1, e: 0 };

    fn normal(m: i128, e: i32) -> Dyadic {
        if m == 0 {
            return Dyadic::ZERO;
        }
        let tz = m.trailing_zeros();
        Dyadic {
            m: m >> tz,
            e: e + tz as i32,
        }
    }

    /// The exact value of a finite f64; `None` for NaN and infinities.
    pub fn from_f64(x: f64) -> Option<Dyadic> {
        if !x.is_finite() {
            return None;
        }
        let bits = x.to_bits();
        let exp = ((bits >> 52) & 0x7ff) as i32;
        let frac = (bits & ((1u64 << 52) - 1)) as i128;
        let (m, e) = if exp == 0 {
            (frac, -1074)
        } else {
            (frac | (1i128 << 52), exp - 1075)
        };
        let m = if x.is_sign_negative() { -m } else { m };
        Some(Dyadic::normal(m, e))
    }

    /// The f64 equal to this number, if there is one (no rounding).
    pub fn to_f64(self) -> Option<f64> {
        if self.m == 0 {
            return Some(0.0);
        }
        if self.m.unsigned_abs() >= 1u128 << 53 || !(-2000..=2000).contains(&self.e) {
            return None;
        }
        // Two exact power-of-two scalings (each within the normal exponent range); the
        // round trip below rejects any result that rounded.
        let pow2 = |e: i32| f64::from_bits(((e + 1023) as u64) << 52);
        let (e1, e2) = (self.e / 2, self.e - self.e / 2);
        let v = self.m as f64 * pow2(e1) * pow2(e2);
        (Dyadic::from_f64(v) == Some(self)).then_some(v)
    }

    /// Whether this is zero.
    pub fn is_zero(self) -> bool {
        self.m == 0
    }

    fn shl(m: i128, k: u32) -> Option<i128> {
        // One bit stays for the sign.
        (k < 127 && m.unsigned_abs().leading_zeros() > k + 1).then(|| m << k)
    }

    /// The exact sum, or `None` if it does not fit.
    pub fn checked_add(self, o: Dyadic) -> Option<Dyadic> {
        if self.m == 0 {
            return Some(o);
        }
        if o.m == 0 {
            return Some(self);
        }
        let (hi, lo) = if self.e >= o.e { (self, o) } else { (o, self) };
        let shift = u32::try_from(i64::from(hi.e) - i64::from(lo.e)).ok()?;
        let m = Dyadic::shl(hi.m, shift)?.checked_add(lo.m)?;
        Some(Dyadic::normal(m, lo.e))
    }

    /// The exact product, or `None` if it does not fit.
    pub fn checked_mul(self, o: Dyadic) -> Option<Dyadic> {
        if self.m == 0 || o.m == 0 {
            return Some(Dyadic::ZERO);
        }
        // Odd times odd is odd: already normal.
        Some(Dyadic {
            m: self.m.checked_mul(o.m)?,
            e: self.e.checked_add(o.e)?,
        })
    }

    /// `-self`.
    pub fn negated(self) -> Dyadic {
        // m is odd, so never i128::MIN.
        Dyadic {
            m: -self.m,
            e: self.e,
        }
    }

    fn is_negative(self) -> bool {
        self.m < 0
    }
}

/// A monomial: `(atom, exponent)` pairs, sorted by atom, exponents at least 1.
pub type Mono = Vec<(Atom, u32)>;

/// A polynomial in canonical form: terms sorted by monomial, no zero coefficients, no
/// `sin(x)^2` (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct Poly {
    terms: Vec<(Mono, Dyadic)>,
}

impl Poly {
    /// The constant `c`.
    pub fn constant(c: Dyadic) -> Poly {
        let terms = if c.is_zero() {
            vec![]
        } else {
            vec![(vec![], c)]
        };
        Poly { terms }
    }

    /// The atom `a` itself.
    pub fn atom(a: Atom) -> Poly {
        Poly {
            terms: vec![(vec![(a, 1)], Dyadic::ONE)],
        }
    }

    /// The terms `(monomial, coefficient)`, sorted by monomial.
    pub fn terms(&self) -> &[(Mono, Dyadic)] {
        &self.terms
    }

    /// Number of terms.
    pub fn term_count(&self) -> usize {
        self.terms.len()
    }

    /// The value, if this is a constant.
    pub fn as_constant(&self) -> Option<Dyadic> {
        match self.terms.as_slice() {
            [] => Some(Dyadic::ZERO),
            [(m, c)] if m.is_empty() => Some(*c),
            _ => None,
        }
    }

    /// `(c, a)` if this is `c * a` for one atom `a`.
    pub fn as_scaled_atom(&self) -> Option<(Dyadic, Atom)> {
        match self.terms.as_slice() {
            [(m, c)] => match m.as_slice() {
                [(a, 1)] => Some((*c, *a)),
                _ => None,
            },
            _ => None,
        }
    }

    /// `-self`.
    pub fn neg(&self) -> Poly {
        Poly {
            terms: self
                .terms
                .iter()
                .map(|(m, c)| (m.clone(), c.negated()))
                .collect(),
        }
    }

    /// This polynomial with a non-negative leading coefficient, and whether it was negated
    /// (so that `p` and `-p` share one table entry).
    pub fn normalized(&self) -> (Poly, bool) {
        match self.terms.first() {
            Some((_, c)) if c.is_negative() => (self.neg(), true),
            _ => (self.clone(), false),
        }
    }

    /// `self + sign * o`, or `None` if a coefficient does not fit or the result is too big.
    pub fn add(&self, o: &Poly, negate_o: bool) -> Option<Poly> {
        let mut terms = Vec::with_capacity(self.term_count() + o.term_count());
        let (mut i, mut j) = (0, 0);
        let sgn = |c: Dyadic| if negate_o { c.negated() } else { c };
        while i < self.term_count() || j < o.term_count() {
            let ord = match (self.terms.get(i), o.terms.get(j)) {
                (Some(a), Some(b)) => a.0.cmp(&b.0),
                (Some(_), None) => std::cmp::Ordering::Less,
                _ => std::cmp::Ordering::Greater,
            };
            match ord {
                std::cmp::Ordering::Less => {
                    terms.push(self.terms[i].clone());
                    i += 1;
                }
                std::cmp::Ordering::Greater => {
                    let (m, c) = &o.terms[j];
                    terms.push((m.clone(), sgn(*c)));
                    j += 1;
                }
                std::cmp::Ordering::Equal => {
                    let c = self.terms[i].1.checked_add(sgn(o.terms[j].1))?;
                    if !c.is_zero() {
                        terms.push((self.terms[i].0.clone(), c));
                    }
                    i += 1;
                    j += 1;
                }
            }
        }
        (terms.len() <= MAX_TERMS).then_some(Poly { terms })
    }

    /// `self * o` reduced with `sin^2 = 1 - cos^2`; `cos_of(a)` is the cosine atom of a sine
    /// atom `a`. `None` if a coefficient does not fit or the result is too big.
    pub fn mul(&self, o: &Poly, cos_of: &dyn Fn(Atom) -> Option<Atom>) -> Option<Poly> {
        if self.term_count() * o.term_count() > MAX_PAIRS {
            return None;
        }
        let mut acc: BTreeMap<Mono, Dyadic> = BTreeMap::new();
        for (ma, ca) in &self.terms {
            for (mb, cb) in &o.terms {
                let c = ca.checked_mul(*cb)?;
                push_reduced(mono_mul(ma, mb), c, cos_of, &mut acc)?;
                if acc.len() > 4 * MAX_TERMS {
                    return None;
                }
            }
        }
        let terms: Vec<(Mono, Dyadic)> = acc.into_iter().filter(|(_, c)| !c.is_zero()).collect();
        (terms.len() <= MAX_TERMS).then_some(Poly { terms })
    }
}

fn mono_mul(a: &Mono, b: &Mono) -> Mono {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(&(x, ex)), Some(&(y, ey))) if x == y => {
                out.push((x, ex + ey));
                i += 1;
                j += 1;
            }
            (Some(&(x, ex)), Some(&(y, _))) if x < y => {
                out.push((x, ex));
                i += 1;
            }
            (Some(&(x, ex)), None) => {
                out.push((x, ex));
                i += 1;
            }
            (_, Some(&(y, ey))) => {
                out.push((y, ey));
                j += 1;
            }
            (None, None) => unreachable!(),
        }
    }
    out
}

/// Adds `c * m` to `acc` after rewriting `s^2 = 1 - c^2` until no sine is squared.
fn push_reduced(
    m: Mono,
    c: Dyadic,
    cos_of: &dyn Fn(Atom) -> Option<Atom>,
    acc: &mut BTreeMap<Mono, Dyadic>,
) -> Option<()> {
    let square = m.iter().position(|&(a, e)| e >= 2 && cos_of(a).is_some());
    let Some(k) = square else {
        let e = acc.entry(m).or_insert(Dyadic::ZERO);
        *e = e.checked_add(c)?;
        return Some(());
    };
    let (s, e) = m[k];
    let cos = cos_of(s)?;
    let mut rest = m;
    if e == 2 {
        rest.remove(k);
    } else {
        rest[k].1 -= 2;
    }
    // s^e r = s^(e-2) r - s^(e-2) c^2 r
    let with_cos = mono_mul(&rest, &vec![(cos, 2)]);
    push_reduced(rest, c, cos_of, acc)?;
    push_reduced(with_cos, c.negated(), cos_of, acc)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(x: f64) -> Dyadic {
        Dyadic::from_f64(x).unwrap()
    }

    #[test]
    fn dyadics_are_exact() {
        for x in [0.0, 1.0, -0.5, 0.0156, 1e-300, 5e-324, 1e300, -3.25] {
            assert_eq!(d(x).to_f64(), Some(x), "{x}");
        }
        assert_eq!(d(-0.0), Dyadic::ZERO);
        // 0.1 + 0.2 is not 0.3 exactly (in f64 it rounds to 0.30000000000000004).
        let s = d(0.1).checked_add(d(0.2)).unwrap();
        assert_ne!(s, d(0.3));
        assert_eq!(s.to_f64(), None, "the exact sum is not an f64");
        assert!(d(0.1).checked_add(d(-0.1)).unwrap().is_zero());
        // The exact product of two 53-bit mantissas is kept; it is not an f64.
        let p = d(0.0156).checked_mul(d(0.0065)).unwrap();
        assert_eq!(p.to_f64(), None);
        assert_ne!(Dyadic::from_f64(0.0156 * 0.0065), Some(p));
        // Too many bits: refused, never rounded.
        assert_eq!(d(1.0).checked_add(d(1e-300)), None);
        assert_eq!(p.checked_mul(p).and_then(|x| x.checked_mul(p)), None);
    }

    #[test]
    fn pythagoras_and_cancellation() {
        // atoms: 0 = s, 1 = c, 2 = q
        let cos_of = |a: Atom| (a == 0).then_some(1);
        let (s, c, q) = (Poly::atom(0), Poly::atom(1), Poly::atom(2));
        let ss = s.mul(&s, &cos_of).unwrap();
        let cc = c.mul(&c, &cos_of).unwrap();
        assert_eq!(ss.add(&cc, false).unwrap(), Poly::constant(Dyadic::ONE));
        // s^3 q - s q + s c^2 q = 0
        let s3q = ss.mul(&s, &cos_of).unwrap().mul(&q, &cos_of).unwrap();
        let sq = s.mul(&q, &cos_of).unwrap();
        let sc2q = sq.mul(&cc, &cos_of).unwrap();
        let z = s3q.add(&sq, true).unwrap().add(&sc2q, false).unwrap();
        assert!(z.terms.is_empty(), "{z:?}");
        // Sign normalisation pairs p and -p.
        let p = sq.add(&c, true).unwrap();
        assert_eq!(p.normalized().0, p.neg().normalized().0);
        assert_ne!(p.normalized().1, p.neg().normalized().1);
    }
}
