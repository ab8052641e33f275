//! `poekin export urdf`: a validated model as URDF.
//!
//! Every frame becomes a `<link>` of the same name under the root link `base` (the spec's base
//! frame). Between a frame and its parent, each screw of the frame's own part of the path
//! becomes one URDF joint per drive term: its joint frame sits on the screw axis (the point of
//! the axis nearest the frame's origin) with the frame's home orientation, so
//! `parent * origin * M(x)` reproduces `exp([S] x)` (a planar group or a coupling is a chain of
//! joints on their axes). A screw's constant offset is folded into its first joint's origin.
//! Intermediate links are named `<frame>__<screw>` (`…_<k>` for the k-th drive term); where
//! the frame's origin lies on its last screw's axis, that joint's child is the frame itself,
//! else a fixed joint `<frame>__fixed` places the frame.
//!
//! Joint values: the first drive term of joint `j` with gain ±1 becomes the URDF joint named
//! `j` (the sign goes into its axis), carrying `j`'s limits (`continuous` for a continuous
//! joint); every other term is a `<mimic joint="j" multiplier="gain">` joint. A joint with no
//! ±1 term (e.g. the PSM jaw, driven with gains ±0.5) gets a joint `j` of its own, on a link
//! `<j>__input` hanging off `base` that moves nothing, so that the mimics have a joint to follow.
//! URDF requires `effort` and `velocity` on a limit: `effort` is written as 0 (poekin has no
//! effort limits), `velocity` as the spec's velocity limit or 0 when it has none.
//!
//! Numbers are written in the shortest form that reads back as the same `f64` (at most 17
//! significant digits), so a re-import gives the same numbers.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use nalgebra::{Matrix3, Matrix4, Vector3};
use poekin_model::geometry::rpy::rpy_of;
use poekin_model::geometry::se3;
use poekin_model::model::{JointKind, Model};

/// Why a model cannot be written as URDF.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    /// Two generated URDF links would have this name.
    #[error("two URDF links would be named {0:?}")]
    DuplicateLink(String),
    /// Two generated URDF joints would have this name.
    #[error("two URDF joints would be named {0:?}")]
    DuplicateJoint(String),
    /// The frames' parents form a cycle (a validated model has none).
    #[error("the frames' parents form a cycle")]
    FrameCycle,
    /// A frame's screw path does not start with its parent's (a validated model's does).
    #[error("frame {0:?}: its path does not continue its parent's")]
    PathNotContinued(String),
}

fn num(x: f64) -> String {
    // Shortest round-trip form; `-0.0` is written as 0 (the same pose).
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:?}")
    }
}

fn triple(v: &[f64; 3]) -> String {
    format!("{} {} {}", num(v[0]), num(v[1]), num(v[2]))
}

struct Writer {
    links: BTreeSet<String>,
    joints: BTreeSet<String>,
    text: String,
}

struct UrdfJoint<'a> {
    name: String,
    kind: &'a str,
    parent: &'a str,
    child: &'a str,
    origin: Matrix4<f64>,
    axis: Option<Vector3<f64>>,
    /// (lower, upper, velocity)
    limit: Option<(f64, f64, f64)>,
    /// (joint, multiplier)
    mimic: Option<(&'a str, f64)>,
}

impl Writer {
    fn link(&mut self, name: &str) -> Result<(), ExportError> {
        if !self.links.insert(name.to_string()) {
            return Err(ExportError::DuplicateLink(name.to_string()));
        }
        let _ = writeln!(self.text, "  <link name=\"{name}\"/>");
        Ok(())
    }

    fn joint(&mut self, j: UrdfJoint<'_>) -> Result<(), ExportError> {
        if !self.joints.insert(j.name.clone()) {
            return Err(ExportError::DuplicateJoint(j.name));
        }
        let t = se3::translation(&j.origin);
        let rpy = rpy_of(&se3::rotation(&j.origin));
        let _ = writeln!(
            self.text,
            "  <joint name=\"{}\" type=\"{}\">",
            j.name, j.kind
        );
        let _ = writeln!(
            self.text,
            "    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    <origin xyz=\"{}\" rpy=\"{}\"/>",
            j.parent,
            j.child,
            triple(&[t.x, t.y, t.z]),
            triple(&rpy)
        );
        if let Some(a) = j.axis {
            let _ = writeln!(
                self.text,
                "    <axis xyz=\"{}\"/>",
                triple(&[a.x, a.y, a.z])
            );
        }
        if let Some((lo, hi, v)) = j.limit {
            let _ = writeln!(
                self.text,
                "    <limit lower=\"{}\" upper=\"{}\" effort=\"0\" velocity=\"{}\"/>",
                num(lo),
                num(hi),
                num(v)
            );
        }
        if let Some((driver, m)) = j.mimic {
            let _ = writeln!(
                self.text,
                "    <mimic joint=\"{driver}\" multiplier=\"{}\" offset=\"0\"/>",
                num(m)
            );
        }
        let _ = writeln!(self.text, "  </joint>");
        Ok(())
    }
}

/// The URDF text of `model`; errors only when generated names would collide.
pub fn export(model: &Model) -> Result<String, ExportError> {
    let mut w = Writer {
        links: BTreeSet::new(),
        joints: BTreeSet::new(),
        text: String::new(),
    };
    let _ = writeln!(w.text, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        w.text,
        "<!-- Exported by poekin export urdf from robot {}; frames are links of the same name. -->",
        model.robot
    );
    let _ = writeln!(w.text, "<robot name=\"{}\">", model.robot);
    w.link("base")?;
    // Frames parents first (a parent may be listed after its child).
    let mut order = Vec::new();
    let mut placed = vec![false; model.frames.len()];
    while order.len() < model.frames.len() {
        let before = order.len();
        for (i, f) in model.frames.iter().enumerate() {
            if !placed[i] && f.parent.is_none_or(|p| placed[p]) {
                placed[i] = true;
                order.push(i);
            }
        }
        if order.len() == before {
            return Err(ExportError::FrameCycle);
        }
    }
    for &i in &order {
        w.link(&model.frames[i].name)?;
    }
    // Joint j's actuated URDF joint: taken by the first ±1 drive term met.
    let mut actuated = vec![false; model.dof()];
    for &i in &order {
        let f = &model.frames[i];
        let (parent_name, parent_home, inherited) = match f.parent {
            Some(p) => {
                let pf = &model.frames[p];
                (pf.name.as_str(), pf.home, pf.path.len())
            }
            None => ("base", Matrix4::identity(), 0),
        };
        if f.parent
            .is_some_and(|p| !f.path.starts_with(&model.frames[p].path))
        {
            return Err(ExportError::PathNotContinued(f.name.clone()));
        }
        let own = &f.path[inherited..];
        let rf = se3::rotation(&f.home);
        let pf = se3::translation(&f.home);
        let mut prev_name = parent_name.to_string();
        let mut prev_pose = parent_home;
        for (si, &s) in own.iter().enumerate() {
            let sc = &model.screws[s];
            let revolute = sc.kind == JointKind::Revolute;
            let (dir, point) = if revolute {
                let p0 = sc.omega.cross(&sc.v);
                (sc.omega, p0 + sc.omega * sc.omega.dot(&(pf - p0)))
            } else {
                (sc.v, pf)
            };
            let pose = se3::from_parts(&rf, &point);
            let axis = rf.transpose() * dir;
            let last_screw = si + 1 == own.len();
            let on_frame = (point - pf).norm() == 0.0;
            let motion = |x: f64| -> Matrix4<f64> {
                if revolute {
                    se3::from_parts(&se3::rot_axis(&axis, x), &Vector3::zeros())
                } else {
                    se3::from_parts(&Matrix3::identity(), &(axis * x))
                }
            };
            for (ti, g) in sc.drive.iter().enumerate() {
                let last = last_screw && ti + 1 == sc.drive.len();
                let base_name = if sc.drive.len() == 1 {
                    format!("{}__{}", f.name, sc.name)
                } else {
                    format!("{}__{}_{ti}", f.name, sc.name)
                };
                let child = if last && on_frame {
                    f.name.clone()
                } else {
                    w.link(&base_name)?;
                    base_name.clone()
                };
                let mut origin = if ti == 0 {
                    se3::inverse(&prev_pose) * pose
                } else {
                    Matrix4::identity()
                };
                if ti == 0 && sc.offset != 0.0 {
                    origin *= motion(sc.offset);
                }
                let joint = &model.joints[g.joint];
                let continuous = joint.is_continuous();
                let take = g.gain.abs() == 1.0 && !actuated[g.joint];
                let (name, ax, mimic, (lo, hi, v)) = if take {
                    actuated[g.joint] = true;
                    (
                        joint.name.clone(),
                        axis * g.gain,
                        None,
                        (joint.lower, joint.upper, joint.velocity.unwrap_or(0.0)),
                    )
                } else {
                    let (a, b) = (g.gain * joint.lower, g.gain * joint.upper);
                    (
                        base_name.clone(),
                        axis,
                        Some((joint.name.as_str(), g.gain)),
                        (
                            a.min(b),
                            a.max(b),
                            joint.velocity.unwrap_or(0.0) * g.gain.abs(),
                        ),
                    )
                };
                w.joint(UrdfJoint {
                    name,
                    kind: match (revolute, continuous) {
                        (true, true) => "continuous",
                        (true, false) => "revolute",
                        _ => "prismatic",
                    },
                    parent: &prev_name,
                    child: &child,
                    origin,
                    axis: Some(ax),
                    limit: (!continuous).then_some((lo, hi, v)),
                    mimic,
                })?;
                prev_name = child;
                prev_pose = pose;
            }
        }
        if prev_name != f.name {
            w.joint(UrdfJoint {
                name: format!("{}__fixed", f.name),
                kind: "fixed",
                parent: &prev_name,
                child: &f.name,
                origin: se3::inverse(&prev_pose) * f.home,
                axis: None,
                limit: None,
                mimic: None,
            })?;
        }
    }
    // Joints without a ±1 term: a joint of their own that moves nothing.
    let mut inputs = BTreeMap::new();
    for (k, joint) in model.joints.iter().enumerate() {
        if !actuated[k] {
            inputs.insert(k, format!("{}__input", joint.name));
        }
    }
    for (k, link) in &inputs {
        let joint = &model.joints[*k];
        w.link(link)?;
        let continuous = joint.is_continuous();
        w.joint(UrdfJoint {
            name: joint.name.clone(),
            kind: match (joint.kind, continuous) {
                (JointKind::Revolute, true) => "continuous",
                (JointKind::Revolute, false) => "revolute",
                _ => "prismatic",
            },
            parent: "base",
            child: link,
            origin: Matrix4::identity(),
            axis: Some(Vector3::z()),
            limit: (!continuous).then_some((
                joint.lower,
                joint.upper,
                joint.velocity.unwrap_or(0.0),
            )),
            mimic: None,
        })?;
    }
    let _ = writeln!(w.text, "</robot>");
    Ok(w.text)
}
