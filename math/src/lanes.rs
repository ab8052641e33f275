//! [`sin_cos`](crate::sin_cos) over an array of lanes, written without per-lane branches so
//! that the compiler vectorises it (AVX2 when the caller is compiled for it, SSE2 otherwise).
//!
//! The scalar code branches on whether the reduction cancels; here every lane takes the
//! second Cody–Waite round (118 bits of pi/2, with the rounding error of its subtraction
//! kept), which is at least as accurate as the first alone. A lane within `2^-48 |x|` of a
//! multiple of pi/2 (fdlibm's third round), out of range, or NaN sends the whole array to the
//! scalar code; among random arguments that happens with probability about 2^-40.

use crate::sincos::{INV_PIO2, PIO2_1, PIO2_2, PIO2_2T, TO_INT, k_cos, k_sin, sin_cos_outside};

/// `2^20 * pi/2` rounded down to its upper word: the scalar code's range.
const LIMIT: f64 = f64::from_bits(0x4139_21FB_0000_0000);
/// 2^-48: a remainder below `2^-48 |x|` needs the third round.
const CANCEL: f64 = f64::from_bits(0x3CF0_0000_0000_0000);

/// `(sin x, cos x)` of every lane, each within 1 ulp (the bound of [`crate::sin_cos`]).
#[inline(always)]
pub fn sin_cos_lanes<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    if !sin_cos_lanes_into(&x, &mut s, &mut c) {
        return scalar(x);
    }
    (s, c)
}

/// The body of [`sin_cos_lanes`]: writes every lane of `s` and `c` and returns whether all
/// of them are ordinary (if not, the caller redoes the array with [`scalar`]). Out-parameters
/// so that `sin_cos_array` can have every kernel write into one object (`dispatch.rs`).
#[inline(always)]
pub(crate) fn sin_cos_lanes_into<const L: usize>(
    x: &[f64; L],
    s: &mut [f64; L],
    c: &mut [f64; L],
) -> bool {
    let mut rare = false;
    for l in 0..L {
        let x = x[l];
        let t = x * INV_PIO2 + TO_INT;
        // The low mantissa bits of t hold n (two's complement) since TO_INT = 1.5 * 2^52.
        let n = t.to_bits();
        let f = t - TO_INT;
        let r = x - f * PIO2_1;
        let w = f * PIO2_2;
        let r2 = r - w;
        let w2 = f * PIO2_2T - ((r - r2) - w);
        let y0 = r2 - w2;
        let y1 = (r2 - y0) - w2;
        rare |= (x.abs() >= LIMIT) | x.is_nan() | (y0.abs() < x.abs() * CANCEL);
        let ks = k_sin(y0, y1);
        let kc = k_cos(y0, y1);
        let odd = n & 1 != 0;
        let (a, b) = if odd { (kc, ks) } else { (ks, kc) };
        s[l] = if n & 2 != 0 { -a } else { a };
        c[l] = if n.wrapping_add(1) & 2 != 0 { -b } else { b };
    }
    !rare
}

/// Every lane through the scalar code (rare lanes of the vector kernels).
#[cold]
#[inline(never)]
pub(crate) fn scalar<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    let sc = x.map(|x| {
        if x.abs() < LIMIT {
            crate::sin_cos(x)
        } else {
            sin_cos_outside(x)
        }
    });
    (sc.map(|v| v.0), sc.map(|v| v.1))
}
