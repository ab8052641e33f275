//! Criterion benchmark of the IK methods on a small fixed set of reachable targets (FK of
//! seeded random configurations within the limits), runtime evaluator, both PSM specs.
//! The full statistics (10 000 targets, success rates) come from `poekin bench-ik`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use poekin::Kinematics;
use poekin::Robot;
use poekin::ik::{DlsOptions, Ik, Method, SplitMix64};

fn targets(ik: &Ik<poekin::kinematics::PoeKinematics>, n: usize) -> Vec<nalgebra::Matrix4<f64>> {
    let k = ik.kinematics();
    let mut rng = SplitMix64(42);
    let mut q = vec![0.0; k.dof()];
    (0..n)
        .map(|_| {
            rng.fill_within(k.lower(), k.upper(), &mut q);
            k.fk(&q)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    for (spec, name) in [
        ("psm-spec/psm-classic.toml", "classic"),
        ("psm-spec/psm.toml", "wang"),
    ] {
        let robot = Robot::from_file(spec).expect("spec");
        let frame = robot.frame(None).expect("frame");
        let mut ik = Ik::for_robot(&robot, frame).expect("ik");
        let ts = targets(&ik, 64);
        let methods = [
            ("closed_form", Method::ClosedForm),
            ("dls", Method::dls()),
            (
                "dls_closed_form_seed",
                Method::Dls(DlsOptions {
                    closed_form_seed: true,
                    ..DlsOptions::default()
                }),
            ),
            ("dvrk_config", Method::Dls(DlsOptions::dvrk())),
            ("gd", Method::gd()),
        ];
        let mut group = c.benchmark_group(format!("ik_{name}"));
        group.sample_size(10);
        for (label, method) in &methods {
            // One iteration = the whole set of 64 targets.
            group.bench_function(*label, |b| {
                b.iter(|| {
                    for t in &ts {
                        black_box(ik.solve(method, black_box(t), None).expect("valid target"));
                    }
                })
            });
        }
        group.finish();
        let mut k = vec![[0.0; 6]; robot.dof()];
        let q = vec![0.1; robot.dof()];
        c.bench_function(&format!("fk_jacobian_{name}"), |b| {
            b.iter(|| black_box(ik.kinematics().fk_jacobian(black_box(&q), &mut k)))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
