//! The imported part of the URDF tree: links and joints indexed, the tree checked (one parent
//! per link, no cycle), the base and tips chosen, and the links on the way between them.

use std::collections::HashMap;

use super::{Importer, UrdfOptions, error};
use crate::import::ImportError;

/// The links to import and how they hang together.
pub(super) struct Tree<'r> {
    /// Index of each link by name.
    pub(super) link_index: HashMap<&'r str, usize>,
    /// Index of each joint by name.
    pub(super) joint_index: HashMap<&'r str, usize>,
    /// The joint above each link (`None`: a root).
    pub(super) parent_joint: Vec<Option<usize>>,
    /// The base link.
    pub(super) base: usize,
    /// The tip links, in the order given (default: the leaves below the base, depth first).
    pub(super) tips: Vec<usize>,
    /// The links from the base (excluded) to the tips, depth first in file order.
    pub(super) rows: Vec<usize>,
}

impl<'a> Importer<'a> {
    pub(super) fn tree(&self, opts: &UrdfOptions) -> Result<Tree<'a>, ImportError> {
        let r = self.robot;
        let file = self.file;
        let link_index: HashMap<&str, usize> = r
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        let joint_index: HashMap<&str, usize> = r
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.as_str(), i))
            .collect();
        // The joint above each link, and the joints below it in file order.
        let mut parent_joint: Vec<Option<usize>> = vec![None; r.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); r.links.len()];
        for (k, j) in r.joints.iter().enumerate() {
            let find = |what: &str, name: &str| {
                link_index.get(name).copied().ok_or_else(|| {
                    self.joint_err(
                        j,
                        &format!("<{what} link=\"{name}\">"),
                        format!("{name:?} is not a <link> of this robot"),
                    )
                })
            };
            let p = find("parent", &j.parent.link)?;
            let c = find("child", &j.child.link)?;
            if let Some(other) = parent_joint[c] {
                return Err(self.joint_err(
                    j,
                    &format!("<child link=\"{}\">", j.child.link),
                    format!(
                        "link {:?} is already the child of joint {:?}: a link has one parent (URDF is a tree; closed chains are not supported)",
                        j.child.link, r.joints[other].name
                    ),
                ));
            }
            parent_joint[c] = Some(k);
            children[p].push(k);
        }
        // Cycles: walking up from any link must end at a root within as many steps as links.
        for start in 0..r.links.len() {
            let mut seen = vec![start];
            let mut cur = start;
            while let Some(k) = parent_joint[cur] {
                cur = link_index[r.joints[k].parent.link.as_str()];
                if seen.contains(&cur) {
                    let names: Vec<&str> = seen
                        .iter()
                        .rev()
                        .map(|&i| r.links[i].name.as_str())
                        .collect();
                    return Err(self.joint_err(
                        &r.joints[k],
                        "",
                        format!(
                            "the joints form a cycle through links {} -> {}",
                            names.join(" -> "),
                            r.links[cur].name
                        ),
                    ));
                }
                seen.push(cur);
            }
        }
        let roots: Vec<usize> = (0..r.links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        let base = match &opts.base {
            Some(b) => *link_index.get(b.as_str()).ok_or_else(|| {
                error(
                    file,
                    None,
                    "--base",
                    format!("no link named {b:?} in this robot"),
                )
            })?,
            None => match roots.as_slice() {
                [one] => *one,
                [] => return Err(error(file, None, "<robot>", "the robot has no links")),
                many => {
                    let names: Vec<&str> = many.iter().map(|&i| r.links[i].name.as_str()).collect();
                    return Err(error(
                        file,
                        None,
                        "<robot>",
                        format!(
                            "several root links ({}): choose the base with --base",
                            names.join(", ")
                        ),
                    ));
                }
            },
        };
        // Links below the base, depth first in file order.
        let mut below = Vec::new();
        let mut stack = vec![base];
        while let Some(l) = stack.pop() {
            below.push(l);
            stack.extend(
                children[l]
                    .iter()
                    .rev()
                    .map(|&k| link_index[r.joints[k].child.link.as_str()]),
            );
        }
        let tips: Vec<usize> = if opts.tips.is_empty() {
            below
                .iter()
                .copied()
                .filter(|&l| children[l].is_empty())
                .collect()
        } else {
            let mut t = Vec::new();
            for name in &opts.tips {
                let Some(&l) = link_index.get(name.as_str()) else {
                    return Err(error(
                        file,
                        None,
                        "--tip",
                        format!("no link named {name:?} in this robot"),
                    ));
                };
                if !below.contains(&l) {
                    return Err(error(
                        file,
                        self.located.links.get(name).copied(),
                        format!("<link name=\"{name}\">"),
                        format!(
                            "tip link {name:?} is not below the base link {:?}",
                            r.links[base].name
                        ),
                    ));
                }
                if !t.contains(&l) {
                    t.push(l);
                }
            }
            t
        };
        // The links on the way from the base to some tip, in depth-first order.
        let mut used = vec![false; r.links.len()];
        used[base] = true;
        for &t in &tips {
            let mut cur = t;
            while cur != base {
                used[cur] = true;
                cur = link_index[r.joints[parent_joint[cur].expect("below the base")]
                    .parent
                    .link
                    .as_str()];
            }
        }
        let rows: Vec<usize> = below
            .iter()
            .copied()
            .filter(|&l| used[l] && l != base)
            .collect();
        Ok(Tree {
            link_index,
            joint_index,
            parent_joint,
            base,
            tips,
            rows,
        })
    }
}
