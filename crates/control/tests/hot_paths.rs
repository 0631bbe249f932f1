//! The control step is allocation-free: one tick of each estimator (predict, update, estimate) and
//! of each law (the paper's, L1, integral) performs no heap allocation, counted by a global
//! allocator over thousands of ticks of a move through the spreader switches.
mod common;

use common::model;
use lsms_control::estimator::{
    ConfigPolicy, Estimator, Imm, ImmParams, NoiseModel, RateModel, SigmaParams, Ukf,
};
use lsms_control::{
    Cables, ControlLaw, Controller, Gains, IntegralAugmented, IntegralParams, L1Augmented,
    L1Params, Readings,
};
#[path = "common/counting.rs"]
mod counting;
use counting::allocations;

const DT: f64 = 1.0 / 400.0;
const TICKS: usize = 8000;

/// A pose sweeping the shoulder and the elbow across their switches (θ1* −26°, θ2* 39°, θ2** −31°
/// on the reference crane) over the 20 s of the ticks.
fn pose(k: usize) -> [f64; 3] {
    let t = k as f64 * DT;
    let s = (std::f64::consts::TAU * t / 20.0).sin();
    [0.2 * s, -0.56 * s, 0.85 * s]
}

#[test]
fn an_estimator_tick_does_not_allocate() {
    let noise = NoiseModel {
        encoder_std: [1e-4; 3],
        input_std: [0.05; 3],
        rate_psd: [1e-8; 3],
    };
    let rates = || RateModel::new(model(), Cables::Point);
    let mut filters: Vec<Box<dyn Estimator>> = vec![
        Box::new(
            Ukf::new(
                rates(),
                noise,
                SigmaParams::DEFAULT,
                ConfigPolicy::PerSigmaPoint,
            )
            .unwrap(),
        ),
        Box::new(Imm::new(rates(), noise, SigmaParams::DEFAULT, ImmParams::DEFAULT).unwrap()),
    ];
    for f in &mut filters {
        f.reset(&pose(0), &[1e-3; 3]);
        let before = allocations();
        let mut sum = 0.0;
        for k in 1..TICKS {
            let (a, b) = (pose(k - 1), pose(k));
            let omega = [0, 1, 2].map(|j| 40.0 * (b[j] - a[j]) / DT);
            f.predict(&omega, DT);
            f.update_joints(&b);
            sum += f.estimate().theta[2];
        }
        assert!(sum.is_finite());
        assert_eq!(allocations() - before, 0, "{} allocates per tick", f.name());
    }
}

#[test]
fn a_law_tick_does_not_allocate() {
    let paper = Controller::new(model(), Gains::PAPER);
    let limits = Some([30.0, 300.0, 300.0]);
    let mut laws: Vec<Box<dyn ControlLaw>> = vec![
        Box::new(paper),
        Box::new(
            L1Augmented::new(
                paper,
                L1Params {
                    motor_limits: limits,
                    ..L1Params::default()
                },
            )
            .unwrap(),
        ),
        Box::new(
            IntegralAugmented::new(
                paper,
                IntegralParams {
                    motor_limits: limits,
                    ..IntegralParams::default()
                },
            )
            .unwrap(),
        ),
    ];
    for law in &mut laws {
        law.reset();
        let name = law.describe();
        let before = allocations();
        let mut sum = 0.0;
        for k in 0..TICKS {
            let desired = pose(k);
            let r = Readings {
                t: k as f64 * DT,
                theta: desired.map(|x| x + 1e-3),
                omega: [0.0; 3],
                tension: [300.0, if k % 1000 < 20 { 0.0 } else { 250.0 }],
            };
            sum += law.command(&r, &desired, &[0.01; 3]).omega_c[2];
        }
        assert!(sum.is_finite());
        assert_eq!(allocations() - before, 0, "{name} allocates per tick");
    }
}
