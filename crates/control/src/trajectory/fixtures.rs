//! Shared test fixtures of the trajectory module: limits, envelopes, waypoints and one trajectory
//! per construction path.

use super::{Blend, Limits, Row, Trajectory, Waypoint};
use crate::envelope::SafeEnvelope;

pub(super) fn limits() -> Limits {
    Limits {
        rate_max: [0.10, 0.05, 0.08],
        accel_max: [0.05, 0.02, 0.04],
    }
}

pub(super) fn wide_envelope() -> SafeEnvelope {
    SafeEnvelope {
        theta_min: [-3.0; 3],
        theta_max: [3.0; 3],
    }
}

pub(super) fn waypoints() -> Vec<Waypoint> {
    vec![
        Waypoint {
            t: 0.0,
            theta: [0.0, 0.2, -0.3],
        },
        Waypoint {
            t: 2.0,
            theta: [0.5, 0.4, -0.1],
        },
        Waypoint {
            t: 3.5,
            theta: [0.7, 0.1, 0.2],
        },
        Waypoint {
            t: 6.0,
            theta: [0.2, 0.3, 0.25],
        },
        Waypoint {
            t: 7.0,
            theta: [-0.1, 0.35, 0.0],
        },
    ]
}

pub(super) fn untimed() -> Vec<[f64; 3]> {
    vec![
        [0.0, 0.2, -0.3],
        [0.5, 0.4, -0.1],
        [0.9, 0.5, 0.2],
        [1.0, 0.3, 0.3],
        [0.2, 0.3, 0.3],
    ]
}

pub(super) fn sampled_table(with_rates: bool) -> Trajectory {
    let rows: Vec<Row> = (0..=120)
        .map(|i| {
            // Non-uniform grid: spacing between 0.026 s and 0.074 s.
            let t = i as f64 * 0.05 + 0.006 * ((i * 7) % 5) as f64;
            Row {
                t,
                theta: [
                    t.sin(),
                    0.5 * (2.0 * t).cos(),
                    0.1 * t * t - 0.02 * t * t * t,
                ],
                theta_dot: with_rates.then(|| [t.cos(), -(2.0 * t).sin(), 0.2 * t - 0.06 * t * t]),
            }
        })
        .collect();
    Trajectory::from_rows(&rows).unwrap()
}

/// Trajectories under test: every construction path.
pub(super) fn all_trajectories() -> Vec<(&'static str, Trajectory)> {
    vec![
        (
            "stop",
            Trajectory::through_waypoints(&waypoints(), Blend::Stop).unwrap(),
        ),
        (
            "smooth",
            Trajectory::through_waypoints(&waypoints(), Blend::Smooth).unwrap(),
        ),
        (
            "scaled stop",
            Trajectory::time_scaled(&untimed(), &limits(), Blend::Stop, 1.0).unwrap(),
        ),
        (
            "scaled smooth",
            Trajectory::time_scaled(&untimed(), &limits(), Blend::Smooth, 1.0).unwrap(),
        ),
        ("table", sampled_table(false)),
        ("table+rates", sampled_table(true)),
    ]
}
