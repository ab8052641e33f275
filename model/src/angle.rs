//! Angles as written in a spec: a number of radians or a small arithmetic expression such as
//! `"pi/2"`, `"-pi"`, `"2*pi/3"` or `"pi/2 + 0.1"`.
//!
//! DH tables and URDF origins are full of right angles. `cos(f64::FRAC_PI_2)` is `6.1e-17`,
//! not 0, which would leave near-zero noise in derived screws and defeat constant folding in
//! generated code, so an expression is evaluated twice: in `f64` (the value in radians, exactly
//! what IEEE arithmetic gives for the expression as written) and, where it can be, exactly, as
//! `p * pi + c` with rationals `p` and `c`. When `c = 0` and `p` is a multiple of 1/2 the angle
//! is a whole number of quarter turns and its sine and cosine are exact (0, ±1).

/// Deepest nesting of parentheses and unary signs accepted (a guard against hostile input).
pub const MAX_DEPTH: usize = 32;

/// Longest expression accepted, in bytes.
pub const MAX_LEN: usize = 256;

/// A constant angle (rad) with its exact sine and cosine when it is a multiple of pi/2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Angle {
    /// Value in radians.
    pub rad: f64,
    /// The number of quarter turns when the angle is an exact multiple of pi/2.
    pub quarters: Option<i64>,
}

impl Angle {
    /// The zero angle.
    pub const ZERO: Angle = Angle {
        rad: 0.0,
        quarters: Some(0),
    };

    /// An angle given in radians (exact only when it is 0).
    pub fn from_rad(rad: f64) -> Angle {
        Angle {
            rad,
            quarters: if rad == 0.0 { Some(0) } else { None },
        }
    }

    /// `k` quarter turns: `k * pi/2` rad, with exact sine and cosine.
    pub fn quarter(k: i64) -> Angle {
        Angle {
            rad: k as f64 * std::f64::consts::FRAC_PI_2,
            quarters: Some(k),
        }
    }

    /// `(sin, cos)`, exact for multiples of pi/2.
    pub fn sin_cos(&self) -> (f64, f64) {
        match self.quarters.map(|k| k.rem_euclid(4)) {
            Some(0) => (0.0, 1.0),
            Some(1) => (1.0, 0.0),
            Some(2) => (0.0, -1.0),
            Some(3) => (-1.0, 0.0),
            _ => self.rad.sin_cos(),
        }
    }

    /// Sum of two angles, keeping exactness when both are exact.
    pub fn add(&self, other: &Angle) -> Angle {
        Angle {
            rad: self.rad + other.rad,
            quarters: match (self.quarters, other.quarters) {
                (Some(a), Some(b)) => a.checked_add(b),
                _ => None,
            },
        }
    }

    /// Parses an angle expression: numbers (`0.25`, `1e-3`), `pi`, `+ - * /`, parentheses and
    /// unary signs, e.g. `"pi/2"`, `"-pi"`, `"3*pi/4"`, `"2 * pi / 3"`, `"pi/2 + 0.1"`,
    /// `"-(pi - 0.5)/2"`. Whitespace is ignored. Errors name the expression and the character
    /// where reading stopped; non-finite results (`"nan"`, `"1e999"`, `"1/0"`), nesting deeper
    /// than [`MAX_DEPTH`], text longer than [`MAX_LEN`] and exact multiples of pi too large for
    /// 64-bit integers are errors too.
    pub fn parse(text: &str) -> Result<Angle, String> {
        if text.len() > MAX_LEN {
            return Err(format!(
                "angle expression is {} bytes long (at most {MAX_LEN})",
                text.len()
            ));
        }
        let mut p = Parser {
            text,
            chars: text.char_indices().collect(),
            pos: 0,
            depth: 0,
        };
        let v = p.expr()?;
        p.skip_ws();
        if p.pos < p.chars.len() {
            return Err(p.unexpected("an operator (+ - * /) or the end"));
        }
        if !v.f.is_finite() {
            return Err(format!("angle {text:?} is not a finite number"));
        }
        let quarters = match v.exact {
            Some((pi, c)) if c.num == 0 && 2 % pi.den == 0 => Some(
                pi.num
                    .checked_mul(2 / pi.den)
                    .ok_or_else(|| too_large(text))?,
            ),
            _ => None,
        };
        Ok(Angle { rad: v.f, quarters })
    }
}

fn too_large(text: &str) -> String {
    format!("angle {text:?}: the multiple of pi is too large (integers up to 2^53 are exact)")
}

/// Largest magnitude of the numerator and denominator of an exact value: 2^53, so that every
/// exact value's parts are exact in `f64` too (the `f64` evaluation then agrees with it).
const EXACT_MAX: u64 = 1 << 53;

/// A rational `num / den`, `den > 0`, in lowest terms.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Q {
    num: i64,
    den: i64,
}

fn gcd(a: i64, b: i64) -> i64 {
    let (mut a, mut b) = (a.unsigned_abs(), b.unsigned_abs());
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a as i64
}

impl Q {
    const ZERO: Q = Q { num: 0, den: 1 };

    /// `None` when `den = 0` or either part exceeds [`EXACT_MAX`] in magnitude.
    fn new(num: i64, den: i64) -> Option<Q> {
        if den == 0 || num.unsigned_abs() > EXACT_MAX || den.unsigned_abs() > EXACT_MAX {
            return None;
        }
        let g = gcd(num, den).max(1);
        let (num, den) = (num / g, den / g);
        if den < 0 {
            Some(Q {
                num: num.checked_neg()?,
                den: den.checked_neg()?,
            })
        } else {
            Some(Q { num, den })
        }
    }
    fn add(self, o: Q) -> Option<Q> {
        let num = self
            .num
            .checked_mul(o.den)?
            .checked_add(o.num.checked_mul(self.den)?)?;
        Q::new(num, self.den.checked_mul(o.den)?)
    }
    fn neg(self) -> Option<Q> {
        Some(Q {
            num: self.num.checked_neg()?,
            den: self.den,
        })
    }
    fn mul(self, o: Q) -> Option<Q> {
        Q::new(self.num.checked_mul(o.num)?, self.den.checked_mul(o.den)?)
    }
    fn div(self, o: Q) -> Option<Q> {
        Q::new(self.num.checked_mul(o.den)?, self.den.checked_mul(o.num)?)
    }
}

/// A value of a subexpression: its `f64` evaluation and, when known, its exact form
/// `pi_coefficient * pi + constant`.
#[derive(Debug, Clone, Copy)]
struct Val {
    f: f64,
    exact: Option<(Q, Q)>,
}

/// An exact operation that overflowed: distinguished from "not exact" so that the old
/// behaviour (a huge multiple of pi is an error, not silently inexact) is kept.
enum Exact {
    Known(Option<(Q, Q)>),
    Overflow,
}

/// The exact result of `f`, or [`Exact::Overflow`] when it returns `None`.
fn exact(f: impl FnOnce() -> Option<(Q, Q)>) -> Exact {
    match f() {
        Some(e) => Exact::Known(Some(e)),
        None => Exact::Overflow,
    }
}

fn lift(r: Option<Option<(Q, Q)>>) -> Exact {
    match r {
        Some(e) => Exact::Known(e),
        None => Exact::Overflow,
    }
}

struct Parser<'a> {
    text: &'a str,
    chars: Vec<(usize, char)>,
    pos: usize,
    depth: usize,
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while self
            .chars
            .get(self.pos)
            .is_some_and(|(_, c)| c.is_whitespace())
        {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.skip_ws();
        self.chars.get(self.pos).map(|&(_, c)| c)
    }

    fn unexpected(&self, expected: &str) -> String {
        let found = match self.chars.get(self.pos) {
            Some(&(_, c)) => format!("{c:?} at character {}", self.pos + 1),
            None => "the end".to_string(),
        };
        format!(
            "cannot read angle {:?}: found {found}, expected {expected} (angles are numbers, pi, + - * / and parentheses, e.g. \"pi/2\", \"-pi\", \"2*pi/3\", \"pi/2 + 0.1\")",
            self.text
        )
    }

    fn combine(&self, f: f64, e: Exact) -> Result<Val, String> {
        match e {
            Exact::Known(exact) => Ok(Val { f, exact }),
            Exact::Overflow => Err(too_large(self.text)),
        }
    }

    fn expr(&mut self) -> Result<Val, String> {
        let mut a = self.term()?;
        while let Some(op @ ('+' | '-')) = self.peek() {
            self.pos += 1;
            let b = self.term()?;
            let (f, e) = if op == '+' {
                let e = match (a.exact, b.exact) {
                    (Some((p1, c1)), Some((p2, c2))) => {
                        lift(p1.add(p2).and_then(|p| Some(Some((p, c1.add(c2)?)))))
                    }
                    _ => Exact::Known(None),
                };
                (a.f + b.f, e)
            } else {
                let e = match (a.exact, b.exact) {
                    (Some((p1, c1)), Some((p2, c2))) => {
                        exact(|| Some((p1.add(p2.neg()?)?, c1.add(c2.neg()?)?)))
                    }
                    _ => Exact::Known(None),
                };
                (a.f - b.f, e)
            };
            a = self.combine(f, e)?;
        }
        Ok(a)
    }

    fn term(&mut self) -> Result<Val, String> {
        let mut a = self.unary()?;
        while let Some(op @ ('*' | '/')) = self.peek() {
            self.pos += 1;
            let b = self.unary()?;
            let (f, e) = if op == '*' {
                let e = match (a.exact, b.exact) {
                    // pi * pi is not of the form p*pi + c.
                    (Some((p1, _)), Some((p2, _))) if p1.num != 0 && p2.num != 0 => {
                        Exact::Known(None)
                    }
                    (Some((p1, c1)), Some((p2, c2))) => {
                        exact(|| Some((p1.mul(c2)?.add(p2.mul(c1)?)?, c1.mul(c2)?)))
                    }
                    _ => Exact::Known(None),
                };
                (a.f * b.f, e)
            } else {
                if b.f == 0.0 || b.exact.is_some_and(|(p, c)| p.num == 0 && c.num == 0) {
                    return Err(format!("angle {:?}: division by zero", self.text));
                }
                let e = match (a.exact, b.exact) {
                    (Some((p1, c1)), Some((p2, c2))) if p2.num == 0 => {
                        exact(|| Some((p1.div(c2)?, c1.div(c2)?)))
                    }
                    _ => Exact::Known(None),
                };
                (a.f / b.f, e)
            };
            a = self.combine(f, e)?;
        }
        Ok(a)
    }

    /// Steps past an opening sign or parenthesis, one level deeper; refuses nesting beyond
    /// `MAX_DEPTH` (a recursive parser must not overflow the stack on hostile input).
    fn enter(&mut self) -> Result<(), String> {
        self.pos += 1;
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(format!(
                "angle {:?}: nested deeper than {MAX_DEPTH} levels",
                self.text
            ));
        }
        Ok(())
    }

    fn unary(&mut self) -> Result<Val, String> {
        match self.peek() {
            Some(c @ ('-' | '+')) => {
                self.enter()?;
                let v = self.unary()?;
                self.depth -= 1;
                if c == '+' {
                    return Ok(v);
                }
                let e = match v.exact {
                    Some((p, k)) => exact(|| Some((p.neg()?, k.neg()?))),
                    None => Exact::Known(None),
                };
                self.combine(-v.f, e)
            }
            _ => self.atom(),
        }
    }

    fn atom(&mut self) -> Result<Val, String> {
        match self.peek() {
            Some('(') => {
                self.enter()?;
                let v = self.expr()?;
                if self.peek() != Some(')') {
                    return Err(self.unexpected("')'"));
                }
                self.pos += 1;
                self.depth -= 1;
                Ok(v)
            }
            Some(c) if c.is_ascii_alphabetic() => {
                let start = self.pos;
                while self
                    .chars
                    .get(self.pos)
                    .is_some_and(|(_, c)| c.is_ascii_alphanumeric() || *c == '_')
                {
                    self.pos += 1;
                }
                let word: String = self.chars[start..self.pos].iter().map(|p| p.1).collect();
                if matches!(
                    word.to_ascii_lowercase().as_str(),
                    "nan" | "inf" | "infinity"
                ) {
                    return Err(format!("angle {:?} is not a finite number", self.text));
                }
                if word == "pi" {
                    Ok(Val {
                        f: std::f64::consts::PI,
                        exact: Some((Q { num: 1, den: 1 }, Q::ZERO)),
                    })
                } else {
                    self.pos = start;
                    Err(self.unexpected("a number, pi or '('"))
                }
            }
            Some(c) if c.is_ascii_digit() || c == '.' => self.number(),
            _ => Err(self.unexpected("a number, pi or '('")),
        }
    }

    /// A decimal number (`2`, `0.25`, `.5`, `1e-3`); exact when it has no exponent and its
    /// digits fit a 64-bit integer.
    fn number(&mut self) -> Result<Val, String> {
        let start = self.pos;
        let at = |p: &Self, i: usize| p.chars.get(i).map(|&(_, c)| c);
        while at(self, self.pos).is_some_and(|c| c.is_ascii_digit() || c == '.') {
            self.pos += 1;
        }
        let mantissa_end = self.pos;
        if matches!(at(self, self.pos), Some('e' | 'E')) {
            let mut k = self.pos + 1;
            if matches!(at(self, k), Some('+' | '-')) {
                k += 1;
            }
            if at(self, k).is_some_and(|c| c.is_ascii_digit()) {
                self.pos = k;
                while at(self, self.pos).is_some_and(|c| c.is_ascii_digit()) {
                    self.pos += 1;
                }
            }
        }
        let s: String = self.chars[start..self.pos].iter().map(|p| p.1).collect();
        let Ok(f) = s.parse::<f64>() else {
            self.pos = start;
            return Err(self.unexpected("a number"));
        };
        let m: String = self.chars[start..mantissa_end]
            .iter()
            .map(|p| p.1)
            .collect();
        if mantissa_end == self.pos
            && !m.contains('.')
            && !m.parse::<u64>().is_ok_and(|n| n <= EXACT_MAX)
        {
            // An integer the exact form cannot hold: refused rather than silently inexact.
            return Err(too_large(self.text));
        }
        let exact = if mantissa_end == self.pos {
            let (int, frac) = m.split_once('.').unwrap_or((&m, ""));
            let digits = format!("{int}{frac}");
            match (digits.parse::<i64>(), 10i64.checked_pow(frac.len() as u32)) {
                (Ok(n), Some(d)) => Q::new(n, d).map(|c| (Q::ZERO, c)),
                _ => None,
            }
        } else {
            None
        };
        Ok(Val { f, exact })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn exact_quarters() {
        let a = Angle::parse("pi/2").unwrap();
        assert_eq!(a.quarters, Some(1));
        assert_eq!(a.sin_cos(), (1.0, 0.0));
        assert_eq!(Angle::parse("-pi").unwrap().sin_cos(), (0.0, -1.0));
        assert_eq!(Angle::parse("3*pi/2").unwrap().quarters, Some(3));
        let b = Angle::parse("2*pi/3").unwrap();
        assert_eq!(b.quarters, None);
        assert!((b.rad - 2.0 * PI / 3.0).abs() < 1e-15);
        assert_eq!(Angle::parse("0.25").unwrap().rad, 0.25);
        assert!(Angle::parse("tau").is_err());
        assert!(Angle::parse("pi/0").is_err());
        for bad in [
            "nan",
            "inf",
            "-inf",
            "1e999",
            "4611686018427387904*pi",
            "9223372036854775807*pi",
        ] {
            assert!(Angle::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(
            Angle::parse("-9007199254740992*pi/2").unwrap().quarters,
            Some(-9007199254740992)
        );
        assert!(Angle::parse("9007199254740993*pi/2").is_err());
        // Too many digits to be exact: used as a number.
        assert_eq!(
            Angle::parse("0.12345678901234567").unwrap().rad,
            0.12345678901234567
        );
    }

    #[test]
    fn arithmetic() {
        // Values are what IEEE arithmetic gives for the expression as written.
        let cases: [(&str, f64, Option<i64>); 14] = [
            ("pi/2 + 0.1", PI / 2.0 + 0.1, None),
            ("-pi", -PI, Some(-2)),
            ("2*pi/3", 2.0 * PI / 3.0, None),
            ("pi/-2", PI / -2.0, Some(-1)),
            ("0.5*pi", 0.5 * PI, Some(1)),
            ("pi*0.5", PI * 0.5, Some(1)),
            ("(pi - pi/2) * 3", (PI - PI / 2.0) * 3.0, Some(3)),
            ("-(pi/4 + pi/4)", -(PI / 4.0 + PI / 4.0), Some(-1)),
            ("pi/2 + 0.1 - 0.1", PI / 2.0 + 0.1 - 0.1, Some(1)),
            ("pi/3 + pi/6", PI / 3.0 + PI / 6.0, Some(1)),
            ("1.2345678901", 1.2345678901, None),
            ("1e-3", 1e-3, None),
            ("pi * pi / pi", PI * PI / PI, None),
            ("- - pi", PI, Some(2)),
        ];
        for (text, rad, quarters) in cases {
            let a = Angle::parse(text).unwrap();
            assert_eq!(a.rad, rad, "{text}");
            assert_eq!(a.quarters, quarters, "{text}");
        }
        assert_eq!(Angle::parse("pi/3 + pi/6").unwrap().sin_cos(), (1.0, 0.0));
    }

    #[test]
    fn errors_name_the_place() {
        for (text, part) in [
            ("pi/2x", "'x' at character 5"),
            ("2*", "found the end"),
            ("(pi", "expected ')'"),
            ("pi)", "')' at character 3"),
            ("sin(pi)", "'s' at character 1"),
            ("", "found the end"),
            ("1/(pi-pi)", "division by zero"),
            ("1..2", "'1' at character 1"),
        ] {
            let e = Angle::parse(text).unwrap_err();
            assert!(e.contains(part), "{text}: {e}");
        }
        let deep = format!("{}pi{}", "(".repeat(40), ")".repeat(40));
        assert!(Angle::parse(&deep).unwrap_err().contains("nested deeper"));
        let deep = format!("{}pi", "-".repeat(100_000));
        assert!(Angle::parse(&deep).is_err());
        let ok = format!("{}pi{}", "(".repeat(30), ")".repeat(30));
        assert_eq!(Angle::parse(&ok).unwrap().quarters, Some(2));
    }
}
