//! Section II of the paper on the LSMS-L35 reference crane (tests/common): cable lengths (Eq. 2),
//! transition angles (Eq. 4–12, Table IV), rates (Eq. 14, Tables I–II) and the configurations Ω_s reaches.
mod common;

use common::{grid, model};
use lsms_control::cables::*;
use lsms_control::transitions::{det_m1, det_m2};
use lsms_control::{CableAConfig, CableBConfig, StructuralParams};
use proptest::prelude::*;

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

/// (d1, d2, the angle between them, the segment length) of one straight cable segment.
type SegmentCase = (
    f64,
    f64,
    fn(&StructuralParams, f64) -> f64,
    fn(&StructuralParams, f64) -> f64,
);

#[test]
fn eq14_rates_equal_finite_differences_of_eq2() {
    let m = model();
    let s = &m.s;
    let h = 1e-6;
    for k in 0..=40 {
        let t = (-40.0 + 2.0 * k as f64).to_radians();
        let rate = 0.3;
        // ℓ ℓ̇ = −d d θ̇ sin(angle), segment by segment.
        let cases: [SegmentCase; 6] = [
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

#[test]
fn closed_form_transitions_equal_numeric_roots_of_colinearity() {
    let m = model();
    let p = common::points();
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

#[test]
fn all_six_configuration_pairs_are_reachable_with_margin() {
    let m = model();
    let env = common::envelope();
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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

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
