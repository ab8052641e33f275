//! The default IK method (`Method::ClosedForm`, the default of `poekin ik` for the PSM) on
//! the configurations where the closed form degenerates, and on generic ones: every target
//! is FK of a sampled q within the limits (the truth, independent of the IK code), and every
//! one must come back converged with a pose error <= 1e-9 (checked again here by FK of the
//! returned q) and q within the limits, from the library and from the CLI.
//!
//! Degenerate families of the PSM (a = 9.1 mm wrist offset, wrist point at the RCM at
//! insertion 15.6 mm, both shipped specs):
//! * W = C: insertion exactly 0.0156 (and within 1e-12 .. 1e-6 of it);
//! * the wrist-yaw axis through the RCM (the foot Y of the common normal cannot fix it): wrist
//!   pitch 0 at insertion 0.0065 (tool tip at the RCM) or 0.0247, any wrist yaw, and the
//!   surface `cos(wrist_pitch) = a / (0.0156 - insertion)` for insertions below 0.0065;
//! * wrist aligned (wrist pitch = wrist yaw = 0, or within 1e-12 .. 1e-4 of it) at small
//!   insertions (0 .. 0.03 m).

use crate::common::*;
use crate::process::poekin_with_stdin;
use nalgebra::Matrix4;
use poekin::Robot;
use poekin::ik::{Ik, IkResult, Method, within_limits};
use serde_json::Value;

const SPECS: [(&str, &str); 2] = [
    ("psm-spec/psm-classic.toml", "tool_tip"),
    ("psm-spec/psm.toml", "tool"),
];

/// Wrist offset and singular insertion of both specs (m), written from the specs' numbers
/// (wrist-pitch axis at 0.0156 along the shaft, wrist-yaw axis at 0.0065).
const A: f64 = 0.0091;
const W_AT_C: f64 = 0.0156;

/// The two configurations of the issue report.
const REPORTED: [[f64; 6]; 2] = [
    [0.0, 0.0, 0.0065, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0156, 0.0, 0.0, 0.0],
];

/// Yaw, pitch, roll triples: zero, the limits, and seeded random ones within the limits.
fn arm_triples(robot: &Robot, rng: &mut Rng, random: usize) -> Vec<[f64; 3]> {
    let j = &robot.model().joints;
    let mut v = vec![
        [0.0, 0.0, 0.0],
        [j[0].upper, j[1].lower, j[3].upper],
        [j[0].lower, j[1].upper, j[3].lower],
    ];
    for _ in 0..random {
        v.push([
            rng.uniform(j[0].lower, j[0].upper),
            rng.uniform(j[1].lower, j[1].upper),
            rng.uniform(j[3].lower, j[3].upper),
        ]);
    }
    v
}

/// Configurations (6 joints) on and near every degenerate family, then generic ones.
fn configurations(robot: &Robot, generic: usize) -> Vec<[f64; 6]> {
    let mut rng = Rng(0x1de9);
    let mut out: Vec<[f64; 6]> = REPORTED.to_vec();
    let insertions = [
        0.0,
        1e-6,
        0.003,
        0.0065 - 1e-6,
        0.0065 - 1e-9,
        0.0065,
        0.0065 + 1e-12,
        0.0065 + 1e-9,
        0.0065 + 1e-6,
        0.01,
        W_AT_C - 1e-6,
        W_AT_C - 1e-9,
        W_AT_C - 1e-12,
        W_AT_C,
        W_AT_C + 1e-12,
        W_AT_C + 1e-9,
        W_AT_C + 1e-7,
        W_AT_C + 1e-6,
        0.02,
        W_AT_C + A - 1e-9,
        W_AT_C + A,
        0.03,
    ];
    let wl = &robot.model().joints[4];
    let wrists = |rng: &mut Rng| {
        vec![
            [0.0, 0.0],
            [1e-12, 0.0],
            [0.0, -1e-12],
            [1e-9, -1e-9],
            [-1e-6, 0.0],
            [0.0, 1e-6],
            [1e-4, -1e-4],
            // Wrist pitch 0, any wrist yaw: the wrist-yaw axis crosses the shaft.
            [0.0, rng.uniform(wl.lower, wl.upper)],
            [rng.uniform(wl.lower, wl.upper), 0.0],
        ]
    };
    for &ins in &insertions {
        for wr in wrists(&mut rng) {
            for [y, p, r] in arm_triples(robot, &mut rng, 2) {
                out.push([y, p, ins, r, wr[0], wr[1]]);
            }
        }
    }
    // The wrist-yaw axis through the RCM away from wrist pitch 0.
    for ins in [0.0, 0.002, 0.005, 0.0065 - 1e-7] {
        let phi = (A / (W_AT_C - ins)).acos();
        for sign in [1.0, -1.0] {
            for [y, p, r] in arm_triples(robot, &mut rng, 3) {
                let wy = rng.uniform(wl.lower, wl.upper);
                out.push([y, p, ins, r, sign * phi, wy]);
                out.push([y, p, ins, r, sign * phi, 0.0]);
            }
        }
    }
    // Wrist aligned at random small insertions.
    for _ in 0..40 {
        let [y, p, r] = arm_triples(robot, &mut rng, 1)[3];
        out.push([y, p, rng.uniform(0.0, 0.03), r, 0.0, 0.0]);
    }
    for _ in 0..generic {
        let q = rng.q_within_limits(robot);
        out.push([q[0], q[1], q[2], q[3], q[4], q[5]]);
    }
    out
}

/// The full joint vector (the jaw of `psm.toml` at a seeded value within its limits).
fn full(robot: &Robot, q6: &[f64; 6], rng: &mut Rng) -> Vec<f64> {
    let mut q = q6.to_vec();
    for j in &robot.model().joints[6..] {
        q.push(rng.uniform(j.lower, j.upper));
    }
    q
}

/// Why `r` is not an answer for `target` (None when it is): pose error of FK(r.q) <= 1e-9,
/// q within the limits.
fn check(
    robot: &Robot,
    f: usize,
    target: &Matrix4<f64>,
    q: &[f64],
    converged: bool,
) -> Option<String> {
    let lo: Vec<f64> = robot.model().joints.iter().map(|j| j.lower).collect();
    let hi: Vec<f64> = robot.model().joints.iter().map(|j| j.upper).collect();
    if !converged {
        return Some("not converged".into());
    }
    if !within_limits(q, &lo, &hi) {
        return Some(format!("q outside the limits: {q:?}"));
    }
    let t = robot.fk(f, q).unwrap();
    let pe = (0..3)
        .map(|i| (t[(i, 3)] - target[(i, 3)]).powi(2))
        .sum::<f64>()
        .sqrt();
    let r = t.fixed_view::<3, 3>(0, 0).transpose() * target.fixed_view::<3, 3>(0, 0);
    // Rotation angle from the skew part and the trace (accurate near 0).
    let s = 0.5
        * ((r[(2, 1)] - r[(1, 2)]).powi(2)
            + (r[(0, 2)] - r[(2, 0)]).powi(2)
            + (r[(1, 0)] - r[(0, 1)]).powi(2))
        .sqrt();
    let oe = s.atan2(0.5 * (r.trace() - 1.0));
    (pe > 1e-9 || oe > 1e-9).then(|| format!("pose error {pe:.2e} m, {oe:.2e} rad"))
}

fn report(spec: &str, what: &str, total: usize, bad: &[String]) {
    assert!(
        bad.is_empty(),
        "{spec} {what}: {} of {total} targets failed:\n{}",
        bad.len(),
        bad.iter().take(40).cloned().collect::<Vec<_>>().join("\n")
    );
}

#[test]
fn reported_configurations_are_solved() {
    crate::common::at_root();
    for (spec, frame) in SPECS {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let mut ik = Ik::for_robot(&robot, f).unwrap();
        for q6 in REPORTED {
            let q = full(&robot, &q6, &mut Rng(1));
            let t = robot.fk(f, &q).unwrap();
            for q0 in [None, Some(q.as_slice())] {
                let r = ik.solve(&Method::ClosedForm, &t, q0).unwrap();
                assert_eq!(
                    check(&robot, f, &t, &r.q, r.converged),
                    None,
                    "{spec} {q6:?} q0 {q0:?}: {r:?}"
                );
            }
        }
    }
}

#[test]
fn every_degenerate_and_generic_target_is_solved_by_the_default_method() {
    crate::common::at_root();
    for (spec, frame) in SPECS {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let mut ik = Ik::for_robot(&robot, f).unwrap();
        let mut rng = Rng(7);
        let configs = configurations(&robot, 200);
        let mut bad = Vec::new();
        let mut total = 0;
        for q6 in &configs {
            let q = full(&robot, q6, &mut rng);
            let t = robot.fk(f, &q).unwrap();
            for (label, q0) in [("default q0", None), ("q0 = q", Some(q.as_slice()))] {
                total += 1;
                let r: IkResult = ik.solve(&Method::ClosedForm, &t, q0).unwrap();
                if let Some(why) = check(&robot, f, &t, &r.q, r.converged) {
                    bad.push(format!("{q6:?} ({label}): {why}; {r:?}"));
                }
            }
        }
        report(spec, "library", total, &bad);
    }
}

/// Whether q is near a degenerate configuration without being on it (insertion within
/// 1e-6 of 0.0065, 0.0156 or 0.0247 m, or wrist pitch within 1e-4 of 0): there the solutions
/// are isolated but ill-conditioned (rounding of the pose moves them by up to ~1e-4).
fn near_degenerate(q6: &[f64; 6]) -> bool {
    let ins = [0.0065, W_AT_C, W_AT_C + A]
        .iter()
        .any(|x| (q6[2] - x).abs() > 0.0 && (q6[2] - x).abs() <= 1e-6);
    ins || (q6[4] != 0.0 && q6[4].abs() <= 1e-4)
}

/// Whether some joint is within `margin` of a limit.
fn near_a_limit(robot: &Robot, q6: &[f64; 6], margin: f64) -> bool {
    q6.iter()
        .zip(&robot.model().joints)
        .any(|(x, j)| x - j.lower < margin || j.upper - x < margin)
}

#[test]
fn with_q0_the_true_configuration_the_closed_form_returns_it() {
    crate::common::at_root();
    // Where the solutions form a continuum, the one nearest q0 is returned: q0 = q itself,
    // and the closed form needs no numeric hand-over (nor anywhere else from q0 = q). Roll is compared modulo 2π: with the
    // roll at its limit near W = C, rounding can put the computed roll just outside, and
    // the 2π copy (the same pose) is what remains within the limits.
    for (spec, frame) in SPECS {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let mut ik = Ik::for_robot(&robot, f).unwrap();
        let mut rng = Rng(9);
        let mut bad = Vec::new();
        let configs = configurations(&robot, 50);
        for q6 in &configs {
            let q = full(&robot, q6, &mut rng);
            let t = robot.fk(f, &q).unwrap();
            let r = ik.solve(&Method::ClosedForm, &t, Some(&q)).unwrap();
            let d = (0..6)
                .map(|j| {
                    let e = r.q[j] - q[j];
                    if j == 3 {
                        (e - (e / std::f64::consts::TAU).round() * std::f64::consts::TAU).abs()
                    } else {
                        e.abs()
                    }
                })
                .fold(0.0, f64::max);
            // Near a degenerate configuration only the pose is checked (by `check` below).
            let off = d > 1e-6 && !near_degenerate(q6);
            if !r.converged || r.iterations != 0 || off {
                bad.push(format!("{q6:?}: off by {d:.2e}: {r:?}"));
            }
            let all = ik.solve_all(&t, Some(&q)).unwrap();
            if all.is_empty() {
                bad.push(format!("{q6:?}: solve_all is empty"));
            }
            if let Some(why) = check(&robot, f, &t, &r.q, r.converged) {
                bad.push(format!("{q6:?}: {why}"));
            }
            for s in &all {
                if let Some(why) = check(&robot, f, &t, s, true) {
                    bad.push(format!("{q6:?}: solve_all member {s:?}: {why}"));
                }
            }
        }
        report(spec, "q0 = q", configs.len(), &bad);
    }
}

#[test]
fn from_the_default_q0_the_closed_form_alone_answers_away_from_the_limits() {
    crate::common::at_root();
    // From the default q0 the closed form itself answers (iterations == 0) wherever every
    // joint is at least 1 mrad (1 mm) inside its limits. At a corner of the limit box the
    // members of a continuum within the limits can shrink to a single point that no grid
    // over the family hits; there the default method hands over to DLS (tested above).
    for (spec, frame) in SPECS {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let mut ik = Ik::for_robot(&robot, f).unwrap();
        let mut rng = Rng(13);
        let mut bad = Vec::new();
        let mut total = 0;
        let mut handed_over = 0;
        for q6 in configurations(&robot, 50) {
            let q = full(&robot, &q6, &mut rng);
            let t = robot.fk(f, &q).unwrap();
            let r = ik.solve(&Method::ClosedForm, &t, None).unwrap();
            if r.iterations != 0 {
                handed_over += 1;
            }
            // Insertion 0 is its lower limit: measure the margin on the other joints.
            let mut inner = q6;
            inner[2] = 0.1;
            if near_a_limit(&robot, &inner, 1e-3) {
                continue;
            }
            total += 1;
            if r.iterations != 0 || check(&robot, f, &t, &r.q, r.converged).is_some() {
                bad.push(format!("{q6:?}: {r:?}"));
            }
        }
        eprintln!("{spec}: {handed_over} hand-overs to DLS from the default q0");
        report(spec, "closed form alone", total, &bad);
    }
}

#[test]
fn on_a_continuum_the_member_nearest_q0_is_returned() {
    crate::common::at_root();
    // q is one member of the continuum, so the member returned is at least as near q0.
    let dist =
        |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum() };
    for (spec, frame) in SPECS {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let mut ik = Ik::for_robot(&robot, f).unwrap();
        let mut rng = Rng(21);
        let wl = &robot.model().joints[4];
        let mut bad = Vec::new();
        let mut total = 0;
        for k in 0..30 {
            let [y, p, r] = arm_triples(&robot, &mut rng, 1)[3];
            let (w1, w2) = (
                rng.uniform(wl.lower, wl.upper),
                rng.uniform(wl.lower, wl.upper),
            );
            let q6 = match k % 3 {
                0 => [y, p, W_AT_C, r, w1, w2],
                1 => [y, p, 0.0065, r, 0.0, w2],
                _ => [y, p, W_AT_C + A, r, 0.0, w2],
            };
            let q = full(&robot, &q6, &mut rng);
            let t = robot.fk(f, &q).unwrap();
            for _ in 0..4 {
                total += 1;
                let q0 = rng.q_within_limits(&robot);
                let r = ik.solve(&Method::ClosedForm, &t, Some(&q0)).unwrap();
                if let Some(why) = check(&robot, f, &t, &r.q, r.converged) {
                    bad.push(format!("{q6:?} from {q0:?}: {why}"));
                } else if r.iterations != 0 || dist(&r.q, &q0) > dist(&q, &q0) + 1e-6 {
                    bad.push(format!(
                        "{q6:?} from {q0:?}: {:?} ({} iterations) farther than q",
                        r.q, r.iterations
                    ));
                }
            }
        }
        report(spec, "nearest member", total, &bad);
    }
}

/// Runs poekin with `input` on stdin: whether it exited 0, and its output lines (JSON).
fn poekin_stdin(args: &[&str], input: &str) -> (bool, Vec<Value>) {
    let out = poekin_with_stdin(args, input);
    let lines = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{args:?}: {l}: {e}")))
        .collect();
    (out.status.success(), lines)
}

fn rows(t: &Matrix4<f64>) -> Value {
    Value::from(
        (0..4)
            .map(|i| (0..4).map(|j| t[(i, j)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>(),
    )
}

#[test]
fn the_cli_default_method_solves_them_too() {
    crate::common::at_root();
    for (spec, frame) in SPECS {
        let robot = robot(spec);
        let f = robot.frame(Some(frame)).unwrap();
        let path = spec_path(spec).display().to_string();
        // Every configuration of the library test, one stdin line each, default q0 and q0 = q.
        let mut rng = Rng(7);
        let mut targets = Vec::new();
        let mut input = String::new();
        for q6 in configurations(&robot, 100) {
            let q = full(&robot, &q6, &mut rng);
            let t = robot.fk(f, &q).unwrap();
            input.push_str(&serde_json::json!({ "T": rows(&t) }).to_string());
            input.push('\n');
            input.push_str(&serde_json::json!({ "T": rows(&t), "q0": q }).to_string());
            input.push('\n');
            targets.push((q6, t));
            targets.push((q6, t));
        }
        let (ok, out) = poekin_stdin(&["ik", &path, "--frame", frame], &input);
        assert_eq!(out.len(), targets.len());
        let mut bad = Vec::new();
        for ((q6, t), v) in targets.iter().zip(&out) {
            let rq = v.get("q").map(vec_f64).unwrap_or_default();
            if let Some(why) = check(&robot, f, t, &rq, v["converged"] == true) {
                bad.push(format!("{q6:?}: {why}: {v}"));
            }
        }
        report(spec, "CLI", targets.len(), &bad);
        assert!(ok, "{spec}: every line answered, yet exit status 1");
        // The reported configurations with --target, as a user types them.
        for q6 in REPORTED {
            let q = full(&robot, &q6, &mut Rng(1));
            let t = robot.fk(f, &q).unwrap();
            let nums: Vec<String> = (0..4)
                .flat_map(|i| (0..4).map(move |j| (i, j)))
                .map(|(i, j)| Value::from(t[(i, j)]).to_string())
                .collect();
            let (ok, out) = poekin_stdin(
                &["ik", &path, "--frame", frame, "--target", &nums.join(" ")],
                "",
            );
            let v = &out[0];
            let rq = vec_f64(&v["q"]);
            assert_eq!(
                check(&robot, f, &t, &rq, v["converged"] == true),
                None,
                "{spec} {q6:?}: {v}"
            );
            assert!(ok, "{spec} {q6:?}: exit status");
        }
    }
}
