//! Structure detection: whether a frame's path has the RCM shape the closed form needs, and
//! the geometry it then precomputes (axes, RCM, wrist offset, limit prefilters).

use std::f64::consts::PI;

use nalgebra::{Matrix3, Matrix4, Vector3};
use poekin_model::geometry::se3;
use poekin_model::model::{Gain, Joint, JointKind, Model};

use super::kernels::{Dir, Sp1, Sp2};
use super::{ClosedForm, LIMIT_SLACK, STRUCTURE_TOL};
use crate::ik::{IkError, translation};

/// One effective joint of the six: `theta = gain * q[joint] + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Axis {
    pub joint: usize,
    pub gain: f64,
    pub offset: f64,
    /// Direction (revolute: axis; prismatic: translation direction).
    pub u: Vector3<f64>,
    /// A point on the axis (revolute).
    pub p: Vector3<f64>,
}

fn unsupported<T>(msg: impl Into<String>) -> Result<T, IkError> {
    Err(IkError::Unsupported(msg.into()))
}

/// Closest points of two lines `(p1, u1)`, `(p2, u2)` (unit directions, not parallel).
fn closest(
    p1: &Vector3<f64>,
    u1: &Vector3<f64>,
    p2: &Vector3<f64>,
    u2: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let r = p2 - p1;
    let b = u1.dot(u2);
    let den = 1.0 - b * b;
    let (d1, d2) = (u1.dot(&r), u2.dot(&r));
    let s = (d1 - b * d2) / den;
    let t = (b * d1 - d2) / den;
    (p1 + u1 * s, p2 + u2 * t)
}

fn line_distance(x: &Vector3<f64>, p: &Vector3<f64>, u: &Vector3<f64>) -> f64 {
    let r = x - p;
    (r - u * u.dot(&r)).norm()
}

/// The value of a screw group of parallel revolute screws at joint value `q`.
fn group_transform(model: &Model, screws: &[usize], q: f64) -> Matrix4<f64> {
    let mut t = Matrix4::identity();
    for &i in screws {
        let s = &model.screws[i];
        let theta = s.offset + s.drive[0].gain * q;
        t *= se3::exp_screw(&s.omega, &s.v, theta);
    }
    t
}

/// The one axis a group of consecutive screws driven by one joint amounts to: for revolute
/// screws, parallel axes whose product is verified (within `tol`, at 9 joint values) to be one
/// rotation about a fixed axis.
pub(crate) fn effective_axis(
    model: &Model,
    screws: &[usize],
    name: &str,
    tol: f64,
) -> Result<Axis, IkError> {
    let first = &model.screws[screws[0]];
    let joint = first.drive[0].joint;
    let (lo, hi) = (model.joints[joint].lower, model.joints[joint].upper);
    if first.kind == JointKind::Prismatic {
        let mut dv = Vector3::zeros();
        let mut ov = Vector3::zeros();
        for &i in screws {
            let s = &model.screws[i];
            dv += s.v * s.drive[0].gain;
            ov += s.v * s.offset;
        }
        let g = dv.norm();
        if g < 1e-12 {
            return unsupported(format!("the {name} screws cancel out (no net translation)"));
        }
        let u = dv / g;
        if (ov - u * u.dot(&ov)).norm() > tol {
            return unsupported(format!(
                "the {name} offsets translate off the insertion direction"
            ));
        }
        return Ok(Axis {
            joint,
            gain: g,
            offset: u.dot(&ov),
            u,
            p: Vector3::zeros(),
        });
    }
    let u = first.omega;
    let (mut gain, mut offset) = (0.0, 0.0);
    for &i in screws {
        let s = &model.screws[i];
        let sigma = s.omega.dot(&u);
        if (s.omega - u * sigma).norm() > tol {
            return unsupported(format!(
                "the screws of the {name} group ({}) are not parallel",
                names(model, screws)
            ));
        }
        gain += sigma * s.drive[0].gain;
        offset += sigma * s.offset;
    }
    if gain.abs() < 1e-12 {
        return unsupported(format!(
            "the {name} group ({}) has no net rotation",
            names(model, screws)
        ));
    }
    if screws.len() == 1 {
        return Ok(Axis {
            joint,
            gain,
            offset,
            u,
            p: first.omega.cross(&first.v),
        });
    }
    // The group must be one rotation about a fixed axis: find the axis from the product at
    // net angle 1 rad, then check it at other joint values.
    let t = group_transform(model, screws, (1.0 - offset) / gain);
    let tr = translation(&t);
    if u.dot(&tr).abs() > tol {
        return unsupported(format!(
            "the {name} group ({}) is not a pure rotation (it translates along its axis)",
            names(model, screws)
        ));
    }
    let r = t.fixed_view::<3, 3>(0, 0).into_owned();
    let a = Matrix3::identity() - r + u * u.transpose();
    let Some(ainv) = a.try_inverse() else {
        return unsupported(format!("the {name} group axis cannot be found"));
    };
    let p = ainv * tr;
    for k in 0..=8 {
        let q = lo + (hi - lo) * k as f64 / 8.0;
        let th = gain * q + offset;
        let expect = se3::exp_screw(&u, &(-u.cross(&p)), th);
        let got = group_transform(model, screws, q);
        let d = (expect - got).abs().max();
        if d > tol {
            return unsupported(format!(
                "the {name} group ({}) is not one rotation about a fixed axis (off by {d:.2e} at q = {q})",
                names(model, screws)
            ));
        }
    }
    Ok(Axis {
        joint,
        gain,
        offset,
        u,
        p,
    })
}

/// The angle phi in [0, pi] between shaft and common normal is |theta5 + beta0| (mod 2π):
/// the cos ranges of the phi that wrist-pitch values within the limits produce.
fn pitch_cos_ranges(a5: &Axis, joint: &Joint, beta0: f64) -> Vec<(f64, f64)> {
    let (t1, t2) = (
        a5.gain * joint.lower + a5.offset + beta0,
        a5.gain * joint.upper + a5.offset + beta0,
    );
    let (a, b) = (t1.min(t2) - 1e-6, t1.max(t2) + 1e-6);
    if b - a >= 2.0 * PI {
        return vec![(-1.0, 1.0)];
    }
    let mut out = Vec::new();
    for k in -3..=3 {
        let sh = 2.0 * PI * k as f64;
        for (lo, hi) in [(a + sh, b + sh), (-(b + sh), -(a + sh))] {
            let (lo, hi) = (lo.max(0.0), hi.min(PI));
            if lo <= hi {
                out.push((hi.cos() - 1e-12, lo.cos() + 1e-12));
            }
        }
    }
    out
}

/// The arc of effective angles of a revolute axis whose joint range (within twice the
/// slack of `Search::copies`) covers less than a turn, as `[cos m, sin m, cos h]`
/// with centre `m` and half width `h`: an angle `theta` can have a copy within the limits
/// only if `cos(theta - m) >= cos h`, a test on its sine and cosine before any `atan2`.
/// `None` when the range is (nearly) a full turn or unbounded: nothing to prune.
fn limit_arc(ax: &Axis, joint: &Joint) -> Option<[f64; 3]> {
    if !joint.lower.is_finite() || !joint.upper.is_finite() {
        return None;
    }
    let (t1, t2) = (
        ax.gain * joint.lower + ax.offset,
        ax.gain * joint.upper + ax.offset,
    );
    let slack = 2.0 * LIMIT_SLACK * ax.gain.abs();
    let (a, b) = (t1.min(t2) - slack, t1.max(t2) + slack);
    let h = 0.5 * (b - a);
    if h >= PI - 1e-3 {
        return None;
    }
    let (sm, cm) = poekin_math::sin_cos(0.5 * (a + b));
    // Rounding of the dot product (~1e-16) is far inside this margin: never prunes a
    // value the exact limit check would keep.
    Some([cm, sm, poekin_math::sin_cos(h).1 - 1e-12])
}

fn names(model: &Model, screws: &[usize]) -> String {
    screws
        .iter()
        .map(|&i| model.screws[i].name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

impl ClosedForm {
    /// Analyses `frame` of `model`; fails with [`IkError::Unsupported`] and the reason when
    /// the frame does not have the RCM structure described in the module documentation.
    pub fn new(model: &Model, frame: usize) -> Result<ClosedForm, IkError> {
        let Some(f) = model.frames.get(frame) else {
            return unsupported(format!("no frame #{frame}"));
        };
        let fname = &f.name;
        // Consecutive screws with the same drive form one group.
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut drives: Vec<&Vec<Gain>> = Vec::new();
        for &i in &f.path {
            let s = &model.screws[i];
            if s.drive.len() != 1 {
                return unsupported(format!(
                    "screw {:?} on the path of frame {fname:?} is driven by {} joints; the closed form needs one joint per axis",
                    s.name,
                    s.drive.len()
                ));
            }
            let same = groups.last().is_some()
                && drives
                    .last()
                    .is_some_and(|d| d[0].joint == s.drive[0].joint)
                && model.screws[*groups.last().unwrap().last().unwrap()].kind == s.kind;
            if same {
                groups.last_mut().unwrap().push(i);
            } else {
                groups.push(vec![i]);
                drives.push(&s.drive);
            }
        }
        let kinds: Vec<JointKind> = groups.iter().map(|g| model.screws[g[0]].kind).collect();
        use JointKind::{Prismatic as P, Revolute as R};
        let shape = || -> Result<ClosedForm, IkError> {
            let k: Vec<&str> = kinds
                .iter()
                .map(|k| if *k == R { "R" } else { "P" })
                .collect();
            unsupported(format!(
                "frame {fname:?} has joint axes {} along its path; the closed form needs R R P R R R (yaw, pitch, insertion, roll, wrist pitch, wrist yaw)",
                k.join(" ")
            ))
        };
        if kinds.len() < 4 || kinds[..4] != [R, R, P, R] {
            return shape();
        }
        let roles = [
            "yaw",
            "pitch",
            "insertion",
            "roll",
            "wrist pitch",
            "wrist yaw",
        ];
        let axis = |k: usize| effective_axis(model, &groups[k], roles[k], STRUCTURE_TOL);
        let (a1, a2, a3, a4) = (axis(0)?, axis(1)?, axis(2)?, axis(3)?);
        let tol = STRUCTURE_TOL;
        if a1.u.cross(&a2.u).norm() < 1e-6 {
            return unsupported("the yaw and pitch axes are parallel");
        }
        let (c1, c2) = closest(&a1.p, &a1.u, &a2.p, &a2.u);
        if (c1 - c2).norm() > tol {
            return unsupported(format!(
                "the yaw and pitch axes do not intersect (they pass {:.3e} m apart): no remote centre of motion",
                (c1 - c2).norm()
            ));
        }
        let c = (c1 + c2) * 0.5;
        let d = a3.u;
        if a4.u.cross(&d).norm() > tol {
            return unsupported("the roll axis is not parallel to the insertion");
        }
        let miss = line_distance(&c, &a4.p, &a4.u);
        if miss > tol {
            return unsupported(format!(
                "the shaft (roll axis) misses the remote centre of motion by {miss:.3e} m"
            ));
        }
        // The remote centre of motion is there; now the wrist.
        if kinds != [R, R, P, R, R, R] {
            return shape();
        }
        let (a5, a6) = (axis(4)?, axis(5)?);
        let axes = [a1, a2, a3, a4, a5, a6];
        for i in 0..6 {
            for j in 0..i {
                if axes[i].joint == axes[j].joint {
                    return unsupported(format!(
                        "joint {:?} drives two of the six axes",
                        model.joints[axes[i].joint].name
                    ));
                }
            }
        }
        if a5.u.dot(&a4.u).abs() > tol {
            return unsupported("the wrist-pitch axis is not perpendicular to the shaft");
        }
        let (w5, w4) = closest(&a5.p, &a5.u, &c, &a4.u);
        if (w5 - w4).norm() > tol {
            return unsupported(format!(
                "the wrist-pitch axis does not meet the shaft (misses by {:.3e} m)",
                (w5 - w4).norm()
            ));
        }
        let w0 = w4;
        let lambda0 = (w0 - c).dot(&d);
        if a6.u.dot(&a5.u).abs() > tol {
            return unsupported("the wrist-yaw axis is not perpendicular to the wrist-pitch axis");
        }
        let (f5, y0) = closest(&a5.p, &a5.u, &a6.p, &a6.u);
        if (f5 - w0).norm() > tol {
            return unsupported(format!(
                "the common normal of the wrist axes does not start on the shaft (off by {:.3e} m)",
                (f5 - w0).norm()
            ));
        }
        let n0 = y0 - w0;
        let a = n0.norm();
        let (a, n0) = if a < tol {
            (0.0, Vector3::zeros())
        } else {
            (a, n0)
        };
        let beta0 = a5.u.dot(&d.cross(&n0)).atan2(d.dot(&n0));
        let s0 = if a5.u.dot(&n0.cross(&a6.u)) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let rm = f.home.fixed_view::<3, 3>(0, 0).into_owned();
        let pm = translation(&f.home);
        let used: Vec<usize> = axes.iter().map(|x| x.joint).collect();
        let arcs = std::array::from_fn(|k| {
            let ax = &axes[k];
            (k != 2)
                .then(|| limit_arc(ax, &model.joints[ax.joint]))
                .flatten()
        });
        let turns = axes.map(|ax| {
            let j = &model.joints[ax.joint];
            let (lo, hi) = crate::sample::sampling_range(j.lower, j.upper);
            (lo, hi, 2.0 * PI / ax.gain.abs())
        });
        Ok(ClosedForm {
            axes,
            c,
            lambda0,
            pitch_cos: pitch_cos_ranges(&a5, &model.joints[a5.joint], beta0),
            s0,
            n0,
            a,
            inv_a: if a > 0.0 { 1.0 / a } else { 0.0 },
            y0_tool: rm.transpose() * (y0 - pm),
            u5_tool: rm.transpose() * a5.u,
            u6_tool: rm.transpose() * a6.u,
            passive: (0..model.dof()).filter(|j| !used.contains(j)).collect(),
            lower: model.joints.iter().map(|j| j.lower).collect(),
            upper: model.joints.iter().map(|j| j.upper).collect(),
            single: std::array::from_fn(|k| {
                let (lo, hi, period) = turns[k];
                let j = &model.joints[axes[k].joint];
                // (A margin over the exact condition against the rounding of the bounds.)
                match k {
                    2 => Some((j.lower, j.upper)),
                    _ => (hi - lo + 4.0 * LIMIT_SLACK < period).then_some((lo, hi)),
                }
            }),
            turns,
            arcs,
            sp_shaft: Sp2::new(&a1.u, &a2.u, &d),
            sp_pitch: Sp1::new(&a2.u, &d),
            sp_roll: Sp1::new(&a4.u, &a5.u),
            sp_wrist_pitch: Sp1::new(&a5.u, &a6.u),
            sp_wrist_yaw: Sp1::new(&a6.u, &a5.u),
            dirs: axes.map(|a| Dir::new(&a.u)),
            inv_gain: axes.map(|a| 1.0 / a.gain),
        })
    }
}
