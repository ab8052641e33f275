//! Payne–Hanek reduction for `|x| >= 2^20 * pi/2`: `x * 2/pi` modulo 4 from a 192-bit window
//! of the bits of 2/pi, in integer arithmetic, so that every finite double up to `f64::MAX` is
//! reduced with at least 2^-66 relative accuracy (the closest a double comes to a multiple of
//! pi/2 is about 2^-61 of its own size, so no cancellation is lost).
//!
//! The platform's `f64::sin_cos` is no substitute: glibc's is 179 ulp off at
//! `x = 1712898373397216` (sin x = -2.07e-15), a case in `tests/reference/sincos_table.txt`.

/// The first 1280 bits of 2/pi after the binary point (big-endian 64-bit words), after one
/// zero word for the (zero) bits before it; from mpmath at 1500 bits. The first words agree
/// with fdlibm's `ipio2` table (a test checks them).
const TWO_OVER_PI: [u64; 21] = [
    0,
    0xA2F9_836E_4E44_1529,
    0xFC27_57D1_F534_DDC0,
    0xDB62_9599_3C43_9041,
    0xFE51_63AB_DEBB_C561,
    0xB724_6E3A_424D_D2E0,
    0x0649_2EEA_09D1_921C,
    0xFE1D_EB1C_B129_A73E,
    0xE882_35F5_2EBB_4484,
    0xE99C_7026_B45F_7E41,
    0x3991_D639_8353_39F4,
    0x9C84_5F8B_BDF9_283B,
    0x1FF8_97FF_DE05_980F,
    0xEF2F_118B_5A0A_6D1F,
    0x6D36_7ECF_27CB_09B7,
    0x4F46_3F66_9E5F_EA2D,
    0x7527_BAC7_EBE5_F17B,
    0x3D07_39F7_8A52_92EA,
    0x6BFB_5FB1_1F8D_5D08,
    0x5603_3046_FC7B_6BAB,
    0xF0CF_BC20_9AF4_361D,
];

/// 64 bits of [`TWO_OVER_PI`] starting at bit position `p` (0 = most significant bit of the
/// padding word).
#[inline(always)]
fn window(p: usize) -> u64 {
    let (k, b) = (p / 64, p % 64);
    if b == 0 {
        TWO_OVER_PI[k]
    } else {
        (TWO_OVER_PI[k] << b) | (TWO_OVER_PI[k + 1] >> (64 - b))
    }
}

/// Dekker's exact product `a * b = p + e` without FMA (baseline x86-64 has none).
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let split = |a: f64| {
        let t = 134_217_729.0 * a; // 2^27 + 1
        let hi = t - (t - a);
        (hi, a - hi)
    };
    let p = a * b;
    let ((ah, al), (bh, bl)) = (split(a), split(b));
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// `x = n * pi/2 + y0 + y1` with `|y0 + y1| <= pi/4`, for finite `|x| >= 2^20 * pi/2`.
pub(crate) fn rem_pio2_large(x: f64) -> (i32, f64, f64) {
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let m = (bits & ((1 << 52) - 1)) | (1 << 52);
    // |x| = m * 2^e. Bit i of 2/pi (i = 1 right after the point) weighs m * 2^(e - i) in
    // |x| * 2/pi; for i <= e - 2 that is a multiple of 4, so the window starts at i = e - 1.
    let e = exp - 1075;
    // Bit i sits at table position i + 63; e - 1 >= -32 here, so the position is >= 30.
    let p = (e - 1 + 63) as usize;
    let (w0, w1, w2) = (window(p), window(p + 64), window(p + 128));
    // X = m * (w0 w1 w2) mod 2^192; |x| * 2/pi = X / 2^190 mod 4 (truncation error < 2^-137).
    let m = u128::from(m);
    let p2 = m * u128::from(w2);
    let p1 = m * u128::from(w1) + (p2 >> 64);
    let hi = (m as u64).wrapping_mul(w0).wrapping_add((p1 >> 64) as u64);
    let (mid, low) = (p1 as u64, p2 as u64);
    let mut n = (hi >> 62) as i32;
    // The first 128 bits of the fraction; as i128 a fraction >= 1/2 reads as fraction - 1.
    let frac = (u128::from(hi) << 66) | (u128::from(mid) << 2) | u128::from(low >> 62);
    let f = frac as i128;
    n += (frac >> 127) as i32;
    let f_hi = f as f64;
    let f_lo = (f - f_hi as i128) as f64;
    // (f_hi + f_lo) * 2^-128 * pi/2 as a double-double.
    const SCALE: f64 = f64::from_bits((1023 - 128) << 52);
    let (a, b) = (f_hi * SCALE, f_lo * SCALE);
    let (ph, pl) = (
        f64::from_bits(0x3FF9_21FB_5444_2D18),
        f64::from_bits(0x3C91_A626_3314_5C07),
    );
    let (p, err) = two_prod(a, ph);
    let tail = err + (a * pl + b * ph);
    let y0 = p + tail;
    let y1 = tail - (y0 - p);
    if x < 0.0 {
        (n.wrapping_neg(), -y0, -y1)
    } else {
        (n, y0, y1)
    }
}

#[cfg(test)]
mod tests {
    /// fdlibm's `ipio2` (e_rem_pio2.c): 2/pi in 24-bit chunks, a source independent of mpmath.
    const IPIO2: [u32; 24] = [
        0xA2F983, 0x6E4E44, 0x1529FC, 0x2757D1, 0xF534DD, 0xC0DB62, 0x95993C, 0x439041, 0xFE5163,
        0xABDEBB, 0xC561B7, 0x246E3A, 0x424DD2, 0xE00649, 0x2EEA09, 0xD1921C, 0xFE1DEB, 0x1CB129,
        0xA73EE8, 0x8235F5, 0x2EBB44, 0x84E99C, 0x7026B4, 0x5F7E41,
    ];

    #[test]
    fn table_matches_fdlibm() {
        for (k, &chunk) in IPIO2.iter().enumerate() {
            let p = 64 + 24 * k; // bit 1 of 2/pi is at position 64
            assert_eq!((super::window(p) >> 40) as u32, chunk, "chunk {k}");
        }
    }
}
