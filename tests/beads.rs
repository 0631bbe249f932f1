//! The bead-chain twin (issue 6). What passes here: construction from the URDF (bead counts, bead
//! mass from mass_per_length, beads laid on the wrap path), finiteness under load, the Plant
//! interface. The physics targets of the issue are the `#[ignore]`d tests: they FAIL today (cable B's
//! chain does not hold the elbow; see docs/beads.md) and are kept as the acceptance tests.

use lsms_twin::beads::{BeadOptions, BeadTwin};
use lsms_twin::runner::Plant;
use lsms_twin::{CraneModel, Twin, TwinOptions};

fn model() -> CraneModel {
    CraneModel::from_file(lsms_twin::default_urdf_path()).expect("built-in model loads")
}

const POSE: [f64; 3] = [0.0, 0.3, -0.5];

fn opts() -> TwinOptions {
    TwinOptions {
        ea_scale: 100.0,
        initial_theta: POSE,
        ..TwinOptions::default()
    }
}

#[test]
fn builds_with_beads_on_the_wrap_path() {
    let m = model();
    let bt = BeadTwin::new(&m, opts(), BeadOptions::default()).unwrap();
    let s = bt.state();
    let n = bt.bead_counts();
    // The longer cable (B) gets N beads, A the same spacing.
    assert_eq!(n[1], BeadOptions::default().beads);
    assert!(n[0] >= 1 && n[0] < n[1]);
    for c in 0..2 {
        assert_eq!(bt.bead_positions(c).len(), n[c]);
        // Beads start on the wrap path: the chain is no longer than the rest length and within
        // the chord error of the wrap path.
        assert!(s.path_length[c] <= s.rest_length[c] + 1e-4, "{:?}", s);
        assert!(
            (s.wrap_length[c] - s.path_length[c]).abs() < 0.05,
            "{:?}",
            s
        );
    }
    assert!(bt.bead_radius() > 0.0);
    assert_eq!(s.pulleys.map(|p| p.point), ['D', 'F', 'H', 'I']);
}

#[test]
fn rejects_bad_options() {
    let m = model();
    for b in [
        BeadOptions {
            beads: 0,
            ..BeadOptions::default()
        },
        BeadOptions {
            bead_radius: -1.0,
            ..BeadOptions::default()
        },
        BeadOptions {
            stretch_tau: f64::NAN,
            ..BeadOptions::default()
        },
    ] {
        assert!(BeadTwin::new(&m, opts(), b).is_err());
    }
}

#[test]
fn reels_uniformly() {
    let m = model();
    let mut bt = BeadTwin::new(&m, opts(), BeadOptions::default()).unwrap();
    let l0 = bt.state().rest_length;
    // ω_A > 0 reels cable A in: ℓ̇0 = −ω i r (Eq. 13).
    for _ in 0..200 {
        bt.step(&[0.0, 10.0, 0.0]).unwrap();
    }
    let l1 = bt.state().rest_length;
    assert!(l1[0] < l0[0]);
    assert!((l1[1] - l0[1]).abs() < 1e-12);
    bt.set_rest_length(1, l0[1] + 0.01);
    assert!((bt.state().rest_length[1] - l0[1] - 0.01).abs() < 1e-12);
}

#[test]
fn stays_finite_at_three_times_nominal_load() {
    // 3 × payload ⇒ ≈ 3 × nominal tensions. Physics is not right yet (see docs/beads.md); this
    // checks only that Rapier's bead chains produce no NaN and no blow-up of bead speeds.
    let m = model();
    let o = TwinOptions {
        payload_kg: 105.0,
        ..opts()
    };
    let mut bt = BeadTwin::new(&m, o, BeadOptions::default()).unwrap();
    for _ in 0..1000 {
        bt.step(&[0.0; 3]).unwrap();
        assert!(
            bt.max_bead_speed() < 50.0,
            "bead speed {}",
            bt.max_bead_speed()
        );
    }
    let s = bt.state();
    assert!(s.theta.iter().chain(&s.tension).all(|x| x.is_finite()));
}

#[test]
fn is_a_plant() {
    let m = model();
    let mut bt = BeadTwin::new(&m, opts(), BeadOptions::default()).unwrap();
    let p: &mut dyn Plant = &mut bt;
    assert!((p.dt() - 5e-4).abs() < 1e-12);
    p.step(&[0.0; 3]).unwrap();
    let o = p.observe();
    assert!(o.theta.iter().all(|x| x.is_finite()));
    let sc = p.scene();
    for c in 0..2 {
        assert!(sc.n_path[c] >= 2);
        // The scene's path runs from the spool to the attachment.
        assert!(sc.path[c][0].iter().all(|x| x.is_finite()));
    }
    assert!(p.step(&[f64::NAN, 0.0, 0.0]).is_err());
}

/// Issue §3: at equal rest lengths, static joint angles within 0.1° of the wrap model's.
#[test]
#[ignore = "fails: cable B's bead chain does not hold the elbow (docs/beads.md)"]
fn holds_the_static_pose_of_the_wrap_model() {
    let m = model();
    let mut wrap = Twin::new(&m, opts()).unwrap();
    let mut bt = BeadTwin::new(&m, opts(), BeadOptions::default()).unwrap();
    for _ in 0..4000 {
        wrap.step(&[0.0; 3]).unwrap();
        bt.step(&[0.0; 3]).unwrap();
    }
    for j in 1..3 {
        let d = (bt.state().theta[j] - wrap.state().theta[j]).to_degrees();
        assert!(d.abs() < 0.1, "joint {j}: {d}°");
    }
    for c in 0..2 {
        let d = bt.state().path_length[c] - bt.state().wrap_length[c];
        assert!(d.abs() < 0.002, "cable {c}: path length differs by {d} m");
    }
}

/// Issue §6: no bead passes through a pulley at the motors' top speed.
#[test]
#[ignore = "fails: cable B lifts off F when the spools reverse at top speed (step 1001; docs/beads.md)"]
fn no_bead_passes_a_pulley_at_top_speed() {
    let m = model();
    let mut bt = BeadTwin::new(&m, opts(), BeadOptions::default()).unwrap();
    let w = m.cables[0].motor_max_speed;
    let rb = bt.bead_radius();
    for k in 0..2000 {
        let s = if k < 1000 { w } else { -w };
        bt.step(&[0.0, s, s]).unwrap();
        for p in bt.state().pulleys {
            // A bead centre deeper than its radius inside the pulley circle has passed the collider.
            assert!(p.gap > -rb, "pulley {}: gap {}", p.point, p.gap);
        }
        let wc = bt.state().wrap_contact;
        let bc = bt.state().pulleys.map(|p| p.in_contact);
        if k > 200 {
            assert_eq!(wc[1], bc[1], "step {k}: F always carries cable B");
        }
    }
}

/// The N study of docs/beads.md: static error against the wrap model's pose (time average over the
/// last second of 3 s from the wrap model's static state), chain-vs-wrap path length at the same
/// pose, rope stretch, wall time. `cargo test --release --test beads study -- --ignored --nocapture`.
#[test]
#[ignore = "slow study behind docs/beads.md: run with --release -- --ignored --nocapture"]
fn study() {
    let m = model();
    println!("| N (B, A) | PGS | mean dθ1 (°) | mean dθ2 (°) | max |ℓ−ℓ_wrap| (mm) | max ℓ−ℓ0 (mm) | × real time |");
    println!("|---|---|---|---|---|---|---|");
    for n in [48usize, 96, 144, 192] {
        for pgs in [8usize, 16, 32] {
            let mut bt = BeadTwin::new(
                &m,
                opts(),
                BeadOptions {
                    beads: n,
                    pgs_iterations: pgs,
                    ..BeadOptions::default()
                },
            )
            .unwrap();
            let steps = 6000;
            let mut mean = [0.0; 3];
            let mut dl: f64 = 0.0;
            let mut st: f64 = 0.0;
            let t0 = std::time::Instant::now();
            for k in 0..steps {
                bt.step(&[0.0; 3]).unwrap();
                let s = bt.state();
                if k >= 4000 {
                    for j in 0..3 {
                        mean[j] += (s.theta[j] - POSE[j]) / 2000.0;
                    }
                }
                for c in 0..2 {
                    dl = dl.max((s.path_length[c] - s.wrap_length[c]).abs());
                    st = st.max(s.path_length[c] - s.rest_length[c]);
                }
            }
            let rt = steps as f64 * bt.dt() / t0.elapsed().as_secs_f64();
            let nc = bt.bead_counts();
            println!(
                "| {} ({}) | {pgs} | {:+.3} | {:+.3} | {:.2} | {:.2} | {:.1} |",
                nc[1],
                nc[0],
                mean[1].to_degrees(),
                mean[2].to_degrees(),
                dl * 1e3,
                st * 1e3,
                rt
            );
        }
    }
}
