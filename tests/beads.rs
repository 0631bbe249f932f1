//! The bead-chain twin (issue 6): construction from the URDF (bead counts, bead mass from
//! mass_per_length, beads laid on the wrap path), the tension read per Rapier substep, the static
//! pose and path lengths against the wrap model (§3), no bead through a pulley at top motor speed and
//! finiteness at three times the load (§6), the Plant interface. Not tested because not met (see
//! docs/beads.md): the closed loop on the bead plant and the speed target. The `#[ignore]`d tests are
//! the studies behind docs/beads.md.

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
                    solver_iterations: 2,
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

/// Rapier's iterative joint solver on the bead model's hardest sub-problem, without the crane: a
/// vertical chain of 50 rope segments (35 mm, 0.1 kg beads, the bead model's mass-scaled inertia)
/// from a fixed point, the 35 kg payload at its end, lunar gravity, 2 kHz, 2 s. Returns the chain's
/// over-stretch (m) at the end: the length the solver fails to hold, which in the bead twin becomes
/// the static joint-angle error.
fn hanging_chain_stretch(warmstart_joints: bool, substeps: usize, pgs: usize) -> f64 {
    use rapier3d_f64::math::Vector;
    use rapier3d_f64::prelude::*;
    let mut w = rapier3d_f64::pipeline::PhysicsWorld::new();
    w.integration_parameters.dt = 1.0 / 2000.0;
    w.integration_parameters.warmstart_joints = warmstart_joints;
    w.integration_parameters.num_solver_iterations = substeps;
    w.integration_parameters.num_internal_pgs_iterations = pgs;
    w.gravity = Vector::new(0.0, 0.0, -lsms_twin::twin::LUNAR_GRAVITY);
    let (n, seg) = (50usize, 0.035);
    let mut prev = w.bodies.insert(RigidBodyBuilder::fixed().build());
    for i in 0..n {
        let m = if i + 1 == n { 35.0 } else { 0.1 };
        let b = w.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(0.0, 0.0, -seg * (i + 1) as f64))
                .additional_mass(m)
                .lock_rotations()
                .can_sleep(false)
                .build(),
        );
        w.impulse_joints
            .insert(prev, b, RopeJointBuilder::new(seg).build(), true);
        prev = b;
    }
    for _ in 0..4000 {
        w.step();
    }
    -w.bodies[prev].translation().z - seg * n as f64
}

/// The solver study behind docs/beads.md ("Why the iterative solver does not reach the targets"):
/// the hanging chain's over-stretch against substeps, PGS iterations and joint warm-starting.
/// `cargo test --release --test beads solver_study -- --ignored --nocapture`.
#[test]
#[ignore = "study behind docs/beads.md: run with --release -- --ignored --nocapture"]
fn solver_study() {
    println!("| substeps | PGS | warm-start joints | over-stretch (mm) | µs/step |");
    println!("|---|---|---|---|---|");
    let mut by_substeps = Vec::new();
    for (sub, pgs) in [(1, 1), (4, 1), (16, 1), (4, 8)] {
        for warm in [false, true] {
            let t0 = std::time::Instant::now();
            let s = hanging_chain_stretch(warm, sub, pgs);
            let us = t0.elapsed().as_secs_f64() / 4000.0 * 1e6;
            println!("| {sub} | {pgs} | {warm} | {:.3} | {us:.0} |", s * 1e3);
            if pgs == 1 && !warm {
                by_substeps.push(s);
            }
        }
    }
    // More substeps hold the chain better (the solver converges, slowly).
    assert!(
        by_substeps.windows(2).all(|p| p[1] < p[0]),
        "{by_substeps:?}"
    );
}

/// The substep study behind docs/beads.md: static hold (zero commands, 2 s from the wrap model's
/// static state) at four poses with the default (N = 96, 2 substeps × 16 PGS), with 16 substeps × 2
/// PGS, and with N = 192 at 16 × 2, against the wrap model at the same pose.
/// `cargo test --release --test beads substep_study -- --ignored --nocapture`.
#[test]
#[ignore = "study behind docs/beads.md: run with --release -- --ignored --nocapture"]
fn substep_study() {
    let m = model();
    println!("| pose θ1, θ2 (°) | N | substeps × PGS | dθ1 (°) | dθ2 (°) | ℓ_B − ℓ_B,wrap (mm) | × real time |");
    println!("|---|---|---|---|---|---|---|");
    for pose in [
        [38.85f64, 43.85f64],
        [17.19, -28.65],
        [0.0, 0.0],
        [-38.85, -43.85],
    ] {
        let o = TwinOptions {
            initial_theta: [0.0, pose[0].to_radians(), pose[1].to_radians()],
            ..opts()
        };
        let mut wrap = Twin::new(&m, o).unwrap();
        for _ in 0..4000 {
            wrap.step(&[0.0; 3]).unwrap();
        }
        for (beads, substeps, pgs) in [(96, 2, 16), (96, 16, 2), (192, 16, 2)] {
            let mut bt = BeadTwin::new(
                &m,
                o,
                BeadOptions {
                    beads,
                    solver_iterations: substeps,
                    pgs_iterations: pgs,
                    ..BeadOptions::default()
                },
            )
            .unwrap();
            let t0 = std::time::Instant::now();
            for _ in 0..4000 {
                bt.step(&[0.0; 3]).unwrap();
            }
            let rt = 4000.0 * bt.dt() / t0.elapsed().as_secs_f64();
            let s = bt.state();
            let d = |j: usize| (s.theta[j] - wrap.state().theta[j]).to_degrees();
            println!(
                "| {}, {} | {beads} | {substeps} × {pgs} | {:+.3} | {:+.3} | {:+.2} | {rt:.1} |",
                pose[0],
                pose[1],
                d(1),
                d(2),
                (s.path_length[1] - s.wrap_length[1]) * 1e3
            );
        }
    }
}
