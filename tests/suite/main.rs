//! The integration tests of the library, as one test binary: one file (module) per subject, as they were
//! when each was a test crate of its own. One binary links once and compiles the generic
//! code they share (nalgebra, the evaluators) once, where 40 crates did both 40 times on a
//! fresh clone's test build. `ik_alloc.rs` stays a crate of its own: it installs a counting
//! global allocator. The tests that run the `poekin` binary are in `cli/tests/suite`.

#[path = "../common/mod.rs"]
mod common;
#[path = "../identify_support/mod.rs"]
mod identify_support;
// The committed generated dynamics, which `generated_dynamics` and `wang_regressor` test
// (compiled once, warning-free as a user's crate would need it).
#[rustfmt::skip]
#[deny(warnings)]
#[allow(dead_code)]
#[path = "../../generated/psm_dynamics.rs"]
mod golden_psm_dynamics;

mod architecture;
mod bad_specs;
mod batch;
mod codegen_config;
mod codegen_injection;
mod codegen_snapshots;
mod dvrk_import;
mod dvrk_inertia;
mod dynamics_base;
mod dynamics_identification;
mod dynamics_rnea;
mod dynamics_spec;
mod excitation;
mod excitation_design;
mod fast_sin_cos_flag;
mod fuzz_specs;
mod generated;
mod generated_deep;
mod generated_dynamics;
mod identify;
mod identify_statistics;
mod ik;
mod ik_accuracy;
mod ik_general_axes;
mod kinematics;
mod metadata;
mod pinocchio_dynamics;
mod properties;
mod reference;
mod scaling;
mod spec_readme;
mod symbolic_zero;
mod wang_regressor;
