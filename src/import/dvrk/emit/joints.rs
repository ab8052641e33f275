//! The spec's joints: how each row is driven (one joint per active row, or `--coupling`) and
//! each joint's kind and limits.

use std::fmt::Write as _;

use super::super::json::Doc;
use super::super::read::DvrkFile;
use super::super::{ImportError, Options};
use super::chain::{Placed, sanitize};

/// A `[[joints]]` entry of the spec.
pub(super) struct JointOut {
    pub(super) name: String,
    pub(super) prismatic: bool,
    pub(super) lower: f64,
    pub(super) upper: f64,
    pub(super) description: String,
}

/// An error in the `--coupling` option.
fn coupling_err(element: &str, message: String) -> ImportError {
    ImportError {
        file: "--coupling".into(),
        element: element.to_string(),
        location: None,
        message,
    }
}

/// The drive of each placed row: `(joint, gain)` terms, none for a passive row.
pub(super) fn drives(
    placed: &[Placed<'_>],
    opts: &Options,
) -> Result<Vec<Vec<(String, f64)>>, ImportError> {
    let mut drives: Vec<Vec<(String, f64)>> = Vec::new();
    for p in placed {
        let drive = match &opts.coupling {
            None if p.link.active => vec![(p.name.clone(), 1.0)],
            None => Vec::new(),
            Some(c) => {
                let entry = c
                    .iter()
                    .find(|r| r.row == p.link.raw_name || r.row == p.name);
                match (entry, p.link.active) {
                    (Some(e), true) => e.terms.clone(),
                    (None, false) => Vec::new(),
                    (Some(e), false) => {
                        return Err(coupling_err(
                            &e.row,
                            format!(
                                "row {} is passive (fixed, q = 0) and cannot be driven",
                                p.name
                            ),
                        ));
                    }
                    (None, true) => {
                        return Err(coupling_err(
                            "",
                            format!(
                                "active row {} ({} of {}) is not listed; every active row needs ROW=[GAIN*]JOINT",
                                p.name, p.link.element, p.doc.file
                            ),
                        ));
                    }
                }
            }
        };
        drives.push(drive);
    }
    if let Some(c) = &opts.coupling {
        for r in c {
            if !placed
                .iter()
                .any(|p| r.row == p.link.raw_name || r.row == p.name)
            {
                return Err(coupling_err(
                    &r.row,
                    format!(
                        "no row of that name; rows: {}",
                        placed
                            .iter()
                            .map(|p| p.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
    }
    Ok(drives)
}

/// The joints, in order of first appearance in `drives`, with their kinds and limits.
pub(super) fn joints(
    placed: &[Placed<'_>],
    drives: &[Vec<(String, f64)>],
    limits_file: Option<&DvrkFile>,
    limits_doc: Option<Doc<'_>>,
) -> Result<Vec<JointOut>, ImportError> {
    let mut joints: Vec<JointOut> = Vec::new();
    for (p, drive) in placed.iter().zip(drives) {
        for (j, _) in drive {
            match joints.iter().find(|x| &x.name == j) {
                Some(x) if x.prismatic != p.link.prismatic => {
                    return Err(coupling_err(
                        j,
                        format!(
                            "joint {j} drives both revolute and prismatic rows ({})",
                            p.name
                        ),
                    ));
                }
                Some(_) => {}
                None => {
                    let (lower, upper, from) = limits(j, placed, limits_file, limits_doc)?;
                    let unit = if p.link.prismatic { "N" } else { "N m" };
                    let mut description = format!("limits from {from}");
                    let own = placed.iter().find(|q| &q.name == j && q.link.active);
                    if let Some(ft) = own.and_then(|q| q.link.ftmax) {
                        let _ = write!(description, "; ftmax = {ft:?} {unit}");
                    }
                    joints.push(JointOut {
                        name: j.clone(),
                        prismatic: p.link.prismatic,
                        lower,
                        upper,
                        description,
                    });
                }
            }
        }
    }
    Ok(joints)
}

/// Limits of joint `j`: from the limits file's link of that name, else from the imported
/// link of that name (qmin and qmax both given, qmin < qmax).
fn limits(
    j: &str,
    placed: &[Placed<'_>],
    limits_file: Option<&DvrkFile>,
    limits_doc: Option<Doc<'_>>,
) -> Result<(f64, f64, String), ImportError> {
    let candidates = limits_file
        .zip(limits_doc)
        .and_then(|(f, d)| {
            f.links
                .iter()
                .enumerate()
                .find(|(i, l)| sanitize(&l.raw_name, *i) == j)
                .map(|(_, l)| (l, d))
        })
        .into_iter()
        .chain(placed.iter().find(|p| p.name == j).map(|p| (p.link, p.doc)));
    let mut tried = Vec::new();
    for (l, d) in candidates {
        match (l.qmin, l.qmax) {
            (Some(lo), Some(hi)) if lo < hi => {
                return Ok((lo, hi, format!("{} {}", d.file_name_only(), l.element)));
            }
            (Some(lo), Some(hi)) => {
                return Err(d.err(
                    l.range,
                    &format!("{}.qmin", l.element),
                    format!("qmin {lo} must be below qmax {hi}"),
                ));
            }
            _ => tried.push(format!("{} of {}", l.element, d.file)),
        }
    }
    Err(ImportError {
        file: placed
            .first()
            .map_or_else(String::new, |p| p.doc.file.to_string()),
        element: format!("joint {j}"),
        location: None,
        message: format!(
            "no joint limits (qmin and qmax) for joint {j}{}; give --limits FILE.json, a dVRK file with a link named {j} (e.g. the virtual model of the same arm)",
            if tried.is_empty() {
                String::new()
            } else {
                format!(" (looked in {})", tried.join(", "))
            }
        ),
    })
}
