//! Benchmarks of the Monte Carlo study (issue 13): the set-up of one run (draw, dispersed crane, its
//! twin: every run has a crane of its own, so it builds a model, not only a data), one whole run of
//! the all-joints test (180 s simulated) on the hardware twin, and the study's throughput on 1 and
//! 2 threads over 8 such runs (runs per minute = 8 × 60 / median seconds).

use criterion::{criterion_group, criterion_main, Criterion};
use lsms_model::{default_urdf_path, CraneModel};
use lsms_montecarlo::{run_many, Dispersions, Study, StudyReference};
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::TwinPlant;
use lsms_twin::TwinOptions;
use std::hint::black_box;

fn study(runs: u64) -> Study {
    let crane = CraneModel::from_file(default_urdf_path()).expect("URDF");
    let traj = SuiteTest::All
        .trajectory(1.0, &crane.envelope, &crane.limits)
        .expect("trajectory");
    Study::new(
        crane,
        traj,
        StudyReference::Test {
            test: SuiteTest::All,
            time_scale: 1.0,
        },
        Dispersions::default(),
        1,
        runs,
        lsms_model::belief::CableGeometry::Point,
        false,
    )
    .expect("study")
}

fn setup(c: &mut Criterion) {
    let s = study(1_000_000);
    let mut k = 0;
    c.bench_function("montecarlo_run_setup", |b| {
        b.iter(|| {
            k += 1;
            let crane = s.crane_of(black_box(k)).expect("crane");
            black_box(TwinPlant::new(&crane, TwinOptions::default()).expect("twin"));
        })
    });
}

fn runs(c: &mut Criterion) {
    let s = study(8);
    let mut g = c.benchmark_group("montecarlo_all_test");
    g.sample_size(10);
    g.bench_function("one_run_180s", |b| {
        b.iter(|| black_box(s.row(black_box(3))))
    });
    for jobs in [1, 2] {
        g.bench_function(format!("eight_runs_{jobs}_jobs"), |b| {
            b.iter(|| black_box(run_many(&s, 0..8, jobs, &|_| {}).expect("runs")))
        });
    }
    g.finish();
}

criterion_group!(benches, setup, runs);
criterion_main!(benches);
