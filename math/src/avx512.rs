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

use crate::lanes::Row;

use crate::avx2_fma::LIMIT;
use crate::fma_body::fma_sin_cos_body;

/// `(sin, cos, ok)` of eight lanes; `ok` has the bit of each lane the fast path computed
/// (the others the scalar code must redo).
#[inline]
#[target_feature(enable = "avx512f")]
fn eight(x: __m512d) -> (__m512d, __m512d, __mmask8) {
    let (t, r1, d, ks, kc) = fma_sin_cos_body!(x;
        set1 = _mm512_set1_pd, mul = _mm512_mul_pd, add = _mm512_add_pd, sub = _mm512_sub_pd,
        fmadd = _mm512_fmadd_pd, fnmadd = _mm512_fnmadd_pd, fmsub = _mm512_fmsub_pd);
    // The low mantissa bits of t hold n (two's complement) since TO_INT = 1.5 * 2^52.
    let n = _mm512_castpd_si512(t);
    // ok: |x| < LIMIT (false for NaN) and (|d| < |r1|/2 or r1 == 0).
    let in_range = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(_mm512_abs_pd(x), _mm512_set1_pd(LIMIT));
    let sterbenz = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(
        in_range,
        _mm512_abs_pd(d),
        _mm512_mul_pd(_mm512_abs_pd(r1), _mm512_set1_pd(0.5)),
    );
    let on_multiple = _mm512_mask_cmp_pd_mask::<_CMP_EQ_OQ>(in_range, r1, _mm512_setzero_pd());
    let ok = sterbenz | on_multiple;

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
    // SAFETY: the caller's contract.
    unsafe { row_into(x, sp, cp) == 0 }
}

/// [`sin_cos_into`] of every vector of `x` into the same vector at `sp` and `cp`, with one
/// test of the lanes at the end: the lane type's kernel (`SinCos for AutoSimd<[f64; L]>`),
/// `#[inline]` so that a caller compiled for AVX-512F (`poekin::batch`'s AVX-512 loop) runs
/// it inline.
///
/// # Safety
/// The CPU must have AVX-512F; `sp` and `cp` must each be valid for writing `M` vectors.
#[inline]
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn sin_cos_rows<const L: usize, const M: usize>(
    x: &[Row<L>; M],
    sp: *mut Row<L>,
    cp: *mut Row<L>,
) -> bool {
    let mut rare: __mmask8 = 0;
    for (m, x) in x.iter().enumerate() {
        // SAFETY: the CPU has AVX-512F, and vector m lies within the M at sp and cp (the
        // caller's contract); a vector's lanes are its only field.
        unsafe {
            let (s, c) = (
                std::ptr::addr_of_mut!((*sp.add(m)).0).cast::<f64>(),
                std::ptr::addr_of_mut!((*cp.add(m)).0).cast::<f64>(),
            );
            rare |= row_into(&x.0, s, c);
        }
    }
    rare == 0
}

/// The lanes of `x` through [`eight`] into `sp` and `cp`; returns the lanes (of any group)
/// that the fast path could not take.
///
/// # Safety
/// The CPU must have AVX-512F; `sp` and `cp` must each be valid for writing `L` f64.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn row_into<const L: usize>(x: &[f64; L], sp: *mut f64, cp: *mut f64) -> __mmask8 {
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
    rare
}
