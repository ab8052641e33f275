#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
// Spec errors carry file, field and location; they are built once per failed load, so their
// size is irrelevant next to the clarity of a plain struct.
#![allow(clippy::result_large_err)]

pub mod batch;
pub mod compare;
pub mod dynamics;
pub mod error;
#[cfg(feature = "excitation")]
pub mod excitation;
pub mod export;
pub mod generated;
#[cfg(feature = "identify")]
pub mod identify;
pub mod ik;
#[cfg(feature = "import")]
pub mod import;
pub mod kinematics;

pub use error::EvalError;
pub use kinematics::{Engine, Jacobian, JacobianKind, Kinematics, Robot};
/// The one seeded sampler (SplitMix64) of poekin, from the model crate.
pub use poekin_model::sample;
pub use poekin_model::{Model, SpecError};

// The guide pages' Rust examples are doctests too (they name this crate's API).
#[cfg(doctest)]
#[doc = include_str!("../docs/generated-code.md")]
struct GeneratedCodeGuide;
#[cfg(doctest)]
#[doc = include_str!("../docs/ik.md")]
struct IkGuide;
