//! The payload estimator's virtual-work statics against the moment balance of `statics`: two
//! derivations of the same equilibrium. Fed the point-pulley tensions that hold a payload, the
//! estimator with point-pulley length gradients recovers the payload to 10⁻⁹ kg over Ω_s.
mod common;
use lsms_control::payload::{LengthGradients, PayloadEstimator};
use lsms_control::statics::static_tensions;
use lsms_control::Readings;

#[test]
fn virtual_work_recovers_the_payload_of_the_moment_balance() {
    let (points, model, arm, fore) = (
        common::points(),
        common::model(),
        common::arm(),
        common::forearm(),
    );
    let est = PayloadEstimator::new(points, LengthGradients::Point(model), arm, fore, 1.62, 0.0);
    let env = common::envelope();
    let mut worst = 0.0f64;
    for payload in [0.0, 7.5, 35.0] {
        for (t1, t2) in common::grid(&env, 41) {
            let t = static_tensions(&points, &model, &arm, &fore, payload, 1.62, t1, t2);
            let r = Readings {
                t: 0.0,
                theta: [0.3, t1, t2],
                omega: [0.0; 3],
                tension: [t.t_a, t.t_b],
            };
            let m = est.instant(&r).unwrap();
            worst = worst.max((m - payload).abs());
        }
    }
    assert!(worst < 1e-9, "largest error {worst} kg");
    // Without tension readings there is no estimate.
    let r = Readings {
        t: 0.0,
        theta: [0.0; 3],
        omega: [0.0; 3],
        tension: [f64::NAN; 2],
    };
    assert_eq!(est.instant(&r), None);
}
