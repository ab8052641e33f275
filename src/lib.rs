#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
// Spec errors carry file, field and location; they are built once per failed load, so their
// size is irrelevant next to the clarity of a plain struct.
#![allow(clippy::result_large_err)]

pub mod batch;
// Timing helpers shared by `poekin bench` and the criterion benches: not public API.
#[doc(hidden)]
pub mod bench;
pub mod compare;
pub mod dh_eval;
pub mod dynamics;
pub mod error;
pub mod excitation;
pub mod export;
pub mod generated;
pub mod identify;
pub mod ik;
pub mod import;
pub mod poe;
pub use poekin_model::sample;
pub mod robot;

pub use error::EvalError;
pub use poekin_model::{Model, SpecError};
pub use robot::{Engine, Jacobian, JacobianKind, Robot};
