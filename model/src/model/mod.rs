//! The validated kinematic model: the second stage, shared by the runtime evaluator and the
//! code emitter.
//!
//! Building a [`Model`] checks everything a spec can get wrong and derives what the spec left
//! out: a spec with DH rows only gets its screws and home poses from the DH table at q = 0;
//! every DH row that is not a declared PoE frame becomes a derived frame.

mod assemble;
mod builder;
mod dh_rows;
mod frames;
mod joints;
mod screws;

use std::path::Path;

use nalgebra::{Matrix4, Vector3};

use crate::angle::Angle;
pub use crate::error::{Location, SpecError, SpecErrorKind};
use crate::spec;
pub use crate::spec::{DhConvention, DhKind, JointKind};
use crate::validate;
use builder::Builder;
pub(crate) use builder::names_of;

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
