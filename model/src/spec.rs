//! The spec file as written (TOML, serde): the first stage, before any validation.
//!
//! Every value that validation may reject is wrapped in [`Spanned`] so that its error can
//! point at the line and column. Unknown keys are rejected (`deny_unknown_fields`).

use std::collections::BTreeMap;

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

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

impl JointKind {
    /// `"revolute"` or `"prismatic"`, as written in a spec.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        }
    }
}

/// Joint kinds as written in `[[joints]]`: a continuous joint is a revolute joint without
/// limits (stored as [`JointKind::Revolute`] with infinite limits).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RawJointKind {
    /// Rotation with limits; values in rad.
    Revolute,
    /// Rotation without limits; values in rad.
    Continuous,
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
#[derive(Debug, Clone, PartialEq)]
pub enum RawAngle {
    /// Plain number (rad, or m for a prismatic offset).
    Number(f64),
    /// `k*pi/n` expression.
    Expr(String),
}

impl<'de> Deserialize<'de> for RawAngle {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = RawAngle;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number (rad) or an angle expression such as \"pi/2\"")
            }
            fn visit_f64<E>(self, x: f64) -> Result<RawAngle, E> {
                Ok(RawAngle::Number(x))
            }
            fn visit_i64<E>(self, x: i64) -> Result<RawAngle, E> {
                Ok(RawAngle::Number(x as f64))
            }
            fn visit_u64<E>(self, x: u64) -> Result<RawAngle, E> {
                Ok(RawAngle::Number(x as f64))
            }
            fn visit_str<E>(self, s: &str) -> Result<RawAngle, E> {
                Ok(RawAngle::Expr(s.to_string()))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// Joint gains: joint name → gain, both with their place in the file (iterate in file order
/// with [`drive_entries`]).
pub type RawDrive = BTreeMap<Spanned<String>, Spanned<f64>>;

/// The entries of a drive in the order they are written.
pub fn drive_entries(d: &RawDrive) -> Vec<(&Spanned<String>, &Spanned<f64>)> {
    let mut v: Vec<_> = d.iter().collect();
    v.sort_by_key(|(k, _)| k.span().start);
    v
}

/// A 3-vector whose entries keep their place in the file.
pub type RawVec3 = [Spanned<f64>; 3];

/// An array of exactly `N` entries. serde's `[T; N]` reads the first `N` entries of a longer
/// TOML array and silently ignores the rest; this refuses both lengths that are wrong.
struct Exact<T, const N: usize>([T; N]);

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Exact<T, N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor<T, const N: usize>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>, const N: usize> serde::de::Visitor<'de> for Visitor<T, N> {
            type Value = Exact<T, N>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "an array of length {N}")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Self::Value, A::Error> {
                let mut items = Vec::with_capacity(N);
                while items.len() < N {
                    match seq.next_element()? {
                        Some(x) => items.push(x),
                        None => return Err(serde::de::Error::invalid_length(items.len(), &self)),
                    }
                }
                let mut extra = 0;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra > 0 {
                    return Err(serde::de::Error::invalid_length(N + extra, &self));
                }
                items
                    .try_into()
                    .map(Exact)
                    .map_err(|_| serde::de::Error::invalid_length(N, &self))
            }
        }
        d.deserialize_seq(Visitor(std::marker::PhantomData))
    }
}

/// `omega`, `v`: exactly 3 numbers.
fn vec3<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Spanned<RawVec3>, D::Error> {
    let s = Spanned::<Exact<Spanned<f64>, 3>>::deserialize(d)?;
    let span = s.span();
    Ok(Spanned::new(span, s.into_inner().0))
}

/// A 4x4 matrix as written, row-major, with its place in the file.
type RawMat4 = Spanned<[[f64; 4]; 4]>;

/// `home`, `transform`: exactly 4 rows of exactly 4 numbers.
fn mat4<'de, D: serde::Deserializer<'de>>(d: D) -> Result<RawMat4, D::Error> {
    let s = Spanned::<Exact<Exact<f64, 4>, 4>>::deserialize(d)?;
    let span = s.span();
    Ok(Spanned::new(span, s.into_inner().0.map(|row| row.0)))
}

fn opt_mat4<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<RawMat4>, D::Error> {
    mat4(d).map(Some)
}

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
    /// Space-frame screw axes in the home configuration (every theta = 0).
    #[serde(default)]
    pub screws: Vec<RawScrew>,
    /// Output frames of the PoE model.
    #[serde(default)]
    pub frames: Vec<RawFrame>,
    /// Denavit–Hartenberg model.
    #[serde(default)]
    pub dh: Option<RawDh>,
    /// Inertial and actuator data (see [`crate::dynamics_spec`]).
    #[serde(default)]
    pub dynamics: Option<crate::dynamics_spec::RawDynamics>,
}

/// `[[joints]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoint {
    /// Joint name.
    pub name: Spanned<String>,
    /// revolute (rad), continuous (rad, no limits) or prismatic (m).
    pub kind: Spanned<RawJointKind>,
    /// Lower limit (rad, number or angle expression, or m); none for continuous joints.
    #[serde(default)]
    pub lower: Option<Spanned<RawAngle>>,
    /// Upper limit (rad, number or angle expression, or m); none for continuous joints.
    #[serde(default)]
    pub upper: Option<Spanned<RawAngle>>,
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
    /// Angular part, space frame, home configuration (every theta = 0).
    #[serde(deserialize_with = "vec3")]
    pub omega: Spanned<RawVec3>,
    /// Linear part (m), space frame, home configuration.
    #[serde(deserialize_with = "vec3")]
    pub v: Spanned<RawVec3>,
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
    pub screws: Spanned<Vec<Spanned<String>>>,
    /// Home pose M of this frame in the space frame when every theta on its path is 0, which is
    /// q = 0 unless a screw on the path has an offset (4x4, row-major, m).
    #[serde(deserialize_with = "mat4")]
    pub home: Spanned<[[f64; 4]; 4]>,
}

/// `[dh]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDh {
    /// modified (Craig) or standard; required when a row gives DH parameters.
    #[serde(default)]
    pub convention: Option<Spanned<DhConvention>>,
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
    #[serde(default, deserialize_with = "opt_mat4")]
    pub transform: Option<Spanned<[[f64; 4]; 4]>>,
    /// URDF-shaped row: the joint frame in the parent's frame (see [`crate::origin`]).
    #[serde(default)]
    pub origin: Option<Spanned<crate::origin::RawOrigin>>,
    /// URDF-shaped jointed row: the unit joint axis in the row's own frame.
    #[serde(default)]
    pub axis: Option<Spanned<RawVec3>>,
}

/// Parses TOML text into a [`RawSpec`]; `file` is used in error messages only.
///
/// TOML syntax errors become [`SpecErrorKind::Syntax`]; wrong types, unknown keys and missing
/// keys (reported by serde) become [`SpecErrorKind::Parse`]. Either way the error carries the
/// field path at the parser's position, e.g. `screws[1].omgea` or `frames[0].home[2][1]`
/// (see `field_at`).
pub fn parse(source: &str, file: &str) -> Result<RawSpec, SpecError> {
    let (doc, syntax_errors) = DeTable::parse_recoverable(source);
    let (e, syntax) = match syntax_errors.into_iter().next() {
        Some(e) => (e, true),
        None => match toml::from_str::<RawSpec>(source) {
            Ok(raw) => return Ok(raw),
            Err(e) => (e, false),
        },
    };
    let offset = e.span().map(|s| {
        let mut o = s.start.min(source.len());
        while !source.is_char_boundary(o) {
            o -= 1;
        }
        o
    });
    let message = e.message().trim().to_string();
    let missing = message
        .strip_prefix("missing field `")
        .and_then(|r| r.strip_suffix('`'));
    let field = match (offset, missing) {
        // serde reports a missing key with the span of its table (the whole document for a
        // top-level key): name the table and the key.
        (_, Some(key)) => {
            let table = e
                .span()
                .and_then(|span| table_with_span(doc.get_ref(), &span))
                .unwrap_or_default();
            join(&table, &key_segment(key))
        }
        (Some(o), None) if syntax => syntax_field_at(source, doc.get_ref(), o).unwrap_or_default(),
        (Some(o), None) => field_at(source, doc.get_ref(), o).unwrap_or_default(),
        (None, None) => String::new(),
    };
    Err(SpecError {
        file: file.to_string(),
        field,
        location: offset.map(|o| Location::of_offset(source, o)),
        kind: if syntax {
            SpecErrorKind::Syntax(message)
        } else {
            SpecErrorKind::Parse(message)
        },
    })
}

fn join(table: &str, key: &str) -> String {
    if table.is_empty() {
        key.to_string()
    } else {
        format!("{table}.{key}")
    }
}

fn contains(span: &Range<usize>, offset: usize) -> bool {
    span.start <= offset && offset < span.end.max(span.start + 1)
}

fn is_bare_key(key: &str) -> bool {
    !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// A key as a path segment: bare keys as written, others quoted.
pub(crate) fn key_segment(key: &str) -> String {
    if is_bare_key(key) {
        key.to_string()
    } else {
        format!("{key:?}")
    }
}

/// Whether a table value has a `[header]` of its own: such tables span their header, inline
/// tables (`{ … }`) their braces, implicit ones nothing.
fn is_header_table(source: &str, v: &Spanned<DeValue>) -> bool {
    let span = v.span();
    matches!(v.get_ref(), DeValue::Table(_))
        && span.end > span.start
        && source.as_bytes().get(span.start) == Some(&b'[')
}

/// Field path of a data error (the document is valid TOML): the innermost key or value at byte
/// `offset` (`screws[1].omgea`, `frames[0].home[2][1]`, or `screws[1]` for the header of a
/// table that misses a key), else the header table last before `offset`.
fn field_at(source: &str, doc: &DeTable, offset: usize) -> Option<String> {
    inner_in_table(source, doc, offset, true).or_else(|| header_before(source, doc, offset))
}

/// Field path of a syntax error. The parser's recovered tree is only trusted for keys and
/// values that contain `offset` (text before the first error); otherwise the path is the header
/// table last before the error line (from the text before that line) plus the key written on
/// the error line, if any. A broken header names itself.
fn syntax_field_at(source: &str, doc: &DeTable, offset: usize) -> Option<String> {
    let line_start = source[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = source[line_start..].lines().next().unwrap_or("");
    let t = line.trim_start();
    let header = t.trim_start_matches('[');
    if t.starts_with('[')
        && header
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_' || c == '"')
    {
        let name = header.split(']').next().unwrap_or(header).trim();
        return Some(name.to_string());
    }
    if let Some(found) = inner_in_table(source, doc, offset, false) {
        return Some(found);
    }
    let (prefix, _) = DeTable::parse_recoverable(&source[..line_start]);
    let table = header_before(source, prefix.get_ref(), offset);
    let key = line
        .split_once('=')
        .map(|(k, _)| k.trim())
        .filter(|k| is_bare_key(k))
        .map(str::to_string);
    match (table, key) {
        (Some(t), Some(k)) => Some(join(&t, &k)),
        (t, k) => t.or(k),
    }
}

/// The innermost key or value of `t` at `offset`; header tables count only when `headers`.
fn inner_in_table(source: &str, t: &DeTable, offset: usize, headers: bool) -> Option<String> {
    for (k, v) in t.iter() {
        let key = key_segment(k.get_ref());
        if contains(&k.span(), offset) {
            return Some(key);
        }
        if let Some(sub) = inner_in_value(source, v, offset, headers) {
            return Some(format!("{key}{sub}"));
        }
    }
    None
}

/// The path from `v` (`""`, `.key`, `[i]`…) to the innermost item at `offset`.
fn inner_in_value(
    source: &str,
    v: &Spanned<DeValue>,
    offset: usize,
    headers: bool,
) -> Option<String> {
    let below = match v.get_ref() {
        DeValue::Table(t) => inner_in_table(source, t, offset, headers).map(|s| format!(".{s}")),
        DeValue::Array(a) => a.iter().enumerate().find_map(|(i, e)| {
            inner_in_value(source, e, offset, headers).map(|sub| format!("[{i}]{sub}"))
        }),
        _ => None,
    };
    below.or_else(|| {
        (contains(&v.span(), offset) && (headers || !is_header_table(source, v))).then(String::new)
    })
}

/// Path of the table (header or inline) spanning exactly `span`; `None` for the document.
fn table_with_span(t: &DeTable, span: &Range<usize>) -> Option<String> {
    fn in_value(v: &Spanned<DeValue>, span: &Range<usize>) -> Option<String> {
        match v.get_ref() {
            DeValue::Table(_) if v.span() == *span => Some(String::new()),
            DeValue::Table(t) => table_with_span(t, span).map(|s| format!(".{s}")),
            DeValue::Array(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, e)| in_value(e, span).map(|s| format!("[{i}]{s}"))),
            _ => None,
        }
    }
    t.iter()
        .find_map(|(k, v)| in_value(v, span).map(|s| format!("{}{s}", key_segment(k.get_ref()))))
}

/// The header table (`dh`, `screws[1]`) whose header starts last at or before `offset`.
fn header_before(source: &str, doc: &DeTable, offset: usize) -> Option<String> {
    fn walk(
        source: &str,
        t: &DeTable,
        offset: usize,
        prefix: &str,
        best: &mut Option<(usize, String)>,
    ) {
        for (k, v) in t.iter() {
            let path = join(prefix, &key_segment(k.get_ref()));
            let tables: Vec<(String, &Spanned<DeValue>)> = match v.get_ref() {
                DeValue::Table(_) => vec![(path, v)],
                DeValue::Array(a) => a
                    .iter()
                    .enumerate()
                    .map(|(i, e)| (format!("{path}[{i}]"), e))
                    .collect(),
                _ => Vec::new(),
            };
            for (path, v) in tables {
                let DeValue::Table(sub) = v.get_ref() else {
                    continue;
                };
                let start = v.span().start;
                if is_header_table(source, v)
                    && start <= offset
                    && best.as_ref().is_none_or(|(s, _)| start > *s)
                {
                    *best = Some((start, path.clone()));
                }
                walk(source, sub, offset, &path, best);
            }
        }
    }
    let mut best = None;
    walk(source, doc, offset, "", &mut best);
    best.map(|(_, path)| path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(source: &str) -> SpecError {
        parse(source, "t.toml").expect_err("must be rejected")
    }

    #[test]
    fn field_paths_of_syntax_errors() {
        let e = err("format_version = 1\n[[joints]]\nname = \"a\"\nlower = 0\nlower = 1\n");
        assert_eq!(
            (e.field.as_str(), e.location.map(|l| l.line)),
            ("joints[0].lower", Some(5))
        );
        assert!(matches!(e.kind, SpecErrorKind::Syntax(_)));
        let e = err("[[joints]]\nname = \"a\"\n[[joints]\nname = \"b\"\n");
        assert_eq!(e.field, "joints");
        let e = err("[[joints]]\nname = \"a\n");
        assert_eq!(e.field, "joints[0].name");
        let e = err("a = [\n  [1, 2],\n  [3 4],\n]\n");
        assert_eq!(e.field, "a[1][0]");
    }

    #[test]
    fn field_paths_of_data_errors() {
        let e = err(
            "format_version = 1\nrobot = \"r\"\n[[joints]]\nname = \"a\"\nkind = \"revolute\"\nlower = 0\nupper = true\n",
        );
        assert_eq!(e.field, "joints[0].upper");
        assert!(matches!(e.kind, SpecErrorKind::Parse(_)));
        let e = err("format_version = 1\nrobot = \"r\"\n[[joints]]\nname = \"a\"\nlower = 0\n");
        assert_eq!(e.field, "joints[0].kind");
        assert_eq!(e.location.map(|l| (l.line, l.column)), Some((3, 1)));
        let e = err("robot = \"r\"\n");
        assert_eq!(e.field, "format_version");
    }

    #[test]
    fn locations_are_character_columns() {
        let e = err("robot = \"é\"\nformat_version = 1\nwhat = 1\n");
        assert_eq!(e.field, "what");
        let l = Location::of_offset("é = 1", 1);
        assert_eq!((l.line, l.column), (1, 1));
        let l = Location::of_offset("ab\ncd", 99);
        assert_eq!((l.line, l.column), (2, 3));
    }
}
