//! Faults the crane survives (issue 11, §5): each fault injected into the hardware-profile twin in
//! the middle of a move is detected by the supervisor within a bound, reported as an event, and
//! the crane ends held at rest, finite and inside its joint limits. And the supervisor never acts
//! on the paper's tests: with it on, their tracking is bit-identical to a run without it.

use lsms_control::trajectory::{Blend, Row, Trajectory, Waypoint};
use lsms_control::{Cable, Controller, Gains, Joint};
use lsms_model::belief::{nominal_model, HARDWARE_EPSILON};
use lsms_model::CraneModel;
use lsms_sim::faults::{Fault, FaultSchedule, Motor, ScheduledFault};
use lsms_sim::profile::{twin_options, ProfileKind};
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::{fly, fly_guarded, LoopEvent, LoopOptions, Run, TwinPlant};
use lsms_sim::spec::PLANT_HZ;
use lsms_sim::supervisor::{Detection, Supervisor, SupervisorConfig};
use lsms_twin::TwinOptions;

fn crane() -> CraneModel {
    CraneModel::from_file(lsms_model::default_urdf_path()).unwrap()
}

/// The hardware profile's controller (the ε-perturbed belief, the paper's gains).
fn controller(c: &CraneModel) -> Controller {
    Controller::new(nominal_model(c, HARDWARE_EPSILON).unwrap(), Gains::PAPER)
}

/// The hardware-profile twin at rest at `theta0`, at the suite's physics rate, with `payload_kg`.
fn plant(c: &CraneModel, theta0: [f64; 3], payload_kg: f64) -> TwinPlant {
    let opts = TwinOptions {
        physics_hz: PLANT_HZ,
        payload_kg,
        ..twin_options(ProfileKind::Hardware, theta0)
    };
    TwinPlant::new(c, opts).unwrap()
}

/// The hardware profile's supervisor at 400 Hz.
fn supervisor(c: &CraneModel) -> Supervisor {
    Supervisor::new(SupervisorConfig::for_profile(
        c,
        nominal_model(c, HARDWARE_EPSILON).unwrap(),
        ProfileKind::Hardware,
        400.0,
    ))
}

/// A move of every joint from rest, rest to rest over 8 s after 0.5 s of hold, checked against Ω_s,
/// the joint limits and the motors.
fn moving(c: &CraneModel) -> Trajectory {
    let deg = |d: [f64; 3]| d.map(f64::to_radians);
    let w = [
        Waypoint {
            t: 0.0,
            theta: deg([0.0, 0.0, 0.0]),
        },
        Waypoint {
            t: 0.5,
            theta: deg([0.0, 0.0, 0.0]),
        },
        Waypoint {
            t: 8.5,
            theta: deg([12.0, 10.0, 14.0]),
        },
    ];
    let traj = Trajectory::through_waypoints(&w, Blend::Stop).unwrap();
    traj.check(&c.envelope, &c.limits).unwrap();
    lsms_sim::feasibility::check_motor_limits(c, &controller(c), &traj).unwrap();
    traj
}

/// Time of the fault in the move (s): mid-move, every joint turning.
const T_FAULT: f64 = 3.0;
/// How long the run goes on after the fault (s).
const AFTER: f64 = 10.0;

/// Fly the move with `payload_kg` at K, `fault` at [`T_FAULT`] and the supervisor, to
/// [`T_FAULT`] + [`AFTER`].
fn fly_fault(c: &CraneModel, fault: Fault, payload_kg: f64) -> (Run, TwinPlant) {
    let traj = moving(c);
    let mut p = plant(c, traj.sample(0.0).theta, payload_kg);
    let mut ctl = controller(c);
    let mut sup = supervisor(c);
    let mut faults = FaultSchedule::new(vec![ScheduledFault { fault, t: T_FAULT }]);
    let run = fly_guarded(
        &mut p,
        &mut ctl,
        &traj,
        &LoopOptions {
            control_hz: 400.0,
            t_end: Some(T_FAULT + AFTER),
        },
        &mut (),
        &mut faults,
        Some(&mut sup),
    );
    (run, p)
}

/// What a fault run must end as: no error, the fault injected then detected within `bound` s of
/// `T_FAULT` as `expect`, every tick finite, the joints inside their URDF limits, and the crane held
/// at rest over the last second (every motor commanded 0, joint rates small).
fn check_fault_run(
    c: &CraneModel,
    fault: Fault,
    bound: f64,
    expect: fn(&Detection) -> bool,
) -> (f64, f64) {
    check_fault_run_with(c, fault, 35.0, bound, expect)
}

/// [`check_fault_run`] with `payload_kg` at K.
fn check_fault_run_with(
    c: &CraneModel,
    fault: Fault,
    payload_kg: f64,
    bound: f64,
    expect: fn(&Detection) -> bool,
) -> (f64, f64) {
    let (run, p) = fly_fault(c, fault, payload_kg);
    assert!(run.error.is_none(), "{fault}: {:?}", run.error);
    assert!(
        matches!(run.events.first(), Some(LoopEvent::FaultInjected { fault: f, t }) if *f == fault && (*t - T_FAULT).abs() < 1e-9),
        "{fault}: {:?}",
        run.events
    );
    let (t_det, det) = run
        .detection()
        .unwrap_or_else(|| panic!("{fault}: not detected"));
    let delay = t_det - T_FAULT;
    assert!(
        (0.0..=bound).contains(&delay),
        "{fault}: detected {delay} s after the fault (bound {bound} s)"
    );
    assert!(expect(&det), "{fault}: detected as {det}");
    let limits =
        [Joint::Waist, Joint::Shoulder, Joint::Elbow].map(|j| p.twin.model().joint_limits(j));
    for t in &run.ticks {
        assert!(
            t.theta
                .iter()
                .chain(&t.omega)
                .chain(&t.omega_c)
                .all(|x| x.is_finite()),
            "{fault}: non-finite tick at {}",
            t.t
        );
        for j in 0..3 {
            assert!(
                t.theta[j] >= limits[j][0] - LIMIT_TOL && t.theta[j] <= limits[j][1] + LIMIT_TOL,
                "{fault}: joint {j} at {} rad at t = {}",
                t.theta[j],
                t.t
            );
        }
        if t.t > t_det {
            assert_eq!(
                t.omega_c[0], 0.0,
                "{fault}: the supervisor holds the waist at {}",
                t.t
            );
        }
    }
    let end = run.ticks.last().unwrap().t;
    let last: Vec<_> = run.ticks.iter().filter(|t| t.t >= end - 1.0).collect();
    let h = 1.0 / 400.0;
    let s = p.twin.state();
    let rest = rest_rates(c, &s.theta);
    let mut rate = [0.0f64; 3];
    for w in last.windows(2) {
        for j in 0..3 {
            rate[j] = rate[j].max(((w[1].theta[j] - w[0].theta[j]) / h).abs());
        }
    }
    eprintln!(
        "{fault}: detected after {:.4} s as {det}; final θ = {:?} deg, max |θ̇| over the last second {:.5?} rad/s (rest bound {:.5?}), at the end {:.2e} rad/s",
        delay,
        s.theta.map(f64::to_degrees),
        rate,
        rest,
        s.theta_dot.iter().fold(0.0f64, |a, v| a.max(v.abs()))
    );
    for j in 0..3 {
        assert!(
            rate[j] <= rest[j],
            "{fault}: joint {j} still moving at {} rad/s in the last second (rest: {} rad/s)",
            rate[j],
            rest[j]
        );
    }
    (delay, rate.iter().fold(0.0, |a: f64, b| a.max(*b)))
}

/// How far (rad) a joint may press into its URDF limit when it falls onto it (Rapier's limit
/// constraint is soft).
const LIMIT_TOL: f64 = 0.01;

/// Joint rates (rad/s) of a crane held at rest at `theta`: motors commanded 0 still turn at their
/// speed error |δ| ≤ δ̄ (Assumption 5), which moves the joints at most at Eq. (18)–(20) of ±δ̄
/// (the worst sign pattern), taken with a factor 1.5 for the cables' elastic ringing.
fn rest_rates(c: &CraneModel, theta: &[f64; 3]) -> [f64; 3] {
    let m = c.analytic();
    let d = lsms_sim::profile::HARDWARE_SPEED_ERROR;
    let mut out = [0.0f64; 3];
    for signs in 0..8 {
        let w = [0, 1, 2].map(|i| if signs >> i & 1 == 1 { d[i] } else { -d[i] });
        let r = m.joint_rates(theta, &w);
        for j in 0..3 {
            out[j] = out[j].max(1.5 * r[j].abs());
        }
    }
    out
}

/// A cut cable is detected as a lost tension that names it (alone, or with the other cable when
/// both readings fell in the same tick).
#[test]
fn a_cut_cable_is_detected_and_the_crane_held() {
    let c = crane();
    let names_a: fn(&Detection) -> bool = |d| {
        matches!(
            d,
            Detection::TensionLost {
                lost: [true, _],
                ..
            }
        )
    };
    let names_b: fn(&Detection) -> bool = |d| {
        matches!(
            d,
            Detection::TensionLost {
                lost: [_, true],
                ..
            }
        )
    };
    check_fault_run(&c, Fault::Cut(Cable::A), 0.05, names_a);
    check_fault_run(&c, Fault::Cut(Cable::B), 0.05, names_b);
}

/// A cut is told from a slack by the cable's length balance: after the lost tension, the joint the
/// cut cable held falls and its path outgrows the cable by more than `CUT_MARGIN_M` within a
/// quarter second, with no tension; the supervisor reports the cable cut (naming it) and holds,
/// never resuming.
#[test]
fn a_cut_cable_is_told_from_a_slack_one_and_named() {
    use lsms_sim::runner::LoopEvent;
    use lsms_sim::supervisor::CUT_MARGIN_M;
    let c = crane();
    for cable in Cable::ALL {
        let (run, _) = fly_fault(&c, Fault::Cut(cable), 35.0);
        let detections: Vec<(f64, Detection)> = run
            .events
            .iter()
            .filter_map(|e| match e {
                LoopEvent::Detected { t, detection } => Some((*t, *detection)),
                _ => None,
            })
            .collect();
        eprintln!("cut {cable}: {detections:?}");
        assert!(
            matches!(detections.first(), Some((_, Detection::TensionLost { .. }))),
            "{detections:?}"
        );
        let (t_cut, over) = detections
            .iter()
            .find_map(|(t, d)| match d {
                Detection::CableCut {
                    cable: named,
                    path_over_cable_m,
                    tension,
                } => {
                    assert_eq!(*named, cable, "{detections:?}");
                    assert!(*tension < 2.0);
                    Some((*t, *path_over_cable_m))
                }
                _ => None,
            })
            .unwrap_or_else(|| panic!("cut {cable}: never reported cut: {detections:?}"));
        assert!(over > CUT_MARGIN_M);
        assert!(
            t_cut - T_FAULT <= 0.25,
            "cut {cable} told {} s after it",
            t_cut - T_FAULT
        );
        assert!(
            !detections
                .iter()
                .any(|(_, d)| matches!(d, Detection::Resumed { .. })),
            "{detections:?}"
        );
    }
}

#[test]
fn a_stalled_motor_is_detected_and_the_crane_held() {
    let c = crane();
    for m in Motor::ALL {
        check_fault_run(&c, Fault::Stall(m), 0.1, move |d| {
            matches!(d, Detection::MotorStall { .. })
        });
    }
}

#[test]
fn a_frozen_encoder_is_detected_and_the_crane_held() {
    let c = crane();
    for j in Joint::ALL {
        check_fault_run(&c, Fault::EncoderStuck(j), 0.25, |d| {
            matches!(d, Detection::EncoderFrozen { .. })
        });
    }
}

#[test]
fn an_encoder_spike_is_detected_at_once_and_the_crane_held() {
    let c = crane();
    for j in Joint::ALL {
        check_fault_run(&c, Fault::EncoderSpike(j), 0.0025 + 1e-9, |d| {
            matches!(d, Detection::EncoderJump { .. })
        });
    }
}

#[test]
fn a_dropped_payload_is_detected_and_the_crane_held() {
    let c = crane();
    for kg in [35.0, 10.0] {
        check_fault_run_with(&c, Fault::PayloadDrop, kg, 0.025, |d| {
            matches!(d, Detection::PayloadLost { .. })
        });
    }
}

/// Length (s) of the section of each of the paper's tests flown with and without the supervisor.
const SECTION_S: f64 = 40.0;

/// The supervisor never acts on the paper's four tests (hardware profile, 35 kg, the first
/// [`SECTION_S`] of each, moves included): no detection, and every tick bit-identical to the run
/// without a supervisor.
#[test]
fn the_supervisor_never_acts_on_the_papers_tests() {
    let c = crane();
    for test in SuiteTest::ALL {
        let traj = test.trajectory(1.0, &c.envelope, &c.limits).unwrap();
        let opts = LoopOptions {
            control_hz: 400.0,
            t_end: Some(SECTION_S),
        };
        let theta0 = traj.sample(0.0).theta;
        let mut p = plant(&c, theta0, 35.0);
        let bare = fly(&mut p, &mut controller(&c), &traj, &opts, &mut ());
        let mut p = plant(&c, theta0, 35.0);
        let mut sup = supervisor(&c);
        let guarded = fly_guarded(
            &mut p,
            &mut controller(&c),
            &traj,
            &opts,
            &mut (),
            &mut FaultSchedule::none(),
            Some(&mut sup),
        );
        assert!(bare.error.is_none() && guarded.error.is_none());
        assert!(
            guarded.events.is_empty(),
            "{}: the supervisor acted: {:?}",
            test.key(),
            guarded.events
        );
        assert_eq!(bare.ticks.len(), guarded.ticks.len());
        for (a, b) in bare.ticks.iter().zip(&guarded.ticks) {
            assert_eq!(a, b, "{}: tick at {} differs", test.key(), a.t);
        }
    }
}

/// A trajectory at constant rates `rate_deg` (deg/s) from `start_deg` for `duration` s, given with
/// its rates: it starts with a velocity step from rest.
fn velocity_step(start_deg: [f64; 3], rate_deg: [f64; 3], duration: f64) -> Trajectory {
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

/// A desired velocity step at t = 0 puts a cable slack for a moment, and the paper's law rides it
/// out: within [`lsms_sim::supervisor::STEP_EXPLAINS_S`] of a commanded step the supervisor leaves a
/// slack to the law, so the supervised run is the law's own, bit for bit (before this, the supervisor
/// held and recovered, and the joints reached 4.2° against the law's 0.37°).
#[test]
fn a_velocity_step_puts_a_cable_slack_that_the_law_rides_out() {
    let c = crane();
    let traj = velocity_step([0.0, -20.0, 20.0], [5.0, 5.0, -5.0], 8.0);
    traj.check(&c.envelope, &c.limits).unwrap();
    lsms_sim::feasibility::check_motor_limits(&c, &controller(&c), &traj).unwrap();
    let fly_it = |supervised: bool| {
        let mut p = plant(&c, traj.sample(0.0).theta, 35.0);
        let mut sup = supervisor(&c);
        fly_guarded(
            &mut p,
            &mut controller(&c),
            &traj,
            &LoopOptions::default(),
            &mut (),
            &mut FaultSchedule::none(),
            if supervised { Some(&mut sup) } else { None },
        )
    };
    let (bare, run) = (fly_it(false), fly_it(true));
    assert!(bare.error.is_none() && run.error.is_none());
    let slack: Vec<f64> = bare
        .ticks
        .iter()
        .filter(|t| t.tension.iter().any(|&x| x < 1.0))
        .map(|t| t.t)
        .collect();
    assert!(!slack.is_empty(), "the step puts a cable slack");
    eprintln!(
        "the law alone: a cable slack on {} ticks between {:.4} s and {:.4} s",
        slack.len(),
        slack[0],
        slack[slack.len() - 1]
    );
    assert!(slack[slack.len() - 1] < lsms_sim::supervisor::STEP_EXPLAINS_S);
    let detections: Vec<_> = run
        .events
        .iter()
        .filter(|e| matches!(e, LoopEvent::Detected { .. }))
        .collect();
    assert!(detections.is_empty(), "{detections:?}");
    assert_eq!(run.ticks, bare.ticks, "the supervised run is the law's own");
    let worst = |r: &Run, j: usize| {
        r.ticks
            .iter()
            .map(|t| t.e[j].abs().to_degrees())
            .fold(0.0, f64::max)
    };
    for j in 0..3 {
        eprintln!("joint {j}: max |e| {:.4} deg", worst(&run, j));
        assert!(worst(&run, j) < 0.5);
    }
}

/// A dropped payload changes the multibody's mass properties both where the direct step reads them
/// and in Rapier's bodies: after the drop, a twin stepped by Rapier's pipeline still agrees with one
/// stepped directly (as they agree without faults), and both move away from a twin that kept its
/// payload; the static tensions fall to the bare crane's.
#[test]
fn a_dropped_payload_reaches_the_direct_step_and_rapiers_bodies_alike() {
    use lsms_twin::{StepPathCounts, Stepper, Twin};
    let c = crane();
    let theta0 = [0.1, 0.15, -0.2];
    let make = |stepper: Stepper, payload_kg: f64| {
        Twin::new(
            &c,
            TwinOptions {
                physics_hz: 2000.0,
                payload_kg,
                stepper,
                initial_theta: theta0,
                ..TwinOptions::default()
            },
        )
        .unwrap()
    };
    let mut direct = make(Stepper::Direct, 35.0);
    let mut rapier = make(Stepper::RapierPipeline, 35.0);
    let mut kept = make(Stepper::Direct, 35.0);
    let bare = make(Stepper::Direct, 0.0);
    let cmd = |k: usize| {
        let t = k as f64 / 2000.0;
        [0.5 * t.sin(), 10.0 * (2.0 * t).sin(), -8.0 * t.cos()]
    };
    for k in 0..200 {
        for tw in [&mut direct, &mut rapier, &mut kept] {
            tw.step(&cmd(k)).unwrap();
        }
    }
    direct.drop_payload();
    rapier.drop_payload();
    assert!(direct
        .events()
        .contains(&lsms_twin::TwinEvent::PayloadDropped { kg: 35.0 }));
    assert_eq!((direct.payload_kg(), kept.payload_kg()), (0.0, 35.0));
    let (m_bare, _) = bare.body_mass(2);
    assert!((direct.body_mass(2).0 - m_bare).abs() < 1e-12);
    let mut apart = 0.0f64;
    let mut moved = 0.0f64;
    for k in 200..1200 {
        for tw in [&mut direct, &mut rapier, &mut kept] {
            tw.step(&cmd(k)).unwrap();
        }
        for j in 0..3 {
            apart = apart.max((direct.state().theta[j] - rapier.state().theta[j]).abs());
            moved = moved.max((direct.state().theta[j] - kept.state().theta[j]).abs());
        }
    }
    eprintln!("after the drop: direct vs Rapier's pipeline {apart:.2e} rad, vs the twin that kept it {moved:.2e} rad");
    // The two twins compared took their own paths at every step (no joint limit within reach).
    assert_eq!(
        direct.step_paths(),
        StepPathCounts {
            direct: 1200,
            pipeline: 0
        }
    );
    assert_eq!(
        rapier.step_paths(),
        StepPathCounts {
            direct: 0,
            pipeline: 1200
        }
    );
    assert!(
        apart < 1e-6,
        "direct and Rapier's pipeline differ by {apart} rad"
    );
    assert!(
        moved > 1e3 * apart.max(1e-9),
        "the drop moved the crane by only {moved} rad"
    );
    // At the same pose the crane without its payload needs the bare crane's static tensions.
    let mut placed = make(Stepper::Direct, 35.0);
    placed.drop_payload();
    placed.set_pose(theta0).unwrap();
    let (t_drop, t_bare) = (placed.static_tensions(), bare.static_tensions());
    for cable in 0..2 {
        assert!(
            (t_drop[cable] - t_bare[cable]).abs() < 1e-9 * t_bare[cable].abs().max(1.0),
            "{t_drop:?} vs {t_bare:?}"
        );
    }
}

/// A slack that no commanded step explains (cable B's reading at 0 N for 0.1 s, 5 s into a hold at
/// rest) is taken for a slack cable: the supervisor reports the lost tension, holds and reels cable
/// B in, and once both read taut for `RESUME_S` it resumes tracking along a blend. Fed the readings
/// directly (encoders at rest with a little noise), so that the state machine is seen on its own.
#[test]
fn an_unexplained_slack_is_held_and_tracking_resumes() {
    use lsms_control::trajectory::Sample;
    use lsms_control::Readings;
    use lsms_sim::supervisor::{Supervise, RESUME_S};
    let c = crane();
    let mut sup = supervisor(&c);
    let theta = [0.0, -0.3, 0.3];
    let desired = Sample {
        theta,
        theta_dot: [0.0; 3],
        theta_ddot: [0.0; 3],
    };
    let mut seen = Vec::new();
    let mut reel = 0.0f64;
    for k in 0..4000 {
        let t = k as f64 / 400.0;
        let slack = (5.0..5.1).contains(&t);
        // Encoders with noise (the hardware profile's): a reading that never changes is frozen.
        let n = 1e-5 * (k as f64 * 1.7).sin();
        let r = Readings {
            t,
            theta: theta.map(|x| x + n),
            omega: [0.0; 3],
            tension: [450.0, if slack { 0.0 } else { 260.0 }],
        };
        let mut omega_c = [0.0; 3];
        if let Some(d) = sup.review(t, &r, &desired, &mut omega_c) {
            seen.push((t, d));
        }
        if slack {
            reel = reel.max(omega_c[2]);
        }
    }
    eprintln!("{seen:?}");
    assert_eq!(seen.len(), 2, "{seen:?}");
    assert!(matches!(
        seen[0].1,
        Detection::TensionLost {
            lost: [false, true],
            ..
        }
    ));
    assert!((seen[0].0 - 5.0).abs() < 0.01, "detected at {}", seen[0].0);
    assert!(reel > 0.0, "cable B reeled in while slack");
    assert!(matches!(seen[1].1, Detection::Resumed { .. }));
    assert!(
        (seen[1].0 - (5.1 + RESUME_S)).abs() < 0.01,
        "resumed at {}",
        seen[1].0
    );
    assert!(!sup.holding());
}

/// The length balance on readings fed directly, the spools still: cable B's tension vanishes for
/// 0.1 s at rest. If meanwhile the encoders show the forearm moving so that B's path shortens by
/// 3 mm (the forearm pushed up: the cable is longer than its path, slack), or nothing moves, the
/// supervisor holds and resumes; if they show B's path growing by 3 mm (the forearm falling off a
/// cut cable), it reports B cut and stays held.
#[test]
fn the_length_balance_tells_a_cut_from_a_slack_on_readings() {
    use lsms_control::trajectory::Sample;
    use lsms_control::Readings;
    use lsms_sim::supervisor::Supervise;
    let c = crane();
    let model = nominal_model(&c, HARDWARE_EPSILON).unwrap();
    let theta = [0.0, -0.3, 0.3];
    // dℓ_B/dθ2 at the pose (m/rad), for the forearm's fall that lengthens B's path.
    let lb = |t2: f64| model.cables(theta[1], t2).b.length;
    let slope = (lb(theta[2] + 1e-6) - lb(theta[2] - 1e-6)) / 2e-6;
    // The growth of B's path during the loss per case (m).
    for (name, grow) in [("pushed up", -0.003), ("still", 0.0), ("cut", 0.003)] {
        let mut sup = supervisor(&c);
        let desired = Sample {
            theta,
            theta_dot: [0.0; 3],
            theta_ddot: [0.0; 3],
        };
        let mut seen = Vec::new();
        for k in 0..2400 {
            let t = k as f64 / 400.0;
            let lost = (5.0..5.1).contains(&t);
            let n = 1e-5 * (k as f64 * 1.7).sin();
            let mut th = theta.map(|x| x + n);
            if t >= 5.0 {
                th[2] += (grow / slope) * ((t - 5.0) / 0.1).min(1.0);
            }
            let r = Readings {
                t,
                theta: th,
                omega: [0.0; 3],
                tension: [450.0, if lost { 0.0 } else { 260.0 }],
            };
            let mut omega_c = [0.0; 3];
            if let Some(d) = sup.review(t, &r, &desired, &mut omega_c) {
                seen.push((t, d));
            }
        }
        eprintln!("{name}: {seen:?}");
        assert!(
            matches!(seen[0].1, Detection::TensionLost { .. }),
            "{name}: {seen:?}"
        );
        let cut = seen.iter().any(|(_, d)| {
            matches!(
                d,
                Detection::CableCut {
                    cable: Cable::B,
                    ..
                }
            )
        });
        let resumed = seen
            .iter()
            .any(|(_, d)| matches!(d, Detection::Resumed { .. }));
        assert_eq!(cut, name == "cut", "{name}: {seen:?}");
        assert_eq!(resumed, name != "cut", "{name}: {seen:?}");
        assert_eq!(sup.holding(), name == "cut");
    }
}

/// Encoders slower than the control rate (50 Hz against 400 Hz): a reading held between two samples
/// is not a frozen encoder, so the supervisor stays silent through the elbow test, where it used to
/// hold the crane for an "encoder frozen" after 18 ms; an encoder that really sticks, mid-move, is
/// still caught.
#[test]
fn a_slow_encoders_held_sample_is_not_a_frozen_encoder() {
    use lsms_sim::estimation::{EstimationSpec, EstimatorKind, SensorTiming};
    use lsms_sim::spec::{ReferenceSpec, RunSpec};
    let c = std::sync::Arc::new(crane());
    let spec_with = |kind: EstimatorKind, faults: Vec<ScheduledFault>| {
        RunSpec::builder(
            c.clone(),
            ReferenceSpec::Test {
                test: SuiteTest::Elbow,
                time_scale: 1.0,
            },
        )
        .estimation(EstimationSpec {
            kind,
            timing: SensorTiming {
                encoder_hz: Some(50.0),
                latency_s: 0.0,
            },
            ..EstimationSpec::default()
        })
        .supervise(true)
        .faults(faults)
        .build()
        .unwrap()
    };
    let spec = |faults: Vec<ScheduledFault>| spec_with(EstimatorKind::None, faults);
    // No false alarm, with or without a filter: the 50 Hz samples ring cable A by about 5 % of its
    // tension at 3.1 Hz all run long (a stable, lightly damped loop whose beat once met the growth
    // test of the oscillation detector, `supervisor::OSC_MIN_FRACTION`).
    for kind in [
        EstimatorKind::None,
        EstimatorKind::Ukf,
        EstimatorKind::Hybrid,
    ] {
        let s = spec_with(kind, Vec::new());
        let run = s.fly(&mut *s.law(), &mut ()).unwrap().run;
        assert!(run.error.is_none(), "{kind:?}: {:?}", run.error);
        assert!(run.detection().is_none(), "{kind:?}: {:?}", run.events);
        let stats = lsms_sim::runner::error_stats(&run.ticks, s.path().start_time());
        assert!(stats.max_deg[2] < 0.2, "{kind:?}: {:?}", stats.max_deg);
    }
    let s = spec(Vec::new());

    // The elbow's encoder sticks where the elbow turns fastest.
    let path = s.path();
    let t_fast = (0..(path.end_time() * 10.0) as usize)
        .map(|i| i as f64 * 0.1)
        .max_by(|a, b| {
            let r = |t: f64| path.sample(t).theta_dot[2].abs();
            r(*a).total_cmp(&r(*b))
        })
        .unwrap();
    let stuck = spec(vec![ScheduledFault {
        fault: Fault::EncoderStuck(Joint::Elbow),
        t: t_fast,
    }]);
    let run = stuck.fly(&mut *stuck.law(), &mut ()).unwrap().run;
    let (t, det) = run.detection().expect("the stuck encoder is detected");
    assert!(
        matches!(
            det,
            Detection::EncoderFrozen {
                joint: Joint::Elbow,
                ..
            }
        ),
        "{det}"
    );
    assert!(
        t - t_fast < 0.25,
        "detected {:.3} s after the fault",
        t - t_fast
    );
}
