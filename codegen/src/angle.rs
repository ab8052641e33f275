//! Angles as written in a spec: a number of radians or an exact expression such as `"pi/2"`.
//!
//! DH tables are full of right angles. `cos(f64::FRAC_PI_2)` is `6.1e-17`, not 0, which would
//! leave near-zero noise in derived screws and defeat constant folding in generated code, so
//! multiples of pi/2 written as expressions keep exact sines and cosines.

use std::f64::consts::PI;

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

    /// Parses `pi`, `-pi/2`, `3*pi/4`, `2 * pi / 3`, or a plain number of radians. Rejects
    /// anything else, non-finite numbers (`"nan"`, `"inf"`, `"1e999"`) and multiples `k` too
    /// large to compute with (`|2k|` must fit in an `i64`).
    pub fn parse(text: &str) -> Result<Angle, String> {
        let s: String = text.chars().filter(|c| !c.is_whitespace()).collect();
        if let Ok(x) = s.parse::<f64>() {
            if !x.is_finite() {
                return Err(format!("angle {text:?} is not a finite number"));
            }
            return Ok(Angle::from_rad(x));
        }
        let bad = || {
            format!(
                "cannot read angle {text:?}: expected a number or k*pi/n, e.g. \"pi/2\", \"-pi\", \"3*pi/4\""
            )
        };
        let (sign, rest) = match s.strip_prefix('-') {
            Some(r) => (-1i64, r),
            None => (1, s.strip_prefix('+').unwrap_or(&s)),
        };
        let (num, den) = match rest.split_once('/') {
            Some((a, b)) => (a, b.parse::<i64>().map_err(|_| bad())?),
            None => (rest, 1),
        };
        let k = match num {
            "pi" => 1,
            _ => num
                .strip_suffix("*pi")
                .and_then(|k| k.parse::<i64>().ok())
                .ok_or_else(bad)?,
        };
        if den <= 0 {
            return Err(bad());
        }
        let (Some(k), Some(two_k)) = (
            sign.checked_mul(k),
            sign.checked_mul(k).and_then(|k| k.checked_mul(2)),
        ) else {
            return Err(format!("angle {text:?}: the multiple of pi is too large"));
        };
        let rad = PI * k as f64 / den as f64;
        let quarters = if two_k % den == 0 {
            Some(two_k / den)
        } else {
            None
        };
        Ok(Angle { rad, quarters })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(Angle::parse("pi/-2").is_err());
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
            Angle::parse("-4611686018427387903*pi/2").unwrap().quarters,
            Some(-4611686018427387903)
        );
    }
}
