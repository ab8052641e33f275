//! Generates the test fixtures' code into `OUT_DIR/fixtures`, as a user's `build.rs` would
//! (prost's test crates do the same): the library `poekin` compiles the committed
//! `generated/*.rs` and builds no generator, so test-only generation lives here.

use std::path::{Path, PathBuf};

fn main() -> Result<(), poekin_codegen::Error> {
    let io = |path: &Path, e: std::io::Error| poekin_codegen::Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let out = PathBuf::from(std::env::var_os("OUT_DIR").ok_or(poekin_codegen::Error::NoOutDir)?)
        .join("fixtures");
    std::fs::create_dir_all(&out).map_err(|e| io(&out, e))?;
    // The generated headers name their spec as given; from the repository root they read
    // `tests/fixtures/...`, as the tests (and their snapshots) name them.
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let root = manifest.join("../..");
    std::env::set_current_dir(&root).map_err(|e| io(&root, e))?;
    let specs = [
        "tests/fixtures/codegen/planar2.toml",
        "tests/fixtures/codegen/prismatic.toml",
        "tests/fixtures/codegen/planar_group.toml",
        "tests/fixtures/codegen/tree.toml",
        "tests/fixtures/codegen/dh_only.toml",
        "tests/fixtures/codegen/deep_chain.toml",
        "tests/fixtures/seed_poe.toml",
        "tests/fixtures/psm_classic_literal.toml",
        "tests/fixtures/codegen/arm_dynamics.toml",
        "tests/fixtures/psm_classic_dynamics.toml",
    ];
    // Cargo reads rerun-if-changed paths relative to the package, not to the directory the
    // build script moved to: printed here with the package-relative path.
    println!("cargo:rerun-if-changed=build.rs");
    for s in specs {
        println!("cargo:rerun-if-changed=../../{s}");
    }
    let mut config = poekin_codegen::Config::new();
    config.out_dir(&out).rerun_if_changed(false);
    for s in specs {
        config.spec(s);
    }
    // Frame selection on a deep chain (tests/suite/codegen_config.rs): `r29` alone is written
    // out in full; with `r20` it is composed from `r20`.
    config
        .spec("tests/fixtures/codegen/deep_chain.toml")
        .module("deep_chain_tip")
        .frames(["r29"])
        .spec("tests/fixtures/codegen/deep_chain.toml")
        .module("deep_chain_sparse")
        .frames(["r29", "r20"]);
    config.compile().map(|_| ())
}
