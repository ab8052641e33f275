//! `poekin import urdf`: a URDF robot as a poekin spec of URDF-shaped rows.
//!
//! The file is read twice, both times by XML libraries, never by hand: `xml-rs` walks the
//! elements to check them with their line and column (well-formedness, joint types, numeric
//! attributes), then `urdf-rs` reads the values. The spec has one `[[dh.rows]]` entry per link
//! from the base link to the tips (the link's name, its parent joint's `origin`, `axis` and
//! type), one `[[joints]]` entry per actuated joint on the way (limits from `<limit>`), and a
//! `<mimic>` joint is a row driven by its joint with the mimic's multiplier as gain and its
//! offset as `offset`. Every number is written as the shortest decimal that reads back as the
//! same `f64`, so the spec keeps the URDF's numbers as written.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::Path;

use urdf_rs::JointType;

use super::{ImportError, sha256_hex, spec_name, toml_f64};

/// Which part of the URDF tree to import.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct UrdfOptions {
    /// Base link: its frame becomes the spec's base frame (default: the root link).
    pub base: Option<String>,
    /// Tip links: the links from the base to each become frames (default: every leaf link
    /// below the base).
    pub tips: Vec<String>,
}

/// Deepest mimic chain followed (a mimic of a mimic …) before it is called a cycle.
const MAX_MIMIC_CHAIN: usize = 64;

type Pos = Option<(u64, u64)>;

fn error(
    file: &str,
    location: Pos,
    element: impl Into<String>,
    message: impl Into<String>,
) -> ImportError {
    ImportError {
        file: file.to_string(),
        location,
        element: element.into(),
        message: message.into(),
    }
}

/// Reads a URDF file and returns the spec text; `path` names the file in errors and in the
/// spec's header.
pub fn import_file(path: impl AsRef<Path>, opts: &UrdfOptions) -> Result<String, ImportError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let bytes =
        std::fs::read(path).map_err(|e| error(&file, None, "file", format!("cannot read: {e}")))?;
    let source = String::from_utf8(bytes)
        .map_err(|e| error(&file, None, "file", format!("not UTF-8 text: {e}")))?;
    import_str(&source, &file, opts)
}

/// Converts URDF text to spec text; `file` names it in errors and in the spec's header (with the
/// SHA-256 of `source`).
pub fn import_str(source: &str, file: &str, opts: &UrdfOptions) -> Result<String, ImportError> {
    let located = locate(source, file)?;
    let robot = urdf_rs::read_from_string(source)
        .map_err(|e| error(file, None, "<robot>", format!("URDF: {e}")))?;
    Importer {
        file,
        located: &located,
        robot: &robot,
    }
    .spec(opts, &sha256_hex(source.as_bytes()))
}

/// Where each `<link>` and `<joint>` is (1-based line, column).
#[derive(Debug, Default)]
struct Located {
    links: HashMap<String, (u64, u64)>,
    joints: HashMap<String, (u64, u64)>,
}

const JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// `n` finite numbers separated by whitespace.
fn numbers(v: &str, n: usize) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    for t in v.split_whitespace() {
        match t.parse::<f64>() {
            Ok(x) if x.is_finite() => out.push(x),
            _ => return Err(format!("{t:?} is not a finite number (in {v:?})")),
        }
    }
    if out.len() != n {
        return Err(format!(
            "expected {n} number{}, found {} in {v:?}",
            if n == 1 { "" } else { "s" },
            out.len()
        ));
    }
    Ok(out)
}

/// Walks the XML elements with `xml-rs`: well-formedness, the root element, names and types of
/// links and joints, and every numeric attribute of a joint's children, each with its line and
/// column.
fn locate(source: &str, file: &str) -> Result<Located, ImportError> {
    use xml::common::Position;
    use xml::reader::{EventReader, XmlEvent};
    let mut reader = EventReader::new(source.as_bytes());
    let mut located = Located::default();
    // Element descriptions from the root, e.g. ["<robot>", "<joint name=\"j\">", "<origin>"].
    let mut stack: Vec<String> = Vec::new();
    loop {
        let event = reader.next();
        let p = reader.position();
        let pos = (p.row + 1, p.column + 1);
        let at = Some(pos);
        let event = match event {
            Ok(e) => e,
            Err(e) => {
                let p = e.position();
                return Err(error(
                    file,
                    Some((p.row + 1, p.column + 1)),
                    stack.last().cloned().unwrap_or_else(|| "XML".into()),
                    format!("not well-formed XML: {}", e.msg()),
                ));
            }
        };
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                let get = |k: &str| {
                    attributes
                        .iter()
                        .find(|a| a.name.local_name == k && a.name.prefix.is_none())
                        .map(|a| a.value.as_str())
                };
                let local = name.local_name.as_str();
                let fail =
                    |element: String, message: String| Err(error(file, at, element, message));
                let desc = match (stack.len(), local) {
                    (0, "robot") => "<robot>".to_string(),
                    (0, other) => {
                        return fail(
                            format!("<{other}>"),
                            "the root element must be <robot>".into(),
                        );
                    }
                    (1, "link" | "joint") => {
                        let Some(n) = get("name") else {
                            return fail(format!("<{local}>"), "has no name attribute".into());
                        };
                        let desc = format!("<{local} name=\"{n}\">");
                        let map = if local == "link" {
                            &mut located.links
                        } else {
                            &mut located.joints
                        };
                        if let Some((l, c)) = map.get(n) {
                            return fail(
                                desc,
                                format!("duplicate {local} name (first at line {l}, column {c})"),
                            );
                        }
                        map.insert(n.to_string(), pos);
                        if local == "joint" {
                            match get("type") {
                                None => return fail(desc, "has no type attribute".into()),
                                Some(t) if !JOINT_TYPES.contains(&t) => {
                                    return fail(
                                        desc,
                                        format!(
                                            "unknown joint type {t:?}; URDF joint types are {}",
                                            JOINT_TYPES.join(", ")
                                        ),
                                    );
                                }
                                Some(_) => {}
                            }
                        }
                        desc
                    }
                    (2, child) if stack[1].starts_with("<joint ") => {
                        let desc = format!("{} <{child}>", stack[1]);
                        let checks: &[(&str, usize)] = match child {
                            "origin" => &[("xyz", 3), ("rpy", 3)],
                            "axis" => &[("xyz", 3)],
                            "limit" => {
                                &[("lower", 1), ("upper", 1), ("effort", 1), ("velocity", 1)]
                            }
                            "mimic" => &[("multiplier", 1), ("offset", 1)],
                            _ => &[],
                        };
                        for (attr, n) in checks {
                            if let Some(v) = get(attr)
                                && let Err(m) = numbers(v, *n)
                            {
                                return fail(format!("{} <{child} {attr}>", stack[1]), m);
                            }
                        }
                        let required = match child {
                            "parent" | "child" => Some("link"),
                            "mimic" => Some("joint"),
                            "axis" => Some("xyz"),
                            _ => None,
                        };
                        if let Some(attr) = required
                            && get(attr).is_none()
                        {
                            return fail(desc, format!("has no {attr} attribute"));
                        }
                        if child == "axis" {
                            let v = numbers(get("xyz").unwrap_or(""), 3).unwrap_or_default();
                            if v.iter().all(|x| *x == 0.0) {
                                return fail(
                                    format!("{desc} xyz"),
                                    "the joint axis is zero".into(),
                                );
                            }
                        }
                        desc
                    }
                    _ => format!("<{local}>"),
                };
                stack.push(desc);
            }
            XmlEvent::EndElement { .. } => {
                stack.pop();
            }
            XmlEvent::EndDocument => return Ok(located),
            _ => {}
        }
    }
}

struct Importer<'a> {
    file: &'a str,
    located: &'a Located,
    robot: &'a urdf_rs::Robot,
}

/// The spec kind of a one-degree-of-freedom URDF joint.
fn is_rotary(t: &JointType) -> bool {
    matches!(t, JointType::Revolute | JointType::Continuous)
}

/// A TOML basic string.
fn toml_str(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Text for a `#` comment: one line, no control characters.
fn comment_text(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .collect()
}

fn vec3(v: &[f64; 3]) -> String {
    format!(
        "[{}, {}, {}]",
        toml_f64(v[0]),
        toml_f64(v[1]),
        toml_f64(v[2])
    )
}

impl Importer<'_> {
    fn joint_err(&self, j: &urdf_rs::Joint, what: &str, message: impl Into<String>) -> ImportError {
        let element = if what.is_empty() {
            format!("<joint name=\"{}\">", j.name)
        } else {
            format!("<joint name=\"{}\"> {what}", j.name)
        };
        error(
            self.file,
            self.located.joints.get(&j.name).copied(),
            element,
            message,
        )
    }

    fn spec(&self, opts: &UrdfOptions, sha256: &str) -> Result<String, ImportError> {
        let r = self.robot;
        let file = self.file;
        let link_index: HashMap<&str, usize> = r
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        let joint_index: HashMap<&str, usize> = r
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.as_str(), i))
            .collect();
        // The joint above each link, and the joints below it in file order.
        let mut parent_joint: Vec<Option<usize>> = vec![None; r.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); r.links.len()];
        for (k, j) in r.joints.iter().enumerate() {
            let find = |what: &str, name: &str| {
                link_index.get(name).copied().ok_or_else(|| {
                    self.joint_err(
                        j,
                        &format!("<{what} link=\"{name}\">"),
                        format!("{name:?} is not a <link> of this robot"),
                    )
                })
            };
            let p = find("parent", &j.parent.link)?;
            let c = find("child", &j.child.link)?;
            if let Some(other) = parent_joint[c] {
                return Err(self.joint_err(
                    j,
                    &format!("<child link=\"{}\">", j.child.link),
                    format!(
                        "link {:?} is already the child of joint {:?}: a link has one parent (URDF is a tree; closed chains are not supported)",
                        j.child.link, r.joints[other].name
                    ),
                ));
            }
            parent_joint[c] = Some(k);
            children[p].push(k);
        }
        // Cycles: walking up from any link must end at a root within as many steps as links.
        for start in 0..r.links.len() {
            let mut seen = vec![start];
            let mut cur = start;
            while let Some(k) = parent_joint[cur] {
                cur = link_index[r.joints[k].parent.link.as_str()];
                if seen.contains(&cur) {
                    let names: Vec<&str> = seen
                        .iter()
                        .rev()
                        .map(|&i| r.links[i].name.as_str())
                        .collect();
                    return Err(self.joint_err(
                        &r.joints[k],
                        "",
                        format!(
                            "the joints form a cycle through links {} -> {}",
                            names.join(" -> "),
                            r.links[cur].name
                        ),
                    ));
                }
                seen.push(cur);
            }
        }
        let roots: Vec<usize> = (0..r.links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        let base = match &opts.base {
            Some(b) => *link_index.get(b.as_str()).ok_or_else(|| {
                error(
                    file,
                    None,
                    "--base",
                    format!("no link named {b:?} in this robot"),
                )
            })?,
            None => match roots.as_slice() {
                [one] => *one,
                [] => return Err(error(file, None, "<robot>", "the robot has no links")),
                many => {
                    let names: Vec<&str> = many.iter().map(|&i| r.links[i].name.as_str()).collect();
                    return Err(error(
                        file,
                        None,
                        "<robot>",
                        format!(
                            "several root links ({}): choose the base with --base",
                            names.join(", ")
                        ),
                    ));
                }
            },
        };
        // Links below the base, depth first in file order.
        let mut below = Vec::new();
        let mut stack = vec![base];
        while let Some(l) = stack.pop() {
            below.push(l);
            stack.extend(
                children[l]
                    .iter()
                    .rev()
                    .map(|&k| link_index[r.joints[k].child.link.as_str()]),
            );
        }
        let tips: Vec<usize> = if opts.tips.is_empty() {
            below
                .iter()
                .copied()
                .filter(|&l| children[l].is_empty())
                .collect()
        } else {
            let mut t = Vec::new();
            for name in &opts.tips {
                let Some(&l) = link_index.get(name.as_str()) else {
                    return Err(error(
                        file,
                        None,
                        "--tip",
                        format!("no link named {name:?} in this robot"),
                    ));
                };
                if !below.contains(&l) {
                    return Err(error(
                        file,
                        self.located.links.get(name).copied(),
                        format!("<link name=\"{name}\">"),
                        format!(
                            "tip link {name:?} is not below the base link {:?}",
                            r.links[base].name
                        ),
                    ));
                }
                if !t.contains(&l) {
                    t.push(l);
                }
            }
            t
        };
        // The links on the way from the base to some tip, in depth-first order.
        let mut used = vec![false; r.links.len()];
        used[base] = true;
        for &t in &tips {
            let mut cur = t;
            while cur != base {
                used[cur] = true;
                cur = link_index[r.joints[parent_joint[cur].expect("below the base")]
                    .parent
                    .link
                    .as_str()];
            }
        }
        let rows: Vec<usize> = below
            .iter()
            .copied()
            .filter(|&l| used[l] && l != base)
            .collect();

        // Spec names, checked to stay distinct.
        let mut renamed = Vec::new();
        let link_name = self.names(
            r.links.iter().map(|l| l.name.as_str()),
            "link",
            &mut renamed,
        )?;
        let joint_name = self.names(
            r.joints.iter().map(|j| j.name.as_str()),
            "joint",
            &mut renamed,
        )?;

        // Rows (one per used link below the base) and the joints that drive them.
        let mut actuated: Vec<usize> = Vec::new();
        let mut row_text = String::new();
        let _ = writeln!(
            row_text,
            "\n# The base link {:?}: the identity.\n[[dh.rows]]\nname = \"{}\"\nparent = \"base\"\nkind = \"fixed\"\norigin = {{}}",
            r.links[base].name, link_name[base]
        );
        for &l in &rows {
            let k = parent_joint[l].expect("below the base");
            let j = &r.joints[k];
            let kind = match j.joint_type {
                JointType::Revolute | JointType::Continuous => "revolute",
                JointType::Prismatic => "prismatic",
                JointType::Fixed => "fixed",
                ref t => {
                    let (name, why) = match t {
                        JointType::Floating => ("floating", "6 degrees of freedom"),
                        JointType::Planar => ("planar", "3 degrees of freedom"),
                        _ => ("spherical", "3 degrees of freedom"),
                    };
                    return Err(self.joint_err(
                        j,
                        "",
                        format!("{name} joints ({why}) are not supported: poekin joints are revolute, continuous, prismatic or fixed"),
                    ));
                }
            };
            let parent = &link_name[link_index[j.parent.link.as_str()]];
            let type_name = format!("{:?}", j.joint_type).to_lowercase();
            let _ = writeln!(
                row_text,
                "\n# <joint name={:?} type={:?}>\n[[dh.rows]]\nname = \"{}\"\nparent = \"{}\"\nkind = \"{kind}\"\norigin = {{ xyz = {}, rpy = {} }}",
                j.name,
                type_name,
                link_name[l],
                parent,
                vec3(&j.origin.xyz),
                vec3(&j.origin.rpy),
            );
            if kind == "fixed" {
                if j.mimic.is_some() {
                    return Err(self.joint_err(
                        j,
                        "<mimic>",
                        "a fixed joint cannot mimic another joint",
                    ));
                }
                continue;
            }
            let a = j.axis.xyz.0;
            let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            // Within the spec's AXIS_TOL the axis is kept as written; otherwise normalised, as
            // URDF readers do.
            let axis = if (n - 1.0).abs() <= poekin_codegen::model::AXIS_TOL {
                a
            } else {
                [a[0] / n, a[1] / n, a[2] / n]
            };
            let _ = writeln!(row_text, "axis = {}", vec3(&axis));
            let (driver, gain, offset) = self.driver(k, &joint_index)?;
            if !actuated.contains(&driver) {
                actuated.push(driver);
            }
            let _ = writeln!(
                row_text,
                "drive = {{ {} = {} }}",
                joint_name[driver],
                toml_f64(gain)
            );
            if offset != 0.0 {
                let _ = writeln!(row_text, "offset = {}", toml_f64(offset));
            }
        }

        let mut joints_text = String::new();
        for &k in &actuated {
            let j = &r.joints[k];
            let lim = &j.limit;
            let bounded = lim.lower.is_finite() && lim.upper.is_finite();
            let kind = match j.joint_type {
                JointType::Continuous => "continuous",
                // URDF 1.2: a revolute joint without lower and upper has no limits.
                JointType::Revolute
                    if lim.lower == f64::NEG_INFINITY && lim.upper == f64::INFINITY =>
                {
                    "continuous"
                }
                JointType::Revolute => "revolute",
                _ => "prismatic",
            };
            let _ = writeln!(
                joints_text,
                "\n[[joints]]\nname = \"{}\"\nkind = \"{kind}\"",
                joint_name[k]
            );
            if kind != "continuous" {
                if !(bounded && lim.lower < lim.upper) {
                    return Err(self.joint_err(
                        j,
                        "<limit>",
                        format!(
                            "a {kind} joint needs finite limits with lower < upper, found lower = {}, upper = {}",
                            lim.lower, lim.upper
                        ),
                    ));
                }
                let _ = writeln!(
                    joints_text,
                    "lower = {}\nupper = {}",
                    toml_f64(lim.lower),
                    toml_f64(lim.upper)
                );
            }
            if lim.velocity.is_finite() && lim.velocity > 0.0 {
                let _ = writeln!(joints_text, "velocity = {}", toml_f64(lim.velocity));
            }
        }
        if actuated.is_empty() {
            return Err(error(
                file,
                None,
                "<robot>",
                "no revolute, continuous or prismatic joint between the base and the tips: a spec needs at least one joint",
            ));
        }

        let tip_names: Vec<&str> = tips.iter().map(|&t| r.links[t].name.as_str()).collect();
        let mut out = String::new();
        let _ = writeln!(
            out,
            "# Imported by `poekin import urdf` from {}",
            comment_text(file)
        );
        let _ = writeln!(out, "# sha256 of the source: {sha256}");
        let _ = writeln!(
            out,
            "# base link: {}; tips: {}",
            comment_text(&r.links[base].name),
            comment_text(&tip_names.join(", "))
        );
        for (what, from, to) in &renamed {
            let _ = writeln!(
                out,
                "# {what} {} is named {to} here",
                comment_text(&format!("{from:?}"))
            );
        }
        let _ = writeln!(out, "format_version = 1");
        let _ = writeln!(out, "robot = \"{}\"", spec_name(&r.name));
        let _ = writeln!(
            out,
            "description = {}",
            toml_str(&format!("URDF robot {:?}", r.name))
        );
        let default = tips.first().copied().unwrap_or(base);
        let _ = writeln!(out, "default_frame = \"{}\"", link_name[default]);
        out.push_str(&joints_text);
        let _ = writeln!(
            out,
            "\n# URDF-shaped rows: one per link, named after it; no DH convention needed.\n[dh]"
        );
        out.push_str(&row_text);
        Ok(out)
    }

    /// Spec names for URDF names, each distinct; renamings are recorded for the header.
    fn names<'n>(
        &self,
        names: impl Iterator<Item = &'n str>,
        what: &'static str,
        renamed: &mut Vec<(&'static str, String, String)>,
    ) -> Result<Vec<String>, ImportError> {
        let mut seen: BTreeMap<String, String> = BTreeMap::new();
        let mut out = Vec::new();
        for n in names {
            let s = spec_name(n);
            if let Some(first) = seen.get(&s) {
                let pos = if what == "link" {
                    &self.located.links
                } else {
                    &self.located.joints
                };
                return Err(error(
                    self.file,
                    pos.get(n).copied(),
                    format!("<{what} name=\"{n}\">"),
                    format!(
                        "becomes the spec name {s:?}, as {what} {first:?} does: rename one of them"
                    ),
                ));
            }
            if s != n {
                renamed.push((what, n.to_string(), s.clone()));
            }
            seen.insert(s.clone(), n.to_string());
            out.push(s);
        }
        Ok(out)
    }

    /// The actuated joint driving joint `k`, with the gain and offset of `k`'s value in terms of
    /// it (a mimic of a mimic composes: `q_k = m1 (m2 q + o2) + o1`).
    fn driver(
        &self,
        k: usize,
        index: &HashMap<&str, usize>,
    ) -> Result<(usize, f64, f64), ImportError> {
        let r = self.robot;
        let (mut cur, mut gain, mut offset) = (k, 1.0, 0.0);
        for _ in 0..MAX_MIMIC_CHAIN {
            let j = &r.joints[cur];
            let Some(m) = &j.mimic else {
                return Ok((cur, gain, offset));
            };
            let what = format!("<mimic joint=\"{}\">", m.joint);
            let Some(&d) = index.get(m.joint.as_str()) else {
                return Err(self.joint_err(
                    j,
                    &what,
                    format!("mimics unknown joint {:?}", m.joint),
                ));
            };
            let dj = &r.joints[d];
            let same = (is_rotary(&j.joint_type) && is_rotary(&dj.joint_type))
                || (j.joint_type == JointType::Prismatic && dj.joint_type == JointType::Prismatic);
            if !same {
                return Err(self.joint_err(
                    j,
                    &what,
                    format!(
                        "a {:?} joint cannot mimic joint {:?} of type {:?}",
                        j.joint_type, dj.name, dj.joint_type
                    )
                    .to_lowercase(),
                ));
            }
            let mul = m.multiplier.unwrap_or(1.0);
            if mul == 0.0 {
                return Err(self.joint_err(
                    j,
                    &what,
                    "mimic multiplier 0: the joint would not move",
                ));
            }
            // value(cur) = mul * value(d) + off, and value(k) = gain * value(cur) + offset.
            offset += gain * m.offset.unwrap_or(0.0);
            gain *= mul;
            cur = d;
        }
        Err(self.joint_err(
            &r.joints[k],
            "<mimic>",
            format!("mimic chain longer than {MAX_MIMIC_CHAIN} joints (a mimic cycle?)"),
        ))
    }
}
