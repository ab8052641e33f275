//! `poekin import dvrk`: a spec from the dVRK's own arm and tool configuration files
//! (sawIntuitiveResearchKit `share/kinematic/*.json`, `share/tool/*.json`).
//!
//! Semantics are the dVRK's, i.e. cisst's (cisstRobot robManipulator, robModifiedDH, robDH):
//!
//! * a link's pose is `T_parent · RotX(alpha) TransX(A) RotZ(theta) TransZ(D)` (modified) or
//!   `T_parent · RotZ(theta) TransZ(D) TransX(A) RotX(alpha)` (standard), with `theta + offset
//!   + q` for a revolute link and `D + offset + q` for a prismatic one;
//! * cisst replaces an `alpha` of exactly `±1.5708` by `±pi/2` (`ReadParameters`); every other
//!   number is used as written. [`Options::ideal_angles`] also reads `theta` and `offset` of
//!   exactly `±1.5708` as `±pi/2` (the robot as designed rather than as the dVRK computes it);
//! * a `"mode": "passive"` link is a fixed row: the dVRK gives it `q = 0` (its gravity
//!   compensation fills the physical models' passive joint with 0);
//! * a tool file's links replace the arm's links after the first three, and its
//!   `tooltip_offset` (rotation re-normalised as cisst does) is the fixed frame `tool_tip`
//!   (mtsIntuitiveResearchKitPSM::ConfigureTool); `base-offset` becomes a first fixed row
//!   `base_offset`.
//!
//! Mass data become the spec's `[dynamics]` bodies (inertia about the centre of mass as cisst
//! computes it, gravity -9.81 m/s^2 along the base z axis); jaw limits, coupling matrices and
//! `ftmax` are kept in the spec as comments and joint descriptions (the spec format has no
//! fields for them); [`Import::masses`] has the mass data as read, for programs.

mod cisst;
mod emit;
mod inertia;
mod json;
mod read;

use std::path::Path;

pub use read::LinkMass;

use super::ImportError;

/// One input file: a name for messages and the spec header, and its text.
#[derive(Debug, Clone)]
pub struct Source {
    /// The file's path as given (messages use it; the spec header its file name only).
    pub file: String,
    /// The JSON text.
    pub text: String,
}

impl Source {
    /// Reads a file; an unreadable file is an [`ImportError`] naming it.
    pub fn read(path: impl AsRef<Path>) -> Result<Source, ImportError> {
        let file = path.as_ref().display().to_string();
        std::fs::read_to_string(path.as_ref())
            .map(|text| Source {
                file: file.clone(),
                text,
            })
            .map_err(|e| ImportError {
                file,
                element: "(file)".into(),
                location: None,
                message: format!("cannot read file: {e}"),
            })
    }

    /// The file name without directories.
    pub fn file_name(&self) -> String {
        Path::new(&self.file)
            .file_name()
            .map_or_else(|| self.file.clone(), |n| n.to_string_lossy().into_owned())
    }
}

/// How one DH row is driven by the spec's joints: `theta` (or `D`) moves by
/// `sum gain * q[joint]`.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingRow {
    /// The row, by its dVRK name (`"pitch2"`) or its spec name.
    pub row: String,
    /// `(joint name, gain)` terms.
    pub terms: Vec<(String, f64)>,
}

/// Parses the `--coupling` form: rows separated by `,` or `;`, each `ROW=TERM[+TERM…]` with
/// `TERM = [-][GAIN*]JOINT`, e.g.
/// `yaw=yaw, pitch1=pitch, pitch2=-pitch, pitch3=pitch, insertion1=0.5*insertion`.
pub fn parse_coupling(text: &str) -> Result<Vec<CouplingRow>, ImportError> {
    let bad = |element: &str, message: String| ImportError {
        file: "--coupling".into(),
        element: element.to_string(),
        location: None,
        message,
    };
    let mut rows = Vec::new();
    for item in text
        .split([',', ';'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        let (row, expr) = item.split_once('=').ok_or_else(|| {
            bad(
                item,
                "expected ROW=[GAIN*]JOINT, e.g. pitch2=-pitch or insertion1=0.5*insertion".into(),
            )
        })?;
        let row = row.trim();
        let expr: String = expr.chars().filter(|c| !c.is_whitespace()).collect();
        if row.is_empty() || expr.is_empty() {
            return Err(bad(item, "expected ROW=[GAIN*]JOINT".into()));
        }
        // Split into signed terms: "a-0.5*b+c" → ["a", "-0.5*b", "+c"].
        let mut terms = Vec::new();
        let mut start = 0;
        let bytes = expr.as_bytes();
        for i in 1..=bytes.len() {
            let at_sign = i < bytes.len()
                && (bytes[i] == b'+' || bytes[i] == b'-')
                && !matches!(bytes[i - 1], b'e' | b'E' | b'*');
            if i == bytes.len() || at_sign {
                terms.push(&expr[start..i]);
                start = i;
            }
        }
        let mut parsed = Vec::new();
        for t in terms {
            let (sign, t) = match t.as_bytes()[0] {
                b'-' => (-1.0, &t[1..]),
                b'+' => (1.0, &t[1..]),
                _ => (1.0, t),
            };
            let (gain, joint) = match t.split_once('*') {
                Some((g, j)) => (
                    g.parse::<f64>()
                        .ok()
                        .filter(|g| g.is_finite() && *g != 0.0)
                        .ok_or_else(|| {
                            bad(row, format!("gain {g:?} is not a finite non-zero number"))
                        })?,
                    j,
                ),
                None => (1.0, t),
            };
            if !is_name(joint) {
                return Err(bad(
                    row,
                    format!("joint name {joint:?} must match [A-Za-z_][A-Za-z0-9_]*"),
                ));
            }
            parsed.push((joint.to_string(), sign * gain));
        }
        rows.push(CouplingRow {
            row: row.to_string(),
            terms: parsed,
        });
    }
    if rows.is_empty() {
        return Err(bad("", "no rows given".into()));
    }
    Ok(rows)
}

/// Import options.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Read every `theta` and revolute `offset` of exactly `±1.5708` as `±pi/2` too (cisst
    /// does so for `alpha` only).
    pub ideal_angles: bool,
    /// How the rows are driven; `None`: every active row by a joint of its own name, gain 1.
    /// With it, every active row must be listed.
    pub coupling: Option<Vec<CouplingRow>>,
    /// A dVRK file whose links give joint limits (`qmin`, `qmax`) by joint name, taking
    /// precedence over the imported files' own (the physical models have none).
    pub limits: Option<Source>,
    /// Also write `[[screws]]` and the default frame's `[[frames]]` entry, computed with
    /// cisst's formulas at q = 0 (independently of poekin's DH evaluator, so that
    /// `poekin check` compares two computations).
    pub screws: bool,
    /// Robot name; default: the file names, lower-cased (`psm_large_needle_driver_400006`).
    pub robot: Option<String>,
}

/// The result of an import.
#[derive(Debug, Clone)]
pub struct Import {
    /// The spec, TOML text (format_version 1).
    pub toml: String,
    /// Mass data of the links that have any, by spec row name.
    pub masses: Vec<LinkMass>,
}

/// Imports a dVRK arm file, optionally followed by a tool file.
pub fn import(
    arm: &Source,
    tool: Option<&Source>,
    options: &Options,
) -> Result<Import, ImportError> {
    emit::import(arm, tool, options)
}

pub(crate) fn is_name(s: &str) -> bool {
    let mut c = s.chars();
    c.next()
        .is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
        && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coupling_form() {
        let c = parse_coupling("yaw=yaw; pitch2 = -pitch, insertion1=0.5*insertion, x=a-2*b+c")
            .unwrap();
        assert_eq!(c[0].terms, vec![("yaw".to_string(), 1.0)]);
        assert_eq!(c[1].row, "pitch2");
        assert_eq!(c[1].terms, vec![("pitch".to_string(), -1.0)]);
        assert_eq!(c[2].terms, vec![("insertion".to_string(), 0.5)]);
        assert_eq!(
            c[3].terms,
            vec![
                ("a".to_string(), 1.0),
                ("b".to_string(), -2.0),
                ("c".to_string(), 1.0)
            ]
        );
        assert!(parse_coupling("pitch2").is_err());
        assert!(parse_coupling("a=0*b").is_err());
        assert!(parse_coupling("a=2*").is_err());
        assert!(parse_coupling("a=1b").is_err());
        assert!(parse_coupling("").is_err());
    }
}
