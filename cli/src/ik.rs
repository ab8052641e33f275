//! `poekin ik`: inverse kinematics of one target (`--target`) or of every stdin line.

use std::io::Write;
use std::process::ExitCode;

use clap::ValueEnum;
use nalgebra::Matrix4;
use serde_json::{Value, json};

use super::lines::{compiled_for, each_line, parse_q, q_of_line};
use poekin::ik::{DlsOptions, GdOptions, Ik, IkResult, Method};
use poekin::{Engine, Kinematics, Robot};

/// IK methods selectable on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum MethodArg {
    /// Closed form (PSM structure); the solution nearest q0.
    ClosedForm,
    /// Damped least squares / Levenberg–Marquardt, full pose, within the limits.
    Dls,
    /// The original work's position-only gradient descent (1 mm tolerance).
    Gd,
}

/// Options shared by `ik` and `path`: frame, method and solver settings.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct SolverArgs {
    /// Output frame (default: the spec's default_frame).
    #[arg(long)]
    pub frame: Option<String>,
    /// Solver (default: closed-form where the spec has the PSM structure and no dls option is
    /// given, else dls).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Initial joint values, comma-separated (rad, m); default: the middle of the limits (0 for
    /// joints that do not move the frame, such as the PSM jaw for frame `tool`).
    #[arg(long, allow_hyphen_values = true)]
    pub q0: Option<String>,
    /// Iteration cap (dls: per attempt, default 100; gd: default 10000; at most 1000000).
    #[arg(long, value_parser = super::bounded(0, super::MAX_ITERATIONS))]
    pub max_iterations: Option<usize>,
    /// dls: random restarts after a failed attempt (default 8; at most 1000).
    #[arg(long, value_parser = super::bounded(0, super::MAX_RESTARTS))]
    pub restarts: Option<usize>,
    /// dls: start from the closed-form solution nearest q0 when there is one.
    #[arg(long)]
    pub seed_closed_form: bool,
    /// Kinematics the solver evaluates (default: generated when poekin has code compiled in
    /// from exactly this spec file, else runtime).
    #[arg(long, value_enum)]
    pub engine: Option<IkEngineArg>,
}

/// Kinematics behind the solvers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum IkEngineArg {
    /// Generic PoE evaluator.
    Runtime,
    /// Code generated at build time (compiled-in specs only).
    Generated,
}

/// The solver over the engine `engine` asks for (see [`SolverArgs::engine`]).
pub(crate) fn solver_for(
    robot: &Robot,
    frame: usize,
    engine: Option<IkEngineArg>,
) -> Result<Ik<DynKinematics>, String> {
    let engine = match engine {
        Some(IkEngineArg::Runtime) => Engine::Poe,
        Some(IkEngineArg::Generated) => {
            compiled_for(robot, frame)?;
            Engine::Generated
        }
        None if robot.generated(frame).is_ok() => Engine::Generated,
        None => Engine::Poe,
    };
    Ik::for_engine(robot, engine, frame).map_err(|e| e.to_string())
}

/// The kinematics behind a CLI solver, whichever engine it is.
pub(crate) type DynKinematics = Box<dyn Kinematics + Send + Sync>;

/// `poekin ik SPEC …`
#[derive(clap::Args, Debug)]
pub(crate) struct IkArgs {
    /// Spec file (TOML).
    pub spec: String,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Target pose: 16 numbers, the 4×4 matrix row-major (m), separated by commas or
    /// spaces. Without it, JSON lines {"T": [[4 rows]], "q0": [...]} are read from stdin.
    #[arg(long, allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Closed form: also print every solution within the limits ("solutions").
    #[arg(long)]
    pub all: bool,
}

/// A loaded solver with the method resolved.
pub(crate) struct Solver {
    pub ik: Ik<DynKinematics>,
    /// Frame index in the model.
    pub frame: usize,
    pub method: Method,
    pub q0: Option<Vec<f64>>,
}

impl Solver {
    pub(crate) fn new(robot: &Robot, args: &SolverArgs) -> Result<Solver, String> {
        let frame = robot
            .frame(args.frame.as_deref())
            .map_err(|e| e.to_string())?;
        let frame_name = &robot.model().frames[frame].name;
        let ik = solver_for(robot, frame, args.engine)?;
        let method = match args.method {
            Some(MethodArg::ClosedForm) => {
                if args.max_iterations.is_some() || args.restarts.is_some() || args.seed_closed_form
                {
                    return Err(
                        "--max-iterations, --restarts and --seed-closed-form are options of the numeric methods (dls, gd), not of --method closed-form".into(),
                    );
                }
                if let Err(why) = ik.closed_form() {
                    return Err(format!(
                        "--method closed-form: not available for frame {:?}: {why}",
                        frame_name
                    ));
                }
                Method::ClosedForm
            }
            Some(MethodArg::Gd) => {
                if args.restarts.is_some() || args.seed_closed_form {
                    return Err(
                        "--restarts and --seed-closed-form are options of --method dls, not of gd"
                            .into(),
                    );
                }
                let mut o = GdOptions::default();
                if let Some(n) = args.max_iterations {
                    o.max_iterations = n;
                }
                Method::GradientDescent(o)
            }
            Some(MethodArg::Dls) => Method::Dls(dls_options(args)),
            // A numeric option asks for the numeric solver: never drop it silently.
            None if ik.closed_form().is_ok()
                && args.max_iterations.is_none()
                && args.restarts.is_none()
                && !args.seed_closed_form =>
            {
                Method::ClosedForm
            }
            None => Method::Dls(dls_options(args)),
        };
        let q0 = match &args.q0 {
            Some(t) => Some(parse_q(t).map_err(|e| e.replace("--q", "--q0"))?),
            None => None,
        };
        Ok(Solver {
            ik,
            frame,
            method,
            q0,
        })
    }

    /// Solves one target; `q0` overrides `--q0`.
    pub(crate) fn solve(
        &mut self,
        target: &Matrix4<f64>,
        q0: Option<&[f64]>,
    ) -> Result<IkResult, String> {
        let q0 = q0.or(self.q0.as_deref());
        self.ik
            .solve(&self.method, target, q0)
            .map_err(|e| e.to_string())
    }
}

fn dls_options(args: &SolverArgs) -> DlsOptions {
    let mut o = DlsOptions::default();
    if let Some(n) = args.max_iterations {
        o.max_iterations = n;
    }
    if let Some(r) = args.restarts {
        o.restarts = r;
    }
    o.closed_form_seed = args.seed_closed_form;
    o
}

/// Parses 16 numbers (commas and/or whitespace) as a row-major 4×4 matrix.
pub(crate) fn parse_target(text: &str) -> Result<Matrix4<f64>, String> {
    let v: Vec<f64> = text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .map_err(|_| format!("--target: cannot read {s:?} as a number"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != 16 {
        return Err(format!(
            "--target: expected 16 numbers (4x4 row-major), got {}",
            v.len()
        ));
    }
    Ok(Matrix4::from_fn(|i, j| v[4 * i + j]))
}

/// Reads `"T"` (4 rows of 4 numbers) of one input line.
pub(crate) fn target_of_line(v: &Value) -> Result<Matrix4<f64>, String> {
    let rows = v
        .get("T")
        .and_then(Value::as_array)
        .ok_or("line has no array \"T\" (4 rows of 4 numbers)")?;
    if rows.len() != 4 {
        return Err(format!("\"T\" must have 4 rows, found {}", rows.len()));
    }
    let mut t = Matrix4::zeros();
    for (i, row) in rows.iter().enumerate() {
        let r = row
            .as_array()
            .filter(|r| r.len() == 4)
            .ok_or_else(|| format!("\"T\"[{i}] must be an array of 4 numbers"))?;
        for (j, x) in r.iter().enumerate() {
            t[(i, j)] = x
                .as_f64()
                .ok_or_else(|| format!("\"T\"[{i}][{j}] is not a number: {x}"))?;
        }
    }
    Ok(t)
}

/// Farthest target from the base (m): far beyond any arm, and small enough that every error
/// the solvers compute stays finite (a target 1e308 m away overflows them to infinity).
pub(crate) const MAX_TARGET_DISTANCE: f64 = poekin_model::validate::MAX_MAGNITUDE;

/// Refuses a target farther than [`MAX_TARGET_DISTANCE`] from the base.
pub(crate) fn check_target_distance(t: &Matrix4<f64>) -> Result<(), String> {
    let d = (t[(0, 3)].powi(2) + t[(1, 3)].powi(2) + t[(2, 3)].powi(2)).sqrt();
    if d.is_nan() || d > MAX_TARGET_DISTANCE {
        return Err(format!(
            "target position is {d:e} m from the base; at most {MAX_TARGET_DISTANCE:e} m is accepted"
        ));
    }
    Ok(())
}

/// The JSON answer of one result; non-finite numbers (which JSON would print as `null`) are an
/// error.
pub(crate) fn result_json(r: &IkResult) -> Result<Value, String> {
    let numbers = r.q.iter().chain([&r.position_error, &r.orientation_error]);
    if let Some(x) = numbers.into_iter().find(|x| !x.is_finite()) {
        return Err(format!(
            "internal error: the solver produced a non-finite number ({x}) for this target"
        ));
    }
    let mut v = json!({
        "q": r.q,
        "converged": r.converged,
        "iterations": r.iterations,
        "position_error": r.position_error,
        "orientation_error": r.orientation_error,
    });
    if let Some(reason) = r.reason {
        v["reason"] = json!(reason.as_str());
    }
    Ok(v)
}

pub(crate) fn run(args: IkArgs) -> Result<ExitCode, String> {
    let robot = Robot::from_file(&args.spec).map_err(|e| e.to_string())?;
    let mut solver = Solver::new(&robot, &args.solver)?;
    let all = args.all;
    if all && solver.method != Method::ClosedForm {
        return Err("--all needs the closed form (--method closed-form)".into());
    }
    let mut answer = |t: Matrix4<f64>, q0: Option<Vec<f64>>| -> Result<(Value, bool), String> {
        check_target_distance(&t)?;
        let r = solver.solve(&t, q0.as_deref())?;
        let mut v = result_json(&r)?;
        if all {
            let q0 = q0.or_else(|| solver.q0.clone());
            let sols = solver
                .ik
                .solve_all(&t, q0.as_deref())
                .map_err(|e| e.to_string())?;
            v["solutions"] = json!(sols);
        }
        Ok((v, r.converged))
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut ok = true;
    let mut emit = |res: Result<(Value, bool), String>, out: &mut std::io::StdoutLock| {
        let (v, good) = match res {
            Ok(x) => x,
            Err(e) => (json!({ "error": e }), false),
        };
        ok &= good;
        writeln!(out, "{v}").is_ok()
    };
    match &args.target {
        Some(text) => {
            let res = parse_target(text).and_then(|t| answer(t, None));
            if !emit(res, &mut out) {
                return Ok(ExitCode::from(1));
            }
        }
        None => {
            let mut written = true;
            each_line(&mut std::io::stdin().lock(), |n, line| {
                let res = match line {
                    Err(e) => Err(format!("line {n}: {e}")),
                    Ok(l) if l.trim().is_empty() => return true,
                    Ok(l) => serde_json::from_str::<Value>(l)
                        .map_err(|e| format!("not JSON: {e}"))
                        .and_then(|v| {
                            let t = target_of_line(&v)?;
                            let q0 = match v.get("q0") {
                                None | Some(Value::Null) => None,
                                Some(_) => Some(q_of_line(&v, "q0")?),
                            };
                            Ok((t, q0))
                        })
                        .and_then(|(t, q0)| answer(t, q0))
                        .map_err(|e| format!("line {n}: {e}")),
                };
                written = emit(res, &mut out);
                written
            });
            if !written {
                return Ok(ExitCode::from(1));
            }
        }
    }
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
