//! Timing of the evaluators, shared by `poekin bench` and the criterion benches: median
//! nanoseconds per call over a fixed seeded set of configurations within the joint limits.

use std::hint::black_box;
use std::time::Instant;

use crate::rng::SplitMix64;
use crate::{Engine, JacobianKind, Robot, dh_eval, poe};

/// Median and minimum time per call over repeated passes (ns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Median over passes of (pass time / calls per pass), ns.
    pub median_ns: f64,
    /// Fastest pass, ns per call.
    pub min_ns: f64,
}

/// Runs `pass` (which makes `calls` calls) `passes` times after one warm-up pass.
pub fn time_per_call(calls: usize, passes: usize, mut pass: impl FnMut()) -> Timing {
    pass();
    let mut per_call: Vec<f64> = (0..passes.max(1))
        .map(|_| {
            let start = Instant::now();
            pass();
            start.elapsed().as_secs_f64() * 1e9 / calls as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    Timing {
        median_ns: per_call[per_call.len() / 2],
        min_ns: per_call[0],
    }
}

/// SplitMix64 configurations within the limits: the fixed benchmark set for a seed.
pub fn configurations(robot: &Robot, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64(seed);
    let (lower, upper): (Vec<f64>, Vec<f64>) = robot
        .model()
        .joints
        .iter()
        .map(|j| (j.lower, j.upper))
        .unzip();
    (0..count)
        .map(|_| {
            let mut q = vec![0.0; lower.len()];
            rng.fill_within(&lower, &upper, &mut q);
            q
        })
        .collect()
}

/// One benchmark row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// runtime, dh, generated, or libm for the trigonometry alone.
    pub engine: &'static str,
    /// fk, jacobian_space, fk_jacobian, or sin_cos.
    pub function: String,
    /// Its timing.
    pub timing: Timing,
}

/// FK, space Jacobian and fused FK + Jacobian of `frame` by the runtime and DH evaluators.
pub fn model_rows(robot: &Robot, frame: usize, qs: &[Vec<f64>], passes: usize) -> Vec<Row> {
    let m = robot.model();
    let mut rows = Vec::new();
    let n = qs.len();
    let mut row = |engine, function: &str, timing| {
        rows.push(Row {
            engine,
            function: function.into(),
            timing,
        })
    };
    row(
        "runtime",
        "fk",
        time_per_call(n, passes, || {
            qs.iter().for_each(|q| {
                black_box(poe::fk_space(m, frame, black_box(q)));
            })
        }),
    );
    row(
        "runtime",
        "jacobian_space",
        time_per_call(n, passes, || {
            qs.iter().for_each(|q| {
                black_box(poe::fk_jacobian_space(m, frame, black_box(q)).1);
            })
        }),
    );
    row(
        "runtime",
        "fk_jacobian",
        time_per_call(n, passes, || {
            qs.iter().for_each(|q| {
                black_box(poe::fk_jacobian_space(m, frame, black_box(q)));
            })
        }),
    );
    if let Some(row_index) =
        m.dh.as_ref()
            .and_then(|d| d.row_index(&m.frames[frame].name))
    {
        row(
            "dh",
            "fk",
            time_per_call(n, passes, || {
                qs.iter().for_each(|q| {
                    black_box(dh_eval::fk(m, row_index, black_box(q)));
                })
            }),
        );
        row(
            "dh",
            "jacobian_space",
            time_per_call(n, passes, || {
                qs.iter().for_each(|q| {
                    black_box(dh_eval::fk_jacobian_space(m, row_index, black_box(q)).1);
                })
            }),
        );
        row(
            "dh",
            "fk_jacobian",
            time_per_call(n, passes, || {
                qs.iter().for_each(|q| {
                    black_box(dh_eval::fk_jacobian_space(m, row_index, black_box(q)));
                })
            }),
        );
    }
    rows
}

/// The distinct revolute angles the generated FK of `frame` takes the sine and cosine of
/// (theta and -theta count once), evaluated at each configuration.
pub fn trig_angles(robot: &Robot, frame: usize, qs: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let m = robot.model();
    let chain = poekin_codegen::fold::chain(m, frame);
    let mut keys: Vec<&poekin_codegen::fold::Link> = Vec::new();
    for l in chain
        .iter()
        .filter(|l| l.kind == poekin_codegen::model::JointKind::Revolute)
    {
        let same = |a: &poekin_codegen::fold::Link| {
            let pos = a.drive == l.drive && a.offset == l.offset;
            let neg = a.drive.len() == l.drive.len()
                && a.drive
                    .iter()
                    .zip(&l.drive)
                    .all(|(x, y)| x.joint == y.joint && x.gain == -y.gain)
                && a.offset == -l.offset;
            pos || neg
        };
        if !keys.iter().any(|k| same(k)) {
            keys.push(l);
        }
    }
    qs.iter()
        .map(|q| {
            keys.iter()
                .map(|l| {
                    l.drive
                        .iter()
                        .fold(l.offset, |acc, g| acc + g.gain * q[g.joint])
                })
                .collect()
        })
        .collect()
}

/// The cost of the generated FK's `sin_cos` calls alone: libm `sin_cos` of each distinct angle.
pub fn sin_cos_row(robot: &Robot, frame: usize, qs: &[Vec<f64>], passes: usize) -> Row {
    let angles = trig_angles(robot, frame, qs);
    let k = angles.first().map_or(0, Vec::len);
    let timing = time_per_call(qs.len(), passes, || {
        for a in &angles {
            for &x in a {
                black_box(black_box(x).sin_cos());
            }
        }
    });
    Row {
        engine: "libm",
        function: format!("sin_cos x{k}"),
        timing,
    }
}

/// Checks a frame and q set once, so that benchmarks time valid work only.
pub fn validate(robot: &Robot, frame: usize, qs: &[Vec<f64>]) -> Result<(), crate::EvalError> {
    for q in qs.iter().take(1) {
        robot.jacobian_with(Engine::Runtime, JacobianKind::Space, frame, q)?;
    }
    Ok(())
}

/// The same angles as [`sin_cos_row`] through `poekin_math::sin_cos`, the fused sin/cos the
/// generated code calls.
pub fn fast_sin_cos_row(robot: &Robot, frame: usize, qs: &[Vec<f64>], passes: usize) -> Row {
    let angles = trig_angles(robot, frame, qs);
    let k = angles.first().map_or(0, Vec::len);
    let timing = time_per_call(qs.len(), passes, || {
        for a in &angles {
            for &x in a {
                black_box(poekin_math::sin_cos(black_box(x)));
            }
        }
    });
    Row {
        engine: "poekin_math",
        function: format!("sin_cos x{k}"),
        timing,
    }
}

/// The same angles as [`sin_cos_row`] in the one `poekin_math::SinCos::sin_cos_array` call
/// the generated code makes, so the fastest array kernel of the CPU; `None` above 8 angles.
pub fn sin_cos_array_row(
    robot: &Robot,
    frame: usize,
    qs: &[Vec<f64>],
    passes: usize,
) -> Option<Row> {
    let angles = trig_angles(robot, frame, qs);
    let k = angles.first().map_or(0, Vec::len);
    let timing = match k {
        1 => time_array::<1>(&angles, passes),
        2 => time_array::<2>(&angles, passes),
        3 => time_array::<3>(&angles, passes),
        4 => time_array::<4>(&angles, passes),
        5 => time_array::<5>(&angles, passes),
        6 => time_array::<6>(&angles, passes),
        7 => time_array::<7>(&angles, passes),
        8 => time_array::<8>(&angles, passes),
        _ => return None,
    };
    Some(Row {
        engine: "poekin_math",
        function: format!("sin_cos_array x{k}"),
        timing,
    })
}

fn time_array<const L: usize>(angles: &[Vec<f64>], passes: usize) -> Timing {
    let arrays: Vec<[f64; L]> = angles
        .iter()
        .map(|a| {
            let mut x = [0.0; L];
            x[..a.len()].copy_from_slice(a);
            x
        })
        .collect();
    time_per_call(arrays.len(), passes, || {
        for &x in &arrays {
            black_box(<f64 as poekin_math::SinCos>::sin_cos_array(black_box(x)));
        }
    })
}

/// Closed-form IK of `frame` (runtime evaluator) for the pose of each configuration, median
/// ns per solve; `None` when the robot has no closed form for that frame.
pub fn closed_form_ik_row(
    robot: &Robot,
    frame: usize,
    qs: &[Vec<f64>],
    passes: usize,
) -> Option<Row> {
    let mut ik = crate::ik::Ik::for_robot(robot, frame).ok()?;
    ik.closed_form().ok()?;
    let targets: Vec<nalgebra::Matrix4<f64>> = qs
        .iter()
        .map(|q| robot.fk(frame, q))
        .collect::<Result<_, _>>()
        .ok()?;
    let method = crate::ik::Method::ClosedForm;
    let timing = time_per_call(targets.len(), passes, || {
        for t in &targets {
            let _ = black_box(ik.solve(&method, black_box(t), None));
        }
    });
    Some(Row {
        engine: "runtime",
        function: "ik_closed_form".into(),
        timing,
    })
}

/// [`closed_form_ik_row`] over the compiled-in generated kinematics (the fast path of
/// [`crate::ik::Ik::for_generated`]; `compiled` must be the code generated from the spec
/// `robot` was loaded from), engine `generated`.
pub fn closed_form_ik_generated_row(
    robot: &Robot,
    frame: usize,
    qs: &[Vec<f64>],
    passes: usize,
    compiled: &'static crate::generated::Compiled,
) -> Option<Row> {
    let kin = crate::ik::GeneratedKinematics::new(compiled, frame)?;
    let mut ik = crate::ik::Ik::for_model(robot, frame, kin);
    ik.closed_form().ok()?;
    let targets: Vec<nalgebra::Matrix4<f64>> = qs
        .iter()
        .map(|q| robot.fk(frame, q))
        .collect::<Result<_, _>>()
        .ok()?;
    let method = crate::ik::Method::ClosedForm;
    let timing = time_per_call(targets.len(), passes, || {
        for t in &targets {
            let _ = black_box(ik.solve(&method, black_box(t), None));
        }
    });
    Some(Row {
        engine: "generated",
        function: "ik_closed_form".into(),
        timing,
    })
}

/// The batch of the classic PSM's `tool_tip` through `#[inline(always)]` closures over its
/// frame functions (the form that the AVX2 build of the batch loop inlines; the by-index
/// dispatcher that the `simd_x4` rows go through is not inlined and runs the baseline
/// build), ns per configuration (a batch of all of `qs` per pass, divided by its length).
/// Empty for any other robot or frame.
pub fn classic_tool_tip_batch_rows(
    robot: &Robot,
    frame: usize,
    qs: &[Vec<f64>],
    passes: usize,
) -> Vec<Row> {
    use crate::batch::{F64x4, fk_batch, fk_jacobian_batch};
    use crate::generated::psm_classic as g;
    let m = robot.model();
    if m.robot != g::ROBOT || m.frames[frame].name != "tool_tip" {
        return Vec::new();
    }
    let Ok(arrays) = qs
        .iter()
        .map(|q| <[f64; g::N]>::try_from(q.as_slice()))
        .collect::<Result<Vec<_>, _>>()
    else {
        return Vec::new();
    };
    let n = arrays.len();
    let mut poses = vec![nalgebra::Matrix4::zeros(); n];
    let mut jacobians = vec![g::Jacobian::<f64>::zeros(); n];
    let fk = time_per_call(n, passes, || {
        let _ = fk_batch(
            #[inline(always)]
            |q: &[F64x4; g::N]| g::fk_tool_tip(q),
            black_box(&arrays),
            &mut poses,
        );
        black_box(&poses);
    });
    let fkj = time_per_call(n, passes, || {
        let _ = fk_jacobian_batch(
            #[inline(always)]
            |q: &[F64x4; g::N]| g::fk_jacobian_tool_tip(q),
            black_box(&arrays),
            &mut poses,
            &mut jacobians,
        );
        black_box(&jacobians);
    });
    let mut rows = vec![
        Row {
            engine: "simd_x4_fn",
            function: "fk".into(),
            timing: fk,
        },
        Row {
            engine: "simd_x4_fn",
            function: "fk_jacobian".into(),
            timing: fkj,
        },
    ];
    // The eight-lane kernel, where the CPU has it (not the default; see `poekin::batch`).
    let kernel = crate::batch::Kernel::Avx512;
    if kernel.is_available() {
        let frame = crate::batch_frame!(g::N, g::fk_tool_tip, g::fk_jacobian_tool_tip);
        let fk = time_per_call(n, passes, || {
            let _ = kernel.fk_batch_frame(&frame, black_box(&arrays), &mut poses);
            black_box(&poses);
        });
        let fkj = time_per_call(n, passes, || {
            let _ = kernel.fk_jacobian_batch_frame(
                &frame,
                black_box(&arrays),
                &mut poses,
                &mut jacobians,
            );
            black_box(&jacobians);
        });
        for (function, timing) in [("fk", fk), ("fk_jacobian", fkj)] {
            rows.push(Row {
                engine: "simd_x8_512",
                function: function.into(),
                timing,
            });
        }
    }
    rows
}
