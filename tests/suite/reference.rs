//! The evaluators against the independent reference vectors in `tests/reference/`.

use crate::common::*;
use poekin::{Engine, JacobianKind, Robot};

const TOL: f64 = 1e-12;
const BOTH: [Engine; 2] = [Engine::Poe, Engine::Dh];
/// For the shipped specs, whose code is compiled into poekin.
const ALL: [Engine; 3] = Engine::ALL;

/// Compares `frame` of `robot` with every entry of `file` (pose, space and body Jacobian),
/// padding q with `pad` zeros (joints the reference model does not have, whose Jacobian
/// columns must then be zero).
fn check_file(robot: &Robot, frame: &str, file: &str, pad: usize, engines: &[Engine]) {
    let entries = load_reference(file);
    assert!(entries.len() >= 50, "{file}: expected 50 vectors");
    let f = robot.frame(Some(frame)).unwrap();
    for &engine in engines {
        let mut worst = [0.0f64; 3];
        for e in &entries {
            let mut q = vec_f64(&e["q"]);
            let n = q.len();
            q.extend(std::iter::repeat_n(0.0, pad));
            let t = robot.fk_with(engine, f, &q).unwrap();
            worst[0] = worst[0].max(max_diff(&dyn4(&t), &matrix(&e["T"])));
            for (k, (kind, key)) in [
                (JacobianKind::Space, "J_space"),
                (JacobianKind::Body, "J_body"),
            ]
            .into_iter()
            .enumerate()
            {
                let j = robot.jacobian_with(engine, kind, f, &q).unwrap();
                let jr = matrix(&e[key]);
                worst[k + 1] = worst[k + 1].max(max_diff(&j.columns(0, n).into_owned(), &jr));
                assert!(
                    j.columns(n, pad).iter().all(|x| *x == 0.0),
                    "{file}: padded joint moves {frame}"
                );
            }
        }
        eprintln!(
            "{file} {frame} {engine:?}: max |dT| {:.2e}, |dJs| {:.2e}, |dJb| {:.2e}",
            worst[0], worst[1], worst[2]
        );
        assert!(
            worst.iter().all(|w| *w <= TOL),
            "{file} {frame} {engine:?}: {worst:?} > {TOL}"
        );
    }
    // The model crate's reference evaluator over the raw screws (what `poekin check` and the
    // build-time check compare with DH), space and body form.
    let m = robot.model();
    let mut worst = [0.0f64; 3];
    for e in &entries {
        let mut q = vec_f64(&e["q"]);
        let n = q.len();
        q.extend(std::iter::repeat_n(0.0, pad));
        let (t, js) = poekin_model::eval::poe::fk_jacobian_space(m, f, &q);
        let tb = poekin_model::eval::poe::fk_body(m, f, &q);
        let t_ref = matrix(&e["T"]);
        worst[0] = worst[0].max(max_diff(&dyn4(&t), &t_ref));
        worst[1] = worst[1].max(max_diff(&dyn4(&tb), &t_ref));
        let js = nalgebra::DMatrix::from_iterator(6, js.ncols(), js.iter().copied());
        worst[2] = worst[2].max(max_diff(
            &js.columns(0, n).into_owned(),
            &matrix(&e["J_space"]),
        ));
    }
    eprintln!(
        "{file} {frame} reference: max |dT| {:.2e}, |dT_body| {:.2e}, |dJs| {:.2e}",
        worst[0], worst[1], worst[2]
    );
    assert!(
        worst.iter().all(|w| *w <= TOL),
        "{file} {frame} reference evaluator: {worst:?} > {TOL}"
    );
}

#[test]
fn classic_tool_tip_matches_reference() {
    check_file(
        &robot("psm-spec/psm-classic.toml"),
        "tool_tip",
        "dvrk_classic_public.json",
        0,
        &ALL,
    );
}

#[test]
fn wang_tool_matches_reference() {
    check_file(
        &robot("psm-spec/psm.toml"),
        "tool",
        "wang_tree_public.json",
        1,
        &ALL,
    );
}

#[test]
fn seed_poe_fixture_matches_reference() {
    check_file(
        &robot("tests/fixtures/seed_poe.toml"),
        "tool",
        "seed_poe_public.json",
        0,
        &[Engine::Poe],
    );
}

#[test]
fn literal_json_dh_only_model_matches_reference() {
    check_file(
        &robot("tests/fixtures/psm_classic_literal.toml"),
        "tool_tip",
        "dvrk_classic_literal_public.json",
        0,
        &BOTH,
    );
}

#[test]
fn wang_every_frame_matches_reference() {
    let robot = robot("psm-spec/psm.toml");
    let entries = load_reference("wang_tree_allframes_public.json");
    let mut compared = 0;
    for e in &entries {
        let q = vec_f64(&e["q"]);
        for (name, t_ref) in e["frames"].as_object().unwrap() {
            let ours = wang_frame_in_psm_toml(name);
            let f = robot.frame(Some(ours)).unwrap();
            for engine in [Engine::Poe, Engine::Dh] {
                let d = max_diff(
                    &dyn4(&robot.fk_with(engine, f, &q).unwrap()),
                    &matrix(t_ref),
                );
                assert!(d <= TOL, "frame {name} ({ours}) {engine:?}: {d:e}");
            }
            compared += 1;
        }
    }
    assert_eq!(compared, entries.len() * 14);
}
