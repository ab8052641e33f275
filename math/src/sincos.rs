//! Fused sine and cosine: one Cody–Waite reduction by pi/2 shared by both results, then the
//! fdlibm polynomial kernels on the reduced argument as a double-double `y0 + y1`.
//!
//! The algorithm and the minimax coefficients are those of fdlibm (`e_rem_pio2.c`,
//! `k_sin.c`, `k_cos.c`, Sun Microsystems 1993: "Permission to use, copy, modify, and
//! distribute this software is freely granted, provided that this notice is preserved."),
//! as kept in musl; the code here is written for this crate, branch-light so that five
//! calls of the generated kinematics overlap in the pipeline.
//!
//! * `|x| < 2^20 * pi/2` (about 1.65e6 rad): `n = round(x * 2/pi)`, `x - n * pi/2` with pi/2
//!   in three 33-bit pieces plus tails (85 bits, refined to 118 and 151 bits when the
//!   subtraction cancels, i.e. `x` near a multiple of pi/2), then the kernels.
//! * larger finite arguments: a Payne–Hanek reduction (`reduce_large.rs`) with 1280 bits of
//!   2/pi, so every argument up to `f64::MAX` is reduced to 2^-66 relative; infinities and
//!   NaN give NaN. Kinematics never get there.
//!
//! Accuracy, measured by `tests/accuracy.rs` against a double-double reference and an MPFR
//! table (mpmath, 200 bits): see the numbers in [`sin_cos`].

/// 2/pi rounded to f64.
pub(crate) const INV_PIO2: f64 = f64::from_bits(0x3FE4_5F30_6DC9_C883);
/// First 33 bits of pi/2: `n * PIO2_1` is exact for `|n| < 2^20`.
pub(crate) const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
/// pi/2 - PIO2_1, rounded.
const PIO2_1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
/// Next 33 bits of pi/2.
pub(crate) const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
/// pi/2 - PIO2_1 - PIO2_2, rounded.
pub(crate) const PIO2_2T: f64 = f64::from_bits(0x3BA3_198A_2E03_7073);
/// Next 33 bits of pi/2.
const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
/// pi/2 - PIO2_1 - PIO2_2 - PIO2_3, rounded.
const PIO2_3T: f64 = f64::from_bits(0x397B_839A_2520_49C1);
/// 1.5 * 2^52: adding and subtracting it rounds to the nearest integer (ties to even) without
/// SSE4.1's `roundsd`, which a baseline x86-64 build lacks.
pub(crate) const TO_INT: f64 = 1.5 / f64::EPSILON;

// sin(x) ~ x + S1 x^3 + ... + S6 x^13 on [-pi/4, pi/4] (fdlibm k_sin.c, error < 2^-58.3).
pub(crate) const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
pub(crate) const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
pub(crate) const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
pub(crate) const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
pub(crate) const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
pub(crate) const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);

// cos(x) ~ 1 - x^2/2 + C1 x^4 + ... + C6 x^14 on [-pi/4, pi/4] (fdlibm k_cos.c, error < 2^-58).
pub(crate) const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
pub(crate) const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
pub(crate) const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
pub(crate) const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
pub(crate) const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
pub(crate) const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);

/// Upper 32 bits of `|x|` below which the Cody–Waite reduction is exact: `2^20 * pi/2`.
const MEDIUM_LIMIT: u32 = 0x4139_21FB;

/// sin(y0 + y1) for `|y0 + y1| <= pi/4 + 2^-30`, `|y1| <= ulp(y0) / 2`.
#[inline(always)]
pub(crate) fn k_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    // The tail's first-order term y * cos(x) ~ y - z y / 2 is added in, not dropped.
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// cos(y0 + y1) on the same domain as [`k_sin`].
#[inline(always)]
pub(crate) fn k_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    // (1 - w) - hz recovers the rounding error of 1 - hz exactly.
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// `x = n * pi/2 + y0 + y1` for `|x| < 2^20 * pi/2`; `ix` is the upper word of `|x|`.
#[inline(always)]
fn rem_pio2_medium(x: f64, ix: u32) -> (i32, f64, f64) {
    let f = x * INV_PIO2 + TO_INT - TO_INT;
    let n = f as i32;
    let mut r = x - f * PIO2_1; // exact: n * PIO2_1 has at most 53 bits and is close to x
    let mut w = f * PIO2_1T;
    let mut y0 = r - w;
    let ex = (ix >> 20) as i32;
    let ey = ((y0.to_bits() >> 52) & 0x7ff) as i32;
    if ex - ey > 16 {
        // x is within 2^-16 |x| of a multiple of pi/2: 85 bits of pi/2 are not enough.
        let t = r;
        w = f * PIO2_2;
        r = t - w;
        w = f * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        let ey = ((y0.to_bits() >> 52) & 0x7ff) as i32;
        if ex - ey > 49 {
            let t = r;
            w = f * PIO2_3;
            r = t - w;
            w = f * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    (n, y0, y1)
}

/// Arguments beyond the Cody–Waite range (Payne–Hanek), infinities and NaN.
#[cold]
#[inline(never)]
pub(crate) fn sin_cos_outside(x: f64) -> (f64, f64) {
    if !x.is_finite() {
        return (f64::NAN, f64::NAN);
    }
    let (n, y0, y1) = crate::reduce_large::rem_pio2_large(x);
    quadrant(n, k_sin(y0, y1), k_cos(y0, y1))
}

/// `(sin, cos)` of `n * pi/2 + y` from `sin y`, `cos y`: swap for odd `n`, then flip signs.
/// Bit masks, not a `match`: the quadrant of a random joint angle is unpredictable, and a
/// mispredicted branch would cost as much as the polynomials.
#[inline(always)]
fn quadrant(n: i32, s: f64, c: f64) -> (f64, f64) {
    let n = n as u64;
    let swap = (n & 1).wrapping_neg();
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let a = (sb & !swap) | (cb & swap);
    let b = (cb & !swap) | (sb & swap);
    // sin flips in quadrants 2 and 3, cos in 1 and 2.
    let sin_sign = (n & 2) << 62;
    let cos_sign = (n.wrapping_add(1) & 2) << 62;
    (f64::from_bits(a ^ sin_sign), f64::from_bits(b ^ cos_sign))
}

/// `(sin x, cos x)` for `x` in radians, with one shared range reduction.
///
/// Every result is within 1 ulp of the correctly rounded value: the worst error measured by
/// this crate's tests (10^8 arguments against a double-double reference, plus a table of
/// hard cases from MPFR at 200 bits) is given in `math/README.md`. `sin_cos(±0) = (±0, 1)`;
/// infinities and NaN give NaN; arguments of magnitude above `2^20 * pi/2` (about 1.65e6)
/// take a slower (out-of-line) Payne–Hanek reduction.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ix = (x.to_bits() >> 32) as u32 & 0x7fff_ffff;
    if ix >= MEDIUM_LIMIT {
        return sin_cos_outside(x);
    }
    // |x| <= pi/4 gives n = 0, y0 = x, y1 = 0 (exactly; also for ±0 and subnormals).
    let (n, y0, y1) = rem_pio2_medium(x, ix);
    quadrant(n, k_sin(y0, y1), k_cos(y0, y1))
}

/// `(sin x, cos x)` in f32: [`sin_cos`] of the exact f64 widening, rounded once to f32, so
/// the error is at most 0.5 ulp plus 2^-29 ulp (within 1 ulp for every argument).
#[inline]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    let (s, c) = sin_cos(f64::from(x));
    (s as f32, c as f32)
}
