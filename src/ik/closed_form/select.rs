//! Branch selection: the search over every branch (deferred: candidates collected unchecked,
//! then FK-checked nearest to q0 first), the FK verification of what is returned, and the
//! failure reason when nothing within the limits passes.

use nalgebra::Matrix4;

use super::{ClosedForm, Copies, Found, LIMIT_SLACK, Pending, Scratch, Search, VERIFY_TOL};
use crate::ik::log::pose_error;
use crate::ik::{Failure, Kinematics};

fn dist2(q: &[f64], q0: &[f64]) -> f64 {
    q.iter().zip(q0).map(|(a, b)| (a - b) * (a - b)).sum()
}

/// Advances `idx` to the next combination of copies (`idx[k] < c[k].n`, the first axis
/// fastest); false after the last.
fn next_combination(idx: &mut [usize; 6], c: &[Copies; 6]) -> bool {
    for k in 0..6 {
        idx[k] += 1;
        if idx[k] < c[k].n {
            return true;
        }
        idx[k] = 0;
    }
    false
}

impl ClosedForm {
    /// Every solution (`nearest_only`: the one nearest q0, which then is the only one
    /// FK-checked when it passes), or why there is none; the solutions are left in `s`.
    pub(super) fn search<K: Kinematics + ?Sized>(
        &self,
        kin: &K,
        target: &Matrix4<f64>,
        q0: &[f64],
        nearest_only: bool,
        s: &mut Scratch,
    ) -> Found {
        s.clear();
        let mut st = Search {
            cf: self,
            kin,
            target,
            q0,
            // (By index: `self.axes.map` copies the six axes, ~400 bytes, first.)
            q0_axes: std::array::from_fn(|k| q0[self.axes[k].joint]),
            limits: true,
            degenerate: false,
            near: false,
            probing: false,
            defer: nearest_only,
            s,
        };
        st.run();
        if st.defer {
            st.defer = false;
            if st.degenerate || st.near {
                // The families need every candidate checked as it is made: start over.
                st.s.clear();
                st.run();
            } else {
                st.check_nearest_first();
            }
        }
        if st.n_found() > 0 {
            let best = match st.n_found() {
                // (The deferred search's usual outcome.)
                1 => Some(0),
                n => (0..n)
                    .min_by(|&a, &b| dist2(st.found(a), q0).total_cmp(&dist2(st.found(b), q0))),
            };
            return Found {
                best,
                failure: None,
                handover: false,
            };
        }
        let handover = st.degenerate || st.near;
        // Nothing within the limits: is there a solution without them? (The seed of the
        // hand-over, `nearest`, is kept: the check records it only within the limits.)
        st.limits = false;
        st.run();
        let ins = self.axes[2].joint;
        let (lo, hi) = (self.lower[ins], self.upper[ins]);
        let failure = if (0..st.n_found()).any(|k| {
            let q = st.found(k)[ins];
            q >= lo - LIMIT_SLACK && q <= hi + LIMIT_SLACK
        }) {
            // Reachable with the insertion in range: a rotary joint's limit is in the way.
            Failure::JointLimits
        } else if st.n_found() > 0 {
            // Only with an insertion outside its range: outside the workspace.
            Failure::Unreachable
        } else if st.degenerate {
            Failure::Singular
        } else {
            Failure::Unreachable
        };
        st.s.found.clear();
        st.s.errors.clear();
        Found {
            best: None,
            failure: Some(failure),
            handover,
        }
    }
}

impl<K: Kinematics + ?Sized> Search<'_, K> {
    fn dof(&self) -> usize {
        self.cf.lower.len()
    }

    /// Number of solutions found so far.
    pub(super) fn n_found(&self) -> usize {
        // (One error pair per solution: no division by the dof.)
        self.s.errors.len()
    }

    /// Solution `k`.
    pub(super) fn found(&self, k: usize) -> &[f64] {
        let n = self.dof();
        &self.s.found[k * n..(k + 1) * n]
    }

    /// Drops the solutions from the `n`-th on.
    pub(super) fn truncate_found(&mut self, n: usize) {
        let len = n * self.dof();
        self.s.found.truncate(len);
        self.s.errors.truncate(n);
    }

    /// Keeps `q` unless it duplicates a solution already found.
    fn push(&mut self, q: &[f64], pe: f64, oe: f64) {
        let dup = self
            .s
            .found
            .chunks_exact(q.len())
            .any(|f| f.iter().zip(q).all(|(a, b)| (a - b).abs() <= 1e-9));
        if !dup {
            self.s.found.extend_from_slice(q);
            self.s.errors.push((pe, oe));
        }
    }

    /// Checks the first combination by FK (2π copies give the same pose) and keeps every
    /// combination of copies that is new (deferred: collects them all unchecked).
    pub(super) fn emit(&mut self, c: &[Copies; 6]) {
        if self.defer && !self.probing {
            self.defer_candidates(c);
            return;
        }
        let buf = std::mem::take(&mut self.s.buf);
        let q = self.emit_into(c, buf);
        self.s.buf = q;
    }

    /// [`Search::emit`] with `q` as the scratch buffer (returned for reuse).
    fn emit_into(&mut self, c: &[Copies; 6], mut q: Vec<f64>) -> Vec<f64> {
        let cf = self.cf;
        q.resize(cf.lower.len(), 0.0);
        for &j in &cf.passive {
            q[j] = self.q0[j].clamp(cf.lower[j], cf.upper[j]);
        }
        let mut idx = [0usize; 6];
        let mut checked = None;
        loop {
            for k in 0..6 {
                q[cf.axes[k].joint] = c[k].v[idx[k]];
            }
            // A copy moved into the limits is not the same pose: check it like the first.
            let clamped = (0..6).any(|k| c[k].clamped >> idx[k] & 1 == 1);
            if self.probing {
                checked = Some((0.0, 0.0));
            }
            match checked {
                Some((pe, oe)) if !clamped => self.push(&q, pe, oe),
                _ => match self.check(&mut q) {
                    // Copies share the pose of values that passed as computed (not
                    // polished).
                    Some((pe, oe, false)) if !clamped => checked = Some((pe, oe)),
                    // The computed values fail: so do their 2π copies.
                    None if !clamped => return q,
                    _ => {}
                },
            }
            if !next_combination(&mut idx, c) {
                return q;
            }
        }
    }

    /// The deferred [`Search::emit`]: every combination of copies becomes a [`Pending`]
    /// candidate (six values and the distance to q0 over them, no joint vector).
    fn defer_candidates(&mut self, c: &[Copies; 6]) {
        let q0 = &self.q0_axes;
        let group = self.s.pending.last().map_or(0, |p| p.group + 1);
        let mut idx = [0usize; 6];
        loop {
            let v: [f64; 6] = std::array::from_fn(|k| c[k].v[idx[k]]);
            let mut dist = 0.0;
            for k in 0..6 {
                dist += (v[k] - q0[k]) * (v[k] - q0[k]);
            }
            self.s.pending.push(Pending {
                dist,
                v,
                index: self.s.pending.len() as u32,
                group,
                // A copy moved into the limits is not the same pose: checked on its own.
                clamped: (0..6).any(|k| c[k].clamped >> idx[k] & 1 == 1),
            });
            if !next_combination(&mut idx, c) {
                return;
            }
        }
    }

    /// Writes candidate `v` (the six axes' values) as a joint vector into `q`: the passive
    /// joints at q0's values clamped into their limits (as [`Search::emit`] has them).
    fn candidate_q(&self, v: &[f64; 6], q: &mut Vec<f64>) {
        let cf = self.cf;
        // (Every entry is written below: a joint is passive or drives one of the axes.)
        q.resize(cf.lower.len(), 0.0);
        for &j in &cf.passive {
            q[j] = self.q0[j].clamp(cf.lower[j], cf.upper[j]);
        }
        for (ax, x) in cf.axes.iter().zip(v) {
            q[ax.joint] = *x;
        }
    }

    /// The deferred candidates in order of distance to q0, FK-checked (as in
    /// [`Search::emit`], the 2π copies of values that failed fail too) until one passes,
    /// which is then the one found. Every solution is among the candidates, so it is the
    /// solution nearest q0; one FK check instead of one per branch when the nearest
    /// candidate passes.
    pub(super) fn check_nearest_first(&mut self) {
        let mut pending = std::mem::take(&mut self.s.pending);
        let order =
            |a: &Pending, b: &Pending| a.dist.total_cmp(&b.dist).then(a.index.cmp(&b.index));
        // The nearest first; the rest is sorted only when it fails (the same order as
        // sorting them all: the indices are distinct).
        if let Some(m) = (0..pending.len()).min_by(|&a, &b| order(&pending[a], &pending[b])) {
            pending.swap(0, m);
        }
        // Groups (below 64; later ones are always checked) whose values as computed failed:
        // so do their unclamped copies.
        let mut failed = 0u64;
        let bit = |g: u32| 1u64.checked_shl(g).unwrap_or(0);
        let mut q = std::mem::take(&mut self.s.buf);
        for i in 0..pending.len() {
            if i == 1 {
                pending[1..].sort_unstable_by(order);
            }
            let p = pending[i];
            if failed & bit(p.group) != 0 && !p.clamped {
                continue;
            }
            self.candidate_q(&p.v, &mut q);
            if self.check(&mut q).is_some() {
                break;
            }
            if !p.clamped {
                failed |= bit(p.group);
            }
        }
        self.s.buf = q;
        // Back into the scratch (emptied, capacity kept for the next solve).
        pending.clear();
        self.s.pending = pending;
    }

    /// Checks `q` by FK (polishing it when it misses by rounding) and keeps it if it passes;
    /// its pose errors (m, rad) then, and whether it was polished.
    fn check(&mut self, q: &mut [f64]) -> Option<(f64, f64, bool)> {
        let (mut pe, mut oe) = pose_error(&self.kin.fk(q), self.target);
        // (Written to fail on NaN: a NaN pose is never accepted.)
        let polished = !(pe <= VERIFY_TOL && oe <= VERIFY_TOL);
        if polished {
            if self.limits && self.s.nearest.is_none_or(|n| pe + oe < n) {
                self.s.nearest = Some(pe + oe);
                self.s.nearest_q.clear();
                self.s.nearest_q.extend_from_slice(q);
            }
            // Near a degenerate configuration rounding can leave a true solution just above
            // the tolerance: refine it numerically (within the limits) and check it again.
            if !(self.limits && pe < 1e-6 && oe < 1e-6) {
                return None;
            }
            if !crate::ik::dls::polish(self.kin, q, self.target, VERIFY_TOL * 0.1) {
                return None;
            }
            (pe, oe) = pose_error(&self.kin.fk(q), self.target);
            if !(pe <= VERIFY_TOL && oe <= VERIFY_TOL) {
                return None;
            }
        }
        self.push(q, pe, oe);
        Some((pe, oe, polished))
    }
}
