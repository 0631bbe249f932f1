//! The laws linearized at rest and sampled (`lsms_control::sampled`) against the laws themselves:
//! driven by the same small random joint errors at a pose of each spreader configuration, the
//! linear model's commands are the law's to first order (the difference shrinks with the square of
//! the errors), for the paper's law, the L1 augmentation (predictor, adaptation, filter) and the
//! integral term.
mod common;

use common::model;
use lsms_control::{
    ControlLaw, Controller, Gains, IntegralAugmented, IntegralParams, L1Augmented, L1Params,
    Linearizable, Readings,
};
use nalgebra::{DVector, Matrix3, Vector3};
use rand_distr::{Distribution, Normal};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const TS: f64 = 1.0 / 400.0;
const TICKS: usize = 800;

/// Poses across the spreader configurations of the reference crane (rad).
const POSES: [[f64; 3]; 3] = [[0.1, 0.0, 0.0], [0.0, -0.6, 0.7], [-0.2, 0.5, -0.6]];

fn paper() -> Controller {
    Controller::new(model(), Gains::PAPER)
}

/// The largest difference between the law's commands and the linear model's, and the largest
/// command, over `TICKS` readings θ = θ* + `scale`·(a seeded random walk), θ_d = θ*, θ̇_d = 0. The
/// law first reads θ* itself (its states start at rest there, where the linear model's are 0).
fn drive<L: ControlLaw + Linearizable + Clone>(law: &L, theta: [f64; 3], scale: f64) -> (f64, f64) {
    let mut law = law.clone();
    let ctl = law.paper_law();
    let jm = ctl.motor_jacobian(&theta);
    let m = Matrix3::from_fn(|r, c| jm[r][c]);
    let kappa = Vector3::from(ctl.gains.as_array());
    let aug = law.sampled_augmentation(TS);
    let n = aug.as_ref().map_or(0, |a| a.states());
    let mut z = DVector::<f64>::zeros(n);
    let reading = |t: f64, th: [f64; 3]| Readings {
        t,
        theta: th,
        omega: [0.0; 3],
        tension: [300.0, 300.0],
    };
    law.command(&reading(0.0, theta), &theta, &[0.0; 3]);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(27);
    let step = Normal::new(0.0, 0.2).unwrap();
    let mut walk = Vector3::zeros();
    let (mut worst, mut largest) = (0.0f64, 0.0f64);
    for k in 1..=TICKS {
        for j in 0..3 {
            walk[j] = 0.98 * walk[j] + step.sample(&mut rng);
        }
        let e = walk * scale;
        let th = [0, 1, 2].map(|j| theta[j] + e[j]);
        let omega = law
            .command(&reading(k as f64 * TS, th), &theta, &[0.0; 3])
            .omega_c;
        let mut u = -kappa.component_mul(&e);
        if let Some(a) = &aug {
            let ed = DVector::from_column_slice(e.as_slice());
            let hz = &a.h * &z;
            u += Vector3::new(hz[0], hz[1], hz[2]) + a.d * e;
            z = &a.f * &z + &a.g * ed;
        }
        let lin = m * u;
        for i in 0..3 {
            worst = worst.max((omega[i] - lin[i]).abs());
            largest = largest.max(lin[i].abs());
        }
    }
    (worst, largest)
}

/// At scales 1e-5 and 1e-6 rad the relative difference is first order's: below 1e-3 and falling
/// at least 5× per decade (a wrong linear model leaves a difference that does not fall).
fn check<L: ControlLaw + Linearizable + Clone>(name: &str, law: &L) {
    for theta in POSES {
        let (w5, l5) = drive(law, theta, 1e-5);
        let (w6, l6) = drive(law, theta, 1e-6);
        let (r5, r6) = (w5 / l5, w6 / l6);
        eprintln!(
            "{name} at {theta:?}: relative difference {r5:.2e} at 1e-5 rad, {r6:.2e} at 1e-6 rad"
        );
        assert!(l6 > 0.0 && r5 < 1e-3, "{name} at {theta:?}: {r5}");
        assert!(r6 < r5 / 5.0, "{name} at {theta:?}: {r5} then {r6}");
    }
}

#[test]
fn the_paper_law_is_its_gain_matrix() {
    assert!(paper().sampled_augmentation(TS).is_none());
    check("paper", &paper());
}

#[test]
fn the_l1_law_is_its_sampled_predictor_adaptation_and_filter() {
    for (order, cutoff_hz) in [(1, 0.1), (1, 5.0), (2, 0.3), (2, 5.0)] {
        let law = L1Augmented::new(
            paper(),
            L1Params {
                cutoff_hz,
                order,
                ..L1Params::default()
            },
        )
        .unwrap();
        assert_eq!(
            law.sampled_augmentation(TS).unwrap().states(),
            15 + 3 * (order as usize - 1)
        );
        check(&format!("l1 order {order} {cutoff_hz} Hz"), &law);
    }
}

#[test]
fn the_integral_law_is_its_sampled_integrator() {
    for ki_ratio in [0.1, 0.25] {
        let law = IntegralAugmented::new(
            paper(),
            IntegralParams {
                ki_ratio,
                ..IntegralParams::default()
            },
        )
        .unwrap();
        assert_eq!(law.sampled_augmentation(TS).unwrap().states(), 3);
        check(&format!("integral r {ki_ratio}"), &law);
    }
}

/// The laws reach the analysis through `ControlLaw::linearizable`.
#[test]
fn every_law_of_the_crate_is_linearizable_through_the_trait() {
    let laws: [Box<dyn ControlLaw>; 3] = [
        Box::new(paper()),
        Box::new(L1Augmented::new(paper(), L1Params::default()).unwrap()),
        Box::new(IntegralAugmented::new(paper(), IntegralParams::default()).unwrap()),
    ];
    let states: Vec<usize> = laws
        .iter()
        .map(|l| {
            l.linearizable()
                .expect("linearizable")
                .sampled_augmentation(TS)
                .map_or(0, |a| a.states())
        })
        .collect();
    assert_eq!(states, [0, 18, 3]);
}
