//! Envelope protection: [`Trajectory::check`] refuses a trajectory that leaves Ω_s or exceeds a rate
//! or acceleration limit anywhere, naming the earliest violation. Each segment is evaluated at a
//! uniform grid and at every interior extremum of the quantity (the real roots of its derivative),
//! so the quantity is monotone between evaluation points and the check is exact; the first crossing
//! is then bisected.

use super::poly::{deriv, eval, roots_in_unit};
use super::segment::Quantity;
use super::{Limits, Trajectory, TrajectoryError};
use crate::envelope::SafeEnvelope;
use crate::ids::Joint;

/// Absolute tolerance (rad) with which [`Trajectory::check`] applies the Ω_s bounds.
pub const ANGLE_TOL: f64 = 1e-12;

/// Relative tolerance with which [`Trajectory::check`] applies the rate and acceleration limits.
pub const LIMIT_REL_TOL: f64 = 1e-9;

/// Number of uniform grid intervals per segment evaluated by [`Trajectory::check`] (extrema are added).
pub const CHECK_SAMPLES_PER_SEGMENT: usize = 32;

/// The earliest violation found by [`Trajectory::check`].
struct Violation {
    /// Onset time (s).
    t: f64,
    /// The quantity out of bounds.
    quantity: Quantity,
    /// The joint.
    joint: Joint,
    /// Whether the upper bound is crossed (else the lower).
    upper: bool,
    /// Range of the quantity over the trajectory.
    min: f64,
    max: f64,
}

/// First crossing of a band by one quantity of one joint, and its range over the trajectory.
struct Scan {
    /// Onset time (s) of the first crossing and whether it crosses the upper bound.
    onset: Option<(f64, bool)>,
    min: f64,
    max: f64,
}

impl Trajectory {
    /// Refuses a trajectory that leaves Ω_s or exceeds a rate or acceleration limit anywhere in
    /// [t0, t_end]; the error names the earliest violation (time, joint, peak value vs bound).
    pub fn check(&self, envelope: &SafeEnvelope, limits: &Limits) -> Result<(), TrajectoryError> {
        limits.validate()?;
        let mut first: Option<Violation> = None;
        for quantity in Quantity::ALL {
            for joint in Joint::ALL {
                let j = joint.index();
                let (lo, hi) = match quantity {
                    Quantity::Angle => (
                        envelope.theta_min[j] - ANGLE_TOL,
                        envelope.theta_max[j] + ANGLE_TOL,
                    ),
                    Quantity::Rate => {
                        let l = limits.rate_max[j] * (1.0 + LIMIT_REL_TOL);
                        (-l, l)
                    }
                    Quantity::Accel => {
                        let l = limits.accel_max[j] * (1.0 + LIMIT_REL_TOL);
                        (-l, l)
                    }
                };
                let sc = self.scan(quantity, joint, lo, hi);
                if let Some((t, upper)) = sc.onset {
                    if first.as_ref().is_none_or(|f| t < f.t) {
                        first = Some(Violation {
                            t,
                            quantity,
                            joint,
                            upper,
                            min: sc.min,
                            max: sc.max,
                        });
                    }
                }
            }
        }
        let Some(Violation {
            t,
            quantity,
            joint,
            upper,
            min,
            max,
        }) = first
        else {
            return Ok(());
        };
        let j = joint.index();
        let value = if upper { max } else { min };
        Err(match quantity {
            Quantity::Angle => TrajectoryError::OutsideEnvelope {
                t,
                joint,
                value,
                bound: if upper {
                    envelope.theta_max[j]
                } else {
                    envelope.theta_min[j]
                },
            },
            Quantity::Rate => TrajectoryError::RateLimit {
                t,
                joint,
                value,
                limit: limits.rate_max[j],
            },
            Quantity::Accel => TrajectoryError::AccelLimit {
                t,
                joint,
                value,
                limit: limits.accel_max[j],
            },
        })
    }

    /// First crossing of [lo, hi] and the range of `quantity` of `joint`.
    fn scan(&self, quantity: Quantity, joint: Joint, lo: f64, hi: f64) -> Scan {
        let mut sc = Scan {
            onset: None,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        };
        if self.segs.is_empty() {
            let v = if quantity == Quantity::Angle {
                self.first[joint.index()]
            } else {
                0.0
            };
            sc.min = v;
            sc.max = v;
            if v > hi || v < lo {
                sc.onset = Some((self.times[0], v > hi));
            }
            return sc;
        }
        let n = CHECK_SAMPLES_PER_SEGMENT;
        for s in &self.segs {
            let q = s.quantity(quantity, joint);
            let mut xs: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
            roots_in_unit(&deriv(&q), &mut xs);
            xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let mut prev: Option<f64> = None;
            for &x in &xs {
                let v = eval(&q, x);
                sc.min = sc.min.min(v);
                sc.max = sc.max.max(v);
                if sc.onset.is_none() && (v > hi || v < lo) {
                    let upper = v > hi;
                    let tau = match prev {
                        None => x,
                        Some(a0) => {
                            let viol = |y: f64| {
                                let w = eval(&q, y);
                                if upper {
                                    w > hi
                                } else {
                                    w < lo
                                }
                            };
                            let (mut a, mut b) = (a0, x);
                            for _ in 0..200 {
                                let m = 0.5 * (a + b);
                                if m <= a || m >= b {
                                    break;
                                }
                                if viol(m) {
                                    b = m;
                                } else {
                                    a = m;
                                }
                            }
                            b
                        }
                    };
                    sc.onset = Some((s.t0 + tau * s.h, upper));
                }
                prev = Some(x);
            }
        }
        sc
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use super::super::{Blend, Waypoint};
    use super::*;

    #[test]
    fn check_refuses_envelope_exit_with_joint_and_time() {
        // Shoulder 0 → 1 rad rest-to-rest over [0, 2] s; the min-jerk profile crosses 0.5 at t = 1 s.
        let wps = [
            Waypoint {
                t: 0.0,
                theta: [0.0, 0.0, 0.0],
            },
            Waypoint {
                t: 2.0,
                theta: [0.0, 1.0, 0.0],
            },
        ];
        let tr = Trajectory::through_waypoints(&wps, Blend::Stop).unwrap();
        let env = SafeEnvelope {
            theta_min: [-1.0; 3],
            theta_max: [1.0, 0.5, 1.0],
        };
        let lim = Limits {
            rate_max: [10.0; 3],
            accel_max: [10.0; 3],
        };
        let e = tr.check(&env, &lim).unwrap_err();
        match e {
            TrajectoryError::OutsideEnvelope {
                t,
                joint,
                value,
                bound,
            } => {
                assert_eq!(joint, Joint::Shoulder);
                assert!((t - 1.0).abs() < 1e-6, "{t}");
                assert!((value - 1.0).abs() < 1e-12);
                assert_eq!(bound, 0.5);
            }
            other => panic!("{other:?}"),
        }
        let msg = e.to_string();
        assert!(
            msg.contains("shoulder") && msg.contains("t = 1.0000 s"),
            "{msg}"
        );
        assert!(!msg.contains('\n'));
        // Lower bound, elbow: the smooth spline undershoots between two equal waypoints, so the
        // excursion shows only at an interior extremum, not at any waypoint.
        let wps = [
            Waypoint {
                t: 0.0,
                theta: [0.0, 0.0, 0.0],
            },
            Waypoint {
                t: 1.0,
                theta: [0.0, 0.0, -0.2],
            },
            Waypoint {
                t: 2.0,
                theta: [0.0, 0.0, -0.2],
            },
            Waypoint {
                t: 3.0,
                theta: [0.0, 0.0, 0.0],
            },
        ];
        let tr = Trajectory::through_waypoints(&wps, Blend::Smooth).unwrap();
        let pk_min = (0..=30000)
            .map(|i| tr.sample(i as f64 * 1e-4).theta[2])
            .fold(f64::INFINITY, f64::min);
        assert!(pk_min < -0.2 - 1e-3, "{pk_min}");
        let env = SafeEnvelope {
            theta_min: [-1.0, -1.0, 0.5 * (pk_min - 0.2)],
            theta_max: [1.0; 3],
        };
        match tr.check(&env, &lim).unwrap_err() {
            TrajectoryError::OutsideEnvelope {
                t, joint, value, ..
            } => {
                assert_eq!(joint, Joint::Elbow);
                assert!(t > 1.0 && t < 1.5, "{t}");
                assert!((tr.sample(t).theta[2] - env.theta_min[2]).abs() < 1e-9);
                assert!((value - pk_min).abs() < 1e-6);
            }
            other => panic!("{other:?}"),
        }
        // Touching the bound exactly is allowed.
        let env = SafeEnvelope {
            theta_min: [-1.0; 3],
            theta_max: [1.0, 1.0, 1.0],
        };
        let wps = [
            Waypoint {
                t: 0.0,
                theta: [0.0; 3],
            },
            Waypoint {
                t: 2.0,
                theta: [0.0, 1.0, 0.0],
            },
        ];
        Trajectory::through_waypoints(&wps, Blend::Stop)
            .unwrap()
            .check(&env, &lim)
            .unwrap();
    }

    #[test]
    fn check_refuses_rate_and_accel_violations() {
        let wps = [
            Waypoint {
                t: 0.0,
                theta: [0.0; 3],
            },
            Waypoint {
                t: 2.0,
                theta: [1.0, 0.0, 0.0],
            },
        ];
        let tr = Trajectory::through_waypoints(&wps, Blend::Stop).unwrap();
        let env = wide_envelope();
        // Peak waist rate 15/8 · 1/2 = 0.9375 rad/s at t = 1 s.
        let lim = Limits {
            rate_max: [0.5, 1.0, 1.0],
            accel_max: [10.0; 3],
        };
        let e = tr.check(&env, &lim).unwrap_err();
        match e {
            TrajectoryError::RateLimit {
                t,
                joint,
                value,
                limit,
            } => {
                assert_eq!(joint, Joint::Waist);
                assert!(t > 0.0 && t < 1.0);
                assert!((tr.sample(t).theta_dot[0] - 0.5).abs() < 1e-8);
                assert!((value - 0.9375).abs() < 1e-12);
                assert_eq!(limit, 0.5);
            }
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains("waist rate"), "{e}");
        // Peak waist acceleration 10/√3 · 1/4 ≈ 1.443 rad/s²; first reached on the way up.
        let lim = Limits {
            rate_max: [1.0; 3],
            accel_max: [1.0, 10.0, 10.0],
        };
        match tr.check(&env, &lim).unwrap_err() {
            TrajectoryError::AccelLimit {
                t, joint, value, ..
            } => {
                assert_eq!(joint, Joint::Waist);
                assert!(t > 0.0 && t < 0.5);
                assert!((tr.sample(t).theta_ddot[0] - 1.0).abs() < 1e-8);
                assert!((value - 10.0 / 3f64.sqrt() / 4.0).abs() < 1e-9);
            }
            other => panic!("{other:?}"),
        }
        // The earliest violation wins: the rate limit on the elbow is broken before waist accel.
        let wps = [
            Waypoint {
                t: 0.0,
                theta: [0.0; 3],
            },
            Waypoint {
                t: 2.0,
                theta: [1.0, 0.0, 1.0],
            },
        ];
        let tr = Trajectory::through_waypoints(&wps, Blend::Stop).unwrap();
        let lim = Limits {
            rate_max: [1.0, 1.0, 0.05],
            accel_max: [1.4, 10.0, 10.0],
        };
        assert!(matches!(
            tr.check(&env, &lim),
            Err(TrajectoryError::RateLimit {
                joint: Joint::Elbow,
                ..
            })
        ));
        tr.check(
            &env,
            &Limits {
                rate_max: [1.0; 3],
                accel_max: [1.5; 3],
            },
        )
        .unwrap();
    }
}
