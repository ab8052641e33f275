//! poekin-codegen: spec parsing, validation and the kinematic model of poekin, plus (in
//! [`emit`]) the generator of specialised Rust code, callable from any crate's `build.rs`.
//!
//! Data flows one way: spec text ([`spec`]) → validated [`model::Model`] → Rust tokens.
//!
//! Conventions: twists `[omega; v]`, metres and radians, poses as 4x4 homogeneous matrices
//! expressed in the robot's base (space) frame.
#![warn(missing_docs)]
// Spec errors carry file, field and location; they are built once per failed load, so their
// size is irrelevant next to the clarity of a plain struct.
#![allow(clippy::result_large_err)]

pub mod angle;
pub mod check;
pub mod config;
pub mod dh;
pub mod dynamics_spec;
pub mod emit;
pub mod error;
pub mod fold;
pub mod model;
pub mod origin;
pub mod se3;
mod select;
pub mod sha256;
pub mod spec;
pub mod validate;

pub use config::{Config, Error, SpecOptions, SpecSource, compile_specs, generate_to_string};
pub use error::{Location, SpecError, SpecErrorKind};
pub use model::Model;
