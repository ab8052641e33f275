//! Time per call of each f64 array kernel on the generated FK's call shape (six angles: the
//! classic PSM's five and a zero pad), against five libm `f64::sin_cos` calls and five of the
//! scalar `poekin_math::sin_cos`:
//!
//! ```sh
//! cargo run --release -p poekin-math --example kernel_timing
//! ```
//!
//! The angles are random within [-pi, pi]; each row is the median ns per call of 21 passes.
//! A run under `valgrind --tool=callgrind --toggle-collect='*measured*'` with an argument
//! (the row name) counts instructions of that row only. Valgrind (3.19 here) does not
//! emulate AVX-512: under it the CPU reports none, `avx512` prints a zero checksum and
//! `array` runs the AVX2 kernel. The AVX-512 kernel is straight-line code (for up to eight
//! lanes) on its fast path, so its count is that of its disassembly up to the `ret`:
//!
//! ```sh
//! objdump -d --no-show-raw-insn -C target/release/examples/kernel_timing | awk '
//!     /^[0-9a-f]+ <poekin_math::(avx512|avx2_fma)::sin_cos_into>:$/ { n = 0; on = 1; f = $2; next }
//!     on && /^ / { n++ }  on && /\tret/ { print f, n; on = 0 }'
//! ```
//!
//! (one line per array length: six, then five here). The same count for `avx2_fma`, whose
//! fast path is straight-line too, agrees with callgrind's.

use std::hint::black_box;
use std::time::Instant;

use poekin_math::Kernel;

const CALLS: usize = 4096;

#[inline(never)]
fn measured(row: &str, xs: &[[f64; 6]]) -> f64 {
    let mut sum = 0.0;
    match row {
        "libm" => {
            for a in xs {
                for &x in &a[..5] {
                    let (s, c) = black_box(x).sin_cos();
                    sum += s + c;
                }
            }
        }
        "scalar" => {
            for a in xs {
                for &x in &a[..5] {
                    let (s, c) = poekin_math::sin_cos(black_box(x));
                    sum += s + c;
                }
            }
        }
        "array" => {
            for a in xs {
                let (s, c) = <f64 as poekin_math::SinCos>::sin_cos_array(black_box(*a));
                sum += s[0] + c[4];
            }
        }
        // The five angles without the generated code's zero pad.
        "array5" => {
            for a in xs {
                let a: [f64; 5] = a[..5].try_into().expect("five");
                let (s, c) = <f64 as poekin_math::SinCos>::sin_cos_array(black_box(a));
                sum += s[0] + c[4];
            }
        }
        _ => {
            let k = Kernel::ALL
                .into_iter()
                .find(|k| k.name() == row)
                .unwrap_or_else(|| panic!("unknown row {row:?}"));
            for a in xs {
                if let Some((s, c)) = k.sin_cos(black_box(*a)) {
                    sum += s[0] + c[4];
                }
            }
        }
    }
    sum
}

fn main() {
    let mut state = 1u64;
    let mut unit = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let xs: Vec<[f64; 6]> = (0..CALLS)
        .map(|_| {
            let mut a = [0.0; 6];
            for x in &mut a[..5] {
                *x = (2.0 * unit() - 1.0) * std::f64::consts::PI;
            }
            a
        })
        .collect();
    if let Some(row) = std::env::args().nth(1) {
        println!("{row}: checksum {}", measured(&row, &xs));
        return;
    }
    println!("selected kernel: {:?}", Kernel::selected());
    for row in [
        "libm", "scalar", "array", "array5", "portable", "avx2_fma", "avx512",
    ] {
        let missing = |k: Kernel| row == k.name() && !k.is_available();
        if missing(Kernel::Avx2Fma) || missing(Kernel::Avx512) {
            println!("{row:>9}: not on this CPU");
            continue;
        }
        let mut ns: Vec<f64> = (0..21)
            .map(|_| {
                let t = Instant::now();
                black_box(measured(row, &xs));
                t.elapsed().as_secs_f64() * 1e9 / CALLS as f64
            })
            .collect();
        ns.sort_by(f64::total_cmp);
        println!(
            "{row:>9}: {:6.1} ns per 5 angles (min {:.1})",
            ns[10], ns[0]
        );
    }
}
