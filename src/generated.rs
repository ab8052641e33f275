//! Kinematics generated at build time from the shipped specs by `build.rs` (byte-identical to
//! the reviewed files in `generated/`, which a test keeps true), and a registry of them so the
//! CLI can serve `--engine generated`.

use std::hint::black_box;

use nalgebra::{Matrix4, Matrix6xX};

use crate::batch::{F64x4, fk_batch, fk_jacobian_batch};
use crate::bench::{Timing, time_per_call};

/// `psm-spec/psm.toml`: Wang et al.'s PSM tree (7 joints incl. jaw).
///
/// ```
/// use poekin::generated::psm as g;
///
/// // yaw, pitch (rad), insertion (m), roll, wrist pitch, wrist yaw, jaw (rad)
/// let q = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5, 0.2];
/// let t = g::fk_tool(&q); // pose of the jaw bisector `tool` in the base frame (m)
/// let (t2, j) = g::fk_jacobian_tool(&q); // and its 6x7 space Jacobian, rows [omega; v]
/// assert_eq!(t, t2);
/// assert_eq!((j.nrows(), j.ncols()), (6, g::N));
/// assert_eq!(g::FRAMES[g::DEFAULT_FRAME], "tool");
/// ```
pub mod psm {
    include!(concat!(env!("OUT_DIR"), "/psm.rs"));
}

/// `psm-spec/psm-classic.toml`: the dVRK's serial PSM model (6 joints).
///
/// ```
/// use poekin::generated::psm_classic as g;
///
/// let q = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5]; // rad, rad, m, rad, rad, rad
/// let t = g::fk_tool_tip(&q); // measured_cp: tool_tip in the base frame (m)
/// let t32 = g::fk_tool_tip(&q.map(|x| x as f32)); // the same code in f32
/// assert!((t.cast::<f32>() - t32).abs().max() < 1e-5);
/// assert_eq!(g::JOINT_NAMES[2], "insertion");
/// ```
pub mod psm_classic {
    include!(concat!(env!("OUT_DIR"), "/psm_classic.rs"));
}

/// A pose (base frame, m) with its space Jacobian (6×n, `[omega; v]`).
pub type PoseJacobian = (Matrix4<f64>, Matrix6xX<f64>);

/// Pose, with the space Jacobian written column by column into a caller's buffer.
type FkJacobianInto = fn(usize, &[f64], &mut [[f64; 6]]) -> Option<Matrix4<f64>>;

/// Times `fk`, `jacobian_space`, `fk_jacobian` of a frame over configurations.
type BenchFn = fn(usize, &[Vec<f64>], usize) -> Option<[Timing; 5]>;

/// A compiled-in robot, seen through f64 slices.
#[derive(Debug, Clone, Copy)]
pub struct Compiled {
    /// Robot name of the spec.
    pub robot: &'static str,
    /// SHA-256 of the spec file the code was generated from.
    pub sha256: &'static str,
    /// Frame names; the index is the frame argument below.
    pub frames: &'static [&'static str],
    /// Number of joints.
    pub dof: usize,
    /// Lower joint limits (rad or m).
    pub lower: &'static [f64],
    /// Upper joint limits (rad or m).
    pub upper: &'static [f64],
    fk: fn(usize, &[f64]) -> Option<Matrix4<f64>>,
    fk_jacobian: fn(usize, &[f64]) -> Option<PoseJacobian>,
    jacobian_body: fn(usize, &[f64]) -> Option<Matrix6xX<f64>>,
    fk_jacobian_into: FkJacobianInto,
    bench: BenchFn,
}

impl Compiled {
    /// Pose of frame `frame` in the base frame; `None` for a wrong frame index or q length.
    pub fn fk(&self, frame: usize, q: &[f64]) -> Option<Matrix4<f64>> {
        (self.fk)(frame, q)
    }

    /// Pose and space Jacobian; `None` for a wrong frame index or q length.
    pub fn fk_jacobian(&self, frame: usize, q: &[f64]) -> Option<PoseJacobian> {
        (self.fk_jacobian)(frame, q)
    }

    /// Median time per call (ns) of the generated `fk`, `jacobian_space` and `fk_jacobian` of
    /// `frame` over `qs`, called with fixed-size arrays (no conversion in the timed loop), then
    /// the time per configuration of batched `fk` and `fk_jacobian` in 4 SIMD lanes
    /// ([`crate::batch`], gathering and scattering included).
    pub fn bench(&self, frame: usize, qs: &[Vec<f64>], passes: usize) -> Option<[Timing; 5]> {
        (self.bench)(frame, qs, passes)
    }

    /// Pose, and the space Jacobian written into `j_space` (one `[omega; v]` per joint) without
    /// allocating; `None` for a wrong frame index or q or buffer length.
    pub fn fk_jacobian_into(
        &self,
        frame: usize,
        q: &[f64],
        j_space: &mut [[f64; 6]],
    ) -> Option<Matrix4<f64>> {
        (self.fk_jacobian_into)(frame, q, j_space)
    }

    /// Body Jacobian; `None` for a wrong frame index or q length.
    pub fn jacobian_body(&self, frame: usize, q: &[f64]) -> Option<Matrix6xX<f64>> {
        (self.jacobian_body)(frame, q)
    }
}

macro_rules! compiled {
    ($m:ident) => {
        Compiled {
            robot: $m::ROBOT,
            sha256: $m::SPEC_SHA256,
            frames: &$m::FRAMES,
            dof: $m::N,
            lower: &$m::LOWER,
            upper: &$m::UPPER,
            fk: |f, q| $m::fk(f, <&[f64; $m::N]>::try_from(q).ok()?),
            fk_jacobian: |f, q| {
                let (t, j) = $m::fk_jacobian(f, <&[f64; $m::N]>::try_from(q).ok()?)?;
                Some((t, Matrix6xX::from_column_slice(j.as_slice())))
            },
            jacobian_body: |f, q| {
                let j = $m::jacobian_body(f, <&[f64; $m::N]>::try_from(q).ok()?)?;
                Some(Matrix6xX::from_column_slice(j.as_slice()))
            },
            fk_jacobian_into: |f, q, out| {
                if out.len() != $m::N {
                    return None;
                }
                let (t, j) = $m::fk_jacobian(f, <&[f64; $m::N]>::try_from(q).ok()?)?;
                for (dst, src) in out.iter_mut().zip(j.column_iter()) {
                    dst.copy_from_slice(src.as_slice());
                }
                Some(t)
            },
            bench: |f, qs, passes| {
                let arrays: Vec<[f64; $m::N]> = qs
                    .iter()
                    .map(|q| <[f64; $m::N]>::try_from(q.as_slice()).ok())
                    .collect::<Option<_>>()?;
                $m::fk(f, &arrays[0])?;
                let n = arrays.len();
                let mut poses = vec![Matrix4::zeros(); n];
                let mut jacobians = vec![$m::Jacobian::<f64>::zeros(); n];
                let zero = || (Matrix4::zeros(), $m::Jacobian::<F64x4>::zeros());
                let scalar = |run: &dyn Fn(&[f64; $m::N])| {
                    time_per_call(n, passes, || arrays.iter().for_each(|q| run(black_box(q))))
                };
                Some([
                    scalar(&|q| {
                        black_box($m::fk(f, q));
                    }),
                    scalar(&|q| {
                        black_box($m::jacobian_space(f, q));
                    }),
                    scalar(&|q| {
                        black_box($m::fk_jacobian(f, q));
                    }),
                    time_per_call(n, passes, || {
                        let _ = fk_batch(
                            |q| $m::fk(f, q).unwrap_or_else(Matrix4::zeros),
                            black_box(&arrays),
                            &mut poses,
                        );
                        black_box(&poses);
                    }),
                    time_per_call(n, passes, || {
                        let _ = fk_jacobian_batch(
                            |q| $m::fk_jacobian(f, q).unwrap_or_else(zero),
                            black_box(&arrays),
                            &mut poses,
                            &mut jacobians,
                        );
                        black_box(&jacobians);
                    }),
                ])
            },
        }
    };
}

/// Every compiled-in robot.
pub const ALL: [Compiled; 2] = [compiled!(psm), compiled!(psm_classic)];

/// The compiled-in robot of this name.
pub fn by_robot(robot: &str) -> Option<&'static Compiled> {
    ALL.iter().find(|c| c.robot == robot)
}
