//! Importers: specs from other robot description formats.

pub mod dvrk;
