//! The kinematics core: the [`Kinematics`] trait (FK and space Jacobian of one frame, with the
//! joint limits) that IK and every other consumer of kinematics sits on, its three engines and
//! [`Robot`], which evaluates any frame of a validated model by any of them.
//!
//! - [`PoeKinematics`] ([`Engine::Poe`]): the runtime product of exponentials over the folded
//!   chain of a frame (the same chain the generator emits), allocation-free per call. It serves
//!   every spec, including ones loaded at run time.
//! - [`DhKinematics`] ([`Engine::Dh`]): the spec's DH table, row by row.
//! - [`GeneratedKinematics`] ([`Engine::Generated`]): the straight-line code generated at build
//!   time for the specs compiled into poekin ([`crate::generated`]).
//!
//! The raw-screw reference evaluators that all three are tested against live in the model
//! crate (`poekin_model::eval`).
//!
//! Conventions: poses 4×4 in the base frame, m and rad; Jacobian columns are twists
//! `[omega; v]` per unit joint velocity (rad/s or m/s).

mod dh;
mod generated;
pub mod jacobian;
mod poe;
mod robot;

use nalgebra::Matrix4;

pub use dh::DhKinematics;
pub use generated::GeneratedKinematics;
pub use poe::PoeKinematics;
pub use robot::{Jacobian, JacobianKind, Robot};

/// Which engine evaluates a query (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Engine {
    /// The runtime product of exponentials ([`PoeKinematics`]); every spec.
    Poe,
    /// The DH table ([`DhKinematics`]); specs with a `[dh]` table, frames with a DH row.
    Dh,
    /// The code generated at build time ([`GeneratedKinematics`]); the specs compiled into
    /// poekin, loaded from exactly the text the code was generated from.
    Generated,
}

impl Engine {
    /// Every engine, in the order above.
    pub const ALL: [Engine; 3] = [Engine::Poe, Engine::Dh, Engine::Generated];

    /// Short lower-case name: `poe`, `dh`, `generated`.
    pub fn as_str(self) -> &'static str {
        match self {
            Engine::Poe => "poe",
            Engine::Dh => "dh",
            Engine::Generated => "generated",
        }
    }
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// FK and space Jacobian of one output frame, with joint limits: what every solver needs.
///
/// Implementations must not allocate in [`Kinematics::fk`] / [`Kinematics::fk_jacobian`]
/// (the solvers call them every iteration) and must accept any finite q of length `dof()`.
pub trait Kinematics {
    /// Number of joints (length of q).
    fn dof(&self) -> usize;
    /// Lower joint limits (rad or m), length `dof()`.
    fn lower(&self) -> &[f64];
    /// Upper joint limits (rad or m), length `dof()`.
    fn upper(&self) -> &[f64];
    /// Pose of the frame in the base frame (4x4 homogeneous, translation in m) at joint values
    /// `q` (rad or m, length `dof()`).
    fn fk(&self, q: &[f64]) -> Matrix4<f64>;
    /// Pose of the frame (base frame, m), and the space Jacobian written column by column into
    /// `j_space`: `dof()` columns, each the twist `[omega; v]` in the base frame per unit of
    /// that joint's velocity (rad/s or m/s), overwritten.
    fn fk_jacobian(&self, q: &[f64], j_space: &mut [[f64; 6]]) -> Matrix4<f64>;
    /// Whether this is build-time generated code (for reports).
    fn is_generated(&self) -> bool {
        false
    }
}

impl<K: Kinematics + ?Sized> Kinematics for &K {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn lower(&self) -> &[f64] {
        (**self).lower()
    }
    fn upper(&self) -> &[f64] {
        (**self).upper()
    }
    fn fk(&self, q: &[f64]) -> Matrix4<f64> {
        (**self).fk(q)
    }
    fn fk_jacobian(&self, q: &[f64], j_space: &mut [[f64; 6]]) -> Matrix4<f64> {
        (**self).fk_jacobian(q, j_space)
    }
    fn is_generated(&self) -> bool {
        (**self).is_generated()
    }
}

impl<K: Kinematics + ?Sized> Kinematics for Box<K> {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn lower(&self) -> &[f64] {
        (**self).lower()
    }
    fn upper(&self) -> &[f64] {
        (**self).upper()
    }
    fn fk(&self, q: &[f64]) -> Matrix4<f64> {
        (**self).fk(q)
    }
    fn fk_jacobian(&self, q: &[f64], j_space: &mut [[f64; 6]]) -> Matrix4<f64> {
        (**self).fk_jacobian(q, j_space)
    }
    fn is_generated(&self) -> bool {
        (**self).is_generated()
    }
}

/// The pose a kinematics returns for a joint vector or Jacobian buffer of the wrong length (a
/// caller bug the solvers never commit): all NaN, so that it fails every tolerance instead of
/// panicking.
pub(crate) fn nan_pose() -> Matrix4<f64> {
    Matrix4::from_element(f64::NAN)
}
