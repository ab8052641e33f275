//! A dependent crate that includes the generated code of `awkward.toml`: rounded constants
//! (3.14, 1.5708, 0.7854, 2.718), joint and frame names that are Rust keywords or look odd
//! (`type`, `fn`, `_`, `A__B`, `Tool__Tip`, `match`, …), 25 frames, and a description that
//! tries to inject code through the generated header. CI runs `cargo clippy --all-targets
//! -- -D warnings` on the workspace, so this crate fails the build if generated code is not
//! lint-clean or if the injection worked.
//!
//! ```
//! let q = [0.1_f32, -0.2, 0.05, 0.3, -0.4, 0.5, -0.6, 0.7];
//! let t = poekin_lint_awkward::awkward::fk_tip(&q); // f32 works like f64
//! assert!((t[(3, 3)] - 1.0).abs() < 1e-6);
//! ```

/// Generated from `awkward.toml` by `build.rs`.
pub mod awkward {
    include!(concat!(env!("OUT_DIR"), "/awkward.rs"));
}
