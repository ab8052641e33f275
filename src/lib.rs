#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod dh_eval;
pub mod error;
pub mod poe;
pub mod robot;

pub use error::EvalError;
pub use poekin_codegen::{Model, SpecError};
pub use robot::{Engine, Jacobian, JacobianKind, Robot};
