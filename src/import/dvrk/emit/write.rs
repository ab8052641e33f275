//! The spec's TOML: header, joints, the optional screws and frame, and the DH rows.

use std::fmt::Write as _;

use poekin_model::angle::Angle;

use super::super::cisst;
use super::super::read::{Convention, DvrkFile};
use super::super::{ImportError, Options, Source, is_name};
use super::chain::stem;
use super::joints::JointOut;
use super::rows::{Row, RowKind};
use crate::import::spec_writer::{SpecWriter, Value};

/// The spec text (without its `[dynamics]` section).
pub(super) fn spec(
    arm: &Source,
    tool: Option<&Source>,
    opts: &Options,
    arm_file: &DvrkFile,
    tool_file: Option<&DvrkFile>,
    joints: &[JointOut],
    rows: &[Row],
) -> Result<String, ImportError> {
    let default_frame = rows.last().map(|r| r.name.clone()).unwrap_or_default();

    // Header and notes.
    let mut notes: Vec<String> = Vec::new();
    for (f, src) in [(Some(arm_file), Some(arm)), (tool_file, tool)] {
        if let (Some(f), Some(src)) = (f, src) {
            for n in &f.notes {
                notes.push(format!("{}: {n}", src.file_name()));
            }
        }
    }
    let robot = match &opts.robot {
        Some(r) if is_name(r) => r.clone(),
        Some(r) => {
            return Err(ImportError {
                file: "--robot".into(),
                element: r.clone(),
                location: None,
                message: "robot names must match [A-Za-z_][A-Za-z0-9_]*".into(),
            });
        }
        None => match tool {
            Some(t) => format!("{}_{}", stem(arm), stem(t)),
            None => stem(arm),
        },
    };
    let files = match tool {
        Some(t) => format!("{} + {}", arm.file_name(), t.file_name()),
        None => arm.file_name(),
    };
    let mut out = SpecWriter::new();
    out.comment(&format!(
        "Imported from the dVRK configuration {files} (sawIntuitiveResearchKit share/)."
    ))
    .comment(&format!("Regenerate: {}", command_line(arm, tool, opts)))
    .comment(&format!(
        "Angle reading: {}.",
        if opts.ideal_angles {
            "ideal: every alpha, theta and revolute offset of exactly +-1.5708 is +-pi/2"
        } else {
            "the dVRK's (cisst): an alpha of exactly +-1.5708 is +-pi/2, every other number as written"
        }
    ))
    .comment(&format!(
        "{} DH (cisst {}): revolute rows turn theta + offset + q, prismatic rows slide D + offset + q.",
        arm_file.convention.as_str(),
        if arm_file.convention == Convention::Modified {
            "robModifiedDH"
        } else {
            "robDH"
        },
    ));
    if tool.is_some() {
        out.comment(
            "The tool's links follow the arm's first three (as the dVRK console attaches a tool).",
        );
    }
    for n in &notes {
        out.comment(n);
    }
    out.key("format_version", Value::Int(1))
        .key("robot", &robot)
        .key(
            "description",
            format!("dVRK {files}, imported by poekin import dvrk"),
        )
        .key("default_frame", &default_frame);
    for j in joints {
        out.blank()
            .array_table("joints")
            .key("name", &j.name)
            .key("kind", if j.prismatic { "prismatic" } else { "revolute" })
            .key("lower", j.lower)
            .key("upper", j.upper)
            .key("description", &j.description);
    }
    if opts.screws {
        emit_screws(
            &mut out,
            arm_file.convention == Convention::Modified,
            rows,
            &default_frame,
        );
    }
    out.blank()
        .table("dh")
        .key("convention", arm_file.convention.as_str());
    let mut parent = "base".to_string();
    for r in rows {
        out.blank();
        for c in &r.comments {
            out.comment(c);
        }
        out.array_table("dh.rows")
            .key("name", &r.name)
            .key("parent", &parent)
            .key(
                "kind",
                match r.kind {
                    RowKind::Revolute => "revolute",
                    RowKind::Prismatic => "prismatic",
                    RowKind::Fixed => "fixed",
                },
            );
        if let Some(t) = &r.transform {
            out.matrix("transform", t);
        } else {
            out.key("a", r.a)
                .key("alpha", angle(r.alpha))
                .key("d", r.d)
                .key("theta", angle(r.theta));
            if r.offset.rad != 0.0 {
                out.key("offset", angle(r.offset));
            }
        }
        if !r.drive.is_empty() {
            out.key("drive", drive(&r.drive));
        }
        parent = r.name.clone();
    }
    Ok(out.finish())
}

/// Screws and the default frame's home from cisst's link formulas at q = 0.
fn emit_screws(out: &mut SpecWriter, modified: bool, rows: &[Row], default_frame: &str) {
    let mut t = cisst::IDENTITY;
    let mut path = Vec::new();
    for r in rows {
        let parent = t;
        let local = match &r.transform {
            Some(m) => *m,
            None => {
                let (theta, d) = match r.kind {
                    RowKind::Prismatic => (r.theta, r.d + r.offset.rad),
                    _ => (r.theta.add(&r.offset), r.d),
                };
                cisst::link(modified, r.alpha, r.a, theta, d)
            }
        };
        t = cisst::mul(&parent, &local);
        if r.drive.is_empty() {
            continue;
        }
        let axis_frame = if modified { &t } else { &parent };
        let z = [axis_frame[0][2], axis_frame[1][2], axis_frame[2][2]];
        let p = [axis_frame[0][3], axis_frame[1][3], axis_frame[2][3]];
        let prismatic = matches!(r.kind, RowKind::Prismatic);
        let (omega, v) = if prismatic {
            ([0.0; 3], z)
        } else {
            (
                z,
                [
                    p[1] * z[2] - p[2] * z[1],
                    p[2] * z[0] - p[0] * z[2],
                    p[0] * z[1] - p[1] * z[0],
                ],
            )
        };
        out.blank()
            .comment(&format!(
                "Screw of row {} at q = 0 (cisst link formulas).",
                r.name
            ))
            .array_table("screws")
            .key("name", &r.name)
            .key("kind", if prismatic { "prismatic" } else { "revolute" })
            .key("omega", &omega)
            .key("v", &v)
            .key("drive", drive(&r.drive));
        path.push(r.name.clone());
    }
    out.blank()
        .array_table("frames")
        .key("name", default_frame)
        .key("screws", Value::StrArray(path))
        .matrix("home", &t);
}

/// A drive as a TOML inline table: `{ yaw = 1.0, pitch = -1.0 }`.
fn drive(drive: &[(String, f64)]) -> Value {
    Value::inline(drive.iter().map(|(j, g)| (j.clone(), *g)))
}

/// An angle: `"pi/2"` or `"-pi/2"` for an exact quarter turn, else its value in rad.
fn angle(a: Angle) -> Value {
    match a.quarters {
        Some(1) => "pi/2".into(),
        Some(-1) => "-pi/2".into(),
        _ => a.rad.into(),
    }
}

fn command_line(arm: &Source, tool: Option<&Source>, opts: &Options) -> String {
    let mut s = format!("poekin import dvrk {}", arm.file_name());
    if let Some(t) = tool {
        let _ = write!(s, " {}", t.file_name());
    }
    if opts.ideal_angles {
        s.push_str(" --ideal-angles");
    }
    if let Some(c) = &opts.coupling {
        let rows: Vec<String> = c
            .iter()
            .map(|r| {
                let terms: Vec<String> = r
                    .terms
                    .iter()
                    .map(|(j, g)| {
                        if *g == 1.0 {
                            j.clone()
                        } else if *g == -1.0 {
                            format!("-{j}")
                        } else {
                            format!("{g:?}*{j}")
                        }
                    })
                    .collect();
                format!(
                    "{}={}",
                    r.row.replace(' ', "_"),
                    terms.join("+").replace("+-", "-")
                )
            })
            .collect();
        let _ = write!(s, " --coupling '{}'", rows.join(","));
    }
    if let Some(l) = &opts.limits {
        let _ = write!(s, " --limits {}", l.file_name());
    }
    if opts.screws {
        s.push_str(" --screws");
    }
    if let Some(r) = &opts.robot {
        let _ = write!(s, " --robot {r}");
    }
    s
}
