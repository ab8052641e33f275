//! `atan2` without a libm call: one division, one polynomial, no data-dependent branch
//! beyond selects (the closed form needs one per solved revolute joint, and libm's costs
//! about as much as the rest of a branch's construction).
//!
//! Reduction: `t = min(|x|, |y|) / max(|x|, |y|)` in [0, 1], and for `t > tan(pi/8)`
//! `atan t = pi/4 + atan((t - 1) / (t + 1))` (one division either way: the numerator and
//! denominator are selected first), leaving an argument within ±tan(pi/8), where fdlibm's
//! `atan` polynomial (s_atan.c, coefficients aT[0..10], error below 1 ulp on |x| < 0.4375)
//! applies; then the octant. Error within a few ulp of the correctly rounded value (the
//! tests compare with libm's).

/// fdlibm `aT` (s_atan.c), as its bit patterns.
const AT: [f64; 11] = [
    f64::from_bits(0x3FD5_5555_5555_550D),
    f64::from_bits(0xBFC9_9999_9998_EBC4),
    f64::from_bits(0x3FC2_4924_9200_83FF),
    f64::from_bits(0xBFBC_71C6_FE23_1671),
    f64::from_bits(0x3FB7_45CD_C54C_206E),
    f64::from_bits(0xBFB3_B0F2_AF74_9A6D),
    f64::from_bits(0x3FB1_0D66_A0D0_3D51),
    f64::from_bits(0xBFAD_DE2D_52DE_FD9A),
    f64::from_bits(0x3FA9_7B4B_2476_0DEB),
    f64::from_bits(0xBFA2_B444_2C6A_6C2F),
    f64::from_bits(0x3F90_AD3A_E322_DA11),
];
/// pi/4, pi/2, pi as the nearest double and the low part of the remainder (fdlibm's
/// atanhi/atanlo, pi, pi_lo).
const PIO4_HI: f64 = f64::from_bits(0x3FE9_21FB_5444_2D18);
const PIO4_LO: f64 = f64::from_bits(0x3C81_A626_3314_5C07);
const PIO2_HI: f64 = f64::from_bits(0x3FF9_21FB_5444_2D18);
const PIO2_LO: f64 = f64::from_bits(0x3C91_A626_3314_5C07);
const PI_HI: f64 = f64::from_bits(0x4009_21FB_5444_2D18);
const PI_LO: f64 = f64::from_bits(0x3CA1_A626_3314_5C07);
/// tan(pi/8): above it, the argument is reduced by pi/4.
const TAN_PI_8: f64 = 0.414_213_562_373_095;

/// `y.atan2(x)` (rad, in [-pi, pi]) for finite `x`, `y` not both zero (NaN then).
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (n, d) = if swap { (ax, ay) } else { (ay, ax) };
    let reduce = n > TAN_PI_8 * d;
    let (num, den, hi, lo) = if reduce {
        (n - d, n + d, PIO4_HI, PIO4_LO)
    } else {
        (n, d, 0.0, 0.0)
    };
    let u = num / den;
    let z = u * u;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    // atan(n / d) in [0, pi/4], as fdlibm adds its table entry.
    let r = hi - ((u * (s1 + s2) - lo) - u);
    let r = if swap { (PIO2_HI - r) + PIO2_LO } else { r };
    let r = if x.is_sign_negative() {
        (PI_HI - r) + PI_LO
    } else {
        r
    };
    r.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::SplitMix64;

    #[test]
    fn matches_libm() {
        let mut rng = SplitMix64(11);
        let mut worst: f64 = 0.0;
        let mut check = |y: f64, x: f64| {
            let (got, want) = (atan2(y, x), y.atan2(x));
            // A few ulp of the result (and of pi/4 near the reduction boundary).
            let tol = 4.0 * f64::EPSILON * want.abs().max(1e-300);
            let err = (got - want).abs();
            assert!(err <= tol, "atan2({y:e}, {x:e}) = {got:e}, libm {want:e}");
            worst = worst.max(err / want.abs().max(1e-300));
        };
        for _ in 0..200_000 {
            let a = std::f64::consts::PI * (2.0 * rng.next_f64() - 1.0);
            let h = 10f64.powf(12.0 * rng.next_f64() - 6.0);
            let (s, c) = a.sin_cos();
            check(h * s, h * c);
        }
        // Octant edges, axes, tiny ratios and both zeros' signs.
        let e = [0.0, -0.0, 1e-300, 1e-20, 1e-8, 0.5, 1.0, 2.0, 1e8, 1e300];
        for &y in &e {
            for &x in &e {
                for (sy, sx) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                    if x != 0.0 || y != 0.0 {
                        check(sy * y, sx * x);
                    }
                }
            }
        }
        for k in 0..=64 {
            let t = TAN_PI_8 + (k as f64 - 32.0) * 1e-17;
            check(t, 1.0);
            check(-1.0, -t);
        }
        assert!(
            worst > 0.0,
            "bit-identical to libm everywhere is implausible"
        );
    }
}
