//! `<mimic>`: the actuated joint behind a chain of mimic joints.

use std::collections::HashMap;

use urdf_rs::JointType;

use super::Importer;
use crate::import::ImportError;

/// Deepest mimic chain followed (a mimic of a mimic …) before it is called a cycle.
const MAX_MIMIC_CHAIN: usize = 64;

/// The spec kind of a one-degree-of-freedom URDF joint.
fn is_rotary(t: &JointType) -> bool {
    matches!(t, JointType::Revolute | JointType::Continuous)
}

impl Importer<'_> {
    /// The actuated joint driving joint `k`, with the gain and offset of `k`'s value in terms of
    /// it (a mimic of a mimic composes: `q_k = m1 (m2 q + o2) + o1`).
    pub(super) fn driver(
        &self,
        k: usize,
        index: &HashMap<&str, usize>,
    ) -> Result<(usize, f64, f64), ImportError> {
        let r = self.robot;
        let (mut cur, mut gain, mut offset) = (k, 1.0, 0.0);
        for _ in 0..MAX_MIMIC_CHAIN {
            let j = &r.joints[cur];
            let Some(m) = &j.mimic else {
                return Ok((cur, gain, offset));
            };
            let what = format!("<mimic joint=\"{}\">", m.joint);
            let Some(&d) = index.get(m.joint.as_str()) else {
                return Err(self.joint_err(
                    j,
                    &what,
                    format!("mimics unknown joint {:?}", m.joint),
                ));
            };
            let dj = &r.joints[d];
            let same = (is_rotary(&j.joint_type) && is_rotary(&dj.joint_type))
                || (j.joint_type == JointType::Prismatic && dj.joint_type == JointType::Prismatic);
            if !same {
                return Err(self.joint_err(
                    j,
                    &what,
                    format!(
                        "a {:?} joint cannot mimic joint {:?} of type {:?}",
                        j.joint_type, dj.name, dj.joint_type
                    )
                    .to_lowercase(),
                ));
            }
            let mul = m.multiplier.unwrap_or(1.0);
            if mul == 0.0 {
                return Err(self.joint_err(
                    j,
                    &what,
                    "mimic multiplier 0: the joint would not move",
                ));
            }
            // value(cur) = mul * value(d) + off, and value(k) = gain * value(cur) + offset.
            offset += gain * m.offset.unwrap_or(0.0);
            gain *= mul;
            cur = d;
        }
        Err(self.joint_err(
            &r.joints[k],
            "<mimic>",
            format!("mimic chain longer than {MAX_MIMIC_CHAIN} joints (a mimic cycle?)"),
        ))
    }
}
