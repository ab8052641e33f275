//! The stacked regressor of a trajectory and least squares on the base parameters (OLS, and
//! the paper's WLS).

use nalgebra::{DMatrix, DVector};

use super::{IdentifyError, Trajectory};
use crate::dynamics::{BaseParameters, DynamicModel};

/// Condition number (of the column-equilibrated, weighted base regressor) above which the data
/// do not determine every base parameter: the fit is refused.
pub const MAX_CONDITION: f64 = 1e10;

/// A trajectory's regressors and torques stacked sample by sample: rows `k n .. k n + n` are
/// sample `k` (`n` joints), `tau = w pi` for the true full parameters `pi`.
#[derive(Debug, Clone)]
pub struct Stacked {
    /// Where the samples come from.
    pub source: String,
    /// Number of joints.
    pub n: usize,
    /// Full regressor, `(samples n) x p`.
    pub w: DMatrix<f64>,
    /// Measured torques (N m, N), `samples n`.
    pub tau: DVector<f64>,
}

impl Stacked {
    /// Evaluates the model's regressor at every sample.
    pub fn new(model: &DynamicModel, t: &Trajectory) -> Result<Stacked, IdentifyError> {
        let n = model.dof();
        let p = model.parameters().len();
        let mut w = DMatrix::zeros(t.len() * n, p);
        let mut tau = DVector::zeros(t.len() * n);
        for k in 0..t.len() {
            let y = model.joint_torque_regressor(&t.q[k], &t.qd[k], &t.qdd[k])?;
            w.rows_mut(k * n, n).copy_from(&y);
            model.check(&t.tau[k], "tau")?;
            for i in 0..n {
                tau[k * n + i] = t.tau[k][i];
            }
        }
        Ok(Stacked {
            source: t.source.clone(),
            n,
            w,
            tau,
        })
    }

    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.tau.len() / self.n.max(1)
    }

    /// Predicted torques `w pi` of full parameters `pi`.
    pub fn predict_full(&self, pi: &DVector<f64>) -> DVector<f64> {
        &self.w * pi
    }

    /// Predicted torques `W_b pi_b` of base parameters `pi_b`.
    pub fn predict_base(&self, base: &BaseParameters, pi_b: &DVector<f64>) -> DVector<f64> {
        base.base_regressor(&self.w) * pi_b
    }
}

/// The paper's WLS weights: joint `i`'s rows divided by the range `max tau_i - min tau_i` of its
/// torque in `data` (1 / (N m) or 1 / N). A joint whose torque is constant has no scale: error.
pub fn wls_weights(data: &Stacked) -> Result<Vec<f64>, IdentifyError> {
    (0..data.n)
        .map(|i| {
            let v = data.tau.iter().skip(i).step_by(data.n);
            let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
            if hi > lo {
                Ok(1.0 / (hi - lo))
            } else {
                Err(IdentifyError::Data {
                    source_name: data.source.clone(),
                    problem: format!(
                        "the torque of joint {} is constant ({lo}): no WLS weight",
                        i + 1
                    ),
                })
            }
        })
        .collect()
}

/// A least-squares estimate of the base parameters.
#[derive(Debug, Clone)]
pub struct LinearFit {
    /// Base parameters, in the order of [`BaseParameters::names`].
    pub params: DVector<f64>,
    /// Condition number of the column-equilibrated weighted base regressor.
    pub condition: f64,
    /// Standard deviation of each base parameter (its unit), from the covariance
    /// `sigma^2 (A^T D^2 A)^-1` with `sigma^2` the weighted residual's variance
    /// (`|D (A x - b)|^2 / (rows - cols)`), as Swevers et al. and Gautier report it.
    pub std: DVector<f64>,
}

impl LinearFit {
    /// `std / |params|` per base parameter (the literature's relative standard deviation,
    /// as a fraction); infinite for a parameter identified as exactly 0.
    pub fn relative_std(&self) -> Vec<f64> {
        self.std
            .iter()
            .zip(self.params.iter())
            .map(|(s, p)| s / p.abs())
            .collect()
    }
}

/// `argmin || D (W_b pi_b - tau) ||`, `D` the per-joint `weights` (all 1: OLS; [`wls_weights`]:
/// WLS). Solved by Householder QR of the column-equilibrated matrix and the SVD of its `R`,
/// never the normal equations; data that leave a base parameter unexcited (condition number
/// above [`MAX_CONDITION`]) are refused, naming the least determined base parameter.
pub fn least_squares(
    data: &Stacked,
    base: &BaseParameters,
    weights: &[f64],
) -> Result<LinearFit, IdentifyError> {
    let wb = base.base_regressor(&data.w);
    let (x, condition, std) =
        solve_weighted(&wb, &data.tau, data.n, weights, &base.names, &data.source)?;
    Ok(LinearFit {
        params: x,
        condition,
        std,
    })
}

/// Weighted, column-equilibrated least squares shared by the fits: returns the solution, the
/// condition number and the solution's standard deviations (see [`LinearFit::std`]); `names`
/// name the columns in the rank error.
pub(crate) fn solve_weighted(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    n: usize,
    weights: &[f64],
    names: &[String],
    source: &str,
) -> Result<(DVector<f64>, f64, DVector<f64>), IdentifyError> {
    let (rows, cols) = a.shape();
    if rows < cols {
        return Err(IdentifyError::Data {
            source_name: source.to_string(),
            problem: format!(
                "{} samples give {rows} equations for {cols} base parameters",
                rows / n.max(1)
            ),
        });
    }
    let mut m = a.clone();
    let mut rhs = b.clone();
    for r in 0..rows {
        let w = weights[r % n];
        m.row_mut(r).scale_mut(w);
        rhs[r] *= w;
    }
    let scale: Vec<f64> = (0..cols).map(|c| m.column(c).norm()).collect();
    if let Some(c) = scale.iter().position(|&s| s == 0.0) {
        return Err(rank_error(source, &names[c], f64::INFINITY));
    }
    for (c, s) in scale.iter().enumerate() {
        m.column_mut(c).scale_mut(1.0 / s);
    }
    let qr = m.qr();
    qr.q_tr_mul(&mut rhs);
    let r = qr.r();
    let svd = r.svd(true, true);
    let s = &svd.singular_values;
    let (smax, smin) = (s.max(), s.min());
    let condition = smax / smin;
    if condition.is_nan() || condition > MAX_CONDITION {
        // The least determined direction: its largest component names a parameter.
        let k = s.imin();
        let v = svd.v_t.as_ref().expect("requested").row(k).transpose();
        return Err(rank_error(source, &names[v.iamax()], condition));
    }
    let c = rhs.rows(0, cols).into_owned();
    let y = svd
        .solve(&c, 0.0)
        .map_err(|e| IdentifyError::Solver(e.to_string()))?;
    let x = DVector::from_fn(cols, |i, _| y[i] / scale[i]);
    // Q^T b below the first `cols` rows is the residual's part orthogonal to the columns.
    let dof = rows - cols;
    let sigma2 = if dof > 0 {
        rhs.rows(cols, rows - cols).norm_squared() / dof as f64
    } else {
        f64::NAN
    };
    // (M^T M)^-1 = V S^-2 V^T for M = Q R, R = U S V^T; x_i = y_i / scale_i.
    let v_t = svd.v_t.as_ref().expect("requested");
    let std = DVector::from_fn(cols, |i, _| {
        let var: f64 = (0..s.len()).map(|k| (v_t[(k, i)] / s[k]).powi(2)).sum();
        (sigma2 * var).sqrt() / scale[i]
    });
    Ok((x, condition, std))
}

fn rank_error(source: &str, name: &str, condition: f64) -> IdentifyError {
    IdentifyError::Data {
        source_name: source.to_string(),
        problem: format!(
            "rank-deficient data: the trajectory does not excite base parameter {name} \
             (condition number {condition:.3e} > {MAX_CONDITION:e}); use a richer excitation"
        ),
    }
}
