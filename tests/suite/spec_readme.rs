//! `psm-spec/README.md` stays true: its walkthrough specs load and cross-check, and the error
//! messages it quotes are the ones poekin prints.

use crate::common::*;
use poekin::{Engine, JacobianKind, Robot};

/// The fenced blocks of `lang` after `heading`, with the list indentation removed.
fn blocks(text: &str, heading: &str, lang: &str) -> Vec<String> {
    let start = text.find(heading).expect("heading");
    let mut out = Vec::new();
    let mut current: Option<String> = None;
    for line in text[start..].lines() {
        let t = line.trim_start();
        match &mut current {
            None if t == format!("```{lang}") => current = Some(String::new()),
            Some(b) if t == "```" => {
                out.push(std::mem::take(b));
                current = None;
            }
            Some(b) => {
                b.push_str(line.strip_prefix("   ").unwrap_or(line));
                b.push('\n');
            }
            None => {}
        }
    }
    out
}

fn readme() -> String {
    std::fs::read_to_string(spec_path("psm-spec/README.md")).expect("psm-spec/README.md")
}

#[test]
fn walkthrough_specs_load_and_agree() {
    let text = readme();
    let b = blocks(&text, "## Adding a new robot", "toml");
    assert_eq!(b.len(), 2, "the DH-only spec and its PoE part");
    let dh_only = Robot::from_source(&b[0], "arm.toml").unwrap_or_else(|e| panic!("{e}"));
    // Every DH row of the DH-only spec became an output frame.
    let rows = dh_only.model().dh.as_ref().expect("DH table").rows.len();
    assert_eq!(dh_only.model().frames.len(), rows);
    let both = format!("{}\n{}", b[0], b[1]);
    let robot = Robot::from_source(&both, "arm.toml").unwrap_or_else(|e| panic!("{e}"));
    let mut rng = Rng(3);
    for _ in 0..200 {
        let q = rng.q_within_limits(&robot);
        for (f, frame) in robot.model().frames.iter().enumerate() {
            let d = max_diff(
                &dyn4(&robot.fk_with(Engine::Poe, f, &q).unwrap()),
                &dyn4(&robot.fk_with(Engine::Dh, f, &q).unwrap()),
            );
            let j = max_diff(
                &robot
                    .jacobian_with(Engine::Poe, JacobianKind::Space, f, &q)
                    .unwrap(),
                &robot
                    .jacobian_with(Engine::Dh, JacobianKind::Space, f, &q)
                    .unwrap(),
            );
            assert!(d.max(j) < 1e-12, "{}: {d:e} {j:e}", frame.name);
            // The PoE part reproduces the DH-only model exactly where both define the frame.
            let g = dh_only.frame(Some(&frame.name)).unwrap();
            let e = max_diff(
                &dyn4(&robot.fk(f, &q).unwrap()),
                &dyn4(&dh_only.fk(g, &q).unwrap()),
            );
            assert!(e < 1e-12, "{}: {e:e}", frame.name);
        }
    }
}

#[test]
fn quoted_error_messages_are_real() {
    let text = readme();
    let b = blocks(&text, "Validation stops at the first problem", "text");
    let quoted: Vec<&str> = b[0].lines().collect();
    assert!(quoted.len() >= 3);
    for line in quoted {
        let file = line.split(':').next().unwrap();
        let e = Robot::from_file(file).expect_err(file);
        assert_eq!(e.to_string(), line);
    }
}
