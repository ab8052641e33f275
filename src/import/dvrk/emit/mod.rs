//! Assembling the chain (arm, tool, coupling, limits) and writing the spec's TOML.

mod chain;
mod joints;
mod rows;
mod write;

use super::json::Doc;
use super::read;
use super::{Import, ImportError, Options, Source};

/// A source as a file being read.
fn doc(s: &Source) -> Doc<'_> {
    Doc {
        file: &s.file,
        text: &s.text,
    }
}

pub(super) fn import(
    arm: &Source,
    tool: Option<&Source>,
    opts: &Options,
) -> Result<Import, ImportError> {
    let arm_doc = doc(arm);
    let arm_file = read::read(&arm_doc)?;
    let tool_doc = tool.map(doc);
    let tool_file = match &tool_doc {
        Some(d) => Some(read::read(d)?),
        None => None,
    };
    let limits_doc = opts.limits.as_ref().map(doc);
    let limits_file = match &limits_doc {
        Some(d) => Some(read::read(d)?),
        None => None,
    };

    let placed = chain::place(arm_doc, &arm_file, tool_doc, tool_file.as_ref())?;
    let drives = joints::drives(&placed, opts)?;
    let joints = joints::joints(&placed, &drives, limits_file.as_ref(), limits_doc)?;
    if joints.is_empty() {
        return Err(arm_doc.err(
            arm_file.links[0].range,
            "DH",
            "no active link: the spec would have no joint",
        ));
    }

    let tooltip = match &tool_file {
        Some(t) => t
            .tooltip
            .map(|m| (m, tool.map(Source::file_name).unwrap_or_default())),
        None => arm_file.tooltip.map(|m| (m, arm.file_name())),
    };
    let (rows, masses) = rows::rows(&placed, drives, opts, arm_file.base_offset, tooltip);
    let mut out = write::spec(
        arm,
        tool,
        opts,
        &arm_file,
        tool_file.as_ref(),
        &joints,
        &rows,
    )?;
    out.push_str(&super::inertia::dynamics_section(&masses));
    Ok(Import { toml: out, masses })
}

impl Doc<'_> {
    fn file_name_only(&self) -> String {
        std::path::Path::new(self.file).file_name().map_or_else(
            || self.file.to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    }
}
