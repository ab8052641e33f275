//! Errors of the spec stage: what is wrong, in which file, at which field, at which line:column.

use std::fmt;

/// A 1-based line and column in the spec's TOML text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
}

impl Location {
    /// Location of byte `offset` in `source` (clamped to the text, and moved back to the start
    /// of the character it falls in).
    pub fn of_offset(source: &str, offset: usize) -> Location {
        let mut offset = offset.min(source.len());
        while !source.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &source[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = source[line_start..offset].chars().count() + 1;
        Location { line, column }
    }
}

/// The problem a spec has, without its place (see [`SpecError`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpecErrorKind {
    /// The file could not be read.
    #[error("cannot read file: {0}")]
    Io(String),
    /// The text is not valid TOML, as reported by the TOML parser.
    #[error("TOML syntax error: {0}")]
    Syntax(String),
    /// Valid TOML that does not fit the spec format: wrong type, unknown key, missing key.
    #[error("{0}")]
    Parse(String),
    /// `format_version` is not one this version of poekin reads.
    #[error("unsupported format_version {found}; this poekin reads format_version = {supported}")]
    FormatVersion {
        /// Version in the file.
        found: i64,
        /// Version supported.
        supported: i64,
    },
    /// A name is not usable (empty, or not an identifier the code generator can emit).
    #[error("invalid name {0:?}: names must match [A-Za-z_][A-Za-z0-9_]*")]
    InvalidName(String),
    /// Two items of one kind share a name.
    #[error("duplicate {what} name {name:?} (first defined at {first})")]
    Duplicate {
        /// What kind of item (joint, screw, frame, DH row).
        what: &'static str,
        /// The name.
        name: String,
        /// Field path of the first definition.
        first: String,
    },
    /// A reference to a joint, screw, frame or DH row that does not exist.
    #[error("unknown {what} {name:?}; known: {known}")]
    Unknown {
        /// What kind of item was looked up.
        what: &'static str,
        /// The name that was not found.
        name: String,
        /// The names that exist.
        known: String,
    },
    /// A number is NaN or infinite.
    #[error("value must be finite, found {0}")]
    NotFinite(f64),
    /// Joint limits are not ordered.
    #[error("lower limit {lower} must be less than upper limit {upper}")]
    LimitOrder {
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A screw axis is not a valid revolute or prismatic screw.
    #[error("{0}")]
    BadScrew(String),
    /// A pose is not in SE(3).
    #[error("not a rigid transform (SE(3)): {0}")]
    NotSe3(String),
    /// A parent chain loops back on itself.
    #[error("parent cycle: {0}")]
    Cycle(String),
    /// The spec is beyond one of the documented limits (`codegen/src/validate.rs`: size,
    /// counts, name length, magnitude of numbers).
    #[error("{0}")]
    Limit(String),
    /// Any other inconsistency, stated in full.
    #[error("{0}")]
    Invalid(String),
}

/// A spec error with its place: file, field path (e.g. `screws[2].omega`) and, where the
/// TOML parser knows it, line and column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct SpecError {
    /// The spec file as given by the caller (or `<string>`).
    pub file: String,
    /// Field path inside the spec, e.g. `frames[0].home`.
    pub field: String,
    /// Line and column of the offending value.
    pub location: Option<Location>,
    /// What is wrong.
    pub kind: SpecErrorKind,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.location {
            write!(f, ":{}:{}", l.line, l.column)?;
        }
        if self.field.is_empty() {
            write!(f, ": {}", self.kind)
        } else {
            write!(f, ": {}: {}", self.field, self.kind)
        }
    }
}
