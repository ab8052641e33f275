//! Test-only: the modules `poekin-codegen` generates from the test fixture specs (see
//! `build.rs`), one per spec, as the generator's module index declares them, and the
//! directory holding the generated files (which the freshness and frame-selection tests read).
#![allow(missing_docs)]

/// Directory of the generated files and of their index `poekin_robots.rs`.
pub const DIR: &str = concat!(env!("OUT_DIR"), "/fixtures");

include!(concat!(env!("OUT_DIR"), "/fixtures/poekin_robots.rs"));

poekin::include_robot!(
    /// `tests/fixtures/codegen/deep_chain.toml` again, through the macro a user's crate calls
    /// (`tests/suite/codegen_config.rs` compares it with the index's `deep_chain`).
    pub mod deep_chain_by_macro = "fixtures/deep_chain"
);
