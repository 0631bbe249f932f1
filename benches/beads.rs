//! Benchmark of the bead-chain twin (issue 6 §5): one 2 kHz step at the default N, held at a pose
//! where D, F and I carry their cables. Target: ≥ 5× real time, i.e. ≤ 100 µs per step. And one
//! step of prescribed motion (issue 15's kinematic validation), the crane swinging slowly about the
//! same pose; the whole `lsms validate --cable beads` is 176 000 such steps (target ≤ 10 min, i.e.
//! ≤ 3.4 ms per step).

use criterion::{criterion_group, criterion_main, Criterion};
use lsms_model::{default_urdf_path, CraneModel};
use lsms_twin::beads::{BeadOptions, BeadTwin};
use lsms_twin::twin::TwinOptions;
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

fn prescribed_step(c: &mut Criterion) {
    let model = CraneModel::from_file(default_urdf_path()).expect("URDF");
    let pose = [0.0, 0.3, -0.5];
    let opts = TwinOptions {
        ea_scale: 100.0,
        initial_theta: pose,
        ..TwinOptions::default()
    };
    let tension = lsms_twin::Twin::new(&model, opts)
        .expect("twin")
        .state()
        .tension;
    let mut bt = BeadTwin::prescribed(&model, opts, BeadOptions::kinematic(), [0.3, 0.3], tension)
        .expect("bead twin");
    let mut k = 0u64;
    c.bench_function("beads_prescribed_step_default_n", |b| {
        b.iter(|| {
            k += 1;
            // ±1° at 0.05 Hz: the sweep's pace.
            let a = 1f64.to_radians() * (k as f64 * 5.0e-5 * std::f64::consts::TAU).sin();
            let th = [0.0, pose[1] + a, pose[2] + a];
            bt.drive(black_box(&th), &tension).expect("step");
        })
    });
}

criterion_group!(benches, step, prescribed_step);
criterion_main!(benches);
