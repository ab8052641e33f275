//! insta snapshots of the generated code for small fixture specs, and of the build error a
//! bad spec gives. Review changes with `cargo insta review`.

use poekin_codegen::{Config, SpecSource, generate_to_string};

fn generate(rel: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    let spec = SpecSource::new(rel, std::fs::read_to_string(path).unwrap());
    generate_to_string(&spec).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn planar_two_link() {
    insta::assert_snapshot!(generate("tests/fixtures/codegen/planar2.toml"));
}

#[test]
fn prismatic_only() {
    insta::assert_snapshot!(generate("tests/fixtures/codegen/prismatic.toml"));
}

#[test]
fn planar_group_is_folded() {
    insta::assert_snapshot!(generate("tests/fixtures/codegen/planar_group.toml"));
}

#[test]
fn tree_with_two_leaves() {
    insta::assert_snapshot!(generate("tests/fixtures/codegen/tree.toml"));
}

#[test]
fn dh_only_spec() {
    insta::assert_snapshot!(generate("tests/fixtures/codegen/dh_only.toml"));
}

/// What a `build.rs` returning `Result<(), poekin_codegen::Error>` prints for a bad spec: the
/// spec's own message (file:line:column: field: problem), not a backtrace or a Debug dump.
#[test]
fn build_error_for_bad_spec() {
    let dir = std::env::temp_dir().join(format!("poekin-build-error-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = "tests/fixtures/codegen/bad_axis.toml";
    let err = Config::new()
        .spec(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(spec))
        .out_dir(&dir)
        .rerun_if_changed(false)
        .compile()
        .unwrap_err();
    let msg = format!("Error: {err:?}").replace(env!("CARGO_MANIFEST_DIR"), "<root>");
    insta::assert_snapshot!(msg);
    assert!(
        std::fs::read_dir(&dir).unwrap().next().is_none(),
        "no output for a bad spec"
    );
}
