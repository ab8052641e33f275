//! `[[screws]]`: unit axes, pitch, drives and offsets.

use nalgebra::Vector3;

use super::builder::{Builder, Res};
use super::{AXIS_TOL, Joint, JointKind, Origin, Screw, SpecErrorKind};
use crate::spec::RawSpec;

impl Builder<'_> {
    pub(super) fn screws(&self, raw: &RawSpec, joints: &[Joint]) -> Res<Vec<Screw>> {
        let mut screws: Vec<Screw> = Vec::new();
        for (i, s) in raw.screws.iter().enumerate() {
            let f = format!("screws[{i}]");
            let name = self.name(&format!("{f}.name"), &s.name)?;
            if let Some(k) = screws.iter().position(|o| o.name == name) {
                return self.duplicate(&f, &s.name, "screw", "screws", k);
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
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use crate::geometry::se3;
    use crate::model::Model;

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
