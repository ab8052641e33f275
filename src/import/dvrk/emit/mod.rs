//! Assembling the chain (arm, tool, coupling, limits) and writing the spec's TOML.

use std::fmt::Write as _;

use super::cisst::{self, Ang, M4};
use super::json::Doc;
use super::read::{self, Convention, DvrkFile, Link};
use super::{DvrkError, Import, Options, Source, is_name};

/// The right angle as the dVRK files write it (deliberately not `FRAC_PI_2`: it is the
/// literal that cisst compares with).
#[allow(clippy::approx_constant)]
const DVRK_RIGHT_ANGLE: f64 = 1.5708;

enum RowKind {
    Revolute,
    Prismatic,
    Fixed,
}

struct Row {
    name: String,
    kind: RowKind,
    a: f64,
    alpha: Ang,
    d: f64,
    theta: Ang,
    /// Revolute: an angle; prismatic: a length (as `Ang::literal`).
    offset: Ang,
    drive: Vec<(String, f64)>,
    transform: Option<M4>,
    comments: Vec<String>,
}

struct JointOut {
    name: String,
    prismatic: bool,
    lower: f64,
    upper: f64,
    description: String,
}

/// cisst's reading of an angle: `±1.5708` is `±pi/2` when `exact` (alpha always; theta and
/// offset with --ideal-angles), every other number as written.
fn angle(x: f64, exact: bool) -> Ang {
    if exact && x == DVRK_RIGHT_ANGLE {
        Ang::quarter(1)
    } else if exact && x == -DVRK_RIGHT_ANGLE {
        Ang::quarter(-1)
    } else {
        Ang::literal(x)
    }
}

fn sanitize(raw: &str, index: usize) -> String {
    let mut s: String = raw
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        s = format!("link_{}", index + 1);
    }
    if s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

fn stem(src: &Source) -> String {
    let name = src.file_name();
    let stem = name.strip_suffix(".json").unwrap_or(&name);
    sanitize(&stem.to_ascii_lowercase(), 0)
}

struct Placed<'a> {
    link: &'a Link,
    doc: Doc<'a>,
    name: String,
}

pub(super) fn import(
    arm: &Source,
    tool: Option<&Source>,
    opts: &Options,
) -> Result<Import, DvrkError> {
    let arm_doc = Doc {
        file: &arm.file,
        text: &arm.text,
    };
    let arm_file = read::read(&arm_doc)?;
    let tool_doc = tool.map(|t| Doc {
        file: &t.file,
        text: &t.text,
    });
    let tool_file = match &tool_doc {
        Some(d) => Some(read::read(d)?),
        None => None,
    };
    let limits_doc = opts.limits.as_ref().map(|l| Doc {
        file: &l.file,
        text: &l.text,
    });
    let limits_file = match &limits_doc {
        Some(d) => Some(read::read(d)?),
        None => None,
    };

    // The chain: the arm's links, or its first three followed by the tool's.
    let mut placed: Vec<Placed<'_>> = Vec::new();
    let arm_links: &[Link] = match &tool_file {
        Some(_) if arm_file.links.len() < 3 => {
            return Err(arm_doc.err(
                arm_file.links[0].range,
                "DH",
                format!(
                    "a tool attaches after the arm's first three links, but the arm has {}",
                    arm_file.links.len()
                ),
            ));
        }
        Some(_) => &arm_file.links[..3],
        None => &arm_file.links,
    };
    for l in arm_links {
        placed.push(Placed {
            link: l,
            doc: arm_doc,
            name: String::new(),
        });
    }
    if let (Some(t), Some(d)) = (&tool_file, tool_doc) {
        if t.convention != arm_file.convention {
            return Err(d.err(
                t.links[0].range,
                "DH.convention",
                format!(
                    "tool convention {:?} differs from the arm's {:?}; a spec has one DH convention",
                    t.convention.as_str(),
                    arm_file.convention.as_str()
                ),
            ));
        }
        for l in &t.links {
            placed.push(Placed {
                link: l,
                doc: d,
                name: String::new(),
            });
        }
    }
    for i in 0..placed.len() {
        let name = sanitize(&placed[i].link.raw_name, i);
        let p = &placed[i];
        if name == "base" || name == "base_offset" || name == "tool_tip" {
            return Err(p.doc.err(
                p.link.range,
                &format!("{}.name", p.link.element),
                format!("link name {name:?} is reserved in the imported spec"),
            ));
        }
        if let Some(first) = placed[..i].iter().find(|q| q.name == name) {
            return Err(p.doc.err(
                p.link.range,
                &format!("{}.name", p.link.element),
                format!(
                    "link name {:?} (spec name {name}) is already used by {} of {}",
                    p.link.raw_name, first.link.element, first.doc.file
                ),
            ));
        }
        placed[i].name = name;
    }

    // Drives.
    let coupling_err = |element: &str, message: String| DvrkError {
        file: "--coupling".into(),
        element: element.to_string(),
        location: None,
        message,
    };
    let mut drives: Vec<Vec<(String, f64)>> = Vec::new();
    for p in &placed {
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

    // Joints, in order of first appearance, with their kinds and limits.
    let mut joints: Vec<JointOut> = Vec::new();
    for (p, drive) in placed.iter().zip(&drives) {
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
                    let (lower, upper, from) =
                        limits(j, &placed, limits_file.as_ref(), limits_doc)?;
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
    if joints.is_empty() {
        return Err(arm_doc.err(
            arm_file.links[0].range,
            "DH",
            "no active link: the spec would have no joint",
        ));
    }

    // Rows.
    let mut rows: Vec<Row> = Vec::new();
    let mut masses = Vec::new();
    if let Some(b) = arm_file.base_offset {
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
                read::fmt_row(&m.com),
                read::fmt_row(&m.moments),
                read::fmt_row(&m.axes[0]),
                read::fmt_row(&m.axes[1]),
                read::fmt_row(&m.axes[2]),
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
                offset: Ang::literal(0.0),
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
                    Ang::literal(l.offset)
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
    let tooltip = match &tool_file {
        Some(t) => t
            .tooltip
            .map(|m| (m, tool.map(Source::file_name).unwrap_or_default())),
        None => arm_file.tooltip.map(|m| (m, arm.file_name())),
    };
    if let Some((m, file)) = tooltip {
        rows.push(fixed_transform(
            "tool_tip",
            m,
            &format!("tooltip_offset of {file}"),
        ));
    }
    let default_frame = rows.last().map(|r| r.name.clone()).unwrap_or_default();

    // Header and notes.
    let mut notes: Vec<String> = Vec::new();
    for (f, src) in [(Some(&arm_file), Some(arm)), (tool_file.as_ref(), tool)] {
        if let (Some(f), Some(src)) = (f, src) {
            for n in &f.notes {
                notes.push(format!("{}: {n}", src.file_name()));
            }
        }
    }
    let robot = match &opts.robot {
        Some(r) if is_name(r) => r.clone(),
        Some(r) => {
            return Err(DvrkError {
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
    for j in &joints {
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
            &rows,
            &default_frame,
        );
    }
    let _ = writeln!(out, "\n[dh]");
    let _ = writeln!(out, "convention = \"{}\"", arm_file.convention.as_str());
    let mut parent = "base".to_string();
    for r in &rows {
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
            let terms: Vec<String> = r
                .drive
                .iter()
                .map(|(j, g)| format!("{j} = {g:?}"))
                .collect();
            let _ = writeln!(out, "drive = {{ {} }}", terms.join(", "));
        }
        parent = r.name.clone();
    }
    out.push_str(&super::inertia::dynamics_section(&masses));
    Ok(Import { toml: out, masses })
}

fn fixed_transform(name: &str, m: M4, what: &str) -> Row {
    Row {
        name: name.into(),
        kind: RowKind::Fixed,
        a: 0.0,
        alpha: Ang::literal(0.0),
        d: 0.0,
        theta: Ang::literal(0.0),
        offset: Ang::literal(0.0),
        drive: Vec::new(),
        transform: Some(m),
        comments: vec![format!("{what} (rotation re-normalised as cisst does)")],
    }
}

/// Limits of joint `j`: from the limits file's link of that name, else from the imported
/// link of that name (qmin and qmax both given, qmin < qmax).
fn limits(
    j: &str,
    placed: &[Placed<'_>],
    limits_file: Option<&DvrkFile>,
    limits_doc: Option<Doc<'_>>,
) -> Result<(f64, f64, String), DvrkError> {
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
    Err(DvrkError {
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

impl Doc<'_> {
    fn file_name_only(&self) -> String {
        std::path::Path::new(self.file).file_name().map_or_else(
            || self.file.to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    }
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
                    _ => (r.theta.add(r.offset), r.d),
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
        let terms: Vec<String> = r
            .drive
            .iter()
            .map(|(j, g)| format!("{j} = {g:?}"))
            .collect();
        let _ = writeln!(out, "drive = {{ {} }}", terms.join(", "));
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

fn angle_toml(a: Ang) -> String {
    match a.quarters {
        Some(1) => "\"pi/2\"".into(),
        Some(-1) => "\"-pi/2\"".into(),
        _ => format!("{:?}", a.rad),
    }
}

fn toml_str(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(o, "\\u{:04X}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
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
