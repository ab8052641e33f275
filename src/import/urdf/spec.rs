//! The spec text: rows, joints and the header.

use std::collections::BTreeMap;

use urdf_rs::JointType;

use super::tree::Tree;
use super::{Importer, UrdfOptions, error};
use crate::import::spec_writer::{SpecWriter, Value};
use crate::import::{ImportError, spec_name};

impl Importer<'_> {
    pub(super) fn spec(&self, opts: &UrdfOptions, sha256: &str) -> Result<String, ImportError> {
        let Tree {
            link_index,
            joint_index,
            parent_joint,
            base,
            tips,
            rows,
        } = self.tree(opts)?;
        let r = self.robot;
        let file = self.file;

        // Spec names, checked to stay distinct.
        let mut renamed = Vec::new();
        let link_name = self.names(
            r.links.iter().map(|l| l.name.as_str()),
            "link",
            &mut renamed,
        )?;
        let joint_name = self.names(
            r.joints.iter().map(|j| j.name.as_str()),
            "joint",
            &mut renamed,
        )?;

        // Rows (one per used link below the base) and the joints that drive them.
        let mut actuated: Vec<usize> = Vec::new();
        let mut row_text = SpecWriter::new();
        row_text
            .blank()
            .comment(&format!(
                "The base link {:?}: the identity.",
                r.links[base].name
            ))
            .array_table("dh.rows")
            .key("name", &link_name[base])
            .key("parent", "base")
            .key("kind", "fixed")
            .key("origin", Value::Inline(Vec::new()));
        for &l in &rows {
            let k = parent_joint[l].expect("below the base");
            let j = &r.joints[k];
            let kind = match j.joint_type {
                JointType::Revolute | JointType::Continuous => "revolute",
                JointType::Prismatic => "prismatic",
                JointType::Fixed => "fixed",
                ref t => {
                    let (name, why) = match t {
                        JointType::Floating => ("floating", "6 degrees of freedom"),
                        JointType::Planar => ("planar", "3 degrees of freedom"),
                        _ => ("spherical", "3 degrees of freedom"),
                    };
                    return Err(self.joint_err(
                        j,
                        "",
                        format!("{name} joints ({why}) are not supported: poekin joints are revolute, continuous, prismatic or fixed"),
                    ));
                }
            };
            let parent = &link_name[link_index[j.parent.link.as_str()]];
            let type_name = format!("{:?}", j.joint_type).to_lowercase();
            row_text
                .blank()
                .comment(&format!("<joint name={:?} type={type_name:?}>", j.name))
                .array_table("dh.rows")
                .key("name", &link_name[l])
                .key("parent", parent)
                .key("kind", kind)
                .key(
                    "origin",
                    Value::inline([("xyz", &j.origin.xyz.0), ("rpy", &j.origin.rpy.0)]),
                );
            if kind == "fixed" {
                if j.mimic.is_some() {
                    return Err(self.joint_err(
                        j,
                        "<mimic>",
                        "a fixed joint cannot mimic another joint",
                    ));
                }
                continue;
            }
            let a = j.axis.xyz.0;
            let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            // Within the spec's AXIS_TOL the axis is kept as written; otherwise normalised, as
            // URDF readers do.
            let axis = if (n - 1.0).abs() <= poekin_model::model::AXIS_TOL {
                a
            } else {
                [a[0] / n, a[1] / n, a[2] / n]
            };
            row_text.key("axis", &axis);
            let (driver, gain, offset) = self.driver(k, &joint_index)?;
            if !actuated.contains(&driver) {
                actuated.push(driver);
            }
            row_text.key("drive", Value::inline([(&joint_name[driver], gain)]));
            if offset != 0.0 {
                row_text.key("offset", offset);
            }
        }

        let mut joints_text = SpecWriter::new();
        for &k in &actuated {
            let j = &r.joints[k];
            let lim = &j.limit;
            let bounded = lim.lower.is_finite() && lim.upper.is_finite();
            let kind = match j.joint_type {
                JointType::Continuous => "continuous",
                // URDF 1.2: a revolute joint without lower and upper has no limits.
                JointType::Revolute
                    if lim.lower == f64::NEG_INFINITY && lim.upper == f64::INFINITY =>
                {
                    "continuous"
                }
                JointType::Revolute => "revolute",
                _ => "prismatic",
            };
            joints_text
                .blank()
                .array_table("joints")
                .key("name", &joint_name[k])
                .key("kind", kind);
            if kind != "continuous" {
                if !(bounded && lim.lower < lim.upper) {
                    return Err(self.joint_err(
                        j,
                        "<limit>",
                        format!(
                            "a {kind} joint needs finite limits with lower < upper, found lower = {}, upper = {}",
                            lim.lower, lim.upper
                        ),
                    ));
                }
                joints_text.key("lower", lim.lower).key("upper", lim.upper);
            }
            if lim.velocity.is_finite() && lim.velocity > 0.0 {
                joints_text.key("velocity", lim.velocity);
            }
        }
        if actuated.is_empty() {
            return Err(error(
                file,
                None,
                "<robot>",
                "no revolute, continuous or prismatic joint between the base and the tips: a spec needs at least one joint",
            ));
        }

        let tip_names: Vec<&str> = tips.iter().map(|&t| r.links[t].name.as_str()).collect();
        let mut out = SpecWriter::new();
        out.comment(&format!("Imported by `poekin import urdf` from {file}"))
            .comment(&format!("sha256 of the source: {sha256}"))
            .comment(&format!(
                "base link: {}; tips: {}",
                r.links[base].name,
                tip_names.join(", ")
            ));
        for (what, from, to) in &renamed {
            out.comment(&format!("{what} {from:?} is named {to} here"));
        }
        let default = tips.first().copied().unwrap_or(base);
        out.key("format_version", Value::Int(1))
            .key("robot", spec_name(&r.name))
            .key("description", format!("URDF robot {:?}", r.name))
            .key("default_frame", &link_name[default])
            .append(joints_text)
            .blank()
            .comment("URDF-shaped rows: one per link, named after it; no DH convention needed.")
            .table("dh")
            .append(row_text);
        Ok(out.finish())
    }

    /// Spec names for URDF names, each distinct; renamings are recorded for the header.
    fn names<'n>(
        &self,
        names: impl Iterator<Item = &'n str>,
        what: &'static str,
        renamed: &mut Vec<(&'static str, String, String)>,
    ) -> Result<Vec<String>, ImportError> {
        let mut seen: BTreeMap<String, String> = BTreeMap::new();
        let mut out = Vec::new();
        for n in names {
            let s = spec_name(n);
            if let Some(first) = seen.get(&s) {
                let pos = if what == "link" {
                    &self.located.links
                } else {
                    &self.located.joints
                };
                return Err(error(
                    self.file,
                    pos.get(n).copied(),
                    format!("<{what} name=\"{n}\">"),
                    format!(
                        "becomes the spec name {s:?}, as {what} {first:?} does: rename one of them"
                    ),
                ));
            }
            if s != n {
                renamed.push((what, n.to_string(), s.clone()));
            }
            seen.insert(s.clone(), n.to_string());
            out.push(s);
        }
        Ok(out)
    }
}
