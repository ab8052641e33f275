//! The AVX-512F build of the batch loops: eight configurations per vector ([`F64x8`]), moved
//! into and out of the generated code's lanes by 8 x 8 transposes (24 shuffles per 64
//! values) and masked loads and stores (a row of fewer than eight values, a last group of
//! entries), never touching memory beyond the slices.
//!
//! Every function here is `#[target_feature(enable = "avx512f,avx2,fma")]`; the callers in
//! `super` run them only where `super::avx512()` holds. As in `avx2.rs`, the frame's
//! functions are inlined into the loops, and with them the lane sin/cos (the AVX-512 kernel
//! of `poekin_math`, which gives the AVX2 kernel's bits), so the results are those of the
//! other kernels bit for bit (checked in `super::tests`).

use core::arch::x86_64::*;

use nalgebra::{Matrix4, SMatrix};
use simba::simd::AutoSimd;

use super::F64x8;
use crate::EvalError;

/// Lanes per [`F64x8`].
const L8: usize = 8;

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
    // As in avx2.rs: the lanes stored whole, then read back (see the comment there).
    let m = std::hint::black_box(m);
    let src = m.as_slice();
    let mut e = 0;
    while e < R * C {
        let k = (R * C - e).min(L8);
        let mut rows = [_mm512_setzero_pd(); L8];
        for (i, r) in rows.iter_mut().enumerate().take(k) {
            // SAFETY: src[e + i].0 is eight f64.
            *r = unsafe { _mm512_loadu_pd(src[e + i].0.as_ptr()) };
        }
        let lanes = transpose(rows);
        let mask = first(k);
        for (o, v) in out.iter_mut().zip(lanes) {
            // SAFETY: the mask covers entries e .. e + k < R * C of the output's storage.
            unsafe { _mm512_mask_storeu_pd(o.as_mut_slice().as_mut_ptr().add(e), mask, v) };
        }
        e += L8;
    }
}

/// The eight rows of a chunk of `1..=8` configurations, the last repeated to fill it.
#[inline(always)]
fn rows<const N: usize>(q: &[[f64; N]]) -> [&[f64; N]; L8] {
    let last = q.len() - 1;
    std::array::from_fn(|l| &q[l.min(last)])
}

/// `super::fk_batch` at eight lanes: the input check, then `poses[k]` for `qs[k]`.
#[target_feature(enable = "avx512f,avx2,fma")]
pub(super) fn fk_batch<const N: usize>(
    fk: impl Fn(&[F64x8; N]) -> Matrix4<F64x8>,
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
) -> Result<(), EvalError> {
    super::check(qs, &[poses.len()])?;
    let mut q8 = qs.chunks_exact(L8);
    let mut t8 = poses.chunks_exact_mut(L8);
    for (q, t) in (&mut q8).zip(&mut t8) {
        let t: &mut [Matrix4<f64>; L8] = t.try_into().expect("chunks of 8");
        scatter(&fk(&gather(rows(q))), t);
    }
    // The short last chunk, padded with copies of its last configuration.
    let (q, t) = (q8.remainder(), t8.into_remainder());
    if !q.is_empty() {
        let mut tt = [Matrix4::zeros(); L8];
        scatter(&fk(&gather(rows(q))), &mut tt);
        t.copy_from_slice(&tt[..t.len()]);
    }
    Ok(())
}

/// `super::fk_jacobian_batch` at eight lanes: the input check, then poses and Jacobians.
#[target_feature(enable = "avx512f,avx2,fma")]
pub(super) fn fk_jacobian_batch<const N: usize>(
    fk_jacobian: impl Fn(&[F64x8; N]) -> (Matrix4<F64x8>, SMatrix<F64x8, 6, N>),
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
    jacobians: &mut [SMatrix<f64, 6, N>],
) -> Result<(), EvalError> {
    super::check(qs, &[poses.len(), jacobians.len()])?;
    let mut q8 = qs.chunks_exact(L8);
    let mut t8 = poses.chunks_exact_mut(L8);
    let mut j8 = jacobians.chunks_exact_mut(L8);
    for ((q, t), j) in (&mut q8).zip(&mut t8).zip(&mut j8) {
        let t: &mut [Matrix4<f64>; L8] = t.try_into().expect("chunks of 8");
        let j: &mut [SMatrix<f64, 6, N>; L8] = j.try_into().expect("chunks of 8");
        let (tl, jl) = fk_jacobian(&gather(rows(q)));
        scatter(&tl, t);
        scatter(&jl, j);
    }
    let (q, t, j) = (q8.remainder(), t8.into_remainder(), j8.into_remainder());
    if !q.is_empty() {
        let mut tt = [Matrix4::zeros(); L8];
        let mut jj = [SMatrix::zeros(); L8];
        let (tl, jl) = fk_jacobian(&gather(rows(q)));
        scatter(&tl, &mut tt);
        scatter(&jl, &mut jj);
        t.copy_from_slice(&tt[..t.len()]);
        j.copy_from_slice(&jj[..j.len()]);
    }
    Ok(())
}
