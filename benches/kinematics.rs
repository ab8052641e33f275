//! Criterion benchmarks of FK, space Jacobian and fused FK + Jacobian of the PSM tool frames,
//! for the runtime, DH and generated engines, plus the libm sin_cos calls alone.
//! `poekin bench SPEC` reports the same quantities as a table or JSON.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use poekin::generated::{psm, psm_classic};
use poekin::{Robot, bench, dh_eval, poe};

fn spec(robot: &str) -> Robot {
    Robot::from_file(format!("{}/psm-spec/{robot}", env!("CARGO_MANIFEST_DIR")))
        .expect("shipped spec")
}

macro_rules! engines {
    ($c:expr, $label:literal, $file:literal, $frame:literal, $m:ident) => {{
        let robot = spec($file);
        let f = robot.frame(Some($frame)).unwrap();
        let m = robot.model();
        let row = m.dh.as_ref().and_then(|d| d.row_index($frame)).unwrap();
        let qs = bench::configurations(&robot, 1000, 1);
        let arrays: Vec<[f64; $m::N]> = qs
            .iter()
            .map(|q| q.as_slice().try_into().unwrap())
            .collect();
        let angles = bench::trig_angles(&robot, f, &qs);
        let mut g = $c.benchmark_group($label);
        g.bench_function("runtime/fk", |b| {
            b.iter(|| {
                qs.iter().for_each(|q| {
                    black_box(poe::fk_space(m, f, black_box(q)));
                })
            })
        });
        g.bench_function("runtime/fk_jacobian", |b| {
            b.iter(|| {
                qs.iter().for_each(|q| {
                    black_box(poe::fk_jacobian_space(m, f, black_box(q)));
                })
            })
        });
        g.bench_function("dh/fk", |b| {
            b.iter(|| {
                qs.iter().for_each(|q| {
                    black_box(dh_eval::fk(m, row, black_box(q)));
                })
            })
        });
        g.bench_function("dh/fk_jacobian", |b| {
            b.iter(|| {
                qs.iter().for_each(|q| {
                    black_box(dh_eval::fk_jacobian_space(m, row, black_box(q)));
                })
            })
        });
        g.bench_function("generated/fk", |b| {
            b.iter(|| {
                arrays.iter().for_each(|q| {
                    black_box($m::fk(f, black_box(q)));
                })
            })
        });
        g.bench_function("generated/jacobian_space", |b| {
            b.iter(|| {
                arrays.iter().for_each(|q| {
                    black_box($m::jacobian_space(f, black_box(q)));
                })
            })
        });
        g.bench_function("generated/fk_jacobian", |b| {
            b.iter(|| {
                arrays.iter().for_each(|q| {
                    black_box($m::fk_jacobian(f, black_box(q)));
                })
            })
        });
        g.bench_function("libm/sin_cos_of_fk_angles", |b| {
            b.iter(|| {
                angles.iter().flatten().for_each(|&x| {
                    black_box(black_box(x).sin_cos());
                })
            })
        });
        g.finish();
    }};
}

/// Each iteration evaluates 1000 configurations: divide the reported time by 1000 for one call.
fn kinematics(c: &mut Criterion) {
    engines!(
        c,
        "psm_classic_tool_tip_x1000",
        "psm-classic.toml",
        "tool_tip",
        psm_classic
    );
    engines!(c, "psm_tool_x1000", "psm.toml", "tool", psm);
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
