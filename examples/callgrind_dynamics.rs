//! Instruction counts of the generated dynamics per call, repeatable on a loaded machine where
//! wall-clock times are not:
//!
//! ```sh
//! cargo build --release --example callgrind_dynamics
//! valgrind --tool=callgrind --toggle-collect='*measured*' --callgrind-out-file=/tmp/cg.out \
//!     target/release/examples/callgrind_dynamics classic_regressor_into 1000
//! callgrind_annotate /tmp/cg.out | head   # total Ir / 1000 = instructions per call
//! ```
//!
//! Kernels, `<arm>_<function>` with arm `classic` (the classic serial PSM with inertias,
//! `tests/fixtures/psm_classic_dynamics.toml`, the arm Pinocchio is timed on) or `psm` (the
//! 16-frame model, `generated/psm_dynamics.rs`) and function `inverse_dynamics`, `regressor`
//! (by value), `regressor_into` (into one reused matrix), `regressor_into_f64` (the same with
//! the AVX2 build where the CPU has it), and the same three of `base_regressor`. The by-value
//! kernels copy the result into a reused matrix too (what a caller that keeps it pays). Note
//! that callgrind counts each byte of a `rep stosb` (glibc's `memset` of a large zero fill)
//! as one instruction, which overstates the by-value forms; time them with criterion. States: SplitMix64 seed 1 within the limits, as
//! `benches/dynamics.rs`. Only `measured` is counted; it prints a checksum.

use std::hint::black_box;

use poekin::Robot;
use poekin::dynamics::DynamicModel;
use poekin::sample::SplitMix64;

#[rustfmt::skip]
#[allow(dead_code)]
#[path = "../generated/psm_dynamics.rs"]
mod psm;

use poekin_test_fixtures::psm_classic_dynamics as classic;

fn states<const N: usize>(spec: &str, count: usize) -> Vec<[[f64; N]; 3]> {
    let path = format!("{}/{spec}", env!("CARGO_MANIFEST_DIR"));
    let robot = Robot::from_file(path).expect("shipped spec");
    let d = DynamicModel::new(robot.model()).expect("dynamics");
    let (lo, hi) = d.limits();
    let b = ([-1.0; N], [1.0; N]);
    let mut rng = SplitMix64(1);
    (0..count)
        .map(|_| {
            let mut s = [[0.0; N]; 3];
            rng.fill_within(lo, hi, &mut s[0]);
            rng.fill_within(&b.0, &b.1, &mut s[1]);
            rng.fill_within(&b.0, &b.1, &mut s[2]);
            s
        })
        .collect()
}

macro_rules! kernels {
    ($m:ident, $function:expr, $st:expr) => {{
        use $m as g;
        let st = $st;
        // Zeroed once: the `_into` forms leave the structural zeros as they are.
        let mut y = [[0.0; g::NUM_PARAMETERS]; g::N];
        let mut yb = [[0.0; g::NUM_BASE_PARAMETERS]; g::N];
        let mut sum = 0.0;
        match $function {
            "inverse_dynamics" => {
                for s in st {
                    let s = black_box(s);
                    sum += g::inverse_dynamics(&s[0], &s[1], &s[2])[0];
                }
            }
            "regressor" => {
                for s in st {
                    let s = black_box(s);
                    y = black_box(g::regressor(&s[0], &s[1], &s[2]));
                    sum += y[1][1];
                }
            }
            "regressor_into" => {
                for s in st {
                    let s = black_box(s);
                    g::regressor_into(&s[0], &s[1], &s[2], black_box(&mut y));
                    sum += y[1][1];
                }
            }
            "regressor_into_f64" => {
                for s in st {
                    let s = black_box(s);
                    g::regressor_into_f64(&s[0], &s[1], &s[2], black_box(&mut y));
                    sum += y[1][1];
                }
            }
            "base_regressor_into_f64" => {
                for s in st {
                    let s = black_box(s);
                    g::base_regressor_into_f64(&s[0], &s[1], &s[2], black_box(&mut yb));
                    sum += yb[1][1];
                }
            }
            "base_regressor" => {
                for s in st {
                    let s = black_box(s);
                    yb = black_box(g::base_regressor(&s[0], &s[1], &s[2]));
                    sum += yb[1][1];
                }
            }
            "base_regressor_into" => {
                for s in st {
                    let s = black_box(s);
                    g::base_regressor_into(&s[0], &s[1], &s[2], black_box(&mut yb));
                    sum += yb[1][1];
                }
            }
            other => panic!("unknown function {other:?}"),
        }
        sum + y[0][0] + yb[0][0]
    }};
}

#[inline(never)]
fn measured_classic(function: &str, st: &[[[f64; classic::N]; 3]]) -> f64 {
    kernels!(classic, function, st)
}

#[inline(never)]
fn measured_psm(function: &str, st: &[[[f64; psm::N]; 3]]) -> f64 {
    kernels!(psm, function, st)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kernel = args.get(1).map_or("classic_regressor_into", String::as_str);
    let count: usize = args.get(2).map_or(Ok(1000), |s| s.parse()).expect("count");
    let sum = if let Some(f) = kernel.strip_prefix("classic_") {
        let st = states("tests/fixtures/psm_classic_dynamics.toml", count);
        measured_classic(f, &st)
    } else if let Some(f) = kernel.strip_prefix("psm_") {
        let st = states("psm-spec/psm-dynamics.toml", count);
        measured_psm(f, &st)
    } else {
        panic!("unknown kernel {kernel:?}")
    };
    println!("{kernel} x{count}: checksum {sum}");
}
