//! Benchmark of the bead-chain twin (issue 6 §5): one 2 kHz step at the default N, held at a pose
//! where D, F and I carry their cables. Target: ≥ 5× real time, i.e. ≤ 100 µs per step.

use criterion::{criterion_group, criterion_main, Criterion};
use lsms_twin::beads::{BeadOptions, BeadTwin};
use lsms_twin::twin::TwinOptions;
use lsms_twin::{default_urdf_path, CraneModel};
use std::hint::black_box;

fn step(c: &mut Criterion) {
    let model = CraneModel::from_file(default_urdf_path()).expect("URDF");
    let mut bt = BeadTwin::new(
        &model,
        TwinOptions {
            ea_scale: 100.0,
            initial_theta: [0.0, 0.3, -0.5],
            ..TwinOptions::default()
        },
        BeadOptions::default(),
    )
    .expect("bead twin");
    let mut k = 0u64;
    c.bench_function("beads_step_default_n", |b| {
        b.iter(|| {
            k += 1;
            let w = if k & 1024 == 0 { 0.5 } else { -0.5 };
            bt.step(black_box(&[0.0, w, w])).expect("step");
        })
    });
}

criterion_group!(benches, step);
criterion_main!(benches);
