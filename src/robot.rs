//! [`Robot`]: a validated model plus the generic evaluators (PoE and DH) over it.

use std::path::Path;

use nalgebra::{Isometry3, Matrix3xX, Matrix4, Matrix6xX, Rotation3, Translation3, UnitQuaternion};
use poekin_model::{Model, SpecError};

use crate::error::EvalError;
use crate::{dh_eval, poe};

/// Which kinematic model evaluates a query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// The product of exponentials of the spec's screws (or those derived from DH).
    Runtime,
    /// The DH table, link by link.
    Dh,
}

/// Which Jacobian.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JacobianKind {
    /// 6×n, maps qdot to the spatial twist `[omega_s; v_s]`, `[V_s] = Tdot T^-1` (base frame).
    Space,
    /// 6×n, maps qdot to the body twist `[omega_b; v_b]`, `[V_b] = T^-1 Tdot` (the frame itself).
    Body,
    /// 3×n, maps qdot to the velocity (m/s) of the frame's origin, in base coordinates.
    Analytic,
}

/// A Jacobian of any [`JacobianKind`], as a dynamically sized matrix (6×n or 3×n).
pub type Jacobian = nalgebra::DMatrix<f64>;

/// A robot model ready to evaluate. For a model built by `Model::from_file`/`from_source`
/// (validated), evaluation never panics: bad frames and joint vectors are [`EvalError`]s.
///
/// ```
/// use poekin::{Engine, JacobianKind, Robot};
///
/// let psm = Robot::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/psm-spec/psm-classic.toml"))?;
/// let tip = psm.frame(Some("tool_tip"))?; // the dVRK's measured_cp frame
/// let q = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5]; // rad, rad, m, rad, rad, rad
/// let t = psm.fk(tip, &q)?; // 4x4 pose of tool_tip in the base frame (m)
/// let t_dh = psm.fk_with(Engine::Dh, tip, &q)?; // the same from the DH table
/// assert!((t - t_dh).abs().max() < 1e-12);
/// let j = psm.jacobian_with(Engine::Runtime, JacobianKind::Space, tip, &q)?; // 6x6, [omega; v]
/// assert_eq!(j.shape(), (6, 6));
/// // A wrong-length joint vector is an error, not a panic.
/// assert!(psm.fk(tip, &q[..5]).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Robot {
    model: Model,
}

impl Robot {
    /// Loads and validates a spec file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Robot, SpecError> {
        Model::from_file(path).map(Robot::new)
    }

    /// Validates spec text; `file` names it in errors.
    pub fn from_source(source: &str, file: &str) -> Result<Robot, SpecError> {
        Model::from_source(source, file).map(Robot::new)
    }

    /// Wraps a validated model.
    pub fn new(model: Model) -> Robot {
        Robot { model }
    }

    /// The validated model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Frame index by name; `None` gives the spec's default frame.
    pub fn frame(&self, name: Option<&str>) -> Result<usize, EvalError> {
        match name {
            None => Ok(self.model.default_frame),
            Some(n) => self
                .model
                .frame_index(n)
                .ok_or_else(|| EvalError::UnknownFrame {
                    robot: self.model.robot.clone(),
                    name: n.to_string(),
                    known: self.model.frame_names(),
                }),
        }
    }

    /// Checks a joint vector: right length, every entry finite.
    pub fn check_q(&self, q: &[f64]) -> Result<(), EvalError> {
        let joints = &self.model.joints;
        if q.len() != joints.len() {
            return Err(EvalError::WrongLength {
                robot: self.model.robot.clone(),
                expected: joints.len(),
                found: q.len(),
                names: joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
        if let Some(i) = q.iter().position(|x| !x.is_finite()) {
            return Err(EvalError::NotFinite {
                index: i,
                joint: joints[i].name.clone(),
                value: q[i],
            });
        }
        Ok(())
    }

    fn frame_checked(&self, frame: usize) -> Result<(), EvalError> {
        if frame < self.model.frames.len() {
            Ok(())
        } else {
            Err(EvalError::UnknownFrame {
                robot: self.model.robot.clone(),
                name: format!("#{frame}"),
                known: self.model.frame_names(),
            })
        }
    }

    fn dh_row(&self, frame: usize) -> Result<usize, EvalError> {
        let name = &self.model.frames[frame].name;
        let dh = self.model.dh.as_ref().ok_or_else(|| {
            EvalError::NoDh(format!("spec of {} has no [dh] table", self.model.robot))
        })?;
        dh.row_index(name).ok_or_else(|| {
            EvalError::NoDh(format!(
                "frame {name:?} has no DH row in the spec of {}",
                self.model.robot
            ))
        })
    }

    /// Pose of `frame` in the base frame (4×4, m), by the given engine.
    pub fn fk_with(
        &self,
        engine: Engine,
        frame: usize,
        q: &[f64],
    ) -> Result<Matrix4<f64>, EvalError> {
        self.frame_checked(frame)?;
        self.check_q(q)?;
        Ok(match engine {
            Engine::Runtime => poe::fk_space(&self.model, frame, q),
            Engine::Dh => dh_eval::fk(&self.model, self.dh_row(frame)?, q),
        })
    }

    /// Pose of `frame` in the base frame, space form `exp([S_1]th_1)…exp([S_m]th_m) M`.
    pub fn fk(&self, frame: usize, q: &[f64]) -> Result<Matrix4<f64>, EvalError> {
        self.fk_with(Engine::Runtime, frame, q)
    }

    /// The pose of [`Robot::fk`] as an `Isometry3` (rotation as a unit quaternion, m).
    pub fn fk_isometry(&self, frame: usize, q: &[f64]) -> Result<Isometry3<f64>, EvalError> {
        let t = self.fk(frame, q)?;
        let r = Rotation3::from_matrix_unchecked(t.fixed_view::<3, 3>(0, 0).into_owned());
        let p = Translation3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        Ok(Isometry3::from_parts(
            p,
            UnitQuaternion::from_rotation_matrix(&r),
        ))
    }

    /// The same pose, body form `M exp([B_1]th_1)…exp([B_m]th_m)` with `B_i = Ad(M^-1) S_i`.
    pub fn fk_body(&self, frame: usize, q: &[f64]) -> Result<Matrix4<f64>, EvalError> {
        self.frame_checked(frame)?;
        self.check_q(q)?;
        Ok(poe::fk_body(&self.model, frame, q))
    }

    /// Jacobian of `frame` (see [`JacobianKind`] for frames and units), by the given engine.
    pub fn jacobian_with(
        &self,
        engine: Engine,
        kind: JacobianKind,
        frame: usize,
        q: &[f64],
    ) -> Result<Jacobian, EvalError> {
        self.frame_checked(frame)?;
        self.check_q(q)?;
        let (t, js) = match engine {
            Engine::Runtime => poe::fk_jacobian_space(&self.model, frame, q),
            Engine::Dh => dh_eval::fk_jacobian_space(&self.model, self.dh_row(frame)?, q),
        };
        Ok(match kind {
            JacobianKind::Space => to_dyn6(&js),
            JacobianKind::Body => to_dyn6(&poe::space_to_body(&t, &js)),
            JacobianKind::Analytic => {
                let ja: Matrix3xX<f64> = poe::space_to_analytic(&t, &js);
                Jacobian::from_iterator(3, ja.ncols(), ja.iter().copied())
            }
        })
    }

    /// Space Jacobian (6×n) of `frame`: maps qdot to `[omega_s; v_s]` in the base frame.
    pub fn jacobian_space(&self, frame: usize, q: &[f64]) -> Result<Matrix6xX<f64>, EvalError> {
        self.frame_checked(frame)?;
        self.check_q(q)?;
        Ok(poe::fk_jacobian_space(&self.model, frame, q).1)
    }

    /// Body Jacobian (6×n) of `frame`: maps qdot to `[omega_b; v_b]` in `frame` itself.
    pub fn jacobian_body(&self, frame: usize, q: &[f64]) -> Result<Matrix6xX<f64>, EvalError> {
        self.frame_checked(frame)?;
        self.check_q(q)?;
        let (t, js) = poe::fk_jacobian_space(&self.model, frame, q);
        Ok(poe::space_to_body(&t, &js))
    }

    /// Analytic Jacobian (3×n): velocity (m/s) of the origin of `frame`, base coordinates.
    pub fn jacobian_analytic(&self, frame: usize, q: &[f64]) -> Result<Matrix3xX<f64>, EvalError> {
        self.frame_checked(frame)?;
        self.check_q(q)?;
        let (t, js) = poe::fk_jacobian_space(&self.model, frame, q);
        Ok(poe::space_to_analytic(&t, &js))
    }
}

fn to_dyn6(j: &Matrix6xX<f64>) -> Jacobian {
    Jacobian::from_iterator(6, j.ncols(), j.iter().copied())
}
