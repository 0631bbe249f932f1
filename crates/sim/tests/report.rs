//! The typed reports: what `--json` prints parses back into the same type, with its schema key, and
//! holds the library's own figures.
use lsms_control::Gains;
use lsms_model::belief::{nominal_controller, CableGeometry};
use lsms_model::CraneModel;
use lsms_sim::profile::ProfileKind;
use lsms_sim::reference::SuiteTest;
use lsms_sim::report::{SuiteSummary, ValidateSummary, SUITE_SCHEMA, VALIDATE_SCHEMA};
use lsms_sim::suite::{run_suite, NoHooks, SuiteOptions};
use lsms_sim::validate::{run_validation, ValidateOptions};

fn crane() -> CraneModel {
    CraneModel::from_file(lsms_model::default_urdf_path()).unwrap()
}

#[test]
fn a_suite_summary_parses_back_into_itself() {
    let crane = crane();
    let mut law = nominal_controller(&crane, 0.0, CableGeometry::Point, Gains::PAPER).unwrap();
    let opts = SuiteOptions {
        profile: ProfileKind::Ideal,
        tests: vec![SuiteTest::Shoulder, SuiteTest::Elbow],
        time_scale: 0.05,
        ..SuiteOptions::default()
    };
    let report = run_suite(&crane, &opts, &mut law, &mut NoHooks::default()).unwrap();
    let summary = SuiteSummary::of(&report, CableGeometry::Point);
    let text = serde_json::to_string_pretty(&summary).unwrap();
    let back: SuiteSummary = serde_json::from_str(&text).unwrap();
    assert_eq!(back, summary);
    assert_eq!(back.schema, SUITE_SCHEMA);
    assert_eq!(
        back.tests.keys().map(String::as_str).collect::<Vec<_>>(),
        ["elbow", "shoulder"]
    );
    // The figures are the report's own, bit for bit.
    let elbow = &report.tests[1];
    assert_eq!(back.tests["elbow"].stats, elbow.stats);
    assert_eq!(back.tests["elbow"].switches.len(), elbow.switches.len());
    assert!(!elbow.switches.is_empty(), "the elbow test switches");
    assert_eq!(back.scenario.control_hz, report.control_hz);
    assert_eq!(back.scenario.gains, Some(Gains::PAPER.as_array()));
}

#[test]
fn a_validate_summary_parses_back_and_gives_the_emerged_transitions() {
    let crane = crane();
    let opts = ValidateOptions {
        rate_deg_s: 20.0,
        pulley_radius: Some(0.0),
        ..ValidateOptions::default()
    };
    let r = run_validation(&crane, &opts, &mut |_| {}).unwrap();
    let summary = ValidateSummary::of(&r, "wrap", opts.ea_scale, opts.damping_scale);
    let text = serde_json::to_string(&summary).unwrap();
    let back: ValidateSummary = serde_json::from_str(&text).unwrap();
    assert_eq!(back, summary);
    assert_eq!(back.schema, VALIDATE_SCHEMA);
    let t = back.emerged_transitions().unwrap();
    for (k, s) in r.spreaders.iter().enumerate() {
        let both = [s.emerged_down_deg.unwrap(), s.emerged_up_deg.unwrap()];
        assert_eq!(t[k], (both[0] + both[1]) / 2.0, "{}", s.spreader);
        // Point pulleys at 20°/s: contact emerges within a few tenths of a degree of Table IV.
        assert!((t[k] - s.analytic_deg).abs() < 0.5, "{}: {t:?}", s.spreader);
    }
    // A report without the schema key (written before it had one) still parses.
    let old = text.replacen(&format!("\"schema\":\"{VALIDATE_SCHEMA}\","), "", 1);
    assert!(!old.contains("schema"));
    let parsed: ValidateSummary = serde_json::from_str(&old).unwrap();
    assert_eq!(parsed.spreaders, summary.spreaders);
}
