//! Shared test support: the independent reference vectors, a seeded RNG, comparisons.
#![allow(dead_code)]

use std::path::PathBuf;

use nalgebra::{DMatrix, Matrix4};
use poekin::Robot;
use serde_json::Value;

/// The repository root: the manifest directory of the library's suite, the parent of the
/// CLI's (`cli/tests/suite` shares this module).
pub fn root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if manifest.join("psm-spec").is_dir() {
        manifest
    } else {
        manifest.join("..")
    }
}

/// Moves this test process into the repository root (once; every test of the CLI's suite
/// calls it first): the CLI's tests run with `cli/` as their working directory, and they name
/// specs and fixtures relative to the root, in process and in the binary's arguments alike.
pub fn at_root() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| std::env::set_current_dir(root()).expect("the repository root"));
}

/// `tests/reference/` in this repository: the independent vectors (see its README).
pub fn reference_dir() -> PathBuf {
    root().join("tests/reference")
}

/// Loads a reference JSON file; a missing or unreadable file fails the test with its path.
pub fn load_reference(name: &str) -> Vec<Value> {
    let path = reference_dir().join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "reference vectors {} not readable ({e}): they are part of the repository \
             (tests/reference/README.md says where they come from); restore the file from git",
            path.display()
        )
    });
    serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("reference vectors {}: not valid JSON: {e}", path.display()))
}

pub fn spec_path(name: &str) -> PathBuf {
    root().join(name)
}

pub fn robot(name: &str) -> Robot {
    Robot::from_file(spec_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

pub fn vec_f64(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

pub fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().expect("rows").iter().map(vec_f64).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

pub fn max_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape(), "shape mismatch");
    (a - b).abs().max()
}

pub fn dyn4(t: &Matrix4<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(4, 4, |i, j| t[(i, j)])
}

/// Seeded configurations for tests, on the library's one generator (`poekin::sample::SplitMix64`).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        let mut g = poekin::sample::SplitMix64(self.0);
        let x = g.next_u64();
        self.0 = g.0;
        x
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub fn q_within_limits(&mut self, robot: &Robot) -> Vec<f64> {
        robot
            .model()
            .joints
            .iter()
            .map(|j| self.uniform(j.lower, j.upper))
            .collect()
    }
}

/// The name in `psm-spec/psm.toml` of a frame of Wang's tree as the reference files name it.
pub fn wang_frame_in_psm_toml(name: &str) -> &str {
    match name {
        "TOOL" => "tool",
        "L_6" => "jaw1",
        "L_7" => "jaw2",
        other => other,
    }
}
