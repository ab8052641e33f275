//! The DH rows: one per placed link (passive links fixed), between the optional `base_offset`
//! and `tool_tip` transforms, and the links' mass data.

use poekin_model::angle::Angle;

use super::super::Options;
use super::super::cisst::M4;
use super::super::read::LinkMass;
use super::chain::Placed;
use crate::import::spec_writer::floats;

/// The right angle as the dVRK files write it (deliberately not `FRAC_PI_2`: it is the
/// literal that cisst compares with).
#[allow(clippy::approx_constant)]
const DVRK_RIGHT_ANGLE: f64 = 1.5708;

/// What moves a row.
pub(super) enum RowKind {
    Revolute,
    Prismatic,
    Fixed,
}

/// A `[[dh.rows]]` entry of the spec, with the comments written above it.
pub(super) struct Row {
    pub(super) name: String,
    pub(super) kind: RowKind,
    pub(super) a: f64,
    pub(super) alpha: Angle,
    pub(super) d: f64,
    pub(super) theta: Angle,
    /// Revolute: an angle; prismatic: a length (as `Angle::from_rad`).
    pub(super) offset: Angle,
    pub(super) drive: Vec<(String, f64)>,
    pub(super) transform: Option<M4>,
    pub(super) comments: Vec<String>,
}

/// cisst's reading of an angle: `±1.5708` is `±pi/2` when `exact` (alpha always; theta and
/// offset with --ideal-angles), every other number as written.
fn angle(x: f64, exact: bool) -> Angle {
    if exact && x == DVRK_RIGHT_ANGLE {
        Angle::quarter(1)
    } else if exact && x == -DVRK_RIGHT_ANGLE {
        Angle::quarter(-1)
    } else {
        Angle::from_rad(x)
    }
}

/// The rows: `base_offset` (if given), the placed links (driven by `drives`), then the tool tip
/// (if given, with the file it comes from); and the mass data by row name.
pub(super) fn rows(
    placed: &[Placed<'_>],
    drives: Vec<Vec<(String, f64)>>,
    opts: &Options,
    base_offset: Option<M4>,
    tooltip: Option<(M4, String)>,
) -> (Vec<Row>, Vec<LinkMass>) {
    let mut rows: Vec<Row> = Vec::new();
    let mut masses = Vec::new();
    if let Some(b) = base_offset {
        rows.push(fixed_transform(
            "base_offset",
            b,
            "the arm file's base-offset (Rtw0)",
        ));
    }
    for (p, drive) in placed.iter().zip(drives) {
        let l = p.link;
        let mut comments = vec![format!(
            "{} {} ({:?})",
            p.doc.file_name_only(),
            l.element,
            l.raw_name
        )];
        if let Some(m) = &l.mass {
            let mut m = m.clone();
            m.row = p.name.clone();
            comments.push(format!(
                "mass data (dVRK, at the end of this file): mass = {:?} kg, com = {} m, moments = {} kg m^2, axes = [{}, {}, {}]",
                m.mass,
                floats(&m.com),
                floats(&m.moments),
                floats(&m.axes[0]),
                floats(&m.axes[1]),
                floats(&m.axes[2]),
            ));
            masses.push(m);
        }
        let alpha = angle(l.alpha, true);
        let theta = angle(l.theta, opts.ideal_angles);
        let row = if !l.active && l.prismatic {
            // Passive: q = 0. A fixed row adds its offset to theta, so the length goes to d
            // (cisst computes D + offset + 0, the same double).
            comments.push(format!(
                "passive prismatic link: d = D + offset = {:?} + {:?}",
                l.d, l.offset
            ));
            Row {
                name: p.name.clone(),
                kind: RowKind::Fixed,
                a: l.a,
                alpha,
                d: l.d + l.offset,
                theta,
                offset: Angle::from_rad(0.0),
                drive,
                transform: None,
                comments,
            }
        } else {
            if !l.active {
                comments.push("passive link: a fixed row (q = 0)".into());
            }
            Row {
                name: p.name.clone(),
                kind: match (l.active, l.prismatic) {
                    (false, _) => RowKind::Fixed,
                    (true, true) => RowKind::Prismatic,
                    (true, false) => RowKind::Revolute,
                },
                a: l.a,
                alpha,
                d: l.d,
                theta,
                offset: if l.prismatic {
                    Angle::from_rad(l.offset)
                } else {
                    angle(l.offset, opts.ideal_angles)
                },
                drive,
                transform: None,
                comments,
            }
        };
        rows.push(row);
    }
    if let Some((m, file)) = tooltip {
        rows.push(fixed_transform(
            "tool_tip",
            m,
            &format!("tooltip_offset of {file}"),
        ));
    }
    (rows, masses)
}

fn fixed_transform(name: &str, m: M4, what: &str) -> Row {
    Row {
        name: name.into(),
        kind: RowKind::Fixed,
        a: 0.0,
        alpha: Angle::from_rad(0.0),
        d: 0.0,
        theta: Angle::from_rad(0.0),
        offset: Angle::from_rad(0.0),
        drive: Vec::new(),
        transform: Some(m),
        comments: vec![format!("{what} (rotation re-normalised as cisst does)")],
    }
}
