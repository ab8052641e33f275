//! The whole recipe: generate `ur5.rs` (and the module index `poekin_robots.rs`) into OUT_DIR
//! from this crate's own spec; `src/lib.rs` includes the index.

fn main() -> Result<(), poekin_codegen::Error> {
    poekin_codegen::Config::new()
        .spec("ur5.toml")
        .module("ur5")
        .compile()?;
    Ok(())
}
