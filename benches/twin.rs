//! Benchmarks of the physics twin: one step with both cables taut over D, F, H, I and no joint limit
//! within reach, at 2 kHz (target ≤ 5 µs median) and at 400 Hz on the direct multibody path (target
//! ≤ 1.4 µs) and on Rapier's whole pipeline (the reference of the ratio), and a 20 s
//! quasi-static sweep of shoulder and elbow under the paper's controller (target ≥ 200× real time,
//! i.e. ≤ 100 ms per run) at the validation sweep's rate `QUASI_STATIC_HZ` (1 kHz), and, for
//! comparison, at the twin's default 2 kHz.

use criterion::{criterion_group, criterion_main, Criterion};
use lsms_control::{Controller, Gains};
use lsms_model::{default_urdf_path, CraneModel};
use lsms_sim::validate::QUASI_STATIC_HZ;
use lsms_twin::twin::{Twin, TwinModel, TwinOptions};
use lsms_twin::Stepper;
use std::hint::black_box;

/// A twin at rest with D, F, H, I all carrying a cable, stepped with alternating small spool
/// commands so that the pose stays put over millions of steps.
fn bench_step(c: &mut Criterion, name: &str, opts: TwinOptions) {
    let model = CraneModel::from_file(default_urdf_path()).expect("URDF");
    let mut twin = Twin::new(
        &model,
        TwinOptions {
            initial_theta: [0.0, -0.5, -0.6],
            ..opts
        },
    )
    .expect("twin");
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            let w = if k & 1024 == 0 { 0.5 } else { -0.5 };
            twin.step(black_box(&[0.0, w, w])).expect("step");
        })
    });
}

fn step(c: &mut Criterion) {
    bench_step(c, "twin_step_both_cables", TwinOptions::default());
    let at_400 = TwinOptions {
        physics_hz: 400.0,
        ..TwinOptions::default()
    };
    bench_step(c, "twin_step_400hz_direct", at_400);
    bench_step(
        c,
        "twin_step_400hz_rapier_pipeline",
        TwinOptions {
            stepper: Stepper::RapierPipeline,
            ..at_400
        },
    );
}

/// 20 s of the paper's controller sweeping shoulder 0° → −35° and elbow −10° → −40° (across θ1*
/// and the elbow's H transition, both cables taut) at `hz` physics rate.
fn sweep_run(model: &CraneModel, ctrl: &Controller, hz: f64) -> [f64; 3] {
    let from = [0.0, 0.0f64.to_radians(), (-10.0f64).to_radians()];
    let to = [0.0, (-35.0f64).to_radians(), (-40.0f64).to_radians()];
    let mut twin = Twin::new(
        model,
        TwinOptions {
            physics_hz: hz,
            initial_theta: from,
            ..TwinOptions::default()
        },
    )
    .expect("twin");
    let dt = twin.dt();
    let n = (20.0 / dt).round() as usize;
    let sub = ((hz / 400.0).round() as usize).max(1);
    let mut w = [0.0; 3];
    for i in 0..n {
        let t = i as f64 * dt;
        if i % sub == 0 {
            let rate = [0, 1, 2].map(|j| (to[j] - from[j]) / 20.0);
            let th = [0, 1, 2].map(|j| from[j] + rate[j] * t);
            w = ctrl.command(&twin.state().theta_sensed, &th, &rate).omega_c;
        }
        twin.step(&w).expect("step");
    }
    twin.state().theta
}

fn sweep(c: &mut Criterion) {
    let model = CraneModel::from_file(default_urdf_path()).expect("URDF");
    let ctrl = Controller::new(model.analytic(), Gains::PAPER);
    c.bench_function("twin_sweep_20s_quasi_static", |b| {
        b.iter(|| black_box(sweep_run(&model, &ctrl, QUASI_STATIC_HZ)))
    });
    let default_hz = TwinOptions::default().physics_hz;
    c.bench_function("twin_sweep_20s_quasi_static_2khz", |b| {
        b.iter(|| black_box(sweep_run(&model, &ctrl, default_hz)))
    });
}

/// The cost of a run's data: a fresh `TwinData` from a shared `TwinModel` (a clone of its template)
/// against building the model (Rapier world, cable rigs, static placement) from a loaded URDF.
fn model_and_data(c: &mut Criterion) {
    let crane = CraneModel::from_file(default_urdf_path()).expect("URDF");
    let opts = TwinOptions::default();
    let model = TwinModel::new(&crane, opts).expect("model");
    c.bench_function("twin_make_data", |b| {
        b.iter(|| black_box(model.make_data()))
    });
    c.bench_function("twin_model_new", |b| {
        b.iter(|| black_box(TwinModel::new(&crane, opts).expect("model")))
    });
    let text = std::fs::read_to_string(default_urdf_path()).expect("URDF text");
    c.bench_function("crane_model_from_urdf", |b| {
        b.iter(|| black_box(CraneModel::from_urdf_str(&text).expect("URDF")))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = step, sweep, model_and_data
}
criterion_main!(benches);
