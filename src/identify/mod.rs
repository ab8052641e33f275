//! Dynamic parameter identification from measured joint data: reading a recording
//! ([`read_csv`], [`ColumnMap`]), zero-phase filtering and differentiation ([`Butterworth`],
//! [`derivative`], [`preprocess`]), the stacked regressor ([`Stacked`]; [`stack`] with the
//! torques and the regressor filtered in parallel, [`TorqueFilter`]), ordinary and weighted
//! least squares on the base parameters ([`least_squares`], [`wls_weights`]), the physically
//! consistent fit of the full parameters ([`consistent_fit`], checked by [`verify`]), and the
//! relative RMS torque error per joint ([`relative_rms`]).
//!
//! The model is a [`DynamicModel`] (a spec's `[dynamics]`); its parameter layout and base
//! parameters are those of [`crate::dynamics`]. Units: s, Hz, rad, m, N m, N, kg.

mod consistent;
mod data;
mod filter;
mod fit;
mod parallel;
mod pipeline;
mod report;

pub use consistent::{
    Bound, BoundCheck, CUT_MARGIN, ConsistentFit, ConsistentOptions, PseudoInertiaCheck,
    Verification, consistent_fit, default_bounds, pseudo_inertia, verify,
};
pub use data::{ColumnMap, Recording, parse_csv, read_csv};
pub use filter::{Butterworth, derivative};
pub use fit::{LinearFit, MAX_CONDITION, Stacked, least_squares, wls_weights};
pub use parallel::stack;
pub use pipeline::{Identification, Method, Options, identify};
pub use report::{
    DataSummary, MethodReport, NamedValue, Report, SolverSummary, normalised_rms, relative_rms,
};

use crate::dynamics::{DynamicModel, DynamicsError};

/// Why an identification step was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    /// A data file could not be read.
    #[error("{file}: {problem}")]
    Io {
        /// The file.
        file: String,
        /// The problem.
        problem: String,
    },
    /// A line of a CSV file is malformed (line and column 1-based).
    #[error("{file}:{line}{}: {problem}", column.map(|c| format!(":{c} (column {c})")).unwrap_or_default())]
    Csv {
        /// The file.
        file: String,
        /// Line, 1-based.
        line: u64,
        /// Column, 1-based, when one field is at fault.
        column: Option<usize>,
        /// The problem.
        problem: String,
    },
    /// The data cannot support the fit (too few samples, not exciting every parameter).
    #[error("{source_name}: {problem}")]
    Data {
        /// The file or data set.
        source_name: String,
        /// The problem.
        problem: String,
    },
    /// An option is out of range.
    #[error("{0}")]
    Options(String),
    /// The dynamic model refused an input.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// The conic solver failed.
    #[error("consistent fit: {0}")]
    Solver(String),
}

/// Samples of a trajectory in the model's coordinates, sample-major (`q[k]`: the joint vector
/// of sample `k`).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Where it comes from (for messages).
    pub source: String,
    /// Positions (rad, m).
    pub q: Vec<Vec<f64>>,
    /// Velocities (rad/s, m/s).
    pub qd: Vec<Vec<f64>>,
    /// Accelerations (rad/s^2, m/s^2).
    pub qdd: Vec<Vec<f64>>,
    /// Joint torques (N m, N).
    pub tau: Vec<Vec<f64>>,
}

impl Trajectory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
}

/// How the measured torques are filtered, relative to the regressor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TorqueFilter {
    /// Parallel filtering (the default): the same zero-phase low-pass as the positions is
    /// applied to the torques and to every column of the stacked regressor, joint row by joint
    /// row, after the regressor is evaluated on the filtered signals ([`stack`]). The filter is
    /// linear, so `tau = Y pi` becomes `F(tau) = F(Y) pi` exactly: the jumps Coulomb friction
    /// makes where a velocity changes sign are smeared equally on both sides.
    #[default]
    Parallel,
    /// The torques only (the paper's preprocessing): the regressor, evaluated on the filtered
    /// velocity, keeps sharp `sign(qdot)` jumps that the filtered torque no longer has, a model
    /// error even on noise-free data.
    TorqueOnly,
    /// Torques and regressor unfiltered (noise in the torques stays in the fit).
    Off,
}

impl TorqueFilter {
    /// `parallel`, `torque-only`, `off`.
    pub fn name(self) -> &'static str {
        match self {
            TorqueFilter::Parallel => "parallel",
            TorqueFilter::TorqueOnly => "torque-only",
            TorqueFilter::Off => "off",
        }
    }
}

/// How a recording becomes a [`Trajectory`] (and, by [`stack`], a [`Stacked`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Preprocess {
    /// Butterworth order (the paper: 6).
    pub order: usize,
    /// Low-pass cutoff (Hz); `None` leaves the signals unfiltered.
    pub cutoff: Option<f64>,
    /// Samples dropped at each end after filtering and differentiation (edge transients; the
    /// paper: 200).
    pub trim: usize,
    /// Fewest samples left after trimming.
    pub min_samples: usize,
    /// How the torques are filtered (the paper: [`TorqueFilter::TorqueOnly`]; the default:
    /// [`TorqueFilter::Parallel`]). Without a cutoff nothing is filtered.
    pub torque_filter: TorqueFilter,
}

impl Default for Preprocess {
    fn default() -> Self {
        Preprocess {
            order: 6,
            cutoff: Some(5.0),
            trim: 200,
            min_samples: 100,
            torque_filter: TorqueFilter::Parallel,
        }
    }
}

/// The paper's preprocessing: positions, velocities and torques low-pass filtered with zero
/// phase; the velocity is the measured one if the recording has it, else the derivative of
/// the filtered position; the acceleration is the derivative of the (unfiltered measured or
/// differentiated) velocity, then filtered; `trim` samples are cut at each end; measured joint
/// space is mapped to the model's coordinates when `map_measured` (positions, velocities,
/// accelerations by `joints_from_measured`, torques by `torques_from_measured`).
///
/// The torques are filtered only under [`TorqueFilter::TorqueOnly`]: under
/// [`TorqueFilter::Parallel`] they are returned unfiltered, for [`stack`] to filter them
/// together with the regressor.
pub fn preprocess(
    model: &DynamicModel,
    rec: &Recording,
    map_measured: bool,
    options: &Preprocess,
) -> Result<Trajectory, IdentifyError> {
    let t = preprocess_untrimmed(model, rec, map_measured, options)?;
    Ok(trim(t, options.trim))
}

/// [`preprocess`] without the trimming (the length is checked as if trimmed).
fn preprocess_untrimmed(
    model: &DynamicModel,
    rec: &Recording,
    map_measured: bool,
    options: &Preprocess,
) -> Result<Trajectory, IdentifyError> {
    let n = model.dof();
    if rec.q.len() != n {
        return Err(IdentifyError::Data {
            source_name: rec.source.clone(),
            problem: format!("{} joints, the model has {n}", rec.q.len()),
        });
    }
    let len = rec.len();
    let needed = 2 * options.trim + options.min_samples.max(5);
    if len < needed {
        return Err(IdentifyError::Data {
            source_name: rec.source.clone(),
            problem: format!(
                "{len} samples, at least {needed} needed ({} trimmed at each end, {} kept)",
                options.trim,
                options.min_samples.max(5)
            ),
        });
    }
    let filter = options.filter(rec.rate)?;
    let smooth = |x: &[f64]| match &filter {
        Some(f) => f.filtfilt(x),
        None => x.to_vec(),
    };
    let dt = 1.0 / rec.rate;
    let mut q = Vec::with_capacity(n);
    let mut qd = Vec::with_capacity(n);
    let mut qdd = Vec::with_capacity(n);
    let mut tau = Vec::with_capacity(n);
    for j in 0..n {
        let qf = smooth(&rec.q[j]);
        let v = match &rec.qd {
            Some(m) => m[j].clone(),
            None => derivative(&qf, dt),
        };
        qdd.push(smooth(&derivative(&v, dt)));
        qd.push(match &rec.qd {
            Some(_) => smooth(&v),
            None => v,
        });
        q.push(qf);
        tau.push(if options.torque_filter == TorqueFilter::TorqueOnly {
            smooth(&rec.tau[j])
        } else {
            rec.tau[j].clone()
        });
    }
    let mut t = Trajectory {
        source: rec.source.clone(),
        q: Vec::with_capacity(len),
        qd: Vec::with_capacity(len),
        qdd: Vec::with_capacity(len),
        tau: Vec::with_capacity(len),
    };
    let sample = |s: &[Vec<f64>], k: usize| -> Vec<f64> { s.iter().map(|x| x[k]).collect() };
    for k in 0..len {
        let (mut a, mut b, mut c, mut d) = (
            sample(&q, k),
            sample(&qd, k),
            sample(&qdd, k),
            sample(&tau, k),
        );
        if map_measured {
            a = model.joints_from_measured(&a)?.as_slice().to_vec();
            b = model.joints_from_measured(&b)?.as_slice().to_vec();
            c = model.joints_from_measured(&c)?.as_slice().to_vec();
            d = model.torques_from_measured(&d)?.as_slice().to_vec();
        }
        t.q.push(a);
        t.qd.push(b);
        t.qdd.push(c);
        t.tau.push(d);
    }
    Ok(t)
}

/// Drops `trim` samples at each end.
fn trim(mut t: Trajectory, trim: usize) -> Trajectory {
    let keep = trim..t.len() - trim;
    for s in [&mut t.q, &mut t.qd, &mut t.qdd, &mut t.tau] {
        s.truncate(keep.end);
        s.drain(..keep.start);
    }
    t
}

impl Preprocess {
    /// The low-pass filter at sample rate `rate` (Hz), if there is a cutoff.
    fn filter(&self, rate: f64) -> Result<Option<Butterworth>, IdentifyError> {
        self.cutoff
            .map(|fc| Butterworth::new(self.order, fc, rate))
            .transpose()
    }
}
