//! Generates the specialised kinematics of the shipped specs into OUT_DIR (see
//! src/generated.rs), and of the test fixtures into OUT_DIR/fixtures (used by tests only).

fn main() -> Result<(), poekin_codegen::Error> {
    poekin_codegen::compile_specs(&["psm-spec/psm.toml", "psm-spec/psm-classic.toml"])?;
    let out = std::path::PathBuf::from(
        std::env::var_os("OUT_DIR").ok_or(poekin_codegen::Error::NoOutDir)?,
    );
    let fixtures = out.join("fixtures");
    std::fs::create_dir_all(&fixtures).map_err(|e| poekin_codegen::Error::Io {
        path: fixtures.display().to_string(),
        message: e.to_string(),
    })?;
    let mut config = poekin_codegen::Config::new();
    config.out_dir(&fixtures);
    for spec in [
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
    ] {
        config.spec(spec);
    }
    config.compile().map(|_| ())
}
