//! The run specification: its checks refuse what the documented ranges exclude before anything is
//! flown, and every entry point that flies a specification gets the same run.
use lsms_control::Gains;
use lsms_model::belief::CableGeometry;
use lsms_model::CraneModel;
use lsms_sim::faults::ScheduledFault;
use lsms_sim::profile::ProfileKind;
use lsms_sim::reference::SuiteTest;
use lsms_sim::spec::{
    Belief, PlantKind, PlantOverrides, ReferenceSpec, RunSpec, Scenario, SpecError, MAX_GRAVITY,
    MAX_PAYLOAD_KG, MAX_PHYSICS_HZ, MIN_PHYSICS_HZ,
};
use lsms_sim::suite::{run_suite, NoHooks, SuiteOptions};
use std::sync::Arc;

fn crane() -> Arc<CraneModel> {
    Arc::new(CraneModel::from_file(lsms_model::default_urdf_path()).unwrap())
}

fn test(test: SuiteTest, time_scale: f64) -> ReferenceSpec {
    ReferenceSpec::Test { test, time_scale }
}

#[test]
fn a_scenario_holds_only_values_inside_the_documented_ranges() {
    for (p, g, hz) in [
        (0.0, 0.0, Some(MIN_PHYSICS_HZ)),
        (MAX_PAYLOAD_KG, MAX_GRAVITY, Some(MAX_PHYSICS_HZ)),
        (35.0, 1.62, None),
    ] {
        let s = Scenario::new(p, g, hz).unwrap();
        assert_eq!((s.payload_kg(), s.gravity(), s.physics_hz()), (p, g, hz));
    }
    let bad = [
        (Scenario::new(-0.001, 1.62, None), "payload"),
        (
            Scenario::new(MAX_PAYLOAD_KG * 1.0001, 1.62, None),
            "payload",
        ),
        (Scenario::new(f64::NAN, 1.62, None), "payload"),
        (Scenario::new(35.0, -1.0, None), "gravity"),
        (Scenario::new(35.0, f64::INFINITY, None), "gravity"),
        (Scenario::new(35.0, 1.62, Some(399.0)), "physics rate"),
        (Scenario::new(35.0, 1.62, Some(f64::NAN)), "physics rate"),
    ];
    for (r, what) in bad {
        let e = r.unwrap_err();
        assert!(e.to_string().starts_with(what), "{e}");
    }
    // −0 is 0 (it prints as 0 in every report).
    let s = Scenario::new(-0.0, -0.0, None).unwrap();
    assert!(s.payload_kg().is_sign_positive() && s.gravity().is_sign_positive());
}

#[test]
fn a_specification_is_refused_before_it_flies() {
    let crane = crane();
    let cut = |t: f64| ScheduledFault {
        fault: "cut:A@0".parse::<ScheduledFault>().unwrap().fault,
        t,
    };
    // Faults only on the wrap-cable twin.
    let e = RunSpec::builder(crane.clone(), test(SuiteTest::Shoulder, 1.0))
        .plant(PlantKind::Analytic)
        .faults(vec![cut(10.0)])
        .build()
        .unwrap_err();
    assert!(matches!(e, SpecError::FaultPlant(_)), "{e}");
    // A fault after the run's end.
    let e = RunSpec::builder(crane.clone(), test(SuiteTest::Shoulder, 1.0))
        .faults(vec![cut(151.0)])
        .build()
        .unwrap_err();
    assert!(matches!(e, SpecError::FaultTime { .. }), "{e}");
    // The elbow test ten times faster needs more than motor B's 300 rad/s on the hardware twin…
    let e = RunSpec::builder(crane.clone(), test(SuiteTest::Elbow, 0.1))
        .build()
        .unwrap_err();
    assert!(matches!(e, SpecError::MotorLimits(_)), "{e}");
    // …and is flown on the ideal profile, whose motors have no limits.
    RunSpec::builder(crane.clone(), test(SuiteTest::Elbow, 0.1))
        .profile(ProfileKind::Ideal)
        .build()
        .unwrap();
    let e = RunSpec::builder(crane, test(SuiteTest::Elbow, 0.0001))
        .build()
        .unwrap_err();
    assert!(matches!(e, SpecError::TimeScale(_)), "{e}");
}

#[test]
fn the_suite_and_a_specification_fly_the_same_run() {
    let crane = crane();
    let belief = Belief::of_profile(&crane, ProfileKind::Hardware, CableGeometry::Point).unwrap();
    let spec = RunSpec::builder(crane.clone(), test(SuiteTest::Shoulder, 0.25))
        .belief(belief.clone())
        .build()
        .unwrap();
    let mut law = *belief.controller();
    let flight = spec.fly(&mut law, &mut ()).unwrap();
    assert!(flight.run.error.is_none());
    let opts = SuiteOptions {
        tests: vec![SuiteTest::Shoulder],
        time_scale: 0.25,
        ..SuiteOptions::default()
    };
    let mut law = *belief.controller();
    let report = run_suite(&crane, &opts, &mut law, &mut NoHooks::default()).unwrap();
    let suite_ticks = &report.tests[0].run.ticks;
    assert_eq!(suite_ticks.len(), flight.run.ticks.len());
    assert!(suite_ticks == &flight.run.ticks, "bit-identical ticks");
    assert_eq!(report.control_hz, flight.control_hz);
    assert_eq!(report.physics_hz, flight.physics_hz);
    // The same specification on the same crane through `disperse` (a study's run) with the
    // profile's motors and seed: the same run again.
    let again = spec
        .disperse(crane, Scenario::default(), PlantOverrides::default(), 0)
        .unwrap();
    let mut law = *belief.controller();
    let second = again.fly(&mut law, &mut ()).unwrap();
    assert!(second.run.ticks == flight.run.ticks, "bit-identical ticks");
    // A different seed is a different run (sensor noise).
    let other = spec
        .disperse(
            spec.crane().clone(),
            Scenario::default(),
            PlantOverrides::default(),
            7,
        )
        .unwrap();
    let mut law = *Belief::new(spec.crane(), 0.005, CableGeometry::Point, Gains::PAPER)
        .unwrap()
        .controller();
    let third = other.fly(&mut law, &mut ()).unwrap();
    assert!(third.run.ticks != flight.run.ticks);
}
