//! Integration tests of the physics twin (crates/twin): Rapier multibody, cables over pulley
//! colliders, spools (Eq. 13), motors, waist (Eq. 18), faults, validation against the analytic model.

use lsms_control::{Cable, Joint, Pulley};
use lsms_model::{default_urdf_path, CraneModel};
use lsms_sim::validate::{run_validation, ValidateOptions, QUASI_STATIC_HZ};
use lsms_twin::motor::{MotorModel, SpeedError};
use lsms_twin::sensor::SensorModel;
use lsms_twin::twin::{Twin, TwinEvent, TwinOptions, WaistFriction};
use nalgebra::Vector3;

fn model() -> CraneModel {
    CraneModel::from_file(default_urdf_path()).expect("assets/lsms.urdf loads")
}

fn deg(d: f64) -> f64 {
    d.to_radians()
}

#[test]
fn cable_forces_on_the_whole_crane_sum_to_zero() {
    let m = model();
    for (radius, theta) in [
        (None, [0.0, deg(-30.0), deg(-35.0)]),
        (Some(0.0), [0.3, deg(10.0), deg(20.0)]),
        (None, [0.0, deg(30.0), deg(42.0)]),
        (Some(0.05), [-0.5, deg(-38.0), deg(0.0)]),
    ] {
        let mut twin = Twin::new(
            &m,
            TwinOptions {
                pulley_radius: radius,
                initial_theta: theta,
                ..TwinOptions::default()
            },
        )
        .unwrap();
        for _ in 0..50 {
            twin.step(&[0.5, 1.0, 1.0]).unwrap();
        }
        let mut f = Vector3::zeros();
        let mut tau = Vector3::zeros();
        let mut scale = 0.0f64;
        for c in Cable::ALL {
            assert!(
                twin.state().tension[c.index()] > 0.0,
                "cable {c} taut at {theta:?}"
            );
            for af in twin.cable_forces(c) {
                f += af.force;
                tau += af.point.cross(&af.force);
                scale = scale.max(af.force.norm());
            }
        }
        assert!(scale > 1.0);
        assert!(f.norm() < 1e-9 * scale, "net cable force {f} at {theta:?}");
        assert!(
            tau.norm() < 1e-9 * scale,
            "net cable moment {tau} at {theta:?}"
        );
        // Pulley contact forces are T (u_out − u_in) and vanish off contact.
        for p in &twin.state().pulleys {
            if !p.in_contact {
                assert_eq!(p.force, Vector3::zeros());
            }
        }
    }
}

#[test]
fn static_equilibrium_holds_the_pose_at_static_tension() {
    let m = model();
    for theta in [
        [0.0, deg(0.0), deg(0.0)],
        [0.0, deg(-35.0), deg(-40.0)],
        [0.0, deg(30.0), deg(40.0)],
    ] {
        let mut twin = Twin::new(
            &m,
            TwinOptions {
                initial_theta: theta,
                ..TwinOptions::default()
            },
        )
        .unwrap();
        let t0 = twin.state().tension;
        assert!(t0[0] > 1.0 && t0[1] > 1.0, "static tensions {t0:?}");
        for _ in 0..2000 {
            twin.step(&[0.0; 3]).unwrap();
        }
        let s = twin.state();
        for j in 0..3 {
            assert!(
                (s.theta[j] - theta[j]).abs() < 1e-6,
                "joint {j} drifted {} rad from {theta:?}",
                s.theta[j] - theta[j]
            );
        }
        for c in 0..2 {
            assert!((s.tension[c] - t0[c]).abs() < 1e-3 * t0[c]);
        }
    }
}

#[test]
fn same_inputs_give_bit_identical_states() {
    let m = model();
    let opts = TwinOptions {
        motors: MotorModel::FirstOrder {
            tau: 0.02,
            speed_error: SpeedError {
                bound: [0.5, 2.0, 2.0],
                period: 3.0,
            },
        },
        waist_friction: Some(WaistFriction {
            coulomb: 2.0,
            viscous: 5.0,
        }),
        sensors: SensorModel {
            noise_std: [1e-4; 3],
            quantization: [1e-5; 3],
        },
        pulley_radius: None,
        seed: 7,
        ..TwinOptions::default()
    };
    let run = || {
        let mut twin = Twin::new(&m, opts).unwrap();
        let mut log = Vec::new();
        for k in 0..1500 {
            let t = k as f64 * twin.dt();
            twin.step(&[5.0 * t.sin(), 20.0 * (2.0 * t).sin(), -15.0 * t.cos()])
                .unwrap();
            log.push(*twin.state());
        }
        log
    };
    let a = run();
    let b = run();
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        for j in 0..3 {
            assert_eq!(x.theta[j].to_bits(), y.theta[j].to_bits());
            assert_eq!(x.theta_sensed[j].to_bits(), y.theta_sensed[j].to_bits());
            assert_eq!(x.omega[j].to_bits(), y.omega[j].to_bits());
        }
        assert_eq!(x, y);
    }
}

#[test]
fn cut_cable_drops_the_forearm_onto_its_joint_limit_and_stays_finite() {
    let m = model();
    let mut twin = Twin::new(&m, TwinOptions::default()).unwrap();
    for _ in 0..200 {
        twin.step(&[0.0; 3]).unwrap();
    }
    // Cable B holds the forearm: cut it and the forearm falls onto the elbow's lower limit.
    twin.cut_cable(Cable::B);
    assert!(twin
        .events()
        .contains(&TwinEvent::CableCut { cable: Cable::B }));
    let mut slack = false;
    let mut limit = false;
    for _ in 0..8000 {
        twin.step(&[0.0; 3]).unwrap();
        for e in twin.events() {
            match e {
                TwinEvent::Slack {
                    cable: Cable::B, ..
                } => slack = true,
                TwinEvent::JointLimit {
                    joint: Joint::Elbow,
                    ..
                } => limit = true,
                _ => {}
            }
        }
        let s = twin.state();
        assert!(s
            .theta
            .iter()
            .chain(&s.theta_dot)
            .chain(&s.tension)
            .all(|x| x.is_finite()));
        assert_eq!(s.tension[1], 0.0);
        assert_eq!(s.applied_tension[1], 0.0);
    }
    assert!(slack, "no slack event for cable B");
    assert!(limit, "the elbow never reached its limit");
    let s = twin.state();
    let lo = m.envelope.theta_min[2];
    assert!(
        (s.theta[2] - lo).abs() < deg(0.5),
        "elbow at {} deg, limit {} deg",
        s.theta[2].to_degrees(),
        lo.to_degrees()
    );
    assert!(
        s.theta_dot[2].abs() < 0.05,
        "elbow still moving: {}",
        s.theta_dot[2]
    );
    // Cable A still holds the arm.
    assert!(s.tension[0] > 0.0);
}

#[test]
fn spools_pay_out_at_eq13_rates_and_the_waist_follows_eq18() {
    let m = model();
    let mut twin = Twin::new(&m, TwinOptions::default()).unwrap();
    let l0 = twin.state().rest_length;
    let w = [2.0, 4.0, -3.0];
    let n = 400;
    for _ in 0..n {
        twin.step(&w).unwrap();
    }
    let t = n as f64 * twin.dt();
    let s = twin.state();
    for c in 0..2 {
        let ir = m.cables[c].gear_ratio * m.cables[c].spool_radius;
        let expect = l0[c] - w[1 + c] * ir * t;
        assert!(
            (s.rest_length[c] - expect).abs() < 1e-12,
            "cable {c}: {} vs {expect}",
            s.rest_length[c]
        );
    }
    let rate = m.waist.gear_ratio * w[0];
    assert!(
        (s.theta_dot[0] - rate).abs() < 1e-3 * rate,
        "waist rate {} vs {rate}",
        s.theta_dot[0]
    );
}

#[test]
fn stiff_cables_are_stable() {
    let m = model();
    for payload in [0.0, 35.0] {
        let mut twin = Twin::new(
            &m,
            TwinOptions {
                ea_scale: 100.0,
                payload_kg: payload,
                gravity: lsms_twin::twin::EARTH_GRAVITY,
                initial_theta: [0.0, deg(20.0), deg(-20.0)],
                ..TwinOptions::default()
            },
        )
        .unwrap();
        let th0 = twin.state().theta;
        for k in 0..4000 {
            let cmd = if k < 200 {
                [0.0, 30.0, -30.0]
            } else {
                [0.0; 3]
            };
            twin.step(&cmd).unwrap();
            let s = twin.state();
            assert!(
                s.theta_dot[1].abs() < 1.0 && s.theta_dot[2].abs() < 1.0,
                "unstable at step {k}: {:?}",
                s.theta_dot
            );
        }
        let s = twin.state();
        assert!((s.theta[1] - th0[1]).abs() < deg(5.0));
        assert!(
            s.theta_dot[1].abs() < 1e-2 && s.theta_dot[2].abs() < 1e-2,
            "not settled: {:?}",
            s.theta_dot
        );
    }
}

#[test]
fn non_finite_commands_are_errors_naming_them() {
    let m = model();
    let mut twin = Twin::new(&m, TwinOptions::default()).unwrap();
    let e = twin.step(&[0.0, f64::NAN, 0.0]).unwrap_err();
    assert!(e.to_string().contains("omega_c[1]"), "{e}");
    let e = Twin::new(
        &m,
        TwinOptions {
            physics_hz: 0.0,
            ..TwinOptions::default()
        },
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("physics_hz"), "{e}");
}

/// Every spreader gains and loses contact once, within 0.01° of the compared model's transition,
/// and the twin's cable lengths agree with the model's to 1 µm along the whole sweep.
fn assert_contact_and_lengths_match_the_model(r: &lsms_sim::validate::ValidateReport) {
    for s in &r.spreaders {
        for (dir, d) in [("down", s.diff_down_deg()), ("up", s.diff_up_deg())] {
            let d = d.unwrap_or_else(|| panic!("{} {dir}: no contact change", s.spreader));
            assert!(
                d.abs() < 0.01,
                "{} {dir}: {d} deg from the model",
                s.spreader
            );
        }
        assert_eq!(
            (s.changes_down, s.changes_up),
            (1, 1),
            "{} chattered",
            s.spreader
        );
    }
    assert!(
        r.max_length_diff_m.iter().all(|&d| d < 1e-6),
        "lengths differ by {:?} m",
        r.max_length_diff_m
    );
}

#[test]
fn contact_emerges_at_the_analytic_transitions_for_point_pulleys() {
    let m = model();
    let opts = ValidateOptions {
        pulley_radius: Some(0.0),
        rate_deg_s: 8.0,
        ..ValidateOptions::default()
    };
    let r = run_validation(&m, &opts, &mut |_| {}).unwrap();
    assert_contact_and_lengths_match_the_model(&r);
    // With the URDF's 20 mm pulleys the contacts shift (the point-pulley modelling error) but still emerge.
    let r = run_validation(
        &m,
        &ValidateOptions {
            rate_deg_s: 8.0,
            ..ValidateOptions::default()
        },
        &mut |_| {},
    )
    .unwrap();
    for s in &r.spreaders {
        assert!(
            s.emerged_down_deg.is_some() && s.emerged_up_deg.is_some(),
            "{}",
            s.spreader
        );
    }
}

#[test]
fn kinematic_probe_matches_the_analytic_lengths_with_point_pulleys() {
    let m = model();
    let a = m.analytic();
    for (t1, t2) in [(-35.0, -40.0), (-20.0, 0.0), (0.0, 40.0), (30.0, -30.0)] {
        let cs = lsms_twin::twin_cable_lengths_at(&m, [0.0, deg(t1), deg(t2)], Some(0.0)).unwrap();
        let ([la, lb], [d, h, i]) = (cs.length, cs.contact);
        let c = a.cables(deg(t1), deg(t2));
        assert!((la - c.a.length).abs() < 1e-9 && (lb - c.b.length).abs() < 1e-9);
        assert_eq!(d, c.a.config.contact_d());
        assert_eq!((h, i), (c.b.config.contact_h(), c.b.config.contact_i()));
    }
}

#[test]
fn waist_friction_beyond_the_servo_torque_stalls_the_waist() {
    let m = model();
    let run = |coulomb: f64| {
        let mut twin = Twin::new(
            &m,
            TwinOptions {
                waist_friction: Some(WaistFriction {
                    coulomb,
                    viscous: 0.0,
                }),
                ..TwinOptions::default()
            },
        )
        .unwrap();
        for _ in 0..1000 {
            twin.step(&[5.0, 0.0, 0.0]).unwrap();
        }
        twin.state().theta_dot[0]
    };
    let free = run(1.0);
    let stalled = run(1.0e4);
    let want = m.waist.gear_ratio * 5.0;
    assert!(
        (free - want).abs() < 1e-3 * want,
        "servo rate {free} vs {want}"
    );
    assert!(
        stalled.abs() < 0.1 * want,
        "waist moved at {stalled} against 10 kN m of friction"
    );
}

#[test]
fn sensors_quantize_and_contact_events_are_reported() {
    let m = model();
    let q = 1e-3;
    let mut twin = Twin::new(
        &m,
        TwinOptions {
            sensors: SensorModel {
                noise_std: [0.0; 3],
                quantization: [q; 3],
            },
            pulley_radius: Some(0.0),
            initial_theta: [0.0, deg(-25.0), 0.0],
            ..TwinOptions::default()
        },
    )
    .unwrap();
    let mut gained = false;
    // Reel out cable A: the arm lowers through θ1* and cable A comes to rest on D.
    for _ in 0..4000 {
        twin.step(&[0.0, -40.0, 0.0]).unwrap();
        let s = twin.state();
        for j in 0..3 {
            let r = s.theta_sensed[j] / q;
            assert!(
                (r - r.round()).abs() < 1e-9
                    && (s.theta_sensed[j] - s.theta[j]).abs() <= 0.5 * q + 1e-12
            );
        }
        gained |= twin
            .events()
            .contains(&TwinEvent::ContactGained { pulley: Pulley::D });
    }
    assert!(twin.state().theta[1] < m.analytic().tr.theta1_star);
    assert!(gained, "no ContactGained event for D");
}

#[test]
fn stiff_damped_twin_errors_decay_at_the_gains_lemma1() {
    // Stiff cables with the URDF's relaxation time (damping × 100): started 2° off a ramp, the
    // paper's controller brings shoulder and elbow errors down as e^(−κ t) (Lemma 1).
    use lsms_control::{Controller, Gains};
    let m = model();
    let ctrl = Controller::new(m.analytic(), Gains::PAPER);
    let mut twin = Twin::new(
        &m,
        TwinOptions {
            pulley_radius: Some(0.0),
            ea_scale: 100.0,
            damping_scale: 100.0,
            initial_theta: [0.0, deg(-26.5), deg(38.5)],
            ..TwinOptions::default()
        },
    )
    .unwrap();
    let mut w = [0.0; 3];
    let mut ln_e = Vec::new();
    for i in 0..2000 {
        let t = i as f64 * twin.dt();
        let th = [0.0, deg(-24.5 - 2.0 * t), deg(40.5 - 2.0 * t)];
        if i % 5 == 0 {
            w = ctrl
                .command(
                    &twin.state().theta_sensed,
                    &th,
                    &[0.0, deg(-2.0), deg(-2.0)],
                )
                .omega_c;
        }
        twin.step(&w).unwrap();
        // From 0.4 s on: after the first transient and the switch of cable B onto I.
        if i >= 800 && i % 100 == 0 {
            let s = twin.state();
            ln_e.push((t, [1, 2].map(|j| (s.theta[j] - th[j]).abs().ln())));
        }
    }
    let (t0, e0) = ln_e[0];
    let (t1, e1) = ln_e[ln_e.len() - 1];
    for j in 0..2 {
        let rate = -(e1[j] - e0[j]) / (t1 - t0);
        assert!(
            (rate / 3.5 - 1.0).abs() < 0.02,
            "joint {}: decay rate {rate} vs κ = 3.5",
            j + 1
        );
    }
}

#[test]
fn quasi_static_validation_rate_does_not_change_the_results() {
    // The validation sweep runs at QUASI_STATIC_HZ (1 kHz); at the twin's 2 kHz it must find the same
    // contacts and lengths (URDF radii: no analytic reference, so the two rates are compared).
    let m = model();
    let run = |hz: f64| {
        run_validation(
            &m,
            &ValidateOptions {
                rate_deg_s: 8.0,
                physics_hz: Some(hz),
                ..ValidateOptions::default()
            },
            &mut |_| {},
        )
        .unwrap()
    };
    let (a, b) = (run(QUASI_STATIC_HZ), run(2.0 * QUASI_STATIC_HZ));
    assert_eq!(a.steps * 2, b.steps);
    for (x, y) in a.spreaders.iter().zip(&b.spreaders) {
        for (p, q) in [
            (x.emerged_down_deg, y.emerged_down_deg),
            (x.emerged_up_deg, y.emerged_up_deg),
        ] {
            let (p, q) = (p.unwrap(), q.unwrap());
            assert!((p - q).abs() < 1e-4, "{}: {p} vs {q} deg", x.spreader);
        }
    }
    for c in 0..2 {
        assert!(
            (a.max_length_diff_m[c] - b.max_length_diff_m[c]).abs() < 1e-6,
            "{:?} vs {:?}",
            a.max_length_diff_m,
            b.max_length_diff_m
        );
    }
}

#[test]
fn with_the_sheave_model_contact_emerges_at_its_finite_radius_transitions() {
    // The twin's wrap cables over the URDF's 20 mm pulleys, compared with the sheave model: contact
    // must emerge at the sheave model's transitions, and the lengths must agree.
    let m = model();
    let opts = ValidateOptions {
        model: lsms_model::belief::CableGeometry::Sheave,
        rate_deg_s: 8.0,
        ..ValidateOptions::default()
    };
    let r = run_validation(&m, &opts, &mut |_| {}).unwrap();
    assert_contact_and_lengths_match_the_model(&r);
    // The point model is several degrees off at D and I with these pulleys.
    let point = run_validation(
        &m,
        &ValidateOptions {
            rate_deg_s: 8.0,
            ..ValidateOptions::default()
        },
        &mut |_| {},
    )
    .unwrap();
    assert!(point.spreaders[0].diff_down_deg().unwrap().abs() > 1.0);
}
