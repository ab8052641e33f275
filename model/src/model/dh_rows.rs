//! `[dh]`: the DH rows, and the screws and frames they imply at q = 0.

use nalgebra::Matrix4;

use super::builder::{Builder, Res};
use super::{
    AXIS_TOL, Dh, DhConvention, DhKind, DhRow, Frame, Gain, Joint, JointKind, Origin, Screw,
    SpecErrorKind,
};
use crate::dh;
use crate::spec;
use crate::validate;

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

/// The joint kind of a jointed (revolute or prismatic) DH row.
fn joint_kind(k: DhKind) -> JointKind {
    if k == DhKind::Prismatic {
        JointKind::Prismatic
    } else {
        JointKind::Revolute
    }
}

impl Builder<'_> {
    pub(super) fn dh(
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
            let name = self.frame_name(&format!("{f}.name"), &r.name)?;
            if let Some(k) = rows.iter().position(|o| o.name == name) {
                return self.duplicate(&f, &r.name, "DH row", "dh.rows", k);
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
                            joint_kind(k).as_str()
                        )),
                    );
                }
                (k, Some(d)) => self.drive(&format!("{f}.drive"), d, joints, joint_kind(k))?,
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
                    return self.unknown(
                        format!("dh.rows[{i}].parent"),
                        p,
                        "parent row",
                        std::iter::once("base").chain(rows.iter().map(|r| r.name.as_str())),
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
            let kind = joint_kind(row.kind);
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
