//! One evaluation of the control law, Eq. (23), (24), (27), on the built-in LSMS-L35.
use criterion::{criterion_group, criterion_main, Criterion};
use lsms_control::{Controller, Gains};
use lsms_twin::CraneModel;
use std::hint::black_box;

fn control_law(c: &mut Criterion) {
    let model = CraneModel::from_file(lsms_twin::default_urdf_path())
        .unwrap()
        .analytic();
    let ctl = Controller::new(model, Gains::PAPER);
    let mut k = 0u32;
    c.bench_function("control_law", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let x = (k % 1000) as f64 * 1e-3;
            let theta = [0.1 * x, -0.6 + 1.2 * x, -0.7 + 1.4 * x];
            let out = ctl.command(
                black_box(&theta),
                black_box(&[0.0, 0.0, 0.0]),
                black_box(&[0.01, 0.02, -0.02]),
            );
            black_box(out)
        })
    });
}

/// The same law with the sheave model of the URDF's pulley radii (target ≤ 150 ns).
fn control_law_sheave(c: &mut Criterion) {
    let crane = CraneModel::from_file(lsms_twin::default_urdf_path()).unwrap();
    let ctl = Controller::with_sheaves(crane.analytic(), crane.sheave(None).unwrap(), Gains::PAPER);
    let mut k = 0u32;
    c.bench_function("control_law_sheave", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let x = (k % 1000) as f64 * 1e-3;
            let theta = [0.1 * x, -0.6 + 1.2 * x, -0.7 + 1.4 * x];
            let out = ctl.command(
                black_box(&theta),
                black_box(&[0.0, 0.0, 0.0]),
                black_box(&[0.01, 0.02, -0.02]),
            );
            black_box(out)
        })
    });
}

criterion_group!(benches, control_law, control_law_sheave);
criterion_main!(benches);
