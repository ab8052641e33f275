//! Excitation trajectories for dynamic identification: the finite Fourier series of the
//! reference paper (Wang et al. 2019, after Swevers et al. 1997) per joint, and an optimiser of
//! its coefficients for the condition number of the stacked base regressor under joint limits.
//!
//! ```no_run
//! use poekin::excitation::{Limits, Options, optimise};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let robot = poekin::Robot::from_file("psm-spec/psm-dynamics.toml")?;
//! let model = poekin::dynamics::DynamicModel::new(robot.model())?;
//! let base = model.base_parameters(300, 1);
//! let limits = Limits::from_model(robot.model(), &[2.0, 2.0, 0.2, 2.0, 2.0, 2.0, 2.0], None)?;
//! let best = optimise(&model, &base, &limits, &Options::default())?;
//! println!("cond {} -> {}", best.condition_start, best.condition);
//! let (q, qd, qdd) = best.trajectory.state(0.5);
//! # let _ = (q, qd, qdd);
//! # Ok(())
//! # }
//! ```

mod design;
mod fourier;
mod optimise;

pub use design::{
    CHECK_PER_HARMONIC, DEFAULT_PRISMATIC_SPEED, DEFAULT_REVOLUTE_SPEED, Design, JointReport,
    Report, Request, design, sample,
};
pub use fourier::{AmplitudeBounds, Fourier};
pub use optimise::{
    Excitation, JointCheck, MAX_EVALUATIONS, MAX_HARMONICS, MAX_SAMPLES, MAX_STARTS, Options,
    check_limits, condition_number, optimise,
};

use poekin_model::Model;

use crate::dynamics::DynamicsError;

/// Why an excitation trajectory could not be built, evaluated or optimised.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExcitationError {
    /// The dynamics model refused (no `[dynamics]` section, a bad input).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// Zero harmonics.
    #[error("the number of harmonics must be at least 1, found 0")]
    Harmonics,
    /// The base frequency is not finite and positive.
    #[error("the base frequency f0 must be finite and > 0 Hz, found {0}")]
    BaseFrequency(f64),
    /// Trajectory coefficients of the wrong shape or not finite.
    #[error("Fourier coefficients: {0}")]
    Coefficients(String),
    /// A joint's limits admit no excitation (empty or infinite range, a velocity or
    /// acceleration limit that is not positive).
    #[error("limits of joint {joint}: {problem}")]
    Limits {
        /// Joint name.
        joint: String,
        /// What is wrong.
        problem: String,
    },
    /// The limits do not match the model (number of joints).
    #[error("limits: {0}")]
    LimitShape(String),
    /// An optimiser option is out of range.
    #[error("option {option}: {problem}")]
    Option {
        /// Option name.
        option: &'static str,
        /// What is wrong.
        problem: String,
    },
}

/// Joint limits an excitation trajectory must respect at every instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Joint names (for messages), one per joint.
    pub names: Vec<String>,
    /// Position limits (rad or m); `lower < upper`, both finite.
    pub lower: Vec<f64>,
    /// Upper position limits (rad or m).
    pub upper: Vec<f64>,
    /// Speed limits `|qd| <= velocity` (rad/s or m/s), finite and > 0.
    pub velocity: Vec<f64>,
    /// Optional acceleration limits `|qdd| <= acceleration` (rad/s^2 or m/s^2).
    pub acceleration: Option<Vec<f64>>,
}

impl Limits {
    /// The spec's position limits; the spec's `velocity` where a joint has one, else
    /// `velocity[i]`; optional acceleration limits. Checked like [`Limits::validate`].
    pub fn from_model(
        model: &Model,
        velocity: &[f64],
        acceleration: Option<&[f64]>,
    ) -> Result<Limits, ExcitationError> {
        let n = model.joints.len();
        if velocity.len() != n {
            return Err(ExcitationError::LimitShape(format!(
                "{} velocity limits for the {n} joints of {}",
                velocity.len(),
                model.robot
            )));
        }
        let l = Limits {
            names: model.joints.iter().map(|j| j.name.clone()).collect(),
            lower: model.joints.iter().map(|j| j.lower).collect(),
            upper: model.joints.iter().map(|j| j.upper).collect(),
            velocity: model
                .joints
                .iter()
                .zip(velocity)
                .map(|(j, &v)| j.velocity.unwrap_or(v))
                .collect(),
            acceleration: acceleration.map(<[f64]>::to_vec),
        };
        l.validate()?;
        Ok(l)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.names.len()
    }

    /// Checks shapes and values: every vector one entry per name, position ranges finite and
    /// non-empty, velocity (and acceleration) limits finite and > 0.
    pub fn validate(&self) -> Result<(), ExcitationError> {
        let n = self.names.len();
        let mut vectors = vec![
            ("lower", &self.lower),
            ("upper", &self.upper),
            ("velocity", &self.velocity),
        ];
        if let Some(a) = &self.acceleration {
            vectors.push(("acceleration", a));
        }
        for (what, v) in &vectors {
            if v.len() != n {
                return Err(ExcitationError::LimitShape(format!(
                    "{} {what} limits for {n} joints",
                    v.len()
                )));
            }
        }
        for i in 0..n {
            let bad = |problem: String| ExcitationError::Limits {
                joint: self.names[i].clone(),
                problem,
            };
            let (lo, hi) = (self.lower[i], self.upper[i]);
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(bad(format!(
                    "position limits [{lo}, {hi}] are not finite; an excitation needs a bounded range"
                )));
            }
            if lo >= hi {
                return Err(bad(format!(
                    "position range [{lo}, {hi}] is empty: nothing can move within it"
                )));
            }
            let v = self.velocity[i];
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(format!("velocity limit {v} must be finite and > 0")));
            }
            if let Some(a) = &self.acceleration
                && !(a[i].is_finite() && a[i] > 0.0)
            {
                return Err(bad(format!(
                    "acceleration limit {} must be finite and > 0",
                    a[i]
                )));
            }
        }
        Ok(())
    }
}
