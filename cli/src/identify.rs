//! `poekin identify`: dynamic parameters from a measured trajectory (dVRK CSV format), by OLS,
//! WLS and the physically consistent fit, with relative RMS errors on training and validation
//! data, as a table or JSON, and a plot of measured vs predicted torques.

mod plot;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, ValueEnum};

use poekin::dynamics::DynamicModel;
use poekin::identify::{
    Bound, ColumnMap, Method, Options, Preprocess, TorqueFilter, default_bounds, identify, read_csv,
};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum MethodArg {
    Ols,
    Wls,
    Consistent,
    All,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum TorqueFilterArg {
    Parallel,
    TorqueOnly,
    Off,
}

/// Joint space of the data files' wrist columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum CsvSpaceArg {
    /// The robot's measured joint space (for the PSM [wrist_pitch, wrist_yaw, jaw]), mapped to
    /// the model's coordinates through the spec's [dynamics.coupling].
    Measured,
    /// The model's coordinates (for the PSM the motor-side q5..q7), used as they are.
    Model,
}

#[derive(Args)]
pub(crate) struct IdentifyArgs {
    /// Spec file (TOML) with a [dynamics] section.
    spec: String,
    /// Training data: CSV, no header, 3n columns q, qdot, tau (in --csv-space), one line per
    /// sample at --rate.
    data: PathBuf,
    /// Validation data in the same format (not used for fitting).
    #[arg(long)]
    validate: Option<PathBuf>,
    /// Score the validation errors over the rows START:END of the validation file only
    /// (0-based, END excluded, counted before trimming), as the literature scores one period
    /// of a longer recording: sample numbers (200:1312) or seconds at --rate (1s:6.56s).
    #[arg(long, requires = "validate", allow_hyphen_values = true)]
    validate_window: Option<String>,
    #[arg(long, value_enum, default_value_t = MethodArg::All)]
    method: MethodArg,
    /// One JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Plot measured vs predicted torque per joint (validation data if given) to an .svg or
    /// .png file.
    #[arg(long)]
    plot: Option<String>,
    /// Low-pass cutoff (Hz) of the zero-phase 6th-order Butterworth filter; 0: no filtering.
    #[arg(long, default_value_t = 5.0)]
    cutoff: f64,
    /// How the torques are filtered. parallel: the torques and every column of the
    /// regressor with the same zero-phase filter, so tau_f = Y_f pi holds exactly (Coulomb
    /// friction jumps are smeared alike on both sides); torque-only: the torques alone (the
    /// paper), a model error where a velocity changes sign; off: neither.
    #[arg(long, value_enum, default_value_t = TorqueFilterArg::Parallel)]
    torque_filter: TorqueFilterArg,
    /// Same as --torque-filter off.
    #[arg(long, conflicts_with = "torque_filter")]
    no_torque_filter: bool,
    /// Joint space of the files. model (the default): the model's coordinates (for the PSM
    /// the motor-side q5..q7), used as they are; the reference package's logging script
    /// (run_robot_with_vel.py) reverts the tool coupling before it saves, so its recorded
    /// files are in this space. measured: the robot's joint space (the dVRK's wrist pitch,
    /// wrist yaw, jaw, as its ROS topics give them), mapped to the model's coordinates through
    /// the spec's [dynamics.coupling].
    #[arg(long, value_enum, default_value_t = CsvSpaceArg::Model)]
    csv_space: CsvSpaceArg,
    /// Sample rate of the data (Hz).
    #[arg(long, default_value_t = 200.0)]
    rate: f64,
    /// Samples dropped at each end after filtering (edge transients).
    #[arg(long, default_value_t = 200, value_parser = super::bounded(0, super::MAX_COUNT))]
    trim: usize,
    /// Extra bound of the consistent fit, NAME=LO:HI (either side may be empty), e.g.
    /// L_1.m=0.5:3; repeatable. Friction .fc, .fv and motor inertia .ia are >= 0 by default.
    #[arg(long, allow_hyphen_values = true)]
    bound: Vec<String>,
    /// Relative eigenvalue tolerance of the pseudo-inertia check.
    #[arg(long, default_value_t = 1e-9)]
    tolerance: f64,
    /// Print the wall time of each stage on stderr.
    #[arg(long)]
    time: bool,
}

pub(crate) fn run(args: IdentifyArgs) -> Result<ExitCode, String> {
    let t0 = Instant::now();
    let robot = super::load(&args.spec)?;
    let model = DynamicModel::new(robot.model()).map_err(|e| format!("{}: {e}", args.spec))?;
    let joints: Vec<String> = robot
        .model()
        .joints
        .iter()
        .map(|j| j.name.clone())
        .collect();
    let mut map = ColumnMap::dvrk(model.dof());
    map.measured_space = args.csv_space == CsvSpaceArg::Measured && model.coupling().is_some();
    let read = |p: &Path| read_csv(p, &map, args.rate).map_err(|e| e.to_string());
    let train = read(&args.data)?;
    let validate = args.validate.as_deref().map(read).transpose()?;
    let t_read = t0.elapsed();
    let methods = match args.method {
        MethodArg::Ols => vec![Method::Ols],
        MethodArg::Wls => vec![Method::Wls],
        MethodArg::Consistent => vec![Method::Consistent],
        MethodArg::All => vec![Method::Ols, Method::Wls, Method::Consistent],
    };
    if args.cutoff.is_nan() || args.cutoff < 0.0 {
        return Err(format!("--cutoff {}: must be 0 or positive", args.cutoff));
    }
    if !(args.tolerance > 0.0 && args.tolerance < 1.0) {
        return Err(format!("--tolerance {}: must be in (0, 1)", args.tolerance));
    }
    let validation_window = args
        .validate_window
        .as_deref()
        .map(|w| parse_window(w, args.rate))
        .transpose()?;
    let mut bounds = default_bounds(&model);
    for b in &args.bound {
        bounds.push(parse_bound(&model, b)?);
    }
    let options = Options {
        preprocess: Preprocess {
            cutoff: (args.cutoff > 0.0).then_some(args.cutoff),
            torque_filter: match (args.no_torque_filter, args.torque_filter) {
                (true, _) | (_, TorqueFilterArg::Off) => TorqueFilter::Off,
                (_, TorqueFilterArg::TorqueOnly) => TorqueFilter::TorqueOnly,
                (_, TorqueFilterArg::Parallel) => TorqueFilter::Parallel,
            },
            trim: args.trim,
            ..Preprocess::default()
        },
        map_measured: map.measured_space,
        methods,
        bounds,
        tolerance: args.tolerance,
        regularization: 1e-6,
        base_samples: 300,
        base_seed: 1,
        validation_window,
    };
    let id = identify(&model, &joints, &train, validate.as_ref(), &options)
        .map_err(|e| e.to_string())?;
    let t_fit = t0.elapsed();
    if let Some(file) = &args.plot {
        plot::write(&id, file)?;
    }
    let text = if args.json {
        serde_json::to_string_pretty(&id.report).map_err(|e| e.to_string())? + "\n"
    } else {
        id.report.table()
    };
    super::emit_stdout(&text)?;
    if args.time {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "time: read {:.3} s, preprocess + stack + fits + validation {:.3} s, total {:.3} s",
            t_read.as_secs_f64(),
            (t_fit - t_read).as_secs_f64(),
            t0.elapsed().as_secs_f64()
        );
    }
    let infeasible = id
        .report
        .methods
        .iter()
        .any(|m| m.verification.as_ref().is_some_and(|v| !v.feasible));
    Ok(if infeasible {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// `NAME=LO:HI` against the model's parameter names.
fn parse_bound(model: &DynamicModel, s: &str) -> Result<Bound, String> {
    let bad = |why: &str| format!("--bound {s:?}: {why} (expected NAME=LO:HI, e.g. L_1.m=0.5:3)");
    let (name, range) = s.split_once('=').ok_or_else(|| bad("no '='"))?;
    let (lo, hi) = range.split_once(':').ok_or_else(|| bad("no ':'"))?;
    let index = model
        .parameter_names()
        .iter()
        .position(|n| n == name.trim())
        .ok_or_else(|| bad(&format!("no parameter named {:?}", name.trim())))?;
    let num = |x: &str| -> Result<Option<f64>, String> {
        let x = x.trim();
        if x.is_empty() {
            return Ok(None);
        }
        match x.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(bad(&format!("{x:?} is not a finite number"))),
        }
    };
    let (lower, upper) = (num(lo)?, num(hi)?);
    if let (Some(l), Some(u)) = (lower, upper)
        && l > u
    {
        return Err(bad("lower above upper"));
    }
    Ok(Bound {
        index,
        name: name.trim().to_string(),
        lower,
        upper,
    })
}

/// `--validate-window START:END`: sample numbers, or seconds (a trailing `s`) at `rate` Hz.
fn parse_window(text: &str, rate: f64) -> Result<(usize, usize), String> {
    let bad = |why: &str| {
        format!("--validate-window {text:?}: {why} (START:END, e.g. 200:1312 or 1s:6.56s)")
    };
    let (a, b) = text.split_once(':').ok_or_else(|| bad("no colon"))?;
    let one = |s: &str| -> Result<usize, String> {
        let s = s.trim();
        match s.strip_suffix('s') {
            Some(secs) => {
                let t: f64 = secs
                    .trim()
                    .parse()
                    .map_err(|_| bad(&format!("{s:?} is not a time")))?;
                let k = t * rate;
                if !(t.is_finite() && t >= 0.0 && k <= usize::MAX as f64 / 2.0) {
                    return Err(bad(&format!("{s:?} is not a time >= 0")));
                }
                Ok(k.round() as usize)
            }
            None => s
                .parse()
                .map_err(|_| bad(&format!("{s:?} is not a sample number"))),
        }
    };
    let (start, end) = (one(a)?, one(b)?);
    if start >= end {
        return Err(bad("START must be before END"));
    }
    Ok((start, end))
}
