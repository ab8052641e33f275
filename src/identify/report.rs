//! The validation metric and the identification report (table and JSON).

use nalgebra::DVector;
use serde::Serialize;

use super::Verification;

/// The paper's metric per joint: `||tau_i - tau_i_predicted|| / ||tau_i||` over the samples
/// (dimensionless), for stacked vectors of `n` joints (row `k n + i`: sample `k`, joint `i`).
/// A joint whose measured torque is all zero gets `NaN` unless its prediction is also zero.
pub fn relative_rms(measured: &DVector<f64>, predicted: &DVector<f64>, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let (mut e, mut m) = (0.0, 0.0);
            for r in (i..measured.len()).step_by(n) {
                e += (measured[r] - predicted[r]).powi(2);
                m += measured[r].powi(2);
            }
            if e == 0.0 { 0.0 } else { (e / m).sqrt() }
        })
        .collect()
}

/// The RMS torque error per joint divided by the range of the measured torque of that joint
/// (`max - min`), the normalised RMS error of the literature; `measured` and `predicted`
/// sample-major with `n` joints.
pub fn normalised_rms(measured: &DVector<f64>, predicted: &DVector<f64>, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let (mut e, mut lo, mut hi, mut k) = (0.0, f64::INFINITY, f64::NEG_INFINITY, 0);
            for r in (i..measured.len()).step_by(n) {
                e += (measured[r] - predicted[r]).powi(2);
                lo = lo.min(measured[r]);
                hi = hi.max(measured[r]);
                k += 1;
            }
            if e == 0.0 {
                0.0
            } else {
                (e / k as f64).sqrt() / (hi - lo)
            }
        })
        .collect()
}

/// One parameter's value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedValue {
    /// Its name (a base parameter's name is the combination it stands for).
    pub name: String,
    /// Its value (kg, kg m, kg m^2, N m, N m s, ...).
    pub value: f64,
}

/// A data set used in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSummary {
    /// The file.
    pub source: String,
    /// Samples used (after trimming).
    pub samples: usize,
    /// Rows `[start, end)` of the file (before trimming) the errors were scored over, when
    /// not all of it (validation only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub window: Option<[usize; 2]>,
}

/// One method's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodReport {
    /// `ols`, `wls` or `consistent`.
    pub method: String,
    /// Base parameters (OLS, WLS) or full physical parameters (consistent).
    pub parameters: Vec<NamedValue>,
    /// Relative RMS error per joint on the training data.
    pub train_rms: Vec<f64>,
    /// The same on the validation data.
    pub validation_rms: Option<Vec<f64>>,
    /// RMS torque error per joint over the range of the measured torque, training data.
    pub train_nrmse: Vec<f64>,
    /// The same on the validation data.
    pub validation_nrmse: Option<Vec<f64>>,
    /// Relative standard deviation (`std / |value|`, a fraction) of each parameter, for the
    /// least-squares methods (from the residual's covariance).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relative_std: Option<Vec<f64>>,
    /// Condition number of the equilibrated base regressor (OLS, WLS).
    pub condition: Option<f64>,
    /// Cutting-plane rounds, cuts and interior-point iterations (consistent).
    pub solver: Option<SolverSummary>,
    /// Feasibility check (consistent).
    pub verification: Option<Verification>,
}

/// How the consistent fit was solved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolverSummary {
    /// Solver name.
    pub solver: String,
    /// Cutting-plane rounds.
    pub rounds: usize,
    /// Most rounds allowed.
    pub round_limit: usize,
    /// Whether the last round added no cut; `false` means the round limit stopped it and the
    /// result was projected onto the feasible set (by `clipped`), so it is not the optimum.
    pub converged: bool,
    /// Largest negative pseudo-inertia eigenvalue raised to zero after the last round,
    /// relative to its body's trace (at most the tolerance when converged).
    pub clipped: f64,
    /// Eigenvector cuts added (2x2 second-order cones).
    pub cuts: usize,
    /// Interior-point iterations over all rounds.
    pub iterations: u32,
}

/// The whole identification result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Robot name.
    pub robot: String,
    /// Joint names (columns of the error tables).
    pub joints: Vec<String>,
    /// Training data.
    pub train: DataSummary,
    /// Validation data, if any.
    pub validation: Option<DataSummary>,
    /// Filter cutoff (Hz), if filtered.
    pub cutoff: Option<f64>,
    /// How the torques were filtered ([`super::TorqueFilter::name`]), if filtered.
    pub torque_filter: Option<String>,
    /// Per method.
    pub methods: Vec<MethodReport>,
}

impl Report {
    /// The report as text: the error table, then each method's parameters and, for the
    /// consistent fit, the feasibility verification.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let cut = self.cutoff.map_or("unfiltered".to_string(), |c| {
            format!(
                "low-pass {c} Hz, torque filter {}",
                self.torque_filter.as_deref().unwrap_or("?")
            )
        });
        s.push_str(&format!(
            "{}: {} training samples ({}), {}\n",
            self.robot, self.train.samples, self.train.source, cut
        ));
        if let Some(v) = &self.validation {
            s.push_str(&format!(
                "validation: {} samples ({}){}\n",
                v.samples,
                v.source,
                v.window.map_or(String::new(), |[a, b]| format!(
                    ", errors over rows {a}:{b} of the file ({} samples)",
                    b - a
                ))
            ));
        }
        s.push_str("\nrelative RMS torque error per joint (||tau - tau_pred|| / ||tau||)\n");
        s.push_str(&format!("{:<22}", "method / data"));
        for j in &self.joints {
            s.push_str(&format!(" {:>10}", short(j)));
        }
        s.push('\n');
        for m in &self.methods {
            let mut line = |label: &str, v: &[f64]| {
                s.push_str(&format!("{:<22}", format!("{} {label}", m.method)));
                for x in v {
                    s.push_str(&format!(" {x:>10.4}"));
                }
                s.push('\n');
            };
            line("train", &m.train_rms);
            if let Some(v) = &m.validation_rms {
                line("validation", v);
            }
        }
        for m in &self.methods {
            s.push_str(&format!(
                "\n{} parameters ({}{})\n",
                m.method,
                m.parameters.len(),
                if m.method == "consistent" {
                    ", full physical"
                } else {
                    ", base"
                }
            ));
            if let Some(c) = m.condition {
                s.push_str(&format!("condition number {c:.3e}\n"));
            }
            for p in &m.parameters {
                s.push_str(&format!("  {:>14.6e}  {}\n", p.value, p.name));
            }
            if let (Some(sv), Some(v)) = (&m.solver, &m.verification) {
                s.push_str(&format!(
                    "solver: {}, {} rounds, {} cuts, {} interior-point iterations\n",
                    sv.solver, sv.rounds, sv.cuts, sv.iterations
                ));
                if sv.converged {
                    s.push_str(&format!(
                        "cutting planes converged (final clip {:.1e} of a body's trace)\n",
                        sv.clipped
                    ));
                } else {
                    // The clip's size says how far from the optimum the limit left it.
                    s.push_str(&format!(
                        "cutting planes stopped at the round limit {} with cuts still violated; \
                         the result was projected onto the feasible set (largest eigenvalue \
                         raised {:.1e} of a body's trace), so it is feasible, and that close \
                         to the optimum\n",
                        sv.round_limit, sv.clipped
                    ));
                }
                s.push_str(&format!(
                    "verification (tolerance {:e}, recomputed from the parameters): {}\n",
                    v.tolerance,
                    if v.feasible {
                        "FEASIBLE"
                    } else {
                        "NOT FEASIBLE"
                    }
                ));
                for b in &v.bodies {
                    s.push_str(&format!(
                        "  pseudo-inertia {:<14} min eigenvalue {:>11.3e} (trace {:.3e}) {}\n",
                        b.body,
                        b.min_eigenvalue,
                        b.trace,
                        if b.ok { "ok" } else { "VIOLATED" }
                    ));
                }
                for b in &v.bounds {
                    let lo = b.bound.lower.map_or("-inf".into(), |x| format!("{x}"));
                    let hi = b.bound.upper.map_or("inf".into(), |x| format!("{x}"));
                    s.push_str(&format!(
                        "  bound {:<22} {:>11.3e} in [{lo}, {hi}] {}\n",
                        b.bound.name,
                        b.value,
                        if b.ok { "ok" } else { "VIOLATED" }
                    ));
                }
            }
        }
        s
    }
}

fn short(s: &str) -> String {
    s.chars().take(10).collect()
}
