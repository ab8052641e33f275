//! [`GeneratedKinematics`]: the [`Kinematics`] of a frame through the code generated at build
//! time (the fast path of every solver), for the specs compiled into poekin.

use nalgebra::Matrix4;

use super::{Kinematics, nan_pose};
use crate::generated::Compiled;

/// One frame of a compiled-in robot. Evaluation is the straight-line generated
/// `fk_<frame>` / `fk_jacobian_<frame>`; no allocation per call. A q or Jacobian buffer of
/// the wrong length evaluates to an all-NaN pose.
#[derive(Debug, Clone, Copy)]
pub struct GeneratedKinematics {
    compiled: &'static Compiled,
    frame: usize,
}

impl GeneratedKinematics {
    /// Frame `frame` (an index of the model's frame order), or `None` if its code is not
    /// compiled in. [`crate::Robot::kinematics`] also checks that the spec is the one the code
    /// was generated from.
    pub fn new(compiled: &'static Compiled, frame: usize) -> Option<GeneratedKinematics> {
        compiled
            .has_frame(frame)
            .then_some(GeneratedKinematics { compiled, frame })
    }

    /// A frame that [`crate::Robot::generated`] found compiled in.
    pub(crate) fn of_checked(compiled: &'static Compiled, frame: usize) -> GeneratedKinematics {
        debug_assert!(compiled.has_frame(frame));
        GeneratedKinematics { compiled, frame }
    }

    /// The compiled-in robot.
    pub fn compiled(&self) -> &'static Compiled {
        self.compiled
    }

    /// The frame's index in the model.
    pub fn frame(&self) -> usize {
        self.frame
    }
}

impl Kinematics for GeneratedKinematics {
    fn dof(&self) -> usize {
        self.compiled.dof
    }
    fn lower(&self) -> &[f64] {
        self.compiled.lower
    }
    fn upper(&self) -> &[f64] {
        self.compiled.upper
    }
    fn fk(&self, q: &[f64]) -> Matrix4<f64> {
        self.compiled.fk(self.frame, q).unwrap_or_else(nan_pose)
    }
    fn fk_jacobian(&self, q: &[f64], j_space: &mut [[f64; 6]]) -> Matrix4<f64> {
        self.compiled
            .fk_jacobian_into(self.frame, q, j_space)
            .unwrap_or_else(nan_pose)
    }
    fn is_generated(&self) -> bool {
        true
    }
}
