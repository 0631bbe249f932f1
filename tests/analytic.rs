//! Section II and III checks of crates/control on the built-in LSMS-L35 (assets/lsms.urdf).
use lsms_control::cables::*;
use lsms_control::statics::{static_tensions, LinkMass};
use lsms_control::transitions::{det_m1, det_m2};
use lsms_control::{AnalyticModel, CableAConfig, CableBConfig, Controller, Gains};
use lsms_twin::CraneModel;
use proptest::prelude::*;

fn crane() -> CraneModel {
    CraneModel::from_file(lsms_twin::default_urdf_path()).expect("built-in model loads")
}

fn model() -> AnalyticModel {
    crane().analytic()
}

#[test]
fn table_iv_transitions_from_the_reference_points() {
    let m = model();
    let deg = |x: f64| x.to_degrees();
    assert!(
        (deg(m.tr.theta1_star) - -26.07).abs() < 0.01,
        "{}",
        deg(m.tr.theta1_star)
    );
    assert!(
        (deg(m.tr.theta2_star) - 38.93).abs() < 0.01,
        "{}",
        deg(m.tr.theta2_star)
    );
    assert!(
        (deg(m.tr.theta2_star2) - -31.26).abs() < 0.01,
        "{}",
        deg(m.tr.theta2_star2)
    );
}

#[test]
fn cable_length_is_continuous_at_each_transition() {
    let m = model();
    let s = &m.s;
    let t1 = m.tr.theta1_star;
    assert!((l_ae(s, t1) - (l_ad(s, t1) + s.d_de)).abs() < 1e-9);
    let t2 = m.tr.theta2_star;
    assert!((l_fj(s, t2) - (l_fi(s, t2) + s.d_ij)).abs() < 1e-9);
    let t3 = m.tr.theta2_star2;
    assert!((l_fi(s, t3) - (l_fh(s, t3) + s.d_hi)).abs() < 1e-9);
    // The totals of Tables I-II just above and just below each switch.
    let h = 1e-10;
    let a = |x| m.cables(x, 0.0).a.length;
    assert!((a(t1 + h) - a(t1 - h)).abs() < 1e-9);
    for t in [t2, t3] {
        let b = |x| m.cables(0.0, x).b.length;
        assert!((b(t + h) - b(t - h)).abs() < 1e-9);
    }
}

#[test]
fn eq14_rates_equal_finite_differences_of_eq2() {
    let m = model();
    let s = &m.s;
    let h = 1e-6;
    for k in 0..=40 {
        let t = (-40.0 + 2.0 * k as f64).to_radians();
        let rate = 0.3;
        // ℓ ℓ̇ = −d d θ̇ sin(angle), segment by segment.
        let cases: [(
            f64,
            f64,
            fn(&StructuralParams, f64) -> f64,
            fn(&StructuralParams, f64) -> f64,
        ); 6] = [
            (s.d_ac, s.d_ce, alpha_a, l_ae),
            (s.d_ac, s.d_cd, alpha_b, l_ad),
            (s.d_bc, s.d_cf, gamma, l_bf),
            (s.d_fg, s.d_gj, beta_a, l_fj),
            (s.d_fg, s.d_gi, beta_b, l_fi),
            (s.d_fg, s.d_gh, beta_c, l_fh),
        ];
        for (d1, d2, ang, len) in cases {
            let l = len(s, t);
            let analytic = segment_rate(d1, d2, ang(s, t), l, rate);
            let numeric = (len(s, t + h) - len(s, t - h)) / (2.0 * h) * rate;
            assert!((analytic - numeric).abs() < 1e-8, "{analytic} vs {numeric}");
        }
    }
}

use lsms_control::StructuralParams;

#[test]
fn closed_form_transitions_equal_numeric_roots_of_colinearity() {
    let m = model();
    let p = crane().geometry.points;
    let bisect = |f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64| {
        let fa0 = f(a);
        assert!(fa0.signum() != f(b).signum(), "bracket");
        for _ in 0..200 {
            let c = 0.5 * (a + b);
            if f(c).signum() == fa0.signum() {
                a = c
            } else {
                b = c
            }
        }
        0.5 * (a + b)
    };
    let r = |x: f64| x.to_radians();
    let d = bisect(&|t| det_m1(&p, t), r(-40.0), r(0.0));
    let i = bisect(&|t| det_m2(&p, &p.i, &p.j, t), r(0.0), r(45.0));
    let h = bisect(&|t| det_m2(&p, &p.h, &p.i, t), r(-45.0), r(0.0));
    assert!((d - m.tr.theta1_star).abs() < 1e-12);
    assert!((i - m.tr.theta2_star).abs() < 1e-12);
    assert!((h - m.tr.theta2_star2).abs() < 1e-12);
}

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

/// An n × n grid of (θ1, θ2) over Ω_s, bounds included.
fn grid(env: &lsms_control::SafeEnvelope, n: usize) -> impl Iterator<Item = (f64, f64)> + '_ {
    let at = move |k: usize, j: usize| {
        env.theta_min[j] + (env.theta_max[j] - env.theta_min[j]) * k as f64 / (n - 1) as f64
    };
    (0..n).flat_map(move |i| (0..n).map(move |k| (at(i, 1), at(k, 2))))
}

#[test]
fn statics_keep_both_cables_in_tension_over_omega_s() {
    let c = crane();
    let m = c.analytic();
    let arm = LinkMass {
        mass: c.links[1].mass,
        com: c.links[1].com,
    };
    let fore = LinkMass {
        mass: c.links[2].mass,
        com: c.links[2].com,
    };
    let env = c.envelope;
    for payload in [0.0, 35.0] {
        let mut min = [f64::INFINITY; 2];
        for (t1, t2) in grid(&env, 81) {
            let t = static_tensions(&c.geometry.points, &m, &arm, &fore, payload, 1.62, t1, t2);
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
fn all_six_configuration_pairs_are_reachable_with_margin() {
    let c = crane();
    let m = c.analytic();
    let env = c.envelope;
    let margin = 5f64.to_radians();
    let tr = [m.tr.theta1_star, m.tr.theta2_star, m.tr.theta2_star2];
    // Each transition lies inside Ω_s with the margin to the envelope.
    assert!(tr[0] - env.theta_min[1] >= margin && env.theta_max[1] - tr[0] >= margin);
    for t in [tr[1], tr[2]] {
        assert!(t - env.theta_min[2] >= margin && env.theta_max[2] - t >= margin);
    }
    let mut seen = std::collections::HashSet::new();
    for (t1, t2) in grid(&env, 161) {
        let clear = (t1 - tr[0]).abs() >= margin
            && (t2 - tr[1]).abs() >= margin
            && (t2 - tr[2]).abs() >= margin;
        if clear {
            seen.insert(m.configs(t1, t2));
        }
    }
    for a in [CableAConfig::A, CableAConfig::B] {
        for b in [CableBConfig::A, CableBConfig::B, CableBConfig::C] {
            assert!(
                seen.contains(&(a, b)),
                "({a}, {b}) not reachable with {margin} margin"
            );
        }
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
    let c = crane();
    let m = c.analytic();
    let base = Theorem2Inputs {
        epsilon: 0.01,
        xi: 0.9,
        mu: 0.5,
        delta_bar: 2.0,
        theta_d_bar: 0.05,
        e_initial: 0.05,
    };
    let t = theorem2(&m, &c.envelope, &Gains::PAPER, &base);
    let smaller = theorem2(
        &m,
        &c.envelope,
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
        &c.envelope,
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

#[test]
fn calibrate_recovers_the_reference_spreaders() {
    use lsms_twin::calibrate::{calibrate_urdf_text, rotate_strut_in_text};
    let path = lsms_twin::default_urdf_path();
    let text = std::fs::read_to_string(&path).unwrap();
    let reference = CraneModel::from_urdf_str(&text).unwrap().geometry.points;
    let mut moved = rotate_strut_in_text(&text, 'D', 4f64.to_radians()).unwrap();
    moved = rotate_strut_in_text(&moved, 'I', -3f64.to_radians()).unwrap();
    moved = rotate_strut_in_text(&moved, 'H', 2.5f64.to_radians()).unwrap();
    let before = CraneModel::from_urdf_str(&moved).unwrap();
    assert!((before.geometry.points.d - reference.d).norm() > 0.01);
    let targets = lsms_control::Transitions {
        theta1_star: (-26.07f64).to_radians(),
        theta2_star: 38.93f64.to_radians(),
        theta2_star2: (-31.26f64).to_radians(),
    };
    let (out, _) = calibrate_urdf_text(&moved, &targets).unwrap();
    let back = CraneModel::from_urdf_str(&out).unwrap().geometry.points;
    for (a, b) in [
        (back.d, reference.d),
        (back.h, reference.h),
        (back.i, reference.i),
    ] {
        assert!((a - b).norm() < 1e-6, "{a} vs {b}");
    }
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

    /// Table I–II rates equal finite differences of the totals away from the transitions, and the
    /// angles ν of Eq. (36) stay away from 0 and π (Assumption 4).
    #[test]
    fn total_rates_match_and_nu_is_proper(t1 in -0.698f64..0.698, t2 in -0.785f64..0.785,
                                           w1 in -0.3f64..0.3, w2 in -0.3f64..0.3) {
        let m = model();
        let h = 1e-7;
        let c = m.cables(t1, t2);
        prop_assert!(c.a.sin_nu_a > 0.05 && c.b.sin_nu_f > 0.02);
        let near = |x: f64, y: f64| (x - y).abs() < 1e-5;
        if !near(t1, m.tr.theta1_star) && !near(t2, m.tr.theta2_star) && !near(t2, m.tr.theta2_star2) {
            let fa = (m.cables(t1 + h * w1, t2).a.length - m.cables(t1 - h * w1, t2).a.length) / (2.0 * h);
            prop_assert!((c.a.rate(&m.s, w1) - fa).abs() < 1e-6);
            let fb = (m.cables(t1 + h * w1, t2 + h * w2).b.length - m.cables(t1 - h * w1, t2 - h * w2).b.length) / (2.0 * h);
            prop_assert!((c.b.rate(&m.s, w1, w2) - fb).abs() < 1e-6);
        }
    }
}
