//! [`sin_cos`](crate::sin_cos) over an array of lanes, written without per-lane branches so
//! that the compiler vectorises it (AVX2 when the caller is compiled for it, SSE2 otherwise).
//!
//! The scalar code branches on whether the reduction cancels; here every lane takes the
//! second Cody–Waite round (118 bits of pi/2, with the rounding error of its subtraction
//! kept), which is at least as accurate as the first alone. A lane within `2^-48 |x|` of a
//! multiple of pi/2 (fdlibm's third round), out of range, or NaN sends the whole array to the
//! scalar code; among random arguments that happens with probability about 2^-40.

#[cfg(target_arch = "x86_64")]
use crate::Kernel;
use crate::sincos::{INV_PIO2, PIO2_1, PIO2_2, PIO2_2T, TO_INT, k_cos, k_sin, sin_cos_outside};

/// `2^20 * pi/2` rounded down to its upper word: the scalar code's range.
const LIMIT: f64 = f64::from_bits(0x4139_21FB_0000_0000);
/// 2^-48: a remainder below `2^-48 |x|` needs the third round.
const CANCEL: f64 = f64::from_bits(0x3CF0_0000_0000_0000);

/// `(sin x, cos x)` of every lane, each within 1 ulp (the bound of [`crate::sin_cos`]).
#[inline(always)]
pub fn sin_cos_lanes<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    if !sin_cos_lanes_into(&x, &mut s, &mut c) {
        return scalar(x);
    }
    (s, c)
}

/// The body of [`sin_cos_lanes`]: writes every lane of `s` and `c` and returns whether all
/// of them are ordinary (if not, the caller redoes the array with [`scalar`]). Out-parameters
/// so that `sin_cos_array` can have every kernel write into one object (`dispatch.rs`).
#[inline(always)]
pub(crate) fn sin_cos_lanes_into<const L: usize>(
    x: &[f64; L],
    s: &mut [f64; L],
    c: &mut [f64; L],
) -> bool {
    let mut rare = false;
    for l in 0..L {
        let x = x[l];
        let t = x * INV_PIO2 + TO_INT;
        // The low mantissa bits of t hold n (two's complement) since TO_INT = 1.5 * 2^52.
        let n = t.to_bits();
        let f = t - TO_INT;
        let r = x - f * PIO2_1;
        let w = f * PIO2_2;
        let r2 = r - w;
        let w2 = f * PIO2_2T - ((r - r2) - w);
        let y0 = r2 - w2;
        let y1 = (r2 - y0) - w2;
        rare |= (x.abs() >= LIMIT) | x.is_nan() | (y0.abs() < x.abs() * CANCEL);
        let ks = k_sin(y0, y1);
        let kc = k_cos(y0, y1);
        let odd = n & 1 != 0;
        let (a, b) = if odd { (kc, ks) } else { (ks, kc) };
        s[l] = if n & 2 != 0 { -a } else { a };
        c[l] = if n.wrapping_add(1) & 2 != 0 { -b } else { b };
    }
    !rare
}

/// Every lane through the scalar code (rare lanes of the vector kernels).
#[cold]
#[inline(never)]
pub(crate) fn scalar<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    let sc = x.map(|x| {
        if x.abs() < LIMIT {
            crate::sin_cos(x)
        } else {
            sin_cos_outside(x)
        }
    });
    (sc.map(|v| v.0), sc.map(|v| v.1))
}

/// simba's array lanes, the vectors of `SinCos for AutoSimd<[f64; L]>`.
pub(crate) type Row<const L: usize> = simba::simd::AutoSimd<[f64; L]>;

/// `(sin, cos)` of every lane of every vector (the angle vectors of one generated function
/// at simba's array lanes), each within 1 ulp, through the same kernel as the f64
/// `sin_cos_array` ([`Kernel::selected`]): the lanes of a batch give the bits of the scalar
/// generated code, configuration by configuration.
///
/// The FMA kernels are `#[inline]` `#[target_feature]` functions: in a caller compiled for
/// their features (`poekin::batch`'s AVX2 or AVX-512 loop, into which the generated code is
/// inlined) they run inline, elsewhere as a call. The AVX2 and AVX-512 kernels give the same
/// bits, so either serves where the choice is not `Portable`; vectors of a multiple of eight
/// lanes take the AVX-512 one where the CPU has it (a whole vector per instruction), others
/// the AVX2 one. Like `dispatch::run`, every kernel writes into the one returned object
/// (no arrays copied).
#[inline(always)]
pub(crate) fn sin_cos_rows<const L: usize, const M: usize>(
    x: &[Row<L>; M],
) -> ([Row<L>; M], [Row<L>; M]) {
    let mut out = std::mem::MaybeUninit::<([Row<L>; M], [Row<L>; M])>::uninit();
    let p = out.as_mut_ptr();
    // SAFETY: in bounds of `out`; each points to the M vectors of one of its arrays.
    let (sp, cp) = unsafe {
        (
            std::ptr::addr_of_mut!((*p).0).cast::<Row<L>>(),
            std::ptr::addr_of_mut!((*p).1).cast::<Row<L>>(),
        )
    };
    let k = Kernel::selected();
    let fast = match k {
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2Fma | Kernel::Avx512 => {
            if L.is_multiple_of(8) && (k == Kernel::Avx512 || has_avx512()) {
                // SAFETY: the CPU has AVX-512F (selected, or just tested); sp and cp are
                // valid for M vectors each.
                unsafe { crate::avx512::sin_cos_rows(x, sp, cp) }
            } else if k == Kernel::Avx2Fma || Kernel::Avx2Fma.is_available() {
                // SAFETY: the CPU has AVX2 and FMA (selected, or just tested); as above.
                unsafe { crate::avx2_fma::sin_cos_rows(x, sp, cp) }
            } else {
                // SAFETY: k is Avx512 (neither of the others), so the CPU has AVX-512F.
                unsafe { crate::avx512::sin_cos_rows(x, sp, cp) }
            }
        }
        // SAFETY: sp and cp are valid for M vectors each, which nothing else borrows.
        _ => unsafe { portable_rows(x, sp, cp) },
    };
    if !fast {
        // SAFETY: as above.
        unsafe { scalar_rows(x, sp, cp) };
    }
    // Every path writes into the one `out`: with a pair returned per path, the compiler
    // copied one into the other on every call (a 320-byte memcpy for five rows of four).
    // SAFETY: the kernel wrote every lane of every vector of both arrays (a vector's only
    // field is its lanes), or the scalar code just did.
    unsafe { out.assume_init() }
}

/// Whether the CPU has AVX-512F (std caches the answer; tested only for rows of eight lanes).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn has_avx512() -> bool {
    Kernel::Avx512.is_available()
}

/// [`sin_cos_lanes`] row by row into `sp` and `cp`; whether every lane is ordinary. Out of
/// line, so that a caller compiled for AVX2 does not carry a second, unused copy of the lane
/// code (it runs only where the CPU or `POEKIN_MATH_KERNEL` chose the portable kernel).
///
/// # Safety
/// `sp` and `cp` must each be valid for writing `M` rows.
#[inline(never)]
unsafe fn portable_rows<const L: usize, const M: usize>(
    x: &[Row<L>; M],
    sp: *mut Row<L>,
    cp: *mut Row<L>,
) -> bool {
    let mut fast = true;
    for (m, x) in x.iter().enumerate() {
        let (mut s, mut c) = ([0.0; L], [0.0; L]);
        fast &= sin_cos_lanes_into(&x.0, &mut s, &mut c);
        // SAFETY: m < M, the caller's contract.
        unsafe {
            sp.add(m).write(simba::simd::AutoSimd(s));
            cp.add(m).write(simba::simd::AutoSimd(c));
        }
    }
    fast
}

/// Every lane of every row through the scalar code into `sp` and `cp` (rows with a rare
/// lane).
///
/// # Safety
/// `sp` and `cp` must each be valid for writing `M` rows.
#[cold]
#[inline(never)]
unsafe fn scalar_rows<const L: usize, const M: usize>(
    x: &[Row<L>; M],
    sp: *mut Row<L>,
    cp: *mut Row<L>,
) {
    for (m, x) in x.iter().enumerate() {
        let (s, c) = scalar(x.0);
        // SAFETY: m < M, the caller's contract.
        unsafe {
            sp.add(m).write(simba::simd::AutoSimd(s));
            cp.add(m).write(simba::simd::AutoSimd(c));
        }
    }
}
