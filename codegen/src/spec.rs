//! The spec file as written (TOML, serde): the first stage, before any validation.
//!
//! Every value that validation may reject is wrapped in [`Spanned`] so that its error can
//! point at the line and column. Unknown keys are rejected (`deny_unknown_fields`).

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

use crate::error::{Location, SpecError, SpecErrorKind};

/// The format version this crate reads.
pub const FORMAT_VERSION: i64 = 1;

/// Joint (and screw) kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Rotation; values in rad.
    Revolute,
    /// Translation; values in m.
    Prismatic,
}

/// DH row kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DhKind {
    /// theta is driven by joints.
    Revolute,
    /// d is driven by joints.
    Prismatic,
    /// No joint: a constant DH row or a constant 4x4 `transform`.
    Fixed,
}

/// DH conventions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DhConvention {
    /// Craig: `T = T_parent RotX(alpha) TransX(a) RotZ(theta) TransZ(d)`.
    Modified,
    /// Classic: `T = T_parent RotZ(theta) TransZ(d) TransX(a) RotX(alpha)`.
    Standard,
}

/// A number of radians or an angle expression such as `"pi/2"`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum RawAngle {
    /// Plain number (rad, or m for a prismatic offset).
    Number(f64),
    /// `k*pi/n` expression.
    Expr(String),
}

/// Joint gains: joint name → gain.
pub type RawDrive = BTreeMap<String, f64>;

/// Top level of a spec file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpec {
    /// Must be [`FORMAT_VERSION`].
    pub format_version: Spanned<i64>,
    /// Robot name; also the name of the generated module.
    pub robot: Spanned<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// Frame used when none is named; required when there is more than one frame.
    #[serde(default)]
    pub default_frame: Option<Spanned<String>>,
    /// Joints, in the order of the joint vector q.
    #[serde(default)]
    pub joints: Vec<RawJoint>,
    /// Space-frame screw axes at q = 0.
    #[serde(default)]
    pub screws: Vec<RawScrew>,
    /// Output frames of the PoE model.
    #[serde(default)]
    pub frames: Vec<RawFrame>,
    /// Denavit–Hartenberg model.
    #[serde(default)]
    pub dh: Option<RawDh>,
}

/// `[[joints]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoint {
    /// Joint name.
    pub name: Spanned<String>,
    /// revolute (rad) or prismatic (m).
    pub kind: Spanned<JointKind>,
    /// Lower limit (rad or m).
    pub lower: Spanned<f64>,
    /// Upper limit (rad or m).
    pub upper: Spanned<f64>,
    /// Velocity limit (rad/s or m/s).
    #[serde(default)]
    pub velocity: Option<Spanned<f64>>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
}

/// `[[screws]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScrew {
    /// Screw name (by convention, the DH row it corresponds to).
    pub name: Spanned<String>,
    /// revolute or prismatic.
    pub kind: Spanned<JointKind>,
    /// Angular part, space frame, at q = 0.
    pub omega: Spanned<[f64; 3]>,
    /// Linear part (m), space frame, at q = 0.
    pub v: Spanned<[f64; 3]>,
    /// `theta = sum gain * q_joint + offset`.
    pub drive: Spanned<RawDrive>,
    /// Constant added to theta (rad or m).
    #[serde(default)]
    pub offset: Option<Spanned<RawAngle>>,
}

/// `[[frames]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFrame {
    /// Frame name.
    pub name: Spanned<String>,
    /// Parent frame; `base` (the default) is the space frame.
    #[serde(default)]
    pub parent: Option<Spanned<String>>,
    /// Screws between the parent and this frame, base side first.
    pub screws: Spanned<Vec<String>>,
    /// Home pose M of this frame in the space frame at q = 0 (4x4, row-major, m).
    pub home: Spanned<[[f64; 4]; 4]>,
}

/// `[dh]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDh {
    /// modified (Craig) or standard.
    pub convention: Spanned<DhConvention>,
    /// Rows, each a frame of the tree.
    pub rows: Vec<RawDhRow>,
}

/// `[[dh.rows]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDhRow {
    /// Frame name of this row.
    pub name: Spanned<String>,
    /// Parent row, or `base`.
    pub parent: Spanned<String>,
    /// revolute, prismatic or fixed.
    pub kind: Spanned<DhKind>,
    /// Link length a (m).
    #[serde(default)]
    pub a: Option<Spanned<f64>>,
    /// Link twist alpha (rad or expression).
    #[serde(default)]
    pub alpha: Option<Spanned<RawAngle>>,
    /// Link offset d (m).
    #[serde(default)]
    pub d: Option<Spanned<f64>>,
    /// Joint angle constant theta (rad or expression).
    #[serde(default)]
    pub theta: Option<Spanned<RawAngle>>,
    /// Joint offset: added to theta (revolute, rad) or to d (prismatic, m).
    #[serde(default)]
    pub offset: Option<Spanned<RawAngle>>,
    /// Joint gains driving theta or d.
    #[serde(default)]
    pub drive: Option<Spanned<RawDrive>>,
    /// Constant 4x4 transform from the parent (fixed rows only, instead of a/alpha/d/theta).
    #[serde(default)]
    pub transform: Option<Spanned<[[f64; 4]; 4]>>,
}

/// Parses TOML text into a [`RawSpec`]; `file` is used in error messages only.
pub fn parse(source: &str, file: &str) -> Result<RawSpec, SpecError> {
    toml::from_str::<RawSpec>(source).map_err(|e| {
        let offset = e.span().map(|s| s.start);
        SpecError {
            file: file.to_string(),
            field: offset.map(|o| field_at(source, o)).unwrap_or_default(),
            location: offset.map(|o| Location::of_offset(source, o)),
            kind: SpecErrorKind::Parse(e.message().trim().to_string()),
        }
    })
}

/// Best-effort field path (`screws[2].omega`) for a byte offset, from the table headers above it.
fn field_at(source: &str, offset: usize) -> String {
    let offset = offset.min(source.len());
    let mut table = String::new();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut line_start = 0;
    let mut key = String::new();
    for line in source.split_inclusive('\n') {
        let end = line_start + line.len();
        let t = line.trim();
        if let Some(h) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let h = h.trim().to_string();
            let n = counts.entry(h.clone()).or_insert(0);
            table = format!("{h}[{n}]");
            *n += 1;
            key.clear();
        } else if let Some(h) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            table = h.trim().to_string();
            key.clear();
        } else if let Some((k, _)) = t.split_once('=') {
            if !t.starts_with('#') {
                key = k.trim().to_string();
            }
        }
        if offset < end {
            break;
        }
        line_start = end;
    }
    match (table.is_empty(), key.is_empty()) {
        (true, _) => key,
        (false, true) => table,
        (false, false) => format!("{table}.{key}"),
    }
}
