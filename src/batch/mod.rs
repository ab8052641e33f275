//! Batched evaluation of generated kinematics in SIMD lanes: four configurations per call of
//! the same generated function, instantiated at [`F64x4`] instead of `f64`.
//!
//! The generated code is generic over `nalgebra::SimdRealField`, so the lanes run the very
//! same straight-line code. Their trigonometry (`poekin_math::SinCos` for the lane type) is
//! the kernel of the scalar f64 `sin_cos_array` (`poekin_math::Kernel::selected`: the AVX2 +
//! FMA intrinsics where the CPU has them), lane by lane, and Rust never contracts `a * b + c`
//! into an FMA; so every configuration gets the bits of the scalar generated code wherever
//! that calls `sin_cos_array` (every function with two or more angles; a single angle takes
//! the scalar `sin_cos`, and agrees to a few ulps). Tested, with the scalar evaluator at
//! 1e-12 as well.
//!
//! [`F64x4`] is an array of four `f64` whose operations the compiler vectorises for the
//! instructions it may use. The batch functions pick them when they run ([`Kernel`]): on an
//! x86-64 CPU with AVX2 and FMA the loop is compiled a second time with both enabled and
//! chosen by `is_x86_feature_detected!`, so a plain `cargo build --release` gets 256-bit
//! lanes without `-C target-cpu=native`; that build also moves the configurations into lanes
//! and the results out of them with 4 x 4 transposes (`std::arch` shuffles) rather than one
//! scalar move per value and lane, which had cost as much as the FK + Jacobian itself.
//! Elsewhere the loop runs as compiled (SSE2 on baseline x86-64).
//!
//! The AVX2 copy holds only the code inlined into it. Generated frame functions are
//! `#[inline(always)]`, and so are the lane sin/cos and the lane arithmetic, so a frame's
//! function passed in an `#[inline(always)]` closure, as below, runs entirely as AVX2 code.
//! Not inlined, and so run as baseline code from the AVX2 loop: a closure without the
//! attribute (its body, the whole frame function, is too large for the compiler's
//! heuristic), and the by-index dispatcher (`g::fk_jacobian::<F64x4>(frame, q)`, which holds
//! every frame's code). `poekin bench` times both forms (`simd_x4_fn` and `simd_x4` rows,
//! ns per configuration), and the `callgrind_kernels` example counts their instructions.
//!
//! Every kernel runs one loop (`lanes.rs`), generic over the width and the moves into and
//! out of lanes; the SIMD ones are `#[target_feature]` wrappers that it is inlined into.
//!
//! Most of a configuration's FK is the lane sin/cos of its angle vectors; most of its FK +
//! Jacobian is moving the 52 outputs out of lanes and storing them. So the loop prefetches a
//! chunk's output lines before evaluating it (a burst of stores that miss the cache holds up
//! the ones behind it), and the transposes join register halves as they are loaded rather
//! than by lane-crossing permutes (which Intel's port tables put on one port). The
//! instruction counts and timings behind each of these choices are in `docs/benchmarks.md`
//! ("The batch transposes", "Batched evaluation: eight lanes against four").
//!
//! Eight lanes: a [`Frame`] (`batch_frame!`) is generic over the lane width, so
//! [`fk_batch_frame`] and [`fk_jacobian_batch_frame`] can run it at [`F64x8`] in a loop
//! compiled for AVX-512F ([`Kernel::Avx512`], 8 x 8 transposes), chosen at run time where the
//! CPU has it. Unlike the scalar kinematics, whose AVX-512 sin/cos slows the scalar code
//! around it (the core's lower clock for 512-bit work), all of this loop's work is 512-bit,
//! and its FK is faster at eight lanes than at four; its FK + Jacobian, bound by the output
//! stores, is about the same. The closure entry points ([`fk_batch`], [`fk_jacobian_batch`])
//! stay at four lanes, since a closure has one argument type.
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

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod frame;
mod lanes;

pub use frame::{Frame, Lane, Pose, SpaceJacobian};

/// Four f64 lanes (simba's array-backed SIMD value: plain `[f64; 4]` arithmetic that the
/// compiler vectorises).
pub type F64x4 = simba::simd::AutoF64x4;

/// Eight f64 lanes, the lanes of [`Kernel::Avx512`].
pub type F64x8 = simba::simd::AutoF64x8;

/// Lanes per [`F64x4`].
pub const LANES: usize = 4;

/// An implementation of the batch loops. [`fk_batch`] and [`fk_jacobian_batch`] (a closure
/// at four lanes) run [`Kernel::selected`], [`fk_batch_frame`] and
/// [`fk_jacobian_batch_frame`] (a [`Frame`], any width) [`Kernel::selected_for_frames`];
/// tests and benchmarks run each one the CPU has through the methods here. All give the
/// same bits (they differ in moves and widths, not in arithmetic).
///
/// The CPU detection is `poekin_math::Kernel`'s, but the type is not: that one names the
/// sin/cos kernels, and its `selected` follows `POEKIN_MATH_KERNEL`, which may ask for
/// AVX-512 (no closure runs at eight lanes) or for the portable sin/cos (which the AVX2 loop
/// runs as well as any); the batch kernels are chosen by the CPU alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// The loop as the build compiled it (SSE2 on baseline x86-64), lanes split entry by
    /// entry.
    Portable,
    /// The loop compiled for AVX2 and FMA, lanes moved by 4 x 4 transposes (x86-64 CPUs
    /// that have both, checked at run time).
    Avx2Fma,
    /// The loop compiled for AVX-512F, eight configurations per vector ([`F64x8`]), lanes
    /// moved by 8 x 8 transposes (x86-64 CPUs with AVX-512F, AVX2 and FMA, checked at run
    /// time). Only [`Frame`]s run at eight lanes.
    Avx512,
}

impl Kernel {
    /// Every kernel, available on this CPU or not.
    pub const ALL: [Kernel; 3] = [Kernel::Portable, Kernel::Avx2Fma, Kernel::Avx512];

    /// Whether this CPU can run the kernel: `poekin_math`'s detection of the instruction sets
    /// its loop is compiled for.
    ///
    /// Enabling FMA for the AVX2 loop changes no result (every AVX2 CPU so far also has FMA,
    /// but they are separate CPUID bits): the generated code has no `mul_add`, Rust never
    /// contracts `a * b + c`, and the lane sin/cos is the same kernel in both builds
    /// (`poekin_math`'s run-time choice; inlined into the AVX2 build, called from the
    /// portable one). The AVX-512 loop is compiled with AVX-512F, AVX2 and FMA (its lane
    /// sin/cos may take either FMA kernel, which give the same bits).
    pub fn is_available(self) -> bool {
        use poekin_math::Kernel as SinCos;
        match self {
            Kernel::Portable => true,
            Kernel::Avx2Fma => SinCos::Avx2Fma.is_available(),
            Kernel::Avx512 => SinCos::Avx512.is_available() && SinCos::Avx2Fma.is_available(),
        }
    }

    /// Configurations per vector: eight ([`F64x8`]) for [`Kernel::Avx512`], [`LANES`]
    /// ([`F64x4`]) for the others.
    pub const fn lanes(self) -> usize {
        match self {
            Kernel::Avx512 => 8,
            Kernel::Portable | Kernel::Avx2Fma => LANES,
        }
    }

    /// The fastest four-lane kernel this CPU has (std caches the CPUID answer).
    pub fn selected() -> Kernel {
        if Kernel::Avx2Fma.is_available() {
            Kernel::Avx2Fma
        } else {
            Kernel::Portable
        }
    }

    /// The kernel of [`fk_batch_frame`] and [`fk_jacobian_batch_frame`]: [`Kernel::Avx512`]
    /// where the CPU has it (a batch is 512-bit work from end to end, so the lower clock it
    /// brings costs less than the halved instruction count gains; module docs), else
    /// [`Kernel::selected`].
    pub fn selected_for_frames() -> Kernel {
        if Kernel::Avx512.is_available() {
            Kernel::Avx512
        } else {
            Kernel::selected()
        }
    }

    /// [`fk_batch`] through this kernel; `None` (and nothing written) when the CPU cannot
    /// run it, or for [`Kernel::Avx512`], which needs the frame at eight lanes
    /// ([`Kernel::fk_batch_frame`]).
    pub fn fk_batch<const N: usize>(
        self,
        fk: impl Fn(&[F64x4; N]) -> Matrix4<F64x4>,
        qs: &[[f64; N]],
        poses: &mut [Matrix4<f64>],
    ) -> Option<Result<(), EvalError>> {
        dispatch(self, fk, four_only(), qs, poses)
    }

    /// [`fk_jacobian_batch`] through this kernel; `None` (and nothing written) when the CPU
    /// cannot run it, or for [`Kernel::Avx512`] ([`Kernel::fk_jacobian_batch_frame`]).
    pub fn fk_jacobian_batch<const N: usize>(
        self,
        fk_jacobian: impl Fn(&[F64x4; N]) -> (Matrix4<F64x4>, SMatrix<F64x4, 6, N>),
        qs: &[[f64; N]],
        poses: &mut [Matrix4<f64>],
        jacobians: &mut [SMatrix<f64, 6, N>],
    ) -> Option<Result<(), EvalError>> {
        dispatch(self, fk_jacobian, four_only(), qs, (poses, jacobians))
    }

    /// [`fk_batch_frame`] through this kernel; `None` (and nothing written) when the CPU
    /// cannot run it.
    pub fn fk_batch_frame<const N: usize>(
        self,
        frame: &impl Frame<N>,
        qs: &[[f64; N]],
        poses: &mut [Matrix4<f64>],
    ) -> Option<Result<(), EvalError>> {
        dispatch(
            self,
            #[inline(always)]
            |q: &[F64x4; N]| frame.fk(q),
            Some(
                #[inline(always)]
                |q: &[F64x8; N]| frame.fk(q),
            ),
            qs,
            poses,
        )
    }

    /// [`fk_jacobian_batch_frame`] through this kernel; `None` (and nothing written) when
    /// the CPU cannot run it.
    pub fn fk_jacobian_batch_frame<const N: usize>(
        self,
        frame: &impl Frame<N>,
        qs: &[[f64; N]],
        poses: &mut [Matrix4<f64>],
        jacobians: &mut [SMatrix<f64, 6, N>],
    ) -> Option<Result<(), EvalError>> {
        dispatch(
            self,
            #[inline(always)]
            |q: &[F64x4; N]| frame.fk_jacobian(q),
            Some(
                #[inline(always)]
                |q: &[F64x8; N]| frame.fk_jacobian(q),
            ),
            qs,
            (poses, jacobians),
        )
    }
}

/// The `eval8` of a batch that has a closure at four lanes only.
fn four_only<const N: usize, O>() -> Option<fn(&[F64x8; N]) -> O> {
    None
}

/// The one kernel dispatch of every entry point: the batch of `qs` to `out`, evaluated by
/// `eval4` at four lanes or `eval8` at eight, through `kernel`. `None` (and nothing written)
/// when the CPU cannot run `kernel`, or when it is [`Kernel::Avx512`] and there is no `eval8`.
fn dispatch<const N: usize, S: lanes::Sink>(
    kernel: Kernel,
    eval4: impl Fn(&[F64x4; N]) -> S::Lanes<F64x4>,
    eval8: Option<impl Fn(&[F64x8; N]) -> S::Lanes<F64x8>>,
    qs: &[[f64; N]],
    out: S,
) -> Option<Result<(), EvalError>> {
    if !kernel.is_available() {
        return None;
    }
    Some(match kernel {
        Kernel::Portable => lanes::run(lanes::Portable, eval4, qs, out),
        // SAFETY: the CPU has AVX2 and FMA (`is_available`).
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2Fma => unsafe { avx2::run(eval4, qs, out) },
        // SAFETY: the CPU has AVX-512F, AVX2 and FMA (`is_available`).
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => unsafe { avx512::run(eval8?, qs, out) },
        #[cfg(not(target_arch = "x86_64"))]
        Kernel::Avx2Fma | Kernel::Avx512 => return None,
    })
}

/// The result of a kernel that this CPU has and that runs the batch (the `selected` ones).
fn ran(result: Option<Result<(), EvalError>>) -> Result<(), EvalError> {
    result.expect("the selected kernel runs on this CPU")
}

/// Poses of many configurations (`poses[k]` for `qs[k]`, base frame, m) with a generated
/// `fk_<frame>::<F64x4>`, through the fastest [`Kernel`] of the CPU. Errors, writing
/// nothing, if the lengths differ or a joint value is not finite.
pub fn fk_batch<const N: usize>(
    fk: impl Fn(&[F64x4; N]) -> Matrix4<F64x4>,
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
) -> Result<(), EvalError> {
    ran(Kernel::selected().fk_batch(fk, qs, poses))
}

/// [`fk_batch`] of a [`Frame`] (see [`batch_frame!`](crate::batch_frame)), through
/// [`Kernel::selected_for_frames`], which may run it at eight lanes.
pub fn fk_batch_frame<const N: usize>(
    frame: &impl Frame<N>,
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
) -> Result<(), EvalError> {
    ran(Kernel::selected_for_frames().fk_batch_frame(frame, qs, poses))
}

/// [`fk_jacobian_batch`] of a [`Frame`], through [`Kernel::selected_for_frames`].
pub fn fk_jacobian_batch_frame<const N: usize>(
    frame: &impl Frame<N>,
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
    jacobians: &mut [SMatrix<f64, 6, N>],
) -> Result<(), EvalError> {
    ran(Kernel::selected_for_frames().fk_jacobian_batch_frame(frame, qs, poses, jacobians))
}

/// Poses and space Jacobians of many configurations with a generated
/// `fk_jacobian_<frame>::<F64x4>`, through the fastest [`Kernel`] of the CPU. Errors,
/// writing nothing, if the lengths differ or a joint value is not finite.
pub fn fk_jacobian_batch<const N: usize>(
    fk_jacobian: impl Fn(&[F64x4; N]) -> (Matrix4<F64x4>, SMatrix<F64x4, 6, N>),
    qs: &[[f64; N]],
    poses: &mut [Matrix4<f64>],
    jacobians: &mut [SMatrix<f64, 6, N>],
) -> Result<(), EvalError> {
    ran(Kernel::selected().fk_jacobian_batch(fk_jacobian, qs, poses, jacobians))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generated::psm_classic as g;

    fn qs() -> Vec<[f64; g::N]> {
        let mut rng = crate::sample::SplitMix64(7);
        (0..203)
            .map(|_| {
                let mut q = [0.0; g::N];
                rng.fill_within(&g::LOWER, &g::UPPER, &mut q);
                q
            })
            .collect()
    }

    fn tool_tip() -> impl Frame<{ g::N }> {
        crate::batch_frame!(g::N, g::fk_tool_tip, g::fk_jacobian_tool_tip)
    }

    /// `(poses, jacobians, poses of fk alone)` of `qs` through kernel `k`: the closure
    /// entry points, or the [`Frame`] ones. Sentinels, so that an entry not written shows.
    #[allow(clippy::type_complexity)]
    fn run(
        k: Kernel,
        qs: &[[f64; g::N]],
        frames: bool,
    ) -> Option<(Vec<Matrix4<f64>>, Vec<g::Jacobian<f64>>, Vec<Matrix4<f64>>)> {
        let n = qs.len();
        let mut t = vec![Matrix4::repeat(f64::NAN); n];
        let mut j = vec![g::Jacobian::<f64>::repeat(f64::NAN); n];
        let mut f = vec![Matrix4::repeat(f64::NAN); n];
        if frames {
            k.fk_jacobian_batch_frame(&tool_tip(), qs, &mut t, &mut j)?
                .expect("valid batch");
            k.fk_batch_frame(&tool_tip(), qs, &mut f)?
                .expect("valid batch");
        } else {
            k.fk_jacobian_batch(g::fk_jacobian_tool_tip::<F64x4>, qs, &mut t, &mut j)?
                .expect("valid batch");
            k.fk_batch(
                #[inline(always)]
                |q: &[F64x4; g::N]| g::fk_tool_tip(q),
                qs,
                &mut f,
            )?
            .expect("valid batch");
        }
        Some((t, j, f))
    }

    fn available() -> Vec<Kernel> {
        Kernel::ALL
            .into_iter()
            .filter(|k| k.is_available())
            .collect()
    }

    /// Every kernel the CPU has, through both entry points, gives the same bits as the
    /// portable one, and all equal the scalar generated code to 1e-12, at every length of
    /// the last chunk (0 to 7 left over, for four and eight lanes).
    #[test]
    fn kernels_agree() {
        let all = qs();
        let available = available();
        let math = |k: poekin_math::Kernel| k.is_available();
        assert_eq!(
            available.contains(&Kernel::Avx2Fma),
            math(poekin_math::Kernel::Avx2Fma)
        );
        assert_eq!(
            available.contains(&Kernel::Avx512),
            math(poekin_math::Kernel::Avx512) && math(poekin_math::Kernel::Avx2Fma)
        );
        assert!(available.contains(&Kernel::selected()));
        assert!(available.contains(&Kernel::selected_for_frames()));
        assert_ne!(Kernel::selected(), Kernel::Avx512);
        let f64s = |bytes: usize| bytes / std::mem::size_of::<f64>();
        assert_eq!(Kernel::Avx512.lanes(), f64s(std::mem::size_of::<F64x8>()));
        assert_eq!(Kernel::Avx2Fma.lanes(), f64s(std::mem::size_of::<F64x4>()));
        assert_eq!(Kernel::Portable.lanes(), f64s(std::mem::size_of::<F64x4>()));
        let flat =
            |v: &[Matrix4<f64>]| v.iter().flat_map(|m| m.iter().copied()).collect::<Vec<_>>();
        let flat_j =
            |v: &[g::Jacobian<f64>]| v.iter().flat_map(|m| m.iter().copied()).collect::<Vec<_>>();
        let bits = |a: Vec<f64>| a.into_iter().map(f64::to_bits).collect::<Vec<_>>();
        for n in (0..=17).chain([203]) {
            let qs = &all[..n];
            let mut runs = Vec::new();
            for &k in &available {
                for frames in [false, true] {
                    let Some((t, j, f)) = run(k, qs, frames) else {
                        assert!(k == Kernel::Avx512 && !frames, "{k:?} refused");
                        continue;
                    };
                    for (i, q) in qs.iter().enumerate() {
                        let (te, je) = g::fk_jacobian_tool_tip(q);
                        let d = (t[i] - te)
                            .abs()
                            .max()
                            .max((j[i] - je).abs().max())
                            .max((f[i] - te).abs().max());
                        assert!(
                            d <= 1e-12,
                            "{k:?} frames {frames} n {n} configuration {i}: {d:e}"
                        );
                    }
                    runs.push((
                        (k, frames),
                        bits(flat(&t)),
                        bits(flat_j(&j)),
                        bits(flat(&f)),
                    ));
                }
            }
            let (_, t0, j0, f0) = &runs[0];
            for (k, t, j, f) in &runs[1..] {
                assert!(
                    t == t0 && j == j0 && f == f0,
                    "{k:?} differs from the portable kernel at n {n}"
                );
            }
        }
    }

    /// The lanes run the f64 `sin_cos_array`'s own kernel and the generated code's IEEE
    /// operations in the same order (no contraction into FMA), so every kernel gives the
    /// scalar generated code's bits, configuration by configuration, for every frame of the
    /// classic PSM that has two or more angles.
    #[test]
    fn kernels_give_the_scalar_bits() {
        let qs = &qs()[..23];
        let bits = |m: &[f64]| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for k in Kernel::ALL.into_iter().filter(|k| k.is_available()) {
            for frame in 0..g::FRAMES.len() {
                let mut t = vec![Matrix4::repeat(f64::NAN); qs.len()];
                let mut j = vec![g::Jacobian::<f64>::repeat(f64::NAN); qs.len()];
                if k == Kernel::Avx512 {
                    // All frames at eight lanes (the closure form has four).
                    struct ByIndex(usize);
                    impl Frame<{ g::N }> for ByIndex {
                        fn fk<T: Lane>(&self, q: &[T; g::N]) -> Pose<T> {
                            g::fk(self.0, q).expect("frame")
                        }
                        fn fk_jacobian<T: Lane>(
                            &self,
                            q: &[T; g::N],
                        ) -> (Pose<T>, SpaceJacobian<T, { g::N }>) {
                            g::fk_jacobian(self.0, q).expect("frame")
                        }
                    }
                    k.fk_jacobian_batch_frame(&ByIndex(frame), qs, &mut t, &mut j)
                } else {
                    k.fk_jacobian_batch(
                        |q: &[F64x4; g::N]| g::fk_jacobian(frame, q).expect("frame"),
                        qs,
                        &mut t,
                        &mut j,
                    )
                }
                .expect("available")
                .expect("valid batch");
                // `yaw`, the one frame with a single angle, takes `sin_cos_fast`: the scalar
                // f64 `sin_cos` (no FMA) there, the array kernel in the lanes; both are within
                // 1 ulp, so that frame agrees to a few ulps, not bit for bit.
                let one_angle = g::FRAMES[frame] == "yaw";
                for (i, q) in qs.iter().enumerate() {
                    let (te, je) = g::fk_jacobian(frame, q).expect("frame");
                    if one_angle {
                        let d = (t[i] - te).abs().max().max((j[i] - je).abs().max());
                        assert!(d <= 4.0 * f64::EPSILON, "{k:?} {frame} {i}: {d:e}");
                        continue;
                    }
                    assert_eq!(
                        bits(t[i].as_slice()),
                        bits(te.as_slice()),
                        "{k:?} {frame} {i}"
                    );
                    assert_eq!(
                        bits(j[i].as_slice()),
                        bits(je.as_slice()),
                        "{k:?} {frame} {i}"
                    );
                }
            }
        }
    }

    /// Bad input: an error from every kernel through either entry point, and not one output
    /// written.
    #[test]
    fn kernels_reject_bad_input_writing_nothing() {
        let mut qs = qs()[..9].to_vec();
        qs[8][5] = f64::INFINITY;
        let not_finite = EvalError::BatchNotFinite {
            configuration: 8,
            index: 5,
            value: f64::INFINITY,
        };
        let length = EvalError::BatchLength {
            configurations: 8,
            outputs: 9,
        };
        for k in available() {
            let mut t = vec![Matrix4::repeat(7.0); 9];
            let mut j = vec![g::Jacobian::<f64>::repeat(7.0); 9];
            let f = tool_tip();
            let errors = [
                k.fk_jacobian_batch_frame(&f, &qs, &mut t, &mut j),
                k.fk_batch_frame(&f, &qs[..8], &mut t),
                k.fk_jacobian_batch_frame(&f, &qs[..8], &mut t[..8], &mut j),
                k.fk_jacobian_batch(g::fk_jacobian_tool_tip::<F64x4>, &qs, &mut t, &mut j),
                k.fk_batch(g::fk_tool_tip::<F64x4>, &qs[..8], &mut t),
                k.fk_jacobian_batch(
                    g::fk_jacobian_tool_tip::<F64x4>,
                    &qs[..8],
                    &mut t[..8],
                    &mut j,
                ),
            ];
            for (i, e) in errors.into_iter().enumerate() {
                let Some(e) = e else {
                    assert!(k == Kernel::Avx512 && i >= 3, "{k:?} refused call {i}");
                    continue;
                };
                let want = if i % 3 == 0 { &not_finite } else { &length };
                assert_eq!(e.as_ref().unwrap_err(), want, "{k:?} call {i}");
            }
            assert!(
                t.iter().all(|m| m.iter().all(|&x| x == 7.0)),
                "{k:?} wrote on error"
            );
            assert!(
                j.iter().all(|m| m.iter().all(|&x| x == 7.0)),
                "{k:?} wrote on error"
            );
        }
    }
}
