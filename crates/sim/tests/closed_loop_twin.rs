//! The paper's controller flying the physics twin: short versions of the four tests, Lemma 1 in the
//! loop (decay at rate κ_i through a switch), and Theorems 1–2's bounds against measured errors.
use lsms_control::trajectory::{Row, Trajectory};
use lsms_control::{Cable, Controller, Gains};
use lsms_model::belief::{nominal_model, HARDWARE_EPSILON};
use lsms_model::CraneModel;
use lsms_sim::profile::{theorem_bounds, twin_options, ProfileKind};
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::{error_stats, fly, switches, LoopOptions, Run, TwinPlant};
use lsms_twin::twin::EARTH_GRAVITY;
use lsms_twin::TwinOptions;

fn crane() -> CraneModel {
    CraneModel::from_file(lsms_model::default_urdf_path()).unwrap()
}

fn fly_twin(
    c: &CraneModel,
    kind: ProfileKind,
    eps: f64,
    traj: &Trajectory,
    theta0: [f64; 3],
) -> Run {
    let mut ctl = Controller::new(nominal_model(c, eps).unwrap(), Gains::PAPER);
    let mut plant = TwinPlant::new(c, twin_options(kind, theta0)).unwrap();
    fly(&mut plant, &mut ctl, traj, &LoopOptions::default(), &mut ())
}

/// The four tests, full length, on the ideal profile: the twin tracks within 0.05° after the first
/// second (issue target), and its contacts change as often as the controller believed they would.
#[test]
fn suite_on_the_ideal_twin() {
    let c = crane();
    for test in SuiteTest::ALL {
        let traj = test.trajectory(1.0, &c.envelope, &c.limits).unwrap();
        let run = fly_twin(&c, ProfileKind::Ideal, 0.0, &traj, traj.sample(0.0).theta);
        assert!(run.error.is_none(), "{:?}", run.error);
        let s = error_stats(&run.ticks, 1.0);
        eprintln!("{}: max {:?} deg", test.key(), s.max_deg);
        for j in 0..3 {
            assert!(
                s.max_deg[j] <= 0.05,
                "{} joint {j}: {} deg",
                test.key(),
                s.max_deg[j]
            );
        }
        let sw = switches(&run.ticks);
        let believed = sw.iter().filter(|x| x.believed).count();
        let contact = sw.iter().filter(|x| !x.believed).count();
        assert_eq!(believed, contact, "{}: {sw:?}", test.key());
    }
}

/// A trajectory at constant rates from θ_d(0), as rows with rates (so it is exactly linear).
fn ramp(start_deg: [f64; 3], rate_deg: [f64; 3], duration: f64) -> Trajectory {
    let rows: Vec<Row> = (0..=4)
        .map(|k| {
            let t = duration * k as f64 / 4.0;
            Row {
                t,
                theta: [0, 1, 2].map(|j| (start_deg[j] + rate_deg[j] * t).to_radians()),
                theta_dot: Some(rate_deg.map(f64::to_radians)),
            }
        })
        .collect();
    Trajectory::from_rows(&rows).unwrap()
}

/// Lemma 1 in the loop: with 2° of initial error on every joint the measured decay rate of |e_i|
/// (log-linear fit over the first second) is within 2 % of κ_i, with switches of both cables inside
/// that second. Lemma 1 rests on Assumption 1 (cables in tension): e^(−κt) from 2° asks the joints
/// for |θ̈| up to κ² |e0| ≈ 0.43 rad/s², more than lunar gravity can supply against cables that only
/// pull (in lunar gravity the cables go slack in the first 0.2 s and the fit is off by 7 %), so this
/// runs in Earth gravity. The twin starts in the loop's own motion θ̇ = θ̇_d − κ e0.
#[test]
fn lemma1_decay_rates_in_the_twin() {
    let c = crane();
    let m = c.analytic();
    let traj = ramp([0.0, -24.5, 40.5], [3.0, -2.0, -2.0], 2.0);
    let e0 = [2f64, -2.0, -2.0].map(f64::to_radians);
    let d0 = traj.sample(0.0).theta;
    let theta0 = [d0[0] + e0[0], d0[1] + e0[1], d0[2] + e0[2]];
    // Lemma 1's closed loop moves at θ̇ = θ̇_d − κ e from t0 on: start the twin in that motion (a twin
    // at rest would have to take the step in motor speed, which rings its stiff cables slack).
    let mut ctl = Controller::new(nominal_model(&c, 0.0).unwrap(), Gains::PAPER);
    let opts = TwinOptions {
        gravity: EARTH_GRAVITY,
        ..twin_options(ProfileKind::Ideal, theta0)
    };
    let mut plant = TwinPlant::new(&c, opts).unwrap();
    let s0 = traj.sample(0.0);
    let k = Gains::PAPER.as_array();
    let u0 = [0, 1, 2].map(|j| s0.theta_dot[j] - k[j] * e0[j]);
    plant.twin.set_velocity(u0).unwrap();
    let run = fly(
        &mut plant,
        &mut ctl,
        &traj,
        &LoopOptions::default(),
        &mut (),
    );
    assert!(run.error.is_none(), "{:?}", run.error);
    assert!(
        run.ticks
            .iter()
            .filter(|t| t.t <= 1.0)
            .all(|t| t.tension[0] > 0.0 && t.tension[1] > 0.0),
        "Assumption 1: both cables stay taut"
    );
    let first: Vec<_> = run.ticks.iter().filter(|t| t.t <= 1.0).collect();
    let sw = switches(&run.ticks);
    assert!(
        sw.iter().any(|x| x.cable == Cable::A && x.t <= 1.0),
        "a switch of cable A in the first second"
    );
    assert!(
        sw.iter().any(|x| x.cable == Cable::B && x.t <= 1.0),
        "a switch of cable B in the first second"
    );
    for j in 0..3 {
        let (mut sx, mut sy, mut sxx, mut sxy, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for t in &first {
            let y = t.e[j].abs().ln();
            sx += t.t;
            sy += y;
            sxx += t.t * t.t;
            sxy += t.t * y;
            n += 1.0;
        }
        let rate = -(n * sxy - sx * sy) / (n * sxx - sx * sx);
        eprintln!(
            "joint {j}: decay rate {rate:.4} 1/s vs kappa {} ({:+.2} %)",
            k[j],
            100.0 * (rate / k[j] - 1.0)
        );
        assert!(
            (rate / k[j] - 1.0).abs() < 0.02,
            "joint {j}: {rate} vs {}",
            k[j]
        );
    }
    let _ = m;
}

/// Theorems 1 and 2 in the loop: on the hardware profile, the measured errors stay below the
/// ultimate bounds of Eq. (38) and (41) computed for its δ̄ and ε.
#[test]
fn theorem_bounds_hold_on_the_hardware_twin() {
    let c = crane();
    let traj = SuiteTest::All
        .trajectory(1.0, &c.envelope, &c.limits)
        .unwrap();
    let nominal = nominal_model(&c, HARDWARE_EPSILON).unwrap();
    let mut ctl = Controller::new(nominal, Gains::PAPER);
    let mut plant = TwinPlant::new(
        &c,
        twin_options(ProfileKind::Hardware, traj.sample(0.0).theta),
    )
    .unwrap();
    let run = fly(
        &mut plant,
        &mut ctl,
        &traj,
        &LoopOptions {
            control_hz: 400.0,
            t_end: Some(100.0),
        },
        &mut (),
    );
    assert!(run.error.is_none(), "{:?}", run.error);
    let theta_d_bar = run
        .ticks
        .iter()
        .map(|t| t.theta_d_dot[1].hypot(t.theta_d_dot[2]))
        .fold(0.0, f64::max);
    let (th1, th2) = theorem_bounds(
        &c,
        &Controller::new(nominal, Gains::PAPER),
        ProfileKind::Hardware,
        theta_d_bar,
    );
    assert!(
        th1.conditions_met && th2.conditions_met && th2.gain_ratio_ok,
        "{th2:?}"
    );
    let max_e0 = run.ticks.iter().map(|t| t.e[0].abs()).fold(0.0, f64::max);
    let max_e = run
        .ticks
        .iter()
        .map(|t| t.e[1].hypot(t.e[2]))
        .fold(0.0, f64::max);
    eprintln!(
        "waist: measured {:.4} deg, bound {:.4} deg; shoulder-elbow: measured {:.4} deg, bound {:.4} deg",
        max_e0.to_degrees(), th1.ultimate_bound.to_degrees(), max_e.to_degrees(), th2.ultimate_bound.to_degrees()
    );
    assert!(max_e0 <= th1.ultimate_bound);
    assert!(max_e <= th2.ultimate_bound);
}
