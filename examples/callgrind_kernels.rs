//! Instruction counts of the kernels of `poekin bench` on the classic PSM (frame `tool_tip`),
//! repeatable on a loaded machine where wall-clock times are not:
//!
//! ```sh
//! cargo build --release --example callgrind_kernels
//! valgrind --tool=callgrind --toggle-collect='*measured*' --callgrind-out-file=/tmp/cg.out \
//!     target/release/examples/callgrind_kernels fk_jacobian 1000
//! callgrind_annotate /tmp/cg.out | head   # total Ir / 1000 = instructions per call
//! ```
//!
//! Kernels: `libm_sin_cos` (the five `f64::sin_cos` calls of one FK), `fused_sin_cos` (the
//! same through `poekin_math::sin_cos`), `fk`, `fk_jacobian` (generated, scalar; `fk_all`,
//! `fk_jacobian_all` with every output stored, as `poekin bench` has them), `batch_fk`,
//! `batch_fk_jacobian` (four lanes, runtime CPU dispatch, the frame's functions in
//! `#[inline(always)]` closures), `batch_fk_frame`, `batch_fk_jacobian_frame` (the same through a `batch_frame!` and
//! `Kernel::selected_for_frames`), `batch_fk_jacobian_by_index` (the same through the by-index
//! dispatcher, as `poekin bench`'s `simd_x4` row), `sin_cos_array` (the generated FK's one
//! five-angle `SinCos::sin_cos_array` call, f64), `lanes_sin_cos_x4` (six angles, as the
//! emitter padded them until 2026-12-17, of four configurations as the batch evaluated them, six `sin_cos_lanes::<4>` in an AVX2
//! build), `lane_type_sin_cos_x4` (the same through the lane type's `SinCos::sin_cos_array`,
//! what the batch runs), `avx2_fma_sin_cos_x4` (those 24 values, and `..._x4_unpadded` the 20 without the
//! emitter's zero angle, through `poekin_math::Kernel::Avx2Fma`), `ik_generated`,
//! `ik_runtime` (closed-form IK over the generated or the runtime kinematics). Only
//! `measured` is counted (setup, such as the batch outputs, is not); it prints a checksum so
//! that nothing is optimised away. Batch and lane kernels: divide by the configurations.

use std::hint::black_box;

use nalgebra::Matrix4;
use poekin::Robot;
use poekin::batch::{F64x4, fk_batch, fk_jacobian_batch};
use poekin::generated::psm_classic as g;
use poekin::ik::{Ik, Method};
use poekin::kinematics::{GeneratedKinematics, PoeKinematics};

struct Data {
    qs: Vec<[f64; g::N]>,
    angles: Vec<Vec<f64>>,
    targets: Vec<Matrix4<f64>>,
}

/// The lane sin/cos of six angle vectors of four lanes compiled for AVX2, as in the batch.
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn lanes_sin_cos_avx2(x: &[[f64; 4]; 6]) -> f64 {
    let mut sum = 0.0;
    for &v in x {
        let (s, c) = poekin_math::sin_cos_lanes(black_box(v));
        sum += s[0] + c[3];
    }
    sum
}

/// The lane type's sin/cos of six angle vectors (`SinCos::sin_cos_array` of `F64x4`, what the
/// generated code calls) compiled for AVX2, as in the batch.
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn lane_type_sin_cos_avx2(x: &[[f64; 4]; 6]) -> f64 {
    let v = black_box(x).map(simba::simd::AutoSimd);
    let (s, c) = <F64x4 as poekin_math::SinCos>::sin_cos_array(v);
    s[0].0[0] + c[5].0[3]
}

#[inline(never)]
fn measured(
    kernel: &str,
    d: &Data,
    ik_gen: &mut Ik<GeneratedKinematics>,
    ik_rt: &mut Ik<PoeKinematics>,
    poses: &mut [Matrix4<f64>],
    jacobians: &mut [g::Jacobian<f64>],
) -> f64 {
    let mut sum = 0.0;
    match kernel {
        "libm_sin_cos" => {
            for a in &d.angles {
                for &x in a {
                    let (s, c) = black_box(x).sin_cos();
                    sum += s + c;
                }
            }
        }
        "fused_sin_cos" => {
            for a in &d.angles {
                for &x in a {
                    let (s, c) = poekin_math::sin_cos(black_box(x));
                    sum += s + c;
                }
            }
        }
        "fk" => {
            for q in &d.qs {
                sum += g::fk_tool_tip(black_box(q))[(0, 3)];
            }
        }
        "fk_jacobian" => {
            for q in &d.qs {
                let (t, j) = g::fk_jacobian_tool_tip(black_box(q));
                sum += t[(0, 3)] + j[(0, 0)];
            }
        }
        // Every output kept (black_box of the whole result), as `poekin bench` times them:
        // above, the compiler drops what the checksum does not read.
        "fk_all" => {
            for q in &d.qs {
                sum += black_box(g::fk_tool_tip(black_box(q)))[(0, 3)];
            }
        }
        "fk_jacobian_all" => {
            for q in &d.qs {
                let (t, j) = black_box(g::fk_jacobian_tool_tip(black_box(q)));
                sum += t[(0, 3)] + j[(0, 0)];
            }
        }
        "sin_cos_array" => {
            for a in &d.angles {
                let mut x = [0.0; 5];
                x.copy_from_slice(&a[..5]);
                let (s, c) = <f64 as poekin_math::SinCos>::sin_cos_array(black_box(x));
                sum += s[0] + c[4];
            }
        }
        "lanes_sin_cos_x4"
        | "lane_type_sin_cos_x4"
        | "avx2_fma_sin_cos_x4"
        | "avx2_fma_sin_cos_x4_unpadded" => {
            for a in d.angles.chunks_exact(4) {
                let mut x = [[0.0; 4]; 6];
                for (l, al) in a.iter().enumerate() {
                    for (j, &v) in al.iter().take(5).enumerate() {
                        x[j][l] = v;
                    }
                }
                sum += match kernel {
                    // SAFETY: checked just before.
                    "lanes_sin_cos_x4" if poekin_math::Kernel::Avx2Fma.is_available() => unsafe {
                        lanes_sin_cos_avx2(&x)
                    },
                    // SAFETY: checked just before.
                    "lane_type_sin_cos_x4" if poekin_math::Kernel::Avx2Fma.is_available() => unsafe {
                        lane_type_sin_cos_avx2(&x)
                    },
                    "avx2_fma_sin_cos_x4" => {
                        let (s, c) = poekin_math::Kernel::Avx2Fma
                            .sin_cos::<24>(black_box(*x.as_flattened().first_chunk().unwrap()))
                            .expect("an AVX2 + FMA CPU");
                        s[0] + c[23]
                    }
                    "avx2_fma_sin_cos_x4_unpadded" => {
                        let (s, c) = poekin_math::Kernel::Avx2Fma
                            .sin_cos::<20>(black_box(*x.as_flattened().first_chunk().unwrap()))
                            .expect("an AVX2 + FMA CPU");
                        s[0] + c[19]
                    }
                    _ => panic!("{kernel} needs an AVX2 + FMA CPU"),
                };
            }
        }
        "batch_fk" => {
            fk_batch(
                #[inline(always)]
                |q: &[F64x4; g::N]| g::fk_tool_tip(q),
                black_box(&d.qs),
                poses,
            )
            .expect("valid batch");
            sum += poses.iter().map(|t| t[(0, 3)]).sum::<f64>();
        }
        "batch_fk_jacobian" => {
            fk_jacobian_batch(
                #[inline(always)]
                |q: &[F64x4; g::N]| g::fk_jacobian_tool_tip(q),
                black_box(&d.qs),
                poses,
                jacobians,
            )
            .expect("valid batch");
            sum += jacobians.iter().map(|j| j[(0, 0)]).sum::<f64>();
        }
        "batch_fk_frame" | "batch_fk_jacobian_frame" => {
            let frame = poekin::batch_frame!(g::N, g::fk_tool_tip, g::fk_jacobian_tool_tip);
            if kernel == "batch_fk_frame" {
                poekin::batch::fk_batch_frame(&frame, black_box(&d.qs), poses)
                    .expect("valid batch");
            } else {
                poekin::batch::fk_jacobian_batch_frame(&frame, black_box(&d.qs), poses, jacobians)
                    .expect("valid batch");
            }
            sum += poses.iter().map(|t| t[(0, 3)]).sum::<f64>();
        }
        "batch_fk_jacobian_by_index" => {
            fk_jacobian_batch(
                |q: &[F64x4; g::N]| g::fk_jacobian(g::DEFAULT_FRAME, q).expect("frame"),
                black_box(&d.qs),
                poses,
                jacobians,
            )
            .expect("valid batch");
            sum += jacobians.iter().map(|j| j[(0, 0)]).sum::<f64>();
        }
        "ik_generated" => {
            for t in &d.targets {
                let r = ik_gen.solve(&Method::ClosedForm, black_box(t), None);
                sum += r.map_or(f64::NAN, |r| r.q[0]);
            }
        }
        "ik_runtime" => {
            for t in &d.targets {
                let r = ik_rt.solve(&Method::ClosedForm, black_box(t), None);
                sum += r.map_or(f64::NAN, |r| r.q[0]);
            }
        }
        other => panic!("unknown kernel {other:?}"),
    }
    sum
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kernel = args.get(1).map_or("fk_jacobian", String::as_str);
    let count: usize = args.get(2).map_or(Ok(1000), |s| s.parse()).expect("count");
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/psm-spec/psm-classic.toml");
    let robot = Robot::from_file(spec).expect("shipped spec");
    let f = robot.frame(Some("tool_tip")).expect("frame");
    let qs = poekin::sample::within_limits(robot.model(), count, 1);
    let data = Data {
        qs: qs
            .iter()
            .map(|q| q.as_slice().try_into().expect("dof"))
            .collect(),
        angles: poekin_model::ir::fold::trig_angles(robot.model(), f, &qs),
        targets: qs.iter().map(|q| robot.fk(f, q).expect("fk")).collect(),
    };
    let compiled = poekin::generated::by_robot(g::ROBOT).expect("compiled in");
    let kin = GeneratedKinematics::new(compiled, f).expect("frame");
    let mut ik_gen = Ik::for_model(&robot, f, kin);
    let mut ik_rt = Ik::for_robot(&robot, f).expect("closed form");
    let mut poses = vec![Matrix4::zeros(); count];
    let mut jacobians = vec![g::Jacobian::<f64>::zeros(); count];
    let sum = measured(
        kernel,
        &data,
        &mut ik_gen,
        &mut ik_rt,
        &mut poses,
        &mut jacobians,
    );
    println!("{kernel} x{count}: checksum {sum}");
}
