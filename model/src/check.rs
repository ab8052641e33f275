//! The build-time PoE-vs-DH cross-check: a spec that states both a screw model and a DH table
//! states the robot twice, and the two must be the same robot before code is generated from the
//! screws.
//!
//! For every checked frame that has a DH row of the same name, the pose
//! `prod exp([S_i] theta_i) M` of the screw model ([`crate::geometry::se3::exp_screw`]) is compared with
//! the product of the DH rows' transforms ([`crate::dh::row_transform`]) at deterministic
//! configurations within the joint limits (see [`configurations`]). The disagreement is split
//! into a position error (m, norm of the translation difference) and a rotation error (rad,
//! the angle of `R_poe^T R_dh`). Jacobians are not compared separately: both models' Jacobians
//! are derivatives of these poses, and the emitted Jacobians are the screws' (whose agreement
//! with the runtime evaluator the tests check).

use nalgebra::Matrix4;

use crate::dh;
use crate::geometry::{se3, so3};
use crate::model::Model;
use crate::sample::{self, sampling_range};

/// Default tolerance of `poekin_codegen::Config::cross_check`: 1e-9 m and 1e-9 rad. The
/// shipped specs agree to about 1e-15; a real modelling error (a wrong sign, a swapped axis, a
/// millimetre in a home pose) is many orders of magnitude above it, while 1e-9 leaves room for
/// screws and home poses written with ten or more significant digits.
pub const DEFAULT_TOLERANCE: f64 = 1e-9;

/// Number of pseudo-random configurations, on top of the limit corners of [`configurations`].
pub const RANDOM_SAMPLES: usize = 64;

/// Seed of the [`sample::SplitMix64`] of [`configurations`].
const SEED: u64 = 0x9e37_79b9_7f4a_7c15;

/// The worst disagreement found on one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Disagreement {
    /// Frame name.
    pub frame: String,
    /// Largest position error (m), base frame.
    pub position: f64,
    /// Largest rotation error (rad).
    pub rotation: f64,
    /// The configuration of the worse of the two (rad or m per joint).
    pub q: Vec<f64>,
}

/// Deterministic configurations within the limits: all joints at their lower limits, at their
/// upper limits, at the midpoint, then [`RANDOM_SAMPLES`] draws of a fixed-seed SplitMix64.
/// A continuous joint (infinite limits) takes its values from [-pi, pi], as in `poekin check`.
pub fn configurations(model: &Model) -> Vec<Vec<f64>> {
    let ranges: Vec<(f64, f64)> = model
        .joints
        .iter()
        .map(|j| sampling_range(j.lower, j.upper))
        .collect();
    let lower: Vec<f64> = ranges.iter().map(|r| r.0).collect();
    let upper: Vec<f64> = ranges.iter().map(|r| r.1).collect();
    let mut qs = vec![
        lower.clone(),
        upper.clone(),
        ranges.iter().map(|r| 0.5 * (r.0 + r.1)).collect(),
    ];
    qs.extend(sample::configurations(&lower, &upper, RANDOM_SAMPLES, SEED));
    qs
}

/// Pose of frame `frame` by the screw model.
fn poe(model: &Model, frame: usize, q: &[f64]) -> Matrix4<f64> {
    let f = &model.frames[frame];
    let mut t = Matrix4::<f64>::identity();
    for &i in &f.path {
        let s = &model.screws[i];
        let theta = s.drive.iter().map(|g| g.gain * q[g.joint]).sum::<f64>() + s.offset;
        t *= se3::exp_screw(&s.omega, &s.v, theta);
    }
    t * f.home
}

/// Pose of DH row `row` (the product of the transforms from the base).
fn dh_pose(table: &crate::model::Dh, row: usize, q: &[f64]) -> Matrix4<f64> {
    let mut t = Matrix4::<f64>::identity();
    for k in table.chain(row) {
        let r = &table.rows[k];
        let x: f64 = r.drive.iter().map(|g| g.gain * q[g.joint]).sum();
        t *= dh::row_transform(table.convention, r, x);
    }
    t
}

/// Compares the frames `frames` (indices into `model.frames`) that have a DH row of the same
/// name. Returns the worst disagreement per compared frame, in the order of `frames`; frames
/// without such a row, and every frame of a spec without `[dh]`, are not compared. A NaN error
/// counts as infinitely large.
pub fn compare(model: &Model, frames: &[usize]) -> Vec<Disagreement> {
    let Some(table) = &model.dh else {
        return Vec::new();
    };
    let qs = configurations(model);
    let mut out = Vec::new();
    for &f in frames {
        let name = &model.frames[f].name;
        let Some(row) = table.row_index(name) else {
            continue;
        };
        let mut worst = Disagreement {
            frame: name.clone(),
            position: 0.0,
            rotation: 0.0,
            q: qs[0].clone(),
        };
        let mut worst_score = -1.0;
        for q in &qs {
            let a = poe(model, f, q);
            let b = dh_pose(table, row, q);
            let dp = (se3::translation(&a) - se3::translation(&b)).norm();
            let dr = so3::rotation_angle(&(se3::rotation(&a).transpose() * se3::rotation(&b)));
            let nan_inf = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
            let (dp, dr) = (nan_inf(dp), nan_inf(dr));
            worst.position = worst.position.max(dp);
            worst.rotation = worst.rotation.max(dr);
            if dp.max(dr) > worst_score {
                worst_score = dp.max(dr);
                worst.q = q.clone();
            }
        }
        out.push(worst);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn configurations_are_deterministic_and_within_limits() {
        let spec = r#"
format_version = 1
robot = "arm"
default_frame = "tip"
[[joints]]
name = "a"
kind = "revolute"
lower = -0.5
upper = 0.25
[[joints]]
name = "b"
kind = "continuous"
[dh]
convention = "modified"
[[dh.rows]]
name = "l1"
parent = "base"
kind = "revolute"
drive = { a = 1 }
[[dh.rows]]
name = "tip"
parent = "l1"
kind = "revolute"
a = 0.3
drive = { b = 1 }
"#;
        let m = Model::from_source(spec, "arm.toml").unwrap();
        let qs = configurations(&m);
        assert_eq!(qs, configurations(&m));
        assert_eq!(qs.len(), 3 + RANDOM_SAMPLES);
        assert_eq!(qs[0][0], -0.5);
        assert_eq!(qs[1][0], 0.25);
        for q in &qs {
            assert!((-0.5..=0.25).contains(&q[0]), "{q:?}");
            assert!((-std::f64::consts::PI..=std::f64::consts::PI).contains(&q[1]));
        }
        // The draws of the SplitMix64 that `configurations` wrote out by hand until it used
        // `crate::sample` (computed independently of this crate): the same configurations.
        assert_eq!(qs[3], [-0.17635400221361752, -2.9755043683058418]);
        assert_eq!(qs[4], [0.22816148361537136, -2.4733966836675245]);
        assert_eq!(
            qs[3 + RANDOM_SAMPLES - 1],
            [-0.4448811299623874, 0.6037293680146831]
        );
        // Frames derived from the DH table agree with it.
        let all: Vec<usize> = (0..m.frames.len()).collect();
        let d = compare(&m, &all);
        assert_eq!(d.len(), 2);
        for x in d {
            assert!(x.position < 1e-15 && x.rotation < 1e-15, "{x:?}");
        }
    }
}
