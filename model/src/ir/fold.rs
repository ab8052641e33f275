//! The effective chain of a frame: its screws with planar joint groups folded.
//!
//! A run of consecutive revolute screws about parallel axes (`omega_k = ±omega`), all driven by
//! one joint, composes to `x ↦ R(A q) x + sum_k (R(Φ_{k-1} q) - R(Φ_k q)) p_k`, where `Φ_k` is the
//! signed gain sum of the first k screws and `p_k` a point on axis k. When every partial sum
//! `Φ_k` is 0 or the total `A ≠ 0`, each term is `±(I - R(A q)) p_k`, so the run is exactly one
//! rotation by `A q` about the parallel axis through `P = sum ±p_k`: the parallelogram's
//! `+q, -q, +q` rotations are one rotation about the remote centre of motion.

use nalgebra::Vector3;

use crate::model::{Gain, JointKind, Model};

/// Parallel-axis tolerance for folding (axes are exact unit vectors in practice).
const PARALLEL_TOL: f64 = 1e-12;

/// One factor `exp([S] theta)` of a frame's chain, `theta = sum gain * q + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Angular part (space frame, q = 0).
    pub omega: Vector3<f64>,
    /// Linear part (m, space frame, q = 0).
    pub v: Vector3<f64>,
    /// Coupling to the joints.
    pub drive: Vec<Gain>,
    /// Constant added to theta.
    pub offset: f64,
    /// Indices of the model screws this link stands for (several when folded).
    pub screws: Vec<usize>,
}

/// The chain of `frame` with every foldable planar group folded.
pub fn chain(model: &Model, frame: usize) -> Vec<Link> {
    links(model, &model.frames[frame].path)
}

/// The links of the screws `path` (indices into [`Model::screws`], base side first) with every
/// foldable planar group folded.
pub fn links(model: &Model, path: &[usize]) -> Vec<Link> {
    let links: Vec<Link> = path
        .iter()
        .map(|&i| {
            let s = &model.screws[i];
            Link {
                kind: s.kind,
                omega: s.omega,
                v: s.v,
                drive: s.drive.clone(),
                offset: s.offset,
                screws: vec![i],
            }
        })
        .collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k < links.len() {
        match fold_at(&links[k..]) {
            Some((len, folded)) => {
                out.push(folded);
                k += len;
            }
            None => {
                out.push(links[k].clone());
                k += 1;
            }
        }
    }
    out
}

/// The longest foldable run (length >= 2) at the start of `links`, folded.
fn fold_at(links: &[Link]) -> Option<(usize, Link)> {
    let first = links.first()?;
    let single = |l: &Link| l.kind == JointKind::Revolute && l.offset == 0.0 && l.drive.len() == 1;
    if !single(first) {
        return None;
    }
    let joint = first.drive[0].joint;
    let omega = first.omega;
    // Signs of each axis against the first, and the signed angle coefficient of each screw.
    let mut phis = Vec::new();
    for l in links {
        if !single(l) || l.drive[0].joint != joint {
            break;
        }
        let sigma = if (l.omega - omega).abs().max() <= PARALLEL_TOL {
            1.0
        } else if (l.omega + omega).abs().max() <= PARALLEL_TOL {
            -1.0
        } else {
            break;
        };
        phis.push(sigma * l.drive[0].gain);
    }
    for len in (2..=phis.len()).rev() {
        let mut partial = Vec::with_capacity(len);
        let mut acc = 0.0;
        for phi in &phis[..len] {
            acc += phi;
            partial.push(acc);
        }
        let total = acc;
        if total == 0.0 || !partial.iter().all(|&p| p == 0.0 || p == total) {
            continue;
        }
        let mut point = Vector3::zeros();
        let mut before = 0.0;
        for (l, &after) in links[..len].iter().zip(&partial) {
            let foot = l.omega.cross(&l.v) / l.omega.norm_squared();
            if before == 0.0 {
                point += foot;
            } else if after == 0.0 {
                point -= foot;
            }
            before = after;
        }
        let folded = Link {
            kind: JointKind::Revolute,
            omega,
            v: point.cross(&omega),
            drive: vec![Gain { joint, gain: total }],
            offset: 0.0,
            screws: links[..len]
                .iter()
                .flat_map(|l| l.screws.iter().copied())
                .collect(),
        };
        return Some((len, folded));
    }
    None
}

/// The distinct revolute angles the generated FK of `frame` takes the sine and cosine of
/// (theta and -theta count once: one `sin_cos` serves both), evaluated at each configuration
/// (rad). `poekin bench` times libm on them as the floor of its ratios.
pub fn trig_angles(model: &Model, frame: usize, qs: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let chain = chain(model, frame);
    let mut keys: Vec<&Link> = Vec::new();
    for l in chain.iter().filter(|l| l.kind == JointKind::Revolute) {
        let same = |a: &Link| {
            let pos = a.drive == l.drive && a.offset == l.offset;
            let neg = a.drive.len() == l.drive.len()
                && a.drive
                    .iter()
                    .zip(&l.drive)
                    .all(|(x, y)| x.joint == y.joint && x.gain == -y.gain)
                && a.offset == -l.offset;
            pos || neg
        };
        if !keys.iter().any(|k| same(k)) {
            keys.push(l);
        }
    }
    qs.iter()
        .map(|q| {
            keys.iter()
                .map(|l| {
                    l.drive
                        .iter()
                        .fold(l.offset, |acc, g| acc + g.gain * q[g.joint])
                })
                .collect()
        })
        .collect()
}
