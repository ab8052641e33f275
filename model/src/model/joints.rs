//! `[[joints]]`: names, kinds and limits.

use super::builder::{Builder, Res};
use super::{Joint, JointKind, SpecErrorKind};
use crate::spec::{self, RawSpec};

impl Builder<'_> {
    pub(super) fn joints(&self, raw: &RawSpec) -> Res<Vec<Joint>> {
        let mut joints: Vec<Joint> = Vec::new();
        for (i, j) in raw.joints.iter().enumerate() {
            let f = format!("joints[{i}]");
            let name = self.name(&format!("{f}.name"), &j.name)?;
            if let Some(k) = joints.iter().position(|o| o.name == name) {
                return self.duplicate(&f, &j.name, "joint", "joints", k);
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
}
