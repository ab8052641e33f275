//! [`sin_cos`](crate::sin_cos) of an array, four lanes per AVX2 instruction with FMA, for
//! CPUs that have both (selected at run time by [`crate::Kernel::selected`]).
//!
//! Same kernels as the portable code (fdlibm's polynomials), but FMA shortens the reduction:
//!
//! * `n = round(x * 2/pi)` by one FMA with 1.5 * 2^52;
//! * `r1 = x - n * P1` with `P1` = pi/2 rounded to 53 bits is *exact* in one FMA: for
//!   `|x| >= 1` both `x` and `n * P1` are multiples of 2^-52 and `|r1| < 1` (for
//!   `1/2 <= |x| < 1` both are multiples of 2^-53), so `r1` fits in 53 bits;
//! * `y0 = round(r1 - n * P2)`, `P2` the next 53 bits, and its rounding error
//!   `y1 = ((r1 - y0) - n * P2) - n * P3` (159 bits of pi/2 in all). `r1 - y0` is exact by
//!   Sterbenz's lemma when `|r1 - y0| < |r1| / 2`, or when `r1 = 0`; a lane where neither
//!   holds (within about `2^-52 |n|` of a multiple of pi/2 but not on it) sends the array to
//!   the scalar code, like arguments beyond `2^20 pi/2` and NaN. Random joint angles never
//!   get there; `x = ±pi/2` (the double) has `r1 = 0` and stays here.
//!
//! Then `|y0 - exact remainder| <= ulp(y0)/2`, `y1` carries that error to 2^-106 |y0|, and
//! the polynomials of `sincos.rs` run on `y0 + y1` with FMA (one rounding less per step).
//! The measured error is in `math/README.md`; `tests/accuracy.rs` runs the same sweeps
//! through this kernel as through the portable one.

use core::arch::x86_64::*;

// fdlibm's coefficients are the scalar kernels' own.
use crate::sincos::{C1, C2, C3, C4, C5, C6, INV_PIO2, S1, S2, S3, S4, S5, S6, TO_INT};

/// pi/2 as three doubles (159 bits), from mpmath at 400 bits.
pub(crate) const P1: f64 = f64::from_bits(0x3FF9_21FB_5444_2D18);
pub(crate) const P2: f64 = f64::from_bits(0x3C91_A626_3314_5C07);
pub(crate) const P3: f64 = f64::from_bits(0xB91F_1976_B7ED_8FBC);

/// The scalar code's range (`sincos.rs`): beyond it, Payne–Hanek.
pub(crate) const LIMIT: f64 = f64::from_bits(0x4139_21FB_0000_0000);

/// `vmaskmovpd` masks for the first 0, 1, 2, 3 lanes of a group.
const TAIL_MASKS: [[i64; 4]; 4] = [[0, 0, 0, 0], [-1, 0, 0, 0], [-1, -1, 0, 0], [-1, -1, -1, 0]];

/// `(sin, cos, rare)` of four lanes; `rare` has all bits set in a lane the scalar code must
/// redo.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn four(x: __m256d) -> (__m256d, __m256d, __m256d) {
    let k = _mm256_set1_pd;
    let abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fff_ffff_ffff_ffff));
    let t = _mm256_fmadd_pd(x, k(INV_PIO2), k(TO_INT));
    // The low mantissa bits of t hold n (two's complement) since TO_INT = 1.5 * 2^52.
    let n = _mm256_castpd_si256(t);
    let f = _mm256_sub_pd(t, k(TO_INT));
    let r1 = _mm256_fnmadd_pd(f, k(P1), x); // exact (module docs)
    let y0 = _mm256_fnmadd_pd(f, k(P2), r1);
    let d = _mm256_sub_pd(r1, y0);
    let y1 = _mm256_fnmadd_pd(f, k(P3), _mm256_fnmadd_pd(f, k(P2), d));
    // Rare: not (|d| < |r1|/2 or r1 == 0), or not |x| < LIMIT (also NaN).
    let ar1 = _mm256_and_pd(r1, abs_mask);
    let sterbenz = _mm256_or_pd(
        _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(d, abs_mask), _mm256_mul_pd(ar1, k(0.5))),
        _mm256_cmp_pd::<_CMP_EQ_OQ>(r1, _mm256_setzero_pd()),
    );
    let in_range = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(x, abs_mask), k(LIMIT));
    let ok = _mm256_and_pd(sterbenz, in_range);

    let z = _mm256_mul_pd(y0, y0);
    let w = _mm256_mul_pd(z, z);

    // sin(y0 + y1), fdlibm's __kernel_sin.
    let p1 = _mm256_fmadd_pd(z, _mm256_fmadd_pd(z, k(S4), k(S3)), k(S2));
    let p2 = _mm256_fmadd_pd(z, k(S6), k(S5));
    let r = _mm256_fmadd_pd(_mm256_mul_pd(z, w), p2, p1);
    let v = _mm256_mul_pd(z, y0);
    let a = _mm256_fnmadd_pd(v, r, _mm256_mul_pd(k(0.5), y1)); // y1/2 - v r
    let b = _mm256_fmsub_pd(z, a, y1); // z (y1/2 - v r) - y1
    let ks = _mm256_sub_pd(y0, _mm256_fnmadd_pd(v, k(S1), b));

    // cos(y0 + y1), fdlibm's __kernel_cos.
    let q1 = _mm256_fmadd_pd(z, _mm256_fmadd_pd(z, k(C3), k(C2)), k(C1));
    let q2 = _mm256_fmadd_pd(z, _mm256_fmadd_pd(z, k(C6), k(C5)), k(C4));
    let rc = _mm256_fmadd_pd(z, q1, _mm256_mul_pd(_mm256_mul_pd(w, w), q2));
    let hz = _mm256_mul_pd(k(0.5), z);
    let one = k(1.0);
    let wc = _mm256_sub_pd(one, hz);
    // (1 - wc) - hz: the rounding error of 1 - hz, exactly; zlo/2 that of y0^2/2.
    let zlo = _mm256_fmsub_pd(y0, y0, z);
    let e = _mm256_fnmadd_pd(k(0.5), zlo, _mm256_sub_pd(_mm256_sub_pd(one, wc), hz));
    let tail = _mm256_fmsub_pd(z, rc, _mm256_mul_pd(y0, y1));
    let kc = _mm256_add_pd(wc, _mm256_add_pd(e, tail));

    // Quadrant: swap for odd n (blendv reads the sign bit), then the signs.
    let odd = _mm256_castsi256_pd(_mm256_slli_epi64::<63>(n));
    let sa = _mm256_blendv_pd(ks, kc, odd);
    let ca = _mm256_blendv_pd(kc, ks, odd);
    let two = _mm256_set1_epi64x(2);
    let s_sign = _mm256_slli_epi64::<62>(_mm256_and_si256(n, two));
    let c_sign = _mm256_slli_epi64::<62>(_mm256_and_si256(
        _mm256_add_epi64(n, _mm256_set1_epi64x(1)),
        two,
    ));
    let s = _mm256_xor_pd(sa, _mm256_castsi256_pd(s_sign));
    let c = _mm256_xor_pd(ca, _mm256_castsi256_pd(c_sign));
    (s, c, ok)
}

/// Writes `(sin x, cos x)` of every lane through `sp` and `cp`, four lanes at a time, and returns
/// whether every lane took the fast path; if not, the caller must redo the array with the
/// scalar code.
///
/// Full groups are loaded and stored in place; a last group of one to three lanes goes
/// through `vmaskmovpd` (masked-off lanes are neither read nor written, so nothing beyond the
/// arrays is touched and no staging buffer is copied). Out-parameters rather than a returned
/// pair: this function cannot be inlined into its caller (compiled without AVX2), and a
/// returned array would be stored on this frame's stack and then copied into the caller's.
///
/// # Safety
/// The CPU must have AVX2 and FMA; `sp` and `cp` must each be valid for writing `L` f64.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn sin_cos_into<const L: usize>(
    x: &[f64; L],
    sp: *mut f64,
    cp: *mut f64,
) -> bool {
    let mut ok = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    // SAFETY (both blocks): the lanes accessed lie within x and the L lanes at sp and cp;
    // vmaskmovpd neither reads nor writes the lanes its mask clears; the unaligned forms
    // take any address.
    for g in 0..L / 4 {
        unsafe {
            let (vs, vc, vok) = four(_mm256_loadu_pd(x.as_ptr().add(4 * g)));
            ok = _mm256_and_pd(ok, vok);
            _mm256_storeu_pd(sp.add(4 * g), vs);
            _mm256_storeu_pd(cp.add(4 * g), vc);
        }
    }
    if !L.is_multiple_of(4) {
        let i = L / 4 * 4;
        // Lanes 0 .. L % 4 of the last group (the sign bit selects).
        unsafe {
            let mask = _mm256_loadu_si256(TAIL_MASKS[L % 4].as_ptr().cast());
            // Masked-off lanes load as 0, an ordinary argument.
            let (vs, vc, vok) = four(_mm256_maskload_pd(x.as_ptr().add(i), mask));
            ok = _mm256_and_pd(ok, vok);
            _mm256_maskstore_pd(sp.add(i), mask, vs);
            _mm256_maskstore_pd(cp.add(i), mask, vc);
        }
    }
    // All four sign bits of ok set: every lane is ordinary.
    _mm256_movemask_pd(ok) == 0b1111
}
