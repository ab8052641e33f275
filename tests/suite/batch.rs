//! Batched SIMD evaluation (four lanes, vectorised sin/cos) against the scalar generated code
//! and the runtime evaluator, at 1e-12, through every batch kernel this CPU has, including a
//! last chunk shorter than four.

use crate::common::*;
use nalgebra::Matrix4;
use poekin::EvalError;
use poekin::batch::{F64x4, Kernel, fk_batch, fk_jacobian_batch};
use poekin::generated::{psm, psm_classic};

/// The kernels this CPU can run (the portable one at least).
/// The kernels of the closure (four-lane) entry points that this CPU has (`Kernel::Avx512`
/// runs only `batch::Frame`s; `src/batch/mod.rs` tests it).
fn kernels() -> Vec<Kernel> {
    Kernel::ALL
        .into_iter()
        .filter(|k| k.is_available() && *k != Kernel::Avx512)
        .collect()
}

macro_rules! batch_agrees {
    ($m:ident, $spec:expr) => {{
        let robot = robot($spec);
        let mut rng = Rng(99);
        // 10 003 configurations: the last chunk has three.
        let qs: Vec<[f64; $m::N]> = (0..10_003)
            .map(|_| rng.q_within_limits(&robot).try_into().unwrap())
            .collect();
        for (f, kernel) in
            (0..$m::FRAMES.len()).flat_map(|f| kernels().into_iter().map(move |k| (f, k)))
        {
            let mut poses = vec![Matrix4::zeros(); qs.len()];
            let mut jacobians = vec![$m::Jacobian::<f64>::zeros(); qs.len()];
            kernel
                .fk_jacobian_batch(
                    |q| $m::fk_jacobian::<F64x4>(f, q).unwrap(),
                    &qs,
                    &mut poses,
                    &mut jacobians,
                )
                .unwrap()
                .unwrap();
            let mut only_poses = vec![Matrix4::zeros(); qs.len()];
            kernel
                .fk_batch(|q| $m::fk::<F64x4>(f, q).unwrap(), &qs, &mut only_poses)
                .unwrap()
                .unwrap();
            let mut worst = 0.0f64;
            for (k, q) in qs.iter().enumerate() {
                let t = robot.fk(f, q).unwrap();
                let js = robot.jacobian_space(f, q).unwrap();
                worst = worst
                    .max((poses[k] - t).abs().max())
                    .max((only_poses[k] - t).abs().max())
                    .max(
                        (nalgebra::Matrix6xX::from_column_slice(jacobians[k].as_slice()) - js)
                            .abs()
                            .max(),
                    );
            }
            assert!(
                worst <= 1e-12,
                "{} frame {} {kernel:?}: {worst:e}",
                $spec,
                $m::FRAMES[f]
            );
        }
    }};
}

#[test]
fn batch_equals_scalar_psm_classic() {
    batch_agrees!(psm_classic, "psm-spec/psm-classic.toml");
}

#[test]
fn batch_equals_scalar_psm() {
    batch_agrees!(psm, "psm-spec/psm.toml");
}

/// The default entry points run the selected kernel: the same bits as that kernel run by
/// name.
#[test]
fn default_entry_points_run_the_selected_kernel() {
    let robot = robot("psm-spec/psm-classic.toml");
    let mut rng = Rng(11);
    let qs: Vec<[f64; psm_classic::N]> = (0..37)
        .map(|_| rng.q_within_limits(&robot).try_into().unwrap())
        .collect();
    let n = qs.len();
    let fkj = psm_classic::fk_jacobian_tool_tip::<F64x4>;
    let (mut t0, mut j0) = (
        vec![Matrix4::zeros(); n],
        vec![psm_classic::Jacobian::<f64>::zeros(); n],
    );
    let (mut t1, mut j1) = (t0.clone(), j0.clone());
    fk_jacobian_batch(fkj, &qs, &mut t0, &mut j0).unwrap();
    Kernel::selected()
        .fk_jacobian_batch(fkj, &qs, &mut t1, &mut j1)
        .unwrap()
        .unwrap();
    assert!(t0 == t1 && j0 == j1);
    assert!(Kernel::selected().is_available());
}

#[test]
fn batch_rejects_bad_input() {
    let qs = vec![[0.0; 6]; 5];
    let mut poses = vec![Matrix4::zeros(); 4];
    let err = fk_batch(psm_classic::fk_tool_tip::<F64x4>, &qs, &mut poses).unwrap_err();
    assert_eq!(
        err,
        EvalError::BatchLength {
            configurations: 5,
            outputs: 4
        }
    );
    let mut qs = vec![[0.0; 6]; 4];
    qs[2][3] = f64::NAN;
    let err = fk_batch(psm_classic::fk_tool_tip::<F64x4>, &qs, &mut poses).unwrap_err();
    assert!(
        matches!(
            err,
            EvalError::BatchNotFinite {
                configuration: 2,
                index: 3,
                ..
            }
        ),
        "{err:?}"
    );
}

/// The frame functions passed directly (the form the docs recommend, which the AVX2 build of
/// the loop inlines), with configurations far outside the limits too (the lane sin/cos takes
/// its scalar path there), against the runtime evaluator at 1e-12.
#[test]
fn batch_of_frame_functions_equals_runtime() {
    let robot = robot("psm-spec/psm-classic.toml");
    let tip = robot.frame(Some("tool_tip")).unwrap();
    let mut rng = Rng(5);
    let mut qs: Vec<[f64; psm_classic::N]> = (0..4001)
        .map(|_| rng.q_within_limits(&robot).try_into().unwrap())
        .collect();
    // Angles of many turns, one near 2^20 pi/2 (the edge of the lanes' fast range), and one
    // beyond it, in the last chunks.
    qs[3998][0] = 1000.25;
    qs[3999][3] = 1_647_099.0;
    qs[4000][4] = -3.0e6;
    let n = qs.len();
    for kernel in kernels() {
        let mut poses = vec![Matrix4::zeros(); n];
        let mut jacobians = vec![psm_classic::Jacobian::<f64>::zeros(); n];
        let mut only_poses = vec![Matrix4::zeros(); n];
        kernel
            .fk_jacobian_batch(
                #[inline(always)]
                |q: &[F64x4; psm_classic::N]| psm_classic::fk_jacobian_tool_tip(q),
                &qs,
                &mut poses,
                &mut jacobians,
            )
            .unwrap()
            .unwrap();
        kernel
            .fk_batch(
                #[inline(always)]
                |q: &[F64x4; psm_classic::N]| psm_classic::fk_tool_tip(q),
                &qs,
                &mut only_poses,
            )
            .unwrap()
            .unwrap();
        for (k, q) in qs.iter().enumerate() {
            // Against the scalar generated code everywhere, and the runtime evaluator within the
            // limits: at 3e6 rad the two evaluators' different rounding of the angle sums (one
            // ulp of 3e6 is 5e-10 rad) alone moves the pose by about 1e-12.
            let (t, j) = psm_classic::fk_jacobian_tool_tip(q);
            let mut d = (poses[k] - t)
                .abs()
                .max()
                .max((only_poses[k] - t).abs().max())
                .max((jacobians[k] - j).abs().max());
            if k < 3998 {
                let t = robot.fk(tip, q).unwrap();
                let js = robot.jacobian_space(tip, q).unwrap();
                d = d.max((poses[k] - t).abs().max()).max(
                    (nalgebra::Matrix6xX::from_column_slice(jacobians[k].as_slice()) - js)
                        .abs()
                        .max(),
                );
            }
            assert!(d <= 1e-12, "{kernel:?} {k}: {d:e}");
        }
    }
}
