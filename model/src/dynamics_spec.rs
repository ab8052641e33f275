//! The optional `[dynamics]` section of a spec: inertial and actuator data, as written
//! ([`RawDynamics`]) and validated ([`Dynamics`]).
//!
//! Bodies hang on output frames (declared or derived from DH rows) and joint terms (friction,
//! armature, spring) on screw axes, so a body on a dependent frame (a parallelogram link whose
//! angle is `-pitch`) or a term on a coupled coordinate (`qm7 - qm6`) is written like any other:
//! the frame's motion and the axis coordinate come from the kinematic model's drives, and the
//! runtime maps their forces back to the joints by virtual work.

use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};
use serde::Deserialize;
use toml::Spanned;

use crate::error::{Location, SpecError, SpecErrorKind};
use crate::model::{Frame, Gain, Joint, Screw, names_of};

/// Relative tolerance of the physical-consistency checks of an inertia tensor about its centre
/// of mass: eigenvalues `>= -INERTIA_TOL * trace` and each principal moment at most the sum of
/// the other two plus `INERTIA_TOL * trace`. It admits the rounding of a tensor converted from
/// the frame origin, not a real violation.
pub const INERTIA_TOL: f64 = 1e-9;

/// Smallest admitted `sigma_min / sigma_max` of a coupling matrix.
pub const COUPLING_RCOND: f64 = 1e-9;

/// `[dynamics]` as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDynamics {
    /// Gravitational acceleration in the base frame (m/s^2).
    pub gravity: Spanned<[Spanned<f64>; 3]>,
    /// Rigid bodies, each attached to an output frame.
    #[serde(default)]
    pub bodies: Vec<RawBody>,
    /// Joint terms, each on a screw axis.
    #[serde(default)]
    pub axes: Vec<RawAxis>,
    /// Map from the joint vector to measured (actuator/controller) coordinates.
    #[serde(default)]
    pub coupling: Option<RawCoupling>,
}

/// Where a body's inertia tensor is taken about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InertiaAbout {
    /// About the centre of mass, axes parallel to the frame's.
    Com,
    /// About the frame origin, in the frame's axes.
    Origin,
}

/// A symmetric 3x3 tensor by its six entries (kg m^2).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInertia {
    /// `I_xx`.
    pub xx: Spanned<f64>,
    /// `I_yy`.
    pub yy: Spanned<f64>,
    /// `I_zz`.
    pub zz: Spanned<f64>,
    /// `I_xy` (default 0).
    #[serde(default)]
    pub xy: Option<Spanned<f64>>,
    /// `I_xz` (default 0).
    #[serde(default)]
    pub xz: Option<Spanned<f64>>,
    /// `I_yz` (default 0).
    #[serde(default)]
    pub yz: Option<Spanned<f64>>,
}

/// `[[dynamics.bodies]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    /// Output frame the body is fixed to.
    pub frame: Spanned<String>,
    /// Mass (kg).
    pub mass: Spanned<f64>,
    /// Centre of mass in the frame (m).
    pub com: Spanned<[Spanned<f64>; 3]>,
    /// Inertia tensor in the frame's axes (kg m^2).
    pub inertia: Spanned<RawInertia>,
    /// `"com"` or `"origin"`.
    pub inertia_about: Spanned<InertiaAbout>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
}

/// `friction = { coulomb, viscous, offset }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFriction {
    /// Coulomb level (N m or N), `>= 0`.
    #[serde(default)]
    pub coulomb: Option<Spanned<f64>>,
    /// Viscous coefficient (N m s/rad or N s/m), `>= 0`.
    #[serde(default)]
    pub viscous: Option<Spanned<f64>>,
    /// Constant offset (N m or N).
    #[serde(default)]
    pub offset: Option<Spanned<f64>>,
}

/// `spring = { stiffness, rest }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpring {
    /// Stiffness (N m/rad or N/m).
    pub stiffness: Spanned<f64>,
    /// Coordinate value at which the spring is relaxed (rad or m, default 0).
    #[serde(default)]
    pub rest: Option<Spanned<f64>>,
}

/// `[[dynamics.axes]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAxis {
    /// The screw whose coordinate `x = sum gain * q` (its drive, offset excluded) the terms act on.
    pub screw: Spanned<String>,
    /// Friction on `xdot`.
    #[serde(default)]
    pub friction: Option<Spanned<RawFriction>>,
    /// Motor (armature) inertia reflected to `x` (kg m^2 or kg), `>= 0`.
    #[serde(default)]
    pub armature: Option<Spanned<f64>>,
    /// Linear spring on `x`.
    #[serde(default)]
    pub spring: Option<Spanned<RawSpring>>,
}

/// `[dynamics.coupling]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCoupling {
    /// Joints (entries of q) the matrix acts on, in the order of its columns.
    pub joints: Spanned<Vec<Spanned<String>>>,
    /// Names of the measured coordinates, in the order of the matrix rows.
    pub measured: Spanned<Vec<Spanned<String>>>,
    /// `measured = matrix * q[joints]`, square and invertible (rows as written).
    pub matrix: Spanned<Vec<Spanned<Vec<Spanned<f64>>>>>,
}

/// A validated rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Index into [`crate::Model::frames`].
    pub frame: usize,
    /// Mass (kg), `> 0`.
    pub mass: f64,
    /// Centre of mass in the frame (m).
    pub com: Vector3<f64>,
    /// Inertia about the frame origin, in the frame's axes (kg m^2):
    /// `I_origin = I_com + m S(c)^T S(c)`.
    pub inertia_origin: Matrix3<f64>,
}

impl Body {
    /// The 10 standard parameters, Pinocchio's order:
    /// `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`, first moment and inertia
    /// about the frame origin in the frame's axes (kg, kg m, kg m^2).
    pub fn parameters(&self) -> [f64; 10] {
        let h = self.com * self.mass;
        let i = &self.inertia_origin;
        [
            self.mass,
            h.x,
            h.y,
            h.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(1, 1)],
            i[(0, 2)],
            i[(1, 2)],
            i[(2, 2)],
        ]
    }
}

/// Coulomb, viscous and offset friction: `tau = sign(xdot) coulomb + viscous xdot + offset`,
/// `sign(0) = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// N m or N.
    pub coulomb: f64,
    /// N m s/rad or N s/m.
    pub viscous: f64,
    /// N m or N.
    pub offset: f64,
}

/// A linear spring: `tau = stiffness (x - rest)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    /// N m/rad or N/m.
    pub stiffness: f64,
    /// rad or m.
    pub rest: f64,
}

/// Joint terms acting on the coordinate `x = sum gain * q` of one screw.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Index into [`crate::Model::screws`].
    pub screw: usize,
    /// The screw's drive: `x = sum gain * q[joint]` (offset excluded).
    pub drive: Vec<Gain>,
    /// Friction, if given.
    pub friction: Option<Friction>,
    /// Reflected motor inertia (kg m^2 or kg), if given.
    pub armature: Option<f64>,
    /// Spring, if given.
    pub spring: Option<Spring>,
}

/// `measured = matrix * q[joints]` (and `tau_q = matrix^T tau_measured` by virtual work).
#[derive(Debug, Clone, PartialEq)]
pub struct Coupling {
    /// Indices into [`crate::Model::joints`].
    pub joints: Vec<usize>,
    /// Names of the measured coordinates.
    pub measured: Vec<String>,
    /// Square, invertible.
    pub matrix: DMatrix<f64>,
}

/// Validated `[dynamics]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dynamics {
    /// Gravitational acceleration in the base frame (m/s^2).
    pub gravity: Vector3<f64>,
    /// Bodies in spec order.
    pub bodies: Vec<Body>,
    /// Joint terms in spec order.
    pub axes: Vec<Axis>,
    /// Measured-coordinate map, if given.
    pub coupling: Option<Coupling>,
}

struct Ctx<'a> {
    file: &'a str,
    source: &'a str,
}

type Res<T> = Result<T, SpecError>;

impl Ctx<'_> {
    fn err<T>(&self, field: &str, span: Option<std::ops::Range<usize>>, msg: String) -> Res<T> {
        Err(SpecError {
            file: self.file.to_string(),
            field: field.to_string(),
            location: span.map(|s| Location::of_offset(self.source, s.start)),
            kind: SpecErrorKind::Invalid(msg),
        })
    }

    fn finite(&self, field: &str, x: &Spanned<f64>) -> Res<f64> {
        let v = *x.get_ref();
        if v.is_finite() {
            Ok(v)
        } else {
            Err(SpecError {
                file: self.file.to_string(),
                field: field.to_string(),
                location: Some(Location::of_offset(self.source, x.span().start)),
                kind: SpecErrorKind::NotFinite(v),
            })
        }
    }

    fn nonneg(&self, field: &str, x: &Spanned<f64>) -> Res<f64> {
        let v = self.finite(field, x)?;
        if v < 0.0 {
            return self.err(field, Some(x.span()), format!("must be >= 0, found {v}"));
        }
        Ok(v)
    }

    fn vec3(&self, field: &str, v: &Spanned<[Spanned<f64>; 3]>) -> Res<Vector3<f64>> {
        let r = v.get_ref();
        Ok(Vector3::new(
            self.finite(&format!("{field}[0]"), &r[0])?,
            self.finite(&format!("{field}[1]"), &r[1])?,
            self.finite(&format!("{field}[2]"), &r[2])?,
        ))
    }

    fn unknown<T>(
        &self,
        field: &str,
        n: &Spanned<String>,
        what: &'static str,
        known: String,
    ) -> Res<T> {
        Err(SpecError {
            file: self.file.to_string(),
            field: field.to_string(),
            location: Some(Location::of_offset(self.source, n.span().start)),
            kind: SpecErrorKind::Unknown {
                what,
                name: n.get_ref().clone(),
                known,
            },
        })
    }
}

/// Validates `[dynamics]` against the kinematic model built from the same spec.
pub(crate) fn build(
    raw: &RawDynamics,
    file: &str,
    source: &str,
    joints: &[Joint],
    screws: &[Screw],
    frames: &[Frame],
) -> Res<Dynamics> {
    let c = Ctx { file, source };
    let gravity = c.vec3("dynamics.gravity", &raw.gravity)?;
    let mut bodies: Vec<Body> = Vec::new();
    for (i, b) in raw.bodies.iter().enumerate() {
        bodies.push(body(
            &c,
            &format!("dynamics.bodies[{i}]"),
            b,
            frames,
            &bodies,
        )?);
    }
    let mut axes: Vec<Axis> = Vec::new();
    for (i, a) in raw.axes.iter().enumerate() {
        let f = format!("dynamics.axes[{i}]");
        let Some(s) = screws.iter().position(|s| &s.name == a.screw.get_ref()) else {
            return c.unknown(
                &format!("{f}.screw"),
                &a.screw,
                "screw",
                names_of(screws.iter().map(|s| s.name.as_str())),
            );
        };
        if let Some(k) = axes.iter().position(|o| o.screw == s) {
            return c.err(
                &format!("{f}.screw"),
                Some(a.screw.span()),
                format!("screw {:?} already has joint terms in dynamics.axes[{k}]; give all its terms there", screws[s].name),
            );
        }
        let friction = match &a.friction {
            Some(fr) => {
                let r = fr.get_ref();
                let get = |name: &str, x: &Option<Spanned<f64>>, nonneg: bool| -> Res<f64> {
                    match x {
                        Some(x) if nonneg => c.nonneg(&format!("{f}.friction.{name}"), x),
                        Some(x) => c.finite(&format!("{f}.friction.{name}"), x),
                        None => Ok(0.0),
                    }
                };
                if r.coulomb.is_none() && r.viscous.is_none() && r.offset.is_none() {
                    return c.err(
                        &format!("{f}.friction"),
                        Some(fr.span()),
                        "give at least one of coulomb, viscous, offset".into(),
                    );
                }
                Some(Friction {
                    coulomb: get("coulomb", &r.coulomb, true)?,
                    viscous: get("viscous", &r.viscous, true)?,
                    offset: get("offset", &r.offset, false)?,
                })
            }
            None => None,
        };
        let armature = match &a.armature {
            Some(x) => Some(c.nonneg(&format!("{f}.armature"), x)?),
            None => None,
        };
        let spring = match &a.spring {
            Some(sp) => Some(Spring {
                stiffness: c.finite(&format!("{f}.spring.stiffness"), &sp.get_ref().stiffness)?,
                rest: match &sp.get_ref().rest {
                    Some(r) => c.finite(&format!("{f}.spring.rest"), r)?,
                    None => 0.0,
                },
            }),
            None => None,
        };
        if friction.is_none() && armature.is_none() && spring.is_none() {
            return c.err(
                &f,
                Some(a.screw.span()),
                "an axis entry needs at least one of friction, armature, spring".into(),
            );
        }
        axes.push(Axis {
            screw: s,
            drive: screws[s].drive.clone(),
            friction,
            armature,
            spring,
        });
    }
    let coupling = match &raw.coupling {
        Some(k) => Some(coupling(&c, k, joints)?),
        None => None,
    };
    Ok(Dynamics {
        gravity,
        bodies,
        axes,
        coupling,
    })
}

fn body(c: &Ctx, f: &str, b: &RawBody, frames: &[Frame], done: &[Body]) -> Res<Body> {
    let Some(frame) = frames.iter().position(|fr| &fr.name == b.frame.get_ref()) else {
        return c.unknown(
            &format!("{f}.frame"),
            &b.frame,
            "frame",
            names_of(frames.iter().map(|fr| fr.name.as_str())),
        );
    };
    if let Some(k) = done.iter().position(|o| o.frame == frame) {
        return c.err(
            &format!("{f}.frame"),
            Some(b.frame.span()),
            format!("frame {:?} already carries dynamics.bodies[{k}]; one body per frame (add the two into one)", b.frame.get_ref()),
        );
    }
    let mass = c.finite(&format!("{f}.mass"), &b.mass)?;
    if mass <= 0.0 {
        return c.err(
            &format!("{f}.mass"),
            Some(b.mass.span()),
            format!("must be > 0 kg, found {mass}"),
        );
    }
    let com = c.vec3(&format!("{f}.com"), &b.com)?;
    let r = b.inertia.get_ref();
    let g = |name: &str, x: &Option<Spanned<f64>>| -> Res<f64> {
        x.as_ref()
            .map_or(Ok(0.0), |x| c.finite(&format!("{f}.inertia.{name}"), x))
    };
    let (xx, yy, zz) = (
        c.finite(&format!("{f}.inertia.xx"), &r.xx)?,
        c.finite(&format!("{f}.inertia.yy"), &r.yy)?,
        c.finite(&format!("{f}.inertia.zz"), &r.zz)?,
    );
    let (xy, xz, yz) = (g("xy", &r.xy)?, g("xz", &r.xz)?, g("yz", &r.yz)?);
    let given = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
    // Parallel-axis term m S(c)^T S(c) = m (|c|^2 I - c c^T).
    let shift = (Matrix3::identity() * com.norm_squared() - com * com.transpose()) * mass;
    let (inertia_com, inertia_origin) = match b.inertia_about.get_ref() {
        InertiaAbout::Com => (given, given + shift),
        InertiaAbout::Origin => (given - shift, given),
    };
    let eig = SymmetricEigen::new(inertia_com).eigenvalues;
    let tol = INERTIA_TOL * inertia_com.trace().abs().max(f64::MIN_POSITIVE);
    let (mut l, about) = ([eig[0], eig[1], eig[2]], b.inertia_about.get_ref());
    l.sort_by(f64::total_cmp);
    let what = if *about == InertiaAbout::Origin {
        " (converted from the frame origin)"
    } else {
        ""
    };
    if l[0] < -tol {
        return c.err(
            &format!("{f}.inertia"),
            Some(b.inertia.span()),
            format!("the inertia about the centre of mass{what} must be positive semidefinite; principal moments {:e}, {:e}, {:e} kg m^2", l[0], l[1], l[2]),
        );
    }
    if l[2] > l[0] + l[1] + tol {
        return c.err(
            &format!("{f}.inertia"),
            Some(b.inertia.span()),
            format!("the principal moments about the centre of mass{what} violate the triangle inequality (largest <= sum of the other two): {:e}, {:e}, {:e} kg m^2", l[0], l[1], l[2]),
        );
    }
    Ok(Body {
        frame,
        mass,
        com,
        inertia_origin,
    })
}

fn coupling(c: &Ctx, k: &RawCoupling, joints: &[Joint]) -> Res<Coupling> {
    let f = "dynamics.coupling";
    let mut idx = Vec::new();
    for (i, n) in k.joints.get_ref().iter().enumerate() {
        let field = format!("{f}.joints[{i}]");
        let Some(j) = joints.iter().position(|j| &j.name == n.get_ref()) else {
            return c.unknown(
                &field,
                n,
                "joint",
                names_of(joints.iter().map(|j| j.name.as_str())),
            );
        };
        if idx.contains(&j) {
            return c.err(
                &field,
                Some(n.span()),
                format!("joint {:?} listed twice", n.get_ref()),
            );
        }
        idx.push(j);
    }
    let n = idx.len();
    if n == 0 {
        return c.err(
            &format!("{f}.joints"),
            Some(k.joints.span()),
            "must name at least one joint".into(),
        );
    }
    let measured: Vec<String> = k
        .measured
        .get_ref()
        .iter()
        .map(|m| m.get_ref().clone())
        .collect();
    if measured.len() != n {
        return c.err(
            &format!("{f}.measured"),
            Some(k.measured.span()),
            format!(
                "{} names for {n} joints: one measured coordinate per joint",
                measured.len()
            ),
        );
    }
    let rows = k.matrix.get_ref();
    if rows.len() != n {
        return c.err(
            &format!("{f}.matrix"),
            Some(k.matrix.span()),
            format!(
                "{} rows for {n} joints: the matrix must be {n}x{n}",
                rows.len()
            ),
        );
    }
    let mut m = DMatrix::zeros(n, n);
    for (i, row) in rows.iter().enumerate() {
        if row.get_ref().len() != n {
            return c.err(
                &format!("{f}.matrix[{i}]"),
                Some(row.span()),
                format!(
                    "{} entries: the matrix must be {n}x{n}",
                    row.get_ref().len()
                ),
            );
        }
        for (j, x) in row.get_ref().iter().enumerate() {
            m[(i, j)] = c.finite(&format!("{f}.matrix[{i}][{j}]"), x)?;
        }
    }
    let sv = m.singular_values();
    let (hi, lo) = (sv.max(), sv.min());
    if lo <= COUPLING_RCOND * hi {
        return c.err(
            &format!("{f}.matrix"),
            Some(k.matrix.span()),
            format!("must be invertible: singular values from {hi:e} down to {lo:e} (ratio limit {COUPLING_RCOND:e})"),
        );
    }
    Ok(Coupling {
        joints: idx,
        measured,
        matrix: m,
    })
}
