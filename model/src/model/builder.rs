//! The `Builder`, which checks spec items one by one into a `Model` (the whole build is in
//! `assemble`, each kind of item in its own module), and the small checks (names, numbers,
//! counts, angles, poses, drives) that the item builders share.

use nalgebra::Matrix4;
use toml::Spanned;

use super::{Gain, Joint, JointKind, Location, SE3_TOL, SpecError, SpecErrorKind};
use crate::angle::Angle;
use crate::geometry::se3;
use crate::spec::{self, RawAngle, RawDrive};
use crate::validate;

pub(super) struct Builder<'a> {
    pub(super) file: &'a str,
    pub(super) source: &'a str,
}

pub(super) type Res<T> = Result<T, SpecError>;

/// `known` names for an error message: comma-separated, `(none)` when there are none.
pub(crate) fn names_of<'n>(it: impl Iterator<Item = &'n str>) -> String {
    let v: Vec<&str> = it.collect();
    if v.is_empty() {
        "(none)".into()
    } else {
        v.join(", ")
    }
}

impl Builder<'_> {
    pub(super) fn err<T>(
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

    pub(super) fn name(&self, field: &str, n: &Spanned<String>) -> Res<String> {
        match validate::name_problem(n.get_ref()) {
            Some(kind) => self.err(field, Some(n.span()), kind),
            None => Ok(n.get_ref().clone()),
        }
    }

    /// The name of a frame or DH row: a valid name other than `base`, the space frame.
    pub(super) fn frame_name(&self, field: &str, n: &Spanned<String>) -> Res<String> {
        let name = self.name(field, n)?;
        if name == "base" {
            return self.err(
                field,
                Some(n.span()),
                SpecErrorKind::Invalid(
                    "\"base\" is the space frame and cannot be redefined".into(),
                ),
            );
        }
        Ok(name)
    }

    /// `n` names no `what` (joint, frame, …) there is; `known` are the names there are.
    pub(super) fn unknown<'n, T>(
        &self,
        field: impl Into<String>,
        n: &Spanned<String>,
        what: &'static str,
        known: impl Iterator<Item = &'n str>,
    ) -> Res<T> {
        let kind = SpecErrorKind::Unknown {
            what,
            name: n.get_ref().clone(),
            known: names_of(known),
        };
        self.err(field, Some(n.span()), kind)
    }

    /// Entry `entry` (e.g. `joints[3]`) is named `n`, as `list[first]` is already.
    pub(super) fn duplicate<T>(
        &self,
        entry: &str,
        n: &Spanned<String>,
        what: &'static str,
        list: &str,
        first: usize,
    ) -> Res<T> {
        let kind = SpecErrorKind::Duplicate {
            what,
            name: n.get_ref().clone(),
            first: format!("{list}[{first}]"),
        };
        self.err(format!("{entry}.name"), Some(n.span()), kind)
    }

    /// A number of the spec: finite and within [`validate::MAX_MAGNITUDE`].
    pub(super) fn finite(&self, field: &str, span: std::ops::Range<usize>, x: f64) -> Res<f64> {
        match validate::number_problem(x) {
            Some(kind) => self.err(field, Some(span), kind),
            None => Ok(x),
        }
    }

    /// A count of the spec within its limit.
    pub(super) fn limit(
        &self,
        field: &str,
        what: &str,
        n: usize,
        max: usize,
        constant: &str,
    ) -> Res<()> {
        validate::count(what, n, max, constant)
            .or_else(|m| self.err(field, None, SpecErrorKind::Limit(m)))
    }

    pub(super) fn angle(
        &self,
        field: &str,
        a: &Option<Spanned<RawAngle>>,
        allow_expr: bool,
    ) -> Res<Angle> {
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

    pub(super) fn matrix(&self, field: &str, m: &Spanned<[[f64; 4]; 4]>) -> Res<Matrix4<f64>> {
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
    pub(super) fn drive(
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
                return self.unknown(entry, name, "joint", joints.iter().map(|j| j.name.as_str()));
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
}
