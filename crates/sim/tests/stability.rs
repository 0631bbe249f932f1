//! Stability before flight against the twin: a run the linearized loop finds unstable is refused
//! with the pose, the mode and its growth rate; flown anyway (`force`), its tension oscillation grows
//! in the twin at the predicted rate (within 20 %); the stable L35 passes the check and flies. The
//! same holds for a law's own states: an L1 filter too wide for the L35's cables is predicted
//! unstable and grows in the twin at the predicted rate, its default is predicted stable.

use lsms_control::{L1Augmented, L1Params};
use lsms_model::CraneModel;
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::Tick;
use lsms_sim::spec::{LawKind, ReferenceSpec, RunSpec, SpecError};
use std::sync::Arc;

/// The growth rate (1/s) of cable B's tension envelope until it first goes slack, and the span
/// (s) it is fitted over: the tension about its 1 s running mean, its largest deviation in each
/// 0.5 s window, ln of it against time by least squares over the windows whose envelope stands
/// above `floor_n` (the growth, not the noise floor).
fn envelope_growth(ticks: &[Tick], floor_n: f64) -> (f64, f64, f64) {
    let slack = ticks
        .iter()
        .position(|t| t.tension[1] < 1.0)
        .expect("the oscillation slackens cable B");
    assert!(slack > 800, "slack at tick {slack}");
    envelope_fit(&ticks[..slack], floor_n)
}

/// The growth rate (1/s) of cable B's tension envelope over `ticks` (as [`envelope_growth`]), and
/// the span it is fitted over.
fn envelope_fit(ticks: &[Tick], floor_n: f64) -> (f64, f64, f64) {
    let half = 200; // 0.5 s at 400 Hz
    let dev: Vec<(f64, f64)> = (half..ticks.len() - half)
        .map(|k| {
            let mean = ticks[k - half..k + half]
                .iter()
                .map(|t| t.tension[1])
                .sum::<f64>()
                / (2 * half) as f64;
            (ticks[k].t, (ticks[k].tension[1] - mean).abs())
        })
        .collect();
    let mut env = Vec::new();
    for w in dev.chunks(half) {
        let (t, a) = w
            .iter()
            .copied()
            .fold((0.0, 0.0), |m, x| if x.1 > m.1 { x } else { m });
        if a > floor_n {
            env.push((t, a.ln()));
        }
    }
    assert!(env.len() >= 4, "{} envelope points", env.len());
    let n = env.len() as f64;
    let (st, sy) = env.iter().fold((0.0, 0.0), |s, p| (s.0 + p.0, s.1 + p.1));
    let (mt, my) = (st / n, sy / n);
    let (sxy, sxx) = env.iter().fold((0.0, 0.0), |s, p| {
        (s.0 + (p.0 - mt) * (p.1 - my), s.1 + (p.0 - mt) * (p.0 - mt))
    });
    (env[0].0, env[env.len() - 1].0, sxy / sxx)
}

/// The predicted growth rate over a fitted span: `growth` at the poses the ticks pass through
/// from `t0` to `t1` (every 0.1 s), averaged.
fn predicted_growth(ticks: &[Tick], t0: f64, t1: f64, growth: impl Fn([f64; 3]) -> f64) -> f64 {
    let poses: Vec<[f64; 3]> = ticks
        .iter()
        .filter(|t| t.t >= t0 && t.t <= t1)
        .step_by(40)
        .map(|t| t.theta)
        .collect();
    poses.iter().map(|p| growth(*p)).sum::<f64>() / poses.len() as f64
}

/// The L35 scaled 3× in every length (inertias × 9, spools and pulleys × 3) on the L35's own
/// cables: not an exact copy of the family (whose cables scale too), and the crane the issue found
/// oscillating in the twin.
fn scaled_on_l35_cables() -> CraneModel {
    let base = CraneModel::builtin();
    let text = lsms_model::family::scale_urdf_text(lsms_model::BUILTIN_URDF, 3.0).unwrap();
    let mut big = CraneModel::from_urdf_str(&text).unwrap();
    for c in 0..2 {
        big.cables[c].ea = base.cables[c].ea;
        big.cables[c].damping = base.cables[c].damping;
    }
    big
}

fn shoulder(crane: CraneModel) -> lsms_sim::spec::RunSpecBuilder {
    RunSpec::builder(
        Arc::new(crane),
        ReferenceSpec::Test {
            test: SuiteTest::Shoulder,
            time_scale: 0.25,
        },
    )
}

#[test]
fn the_stable_l35_passes_the_check() {
    let spec = shoulder(CraneModel::builtin()).build().unwrap();
    let w = spec.stability_check().unwrap().unwrap();
    assert_eq!((w.unstable, w.poses), (0, lsms_sim::stability::CHECK_POSES));
    assert!(w.report.is_none() && w.worst_modulus < 1.0);
    let r = spec.stability_at(w.worst_theta).unwrap().unwrap();
    assert_eq!(r.max_modulus, w.worst_modulus);
    assert!(r.stable && r.growth_rate < 0.0, "{r:?}");
    assert!(r.gain_margin > 1.0);
}

#[test]
fn an_unstable_loop_is_refused_and_its_growth_is_the_twins() {
    let crane = scaled_on_l35_cables();
    match shoulder(crane.clone()).build() {
        Err(e @ SpecError::Unstable { .. }) => {
            let m = e.to_string();
            assert!(
                m.contains("grows at") && m.contains("θ = (") && m.contains("--force"),
                "{m}"
            );
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    // Flown anyway, without the supervisor (which would hold the crane once a cable goes slack).
    let spec = shoulder(crane).force(true).build().unwrap();
    let mut law = *spec.belief().controller();
    let run = spec.fly(&mut law, &mut ()).unwrap().run;
    let ticks = &run.ticks;
    let (t_first, t_last, measured) = envelope_growth(ticks, 1.0);
    let slack = ticks.iter().position(|t| t.tension[1] < 1.0).unwrap();
    let predicted = predicted_growth(ticks, t_first, t_last, |p| {
        spec.stability_at(p).unwrap().unwrap().growth_rate
    });
    eprintln!(
        "tension envelope of cable B over t = {t_first:.2}–{t_last:.2} s: measured growth {measured:.3} /s, predicted {predicted:.3} /s (slack at {:.2} s)",
        ticks[slack].t
    );
    assert!(predicted > 0.0);
    assert!(
        (measured - predicted).abs() <= 0.2 * predicted,
        "measured {measured} /s vs predicted {predicted} /s"
    );
}

/// The stable L35 against the twin: held at the all-joints test's least stable pose (hardware
/// motors and cables, noise-free encoders and motors so that the ring is the loop's own), started
/// 0.2° off on arm and forearm, cable B's tension rings at the frequency of the analysis's
/// dominant mode (within 10 %) and its envelope decays at the predicted rate (within 20 %), under
/// the paper's law and under the L1 augmentation (whose filter slows the decay threefold).
#[test]
fn the_stable_l35s_cable_mode_rings_down_at_the_predicted_rate() {
    for kind in [LawKind::Paper, LawKind::L1] {
        ring_down(kind);
    }
}

fn ring_down(kind: LawKind) {
    use lsms_control::trajectory::{Blend, Trajectory, Waypoint};
    use lsms_sim::spec::PlantOverrides;
    use lsms_twin::{MotorModel, SpeedError};
    let pose = [20.0f64, -34.0, 42.0].map(f64::to_radians);
    let mut crane = CraneModel::builtin();
    for e in &mut crane.encoders {
        e.noise = 0.0;
        e.quantum = 0.0;
    }
    let hold = Trajectory::through_waypoints(
        &[
            Waypoint {
                t: 0.0,
                theta: pose,
            },
            Waypoint {
                t: 16.0,
                theta: pose,
            },
        ],
        Blend::Stop,
    )
    .unwrap();
    let spec = RunSpec::builder(
        Arc::new(crane),
        ReferenceSpec::Trajectory {
            name: "hold".into(),
            trajectory: Arc::new(hold),
        },
    )
    .overrides(PlantOverrides {
        initial_offset: Some([0.0, 0.2f64.to_radians(), 0.2f64.to_radians()]),
        motors: Some(MotorModel::FirstOrder {
            tau: 0.015,
            speed_error: SpeedError::NONE,
        }),
        ..PlantOverrides::default()
    })
    .law(kind)
    .build()
    .unwrap();
    let predicted = spec.stability_at(pose).unwrap().unwrap();
    assert!(
        predicted.stable && predicted.growth_rate < 0.0,
        "{predicted:?}"
    );
    let mut law = spec.law();
    let ticks = spec.fly(&mut *law, &mut ()).unwrap().run.ticks;
    // From 1 s on (past the joints' own first response), while the ring stands above 0.05 N.
    let ring: Vec<Tick> = ticks.iter().filter(|t| t.t >= 1.0).cloned().collect();
    let (t0, t1, measured) = envelope_fit(&ring, 0.05);
    // Its frequency: crossings of the tension about its 0.5 s running mean over the fitted span.
    let k0 = ring.iter().position(|t| t.t >= t0).unwrap();
    let k1 = ring.iter().position(|t| t.t >= t1).unwrap();
    let dev: Vec<f64> = (k0.max(100)..k1.min(ring.len() - 100))
        .map(|k| {
            let m = ring[k - 100..k + 100]
                .iter()
                .map(|t| t.tension[1])
                .sum::<f64>()
                / 200.0;
            ring[k].tension[1] - m
        })
        .collect();
    let crossings = dev.windows(2).filter(|w| w[0] < 0.0 && w[1] >= 0.0).count();
    let frequency = crossings as f64 / (dev.len() as f64 / 400.0);
    eprintln!(
        "{}, L35 at (20°, −34°, 42°): cable B rings at {frequency:.2} Hz, envelope decaying at \
         {measured:.3} /s over t = {:.2}–{:.2} s; predicted {:.2} Hz, {:.3} /s",
        kind.key(),
        t0,
        t1,
        predicted.frequency_hz,
        predicted.growth_rate
    );
    assert!(
        (frequency - predicted.frequency_hz).abs() <= 0.1 * predicted.frequency_hz,
        "{frequency} Hz vs {} Hz",
        predicted.frequency_hz
    );
    assert!(
        (measured - predicted.growth_rate).abs() <= 0.2 * predicted.growth_rate.abs(),
        "measured {measured} /s vs predicted {} /s",
        predicted.growth_rate
    );
}

/// The L1 augmentation's states in the analysis, against the twin, on the hardware L35's shoulder
/// test: the default filter (second order, 0.3 Hz) passes the run's check; a first-order filter at
/// 0.3 Hz the analysis finds
/// the loop unstable in configuration (b), and the twin flown anyway grows a tension oscillation at the
/// cable mode's frequency until cable B goes slack, at the predicted rate within 20 %.
#[test]
fn an_l1_filter_too_wide_for_the_cables_grows_in_the_twin_at_the_predicted_rate() {
    let shoulder_l35 = || {
        RunSpec::builder(
            Arc::new(CraneModel::builtin()),
            ReferenceSpec::Test {
                test: SuiteTest::Shoulder,
                time_scale: 1.0,
            },
        )
    };
    let default = shoulder_l35().law(LawKind::L1).build().unwrap();
    let w = default.stability_check().unwrap().unwrap();
    assert_eq!(w.unstable, 0, "{w:?}");
    let spec = shoulder_l35().force(true).build().unwrap();
    let params = spec.loop_params().unwrap();
    let wide = L1Augmented::new(
        *spec.belief().controller(),
        L1Params {
            cutoff_hz: 0.3,
            order: 1,
            motor_limits: Some(spec.crane().motor_max_speeds()),
            ..L1Params::default()
        },
    )
    .unwrap();
    let analyse =
        |p: [f64; 3]| lsms_model::stability::analyse(spec.crane(), &wide, &params, p).unwrap();
    let poses = lsms_sim::stability::poses_along(spec.path(), 61);
    let unstable = poses.iter().filter(|p| !analyse(**p).stable).count();
    assert!(unstable > 0, "the 0.3 Hz filter is predicted stable");
    let mut law = wide;
    let run = spec.fly(&mut law, &mut ()).unwrap().run;
    let ticks = &run.ticks;
    let (t_first, t_last, measured) = envelope_growth(ticks, 25.0);
    let predicted = predicted_growth(ticks, t_first, t_last, |p| analyse(p).growth_rate);
    let mode = analyse(ticks.iter().find(|t| t.t >= t_last).unwrap().theta);
    eprintln!(
        "L1 at 0.3 Hz: unstable at {unstable} of {} poses; tension envelope of cable B over t = \
         {t_first:.2}–{t_last:.2} s: measured growth {measured:.3} /s, predicted {predicted:.3} /s \
         (mode at the end: {:.2} Hz, {:.3} /s)",
        poses.len(),
        mode.frequency_hz,
        mode.growth_rate
    );
    assert!(predicted > 0.0 && !mode.stable);
    assert!(
        (measured - predicted).abs() <= 0.2 * predicted,
        "measured {measured} /s vs predicted {predicted} /s"
    );
}

/// `--gains auto` on the unstable crane: the paper's gains scaled to a gain margin of 2 over the
/// poses of all four tests make every test's loop stable, and the crane flies the hardware suite
/// within 1° on every joint, the supervisor never acting.
#[test]
fn auto_gains_fly_the_unstable_crane_within_one_degree() {
    use lsms_sim::stability::{auto_gains, poses_along, CHECK_POSES};
    let crane = Arc::new(scaled_on_l35_cables());
    let specs: Vec<RunSpec> = SuiteTest::ALL
        .iter()
        .map(|&test| {
            RunSpec::builder(
                Arc::clone(&crane),
                ReferenceSpec::Test {
                    test,
                    time_scale: 1.0,
                },
            )
            .force(true)
            .build()
            .unwrap()
        })
        .collect();
    let params = specs[0].loop_params().unwrap();
    let poses: Vec<[f64; 3]> = specs
        .iter()
        .flat_map(|s| poses_along(s.path(), CHECK_POSES))
        .collect();
    let ctl = specs[0].belief().controller();
    let (gains, least) = auto_gains(&crane, ctl, &params, &poses).unwrap();
    assert!(
        least < 1.0,
        "the paper's gains are unstable here: margin {least}"
    );
    let s = gains.kappa1 / ctl.gains.kappa1;
    assert!((s - least / 2.0).abs() < 1e-12 && (gains.kappa0 / ctl.gains.kappa0 - s).abs() < 1e-12);
    for spec in &specs {
        let tuned = RunSpec::builder(Arc::clone(&crane), spec.reference().clone())
            .belief(spec.belief().with_gains(gains))
            .supervise(true)
            .build()
            .expect("the tuned loop passes the stability check");
        let mut law = *tuned.belief().controller();
        let run = tuned.fly(&mut law, &mut ()).unwrap().run;
        assert!(run.events.is_empty(), "{:?}", run.events);
        let st = lsms_sim::runner::error_stats(&run.ticks, 0.0);
        eprintln!(
            "{:?}: max |e| {:?} deg with kappa {:?}",
            spec.reference(),
            st.max_deg,
            gains
        );
        assert!(st.max_deg.iter().all(|&m| m < 1.0), "{:?}", st.max_deg);
    }
}

/// The supervisor names the growing oscillation of the unstable crane, with its frequency and
/// growth rate, more than a second before a cable goes slack (where it would otherwise report a lost
/// tension), and holds the crane.
#[test]
fn the_supervisor_reports_a_growing_oscillation_before_the_slack() {
    use lsms_sim::runner::LoopEvent;
    use lsms_sim::supervisor::Detection;
    let crane = scaled_on_l35_cables();
    let bare = shoulder(crane.clone()).force(true).build().unwrap();
    let mut law = *bare.belief().controller();
    let ticks = bare.fly(&mut law, &mut ()).unwrap().run.ticks;
    let slack_t = ticks.iter().find(|t| t.tension[1] < 1.0).unwrap().t;
    let spec = shoulder(crane).force(true).supervise(true).build().unwrap();
    let mut law = *spec.belief().controller();
    let run = spec.fly(&mut law, &mut ()).unwrap().run;
    let (t, d) = match run.events.first() {
        Some(LoopEvent::Detected { t, detection }) => (*t, *detection),
        other => panic!("expected a detection, got {other:?}"),
    };
    let Detection::TensionOscillation {
        frequency_hz,
        growth_per_s,
        ..
    } = d
    else {
        panic!("expected a tension oscillation, got {d}");
    };
    let predicted = spec.stability_at(ticks[0].theta).unwrap().unwrap();
    eprintln!(
        "detected at {t:.2} s (slack at {slack_t:.2} s without the supervisor): {d}; predicted {:.2} Hz, {:.3} /s",
        predicted.frequency_hz, predicted.growth_rate
    );
    assert!(t < slack_t - 1.0, "detected at {t} s, slack at {slack_t} s");
    assert!((frequency_hz - predicted.frequency_hz).abs() < 0.25 * predicted.frequency_hz);
    assert!(growth_per_s > 0.0);
    // From the detection on, the law's commands no longer reach the motors: the waist stands.
    assert!(run
        .ticks
        .iter()
        .filter(|x| x.t > t)
        .all(|x| x.omega_c[0] == 0.0));
}
