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

/// A valid spec whose frame names would generate the same function twice is refused.
#[test]
fn function_name_clash_is_an_error() {
    let rel = "tests/fixtures/codegen/bad_function_clash.toml";
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    let spec = SpecSource::new(rel, std::fs::read_to_string(path).unwrap());
    insta::assert_snapshot!(generate_to_string(&spec).unwrap_err().to_string());
}

/// Two specs of one robot name in one `compile` would overwrite each other: refused.
#[test]
fn duplicate_robot_in_one_compile_is_an_error() {
    let dir = std::env::temp_dir().join(format!("poekin-dup-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = dir.join("a.toml");
    let b = dir.join("b.toml");
    let planar = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/codegen/planar2.toml"
    ))
    .unwrap();
    std::fs::write(&a, &planar).unwrap();
    std::fs::write(&b, planar.replace("0.5]", "0.6]")).unwrap();
    let err = Config::new()
        .spec(&a)
        .spec(&b)
        .out_dir(&dir)
        .rerun_if_changed(false)
        .compile()
        .unwrap_err();
    assert!(
        matches!(err, poekin_codegen::Error::DuplicateRobot { ref robot, .. } if robot == "planar2"),
        "{err}"
    );
}
