//! Accuracy of the closed-form IK on many random reachable targets (FK of random
//! configurations within the limits): the pose of the returned solution equals the target to
//! 1e-12, and `solve` (which FK-checks only the candidate nearest q0 when it passes) returns
//! the nearest of every verified solution that `solve_all` finds (each of those FK-checked),
//! from the default q0 and from a random one.

use crate::common::*;
use poekin::ik::{Ik, Method};

#[test]
fn closed_form_solutions_reproduce_the_target_to_1e_12() {
    for (spec, frame) in [
        ("psm-spec/psm-classic.toml", "tool_tip"),
        ("psm-spec/psm.toml", "tool"),
    ] {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let mut ik = Ik::for_robot(&robot, f).unwrap();
        let mut rng = Rng(2027);
        let mut worst: f64 = 0.0;
        for n in 0..1500 {
            let q = rng.q_within_limits(&robot);
            let t = robot.fk(f, &q).unwrap();
            let q0 = rng.q_within_limits(&robot);
            for start in [None, Some(q0.as_slice())] {
                let r = ik.solve(&Method::ClosedForm, &t, start).unwrap();
                assert!(r.converged, "{spec} #{n}: no solution for {q:?}");
                let d = max_diff(&dyn4(&robot.fk(f, &r.q).unwrap()), &dyn4(&t));
                worst = worst.max(d);
                assert!(d <= 1e-12, "{spec} #{n}: FK of the solution off by {d:e}");
                let all = ik.solve_all(&t, start).unwrap();
                let q0 = start.map_or_else(|| ik.default_q0(), <[f64]>::to_vec);
                let dist =
                    |s: &[f64]| -> f64 { s.iter().zip(&q0).map(|(a, b)| (a - b) * (a - b)).sum() };
                let nearest = all.first().expect("solve_all finds the solution");
                assert!(
                    (dist(&r.q) - dist(nearest)).abs() <= 1e-9,
                    "{spec} #{n}: solve returned {:?} (distance {:e}), solve_all's nearest is {nearest:?} (distance {:e})",
                    r.q,
                    dist(&r.q),
                    dist(nearest)
                );
            }
        }
        assert!(
            worst > 0.0,
            "{spec}: every pose exact to the bit is implausible"
        );
    }
}
