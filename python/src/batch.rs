//! Batches over threads: the output of a batch is split into contiguous runs of items, one per
//! thread (scoped threads, no pool to start or to leak), each thread with its own scratch.
//! Called with the GIL released.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Batches at least this long use every core by default (`threads=None`); shorter ones run on
/// the calling thread, where starting threads would cost more than it saves.
const PARALLEL_FROM: usize = 8192;

/// The number of threads for `items` items: `threads` as given (at least 1), or the default.
pub(crate) fn thread_count(threads: Option<usize>, items: usize) -> PyResult<usize> {
    match threads {
        Some(0) => Err(PyValueError::new_err(
            "threads: must be at least 1 (threads=1 runs on the calling thread)",
        )),
        Some(t) => Ok(t.min(items.max(1))),
        None if items >= PARALLEL_FROM => Ok(std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(items)),
        None => Ok(1),
    }
}

/// Fills `out`, `stride` values per item, by `f(scratch, item, values)`; each of `threads`
/// threads takes one contiguous run of items and makes its scratch with `init`.
pub(crate) fn fill<S>(
    out: &mut [f64],
    stride: usize,
    threads: usize,
    init: impl Fn() -> S + Sync,
    f: impl Fn(&mut S, usize, &mut [f64]) + Sync,
) {
    runs(out, stride, threads, |first, chunk| {
        let mut scratch = init();
        for (k, values) in chunk.chunks_exact_mut(stride).enumerate() {
            f(&mut scratch, first + k, values);
        }
    });
}

/// Splits `out` (`stride` values per item) into one contiguous run of items per thread and
/// calls `f(first item, run)` for each, on `threads` threads.
pub(crate) fn runs(
    out: &mut [f64],
    stride: usize,
    threads: usize,
    f: impl Fn(usize, &mut [f64]) + Sync,
) {
    let items = out.len().checked_div(stride).unwrap_or(0);
    if threads <= 1 || items < 2 {
        f(0, out);
        return;
    }
    let per = items.div_ceil(threads);
    std::thread::scope(|s| {
        for (t, chunk) in out.chunks_mut(per * stride).enumerate() {
            let f = &f;
            s.spawn(move || f(t * per, chunk));
        }
    });
}

/// [`fill`] over two outputs at once (`a_stride` and `b_stride` values per item).
pub(crate) fn fill_pair<S>(
    a: &mut [f64],
    a_stride: usize,
    b: &mut [f64],
    b_stride: usize,
    threads: usize,
    init: impl Fn() -> S + Sync,
    f: impl Fn(&mut S, usize, &mut [f64], &mut [f64]) + Sync,
) {
    runs_pair(a, a_stride, b, b_stride, threads, |first, a, b| {
        let mut scratch = init();
        for (k, (x, y)) in a
            .chunks_exact_mut(a_stride)
            .zip(b.chunks_exact_mut(b_stride))
            .enumerate()
        {
            f(&mut scratch, first + k, x, y);
        }
    });
}

/// [`runs`] over two outputs at once: `f(first item, run of a, run of b)`.
pub(crate) fn runs_pair(
    a: &mut [f64],
    a_stride: usize,
    b: &mut [f64],
    b_stride: usize,
    threads: usize,
    f: impl Fn(usize, &mut [f64], &mut [f64]) + Sync,
) {
    let items = a.len().checked_div(a_stride).unwrap_or(0);
    if threads <= 1 || items < 2 {
        f(0, a, b);
        return;
    }
    let per = items.div_ceil(threads);
    std::thread::scope(|s| {
        for (t, (x, y)) in a
            .chunks_mut(per * a_stride)
            .zip(b.chunks_mut(per * b_stride))
            .enumerate()
        {
            let f = &f;
            s.spawn(move || f(t * per, x, y));
        }
    });
}
