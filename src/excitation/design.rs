//! The whole `poekin excite` job as one library call: limits with the command's defaults,
//! the optimisation (or the evaluation of given coefficients), the sampled limit check and
//! the report the CLI prints with `--json`, so that the CLI and the Python package give the
//! same answer from one implementation.

use std::time::Instant;

use poekin_model::Model;
use poekin_model::dynamics_spec::Coupling;
use poekin_model::spec::JointKind;
use serde::Serialize;

use super::{
    ExcitationError, Fourier, JointCheck, Limits, MAX_SAMPLES, Options, check_limits,
    condition_number, optimise,
};
use crate::dynamics::DynamicModel;

/// Speed limit of a revolute joint whose spec gives none (rad/s).
pub const DEFAULT_REVOLUTE_SPEED: f64 = 1.5;
/// Speed limit of a prismatic joint whose spec gives none (m/s).
pub const DEFAULT_PRISMATIC_SPEED: f64 = 0.2;
/// Instants per period of the highest harmonic at which the limits are checked by sampling.
pub const CHECK_PER_HARMONIC: usize = 200;
/// Instants and seed of the base-parameter selection (as `poekin identify` uses).
const BASE_SAMPLES: usize = 300;
const BASE_SEED: u64 = 1;

/// What to design: the optimiser's options, the limits, or coefficients to evaluate instead.
#[derive(Debug, Clone, Default)]
pub struct Request {
    /// Optimiser options (harmonics, f0, samples, seed, random starts, evaluations).
    pub options: Options,
    /// Speed limits for joints whose spec has no `velocity`, one per joint (rad/s or m/s);
    /// `None`: [`DEFAULT_REVOLUTE_SPEED`] and [`DEFAULT_PRISMATIC_SPEED`].
    pub velocity: Option<Vec<f64>>,
    /// Acceleration limits, one per joint (rad/s^2 or m/s^2); `None`: none.
    pub acceleration: Option<Vec<f64>>,
    /// Evaluate these coefficients instead of optimising, with the label reported as the
    /// optimiser's status (the CLI: `read from FILE`).
    pub coefficients: Option<(Fourier, String)>,
}

/// A designed (or evaluated) excitation with its checks: everything `poekin excite` reports.
#[derive(Debug, Clone)]
pub struct Design {
    /// Robot name.
    pub robot: String,
    /// The options it was designed with.
    pub options: Options,
    /// The trajectory.
    pub trajectory: Fourier,
    /// The limits it was designed and checked against.
    pub limits: Limits,
    /// Condition number of the best random start (`None` when coefficients were given).
    pub condition_start: Option<f64>,
    /// Condition number of the stacked base regressor along the trajectory.
    pub condition: f64,
    /// Instants per period the regressor was stacked at.
    pub samples: usize,
    /// Number of base parameters.
    pub base_parameters: usize,
    /// COBYLA's termination status, or the label of given coefficients.
    pub status: String,
    /// Objective evaluations spent (0 when coefficients were given).
    pub evaluations: usize,
    /// Sampled extremes of every joint over one period.
    pub checks: Vec<JointCheck>,
    /// Instants of one period at which `checks` were sampled.
    pub checked_at: usize,
    /// Whether every sampled position, speed (and acceleration, when limited) is within its
    /// limit.
    pub within_limits: bool,
    /// Wall-clock time of the design (s).
    pub seconds: f64,
}

/// Designs the excitation of `request` for `model` (a spec with `[dynamics]`).
pub fn design(model: &Model, request: &Request) -> Result<Design, ExcitationError> {
    let clock = Instant::now();
    let dynamics = DynamicModel::new(model)?;
    let velocity = match &request.velocity {
        Some(v) => v.clone(),
        None => model
            .joints
            .iter()
            .map(|j| match j.kind {
                JointKind::Revolute => DEFAULT_REVOLUTE_SPEED,
                JointKind::Prismatic => DEFAULT_PRISMATIC_SPEED,
            })
            .collect(),
    };
    let limits = Limits::from_model(model, &velocity, request.acceleration.as_deref())?;
    let base = dynamics.base_parameters(BASE_SAMPLES, BASE_SEED);
    let (trajectory, condition_start, status, evaluations, samples, condition) =
        match &request.coefficients {
            Some((f, label)) => {
                if f.dof() != model.joints.len() {
                    return Err(ExcitationError::Coefficients(format!(
                        "the coefficients are for {} joints, {} has {}",
                        f.dof(),
                        model.robot,
                        model.joints.len()
                    )));
                }
                let samples = request.options.samples.unwrap_or(12 * f.harmonics());
                if !(1..=MAX_SAMPLES).contains(&samples) {
                    return Err(ExcitationError::Option {
                        option: "samples",
                        problem: format!("{samples} is outside 1..={MAX_SAMPLES}"),
                    });
                }
                let c = condition_number(&dynamics, &base, f, samples)?;
                (f.clone(), None, label.clone(), 0, samples, c)
            }
            None => {
                let best = optimise(&dynamics, &base, &limits, &request.options)?;
                (
                    best.trajectory,
                    Some(best.condition_start),
                    best.status,
                    best.evaluations,
                    best.samples,
                    best.condition,
                )
            }
        };
    let steps = CHECK_PER_HARMONIC * trajectory.harmonics();
    let checks = check_limits(&trajectory, &limits, steps);
    let within_limits = checks
        .iter()
        .all(|c| c.position_margin >= 0.0 && c.velocity_margin >= 0.0)
        && limits.acceleration.as_ref().is_none_or(|a| {
            checks
                .iter()
                .zip(a)
                .all(|(c, lim)| c.max_acceleration <= *lim)
        });
    Ok(Design {
        robot: model.robot.clone(),
        options: request.options.clone(),
        trajectory,
        limits,
        condition_start,
        condition,
        samples,
        base_parameters: base.len(),
        status,
        evaluations,
        checks,
        checked_at: steps + 1,
        within_limits,
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// One joint of a [`Report`].
#[derive(Debug, Clone, Serialize)]
pub struct JointReport {
    /// Joint name.
    pub name: String,
    /// Position limits (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Smallest sampled position.
    pub min: f64,
    /// Largest sampled position.
    pub max: f64,
    /// `min(upper - max, min - lower)` (rad or m).
    pub position_margin: f64,
    /// Largest sampled `|qd|` (rad/s or m/s).
    pub max_speed: f64,
    /// Speed limit (rad/s or m/s).
    pub velocity_limit: f64,
    /// Largest sampled `|qdd|` (rad/s^2 or m/s^2).
    pub max_acceleration: f64,
}

/// What `poekin excite --json` prints (and `poekin.excite` returns), field for field.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Robot name.
    pub robot: String,
    /// Harmonics per joint.
    pub harmonics: usize,
    /// Base frequency (Hz).
    pub f0: f64,
    /// Period `1 / f0` (s).
    pub period: f64,
    /// Instants per period the regressor was stacked at.
    pub samples_per_period: usize,
    /// Number of base parameters.
    pub base_parameters: usize,
    /// Condition number of the best random start (null for given coefficients).
    pub condition_start: Option<f64>,
    /// Condition number of the trajectory's stacked base regressor.
    pub condition: f64,
    /// Optimiser status.
    pub optimiser: String,
    /// Objective evaluations.
    pub evaluations: usize,
    /// Seed of the random search.
    pub seed: u64,
    /// Random starts drawn.
    pub random_starts: usize,
    /// Whether the trajectory starts and ends at rest (zero velocity and acceleration).
    pub at_rest: bool,
    /// Instants of one period at which the limits were checked.
    pub limits_checked_at: usize,
    /// Whether every limit holds at those instants.
    pub within_limits: bool,
    /// Wall-clock time of the design (s).
    pub seconds: f64,
    /// Per joint.
    pub joints: Vec<JointReport>,
    /// The coefficients `{f0, q0, a, b}` (readable back as a [`Fourier`]).
    pub coefficients: Fourier,
}

impl Design {
    /// The report (what `poekin excite --json` prints).
    pub fn report(&self) -> Report {
        let f = &self.trajectory;
        let l = &self.limits;
        Report {
            robot: self.robot.clone(),
            harmonics: f.harmonics(),
            f0: f.base_frequency(),
            period: f.period(),
            samples_per_period: self.samples,
            base_parameters: self.base_parameters,
            condition_start: self.condition_start,
            condition: self.condition,
            optimiser: self.status.clone(),
            evaluations: self.evaluations,
            seed: self.options.seed,
            random_starts: self.options.random_starts,
            at_rest: self.options.at_rest,
            limits_checked_at: self.checked_at,
            within_limits: self.within_limits,
            seconds: self.seconds,
            joints: self
                .checks
                .iter()
                .enumerate()
                .map(|(i, c)| JointReport {
                    name: c.name.clone(),
                    lower: l.lower[i],
                    upper: l.upper[i],
                    min: c.min,
                    max: c.max,
                    position_margin: c.position_margin,
                    max_speed: c.max_speed,
                    velocity_limit: l.velocity[i],
                    max_acceleration: c.max_acceleration,
                })
                .collect(),
            coefficients: f.clone(),
        }
    }
}

/// Positions, velocities and accelerations of `f` at each of `times` (s), row-major
/// (`times.len()` rows of `f.dof()` values each): in the model's coordinates, or with
/// `coupling` the coupled joints replaced by the measured coordinates `matrix x[joints]`
/// (the map is linear and constant, so velocities and accelerations map alike), as the robot
/// is commanded and as `poekin identify` reads its logs.
pub fn sample(f: &Fourier, coupling: Option<&Coupling>, times: &[f64]) -> [Vec<f64>; 3] {
    let n = f.dof();
    let mut out = [
        vec![0.0; n * times.len()],
        vec![0.0; n * times.len()],
        vec![0.0; n * times.len()],
    ];
    let [q, qd, qdd] = &mut out;
    let mut sub = Vec::new();
    for (k, &t) in times.iter().enumerate() {
        let rows = k * n..(k + 1) * n;
        f.state_into(
            t,
            &mut q[rows.clone()],
            &mut qd[rows.clone()],
            &mut qdd[rows.clone()],
        );
        if let Some(c) = coupling {
            for x in [
                &mut q[rows.clone()],
                &mut qd[rows.clone()],
                &mut qdd[rows.clone()],
            ] {
                sub.clear();
                sub.extend(c.joints.iter().map(|&j| x[j]));
                for (r, &j) in c.joints.iter().enumerate() {
                    x[j] = (0..sub.len()).map(|m| c.matrix[(r, m)] * sub[m]).sum();
                }
            }
        }
    }
    out
}
