//! Generates the specialised kinematics of the shipped specs into OUT_DIR (see
//! src/generated.rs), and of the test fixtures into OUT_DIR/fixtures (used by tests only).

fn main() -> Result<(), poekin_codegen::Error> {
    let mut shipped = poekin_codegen::Config::new();
    shipped
        .spec("psm-spec/psm.toml")
        .spec("psm-spec/psm-classic.toml");
    // The dVRK arms with their default frame only (what the dVRK reports as measured_cp):
    // every frame of every arm would be several times the code, for frames the runtime
    // evaluator serves as well. Their files' point masses (`[dynamics]`) are for the runtime
    // dynamics; only psm-dynamics.toml's dynamics are generated.
    for (spec, frame) in [
        ("robots/dvrk/ecm.toml", "roll"),
        ("robots/dvrk/ecm-si.toml", "roll"),
        ("robots/dvrk/mtml.toml", "wrist_roll"),
        ("robots/dvrk/mtmr.toml", "wrist_roll"),
        ("robots/dvrk/psm-si.toml", "tool_tip"),
        ("robots/dvrk/psm-si-physical.toml", "insertion2"),
        ("robots/dvrk/ecm-si-physical.toml", "insertion"),
    ] {
        shipped.spec(spec).frames([frame]).kinematics_only();
    }
    shipped.compile()?;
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
    // Frame selection on a deep chain (tests/suite/codegen_config.rs): `r29` alone is written out in
    // full; with `r20` it is composed from `r20`.
    config
        .spec("tests/fixtures/codegen/deep_chain.toml")
        .module("deep_chain_tip")
        .frames(["r29"])
        .spec("tests/fixtures/codegen/deep_chain.toml")
        .module("deep_chain_sparse")
        .frames(["r29", "r20"]);
    config.compile().map(|_| ())
}
