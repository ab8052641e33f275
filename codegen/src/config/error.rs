//! [`Error`]: why generation failed.

use std::fmt;

use crate::emit::EmitError;
use poekin_model::error::SpecError;

// Named by the doc links of the variants.
#[cfg(doc)]
use super::Config;

/// Why generation failed. Its `Debug` form is its message, so a `build.rs` returning
/// `Result<(), Error>` fails the build with the spec's `file:line:column: field: problem`.
#[derive(Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The spec is invalid.
    #[error(transparent)]
    Spec(Box<SpecError>),
    /// The spec is valid but cannot be emitted as Rust.
    #[error("{file}: cannot generate code: {source}")]
    Emit {
        /// Spec file.
        file: String,
        /// Why.
        source: Box<EmitError>,
    },
    /// Reading a spec or writing the output failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
    /// The generated tokens did not parse (a generator bug).
    #[error("internal error: generated code for {file} does not parse: {message}")]
    Internal {
        /// Spec file.
        file: String,
        /// Parser message.
        message: String,
    },
    /// Two specs of one `compile` name the same robot, so both would write `<robot>.rs`.
    #[error("{first} and {second} both define robot {robot:?} (both would write {robot}.rs)")]
    DuplicateRobot {
        /// The robot name.
        robot: String,
        /// First spec.
        first: String,
        /// Second spec.
        second: String,
    },
    /// Two specs of one `compile` were given the same module name (see [`Config::module`]),
    /// so both would write `<module>.rs`.
    #[error("{first} and {second} both generate module {module:?} (both would write {module}.rs)")]
    DuplicateModule {
        /// The module name.
        module: String,
        /// First spec.
        first: String,
        /// Second spec.
        second: String,
    },
    /// A module name given to [`Config::module`] is not usable.
    #[error("{file}: module name {module:?}: {problem}")]
    BadModule {
        /// Spec file.
        file: String,
        /// The name given.
        module: String,
        /// Why.
        problem: String,
    },
    /// A frame given to [`Config::frames`] is not a frame of the spec.
    #[error("{file}: Config::frames: no frame {frame:?} in this spec (its frames: {known})")]
    UnknownFrame {
        /// Spec file.
        file: String,
        /// The frame asked for.
        frame: String,
        /// The spec's frames, comma-separated.
        known: String,
    },
    /// A frame selection that cannot be generated (empty, a frame twice, without the default
    /// frame, or without a frame a `[dynamics]` body hangs on).
    #[error("{file}: Config::frames: {problem}")]
    FrameSelection {
        /// Spec file.
        file: String,
        /// Why.
        problem: String,
    },
    /// The build-time cross-check ([`Config::cross_check`]) found the spec's screw model and
    /// its DH table describing different robots.
    #[error(
        "{file}: frame `{frame}`: the PoE model (screws, home pose) and the DH rows disagree by \
         {position:.3e} m and {rotation:.3e} rad (tolerance {tolerance:e} m, {tolerance:e} rad) at q = {q:?}; \
         fix the spec (`poekin check {file}` compares every frame) or turn the check off with \
         Config::cross_check(false)"
    )]
    ModelsDisagree {
        /// Spec file.
        file: String,
        /// The frame (with a DH row of the same name).
        frame: String,
        /// Largest position disagreement over the sampled configurations (m).
        position: f64,
        /// Largest rotation disagreement (rad).
        rotation: f64,
        /// The tolerance, in m and in rad.
        tolerance: f64,
        /// The configuration of the worst disagreement (rad or m per joint).
        q: Vec<f64>,
    },
    /// A per-spec setting ([`Config::frames`], [`Config::module`]) was given before any
    /// [`Config::spec`], so it applies to no spec.
    #[error(
        "Config::{setting} was called before any Config::spec: it applies to the spec added last"
    )]
    NoSpec {
        /// `frames` or `module`.
        setting: &'static str,
    },
    /// `OUT_DIR` is unset and no output directory was configured.
    #[error("OUT_DIR is not set: call Config::compile from a build script or set Config::out_dir")]
    NoOutDir,
}

impl From<SpecError> for Error {
    fn from(e: SpecError) -> Error {
        Error::Spec(Box::new(e))
    }
}

impl fmt::Debug for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}
