//! Reading `poekin identify --json` output in tests (no simulator: see `identify_support` for
//! the synthetic data).

/// Validation relative RMS error per method (report order) and joint of a parsed
/// `poekin identify --json` report; panics (fails the test) on a method without validation.
pub fn validation_errors(report: &serde_json::Value) -> Vec<Vec<f64>> {
    report["methods"]
        .as_array()
        .expect("\"methods\" is an array")
        .iter()
        .map(|m| {
            m["validation_rms"]
                .as_array()
                .unwrap_or_else(|| panic!("method {} has no validation_rms", m["method"]))
                .iter()
                .map(|x| x.as_f64().expect("validation_rms entries are numbers"))
                .collect()
        })
        .collect()
}
