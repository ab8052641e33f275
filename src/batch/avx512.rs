//! The AVX-512F build of the batch loops: eight configurations per vector ([`F64x8`]), moved
//! into and out of the generated code's lanes by 8 x 8 transposes (24 shuffles per 64
//! values in; out, 16 and eight inserts of halves as they are loaded) and masked loads and
//! stores (a row of fewer than eight values, a last group of entries), never touching
//! memory beyond the slices.
//!
//! Every function here is `#[target_feature(enable = "avx512f,avx2,fma")]`; `super` runs
//! them only where `Kernel::Avx512.is_available()` holds, and the moves' trait methods only through an
//! [`Avx512`], which only [`run`] makes. As in `avx2.rs`, the loop and the frame's functions
//! are inlined into [`run`], and with them the lane sin/cos (the AVX-512 kernel of
//! `poekin_math`, which gives the AVX2 kernel's bits), so the results are those of the other
//! kernels bit for bit (checked in `super::tests`).

use core::arch::x86_64::*;

use nalgebra::SMatrix;
use simba::simd::AutoSimd;

use super::F64x8;
use super::lanes::{self, Moves, Sink};
use crate::EvalError;

/// Lanes per [`F64x8`].
const L8: usize = 8;

/// The batch loop compiled for AVX-512F, at eight lanes.
#[target_feature(enable = "avx512f,avx2,fma")]
pub(super) fn run<const N: usize, S: Sink>(
    eval: impl Fn(&[F64x8; N]) -> S::Lanes<F64x8>,
    qs: &[[f64; N]],
    out: S,
) -> Result<(), EvalError> {
    lanes::run(Avx512(()), eval, qs, out)
}

/// The moves of [`run`]: made only there, so a value means that the CPU has AVX-512F, AVX2
/// and FMA.
#[derive(Clone, Copy)]
pub(super) struct Avx512(());

impl Moves<L8> for Avx512 {
    type V = F64x8;

    #[inline(always)]
    fn gather<const N: usize>(self, rows: [&[f64; N]; L8]) -> [F64x8; N] {
        // SAFETY: an `Avx512` exists only where the CPU has AVX-512F, AVX2 and FMA.
        unsafe { gather(rows) }
    }

    #[inline(always)]
    fn scatter<const R: usize, const C: usize>(
        self,
        m: &SMatrix<F64x8, R, C>,
        out: &mut [SMatrix<f64, R, C>; L8],
    ) {
        // SAFETY: as in `gather`.
        unsafe { scatter(m, out) }
    }

    #[inline(always)]
    fn prefetch(self, line: *const u8) {
        // SAFETY: SSE is part of x86-64; a prefetch reads nothing and never faults, whatever
        // the address.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(line.cast()) };
    }
}

/// Rows `r[0..8]` to columns: `out[j]` holds `r[0][j], r[1][j], ..., r[7][j]`.
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
fn transpose(r: [__m512d; 8]) -> [__m512d; 8] {
    // Pairs: t[2i] = (r[2i][0] r[2i+1][0] | r[2i][2] r[2i+1][2] | ...), t[2i+1] the odd ones.
    let t = [
        _mm512_unpacklo_pd(r[0], r[1]),
        _mm512_unpackhi_pd(r[0], r[1]),
        _mm512_unpacklo_pd(r[2], r[3]),
        _mm512_unpackhi_pd(r[2], r[3]),
        _mm512_unpacklo_pd(r[4], r[5]),
        _mm512_unpackhi_pd(r[4], r[5]),
        _mm512_unpacklo_pd(r[6], r[7]),
        _mm512_unpackhi_pd(r[6], r[7]),
    ];
    // u0: columns 0 and 4 of rows 0-3; u1: columns 2, 6; u2, u3 the same of rows 4-7
    // (and u4..u7 the odd columns).
    let (u0, u1, u2, u3) = (
        lo(t[0], t[2]),
        hi(t[0], t[2]),
        lo(t[4], t[6]),
        hi(t[4], t[6]),
    );
    let (u4, u5, u6, u7) = (
        lo(t[1], t[3]),
        hi(t[1], t[3]),
        lo(t[5], t[7]),
        hi(t[5], t[7]),
    );
    [
        lo(u0, u2),
        lo(u4, u6),
        lo(u1, u3),
        lo(u5, u7),
        hi(u0, u2),
        hi(u4, u6),
        hi(u1, u3),
        hi(u5, u7),
    ]
}

/// 128-bit lanes 0 and 2 of `a`, then of `b`.
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
fn lo(a: __m512d, b: __m512d) -> __m512d {
    _mm512_shuffle_f64x2::<0x88>(a, b)
}

/// 128-bit lanes 1 and 3 of `a`, then of `b`.
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
fn hi(a: __m512d, b: __m512d) -> __m512d {
    _mm512_shuffle_f64x2::<0xDD>(a, b)
}

/// Rows `r[0..k]` (eight f64 each, in memory; rows `k..8` zero) to columns: `out[j]` holds
/// `r[0][j], ..., r[7][j]`. The first stage joins 256-bit halves as they are loaded
/// (`vinsertf64x4` from memory) instead of shuffling registers, which Intel's published port
/// tables put on a single port for 512-bit shuffles; then a 4 x 4 transpose within each
/// 256-bit half (unpacks and two-source permutes). 16 shuffles per 64 values instead of 24
/// (timed in `docs/benchmarks.md`, "Where the eight-lane FK + Jacobian's time went").
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
fn transpose_from(r: &[F64x8], k: usize) -> [__m512d; 8] {
    // a[i] = (r[i][0..4] | r[i + 4][0..4]), b[i] = (r[i][4..8] | r[i + 4][4..8]).
    let a: [__m512d; 4] =
        std::array::from_fn(|i| join(quarter(r, i, k, 0), quarter(r, i + 4, k, 0)));
    let b: [__m512d; 4] =
        std::array::from_fn(|i| join(quarter(r, i, k, 1), quarter(r, i + 4, k, 1)));
    let (a, b) = (transpose_halves(a), transpose_halves(b));
    [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
}

/// Values `4 h .. 4 h + 4` of row `i` of `r`, zero for a row `i >= k`.
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
fn quarter(r: &[F64x8], i: usize, k: usize, h: usize) -> __m256d {
    debug_assert!(h < 2);
    if i < k {
        // SAFETY: `r[i]` is bounds-checked, and 4 h + 4 <= 8 for the h of 0 or 1 that
        // `transpose_from` passes.
        unsafe { _mm256_loadu_pd(r[i].0.as_ptr().add(4 * h)) }
    } else {
        _mm256_setzero_pd()
    }
}

/// `lo` in the low 256 bits, `hi` in the high.
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
fn join(lo: __m256d, hi: __m256d) -> __m512d {
    _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(lo), hi)
}

/// A 4 x 4 transpose within each 256-bit half of `x`: lane `l < 4` of output `j` is lane `j`
/// of `x[l]`, and lane `4 + l` is lane `4 + j`.
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
fn transpose_halves(x: [__m512d; 4]) -> [__m512d; 4] {
    let t0 = _mm512_unpacklo_pd(x[0], x[1]); // per 128 bits: (x0[2m], x1[2m])
    let t1 = _mm512_unpackhi_pd(x[0], x[1]); // (x0[2m + 1], x1[2m + 1])
    let t2 = _mm512_unpacklo_pd(x[2], x[3]);
    let t3 = _mm512_unpackhi_pd(x[2], x[3]);
    // Output 0 takes 128-bit pieces (t0.0, t2.0 | t0.2, t2.2), output 2 pieces 1 and 3 of the
    // same, outputs 1 and 3 the same of t1 and t3.
    let even = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
    let odd = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
    [
        _mm512_permutex2var_pd(t0, even, t2),
        _mm512_permutex2var_pd(t1, even, t3),
        _mm512_permutex2var_pd(t0, odd, t2),
        _mm512_permutex2var_pd(t1, odd, t3),
    ]
}

/// Mask of the first `n` (at most 8) lanes.
#[inline(always)]
fn first(n: usize) -> __mmask8 {
    ((1u32 << n.min(8)) - 1) as __mmask8
}

/// Joint `j` of the eight configurations `rows` in lane `l` of `q[j]`.
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
fn gather<const N: usize>(rows: [&[f64; N]; L8]) -> [F64x8; N] {
    let mut q = [AutoSimd([0.0; L8]); N];
    let mut j = 0;
    while j < N {
        let m = first(N - j);
        let mut r = [_mm512_setzero_pd(); L8];
        for (v, row) in r.iter_mut().zip(rows) {
            // SAFETY: the mask covers lanes j .. min(j + 8, N) of the row; masked-off lanes
            // are not read, and the unaligned form takes any address.
            *v = unsafe { _mm512_maskz_loadu_pd(m, row.as_ptr().add(j)) };
        }
        let cols = transpose(r);
        for (i, c) in cols.iter().enumerate().take(N - j) {
            // SAFETY: q[j + i].0 is eight f64.
            unsafe { _mm512_storeu_pd(q[j + i].0.as_mut_ptr(), *c) };
        }
        j += L8;
    }
    q
}

/// Lane `l` of `m` to `out[l]`, eight entries (of the column-major storage) per transpose.
#[inline]
#[target_feature(enable = "avx512f,avx2,fma")]
fn scatter<const R: usize, const C: usize>(
    m: &SMatrix<F64x8, R, C>,
    out: &mut [SMatrix<f64, R, C>; L8],
) {
    // As in avx2.rs: the matrix is stored whole and its entries read back from memory
    // (`black_box` on the reference), here so that the transposes load its halves.
    let m = std::hint::black_box(m);
    let src = m.as_slice();
    let mut e = 0;
    while e < R * C {
        let k = (R * C - e).min(L8);
        let lanes = transpose_from(&src[e..], k);
        let mask = first(k);
        for (o, v) in out.iter_mut().zip(lanes) {
            // SAFETY: the mask covers entries e .. e + k < R * C of the output's storage.
            unsafe { _mm512_mask_storeu_pd(o.as_mut_slice().as_mut_ptr().add(e), mask, v) };
        }
        e += L8;
    }
}
