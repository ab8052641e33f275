//! `poekin bench-ik`: success rate and time per solve of every IK method on seeded targets
//! made by FK of random configurations within the limits.

use std::fmt::Write as _;
use std::process::ExitCode;
use std::time::Instant;

use serde_json::json;

use super::ik::{IkEngineArg, solver_for};
use poekin::Kinematics;
use poekin::Robot;
use poekin::ik::{DlsOptions, GdOptions, Ik, Method, SplitMix64};

/// `poekin bench-ik SPEC …`
#[derive(clap::Args, Debug)]
pub(crate) struct BenchIkArgs {
    /// Spec file (TOML).
    pub spec: String,
    /// Output frame (default: the spec's default_frame).
    #[arg(long)]
    pub frame: Option<String>,
    /// Number of targets (at most 1000000).
    #[arg(long, default_value_t = 10_000, value_parser = super::bounded(1, super::MAX_COUNT))]
    pub targets: usize,
    /// Seed of the target configurations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Kinematics the solvers evaluate (default: generated when compiled in from exactly this
    /// spec file, else runtime).
    #[arg(long, value_enum)]
    pub engine: Option<IkEngineArg>,
}

/// Success: position <= 1e-6 m, orientation <= 1e-6 rad, q within the limits.
pub(crate) const SUCCESS_TOL: f64 = 1e-6;

/// One row of the table.
#[derive(Debug, Clone)]
pub(crate) struct Row {
    pub method: String,
    pub note: String,
    pub success: f64,
    pub converged: f64,
    pub median_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    pub median_iterations: usize,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[k.min(sorted.len() - 1)]
}

/// The methods of the table: (name, note, method).
pub(crate) fn methods(closed_form: bool) -> Vec<(String, String, Method)> {
    let mut v = Vec::new();
    if closed_form {
        v.push((
            "closed-form".into(),
            "RCM closed form, nearest to q0".into(),
            Method::ClosedForm,
        ));
    }
    v.push((
        "dls".into(),
        "LM, adaptive damping, limits, cold start at mid-limits, 8 restarts".into(),
        Method::dls(),
    ));
    v.push((
        "dls-no-restarts".into(),
        "the same, 0 restarts".into(),
        Method::Dls(DlsOptions {
            restarts: 0,
            ..DlsOptions::default()
        }),
    ));
    if closed_form {
        v.push((
            "dls+closed-form-seed".into(),
            "LM started from the closed-form solution".into(),
            Method::Dls(DlsOptions {
                closed_form_seed: true,
                ..DlsOptions::default()
            }),
        ));
    }
    v.push((
        "dvrk-config".into(),
        "DLS lambda 0.001 fixed, step tol 1e-12, 1000 it, no limits".into(),
        Method::Dls(DlsOptions::dvrk()),
    ));
    v.push((
        "gd".into(),
        "original: alpha 1, position only, 1 mm, cap 10000".into(),
        Method::GradientDescent(GdOptions::default()),
    ));
    v
}

/// Runs every method on `targets` seeded targets.
pub(crate) fn bench<K: Kinematics>(
    ik: &mut Ik<K>,
    targets: usize,
    seed: u64,
) -> Result<Vec<Row>, String> {
    let (lo, hi) = (
        ik.kinematics().lower().to_vec(),
        ik.kinematics().upper().to_vec(),
    );
    let mut rng = SplitMix64(seed);
    let mut q = vec![0.0; lo.len()];
    let poses: Vec<_> = (0..targets)
        .map(|_| {
            rng.fill_within(&lo, &hi, &mut q);
            ik.kinematics().fk(&q)
        })
        .collect();
    let mut rows = Vec::new();
    for (name, note, method) in methods(ik.closed_form().is_ok()) {
        let mut times = Vec::with_capacity(targets);
        let mut its = Vec::with_capacity(targets);
        let (mut ok, mut conv) = (0usize, 0usize);
        for t in &poses {
            let t0 = Instant::now();
            let r = ik.solve(&method, t, None).map_err(|e| e.to_string())?;
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            its.push(r.iterations);
            conv += r.converged as usize;
            if r.position_error <= SUCCESS_TOL
                && r.orientation_error <= SUCCESS_TOL
                && r.within(&lo, &hi)
            {
                ok += 1;
            }
        }
        times.sort_by(|a, b| a.total_cmp(b));
        its.sort_unstable();
        let n = targets.max(1) as f64;
        rows.push(Row {
            method: name,
            note,
            success: 100.0 * ok as f64 / n,
            converged: 100.0 * conv as f64 / n,
            median_us: percentile(&times, 0.5),
            p99_us: percentile(&times, 0.99),
            max_us: times.last().copied().unwrap_or(f64::NAN),
            median_iterations: its.get(its.len() / 2).copied().unwrap_or(0),
        });
    }
    Ok(rows)
}

pub(crate) fn run(args: BenchIkArgs) -> Result<ExitCode, String> {
    let mut out = String::new();
    let robot = Robot::from_file(&args.spec).map_err(|e| e.to_string())?;
    let frame = robot
        .frame(args.frame.as_deref())
        .map_err(|e| e.to_string())?;
    let frame_name = robot.model().frames[frame].name.clone();
    if args.targets == 0 {
        return Err("--targets must be at least 1".into());
    }
    let mut ik = solver_for(&robot, frame, args.engine)?;
    let engine = if ik.kinematics().is_generated() {
        "generated"
    } else {
        "runtime"
    };
    let rows = bench(&mut ik, args.targets, args.seed)?;
    if args.json {
        let r: Vec<_> = rows
            .iter()
            .map(|r| {
                json!({
                    "method": r.method,
                    "note": r.note,
                    "success_percent": r.success,
                    "converged_percent": r.converged,
                    "median_us": r.median_us,
                    "p99_us": r.p99_us,
                    "max_us": r.max_us,
                    "median_iterations": r.median_iterations,
                })
            })
            .collect();
        let _ = writeln!(
            out,
            "{}",
            json!({
                "spec": args.spec,
                "frame": frame_name,
                "engine": engine,
                "targets": args.targets,
                "seed": args.seed,
                "success": "position <= 1e-6 m, orientation <= 1e-6 rad, q within limits",
                "rows": r,
            })
        );
        super::emit_stdout(&out)?;
        return Ok(ExitCode::SUCCESS);
    }
    let _ = writeln!(
        out,
        "{}: frame {frame_name}, kinematics {engine}, {} (FK of seeded random q within limits, seed {}); success = position <= 1e-6 m, orientation <= 1e-6 rad, q within limits",
        args.spec,
        super::count(args.targets, "target"),
        args.seed
    );
    let _ = writeln!(
        out,
        "| method | success % | converged % | median us | p99 us | max us | median iterations | configuration |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let _ = writeln!(
            out,
            "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.0} | {} | {} |",
            r.method,
            r.success,
            r.converged,
            r.median_us,
            r.p99_us,
            r.max_us,
            r.median_iterations,
            r.note
        );
    }
    super::emit_stdout(&out)?;
    Ok(ExitCode::SUCCESS)
}
