//! The reference evaluators: the product of exponentials of the raw screws, and the DH table
//! link by link. They are written for clarity, not speed, and are what everything faster is
//! checked against: the build-time PoE-vs-DH check ([`crate::check`]), `poekin check`, and the
//! tests of the runtime engine and of the generated code. Inputs are assumed checked (a frame
//! or row index of the model, a joint vector of length `dof`).
//!
//! Conventions: poses are 4×4 homogeneous transforms in the base frame (m); Jacobian columns
//! are twists `[omega; v]` in the base frame per unit joint velocity (rad/s or m/s).

pub mod dh;
pub mod poe;
