//! The two configurations where the closed form's construction degenerates into a
//! one-parameter family of solutions (RCM arms with a wrist offset a > 0):
//!
//! * **W = C** (the wrist point at the RCM; PSM: insertion 0.0156 m). The target still fixes
//!   the common normal `n` (`Y - C = a n`) and the wrist-yaw axis, hence `X = R1 R2 R4 R5`
//!   and the wrist-pitch axis `X u5` through C; the insertion is fixed, and the shaft can be
//!   any direction `s` perpendicular to `X u5` (turning the arm about the wrist-pitch axis,
//!   which the wrist pitch undoes). Given `s`: yaw and pitch by subproblem 2 (`R1 R2 d = s`),
//!   roll by subproblem 1 (`R4 u5 = (R1 R2)^T X u5`), wrist pitch from `R4 R5 = (R1 R2)^T X`.
//! * **The wrist-yaw axis through C** (PSM: wrist pitch 0 at insertion 0.0065 m, the tool tip
//!   at the RCM, or 0.0247 m; generally `cos(wrist pitch) = a / (0.0156 - insertion)`). The
//!   plane of the axis and C no longer fixes the common normal: `n` is any direction
//!   perpendicular to the axis, `W = Y - a n`, and the usual construction runs from W (the
//!   insertion is the same for every member).
//!
//! Parametrisation: the angle psi of `s` (resp. `n`) in its plane, measured from the
//! projection of q0's shaft (resp. common normal). Which member is returned: the one nearest
//! q0 in joint space (sum of squares), found over psi = 0 (q0's own direction, exactly q0's
//! configuration when q0 is a member), a 64-point grid and a golden-section refinement around
//! the best grid point; all its branches and 2π copies are kept. Near such a configuration
//! (within `NEAR_TOL`), when the construction found nothing through rounding, the member at
//! q0's direction is polished numerically instead.

use std::f64::consts::TAU;

use nalgebra::{Matrix3, Vector3};

use super::{Copies, NO_COPIES, Search};
use crate::ik::log::{rot, subproblem1_xy, subproblem2_z};
use crate::kinematics::Kinematics;

/// Grid points over the circle of directions.
const GRID: usize = 64;
/// Grid points when the coarse grid found no member within the joint limits.
const FINE_GRID: usize = 512;
/// Golden-section steps around the best grid point (interval shrinks by 0.618 per step).
const REFINE: usize = 24;

/// Which family, with what the target fixes.
#[derive(Clone, Copy)]
enum Family {
    /// W = C: `x = R1 R2 R4 R5`, `u5t = x u5`, `u5r = R_T R_M^T u5`; parameter: the shaft
    /// direction.
    Shaft {
        x: Matrix3<f64>,
        u5t: Vector3<f64>,
        u5r: Vector3<f64>,
    },
    /// Wrist-yaw axis through C: parameter: the common normal's direction.
    Normal {
        y: Vector3<f64>,
        u6c: Vector3<f64>,
        u5r: Vector3<f64>,
    },
}

/// A unit vector perpendicular to the unit vector `u`, from `v` when `v` has a usable part
/// perpendicular to `u` (then `v`'s direction, projected).
fn perpendicular(u: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let p = v - u * u.dot(v);
    if p.norm() > 1e-9 {
        return p.normalize();
    }
    // Any: the coordinate axis least aligned with u.
    let k = (0..3)
        .min_by(|&i, &j| u[i].abs().total_cmp(&u[j].abs()))
        .unwrap_or(0);
    let mut e = Vector3::zeros();
    e[k] = 1.0;
    (e - u * u.dot(&e)).normalize()
}

impl<K: Kinematics + ?Sized> Search<'_, K> {
    /// Effective rotation `R1 R2` (`upto` = 2) or `R1 R2 R4 R5` (`upto` = 5) at q0.
    fn q0_rotation(&self, upto: usize) -> Matrix3<f64> {
        let mut r = Matrix3::identity();
        for (k, ax) in self.cf.axes.iter().enumerate().take(upto) {
            if k == 2 {
                continue;
            }
            r *= rot(&ax.u, ax.gain * self.q0[ax.joint] + ax.offset);
        }
        r
    }

    /// W = C (see the module documentation); `continuum` when the target is on the family
    /// (else only the member at q0's shaft direction, to be polished).
    pub(super) fn shaft_family(
        &mut self,
        y: &Vector3<f64>,
        u6c: &Vector3<f64>,
        u5r: &Vector3<f64>,
        continuum: bool,
    ) {
        if self.defer {
            // A deferred search starts over without deferral (see `ClosedForm::search`).
            return;
        }
        let cf = self.cf;
        let a6 = cf.axes[5];
        let yc = y - cf.c;
        // Y lies at distance a from C, perpendicular to the wrist-yaw axis (up to |W - C|).
        let slack = 2.0 * super::NEAR_TOL;
        if (yc.norm() - cf.a).abs() > slack || yc.dot(u6c).abs() > slack {
            return;
        }
        let frame = |e1: Vector3<f64>, e2: Vector3<f64>| {
            let e1 = e1.normalize();
            let e2 = (e2 - e1 * e1.dot(&e2)).normalize();
            Matrix3::from_columns(&[e1, e2, e1.cross(&e2)])
        };
        // X maps the home common normal and wrist-yaw axis onto the target's.
        let x = frame(yc, *u6c) * frame(cf.n0, a6.u).transpose();
        let u5t = x * cf.axes[4].u;
        let s0 = self.q0_rotation(2) * cf.axes[2].u;
        let e1 = perpendicular(&u5t, &s0);
        let e2 = u5t.cross(&e1);
        self.family(&Family::Shaft { x, u5t, u5r: *u5r }, &e1, &e2, continuum);
    }

    /// Wrist-yaw axis through C (see the module documentation).
    pub(super) fn normal_family(
        &mut self,
        y: &Vector3<f64>,
        u6c: &Vector3<f64>,
        u5r: &Vector3<f64>,
        continuum: bool,
    ) {
        if self.defer {
            // A deferred search starts over without deferral (see `ClosedForm::search`).
            return;
        }
        let n = self.q0_rotation(5) * self.cf.n0;
        let e1 = perpendicular(u6c, &n);
        let e2 = u6c.cross(&e1);
        let fam = Family::Normal {
            y: *y,
            u6c: *u6c,
            u5r: *u5r,
        };
        self.family(&fam, &e1, &e2, continuum);
    }

    /// Emits the member of `fam` nearest q0 (or, when not `continuum` or not enforcing the
    /// limits, the first member found, q0's direction first).
    fn family(&mut self, fam: &Family, e1: &Vector3<f64>, e2: &Vector3<f64>, continuum: bool) {
        let dir = |psi: f64| {
            let (s, c) = poekin_math::sin_cos(psi);
            e1 * c + e2 * s
        };
        let before = self.n_found();
        if !continuum || !self.limits {
            // The first member that passes (polished, when near the family), q0's first.
            for k in 0..GRID {
                self.member(fam, &dir(TAU * k as f64 / GRID as f64));
                if self.n_found() > before {
                    return;
                }
            }
            return;
        }
        // Distance to q0 of the nearest solution at psi (infinite when none), discarding them.
        let probe = |st: &mut Self, psi: f64| -> f64 {
            st.probing = true;
            st.member(fam, &dir(psi));
            st.probing = false;
            let d = (before..st.n_found())
                .map(|k| {
                    st.found(k)
                        .iter()
                        .zip(st.q0)
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum::<f64>()
                })
                .fold(f64::INFINITY, f64::min);
            st.truncate_found(before);
            d
        };
        let mut best = (probe(self, 0.0), 0.0);
        if best.0 > 1e-20 {
            let mut h = TAU / GRID as f64;
            for grid in [GRID, FINE_GRID] {
                // The fine grid only when the joint limits leave a gap the coarse one missed.
                if grid == FINE_GRID && best.0.is_finite() {
                    break;
                }
                h = TAU / grid as f64;
                for k in 1..grid {
                    let psi = h * k as f64;
                    let d = probe(self, psi);
                    if d < best.0 {
                        best = (d, psi);
                    }
                }
            }
            if best.0.is_finite() {
                // Golden section on [psi - h, psi + h] around the best grid point.
                let g = 0.5 * (5f64.sqrt() - 1.0);
                let (mut lo, mut hi) = (best.1 - h, best.1 + h);
                let mut m1 = hi - g * (hi - lo);
                let mut m2 = lo + g * (hi - lo);
                let (mut f1, mut f2) = (probe(self, m1), probe(self, m2));
                for _ in 0..REFINE {
                    if f1 <= f2 {
                        hi = m2;
                        (m2, f2) = (m1, f1);
                        m1 = hi - g * (hi - lo);
                        f1 = probe(self, m1);
                    } else {
                        lo = m1;
                        (m1, f1) = (m2, f2);
                        m2 = lo + g * (hi - lo);
                        f2 = probe(self, m2);
                    }
                }
                for (f, m) in [(f1, m1), (f2, m2)] {
                    if f < best.0 {
                        best = (f, m);
                    }
                }
            }
        }
        if best.0.is_finite() {
            self.member(fam, &dir(best.1));
        }
    }

    /// Every solution of the member of `fam` with direction `v` (unit).
    fn member(&mut self, fam: &Family, v: &Vector3<f64>) {
        let cf = self.cf;
        let [a1, a2, a3, a4, a5, _] = cf.axes;
        match *fam {
            Family::Normal { y, u6c, u5r } => {
                self.wrist_point(&(y - v * cf.a), &y, &u6c, &u5r);
            }
            Family::Shaft { x, u5t, u5r } => {
                let d = a3.u;
                let mut c: [Copies; 6] = [NO_COPIES; 6];
                c[2] = self.copies(2, -cf.lambda0);
                if c[2].n == 0 {
                    return;
                }
                let mut zs = [Vector3::zeros(); 2];
                let nz = subproblem2_z(&a1.u, &a2.u, &d, v, &mut zs);
                for z in &zs[..nz] {
                    let (Some(t2), Some(t1)) =
                        (subproblem1_xy(&a2.u, &d, z), subproblem1_xy(&a1.u, z, v))
                    else {
                        continue;
                    };
                    c[1] = self.copies_sc(1, &t2);
                    c[0] = self.copies_sc(0, &t1);
                    if c[0].n == 0 || c[1].n == 0 {
                        continue;
                    }
                    let r12t = |v: &Vector3<f64>| t2.rot_t(&a2.u, &t1.rot_t(&a1.u, v));
                    let Some(t4) = subproblem1_xy(&a4.u, &a5.u, &r12t(&u5t)) else {
                        continue;
                    };
                    // R5 d = (R1 R2 R4)^T x d.
                    let r5d = t4.rot_t(&a4.u, &r12t(&(x * d)));
                    let Some(t5) = subproblem1_xy(&a5.u, &d, &r5d) else {
                        continue;
                    };
                    c[3] = self.copies_sc(3, &t4);
                    if c[3].n == 0 {
                        continue;
                    }
                    self.finish(&mut c, &t4, &t5, &r12t(&u5r));
                }
            }
        }
    }
}
