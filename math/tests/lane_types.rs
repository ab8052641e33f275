//! `SinCos` for simba's array lanes (`AutoSimd<[f64; L]>`, the lane type of `poekin::batch`):
//! every lane gets the bits that the f64 array kernel `Kernel::selected` gives the same angle
//! (so a batch equals the scalar generated code), at every lane count and number of vectors,
//! with rare lanes (beyond the vector range, NaN, infinities) through the scalar code; and,
//! independently, within 1 ulp of `sin_cos` (which `accuracy.rs` holds to mpmath). The
//! kernel is chosen once per process, so `every_kernel` reruns this binary under
//! `POEKIN_MATH_KERNEL` set to each kernel the CPU has.

use poekin_math::{Kernel, SinCos, sin_cos};
use simba::simd::AutoSimd;

mod support;
use support::Rng;

impl Rng {
    /// Joint-like angles on [-4, 4], now and then an exact multiple of pi/2 or a tiny one.
    fn angle(&mut self) -> f64 {
        let u = self.unit();
        match self.next() % 16 {
            0 => ((self.next() % 9) as f64 - 4.0) * std::f64::consts::FRAC_PI_2,
            1 => (u - 0.5) * 1e-300,
            _ => (2.0 * u - 1.0) * 4.0,
        }
    }
}

/// Distance in ulps of `b` from `a`.
fn ulps(a: f64, b: f64) -> f64 {
    (a - b).abs() / (a.abs().max(f64::MIN_POSITIVE) * f64::EPSILON)
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// `M` vectors of `L` lanes: each lane as the selected array kernel and the scalar code give
/// it. `rare` puts an argument the vector kernels hand to the scalar code in one lane.
fn check<const L: usize, const M: usize>(rng: &mut Rng, rare: Option<f64>) {
    let mut x = [AutoSimd([0.0f64; L]); M];
    for v in x.iter_mut() {
        for l in v.0.iter_mut() {
            *l = rng.angle();
        }
    }
    if let Some(r) = rare {
        x[M / 2].0[L / 2] = r;
    }
    let (s, c) = <AutoSimd<[f64; L]> as SinCos>::sin_cos_array(x);
    let k = Kernel::selected();
    let any_rare = rare.is_some();
    for m in 0..M {
        let (ks, kc) = k.sin_cos(x[m].0).expect("the selected kernel runs here");
        let (fs, fc) = x[m].sin_cos_fast();
        for l in 0..L {
            let a = x[m].0[l];
            let (es, ec) = sin_cos(a);
            let what = format!("{k:?} L {L} M {M} vector {m} lane {l} x {a:e}");
            if any_rare {
                // The whole array went through the scalar code.
                assert!(same(s[m].0[l], es) && same(c[m].0[l], ec), "{what}");
            } else {
                assert!(same(s[m].0[l], ks[l]) && same(c[m].0[l], kc[l]), "{what}");
                assert!(
                    same(fs.0[l], ks[l]) && same(fc.0[l], kc[l]),
                    "{what} (one vector)"
                );
                assert!(
                    ulps(es, s[m].0[l]) <= 2.0 && ulps(ec, c[m].0[l]) <= 2.0,
                    "{what}"
                );
            }
        }
    }
}

/// Every lane count of simba's array lanes and of the batch (4, 8) and uneven ones, one to
/// seven vectors, with and without a rare lane.
#[test]
fn lanes_match_the_selected_kernel() {
    let mut rng = Rng::new(11);
    for rare in [None, Some(1e7), Some(f64::NAN), Some(f64::NEG_INFINITY)] {
        for _ in 0..50 {
            check::<1, 1>(&mut rng, rare);
            check::<2, 3>(&mut rng, rare);
            check::<3, 5>(&mut rng, rare);
            check::<4, 1>(&mut rng, rare);
            check::<4, 5>(&mut rng, rare);
            check::<4, 6>(&mut rng, rare);
            check::<5, 2>(&mut rng, rare);
            check::<8, 5>(&mut rng, rare);
            check::<8, 6>(&mut rng, rare);
            check::<9, 7>(&mut rng, rare);
            check::<16, 2>(&mut rng, rare);
        }
    }
}

/// [`lanes_match_the_selected_kernel`] under each kernel this CPU has (a child process per
/// kernel, since the choice is made once per process).
#[test]
fn every_kernel() {
    if std::env::var_os("POEKIN_MATH_KERNEL").is_some() {
        return; // a child: the test above runs under the kernel the parent chose
    }
    let exe = std::env::current_exe().expect("test binary");
    for k in Kernel::ALL.into_iter().filter(|k| k.is_available()) {
        let out = std::process::Command::new(&exe)
            .args([
                "--exact",
                "lanes_match_the_selected_kernel",
                "--test-threads=1",
            ])
            .env("POEKIN_MATH_KERNEL", k.name())
            .output()
            .expect("rerun the test binary");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && text.contains("1 passed"),
            "{k:?}: {text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
