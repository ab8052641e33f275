//! The `poekin` command line: `check`, `fk`, `jacobian`, … over spec files; see
//! `poekin --help`. The application above the library: argument parsing, JSON lines and CSV
//! in and out, the bench harness and the figures live here, not in `poekin`.
//!
//! Exit codes: 0 success, 1 any error (bad spec, bad input line, disagreement), 2 usage.

mod bench;
mod bench_ik;
mod check;
mod compare;
mod csv_out;
mod dynamics;
mod excite;
mod export;
mod identify;
mod ik;
mod import;
mod import_dvrk;
mod input;
mod lines;
mod path;
mod plot;
mod poses;
mod render;
mod timing;

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use poekin::{JacobianKind, Robot};

#[derive(Parser)]
#[command(
    name = "poekin",
    version,
    about = "Product-of-exponentials kinematics from a robot spec (dVRK PSM and others)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Evaluation engines selectable on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum EngineArg {
    /// Generic PoE evaluator.
    Runtime,
    /// DH table.
    Dh,
    /// Code generated at build time (compiled-in specs only).
    Generated,
}

impl From<EngineArg> for poekin::Engine {
    fn from(e: EngineArg) -> poekin::Engine {
        match e {
            EngineArg::Runtime => poekin::Engine::Poe,
            EngineArg::Dh => poekin::Engine::Dh,
            EngineArg::Generated => poekin::Engine::Generated,
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum KindArg {
    Space,
    Body,
    Analytic,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a spec; where it has PoE and DH, compare them on random configurations.
    Check {
        /// Spec file (TOML).
        spec: String,
        /// Number of random configurations within the joint limits (at most 1000000).
        #[arg(long, default_value_t = 1000, value_parser = bounded(0, MAX_COUNT))]
        samples: usize,
        /// Largest accepted disagreement per matrix entry (m, rad, dimensionless).
        #[arg(long, default_value_t = 1e-9, allow_negative_numbers = true)]
        tol: f64,
        /// Seed of the random configurations.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Forward kinematics: the frame's pose in the base frame, {"T": 4x4 row-major}.
    Fk {
        /// Spec file (TOML).
        spec: String,
        /// Output frame (default: the spec's default_frame).
        #[arg(long)]
        frame: Option<String>,
        #[arg(long, value_enum, default_value_t = EngineArg::Runtime)]
        engine: EngineArg,
        /// Joint values, comma-separated, in the spec's joint order (rad, m). Without it,
        /// JSON lines {"q": [...]} are read from stdin.
        #[arg(long, allow_hyphen_values = true)]
        q: Option<String>,
    },
    /// Time FK, space Jacobian and fused FK + Jacobian per engine (median ns per call).
    Bench {
        /// Spec file (TOML).
        spec: String,
        /// Output frame (default: the spec's default_frame).
        #[arg(long)]
        frame: Option<String>,
        /// Number of seeded configurations within the joint limits (at most 1000000).
        #[arg(long, default_value_t = 10_000, value_parser = bounded(1, MAX_COUNT))]
        configs: usize,
        /// Timed passes over the configurations (the median is reported; at most 10000).
        #[arg(long, default_value_t = 31, value_parser = bounded(1, MAX_PASSES))]
        passes: usize,
        /// One JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Print the generated Rust module for a spec (what build.rs writes into OUT_DIR).
    Gen {
        /// Spec file (TOML).
        spec: String,
    },
    /// Jacobian of a frame: {"J": rows}, 6×n (space, body) or 3×n (analytic).
    Jacobian {
        /// Spec file (TOML).
        spec: String,
        /// Output frame (default: the spec's default_frame).
        #[arg(long)]
        frame: Option<String>,
        /// space: base-frame twist; body: twist in the frame; analytic: origin velocity.
        #[arg(long, value_enum, default_value_t = KindArg::Space)]
        kind: KindArg,
        #[arg(long, value_enum, default_value_t = EngineArg::Runtime)]
        engine: EngineArg,
        /// Joint values, comma-separated (rad, m). Without it, JSON lines from stdin.
        #[arg(long, allow_hyphen_values = true)]
        q: Option<String>,
    },
    /// Inverse kinematics: joint values reaching a target pose (closed form, DLS/LM or GD).
    Ik(ik::IkArgs),
    /// Follow a Cartesian path (an arc or poses from a CSV); write a CSV and SVG/PNG figures.
    Path(path::PathArgs),
    /// Benchmark every IK method on seeded reachable targets.
    BenchIk(bench_ik::BenchIkArgs),
    /// How far two models of one robot disagree (optionally after fitting base and tool).
    Compare(compare::CompareArgs),
    /// Convert another robot description (URDF, dVRK JSON) into a spec, printed on stdout.
    #[command(subcommand)]
    Import(import::ImportFormat),
    /// Write a spec in another robot description format (URDF) on stdout.
    #[command(subcommand)]
    Export(export::ExportFormat),
    /// Inverse dynamics, regressors, gravity, mass matrix or Coriolis forces (JSON lines).
    Dynamics(dynamics::DynamicsArgs),
    /// Optimised Fourier excitation trajectory for dynamic identification (CSV, JSON, figure).
    Excite(excite::ExciteArgs),
    /// Identify dynamic parameters (OLS, WLS, physically consistent) from measured data (CSV).
    Identify(identify::IdentifyArgs),
}

/// `n` and the noun, singular for one: "1 frame", "14 frames".
pub(crate) fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// Most samples, configurations or targets one command draws (`--samples`, `--configs`,
/// `--targets`): each is a joint vector in memory, and a million is minutes of work already.
pub(crate) const MAX_COUNT: usize = 1_000_000;
/// Most timed passes of `bench`.
pub(crate) const MAX_PASSES: usize = 10_000;
/// Most solver iterations per attempt (`--max-iterations`).
pub(crate) const MAX_ITERATIONS: usize = 1_000_000;
/// Most DLS restarts (`--restarts`).
pub(crate) const MAX_RESTARTS: usize = 1_000;

/// A clap parser of a count in `lo..=hi`: a larger value is a usage error naming the range,
/// never an allocation that aborts or a loop that runs for hours.
pub(crate) fn bounded(lo: usize, hi: usize) -> clap::builder::RangedU64ValueParser<usize> {
    clap::builder::RangedU64ValueParser::<usize>::new().range(lo as u64..=hi as u64)
}

/// Entry point of the `poekin` binary.
fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli.command) {
        Ok(code) => code,
        Err(msg) => {
            // Not eprintln!, which panics when stderr is closed.
            let _ = writeln!(std::io::stderr(), "error: {msg}");
            ExitCode::from(1)
        }
    }
}

fn load(spec: &str) -> Result<Robot, String> {
    Robot::from_file(spec).map_err(|e| e.to_string())
}

fn run(command: Command) -> Result<ExitCode, String> {
    match command {
        Command::Check {
            spec,
            samples,
            tol,
            seed,
        } => check::run(&spec, samples, tol, seed),
        Command::Bench {
            spec,
            frame,
            configs,
            passes,
            json,
        } => bench::run(&spec, frame.as_deref(), configs, passes, json),
        Command::Gen { spec } => {
            // Read with the spec reader's size limit (SpecSource::read has none).
            let text = poekin_model::validate::read_spec(&spec).map_err(|e| e.to_string())?;
            let source = poekin_model::SpecSource::new(&spec, text);
            let code = poekin_codegen::generate_to_string(&source).map_err(|e| e.to_string())?;
            emit_stdout(&code)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Fk {
            spec,
            frame,
            engine,
            q,
        } => {
            let robot = load(&spec)?;
            let eval = lines::Evaluator::new(&robot, frame.as_deref(), engine)?;
            Ok(lines::serve(q.as_deref(), "T", |q| eval.fk(q)))
        }
        Command::Jacobian {
            spec,
            frame,
            kind,
            engine,
            q,
        } => {
            let robot = load(&spec)?;
            let eval = lines::Evaluator::new(&robot, frame.as_deref(), engine)?;
            let kind = match kind {
                KindArg::Space => JacobianKind::Space,
                KindArg::Body => JacobianKind::Body,
                KindArg::Analytic => JacobianKind::Analytic,
            };
            Ok(lines::serve(q.as_deref(), "J", |q| eval.jacobian(kind, q)))
        }
        Command::Ik(args) => ik::run(args),
        Command::Path(args) => path::run(args),
        Command::BenchIk(args) => bench_ik::run(args),
        Command::Import(format) => import::run(format),
        Command::Export(format) => export::run(format),
        Command::Compare(args) => compare::run(args),
        Command::Dynamics(args) => dynamics::run(args),
        Command::Excite(args) => excite::run(args),
        Command::Identify(args) => identify::run(args),
    }
}

/// Writes `text` to stdout; a closed or full stdout is an error (exit 1), never a panic.
pub(crate) fn emit_stdout(text: &str) -> Result<(), String> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| format!("cannot write to stdout: {e}"))
}
