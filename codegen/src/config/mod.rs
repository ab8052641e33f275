//! The `build.rs` interface, shaped like prost-build: a small [`Config`] builder, a one-line
//! [`compile_specs`], and the I/O-free [`generate_to_string`] for tests.

mod builder;
mod error;
mod generate;
mod output;

use std::path::Path;

pub use builder::Config;
pub use error::Error;
pub use poekin_model::SpecSource;

/// Validates a spec and returns the generated, formatted Rust source (with the default
/// [`Config`], so the code needs the crate `poekin-math`). No I/O.
pub fn generate_to_string(spec: &SpecSource) -> Result<String, Error> {
    Config::new().generate_to_string(spec)
}

/// Per-spec settings: which frames get code and the name of the module. Given to
/// [`Config::spec_with`] or [`Config::generate_to_string_with`]; [`Config::frames`] and
/// [`Config::module`] set them on the spec added last.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SpecOptions {
    frames: Option<Vec<String>>,
    module: Option<String>,
    kinematics_only: bool,
}

impl SpecOptions {
    /// Every frame, the module named after the robot (what [`Config::spec`] uses).
    pub fn new() -> SpecOptions {
        SpecOptions::default()
    }

    /// Only these frames get functions (see [`Config::frames`]).
    pub fn frames<S: Into<String>>(mut self, frames: impl IntoIterator<Item = S>) -> SpecOptions {
        self.frames = Some(frames.into_iter().map(Into::into).collect());
        self
    }

    /// The module (and output file stem) name (see [`Config::module`]).
    pub fn module(mut self, module: impl Into<String>) -> SpecOptions {
        self.module = Some(module.into());
        self
    }

    /// Kinematics only, even for a spec with `[dynamics]` (see [`Config::kinematics_only`]).
    pub fn kinematics_only(mut self) -> SpecOptions {
        self.kinematics_only = true;
        self
    }
}

/// `Config::new().spec(..)….compile()` in one call, for a one-line `build.rs`:
///
/// ```no_run
/// // build.rs of a crate with `robot.toml` next to its Cargo.toml
/// fn main() -> Result<(), poekin_codegen::Error> {
///     poekin_codegen::compile_specs(&["robot.toml"]) // writes $OUT_DIR/<robot>.rs
/// }
/// ```
///
/// Outside a build script `OUT_DIR` is unset, and that is an error, not a panic:
///
/// ```
/// # // SAFETY: doctests are single-threaded processes of their own.
/// # unsafe { std::env::remove_var("OUT_DIR") };
/// let e = poekin_codegen::compile_specs(&["robot.toml"]).unwrap_err();
/// assert!(matches!(e, poekin_codegen::Error::NoOutDir));
/// ```
pub fn compile_specs(specs: &[impl AsRef<Path>]) -> Result<(), Error> {
    let mut config = Config::new();
    for s in specs {
        config.spec(s);
    }
    config.compile().map(|_| ())
}
