//! The one batch loop, generic over the lane width and over the moves of configurations into
//! lanes and of results out of them ([`Moves`]), and over what a batch writes ([`Sink`]: poses,
//! or poses and Jacobians). Every kernel runs [`run`]: the portable one as compiled
//! ([`Portable`]), the AVX2 and AVX-512 ones from a `#[target_feature]` wrapper (`avx2::run`,
//! `avx512::run`) into which it is inlined, so that the loop, the moves and the generated code
//! are compiled for those instructions. The kernels differ in moves and widths only, never in
//! arithmetic, so all give the same bits.

use nalgebra::{Matrix4, SMatrix};
use simba::simd::AutoSimd;

use super::{F64x4, Lane};
use crate::EvalError;

/// How one lane width moves `L` configurations into lanes of [`Moves::V`] and the results out.
/// A value of the type is the proof that the CPU can run its instructions (the SIMD kinds are
/// made only inside their `#[target_feature]` wrappers).
pub(super) trait Moves<const L: usize>: Copy {
    /// `L` f64 lanes.
    type V: Lane;

    /// Joint `j` of configuration `rows[l]` in lane `l` of `q[j]`.
    fn gather<const N: usize>(self, rows: [&[f64; N]; L]) -> [Self::V; N];

    /// Lane `l` of `m` to `out[l]`.
    fn scatter<const R: usize, const C: usize>(
        self,
        m: &SMatrix<Self::V, R, C>,
        out: &mut [SMatrix<f64, R, C>; L],
    );

    /// Asks for the cache line at `line` (which this does not read; any address will do), so
    /// that the outputs' lines are in cache by the time the chunk's results are stored. Does
    /// nothing by default.
    #[inline(always)]
    fn prefetch(self, line: *const u8) {
        let _ = line;
    }
}

/// What a batch writes: the slices, the lane values that one chunk's evaluation returns, and how
/// they go out. A chunk's outputs are a `Sink` too (of at most `L` configurations).
pub(super) trait Sink: Sized {
    /// One chunk's results at lane type `V`.
    type Lanes<V: Lane>;

    /// The lengths, then whether every joint value is finite.
    fn check<const N: usize>(&self, qs: &[[f64; N]]) -> Result<(), EvalError>;

    /// The outputs in chunks of `L` configurations, and the short rest.
    fn chunks<const L: usize>(self) -> (impl Iterator<Item = Self>, Self);

    /// [`Moves::prefetch`] of every cache line of these outputs.
    fn prefetch<const L: usize, M: Moves<L>>(&self, moves: M);

    /// `lanes` to these `L` outputs (a chunk of [`Sink::chunks`]).
    fn put<const L: usize, M: Moves<L>>(self, moves: M, lanes: &Self::Lanes<M::V>);

    /// Lanes `0 .. n` of `lanes` to these `n < L` outputs (the rest of [`Sink::chunks`]).
    fn put_rest<const L: usize, M: Moves<L>>(self, moves: M, lanes: &Self::Lanes<M::V>);
}

/// Poses alone (`fk_batch`).
impl Sink for &mut [Matrix4<f64>] {
    type Lanes<V: Lane> = Matrix4<V>;

    #[inline(always)]
    fn check<const N: usize>(&self, qs: &[[f64; N]]) -> Result<(), EvalError> {
        check(qs, &[self.len()])
    }

    #[inline(always)]
    fn chunks<const L: usize>(self) -> (impl Iterator<Item = Self>, Self) {
        split::<L, _>(self)
    }

    #[inline(always)]
    fn prefetch<const L: usize, M: Moves<L>>(&self, moves: M) {
        prefetch(moves, self);
    }

    #[inline(always)]
    fn put<const L: usize, M: Moves<L>>(self, moves: M, lanes: &Matrix4<M::V>) {
        moves.scatter(lanes, self.try_into().expect("a chunk of L"));
    }

    #[inline(always)]
    fn put_rest<const L: usize, M: Moves<L>>(self, moves: M, lanes: &Matrix4<M::V>) {
        write_rest(moves, lanes, self);
    }
}

/// Poses and space Jacobians (`fk_jacobian_batch`).
impl<const N: usize> Sink for (&mut [Matrix4<f64>], &mut [SMatrix<f64, 6, N>]) {
    type Lanes<V: Lane> = (Matrix4<V>, SMatrix<V, 6, N>);

    #[inline(always)]
    fn check<const Q: usize>(&self, qs: &[[f64; Q]]) -> Result<(), EvalError> {
        check(qs, &[self.0.len(), self.1.len()])
    }

    #[inline(always)]
    fn chunks<const L: usize>(self) -> (impl Iterator<Item = Self>, Self) {
        let (t, j) = (split::<L, _>(self.0), split::<L, _>(self.1));
        (t.0.zip(j.0), (t.1, j.1))
    }

    #[inline(always)]
    fn prefetch<const L: usize, M: Moves<L>>(&self, moves: M) {
        prefetch(moves, self.0);
        prefetch(moves, self.1);
    }

    #[inline(always)]
    fn put<const L: usize, M: Moves<L>>(
        self,
        moves: M,
        (t, j): &(Matrix4<M::V>, SMatrix<M::V, 6, N>),
    ) {
        moves.scatter(t, self.0.try_into().expect("a chunk of L"));
        moves.scatter(j, self.1.try_into().expect("a chunk of L"));
    }

    #[inline(always)]
    fn put_rest<const L: usize, M: Moves<L>>(
        self,
        moves: M,
        (t, j): &(Matrix4<M::V>, SMatrix<M::V, 6, N>),
    ) {
        write_rest(moves, t, self.0);
        write_rest(moves, j, self.1);
    }
}

/// `out` in chunks of `L`, and the short rest.
#[inline(always)]
fn split<const L: usize, T>(out: &mut [T]) -> (std::slice::ChunksExactMut<'_, T>, &mut [T]) {
    let (full, rest) = out.split_at_mut(out.len() / L * L);
    (full.chunks_exact_mut(L), rest)
}

/// [`Moves::prefetch`] of each cache line (64 bytes) that `out` touches: one per 64 bytes from
/// its start, and the line of its last byte (a chunk's length is a constant, so this is a
/// fixed run of prefetches, no loop).
#[inline(always)]
fn prefetch<const L: usize, M: Moves<L>, T>(moves: M, out: &[T]) {
    let start = out.as_ptr().cast::<u8>();
    let bytes = std::mem::size_of_val(out);
    for i in 0..bytes / 64 {
        moves.prefetch(start.wrapping_add(64 * i));
    }
    if bytes > 0 {
        moves.prefetch(start.wrapping_add(bytes - 1));
    }
}

/// Lanes `0 .. out.len()` (fewer than `L`) of `m` to `out`, through a copy.
#[inline(always)]
fn write_rest<const L: usize, M: Moves<L>, const R: usize, const C: usize>(
    moves: M,
    m: &SMatrix<M::V, R, C>,
    out: &mut [SMatrix<f64, R, C>],
) {
    let mut all = [SMatrix::zeros(); L];
    moves.scatter(m, &mut all);
    out.copy_from_slice(&all[..out.len()]);
}

/// The batch: the input check, then `eval` of each chunk of `L` configurations, its results to
/// `out`. A short last chunk is padded with copies of its last configuration (the padding lanes'
/// results are dropped). Always inlined, so that it is compiled for the caller's instructions.
#[inline(always)]
pub(super) fn run<const L: usize, const N: usize, M: Moves<L>, S: Sink>(
    moves: M,
    eval: impl Fn(&[M::V; N]) -> S::Lanes<M::V>,
    qs: &[[f64; N]],
    out: S,
) -> Result<(), EvalError> {
    out.check(qs)?;
    let (full, rest) = out.chunks::<L>();
    let mut chunks = qs.chunks_exact(L);
    for (q, o) in (&mut chunks).zip(full) {
        // A chunk's outputs are stored at its end, in a burst that would wait for each line
        // it misses: asked for now, the lines arrive while the chunk is evaluated. (Asking
        // one to four chunks ahead, into L2 only, or with `prefetchw` measured no better;
        // docs/benchmarks.md, "Output stores".)
        o.prefetch(moves);
        let rows = std::array::from_fn(|l| &q[l]);
        o.put(moves, &eval(&moves.gather(rows)));
    }
    let q = chunks.remainder();
    if let Some(last) = q.last() {
        let rows = std::array::from_fn(|l| q.get(l).unwrap_or(last));
        rest.put_rest(moves, &eval(&moves.gather(rows)));
    }
    Ok(())
}

/// Four lanes as the build compiled them (SSE2 on baseline x86-64): one move per value and lane.
#[derive(Debug, Clone, Copy)]
pub(super) struct Portable;

impl Moves<4> for Portable {
    type V = F64x4;

    #[inline(always)]
    fn gather<const N: usize>(self, rows: [&[f64; N]; 4]) -> [F64x4; N] {
        std::array::from_fn(|j| AutoSimd(rows.map(|r| r[j])))
    }

    #[inline(always)]
    fn scatter<const R: usize, const C: usize>(
        self,
        m: &SMatrix<F64x4, R, C>,
        out: &mut [SMatrix<f64, R, C>; 4],
    ) {
        // Lanes split once per entry (not once per entry and lane).
        let m = m.map(|x| x.0);
        for (lane, o) in out.iter_mut().enumerate() {
            *o = m.map(|x| x[lane]);
        }
    }
}

/// The lengths, then whether every joint value is finite. Always inlined, so that the SIMD
/// kernels run it in their instructions.
#[inline(always)]
fn check<const N: usize>(qs: &[[f64; N]], outputs: &[usize]) -> Result<(), EvalError> {
    for &len in outputs {
        if len != qs.len() {
            return Err(EvalError::BatchLength {
                configurations: qs.len(),
                outputs: len,
            });
        }
    }
    if all_finite(qs.as_flattened()) {
        Ok(())
    } else {
        Err(not_finite(qs))
    }
}

/// Whether every value is finite, without a branch per value, so that the compiler
/// vectorises it (an early exit per value had cost 28 instructions per configuration of
/// six joints; this is about four in the AVX2 build). `v - v` is +0 for a finite `v` and
/// NaN for an infinity or NaN, and a NaN stays in its accumulator.
#[inline(always)]
#[allow(clippy::eq_op)] // `v - v` is the test, not a mistake (see above).
fn all_finite(x: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let mut chunks = x.chunks_exact(8);
    for c in &mut chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v - v;
        }
    }
    for v in chunks.remainder() {
        acc[0] += v - v;
    }
    acc.iter().all(|&a| a == 0.0)
}

/// The first joint value that is not finite.
#[cold]
fn not_finite<const N: usize>(qs: &[[f64; N]]) -> EvalError {
    for (k, q) in qs.iter().enumerate() {
        if let Some(i) = q.iter().position(|x| !x.is_finite()) {
            return EvalError::BatchNotFinite {
                configuration: k,
                index: i,
                value: q[i],
            };
        }
    }
    unreachable!("all_finite found a value that is not finite")
}
