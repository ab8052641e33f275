//! Run-time choice of the f64 array kernel behind [`SinCos::sin_cos_array`](crate::SinCos).
//!
//! A default x86-64 build may only assume SSE2, which has no FMA and two lanes per
//! instruction; nearly every x86-64 CPU in use has AVX2 and FMA. `sin_cos_array` therefore
//! picks its kernel at the first call (`std::is_x86_feature_detected!`, or at compile time
//! in a build for a CPU with both) and keeps the choice in a static byte, so a call costs a
//! relaxed load and a predictable branch, no `cpuid`.
//!
//! The AVX-512 kernel is not the default although it runs fewer than half the AVX2 one's
//! instructions: in the generated kinematics it was slower on the Xeons measured, the
//! signature of the core's lower clock while 512-bit floating-point instructions run, which
//! the scalar code around the call pays too (the kernel alone in a loop is faster). The
//! measurements are in the repository's `docs/benchmarks.md` ("The AVX-512 sin/cos kernel")
//! and this crate's README. `POEKIN_MATH_KERNEL=avx512` selects it, for comparisons and for
//! CPUs without that penalty.
//!
//! The intrinsics kernels cannot be inlined into generated code (compiled without their
//! target features), so they are calls. For the short arrays of generated kinematics (at
//! most eight angles) the AVX2 kernel takes the angles in registers and stores whole
//! vectors into one aligned buffer that every kernel writes (see `run_short`): generated FK
//! is one chain of dependent work, and a vector load of the caller's scalar stores, or a
//! scalar load of a masked store, cannot be store-forwarded, so it waited for the cache on
//! every call. Longer arrays go through two pointers into the returned pair (see `run`).
//!
//! Why not the `multiversion` crate: it clones a function per target and relies on the
//! compiler to vectorise each clone, and a generic function (here, over the array
//! length) gets its "direct" dispatcher, a feature test per call as here (its cached
//! function pointer, "indirect", cannot be generic). The FMA kernel is a different
//! algorithm (an exact one-FMA reduction), written with `core::arch` intrinsics; in a clone
//! without FMA, `f64::mul_add` would be a libm call. So there is nothing for it to generate,
//! and it would add a proc-macro tree to every build of generated code.

use std::mem::MaybeUninit;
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
    /// AVX-512F intrinsics, eight lanes with lane masks for shorter arrays (x86-64 CPUs that
    /// have it, checked at run time); the same operations as [`Kernel::Avx2Fma`], so the
    /// same results bit for bit. Used only when `POEKIN_MATH_KERNEL=avx512` asks for it
    /// ([`Kernel::selected`]).
    Avx512,
}

impl Kernel {
    /// Every kernel, available on this CPU or not.
    pub const ALL: [Kernel; 3] = [Kernel::Portable, Kernel::Avx2Fma, Kernel::Avx512];

    /// Whether this CPU can run the kernel.
    #[inline(always)]
    pub fn is_available(self) -> bool {
        match self {
            Kernel::Portable => true,
            Kernel::Avx2Fma => has_avx2_fma(),
            Kernel::Avx512 => has_avx512(),
        }
    }

    /// The name `POEKIN_MATH_KERNEL` takes for this kernel.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Avx2Fma => "avx2_fma",
            Kernel::Avx512 => "avx512",
        }
    }

    /// The kernel `sin_cos_array` uses: AVX2 + FMA where the CPU has both, else portable
    /// (AVX-512 is slower in generated kinematics on the CPU measured, see the crate README),
    /// unless the environment variable `POEKIN_MATH_KERNEL` (read once, at the first call)
    /// names another: `portable`, `avx2_fma`, `avx512` (each where the CPU has it) or `auto`.
    /// Any other value, or a kernel this CPU lacks, is reported once on stderr and ignored.
    #[inline(always)]
    pub fn selected() -> Kernel {
        match SELECTED.load(Ordering::Relaxed) {
            AVX512 => Kernel::Avx512,
            AVX2_FMA => Kernel::Avx2Fma,
            PORTABLE => Kernel::Portable,
            _ => select(),
        }
    }

    /// `(sin, cos)` of every angle of `x` (rad) through this kernel, or `None` when the CPU
    /// cannot run it.
    #[inline]
    pub fn sin_cos<const L: usize>(self, x: [f64; L]) -> Option<([f64; L], [f64; L])> {
        if !self.is_available() {
            return None;
        }
        // SAFETY: the CPU can run self (checked just above).
        Some(unsafe { run(self, x) })
    }
}

/// AVX-512F: known at compile time, else std's cached run-time test (which also checks that
/// the OS saves the 512-bit state).
#[inline(always)]
fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        cfg!(target_feature = "avx512f") || std::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether this CPU has AVX2 and FMA: known at compile time (a build for a target with both),
/// else std's cached run-time test. The one detection of poekin: the SIMD kernels here, the
/// batch lanes of `poekin` and the generated dynamics' AVX2 builds all ask it.
#[inline(always)]
pub fn has_avx2_fma() -> bool {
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
const AVX512: u8 = 3;

/// [`Kernel::selected`], once known (a relaxed load per call: every thread that races on the
/// first call computes the same value).
static SELECTED: AtomicU8 = AtomicU8::new(UNKNOWN);

#[cold]
fn select() -> Kernel {
    // Not Avx512 (module docs).
    let best = if has_avx2_fma() {
        Kernel::Avx2Fma
    } else {
        Kernel::Portable
    };
    let k = match std::env::var("POEKIN_MATH_KERNEL") {
        Err(_) => best,
        Ok(v) if v == "auto" => best,
        Ok(v) => match Kernel::ALL.into_iter().find(|k| k.name() == v) {
            Some(k) if k.is_available() => k,
            Some(_) => {
                eprintln!("poekin-math: ignoring POEKIN_MATH_KERNEL={v:?} (not on this CPU)");
                best
            }
            None => {
                let names: Vec<&str> = Kernel::ALL.iter().map(|k| k.name()).collect();
                eprintln!(
                    "poekin-math: ignoring POEKIN_MATH_KERNEL={v:?} (expected \"auto\" or one of {names:?})"
                );
                best
            }
        },
    };
    let code = match k {
        Kernel::Portable => PORTABLE,
        Kernel::Avx2Fma => AVX2_FMA,
        Kernel::Avx512 => AVX512,
    };
    SELECTED.store(code, Ordering::Relaxed);
    k
}

/// The body of `<f64 as SinCos>::sin_cos_array`.
#[inline(always)]
pub(crate) fn sin_cos_array<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    // SAFETY: selected() picks a kernel only where is_available() holds.
    unsafe { run(Kernel::selected(), x) }
}

/// `(sin, cos)` of every lane of `x` through kernel `k`.
///
/// Every kernel writes into one `MaybeUninit` pair, which the scalar code also fills when a
/// lane needs it: with a value returned per path, the compiler merges them by copying both
/// arrays on every call (12 loads and 12 stores for six lanes, measured).
///
/// # Safety
/// The CPU must be able to run `k` ([`Kernel::is_available`]).
#[inline(always)]
unsafe fn run<const L: usize>(k: Kernel, x: [f64; L]) -> ([f64; L], [f64; L]) {
    if L <= 8 {
        // SAFETY: the caller's contract.
        return unsafe { run_short(k, x) };
    }
    let mut out = MaybeUninit::<([f64; L], [f64; L])>::uninit();
    let p = out.as_mut_ptr();
    // SAFETY: in bounds of `out`; each points to the L lanes of one of its arrays.
    let (sp, cp) = unsafe {
        (
            std::ptr::addr_of_mut!((*p).0).cast::<f64>(),
            std::ptr::addr_of_mut!((*p).1).cast::<f64>(),
        )
    };
    let fast = match k {
        // SAFETY: the caller vouches for the CPU.
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => unsafe { crate::avx512::sin_cos_into(&x, sp, cp) },
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2Fma => unsafe { crate::avx2_fma::sin_cos_into(&x, sp, cp) },
        _ => {
            // f64 has no invalid bit patterns: zeros first, then every lane overwritten.
            // SAFETY: sp and cp point to L f64 each within `out`, which nothing else borrows.
            let (s, c) = unsafe {
                sp.write_bytes(0, L);
                cp.write_bytes(0, L);
                (&mut *sp.cast::<[f64; L]>(), &mut *cp.cast::<[f64; L]>())
            };
            crate::lanes::sin_cos_lanes_into(&x, s, c)
        }
    };
    if !fast {
        out.write(crate::lanes::scalar(x));
    }
    // SAFETY: the kernel wrote every lane of both, or the scalar code just did.
    unsafe { out.assume_init() }
}

/// The sines and cosines of up to eight angles, in whole aligned vectors: the one object
/// every kernel writes for a short array (see [`run_short`]).
#[repr(C, align(32))]
pub(crate) struct Short {
    pub(crate) s: [f64; 8],
    pub(crate) c: [f64; 8],
}

/// [`run`] for `L <= 8`, the arrays of generated kinematics.
///
/// The AVX2 kernel takes the angles in registers and stores whole vectors into a [`Short`]
/// (see `avx2_fma::sin_cos_regs` for why), and the other kernels write their lanes into the
/// same object, so that the lanes the caller reads come from that one place on every path
/// and are not copied into another pair first.
///
/// # Safety
/// The CPU must be able to run `k` ([`Kernel::is_available`]); `L <= 8`.
#[inline(always)]
unsafe fn run_short<const L: usize>(k: Kernel, x: [f64; L]) -> ([f64; L], [f64; L]) {
    let mut out = MaybeUninit::<Short>::uninit();
    let p = out.as_mut_ptr();
    // SAFETY: in bounds of `out`; each points to the 8 lanes of one of its arrays.
    let (sp, cp) = unsafe {
        (
            std::ptr::addr_of_mut!((*p).s).cast::<f64>(),
            std::ptr::addr_of_mut!((*p).c).cast::<f64>(),
        )
    };
    match k {
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2Fma => {
            let a = |i: usize| if i < L { x[i] } else { 0.0 };
            let (a0, a1, a2, a3, a4, a5, a6, a7) = (a(0), a(1), a(2), a(3), a(4), a(5), a(6), a(7));
            // SAFETY: the caller vouches for the CPU; p is valid for writing a Short.
            // SAFETY: the caller vouches for the CPU; p is valid for writing a Short.
            let ok =
                unsafe { crate::avx2_fma::sin_cos_regs::<L>(a0, a1, a2, a3, a4, a5, a6, a7, p) };
            if !ok {
                // From the registers again, so that the angles need not be stored for the
                // rare path on every call.
                // SAFETY: sp and cp point into `out`'s eight-lane arrays; L <= 8.
                unsafe { scalar_short::<L, _>([a0, a1, a2, a3, a4, a5, a6, a7], sp, cp) };
            }
        }
        // SAFETY: the caller vouches for the CPU; L <= 8 lanes fit in each array.
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => {
            if !unsafe { crate::avx512::sin_cos_into(&x, sp, cp) } {
                // SAFETY: sp and cp point into `out`'s eight-lane arrays; L <= 8.
                unsafe { scalar_short::<L, _>(x, sp, cp) };
            }
        }
        _ => {
            // An even number of lanes: the compiler's SSE2 code (a default build) works in
            // pairs, and an odd tail lane would run alone.
            let mut x8 = [0.0; 8];
            x8[..L].copy_from_slice(&x);
            // SAFETY: sp and cp point to 8 f64 each within `out`, which nothing else borrows;
            // f64 has no invalid bit patterns.
            let (s, c) = unsafe {
                sp.write_bytes(0, 8);
                cp.write_bytes(0, 8);
                (&mut *sp.cast::<[f64; 8]>(), &mut *cp.cast::<[f64; 8]>())
            };
            if !even_lanes::<L>(&x8, s, c) {
                // SAFETY: sp and cp point into `out`'s eight-lane arrays; L <= 8.
                unsafe { scalar_short::<L, _>(x, sp, cp) };
            }
        }
    }
    // SAFETY: lanes 0..L of both arrays were written above (a kernel or the scalar code); the
    // lanes beyond L are never read.
    let (s, c) = unsafe { (&*sp.cast::<[f64; L]>(), &*cp.cast::<[f64; L]>()) };
    (*s, *c)
}

/// The scalar code for the first `L` lanes of `x` into `sp` and `cp` (the rare lanes of
/// [`run_short`]; `x` may have more lanes, which are ignored).
///
/// # Safety
/// `sp` and `cp` must each be valid for writing `L` f64; `L <= M`.
#[cold]
#[inline(never)]
unsafe fn scalar_short<const L: usize, const M: usize>(x: [f64; M], sp: *mut f64, cp: *mut f64) {
    let (s, c) = crate::lanes::scalar(x);
    // SAFETY: the caller's contract.
    unsafe {
        sp.copy_from_nonoverlapping(s.as_ptr(), L);
        cp.copy_from_nonoverlapping(c.as_ptr(), L);
    }
}

/// [`lanes::sin_cos_lanes_into`](crate::lanes::sin_cos_lanes_into) of the first `L` lanes of
/// `x` rounded up to an even count (the padding lanes are zeros, always ordinary); whether
/// every lane is ordinary.
#[inline(always)]
fn even_lanes<const L: usize>(x: &[f64; 8], s: &mut [f64; 8], c: &mut [f64; 8]) -> bool {
    #[inline(always)]
    fn first<const K: usize>(x: &[f64; 8], s: &mut [f64; 8], c: &mut [f64; 8]) -> bool {
        let (x, s, c) = (
            x.first_chunk::<K>(),
            s.first_chunk_mut::<K>(),
            c.first_chunk_mut::<K>(),
        );
        match (x, s, c) {
            (Some(x), Some(s), Some(c)) => crate::lanes::sin_cos_lanes_into(x, s, c),
            _ => unreachable!("K <= 8"),
        }
    }
    match L {
        0 => true,
        1 | 2 => first::<2>(x, s, c),
        3 | 4 => first::<4>(x, s, c),
        5 | 6 => first::<6>(x, s, c),
        _ => first::<8>(x, s, c),
    }
}
