//! Criterion benchmarks of FK, space Jacobian and fused FK + Jacobian of the PSM tool frames,
//! for the runtime, DH and generated engines, the four-lane batch (runtime CPU dispatch),
//! closed-form IK, and the sin_cos calls of the generated FK alone (libm's and
//! poekin-math's). `poekin bench SPEC` reports the same quantities, with the ratio of each
//! to the libm sin_cos calls, as a table or JSON.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Matrix4;
use poekin::batch::{F64x4, fk_batch, fk_jacobian_batch};
use poekin::generated::{psm, psm_classic};
use poekin::ik::{Ik, Method};
use poekin::kinematics::GeneratedKinematics;
use poekin::{Engine, Kinematics, Robot};

fn spec(robot: &str) -> Robot {
    Robot::from_file(format!("{}/psm-spec/{robot}", env!("CARGO_MANIFEST_DIR")))
        .expect("shipped spec")
}

macro_rules! engines {
    ($c:expr, $label:literal, $file:literal, $frame:literal, $m:ident, $fk:ident, $fkj:ident) => {{
        let robot = spec($file);
        let f = robot.frame(Some($frame)).unwrap();
        let poe = robot.kinematics(Engine::Poe, f).unwrap();
        let dh = robot.kinematics(Engine::Dh, f).unwrap();
        let mut cols = vec![[0.0; 6]; robot.dof()];
        let qs = poekin::sample::within_limits(robot.model(), 1000, 1);
        let arrays: Vec<[f64; $m::N]> = qs
            .iter()
            .map(|q| q.as_slice().try_into().unwrap())
            .collect();
        let angles = poekin_model::ir::fold::trig_angles(robot.model(), f, &qs);
        let mut g = $c.benchmark_group($label);
        g.bench_function("runtime/fk", |b| {
            b.iter(|| {
                qs.iter().for_each(|q| {
                    black_box(poe.fk(black_box(q)));
                })
            })
        });
        g.bench_function("runtime/fk_jacobian", |b| {
            b.iter(|| {
                qs.iter().for_each(|q| {
                    black_box(poe.fk_jacobian(black_box(q), &mut cols));
                })
            })
        });
        g.bench_function("dh/fk", |b| {
            b.iter(|| {
                qs.iter().for_each(|q| {
                    black_box(dh.fk(black_box(q)));
                })
            })
        });
        g.bench_function("dh/fk_jacobian", |b| {
            b.iter(|| {
                qs.iter().for_each(|q| {
                    black_box(dh.fk_jacobian(black_box(q), &mut cols));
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
        let mut poses = vec![Matrix4::zeros(); arrays.len()];
        let mut jacobians = vec![$m::Jacobian::<f64>::zeros(); arrays.len()];
        g.bench_function("simd_x4/fk", |b| {
            b.iter(|| {
                // The frame's own function in an `#[inline(always)]` closure: the AVX2
                // build of the loop inlines it (see `poekin::batch`).
                fk_batch(
                    #[inline(always)]
                    |q: &[F64x4; $m::N]| $m::$fk(q),
                    black_box(&arrays),
                    &mut poses,
                )
                .unwrap();
                black_box(&poses);
            })
        });
        g.bench_function("simd_x4/fk_jacobian", |b| {
            b.iter(|| {
                fk_jacobian_batch(
                    #[inline(always)]
                    |q: &[F64x4; $m::N]| $m::$fkj(q),
                    black_box(&arrays),
                    &mut poses,
                    &mut jacobians,
                )
                .unwrap();
                black_box(&jacobians);
            })
        });
        if let Ok(mut ik) = Ik::for_robot(&robot, f) {
            if ik.closed_form().is_ok() {
                let targets: Vec<Matrix4<f64>> =
                    qs.iter().map(|q| robot.fk(f, q).unwrap()).collect();
                g.bench_function("runtime/ik_closed_form", |b| {
                    b.iter(|| {
                        targets.iter().for_each(|t| {
                            let _ = black_box(ik.solve(&Method::ClosedForm, black_box(t), None));
                        })
                    })
                });
                // The same over the generated kinematics (the FK check is the generated fk).
                let compiled = poekin::generated::by_robot($m::ROBOT).expect("compiled in");
                let kin = GeneratedKinematics::new(compiled, f).expect("frame");
                let mut ik_gen = Ik::for_model(&robot, f, kin);
                g.bench_function("generated/ik_closed_form", |b| {
                    b.iter(|| {
                        targets.iter().for_each(|t| {
                            let _ =
                                black_box(ik_gen.solve(&Method::ClosedForm, black_box(t), None));
                        })
                    })
                });
            }
        }
        g.bench_function("libm/sin_cos_of_fk_angles", |b| {
            b.iter(|| {
                angles.iter().flatten().for_each(|&x| {
                    black_box(black_box(x).sin_cos());
                })
            })
        });
        g.bench_function("poekin_math/sin_cos_of_fk_angles", |b| {
            b.iter(|| {
                angles.iter().flatten().for_each(|&x| {
                    black_box(poekin_math::sin_cos(black_box(x)));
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
        psm_classic,
        fk_tool_tip,
        fk_jacobian_tool_tip
    );
    engines!(
        c,
        "psm_tool_x1000",
        "psm.toml",
        "tool",
        psm,
        fk_tool,
        fk_jacobian_tool
    );
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
