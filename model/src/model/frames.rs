//! `[[frames]]`: names, the parent tree, screw paths and home poses.

use std::collections::BTreeMap;

use super::builder::{Builder, Res};
use super::{Frame, Origin, Screw, SpecErrorKind};
use crate::spec::RawSpec;
use crate::validate;

impl Builder<'_> {
    pub(super) fn frames(&self, raw: &RawSpec, screws: &[Screw]) -> Res<Vec<Frame>> {
        let mut index: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, fr) in raw.frames.iter().enumerate() {
            self.frame_name(&format!("frames[{i}].name"), &fr.name)?;
            if let Some(&k) = index.get(fr.name.get_ref().as_str()) {
                return self.duplicate(&format!("frames[{i}]"), &fr.name, "frame", "frames", k);
            }
            index.insert(fr.name.get_ref(), i);
        }
        let known =
            || std::iter::once("base").chain(raw.frames.iter().map(|f| f.name.get_ref().as_str()));
        let mut parents = Vec::new();
        for (i, fr) in raw.frames.iter().enumerate() {
            let p = match &fr.parent {
                None => None,
                Some(p) if p.get_ref() == "base" => None,
                Some(p) => match index.get(p.get_ref().as_str()) {
                    Some(&k) => Some(k),
                    None => {
                        return self.unknown(
                            format!("frames[{i}].parent"),
                            p,
                            "parent frame",
                            known(),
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
                        return self.unknown(
                            format!("frames[{i}].screws[{j}]"),
                            name,
                            "screw",
                            screws.iter().map(|s| s.name.as_str()),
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
}
