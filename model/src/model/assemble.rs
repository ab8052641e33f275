//! The whole spec into a `Model`: the format version and counts first, then the items in the
//! order they depend on each other (joints, screws, frames, DH rows), the names that would
//! collide in generated code, the default frame and the dynamics.

use super::builder::{Builder, Res};
use super::{Frame, Joint, Model, Origin, SpecErrorKind};
use crate::spec::{self, RawSpec};
use crate::validate;

impl Builder<'_> {
    pub(super) fn build(&self, raw: RawSpec) -> Res<Model> {
        if *raw.format_version.get_ref() != spec::FORMAT_VERSION {
            return self.err(
                "format_version",
                Some(raw.format_version.span()),
                SpecErrorKind::FormatVersion {
                    found: *raw.format_version.get_ref(),
                    supported: spec::FORMAT_VERSION,
                },
            );
        }
        let robot = self.name("robot", &raw.robot)?;
        if let Some(kind) = validate::robot_name_problem(&robot) {
            return self.err("robot", Some(raw.robot.span()), kind);
        }
        // Counts first: everything after is at worst quadratic in them.
        self.limit(
            "joints",
            "joints",
            raw.joints.len(),
            validate::MAX_JOINTS,
            "MAX_JOINTS",
        )?;
        self.limit(
            "screws",
            "screws",
            raw.screws.len(),
            validate::MAX_SCREWS,
            "MAX_SCREWS",
        )?;
        self.limit(
            "frames",
            "frames",
            raw.frames.len(),
            validate::MAX_FRAMES,
            "MAX_FRAMES",
        )?;
        if let Some(dh) = &raw.dh {
            let n = dh.rows.len();
            self.limit(
                "dh.rows",
                "DH rows",
                n,
                validate::MAX_DH_ROWS,
                "MAX_DH_ROWS",
            )?;
        }
        let joints = self.joints(&raw)?;
        let mut screws = self.screws(&raw, &joints)?;
        let mut frames = self.frames(&raw, &screws)?;
        let dh = match &raw.dh {
            Some(d) => Some(self.dh(d, &joints, &mut screws, &mut frames)?),
            None => None,
        };
        self.limit(
            "frames",
            "frames with those derived from DH rows",
            frames.len(),
            validate::MAX_FRAMES,
            "MAX_FRAMES",
        )?;
        self.limit(
            "screws",
            "screws with those derived from DH rows",
            screws.len(),
            validate::MAX_SCREWS,
            "MAX_SCREWS",
        )?;
        self.generated_names(&raw, &joints, &frames)?;
        if frames.is_empty() {
            return self.err(
                "frames",
                None,
                SpecErrorKind::Invalid(
                    "the spec defines no output frame: give [[frames]] or [dh] rows".into(),
                ),
            );
        }
        let default_frame = match &raw.default_frame {
            Some(n) => match frames.iter().position(|f| &f.name == n.get_ref()) {
                Some(i) => i,
                None => {
                    return self.unknown(
                        "default_frame",
                        n,
                        "frame",
                        frames.iter().map(|f| f.name.as_str()),
                    );
                }
            },
            None if frames.len() == 1 => 0,
            None => {
                return self.err(
                    "default_frame",
                    None,
                    SpecErrorKind::Invalid(format!(
                        "required when the spec has more than one frame ({} frames)",
                        frames.len()
                    )),
                );
            }
        };
        let dynamics = match &raw.dynamics {
            Some(d) => Some(crate::dynamics_spec::build(
                d,
                self.file,
                self.source,
                &joints,
                &screws,
                &frames,
            )?),
            None => None,
        };
        Ok(Model {
            robot,
            description: raw.description,
            file: self.file.to_string(),
            joints,
            screws,
            frames,
            default_frame,
            dh,
            dynamics,
        })
    }

    /// Names that would collide in generated code: joints differing only in case (both
    /// become `q_<name>`), frames whose functions share a name (with each other or with a
    /// dispatcher). Checked here so that `check` refuses what `gen` could not emit.
    fn generated_names(&self, raw: &RawSpec, joints: &[Joint], frames: &[Frame]) -> Res<()> {
        if let Some(c) = validate::case_clash(joints.iter().map(|j| j.name.as_str())) {
            let first = c.first.unwrap_or_default();
            return self.err(
                format!("joints[{}].name", c.second),
                Some(raw.joints[c.second].name.span()),
                SpecErrorKind::Invalid(format!(
                    "joint names {:?} (joints[{first}]) and {:?} differ only in case: both become \
                     the variable `q_{}` in generated code",
                    joints[first].name, joints[c.second].name, c.ident
                )),
            );
        }
        let Some(c) = validate::function_clash(frames.iter().map(|f| f.name.as_str())) else {
            return Ok(());
        };
        // Where a frame is written: its [[frames]] entry, or the DH row it is derived from.
        let place = |k: usize| -> (String, Option<std::ops::Range<usize>>) {
            if let Some(f) = raw
                .frames
                .get(k)
                .filter(|_| frames[k].origin == Origin::Spec)
            {
                return (format!("frames[{k}].name"), Some(f.name.span()));
            }
            let rows = raw.dh.as_ref().map_or(&[][..], |d| &d.rows[..]);
            match rows
                .iter()
                .position(|r| r.name.get_ref() == &frames[k].name)
            {
                Some(i) => (format!("dh.rows[{i}].name"), Some(rows[i].name.span())),
                None => (String::new(), None),
            }
        };
        let (field, span) = place(c.second);
        let b = &frames[c.second].name;
        let message = match c.first {
            Some(first) => format!(
                "frames {:?} ({}) and {b:?} both generate the function `{}`; rename one",
                frames[first].name,
                place(first).0.trim_end_matches(".name"),
                c.ident
            ),
            None => format!(
                "frame {b:?} would generate the function `{}`, the name of the generated \
                 dispatcher over all frames; rename the frame",
                c.ident
            ),
        };
        self.err(field, span, SpecErrorKind::Invalid(message))
    }
}
