//! URDF-shaped rows of the `[dh]` table: a row given as `origin = { xyz, rpy }` and `axis`
//! instead of DH parameters.
//!
//! The transform from the parent row's frame to the row's own frame is, as in URDF,
//! `T = Trans(xyz) * Rz(yaw) * Ry(pitch) * Rx(roll) * M(x)`, where `rpy = [roll, pitch, yaw]`
//! (rad) and `M(x)` is the joint motion for the joint contribution `x = sum gain * q + offset`:
//! a rotation by `x` rad about `axis` (revolute), a translation by `x` m along `axis`
//! (prismatic), the identity (fixed). The constant `offset` is folded into the origin. `axis` is a unit vector in the row's own frame (equal to
//! the joint frame at `x = 0`, and unmoved by the rotation about it).
//!
//! Exactness: `rpy` entries are angles (numbers or expressions such as `"pi/2"`), so whole
//! quarter turns give rotation matrices of exact 0 and ±1; a rotation about a coordinate axis
//! (`[0, 0, 1]`, `[0, -1, 0]`, …) is built from the elementary rotation
//! ([`crate::geometry::rpy`]), so at `x = 0` every
//! derived home pose and screw keeps those exact values.

use std::ops::Range;

use nalgebra::{Matrix3, Matrix4, Vector3};
use serde::Deserialize;
use toml::Spanned;

use crate::angle::Angle;
use crate::geometry::{rpy, se3};
use crate::spec::{DhKind, RawAngle, RawDhRow, RawVec3};

/// `origin = { xyz = [x, y, z], rpy = [roll, pitch, yaw] }` as written; both default to zeros.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOrigin {
    /// Translation of the joint frame in the parent's frame (m).
    #[serde(default)]
    pub xyz: Option<RawVec3>,
    /// Fixed-axis roll (about x), pitch (about y), yaw (about z), rad or angle expressions.
    #[serde(default)]
    pub rpy: Option<[Spanned<RawAngle>; 3]>,
}

/// A problem with a URDF-shaped row: `field` is relative to the row (`origin.rpy[1]`, `axis`).
#[derive(Debug, Clone, PartialEq)]
pub struct RowError {
    /// Field path below the row.
    pub field: String,
    /// Place in the spec text.
    pub span: Option<Range<usize>>,
    /// What is wrong.
    pub message: String,
}

/// The validated origin and axis of a URDF-shaped row.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfRow {
    /// Constant transform from the parent row's frame to the joint frame.
    pub origin: Matrix4<f64>,
    /// Unit joint axis in the row's frame (`None` for fixed rows).
    pub axis: Option<Vector3<f64>>,
}

fn fail<T>(
    field: &str,
    span: Option<Range<usize>>,
    message: impl Into<String>,
) -> Result<T, RowError> {
    Err(RowError {
        field: field.to_string(),
        span,
        message: message.into(),
    })
}

fn finite(field: &str, x: &Spanned<f64>) -> Result<f64, RowError> {
    let v = *x.get_ref();
    if v.is_finite() {
        Ok(v)
    } else {
        fail(
            field,
            Some(x.span()),
            format!("value must be finite, found {v}"),
        )
    }
}

fn angle(field: &str, a: &Spanned<RawAngle>) -> Result<Angle, RowError> {
    match a.get_ref() {
        RawAngle::Number(x) if x.is_finite() => Ok(Angle::from_rad(*x)),
        RawAngle::Number(x) => fail(
            field,
            Some(a.span()),
            format!("value must be finite, found {x}"),
        ),
        RawAngle::Expr(e) => Angle::parse(e).or_else(|m| fail(field, Some(a.span()), m)),
    }
}

/// Reads the `origin` and `axis` of a row; `Ok(None)` when the row has neither (a DH row or a
/// `transform` row). Checks that the row gives no DH parameters or `transform` besides them,
/// that fixed rows have no axis and jointed rows have one, that every number is finite and that
/// `|axis| = 1` within `axis_tol` (the axis is then used as written).
pub fn urdf_row(r: &RawDhRow, kind: DhKind, axis_tol: f64) -> Result<Option<UrdfRow>, RowError> {
    if r.origin.is_none() && r.axis.is_none() {
        return Ok(None);
    }
    let spans = [
        ("a", r.a.as_ref().map(|x| x.span())),
        ("alpha", r.alpha.as_ref().map(|x| x.span())),
        ("d", r.d.as_ref().map(|x| x.span())),
        ("theta", r.theta.as_ref().map(|x| x.span())),
        ("transform", r.transform.as_ref().map(|x| x.span())),
    ];
    if let Some((name, span)) = spans.into_iter().find(|(_, s)| s.is_some()) {
        return fail(
            name,
            span,
            "a URDF-shaped row (origin, axis) cannot also give DH parameters or a transform: write one or the other",
        );
    }
    let origin = match &r.origin {
        None => Matrix4::identity(),
        Some(o) => {
            let o = o.get_ref();
            let mut xyz = Vector3::zeros();
            if let Some(v) = &o.xyz {
                for (k, x) in v.iter().enumerate() {
                    xyz[k] = finite(&format!("origin.xyz[{k}]"), x)?;
                }
            }
            let mut rpy = [Angle::ZERO; 3];
            if let Some(v) = &o.rpy {
                for (k, a) in v.iter().enumerate() {
                    rpy[k] = angle(&format!("origin.rpy[{k}]"), a)?;
                }
            }
            se3::from_parts(&rpy::rpy_rotation(&rpy), &xyz)
        }
    };
    let axis = match (kind, &r.axis) {
        (DhKind::Fixed, Some(a)) => {
            return fail("axis", Some(a.span()), "a fixed row has no joint axis");
        }
        (DhKind::Fixed, None) => None,
        (_, None) => {
            return fail(
                "axis",
                Some(r.kind.span()),
                "a jointed row with an origin needs axis = [x, y, z], the unit joint axis in the row's own frame",
            );
        }
        (_, Some(a)) => {
            let mut v = Vector3::zeros();
            for (k, x) in a.get_ref().iter().enumerate() {
                v[k] = finite(&format!("axis[{k}]"), x)?;
            }
            let n = v.norm();
            if (n - 1.0).abs() > axis_tol {
                return fail(
                    "axis",
                    Some(a.span()),
                    format!(
                        "joint axis must be a unit vector: |axis| = {n} (tolerance {axis_tol:e})"
                    ),
                );
            }
            Some(v)
        }
    };
    // A constant offset of the joint value turns (slides) about (along) the same axis as the
    // joint, so it is folded into the origin: origin * M(offset) * M(x) = origin * M(offset + x).
    let origin = match (&r.offset, &axis) {
        (None, _) => origin,
        (Some(o), None) => {
            return fail("offset", Some(o.span()), "a fixed row has no joint offset");
        }
        (Some(o), Some(a)) => {
            let m = match (kind, o.get_ref()) {
                (DhKind::Prismatic, RawAngle::Expr(e)) => {
                    return fail(
                        "offset",
                        Some(o.span()),
                        format!("a length (m) must be a number, found {e:?}"),
                    );
                }
                (DhKind::Prismatic, RawAngle::Number(_)) => {
                    let x = angle("offset", o)?.rad;
                    se3::from_parts(&Matrix3::identity(), &(a * x))
                }
                _ => se3::from_parts(
                    &rpy::angle_rotation(a, &angle("offset", o)?),
                    &Vector3::zeros(),
                ),
            };
            origin * m
        }
    };
    Ok(Some(UrdfRow { origin, axis }))
}

/// The joint motion `M(x)` of a row of kind `kind` about or along `axis` (rad or m).
pub fn motion(kind: DhKind, axis: &Vector3<f64>, x: f64) -> Matrix4<f64> {
    match kind {
        DhKind::Revolute => se3::from_parts(&rpy::axis_rotation(axis, x), &Vector3::zeros()),
        DhKind::Prismatic => se3::from_parts(&Matrix3::identity(), &(axis * x)),
        DhKind::Fixed => Matrix4::identity(),
    }
}
