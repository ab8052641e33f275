//! The whole recipe: generate `ur5.rs` into OUT_DIR from this crate's own spec.

fn main() -> Result<(), poekin_codegen::Error> {
    poekin_codegen::Config::new().spec("ur5.toml").compile()?;
    Ok(())
}
