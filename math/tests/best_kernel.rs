//! `SinCos::with_best_kernel` / `sin_cos_array_in`: running a body in the multiversioned
//! (AVX2 + FMA) build changes no bit of its results, neither of the sin/cos nor of the
//! arithmetic around them, against the same body run as compiled (the path generated code
//! took before) with the same kernel.

use poekin_math::{Kernel, KernelToken, SinCos};

/// xorshift64*: reproducible angles without a dependency.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (u >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [-r, r).
    fn angle(&mut self, r: f64) -> f64 {
        (2.0 * self.next_f64() - 1.0) * r
    }
}

fn bits<const L: usize>(x: &([f64; L], [f64; L])) -> Vec<u64> {
    x.0.iter().chain(&x.1).map(|v| v.to_bits()).collect()
}

fn check_f64<const L: usize>(rng: &mut Rng) {
    for _ in 0..2000 {
        let x: [f64; L] = std::array::from_fn(|_| rng.angle(10.0));
        let plain = f64::sin_cos_array(x);
        let inside = f64::with_best_kernel(
            #[inline(always)]
            |k| f64::sin_cos_array_in(k, x),
        );
        assert_eq!(bits(&plain), bits(&inside), "L = {L}, x = {x:?}");
    }
}

#[test]
fn sin_cos_array_in_equals_sin_cos_array_bit_for_bit() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    check_f64::<1>(&mut rng);
    check_f64::<2>(&mut rng);
    check_f64::<5>(&mut rng);
    check_f64::<6>(&mut rng);
    check_f64::<7>(&mut rng);
    check_f64::<8>(&mut rng);
    check_f64::<13>(&mut rng);
    // Rare lanes (the scalar fallback) inside the multiversioned build too.
    let x = [1e300, std::f64::consts::FRAC_PI_2, f64::NAN, 0.5, -3.0];
    let (plain, inside) = (
        f64::sin_cos_array(x),
        f64::with_best_kernel(|k| f64::sin_cos_array_in(k, x)),
    );
    assert_eq!(bits(&plain), bits(&inside));
    for _ in 0..2000 {
        let x: [f32; 5] = std::array::from_fn(|_| rng.angle(10.0) as f32);
        let plain = f32::sin_cos_array(x);
        let inside = f32::with_best_kernel(|k| f32::sin_cos_array_in(k, x));
        assert_eq!(plain, inside, "{x:?}");
    }
}

/// The shape of a generated FK body: products and sums of sines and cosines, and terms
/// `a * b - c` with `c` the rounded `a * b`, which an FMA would turn from 0 into the rounding
/// error of the product (so a contraction in the AVX2 build cannot go unnoticed).
#[inline(always)]
fn body<T: SinCos + Copy + std::ops::Mul<Output = T> + std::ops::Sub<Output = T>>(
    k: KernelToken,
    q: [T; 5],
) -> [T; 8]
where
    T: std::ops::Add<Output = T>,
{
    let (s, c) = T::sin_cos_array_in(k, q);
    let t0 = s[0] * c[1];
    let t1 = c[0] * c[1] - s[0] * s[1];
    let t2 = t1 * s[2] + t0 * c[2];
    let t3 = t2 * c[3] - t1 * s[3];
    let p = t3 * s[4];
    [
        t0,
        t1,
        t2,
        t3,
        p,
        t3 * s[4] - p,
        c[4] * t2 + s[3] * t0 - c[2] * c[2],
        q[0] * q[1] - q[0] * q[1] + q[2] * q[3],
    ]
}

#[test]
fn arithmetic_in_the_multiversioned_build_has_the_same_bits() {
    // The token of this CPU's kernel, used outside the closure too: the same kernel there, in
    // code compiled for the build's target.
    let k = f64::with_best_kernel(|k| k);
    assert_eq!(k.kernel(), Kernel::selected());
    let mut rng = Rng(0xD1B5_4A32_D192_ED03);
    let mut cancel = 0;
    for _ in 0..5000 {
        let q: [f64; 5] = std::array::from_fn(|_| rng.angle(3.5));
        let outside = body(k, q);
        let inside = f64::with_best_kernel(
            #[inline(always)]
            |k| body(k, q),
        );
        let (a, b): (Vec<u64>, Vec<u64>) = (
            outside.iter().map(|v| v.to_bits()).collect(),
            inside.iter().map(|v| v.to_bits()).collect(),
        );
        assert_eq!(a, b, "q = {q:?}");
        // Unfused, `t3 * s4 - p` is exactly 0, where a fused one is the (mostly non-zero)
        // rounding error of the product: the check above can tell the two apart.
        assert_eq!(inside[5], 0.0);
        cancel += usize::from(inside[4] != 0.0);
    }
    assert!(cancel > 4000, "{cancel} non-zero products");
}

#[test]
fn other_types_run_the_body_as_it_is() {
    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Plain(f64);
    impl SinCos for Plain {
        fn sin_cos_fast(self) -> (Self, Self) {
            let (s, c) = self.0.sin_cos();
            (Plain(s), Plain(c))
        }
    }
    let token = Plain::with_best_kernel(|k| k);
    assert_eq!(token, KernelToken::PORTABLE);
    let x = [Plain(0.3), Plain(-1.2), Plain(2.0)];
    assert_eq!(
        Plain::with_best_kernel(|k| Plain::sin_cos_array_in(k, x)),
        Plain::sin_cos_array(x)
    );
    assert_eq!(Plain::sin_cos_array(x).0[1], Plain((-1.2f64).sin()));
}
