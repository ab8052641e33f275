//! The integration tests of the `poekin` binary, as one test binary (one module per subject)
//! named `suite` like the library's, so that module paths and snapshot names stay as they
//! were when these were modules of the library's suite. Support modules are shared with the
//! library's suite (`tests/` of the repository root).

#[path = "../../../tests/common/mod.rs"]
mod common;
#[path = "../../../tests/identify_json/mod.rs"]
mod identify_json;
#[path = "../../../tests/identify_support/mod.rs"]
mod identify_support;
// The committed generated dynamics of the reference paper's PSM, a second implementation to
// check `poekin dynamics` against.
// (Not rustfmt's: the committed file is the generator's output, kept fresh byte for byte.)
#[rustfmt::skip]
#[deny(warnings)]
#[allow(dead_code)]
#[path = "../../../generated/psm_dynamics.rs"]
mod golden_psm_dynamics;

mod cli;
mod cli_hostile;
mod compare;
mod dvrk_specs;
mod dynamics_cli;
mod excite_cli;
mod identify_cli;
mod ik_cli;
mod ik_degenerate;
mod path_plot;
mod process;
mod urdf_roundtrip;
mod wang_real_data;
