//! The whole paper suite (four tests, hardware profile, physics twin) in release: target ≤ 10 s wall.
use criterion::{criterion_group, criterion_main, Criterion};
use lsms_control::{Controller, Gains};
use lsms_twin::profile::{nominal_model, twin_options, ProfileKind, HARDWARE_EPSILON};
use lsms_twin::runner::{fly, LoopOptions, TwinPlant};
use lsms_twin::suite::SuiteTest;
use lsms_twin::CraneModel;
use std::hint::black_box;

fn whole_suite(c: &mut Criterion) {
    let model = CraneModel::from_file(lsms_twin::default_urdf_path()).unwrap();
    let ctl = Controller::new(
        nominal_model(&model, HARDWARE_EPSILON).unwrap(),
        Gains::PAPER,
    );
    let trajs: Vec<_> = SuiteTest::ALL
        .iter()
        .map(|t| t.trajectory(1.0, &model.envelope, &model.limits).unwrap())
        .collect();
    let mut g = c.benchmark_group("suite");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(60));
    g.bench_function("hardware_all_four_tests", |b| {
        b.iter(|| {
            for traj in &trajs {
                let opts = twin_options(ProfileKind::Hardware, traj.sample(0.0).theta);
                let mut plant = TwinPlant::new(&model, opts).unwrap();
                let run = fly(&mut plant, &ctl, traj, &LoopOptions::default(), &mut ());
                black_box(run.ticks.len());
            }
        })
    });
    g.finish();
}

criterion_group!(benches, whole_suite);
criterion_main!(benches);
