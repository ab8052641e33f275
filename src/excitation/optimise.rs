//! The excitation optimiser: the condition number of the column-normalised stacked base
//! regressor, minimised over the Fourier coefficients under joint limits.

use std::cell::{Cell, RefCell};

use nalgebra::DMatrix;

use super::{ExcitationError, Fourier, Limits};
use crate::dynamics::{BaseParameters, DynamicModel};
use crate::sample::SplitMix64;

/// Options of [`optimise`].
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Harmonics per joint `N` (>= 1; the paper: 6).
    pub harmonics: usize,
    /// Base frequency `f0` (Hz, > 0; the paper: 0.18).
    pub base_frequency: f64,
    /// Instants per period at which the regressor is stacked (>= 1; `None`: 12 per harmonic,
    /// the paper's sampling of its highest harmonic).
    pub samples: Option<usize>,
    /// Seed of the random search for the starting point (SplitMix64).
    pub seed: u64,
    /// Random feasible candidates drawn; the best is the optimiser's start (>= 1).
    pub random_starts: usize,
    /// Budget of COBYLA objective evaluations after the random search (0: random search only).
    pub evaluations: usize,
    /// Start and end at rest: zero velocity and acceleration of every joint at `t = 0` (and,
    /// the series being periodic, at every period's end), so that a robot can run the
    /// trajectory from standstill. Kept by construction: each joint's first harmonic is the
    /// one that cancels the others' velocity and acceleration at 0 (needs 2 harmonics or more).
    pub at_rest: bool,
}

impl Default for Options {
    /// The paper's trajectory (6 harmonics at 0.18 Hz), 16 random starts, 300 evaluations.
    fn default() -> Options {
        Options {
            harmonics: 6,
            base_frequency: 0.18,
            samples: None,
            seed: 1,
            random_starts: 16,
            evaluations: 300,
            at_rest: false,
        }
    }
}

/// Most harmonics per joint an optimisation takes.
pub const MAX_HARMONICS: usize = 100;
/// Most regressor instants per period (the stacked regressor has `samples * n` rows).
pub const MAX_SAMPLES: usize = 100_000;
/// Most random starts.
pub const MAX_STARTS: usize = 100_000;
/// Most COBYLA evaluations.
pub const MAX_EVALUATIONS: usize = 1_000_000;

impl Options {
    /// Checks every option against its range (the work and memory of an optimisation grow
    /// with them): harmonics in 1..=[`MAX_HARMONICS`], `f0` finite and > 0, samples in
    /// 1..=[`MAX_SAMPLES`], random starts in 1..=[`MAX_STARTS`], evaluations at most
    /// [`MAX_EVALUATIONS`].
    pub fn validate(&self) -> Result<(), ExcitationError> {
        if self.harmonics == 0 {
            return Err(ExcitationError::Harmonics);
        }
        let f0 = self.base_frequency;
        if !(f0.is_finite() && f0 > 0.0) {
            return Err(ExcitationError::BaseFrequency(f0));
        }
        let range = |option: &'static str, value: usize, lo: usize, hi: usize| {
            if (lo..=hi).contains(&value) {
                Ok(())
            } else {
                Err(ExcitationError::Option {
                    option,
                    problem: format!("{value} is outside {lo}..={hi}"),
                })
            }
        };
        range("harmonics", self.harmonics, 1, MAX_HARMONICS)?;
        if self.at_rest && self.harmonics < 2 {
            return Err(ExcitationError::Option {
                option: "at_rest",
                problem: "starting and ending at rest needs at least 2 harmonics (with one, \
                          zero velocity and acceleration at 0 leave no motion)"
                    .into(),
            });
        }
        range("samples", self.samples_per_period(), 1, MAX_SAMPLES)?;
        range("random_starts", self.random_starts, 1, MAX_STARTS)?;
        range("evaluations", self.evaluations, 0, MAX_EVALUATIONS)
    }

    /// Stacked instants per period.
    pub fn samples_per_period(&self) -> usize {
        self.samples.unwrap_or(12 * self.harmonics)
    }
}

/// An optimised excitation trajectory.
#[derive(Debug, Clone)]
pub struct Excitation {
    /// The optimised trajectory (within the limits by its [`Fourier::bounds`]).
    pub trajectory: Fourier,
    /// The best random candidate, where the optimiser started.
    pub start: Fourier,
    /// Condition number of the start (see [`condition_number`]).
    pub condition_start: f64,
    /// Condition number of the optimised trajectory.
    pub condition: f64,
    /// Objective evaluations spent (random search included).
    pub evaluations: usize,
    /// Instants per period the regressor was stacked at.
    pub samples: usize,
    /// COBYLA's termination status, as text.
    pub status: String,
}

/// Sampled extremes of one joint over one period (see [`check_limits`]).
#[derive(Debug, Clone, PartialEq)]
pub struct JointCheck {
    /// Joint name.
    pub name: String,
    /// Smallest and largest position seen (rad or m).
    pub min: f64,
    /// Largest position seen.
    pub max: f64,
    /// `min(upper - max, min - lower)`: negative when the limits are crossed (rad or m).
    pub position_margin: f64,
    /// Largest `|qd|` seen (rad/s or m/s).
    pub max_speed: f64,
    /// `velocity limit - max_speed` (rad/s or m/s).
    pub velocity_margin: f64,
    /// Largest `|qdd|` seen (rad/s^2 or m/s^2).
    pub max_acceleration: f64,
}

/// Samples `trajectory` at `samples` evenly spaced instants of one period (and its end) and
/// reports each joint's extremes against `limits`. Independent of the optimiser's constraints,
/// which use the conservative [`Fourier::bounds`].
pub fn check_limits(trajectory: &Fourier, limits: &Limits, samples: usize) -> Vec<JointCheck> {
    let n = trajectory.dof().min(limits.dof());
    let mut out: Vec<JointCheck> = (0..n)
        .map(|i| JointCheck {
            name: limits.names[i].clone(),
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            position_margin: 0.0,
            max_speed: 0.0,
            velocity_margin: 0.0,
            max_acceleration: 0.0,
        })
        .collect();
    let d = trajectory.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    let steps = samples.max(1);
    for s in 0..=steps {
        let t = trajectory.period() * s as f64 / steps as f64;
        trajectory.state_into(t, &mut q, &mut qd, &mut qdd);
        for (i, c) in out.iter_mut().enumerate() {
            c.min = c.min.min(q[i]);
            c.max = c.max.max(q[i]);
            c.max_speed = c.max_speed.max(qd[i].abs());
            c.max_acceleration = c.max_acceleration.max(qdd[i].abs());
        }
    }
    for (i, c) in out.iter_mut().enumerate() {
        c.position_margin = (limits.upper[i] - c.max).min(c.min - limits.lower[i]);
        c.velocity_margin = limits.velocity[i] - c.max_speed;
    }
    out
}

/// The condition number (2-norm, largest over smallest singular value) of the base regressor
/// `Y_b(q(t_j), qd(t_j), qdd(t_j))` stacked over `samples` instants `t_j = j T / samples` of
/// one period, each column scaled to unit Euclidean norm first (so the parameters' units do
/// not count; the paper scales by each column's range instead, which differs by a per-column
/// factor only). Infinite when a base parameter is not excited at all.
pub fn condition_number(
    model: &DynamicModel,
    base: &BaseParameters,
    trajectory: &Fourier,
    samples: usize,
) -> Result<f64, ExcitationError> {
    if trajectory.dof() != model.dof() {
        return Err(ExcitationError::Coefficients(format!(
            "the trajectory has {} joints, {} has {}",
            trajectory.dof(),
            model.robot(),
            model.dof()
        )));
    }
    if samples == 0 {
        return Err(ExcitationError::Option {
            option: "samples",
            problem: "at least 1 instant per period is needed".into(),
        });
    }
    let n = model.dof();
    let mut w = DMatrix::zeros(samples * n, base.len());
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for s in 0..samples {
        let t = trajectory.period() * s as f64 / samples as f64;
        trajectory.state_into(t, &mut q, &mut qd, &mut qdd);
        let y = model.joint_torque_regressor(&q, &qd, &qdd)?;
        w.rows_mut(s * n, n).copy_from(&base.base_regressor(&y));
    }
    for mut c in w.column_iter_mut() {
        let norm = c.norm();
        if norm == 0.0 {
            return Ok(f64::INFINITY);
        }
        c /= norm;
    }
    let sv = w.singular_values();
    let max = sv.max();
    let min = sv.min();
    Ok(if min > 0.0 { max / min } else { f64::INFINITY })
}

/// The search space, scaled so that every variable is O(1): per joint `i`,
/// `[(q0 - mid) / half, a_1 / v, .., a_N / v, b_1 / v, .., b_N / v]`, `mid`, `half` the
/// centre and half-width of its range and `v` its velocity limit. Every variable lies in
/// [-1, 1] for a feasible trajectory (`|a_ik| <= sum_k |.| <= v`), which is COBYLA's box.
struct Space<'a> {
    limits: &'a Limits,
    harmonics: usize,
    f0: f64,
    at_rest: bool,
}

/// One joint's sine and cosine amplitudes with the first harmonic replaced, when `at_rest`,
/// by the one that makes `qd(0) = sum a_k = 0` and `qdd(0) = sum b_k w_k = 0` (`w_k = k w_1`).
fn joint_coefficients(xi: &[f64], h: usize, v: f64, at_rest: bool) -> (Vec<f64>, Vec<f64>) {
    let mut a: Vec<f64> = xi[1..=h].iter().map(|s| s * v).collect();
    let mut b: Vec<f64> = xi[1 + h..].iter().map(|s| s * v).collect();
    if at_rest && h >= 2 {
        a[0] = -a[1..].iter().sum::<f64>();
        b[0] = -b[1..]
            .iter()
            .enumerate()
            .map(|(k, x)| x * (k + 2) as f64)
            .sum::<f64>();
    }
    (a, b)
}

impl Space<'_> {
    fn width(&self) -> usize {
        1 + 2 * self.harmonics
    }

    fn len(&self) -> usize {
        self.limits.dof() * self.width()
    }

    fn mid_half(&self, i: usize) -> (f64, f64) {
        let (lo, hi) = (self.limits.lower[i], self.limits.upper[i]);
        (0.5 * (lo + hi), 0.5 * (hi - lo))
    }

    fn decode(&self, x: &[f64]) -> Fourier {
        let (n, h, w) = (self.limits.dof(), self.harmonics, self.width());
        let mut q0 = Vec::with_capacity(n);
        let (mut a, mut b) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let (mid, half) = self.mid_half(i);
            let v = self.limits.velocity[i];
            let xi = &x[i * w..(i + 1) * w];
            q0.push(mid + half * xi[0]);
            let (ai, bi) = joint_coefficients(xi, h, v, self.at_rest);
            a.push(ai);
            b.push(bi);
        }
        Fourier::new(self.f0, q0, a, b).expect("decoded coefficients are finite and well shaped")
    }

    /// Constraint values of joint `i` (>= 0 when satisfied), dimensionless: upper and lower
    /// position room, velocity and, when limited, acceleration, from [`Fourier::bounds`].
    fn constraints(&self, x: &[f64], i: usize) -> [f64; 4] {
        let tr = self.decode_joint(x, i);
        let bd = tr.bounds(0);
        let (_, half) = self.mid_half(i);
        let q0 = tr.q0()[0];
        let acc = match &self.limits.acceleration {
            Some(a) => 1.0 - bd.acceleration / a[i],
            None => 1.0,
        };
        [
            (self.limits.upper[i] - q0 - bd.position) / half,
            (q0 - bd.position - self.limits.lower[i]) / half,
            1.0 - bd.velocity / self.limits.velocity[i],
            acc,
        ]
    }

    /// Joint `i` alone, as a one-joint trajectory.
    fn decode_joint(&self, x: &[f64], i: usize) -> Fourier {
        let (h, w) = (self.harmonics, self.width());
        let (mid, half) = self.mid_half(i);
        let v = self.limits.velocity[i];
        let xi = &x[i * w..(i + 1) * w];
        let (a, b) = joint_coefficients(xi, h, v, self.at_rest);
        Fourier::new(self.f0, vec![mid + half * xi[0]], vec![a], vec![b])
            .expect("decoded coefficients are finite and well shaped")
    }

    fn feasible(&self, x: &[f64]) -> bool {
        (0..self.limits.dof()).all(|i| self.constraints(x, i).iter().all(|&g| g >= 0.0))
    }

    /// A random feasible point: offsets in the middle half of each range, coefficients
    /// uniform, then each joint's harmonics scaled together to 90 % of the tightest of its
    /// limits: the candidate moves nearly as much as the limits allow (which excites the
    /// dynamics most) and leaves COBYLA's first steps room inside the constraints.
    fn random(&self, rng: &mut SplitMix64) -> Vec<f64> {
        let w = self.width();
        let mut x: Vec<f64> = (0..self.len())
            .map(|k| {
                let u = 2.0 * rng.next_f64() - 1.0;
                if k % w == 0 { 0.5 * u } else { u }
            })
            .collect();
        self.shrink_into_limits(&mut x, 0.9);
        x
    }

    /// Scales each joint's harmonics (not its offset) by one factor so that its bounds sit at
    /// `fill` times the tightest limit; offsets are first moved into the range.
    fn shrink_into_limits(&self, x: &mut [f64], fill: f64) {
        let (w, h) = (self.width(), self.harmonics);
        for i in 0..self.limits.dof() {
            x[i * w] = x[i * w].clamp(-0.999, 0.999);
            let tr = self.decode_joint(x, i);
            let bd = tr.bounds(0);
            let (_, half) = self.mid_half(i);
            let room = (1.0 - x[i * w].abs()) * half;
            let mut s = (room / bd.position).min(self.limits.velocity[i] / bd.velocity);
            if let Some(a) = &self.limits.acceleration {
                s = s.min(a[i] / bd.acceleration);
            }
            // All-zero draws cannot happen in practice (53-bit uniforms); a zero bound gives an
            // infinite s, and the coefficients stay zero.
            let s = if s.is_finite() { fill * s } else { 0.0 };
            for v in &mut x[i * w + 1..i * w + 1 + 2 * h] {
                *v *= s;
            }
        }
    }

    /// `x` itself when feasible, else `x` with every joint's harmonics shrunk onto 99.9 % of
    /// its limits (the repair of a final COBYLA iterate that ended slightly outside).
    fn repaired(&self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        if !self.feasible(&y) {
            for i in 0..self.limits.dof() {
                let w = self.width();
                if self.constraints(&y, i).iter().any(|&g| g < 0.0) {
                    let mut one = y.clone();
                    self.shrink_into_limits(&mut one, 0.999);
                    y[i * w..(i + 1) * w].copy_from_slice(&one[i * w..(i + 1) * w]);
                }
            }
        }
        y
    }
}

/// One COBYLA constraint: >= 0 when satisfied.
type Constraint<'a> = dyn Fn(&[f64], &mut ()) -> f64 + 'a;

/// Objective value of a condition number: its logarithm (the condition number spans decades),
/// and a large finite value for an unexcited or failed point, which COBYLA cannot digest as
/// infinity.
fn objective(cond: Result<f64, ExcitationError>) -> f64 {
    match cond {
        Ok(c) if c.is_finite() => c.ln(),
        _ => 1e3,
    }
}

/// Finds Fourier coefficients that minimise [`condition_number`] of the base regressor over
/// one period, with every joint within its position and velocity (and acceleration) limits at
/// every instant: a seeded random search over feasible candidates picks the start, then COBYLA
/// (constrained, derivative-free) works on `ln cond` under the conservative analytic bounds
/// of [`Fourier::bounds`], which imply the limits for all `t`, not only at samples. The best
/// feasible point seen is returned, so the result is never worse than the start.
/// Deterministic for the same inputs.
pub fn optimise(
    model: &DynamicModel,
    base: &BaseParameters,
    limits: &Limits,
    options: &Options,
) -> Result<Excitation, ExcitationError> {
    options.validate()?;
    let f0 = options.base_frequency;
    limits.validate()?;
    if limits.dof() != model.dof() {
        return Err(ExcitationError::LimitShape(format!(
            "{} joints limited, {} has {}",
            limits.dof(),
            model.robot(),
            model.dof()
        )));
    }
    let samples = options.samples_per_period();
    let space = Space {
        limits,
        harmonics: options.harmonics,
        f0,
        at_rest: options.at_rest,
    };
    let eval = |x: &[f64]| objective(condition_number(model, base, &space.decode(x), samples));
    // The first evaluation also reports a bad `samples` or model.
    let mut rng = SplitMix64(options.seed);
    let mut start = space.random(&mut rng);
    let mut start_f = objective(Ok(condition_number(
        model,
        base,
        &space.decode(&start),
        samples,
    )?));
    for _ in 1..options.random_starts {
        let x = space.random(&mut rng);
        let f = eval(&x);
        if f < start_f {
            start = x;
            start_f = f;
        }
    }
    let count = Cell::new(options.random_starts);
    let best = RefCell::new((start_f, start.clone()));
    let mut status = "random search only".to_string();
    let mut last = None;
    if options.evaluations > 0 {
        let func = |x: &[f64], _: &mut ()| {
            count.set(count.get() + 1);
            let f = eval(x);
            // COBYLA may end slightly outside the constraints; only feasible points count.
            if f < best.borrow().0 && space.feasible(x) {
                *best.borrow_mut() = (f, x.to_vec());
            }
            f
        };
        let n = limits.dof();
        let cons: Vec<Box<Constraint>> = (0..n)
            .flat_map(|i| {
                let space = &space;
                (0..4).map(move |c| {
                    Box::new(move |x: &[f64], _: &mut ()| space.constraints(x, i)[c])
                        as Box<Constraint>
                })
            })
            .collect();
        let cons_ref: Vec<&dyn cobyla::Func<()>> =
            cons.iter().map(|c| c as &dyn cobyla::Func<()>).collect();
        let bounds = vec![(-1.0, 1.0); space.len()];
        let stop = cobyla::StopTols {
            ftol_rel: 1e-6,
            ..cobyla::StopTols::default()
        };
        // The first simplex step: 2.5 % of each scaled variable's range [-1, 1].
        status = match cobyla::minimize(
            func,
            &start,
            &bounds,
            &cons_ref,
            (),
            options.evaluations,
            cobyla::RhoBeg::All(0.05),
            Some(stop),
        ) {
            Ok((s, x, _)) => {
                last = Some(x);
                format!("{s:?}")
            }
            Err((s, x, _)) => {
                last = Some(x);
                format!("{s:?}")
            }
        };
    }
    if let Some(x) = last {
        let y = space.repaired(&x);
        let f = eval(&y);
        count.set(count.get() + 1);
        if f < best.borrow().0 && space.feasible(&y) {
            *best.borrow_mut() = (f, y);
        }
    }
    let (_, x) = best.into_inner();
    let trajectory = space.decode(&x);
    let condition = condition_number(model, base, &trajectory, samples)?;
    let start_traj = space.decode(&start);
    let condition_start = condition_number(model, base, &start_traj, samples)?;
    Ok(Excitation {
        trajectory,
        start: start_traj,
        condition_start,
        condition,
        evaluations: count.get(),
        samples,
        status,
    })
}
