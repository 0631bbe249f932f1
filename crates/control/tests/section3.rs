//! Section III of the paper on the LSMS-L35 reference crane (tests/common): the control law
//! (Eq. 23, 24, 27), Lemma 1, the statics behind Assumption 1 over Ω_s, and the bounds of Eq. (29)–(41).
mod common;

use common::{grid, model};
use lsms_control::cables::*;
use lsms_control::statics::static_tensions;
use lsms_control::{AnalyticModel, CableAConfig, CableBConfig, Controller, Gains};
use proptest::prelude::*;

/// d/dt θ = rate model (Eq. 18–20) driven by the control law (Eq. 23, 24, 27).
fn closed_loop(
    m: &AnalyticModel,
    ctl: &Controller,
    th: &[f64; 3],
    t: f64,
    traj: &dyn Fn(f64) -> ([f64; 3], [f64; 3]),
) -> [f64; 3] {
    let (d, dd) = traj(t);
    let out = ctl.command(th, &d, &dd);
    m.joint_rates(th, &out.omega_c)
}

fn desired(t: f64) -> ([f64; 3], [f64; 3]) {
    let r = f64::to_radians;
    (
        [
            r(30.0) * (0.5 * t).sin(),
            r(-10.0) - r(25.0) * (1.5 * t).sin(),
            r(41.0) * (1.2 * t).sin(),
        ],
        [
            r(30.0) * 0.5 * (0.5 * t).cos(),
            -r(25.0) * 1.5 * (1.5 * t).cos(),
            r(41.0) * 1.2 * (1.2 * t).cos(),
        ],
    )
}

#[test]
fn lemma1_errors_decay_at_kappa_through_every_switch() {
    let m = model();
    let ctl = Controller::new(m, Gains::PAPER);
    let k = Gains::PAPER.as_array();
    let dt = 1.0 / 400.0;
    let e0 = [2f64.to_radians(), 2f64.to_radians(), -2f64.to_radians()];
    let mut switches_a = 0;
    let mut switches_b = 0;
    let mut worst = [0.0f64; 3];
    // Episodes that start with a fresh 2° error, so that every switch falls in a decaying transient.
    for t0 in [0.0, 1.5, 3.0, 4.5] {
        let (d0, _) = desired(t0);
        let mut th = [d0[0] + e0[0], d0[1] + e0[1], d0[2] + e0[2]];
        let (mut ca, mut cb) = m.configs(th[1], th[2]);
        let mut t = t0;
        for _ in 0..(2.0 / dt) as usize {
            // RK4 of the closed loop.
            let f = |tt: f64, x: &[f64; 3]| closed_loop(&m, &ctl, x, tt, &desired);
            let add = |x: &[f64; 3], v: &[f64; 3], s: f64| {
                [x[0] + s * v[0], x[1] + s * v[1], x[2] + s * v[2]]
            };
            let k1 = f(t, &th);
            let k2 = f(t + dt / 2.0, &add(&th, &k1, dt / 2.0));
            let k3 = f(t + dt / 2.0, &add(&th, &k2, dt / 2.0));
            let k4 = f(t + dt, &add(&th, &k3, dt));
            for j in 0..3 {
                th[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            t += dt;
            let (na, nb) = m.configs(th[1], th[2]);
            switches_a += (na != ca) as usize;
            switches_b += (nb != cb) as usize;
            (ca, cb) = (na, nb);
            let (d, _) = desired(t);
            for j in 0..3 {
                let expect = e0[j].abs() * (-k[j] * (t - t0)).exp();
                let got = (th[j] - d[j]).abs();
                if expect > 1e-7 {
                    worst[j] = worst[j].max((got / expect - 1.0).abs());
                    assert!(
                        (got / expect - 1.0).abs() < 0.01,
                        "joint {j} t {t}: {got} vs {expect}"
                    );
                }
            }
        }
    }
    assert!(
        switches_a >= 2 && switches_b >= 4,
        "the run must cross every transition ({switches_a}, {switches_b})"
    );
    eprintln!("Lemma 1 (RK4, 400 Hz): largest relative deviation of |e_i| from |e_i(t0)| e^(-kappa_i t): {worst:?}");
}

#[test]
fn statics_keep_both_cables_in_tension_over_omega_s() {
    let m = model();
    let points = common::points();
    let arm = common::arm();
    let fore = common::forearm();
    let env = common::envelope();
    for payload in [0.0, 35.0] {
        let mut min = [f64::INFINITY; 2];
        for (t1, t2) in grid(&env, 81) {
            let t = static_tensions(&points, &m, &arm, &fore, payload, 1.62, t1, t2);
            min[0] = min[0].min(t.t_a);
            min[1] = min[1].min(t.t_b);
        }
        eprintln!(
            "payload {payload} kg: min T_A {:.3} N, min T_B {:.3} N",
            min[0], min[1]
        );
        let floor = if payload > 0.0 { 15.0 } else { 1.0 };
        assert!(
            min[0] > floor && min[1] > floor,
            "payload {payload}: {min:?}"
        );
    }
}

#[test]
fn perturbation_terms_vanish_for_exact_geometry() {
    let m = model();
    for k in 0..=16 {
        let t1 = (-40.0 + 5.0 * k as f64).to_radians();
        let t2 = (-45.0 + 5.6 * k as f64).to_radians();
        let p = lsms_control::bounds::perturbation_terms(&m, &m, t1, t2);
        assert!(p.eta_11.abs() < 1e-12 && p.eta_22.abs() < 1e-12 && p.eta_21.abs() < 1e-12);
    }
}

#[test]
fn eq30_angle_bounds_invert_the_cable_angle_nu() {
    let m = model();
    let s = &m.s;
    // θ̄1 from a ν_A that cable A (configuration a) actually has at some θ1, and back.
    for deg in [10.0f64, 20.0, 30.0, 40.0] {
        let t1 = deg.to_radians();
        let nu = cable_a_in(s, t1, CableAConfig::A).sin_nu_a.asin();
        let back = lsms_control::bounds::theta1_upper(s, nu);
        let nu_back = cable_a_in(s, back, CableAConfig::A).sin_nu_a.asin();
        assert!((nu_back - nu).abs() < 1e-9, "{deg}: {back}");
    }
    for deg in [10.0f64, 25.0, 40.0] {
        let t2 = deg.to_radians();
        let nu = cable_b_in(s, 0.0, t2, CableBConfig::A).sin_nu_f.asin();
        let back = lsms_control::bounds::theta2_upper(s, nu);
        let nu_back = cable_b_in(s, 0.0, back, CableBConfig::A).sin_nu_f.asin();
        assert!((nu_back - nu).abs() < 1e-9, "{deg}: {back}");
    }
}

#[test]
fn theorem_bounds_shrink_with_the_disturbances() {
    use lsms_control::bounds::{theorem1, theorem2, Theorem2Inputs};
    let m = model();
    let env = common::envelope();
    let base = Theorem2Inputs {
        epsilon: 0.01,
        xi: 0.9,
        mu: 0.5,
        delta_bar: 2.0,
        theta_d_bar: 0.05,
        e_initial: 0.05,
    };
    let t = theorem2(&m, &env, &Gains::PAPER, &base);
    let smaller = theorem2(
        &m,
        &env,
        &Gains::PAPER,
        &Theorem2Inputs {
            delta_bar: 1.0,
            epsilon: 0.005,
            ..base
        },
    );
    assert!(t.ultimate_bound > smaller.ultimate_bound && smaller.ultimate_bound > 0.0);
    let zero = theorem2(
        &m,
        &env,
        &Gains::PAPER,
        &Theorem2Inputs {
            delta_bar: 0.0,
            epsilon: 0.0,
            ..base
        },
    );
    assert!(zero.ultimate_bound.abs() < 1e-15 && zero.gain_ratio_ok);
    assert!((t.lambda - 0.9 * 0.99f64.powi(2) * 3.5).abs() < 1e-12);
    let w = theorem1(0.02, 1.25, 5.0, 0.5, 0.1);
    assert!(w.conditions_met && (w.ultimate_bound - 0.02 * 5.0 / (1.25 * 0.5)).abs() < 1e-15);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The control law inverts the joint-rate model: θ̇ = θ̇_d − κ e (Lemma 1's Eq. 26) at any θ in Ω_s.
    #[test]
    fn control_law_inverts_the_rate_model(
        t0 in -3.0f64..3.0, t1 in -0.698f64..0.698, t2 in -0.785f64..0.785,
        e in prop::array::uniform3(-0.05f64..0.05), rate in prop::array::uniform3(-0.2f64..0.2)
    ) {
        let m = model();
        let ctl = Controller::new(m, Gains::PAPER);
        let th = [t0, t1, t2];
        let d = [t0 - e[0], t1 - e[1], t2 - e[2]];
        let out = ctl.command(&th, &d, &rate);
        let got = m.joint_rates(&th, &out.omega_c);
        let k = Gains::PAPER.as_array();
        for j in 0..3 {
            prop_assert!((got[j] - (rate[j] - k[j] * e[j])).abs() < 1e-12);
        }
    }
}
