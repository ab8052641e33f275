//! The closed form on axes that are not coordinate axes: the classic PSM with its base
//! moved by a rigid transform g (every screw through the adjoint of g, the home pose
//! premultiplied by g; the DH table, which would now disagree, dropped). The shipped specs
//! have coordinate axes only, for which the closed form rotates vectors by a shortcut; this
//! runs its general path and compares with the untransformed arm: the same joint values
//! (the nearest solution to the same q0) for the moved targets.

use crate::common::*;
use nalgebra::{Matrix4, Rotation3, Vector3};
use poekin::Kinematics;
use poekin::Robot;
use poekin::ik::{Ik, Method};

/// The numbers in `[a, b, c]` after `key = ` on `line`.
fn triple(line: &str, key: &str) -> Option<Vector3<f64>> {
    let rest = line
        .trim()
        .strip_prefix(key)?
        .trim()
        .strip_prefix('=')?
        .trim();
    let inner = rest.strip_prefix('[')?.strip_suffix(']')?;
    let v: Vec<f64> = inner
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect();
    Some(Vector3::new(v[0], v[1], v[2]))
}

/// The classic spec with its base moved by `g`.
fn moved_spec(g: &Matrix4<f64>) -> String {
    let text = std::fs::read_to_string(spec_path("psm-spec/psm-classic.toml")).unwrap();
    let r = g.fixed_view::<3, 3>(0, 0).into_owned();
    let p = Vector3::new(g[(0, 3)], g[(1, 3)], g[(2, 3)]);
    let fmt = |v: &Vector3<f64>| format!("[{:e}, {:e}, {:e}]", v.x, v.y, v.z);
    let mut out = String::new();
    let mut omega = None;
    let mut home_rows: Vec<Vec<f64>> = Vec::new();
    let mut in_home = false;
    for line in text.lines() {
        if line.starts_with("[dh]") {
            break;
        }
        if let Some(w) = triple(line, "omega") {
            omega = Some(w);
            out += &format!("omega = {}\n", fmt(&(r * w)));
        } else if let Some(v) = triple(line, "v") {
            // Ad_g (omega, v) = (R omega, p × R omega + R v).
            let w = r * omega.take().expect("omega before v");
            out += &format!("v = {}\n", fmt(&(p.cross(&w) + r * v)));
        } else if line.trim() == "home = [" {
            in_home = true;
        } else if in_home && line.trim() == "]" {
            in_home = false;
            let h = Matrix4::from_fn(|i, j| home_rows[i][j]);
            let m = g * h;
            out += "home = [\n";
            for i in 0..4 {
                out += &format!(
                    "  [{:e}, {:e}, {:e}, {:e}],\n",
                    m[(i, 0)],
                    m[(i, 1)],
                    m[(i, 2)],
                    m[(i, 3)]
                );
            }
            out += "]\n";
            home_rows.clear();
        } else if in_home {
            let inner = line.trim().trim_end_matches(',');
            let inner = inner.strip_prefix('[').unwrap().strip_suffix(']').unwrap();
            home_rows.push(
                inner
                    .split(',')
                    .map(|x| x.trim().parse().unwrap())
                    .collect(),
            );
        } else {
            out += line;
            out += "\n";
        }
    }
    out
}

#[test]
fn moved_base_gives_the_same_joint_values() {
    let axis = Vector3::new(0.3, -0.5, 0.81).normalize();
    let mut g: Matrix4<f64> =
        Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 0.7).to_homogeneous();
    g[(0, 3)] = 0.11;
    g[(1, 3)] = -0.05;
    g[(2, 3)] = 0.2;
    let moved = Robot::from_source(&moved_spec(&g), "moved-psm-classic.toml").unwrap();
    let plain = robot("psm-spec/psm-classic.toml");
    let (fm, fp) = (moved.frame(None).unwrap(), plain.frame(None).unwrap());
    let mut ik_m = Ik::for_robot(&moved, fm).unwrap();
    let mut ik_p = Ik::for_robot(&plain, fp).unwrap();
    assert!(ik_m.closed_form().is_ok(), "{:?}", ik_m.closed_form().err());
    let (lo, hi) = (
        ik_p.kinematics().lower().to_vec(),
        ik_p.kinematics().upper().to_vec(),
    );
    let mut rng = Rng(41);
    let mut q = vec![0.0; lo.len()];
    for n in 0..300 {
        for i in 0..q.len() {
            q[i] = rng.uniform(lo[i], hi[i]);
        }
        let t = plain.fk(fp, &q).unwrap();
        let tm = moved.fk(fm, &q).unwrap();
        // The moved arm is the plain one seen from another base.
        assert!((tm - g * t).abs().max() < 1e-12, "moved FK at {q:?}");
        let q0: Vec<f64> = (0..q.len()).map(|i| rng.uniform(lo[i], hi[i])).collect();
        let rp = ik_p.solve(&Method::ClosedForm, &t, Some(&q0)).unwrap();
        let rm = ik_m.solve(&Method::ClosedForm, &tm, Some(&q0)).unwrap();
        assert!(rp.converged && rm.converged, "#{n}: {rp:?} {rm:?}");
        assert!(
            rm.position_error <= 1e-9 && rm.orientation_error <= 1e-9,
            "#{n}: {rm:?}"
        );
        assert!(rm.within(&lo, &hi), "#{n}: {:?}", rm.q);
        let d =
            rp.q.iter()
                .zip(&rm.q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        assert!(d < 1e-7, "#{n}: plain {:?}, moved {:?}", rp.q, rm.q);
        // Every solution, not only the nearest.
        let (sp, sm) = (
            ik_p.solve_all(&t, Some(&q0)).unwrap(),
            ik_m.solve_all(&tm, Some(&q0)).unwrap(),
        );
        assert_eq!(sp.len(), sm.len(), "#{n}: solution counts");
        for (a, b) in sp.iter().zip(&sm) {
            let d = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(d < 1e-7, "#{n}: {a:?} vs {b:?}");
        }
    }
}
