//! The Paden–Kahan subproblems of the closed form with their fixed inputs precomputed: in
//! `construct` the axes and the vector being rotated are often fixed by the model (the
//! insertion direction about the pitch axis, the wrist axes about each other), so only the
//! target-dependent half of the arithmetic runs per solve. Same operations in the same order
//! as `ik::log`'s general versions, so the results are bit-identical (tested below).

use nalgebra::Vector3;

use crate::ik::log::{SinCos, subproblem1_xy_projected};

/// Subproblem 1 `rot(w, theta) u = v` for a fixed `w` and `u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sp1 {
    w: Vector3<f64>,
    /// `u` without its component along `w`, and its squared length.
    up: Vector3<f64>,
    nu: f64,
}

impl Sp1 {
    pub(crate) fn new(w: &Vector3<f64>, u: &Vector3<f64>) -> Sp1 {
        let up = u - w * w.dot(u);
        Sp1 {
            w: *w,
            up,
            nu: up.norm_squared(),
        }
    }

    /// `log::subproblem1_xy(w, u, v)`.
    #[inline]
    pub(crate) fn solve(&self, v: &Vector3<f64>) -> Option<SinCos> {
        subproblem1_xy_projected(&self.w, &self.up, self.nu, v)
    }
}

/// Subproblem 2 `rot(w1, theta1) rot(w2, theta2) p = q` for fixed `w1`, `w2`, `p`: its
/// intermediate points `z` (`log::subproblem2_z`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sp2 {
    w1: Vector3<f64>,
    w2: Vector3<f64>,
    c12: f64,
    den: f64,
    /// `1 / den`.
    inv_den: f64,
    /// `w2 · p`, `|p|^2`.
    w2p: f64,
    pp: f64,
    /// `w1 × w2` and the reciprocal of its squared length.
    x: Vector3<f64>,
    inv_x2: f64,
}

impl Sp2 {
    pub(crate) fn new(w1: &Vector3<f64>, w2: &Vector3<f64>, p: &Vector3<f64>) -> Sp2 {
        let c12 = w1.dot(w2);
        let x = w1.cross(w2);
        Sp2 {
            w1: *w1,
            w2: *w2,
            c12,
            den: c12 * c12 - 1.0,
            inv_den: 1.0 / (c12 * c12 - 1.0),
            w2p: w2.dot(p),
            pp: p.norm_squared(),
            x,
            inv_x2: 1.0 / x.norm_squared(),
        }
    }

    /// `log::subproblem2_z(w1, w2, p, q, out)`: writes the points into `out`, returns how
    /// many (0, 1 in the tangent case, 2).
    #[inline]
    pub(crate) fn z(&self, q: &Vector3<f64>, out: &mut [Vector3<f64>; 2]) -> usize {
        let c12 = self.c12;
        if self.den.abs() < 1e-12 {
            return 0;
        }
        let w1q = self.w1.dot(q);
        let alpha = (c12 * self.w2p - w1q) * self.inv_den;
        let beta = (c12 * w1q - self.w2p) * self.inv_den;
        let g2 = (self.pp - alpha * alpha - beta * beta - 2.0 * alpha * beta * c12) * self.inv_x2;
        if g2 < -1e-12 {
            return 0;
        }
        let g = g2.max(0.0).sqrt();
        let base = self.w1 * alpha + self.w2 * beta;
        out[0] = base + self.x * g;
        if g == 0.0 {
            return 1;
        }
        out[1] = base - self.x * g;
        2
    }
}

/// A fixed unit axis, recognised once when it is a coordinate axis (as every axis of the
/// shipped PSM specs is): a fast path of Rodrigues' formula (`SinCos::rot_t`, the vector
/// form of `poekin_model::geometry::so3::rot_sc`), which about a coordinate axis touches two
/// components instead of nine products.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Dir {
    /// `sign * e_i`.
    Coord {
        i: u8,
        sign: f64,
    },
    General(Vector3<f64>),
}

impl Dir {
    pub(crate) fn new(w: &Vector3<f64>) -> Dir {
        for i in 0..3 {
            let others_zero = (0..3).all(|j| j == i || w[j] == 0.0);
            if others_zero && w[i].abs() == 1.0 {
                return Dir::Coord {
                    i: i as u8,
                    sign: w[i],
                };
            }
        }
        Dir::General(*w)
    }

    /// `t.rot_t(w, v)` (`rot(w, theta)^T v`), with the same roundings for a coordinate axis
    /// as the general formula `v c - (w × v) s + w (w·v)(1 - c)` has there (its other
    /// terms are exact zeros): bit-identical up to the sign of zero components.
    #[inline(always)]
    pub(crate) fn rot_t(&self, t: &SinCos, v: &Vector3<f64>) -> Vector3<f64> {
        let (c, s) = (t.cos, t.sin);
        match *self {
            Dir::General(w) => t.rot_t(&w, v),
            Dir::Coord { i, sign } => {
                let ss = sign * s;
                let (x, y, z) = (v.x, v.y, v.z);
                match i {
                    0 => Vector3::new(x * c + x * (1.0 - c), y * c + z * ss, z * c - y * ss),
                    1 => Vector3::new(x * c - z * ss, y * c + y * (1.0 - c), z * c + x * ss),
                    _ => Vector3::new(x * c + y * ss, y * c - x * ss, z * c + z * (1.0 - c)),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ik::log::{subproblem1_xy, subproblem2_z};
    use crate::sample::SplitMix64;

    fn unit(rng: &mut SplitMix64) -> Vector3<f64> {
        let v = Vector3::new(
            2.0 * rng.next_f64() - 1.0,
            2.0 * rng.next_f64() - 1.0,
            2.0 * rng.next_f64() - 1.0,
        );
        v.normalize()
    }

    /// The precomputed forms give exactly what the general subproblems give, on random
    /// solvable and unsolvable inputs, coordinate axes and the tangent case included.
    #[test]
    fn bit_identical_to_the_general_subproblems() {
        let mut rng = SplitMix64(77);
        let e = [Vector3::x(), Vector3::y(), Vector3::z(), -Vector3::y()];
        let (mut n1, mut n2) = (0, 0);
        for i in 0..20_000 {
            let (w1, w2, p) = if i % 4 == 0 {
                (e[i % 3], e[(i / 4 + 1) % 4], e[(i / 8) % 3])
            } else {
                (unit(&mut rng), unit(&mut rng), unit(&mut rng))
            };
            // Solvable targets (a rotation of p) and arbitrary unit vectors.
            let q = if i % 2 == 0 {
                let (a, b) = (6.0 * rng.next_f64() - 3.0, 6.0 * rng.next_f64() - 3.0);
                crate::ik::log::rot(&w1, a) * (crate::ik::log::rot(&w2, b) * p)
            } else {
                unit(&mut rng)
            };
            let sp1 = Sp1::new(&w1, &p);
            assert_eq!(
                sp1.solve(&q),
                subproblem1_xy(&w1, &p, &q),
                "sp1 {w1} {p} {q}"
            );
            n1 += usize::from(sp1.solve(&q).is_some());
            let (mut a, mut b) = ([Vector3::zeros(); 2], [Vector3::zeros(); 2]);
            let na = Sp2::new(&w1, &w2, &p).z(&q, &mut a);
            let nb = subproblem2_z(&w1, &w2, &p, &q, &mut b);
            assert_eq!((na, &a[..na]), (nb, &b[..nb]), "sp2 {w1} {w2} {p} {q}");
            n2 += na;
        }
        // Both kinds of outcome occurred.
        assert!(n1 > 10_000 && n1 < 20_000, "{n1}");
        assert!(n2 > 5_000, "{n2}");
        // The tangent case: one point.
        let (w1, w2, p) = (Vector3::z(), Vector3::x(), Vector3::y());
        let mut a = [Vector3::zeros(); 2];
        assert_eq!(Sp2::new(&w1, &w2, &p).z(&Vector3::z(), &mut a), 1);
    }

    /// `Dir::rot_t` equals `SinCos::rot_t` bit for bit on vectors without zero components,
    /// for all six signed coordinate axes and a general one.
    #[test]
    fn coordinate_rotations_bit_identical() {
        let mut rng = SplitMix64(78);
        let mut axes: Vec<Vector3<f64>> = Vec::new();
        for i in 0..3 {
            for sign in [1.0, -1.0] {
                let mut w = Vector3::zeros();
                w[i] = sign;
                assert_eq!(Dir::new(&w), Dir::Coord { i: i as u8, sign });
                axes.push(w);
            }
        }
        let g = Vector3::new(0.6, 0.0, -0.8);
        assert!(matches!(Dir::new(&g), Dir::General(_)));
        axes.push(g);
        for w in &axes {
            let dir = Dir::new(w);
            for _ in 0..5000 {
                let theta = 8.0 * rng.next_f64() - 4.0;
                let u = w.cross(&unit(&mut rng));
                let t = crate::ik::log::subproblem1_xy(w, &u, &(crate::ik::log::rot(w, theta) * u))
                    .expect("solvable");
                let v = unit(&mut rng) * 10f64.powf(6.0 * rng.next_f64() - 3.0);
                assert_eq!(dir.rot_t(&t, &v), t.rot_t(w, &v), "{w} {v}");
            }
        }
    }
}
