//! The whole paper suite (four tests, 600 simulated seconds, hardware profile, physics twin) in
//! release, through the library's `run_suite`, at the default physics rate (`PLANT_HZ`, 400 Hz)
//! and at 1200 Hz (the default before the waist and motor treatments of docs/physics_rate.md):
//! target ≤ 0.75 s wall (≥ 800× real time).
use criterion::{criterion_group, criterion_main, Criterion};
use lsms_control::{Controller, Gains};
use lsms_model::belief::{nominal_model, HARDWARE_EPSILON};
use lsms_model::CraneModel;
use lsms_sim::spec::Scenario;
use lsms_sim::suite::{run_suite, NoHooks, SuiteOptions};
use std::hint::black_box;

fn whole_suite(c: &mut Criterion) {
    let model = CraneModel::from_file(lsms_model::default_urdf_path()).unwrap();
    let mut ctl = Controller::new(
        nominal_model(&model, HARDWARE_EPSILON).unwrap(),
        Gains::PAPER,
    );
    let opts = SuiteOptions::default();
    let mut g = c.benchmark_group("suite");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(60));
    g.bench_function("hardware_all_four_tests", |b| {
        b.iter(|| {
            let r = run_suite(&model, &opts, &mut ctl, &mut NoHooks::default()).unwrap();
            black_box(r.tests.len());
        })
    });
    let at_1200 = SuiteOptions {
        scenario: Scenario::new(35.0, lsms_twin::twin::LUNAR_GRAVITY, Some(1200.0)).unwrap(),
        ..SuiteOptions::default()
    };
    g.bench_function("hardware_all_four_tests_1200hz", |b| {
        b.iter(|| {
            let r = run_suite(&model, &at_1200, &mut ctl, &mut NoHooks::default()).unwrap();
            black_box(r.tests.len());
        })
    });
    g.finish();
}

criterion_group!(benches, whole_suite);
criterion_main!(benches);
