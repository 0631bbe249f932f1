//! The payload's mass from what the crane senses (`lsms_control::payload`): on the hardware twin
//! held at rest, the estimate from the spool tension readings and the encoders (sheave length
//! gradients of the URDF's radii) is within 2 % of the true mass from 2 s after the start, for
//! payloads up to the L35's rating.
use lsms_control::trajectory::{Row, Trajectory};
use lsms_control::Readings;
use lsms_model::CraneModel;
use lsms_sim::runner::{Observer, Plant, Tick};
use lsms_sim::spec::{ReferenceSpec, RunSpec, Scenario};
use std::sync::Arc;

/// Feeds every tick's readings (sensed angles, tension readings) to the estimator; records the
/// estimate at each tick.
struct Estimating {
    est: lsms_control::payload::PayloadEstimator,
    out: Vec<(f64, f64)>,
}

impl Observer for Estimating {
    fn tick(&mut self, tick: &Tick, _plant: &dyn Plant) {
        let r = Readings {
            t: tick.t,
            theta: tick.theta_sensed,
            omega: tick.omega,
            tension: tick.tension,
        };
        if let Some(m) = self.est.update(&r) {
            self.out.push((tick.t, m));
        }
    }
}

#[test]
fn a_held_crane_estimates_its_payload_within_two_percent() {
    let crane = Arc::new(CraneModel::builtin());
    for (pose, payload) in [
        ([0.0, -0.2, 0.3], 20.0),
        ([0.0, 0.3, -0.4], 35.0),
        ([0.0, 0.1, 0.1], 5.0),
    ] {
        let hold = Trajectory::from_rows(&[
            Row {
                t: 0.0,
                theta: pose,
                theta_dot: None,
            },
            Row {
                t: 4.0,
                theta: pose,
                theta_dot: None,
            },
        ])
        .unwrap();
        let scenario = Scenario::new(payload, 1.62, None).unwrap();
        let spec = RunSpec::builder(
            Arc::clone(&crane),
            ReferenceSpec::Trajectory {
                name: "hold".into(),
                trajectory: Arc::new(hold),
            },
        )
        .scenario(scenario)
        .build()
        .unwrap();
        let mut obs = Estimating {
            est: crane.payload_estimator(1.62, 0.5).unwrap(),
            out: Vec::new(),
        };
        let mut law = *spec.belief().controller();
        let flight = spec.fly(&mut law, &mut obs).unwrap();
        assert!(flight.run.error.is_none());
        let after: Vec<f64> = obs
            .out
            .iter()
            .filter(|(t, _)| *t >= 2.0)
            .map(|(_, m)| *m)
            .collect();
        assert!(!after.is_empty());
        let worst = after
            .iter()
            .map(|m| (m - payload).abs() / payload)
            .fold(0.0f64, f64::max);
        eprintln!(
            "payload {payload} kg at {pose:?}: largest error after 2 s {:.3} %",
            100.0 * worst
        );
        assert!(
            worst <= 0.02,
            "payload {payload} kg: {:.3} % off",
            100.0 * worst
        );
    }
}
