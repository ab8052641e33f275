//! `poekin import urdf`: a URDF robot as a poekin spec of URDF-shaped rows.
//!
//! The file is read twice, both times by XML libraries, never by hand: `xml-rs` walks the
//! elements to check them with their line and column (well-formedness, joint types, numeric
//! attributes), then `urdf-rs` reads the values. The spec has one `[[dh.rows]]` entry per link
//! from the base link to the tips (the link's name, its parent joint's `origin`, `axis` and
//! type), one `[[joints]]` entry per actuated joint on the way (limits from `<limit>`), and a
//! `<mimic>` joint is a row driven by its joint with the mimic's multiplier as gain and its
//! offset as `offset`. Every number is written as the shortest decimal that reads back as the
//! same `f64`, so the spec keeps the URDF's numbers as written.

mod locate;
mod mimic;
mod spec;
mod tree;

use std::path::Path;

use super::{ImportError, Location};
use locate::{Located, locate};

/// Which part of the URDF tree to import.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct UrdfOptions {
    /// Base link: its frame becomes the spec's base frame (default: the root link).
    pub base: Option<String>,
    /// Tip links: the links from the base to each become frames (default: every leaf link
    /// below the base).
    pub tips: Vec<String>,
}

/// 1-based line and column (`xml-rs` counts from 0).
type Pos = Option<(u64, u64)>;

fn error(
    file: &str,
    location: Pos,
    element: impl Into<String>,
    message: impl Into<String>,
) -> ImportError {
    let index = |x: u64| usize::try_from(x).unwrap_or(usize::MAX);
    ImportError {
        file: file.to_string(),
        location: location.map(|(line, column)| Location {
            line: index(line),
            column: index(column),
        }),
        element: element.into(),
        message: message.into(),
    }
}

/// Reads a URDF file and returns the spec text; `path` names the file in errors and in the
/// spec's header.
pub fn import_file(path: impl AsRef<Path>, opts: &UrdfOptions) -> Result<String, ImportError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let bytes =
        std::fs::read(path).map_err(|e| error(&file, None, "file", format!("cannot read: {e}")))?;
    let source = String::from_utf8(bytes)
        .map_err(|e| error(&file, None, "file", format!("not UTF-8 text: {e}")))?;
    import_str(&source, &file, opts)
}

/// Converts URDF text to spec text; `file` names it in errors and in the spec's header (with the
/// SHA-256 of `source`).
pub fn import_str(source: &str, file: &str, opts: &UrdfOptions) -> Result<String, ImportError> {
    let located = locate(source, file)?;
    let robot = urdf_rs::read_from_string(source)
        .map_err(|e| error(file, None, "<robot>", format!("URDF: {e}")))?;
    Importer {
        file,
        located: &located,
        robot: &robot,
    }
    .spec(opts, &poekin_model::sha256::hex(source.as_bytes()))
}

struct Importer<'a> {
    file: &'a str,
    located: &'a Located,
    robot: &'a urdf_rs::Robot,
}

impl Importer<'_> {
    fn joint_err(&self, j: &urdf_rs::Joint, what: &str, message: impl Into<String>) -> ImportError {
        let element = if what.is_empty() {
            format!("<joint name=\"{}\">", j.name)
        } else {
            format!("<joint name=\"{}\"> {what}", j.name)
        };
        error(
            self.file,
            self.located.joints.get(&j.name).copied(),
            element,
            message,
        )
    }
}
