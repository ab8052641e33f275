//! The first reading: `xml-rs` events, checked with their line and column.

use std::collections::HashMap;

use super::error;
use crate::import::ImportError;

/// Where each `<link>` and `<joint>` is (1-based line, column).
#[derive(Debug, Default)]
pub(super) struct Located {
    pub(super) links: HashMap<String, (u64, u64)>,
    pub(super) joints: HashMap<String, (u64, u64)>,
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
pub(super) fn locate(source: &str, file: &str) -> Result<Located, ImportError> {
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
