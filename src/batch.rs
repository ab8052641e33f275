//! Batched evaluation of generated kinematics in SIMD lanes: four configurations per call of
//! the same generated function, instantiated at [`F64x4`] instead of `f64`.
//!
//! The generated code is generic over `nalgebra::SimdRealField`, so the lanes run the very
//! same straight-line code, with `poekin_math::sin_cos_lanes` as the trigonometry (the
//! scalar fused sin/cos written without per-lane branches, same 1-ulp bound). Tests hold
//! the results to the scalar evaluator at 1e-12.
//!
//! [`F64x4`] is an array of four `f64` whose operations the compiler vectorises for the
//! instructions it may use. The batch functions pick them when they run: on an x86-64 CPU
//! with AVX2 and FMA the loop is compiled a second time with both enabled and chosen by
//! `is_x86_feature_detected!`, so a plain `cargo build --release` gets 256-bit lanes without
//! `-C target-cpu=native`. Elsewhere it runs as compiled (SSE2 on baseline x86-64).
//!
//! The AVX2 copy holds only the code inlined into it. Generated frame functions are
//! `#[inline(always)]`, and so are the lane sin/cos and the lane arithmetic, so a frame's
//! function passed in an `#[inline(always)]` closure, as below, runs entirely as AVX2 code.
//! Not inlined, and so run as baseline code from the AVX2 loop: a closure without the
//! attribute (its body, the whole frame function, is too large for the compiler's
//! heuristic), and the by-index dispatcher (`g::fk_jacobian::<F64x4>(frame, q)`, which holds
//! every frame's code). `poekin bench` times both forms (`simd_x4_fn` and `simd_x4` rows),
//! and the `callgrind_kernels` example counts their instructions.
//!
//! ```
//! use poekin::batch::{F64x4, fk_jacobian_batch};
//! use poekin::generated::psm_classic as g;
//! let qs = vec![[0.1, -0.2, 0.12, 0.3, 0.4, -0.5]; 10];
//! let mut poses = vec![nalgebra::Matrix4::zeros(); 10];
//! let mut jacobians = vec![g::Jacobian::<f64>::zeros(); 10];
//! fk_jacobian_batch(
//!     #[inline(always)]
//!     |q: &[F64x4; g::N]| g::fk_jacobian_tool_tip(q),
//!     &qs,
//!     &mut poses,
//!     &mut jacobians,
//! )?;
//! assert!((poses[9] - g::fk_tool_tip(&qs[9])).abs().max() < 1e-12);
//! # Ok::<(), poekin::EvalError>(())
//! ```

use nalgebra::{Matrix4, SMatrix};

use crate::EvalError;

/// Four f64 lanes (simba's array-backed SIMD value: plain `[f64; 4]` arithmetic that the
/// compiler vectorises).
pub type F64x4 = simba::simd::AutoF64x4;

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
/// Always inlined, so that it is compiled for the caller's instruction set.
#[inline(always)]
fn gather<const N: usize>(chunk: &[[f64; N]]) -> [F64x4; N] {
    let last = chunk.len() - 1;
    let mut lanes = [simba::simd::AutoSimd([0.0; LANES]); N];
    for (j, x) in lanes.iter_mut().enumerate() {
        for (l, v) in x.0.iter_mut().enumerate() {
            *v = chunk[l.min(last)][j];
        }
    }
    lanes
}

/// Splits lanes once per entry (not once per entry and lane).
#[inline(always)]
fn split<const R: usize, const C: usize>(m: &SMatrix<F64x4, R, C>) -> SMatrix<[f64; LANES], R, C> {
    m.map(|x| x.0)
}

/// Whether this CPU runs the AVX2 + FMA build of the loops (std caches the CPUID answer; every
/// AVX2 CPU so far also has FMA, but they are separate CPUID bits). Enabling FMA changes no
/// result: the generated code and the lane sin/cos have no `mul_add`, and Rust never contracts
/// `a * b + c`, so both builds execute the same IEEE operations and give bit-identical results.
#[cfg(target_arch = "x86_64")]
fn avx2() -> bool {
    std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
}

/// Poses of many configurations (`poses[k]` for `qs[k]`, base frame, m) with a generated
/// `fk_<frame>::<F64x4>`. Errors if the lengths differ or a joint value is not finite.
pub fn fk_batch<const N: usize>(
    fk: impl Fn(&[F64x4; N]) -> Matrix4<F64x4>,
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
) -> Result<(), EvalError> {
    check(qs, &[poses.len()])?;
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the CPU has AVX2 and FMA (checked just above).
        unsafe { fk_loop_avx2(&fk, qs, poses) };
        return Ok(());
    }
    fk_loop(&fk, qs, poses);
    Ok(())
}

/// [`fk_loop`] compiled with AVX2 and FMA; the generated function (when inlined) and the lane
/// arithmetic are inlined into it, so they are compiled with AVX2 too.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fk_loop_avx2<const N: usize>(
    fk: &impl Fn(&[F64x4; N]) -> Matrix4<F64x4>,
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
) {
    fk_loop(fk, qs, poses)
}

#[inline(always)]
fn fk_loop<const N: usize>(
    fk: &impl Fn(&[F64x4; N]) -> Matrix4<F64x4>,
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
) {
    for (chunk, out) in qs.chunks(LANES).zip(poses.chunks_mut(LANES)) {
        let t = split(&fk(&gather(chunk)));
        for (lane, o) in out.iter_mut().enumerate() {
            *o = t.map(|x| x[lane]);
        }
    }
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
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        // SAFETY: the CPU has AVX2 and FMA (checked just above).
        unsafe { fk_jacobian_loop_avx2(&fk_jacobian, qs, poses, jacobians) };
        return Ok(());
    }
    fk_jacobian_loop(&fk_jacobian, qs, poses, jacobians);
    Ok(())
}

/// [`fk_jacobian_loop`] compiled with AVX2 and FMA.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fk_jacobian_loop_avx2<const N: usize>(
    fk_jacobian: &impl Fn(&[F64x4; N]) -> (Matrix4<F64x4>, SMatrix<F64x4, 6, N>),
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
    jacobians: &mut [SMatrix<f64, 6, N>],
) {
    fk_jacobian_loop(fk_jacobian, qs, poses, jacobians)
}

#[inline(always)]
fn fk_jacobian_loop<const N: usize>(
    fk_jacobian: &impl Fn(&[F64x4; N]) -> (Matrix4<F64x4>, SMatrix<F64x4, 6, N>),
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
    jacobians: &mut [SMatrix<f64, 6, N>],
) {
    let outputs = poses.chunks_mut(LANES).zip(jacobians.chunks_mut(LANES));
    for (chunk, (tp, jp)) in qs.chunks(LANES).zip(outputs) {
        let (t, j) = fk_jacobian(&gather(chunk));
        let (t, j) = (split(&t), split(&j));
        for (lane, (o, oj)) in tp.iter_mut().zip(jp.iter_mut()).enumerate() {
            *o = t.map(|x| x[lane]);
            *oj = j.map(|x| x[lane]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generated::psm_classic as g;

    fn qs() -> Vec<[f64; g::N]> {
        let mut rng = crate::rng::SplitMix64(7);
        (0..203)
            .map(|_| {
                let mut q = [0.0; g::N];
                rng.fill_within(&g::LOWER, &g::UPPER, &mut q);
                q
            })
            .collect()
    }

    /// The baseline and the AVX2 build of the loop give the same bits, and both equal the
    /// scalar generated code to 1e-12.
    #[test]
    fn both_builds_agree() {
        let qs = qs();
        let n = qs.len();
        let zeros = || {
            (
                vec![Matrix4::zeros(); n],
                vec![g::Jacobian::<f64>::zeros(); n],
            )
        };
        let (mut tb, mut jb) = zeros();
        fk_jacobian_loop(&g::fk_jacobian_tool_tip::<F64x4>, &qs, &mut tb, &mut jb);
        let mut fb = vec![Matrix4::zeros(); n];
        fk_loop(&g::fk_tool_tip::<F64x4>, &qs, &mut fb);
        for k in 0..n {
            let (t, j) = g::fk_jacobian_tool_tip(&qs[k]);
            let d = (tb[k] - t).abs().max().max((jb[k] - j).abs().max());
            assert!(d <= 1e-12 && (fb[k] - t).abs().max() <= 1e-12, "{k}: {d:e}");
        }
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            let (mut ta, mut ja) = zeros();
            let mut fa = vec![Matrix4::zeros(); n];
            // SAFETY: avx2() just said the CPU has AVX2.
            unsafe {
                fk_jacobian_loop_avx2(&g::fk_jacobian_tool_tip::<F64x4>, &qs, &mut ta, &mut ja);
                fk_loop_avx2(&g::fk_tool_tip::<F64x4>, &qs, &mut fa);
            }
            assert!(ta == tb && ja == jb && fa == fb, "the two builds differ");
        }
    }
}
