//! One evaluation of the control law, Eq. (23), (24), (27), on the built-in LSMS-L35: with the
//! paper's point pulleys (target ≤ 100 ns) and with the sheave model of the URDF's 20 mm pulleys
//! (target ≤ 150 ns).
use criterion::{criterion_group, criterion_main, Criterion};
use lsms_control::{Controller, Gains};
use lsms_model::CraneModel;
use std::hint::black_box;

/// Time `ctl.command` over a sweep of poses across every configuration.
fn bench_law(c: &mut Criterion, name: &str, ctl: Controller) {
    let mut k = 0u32;
    c.bench_function(name, |b| {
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

fn control_law(c: &mut Criterion) {
    let crane = CraneModel::from_file(lsms_model::default_urdf_path()).unwrap();
    let point = Controller::new(crane.analytic(), Gains::PAPER);
    bench_law(c, "control_law", point);
    let sheave =
        Controller::with_sheaves(crane.analytic(), crane.sheave(None).unwrap(), Gains::PAPER);
    bench_law(c, "control_law_sheave", sheave);
}

criterion_group!(benches, control_law);
criterion_main!(benches);
