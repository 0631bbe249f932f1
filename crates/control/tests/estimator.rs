//! The joint-state estimators ([`lsms_control::estimator`]) against a simulated crane whose motion
//! follows the filters' own process model, Eq. (18)–(21): consistency (NEES), accuracy while
//! moving, the agreement of the UKF and the IMM away from the switches, and the IMM's decision of
//! the configuration by the measurements when the believed switch angle is off.

mod common;

use common::model;
use lsms_control::estimator::{
    ConfigPolicy, Estimator, Imm, ImmParams, NoiseModel, RateModel, SigmaParams, Ukf,
};
use lsms_control::Cables;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// A deterministic Gaussian generator for the simulated sensors (xoshiro256++ and `rand_distr`'s
/// standard normal, as the twin draws).
struct Rng(Xoshiro256PlusPlus);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(Xoshiro256PlusPlus::seed_from_u64(seed))
    }
    fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.0)
    }
}

const DT: f64 = 1.0 / 400.0;
const OMEGA_B: f64 = -30.0;
const SIGMA_Z: f64 = 0.005 * std::f64::consts::PI / 180.0;

fn rates() -> RateModel {
    RateModel::new(model(), Cables::Point)
}

fn noise(q: f64) -> NoiseModel {
    NoiseModel {
        encoder_std: [SIGMA_Z; 3],
        input_std: [0.0; 3],
        rate_psd: [q; 3],
    }
}

fn ukf(q: f64) -> Ukf {
    Ukf::new(
        rates(),
        noise(q),
        SigmaParams::DEFAULT,
        ConfigPolicy::PerSigmaPoint,
    )
    .unwrap()
}

fn imm(q: f64) -> Imm {
    Imm::new(rates(), noise(q), SigmaParams::DEFAULT, ImmParams::DEFAULT).unwrap()
}

/// x ᵀ P⁻¹ x for the 3×3 covariance `p`.
fn nees(err: &[f64; 3], p: &[[f64; 3]; 3]) -> f64 {
    let m = nalgebra::Matrix3::from_fn(|i, j| p[i][j]);
    let e = nalgebra::Vector3::from(*err);
    (e.transpose() * m.try_inverse().unwrap() * e)[0]
}

/// Over a long hold (ω = 0, the truth a random walk of the density the filter assumes), the
/// normalized estimation error squared averages n = 3 within its 95 % band: the filter's covariance
/// is the size of its error.
#[test]
fn ukf_is_consistent_over_a_long_hold() {
    let q = (1e-4f64).powi(2); // rad²/s: a 0.1 mrad/√s random walk
    let mut f = ukf(q);
    let mut rng = Rng::new(7);
    let mut theta = [0.1, 0.2, -0.3];
    f.reset(&theta, &[SIGMA_Z * 3.0; 3]);
    let (burn, n) = (400, 40_000);
    let mut sum = 0.0;
    let mut inside = 0usize;
    for k in 0..burn + n {
        for th in &mut theta {
            *th += (q * DT).sqrt() * rng.normal();
        }
        f.predict(&[0.0; 3], DT);
        let z = theta.map(|t| t + SIGMA_Z * rng.normal());
        f.update_joints(&z);
        if k >= burn {
            let e = f.estimate();
            let err = std::array::from_fn(|i| e.theta[i] - theta[i]);
            let s = nees(&err, &e.cov);
            sum += s;
            if s <= 7.815 {
                inside += 1;
            }
        }
    }
    let mean = sum / n as f64;
    // The NEES of successive steps is correlated (the filter's memory is ~ P/q steps long); its mean
    // over 40,000 steps stays within ±5 % of 3 for a consistent filter.
    assert!((mean - 3.0).abs() < 0.15, "mean NEES {mean}");
    let frac = inside as f64 / n as f64;
    assert!(
        (0.93..=0.97).contains(&frac),
        "fraction within χ²₃(0.95): {frac}"
    );
}

/// The truth of a moving crane: θ̇ = f(θ, ω) in the configuration at `switch_offset` past the
/// believed one (0: the belief's own switch surfaces), Euler at 1 kHz sub-steps of each period.
fn truth_step(rm: &RateModel, theta: &mut [f64; 3], omega: &[f64; 3], switch_offset: f64) {
    let n = 10;
    let h = DT / n as f64;
    for _ in 0..n {
        let shifted = [theta[0], theta[1], theta[2] + switch_offset];
        let (ca, cb) = rm.configs(&shifted);
        let r = rm.rates_in(theta, omega, ca, cb);
        for i in 0..3 {
            theta[i] += h * r[i];
        }
    }
}

/// Motor speeds that move all three joints: the waist at 0.5°/s, spool A and B at a steady rate.
fn moving_omega(t: f64) -> [f64; 3] {
    [0.4, 3.0 * (0.3 * t).cos(), -6.0]
}

/// While the crane moves (inputs known exactly, no process noise in the truth), the RMS of θ̂ − θ
/// per joint is at most half the encoder noise σ.
#[test]
fn ukf_rms_error_is_below_half_the_encoder_noise_while_moving() {
    let rm = rates();
    let q = (2e-5f64).powi(2);
    let mut f = ukf(q);
    let mut rng = Rng::new(11);
    let mut theta = [0.0, 0.1, 0.3];
    f.reset(&theta, &[SIGMA_Z; 3]);
    let mut sq = [0.0; 3];
    let n = 8000;
    for k in 0..n {
        let omega = moving_omega(k as f64 * DT);
        truth_step(&rm, &mut theta, &omega, 0.0);
        f.predict(&omega, DT);
        f.update_joints(&theta.map(|t| t + SIGMA_Z * rng.normal()));
        let e = f.estimate();
        for i in 0..3 {
            sq[i] += (e.theta[i] - theta[i]).powi(2);
        }
    }
    let rms = sq.map(|s| (s / n as f64).sqrt());
    for i in 0..3 {
        assert!(rms[i] <= 0.5 * SIGMA_Z, "joint {i}: RMS {} ≥ σ/2", rms[i]);
    }
}

/// Away from every switch surface the IMM carries one mode, and its estimate is the UKF's.
#[test]
fn imm_and_ukf_agree_away_from_the_switches() {
    let rm = rates();
    let tr = model().tr;
    let q = (2e-5f64).powi(2);
    let (mut u, mut h) = (ukf(q), imm(q));
    let mut rng = Rng::new(3);
    // Shoulder and elbow far (> 10°) from θ1*, θ2*, θ2**.
    let mut theta = [0.0, tr.theta1_star + 0.3, tr.theta2_star + 0.25];
    u.reset(&theta, &[SIGMA_Z; 3]);
    h.reset(&theta, &[SIGMA_Z; 3]);
    for k in 0..4000 {
        let omega = [0.2, 1.0 * (k as f64 * DT).sin(), 0.5];
        truth_step(&rm, &mut theta, &omega, 0.0);
        u.predict(&omega, DT);
        h.predict(&omega, DT);
        let z = theta.map(|t| t + SIGMA_Z * rng.normal());
        u.update_joints(&z);
        h.update_joints(&z);
        let (eu, eh) = (u.estimate(), h.estimate());
        for i in 0..3 {
            assert!(
                (eu.theta[i] - eh.theta[i]).abs() < 1e-12,
                "step {k} joint {i}: {} vs {}",
                eu.theta[i],
                eh.theta[i]
            );
            assert!((eu.cov[i][i] - eh.cov[i][i]).abs() < 1e-20);
        }
        assert_eq!(
            h.mode_probabilities().iter().filter(|&&p| p > 0.0).count(),
            1
        );
    }
}

/// The IMM's modes near a switch: when the crane's surface θ2** is 1.5° away from the believed one,
/// the IMM's most probable configuration follows the crane's contact within the band, where the
/// UKF's follows the belief.
#[test]
fn imm_configuration_follows_the_crane_not_the_believed_surface() {
    let rm = rates();
    let tr = model().tr;
    let offset = 1.5f64.to_radians();
    let q = (2e-5f64).powi(2);
    let (mut h, mut u) = (imm(q), ukf(q));
    let mut rng = Rng::new(5);
    // Elbow from above θ2** down through it at the spool-B speed that moves it ~2°/s.
    let mut theta = [0.0, 0.2, tr.theta2_star2 + 4f64.to_radians()];
    h.reset(&theta, &[SIGMA_Z; 3]);
    u.reset(&theta, &[SIGMA_Z; 3]);
    let (mut agree_h, mut n_band) = (0usize, 0usize);
    let (mut sq_h, mut sq_u) = (0.0, 0.0);
    for _ in 0..2400 {
        let omega = [0.0, 0.0, OMEGA_B];
        truth_step(&rm, &mut theta, &omega, offset);
        h.predict(&omega, DT);
        u.predict(&omega, DT);
        let z = theta.map(|t| t + SIGMA_Z * rng.normal());
        h.update_joints(&z);
        u.update_joints(&z);
        let truth_cb = rm.configs(&[theta[0], theta[1], theta[2] + offset]).1;
        let believed_cb = rm.configs(&theta).1;
        if truth_cb != believed_cb {
            n_band += 1;
            sq_h += (h.estimate().theta[2] - theta[2]).powi(2);
            sq_u += (u.estimate().theta[2] - theta[2]).powi(2);
            if h.estimate().config_b == truth_cb {
                agree_h += 1;
            }
        }
    }
    assert!(n_band > 50, "the run crossed the band ({n_band} ticks)");
    let frac = agree_h as f64 / n_band as f64;
    eprintln!(
        "IMM follows the crane's configuration on {frac:.2} of {n_band} ticks between the surfaces"
    );
    assert!(
        frac > 0.5,
        "IMM followed the crane on {frac:.2} of the band"
    );
    let (rms_h, rms_u) = ((sq_h / n_band as f64).sqrt(), (sq_u / n_band as f64).sqrt());
    eprintln!(
        "RMS elbow estimation error between the surfaces: IMM {:.2e}°, UKF {:.2e}°",
        rms_h.to_degrees(),
        rms_u.to_degrees()
    );
    assert!(rms_h < rms_u, "IMM {rms_h} vs UKF {rms_u}");
}

/// Bad parameters are refused with the parameter and its value.
#[test]
fn bad_parameters_are_refused() {
    let mut n = noise(0.0);
    n.encoder_std[1] = -1.0;
    let e = Ukf::new(rates(), n, SigmaParams::DEFAULT, ConfigPolicy::Mean).unwrap_err();
    assert!(
        e.to_string().contains("encoder noise") && e.to_string().contains("-1"),
        "{e}"
    );
    let s = SigmaParams {
        alpha: 0.0,
        ..SigmaParams::DEFAULT
    };
    let e = Ukf::new(rates(), noise(0.0), s, ConfigPolicy::Mean).unwrap_err();
    assert!(e.to_string().contains("α = 0"), "{e}");
    let p = ImmParams {
        switch_rate: f64::NAN,
        ..ImmParams::DEFAULT
    };
    let e = Imm::new(rates(), noise(0.0), SigmaParams::DEFAULT, p).unwrap_err();
    assert!(e.to_string().contains("switch rate"), "{e}");
}
