//! `poekin import FORMAT FILE`: another robot description as a spec (TOML) on stdout.

use std::process::ExitCode;

use clap::Subcommand;

use poekin::import::urdf::{self, UrdfOptions};

/// Source formats of `poekin import`; a new format is one more variant.
#[derive(Subcommand)]
pub(crate) enum ImportFormat {
    /// A URDF file: one row per link from the base to the tips, joints with their limits,
    /// mimic joints as gains and offsets of the joint they follow.
    Urdf {
        /// URDF file.
        file: String,
        /// Base link, whose frame becomes the base frame (default: the root link).
        #[arg(long)]
        base: Option<String>,
        /// Tip links (repeat or list several); default: every leaf link below the base.
        #[arg(long = "tip", num_args = 1.., action = clap::ArgAction::Append)]
        tips: Vec<String>,
    },
    /// A dVRK arm file (share/kinematic/*.json), optionally followed by a tool file
    /// (share/tool/*.json).
    Dvrk(super::import_dvrk::ImportDvrkArgs),
}

pub(crate) fn run(format: ImportFormat) -> Result<ExitCode, String> {
    let spec = match format {
        ImportFormat::Dvrk(args) => return super::import_dvrk::run(args),
        ImportFormat::Urdf { file, base, tips } => {
            urdf::import_file(&file, &UrdfOptions { base, tips }).map_err(|e| e.to_string())?
        }
    };
    super::emit_stdout(&spec)?;
    Ok(ExitCode::SUCCESS)
}
