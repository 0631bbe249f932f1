//! The estimator in the loop (`lsms_sim::estimation`): the encoders' delivery at their rate and
//! latency, the filters' accuracy on the hardware twin, the hybrid filter against the UKF, the
//! determinism of a filtered run, and the refusal of bad sensor timing.

use lsms_model::CraneModel;
use lsms_sim::estimation::{EstimationSpec, EstimatorKind, SensorTiming};
use lsms_sim::reference::SuiteTest;
use lsms_sim::report::estimation_rms;
use lsms_sim::runner::{error_stats, Tick};
use lsms_sim::spec::{ReferenceSpec, RunSpec, Scenario, SpecError};
use std::sync::Arc;

fn crane() -> Arc<CraneModel> {
    Arc::new(CraneModel::from_file(lsms_model::default_urdf_path()).unwrap())
}

/// The hardware twin's run of `test` compressed to `time_scale`, through `estimation`, at the
/// physics rate `physics_hz` (default: the suite's).
fn fly(
    test: SuiteTest,
    time_scale: f64,
    estimation: EstimationSpec,
    physics_hz: Option<f64>,
) -> Vec<Tick> {
    let spec = RunSpec::builder(crane(), ReferenceSpec::Test { test, time_scale })
        .scenario(Scenario::new(35.0, 1.62, physics_hz).unwrap())
        .estimation(estimation)
        .build()
        .unwrap();
    let mut law = *spec.belief().controller();
    let flight = spec.fly(&mut law, &mut ()).unwrap();
    assert!(flight.run.error.is_none());
    flight.run.ticks
}

fn with(kind: EstimatorKind) -> EstimationSpec {
    EstimationSpec {
        kind,
        ..EstimationSpec::default()
    }
}

/// The hardware encoders' noise σ (0.005°, `profile::twin_options`).
const SIGMA_DEG: f64 = 0.005;

/// On the hardware twin, both filters estimate every joint within half the encoder noise (RMS while
/// the crane moves), where the raw encoders are off by the noise itself.
#[test]
fn filters_estimate_the_joints_within_half_the_encoder_noise() {
    for kind in [
        EstimatorKind::None,
        EstimatorKind::Ukf,
        EstimatorKind::Hybrid,
    ] {
        let ticks = fly(SuiteTest::All, 1.0, with(kind), None);
        let rms = estimation_rms(&ticks).map(f64::to_degrees);
        eprintln!("{kind}: RMS of theta_hat - theta {rms:?} deg");
        for i in 0..3 {
            match kind {
                EstimatorKind::None => {
                    assert!(rms[i] > 0.9 * SIGMA_DEG, "{kind} joint {i}: {rms:?}")
                }
                _ => assert!(rms[i] <= 0.5 * SIGMA_DEG, "{kind} joint {i}: {rms:?}"),
            }
        }
        // The filter's standard deviation is reported with the estimate, the raw readings have none.
        let std_max = ticks.iter().map(|t| t.theta_hat_std[2]).fold(0.0, f64::max);
        assert_eq!(std_max > 0.0, kind != EstimatorKind::None);
    }
}

/// The hybrid filter is no worse than the UKF on Table III (max, mean, std per joint), to 2 %.
#[test]
fn the_hybrid_filter_is_no_worse_than_the_ukf_on_table_iii() {
    for test in [SuiteTest::Elbow, SuiteTest::All] {
        let u = error_stats(&fly(test, 1.0, with(EstimatorKind::Ukf), None), 0.0);
        let h = error_stats(&fly(test, 1.0, with(EstimatorKind::Hybrid), None), 0.0);
        for i in 0..3 {
            for (a, b) in [
                (h.max_deg[i], u.max_deg[i]),
                (h.mean_deg[i], u.mean_deg[i]),
                (h.std_deg[i], u.std_deg[i]),
            ] {
                assert!(
                    a <= b * 1.02 + 1e-6,
                    "{test:?} joint {i}: hybrid {a} vs ukf {b}"
                );
            }
        }
    }
}

/// A filtered run is deterministic, and its figures do not depend on the physics rate beyond the
/// plant's own convergence: the sensors' noise is drawn per control-rate sample.
#[test]
fn a_filtered_run_is_deterministic_across_physics_rates() {
    let e = with(EstimatorKind::Ukf);
    let a = fly(SuiteTest::Elbow, 1.0, e, Some(800.0));
    let b = fly(SuiteTest::Elbow, 1.0, e, Some(800.0));
    assert_eq!(a, b, "the same run twice");
    let c = fly(SuiteTest::Elbow, 1.0, e, Some(400.0));
    let d = fly(SuiteTest::Elbow, 1.0, e, Some(1600.0));
    let (sc, sd) = (error_stats(&c, 0.0), error_stats(&d, 0.0));
    for i in 0..3 {
        assert!(
            (sc.max_deg[i] - sd.max_deg[i]).abs() < 2e-3,
            "joint {i}: 400 Hz {} vs 1600 Hz {}",
            sc.max_deg[i],
            sd.max_deg[i]
        );
    }
    let (rc, rd) = (estimation_rms(&c), estimation_rms(&d));
    for i in 0..3 {
        assert!(
            (rc[i] - rd[i]).abs() < 0.1 * rc[i],
            "joint {i}: {rc:?} vs {rd:?}"
        );
    }
}

/// The encoders' rate and latency: without a filter the law acts on the sample taken `latency`
/// earlier, renewed every control period / rate.
#[test]
fn the_encoders_deliver_at_their_rate_and_latency() {
    let timing = SensorTiming {
        encoder_hz: Some(100.0),
        latency_s: 0.01,
    };
    let ticks = fly(
        SuiteTest::Waist,
        1.0,
        EstimationSpec {
            timing,
            ..EstimationSpec::default()
        },
        None,
    );
    // 400 Hz control, 100 Hz encoders: a new sample every 4 ticks; 10 ms latency: 4 ticks old.
    for k in 8..ticks.len() {
        let sample = k - k % 4;
        assert_eq!(
            ticks[k].theta_hat,
            ticks[sample - 4].theta_sensed,
            "tick {k}"
        );
    }
}

/// Bad sensor timing and filter memory are refused with the value.
#[test]
fn bad_sensor_timing_is_refused() {
    let build = |e: EstimationSpec| {
        RunSpec::builder(
            crane(),
            ReferenceSpec::Test {
                test: SuiteTest::Waist,
                time_scale: 1.0,
            },
        )
        .estimation(e)
        .build()
    };
    let timing = |encoder_hz, latency_s| EstimationSpec {
        timing: SensorTiming {
            encoder_hz,
            latency_s,
        },
        ..EstimationSpec::default()
    };
    for hz in [0.0, -5.0, 401.0, f64::NAN] {
        match build(timing(Some(hz), 0.0)) {
            Err(e @ SpecError::EncoderRate { .. }) => {
                assert!(e.to_string().contains("encoder rate"), "{e}")
            }
            other => panic!("{hz} Hz: {other:?}"),
        }
    }
    for lat in [-0.001, 1e9, f64::NAN] {
        match build(timing(None, lat)) {
            Err(e @ SpecError::Latency { .. }) => {
                assert!(e.to_string().contains("encoder latency"), "{e}")
            }
            other => panic!("{lat} s: {other:?}"),
        }
    }
    for m in [0.0, -1.0, f64::INFINITY] {
        let e = EstimationSpec {
            memory_s: m,
            ..with(EstimatorKind::Ukf)
        };
        assert!(matches!(build(e), Err(SpecError::FilterMemory(_))), "{m}");
    }
    assert!(build(timing(Some(400.0), 0.0)).is_ok());
    assert_eq!(
        "kalman".parse::<EstimatorKind>().unwrap_err(),
        "unknown estimator \"kalman\" (expected none, ukf or hybrid)"
    );
}

/// The encoders a URDF declares (`<lsms><encoder>`) are the hardware twin's: an elbow encoder
/// declared at 100 Hz with 5 ms of latency and twice the noise is read on load, and the loop then
/// delivers every joint's samples every 4 control ticks, 2 ticks late, with the elbow's noise
/// doubled.
#[test]
fn declared_encoders_set_the_loops_sensing() {
    let text = lsms_model::BUILTIN_URDF.replace(
        r#"<encoder joint="elbow" noise="8.726646259971648e-5" quantum="9.587379924285257e-5" rate="400" latency="0"/>"#,
        r#"<encoder joint="elbow" noise="1.7453292519943296e-4" quantum="9.587379924285257e-5" rate="100" latency="0.005"/>"#,
    );
    assert_ne!(
        text,
        lsms_model::BUILTIN_URDF,
        "the reference declares the elbow's encoder"
    );
    let crane = CraneModel::from_urdf_str(&text).unwrap();
    let e = crane.encoders[2];
    assert_eq!((e.rate_hz, e.latency_s), (100.0, 0.005));
    let spec = RunSpec::builder(
        Arc::new(crane),
        ReferenceSpec::Test {
            test: SuiteTest::Elbow,
            time_scale: 1.0,
        },
    )
    .build()
    .unwrap();
    assert_eq!(
        spec.twin_options().sensors.noise_std[2],
        1.7453292519943296e-4
    );
    let mut law = *spec.belief().controller();
    let ticks = spec.fly(&mut law, &mut ()).unwrap().run.ticks;
    for k in 8..ticks.len() {
        let sample = k - k % 4;
        assert_eq!(
            ticks[k].theta_hat,
            ticks[sample - 2].theta_sensed,
            "tick {k}"
        );
    }
    // The elbow's readings scatter twice as far as the shoulder's about the truth.
    let rms = |j: usize| {
        (ticks
            .iter()
            .map(|t| (t.theta_sensed[j] - t.theta[j]).powi(2))
            .sum::<f64>()
            / ticks.len() as f64)
            .sqrt()
    };
    let ratio = rms(2) / rms(1);
    assert!((1.7..2.3).contains(&ratio), "elbow/shoulder noise {ratio}");
    // A declaration out of range is refused on load, naming the element.
    let bad = lsms_model::BUILTIN_URDF
        .replace(r#"rate="400" latency="0"/>"#, r#"rate="-5" latency="0"/>"#);
    let err = CraneModel::from_urdf_str(&bad).unwrap_err().to_string();
    assert!(
        err.contains("encoder joint=") && err.contains("rate"),
        "{err}"
    );
}

/// The motor encoders a URDF declares (`<lsms><motor_encoder>`) are the loop's motor speed
/// readings. With 128 counts a turn on the spool motors (a speed resolution of 19.6 rad/s at
/// 400 Hz, a hundred times the L35's 8192), the supervisor's stall band widens by that resolution
/// and stays quiet on the elbow test, and the UKF, told the readings' σ_ω = q/(√6 T), still
/// estimates the joints within the encoder noise, its shoulder and elbow estimates moved by the
/// coarser readings: they reach the filter.
#[test]
fn declared_motor_encoders_are_the_loops_speed_readings() {
    let coarse = lsms_model::BUILTIN_URDF.replace(
        r#"quantum="7.669903939428206e-4""#,
        &format!(r#"quantum="{:e}""#, std::f64::consts::TAU / 128.0),
    );
    assert_ne!(coarse, lsms_model::BUILTIN_URDF);
    let rough_crane = CraneModel::from_urdf_str(&coarse).unwrap();
    assert_eq!(
        rough_crane.motor_encoders[1].quantum,
        std::f64::consts::TAU / 128.0
    );
    let fly_on = |crane: Arc<CraneModel>| {
        let spec = RunSpec::builder(
            crane,
            ReferenceSpec::Test {
                test: SuiteTest::Elbow,
                time_scale: 0.5,
            },
        )
        .supervise(true)
        .estimation(with(EstimatorKind::Ukf))
        .build()
        .unwrap();
        let mut law = *spec.belief().controller();
        let run = spec.fly(&mut law, &mut ()).unwrap().run;
        assert!(run.error.is_none());
        run
    };
    let fine = fly_on(crane());
    let rough = fly_on(Arc::new(rough_crane));
    assert!(rough.events.is_empty(), "{:?}", rough.events);
    let (rf, rr) = (
        estimation_rms(&fine.ticks).map(f64::to_degrees),
        estimation_rms(&rough.ticks).map(f64::to_degrees),
    );
    eprintln!("UKF RMS of theta_hat - theta: 8192 counts {rf:?} deg, 128 counts {rr:?} deg");
    // The shoulder's estimate follows its speed input and gets worse; the elbow's gets better: a
    // filter that doubts its input leans on the encoders and lags the elbow's rate-model error
    // less (docs/estimation.md).
    assert!(rr[1] > 1.02 * rf[1], "{rr:?} vs {rf:?}");
    assert!(rr[2] < 0.98 * rf[2], "{rr:?} vs {rf:?}");
    assert!(rr.iter().all(|x| *x < SIGMA_DEG), "{rr:?}");
}
