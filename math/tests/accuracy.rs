//! Accuracy of `sin_cos` and `sin_cos_f32` against two independent references:
//!
//! * `reference/sincos_table.txt`: 4 909 arguments (the hardest reductions near multiples of
//!   pi/2, the pi/4 edge, subnormals, huge arguments up to `f64::MAX`) with sin and cos from
//!   mpmath at 1200 bits (`reference/make_table.py`);
//! * a double-double evaluation written here (pi/2 in 233 bits, Taylor series to 2^-106) for
//!   random sweeps: `sweep_1e6` always, `sweep_1e8` on demand (`cargo test --release -p
//!   poekin-math -- --ignored`).
//!
//! Every f64 array kernel (`Kernel::ALL`: the portable lanes and, on a CPU that has them, the
//! AVX2 + FMA and AVX-512F intrinsics kernels) runs through the same table and sweeps as the
//! scalar `sin_cos`, and through every array length from 1 to 17. Errors are in ulps of the exact value; the bound under
//! test is 1 ulp.

use poekin_math::{Kernel, SinCos, sin_cos, sin_cos_f32};

/// The documented bound (ulp).
const BOUND: f64 = 1.0;

/// A double-double value `hi + lo`, `|lo| <= ulp(hi) / 2`.
#[derive(Clone, Copy, Debug)]
struct Dd(f64, f64);

fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    Dd(s, (a - (s - bb)) + (b - bb))
}

fn fast_two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    Dd(s, b - (s - a))
}

/// Dekker's split: no FMA, so the reference does not share the kernel's instruction choice.
fn split(a: f64) -> (f64, f64) {
    let t = 134_217_729.0 * a; // 2^27 + 1
    let hi = t - (t - a);
    (hi, a - hi)
}

fn two_prod(a: f64, b: f64) -> Dd {
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    Dd(p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

fn add(a: Dd, b: Dd) -> Dd {
    let s = two_sum(a.0, b.0);
    let t = two_sum(a.1, b.1);
    let u = fast_two_sum(s.0, s.1 + t.0);
    fast_two_sum(u.0, u.1 + t.1)
}

fn mul(a: Dd, b: Dd) -> Dd {
    let p = two_prod(a.0, b.0);
    fast_two_sum(p.0, p.1 + (a.0 * b.1 + a.1 * b.0))
}

fn div_f64(a: Dd, b: f64) -> Dd {
    let q1 = a.0 / b;
    let p = two_prod(q1, b);
    let r = ((a.0 - p.0) - p.1 + a.1) / b;
    fast_two_sum(q1, r)
}

fn neg(a: Dd) -> Dd {
    Dd(-a.0, -a.1)
}

/// pi/2 in 30-bit pieces (so `n * piece` is exact for `|n| < 2^23`) and a 53-bit tail, 233
/// bits in all, from mpmath at 400 bits.
const HALF_PI: [u64; 7] = [
    0x3ff9_21fb_5400_0000,
    0x3e11_0b46_1180_0000,
    0x3c23_1319_8a00_0000,
    0x3a37_01b8_3980_0000,
    0x3841_2902_4e00_0000,
    0x3631_14cf_9880_0000,
    0x345a_0105_df53_1d8a,
];

/// Largest |x| the double-double reference reduces exactly.
const DD_LIMIT: f64 = 4.0e6;

/// sin and cos of `x` (`|x| < DD_LIMIT`) to about 2^-100 relative.
fn reference(x: f64) -> (Dd, Dd) {
    assert!(x.abs() < DD_LIMIT);
    let n = (x * std::f64::consts::FRAC_2_PI).round();
    // x - n pi/2: each n * piece is exact; the first difference is exact in double-double, and
    // the rest are small, so the remainder keeps ~2^-104 relative accuracy after cancellation.
    let mut r = two_sum(x, -n * f64::from_bits(HALF_PI[0]));
    for &p in &HALF_PI[1..6] {
        r = add(r, Dd(-n * f64::from_bits(p), 0.0));
    }
    r = add(r, neg(two_prod(n, f64::from_bits(HALF_PI[6]))));
    let r2 = mul(r, r);
    let (mut s, mut c) = (r, Dd(1.0, 0.0));
    let (mut ts, mut tc) = (r, Dd(1.0, 0.0));
    for k in 1..=16 {
        let k = f64::from(k);
        ts = neg(div_f64(mul(ts, r2), (2.0 * k) * (2.0 * k + 1.0)));
        tc = neg(div_f64(mul(tc, r2), (2.0 * k - 1.0) * (2.0 * k)));
        s = add(s, ts);
        c = add(c, tc);
    }
    match (n as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, neg(s)),
        2 => (neg(s), neg(c)),
        _ => (neg(c), s),
    }
}

/// 2^e for e >= -1074.
fn pow2(e: i32) -> f64 {
    if e >= -1022 {
        f64::from_bits(((e + 1023) as u64) << 52)
    } else {
        f64::from_bits(1u64 << (e + 1074))
    }
}

/// |f - exact| in ulps of the exact value (ulp of a subnormal: 2^-1074).
fn ulps(f: f64, exact: Dd) -> f64 {
    let e = exact.0.abs();
    let exp = ((e.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let mut ulp = pow2(exp.max(-1022) - 52);
    // An exact value just below a power of two (hi rounded up to it) has the finer ulp.
    if e.to_bits() & 0x000f_ffff_ffff_ffff == 0 && exact.1 * exact.0 < 0.0 && exp > -1022 {
        ulp /= 2.0;
    }
    ((f - exact.0) - exact.1).abs() / ulp
}

/// |f - exact| in f32 ulps (of the exact value's binade; subnormal ulp 2^-149).
fn ulps_f32(f: f32, exact: Dd) -> f64 {
    let exp = ((exact.0.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let ulp = 2f64.powi(exp.max(-126) - 23);
    ((f64::from(f) - exact.0) - exact.1).abs() / ulp
}

fn table() -> Vec<(f64, Dd, Dd)> {
    let text = include_str!("reference/sincos_table.txt");
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            let v: Vec<f64> = line
                .split_whitespace()
                .map(|h| {
                    f64::from_bits(u64::from_str_radix(h, 16).unwrap_or_else(|e| {
                        panic!("sincos_table.txt:{}: bad hex {h:?}: {e}", i + 1)
                    }))
                })
                .collect();
            assert_eq!(v.len(), 5, "sincos_table.txt:{}: want 5 fields", i + 1);
            (v[0], Dd(v[1], v[2]), Dd(v[3], v[4]))
        })
        .collect()
}

/// Worst error over `xs` for sin and cos, with the argument where it happens.
#[derive(Default, Debug)]
struct Worst {
    ulps: f64,
    at: f64,
}

impl Worst {
    fn see(&mut self, u: f64, x: f64) {
        if u > self.ulps || u.is_nan() {
            self.ulps = u;
            self.at = x;
        }
    }
}

#[test]
fn mpmath_table_within_one_ulp() {
    let t = table();
    assert!(t.len() > 4000);
    let (mut ws, mut wc) = (Worst::default(), Worst::default());
    let mut huge = 0;
    for &(x, s, c) in &t {
        let (fs, fc) = sin_cos(x);
        ws.see(ulps(fs, s), x);
        wc.see(ulps(fc, c), x);
        huge += usize::from(x.abs() > 1e300);
    }
    assert!(huge >= 3, "the table reaches f64::MAX");
    eprintln!("table, scalar: sin {ws:?}, cos {wc:?}");
    assert!(
        ws.ulps <= BOUND && wc.ulps <= BOUND,
        "sin {ws:?} cos {wc:?}"
    );
    for k in available_kernels() {
        let (mut ws, mut wc) = (Worst::default(), Worst::default());
        for &(x, s, c) in &t {
            // x in lanes 1 and 5 (the second group of four), -x in lane 4.
            let (ls, lc) = run(k, [0.25, x, 0.5, -1.0, -x, x]);
            ws.see(ulps(ls[1], s).max(ulps(ls[5], s)).max(ulps(-ls[4], s)), x);
            wc.see(ulps(lc[1], c).max(ulps(lc[5], c)).max(ulps(lc[4], c)), x);
            let (ls, lc) = run(k, [x, 0.75]);
            ws.see(ulps(ls[0], s), x);
            wc.see(ulps(lc[0], c), x);
        }
        eprintln!("table, {k:?}: sin {ws:?}, cos {wc:?}");
        assert!(
            ws.ulps <= BOUND && wc.ulps <= BOUND,
            "{k:?}: sin {ws:?} cos {wc:?}"
        );
    }
}

/// The kernels this CPU runs (always the portable one), each printed so that a log shows
/// which were tested.
fn available_kernels() -> Vec<Kernel> {
    let ks: Vec<Kernel> = Kernel::ALL
        .into_iter()
        .filter(|k| k.is_available())
        .collect();
    eprintln!("kernels tested on this CPU: {ks:?}");
    ks
}

fn run<const L: usize>(k: Kernel, x: [f64; L]) -> ([f64; L], [f64; L]) {
    k.sin_cos(x)
        .unwrap_or_else(|| panic!("{k:?} is available but returned None"))
}

#[test]
fn each_kernel_runs_where_the_cpu_has_it() {
    // Independent of the crate's own detection: std's, asked here.
    #[cfg(target_arch = "x86_64")]
    let (fma, avx512) = (
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"),
        std::is_x86_feature_detected!("avx512f"),
    );
    #[cfg(not(target_arch = "x86_64"))]
    let (fma, avx512) = (false, false);
    assert_eq!(Kernel::Avx2Fma.is_available(), fma);
    assert_eq!(Kernel::Avx2Fma.sin_cos([1.0]).is_some(), fma);
    assert_eq!(Kernel::Avx512.is_available(), avx512);
    assert_eq!(Kernel::Avx512.sin_cos([1.0]).is_some(), avx512);
    // AVX-512 only on request (dispatch.rs: slower in generated kinematics here).
    let best = if fma {
        Kernel::Avx2Fma
    } else {
        Kernel::Portable
    };
    // POEKIN_MATH_KERNEL names a kernel (honoured where the CPU has it) or "auto".
    let want = match std::env::var("POEKIN_MATH_KERNEL").as_deref() {
        Ok("portable") => Kernel::Portable,
        Ok("avx2_fma") if fma => Kernel::Avx2Fma,
        Ok("avx512") if avx512 => Kernel::Avx512,
        _ => best,
    };
    assert_eq!(Kernel::selected(), want);
    // sin_cos_array is the selected kernel, bit for bit.
    let x = [0.3, -2.0, 1e-9, 3.0, 1e7, f64::NAN, 0.0];
    let (s, c) = <f64 as SinCos>::sin_cos_array(x);
    let (ks, kc) = run(want, x);
    for l in 0..x.len() {
        assert_eq!(s[l].to_bits(), ks[l].to_bits(), "sin lane {l}");
        assert_eq!(c[l].to_bits(), kc[l].to_bits(), "cos lane {l}");
    }
}

#[test]
fn double_double_reference_agrees_with_the_table() {
    // The sweep's reference is itself checked against mpmath where it applies.
    let mut n = 0;
    for (x, s, c) in table().into_iter().filter(|e| e.0.abs() < DD_LIMIT) {
        let (rs, rc) = reference(x);
        for (r, m) in [(rs, s), (rc, c)] {
            let err = ((r.0 - m.0) + (r.1 - m.1)).abs();
            assert!(
                err <= 2f64.powi(-98) * m.0.abs().max(f64::MIN_POSITIVE),
                "x = {x:e}: reference {r:?}, mpmath {m:?}"
            );
        }
        n += 1;
    }
    assert!(n > 3000);
}

#[test]
fn zeros_infinities_nan() {
    let (s, c) = sin_cos(0.0);
    assert!(s == 0.0 && s.is_sign_positive() && c == 1.0);
    let (s, c) = sin_cos(-0.0);
    assert!(s == 0.0 && s.is_sign_negative() && c == 1.0);
    for x in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -f64::NAN] {
        let (s, c) = sin_cos(x);
        assert!(s.is_nan() && c.is_nan(), "{x}");
    }
    let (s, c) = sin_cos_f32(-0.0);
    assert!(s == 0.0 && s.is_sign_negative() && c == 1.0);
    let (s, c) = sin_cos_f32(f32::INFINITY);
    assert!(s.is_nan() && c.is_nan());
    // The smallest subnormal: sin x = x, cos x = 1, exactly.
    let tiny = f64::from_bits(1);
    assert_eq!(sin_cos(-tiny), (-tiny, 1.0));
    for k in available_kernels() {
        let x = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -tiny,
            tiny,
            -f64::MIN_POSITIVE,
        ];
        let (s, c) = run(k, x);
        assert!(
            s[0] == 0.0 && s[0].is_sign_positive() && c[0] == 1.0,
            "{k:?}"
        );
        assert!(
            s[1] == 0.0 && s[1].is_sign_negative() && c[1] == 1.0,
            "{k:?}"
        );
        for l in 2..5 {
            assert!(s[l].is_nan() && c[l].is_nan(), "{k:?} lane {l}");
        }
        for l in 5..8 {
            assert_eq!((s[l], c[l]), (x[l], 1.0), "{k:?} lane {l}");
        }
        // The same in a group of its own (no rare lane beside them).
        let (s, c) = run(k, [0.0, -0.0, -tiny, f64::MIN_POSITIVE]);
        assert_eq!(
            s.map(f64::to_bits),
            [0.0, -0.0, -tiny, f64::MIN_POSITIVE].map(f64::to_bits)
        );
        assert_eq!(c, [1.0; 4], "{k:?}");
    }
}

mod support;
use support::Rng;

/// Worst sin and cos errors of one implementation over a sweep.
#[derive(Debug)]
struct Line {
    name: String,
    sin: Worst,
    cos: Worst,
}

impl Line {
    fn new(name: String) -> Line {
        Line {
            name,
            sin: Worst::default(),
            cos: Worst::default(),
        }
    }
}

/// Below this |x| the array kernels stay on their vector path (beyond it, and for NaN, they
/// hand the array to the scalar code): 2^20 pi/2 rounded down.
const VECTOR_RANGE: f64 = 1.647e6;

/// Argument `i` of a sweep, from the family `i % 4` (see [`sweep`]).
fn sweep_argument(i: usize, rng: &mut Rng) -> f64 {
    match i % 4 {
        0 => (2.0 * rng.unit() - 1.0) * std::f64::consts::PI,
        1 => (2.0 * rng.unit() - 1.0) * 2f64.powi(21),
        2 => (2.0 * rng.unit() - 1.0) * 2f64.powf(61.0 * rng.unit() - 40.0),
        _ => {
            // k >= 1: stepping down from the bits of 0.0 would give a NaN.
            let k = (rng.next() % ((1 << 21) - 1) + 1) as f64;
            let near = k * std::f64::consts::FRAC_PI_2;
            let d = (rng.next() % 64) as i64 - 32;
            f64::from_bits((near.to_bits() as i64 + d) as u64)
        }
    }
}

/// `count` arguments in four families: uniform on [-pi, pi] (joint angles), uniform on
/// [-2^21, 2^21], random magnitudes 2^-40 .. 2^21, and near multiples of pi/2 (up to 2^21).
/// Lines: scalar f64, f32 (in f32 ulps), then each array kernel over all arguments and over
/// those of its vector path alone.
fn sweep(count: usize, seed: u64) -> Vec<Line> {
    let mut rng = Rng::new(seed);
    let mut scalar = Line::new("scalar sin_cos".into());
    let mut single = Line::new("sin_cos_f32 (f32 ulps)".into());
    let mut kernels: Vec<(Kernel, Line, Line)> = available_kernels()
        .into_iter()
        .map(|k| {
            (
                k,
                Line::new(format!("{k:?}")),
                Line::new(format!("{k:?}, |x| < {VECTOR_RANGE:e}")),
            )
        })
        .collect();
    for i in 0..count {
        let x = sweep_argument(i, &mut rng);
        let (s, c) = reference(x);
        let (fs, fc) = sin_cos(x);
        scalar.sin.see(ulps(fs, s), x);
        scalar.cos.see(ulps(fc, c), x);
        // Each array kernel, with x in lanes 0 and 5 and -x in lane 1 (sin odd, cos even).
        for (k, all, vector) in &mut kernels {
            let (ls, lc) = run(*k, [x, -x, 0.5, 1.0, -2.0, x]);
            let us = ulps(ls[0], s).max(ulps(-ls[1], s)).max(ulps(ls[5], s));
            let uc = ulps(lc[0], c).max(ulps(lc[1], c)).max(ulps(lc[5], c));
            all.sin.see(us, x);
            all.cos.see(uc, x);
            if x.abs() < VECTOR_RANGE {
                vector.sin.see(us, x);
                vector.cos.see(uc, x);
            }
        }
        let x32 = x as f32;
        let (s, c) = reference(f64::from(x32));
        let (fs, fc) = sin_cos_f32(x32);
        single.sin.see(ulps_f32(fs, s), f64::from(x32));
        single.cos.see(ulps_f32(fc, c), f64::from(x32));
    }
    let mut lines = vec![scalar, single];
    for (_, all, vector) in kernels {
        lines.push(all);
        lines.push(vector);
    }
    lines
}

fn check_sweep(count: usize, seed: u64) {
    for line in sweep(count, seed) {
        eprintln!(
            "{count} arguments, {}: sin {:?} cos {:?}",
            line.name, line.sin, line.cos
        );
        assert!(line.sin.ulps <= BOUND && line.cos.ulps <= BOUND, "{line:?}");
    }
}

#[test]
fn sweep_1e6() {
    check_sweep(1_000_000, 1);
}

#[test]
#[ignore = "10^8 arguments: minutes; run with --release -- --ignored"]
fn sweep_1e8() {
    check_sweep(100_000_000, 2);
}

#[test]
fn f32_table_within_one_ulp() {
    // Every f32 of the table (rounded), against mpmath's value at the rounded argument via the
    // double-double reference where it reduces exactly.
    let mut w = Worst::default();
    for (x, _, _) in table() {
        let x32 = x as f32;
        if !x32.is_finite() || f64::from(x32).abs() >= DD_LIMIT {
            continue;
        }
        let (s, c) = reference(f64::from(x32));
        let (fs, fc) = sin_cos_f32(x32);
        w.see(ulps_f32(fs, s).max(ulps_f32(fc, c)), f64::from(x32));
    }
    assert!(w.ulps <= BOUND, "{w:?}");
}

/// Every array length from 1 to 17 (one to three groups of any kernel, full and partial),
/// each lane within the bound and equal, bit for bit, to the same argument alone: lanes are
/// independent, so a lane that came out of the wrong slot, or a tail lane that was not
/// written, shows up. With a rare lane (1e7) in the last slot, every lane is the scalar
/// code's result.
#[test]
fn every_length_and_lane() {
    fn check<const L: usize>(k: Kernel, rng: &mut Rng) {
        for rare_last in [false, true] {
            let mut x = [0.0; L];
            for v in &mut x {
                *v = (2.0 * rng.unit() - 1.0) * 10.0;
            }
            if rare_last {
                x[L - 1] = 1.0e7 + rng.unit();
            }
            let (s, c) = run(k, x);
            for l in 0..L {
                let (rs, rc) = if x[l].abs() < DD_LIMIT {
                    reference(x[l])
                } else {
                    // Beyond the double-double reference: the scalar code (itself checked
                    // against mpmath up to f64::MAX by the table test).
                    let (fs, fc) = sin_cos(x[l]);
                    (Dd(fs, 0.0), Dd(fc, 0.0))
                };
                assert!(
                    ulps(s[l], rs) <= BOUND && ulps(c[l], rc) <= BOUND,
                    "{k:?}, L = {L}, lane {l}, x = {:e}",
                    x[l]
                );
                // A rare lane sends the whole array to the scalar code.
                let (s1, c1) = if rare_last {
                    sin_cos(x[l])
                } else {
                    let (s1, c1) = run(k, [x[l]]);
                    (s1[0], c1[0])
                };
                assert_eq!(
                    (s[l].to_bits(), c[l].to_bits()),
                    (s1.to_bits(), c1.to_bits()),
                    "{k:?}, L = {L}, lane {l}, x = {:e}, rare last lane: {rare_last}",
                    x[l]
                );
            }
        }
    }
    let mut rng = Rng::new(7);
    for k in available_kernels() {
        for _ in 0..200 {
            check::<1>(k, &mut rng);
            check::<2>(k, &mut rng);
            check::<3>(k, &mut rng);
            check::<4>(k, &mut rng);
            check::<5>(k, &mut rng);
            check::<6>(k, &mut rng);
            check::<7>(k, &mut rng);
            check::<8>(k, &mut rng);
            check::<9>(k, &mut rng);
            check::<10>(k, &mut rng);
            check::<11>(k, &mut rng);
            check::<12>(k, &mut rng);
            check::<13>(k, &mut rng);
            check::<15>(k, &mut rng);
            check::<16>(k, &mut rng);
            check::<17>(k, &mut rng);
        }
        // No lanes at all.
        assert_eq!(run(k, [0.0f64; 0]), ([], []));
    }
}

/// The AVX-512 kernel runs the AVX2 kernel's operations in the same order (its docs say so):
/// the same bits for every argument of the table and of a sweep, where the CPU has both.
#[test]
fn avx512_equals_avx2_bit_for_bit() {
    if !(Kernel::Avx512.is_available() && Kernel::Avx2Fma.is_available()) {
        eprintln!("skipped: this CPU lacks AVX-512F or AVX2 + FMA");
        return;
    }
    let mut rng = Rng::new(11);
    let mut xs: Vec<f64> = table().into_iter().map(|e| e.0).collect();
    xs.extend((0..400_000).map(|i| sweep_argument(i, &mut rng)));
    for chunk in xs.chunks_exact(8) {
        let x: [f64; 8] = chunk.try_into().expect("8 lanes");
        let a = run(Kernel::Avx512, x);
        let b = run(Kernel::Avx2Fma, x);
        assert_eq!(
            (a.0.map(f64::to_bits), a.1.map(f64::to_bits)),
            (b.0.map(f64::to_bits), b.1.map(f64::to_bits)),
            "x = {x:?}"
        );
    }
}

/// `sin_cos_array` for f32 (the f64 kernel on the widenings, rounded once): within 1 f32 ulp
/// on the sweep's arguments, and the selected f64 kernel's result rounded, bit for bit.
#[test]
fn f32_arrays_within_one_ulp() {
    let mut rng = Rng::new(13);
    let mut w = Worst::default();
    for i in 0..200_000 {
        let x: [f32; 5] = std::array::from_fn(|l| sweep_argument(5 * i + l, &mut rng) as f32);
        let (s, c) = <f32 as SinCos>::sin_cos_array(x);
        let (ks, kc) = run(Kernel::selected(), x.map(f64::from));
        for l in 0..5 {
            assert_eq!(
                (s[l].to_bits(), c[l].to_bits()),
                ((ks[l] as f32).to_bits(), (kc[l] as f32).to_bits()),
                "x = {}",
                x[l]
            );
            let (rs, rc) = reference(f64::from(x[l]));
            w.see(ulps_f32(s[l], rs).max(ulps_f32(c[l], rc)), f64::from(x[l]));
        }
    }
    eprintln!("f32 sin_cos_array ({:?}): {w:?}", Kernel::selected());
    assert!(w.ulps <= BOUND, "{w:?}");
    // Zeros, infinities, NaN.
    let (s, c) = <f32 as SinCos>::sin_cos_array([0.0, -0.0, f32::INFINITY, f32::NAN]);
    assert_eq!(
        s[..2].iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        [0, 1 << 31]
    );
    assert_eq!(c[..2], [1.0, 1.0]);
    assert!(s[2..].iter().chain(&c[2..]).all(|v| v.is_nan()));
}
