//! The whole identification: preprocess, stack, fit each method, validate, report.

use nalgebra::DVector;

use super::report::{DataSummary, MethodReport, NamedValue, Report, SolverSummary, normalised_rms};
use super::{
    Bound, ConsistentOptions, IdentifyError, Preprocess, Recording, Stacked, consistent_fit,
    least_squares, relative_rms, stack, wls_weights,
};
use crate::dynamics::{BaseParameters, DynamicModel};

/// An identification method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Ordinary least squares on the base parameters.
    Ols,
    /// Least squares on the base parameters, each joint's rows divided by its torque range.
    Wls,
    /// Physically consistent fit of the full parameters (WLS weighting).
    Consistent,
}

impl Method {
    /// `ols`, `wls`, `consistent`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Ols => "ols",
            Method::Wls => "wls",
            Method::Consistent => "consistent",
        }
    }
}

/// Options of [`identify`].
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Filtering, differentiation and trimming.
    pub preprocess: Preprocess,
    /// Whether the recordings are in the measured joint space (`[dynamics.coupling]`).
    pub map_measured: bool,
    /// Methods, in report order.
    pub methods: Vec<Method>,
    /// Bounds of the consistent fit.
    pub bounds: Vec<Bound>,
    /// Relative eigenvalue tolerance of the consistent fit and its verification.
    pub tolerance: f64,
    /// Weight of the spec's parameters as a prior of the consistent fit (see
    /// [`ConsistentOptions::prior`]; 1e-6 is a good default).
    pub regularization: f64,
    /// Random samples of the base-parameter search.
    pub base_samples: usize,
    /// Seed of the base-parameter search.
    pub base_seed: u64,
    /// Rows `[start, end)` of the validation recording (0-based, before trimming) over which
    /// the validation errors are scored, as the literature scores one period of a longer
    /// file; `None`: all of it. Must lie within the rows left after trimming.
    pub validation_window: Option<(usize, usize)>,
}

/// What [`identify`] found, with the stacked data and predictions (for plots).
#[derive(Debug, Clone)]
pub struct Identification {
    /// The report (table, JSON).
    pub report: Report,
    /// The base parameters used.
    pub base: BaseParameters,
    /// Training data.
    pub train: Stacked,
    /// Validation data.
    pub validation: Option<Stacked>,
    /// Per method (report order): predicted training torques and validation torques.
    pub predictions: Vec<(DVector<f64>, Option<DVector<f64>>)>,
}

/// Preprocesses `train` (and `validate`), fits every method of `options` on the training data
/// and reports the relative RMS torque error per joint on both.
pub fn identify(
    model: &DynamicModel,
    joints: &[String],
    train: &Recording,
    validate: Option<&Recording>,
    options: &Options,
) -> Result<Identification, IdentifyError> {
    let stacked = |r: &Recording| -> Result<Stacked, IdentifyError> {
        stack(model, r, options.map_measured, &options.preprocess)
    };
    let tr = stacked(train)?;
    let va = validate.map(stacked).transpose()?;
    // The stacked rows of the validation window.
    let window = match (options.validation_window, validate) {
        (None, _) => None,
        (Some(_), None) => {
            return Err(IdentifyError::Options(
                "a validation window needs validation data".into(),
            ));
        }
        (Some((start, end)), Some(v)) => {
            let trim = options.preprocess.trim;
            // Per joint: the samples of joint 0 are the rows.
            let rows = v.q.first().map_or(0, Vec::len);
            if start >= end {
                return Err(IdentifyError::Options(format!(
                    "validation window {start}:{end} is empty"
                )));
            }
            if start < trim || end > rows.saturating_sub(trim) {
                return Err(IdentifyError::Options(format!(
                    "validation window {start}:{end} reaches beyond rows {trim}:{} of {} ({rows} rows, {trim} trimmed at each end)",
                    rows.saturating_sub(trim),
                    v.source
                )));
            }
            Some((start - trim, end - trim))
        }
    };
    let base = model.base_parameters(options.base_samples, options.base_seed);
    let n = tr.n;
    let mut methods = Vec::new();
    let mut predictions = Vec::new();
    for &m in &options.methods {
        let (report, pt, pv) = match m {
            Method::Ols | Method::Wls => {
                let w = if m == Method::Ols {
                    vec![1.0; n]
                } else {
                    wls_weights(&tr)?
                };
                let fit = least_squares(&tr, &base, &w)?;
                let pt = tr.predict_base(&base, &fit.params);
                let pv = va.as_ref().map(|v| v.predict_base(&base, &fit.params));
                let parameters = named(&base.names, fit.params.iter());
                (
                    MethodReport {
                        method: m.name().to_string(),
                        parameters,
                        train_rms: Vec::new(),
                        validation_rms: None,
                        train_nrmse: Vec::new(),
                        validation_nrmse: None,
                        relative_std: Some(fit.relative_std()),
                        condition: Some(fit.condition),
                        solver: None,
                        verification: None,
                    },
                    pt,
                    pv,
                )
            }
            Method::Consistent => {
                let opts = ConsistentOptions {
                    bounds: options.bounds.clone(),
                    weights: wls_weights(&tr)?,
                    tolerance: options.tolerance,
                    max_rounds: 100,
                    prior: Some((model.parameters().clone(), options.regularization)),
                };
                let fit = consistent_fit(model, &tr, &opts)?;
                let pt = tr.predict_full(&fit.params);
                let pv = va.as_ref().map(|v| v.predict_full(&fit.params));
                let parameters = named(model.parameter_names(), fit.params.iter());
                (
                    MethodReport {
                        method: m.name().to_string(),
                        parameters,
                        train_rms: Vec::new(),
                        validation_rms: None,
                        train_nrmse: Vec::new(),
                        validation_nrmse: None,
                        relative_std: None,
                        condition: None,
                        solver: Some(SolverSummary {
                            solver: "Clarabel (SOC cones, 2x2 eigenvector cuts)".to_string(),
                            rounds: fit.rounds,
                            round_limit: opts.max_rounds,
                            converged: fit.converged,
                            clipped: fit.clipped,
                            cuts: fit.cuts,
                            iterations: fit.iterations,
                        }),
                        verification: Some(fit.verification),
                    },
                    pt,
                    pv,
                )
            }
        };
        let mut report = report;
        report.train_rms = relative_rms(&tr.tau, &pt, n);
        report.train_nrmse = normalised_rms(&tr.tau, &pt, n);
        if let (Some(v), Some(p)) = (&va, &pv) {
            let (tau, p) = match window {
                Some((a, b)) => (
                    v.tau.rows(a * n, (b - a) * n).into_owned(),
                    p.rows(a * n, (b - a) * n).into_owned(),
                ),
                None => (v.tau.clone(), p.clone()),
            };
            report.validation_rms = Some(relative_rms(&tau, &p, n));
            report.validation_nrmse = Some(normalised_rms(&tau, &p, n));
        }
        methods.push(report);
        predictions.push((pt, pv));
    }
    let report = Report {
        robot: model.robot().to_string(),
        joints: joints.to_vec(),
        train: DataSummary {
            source: tr.source.clone(),
            samples: tr.samples(),
            window: None,
        },
        validation: va.as_ref().map(|v| DataSummary {
            source: v.source.clone(),
            samples: v.samples(),
            window: options.validation_window.map(|(a, b)| [a, b]),
        }),
        cutoff: options.preprocess.cutoff,
        torque_filter: options
            .preprocess
            .cutoff
            .map(|_| options.preprocess.torque_filter.name().to_string()),
        methods,
    };
    Ok(Identification {
        report,
        base,
        train: tr,
        validation: va,
        predictions,
    })
}

/// Each parameter's name with its value, in order.
fn named<'a>(names: &[String], values: impl Iterator<Item = &'a f64>) -> Vec<NamedValue> {
    names
        .iter()
        .zip(values)
        .map(|(name, &value)| NamedValue {
            name: name.clone(),
            value,
        })
        .collect()
}
