//! The direct multibody step against Rapier's pipeline and against the mass matrix: one step from
//! the same state agrees with Rapier's, a whole closed-loop run agrees, the Coriolis forces are the
//! Christoffel symbols of M(θ), and a direct step allocates nothing.
use lsms_control::trajectory::Trajectory;
use lsms_control::{Controller, Gains};
use lsms_model::belief::nominal_model;
use lsms_model::CraneModel;
use lsms_sim::profile::{twin_options, ProfileKind};
use lsms_sim::reference::SuiteTest;
use lsms_twin::twin::TwinModel;
use lsms_twin::{step, StepPathCounts, Stepper, Twin, TwinOptions};
use nalgebra::{Matrix3, Vector3};

/// The counting allocator the control crate's allocation tests share.
#[path = "../../control/tests/common/counting.rs"]
mod counting;

fn crane() -> CraneModel {
    CraneModel::from_file(lsms_model::default_urdf_path()).unwrap()
}

/// The hardware profile (lagged motors with speed errors, waist bearing friction, sensor noise) at
/// `hz`, with the given stepper.
fn hardware(theta0: [f64; 3], hz: f64, stepper: Stepper) -> TwinOptions {
    TwinOptions {
        physics_hz: hz,
        stepper,
        ..twin_options(ProfileKind::Hardware, theta0)
    }
}

/// The all-joints test, its start pose and the paper's controller with the exact nominal model.
fn all_joints(c: &CraneModel) -> (Trajectory, [f64; 3], Controller) {
    let traj = SuiteTest::All
        .trajectory(1.0, &c.envelope, &c.limits)
        .unwrap();
    let theta0 = traj.sample(0.0).theta;
    let ctl = Controller::new(nominal_model(c, 0.0).unwrap(), Gains::PAPER);
    (traj, theta0, ctl)
}

/// From the same state, one direct step and one step of Rapier's pipeline give the same joint
/// velocities and angles, at every step of 12 s of the all-joints test under the paper's controller
/// (the controller closed on the pipeline's run), at 400 Hz and 2 kHz. The two differ in Rapier's
/// semi-implicit Coriolis term, O(dt² ‖∂h/∂θ̇‖ ‖θ̈‖) per step, and in what Rapier's Gauss–Seidel
/// sweeps of the waist servo and bearing leave of the exact solution the direct step takes.
#[test]
fn direct_and_rapier_pipelines_agree_step_by_step() {
    let c = crane();
    let (traj, theta0, ctl) = all_joints(&c);
    for hz in [400.0, 2000.0] {
        let direct = TwinModel::new(&c, hardware(theta0, hz, Stepper::Direct)).unwrap();
        let rapier = TwinModel::new(&c, hardware(theta0, hz, Stepper::RapierPipeline)).unwrap();
        let mut d = rapier.make_data();
        let dt = rapier.dt();
        let sub = (hz / 400.0).round() as usize;
        let n = (12.0 / dt).round() as usize;
        let mut omega_c = [0.0; 3];
        let (mut worst_v, mut worst_q) = (0.0f64, 0.0f64);
        let mut probe_paths = StepPathCounts::default();
        for k in 0..n {
            if k % sub == 0 {
                let s = traj.sample(k as f64 * dt);
                omega_c = ctl
                    .command(&d.state().theta_sensed, &s.theta, &s.theta_dot)
                    .omega_c;
            }
            let mut probe = d.clone();
            let before = probe.step_paths();
            step(&direct, &mut probe, &omega_c).unwrap();
            step(&rapier, &mut d, &omega_c).unwrap();
            let after = probe.step_paths();
            probe_paths.direct += after.direct - before.direct;
            probe_paths.pipeline += after.pipeline - before.pipeline;
            let (a, b) = (probe.state(), d.state());
            for j in 0..3 {
                let dv = (a.theta_dot[j] - b.theta_dot[j]).abs();
                worst_v = worst_v.max(dv);
                worst_q = worst_q.max((a.theta[j] - b.theta[j]).abs());
            }
        }
        eprintln!(
            "{hz} Hz: {n} steps, max |dtheta_dot| {worst_v:.3e} rad/s, max |dtheta| {worst_q:.3e} rad, \
             probe paths {probe_paths:?}"
        );
        // The comparison is one of steppers only if each took its own path: every probe step the
        // direct one (no joint limit comes within reach in this test), every step of the reference
        // Rapier's pipeline.
        let n = n as u64;
        assert_eq!(
            probe_paths,
            StepPathCounts {
                direct: n,
                pipeline: 0
            },
            "{hz} Hz: the direct twin's steps"
        );
        assert_eq!(
            d.step_paths(),
            StepPathCounts {
                direct: 0,
                pipeline: n
            },
            "{hz} Hz: the reference's steps"
        );
        // Rapier solves the whole free acceleration with M + dt ∂h/∂θ̇ instead of M, a relative
        // difference of about 2 dt |θ̇| (5e-4 at 400 Hz and 0.1 rad/s) on each step's velocity
        // change; measured: 1.8e-8 rad/s and 4.6e-11 rad at 400 Hz.
        assert!(worst_v < 1e-7, "{hz} Hz: velocities differ by {worst_v}");
        assert!(worst_q < 1e-9, "{hz} Hz: angles differ by {worst_q}");
    }
}

/// The whole all-joints test flown by the paper's controller on the direct twin and on Rapier's
/// pipeline: the tracking errors agree to 1e-5° at every control tick. The encoders are not
/// quantized here: the two steppers differ by about 1e-8 rad/s per step, and where that difference
/// moves a reading across a quantization level (2π/65536 rad) the controller's command differs by a
/// level's worth from then on (measured: 2.3e-4° later in the run), which compares quantization, not
/// steppers.
#[test]
fn a_closed_loop_run_is_the_same_on_both_steppers() {
    let c = crane();
    let (traj, theta0, ctl) = all_joints(&c);
    let fly = |stepper| {
        let mut opts = hardware(theta0, 2000.0, stepper);
        opts.sensors.quantization = [0.0; 3];
        let mut twin = Twin::new(&c, opts).unwrap();
        let mut err = Vec::new();
        let n = (traj.duration() / twin.dt()).round() as usize;
        let mut omega_c = [0.0; 3];
        for k in 0..n {
            if k % 5 == 0 {
                let s = traj.sample(k as f64 * twin.dt());
                omega_c = ctl
                    .command(&twin.state().theta_sensed, &s.theta, &s.theta_dot)
                    .omega_c;
                err.push([0, 1, 2].map(|j| twin.state().theta[j] - s.theta[j]));
            }
            twin.step(&omega_c).unwrap();
        }
        (err, n as u64, twin.step_paths())
    };
    let ((a, n, direct_paths), (b, _, pipeline_paths)) =
        (fly(Stepper::Direct), fly(Stepper::RapierPipeline));
    // Each run took its own path at every step (no joint limit comes within reach in this test).
    assert_eq!(
        direct_paths,
        StepPathCounts {
            direct: n,
            pipeline: 0
        }
    );
    assert_eq!(
        pipeline_paths,
        StepPathCounts {
            direct: 0,
            pipeline: n
        }
    );
    let worst = a
        .iter()
        .zip(&b)
        .flat_map(|(x, y)| (0..3).map(move |j| (x[j] - y[j]).abs()))
        .fold(0.0f64, f64::max);
    eprintln!(
        "{} ticks: tracking errors differ by at most {:.3e} deg",
        a.len(),
        worst.to_degrees()
    );
    assert!(worst.to_degrees() < 1e-5, "{}", worst.to_degrees());
}

/// h(θ, θ̇) = C(θ, θ̇) θ̇ with the Christoffel symbols of the mass matrix,
/// h_i = Σ_jk (∂M_ij/∂θ_k − ½ ∂M_jk/∂θ_i) θ̇_j θ̇_k, ∂M by central differences, at random poses and
/// rates.
#[test]
fn coriolis_forces_are_the_christoffel_symbols_of_the_mass_matrix() {
    let c = crane();
    let mut twin = Twin::new(&c, TwinOptions::default()).unwrap();
    let mut seed = 0x5EED_0012_u64;
    let mut uniform = |lo: f64, hi: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let h = 1e-6;
    for _ in 0..20 {
        let theta = [uniform(-1.5, 1.5), uniform(-0.4, 0.6), uniform(-0.6, 0.4)];
        let rate = [uniform(-0.5, 0.5), uniform(-0.5, 0.5), uniform(-0.5, 0.5)];
        let mut dm = [Matrix3::zeros(); 3];
        for k in 0..3 {
            let (mut p, mut q) = (theta, theta);
            p[k] += h;
            q[k] -= h;
            twin.set_pose(p).unwrap();
            let mp = twin.mass_matrix();
            twin.set_pose(q).unwrap();
            dm[k] = (mp - twin.mass_matrix()) / (2.0 * h);
        }
        let mut expect = Vector3::<f64>::zeros();
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    expect[i] += (dm[k][(i, j)] - 0.5 * dm[i][(j, k)]) * rate[j] * rate[k];
                }
            }
        }
        twin.set_pose(theta).unwrap();
        twin.set_velocity(rate).unwrap();
        let got = twin.bias_forces();
        let scale = expect.norm().max(1e-3);
        assert!(
            (got - expect).norm() < 1e-5 * scale,
            "theta {theta:?} rate {rate:?}: h = {got} vs {expect}"
        );
    }
}

/// The twin step on the direct path (no joint limit within reach) performs no heap allocation.
#[test]
fn a_direct_step_does_not_allocate() {
    let c = crane();
    let mut twin = Twin::new(&c, hardware([0.0, -0.5, -0.6], 400.0, Stepper::Direct)).unwrap();
    twin.step(&[0.0, 0.5, 0.5]).unwrap();
    let before = counting::allocations();
    for k in 0..400 {
        let w = if k % 2 == 0 { 0.5 } else { -0.5 };
        twin.step(&[0.1, w, w]).unwrap();
    }
    let n = counting::allocations() - before;
    assert_eq!(n, 0, "400 direct steps allocated {n} times");
    assert_eq!(
        twin.step_paths(),
        StepPathCounts {
            direct: 401,
            pipeline: 0
        },
        "the steps measured took the direct path"
    );
}

/// The link poses the direct step computes from θ are Rapier's forward kinematics of the same θ
/// (a twin placed there by Rapier), to 1e-12, after 2 s of direct steps with all joints moving.
#[test]
fn direct_link_poses_are_rapiers_forward_kinematics() {
    let c = crane();
    let opts = hardware([0.0, -0.3, -0.4], 400.0, Stepper::Direct);
    let mut twin = Twin::new(&c, opts).unwrap();
    for _ in 0..800 {
        twin.step(&[2.0, 3.0, -2.0]).unwrap();
    }
    assert_eq!(
        twin.step_paths(),
        StepPathCounts {
            direct: 800,
            pipeline: 0
        },
        "the poses compared are the direct step's"
    );
    let theta = twin.state().theta;
    assert!((theta[0] - 0.0).abs() > 0.01, "the waist moved: {theta:?}");
    let mut placed = Twin::new(&c, opts).unwrap();
    placed.set_pose(theta).unwrap();
    for b in 0..3 {
        let (p, q) = (twin.body_pose(b), placed.body_pose(b));
        let dp = (p.translation.vector - q.translation.vector).norm();
        let dr = p.rotation.angle_to(&q.rotation);
        assert!(dp < 1e-12 && dr < 1e-12, "body {b}: {dp} m, {dr} rad");
    }
}

/// With a payload on the hook (`lsms_twin::twin::hook`), picked from a pad and lifted by the
/// paper's controller, the direct step and Rapier's pipeline still agree step by step: the sling's
/// pull on K enters the direct step as Jᵀ F_K and Rapier's as a force and torque on the forearm.
/// They differ by Rapier's semi-implicit Coriolis term, which scales with θ̈: measured 3.5e-7 rad/s
/// at a largest θ̈ of 1.43 rad/s² (the lift-off rings the sling), 1e-4 of the largest velocity
/// change in a step; with the payload fixed at K on the same path, 4.8e-8 rad/s at 0.36 rad/s².
/// A force or torque applied wrongly on one path would differ by the step's whole change.
#[test]
fn with_a_payload_on_the_hook_both_steppers_agree_step_by_step() {
    use lsms_control::trajectory::Row;
    use lsms_twin::twin::hook::{Pad, Terrain, SLING_LENGTH_M};
    let c = crane();
    let theta0 = [0.0, 0.1, -0.3];
    let k = lsms_control::geometry::forward_kinematics(&c.geometry.points, &theta0).k;
    let terrain = Terrain::new(&[Pad {
        centre: [k.x, k.y],
        half_side: 0.3,
        surface_z: k.z + SLING_LENGTH_M,
    }])
    .unwrap();
    let opts = |stepper| TwinOptions {
        payload_kg: 0.0,
        terrain,
        ..hardware(theta0, 400.0, stepper)
    };
    let direct = TwinModel::new(&c, opts(Stepper::Direct)).unwrap();
    let rapier = TwinModel::new(&c, opts(Stepper::RapierPipeline)).unwrap();
    let row = |t: f64, theta: [f64; 3]| Row {
        t,
        theta,
        theta_dot: None,
    };
    // The shoulder rises 3° over 4 s after a second's hold: K lifts the payload off its pad.
    let up = [0.0, 0.1 + 3f64.to_radians(), -0.3];
    let traj = Trajectory::from_rows(&[
        row(0.0, theta0),
        row(1.0, theta0),
        row(5.0, up),
        row(7.0, up),
    ])
    .unwrap();
    let ctl = Controller::new(nominal_model(&c, 0.0).unwrap(), Gains::PAPER);
    let mut d = rapier.make_data();
    lsms_twin::twin::inject::pick(&rapier, &mut d, 20.0, 0.0).unwrap();
    let dt = rapier.dt();
    let n = (7.0 / dt).round() as usize;
    let (mut worst_v, mut max_change, mut lifted) = (0.0f64, 0.0f64, false);
    for k in 0..n {
        let s = traj.sample(k as f64 * dt);
        let omega_c = ctl
            .command(&d.state().theta_sensed, &s.theta, &s.theta_dot)
            .omega_c;
        let mut probe = d.clone();
        let v0 = d.state().theta_dot;
        step(&direct, &mut probe, &omega_c).unwrap();
        step(&rapier, &mut d, &omega_c).unwrap();
        lifted |= d.hooked().unwrap().lifted;
        for j in 0..3 {
            let v = d.state().theta_dot[j];
            max_change = max_change.max((v - v0[j]).abs());
            worst_v = worst_v.max((probe.state().theta_dot[j] - v).abs());
        }
    }
    let held = d.hooked().unwrap();
    eprintln!(
        "{n} steps: max |dtheta_dot| {worst_v:.3e} rad/s, largest change in a step {max_change:.3e} rad/s; \
         sling {:.3} N at the end",
        held.sling_tension
    );
    assert!(lifted, "the payload left its pad");
    assert!((held.sling_tension - 20.0 * 1.62).abs() < 0.05 * 20.0 * 1.62);
    assert!(
        worst_v < 1e-3 * max_change,
        "velocities differ by {worst_v} rad/s, {} of a step's change",
        worst_v / max_change
    );
}
