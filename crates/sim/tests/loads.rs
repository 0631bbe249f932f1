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

/// The base in motion, by an independent route: the whole crane's momentum. The cables are internal
/// to the crane, so the base's force less its force at rest (the crane's weight) is the rate of
/// the crane's linear momentum, Σ m_b a_c,b. Here a_c,b comes from second differences of the
/// bodies' centres of mass over the twin's steps, not from the Newton–Euler recursion.
#[test]
fn in_motion_the_base_force_is_the_rate_of_the_cranes_momentum() {
    let theta = [0.0, 0.1, -0.3];
    let mut t = twin(theta, 35.0);
    t.set_pose(theta).unwrap();
    let rest = t.loads_at(&[0.0; 3]).joint[0].force;
    let dt = t.dt();
    let total_mass: f64 = (0..3).map(|b| t.body_mass(b).0).sum();
    let weight = total_mass * G;
    let momentum_point = |t: &Twin| -> Vector3<f64> {
        (0..3)
            .map(|b| {
                let (m, c) = t.body_mass(b);
                c * m
            })
            .sum()
    };
    let mut mc = vec![momentum_point(&t)];
    let mut base = Vec::new();
    let mut direct = Vec::new();
    for k in 0..4000 {
        let s = (k as f64 * 0.003).sin();
        let paths = t.step_paths().pipeline;
        t.step(&[10.0 * s, 40.0 * s, -30.0 * s]).unwrap();
        direct.push(t.step_paths().pipeline == paths);
        base.push(t.structure_loads().expect("asked for").joint[0].force);
        mc.push(momentum_point(&t));
    }
    // Step n starts at state n: its loads use θ_n and θ̈_n = (θ̇_{n+1} − θ̇_n)/dt, and the second
    // difference of the positions about state n is dt² θ̈_n to first order in dt.
    let (mut worst, mut largest, mut checked): (f64, f64, usize) = (0.0, 0.0, 0);
    for n in 1..base.len() {
        if !(direct[n] && direct[n - 1]) {
            continue;
        }
        let ma = (mc[n + 1] - mc[n] * 2.0 + mc[n - 1]) / (dt * dt);
        let dynamic = base[n] - rest;
        worst = worst.max((ma - dynamic).norm());
        largest = largest.max(dynamic.norm());
        checked += 1;
    }
    assert!(checked > 3000, "{checked} direct steps");
    // The motion must load the base beyond its weight for the check to say anything.
    assert!(
        largest > 0.05 * weight,
        "largest dynamic base force {largest} N"
    );
    assert!(
        worst <= 5e-4 * weight,
        "base force and momentum rate differ by {worst} N (weight {weight} N, dynamic up to {largest} N)"
    );
    eprintln!(
        "{checked} steps: dynamic base force up to {largest:.2} N; it and Σ m a differ by at most {worst:.2e} N ({:.1e} of the weight)",
        worst / weight
    );
}
