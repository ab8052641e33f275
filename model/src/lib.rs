#![doc = include_str!("../README.md")]
//!
//! Data flows one way: spec text ([`spec`]) → validated [`Model`] ([`model`]) → IR ([`ir`]);
//! the generator (`poekin-codegen`) lowers the IR to Rust, the runtime (`poekin`) evaluates it.
#![warn(missing_docs)]
// Spec errors carry file, field and location; they are built once per failed load, so their
// size is irrelevant next to the clarity of a plain struct.
#![allow(clippy::result_large_err)]

pub mod angle;
pub mod check;
pub mod dh;
pub mod dynamics_spec;
pub mod error;
pub mod eval;
pub mod geometry;
pub mod ir;
pub mod model;
pub mod origin;
pub mod sample;
pub mod sha256;
mod source;
pub mod spec;
pub mod validate;

pub use error::{Location, SpecError, SpecErrorKind};
pub use model::Model;
pub use source::SpecSource;
