//! Batched evaluation of generated kinematics in SIMD lanes: four configurations per call of
//! the same generated function, instantiated at [`F64x4`] instead of `f64`.
//!
//! The generated code is generic over `nalgebra::SimdRealField`, so the lanes run the very
//! same straight-line code; only the trigonometry differs: `wide`'s vectorised `sin_cos`
//! (a Cephes-style polynomial after a three-part Cody–Waite reduction) replaces libm. Tests
//! hold the results to the scalar evaluator at 1e-12.
//!
//! `wide` picks its lane implementation when it is compiled: with AVX (e.g.
//! `RUSTFLAGS="-C target-cpu=native"`) four lanes are one 256-bit register and batched FK is
//! about twice as fast per configuration as the scalar code (FK + Jacobian about 1.2–1.3×);
//! in a baseline x86-64 build (SSE2) they are two 128-bit halves and batched FK only matches
//! the scalar code. See README.
//!
//! ```
//! use poekin::batch::{F64x4, fk_jacobian_batch};
//! use poekin::generated::psm_classic as g;
//! let qs = vec![[0.1, -0.2, 0.12, 0.3, 0.4, -0.5]; 10];
//! let mut poses = vec![nalgebra::Matrix4::zeros(); 10];
//! let mut jacobians = vec![g::Jacobian::<f64>::zeros(); 10];
//! fk_jacobian_batch(g::fk_jacobian_tool_tip::<F64x4>, &qs, &mut poses, &mut jacobians)?;
//! assert!((poses[9] - g::fk_tool_tip(&qs[9])).abs().max() < 1e-12);
//! # Ok::<(), poekin::EvalError>(())
//! ```

use nalgebra::{Matrix4, SMatrix};

use crate::EvalError;

/// Four f64 lanes.
pub type F64x4 = simba::simd::WideF64x4;

/// Lanes per [`F64x4`].
pub const LANES: usize = 4;

fn check<const N: usize>(qs: &[[f64; N]], outputs: &[usize]) -> Result<(), EvalError> {
    for &len in outputs {
        if len != qs.len() {
            return Err(EvalError::BatchLength {
                configurations: qs.len(),
                outputs: len,
            });
        }
    }
    for (k, q) in qs.iter().enumerate() {
        if let Some(i) = q.iter().position(|x| !x.is_finite()) {
            return Err(EvalError::BatchNotFinite {
                configuration: k,
                index: i,
                value: q[i],
            });
        }
    }
    Ok(())
}

/// Configurations `4c .. 4c + 4` as lanes; a short last chunk repeats its last configuration.
fn gather<const N: usize>(chunk: &[[f64; N]]) -> [F64x4; N] {
    let last = chunk.len() - 1;
    std::array::from_fn(|j| F64x4::from([0, 1, 2, 3].map(|l| chunk[l.min(last)][j])))
}

/// Splits lanes once per entry (not once per entry and lane).
fn split<const R: usize, const C: usize>(m: &SMatrix<F64x4, R, C>) -> SMatrix<[f64; LANES], R, C> {
    m.map(|x| x.into_arr())
}

/// Poses of many configurations (`poses[k]` for `qs[k]`, base frame, m) with a generated
/// `fk_<frame>::<F64x4>`. Errors if the lengths differ or a joint value is not finite.
pub fn fk_batch<const N: usize>(
    fk: impl Fn(&[F64x4; N]) -> Matrix4<F64x4>,
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
) -> Result<(), EvalError> {
    check(qs, &[poses.len()])?;
    for (chunk, out) in qs.chunks(LANES).zip(poses.chunks_mut(LANES)) {
        let t = split(&fk(&gather(chunk)));
        for (lane, o) in out.iter_mut().enumerate() {
            *o = t.map(|x| x[lane]);
        }
    }
    Ok(())
}

/// Poses and space Jacobians of many configurations with a generated
/// `fk_jacobian_<frame>::<F64x4>`. Errors if the lengths differ or a joint value is not finite.
pub fn fk_jacobian_batch<const N: usize>(
    fk_jacobian: impl Fn(&[F64x4; N]) -> (Matrix4<F64x4>, SMatrix<F64x4, 6, N>),
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
    jacobians: &mut [SMatrix<f64, 6, N>],
) -> Result<(), EvalError> {
    check(qs, &[poses.len(), jacobians.len()])?;
    let outputs = poses.chunks_mut(LANES).zip(jacobians.chunks_mut(LANES));
    for (chunk, (tp, jp)) in qs.chunks(LANES).zip(outputs) {
        let (t, j) = fk_jacobian(&gather(chunk));
        let (t, j) = (split(&t), split(&j));
        for (lane, (o, oj)) in tp.iter_mut().zip(jp.iter_mut()).enumerate() {
            *o = t.map(|x| x[lane]);
            *oj = j.map(|x| x[lane]);
        }
    }
    Ok(())
}
