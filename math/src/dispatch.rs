//! Run-time choice of the f64 array kernel behind [`SinCos::sin_cos_array`](crate::SinCos).
//!
//! A default x86-64 build may only assume SSE2, which has no FMA and two lanes per
//! instruction; nearly every x86-64 CPU in use has AVX2 and FMA. `sin_cos_array` therefore
//! picks its kernel at the first call (`std::is_x86_feature_detected!`, or at compile time
//! in a build for a CPU with both) and keeps the choice in a static byte, so a call costs a
//! relaxed load and a predictable branch, no `cpuid`.
//!
//! Why not the `multiversion` crate: it clones a function per target and relies on the
//! compiler to vectorise each clone, and a generic function (here, over the array
//! length) gets its "direct" dispatcher, a feature test per call as here (its cached
//! function pointer, "indirect", cannot be generic). The FMA kernel is a different
//! algorithm (an exact one-FMA reduction), written with `core::arch` intrinsics; in a clone
//! without FMA, `f64::mul_add` would be a libm call. So there is nothing for it to generate,
//! and it would add a proc-macro tree to every build of generated code.

use std::sync::atomic::{AtomicU8, Ordering};

/// An implementation of the f64 array sin/cos (`SinCos::sin_cos_array`), all within 1 ulp.
///
/// Exposed so that tests and benchmarks can run each one on a CPU that has it; generated
/// code never names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// [`sin_cos_lanes`](crate::sin_cos_lanes): branch-free Rust, vectorised by the
    /// compiler for the build's target (SSE2, two lanes, in a default x86-64 build).
    Portable,
    /// AVX2 and FMA intrinsics, four lanes (x86-64 CPUs that have both, checked at run time).
    Avx2Fma,
}

impl Kernel {
    /// Every kernel, available on this CPU or not.
    pub const ALL: [Kernel; 2] = [Kernel::Portable, Kernel::Avx2Fma];

    /// Whether this CPU can run the kernel.
    #[inline(always)]
    pub fn is_available(self) -> bool {
        match self {
            Kernel::Portable => true,
            Kernel::Avx2Fma => has_avx2_fma(),
        }
    }

    /// The kernel `sin_cos_array` uses: the fastest one this CPU has, unless the environment
    /// variable `POEKIN_MATH_KERNEL=portable` (read once, at the first call) asks for the
    /// portable one, for comparisons. Any other value than `portable` or `auto` is reported
    /// once on stderr and ignored.
    #[inline(always)]
    pub fn selected() -> Kernel {
        match SELECTED.load(Ordering::Relaxed) {
            AVX2_FMA => Kernel::Avx2Fma,
            PORTABLE => Kernel::Portable,
            _ => select(),
        }
    }

    /// `(sin, cos)` of every angle of `x` (rad) through this kernel, or `None` when the CPU
    /// cannot run it.
    #[inline]
    pub fn sin_cos<const L: usize>(self, x: [f64; L]) -> Option<([f64; L], [f64; L])> {
        match self {
            Kernel::Portable => Some(crate::sin_cos_lanes(x)),
            Kernel::Avx2Fma => {
                #[cfg(target_arch = "x86_64")]
                if has_avx2_fma() {
                    // SAFETY: the CPU has AVX2 and FMA (checked just above).
                    return Some(unsafe { crate::avx2_fma::sin_cos(x) });
                }
                None
            }
        }
    }
}

/// AVX2 and FMA: known at compile time, else std's cached run-time test.
#[inline(always)]
fn has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        (cfg!(target_feature = "avx2") && cfg!(target_feature = "fma"))
            || (std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

const UNKNOWN: u8 = 0;
const PORTABLE: u8 = 1;
const AVX2_FMA: u8 = 2;

/// [`Kernel::selected`], once known (a relaxed load per call: every thread that races on the
/// first call computes the same value).
static SELECTED: AtomicU8 = AtomicU8::new(UNKNOWN);

#[cold]
fn select() -> Kernel {
    let forced = match std::env::var("POEKIN_MATH_KERNEL") {
        Ok(v) if v == "portable" => Some(Kernel::Portable),
        Ok(v) if v == "auto" => None,
        Ok(v) => {
            eprintln!(
                "poekin-math: ignoring POEKIN_MATH_KERNEL={v:?} (expected \"portable\" or \"auto\")"
            );
            None
        }
        Err(_) => None,
    };
    let k = forced.unwrap_or(if has_avx2_fma() {
        Kernel::Avx2Fma
    } else {
        Kernel::Portable
    });
    let code = match k {
        Kernel::Portable => PORTABLE,
        Kernel::Avx2Fma => AVX2_FMA,
    };
    SELECTED.store(code, Ordering::Relaxed);
    k
}

/// The body of `<f64 as SinCos>::sin_cos_array`.
#[inline(always)]
pub(crate) fn sin_cos_array<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    #[cfg(target_arch = "x86_64")]
    if Kernel::selected() == Kernel::Avx2Fma {
        // SAFETY: selected() picks Avx2Fma only where has_avx2_fma() holds.
        return unsafe { crate::avx2_fma::sin_cos(x) };
    }
    crate::sin_cos_lanes(x)
}
