//! `poekin excite`: an optimised Fourier excitation trajectory for dynamic identification
//! (see `poekin::excitation`), printed as a summary or JSON, written as CSV, coefficients JSON
//! and an SVG/PNG figure of the joint positions.

mod figure;

use std::fmt::Write as _;
use std::process::ExitCode;

use super::csv_out::Table;
use super::render::Format;
use poekin::Robot;
use poekin::dynamics::DynamicModel;
use poekin::excitation::{Design, ExcitationError, Fourier, Options, Report, Request};
use poekin_model::spec::JointKind;

/// Most CSV rows (`--rate` times `--duration`).
const MAX_ROWS: usize = 1_000_000;

/// Joint space of the excitation CSV.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum CsvSpace {
    Measured,
    Model,
}

/// `poekin excite SPEC …`
#[derive(clap::Args, Debug)]
pub(crate) struct ExciteArgs {
    /// Spec file (TOML) with a [dynamics] section.
    pub spec: String,
    /// Harmonics per joint (the paper: 6).
    #[arg(long, default_value_t = 6, value_parser = super::bounded(0, 100))]
    pub harmonics: usize,
    /// Base frequency f0 (Hz); the period is 1/f0.
    #[arg(long, default_value_t = 0.18, allow_negative_numbers = true)]
    pub f0: f64,
    /// CSV sample rate (Hz).
    #[arg(long, default_value_t = 200.0, allow_negative_numbers = true)]
    pub rate: f64,
    /// CSV time span (s; default: one period).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Seed of the random search for the optimiser's start.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// COBYLA objective evaluations after the random search (0: random search only).
    #[arg(long, default_value_t = 300, value_parser = super::bounded(0, super::MAX_ITERATIONS))]
    pub iterations: usize,
    /// Start and end at rest: zero velocity and acceleration of every joint at t = 0 and at
    /// the end of every period, so that the robot can run it from standstill (needs 2 or more
    /// harmonics).
    #[arg(long)]
    pub at_rest: bool,
    /// Random feasible candidates for the start.
    #[arg(long, default_value_t = 16, value_parser = super::bounded(1, 100_000))]
    pub starts: usize,
    /// Regressor instants per period (default: 12 per harmonic).
    #[arg(long, value_parser = super::bounded(1, 100_000))]
    pub samples: Option<usize>,
    /// Speed limits for joints whose spec has no `velocity`: one value for all or one per
    /// joint, comma-separated (rad/s, m/s). Default: 1.5 rad/s revolute, 0.2 m/s prismatic.
    #[arg(long, allow_hyphen_values = true)]
    pub velocity: Option<String>,
    /// Acceleration limits, one value or one per joint (rad/s^2, m/s^2). Default: none.
    #[arg(long, allow_hyphen_values = true)]
    pub acceleration: Option<String>,
    /// Do not optimise: evaluate the coefficients of this JSON file (as written by
    /// --coefficients) instead.
    #[arg(long)]
    pub from: Option<String>,
    /// Write t, q, qd, qdd per sample as CSV here.
    #[arg(long)]
    pub csv: Option<String>,
    /// Joint space of the CSV. measured: the robot's (the dVRK's), the coupled joints of the
    /// spec's [dynamics.coupling] replaced by the measured coordinates (for the PSM
    /// [wrist_pitch, wrist_yaw, jaw] = M [motor_5, motor_6, motor_7]), as the robot is
    /// commanded and as `poekin identify` reads its logs; the same as model for a spec without
    /// a coupling. model: the model's coordinates, as optimised.
    #[arg(long, value_enum, default_value_t = CsvSpace::Measured)]
    pub csv_space: CsvSpace,
    /// Write the figure (joint positions and limits over time) as SVG.
    #[arg(long)]
    pub svg: Option<String>,
    /// Write the figure as PNG.
    #[arg(long)]
    pub png: Option<String>,
    /// Write the coefficients {f0, q0, a, b} as JSON here (readable by --from).
    #[arg(long)]
    pub coefficients: Option<String>,
    /// One JSON object on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// A comma-separated list of `n` numbers, or one number for all `n`.
fn per_joint(what: &str, text: &str, n: usize) -> Result<Vec<f64>, String> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|e| format!("--{what}: {:?} is not a number ({e})", s.trim()))
        })
        .collect::<Result<_, _>>()?;
    match v.len() {
        1 => Ok(vec![v[0]; n]),
        k if k == n => Ok(v),
        k => Err(format!(
            "--{what}: {k} values; give one for all joints or one per joint ({n})"
        )),
    }
}

pub(crate) fn run(args: ExciteArgs) -> Result<ExitCode, String> {
    let spec = &args.spec;
    if !(args.rate.is_finite() && args.rate > 0.0) {
        return Err(format!(
            "--rate must be finite and > 0 Hz, got {}",
            args.rate
        ));
    }
    let robot = Robot::from_file(spec).map_err(|e| e.to_string())?;
    let model = robot.model();
    let dynamics = DynamicModel::new(model).map_err(|e| format!("{spec}: {e}"))?;
    let n = model.joints.len();
    let coefficients = match &args.from {
        Some(file) => {
            let text =
                std::fs::read_to_string(file).map_err(|e| format!("cannot read {file}: {e}"))?;
            let f: Fourier = serde_json::from_str(&text).map_err(|e| format!("{file}: {e}"))?;
            Some((f, format!("read from {file}")))
        }
        None => None,
    };
    let request = Request {
        options: Options {
            harmonics: args.harmonics,
            base_frequency: args.f0,
            samples: args.samples,
            seed: args.seed,
            random_starts: args.starts,
            evaluations: args.iterations,
            at_rest: args.at_rest,
        },
        velocity: args
            .velocity
            .as_deref()
            .map(|t| per_joint("velocity", t, n))
            .transpose()?,
        acceleration: args
            .acceleration
            .as_deref()
            .map(|t| per_joint("acceleration", t, n))
            .transpose()?,
        coefficients,
    };
    let design =
        poekin::excitation::design(model, &request).map_err(|e| match (e, &args.from) {
            (ExcitationError::Coefficients(m), Some(file)) => format!("{file}: {m}"),
            (e, _) => format!("{spec}: {e}"),
        })?;
    let trajectory = &design.trajectory;
    let duration = args.duration.unwrap_or(trajectory.period());
    if !(duration.is_finite() && duration > 0.0) {
        return Err(format!(
            "--duration must be finite and > 0 s, got {duration}"
        ));
    }
    let rows = (duration * args.rate).round();
    if rows > MAX_ROWS as f64 {
        return Err(format!(
            "--rate {} Hz times --duration {duration} s is {rows} rows; at most {MAX_ROWS}",
            args.rate
        ));
    }
    let times: Vec<f64> = (0..(rows as usize).max(1))
        .map(|k| k as f64 / args.rate)
        .collect();
    let report = design.report();
    if let Some(file) = &args.csv {
        let coupling = match args.csv_space {
            CsvSpace::Measured => dynamics.coupling(),
            CsvSpace::Model => None,
        };
        let text = csv(model, coupling, trajectory, &times)?;
        std::fs::write(file, text).map_err(|e| format!("cannot write {file}: {e}"))?;
    }
    if let Some(file) = &args.coefficients {
        let text = serde_json::to_string_pretty(&report.coefficients).expect("coefficients encode");
        std::fs::write(file, text + "\n").map_err(|e| format!("cannot write {file}: {e}"))?;
    }
    let figure_files = [(Format::Svg, &args.svg), (Format::Png, &args.png)];
    if figure_files.iter().any(|(_, f)| f.is_some()) {
        let fig = figure(model, &design, &times);
        for (format, file) in figure_files {
            if let Some(file) = file {
                figure::write(&fig, format, file)?;
            }
        }
    }
    let text = if args.json {
        // Through a `Value`, whose keys print sorted, as the command always printed them.
        let v = serde_json::to_value(&report).map_err(|e| format!("cannot encode: {e}"))?;
        format!("{v}\n")
    } else {
        summary(&design, &report)
    };
    super::emit_stdout(&text)?;
    Ok(if design.within_limits {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The CSV: a header naming every column with its unit, then one row per time sample, every
/// number in shortest round-trip form. With a `coupling`, the coupled joints' columns are the
/// measured coordinates (see [`poekin::excitation::sample`]), named by `coupling.measured`, in
/// the unit of the joint they replace. Joint names are identifiers, so nothing is quoted,
/// unless a measured name holds a comma, a double quote or a line break (the spec does not
/// restrict them): that header field is quoted, where it used to break the CSV.
fn csv(
    model: &poekin::Model,
    coupling: Option<&poekin_model::dynamics_spec::Coupling>,
    f: &Fourier,
    times: &[f64],
) -> Result<String, String> {
    let mut out = Table::new();
    out.field("t [s]");
    let unit = |k: JointKind| match k {
        JointKind::Revolute => "rad",
        JointKind::Prismatic => "m",
    };
    let mut names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
    if let Some(c) = coupling {
        for (&j, name) in c.joints.iter().zip(&c.measured) {
            names[j] = name.as_str();
        }
    }
    for (prefix, suffix) in [("q", ""), ("qd", "/s"), ("qdd", "/s^2")] {
        for (j, name) in model.joints.iter().zip(&names) {
            out.field(format_args!("{prefix}.{name} [{}{suffix}]", unit(j.kind)));
        }
    }
    out.end_row();
    let n = f.dof();
    let [q, qd, qdd] = poekin::excitation::sample(f, coupling, times);
    for (k, &t) in times.iter().enumerate() {
        let rows = k * n..(k + 1) * n;
        out.number(t);
        for &x in q[rows.clone()]
            .iter()
            .chain(&qd[rows.clone()])
            .chain(&qdd[rows])
        {
            out.number(x);
        }
        out.end_row();
    }
    out.finish()
}

fn figure(model: &poekin::Model, design: &Design, times: &[f64]) -> figure::Figure {
    let (f, checks, limits, condition) = (
        &design.trajectory,
        &design.checks,
        &design.limits,
        design.condition,
    );
    let states: Vec<Vec<f64>> = times.iter().map(|&t| f.state(t).0).collect();
    figure::Figure {
        title: vec![
            format!(
                "{}: Fourier excitation, {} harmonics, f0 = {} Hz",
                model.robot,
                f.harmonics(),
                f.base_frequency()
            ),
            format!(
                "joint positions over {:.3} s; condition number of the base regressor {:.1}",
                times.last().copied().unwrap_or(0.0),
                condition
            ),
        ],
        t: times.to_vec(),
        panels: model
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| figure::Panel {
                name: j.name.clone(),
                kind: j.kind,
                lower: limits.lower[i],
                upper: limits.upper[i],
                max_speed: checks[i].max_speed,
                speed_limit: limits.velocity[i],
                values: states.iter().map(|q| q[i]).collect(),
            })
            .collect(),
    }
}

/// The text summary: the report's numbers as a table.
fn summary(design: &Design, r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: Fourier excitation, {} harmonics, f0 = {} Hz (period {:.4} s); base regressor \
         ({} base parameters) stacked at {} instants per period",
        r.robot, r.harmonics, r.f0, r.period, r.base_parameters, r.samples_per_period
    );
    match r.condition_start {
        Some(c0) => {
            let _ = writeln!(
                s,
                "condition number: {c0:.2} (best of {} random starts, seed {}) -> {:.2} \
                 after {} evaluations (COBYLA: {}), {:.2} s",
                r.random_starts, r.seed, r.condition, r.evaluations, r.optimiser, r.seconds
            );
        }
        None => {
            let _ = writeln!(s, "condition number: {:.2} ({})", r.condition, r.optimiser);
        }
    }
    let _ = writeln!(
        s,
        "{:<12} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}",
        "joint", "lower", "upper", "min", "max", "margin", "max|qd|", "limit", "max|qdd|"
    );
    for j in &r.joints {
        let _ = writeln!(
            s,
            "{:<12} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>10.4}",
            j.name,
            j.lower,
            j.upper,
            j.min,
            j.max,
            j.position_margin,
            j.max_speed,
            j.velocity_limit,
            j.max_acceleration
        );
    }
    let pos = design
        .checks
        .iter()
        .map(|c| c.position_margin)
        .fold(f64::INFINITY, f64::min);
    let vel = design
        .checks
        .iter()
        .map(|c| c.velocity_margin)
        .fold(f64::INFINITY, f64::min);
    let _ = writeln!(
        s,
        "limits {} at {} instants of one period: smallest position margin {pos:.4}, \
         smallest speed margin {vel:.4} (rad or m, per s)",
        if r.within_limits {
            "respected"
        } else {
            "VIOLATED"
        },
        r.limits_checked_at
    );
    let coefficients = serde_json::to_value(&r.coefficients).expect("coefficients encode");
    let _ = writeln!(s, "coefficients: {coefficients}");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use poekin_model::dynamics_spec::Coupling;

    /// The CSV as written by hand before it went through the `csv` crate: the oracle of
    /// byte-identical output.
    fn csv_by_hand(
        model: &poekin::Model,
        coupling: Option<&poekin_model::dynamics_spec::Coupling>,
        f: &Fourier,
        times: &[f64],
    ) -> String {
        let mut out = String::from("t [s]");
        let unit = |k: JointKind| match k {
            JointKind::Revolute => "rad",
            JointKind::Prismatic => "m",
        };
        let mut names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
        if let Some(c) = coupling {
            for (&j, name) in c.joints.iter().zip(&c.measured) {
                names[j] = name.as_str();
            }
        }
        for (prefix, suffix) in [("q", ""), ("qd", "/s"), ("qdd", "/s^2")] {
            for (j, name) in model.joints.iter().zip(&names) {
                let _ = write!(out, ",{prefix}.{name} [{}{suffix}]", unit(j.kind));
            }
        }
        out.push('\n');
        let n = f.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let to_measured = |x: &mut [f64]| {
            if let Some(c) = coupling {
                let sub: Vec<f64> = c.joints.iter().map(|&j| x[j]).collect();
                for (r, &j) in c.joints.iter().enumerate() {
                    x[j] = (0..sub.len()).map(|k| c.matrix[(r, k)] * sub[k]).sum();
                }
            }
        };
        for &t in times {
            f.state_into(t, &mut q, &mut qd, &mut qdd);
            to_measured(&mut q);
            to_measured(&mut qd);
            to_measured(&mut qdd);
            let _ = write!(out, "{t:?}");
            for x in q.iter().chain(&qd).chain(&qdd) {
                let _ = write!(out, ",{x:?}");
            }
            out.push('\n');
        }
        out
    }

    fn psm() -> Robot {
        Robot::from_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../psm-spec/psm-dynamics.toml"
        ))
        .unwrap()
    }

    /// A trajectory of every joint of `model` with a few harmonics of uneven amplitudes.
    fn trajectory(n: usize) -> Fourier {
        let row = |i: usize, s: f64| {
            (0..3)
                .map(|k| s * (i + 1) as f64 / (k + 2) as f64)
                .collect()
        };
        Fourier::new(
            0.17,
            (0..n).map(|i| 0.01 * i as f64 - 0.02).collect(),
            (0..n).map(|i| row(i, 0.013)).collect(),
            (0..n).map(|i| row(i, -0.007)).collect(),
        )
        .unwrap()
    }

    /// The CSV through the `csv` crate is byte for byte the one written by hand, in the model's
    /// joint space and in the measured one (the spec's coupling), revolute and prismatic units,
    /// for no sample, one and many.
    #[test]
    fn csv_is_byte_identical_to_the_hand_written_one() {
        let robot = psm();
        let model = robot.model();
        let dynamics = DynamicModel::new(model).unwrap();
        let coupling = dynamics.coupling();
        assert!(coupling.is_some(), "psm-dynamics.toml has a coupling");
        let f = trajectory(model.joints.len());
        let times: Vec<f64> = (0..500).map(|k| k as f64 / 200.0).collect();
        for c in [None, coupling] {
            for m in [0, 1, times.len()] {
                assert_eq!(
                    csv(model, c, &f, &times[..m]).unwrap(),
                    csv_by_hand(model, c, &f, &times[..m]),
                    "coupling {}, {m} samples",
                    c.is_some()
                );
            }
        }
    }

    /// Measured names are free text in the spec: one with a comma or a quote, which broke the
    /// hand-written CSV, is quoted, and a CSV reader gets the name back.
    #[test]
    fn measured_names_that_need_quotes_get_them() {
        let robot = psm();
        let model = robot.model();
        let dynamics = DynamicModel::new(model).unwrap();
        let mut c: Coupling = dynamics.coupling().unwrap().clone();
        c.measured[0] = "pitch,1".into();
        c.measured[1] = "yaw \"2\"".into();
        let f = trajectory(model.joints.len());
        let text = csv(model, Some(&c), &f, &[0.0, 0.1]).unwrap();
        let header = text.lines().next().unwrap();
        assert!(header.contains(",\"q.pitch,1 [rad]\","), "{header}");
        assert!(header.contains(",\"q.yaw \"\"2\"\" [rad]\","), "{header}");
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let names = reader.headers().unwrap().clone();
        assert_eq!(names.len(), 1 + 3 * model.joints.len());
        assert!(names.iter().any(|h| h == "qd.pitch,1 [rad/s]"));
        assert!(names.iter().any(|h| h == "qdd.yaw \"2\" [rad/s^2]"));
        assert_eq!(reader.records().count(), 2);
    }
}
