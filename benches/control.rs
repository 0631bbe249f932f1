//! One evaluation of the control law, Eq. (23), (24), (27), on the built-in LSMS-L35: with the
//! paper's point pulleys (target ≤ 100 ns) and with the sheave model of the URDF's 20 mm pulleys
//! (target ≤ 150 ns); the augmented laws (L1, integral; target ≤ 300 ns); and one tick (predict and
//! update) of the joint-state estimators (UKF target ≤ 3 µs).
use criterion::{criterion_group, criterion_main, Criterion};
use lsms_control::estimator::{
    ConfigPolicy, Estimator, Imm, ImmParams, NoiseModel, RateModel, SigmaParams, Ukf,
};
use lsms_control::{
    ControlLaw, Controller, Gains, IntegralAugmented, IntegralParams, L1Augmented, L1Params,
    Readings,
};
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

/// Time one `command` of an augmented law over the same sweep, with the readings' clock advancing
/// at 400 Hz (so the adaptation and the integrator run every call).
fn bench_augmented(c: &mut Criterion, name: &str, law: &mut dyn ControlLaw) {
    let mut k = 0u32;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let x = (k % 1000) as f64 * 1e-3;
            let r = Readings {
                t: k as f64 / 400.0,
                theta: [0.1 * x, -0.6 + 1.2 * x, -0.7 + 1.4 * x],
                omega: [0.0; 3],
                tension: [400.0, 250.0],
            };
            let out = law.command(
                black_box(&r),
                black_box(&[0.0, 0.0, 0.0]),
                black_box(&[0.01, 0.02, -0.02]),
            );
            black_box(out)
        })
    });
}

fn augmented_laws(c: &mut Criterion) {
    let crane = CraneModel::from_file(lsms_model::default_urdf_path()).unwrap();
    let ctl = Controller::new(crane.analytic(), Gains::PAPER);
    let limits = Some(crane.motor_max_speeds());
    let mut l1 = L1Augmented::new(
        ctl,
        L1Params {
            motor_limits: limits,
            ..L1Params::default()
        },
    )
    .unwrap();
    bench_augmented(c, "control_law_l1", &mut l1);
    let mut integral = IntegralAugmented::new(
        ctl,
        IntegralParams {
            motor_limits: limits,
            ..IntegralParams::default()
        },
    )
    .unwrap();
    bench_augmented(c, "control_law_integral", &mut integral);
}

/// Time one estimator tick (predict over 2.5 ms, update with an encoder sample) while the crane
/// moves through the configurations.
fn bench_estimator(c: &mut Criterion, name: &str, f: &mut dyn Estimator) {
    let mut k = 0u32;
    f.reset(&[0.0, -0.6, -0.7], &[1e-4; 3]);
    c.bench_function(name, |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let x = (k % 4000) as f64 / 4000.0;
            let z = [0.1 * x, -0.6 + 1.2 * x, -0.7 + 1.4 * x];
            f.predict(black_box(&[0.1, 2.0, -3.0]), 1.0 / 400.0);
            f.update_joints(black_box(&z));
            black_box(f.estimate())
        })
    });
}

fn estimators(c: &mut Criterion) {
    let crane = CraneModel::from_file(lsms_model::default_urdf_path()).unwrap();
    let rates = RateModel::new(crane.analytic(), lsms_control::Cables::Point);
    let sz = 0.005f64.to_radians();
    let noise = NoiseModel {
        encoder_std: [sz; 3],
        input_std: [0.01, 0.1, 0.1],
        rate_psd: [sz * sz * 0.0025 / 1e-4; 3],
    };
    let mut ukf = Ukf::new(
        rates,
        noise,
        SigmaParams::DEFAULT,
        ConfigPolicy::PerSigmaPoint,
    )
    .unwrap();
    bench_estimator(c, "estimator_ukf_tick", &mut ukf);
    let mut imm = Imm::new(rates, noise, SigmaParams::DEFAULT, ImmParams::DEFAULT).unwrap();
    bench_estimator(c, "estimator_hybrid_tick", &mut imm);
}

criterion_group!(benches, control_law, augmented_laws, estimators);
criterion_main!(benches);
