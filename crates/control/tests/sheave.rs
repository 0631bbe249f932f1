//! The finite-radius ("sheave") model of `lsms_control::sheave` on the LSMS-L35 reference crane
//! (tests/common): radius 0 is the point model of Section II (Eq. 2–12, Tables I–II), the rates are
//! the derivatives of the lengths (Eq. 14), the configuration follows the geometry and switches at
//! the finite-radius transitions with length and rate continuous (Eq. 14's property), the physics
//! twin's contact angles are reproduced, bad input is a typed error, and evaluation does not allocate.
mod common;

use common::{envelope, geometry, grid, model};
use lsms_control::cables::{cable_a_in, cable_b_in};
use lsms_control::sheave::{sheave_transitions, SheaveCableA, SheaveCableB};
use lsms_control::{
    CableAConfig, CableBConfig, Joint, Point, Pulley, PulleyRadii, SheaveError, SheaveModel,
    Spreader, Transitions, Vec3,
};
use proptest::prelude::*;
#[path = "common/counting.rs"]
mod counting;
use counting::allocations;

const CONFIGS_A: [CableAConfig; 2] = [CableAConfig::A, CableAConfig::B];
const CONFIGS_B: [CableBConfig; 3] = [CableBConfig::A, CableBConfig::B, CableBConfig::C];

/// The radii of the figures: 0, 5, 10, 20 and 40 mm on every pulley.
const RADII_MM: [f64; 5] = [0.0, 5.0, 10.0, 20.0, 40.0];

fn sheave(r: PulleyRadii) -> SheaveModel {
    SheaveModel::new_in(&geometry(), r, &envelope()).expect("the reference crane takes these radii")
}

fn deg3(t: &Transitions) -> [f64; 3] {
    [t.theta1_star, t.theta2_star, t.theta2_star2].map(f64::to_degrees)
}

/// Deterministic uniform samples for the measured figures (proptest covers the property): the
/// project's one seeded generator, xoshiro256++, as the twin draws.
struct Rng(rand_xoshiro::Xoshiro256PlusPlus);

impl Rng {
    fn new(seed: u64) -> Self {
        use rand_xoshiro::rand_core::SeedableRng;
        Rng(rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed))
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        use rand_distr::Distribution;
        rand_distr::Uniform::new(lo, hi)
            .expect("a finite range")
            .sample(&mut self.0)
    }
}

/// Radius 0 gives the lengths, the configurations and the sin ν of Eq. (36) of the point model on a
/// 1° grid of Ω_s, in the configuration the geometry picks and in every configuration of Tables I–II.
#[test]
fn radius_zero_reproduces_the_point_model_in_every_configuration() {
    let pm = model();
    let sm = sheave(PulleyRadii::POINT);
    let s = &pm.s;
    let (mut max_len, mut max_nu) = (0.0f64, 0.0f64);
    for (t1, t2) in grid(&envelope(), 91) {
        let (p, q) = (pm.cables(t1, t2), sm.cables(t1, t2));
        assert_eq!(
            (p.a.config, p.b.config),
            (q.a.config, q.b.config),
            "at ({t1}, {t2})"
        );
        for (x, y) in [(p.a.length, q.a.length), (p.b.length, q.b.length)] {
            max_len = max_len.max((x - y).abs());
        }
        for c in CONFIGS_A {
            let (x, y) = (cable_a_in(s, t1, c), sm.cable_a_in(t1, c).to_cable_a(s));
            max_len = max_len.max((x.length - y.length).abs());
            max_len = max_len.max((x.segment - y.segment).abs());
            max_nu = max_nu.max((x.sin_nu_a - y.sin_nu_a).abs());
        }
        for c in CONFIGS_B {
            let (x, y) = (
                cable_b_in(s, t1, t2, c),
                sm.cable_b_in(t1, t2, c).to_cable_b(s),
            );
            for (u, v) in [
                (x.length, y.length),
                (x.l_bf, y.l_bf),
                (x.segment, y.segment),
            ] {
                max_len = max_len.max((u - v).abs());
            }
            max_nu = max_nu.max((x.sin_nu_b - y.sin_nu_b).abs());
            max_nu = max_nu.max((x.sin_nu_f - y.sin_nu_f).abs());
        }
    }
    println!(
        "radius 0: max |l_sheave - l_point| = {max_len:.3e} m, max |sin nu| error = {max_nu:.3e}"
    );
    assert!(max_len < 1e-12, "{max_len}");
    assert!(max_nu < 1e-12, "{max_nu}");
}

/// Radius 0 gives the closed-form transitions of Eq. (4)–(12) (transitions.rs) to 1e-9 rad.
#[test]
fn radius_zero_transitions_equal_eq_4_to_12() {
    let point = model().tr;
    let zero = sheave_transitions(&common::points(), &PulleyRadii::POINT).unwrap();
    for (a, b) in [
        (point.theta1_star, zero.theta1_star),
        (point.theta2_star, zero.theta2_star),
        (point.theta2_star2, zero.theta2_star2),
    ] {
        println!(
            "point {:.9} deg, sheave r=0 {:.9} deg, diff {:.2e} rad",
            a.to_degrees(),
            b.to_degrees(),
            a - b
        );
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
}

/// Central differences of ℓ with step h (θ2 held for ∂θ1 and vice versa).
fn fd_a(m: &SheaveModel, t1: f64, c: Option<CableAConfig>, h: f64) -> f64 {
    let l = |x| match c {
        Some(c) => m.cable_a_in(x, c).length,
        None => m.cable_a(x).length,
    };
    (l(t1 + h) - l(t1 - h)) / (2.0 * h)
}

fn fd_b(m: &SheaveModel, t1: f64, t2: f64, c: Option<CableBConfig>, h: f64) -> [f64; 2] {
    let l = |x, y| match c {
        Some(c) => m.cable_b_in(x, y, c).length,
        None => m.cable_b(x, y).length,
    };
    [
        (l(t1 + h, t2) - l(t1 - h, t2)) / (2.0 * h),
        (l(t1, t2 + h) - l(t1, t2 - h)) / (2.0 * h),
    ]
}

/// The worst |∂ℓ/∂θ − central difference| at one pose over every configuration, forced and chosen.
fn derivative_error(m: &SheaveModel, t1: f64, t2: f64) -> f64 {
    let h = 1e-6;
    let mut err = 0.0f64;
    for c in CONFIGS_A {
        let a: SheaveCableA = m.cable_a_in(t1, c);
        err = err.max((a.dl_dtheta1 - fd_a(m, t1, Some(c), h)).abs());
    }
    for c in CONFIGS_B {
        let b: SheaveCableB = m.cable_b_in(t1, t2, c);
        let fd = fd_b(m, t1, t2, Some(c), h);
        err = err.max((b.dl_dtheta1 - fd[0]).abs());
        err = err.max((b.dl_dtheta2 - fd[1]).abs());
    }
    // The configuration the geometry picks, away from a switch (a step across one is only C¹).
    let tr = &m.tr;
    let far = |x: f64, y: f64| (x - y).abs() > 1e-4;
    if far(t1, tr.theta1_star) && far(t2, tr.theta2_star) && far(t2, tr.theta2_star2) {
        let s = m.sheaves(t1, t2);
        let fd = fd_b(m, t1, t2, None, h);
        err = err.max((s.a.dl_dtheta1 - fd_a(m, t1, None, h)).abs());
        err = err.max((s.b.dl_dtheta1 - fd[0]).abs());
        err = err.max((s.b.dl_dtheta2 - fd[1]).abs());
    }
    err
}

/// ∂ℓ/∂θ1, ∂ℓ/∂θ2 of every configuration (the moment arms of the tangent spans) equal central
/// differences of the lengths, at 2000 random poses of Ω_s with random radii 0–40 mm.
#[test]
fn derivatives_equal_central_differences() {
    let env = envelope();
    let mut rng = Rng::new(14);
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        let r = PulleyRadii {
            d: rng.uniform(0.0, 0.04),
            f: rng.uniform(0.0, 0.04),
            h: rng.uniform(0.0, 0.04),
            i: rng.uniform(0.0, 0.04),
        };
        let m = SheaveModel::new(&geometry(), r).unwrap();
        let t1 = rng.uniform(env.theta_min[1], env.theta_max[1]);
        let t2 = rng.uniform(env.theta_min[2], env.theta_max[2]);
        worst = worst.max(derivative_error(&m, t1, t2));
    }
    println!("max |dl/dtheta - central difference (h = 1e-6)| = {worst:.3e} m/rad");
    assert!(worst < 1e-8, "{worst}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The derivative property for any radii 0–40 mm and any pose of Ω_s.
    #[test]
    fn derivatives_match_differences_for_any_radii(rd in 0.0f64..0.04, rf in 0.0f64..0.04,
            rh in 0.0f64..0.04, ri in 0.0f64..0.04, t1 in -0.698f64..0.698, t2 in -0.785f64..0.785) {
        let m = SheaveModel::new(&geometry(), PulleyRadii { d: rd, f: rf, h: rh, i: ri }).unwrap();
        let err = derivative_error(&m, t1, t2);
        prop_assert!(err < 1e-8, "{}", err);
    }

    /// Continuity and tangency at the transitions, and the configuration from the geometry agreeing
    /// with them, for any radii 0–40 mm.
    #[test]
    fn transitions_hold_for_any_radii(rd in 0.0f64..0.04, rf in 0.0f64..0.04,
            rh in 0.0f64..0.04, ri in 0.0f64..0.04, t1 in -0.698f64..0.698, t2 in -0.785f64..0.785) {
        let m = SheaveModel::new(&geometry(), PulleyRadii { d: rd, f: rf, h: rh, i: ri }).unwrap();
        let j = transition_jumps(&m, t1);
        prop_assert!(j.iter().all(|&x| x < 1e-11), "{:?}", j);
        prop_assert_eq!(m.configs(t1, t2), configs_from_angles(&m.tr, t1, t2));
    }
}

/// The configurations Tables I–II's "Condition" rows assign for the transitions `tr`.
fn configs_from_angles(tr: &Transitions, t1: f64, t2: f64) -> (CableAConfig, CableBConfig) {
    (
        CableAConfig::from_theta1(t1, tr),
        CableBConfig::from_theta2(t2, tr),
    )
}

/// At each transition (cable B's at shoulder angle `t1`): [tangency of the free span (|σ − r|),
/// the new pulley's wrap, the jump in ℓ, the jumps in ∂ℓ/∂θ1 and ∂ℓ/∂θ2] between the two
/// configurations it separates, each the largest over D, I and H.
fn transition_jumps(m: &SheaveModel, t1: f64) -> [f64; 4] {
    let tr = m.tr;
    let mut out = [0.0f64; 4];
    let mut grow = |k: usize, x: f64| out[k] = out[k].max(x.abs());
    let (a, b) = (
        m.cable_a_in(tr.theta1_star, CableAConfig::A),
        m.cable_a_in(tr.theta1_star, CableAConfig::B),
    );
    grow(0, a.clearance_d);
    grow(1, b.wrap_d);
    grow(2, a.length - b.length);
    grow(3, a.dl_dtheta1 - b.dl_dtheta1);
    for (t2, from, to) in [
        (tr.theta2_star, CableBConfig::A, CableBConfig::B),
        (tr.theta2_star2, CableBConfig::B, CableBConfig::C),
    ] {
        let (x, y) = (m.cable_b_in(t1, t2, from), m.cable_b_in(t1, t2, to));
        if from == CableBConfig::A {
            grow(0, x.clearance_i);
            grow(1, y.wrap[2]);
        } else {
            grow(0, x.clearance_h);
            grow(1, y.wrap[1]);
        }
        grow(2, x.length - y.length);
        grow(3, x.dl_dtheta1 - y.dl_dtheta1);
        grow(3, x.dl_dtheta2 - y.dl_dtheta2);
    }
    out
}

/// At the finite-radius transitions the free span is tangent to the next pulley (clearance 0, wrap
/// 0) and ℓ and ∂ℓ/∂θ agree between the two configurations (Eq. 14's property); stepping across
/// each switch by ±1e-9 rad in the configuration the geometry picks moves ℓ and ∂ℓ/∂θ by O(1e-9).
#[test]
fn length_and_rate_are_continuous_at_the_finite_radius_transitions() {
    for mm in RADII_MM {
        let m = sheave(PulleyRadii::uniform(mm * 1e-3));
        let tr = m.tr;
        let mut worst = [0.0f64; 4];
        for t1 in [-0.6, -0.2, 0.0, 0.3, 0.6] {
            let j = transition_jumps(&m, t1);
            for k in 0..4 {
                worst[k] = worst[k].max(j[k]);
            }
        }
        // Across each switch, in the configuration the geometry picks.
        let e = 1e-9;
        let (lo, hi) = (m.cable_a(tr.theta1_star - e), m.cable_a(tr.theta1_star + e));
        assert_eq!((lo.config, hi.config), (CableAConfig::B, CableAConfig::A));
        let mut step = [
            (lo.length - hi.length).abs(),
            (lo.dl_dtheta1 - hi.dl_dtheta1).abs(),
        ];
        for (t2, below, above) in [
            (tr.theta2_star, CableBConfig::B, CableBConfig::A),
            (tr.theta2_star2, CableBConfig::C, CableBConfig::B),
        ] {
            let (lo, hi) = (m.cable_b(0.1, t2 - e), m.cable_b(0.1, t2 + e));
            assert_eq!((lo.config, hi.config), (below, above), "r = {mm} mm");
            step[0] = step[0].max((lo.length - hi.length).abs());
            step[1] = step[1].max((lo.dl_dtheta1 - hi.dl_dtheta1).abs());
            step[1] = step[1].max((lo.dl_dtheta2 - hi.dl_dtheta2).abs());
        }
        let [d, i, h] = deg3(&tr);
        println!(
            "r = {mm:>4} mm: theta1* = {d:.6}, theta2* = {i:.6}, theta2** = {h:.6} deg; at the transition: |sigma - r| {:.1e} m, wrap {:.1e} rad, jump l {:.1e} m, jump dl/dtheta {:.1e} m/rad; across +-1e-9 rad: dl {:.1e} m, d(dl/dtheta) {:.1e} m/rad",
            worst[0], worst[1], worst[2], worst[3], step[0], step[1]
        );
        assert!(worst[0] < 1e-12 && worst[1] < 1e-11, "{worst:?}");
        assert!(worst[2] < 1e-12 && worst[3] < 1e-12, "{worst:?}");
        assert!(step[0] < 5e-9 && step[1] < 5e-9, "{step:?}");
    }
}

/// The configuration the geometry picks (a span that would cut into a pulley rests on it) is the one
/// Tables I–II's "Condition" rows give for the finite-radius transitions, on a 0.25° grid of Ω_s and
/// 1e-9 rad either side of every transition.
#[test]
fn configuration_from_the_geometry_agrees_with_the_transitions() {
    let env = envelope();
    for mm in RADII_MM {
        let m = sheave(PulleyRadii::uniform(mm * 1e-3));
        let tr = m.tr;
        for (t1, t2) in grid(&env, 321) {
            assert_eq!(
                m.configs(t1, t2),
                configs_from_angles(&tr, t1, t2),
                "r = {mm} mm at ({t1}, {t2})"
            );
        }
        for e in [-1e-9, 1e-9] {
            for t1 in [tr.theta1_star + e, -0.5, 0.5] {
                for t2 in [tr.theta2_star + e, tr.theta2_star2 + e] {
                    assert_eq!(m.configs(t1, t2), configs_from_angles(&tr, t1, t2));
                }
            }
        }
    }
}

/// Cross-check, not a fit: with all four radii 0.02 m the physics twin's wrap model (`lsms validate`
/// of the twin, crates/twin/src/cable.rs) finds contact at θ1* = −22.08695° (D), θ2* = +41.89720° (I)
/// and θ2** = −31.26006° (H); the closed form here is an independent computation of the same angles.
#[test]
fn twin_contact_angles_at_20_mm_are_reproduced() {
    let got = deg3(&sheave(PulleyRadii::uniform(0.02)).tr);
    let twin = [-22.08695, 41.89720, -31.26006];
    for (g, t) in got.iter().zip(twin) {
        assert!((g - t).abs() < 0.01, "{got:?} vs the twin's {twin:?}");
    }
}

/// With equal radii and sides on F, H and I the common tangent at θ2** is the centre line offset by
/// r, so θ2** is the point model's; θ1* and θ2* move up with r (the spans bear on the far side).
#[test]
fn equal_radii_keep_theta2_star2_and_move_the_others() {
    let point = model().tr;
    let mut prev = point;
    for mm in &RADII_MM[1..] {
        let m = sheave(PulleyRadii::uniform(mm * 1e-3));
        for p in Pulley::ALL {
            assert_eq!(
                m.side(p),
                -1.0,
                "the reference crane carries every cable on the right"
            );
        }
        assert!((m.tr.theta2_star2 - point.theta2_star2).abs() < 1e-12);
        assert!(m.tr.theta1_star > prev.theta1_star && m.tr.theta2_star > prev.theta2_star);
        prev = m.tr;
    }
    // Unequal F and H radii do move θ2**.
    let r = PulleyRadii {
        h: 0.03,
        ..PulleyRadii::uniform(0.02)
    };
    assert!((sheave(r).tr.theta2_star2 - point.theta2_star2).abs() > 1e-4);
}

/// Bad radii and radii the geometry cannot take are typed errors that name the pulley and the value.
#[test]
fn bad_input_is_a_typed_error_naming_the_pulley_and_the_value() {
    let g = geometry();
    let env = envelope();
    let with = |p: Pulley, r: f64| {
        let mut radii = PulleyRadii::uniform(0.02);
        match p {
            Pulley::D => radii.d = r,
            Pulley::F => radii.f = r,
            Pulley::H => radii.h = r,
            Pulley::I => radii.i = r,
        }
        radii
    };
    for (p, r) in [
        (Pulley::H, -0.01),
        (Pulley::F, f64::NAN),
        (Pulley::D, f64::INFINITY),
        (Pulley::I, -0.0 - 1e-300),
    ] {
        let e = SheaveModel::new(&g, with(p, r)).unwrap_err();
        assert!(
            matches!(e, SheaveError::InvalidRadius { pulley, radius } if pulley == p && radius.to_bits() == r.to_bits()),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("pulley {p}")) && msg.contains(&format!("{r}")),
            "{msg}"
        );
        let again = sheave_transitions(&g.points, &with(p, r)).unwrap_err();
        assert_eq!(again.to_string(), msg);
    }
    // E inside D (d_DE = 0.3645 m), J inside I (d_IJ = 0.3376 m), H and I overlapping (0.3204 m).
    let e = SheaveModel::new(&g, with(Pulley::D, 0.4)).unwrap_err();
    assert!(
        matches!(e, SheaveError::PointInsidePulley { point: Point::E, pulley: Pulley::D, radius, .. } if radius == 0.4),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("point E lies inside pulley D"),
        "{e}"
    );
    let e = SheaveModel::new(&g, with(Pulley::I, 0.35)).unwrap_err();
    assert!(
        matches!(
            e,
            SheaveError::PointInsidePulley {
                point: Point::J,
                pulley: Pulley::I,
                ..
            }
        ),
        "{e:?}"
    );
    let r = PulleyRadii {
        h: 0.17,
        i: 0.17,
        ..PulleyRadii::POINT
    };
    let e = SheaveModel::new(&g, r).unwrap_err();
    assert!(
        matches!(e, SheaveError::PulleysOverlap { first: Pulley::H, second: Pulley::I, radii, .. } if (radii - 0.34).abs() < 1e-15),
        "{e:?}"
    );
    assert!(e.to_string().contains("pulleys H and I overlap"), "{e}");
    // 0.1 m sheaves: the model exists, but θ2* moves out of Ω_s's elbow range (to 53.68°).
    let m = SheaveModel::new(&g, PulleyRadii::uniform(0.1)).unwrap();
    let e = m.check_envelope(&env).unwrap_err();
    assert!(
        matches!(e, SheaveError::TransitionOutsideEnvelope { spreader: Spreader::I, joint: Joint::Elbow, radius, angle_deg, .. }
            if radius == 0.1 && (angle_deg - 53.68).abs() < 0.01),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("spreader I (theta2*) with radius 0.1 m"),
        "{e}"
    );
    assert_eq!(
        SheaveModel::new_in(&g, PulleyRadii::uniform(0.1), &env).unwrap_err(),
        e
    );
}

/// The reference crane with spool `spool` (A or B) moved to `gap` outside the orbit of pulley
/// `centre` (D or F, in {1}) about C, its closest approach at θ1 = `at_deg`.
fn spool_near(spool: Point, centre: Point, at_deg: f64, gap: f64) -> lsms_control::Geometry {
    let mut g = geometry();
    let q = nalgebra::Vector2::new(g.points[centre].x, g.points[centre].y);
    let (s, c) = at_deg.to_radians().sin_cos();
    let u = q / q.norm();
    // X − C in {0}'s plane coordinates (x, −z): the pulley's direction turned by θ1, at |CX| + gap.
    let x0 = nalgebra::Vector2::new(c * u.x - s * u.y, s * u.x + c * u.y) * (q.norm() + gap);
    g.points[spool] = Vec3::new(g.points.c.x + x0.x, 0.0, g.points.c.z - x0.y);
    g
}

/// Geometry without a transition, and a spool that passes inside its pulley within Ω_s.
#[test]
fn missing_transitions_and_moving_overlaps_are_typed_errors() {
    let env = envelope();
    // Spool A 1 cm outside D's orbit: the point model still has θ1*, but the line from E tangent to
    // a 2 cm sheave D on its far side never reaches A's orbit before D. (An orbit of A that passes
    // inside D always ends here: the far-side tangent then leaves the orbit before D.)
    let g = spool_near(Point::A, Point::D, -30.0, 0.01);
    assert!(lsms_control::AnalyticModel::new(&g).is_ok());
    let e = SheaveModel::new(&g, PulleyRadii::uniform(0.02)).unwrap_err();
    assert_eq!(
        e,
        SheaveError::NoTransition {
            spreader: Spreader::D,
            radius: 0.02
        }
    );
    assert!(
        e.to_string()
            .contains("spreader D (theta1*) with radius 0.02 m"),
        "{e}"
    );
    // Spool B 1 cm outside F's orbit, closest at θ1 = 30°: the transitions do not involve B, so the
    // model exists, but over Ω_s the spool passes inside a 2 cm F.
    let g = spool_near(Point::B, Point::F, 30.0, 0.01);
    let m = SheaveModel::new(&g, PulleyRadii::uniform(0.02)).unwrap();
    let e = m.check_envelope(&env).unwrap_err();
    assert!(
        matches!(e, SheaveError::PointInsidePulley { point: Point::B, pulley: Pulley::F, distance, radius }
            if (distance - 0.01).abs() < 1e-9 && radius == 0.02),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("point B lies inside pulley F"),
        "{e}"
    );
    // Outside Ω_s's shoulder range the same crane is fine.
    let narrow = lsms_control::SafeEnvelope {
        theta_min: [env.theta_min[0], -0.698, env.theta_min[2]],
        theta_max: [env.theta_max[0], 0.3, env.theta_max[2]],
    };
    assert_eq!(m.check_envelope(&narrow), Ok(()));
}

/// Evaluating both cables (every configuration, the point model's view and the details) performs no
/// heap allocation, so the control step can use it.
#[test]
fn evaluation_does_not_allocate() {
    let m = sheave(PulleyRadii::uniform(0.02));
    let points: Vec<(f64, f64)> = grid(&envelope(), 41).collect();
    let before = allocations();
    let mut sum = 0.0;
    for &(t1, t2) in &points {
        let c = m.cables(t1, t2);
        let s = m.sheaves(t1, t2);
        sum += c.a.sin_nu_a + c.b.sin_nu_f + s.b.length + s.a.length;
        sum +=
            m.cable_b_in(t1, t2, CableBConfig::C).length + m.cable_a_in(t1, CableAConfig::B).length;
    }
    let after = allocations();
    // The counter sees this thread's allocations.
    drop(std::hint::black_box(Box::new(sum)));
    assert_eq!(allocations(), after + 1);
    assert!(sum.is_finite());
    assert_eq!(
        after - before,
        0,
        "allocations during {} evaluations",
        points.len()
    );
}

/// The paper's law evaluated with sheaves of radius 0 commands what it commands with point pulleys
/// (Eq. 23, 24, 27 with d sin ν = −∂ℓ/∂θ).
#[test]
fn the_control_law_with_zero_radius_sheaves_equals_the_papers() {
    use lsms_control::{Controller, Gains, PulleyRadii, SheaveModel};
    let g = common::geometry();
    let point = Controller::new(lsms_control::AnalyticModel::new(&g).unwrap(), Gains::PAPER);
    let sheave = Controller::with_sheaves(
        point.model,
        SheaveModel::new(&g, PulleyRadii::POINT).unwrap(),
        Gains::PAPER,
    );
    let mut worst = 0.0f64;
    for i in 0..=40 {
        for j in 0..=45 {
            let th = [
                0.1,
                (-40.0 + 2.0 * i as f64).to_radians(),
                (-45.0 + 2.0 * j as f64).to_radians(),
            ];
            let d = [0.0, th[1] + 0.01, th[2] - 0.02];
            let rate = [0.01, 0.02, -0.03];
            let a = point.command(&th, &d, &rate);
            let b = sheave.command(&th, &d, &rate);
            assert_eq!((a.config_a, a.config_b), (b.config_a, b.config_b), "{th:?}");
            for k in 0..3 {
                let rel = (a.omega_c[k] - b.omega_c[k]).abs() / a.omega_c[k].abs().max(1e-9);
                worst = worst.max(rel);
            }
        }
    }
    assert!(worst < 1e-9, "largest relative difference {worst}");
}

/// Theorem 2 for a sheave belief: with radius 0 its sin ν ranges and ultimate bound are the point
/// model's (to the grid's resolution); with 20 mm sheaves the bound is finite and the conditions hold.
#[test]
fn theorem2_takes_the_sheave_belief() {
    use lsms_control::bounds::{theorem2, theorem2_for, Theorem2Inputs};
    use lsms_control::{AnalyticModel, Controller, Gains, PulleyRadii, SheaveModel};
    let g = common::geometry();
    let env = common::envelope();
    let point = Controller::new(AnalyticModel::new(&g).unwrap(), Gains::PAPER);
    let inputs = Theorem2Inputs {
        epsilon: 0.005,
        xi: 0.9,
        mu: 0.9,
        delta_bar: 3.0f64.hypot(3.0),
        theta_d_bar: 0.1,
        e_initial: 0.0,
    };
    let p = theorem2(&point.model, &env, &Gains::PAPER, &inputs);
    let zero = Controller::with_sheaves(
        point.model,
        SheaveModel::new(&g, PulleyRadii::POINT).unwrap(),
        Gains::PAPER,
    );
    let z = theorem2_for(&zero, &env, &inputs);
    let rel = (z.ultimate_bound - p.ultimate_bound).abs() / p.ultimate_bound;
    assert!(
        rel < 0.01,
        "bounds {} vs {} (rel {rel})",
        z.ultimate_bound,
        p.ultimate_bound
    );
    let twenty = Controller::with_sheaves(
        point.model,
        SheaveModel::new(&g, PulleyRadii::uniform(0.02)).unwrap(),
        Gains::PAPER,
    );
    let t = theorem2_for(&twenty, &env, &inputs);
    assert!(t.ultimate_bound.is_finite() && t.ultimate_bound > 0.0);
    assert!(t.conditions_met && t.gain_ratio_ok);
}
