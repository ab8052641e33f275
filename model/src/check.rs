//! The PoE-vs-DH cross-check: a spec that states both a screw model and a DH table states the
//! robot twice, and the two must be the same robot. `poekin_codegen` runs it before code is
//! generated from the screws (on [`configurations`]), `poekin check` on its own sampled
//! configurations ([`compare_at`]).
//!
//! For every checked frame that has a DH row of the same name, the pose and space Jacobian of
//! the screw model ([`crate::eval::poe`]) are compared with those of the DH rows
//! ([`crate::eval::dh`]). The pose disagreement is reported twice: as a position error (m, norm
//! of the translation difference) with a rotation error (rad, the angle of `R_poe^T R_dh`),
//! and as the largest entry of the difference of the 4×4 matrices; the Jacobian disagreement
//! as the largest entry of the difference of the 6×n space Jacobians.

use crate::eval::{dh, poe};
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
    /// Frame index in `model.frames`.
    pub index: usize,
    /// Largest position error (m), base frame.
    pub position: f64,
    /// Largest rotation error (rad).
    pub rotation: f64,
    /// Largest absolute entry of `T_poe - T_dh` (m in the last column); NaN if any is NaN.
    pub pose_entry: f64,
    /// Largest absolute entry of `J_poe - J_dh`, space Jacobians `[omega; v]`; NaN if any is
    /// NaN.
    pub jacobian_entry: f64,
    /// The configuration of the worse of position and rotation error (rad or m per joint).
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

/// Compares the frames `frames` (indices into `model.frames`) that have a DH row of the same
/// name, at [`configurations`]. Returns the worst disagreement per compared frame, in the
/// order of `frames`; frames without such a row, and every frame of a spec without `[dh]`, are
/// not compared. A NaN position or rotation error counts as infinitely large.
pub fn compare(model: &Model, frames: &[usize]) -> Vec<Disagreement> {
    compare_at(model, frames, &configurations(model))
}

/// [`compare`] at the configurations `qs` (each of length `model.dof()`, at least one).
pub fn compare_at(model: &Model, frames: &[usize], qs: &[Vec<f64>]) -> Vec<Disagreement> {
    let Some(table) = &model.dh else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for &f in frames {
        let name = &model.frames[f].name;
        let Some(row) = table.row_index(name) else {
            continue;
        };
        let mut worst = Disagreement {
            frame: name.clone(),
            index: f,
            position: 0.0,
            rotation: 0.0,
            pose_entry: 0.0,
            jacobian_entry: 0.0,
            q: qs.first().cloned().unwrap_or_default(),
        };
        let mut worst_score = -1.0;
        for q in qs {
            let (a, ja) = poe::fk_jacobian_space(model, f, q);
            let (b, jb) = dh::fk_jacobian_space(model, row, q);
            let dp = (se3::translation(&a) - se3::translation(&b)).norm();
            let dr = so3::rotation_angle(&(se3::rotation(&a).transpose() * se3::rotation(&b)));
            let nan_inf = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
            let (dp, dr) = (nan_inf(dp), nan_inf(dr));
            worst.position = worst.position.max(dp);
            worst.rotation = worst.rotation.max(dr);
            worst.pose_entry = worse(worst.pose_entry, max_abs((a - b).iter()));
            worst.jacobian_entry = worse(worst.jacobian_entry, max_abs((ja - jb).iter()));
            if dp.max(dr) > worst_score {
                worst_score = dp.max(dr);
                worst.q = q.clone();
            }
        }
        out.push(worst);
    }
    out
}

/// Largest absolute entry; NaN if any entry is NaN.
fn max_abs<'a>(m: impl IntoIterator<Item = &'a f64>) -> f64 {
    m.into_iter().fold(0.0, |acc, x| worse(acc, x.abs()))
}

/// The larger of two disagreements; NaN (which `f64::max` would drop) wins.
pub fn worse(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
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
            assert!(x.pose_entry < 1e-15 && x.jacobian_entry < 1e-15, "{x:?}");
        }
    }

    #[test]
    fn nan_disagreement_is_not_dropped() {
        // f64::max(0.0, NaN) is 0.0: a NaN pose would have passed the tolerance test.
        assert_eq!(0.0f64.max(f64::NAN), 0.0);
        assert!(worse(0.0, f64::NAN).is_nan());
        assert!(worse(f64::NAN, 1.0).is_nan());
        assert_eq!(worse(1e-3, 2e-3), 2e-3);
        assert!(max_abs(&[0.0, -f64::NAN, 1.0]).is_nan());
        assert_eq!(max_abs(&[0.5, -2.0]), 2.0);
    }
}
