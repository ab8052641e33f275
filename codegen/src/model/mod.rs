//! The validated kinematic model: the second stage, shared by the runtime evaluator and the
//! code emitter.
//!
//! Building a [`Model`] checks everything a spec can get wrong and derives what the spec left
//! out: a spec with DH rows only gets its screws and home poses from the DH table at q = 0;
//! every DH row that is not a declared PoE frame becomes a derived frame.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Matrix4, Vector3};
use toml::Spanned;

use crate::angle::Angle;
use crate::dh;
pub use crate::error::{Location, SpecError, SpecErrorKind};
use crate::se3;
use crate::spec::{self, RawAngle, RawDrive, RawSpec};
pub use crate::spec::{DhConvention, DhKind, JointKind};
use crate::validate;

/// Tolerance on `|omega| = 1`, `omega · v = 0` (revolute), `|omega| = 0` and `|v| = 1`
/// (prismatic). Spec values are decimals of exact unit vectors, so 1e-9 admits 9+ digit input
/// while rejecting any real modelling error. Values within it are used as written, except the
/// omega of a prismatic screw, which is stored as exactly zero.
pub const AXIS_TOL: f64 = 1e-9;
/// Tolerance on `R^T R = I` and `det R = 1` for home poses and fixed transforms.
pub const SE3_TOL: f64 = 1e-9;

/// A joint: one entry of the joint vector q.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name from the spec.
    pub name: String,
    /// Revolute (rad) or prismatic (m).
    pub kind: JointKind,
    /// Lower limit (rad or m); `-inf` for a continuous joint.
    pub lower: f64,
    /// Upper limit (rad or m); `+inf` for a continuous joint.
    pub upper: f64,
    /// Velocity limit (rad/s or m/s), if given.
    pub velocity: Option<f64>,
}

impl Joint {
    /// Whether this is a continuous joint: revolute without limits (`lower = -inf`,
    /// `upper = +inf`). Sampling (`poekin check`, IK restarts) draws its values from
    /// [-pi, pi]; IK treats it as unbounded.
    pub fn is_continuous(&self) -> bool {
        self.kind == JointKind::Revolute
            && self.lower == f64::NEG_INFINITY
            && self.upper == f64::INFINITY
    }
}

/// One term of a coupling: `gain * q[joint]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gain {
    /// Index into [`Model::joints`].
    pub joint: usize,
    /// Dimensionless gain.
    pub gain: f64,
}

/// Where a screw or frame came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// Written in the spec's `[[screws]]` / `[[frames]]`.
    Spec,
    /// Derived from the DH table at q = 0.
    Dh,
}

/// A space-frame screw axis `S = [omega; v]` in the home configuration (every theta = 0),
/// driven by
/// `theta = sum(gain * q[joint]) + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Screw {
    /// Name (the DH row it belongs to, when there is one).
    pub name: String,
    /// Revolute (`|omega| = 1`) or prismatic (`omega = 0`, `|v| = 1`).
    pub kind: JointKind,
    /// Angular part, space frame.
    pub omega: Vector3<f64>,
    /// Linear part (m), space frame.
    pub v: Vector3<f64>,
    /// Coupling to the joints (at least one term).
    pub drive: Vec<Gain>,
    /// Constant added to theta (rad or m).
    pub offset: f64,
    /// Spec or DH.
    pub origin: Origin,
}

/// An output frame: `T(q) = prod_{i in path} exp([S_i] theta_i) * home`.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Name from the spec (or of the DH row).
    pub name: String,
    /// Parent frame in the tree (`None`: the base).
    pub parent: Option<usize>,
    /// Indices into [`Model::screws`] from the base to this frame, base side first.
    pub path: Vec<usize>,
    /// Home pose M in the space (base) frame at theta = 0.
    pub home: Matrix4<f64>,
    /// Spec or DH.
    pub origin: Origin,
}

/// A validated DH row. The joint offset is folded into `theta` (revolute) or `d` (prismatic).
#[derive(Debug, Clone, PartialEq)]
pub struct DhRow {
    /// Frame name of the row.
    pub name: String,
    /// Parent row (`None`: the base).
    pub parent: Option<usize>,
    /// Revolute, prismatic or fixed.
    pub kind: DhKind,
    /// a (m).
    pub a: f64,
    /// alpha (rad).
    pub alpha: Angle,
    /// d (m), including the prismatic offset.
    pub d: f64,
    /// theta (rad), including the revolute offset.
    pub theta: Angle,
    /// Joint gains (empty for fixed rows).
    pub drive: Vec<Gain>,
    /// A constant transform replacing the DH parameters: the whole row (fixed rows), or the
    /// origin of a URDF-shaped jointed row, which then moves about/along `axis`.
    pub transform: Option<Matrix4<f64>>,
    /// URDF-shaped jointed rows: the unit joint axis in the row's own frame
    /// (see [`crate::origin`]).
    pub axis: Option<Vector3<f64>>,
}

/// The DH model of the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Dh {
    /// Modified or standard.
    pub convention: DhConvention,
    /// Rows in spec order.
    pub rows: Vec<DhRow>,
}

impl Dh {
    /// Index of the row named `name`.
    pub fn row_index(&self, name: &str) -> Option<usize> {
        self.rows.iter().position(|r| r.name == name)
    }

    /// Rows from the base to `row`, base side first.
    pub fn chain(&self, row: usize) -> Vec<usize> {
        let mut chain = vec![row];
        let mut r = row;
        while let Some(p) = self.rows[r].parent {
            chain.push(p);
            r = p;
        }
        chain.reverse();
        chain
    }
}

/// A validated robot model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Robot name (an identifier).
    pub robot: String,
    /// Free text from the spec.
    pub description: Option<String>,
    /// The spec file name as given.
    pub file: String,
    /// Joints in joint-vector order.
    pub joints: Vec<Joint>,
    /// Screws: the spec's, then the ones derived from DH rows.
    pub screws: Vec<Screw>,
    /// Frames: the spec's, then the ones derived from DH rows.
    pub frames: Vec<Frame>,
    /// Index of the default frame.
    pub default_frame: usize,
    /// DH model, if the spec has one.
    pub dh: Option<Dh>,
    /// Inertial and actuator data, if the spec has a `[dynamics]` section.
    pub dynamics: Option<crate::dynamics_spec::Dynamics>,
}

impl Model {
    /// Reads and validates a spec file (at most [`validate::MAX_SPEC_BYTES`] of UTF-8).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Model, SpecError> {
        let path = path.as_ref();
        let source = validate::read_spec(path)?;
        Model::from_source(&source, &path.display().to_string())
    }

    /// Validates spec text; `file` names it in error messages. A leading UTF-8 byte-order mark
    /// is ignored; text beyond [`validate::MAX_SPEC_BYTES`] is refused.
    pub fn from_source(source: &str, file: &str) -> Result<Model, SpecError> {
        let source = validate::source_text(source, file)?;
        let raw = spec::parse(source, file)?;
        Builder { file, source }.build(raw)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Index of the frame named `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Comma-separated frame names, for messages.
    pub fn frame_names(&self) -> String {
        self.frames
            .iter()
            .map(|f| f.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

struct Builder<'a> {
    file: &'a str,
    source: &'a str,
}

type Res<T> = Result<T, SpecError>;

fn names_of<'n>(it: impl Iterator<Item = &'n str>) -> String {
    let v: Vec<&str> = it.collect();
    if v.is_empty() {
        "(none)".into()
    } else {
        v.join(", ")
    }
}

/// A drive as it would be written: `{ yaw = 1, jaw = -0.5 }`.
fn drive_text(drive: &[Gain], joints: &[Joint]) -> String {
    let terms: Vec<String> = drive
        .iter()
        .map(|g| {
            let name = joints.get(g.joint).map_or("?", |j| j.name.as_str());
            format!("{name} = {}", g.gain)
        })
        .collect();
    format!("{{ {} }}", terms.join(", "))
}

impl Builder<'_> {
    fn err<T>(
        &self,
        field: impl Into<String>,
        span: Option<std::ops::Range<usize>>,
        kind: SpecErrorKind,
    ) -> Res<T> {
        Err(SpecError {
            file: self.file.to_string(),
            field: field.into(),
            location: span.map(|s| Location::of_offset(self.source, s.start)),
            kind,
        })
    }

    fn name(&self, field: &str, n: &Spanned<String>) -> Res<String> {
        match validate::name_problem(n.get_ref()) {
            Some(kind) => self.err(field, Some(n.span()), kind),
            None => Ok(n.get_ref().clone()),
        }
    }

    /// A number of the spec: finite and within [`validate::MAX_MAGNITUDE`].
    fn finite(&self, field: &str, span: std::ops::Range<usize>, x: f64) -> Res<f64> {
        match validate::number_problem(x) {
            Some(kind) => self.err(field, Some(span), kind),
            None => Ok(x),
        }
    }

    /// A count of the spec within its limit.
    fn limit(&self, field: &str, what: &str, n: usize, max: usize, constant: &str) -> Res<()> {
        validate::count(what, n, max, constant)
            .or_else(|m| self.err(field, None, SpecErrorKind::Limit(m)))
    }

    fn angle(&self, field: &str, a: &Option<Spanned<RawAngle>>, allow_expr: bool) -> Res<Angle> {
        let Some(a) = a else { return Ok(Angle::ZERO) };
        match a.get_ref() {
            RawAngle::Number(x) => Ok(Angle::from_rad(self.finite(field, a.span(), *x)?)),
            RawAngle::Expr(e) if allow_expr => {
                let angle = Angle::parse(e)
                    .or_else(|m| self.err(field, Some(a.span()), SpecErrorKind::Invalid(m)))?;
                self.finite(field, a.span(), angle.rad)?;
                Ok(angle)
            }
            RawAngle::Expr(e) => self.err(
                field,
                Some(a.span()),
                SpecErrorKind::Invalid(format!("a length (m) must be a number, found {e:?}")),
            ),
        }
    }

    fn matrix(&self, field: &str, m: &Spanned<[[f64; 4]; 4]>) -> Res<Matrix4<f64>> {
        let r = m.get_ref();
        for (i, row) in r.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                self.finite(&format!("{field}[{i}][{j}]"), m.span(), *x)?;
            }
        }
        let t = Matrix4::from_fn(|i, j| r[i][j]);
        se3::check_se3(&t, SE3_TOL)
            .or_else(|e| self.err(field, Some(m.span()), SpecErrorKind::NotSe3(e)))?;
        Ok(t)
    }

    /// Checks a drive (`{ joint = gain, … }`) of an axis of kind `kind`. Entries are checked in
    /// the order they are written; errors point at the joint name or at the gain.
    fn drive(
        &self,
        field: &str,
        d: &Spanned<RawDrive>,
        joints: &[Joint],
        kind: JointKind,
    ) -> Res<Vec<Gain>> {
        if d.get_ref().is_empty() {
            return self.err(
                field,
                Some(d.span()),
                SpecErrorKind::Invalid(
                    "must name at least one joint with its gain, e.g. { yaw = 1 }".into(),
                ),
            );
        }
        validate::count(
            "joints in one drive",
            d.get_ref().len(),
            validate::MAX_DRIVE_TERMS,
            "MAX_DRIVE_TERMS",
        )
        .or_else(|m| self.err(field, Some(d.span()), SpecErrorKind::Limit(m)))?;
        let mut out = Vec::new();
        for (name, gain) in spec::drive_entries(d.get_ref()) {
            let entry = format!("{field}.{}", spec::key_segment(name.get_ref()));
            let Some(joint) = joints.iter().position(|j| &j.name == name.get_ref()) else {
                return self.err(
                    entry,
                    Some(name.span()),
                    SpecErrorKind::Unknown {
                        what: "joint",
                        name: name.get_ref().clone(),
                        known: names_of(joints.iter().map(|j| j.name.as_str())),
                    },
                );
            };
            let g = self.finite(&entry, gain.span(), *gain.get_ref())?;
            if g == 0.0 {
                return self.err(
                    entry,
                    Some(gain.span()),
                    SpecErrorKind::Invalid(
                        "gain 0: remove the joint from the drive instead".into(),
                    ),
                );
            }
            if g.abs() < validate::MIN_GAIN {
                return self.err(
                    entry,
                    Some(gain.span()),
                    SpecErrorKind::Limit(format!(
                        "|gain| = {:e} is below {:e} (MIN_GAIN): the joint would have to move \
                         by more than MAX_MAGNITUDE per unit of the axis",
                        g.abs(),
                        validate::MIN_GAIN
                    )),
                );
            }
            if joints[joint].kind != kind {
                return self.err(
                    entry,
                    Some(name.span()),
                    SpecErrorKind::Invalid(format!(
                        "joint {:?} is {} and cannot drive a {} axis",
                        joints[joint].name,
                        joints[joint].kind.as_str(),
                        kind.as_str()
                    )),
                );
            }
            out.push(Gain { joint, gain: g });
        }
        out.sort_by_key(|g| g.joint);
        Ok(out)
    }

    fn build(&self, raw: RawSpec) -> Res<Model> {
        if *raw.format_version.get_ref() != spec::FORMAT_VERSION {
            return self.err(
                "format_version",
                Some(raw.format_version.span()),
                SpecErrorKind::FormatVersion {
                    found: *raw.format_version.get_ref(),
                    supported: spec::FORMAT_VERSION,
                },
            );
        }
        let robot = self.name("robot", &raw.robot)?;
        if let Some(kind) = validate::robot_name_problem(&robot) {
            return self.err("robot", Some(raw.robot.span()), kind);
        }
        // Counts first: everything after is at worst quadratic in them.
        self.limit(
            "joints",
            "joints",
            raw.joints.len(),
            validate::MAX_JOINTS,
            "MAX_JOINTS",
        )?;
        self.limit(
            "screws",
            "screws",
            raw.screws.len(),
            validate::MAX_SCREWS,
            "MAX_SCREWS",
        )?;
        self.limit(
            "frames",
            "frames",
            raw.frames.len(),
            validate::MAX_FRAMES,
            "MAX_FRAMES",
        )?;
        if let Some(dh) = &raw.dh {
            let n = dh.rows.len();
            self.limit(
                "dh.rows",
                "DH rows",
                n,
                validate::MAX_DH_ROWS,
                "MAX_DH_ROWS",
            )?;
        }
        let joints = self.joints(&raw)?;
        let mut screws = self.screws(&raw, &joints)?;
        let mut frames = self.frames(&raw, &screws)?;
        let dh = match &raw.dh {
            Some(d) => Some(self.dh(d, &joints, &mut screws, &mut frames)?),
            None => None,
        };
        self.limit(
            "frames",
            "frames with those derived from DH rows",
            frames.len(),
            validate::MAX_FRAMES,
            "MAX_FRAMES",
        )?;
        self.limit(
            "screws",
            "screws with those derived from DH rows",
            screws.len(),
            validate::MAX_SCREWS,
            "MAX_SCREWS",
        )?;
        self.generated_names(&raw, &joints, &frames)?;
        if frames.is_empty() {
            return self.err(
                "frames",
                None,
                SpecErrorKind::Invalid(
                    "the spec defines no output frame: give [[frames]] or [dh] rows".into(),
                ),
            );
        }
        let default_frame = match &raw.default_frame {
            Some(n) => match frames.iter().position(|f| &f.name == n.get_ref()) {
                Some(i) => i,
                None => {
                    return self.err(
                        "default_frame",
                        Some(n.span()),
                        SpecErrorKind::Unknown {
                            what: "frame",
                            name: n.get_ref().clone(),
                            known: names_of(frames.iter().map(|f| f.name.as_str())),
                        },
                    );
                }
            },
            None if frames.len() == 1 => 0,
            None => {
                return self.err(
                    "default_frame",
                    None,
                    SpecErrorKind::Invalid(format!(
                        "required when the spec has more than one frame ({} frames)",
                        frames.len()
                    )),
                );
            }
        };
        let dynamics = match &raw.dynamics {
            Some(d) => Some(crate::dynamics_spec::build(
                d,
                self.file,
                self.source,
                &joints,
                &screws,
                &frames,
            )?),
            None => None,
        };
        Ok(Model {
            robot,
            description: raw.description,
            file: self.file.to_string(),
            joints,
            screws,
            frames,
            default_frame,
            dh,
            dynamics,
        })
    }

    /// Names that would collide in generated code: joints differing only in case (both
    /// become `q_<name>`), frames whose functions share a name (with each other or with a
    /// dispatcher). Checked here so that `check` refuses what `gen` could not emit.
    fn generated_names(&self, raw: &RawSpec, joints: &[Joint], frames: &[Frame]) -> Res<()> {
        if let Some(c) = validate::case_clash(joints.iter().map(|j| j.name.as_str())) {
            let first = c.first.unwrap_or_default();
            return self.err(
                format!("joints[{}].name", c.second),
                Some(raw.joints[c.second].name.span()),
                SpecErrorKind::Invalid(format!(
                    "joint names {:?} (joints[{first}]) and {:?} differ only in case: both become \
                     the variable `q_{}` in generated code",
                    joints[first].name, joints[c.second].name, c.ident
                )),
            );
        }
        let Some(c) = validate::function_clash(frames.iter().map(|f| f.name.as_str())) else {
            return Ok(());
        };
        // Where a frame is written: its [[frames]] entry, or the DH row it is derived from.
        let place = |k: usize| -> (String, Option<std::ops::Range<usize>>) {
            if let Some(f) = raw
                .frames
                .get(k)
                .filter(|_| frames[k].origin == Origin::Spec)
            {
                return (format!("frames[{k}].name"), Some(f.name.span()));
            }
            let rows = raw.dh.as_ref().map_or(&[][..], |d| &d.rows[..]);
            match rows
                .iter()
                .position(|r| r.name.get_ref() == &frames[k].name)
            {
                Some(i) => (format!("dh.rows[{i}].name"), Some(rows[i].name.span())),
                None => (String::new(), None),
            }
        };
        let (field, span) = place(c.second);
        let b = &frames[c.second].name;
        let message = match c.first {
            Some(first) => format!(
                "frames {:?} ({}) and {b:?} both generate the function `{}`; rename one",
                frames[first].name,
                place(first).0.trim_end_matches(".name"),
                c.ident
            ),
            None => format!(
                "frame {b:?} would generate the function `{}`, the name of the generated \
                 dispatcher over all frames; rename the frame",
                c.ident
            ),
        };
        self.err(field, span, SpecErrorKind::Invalid(message))
    }

    fn joints(&self, raw: &RawSpec) -> Res<Vec<Joint>> {
        let mut joints: Vec<Joint> = Vec::new();
        for (i, j) in raw.joints.iter().enumerate() {
            let f = format!("joints[{i}]");
            let name = self.name(&format!("{f}.name"), &j.name)?;
            if let Some(k) = joints.iter().position(|o| o.name == name) {
                return self.err(
                    format!("{f}.name"),
                    Some(j.name.span()),
                    SpecErrorKind::Duplicate {
                        what: "joint",
                        name,
                        first: format!("joints[{k}]"),
                    },
                );
            }
            let (kind, lower, upper) = self.limits(&f, j)?;
            if lower >= upper {
                return self.err(
                    format!("{f}.lower"),
                    j.lower.as_ref().map(|l| l.span()),
                    SpecErrorKind::LimitOrder { lower, upper },
                );
            }
            let velocity = match &j.velocity {
                Some(v) => {
                    let x = self.finite(&format!("{f}.velocity"), v.span(), *v.get_ref())?;
                    if x <= 0.0 {
                        return self.err(
                            format!("{f}.velocity"),
                            Some(v.span()),
                            SpecErrorKind::Invalid(format!(
                                "velocity limit must be positive, found {x}"
                            )),
                        );
                    }
                    Some(x)
                }
                None => None,
            };
            joints.push(Joint {
                name,
                kind,
                lower,
                upper,
                velocity,
            });
        }
        if joints.is_empty() {
            return self.err(
                "joints",
                None,
                SpecErrorKind::Invalid("the spec defines no joints".into()),
            );
        }
        Ok(joints)
    }

    /// Kind and limits of `[[joints]]` entry `f`: a continuous joint is revolute with infinite
    /// limits and must not give any; the others need both (rad, angle expressions allowed, or m).
    fn limits(&self, f: &str, j: &spec::RawJoint) -> Res<(JointKind, f64, f64)> {
        let (kind, continuous) = match *j.kind.get_ref() {
            spec::RawJointKind::Revolute => (JointKind::Revolute, false),
            spec::RawJointKind::Continuous => (JointKind::Revolute, true),
            spec::RawJointKind::Prismatic => (JointKind::Prismatic, false),
        };
        if continuous {
            if let Some((key, l)) = [("lower", &j.lower), ("upper", &j.upper)]
                .into_iter()
                .find_map(|(k, l)| l.as_ref().map(|l| (k, l)))
            {
                return self.err(
                    format!("{f}.{key}"),
                    Some(l.span()),
                    SpecErrorKind::Invalid(
                        "a continuous joint has no limits: remove lower and upper, or make it revolute".into(),
                    ),
                );
            }
            return Ok((kind, f64::NEG_INFINITY, f64::INFINITY));
        }
        for (key, l) in [("lower", &j.lower), ("upper", &j.upper)] {
            if l.is_none() {
                return self.err(
                    format!("{f}.{key}"),
                    Some(j.name.span()),
                    SpecErrorKind::Parse(format!(
                        "missing field `{key}` (only continuous joints have no limits)"
                    )),
                );
            }
        }
        let revolute = kind == JointKind::Revolute;
        let lower = self.angle(&format!("{f}.lower"), &j.lower, revolute)?.rad;
        let upper = self.angle(&format!("{f}.upper"), &j.upper, revolute)?.rad;
        Ok((kind, lower, upper))
    }

    fn screws(&self, raw: &RawSpec, joints: &[Joint]) -> Res<Vec<Screw>> {
        let mut screws: Vec<Screw> = Vec::new();
        for (i, s) in raw.screws.iter().enumerate() {
            let f = format!("screws[{i}]");
            let name = self.name(&format!("{f}.name"), &s.name)?;
            if let Some(k) = screws.iter().position(|o| o.name == name) {
                return self.err(
                    format!("{f}.name"),
                    Some(s.name.span()),
                    SpecErrorKind::Duplicate {
                        what: "screw",
                        name,
                        first: format!("screws[{k}]"),
                    },
                );
            }
            for (field, val) in [("omega", &s.omega), ("v", &s.v)] {
                for (k, x) in val.get_ref().iter().enumerate() {
                    self.finite(&format!("{f}.{field}[{k}]"), x.span(), *x.get_ref())?;
                }
            }
            let mut omega = Vector3::from_fn(|k, _| *s.omega.get_ref()[k].get_ref());
            let v = Vector3::from_fn(|k, _| *s.v.get_ref()[k].get_ref());
            let kind = *s.kind.get_ref();
            match kind {
                JointKind::Revolute => {
                    let n = omega.norm();
                    if (n - 1.0).abs() > AXIS_TOL {
                        return self.err(format!("{f}.omega"), Some(s.omega.span()), SpecErrorKind::BadScrew(format!("revolute screw axis must be a unit vector: |omega| = {n} (tolerance {AXIS_TOL:e})")));
                    }
                    let dot = omega.dot(&v);
                    if dot.abs() > AXIS_TOL {
                        return self.err(format!("{f}.v"), Some(s.v.span()), SpecErrorKind::BadScrew(format!("revolute screw must have zero pitch: omega . v = {dot:e} (tolerance {AXIS_TOL:e}); v = -omega x p for a point p on the axis")));
                    }
                }
                JointKind::Prismatic => {
                    if omega.norm() > AXIS_TOL {
                        return self.err(
                            format!("{f}.omega"),
                            Some(s.omega.span()),
                            SpecErrorKind::BadScrew(format!(
                                "prismatic screw must have omega = 0, found |omega| = {}",
                                omega.norm()
                            )),
                        );
                    }
                    // Within the tolerance omega is zero: store it so, since the evaluators
                    // (se3::exp_screw) tell a translation from a rotation by omega == 0.
                    omega = Vector3::zeros();
                    let n = v.norm();
                    if (n - 1.0).abs() > AXIS_TOL {
                        return self.err(format!("{f}.v"), Some(s.v.span()), SpecErrorKind::BadScrew(format!("prismatic screw direction must be a unit vector: |v| = {n} (tolerance {AXIS_TOL:e})")));
                    }
                }
            }
            let drive = self.drive(&format!("{f}.drive"), &s.drive, joints, kind)?;
            let offset = self
                .angle(
                    &format!("{f}.offset"),
                    &s.offset,
                    kind == JointKind::Revolute,
                )?
                .rad;
            screws.push(Screw {
                name,
                kind,
                omega,
                v,
                drive,
                offset,
                origin: Origin::Spec,
            });
        }
        Ok(screws)
    }

    fn frames(&self, raw: &RawSpec, screws: &[Screw]) -> Res<Vec<Frame>> {
        let mut index: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, fr) in raw.frames.iter().enumerate() {
            let name = self.name(&format!("frames[{i}].name"), &fr.name)?;
            if name == "base" {
                return self.err(
                    format!("frames[{i}].name"),
                    Some(fr.name.span()),
                    SpecErrorKind::Invalid(
                        "\"base\" is the space frame and cannot be redefined".into(),
                    ),
                );
            }
            if let Some(&k) = index.get(fr.name.get_ref().as_str()) {
                return self.err(
                    format!("frames[{i}].name"),
                    Some(fr.name.span()),
                    SpecErrorKind::Duplicate {
                        what: "frame",
                        name,
                        first: format!("frames[{k}]"),
                    },
                );
            }
            index.insert(fr.name.get_ref(), i);
        }
        let known = || {
            names_of(
                std::iter::once("base").chain(raw.frames.iter().map(|f| f.name.get_ref().as_str())),
            )
        };
        let mut parents = Vec::new();
        for (i, fr) in raw.frames.iter().enumerate() {
            let p = match &fr.parent {
                None => None,
                Some(p) if p.get_ref() == "base" => None,
                Some(p) => match index.get(p.get_ref().as_str()) {
                    Some(&k) => Some(k),
                    None => {
                        return self.err(
                            format!("frames[{i}].parent"),
                            Some(p.span()),
                            SpecErrorKind::Unknown {
                                what: "parent frame",
                                name: p.get_ref().clone(),
                                known: known(),
                            },
                        );
                    }
                },
            };
            parents.push(p);
        }
        if let Some((i, seen)) = validate::find_cycle(&parents) {
            let cycle = seen
                .iter()
                .map(|&k| raw.frames[k].name.get_ref().as_str())
                .collect::<Vec<_>>()
                .join(" -> ");
            let span = raw.frames[i].parent.as_ref().map(|s| s.span());
            return self.err(
                format!("frames[{i}].parent"),
                span,
                SpecErrorKind::Cycle(cycle),
            );
        }
        // Every frame's own screws, resolved before any path is composed from them.
        let mut own: Vec<Vec<usize>> = Vec::new();
        for (i, fr) in raw.frames.iter().enumerate() {
            let mut list = Vec::new();
            for (j, name) in fr.screws.get_ref().iter().enumerate() {
                match screws.iter().position(|s| &s.name == name.get_ref()) {
                    Some(k) => list.push(k),
                    None => {
                        return self.err(
                            format!("frames[{i}].screws[{j}]"),
                            Some(name.span()),
                            SpecErrorKind::Unknown {
                                what: "screw",
                                name: name.get_ref().clone(),
                                known: names_of(screws.iter().map(|s| s.name.as_str())),
                            },
                        );
                    }
                }
            }
            own.push(list);
        }
        let mut frames = Vec::new();
        for (i, fr) in raw.frames.iter().enumerate() {
            let f = format!("frames[{i}]");
            // Ancestors first (the parent chain is acyclic, checked above).
            let mut chain = vec![i];
            let mut cur = i;
            while let Some(p) = parents[cur] {
                chain.push(p);
                cur = p;
            }
            let path: Vec<usize> = chain
                .iter()
                .rev()
                .flat_map(|&k| own[k].iter().copied())
                .collect();
            // A screw repeated on the path is reported at its second occurrence, by the frame
            // whose own list holds it (an ancestor's repeat is reported by that ancestor).
            let inherited = path.len() - own[i].len();
            let mut on_path: std::collections::HashSet<usize> =
                path[..inherited].iter().copied().collect();
            for (j, &s) in own[i].iter().enumerate() {
                if !on_path.insert(s) {
                    return self.err(
                        format!("{f}.screws[{j}]"),
                        fr.screws.get_ref().get(j).map(|n| n.span()),
                        SpecErrorKind::Invalid(format!(
                            "screw {:?} appears twice on the path from the base to frame {:?}",
                            screws[s].name,
                            fr.name.get_ref()
                        )),
                    );
                }
            }
            let home = self.matrix(&format!("{f}.home"), &fr.home)?;
            frames.push(Frame {
                name: fr.name.get_ref().clone(),
                parent: parents[i],
                path,
                home,
                origin: Origin::Spec,
            });
        }
        Ok(frames)
    }

    fn dh(
        &self,
        raw: &spec::RawDh,
        joints: &[Joint],
        screws: &mut Vec<Screw>,
        frames: &mut Vec<Frame>,
    ) -> Res<Dh> {
        // The convention only matters for rows given by DH parameters.
        let dh_shaped =
            |r: &spec::RawDhRow| r.origin.is_none() && r.axis.is_none() && r.transform.is_none();
        let conv = match (&raw.convention, raw.rows.iter().position(dh_shaped)) {
            (Some(c), _) => *c.get_ref(),
            (None, None) => DhConvention::Modified,
            (None, Some(i)) => {
                return self.err(
                    "dh.convention",
                    Some(raw.rows[i].name.span()),
                    SpecErrorKind::Invalid(format!(
                        "required because dh.rows[{i}] gives DH parameters: convention = \"modified\" or \"standard\""
                    )),
                );
            }
        };
        let mut rows: Vec<DhRow> = Vec::new();
        let mut parent_names = Vec::new();
        for (i, r) in raw.rows.iter().enumerate() {
            let f = format!("dh.rows[{i}]");
            let name = self.name(&format!("{f}.name"), &r.name)?;
            if name == "base" {
                return self.err(
                    format!("{f}.name"),
                    Some(r.name.span()),
                    SpecErrorKind::Invalid(
                        "\"base\" is the space frame and cannot be redefined".into(),
                    ),
                );
            }
            if let Some(k) = rows.iter().position(|o| o.name == name) {
                return self.err(
                    format!("{f}.name"),
                    Some(r.name.span()),
                    SpecErrorKind::Duplicate {
                        what: "DH row",
                        name,
                        first: format!("dh.rows[{k}]"),
                    },
                );
            }
            let kind = *r.kind.get_ref();
            let drive = match (kind, &r.drive) {
                (DhKind::Fixed, Some(d)) => {
                    return self.err(
                        format!("{f}.drive"),
                        Some(d.span()),
                        SpecErrorKind::Invalid("a fixed row has no drive".into()),
                    );
                }
                (DhKind::Fixed, None) => Vec::new(),
                (k, None) => {
                    return self.err(
                        format!("{f}.drive"),
                        Some(r.kind.span()),
                        SpecErrorKind::Invalid(format!(
                            "a {} row needs a drive, e.g. drive = {{ yaw = 1 }} (kind = \"fixed\" for a row without a joint)",
                            if k == DhKind::Prismatic { "prismatic" } else { "revolute" }
                        )),
                    );
                }
                (k, Some(d)) => {
                    let jk = if k == DhKind::Prismatic {
                        JointKind::Prismatic
                    } else {
                        JointKind::Revolute
                    };
                    self.drive(&format!("{f}.drive"), d, joints, jk)?
                }
            };
            let urdf = crate::origin::urdf_row(r, kind, AXIS_TOL).or_else(|e| {
                self.err(
                    format!("{f}.{}", e.field),
                    e.span,
                    SpecErrorKind::Invalid(e.message),
                )
            })?;
            let transform = match &r.transform {
                Some(t) => {
                    if kind != DhKind::Fixed {
                        return self.err(
                            format!("{f}.transform"),
                            Some(t.span()),
                            SpecErrorKind::Invalid("only fixed rows may give a transform".into()),
                        );
                    }
                    if r.a.is_some()
                        || r.alpha.is_some()
                        || r.d.is_some()
                        || r.theta.is_some()
                        || r.offset.is_some()
                    {
                        return self.err(format!("{f}.transform"), Some(t.span()), SpecErrorKind::Invalid("give either a transform or DH parameters (a, alpha, d, theta, offset), not both".into()));
                    }
                    Some(self.matrix(&format!("{f}.transform"), t)?)
                }
                None => None,
            };
            let a = match &r.a {
                Some(a) => self.finite(&format!("{f}.a"), a.span(), *a.get_ref())?,
                None => 0.0,
            };
            let d0 = match &r.d {
                Some(d) => self.finite(&format!("{f}.d"), d.span(), *d.get_ref())?,
                None => 0.0,
            };
            let alpha = self.angle(&format!("{f}.alpha"), &r.alpha, true)?;
            let theta0 = self.angle(&format!("{f}.theta"), &r.theta, true)?;
            let (theta, d) = match kind {
                DhKind::Prismatic => (
                    theta0,
                    d0 + self.angle(&format!("{f}.offset"), &r.offset, false)?.rad,
                ),
                _ => (
                    theta0.add(&self.angle(&format!("{f}.offset"), &r.offset, true)?),
                    d0,
                ),
            };
            parent_names.push(&r.parent);
            rows.push(DhRow {
                name,
                parent: None,
                kind,
                a,
                alpha,
                d,
                theta,
                drive,
                transform: urdf.as_ref().map(|u| u.origin).or(transform),
                axis: urdf.and_then(|u| u.axis),
            });
        }
        for (i, p) in parent_names.iter().enumerate() {
            if p.get_ref() == "base" {
                continue;
            }
            match rows.iter().position(|r| &r.name == p.get_ref()) {
                Some(k) => rows[i].parent = Some(k),
                None => {
                    return self.err(
                        format!("dh.rows[{i}].parent"),
                        Some(p.span()),
                        SpecErrorKind::Unknown {
                            what: "parent row",
                            name: p.get_ref().clone(),
                            known: names_of(
                                std::iter::once("base").chain(rows.iter().map(|r| r.name.as_str())),
                            ),
                        },
                    );
                }
            }
        }
        let row_parents: Vec<Option<usize>> = rows.iter().map(|r| r.parent).collect();
        if let Some((i, seen)) = validate::find_cycle(&row_parents) {
            let cycle = seen
                .iter()
                .map(|&k| rows[k].name.as_str())
                .collect::<Vec<_>>()
                .join(" -> ");
            return self.err(
                format!("dh.rows[{i}].parent"),
                Some(parent_names[i].span()),
                SpecErrorKind::Cycle(cycle),
            );
        }
        let dh = Dh {
            convention: conv,
            rows,
        };
        // World poses at q = 0 with exact right angles, then the implied screws and frames.
        let mut world = vec![Matrix4::identity(); dh.rows.len()];
        let mut done = vec![false; dh.rows.len()];
        for i in 0..dh.rows.len() {
            for &k in &dh.chain(i) {
                if !done[k] {
                    let parent = dh.rows[k].parent.map_or(Matrix4::identity(), |p| world[p]);
                    world[k] = parent * dh::row_transform(conv, &dh.rows[k], 0.0);
                    done[k] = true;
                    if world[k].iter().any(|x: &f64| !x.is_finite()) {
                        return self.err(
                            format!("dh.rows[{k}]"),
                            Some(raw.rows[k].name.span()),
                            SpecErrorKind::Invalid(
                                "the pose of this row at q = 0 overflows (not finite): lengths too large".into(),
                            ),
                        );
                    }
                }
            }
        }
        let mut row_screw = vec![None; dh.rows.len()];
        for (i, row) in dh.rows.iter().enumerate() {
            if row.kind == DhKind::Fixed {
                continue;
            }
            let parent = row.parent.map_or(Matrix4::identity(), |p| world[p]);
            let (z, p) = dh::row_axis(conv, row, &parent, &world[i]);
            let (omega, v) = dh::screw_of_axis(row.kind, &z, &p);
            let kind = if row.kind == DhKind::Prismatic {
                JointKind::Prismatic
            } else {
                JointKind::Revolute
            };
            let f = format!("dh.rows[{i}]");
            match screws.iter().position(|s| s.name == row.name) {
                Some(k) => {
                    // The declared screw of the same name stands for this row; `check` compares
                    // the two numerically, here only what must match exactly.
                    if screws[k].kind != kind {
                        return self.err(
                            format!("{f}.kind"),
                            Some(raw.rows[i].kind.span()),
                            SpecErrorKind::Invalid(format!(
                                "the DH row is {} but screws[{k}] of the same name {:?}, which \
                                 stands for it in the PoE model, is {}",
                                kind.as_str(),
                                row.name,
                                screws[k].kind.as_str()
                            )),
                        );
                    }
                    if screws[k].drive != row.drive {
                        let span = raw.rows[i].drive.as_ref().map(|d| d.span());
                        return self.err(
                            format!("{f}.drive"),
                            span,
                            SpecErrorKind::Invalid(format!(
                                "the DH row is driven by {} but screws[{k}] of the same name {:?}, \
                                 which stands for it in the PoE model, by {}",
                                drive_text(&row.drive, joints),
                                row.name,
                                drive_text(&screws[k].drive, joints)
                            )),
                        );
                    }
                    row_screw[i] = Some(k);
                }
                None => {
                    screws.push(Screw {
                        name: row.name.clone(),
                        kind,
                        omega,
                        v,
                        drive: row.drive.clone(),
                        offset: 0.0,
                        origin: Origin::Dh,
                    });
                    row_screw[i] = Some(screws.len() - 1);
                }
            }
        }
        let declared = frames.len();
        // (frame index, row index) of every derived frame.
        let mut derived = Vec::new();
        for (i, row) in dh.rows.iter().enumerate() {
            if frames[..declared].iter().any(|f| f.name == row.name) {
                continue;
            }
            let path = dh.chain(i).iter().filter_map(|&k| row_screw[k]).collect();
            derived.push((frames.len(), i));
            frames.push(Frame {
                name: row.name.clone(),
                parent: None,
                path,
                home: world[i],
                origin: Origin::Dh,
            });
        }
        // Parents once every frame exists: the frame named after the parent row (a row listed
        // after its child, or a declared frame, may be the parent).
        for (f, i) in derived {
            frames[f].parent = dh.rows[i]
                .parent
                .and_then(|p| frames.iter().position(|fr| fr.name == dh.rows[p].name));
        }
        Ok(dh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SLIDER: &str = r#"
format_version = 1
robot = "slider"
[[joints]]
name = "x"
kind = "prismatic"
lower = 0
upper = 1
[[screws]]
name = "x"
kind = "prismatic"
omega = [1e-10, 0, 0]
v = [0, 0, 1]
drive = { x = 1 }
[[frames]]
name = "tip"
screws = ["x"]
home = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
"#;

    #[test]
    fn prismatic_omega_within_tolerance_is_stored_as_zero() {
        let m = Model::from_source(SLIDER, "slider.toml").unwrap();
        // Kept as written, se3::exp_screw would have taken it for a rotation about a
        // 1e-10-long axis.
        assert_eq!(m.screws[0].omega, Vector3::zeros());
        let t = se3::exp_screw(&m.screws[0].omega, &m.screws[0].v, 0.5);
        assert_eq!(se3::rotation(&t), nalgebra::Matrix3::identity());
        assert_eq!(se3::translation(&t), Vector3::new(0.0, 0.0, 0.5));
        let e = Model::from_source(&SLIDER.replace("1e-10", "2e-9"), "slider.toml").unwrap_err();
        assert_eq!(e.field, "screws[0].omega");
    }
}
