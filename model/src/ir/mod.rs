//! The intermediate representation between the model and its two consumers (the runtime's
//! evaluators and the emitted code): folded chains of the kinematics ([`fold`]) and the
//! selection of the dynamics' base parameters ([`base`]).

pub mod base;
pub mod fold;
