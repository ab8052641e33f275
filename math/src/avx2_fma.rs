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

use crate::lanes::Row;

use crate::fma_body::fma_sin_cos_body;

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
    let (t, r1, d, ks, kc) = fma_sin_cos_body!(x;
        set1 = _mm256_set1_pd, mul = _mm256_mul_pd, add = _mm256_add_pd, sub = _mm256_sub_pd,
        fmadd = _mm256_fmadd_pd, fnmadd = _mm256_fnmadd_pd, fmsub = _mm256_fmsub_pd);
    // The low mantissa bits of t hold n (two's complement) since TO_INT = 1.5 * 2^52.
    let n = _mm256_castpd_si256(t);
    // Rare: not (|d| < |r1|/2 or r1 == 0), or not |x| < LIMIT (also NaN).
    let abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fff_ffff_ffff_ffff));
    let ar1 = _mm256_and_pd(r1, abs_mask);
    let sterbenz = _mm256_or_pd(
        _mm256_cmp_pd::<_CMP_LT_OQ>(
            _mm256_and_pd(d, abs_mask),
            _mm256_mul_pd(ar1, _mm256_set1_pd(0.5)),
        ),
        _mm256_cmp_pd::<_CMP_EQ_OQ>(r1, _mm256_setzero_pd()),
    );
    let in_range = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(x, abs_mask), _mm256_set1_pd(LIMIT));
    let ok = _mm256_and_pd(sterbenz, in_range);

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
    // SAFETY: the caller's contract.
    unsafe { row_into(x, sp, cp, &mut ok) };
    // All four sign bits of ok set: every lane is ordinary.
    _mm256_movemask_pd(ok) == 0b1111
}

/// [`sin_cos_into`] of every vector of `x` into the same vector at `sp` and `cp`, with one
/// test of the lanes at the end. This is the lane type's kernel (`SinCos for
/// AutoSimd<[f64; L]>`, the vectors being the angles of one generated function):
/// `#[inline]`, so that a caller compiled for AVX2 and FMA (`poekin::batch`'s AVX2 loop)
/// runs it inline instead of through a call.
///
/// # Safety
/// The CPU must have AVX2 and FMA; `sp` and `cp` must each be valid for writing `M` vectors.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn sin_cos_rows<const L: usize, const M: usize>(
    x: &[Row<L>; M],
    sp: *mut Row<L>,
    cp: *mut Row<L>,
) -> bool {
    let mut ok = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    for (m, x) in x.iter().enumerate() {
        // SAFETY: the CPU has AVX2 and FMA, and vector m lies within the M at sp and cp (the
        // caller's contract); a vector's lanes are its only field.
        unsafe {
            let (s, c) = (
                std::ptr::addr_of_mut!((*sp.add(m)).0).cast::<f64>(),
                std::ptr::addr_of_mut!((*cp.add(m)).0).cast::<f64>(),
            );
            row_into(&x.0, s, c, &mut ok);
        }
    }
    _mm256_movemask_pd(ok) == 0b1111
}

/// The lanes of `x` through [`four`] into `sp` and `cp`; clears the sign bit of `ok` in each
/// position where a lane was not ordinary.
///
/// # Safety
/// The CPU must have AVX2 and FMA; `sp` and `cp` must each be valid for writing `L` f64.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn row_into<const L: usize>(x: &[f64; L], sp: *mut f64, cp: *mut f64, ok: &mut __m256d) {
    // SAFETY (both blocks): the lanes accessed lie within x and the L lanes at sp and cp;
    // vmaskmovpd neither reads nor writes the lanes its mask clears; the unaligned forms
    // take any address.
    for g in 0..L / 4 {
        unsafe {
            let (vs, vc, vok) = four(_mm256_loadu_pd(x.as_ptr().add(4 * g)));
            *ok = _mm256_and_pd(*ok, vok);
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
            *ok = _mm256_and_pd(*ok, vok);
            _mm256_maskstore_pd(sp.add(i), mask, vs);
            _mm256_maskstore_pd(cp.add(i), mask, vc);
        }
    }
}

/// `(sin, cos)` of up to eight angles passed in registers (`x0`..`x7`; `L` of them count,
/// the rest are zeros), into `*p` as whole vectors; `false` if a lane needs the scalar code.
///
/// Why not [`sin_cos_into`] for short arrays: the generated code builds its angle array with
/// scalar and 128-bit stores, and a 256-bit load of those, or a masked one, cannot be
/// forwarded from them, so it waits for the stores to reach the cache; the caller's loads of
/// a masked store's lanes wait likewise. Generated kinematics is one chain of dependent work
/// per call, so those waits are its latency. Here the angles arrive in `xmm0`..`xmm7` (f64
/// arguments of a non-inlined call) and are joined by shuffles; the results leave in full
/// aligned 256-bit stores, from which single-lane loads are forwarded.
///
/// # Safety
/// The CPU must have AVX2 and FMA; `p` must be valid for writing a `Short`.
#[allow(clippy::too_many_arguments)] // one register per angle is the point
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn sin_cos_regs<const L: usize>(
    x0: f64,
    x1: f64,
    x2: f64,
    x3: f64,
    x4: f64,
    x5: f64,
    x6: f64,
    x7: f64,
    p: *mut crate::dispatch::Short,
) -> bool {
    // SAFETY: in bounds of `*p`, 32-byte aligned (Short's alignment and field offsets).
    let (sp, cp) = unsafe {
        (
            std::ptr::addr_of_mut!((*p).s).cast::<f64>(),
            std::ptr::addr_of_mut!((*p).c).cast::<f64>(),
        )
    };
    let (s, c, ok) = four(_mm256_set_pd(x3, x2, x1, x0));
    // SAFETY: four lanes within each array of `*p`, aligned.
    unsafe {
        _mm256_store_pd(sp, s);
        _mm256_store_pd(cp, c);
    }
    let mut all = _mm256_movemask_pd(ok) == 0b1111;
    if L > 4 {
        let (s, c, ok) = four(_mm256_set_pd(x7, x6, x5, x4));
        // SAFETY: lanes 4..8 of each array of `*p`, aligned.
        unsafe {
            _mm256_store_pd(sp.add(4), s);
            _mm256_store_pd(cp.add(4), c);
        }
        all &= _mm256_movemask_pd(ok) == 0b1111;
    }
    all
}
