//! Generates `awkward.rs` into OUT_DIR from `awkward.toml`, as any user's crate would.

fn main() -> Result<(), poekin_codegen::Error> {
    poekin_codegen::compile_specs(&["awkward.toml"])
}
