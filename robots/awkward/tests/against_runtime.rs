//! The awkward spec's generated code, in f64 and f32, against poekin's runtime PoE evaluator
//! and DH engine on the same spec (the lint check is CI's clippy run; this checks it computes).

use poekin::{Engine, JacobianKind, Robot};
use poekin_lint_awkward::awkward as g;

fn robot() -> Robot {
    Robot::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/awkward.toml")).expect("awkward.toml")
}

fn configs(robot: &Robot) -> Vec<[f64; g::N]> {
    let mut rng = poekin::sample::SplitMix64(7);
    (0..200)
        .map(|_| {
            let mut q = [0.0; g::N];
            for (qi, j) in q.iter_mut().zip(&robot.model().joints) {
                let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                *qi = j.lower + (j.upper - j.lower) * u;
            }
            q
        })
        .collect()
}

#[test]
fn every_frame_matches_runtime_and_dh_in_f64() {
    let robot = robot();
    assert_eq!(g::FRAMES.len(), 25, "the spec is meant to have many frames");
    let mut worst: f64 = 0.0;
    for q in configs(&robot) {
        for (i, name) in g::FRAMES.iter().enumerate() {
            let f = robot.frame(Some(name)).expect("frame");
            let t = g::fk(i, &q).expect("frame index");
            let j = g::jacobian_space(i, &q).expect("frame index");
            let t_rt = robot.fk(f, &q).unwrap();
            let t_dh = robot.fk_with(Engine::Dh, f, &q).unwrap();
            let j_rt = robot
                .jacobian_with(Engine::Poe, JacobianKind::Space, f, &q)
                .unwrap();
            for r in 0..4 {
                for c in 0..4 {
                    worst = worst.max((t[(r, c)] - t_rt[(r, c)]).abs());
                    worst = worst.max((t[(r, c)] - t_dh[(r, c)]).abs());
                }
            }
            for r in 0..6 {
                for c in 0..g::N {
                    worst = worst.max((j[(r, c)] - j_rt[(r, c)]).abs());
                }
            }
        }
    }
    assert!(worst < 1e-12, "generated vs runtime/DH: {worst:e}");
}

#[test]
fn f32_instantiation_agrees_with_f64() {
    let robot = robot();
    for q in configs(&robot).into_iter().take(50) {
        let q32 = q.map(|x| x as f32);
        let (t32, j32) = g::fk_jacobian_tool__tip(&q32);
        let (t64, j64) = g::fk_jacobian_tool__tip(&q.map(|x| x as f32 as f64));
        assert!((t32.cast::<f64>() - t64).abs().max() < 1e-5);
        assert!((j32.cast::<f64>() - j64).abs().max() < 1e-5);
    }
}

#[test]
#[allow(clippy::approx_constant)] // the spec's rounded numbers, compared as written
fn rounded_limits_are_kept_as_written() {
    assert_eq!(
        g::JOINT_NAMES,
        ["type", "fn", "_", "A__B", "Self_", "T", "N", "q"]
    );
    assert_eq!(g::LOWER[..2], [-3.14, -1.5708]);
    assert_eq!(g::UPPER[3..5], [0.7854, 2.718]);
}
