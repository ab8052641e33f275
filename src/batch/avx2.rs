//! The AVX2 + FMA build of the batch loops, with the lanes moved in and out of the
//! generated code's `[F64x4]` values by 4 x 4 transposes (128-bit halves joined as they are
//! loaded, then four unpacks per 16 values) instead of one scalar move per value and lane.
//!
//! Every function here is `#[target_feature(enable = "avx2,fma")]`; `super` runs them only
//! where `Kernel::Avx2Fma.is_available()` holds, and the moves' trait methods only through an [`Avx2`],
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

/// Rows `r[0..4]` (four f64 each, in memory) to columns: `[r0[0] r1[0] r2[0] r3[0]], ...`.
/// The 128-bit halves are joined as they are loaded (`vinsertf128` from memory) rather than
/// by a lane-crossing permute of two registers, which Intel's published port tables put on
/// a single port (this VM has no counters to show it); then four in-lane unpacks. (Six
/// alternating `poekin bench` runs put the
/// four-lane FK + Jacobian at 0.40 of the libm floor with this against 0.51 with the
/// permutes, 10 000 configurations; README, Benchmarks.)
#[inline]
#[target_feature(enable = "avx2,fma")]
fn transpose(r: [&[f64; 4]; 4]) -> [__m256d; 4] {
    let a = join(half(r[0], 0), half(r[2], 0)); // r0[0] r0[1] r2[0] r2[1]
    let b = join(half(r[1], 0), half(r[3], 0)); // r1[0] r1[1] r3[0] r3[1]
    let c = join(half(r[0], 1), half(r[2], 1)); // r0[2] r0[3] r2[2] r2[3]
    let d = join(half(r[1], 1), half(r[3], 1)); // r1[2] r1[3] r3[2] r3[3]
    [
        _mm256_unpacklo_pd(a, b),
        _mm256_unpackhi_pd(a, b),
        _mm256_unpacklo_pd(c, d),
        _mm256_unpackhi_pd(c, d),
    ]
}

/// Values `2 i` and `2 i + 1` of `row`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn half(row: &[f64; 4], i: usize) -> __m128d {
    debug_assert!(i < 2);
    // SAFETY: 2 i + 1 < 4 for the i of `transpose`; loadu takes an unaligned pointer.
    unsafe { _mm_loadu_pd(row.as_ptr().add(2 * i)) }
}

/// `lo` in the low 128 bits, `hi` in the high.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn join(lo: __m128d, hi: __m128d) -> __m256d {
    _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(lo), hi)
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
        let t = transpose(
            rows.map(|r| <&[f64; 4]>::try_from(&r[j..j + 4]).expect("j + 4 <= N: four values")),
        );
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
        let t = transpose([&src[e].0, &src[e + 1].0, &src[e + 2].0, &src[e + 3].0]);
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
