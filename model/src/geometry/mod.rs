//! The one geometry module of poekin: SE(3) and SO(3) exponentials, logarithms, adjoints and
//! roll-pitch-yaw angles, on nalgebra types.
//!
//! Conventions: twists are `[omega; v]` (angular first, Lynch & Park); poses are homogeneous
//! 4x4 matrices in metres; angles are radians.

pub mod rpy;
pub mod se3;
pub mod so3;
