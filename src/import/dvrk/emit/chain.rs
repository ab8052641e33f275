//! The chain: the arm's links, or its first three followed by the tool's, with their spec
//! names.

use super::super::json::Doc;
use super::super::read::{DvrkFile, Link};
use super::super::{ImportError, Source};

/// A link of the chain: where it was read and its spec name.
pub(super) struct Placed<'a> {
    pub(super) link: &'a Link,
    pub(super) doc: Doc<'a>,
    pub(super) name: String,
}

pub(super) fn sanitize(raw: &str, index: usize) -> String {
    if raw.is_empty() {
        format!("link_{}", index + 1)
    } else {
        crate::import::identifier(raw)
    }
}

pub(super) fn stem(src: &Source) -> String {
    let name = src.file_name();
    let stem = name.strip_suffix(".json").unwrap_or(&name);
    sanitize(&stem.to_ascii_lowercase(), 0)
}

/// The links of the chain (the arm's, or its first three and the tool's), named for the spec.
pub(super) fn place<'a>(
    arm_doc: Doc<'a>,
    arm_file: &'a DvrkFile,
    tool_doc: Option<Doc<'a>>,
    tool_file: Option<&'a DvrkFile>,
) -> Result<Vec<Placed<'a>>, ImportError> {
    // The chain: the arm's links, or its first three followed by the tool's.
    let mut placed: Vec<Placed<'_>> = Vec::new();
    let arm_links: &[Link] = match &tool_file {
        Some(_) if arm_file.links.len() < 3 => {
            return Err(arm_doc.err(
                arm_file.links[0].range,
                "DH",
                format!(
                    "a tool attaches after the arm's first three links, but the arm has {}",
                    arm_file.links.len()
                ),
            ));
        }
        Some(_) => &arm_file.links[..3],
        None => &arm_file.links,
    };
    for l in arm_links {
        placed.push(Placed {
            link: l,
            doc: arm_doc,
            name: String::new(),
        });
    }
    if let (Some(t), Some(d)) = (tool_file, tool_doc) {
        if t.convention != arm_file.convention {
            return Err(d.err(
                t.links[0].range,
                "DH.convention",
                format!(
                    "tool convention {:?} differs from the arm's {:?}; a spec has one DH convention",
                    t.convention.as_str(),
                    arm_file.convention.as_str()
                ),
            ));
        }
        for l in &t.links {
            placed.push(Placed {
                link: l,
                doc: d,
                name: String::new(),
            });
        }
    }
    for i in 0..placed.len() {
        let name = sanitize(&placed[i].link.raw_name, i);
        let p = &placed[i];
        if name == "base" || name == "base_offset" || name == "tool_tip" {
            return Err(p.doc.err(
                p.link.range,
                &format!("{}.name", p.link.element),
                format!("link name {name:?} is reserved in the imported spec"),
            ));
        }
        if let Some(first) = placed[..i].iter().find(|q| q.name == name) {
            return Err(p.doc.err(
                p.link.range,
                &format!("{}.name", p.link.element),
                format!(
                    "link name {:?} (spec name {name}) is already used by {} of {}",
                    p.link.raw_name, first.link.element, first.doc.file
                ),
            ));
        }
        placed[i].name = name;
    }
    Ok(placed)
}
