//! `poekin export FORMAT SPEC`: a spec in another robot description format on stdout.

use std::process::ExitCode;

use clap::Subcommand;

/// Target formats of `poekin export`.
#[derive(Subcommand)]
pub(crate) enum ExportFormat {
    /// URDF: a link per frame (same names), joints with origin, axis and limits, planar
    /// groups and couplings as mimic joints.
    Urdf {
        /// Spec file (TOML).
        spec: String,
    },
}

pub(crate) fn run(format: ExportFormat) -> Result<ExitCode, String> {
    let text = match format {
        ExportFormat::Urdf { spec } => {
            let robot = super::load(&spec)?;
            poekin::export::urdf::export(robot.model()).map_err(|e| format!("{spec}: {e}"))?
        }
    };
    super::emit_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}
