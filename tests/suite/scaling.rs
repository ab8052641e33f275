//! Generated code grows linearly with the depth of a chain (frames deep in a chain are
//! composed from an ancestor's functions, `codegen/src/emit/compose.rs`), and validation of a
//! spec at the limits stays fast: sizes and counts are asserted, never times.

use poekin::Robot;
use poekin_codegen::{SpecSource, generate_to_string};

/// A DH-only chain of `rows` revolute rows (each a frame) driven by `joints` joints in turn,
/// with twists of ±pi/2 and non-zero `a` and `d`, so that no constant folds away.
pub fn chain_spec(rows: usize, joints: usize) -> String {
    let mut s = String::from("format_version = 1\nrobot = \"chain\"\n");
    s.push_str(&format!("default_frame = \"r{}\"\n", rows - 1));
    for j in 0..joints {
        s.push_str(&format!(
            "[[joints]]\nname = \"j{j}\"\nkind = \"revolute\"\nlower = -1\nupper = 1\n"
        ));
    }
    s.push_str("[dh]\nconvention = \"modified\"\n");
    for r in 0..rows {
        let parent = if r == 0 {
            "base".to_string()
        } else {
            format!("r{}", r - 1)
        };
        let alpha = if r % 2 == 0 { "pi/2" } else { "-pi/2" };
        s.push_str(&format!(
            "[[dh.rows]]\nname = \"r{r}\"\nparent = \"{parent}\"\nkind = \"revolute\"\na = 0.0{}\nalpha = \"{alpha}\"\nd = 0.01\ndrive = {{ j{} = 1 }}\n",
            1 + r % 7,
            r % joints
        ));
    }
    s
}

fn generated_len(rows: usize, joints: usize) -> usize {
    let spec = SpecSource::new("chain.toml", chain_spec(rows, joints));
    generate_to_string(&spec)
        .unwrap_or_else(|e| panic!("{rows} rows: {e}"))
        .len()
}

#[test]
fn generated_size_grows_linearly_with_chain_depth() {
    let (a, b) = (generated_len(100, 24), generated_len(200, 24));
    let ratio = b as f64 / a as f64;
    eprintln!("chain of 100 rows: {a} bytes, 200 rows: {b} bytes, ratio {ratio:.2}");
    // Straight-line code of every frame would be quadratic (ratio ~4).
    assert!(
        ratio < 2.3,
        "100 -> 200 rows: {a} -> {b} bytes (ratio {ratio:.2})"
    );
}

#[test]
fn deep_chain_matches_runtime_through_the_model() {
    // The composed frames are exact; their numerical check against the runtime evaluator is
    // in tests/suite/generated_deep.rs (compiled-in fixture). Here: the chain is a valid spec.
    let robot = Robot::from_source(&chain_spec(200, 24), "chain.toml").unwrap();
    assert_eq!(robot.model().frames.len(), 200);
}

#[test]
#[ignore]
fn dump_chain() {
    let n: usize = std::env::var("CHAIN_ROWS").map_or(40, |v| v.parse().unwrap());
    let spec = SpecSource::new("chain.toml", chain_spec(n, 24));
    std::fs::write("/tmp/chain.rs", generate_to_string(&spec).unwrap()).unwrap();
    std::fs::write("/tmp/chain.toml", chain_spec(n, 24)).unwrap();
}
