//! The sampled closed loop's stability (`lsms_model::stability`): the L35 the twin flies is stable
//! over Ω_s, the discretization reproduces Lemma 1's poles in the rigid limit, the margins mean what
//! they say, the 3× crane on the L35's cables is unstable, and bad parameters are refused.

use lsms_control::statics::{static_tensions, LinkMass};
use lsms_control::{Cable, Gains};
use lsms_model::belief::{nominal_controller, CableGeometry, HARDWARE_EPSILON};
use lsms_model::stability::*;
use lsms_model::CraneModel;

/// Poses across Ω_s of the L35 (rad): the centre, the corners, and the spreader regions.
const POSES: [[f64; 3]; 5] = [
    [0.0, 0.0, 0.0],
    [0.0, 0.5, 0.5],
    [0.0, -0.6, -0.7],
    [0.0, 0.6, -0.7],
    [0.0, -0.6, 0.7],
];

fn l35() -> CraneModel {
    CraneModel::builtin()
}

/// The controller of the hardware profile: the ε-perturbed belief, point pulleys, the paper's gains.
fn hardware_law(crane: &CraneModel) -> lsms_control::Controller {
    nominal_controller(crane, HARDWARE_EPSILON, CableGeometry::Point, Gains::PAPER).unwrap()
}

/// The L35 scaled 3× in every length (inertias × 9, spools and pulleys × 3) but on the L35's own
/// cables: `scale_urdf_text` multiplies EA and damping by 3, which is put back.
fn scaled_on_l35_cables() -> CraneModel {
    let base = l35();
    let text = lsms_model::family::scale_urdf_text(lsms_model::BUILTIN_URDF, 3.0).unwrap();
    let mut big = CraneModel::from_urdf_str(&text).unwrap();
    for c in 0..2 {
        big.cables[c].ea = base.cables[c].ea;
        big.cables[c].damping = base.cables[c].damping;
    }
    big
}

/// Every eigenvalue of a closed loop, largest modulus first.
fn spectrum(m: &nalgebra::DMatrix<f64>) -> Vec<nalgebra::Complex<f64>> {
    let mut z: Vec<_> = m.complex_eigenvalues().iter().copied().collect();
    z.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    z
}

/// The hardware L35 with the paper's gains is stable on a 9 × 9 grid over Ω_s (the twin flies it):
/// every |z| < 1, the worst growth rate negative, and the worst pose's report is the one
/// `analyse` gives there.
#[test]
fn the_l35_on_hardware_is_stable_across_omega_s() {
    let crane = l35();
    let law = hardware_law(&crane);
    let p = LoopParams::HARDWARE;
    let w = analyse_grid(&crane, &law, &p, 9, 9).unwrap();
    assert_eq!((w.poses, w.unstable), (81, 0));
    assert!(
        w.report.stable && w.report.max_modulus < 1.0,
        "{:?}",
        w.report
    );
    assert!(w.report.growth_rate < 0.0, "{:?}", w.report);
    let again = analyse(&crane, &law, &p, w.report.theta).unwrap();
    assert_eq!(again, w.report);
    // A "trajectory" of poses: the worst is the one of largest |z|.
    let t = analyse_trajectory(&crane, &law, &p, &POSES).unwrap();
    assert_eq!((t.poses, t.unstable), (POSES.len(), 0));
    for th in POSES {
        let r = analyse(&crane, &law, &p, th).unwrap();
        assert!(r.stable && r.max_modulus <= t.report.max_modulus, "{r:?}");
    }
    assert!(t.report.max_modulus <= w.report.max_modulus);
    assert_eq!(
        analyse_trajectory(&crane, &law, &p, &[]).unwrap_err(),
        StabilityError::NoPoses
    );
}

/// The gain margin of the hardware L35 exceeds 1 at every pose and is where |z| crosses 1 (stable
/// just below it, unstable just above); the growth rate is negative; the cable mode is the lightly
/// damped one of a few hertz; the delay margin is at least one period.
#[test]
fn the_l35s_gain_margin_exceeds_one_and_its_modes_decay() {
    let crane = l35();
    let law = hardware_law(&crane);
    for th in POSES {
        let lin = linearize(&crane, &law, &LoopParams::HARDWARE, th).unwrap();
        let r = report(&lin).unwrap();
        assert!(r.gain_margin > 1.0 && r.growth_rate < 0.0, "{r:?}");
        let radius = |k: f64| dominant_eigenvalue(lin.closed_loop(k)).unwrap().norm();
        assert!(radius(r.gain_margin * (1.0 - 1e-3)) < 1.0, "{r:?}");
        assert!(radius(r.gain_margin * (1.0 + 1e-3)) >= 1.0, "{r:?}");
        assert!(r.delay_margin.is_some_and(|d| d >= 1), "{r:?}");
        let m = r.cable_mode;
        assert!(
            (1.0..10.0).contains(&m.frequency_hz) && (0.05..0.5).contains(&m.damping_ratio),
            "{r:?}"
        );
        assert!(r.tensions.iter().all(|t| *t > 0.0));
    }
}

/// The single-mode picture behind the margin: a velocity-commanded spool (an integrator) against a
/// cable mode M θ̈ + C θ̇ + K θ = K ℓ + C ℓ̇ under κ has the characteristic polynomial
/// M s³ + C s² + (K + κ C) s + κ K, stable (Routh) iff κ < 2ζω_n/(1 − 4ζ²). With ideal motors at a
/// high rate (sampling and lag negligible) the computed gain margin is that bound over κ within 10 %
/// (the rest: the second, stiffer mode and the coupling of shoulder and elbow).
#[test]
fn the_gain_margin_matches_the_single_mode_routh_bound() {
    for crane in [l35(), scaled_on_l35_cables()] {
        let law = hardware_law(&crane);
        let p = LoopParams {
            control_hz: 20_000.0,
            motor_tau: 0.0,
            ..LoopParams::HARDWARE
        };
        for th in POSES {
            let r = analyse(&crane, &law, &p, th).unwrap();
            let (wn, z) = (
                r.cable_mode.frequency_hz * std::f64::consts::TAU,
                r.cable_mode.damping_ratio,
            );
            let bound = 2.0 * z * wn / (1.0 - 4.0 * z * z) / Gains::PAPER.kappa1;
            assert!(
                (r.gain_margin / bound - 1.0).abs() < 0.1,
                "{}: {th:?}: margin {} vs Routh {bound}",
                crane.name,
                r.gain_margin
            );
        }
    }
}

/// Ideal motors, point pulleys and cables 10³ × stiffer (and damped, c/EA kept): the plant is
/// Eq. (18)–(20)'s kinematics to 1e-6.
fn rigid_ideal() -> LoopParams {
    LoopParams {
        ea_scale: 1e3,
        damping_scale: 1e3,
        motor_tau: 0.0,
        pulley_radius: Some(0.0),
        ..LoopParams::HARDWARE
    }
}

/// The discretization: with ideal motors and cables 10³ × stiffer (and damped, c/EA kept) the plant
/// is Eq. (18)–(20)'s kinematics, whose zero-order-hold loop under Eq. (23)–(27) has the poles
/// z_i = 1 − κ_i T_s exactly (ė = −κ e sampled and held; ε = 0, so the law inverts the plant): the
/// three slowest eigenvalues are those to 1e-6 (the cables' residual compliance), hence within
/// (κ T_s)²/2 + 1e-6 of Lemma 1's e^{−κ_i T_s}. Every other eigenvalue is faster.
#[test]
fn rigid_cables_and_ideal_motors_give_lemma_1s_poles() {
    let crane = l35();
    let law = nominal_controller(&crane, 0.0, CableGeometry::Point, Gains::PAPER).unwrap();
    let p = rigid_ideal();
    let ts = p.period();
    let mut want: Vec<f64> = Gains::PAPER.as_array().to_vec();
    want.sort_by(|a, b| a.total_cmp(b));
    for th in POSES {
        let lin = linearize(&crane, &law, &p, th).unwrap();
        let z = spectrum(&lin.closed_loop(1.0));
        for (i, kappa) in want.iter().enumerate() {
            let zi = z[i];
            assert!(zi.im.abs() < 1e-9, "{th:?}: {zi}");
            assert!(
                (zi.re - (1.0 - kappa * ts)).abs() < 1e-6,
                "{th:?}: {zi} κ {kappa}"
            );
            let lemma = (-kappa * ts).exp();
            assert!(
                (zi.re - lemma).abs() < 0.5 * (kappa * ts).powi(2) + 1e-6,
                "{th:?}: {zi} vs {lemma}"
            );
        }
        assert!(
            z[3].norm() < 1.0 - 2.0 * want[2] * ts,
            "{th:?}: {:?}",
            &z[..4]
        );
    }
}

/// An augmented law's states enter the loop as the law's own sampled model says: with ideal motors
/// and cables 10³ × stiffer the plant is θ[k+1] = θ[k] + T_s u[k] per joint, and every slow pole
/// (|z| > 0.9) of that plant under the paper's term plus the augmentation's F, G, H, D
/// (`lsms_control::sampled`, itself checked against the laws in `lsms-control`'s tests) is a pole
/// of the assembled loop, to the cables' residual compliance; the delayed loop at d = 0 is the
/// loop itself, and each period of delay adds three states.
#[test]
fn an_augmented_laws_states_enter_the_loop_as_its_sampled_model_says() {
    use lsms_control::{IntegralAugmented, IntegralParams, L1Augmented, L1Params, Linearizable};
    let crane = l35();
    let paper = nominal_controller(&crane, 0.0, CableGeometry::Point, Gains::PAPER).unwrap();
    let p = rigid_ideal();
    let ts = p.period();
    let l1 = L1Augmented::new(paper, L1Params::default()).unwrap();
    let integral = IntegralAugmented::new(paper, IntegralParams::default()).unwrap();
    let laws: [(&str, &dyn Linearizable); 2] = [("l1", &l1), ("integral", &integral)];
    let kappa = Gains::PAPER.as_array();
    for (name, law) in laws {
        let aug = law.sampled_augmentation(ts).unwrap();
        let n = aug.states() / 3;
        // Joint i alone: (e_i, z_i) with e' = e + T_s (−κ e + H z + D e), z' = F z + G e.
        let mut want = Vec::new();
        for i in 0..3 {
            let mut m = nalgebra::DMatrix::<f64>::zeros(1 + n, 1 + n);
            m[(0, 0)] = 1.0 + ts * (-kappa[i] + aug.d[(i, i)]);
            for c in 0..n {
                m[(0, 1 + c)] = ts * aug.h[(i, n * i + c)];
                m[(1 + c, 0)] = aug.g[(n * i + c, i)];
                for r in 0..n {
                    m[(1 + r, 1 + c)] = aug.f[(n * i + r, n * i + c)];
                }
            }
            want.extend(spectrum(&m).into_iter().filter(|z| z.norm() > 0.9));
        }
        assert!(want.len() >= 6, "{name}: {want:?}");
        for th in POSES {
            let lin = linearize(&crane, law, &p, th).unwrap();
            assert_eq!(lin.closed_loop_dim(), N_STATE + 3 * n);
            let cl = lin.closed_loop(1.0);
            assert_eq!((lin.delayed_closed_loop(0) - &cl).norm(), 0.0);
            assert_eq!(lin.delayed_closed_loop(2).nrows(), N_STATE + 3 * n + 6);
            let got = spectrum(&cl);
            for w in &want {
                let d = got
                    .iter()
                    .map(|g| (g - w).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    d < 1e-5,
                    "{name} at {th:?}: pole {w} is {d} from the loop's"
                );
            }
            assert!(got[0].norm() < 1.0, "{name} at {th:?}: {}", got[0]);
        }
    }
}

/// The zero-order hold is exact: the motor-lag block of Φ, Γ is the closed form e^{−T/τ}, and the
/// waist (θ̇0 = i0 ω0 behind the lag) integrates it exactly.
#[test]
fn the_zero_order_hold_is_exact_for_the_motor_lag() {
    let crane = l35();
    let law = hardware_law(&crane);
    let p = LoopParams::HARDWARE;
    let lin = linearize(&crane, &law, &p, [0.3, 0.1, -0.2]).unwrap();
    let (ts, tau, i0) = (p.period(), p.motor_tau, crane.waist.gear_ratio);
    let a = (-ts / tau).exp();
    for i in 0..3 {
        let w = X_OMEGA0 + i;
        assert!((lin.phi[(w, w)] - a).abs() < 1e-13);
        assert!((lin.gamma[(w, i)] - (1.0 - a)).abs() < 1e-13);
    }
    assert!((lin.phi[(X_THETA0, X_OMEGA0)] - i0 * tau * (1.0 - a)).abs() < 1e-14);
    assert!((lin.gamma[(X_THETA0, 0)] - i0 * (ts - tau * (1.0 - a))).abs() < 1e-14);
    // The law: ∂ω_0c/∂θ0 = −κ0/i0 (Eq. 23), and cable A's command does not read the elbow (Eq. 24).
    assert!((lin.k[(0, X_THETA0)] + Gains::PAPER.kappa0 / i0).abs() < 1e-6);
    assert_eq!(lin.k[(1, X_THETA1 + 1)], 0.0);
    // No extra delay: the delayed loop of 0 periods is Φ + Γ K.
    let d0 = lin.delayed_closed_loop(0);
    assert_eq!(d0.nrows(), N_STATE);
    assert!((d0 - lin.closed_loop(1.0)).norm() == 0.0);
    assert_eq!(lin.delayed_closed_loop(4).nrows(), N_STATE + 4 * N_INPUT);
}

/// The static tensions of the linearization (Gᵀ T* = Q_g from the URDF's links) are those of the
/// control crate's independent moment balance (`lsms_control::statics`) for point pulleys.
#[test]
fn the_equilibrium_tensions_are_the_static_moment_balance() {
    let crane = l35();
    let law = hardware_law(&crane);
    let p = LoopParams {
        pulley_radius: Some(0.0),
        ..LoopParams::HARDWARE
    };
    let mass = |b: usize| LinkMass {
        mass: crane.links[b].mass,
        com: crane.links[b].com,
    };
    for th in POSES {
        let lin = linearize(&crane, &law, &p, th).unwrap();
        let want = static_tensions(
            &crane.geometry.points,
            &crane.analytic(),
            &mass(1),
            &mass(2),
            p.payload_kg,
            p.gravity,
            th[1],
            th[2],
        );
        assert!(
            (lin.tensions[0] - want.t_a).abs() < 1e-9 * want.t_a,
            "{th:?}"
        );
        assert!(
            (lin.tensions[1] - want.t_b).abs() < 1e-9 * want.t_b,
            "{th:?}"
        );
    }
}

/// The L35 scaled 3× on the L35's own cables (the crane the project lead saw oscillate with growing
/// tension and go slack in the twin): unstable at every pose of Ω_s, by an oscillatory mode at the
/// cable mode's frequency (a couple of hertz) growing at a few tenths per second; no gain factor
/// ≥ 0.8 stabilizes it; no delay margin. Not the lag nor the sampling: ideal motors at 20 kHz are
/// unstable too. The exact family member (EA and damping × 3) is stable, and so is the crane with 3×
/// the damping alone, while 3× the EA alone is not (the bound 2ζω_n = C/M does not depend on K).
#[test]
fn the_scaled_crane_on_the_l35s_cables_is_unstable() {
    let big = scaled_on_l35_cables();
    let law = hardware_law(&big);
    let hw = LoopParams::HARDWARE;
    let w = analyse_grid(&big, &law, &hw, 5, 5).unwrap();
    assert_eq!(w.unstable, w.poses);
    let r = analyse(&big, &law, &hw, [0.0; 3]).unwrap();
    assert!(!r.stable && r.max_modulus > 1.0, "{r:?}");
    assert!((0.2..2.0).contains(&r.growth_rate), "{r:?}");
    assert!((1.0..3.0).contains(&r.frequency_hz), "{r:?}");
    assert!(
        (r.frequency_hz / r.cable_mode.frequency_hz - 1.0).abs() < 0.1,
        "{r:?}"
    );
    assert!(r.gain_margin < 0.8 && r.delay_margin.is_none(), "{r:?}");
    let ideal_fast = LoopParams {
        control_hz: 20_000.0,
        motor_tau: 0.0,
        ..hw
    };
    assert!(!analyse(&big, &law, &ideal_fast, [0.0; 3]).unwrap().stable);
    let damped = LoopParams {
        damping_scale: 3.0,
        ..hw
    };
    assert!(analyse(&big, &law, &damped, [0.0; 3]).unwrap().stable);
    let stiff = LoopParams {
        ea_scale: 3.0,
        ..hw
    };
    assert!(!analyse(&big, &law, &stiff, [0.0; 3]).unwrap().stable);
    let text = lsms_model::family::scale_urdf_text(lsms_model::BUILTIN_URDF, 3.0).unwrap();
    let exact = CraneModel::from_urdf_str(&text).unwrap();
    let w = analyse_grid(&exact, &hardware_law(&exact), &hw, 5, 5).unwrap();
    assert_eq!(w.unstable, 0, "{:?}", w.report);
}

/// Bad loop parameters are refused with one line naming the parameter and its value; so are a
/// non-finite pose and a pose where gravity leaves the cables slack.
#[test]
fn bad_loop_params_are_refused() {
    let crane = l35();
    let law = hardware_law(&crane);
    let hw = LoopParams::HARDWARE;
    let cases: [(LoopParams, &str, f64); 10] = [
        (
            LoopParams {
                control_hz: 0.0,
                ..hw
            },
            "control_hz",
            0.0,
        ),
        (
            LoopParams {
                control_hz: -400.0,
                ..hw
            },
            "control_hz",
            -400.0,
        ),
        (
            LoopParams {
                control_hz: f64::INFINITY,
                ..hw
            },
            "control_hz",
            f64::INFINITY,
        ),
        (
            LoopParams {
                motor_tau: -0.015,
                ..hw
            },
            "motor_tau",
            -0.015,
        ),
        (
            LoopParams {
                motor_tau: f64::NAN,
                ..hw
            },
            "motor_tau",
            f64::NAN,
        ),
        (
            LoopParams {
                ea_scale: 0.0,
                ..hw
            },
            "ea_scale",
            0.0,
        ),
        (
            LoopParams {
                damping_scale: -1.0,
                ..hw
            },
            "damping_scale",
            -1.0,
        ),
        (
            LoopParams {
                payload_kg: f64::NAN,
                ..hw
            },
            "payload_kg",
            f64::NAN,
        ),
        (
            LoopParams {
                gravity: f64::NEG_INFINITY,
                ..hw
            },
            "gravity",
            f64::NEG_INFINITY,
        ),
        (
            LoopParams {
                pulley_radius: Some(-0.02),
                ..hw
            },
            "pulley_radius",
            -0.02,
        ),
    ];
    for (p, name, value) in cases {
        let e = analyse(&crane, &law, &p, [0.0; 3]).unwrap_err();
        assert!(
            matches!(e, StabilityError::Param { name: n, .. } if n == name),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains(name) && msg.contains(&format!("{value}")) && !msg.contains('\n'),
            "{msg}"
        );
    }
    let e = analyse(&crane, &law, &hw, [0.0, f64::NAN, 0.0]).unwrap_err();
    assert!(matches!(e, StabilityError::Pose(_)), "{e:?}");
    let weightless = LoopParams { gravity: 0.0, ..hw };
    let e = analyse(&crane, &law, &weightless, [0.0; 3]).unwrap_err();
    assert!(
        matches!(
            e,
            StabilityError::Slack {
                cable: Cable::A,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("slack"), "{e}");
}
