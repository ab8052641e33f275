//! The analytic construction (see the module documentation of `closed_form`): wrist-yaw
//! axis and common-normal foot from the target, the wrist point, then insertion, yaw and
//! pitch, roll and wrist pitch, wrist yaw, each angle as its sine and cosine (rotations
//! applied to vectors), pruned by the joint limits before its `atan2`.

use nalgebra::Vector3;

use super::{Copies, DEGENERATE_TOL, LIMIT_SLACK, NEAR_TOL, NO_COPIES, Search};
use crate::ik::log::{SinCos, subproblem1_xy, subproblem2_xy};
use crate::ik::{Kinematics, translation};

impl<K: Kinematics + ?Sized> Search<'_, K> {
    /// Joint values of axis `k` for the effective value `theta`.
    #[inline(always)]
    pub(super) fn copies(&self, k: usize, theta: f64) -> Copies {
        let ax = &self.cf.axes[k];
        // (Times the precomputed reciprocal: exact for the PSMs' gains of ±1.)
        let q = (theta - ax.offset) * self.cf.inv_gain[k];
        if self.limits && k == 2 {
            let (lo, hi) = (self.cf.lower[ax.joint], self.cf.upper[ax.joint]);
            if q < lo - LIMIT_SLACK || q > hi + LIMIT_SLACK {
                // Outside the range (the usual fate of one of the two signs): no copy.
                return NO_COPIES;
            }
        }
        if self.limits
            && let Some((lo, hi)) = self.cf.single[k]
            && q >= lo
            && q <= hi
        {
            // The one copy, as `copies_of` finds it: the insertion as it is; a revolute
            // joint's first step `s` is 0 (its range is shorter than the period), and
            // `q + 0.0` is what it stores (+0 for -0).
            let x = if k == 2 { q } else { q + 0.0 };
            return Copies {
                v: [x; 4],
                n: 1,
                clamped: 0,
            };
        }
        self.copies_of(k, q)
    }

    /// [`Search::copies`] of the joint value `q` (any copy count, clamping).
    #[inline(never)]
    fn copies_of(&self, k: usize, q: f64) -> Copies {
        let ax = &self.cf.axes[k];
        let mut c = Copies {
            v: [q; 4],
            n: 1,
            clamped: 0,
        };
        if !self.limits {
            return c;
        }
        let (lo, hi) = (self.cf.lower[ax.joint], self.cf.upper[ax.joint]);
        if k == 2 {
            if q < lo - LIMIT_SLACK || q > hi + LIMIT_SLACK {
                c.n = 0;
            }
            c.v[0] = q.clamp(lo, hi);
            c.clamped = u8::from(c.v[0] != q);
            return c;
        }
        // A continuous joint: the copies within one turn around 0.
        let (lo, hi, period) = self.cf.turns[k];
        // The first copy at or above lo - slack: ceil by truncation (|t| is small; `ceil`
        // is a library call on baseline x86-64).
        let t = (lo - LIMIT_SLACK - q) / period;
        let mut s = t as i64;
        if (s as f64) < t {
            s += 1;
        }
        c.n = 0;
        loop {
            let x = q + s as f64 * period;
            // (Also stops at a NaN.)
            if c.n == 4 || x.is_nan() || x > hi + LIMIT_SLACK {
                break;
            }
            s += 1;
            c.v[c.n] = x.clamp(lo, hi);
            if c.v[c.n] != x {
                c.clamped |= 1 << c.n;
            }
            c.n += 1;
        }
        c
    }

    /// [`Search::copies`] of an angle given by its sine and cosine; none, without an
    /// `atan2`, when the limit arc of the axis excludes it (and the limits are enforced).
    pub(super) fn copies_sc(&self, k: usize, t: &SinCos) -> Copies {
        if self.limits
            && let Some([cm, sm, ch]) = self.cf.arcs[k]
            && t.cos * cm + t.sin * sm < ch
        {
            return NO_COPIES;
        }
        self.copies(k, t.theta())
    }

    pub(super) fn run(&mut self) {
        let cf = self.cf;
        let rt = self.target.fixed_view::<3, 3>(0, 0).into_owned();
        let pt = translation(self.target);
        let y = rt * cf.y0_tool + pt;
        // The target's wrist-yaw and wrist-pitch directions: R_T R_M^T u6, R_T R_M^T u5.
        let u6c = rt * cf.u6_tool;
        let u5r = rt * cf.u5_tool;
        if cf.a == 0.0 {
            self.wrist_point(&y, &y, &u6c, &u5r);
            return;
        }
        // The common normal lies in the plane of the wrist-yaw axis and C: its direction is
        // C - Y without the component along the axis, unless the axis passes through C.
        let cv = cf.c - y;
        let cp = cv - u6c * u6c.dot(&cv);
        let l = cp.norm();
        let before = self.n_found();
        if l >= DEGENERATE_TOL {
            let nh = cp * (1.0 / l);
            self.wrist_point(&(y + nh * cf.a), &y, &u6c, &u5r);
            self.wrist_point(&(y - nh * cf.a), &y, &u6c, &u5r);
        }
        if l < DEGENERATE_TOL {
            // The axis passes through C: the common normal is any direction perpendicular
            // to it, a continuum of solutions.
            self.degenerate = true;
            self.normal_family(&y, &u6c, &u5r, true);
        } else if l < NEAR_TOL {
            self.near = true;
            if self.n_found() == before {
                // Rounding near the degeneracy: a member of the family seeds the polish.
                self.normal_family(&y, &u6c, &u5r, false);
            }
        }
    }

    /// The solutions with wrist point `w` (and common-normal foot `y`; `u6c`, `u5r`: the
    /// target's `R_T R_M^T u6`, `R_T R_M^T u5`): insertion, yaw and pitch from `w - C`,
    /// then the wrist.
    pub(super) fn wrist_point(
        &mut self,
        w: &Vector3<f64>,
        y: &Vector3<f64>,
        u6c: &Vector3<f64>,
        u5r: &Vector3<f64>,
    ) {
        let cf = self.cf;
        let y = *y;
        // (By reference: a copy of the six axes costs as much as a subproblem.)
        let [a1, _, _, a4, a5, a6] = &cf.axes;
        let dirs = &cf.dirs;
        let mut zs = [Vector3::zeros(); 2];
        let mut rw = [None; 2];
        let before = self.n_found();
        let dw = w - cf.c;
        let r = dw.norm();
        if r >= DEGENERATE_TOL {
            for sigma in [1.0, -1.0] {
                let c2 = self.copies(2, sigma * r - cf.lambda0);
                if c2.n == 0 {
                    continue;
                }
                let s = dw * (sigma / r);
                if cf.a > 0.0 && self.limits && r >= NEAR_TOL {
                    // The wrist pitch is fixed up to its sign by the angle between the shaft
                    // and the common normal: prune the branch if neither sign is in limits
                    // (not near W = C, where rounding blurs the shaft direction).
                    let cos_phi = (y - w).dot(&s) * cf.inv_a;
                    if !cf
                        .pitch_cos
                        .iter()
                        .any(|&(lo, hi)| cos_phi >= lo && cos_phi <= hi)
                    {
                        continue;
                    }
                }
                // (Made after the prefilters: most branches end before.)
                let mut c = [NO_COPIES; 6];
                c[2] = c2;
                let nz = cf.sp_shaft.z(&s, &mut zs);
                for z in &zs[..nz] {
                    let Some(t2) = cf.sp_pitch.solve(z) else {
                        continue;
                    };
                    c[1] = self.copies_sc(1, &t2);
                    if c[1].n == 0 {
                        continue;
                    }
                    let Some(t1) = subproblem1_xy(&a1.u, z, &s) else {
                        self.degenerate = true;
                        continue;
                    };
                    c[0] = self.copies_sc(0, &t1);
                    if c[0].n == 0 {
                        continue;
                    }
                    // (R1 R2)^T v: the target's directions in link-2 coordinates.
                    let r12t = |v: &Vector3<f64>| dirs[1].rot_t(&t2, &dirs[0].rot_t(&t1, v));
                    let xu6 = r12t(u6c);
                    let v5 = r12t(u5r);
                    if cf.a > 0.0 {
                        // Roll and wrist pitch at once: R4 R5 maps u6 to xu6 and n0 to the
                        // common normal n2 (link-2 coordinates), so R4 u5 is their cross
                        // product (with the home sign), then subproblem 1 twice.
                        let n2 = r12t(&(y - w)) * cf.inv_a;
                        let u5c = n2.cross(&xu6) * cf.s0;
                        let Some(t4) = cf.sp_roll.solve(&u5c) else {
                            self.degenerate = true;
                            continue;
                        };
                        c[3] = self.copies_sc(3, &t4);
                        if c[3].n == 0 {
                            continue;
                        }
                        let Some(t5) = cf.sp_wrist_pitch.solve(&dirs[3].rot_t(&t4, &xu6)) else {
                            self.degenerate = true;
                            continue;
                        };
                        self.finish(&mut c, &t4, &t5, &v5);
                        continue;
                    }
                    let n45 = subproblem2_xy(&a4.u, &a5.u, &a6.u, &xu6, &mut rw);
                    for (t4, t5) in rw[..n45].iter().flatten() {
                        c[3] = self.copies_sc(3, t4);
                        if c[3].n == 0 {
                            continue;
                        }
                        self.finish(&mut c, t4, t5, &v5);
                    }
                }
            }
        }
        if r < DEGENERATE_TOL {
            self.degenerate = true;
        }
        if cf.a == 0.0 {
            return;
        }
        if r < DEGENERATE_TOL {
            // W = C: the shaft is any direction perpendicular to the wrist-pitch axis.
            self.shaft_family(&y, u6c, u5r, true);
        } else if r < NEAR_TOL {
            self.near = true;
            if self.n_found() == before {
                self.shaft_family(&y, u6c, u5r, false);
            }
        }
    }

    /// Given roll and wrist pitch (`c[0..4]` done) and `v5 = (R1 R2)^T R_T R_M^T u5`, finds
    /// the wrist yaw (`R6 u5 = (R4 R5)^T v5`) and emits the solution if every joint has a
    /// value within the limits.
    pub(super) fn finish(
        &mut self,
        c: &mut [Copies; 6],
        t4: &SinCos,
        t5: &SinCos,
        v5: &Vector3<f64>,
    ) {
        let cf = self.cf;
        c[4] = self.copies_sc(4, t5);
        if c[4].n == 0 {
            return;
        }
        let v = cf.dirs[4].rot_t(t5, &cf.dirs[3].rot_t(t4, v5));
        let Some(t6) = cf.sp_wrist_yaw.solve(&v) else {
            self.degenerate = true;
            return;
        };
        c[5] = self.copies_sc(5, &t6);
        if c[5].n == 0 {
            return;
        }
        self.emit(c);
    }
}
