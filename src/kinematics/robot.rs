//! [`Robot`]: a validated model with its engines: FK and Jacobians of any frame by
//! [`Engine::Poe`], [`Engine::Dh`] or [`Engine::Generated`], and a [`Kinematics`] of any frame
//! for IK and other solvers.

use std::path::Path;

use nalgebra::{Isometry3, Matrix3xX, Matrix4, Matrix6xX, Rotation3, Translation3, UnitQuaternion};
use poekin_model::{Model, SpecError, eval, sha256, validate};

use super::jacobian::{space_to_analytic, space_to_body};
use super::{DhKinematics, Engine, GeneratedKinematics, Kinematics, PoeKinematics};
use crate::error::EvalError;
use crate::generated::{self, Compiled};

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
/// [`Engine::Poe`] is the default of the methods without an engine argument. A robot loaded
/// from spec text ([`Robot::from_file`], [`Robot::from_source`]) remembers the text's SHA-256,
/// so that [`Engine::Generated`] answers only when poekin has code compiled in from exactly
/// that text.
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
/// let j = psm.jacobian_with(Engine::Poe, JacobianKind::Space, tip, &q)?; // 6x6, [omega; v]
/// assert_eq!(j.shape(), (6, 6));
/// // The shipped spec runs on the code generated from it, too.
/// let t_gen = psm.fk_with(Engine::Generated, tip, &q)?;
/// assert!((t - t_gen).abs().max() < 1e-12);
/// // A wrong-length joint vector is an error, not a panic.
/// assert!(psm.fk(tip, &q[..5]).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Robot {
    model: Model,
    /// The runtime engine of every frame, in frame order.
    poe: Vec<PoeKinematics>,
    /// SHA-256 (hex) of the spec text, when the robot was loaded from text.
    spec_sha256: Option<String>,
}

impl Robot {
    /// Loads and validates a spec file (as `Model::from_file`: bounded read, errors with file,
    /// field, line and column).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Robot, SpecError> {
        let path = path.as_ref();
        let text = validate::read_spec(path)?;
        Robot::from_source(&text, &path.display().to_string())
    }

    /// Validates spec text; `file` names it in errors.
    pub fn from_source(source: &str, file: &str) -> Result<Robot, SpecError> {
        let mut robot = Robot::new(Model::from_source(source, file)?);
        robot.spec_sha256 = Some(sha256::hex(source.as_bytes()));
        Ok(robot)
    }

    /// A robot whose code is compiled into poekin, by its robot name (`psm`, `psm_classic`,
    /// `ecm`, `psm_si`, ...: [`generated::ALL`]), loaded from the spec text the code was
    /// generated from, so that [`Engine::Generated`] answers for it. Its file name in messages
    /// is the spec's path in the poekin repository.
    pub fn shipped(name: &str) -> Result<Robot, EvalError> {
        let c = generated::by_robot(name).ok_or_else(|| EvalError::NotCompiled {
            robot: name.to_string(),
            compiled: generated::ALL
                .iter()
                .map(|c| c.robot)
                .collect::<Vec<_>>()
                .join(", "),
        })?;
        // The shipped specs are validated by the tests that keep their generated code fresh.
        Robot::from_source(c.spec_text, c.spec_path)
            .map_err(|_| EvalError::Internal("a shipped spec does not load"))
    }

    /// Wraps a validated model. Without its spec text, [`Engine::Generated`] is unavailable.
    pub fn new(model: Model) -> Robot {
        let poe = model
            .frames
            .iter()
            .enumerate()
            .map(|(i, f)| PoeKinematics::of_frame(&model, i, f))
            .collect();
        Robot {
            model,
            poe,
            spec_sha256: None,
        }
    }

    /// SHA-256 (lower-case hex) of the spec text the robot was loaded from; `None` for a
    /// robot built from a [`Model`].
    pub fn spec_sha256(&self) -> Option<&str> {
        self.spec_sha256.as_deref()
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
            Engine::Poe => self.poe[frame].fk(q),
            Engine::Dh => eval::dh::fk(&self.model, self.dh_row(frame)?, q),
            Engine::Generated => self.generated(frame)?.fk(frame, q).ok_or(REFUSED)?,
        })
    }

    /// Pose of `frame` in the base frame (4×4, m), space form
    /// `exp([S_1]th_1)…exp([S_m]th_m) M`, by [`Engine::Poe`].
    pub fn fk(&self, frame: usize, q: &[f64]) -> Result<Matrix4<f64>, EvalError> {
        self.fk_with(Engine::Poe, frame, q)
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

    /// The same pose, body form `M exp([B_1]th_1)…exp([B_m]th_m)` with `B_i = Ad(M^-1) S_i`,
    /// by the model crate's reference evaluator over the raw screws (an independent
    /// computation of [`Robot::fk`]).
    pub fn fk_body(&self, frame: usize, q: &[f64]) -> Result<Matrix4<f64>, EvalError> {
        self.frame_checked(frame)?;
        self.check_q(q)?;
        Ok(eval::poe::fk_body(&self.model, frame, q))
    }

    /// Pose (4×4, base frame, m) and space Jacobian (6×n, `[omega; v]`) of `frame`, by the
    /// given engine.
    pub fn fk_jacobian_with(
        &self,
        engine: Engine,
        frame: usize,
        q: &[f64],
    ) -> Result<(Matrix4<f64>, Matrix6xX<f64>), EvalError> {
        self.frame_checked(frame)?;
        self.check_q(q)?;
        Ok(match engine {
            Engine::Poe => {
                let mut cols = vec![[0.0; 6]; self.dof()];
                let t = self.poe[frame].fk_jacobian(q, &mut cols);
                (t, Matrix6xX::from_fn(cols.len(), |i, c| cols[c][i]))
            }
            Engine::Dh => eval::dh::fk_jacobian_space(&self.model, self.dh_row(frame)?, q),
            Engine::Generated => self
                .generated(frame)?
                .fk_jacobian(frame, q)
                .ok_or(REFUSED)?,
        })
    }

    /// Jacobian of `frame` (see [`JacobianKind`] for frames and units), by the given engine.
    pub fn jacobian_with(
        &self,
        engine: Engine,
        kind: JacobianKind,
        frame: usize,
        q: &[f64],
    ) -> Result<Jacobian, EvalError> {
        if let (Engine::Generated, JacobianKind::Body) = (engine, kind) {
            // The generated code has its own body Jacobian.
            self.frame_checked(frame)?;
            self.check_q(q)?;
            let j = self
                .generated(frame)?
                .jacobian_body(frame, q)
                .ok_or(REFUSED)?;
            return Ok(to_dyn6(&j));
        }
        let (t, js) = self.fk_jacobian_with(engine, frame, q)?;
        Ok(match kind {
            JacobianKind::Space => to_dyn6(&js),
            JacobianKind::Body => to_dyn6(&space_to_body(&t, &js)),
            JacobianKind::Analytic => {
                let ja: Matrix3xX<f64> = space_to_analytic(&t, &js);
                Jacobian::from_iterator(3, ja.ncols(), ja.iter().copied())
            }
        })
    }

    /// Space Jacobian (6×n) of `frame`: maps qdot to `[omega_s; v_s]` in the base frame.
    pub fn jacobian_space(&self, frame: usize, q: &[f64]) -> Result<Matrix6xX<f64>, EvalError> {
        Ok(self.fk_jacobian_with(Engine::Poe, frame, q)?.1)
    }

    /// Body Jacobian (6×n) of `frame`: maps qdot to `[omega_b; v_b]` in `frame` itself.
    pub fn jacobian_body(&self, frame: usize, q: &[f64]) -> Result<Matrix6xX<f64>, EvalError> {
        let (t, js) = self.fk_jacobian_with(Engine::Poe, frame, q)?;
        Ok(space_to_body(&t, &js))
    }

    /// Analytic Jacobian (3×n): velocity (m/s) of the origin of `frame`, base coordinates.
    pub fn jacobian_analytic(&self, frame: usize, q: &[f64]) -> Result<Matrix3xX<f64>, EvalError> {
        let (t, js) = self.fk_jacobian_with(Engine::Poe, frame, q)?;
        Ok(space_to_analytic(&t, &js))
    }

    /// The runtime PoE engine of `frame`, borrowed (clone it to own it).
    pub fn poe(&self, frame: usize) -> Result<&PoeKinematics, EvalError> {
        self.frame_checked(frame)?;
        Ok(&self.poe[frame])
    }

    /// A [`Kinematics`] of `frame` by the engine `engine`, for IK and other solvers. Errors as
    /// for [`Robot::fk_with`]: no DH row for [`Engine::Dh`], no compiled-in code for
    /// [`Engine::Generated`] (see [`Robot::generated`]).
    pub fn kinematics(
        &self,
        engine: Engine,
        frame: usize,
    ) -> Result<Box<dyn Kinematics + Send + Sync>, EvalError> {
        self.frame_checked(frame)?;
        Ok(match engine {
            Engine::Poe => Box::new(self.poe[frame].clone()),
            Engine::Dh => {
                let row = self.dh_row(frame)?;
                Box::new(DhKinematics::new(&self.model, row).ok_or_else(|| {
                    EvalError::NoDh(format!(
                        "no DH row #{row} in the spec of {}",
                        self.model.robot
                    ))
                })?)
            }
            Engine::Generated => Box::new(GeneratedKinematics::of_checked(
                self.generated(frame)?,
                frame,
            )),
        })
    }

    /// The code compiled into poekin for this robot's frame `frame`: an error unless poekin
    /// has code for a robot of this name, generated from exactly the spec text this robot was
    /// loaded from (same SHA-256), with `frame` compiled in (the dVRK arms have one frame).
    pub fn generated(&self, frame: usize) -> Result<&'static Compiled, EvalError> {
        self.frame_checked(frame)?;
        let name = &self.model.robot;
        let c = generated::by_robot(name).ok_or_else(|| EvalError::NotCompiled {
            robot: name.clone(),
            compiled: generated::ALL
                .iter()
                .map(|c| c.robot)
                .collect::<Vec<_>>()
                .join(", "),
        })?;
        let sha = self
            .spec_sha256
            .as_deref()
            .ok_or_else(|| EvalError::NoSpecText {
                robot: name.clone(),
            })?;
        if sha != c.sha256 {
            return Err(EvalError::OtherSpec {
                file: self.model.file.clone(),
                sha256: sha.to_string(),
                robot: name.clone(),
                compiled: c.sha256.to_string(),
            });
        }
        if !c.has_frame(frame) {
            return Err(EvalError::FrameNotCompiled {
                robot: name.clone(),
                frame: self.model.frames[frame].name.clone(),
                compiled: c.frames.join(", "),
            });
        }
        Ok(c)
    }
}

/// The generated functions return `None` only for a frame index or q length they do not
/// have, which the checks before every call rule out.
const REFUSED: EvalError = EvalError::Internal("generated code refused a checked query");

fn to_dyn6(j: &Matrix6xX<f64>) -> Jacobian {
    Jacobian::from_iterator(6, j.ncols(), j.iter().copied())
}
