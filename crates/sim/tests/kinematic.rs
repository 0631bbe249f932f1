//! The kinematic validation of the chain models (issue 15): shoulder and elbow follow a prescribed
//! sweep exactly while each spool holds its cable at a set tension, and contact with the spreaders
//! is decided by Rapier's narrow phase between beads and pulley colliders alone. Short sweeps (a few
//! seconds of simulated time) so that the test command stays fast; the whole sweep and the N study
//! are `lsms validate --cable beads` (docs/beads.md).

use lsms_control::Pulley;
use lsms_model::CraneModel;
use lsms_sim::reference::Sweep;
use lsms_sim::validate::{run_kinematic_sweep, KinematicReport, ValidateOptions};
use lsms_twin::beads::BeadOptions;
use lsms_twin::twin::twin_cable_lengths_at;
use lsms_twin::{Twin, TwinOptions};

fn model() -> CraneModel {
    CraneModel::from_file(lsms_model::default_urdf_path()).expect("built-in model loads")
}

/// Beads of the longer cable in these tests: the default (docs/beads.md).
const N: usize = 192;

fn run(m: &CraneModel, sweep: &Sweep, tension: Option<[f64; 2]>) -> KinematicReport {
    let b = BeadOptions {
        beads: N,
        ..BeadOptions::kinematic()
    };
    run_kinematic_sweep(
        m,
        &ValidateOptions::default(),
        b,
        tension,
        sweep,
        &mut |_| {},
    )
    .expect("kinematic sweep runs")
}

/// The shoulder angle (rad) at elbow angle `theta2` where the wrap model's cable A gains or loses
/// D, by bisection on the twin's geometry at rest (URDF radii).
fn wrap_d_transition(m: &CraneModel, theta2: f64) -> f64 {
    let d = Pulley::D.spreader_index().unwrap();
    let contact = |th1: f64| {
        twin_cable_lengths_at(m, [0.0, th1, theta2], None)
            .unwrap()
            .contact[d]
    };
    let (mut a, mut b) = (m.envelope.theta_min[1], m.envelope.theta_max[1]);
    assert_ne!(
        contact(a),
        contact(b),
        "D changes contact across the shoulder's range"
    );
    for _ in 0..40 {
        let c = 0.5 * (a + b);
        if contact(c) == contact(a) {
            a = c;
        } else {
            b = c;
        }
    }
    0.5 * (a + b)
}

#[test]
fn a_short_sweep_across_theta1_star_gains_d_within_half_a_degree_of_the_wrap_model() {
    let m = model();
    let th2 = 0.0;
    let star = wrap_d_transition(&m, th2);
    let span = 1.5f64.to_radians();
    let sweep = Sweep {
        hi: [star + span, th2],
        lo: [star - span, th2],
        period: 1.5,
    };
    let r = run(&m, &sweep, None);
    let (w, c) = (&r.wrap.spreaders[0], &r.chain.spreaders[0]);
    assert_eq!(w.spreader, Pulley::D);
    let wd = w
        .emerged_down_deg
        .expect("the wrap model changes D going down");
    let wu = w.emerged_up_deg.expect("the wrap model changes D going up");
    let cd = c.emerged_down_deg.expect("the beads change D going down");
    let cu = c.emerged_up_deg.expect("the beads change D going up");
    assert!((cd - wd).abs() <= 0.5, "down: beads {cd} vs wrap {wd} deg");
    assert!((cu - wu).abs() <= 0.5, "up: beads {cu} vs wrap {wu} deg");
    // The links follow the prescribed motion exactly.
    assert!(r.chain.max_tracking_error_deg.iter().all(|e| *e < 1e-6));
}

#[test]
fn a_sweep_inside_one_configuration_changes_no_contact_and_holds_the_tension() {
    let m = model();
    // Shoulder 0°..10°, elbow −20°..−10°: inside configuration (A: no D; B: F and I, no H),
    // away from θ1* (D), θ2* (I) and θ2** (H).
    let sweep = Sweep {
        hi: [10f64.to_radians(), (-10f64).to_radians()],
        lo: [0.0, (-20f64).to_radians()],
        period: 2.0,
    };
    let r = run(&m, &sweep, None);
    for (w, c) in r.wrap.spreaders.iter().zip(&r.chain.spreaders) {
        assert_eq!(
            (w.changes_down, w.changes_up),
            (0, 0),
            "wrap {:?}",
            w.spreader
        );
        assert_eq!(
            (c.changes_down, c.changes_up),
            (0, 0),
            "beads {:?}",
            c.spreader
        );
    }
    let s = &r.stats;
    assert!(s.steps > 0);
    assert_eq!(s.f_lift_steps, 0, "a taut cable B stays on F");
    for c in 0..2 {
        assert!(s.max_length_err[c] <= 2e-3, "cable {c}: {:?}", s);
        // The tension the spool holds reaches the attachment within 5 % at every step: cable A
        // touches no pulley here, cable B runs over F and I on segments refined there
        // (`BeadOptions::refine`), which keeps the chordal swing small (docs/beads.md).
        let set = r.tension_n[c];
        let [lo, hi] = s.tension_range[c];
        assert!(
            lo >= 0.95 * set && hi <= 1.05 * set,
            "cable {c}: tension {lo}..{hi} N for {set} N"
        );
        let mean = s.tension_mean[c];
        assert!(
            (mean - set).abs() <= 0.01 * set,
            "cable {c}: mean tension {mean} N for {set} N"
        );
    }
}

/// The cause of cable B's tension swing: a uniform chain of the default N over the 2 cm pulleys F
/// and I (chordal action of its 17.5 mm segments) leaves the 5 % band on the same sweep.
#[test]
fn a_uniform_chain_swings_cable_b_tension_beyond_five_percent() {
    let m = model();
    let sweep = Sweep {
        hi: [10f64.to_radians(), (-10f64).to_radians()],
        lo: [0.0, (-20f64).to_radians()],
        period: 2.0,
    };
    let b = BeadOptions {
        beads: N,
        refine: 1,
        ..BeadOptions::kinematic()
    };
    let r = run_kinematic_sweep(
        &m,
        &ValidateOptions::default(),
        b,
        None,
        &sweep,
        &mut |_| {},
    )
    .expect("kinematic sweep runs");
    let set = r.tension_n[1];
    let [lo, hi] = r.stats.tension_range[1];
    assert!(
        lo < 0.95 * set || hi > 1.05 * set,
        "cable B: tension {lo}..{hi} N for {set} N"
    );
}

#[test]
fn three_times_the_nominal_tension_stays_finite_and_on_the_path() {
    let m = model();
    let sweep = Sweep {
        hi: [10f64.to_radians(), (-10f64).to_radians()],
        lo: [0.0, (-20f64).to_radians()],
        period: 1.0,
    };
    // Nominal: the wrap model's static tension at the start pose (the kinematic default).
    let start = TwinOptions {
        ea_scale: ValidateOptions::default().ea_scale,
        initial_theta: sweep.start(),
        ..TwinOptions::default()
    };
    let nominal = Twin::new(&m, start).unwrap().state().tension;
    let t = nominal.map(|x| 3.0 * x);
    let r = run(&m, &sweep, Some(t));
    assert_eq!(r.tension_n, t);
    let s = &r.stats;
    assert!(s.steps > 0);
    for c in 0..2 {
        assert!(s.max_length_err[c].is_finite(), "{s:?}");
        // And the chains still lie on the wrap path.
        assert!(s.max_length_err[c] <= 2e-3, "cable {c}: {s:?}");
        assert!(s.tension_range[c].iter().all(|x| x.is_finite()), "{s:?}");
        assert!(s.tension_mean[c].is_finite(), "{s:?}");
    }
    assert!(r.chain.min_tension_n.iter().all(|x| x.is_finite()));
    assert!(r.chain.max_length_diff_m.iter().all(|x| x.is_finite()));
}
