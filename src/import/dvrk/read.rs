//! Reading one dVRK arm or tool file into links, with the dVRK's (cisst's) defaults.
//!
//! What cisst does (cisstRobot robManipulator::LoadRobot, robJoint::Read, robModifiedDH /
//! robDH::ReadParameters, robMass::ReadMass): the chain is `DH.links`, else `DH.joints`; the
//! convention is `DH.convention`, else each link's own; a link's `alpha`, `A`, `theta`, `D`,
//! `offset`, `qmin`, `qmax`, `ftmax` and mass fields default to 0 (principal axes to the
//! identity), `type` to revolute (`hinge`/`slider` are synonyms, case ignored) and `mode` to
//! active. Unknown fields, which cisst ignores, are errors here: a misspelt `ofset` would
//! otherwise drop a joint offset without a word.

use jsonc_parser::ast::{Object, Value};
use jsonc_parser::common::{Range, Ranged};

use super::json::{Doc, get, join};
use crate::import::ImportError;
use crate::import::spec_writer::floats;

/// DH convention of a chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Convention {
    Modified,
    Standard,
}

impl Convention {
    pub fn as_str(self) -> &'static str {
        match self {
            Convention::Modified => "modified",
            Convention::Standard => "standard",
        }
    }
}

/// Mass data of one link, as cisst's robMass reads it (kg, m, kg m^2; the centre of mass in
/// the link's DH frame, the moments about principal axes given as unit vectors).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkMass {
    /// Row (frame) name in the imported spec.
    pub row: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the row's frame (m).
    pub com: [f64; 3],
    /// Principal moments of inertia `[Ixx, Iyy, Izz]` (kg m^2).
    pub moments: [f64; 3],
    /// Principal axes `x`, `y`, `z` (`x1 x2 x3`, …) in the row's frame.
    pub axes: [[f64; 3]; 3],
}

/// One link (DH row) as read.
#[derive(Debug, Clone)]
pub(crate) struct Link {
    pub element: String,
    pub range: Range,
    pub raw_name: String,
    pub prismatic: bool,
    pub active: bool,
    pub alpha: f64,
    pub a: f64,
    pub theta: f64,
    pub d: f64,
    pub offset: f64,
    pub qmin: Option<f64>,
    pub qmax: Option<f64>,
    pub ftmax: Option<f64>,
    pub mass: Option<LinkMass>,
}

/// A file's kinematic content (arm or tool).
#[derive(Debug, Clone)]
pub(crate) struct DvrkFile {
    pub convention: Convention,
    pub links: Vec<Link>,
    pub base_offset: Option<[[f64; 4]; 4]>,
    pub tooltip: Option<[[f64; 4]; 4]>,
    /// Documentation only: jaw limits, coupling matrices, engage positions, flags.
    pub notes: Vec<String>,
}

const LINK_KEYS: &[&str] = &[
    "name",
    "convention",
    "alpha",
    "A",
    "theta",
    "D",
    "type",
    "mode",
    "offset",
    "qmin",
    "qmax",
    "ftmax",
    "mass",
    "cx",
    "cy",
    "cz",
    "Ixx",
    "Iyy",
    "Izz",
    "x1",
    "x2",
    "x3",
    "y1",
    "y2",
    "y3",
    "z1",
    "z2",
    "z3",
];
const MASS_KEYS: &[&str] = &[
    "mass", "cx", "cy", "cz", "Ixx", "Iyy", "Izz", "x1", "x2", "x3", "y1", "y2", "y3", "z1", "z2",
    "z3",
];
const TOP_KEYS: &[&str] = &[
    "DH",
    "coupling",
    "jaw",
    "tooltip_offset",
    "tool_engage_position",
    "snake-like",
    "base-offset",
];

pub(crate) fn read(doc: &Doc<'_>) -> Result<DvrkFile, ImportError> {
    let root = doc.parse()?;
    let top = doc.object(&root, "(top level)")?;
    doc.check_keys(top, "", TOP_KEYS)?;
    let dh_prop = get(top, "DH").ok_or_else(|| ImportError {
        file: doc.file.to_string(),
        element: "DH".into(),
        location: Some(poekin_model::Location::of_offset(doc.text, top.range.start)),
        message: "no \"DH\" object: a dVRK arm or tool file gives its kinematics in \"DH\"".into(),
    })?;
    let dh = doc.object(&dh_prop.value, "DH")?;
    doc.check_keys(dh, "DH", &["convention", "links", "joints"])?;
    let chain_convention = match get(dh, "convention") {
        Some(p) => Some(convention(doc, &p.value, "DH.convention")?),
        None => None,
    };
    let (key, links) = match (get(dh, "links"), get(dh, "joints")) {
        (Some(_), Some(j)) => {
            return Err(doc.err(
                j.range,
                "DH.joints",
                "both \"links\" and \"joints\" given (cisst reads \"links\" only); keep one",
            ));
        }
        (Some(l), None) => ("links", l),
        (None, Some(j)) => ("joints", j),
        (None, None) => {
            return Err(doc.err(dh.range, "DH", "need an array \"links\" or \"joints\""));
        }
    };
    let element = format!("DH.{key}");
    let array = doc.array(&links.value, &element)?;
    if array.elements.is_empty() {
        return Err(doc.err(array.range, &element, "empty array of links"));
    }
    let mut conv = chain_convention;
    let mut out = Vec::new();
    for (i, v) in array.elements.iter().enumerate() {
        let el = format!("{element}[{i}]");
        let obj = doc.object(v, &el)?;
        let own = match get(obj, "convention") {
            Some(p) => Some((
                convention(doc, &p.value, &join(&el, "convention"))?,
                p.range,
            )),
            None => None,
        };
        match (conv, own) {
            (None, None) => {
                return Err(doc.err(
                    obj.range,
                    &el,
                    "no convention: give \"DH.convention\" or one per link",
                ));
            }
            (None, Some((c, _))) => conv = Some(c),
            (Some(c), Some((o, r))) if chain_convention.is_none() && c != o => {
                return Err(doc.err(
                    r,
                    &join(&el, "convention"),
                    format!(
                        "convention {:?} differs from {:?} of the links before it; a spec has one DH convention",
                        o.as_str(),
                        c.as_str()
                    ),
                ));
            }
            _ => {}
        }
        out.push(link(doc, obj, &el)?);
    }
    let mut notes = Vec::new();
    let tooltip = match get(top, "tooltip_offset") {
        Some(p) => Some(frame(doc, &p.value, "tooltip_offset")?),
        None => None,
    };
    let base_offset = match get(top, "base-offset") {
        Some(p) => Some(frame(doc, &p.value, "base-offset")?),
        None => None,
    };
    if let Some(p) = get(top, "jaw") {
        let jaw = doc.object(&p.value, "jaw")?;
        doc.check_keys(jaw, "jaw", &["qmin", "qmax", "ftmax"])?;
        let mut parts = Vec::new();
        for k in ["qmin", "qmax", "ftmax"] {
            if let Some(p) = get(jaw, k) {
                parts.push(format!("{k} = {}", doc.number(&p.value, &join("jaw", k))?));
            }
        }
        notes.push(format!("jaw (rad, N m): {}", parts.join(", ")));
    }
    if let Some(p) = get(top, "coupling") {
        let c = doc.object(&p.value, "coupling")?;
        for m in &c.properties {
            let el = join("coupling", m.name.as_str());
            let a = doc.array(&m.value, &el)?;
            let n = a.elements.len();
            let rows = doc.matrix(&m.value, &el, n, n)?;
            notes.push(format!(
                "coupling {} ({n}x{n}, row-major):",
                m.name.as_str()
            ));
            for r in rows {
                notes.push(format!("  {}", floats(&r)));
            }
        }
    }
    if let Some(p) = get(top, "tool_engage_position") {
        let e = doc.object(&p.value, "tool_engage_position")?;
        doc.check_keys(e, "tool_engage_position", &["lower", "upper"])?;
        for k in ["lower", "upper"] {
            if let Some(p) = get(e, k) {
                let v = doc.vector(&p.value, &join("tool_engage_position", k), None)?;
                notes.push(format!("tool_engage_position.{k}: {}", floats(&v)));
            }
        }
    }
    if let Some(p) = get(top, "snake-like")
        && doc.boolean(&p.value, "snake-like")?
    {
        notes.push(
                "snake-like tool: its DH rows are imported as independent joints (the dVRK couples them in robManipulatorPSMSnake)".into(),
            );
    }
    Ok(DvrkFile {
        convention: conv.unwrap_or(Convention::Modified),
        links: out,
        base_offset,
        tooltip,
        notes,
    })
}

fn convention(doc: &Doc<'_>, v: &Value<'_>, element: &str) -> Result<Convention, ImportError> {
    let s = doc.string(v, element)?;
    match s.to_ascii_uppercase().as_str() {
        "MODIFIED" => Ok(Convention::Modified),
        "STANDARD" => Ok(Convention::Standard),
        "HAYATI" => Err(doc.err(v.range(), element, "the Hayati convention is not supported")),
        _ => Err(doc.err(
            v.range(),
            element,
            format!("unknown convention {s:?}; expected \"modified\" or \"standard\""),
        )),
    }
}

fn link(doc: &Doc<'_>, obj: &Object<'_>, el: &str) -> Result<Link, ImportError> {
    doc.check_keys(obj, el, LINK_KEYS)?;
    let num = |key: &str| -> Result<Option<f64>, ImportError> {
        get(obj, key)
            .map(|p| doc.number(&p.value, &join(el, key)))
            .transpose()
    };
    let raw_name = match get(obj, "name") {
        Some(p) => doc.string(&p.value, &join(el, "name"))?,
        None => String::new(),
    };
    let prismatic = match get(obj, "type") {
        None => false,
        Some(p) => {
            let t = doc.string(&p.value, &join(el, "type"))?;
            match t.to_ascii_uppercase().as_str() {
                "REVOLUTE" | "HINGE" => false,
                "PRISMATIC" | "SLIDER" => true,
                "UNIVERSAL" | "BALLSOCKET" => {
                    return Err(doc.err(
                        p.value.range(),
                        &join(el, "type"),
                        format!("joint type {t:?} is not supported (cisst's DH links do not move it either)"),
                    ));
                }
                _ => {
                    return Err(doc.err(
                        p.value.range(),
                        &join(el, "type"),
                        format!("unknown joint type {t:?}; expected \"revolute\" or \"prismatic\""),
                    ));
                }
            }
        }
    };
    let active = match get(obj, "mode") {
        None => true,
        Some(p) => {
            let m = doc.string(&p.value, &join(el, "mode"))?;
            match m.to_ascii_uppercase().as_str() {
                "ACTIVE" => true,
                "PASSIVE" => false,
                _ => {
                    return Err(doc.err(
                        p.value.range(),
                        &join(el, "mode"),
                        format!("unknown joint mode {m:?}; expected \"active\" or \"passive\""),
                    ));
                }
            }
        }
    };
    let mass = if MASS_KEYS.iter().any(|k| get(obj, k).is_some()) {
        let z = |k: &str, default: f64| num(k).map(|x| x.unwrap_or(default));
        let moments = [z("Ixx", 0.0)?, z("Iyy", 0.0)?, z("Izz", 0.0)?];
        if let Some(i) = moments.iter().position(|m| *m < 0.0) {
            let key = ["Ixx", "Iyy", "Izz"][i];
            let p = get(obj, key).map_or(obj.range, |p| p.range);
            return Err(doc.err(
                p,
                &join(el, key),
                "principal moments of inertia must be >= 0",
            ));
        }
        let axes = [
            [z("x1", 1.0)?, z("x2", 0.0)?, z("x3", 0.0)?],
            [z("y1", 0.0)?, z("y2", 1.0)?, z("y3", 0.0)?],
            [z("z1", 0.0)?, z("z2", 0.0)?, z("z3", 1.0)?],
        ];
        if super::inertia::principal_axes(&axes).is_none() {
            let p = get(obj, "x1").map_or(obj.range, |p| p.range);
            return Err(doc.err(
                p,
                &join(el, "x1"),
                format!(
                    "the principal axes (x1 x2 x3), (y1 y2 y3), (z1 z2 z3) = {}, {}, {} are not a right-handed orthonormal frame (to {:e} after normalising)",
                    floats(&axes[0]),
                    floats(&axes[1]),
                    floats(&axes[2]),
                    super::inertia::AXES_TOL
                ),
            ));
        }
        Some(LinkMass {
            row: String::new(),
            mass: z("mass", 0.0)?,
            com: [z("cx", 0.0)?, z("cy", 0.0)?, z("cz", 0.0)?],
            moments,
            axes,
        })
    } else {
        None
    };
    Ok(Link {
        element: el.to_string(),
        range: obj.range,
        raw_name,
        prismatic,
        active,
        alpha: num("alpha")?.unwrap_or(0.0),
        a: num("A")?.unwrap_or(0.0),
        theta: num("theta")?.unwrap_or(0.0),
        d: num("D")?.unwrap_or(0.0),
        offset: num("offset")?.unwrap_or(0.0),
        qmin: num("qmin")?,
        qmax: num("qmax")?,
        ftmax: num("ftmax")?,
        mass,
    })
}

/// A 4x4 homogeneous transform as the dVRK reads it (cmnDataJSON<vctFrm4x4>): the rotation
/// is re-normalised through a unit quaternion, exactly as cisst does, so a `0.7071` of a tool
/// file becomes the rotation the dVRK uses. The bottom row must be `[0, 0, 0, 1]`.
fn frame(doc: &Doc<'_>, v: &Value<'_>, element: &str) -> Result<[[f64; 4]; 4], ImportError> {
    let m = doc.matrix(v, element, 4, 4)?;
    if m[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(doc.err(
            v.range(),
            &format!("{element}[3]"),
            "bottom row of a homogeneous transform must be [0, 0, 0, 1]",
        ));
    }
    let mut t = [[0.0; 4]; 4];
    for (i, row) in m.iter().enumerate() {
        t[i].copy_from_slice(row);
    }
    let r = [
        [t[0][0], t[0][1], t[0][2]],
        [t[1][0], t[1][1], t[1][2]],
        [t[2][0], t[2][1], t[2][2]],
    ];
    let n = super::cisst::normalized_rotation(&r).ok_or_else(|| {
        doc.err(
            v.range(),
            element,
            "the rotation part is degenerate (not near a rotation)",
        )
    })?;
    for i in 0..3 {
        t[i][..3].copy_from_slice(&n[i]);
    }
    Ok(t)
}
