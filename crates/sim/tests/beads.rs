//! The bead-chain twin (issue 6): construction from the URDF (bead counts, bead mass from
//! mass_per_length, beads laid on the wrap path), the tension read per Rapier substep, the static
//! pose and path lengths against the wrap model (§3), no bead through a pulley at top motor speed and
//! finiteness at three times the load (§6), the Plant interface. Not tested because not met (see
//! docs/beads.md): the closed loop on the bead plant and the speed target. The studies behind
//! docs/beads.md are `examples/bead_studies.rs`.

use lsms_control::Pulley;
use lsms_model::CraneModel;
use lsms_sim::runner::Plant;
use lsms_twin::beads::{BeadOptions, BeadTwin};
use lsms_twin::{Twin, TwinOptions};

fn model() -> CraneModel {
    CraneModel::from_file(lsms_model::default_urdf_path()).expect("built-in model loads")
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
    assert_eq!(s.pulleys.map(|p| p.point), Pulley::ALL);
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

/// The chain's tension is the spool segment's rope force: held at the wrap model's static pose, its
/// time average must be the static tension that holds the crane (the wrap model's, same rest
/// lengths) whatever the number of Rapier substeps, whose impulses are per substep (read per step,
/// 8 substeps would report an eighth). The chain is not converged (docs/beads.md), hence 30 %.
#[test]
fn tension_is_the_static_tension_for_any_substep_count() {
    let m = model();
    let wrap = Twin::new(&m, opts()).unwrap();
    let t_wrap = wrap.state().tension;
    for (substeps, pgs) in [(1, 32), (2, 16), (4, 8), (8, 4)] {
        let mut bt = BeadTwin::new(
            &m,
            opts(),
            BeadOptions {
                beads: 96,
                solver_iterations: substeps,
                pgs_iterations: pgs,
                ..BeadOptions::default()
            },
        )
        .unwrap();
        let mut mean = [0.0; 2];
        let (settle, avg) = (1000, 1000);
        for k in 0..settle + avg {
            bt.step(&[0.0; 3]).unwrap();
            if k >= settle {
                for c in 0..2 {
                    mean[c] += bt.state().tension[c] / avg as f64;
                }
            }
        }
        for c in 0..2 {
            let rel = mean[c] / t_wrap[c] - 1.0;
            assert!(
                rel.abs() < 0.3,
                "{substeps} substeps, cable {c}: mean {} N against static {} N",
                mean[c],
                t_wrap[c]
            );
        }
    }
}

/// Issue §3: at equal rest lengths, static joint angles within 0.1° of the wrap model's.
#[test]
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
        // A taut cable B presses on F (its routing always wraps F); reeling in at top speed from
        // rest flings the forearm up and B goes slack for a while, and may then lift off F.
        let f = bt.state().pulleys[1];
        if bt.state().tension[1] > 20.0 {
            assert!(
                f.in_contact,
                "step {k}: cable B taut but off F (gap {} m)",
                f.gap
            );
        }
    }
}

/// The chains are a cable model of the stage pipeline (model and data apart): a clone of a bead
/// twin's data flies on as the original does, and a plain [`Twin`] over the bead twin's model steps
/// the chains (not the wrap cable) through `lsms_twin::step`, matching the bead twin step by step.
#[test]
fn the_chains_are_the_cable_model_of_a_shared_model() {
    let m = model();
    let bopts = BeadOptions {
        beads: 24,
        ..BeadOptions::default()
    };
    let mut bt = BeadTwin::new(&m, opts(), bopts).unwrap();
    let mut plain = Twin::from_model(bt.model().clone());
    let wrap = Twin::new(&m, opts()).unwrap();
    let cmd = |k: usize| [0.0, if k < 100 { 0.4 } else { -0.4 }, 0.3];
    for k in 0..150 {
        bt.step(&cmd(k)).unwrap();
        plain.step(&cmd(k)).unwrap();
        assert_eq!(plain.state().theta, bt.state().theta, "step {k}");
        assert_eq!(plain.state(), bt.data().state(), "step {k}");
    }
    // The chains moved the crane: a wrap twin's data from the same start does otherwise.
    let mut w = wrap.clone();
    for k in 0..150 {
        w.step(&cmd(k)).unwrap();
    }
    assert_ne!(w.state().theta, bt.state().theta);
    let mut copy = bt.clone();
    for k in 150..250 {
        bt.step(&cmd(k)).unwrap();
        copy.step(&cmd(k)).unwrap();
    }
    assert_eq!(copy.state(), bt.state());
    assert!((bt.state().t - 250.0 * bt.dt()).abs() < 1e-9);
    // The wrap cable's placements refuse a model with chains (they would leave the chains behind).
    assert!(plain.set_pose(POSE).is_err());
    assert!(plain.set_velocity([0.0; 3]).is_err());
    assert!(plain.prescribed_step(&POSE, &[0.0; 3], &[0.0; 2]).is_err());
}
