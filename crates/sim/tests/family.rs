//! A larger member of the LSMS family ([`lsms_model::family`]): the L35 scaled 3× in every length,
//! with its spools and cables scaled too, flies the paper's shoulder test on the hardware twin as the
//! L35 does; the same lengths with the L35's spools are refused before the run, naming the motor:
//! its cables would need three times the motor speed.
use lsms_control::Gains;
use lsms_model::belief::{nominal_controller, CableGeometry, HARDWARE_EPSILON};
use lsms_model::family::scale_urdf_text;
use lsms_model::CraneModel;
use lsms_sim::profile::ProfileKind;
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::LoopEvent;
use lsms_sim::suite::{run_suite, NoHooks, SuiteError, SuiteOptions};

/// The shoulder test (at a time scale of 0.25, 40 simulated seconds) on the hardware twin of
/// `crane`: Table III's max |e| per joint (deg), or the suite's error.
fn shoulder(crane: &CraneModel) -> Result<[f64; 3], SuiteError> {
    let report = shoulder_run(crane, 0.25, true)?;
    assert!(report.run.events.is_empty(), "{:?}", report.run.events);
    Ok(report.stats.max_deg)
}

/// The shoulder test at `time_scale` on the hardware twin of `crane`, with or without the
/// supervisor: the test's report.
fn shoulder_run(
    crane: &CraneModel,
    time_scale: f64,
    supervise: bool,
) -> Result<lsms_sim::suite::TestReport, SuiteError> {
    shoulder_run_forced(crane, time_scale, supervise, false)
}

/// [`shoulder_run`], flown even when the stability analysis refuses it if `force`.
fn shoulder_run_forced(
    crane: &CraneModel,
    time_scale: f64,
    supervise: bool,
    force: bool,
) -> Result<lsms_sim::suite::TestReport, SuiteError> {
    let mut law =
        nominal_controller(crane, HARDWARE_EPSILON, CableGeometry::Point, Gains::PAPER).unwrap();
    let opts = SuiteOptions {
        profile: ProfileKind::Hardware,
        tests: vec![SuiteTest::Shoulder],
        time_scale,
        supervise,
        force,
        ..SuiteOptions::default()
    };
    let mut report = run_suite(crane, &opts, &mut law, &mut NoHooks::default())?;
    Ok(report.tests.remove(0))
}

#[test]
fn a_crane_three_times_the_size_flies_the_shoulder_test_with_its_spools_scaled() {
    let text = std::fs::read_to_string(lsms_model::default_urdf_path()).unwrap();
    let l35 = CraneModel::from_urdf_str(&text).unwrap();
    let scaled = scale_urdf_text(&text, 3.0).unwrap();
    let big = CraneModel::from_urdf_str(&scaled).unwrap();
    let small = shoulder(&l35).unwrap();
    let large = shoulder(&big).unwrap();
    println!("max |e| (deg): L35 {small:.4?}, 3x {large:.4?}");
    // The same angles, motor speeds and cable mode in joint space: the L35's tracking, to within
    // the hardware profile's noise and the finite pulleys (their radii scale too).
    for j in 0..3 {
        assert!(large[j].is_finite(), "joint {j}: {large:?}");
        assert!(
            (large[j] - small[j]).abs() < 0.1 * small[j],
            "joint {j}: {large:?} vs {small:?}"
        );
    }
    // Lengths alone: the L35's spools and cables on the 3× crane.
    let mut lengths_only = scaled.clone();
    for (from, to) in [
        (
            "spool_radius=\"0.07500000000000001\"",
            "spool_radius=\"0.025\"",
        ),
        ("ea=\"6000000\"", "ea=\"2.0e6\""),
        ("damping=\"90000\"", "damping=\"3.0e4\""),
    ] {
        assert!(lengths_only.contains(from), "{from}");
        lengths_only = lengths_only.replace(from, to);
    }
    let lengths_only = CraneModel::from_urdf_str(&lengths_only).unwrap();
    // At the test's full length its desired path is within the motors' limits, but the stability
    // analysis finds its loop unstable and the suite refuses it before it flies, naming the mode.
    match shoulder_run(&lengths_only, 1.0, false) {
        Err(SuiteError::Spec {
            source: lsms_sim::spec::SpecError::Unstable { growth_per_s, .. },
            ..
        }) => assert!(growth_per_s > 0.0),
        Err(e) => panic!("expected the stability refusal, got {e}"),
        Ok(_) => panic!("expected the stability refusal"),
    }
    // Flown anyway: its cable mode, 1/√3 as damped, diverges, and the loop reports the motors it
    // drives into their speed limits as events (without the supervisor, which would hold the crane).
    let full = shoulder_run_forced(&lengths_only, 1.0, false, true).unwrap();
    let saturations: Vec<_> = full
        .run
        .events
        .iter()
        .filter_map(|e| match e {
            LoopEvent::MotorSaturated {
                t,
                commanded,
                limit,
                ..
            } => Some((*t, *commanded, *limit)),
            _ => None,
        })
        .collect();
    println!(
        "lengths only, full length: max |e| {:.1?} deg, {} saturations, first {:?}",
        full.stats.max_deg,
        saturations.len(),
        saturations.first()
    );
    assert!(full.stats.max_deg[1] > 5.0, "{:?}", full.stats.max_deg);
    assert!(!saturations.is_empty());
    assert!(saturations.iter().all(|(_, c, l)| c.abs() > *l));
    match shoulder(&lengths_only) {
        Err(SuiteError::MotorLimits { source, .. }) => {
            println!("lengths only: {source}");
            assert!(source.motor == "A" || source.motor == "B", "{source}");
            assert!(source.required > source.limit, "{source}");
        }
        other => panic!("expected a motor-limit refusal, got {other:?}"),
    }
}
