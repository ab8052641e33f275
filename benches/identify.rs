//! The whole identification of a 30 s, 200 Hz PSM trajectory (synthetic, dVRK CSV format):
//! read the CSV, filter and differentiate, stack the regressor, OLS, WLS and the consistent
//! fit, validation on a second 30 s trajectory. Target: under 10 s on one core.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use poekin::dynamics::DynamicModel;
use poekin::identify::{
    ColumnMap, Method, Options, Preprocess, default_bounds, identify, parse_csv,
};

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "../tests/identify_support/mod.rs"]
mod identify_support;

use identify_support::*;

fn bench(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("psm-spec/psm-dynamics.toml");
    let robot = poekin::Robot::from_file(&path).unwrap();
    let d = DynamicModel::new(robot.model()).unwrap();
    let joints: Vec<String> = robot
        .model()
        .joints
        .iter()
        .map(|j| j.name.clone())
        .collect();
    let csv: Vec<String> = [2019, 5]
        .iter()
        .map(|&s| {
            dvrk_csv(
                &simulate(&d, &Excitation::new(&d, s, 0.4), 30.0),
                0.02,
                0.0,
                s + 1,
            )
        })
        .collect();
    let options = Options {
        preprocess: Preprocess::default(),
        map_measured: true,
        methods: vec![Method::Ols, Method::Wls, Method::Consistent],
        bounds: default_bounds(&d),
        tolerance: 1e-9,
        regularization: 1e-6,
        base_samples: 300,
        base_seed: 1,
        validation_window: None,
    };
    let map = ColumnMap::dvrk(7);
    let mut g = c.benchmark_group("identify");
    g.sample_size(10);
    g.bench_function("psm_30s_200Hz_ols_wls_consistent_validated", |b| {
        b.iter(|| {
            let train = parse_csv("train.csv", csv[0].as_bytes(), &map, RATE).unwrap();
            let val = parse_csv("validate.csv", csv[1].as_bytes(), &map, RATE).unwrap();
            black_box(identify(&d, &joints, &train, Some(&val), &options).unwrap())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
