//! [`sin_cos`](crate::sin_cos) of an array, eight lanes per AVX-512F instruction, for CPUs
//! that have it (selected at run time by [`crate::Kernel::selected`]).
//!
//! The algorithm is the AVX2 kernel's (`avx2_fma.rs`, whose module docs give the error
//! analysis): `n = round(x * 2/pi)`, the exact one-FMA step `r1 = x - n * P1`, then
//! `y0 + y1 = r1 - n * (P2 + P3)` with `r1 - y0` exact by Sterbenz's lemma, and fdlibm's
//! polynomials with FMA. What AVX-512 changes is the bookkeeping around it:
//!
//! * eight lanes hold every angle of a generated function with up to eight joint angles (the
//!   classic PSM calls with six), so there is one reduction and one polynomial pass, not two;
//! * an array shorter than eight lanes is loaded and stored with a lane mask (`vmovupd` with
//!   `{k}`), straight from and into the caller's arrays, with no staging buffer and no
//!   access beyond them (a masked-off lane is never read, so it cannot fault);
//! * the lane tests (in range, Sterbenz) are compare-into-mask instructions chained through
//!   the mask operand, and the quadrant's swap and sign flips are masked blends and xors.
//!
//! A lane the fast path cannot take (beyond `2^20 pi/2`, NaN or infinite, or within about
//! `2^-52 |n|` of a multiple of pi/2 but not on it) sends the whole array to the scalar code,
//! as in the AVX2 kernel. The results are those of the AVX2 kernel bit for bit (the same
//! operations in the same order, each correctly rounded); `tests/accuracy.rs` runs the same
//! sweeps through both and checks that too.

use core::arch::x86_64::*;

use crate::avx2_fma::{LIMIT, P1, P2, P3};
use crate::sincos::{C1, C2, C3, C4, C5, C6, INV_PIO2, S1, S2, S3, S4, S5, S6, TO_INT};

/// `(sin, cos, ok)` of eight lanes; `ok` has the bit of each lane the fast path computed
/// (the others the scalar code must redo).
#[inline]
#[target_feature(enable = "avx512f")]
fn eight(x: __m512d) -> (__m512d, __m512d, __mmask8) {
    let k = _mm512_set1_pd;
    let t = _mm512_fmadd_pd(x, k(INV_PIO2), k(TO_INT));
    // The low mantissa bits of t hold n (two's complement) since TO_INT = 1.5 * 2^52.
    let n = _mm512_castpd_si512(t);
    let f = _mm512_sub_pd(t, k(TO_INT));
    let r1 = _mm512_fnmadd_pd(f, k(P1), x); // exact (avx2_fma.rs)
    let y0 = _mm512_fnmadd_pd(f, k(P2), r1);
    let d = _mm512_sub_pd(r1, y0);
    let y1 = _mm512_fnmadd_pd(f, k(P3), _mm512_fnmadd_pd(f, k(P2), d));
    // ok: |x| < LIMIT (false for NaN) and (|d| < |r1|/2 or r1 == 0).
    let in_range = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(_mm512_abs_pd(x), k(LIMIT));
    let sterbenz = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(
        in_range,
        _mm512_abs_pd(d),
        _mm512_mul_pd(_mm512_abs_pd(r1), k(0.5)),
    );
    let on_multiple = _mm512_mask_cmp_pd_mask::<_CMP_EQ_OQ>(in_range, r1, _mm512_setzero_pd());
    let ok = sterbenz | on_multiple;

    let z = _mm512_mul_pd(y0, y0);
    let w = _mm512_mul_pd(z, z);

    // sin(y0 + y1), fdlibm's __kernel_sin.
    let p1 = _mm512_fmadd_pd(z, _mm512_fmadd_pd(z, k(S4), k(S3)), k(S2));
    let p2 = _mm512_fmadd_pd(z, k(S6), k(S5));
    let r = _mm512_fmadd_pd(_mm512_mul_pd(z, w), p2, p1);
    let v = _mm512_mul_pd(z, y0);
    let a = _mm512_fnmadd_pd(v, r, _mm512_mul_pd(k(0.5), y1)); // y1/2 - v r
    let b = _mm512_fmsub_pd(z, a, y1); // z (y1/2 - v r) - y1
    let ks = _mm512_sub_pd(y0, _mm512_fnmadd_pd(v, k(S1), b));

    // cos(y0 + y1), fdlibm's __kernel_cos.
    let q1 = _mm512_fmadd_pd(z, _mm512_fmadd_pd(z, k(C3), k(C2)), k(C1));
    let q2 = _mm512_fmadd_pd(z, _mm512_fmadd_pd(z, k(C6), k(C5)), k(C4));
    let rc = _mm512_fmadd_pd(z, q1, _mm512_mul_pd(_mm512_mul_pd(w, w), q2));
    let hz = _mm512_mul_pd(k(0.5), z);
    let one = k(1.0);
    let wc = _mm512_sub_pd(one, hz);
    // (1 - wc) - hz: the rounding error of 1 - hz, exactly; zlo/2 that of y0^2/2.
    let zlo = _mm512_fmsub_pd(y0, y0, z);
    let e = _mm512_fnmadd_pd(k(0.5), zlo, _mm512_sub_pd(_mm512_sub_pd(one, wc), hz));
    let tail = _mm512_fmsub_pd(z, rc, _mm512_mul_pd(y0, y1));
    let kc = _mm512_add_pd(wc, _mm512_add_pd(e, tail));

    // Quadrant: swap for odd n; sin flips for n = 2, 3 (bit 1), cos for n = 1, 2 (bit 0
    // xor bit 1). Mask registers, so no shifts or sign-bit constants per result.
    let odd = _mm512_test_epi64_mask(n, _mm512_set1_epi64(1));
    let s_neg = _mm512_test_epi64_mask(n, _mm512_set1_epi64(2));
    let c_neg = s_neg ^ odd;
    let sa = _mm512_castpd_si512(_mm512_mask_blend_pd(odd, ks, kc));
    let ca = _mm512_castpd_si512(_mm512_mask_blend_pd(odd, kc, ks));
    let sign = _mm512_set1_epi64(i64::MIN);
    let s = _mm512_mask_xor_epi64(sa, s_neg, sa, sign);
    let c = _mm512_mask_xor_epi64(ca, c_neg, ca, sign);
    (_mm512_castsi512_pd(s), _mm512_castsi512_pd(c), ok)
}

/// Writes `(sin x, cos x)` of every lane through `sp` and `cp`, eight lanes at a time (the last
/// group through a lane mask), and returns whether every lane took the fast path; if not, the
/// caller must redo the array with the scalar code.
///
/// Out-parameters rather than a returned pair: this function cannot be inlined into its
/// caller (compiled without AVX-512), and a returned array would be stored on this frame's
/// stack and then copied into the caller's.
///
/// # Safety
/// The CPU must have AVX-512F; `sp` and `cp` must each be valid for writing `L` f64.
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn sin_cos_into<const L: usize>(
    x: &[f64; L],
    sp: *mut f64,
    cp: *mut f64,
) -> bool {
    // Lanes of a group that the fast path could not take.
    let mut rare: __mmask8 = 0;
    let mut i = 0;
    while i < L {
        let m = (L - i).min(8);
        let lanes = ((1u32 << m) - 1) as __mmask8;
        // SAFETY: lanes i .. i + m lie within x and the L lanes at sp and cp; masked-off lanes
        // are neither read nor written, and the unaligned forms take any address.
        unsafe {
            let v = _mm512_maskz_loadu_pd(lanes, x.as_ptr().add(i));
            let (vs, vc, ok) = eight(v);
            rare |= lanes & !ok;
            _mm512_mask_storeu_pd(sp.add(i), lanes, vs);
            _mm512_mask_storeu_pd(cp.add(i), lanes, vc);
        }
        i += 8;
    }
    rare == 0
}
