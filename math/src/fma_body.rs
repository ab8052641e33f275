//! The reduction and polynomials shared by the AVX2 (`avx2_fma.rs`, four lanes) and AVX-512
//! (`avx512.rs`, eight lanes) kernels, written once over the intrinsic names of a width, so
//! that both run the same operations in the same order (and give the same bits). The lane
//! tests and the quadrant step differ (vector compares and blends against mask registers)
//! and stay in each kernel.

/// Expands to `(t, r1, d, ks, kc)` for the vector `x`: `t` holds `n = round(x 2/pi)` in its
/// low mantissa bits, `r1 = x - n P1` (exact), `d = r1 - y0` (for the Sterbenz test), and
/// `ks`, `kc` are sin and cos of the reduced argument `y0 + y1` (fdlibm's `__kernel_sin`
/// and `__kernel_cos` with FMA). The error analysis is in `avx2_fma.rs`.
macro_rules! fma_sin_cos_body {
    ($x:expr; set1 = $set1:ident, mul = $mul:ident, add = $add:ident, sub = $sub:ident,
     fmadd = $fmadd:ident, fnmadd = $fnmadd:ident, fmsub = $fmsub:ident) => {{
        use $crate::avx2_fma::{P1, P2, P3};
        use $crate::sincos::{C1, C2, C3, C4, C5, C6, INV_PIO2, S1, S2, S3, S4, S5, S6, TO_INT};
        let k = $set1;
        let x = $x;
        let t = $fmadd(x, k(INV_PIO2), k(TO_INT));
        let f = $sub(t, k(TO_INT));
        let r1 = $fnmadd(f, k(P1), x); // exact (avx2_fma.rs)
        let y0 = $fnmadd(f, k(P2), r1);
        let d = $sub(r1, y0);
        let y1 = $fnmadd(f, k(P3), $fnmadd(f, k(P2), d));

        let z = $mul(y0, y0);
        let w = $mul(z, z);

        // sin(y0 + y1), fdlibm's __kernel_sin.
        let p1 = $fmadd(z, $fmadd(z, k(S4), k(S3)), k(S2));
        let p2 = $fmadd(z, k(S6), k(S5));
        let r = $fmadd($mul(z, w), p2, p1);
        let v = $mul(z, y0);
        let a = $fnmadd(v, r, $mul(k(0.5), y1)); // y1/2 - v r
        let b = $fmsub(z, a, y1); // z (y1/2 - v r) - y1
        let ks = $sub(y0, $fnmadd(v, k(S1), b));

        // cos(y0 + y1), fdlibm's __kernel_cos.
        let q1 = $fmadd(z, $fmadd(z, k(C3), k(C2)), k(C1));
        let q2 = $fmadd(z, $fmadd(z, k(C6), k(C5)), k(C4));
        let rc = $fmadd(z, q1, $mul($mul(w, w), q2));
        let hz = $mul(k(0.5), z);
        let one = k(1.0);
        let wc = $sub(one, hz);
        // (1 - wc) - hz: the rounding error of 1 - hz, exactly; zlo/2 that of y0^2/2.
        let zlo = $fmsub(y0, y0, z);
        let e = $fnmadd(k(0.5), zlo, $sub($sub(one, wc), hz));
        let tail = $fmsub(z, rc, $mul(y0, y1));
        let kc = $add(wc, $add(e, tail));
        (t, r1, d, ks, kc)
    }};
}
pub(crate) use fma_sin_cos_body;
