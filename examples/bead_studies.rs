//! The studies behind docs/beads.md, printed as Markdown tables: the bead-count (N) study, Rapier's
//! iterative solver on a hanging chain, and the substep study.
//!
//! ```text
//! cargo run --release --example bead_studies -- n|solver|substep
//! ```

use lsms_model::CraneModel;
use lsms_twin::beads::{BeadOptions, BeadTwin};
use lsms_twin::{Twin, TwinOptions};

fn model() -> CraneModel {
    CraneModel::from_file(lsms_model::default_urdf_path()).expect("built-in model loads")
}

/// The pose of the static studies (rad).
const POSE: [f64; 3] = [0.0, 0.3, -0.5];

fn opts() -> TwinOptions {
    TwinOptions {
        ea_scale: 100.0,
        initial_theta: POSE,
        ..TwinOptions::default()
    }
}

fn main() {
    match std::env::args().nth(1).as_deref() {
        Some("n") => study(),
        Some("solver") => solver_study(),
        Some("substep") => substep_study(),
        _ => {
            eprintln!("usage: bead_studies n|solver|substep");
            std::process::exit(2);
        }
    }
}

/// The N study of docs/beads.md: static error against the wrap model's pose (time average over the
/// last second of 3 s from the wrap model's static state), chain-vs-wrap path length at the same
/// pose, rope stretch, wall time. `cargo run --release --example bead_studies -- n`.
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
/// `cargo run --release --example bead_studies -- solver`.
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
    let converges = by_substeps.windows(2).all(|p| p[1] < p[0]);
    println!("\nover-stretch falls with every added substep: {converges} ({by_substeps:?})");
}

/// The substep study behind docs/beads.md: static hold (zero commands, 2 s from the wrap model's
/// static state) at four poses with the default (N = 96, 2 substeps × 16 PGS), with 16 substeps × 2
/// PGS, and with N = 192 at 16 × 2, against the wrap model at the same pose.
/// `cargo run --release --example bead_studies -- substep`.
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
