//! The spec's TOML: header, joints, the optional screws and frame, and the DH rows.

use std::fmt::Write as _;

use poekin_model::angle::Angle;

use super::super::cisst;
use super::super::read::{self, Convention, DvrkFile};
use super::super::{ImportError, Options, Source, is_name};
use super::chain::stem;
use super::joints::JointOut;
use super::rows::{Row, RowKind};
use crate::import::text::toml_str;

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
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Imported from the dVRK configuration {files} (sawIntuitiveResearchKit share/)."
    );
    let _ = writeln!(out, "# Regenerate: {}", command_line(arm, tool, opts));
    let _ = writeln!(
        out,
        "# Angle reading: {}.",
        if opts.ideal_angles {
            "ideal: every alpha, theta and revolute offset of exactly +-1.5708 is +-pi/2"
        } else {
            "the dVRK's (cisst): an alpha of exactly +-1.5708 is +-pi/2, every other number as written"
        }
    );
    let _ = writeln!(
        out,
        "# {} DH (cisst {}): revolute rows turn theta + offset + q, prismatic rows slide D + offset + q.",
        arm_file.convention.as_str(),
        if arm_file.convention == Convention::Modified {
            "robModifiedDH"
        } else {
            "robDH"
        },
    );
    if tool.is_some() {
        let _ = writeln!(
            out,
            "# The tool's links follow the arm's first three (as the dVRK console attaches a tool)."
        );
    }
    for n in &notes {
        let _ = writeln!(out, "# {n}");
    }
    let _ = writeln!(out, "format_version = 1");
    let _ = writeln!(out, "robot = {}", toml_str(&robot));
    let _ = writeln!(
        out,
        "description = {}",
        toml_str(&format!("dVRK {files}, imported by poekin import dvrk"))
    );
    let _ = writeln!(out, "default_frame = {}", toml_str(&default_frame));
    for j in joints {
        let _ = writeln!(out, "\n[[joints]]");
        let _ = writeln!(out, "name = {}", toml_str(&j.name));
        let _ = writeln!(
            out,
            "kind = \"{}\"",
            if j.prismatic { "prismatic" } else { "revolute" }
        );
        let _ = writeln!(out, "lower = {:?}", j.lower);
        let _ = writeln!(out, "upper = {:?}", j.upper);
        let _ = writeln!(out, "description = {}", toml_str(&j.description));
    }
    if opts.screws {
        emit_screws(
            &mut out,
            arm_file.convention == Convention::Modified,
            rows,
            &default_frame,
        );
    }
    let _ = writeln!(out, "\n[dh]");
    let _ = writeln!(out, "convention = \"{}\"", arm_file.convention.as_str());
    let mut parent = "base".to_string();
    for r in rows {
        let _ = writeln!(out);
        for c in &r.comments {
            let _ = writeln!(out, "# {c}");
        }
        let _ = writeln!(out, "[[dh.rows]]");
        let _ = writeln!(out, "name = {}", toml_str(&r.name));
        let _ = writeln!(out, "parent = {}", toml_str(&parent));
        match r.kind {
            RowKind::Revolute => out.push_str("kind = \"revolute\"\n"),
            RowKind::Prismatic => out.push_str("kind = \"prismatic\"\n"),
            RowKind::Fixed => out.push_str("kind = \"fixed\"\n"),
        }
        if let Some(t) = &r.transform {
            out.push_str("transform = [\n");
            for row in t {
                let _ = writeln!(out, "  {},", read::fmt_row(row));
            }
            out.push_str("]\n");
        } else {
            let _ = writeln!(out, "a = {:?}", r.a);
            let _ = writeln!(out, "alpha = {}", angle_toml(r.alpha));
            let _ = writeln!(out, "d = {:?}", r.d);
            let _ = writeln!(out, "theta = {}", angle_toml(r.theta));
            if r.offset.rad != 0.0 {
                let _ = writeln!(out, "offset = {}", angle_toml(r.offset));
            }
        }
        if !r.drive.is_empty() {
            let _ = writeln!(out, "drive = {}", drive_toml(&r.drive));
        }
        parent = r.name.clone();
    }
    Ok(out)
}

/// Screws and the default frame's home from cisst's link formulas at q = 0.
fn emit_screws(out: &mut String, modified: bool, rows: &[Row], default_frame: &str) {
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
        let _ = writeln!(
            out,
            "\n# Screw of row {} at q = 0 (cisst link formulas).",
            r.name
        );
        let _ = writeln!(out, "[[screws]]");
        let _ = writeln!(out, "name = {}", toml_str(&r.name));
        let _ = writeln!(
            out,
            "kind = \"{}\"",
            if prismatic { "prismatic" } else { "revolute" }
        );
        let _ = writeln!(out, "omega = {}", read::fmt_row(&omega));
        let _ = writeln!(out, "v = {}", read::fmt_row(&v));
        let _ = writeln!(out, "drive = {}", drive_toml(&r.drive));
        path.push(toml_str(&r.name));
    }
    let _ = writeln!(out, "\n[[frames]]");
    let _ = writeln!(out, "name = {}", toml_str(default_frame));
    let _ = writeln!(out, "screws = [{}]", path.join(", "));
    out.push_str("home = [\n");
    for row in &t {
        let _ = writeln!(out, "  {},", read::fmt_row(row));
    }
    out.push_str("]\n");
}

/// A drive as a TOML inline table: `{ yaw = 1.0, pitch = -1.0 }`.
fn drive_toml(drive: &[(String, f64)]) -> String {
    let terms: Vec<String> = drive.iter().map(|(j, g)| format!("{j} = {g:?}")).collect();
    format!("{{ {} }}", terms.join(", "))
}

fn angle_toml(a: Angle) -> String {
    match a.quarters {
        Some(1) => "\"pi/2\"".into(),
        Some(-1) => "\"-pi/2\"".into(),
        _ => format!("{:?}", a.rad),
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
