//! The kinematics core: every engine behind `Robot::kinematics` agrees with the model crate's
//! reference evaluators (raw screws, and the DH table), `Robot`'s own answers are the
//! engines', and the engines refuse what they cannot answer with errors, never panics.

use crate::common::*;
use nalgebra::Matrix6xX;
use poekin::ik::{Ik, Method};
use poekin::kinematics::{DhKinematics, PoeKinematics};
use poekin::{Engine, EvalError, Kinematics, Robot};
use poekin_model::eval;

const TOL: f64 = 1e-12;

fn cols_to_matrix(cols: &[[f64; 6]]) -> Matrix6xX<f64> {
    Matrix6xX::from_fn(cols.len(), |i, c| cols[c][i])
}

/// Every frame of every shipped spec with a DH table: the three engines (where available)
/// against the raw-screw reference, at configurations within the limits.
#[test]
fn every_engine_agrees_with_the_reference_evaluators() {
    let specs = [
        "psm-spec/psm-classic.toml",
        "psm-spec/psm.toml",
        "robots/dvrk/ecm.toml",
        "robots/dvrk/mtml.toml",
        "robots/dvrk/psm-si.toml",
        "robots/ur5/ur5.toml",
    ];
    let mut generated_frames = 0;
    for spec in specs {
        let robot = robot(spec);
        let m = robot.model();
        let qs = poekin::sample::within_limits(m, 40, 7);
        for f in 0..m.frames.len() {
            for engine in Engine::ALL {
                let Ok(kin) = robot.kinematics(engine, f) else {
                    continue;
                };
                generated_frames += usize::from(engine == Engine::Generated);
                assert_eq!(kin.dof(), m.dof());
                assert_eq!(kin.is_generated(), engine == Engine::Generated);
                let mut cols = vec![[0.0; 6]; m.dof()];
                for q in &qs {
                    let (t_ref, j_ref) = eval::poe::fk_jacobian_space(m, f, q);
                    let t = kin.fk_jacobian(q, &mut cols);
                    let what = format!("{spec} frame {} {engine}", m.frames[f].name);
                    assert!((t - t_ref).abs().max() <= TOL, "{what}: pose");
                    assert!(
                        (kin.fk(q) - t).abs().max() <= TOL,
                        "{what}: fk vs fk_jacobian"
                    );
                    let j = cols_to_matrix(&cols);
                    assert!((&j - &j_ref).abs().max() <= TOL, "{what}: space Jacobian");
                    // Robot answers through the same engine.
                    assert_eq!(robot.fk_with(engine, f, q).unwrap(), kin.fk(q), "{what}");
                    assert_eq!(robot.fk_jacobian_with(engine, f, q).unwrap(), (t, j));
                }
            }
        }
    }
    // The two PSM specs with every frame, and the dVRK arms' one frame each.
    assert!(generated_frames >= 10, "{generated_frames}");
}

#[test]
fn engines_refuse_what_they_cannot_answer() {
    let ur5 = robot("robots/ur5/ur5.toml");
    let tip = ur5.frame(None).unwrap();
    match ur5.kinematics(Engine::Generated, tip) {
        Err(EvalError::NotCompiled { robot, compiled }) => {
            assert_eq!(robot, "ur5");
            assert!(compiled.contains("psm_classic"), "{compiled}");
        }
        other => panic!("ur5 generated: {:?}", other.map(|_| ())),
    }
    let ecm = robot("robots/dvrk/ecm.toml");
    let pitch = ecm.frame(Some("pitch")).unwrap();
    let e = ecm.fk_with(Engine::Generated, pitch, &[0.0, 0.0, 0.1, 0.0]);
    assert!(
        matches!(&e, Err(EvalError::FrameNotCompiled { frame, .. }) if frame == "pitch"),
        "{e:?}"
    );
    // An out-of-range frame index is an error for every engine.
    for engine in Engine::ALL {
        assert!(matches!(
            ecm.kinematics(engine, 99),
            Err(EvalError::UnknownFrame { .. })
        ));
    }
    // A spec without [dh]: the DH engine is refused, the runtime one answers.
    let seed = robot("tests/fixtures/seed_poe.toml");
    let f = seed.frame(None).unwrap();
    assert!(seed.model().dh.is_none());
    assert!(matches!(
        seed.kinematics(Engine::Dh, f),
        Err(EvalError::NoDh(_))
    ));
    assert!(seed.kinematics(Engine::Poe, f).is_ok());
    assert!(DhKinematics::new(seed.model(), 0).is_none());
    assert!(DhKinematics::new(ecm.model(), 1000).is_none());
    // Wrong lengths are NaN poses, not panics, for each engine's Kinematics.
    let psm = robot("psm-spec/psm-classic.toml");
    let f = psm.frame(None).unwrap();
    for engine in Engine::ALL {
        let kin = psm.kinematics(engine, f).unwrap();
        assert!(kin.fk(&[0.0; 5]).iter().all(|x| x.is_nan()), "{engine}");
        let mut short = vec![[0.0; 6]; 5];
        assert!(
            kin.fk_jacobian(&[0.0; 6], &mut short)
                .iter()
                .all(|x| x.is_nan()),
            "{engine}"
        );
    }
    assert!(PoeKinematics::from_model(psm.model(), 1000).is_err());
}

/// IK stands on any engine: the closed form and DLS solve the same target through each.
#[test]
fn ik_runs_on_every_engine() {
    let psm = robot("psm-spec/psm-classic.toml");
    let f = psm.frame(None).unwrap();
    let q = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5];
    let target = psm.fk(f, &q).unwrap();
    for engine in Engine::ALL {
        let mut ik = Ik::for_engine(&psm, engine, f).unwrap();
        assert_eq!(ik.kinematics().is_generated(), engine == Engine::Generated);
        for method in [Method::ClosedForm, Method::dls()] {
            let r = ik.solve(&method, &target, None).unwrap();
            assert!(
                r.converged && r.position_error < 1e-9 && r.orientation_error < 1e-9,
                "{engine} {method:?}: {r:?}"
            );
        }
    }
}

/// A robot built from a model has every engine but the generated one.
#[test]
fn a_robot_from_a_model_has_no_spec_text() {
    let loaded = robot("psm-spec/psm-classic.toml");
    assert_eq!(loaded.spec_sha256().map(str::len), Some(64));
    let bare = Robot::new(loaded.model().clone());
    assert_eq!(bare.spec_sha256(), None);
    let f = bare.frame(None).unwrap();
    assert!(matches!(
        bare.generated(f),
        Err(EvalError::NoSpecText { .. })
    ));
    let q = [0.1, 0.2, 0.1, 0.3, 0.2, 0.1];
    assert_eq!(bare.fk(f, &q).unwrap(), loaded.fk(f, &q).unwrap());
}

/// Every compiled-in robot loads by name, from the text its code was generated from, and the
/// generated engine answers for it as for the file in the repository.
#[test]
fn shipped_robots_load_by_name_and_run_on_their_generated_code() {
    for c in poekin::generated::ALL.iter() {
        let by_name = Robot::shipped(c.robot).unwrap();
        let from_file = robot(c.spec_path);
        assert_eq!(by_name.model(), &{
            let mut m = from_file.model().clone();
            m.file = c.spec_path.to_string();
            m
        });
        assert_eq!(by_name.spec_sha256(), Some(c.sha256));
        let f = c.spec_frames[0];
        let q = poekin::sample::within_limits(by_name.model(), 1, 3).remove(0);
        assert_eq!(
            by_name.fk_with(Engine::Generated, f, &q).unwrap(),
            from_file.fk_with(Engine::Generated, f, &q).unwrap()
        );
    }
    assert!(matches!(
        Robot::shipped("ur5"),
        Err(EvalError::NotCompiled { .. })
    ));
}

/// The SIMD batch of the registry (`Compiled::fk_rows`) gives every compiled frame's poses,
/// row-major, as the scalar generated code does: batches that are not a multiple of the lanes
/// or of its chunk, and refusals that write nothing.
#[test]
fn compiled_fk_rows_equal_the_scalar_generated_code() {
    for c in poekin::generated::ALL.iter() {
        let robot = Robot::shipped(c.robot).unwrap();
        let n = c.dof;
        let qs = poekin::sample::within_limits(robot.model(), 601, 9);
        let flat: Vec<f64> = qs.iter().flatten().copied().collect();
        for &f in c.spec_frames {
            let mut out = vec![0.0; 601 * 16];
            c.fk_rows(f, &flat, &mut out).expect("a compiled frame");
            for (k, q) in qs.iter().enumerate() {
                let t = c.fk(f, q).unwrap();
                for i in 0..4 {
                    for j in 0..4 {
                        let d = (out[16 * k + 4 * i + j] - t[(i, j)]).abs();
                        assert!(d <= 1e-12, "{} frame {f} config {k}: {d:e}", c.robot);
                    }
                }
            }
            let mut poses = vec![0.0; 601 * 16];
            let mut cols = vec![[0.0; 6]; 601 * n];
            c.fk_jacobian_rows(f, &flat, &mut poses, &mut cols)
                .expect("a compiled frame");
            assert_eq!(poses, out, "{}: the poses of fk_rows", c.robot);
            let mut one = vec![[0.0; 6]; n];
            for (k, q) in qs.iter().enumerate() {
                c.fk_jacobian_into(f, q, &mut one).unwrap();
                for (a, b) in one
                    .iter()
                    .flatten()
                    .zip(cols[k * n..(k + 1) * n].iter().flatten())
                {
                    assert!((a - b).abs() <= 1e-12, "{} frame {f} config {k}", c.robot);
                }
            }
            assert!(
                c.fk_jacobian_rows(f, &flat, &mut poses, &mut cols[1..])
                    .is_none()
            );
            let mut short = vec![7.0; 16];
            assert!(c.fk_rows(f, &flat[..n], &mut short[..15]).is_none());
            assert!(c.fk_rows(f, &flat[..n + 1], &mut short).is_none());
            let mut bad = flat[..n].to_vec();
            bad[0] = f64::NAN;
            assert!(c.fk_rows(f, &bad, &mut short).is_none());
        }
        assert!(
            c.fk_rows(usize::MAX, &flat, &mut vec![0.0; 601 * 16])
                .is_none()
        );
    }
}
