//! Frames deep in a chain are generated from an ancestor's functions
//! (`codegen/src/emit/compose.rs`): the compiled-in `deep_chain` fixture (34 frames, paths up
//! to 30 screws, composed two and more levels deep) against the runtime evaluator, every frame,
//! pose and both Jacobians.
#![deny(warnings)]

use crate::common::*;
use nalgebra::{DMatrix, SMatrix};
use poekin::{Engine, JacobianKind};

use poekin_test_fixtures::deep_chain as deep;

fn dyn_j<const N: usize>(j: &SMatrix<f64, 6, N>) -> DMatrix<f64> {
    DMatrix::from_column_slice(6, N, j.as_slice())
}

#[test]
fn composed_frames_equal_runtime() {
    let spec = "tests/fixtures/codegen/deep_chain.toml";
    let robot = robot(spec);
    let m = robot.model();
    assert_eq!(deep::FRAMES.len(), m.frames.len());
    assert_eq!(
        (deep::ROBOT, deep::DEFAULT_FRAME),
        (m.robot.as_str(), m.default_frame)
    );
    assert_eq!(
        deep::SPEC_SHA256,
        poekin_model::SpecSource::read(spec_path(spec))
            .unwrap()
            .sha256()
    );
    for (j, joint) in m.joints.iter().enumerate() {
        assert_eq!(
            (deep::JOINT_NAMES[j], deep::LOWER[j], deep::UPPER[j]),
            (joint.name.as_str(), joint.lower, joint.upper)
        );
    }
    // That the fixture composes many frames several levels deep is codegen's unit test
    // `deep_chain_composes_many_frames_several_levels_deep`.
    let mut rng = Rng(0xdee9);
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        let qv = rng.q_within_limits(&robot);
        let q: [f64; deep::N] = qv.clone().try_into().unwrap();
        for (f, name) in deep::FRAMES.iter().enumerate() {
            let t = robot.fk(f, &qv).unwrap();
            let js = robot
                .jacobian_with(Engine::Poe, JacobianKind::Space, f, &qv)
                .unwrap();
            let jb = robot
                .jacobian_with(Engine::Poe, JacobianKind::Body, f, &qv)
                .unwrap();
            // The DH table is an independent model of the same chain.
            let t_dh = robot.fk_with(Engine::Dh, f, &qv).unwrap();
            let (gt, gj) = deep::fk_jacobian(f, &q).unwrap();
            let d = [
                (deep::fk(f, &q).unwrap() - t).abs().max(),
                (gt - t).abs().max(),
                (gt - t_dh).abs().max(),
                max_diff(&dyn_j(&gj), &js),
                max_diff(&dyn_j(&deep::jacobian_space(f, &q).unwrap()), &js),
                max_diff(&dyn_j(&deep::jacobian_body(f, &q).unwrap()), &jb),
            ];
            let m = d.iter().cloned().fold(0.0, f64::max);
            assert!(m <= 1e-12, "frame {name} q {qv:?}: {d:?}");
            worst = worst.max(m);
        }
    }
    eprintln!("deep_chain: max {worst:.2e}");
}
