//! `poekin dynamics SPEC`: the library's dynamics of a spec with `[dynamics]` (see
//! `poekin::dynamics`), one query per `--q/--qd/--qdd` or per JSON line on stdin, one JSON
//! line out per query, like `fk`; `--describe` prints the joint order, units, the coupling of
//! the measured joints and the parameter names once; `--csv` a whole trajectory
//! (`trajectory`).

mod trajectory;

use std::io::Write;
use std::process::ExitCode;

use serde_json::{Value, json};

use super::lines::{each_line, parse_q, q_of_line, rows_json};
use poekin::dynamics::{BaseParameters, DynamicModel};
use poekin_model::spec::JointKind;

/// What `poekin dynamics` computes per query.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum What {
    /// Joint torques tau(q, qd, qdd) (inverse dynamics: rigid bodies, friction, springs,
    /// motor inertia).
    Tau,
    /// The joint-torque regressor Y(q, qd, qdd), n x p: tau = Y pi over the standard
    /// parameters (`--describe` names them).
    Regressor,
    /// The base regressor Y_b, n x p_b: tau = Y_b pi_b over the base parameters.
    BaseRegressor,
    /// Generalized gravity forces g(q).
    Gravity,
    /// The mass matrix M(q), n x n.
    Mass,
    /// Coriolis and centrifugal forces C(q, qd) qd.
    Coriolis,
}

impl What {
    fn key(self) -> &'static str {
        match self {
            What::Tau => "tau",
            What::Regressor => "regressor",
            What::BaseRegressor => "base_regressor",
            What::Gravity => "gravity",
            What::Mass => "mass",
            What::Coriolis => "coriolis",
        }
    }

    /// The inputs a query needs, in order.
    fn inputs(self) -> &'static [&'static str] {
        match self {
            What::Tau | What::Regressor | What::BaseRegressor => &["q", "qd", "qdd"],
            What::Gravity | What::Mass => &["q"],
            What::Coriolis => &["q", "qd"],
        }
    }
}

/// `poekin dynamics SPEC …`
#[derive(clap::Args, Debug)]
pub(crate) struct DynamicsArgs {
    /// Spec file (TOML) with a [dynamics] section.
    pub spec: String,
    /// What to compute per query.
    #[arg(long, value_enum, default_value_t = What::Tau)]
    pub what: What,
    /// Joint positions, comma-separated, in the spec's joint order (rad, m); without it,
    /// one JSON object per stdin line: {"q": [...], "qd": [...], "qdd": [...]}.
    #[arg(long, allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Joint velocities with --q (rad/s, m/s).
    #[arg(long, allow_hyphen_values = true, requires = "q")]
    pub qd: Option<String>,
    /// Joint accelerations with --q (rad/s^2, m/s^2).
    #[arg(long, allow_hyphen_values = true, requires = "q")]
    pub qdd: Option<String>,
    /// Print the joints (order, units), the measured coordinates of [dynamics.coupling], the
    /// standard and base parameter names and the map from the standard parameters to the base
    /// ones (each base parameter as a sum of standard ones with full-precision coefficients)
    /// as one JSON object, and stop.
    #[arg(long, conflicts_with_all = ["q", "qd", "qdd", "csv"])]
    pub describe: bool,
    /// A whole trajectory: a CSV whose header names the columns t (optional), q.<joint>,
    /// qd.<joint>, qdd.<joint> (a unit in brackets after a name is allowed; a coupled joint
    /// may be given by its measured coordinate, as `poekin excite --csv` writes it). Writes a
    /// CSV of the result per row (--what tau, gravity or coriolis), per model joint.
    #[arg(long, conflicts_with_all = ["q", "qd", "qdd"])]
    pub csv: Option<String>,
    /// With --csv: write the result here instead of stdout.
    #[arg(short, long, requires = "csv")]
    pub output: Option<String>,
}

/// Instants and seed of the base-parameter selection (as `poekin identify` and `excite`).
const BASE_SAMPLES: usize = 300;
const BASE_SEED: u64 = 1;

pub(crate) fn run(args: DynamicsArgs) -> Result<ExitCode, String> {
    let robot = super::load(&args.spec)?;
    let d = DynamicModel::new(robot.model()).map_err(|e| format!("{}: {e}", args.spec))?;
    let base = matches!(args.what, What::BaseRegressor)
        .then(|| d.base_parameters(BASE_SAMPLES, BASE_SEED));
    if args.describe {
        let base = base.unwrap_or_else(|| d.base_parameters(BASE_SAMPLES, BASE_SEED));
        super::emit_stdout(&format!("{}\n", describe(robot.model(), &d, &base)))?;
        return Ok(ExitCode::SUCCESS);
    }
    let what = args.what;
    if let Some(file) = &args.csv {
        let input = std::fs::File::open(file).map_err(|e| format!("cannot read {file}: {e}"))?;
        let out = trajectory::run(
            robot.model(),
            &d,
            what,
            file,
            std::io::BufReader::new(input),
        )?;
        match &args.output {
            Some(o) => std::fs::write(o, out).map_err(|e| format!("cannot write {o}: {e}"))?,
            None => super::emit_stdout(&out)?,
        }
        return Ok(ExitCode::SUCCESS);
    }
    let eval = |inputs: &[Vec<f64>]| evaluate(&d, base.as_ref(), what, inputs);
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut ok = true;
    let mut answer = |inputs: Result<Vec<Vec<f64>>, String>, line: Option<usize>| {
        let v = match inputs.and_then(|i| eval(&i)) {
            Ok(v) => json!({ what.key(): v }),
            Err(e) => {
                ok = false;
                match line {
                    Some(n) => json!({ "error": format!("line {n}: {e}") }),
                    None => json!({ "error": e }),
                }
            }
        };
        writeln!(out, "{v}").is_ok()
    };
    let written = match &args.q {
        Some(q) => {
            let given = [
                ("q", Some(q)),
                ("qd", args.qd.as_ref()),
                ("qdd", args.qdd.as_ref()),
            ];
            let needed = what.inputs();
            let w = what.key().replace('_', "-");
            let inputs = given
                .iter()
                .map(|&(name, text)| match (needed.contains(&name), text) {
                    (true, Some(t)) => parse_q(t)
                        .map(Some)
                        .map_err(|e| e.replacen("--q", &format!("--{name}"), 1)),
                    (true, None) => Err(format!(
                        "--what {w}: --{name} is missing (it takes --{})",
                        needed.join(", --")
                    )),
                    (false, Some(_)) => Err(format!(
                        "--{name}: not used by --what {w} (it takes --{})",
                        needed.join(", --")
                    )),
                    (false, None) => Ok(None),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(|v| v.into_iter().flatten().collect());
            answer(inputs, None)
        }
        None => {
            let mut written = true;
            each_line(&mut std::io::stdin().lock(), |n, line| {
                let inputs = match line {
                    Err(e) => Err(e),
                    Ok(l) if l.trim().is_empty() => return true,
                    Ok(l) => serde_json::from_str::<Value>(l)
                        .map_err(|e| format!("not JSON: {e}"))
                        .and_then(|v| {
                            what.inputs()
                                .iter()
                                .map(|name| q_of_line(&v, name))
                                .collect()
                        }),
                };
                written = answer(inputs, Some(n));
                written
            });
            written
        }
    };
    if !written || out.flush().is_err() {
        return Ok(ExitCode::from(1));
    }
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// One query: `inputs` are q (and qd, qdd as `what` needs), checked by the library.
fn evaluate(
    d: &DynamicModel,
    base: Option<&BaseParameters>,
    what: What,
    inputs: &[Vec<f64>],
) -> Result<Value, String> {
    let e = |e: poekin::dynamics::DynamicsError| e.to_string();
    let vector =
        |v: nalgebra::DVector<f64>| rows_json(1, v.len(), |_, j| v[j]).map(|r| r[0].clone());
    let matrix = |m: nalgebra::DMatrix<f64>| rows_json(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
    match what {
        What::Tau => vector(d.rnea(&inputs[0], &inputs[1], &inputs[2]).map_err(e)?),
        What::Regressor => matrix(
            d.joint_torque_regressor(&inputs[0], &inputs[1], &inputs[2])
                .map_err(e)?,
        ),
        What::BaseRegressor => {
            let y = d
                .joint_torque_regressor(&inputs[0], &inputs[1], &inputs[2])
                .map_err(e)?;
            matrix(
                base.expect("selected for --what base-regressor")
                    .base_regressor(&y),
            )
        }
        What::Gravity => vector(d.gravity(&inputs[0]).map_err(e)?),
        What::Mass => matrix(d.mass_matrix(&inputs[0]).map_err(e)?),
        What::Coriolis => vector(d.coriolis(&inputs[0], &inputs[1]).map_err(e)?),
    }
}

/// `--describe`: what the numbers of every query mean.
fn describe(model: &poekin::Model, d: &DynamicModel, base: &BaseParameters) -> Value {
    let joints: Vec<Value> = model
        .joints
        .iter()
        .map(|j| {
            let (unit, torque) = match j.kind {
                JointKind::Revolute => ("rad", "N m"),
                JointKind::Prismatic => ("m", "N"),
            };
            json!({ "name": j.name, "unit": unit, "torque_unit": torque })
        })
        .collect();
    let coupling = d.coupling().map(|c| {
        json!({
            "joints": c.joints.iter().map(|&j| model.joints[j].name.as_str()).collect::<Vec<_>>(),
            "measured": c.measured,
            "matrix": (0..c.matrix.nrows())
                .map(|r| (0..c.matrix.ncols()).map(|k| c.matrix[(r, k)]).collect::<Vec<_>>())
                .collect::<Vec<_>>(),
            "note": "the joints are the model's (for the PSM the wrist motors); measured = matrix x joints, tau_joints = matrix^T tau_measured",
        })
    });
    // pi_b[k] = pi[independent[k]] + sum_d beta[k, d] pi[dependent[d]], every coefficient in
    // full precision (the names round them to six digits).
    let names = d.parameter_names();
    let base_map: Vec<Value> = base
        .independent
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let mut terms = vec![json!({ "parameter": names[i], "coefficient": 1.0 })];
            for (c, &j) in base.dependent.iter().enumerate() {
                let b = base.beta[(k, c)];
                if b != 0.0 {
                    terms.push(json!({ "parameter": names[j], "coefficient": b }));
                }
            }
            json!({ "name": base.names[k], "terms": terms })
        })
        .collect();
    json!({
        "robot": model.robot,
        "joints": joints,
        "coupling": coupling,
        "parameters": names,
        "base_parameters": base.names,
        "base_map": base_map,
    })
}
