//! poekin-codegen: the generator of specialised Rust kinematics and dynamics from a robot
//! spec, callable from any crate's `build.rs`.
//!
//! Data flows one way: spec text → validated [`Model`] → IR (all three in `poekin-model`) →
//! Rust tokens (here).
//!
//! Conventions: twists `[omega; v]`, metres and radians, poses as 4x4 homogeneous matrices
//! expressed in the robot's base (space) frame.
#![warn(missing_docs)]
// Spec errors carry file, field and location; they are built once per failed load, so their
// size is irrelevant next to the clarity of a plain struct.
#![allow(clippy::result_large_err)]

mod config;
mod emit;
mod select;

pub use config::{Config, Error, SpecOptions, SpecSource, compile_specs, generate_to_string};
pub use poekin_model::{Location, Model, SpecError, SpecErrorKind};
