//! The loads on the structure (`lsms_twin::twin::loads`): at rest they are the statics — the base
//! carries the whole crane's weight and its moment, the shoulder and elbow carry nothing about
//! their axes (the cables hold them) — and in motion they satisfy the twin's own joint-space
//! dynamics step by step (Newton–Euler against M θ̈ + h = Q).
use lsms_model::CraneModel;
use lsms_twin::twin::{Twin, TwinOptions};
use nalgebra::Vector3;

const G: f64 = 1.62;

fn twin(theta: [f64; 3], payload_kg: f64) -> Twin {
    Twin::new(
        &CraneModel::builtin(),
        TwinOptions {
            initial_theta: theta,
            payload_kg,
            gravity: G,
            structure_loads: true,
            ..TwinOptions::default()
        },
    )
    .unwrap()
}

#[test]
fn at_rest_the_loads_are_the_statics() {
    for (theta, kg) in [
        ([0.0, 0.1, -0.3], 35.0),
        ([0.7, -0.5, 0.4], 0.0),
        ([-2.0, 0.6, -0.7], 20.0),
    ] {
        let mut t = twin(theta, kg);
        t.set_pose(theta).unwrap();
        let l = t.loads_at(&[0.0; 3]);
        // The whole crane's weight and its moment about the waist's origin.
        let (mut weight, mut moment) = (Vector3::zeros(), Vector3::zeros());
        for b in 0..3 {
            let (m, c) = t.body_mass(b);
            let w = Vector3::new(0.0, 0.0, m * G);
            weight += w;
            moment += (c - l.origin[0]).cross(&w);
        }
        let base = l.joint[0];
        let rel = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() / b.norm();
        assert!(
            rel(base.force, -weight) <= 1e-9,
            "{:?} vs {:?}",
            base.force,
            -weight
        );
        assert!(
            rel(base.moment, -moment) <= 1e-9,
            "{:?} vs {:?}",
            base.moment,
            -moment
        );
        // Shoulder and elbow: no moment about their axes, to 10⁻⁶ of the gravity moment there.
        let q = t.gravity_torques();
        for j in 1..3 {
            let axial = l.axial_moment(j);
            assert!(
                axial.abs() <= 1e-6 * q[1].abs(),
                "{theta:?}: joint {j} carries {axial} N m about its axis (gravity {} N m)",
                q[j]
            );
            assert!(l.bending_moment(j) > 0.0);
        }
        eprintln!(
            "{theta:?} {kg} kg: base {:.3} N, {:.3} N m; shoulder axial {:.2e}, elbow axial {:.2e} N m",
            base.force.norm(),
            base.moment.norm(),
            l.axial_moment(1),
            l.axial_moment(2)
        );
    }
}

#[test]
fn in_motion_the_loads_satisfy_the_twins_dynamics_step_by_step() {
    let theta = [0.0, 0.1, -0.3];
    let mut t = twin(theta, 35.0);
    t.set_pose(theta).unwrap();
    let q = t.gravity_torques()[1].abs();
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    for k in 0..4000 {
        // Waist slewing, the cables paid in and out: the arm swings and the cables ring.
        let s = (k as f64 * 0.003).sin();
        t.step(&[10.0 * s, 40.0 * s, -30.0 * s]).unwrap();
        let before = t.step_paths();
        let l = t.structure_loads().expect("asked for");
        assert_eq!(l.t, t.state().t);
        if before.pipeline == 0 {
            for j in 1..3 {
                worst = worst.max(l.axial_moment(j).abs() / q);
            }
            checked += 1;
        }
    }
    assert!(checked > 3000, "{checked} direct steps");
    assert!(
        worst <= 1e-6,
        "a free joint carried {worst} of the gravity moment about its axis"
    );
    eprintln!("{checked} steps: largest axial moment at shoulder or elbow {worst:.2e} of the gravity moment");
}
