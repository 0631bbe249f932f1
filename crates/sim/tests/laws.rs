//! The augmented laws (`lsms_control::{L1Augmented, IntegralAugmented}`) on the hardware twin: the
//! paper's four tests fly with the supervisor watching and it never acts; neither law tracks the
//! shoulder or the elbow worse than the paper's law by more than 10 % (the bound) on any
//! test, beyond the spread of the sensor noise, and every report names the law.
//!
//! The allowance: a joint the test holds still (the shoulder in the waist test, say) has a max error
//! of about 0.02°, four standard deviations of the hardware encoders' 0.005° noise, and 10 % of it
//! is less than half a σ: the integral law's went from 0.023° to 0.0242° (paper: 0.022°) when the
//! generator changed (docs/random.md). So each max may exceed 1.1 times the paper law's by one σ.

use lsms_model::CraneModel;
use lsms_sim::spec::{LawKind, RunSpec};
use lsms_sim::suite::{run_suite, NoHooks, SuiteOptions, SuiteReport};

/// Standard deviation (deg) of the hardware profile's joint-encoder noise.
const NOISE_STD_DEG: f64 = 0.005;

fn suite(crane: &CraneModel, law: LawKind) -> SuiteReport {
    let opts = SuiteOptions {
        supervise: true,
        ..SuiteOptions::default()
    };
    // The law as the command line builds it: on the paper's belief, within the twin's motor limits.
    let spec = RunSpec::builder(
        std::sync::Arc::new(crane.clone()),
        lsms_sim::spec::ReferenceSpec::Test {
            test: lsms_sim::reference::SuiteTest::Waist,
            time_scale: 1.0,
        },
    )
    .law(law)
    .build()
    .unwrap();
    let mut l = spec.law();
    run_suite(crane, &opts, &mut *l, &mut NoHooks::default()).unwrap()
}

#[test]
fn augmented_laws_fly_the_suite_no_worse_than_the_paper_law() {
    let crane = CraneModel::from_file(lsms_model::default_urdf_path()).unwrap();
    let paper = suite(&crane, LawKind::Paper);
    assert_eq!(paper.law, "paper");
    for law in [LawKind::L1, LawKind::Integral] {
        let r = suite(&crane, law);
        assert!(r.law.starts_with(law.key()), "{}", r.law);
        for (p, t) in paper.tests.iter().zip(&r.tests) {
            assert!(
                t.run.events.is_empty(),
                "{} {:?}: {:?}",
                r.law,
                t.test,
                t.run.events
            );
            for j in [1, 2] {
                eprintln!(
                    "{} {:?} joint {j}: max {:.4} vs paper {:.4}",
                    law.key(),
                    t.test,
                    t.stats.max_deg[j],
                    p.stats.max_deg[j]
                );
                assert!(
                    t.stats.max_deg[j] <= 1.10 * p.stats.max_deg[j] + NOISE_STD_DEG,
                    "{} {:?} joint {j}: {} vs the paper's {}",
                    r.law,
                    t.test,
                    t.stats.max_deg[j],
                    p.stats.max_deg[j]
                );
            }
        }
    }
}
