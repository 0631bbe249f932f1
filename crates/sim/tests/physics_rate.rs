//! The hardware twin at the control rate flies the paper's tests as it does at ten times the rate:
//! the waist servo carries the bearing friction (the exact joint solution, not one Gauss–Seidel
//! sweep) and the waist and spools turn through each step's mean motor speed (not its end speed).
//! Each of those, done the other way, is a first-order error of about 2·10⁻³° at 400 Hz on these
//! runs (docs/physics_rate.md). Here, tick by tick, the old treatment differs from the 4 kHz run
//! by 1.6·10⁻³° on the waist test and the new one by 2.6·10⁻⁴°. What is left (with exact sensors
//! too) falls in the first ticks, as the waist starts to turn from rest: the semi-implicit Euler
//! step's own first-order error while the velocity changes.
use lsms_control::{Controller, Gains};
use lsms_model::belief::{nominal_controller, CableGeometry, HARDWARE_EPSILON};
use lsms_model::CraneModel;
use lsms_sim::profile::{twin_options, ProfileKind};
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::{fly, LoopOptions, TwinPlant};
use lsms_sim::step_study::{largest_difference, sweep, CONTROL_HZ};
use lsms_twin::{Stepper, TwinOptions};

/// |e_j| (deg) at every control tick of the first `seconds` of `test` on the hardware twin at `hz`.
fn errors(c: &CraneModel, test: SuiteTest, seconds: f64, hz: f64) -> Vec<[f64; 3]> {
    let traj = test.trajectory(1.0, &c.envelope, &c.limits).unwrap();
    let mut ctl =
        nominal_controller(c, HARDWARE_EPSILON, CableGeometry::Point, Gains::PAPER).unwrap();
    let opts = TwinOptions {
        physics_hz: hz,
        ..twin_options(ProfileKind::Hardware, traj.sample(0.0).theta)
    };
    let mut plant = TwinPlant::new(c, opts).unwrap();
    let run = fly(
        &mut plant,
        &mut ctl,
        &traj,
        &LoopOptions {
            t_end: Some(seconds),
            ..LoopOptions::default()
        },
        &mut (),
    );
    assert!(run.error.is_none(), "{:?}", run.error);
    run.ticks.iter().map(|t| t.e.map(f64::to_degrees)).collect()
}

#[test]
fn the_hardware_twin_at_the_control_rate_tracks_as_at_ten_times_it() {
    let c = CraneModel::from_file(lsms_model::default_urdf_path()).unwrap();
    for (test, seconds) in [(SuiteTest::Waist, 40.0), (SuiteTest::All, 40.0)] {
        let coarse = errors(&c, test, seconds, 400.0);
        let fine = errors(&c, test, seconds, 4000.0);
        assert_eq!(coarse.len(), fine.len());
        let mut worst = [0.0f64; 3];
        let mut largest = [0.0f64; 3];
        for (a, b) in coarse.iter().zip(&fine) {
            for j in 0..3 {
                worst[j] = worst[j].max((a[j] - b[j]).abs());
                largest[j] = largest[j].max(b[j].abs());
            }
        }
        println!(
            "{}: max |e(400 Hz) - e(4 kHz)| = {:.2e}, {:.2e}, {:.2e} deg (max |e| {largest:.3?})",
            test.key(),
            worst[0],
            worst[1],
            worst[2]
        );
        // The runs move: the tracking errors are far above the difference.
        assert!(largest.iter().all(|e| *e > 1e-2), "{largest:?}");
        assert!(worst.iter().all(|d| *d < 5e-4), "{}: {worst:?}", test.key());
    }
}

/// The step-error sweep ([`lsms_sim::step_study`]: shoulder and elbow from rest across θ1*, ideal
/// motors, point pulleys, the URDF's cables) at the control rate stays within 10⁻³° of the same sweep
/// at 8 kHz at every tick, and within 2·10⁻⁴° once the start's ringing has passed. The cable damper
/// taken at the end-of-step velocity alone (the implicit damper, first order) measured 2.9·10⁻³° and
/// 1.6·10⁻³°; averaged over the half steps either side of the step's start it measures 3.8·10⁻⁴°
/// and 5.6·10⁻⁵° (`examples/step_error.rs`, against 32 kHz).
#[test]
fn the_fast_sweep_at_the_control_rate_is_within_a_thousandth_of_a_degree() {
    let c = CraneModel::from_file(lsms_model::default_urdf_path()).unwrap();
    let ctl = Controller::new(c.analytic(), Gains::PAPER);
    let (coarse, _) = sweep(&c, &ctl, 400.0, Stepper::Direct).unwrap();
    let (fine, _) = sweep(&c, &ctl, 8000.0, Stepper::Direct).unwrap();
    assert_eq!(coarse.len(), fine.len());
    let (whole, at) = largest_difference(&coarse, &fine, 0);
    let (settled, _) = largest_difference(&coarse, &fine, CONTROL_HZ as usize);
    let moved = (fine[fine.len() - 1][1] - fine[0][1]).abs().to_degrees();
    println!(
        "400 Hz vs 8 kHz: {:.2e} deg at t = {:.3} s, {:.2e} deg after 1 s (shoulder moved {moved:.1} deg)",
        whole.to_degrees(),
        at as f64 / CONTROL_HZ,
        settled.to_degrees()
    );
    assert!(moved > 30.0, "{moved}");
    assert!(whole.to_degrees() < 1e-3, "{}", whole.to_degrees());
    assert!(settled.to_degrees() < 2e-4, "{}", settled.to_degrees());
}
