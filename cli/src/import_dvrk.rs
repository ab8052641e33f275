//! `poekin import dvrk ARM.json [TOOL.json]`: print the spec of a dVRK arm (and tool); a
//! variant of `poekin import` (`import.rs`).

use std::process::ExitCode;

use clap::Args;

use poekin::import::dvrk::{self, Options, Source};

#[derive(Args)]
pub(crate) struct ImportDvrkArgs {
    /// The arm's JSON file (e.g. PSM.json, ECM_Si.json, MTMR.json, PSM_Si_physical.json).
    arm: String,
    /// A tool's JSON file: its links replace the arm's after the first three; its
    /// tooltip_offset becomes the frame tool_tip (the default frame).
    tool: Option<String>,
    /// Read theta and offset values of exactly ±1.5708 as ±pi/2 too (the dVRK does so for
    /// alpha only).
    #[arg(long)]
    ideal_angles: bool,
    /// How rows are driven by joints, for the physical models: "ROW=[GAIN*]JOINT, …", e.g.
    /// "yaw=yaw, pitch1=pitch, pitch2=-pitch, pitch3=pitch, insertion1=0.5*insertion,
    /// insertion2=0.5*insertion" (every active row listed; passive rows are fixed).
    #[arg(long, allow_hyphen_values = true)]
    coupling: Option<String>,
    /// A dVRK file whose links give the joints' limits by name (qmin, qmax), e.g.
    /// PSM_Si.json for PSM_Si_physical.json.
    #[arg(long)]
    limits: Option<String>,
    /// Also write [[screws]] and the default frame's [[frames]] entry, computed at q = 0 with
    /// cisst's link formulas, for `poekin check` to compare with the DH table.
    #[arg(long)]
    screws: bool,
    /// Robot name (default: the file names, lower-cased).
    #[arg(long)]
    robot: Option<String>,
}

/// `poekin import dvrk`: prints the spec (TOML) on stdout.
pub(crate) fn run(args: ImportDvrkArgs) -> Result<ExitCode, String> {
    let arm = Source::read(&args.arm).map_err(|e| e.to_string())?;
    let tool = args
        .tool
        .as_deref()
        .map(Source::read)
        .transpose()
        .map_err(|e| e.to_string())?;
    let options = Options {
        ideal_angles: args.ideal_angles,
        coupling: args
            .coupling
            .as_deref()
            .map(dvrk::parse_coupling)
            .transpose()
            .map_err(|e| e.to_string())?,
        limits: args
            .limits
            .as_deref()
            .map(Source::read)
            .transpose()
            .map_err(|e| e.to_string())?,
        screws: args.screws,
        robot: args.robot,
    };
    let imported = dvrk::import(&arm, tool.as_ref(), &options).map_err(|e| e.to_string())?;
    super::emit_stdout(&imported.toml)?;
    Ok(ExitCode::SUCCESS)
}
