//! The AVX2 + FMA build of the batch loops, with the lanes moved in and out of the
//! generated code's `[F64x4]` values by 4 x 4 transposes (four unpacks and four 128-bit
//! permutes per 16 values) instead of one scalar move per value and lane.
//!
//! Every function here is `#[target_feature(enable = "avx2,fma")]`; `super` runs them only
//! where `super::avx2_fma()` holds, and the moves' trait methods only through an [`Avx2`],
//! which only [`run`] makes. The loop (`super::lanes::run`) and the closure of a frame
//! function (and with it the generated code, the lane sin/cos and the lane arithmetic, all
//! `#[inline(always)]`) are inlined into [`run`], so they are compiled for AVX2 too. Only
//! moves change against the portable loop, not one arithmetic operation, so both give the
//! same bits (checked in `super::tests`).

use core::arch::x86_64::*;

use nalgebra::SMatrix;
use simba::simd::AutoSimd;

use super::lanes::{self, Moves, Sink};
use super::{F64x4, LANES};
use crate::EvalError;

/// The batch loop compiled for AVX2 and FMA, at four lanes.
#[target_feature(enable = "avx2,fma")]
pub(super) fn run<const N: usize, S: Sink>(
    eval: impl Fn(&[F64x4; N]) -> S::Lanes<F64x4>,
    qs: &[[f64; N]],
    out: S,
) -> Result<(), EvalError> {
    lanes::run(Avx2(()), eval, qs, out)
}

/// The moves of [`run`]: made only there, so a value means that the CPU has AVX2 and FMA.
#[derive(Clone, Copy)]
pub(super) struct Avx2(());

impl Moves<LANES> for Avx2 {
    type V = F64x4;

    #[inline(always)]
    fn gather<const N: usize>(self, rows: [&[f64; N]; LANES]) -> [F64x4; N] {
        // SAFETY: an `Avx2` exists only where the CPU has AVX2 and FMA (see the type).
        unsafe { gather(rows) }
    }

    #[inline(always)]
    fn scatter<const R: usize, const C: usize>(
        self,
        m: &SMatrix<F64x4, R, C>,
        out: &mut [SMatrix<f64, R, C>; LANES],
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

/// Rows `a, b, c, d` to columns: `[a0 b0 c0 d0], [a1 b1 c1 d1], ...`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn transpose(a: __m256d, b: __m256d, c: __m256d, d: __m256d) -> [__m256d; 4] {
    let ab_lo = _mm256_unpacklo_pd(a, b); // a0 b0 a2 b2
    let ab_hi = _mm256_unpackhi_pd(a, b); // a1 b1 a3 b3
    let cd_lo = _mm256_unpacklo_pd(c, d); // c0 d0 c2 d2
    let cd_hi = _mm256_unpackhi_pd(c, d); // c1 d1 c3 d3
    [
        _mm256_permute2f128_pd::<0x20>(ab_lo, cd_lo),
        _mm256_permute2f128_pd::<0x20>(ab_hi, cd_hi),
        _mm256_permute2f128_pd::<0x31>(ab_lo, cd_lo),
        _mm256_permute2f128_pd::<0x31>(ab_hi, cd_hi),
    ]
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn load(x: &F64x4) -> __m256d {
    // SAFETY: x.0 is four f64; loadu takes an unaligned pointer.
    unsafe { _mm256_loadu_pd(x.0.as_ptr()) }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn store(x: &mut F64x4, v: __m256d) {
    // SAFETY: x.0 is four f64; storeu takes an unaligned pointer.
    unsafe { _mm256_storeu_pd(x.0.as_mut_ptr(), v) }
}

/// Joint `j` of the four configurations `rows` in lane `l` of `q[j]`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn gather<const N: usize>(rows: [&[f64; N]; LANES]) -> [F64x4; N] {
    let mut q = [AutoSimd([0.0; LANES]); N];
    let mut j = 0;
    while j + 4 <= N {
        // SAFETY: j + 4 <= N, so each load reads within its row.
        let [a, b, c, d] = rows;
        let t = unsafe {
            transpose(
                _mm256_loadu_pd(a.as_ptr().add(j)),
                _mm256_loadu_pd(b.as_ptr().add(j)),
                _mm256_loadu_pd(c.as_ptr().add(j)),
                _mm256_loadu_pd(d.as_ptr().add(j)),
            )
        };
        for i in 0..4 {
            store(&mut q[j + i], t[i]);
        }
        j += 4;
    }
    if j + 2 <= N {
        // SAFETY: j + 2 <= N, so each 128-bit load reads within its row.
        let [r0, r1, r2, r3] = unsafe {
            [
                _mm_loadu_pd(rows[0].as_ptr().add(j)),
                _mm_loadu_pd(rows[1].as_ptr().add(j)),
                _mm_loadu_pd(rows[2].as_ptr().add(j)),
                _mm_loadu_pd(rows[3].as_ptr().add(j)),
            ]
        };
        let a = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(r0), r2); // r0j r0j' r2j r2j'
        let b = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(r1), r3);
        store(&mut q[j], _mm256_unpacklo_pd(a, b));
        store(&mut q[j + 1], _mm256_unpackhi_pd(a, b));
        j += 2;
    }
    if j < N {
        q[j] = AutoSimd([rows[0][j], rows[1][j], rows[2][j], rows[3][j]]);
    }
    q
}

/// Lane `l` of `m` to `out[l]`, four entries (of the column-major storage) per transpose.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn scatter<const R: usize, const C: usize>(
    m: &SMatrix<F64x4, R, C>,
    out: &mut [SMatrix<f64, R, C>; LANES],
) {
    // The lane arithmetic is plain `[f64; 4]` code that LLVM's SLP vectoriser turns into
    // AVX2 from the stores of whole lanes. Without them (shuffles reading the lanes
    // straight from the generated code's values) it left most of the FK in scalar `mulsd`:
    // callgrind counted 337 instructions per configuration instead of 270. `black_box` on
    // the reference makes the matrix be stored, four lanes per entry, and read back. (An
    // empty `asm!` on each entry's register, as in avx512.rs, costs more here: sixteen
    // registers do not hold the entries, and the spills came to 10 more instructions per
    // configuration of FK + Jacobian.)
    let m = std::hint::black_box(m);
    let src = m.as_slice();
    let [o0, o1, o2, o3] = out;
    let (o0, o1, o2, o3) = (
        o0.as_mut_slice(),
        o1.as_mut_slice(),
        o2.as_mut_slice(),
        o3.as_mut_slice(),
    );
    let mut e = 0;
    while e + 4 <= R * C {
        let t = transpose(
            load(&src[e]),
            load(&src[e + 1]),
            load(&src[e + 2]),
            load(&src[e + 3]),
        );
        // SAFETY: e + 4 <= R * C, the length of each output's storage.
        unsafe {
            _mm256_storeu_pd(o0.as_mut_ptr().add(e), t[0]);
            _mm256_storeu_pd(o1.as_mut_ptr().add(e), t[1]);
            _mm256_storeu_pd(o2.as_mut_ptr().add(e), t[2]);
            _mm256_storeu_pd(o3.as_mut_ptr().add(e), t[3]);
        }
        e += 4;
    }
    while e < R * C {
        let [a, b, c, d] = src[e].0;
        (o0[e], o1[e], o2[e], o3[e]) = (a, b, c, d);
        e += 1;
    }
}
