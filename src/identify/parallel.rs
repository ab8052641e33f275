//! A recording to stacked regressor and torques, with parallel filtering of both.
//!
//! Filtering the measured torque `tau` but evaluating the regressor `Y(q, qdot, qddot)` on the
//! filtered signals is a model error wherever `Y` is not smooth: the Coulomb columns
//! `sign(qdot)` jump where a velocity changes sign, the filtered torque does not. Parallel
//! filtering (Gautier's decimation filter, applied with zero phase here) filters every column
//! of the stacked regressor, joint row by joint row over the samples, with the same filter
//! as the torque. The filter `F` is linear in its input (odd extension at the ends and a
//! steady-state start included), so `tau = Y pi` for constant `pi` gives `F(tau) = F(Y) pi`
//! exactly; only the ends, where the filtered positions are least accurate, are trimmed.

use super::{
    IdentifyError, Preprocess, Recording, Stacked, TorqueFilter, preprocess, preprocess_untrimmed,
};
use crate::dynamics::DynamicModel;

/// Preprocesses `rec` ([`preprocess`]) and stacks its regressor and torques
/// ([`Stacked::new`]); under [`TorqueFilter::Parallel`] (with a cutoff) the regressor is
/// evaluated on every sample, its columns and the torques are filtered per joint with the
/// filter of the positions, and `options.trim` samples are then cut at each end.
pub fn stack(
    model: &DynamicModel,
    rec: &Recording,
    map_measured: bool,
    options: &Preprocess,
) -> Result<Stacked, IdentifyError> {
    let filter = match (options.torque_filter, options.filter(rec.rate)?) {
        (TorqueFilter::Parallel, Some(f)) => f,
        _ => return Stacked::new(model, &preprocess(model, rec, map_measured, options)?),
    };
    let t = preprocess_untrimmed(model, rec, map_measured, options)?;
    let mut s = Stacked::new(model, &t)?;
    let n = s.n;
    let len = t.len();
    let mut series = vec![0.0; len];
    let mut filter_rows = |m: &mut [f64]| {
        // `m` holds one column: row `k n + i` is sample `k`, joint `i`.
        for i in 0..n {
            for (k, x) in series.iter_mut().enumerate() {
                *x = m[k * n + i];
            }
            // A column that is zero for a joint (a parameter that does not act on it) stays
            // zero: skipping it is exact and saves most of the work.
            if series.iter().all(|&x| x == 0.0) {
                continue;
            }
            for (k, y) in filter.filtfilt(&series).into_iter().enumerate() {
                m[k * n + i] = y;
            }
        }
    };
    // Column-major storage: each chunk of `len n` values is one column.
    for column in s.w.as_mut_slice().chunks_mut(len * n) {
        filter_rows(column);
    }
    filter_rows(s.tau.as_mut_slice());
    let (start, rows) = (options.trim * n, (len - 2 * options.trim) * n);
    s.w = s.w.rows(start, rows).into_owned();
    s.tau = s.tau.rows(start, rows).into_owned();
    Ok(s)
}
