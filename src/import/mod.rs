//! Importers: robot descriptions in other formats turned into a poekin spec (TOML text).
//!
//! Each format is a submodule with an `import_file` / `import_str` pair returning the spec
//! text or an [`ImportError`] that names the file, the element and the problem.

pub mod dvrk;
mod spec_writer;
pub mod urdf;

pub use poekin_model::Location;

/// An import failure: the file (or the command-line option, such as `--tip` or `--coupling`,
/// that the problem is in), where in the file (1-based line and column, when known), the
/// element (e.g. `<joint name="elbow"> <origin rpy>`, `DH.joints[2].alpha`) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{file}{}: {element}: {message}",
    location.map(|l| format!(":{}:{}", l.line, l.column)).unwrap_or_default()
)]
pub struct ImportError {
    /// The file as named by the caller, or the option at fault.
    pub file: String,
    /// 1-based line and column of the element, when known.
    pub location: Option<Location>,
    /// The element or option at fault.
    pub element: String,
    /// The problem.
    pub message: String,
}

/// `name` with every character outside `[A-Za-z0-9_]` replaced by `_` and a `_` before a
/// leading digit (the empty name stays empty; callers name it their own way).
pub(crate) fn identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// A spec name (`[A-Za-z_][A-Za-z0-9_]*`, not `base`) for a name from another format: other
/// characters become `_`, a leading digit gets a `_` prefix, `base` becomes `base_`.
pub(crate) fn spec_name(name: &str) -> String {
    let mut s = identifier(name);
    if s.is_empty() {
        s.push('_');
    }
    if s == "base" {
        s.push('_');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(spec_name("base"), "base_");
        assert_eq!(spec_name("arm/link-1"), "arm_link_1");
        assert_eq!(spec_name("1st"), "_1st");
    }
}
