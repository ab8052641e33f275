//! Exporters: a validated model written in other robot description formats.

pub mod urdf;
