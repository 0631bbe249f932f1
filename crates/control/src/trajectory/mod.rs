//! Desired joint trajectories θ_d(t), θ̇_d(t), θ̈_d(t) for the tracking controller, with
//! time scaling to rate/acceleration limits, envelope protection against Ω_s and CSV parsing.
//!
//! # Representation
//! Every [`Trajectory`] is a chain of **quintic Hermite segments**, one per interval between
//! consecutive knots. Each knot carries a full state (θ, θ̇, θ̈) per joint that is shared by the
//! two segments meeting there, so position, rate and acceleration are continuous (C2) by
//! construction, whatever the knot rates and accelerations are. Sampling is a binary search
//! over the knot times followed by Horner evaluation: no heap allocation per sample. Outside
//! [t0, t_end] the trajectory holds the first/last knot position with zero rate and acceleration.
//!
//! # Knot states
//! * Timed waypoints ([`Trajectory::through_waypoints`]):
//!   - [`Blend::Stop`]: θ̇ = θ̈ = 0 at every waypoint (rest-to-rest minimum-jerk quintics). Each
//!     joint moves monotonically between consecutive waypoints, so the trajectory stays in the
//!     box spanned by them and never leaves a box-shaped Ω_s that contains all waypoints.
//!   - [`Blend::Smooth`]: interior θ̇, θ̈ taken from the C2 cubic spline through the waypoints
//!     with clamped (zero-rate) ends, and θ̈ = 0 at the two end knots, so the crane starts and
//!     stops at rest without an acceleration step. Interior segments are exactly that cubic
//!     spline; the two end segments are quintics. The spline may overshoot between waypoints:
//!     run [`Trajectory::check`].
//! * Untimed waypoints ([`Trajectory::time_scaled`]): segment durations are chosen so that the
//!   rate and acceleration limits hold (see that function for the rule).
//! * Sampled tables ([`Trajectory::from_rows`]): rates given in the table are used as knot rates
//!   and knot accelerations are the 3-point (quadratic) finite-difference derivative of those
//!   rates on the non-uniform grid. Without rates the trajectory is the C2 cubic spline through
//!   the samples, clamped at each end with the slope of the cubic interpolating the first/last
//!   four samples (third-order accurate, like a not-a-knot spline); knot rates and accelerations
//!   are those of the spline, which the quintic segments then reproduce exactly.
//!
//! # Envelope protection
//! [`Trajectory::check`] evaluates every segment at a dense uniform grid **and** at all interior
//! extrema of θ, θ̇ and θ̈ (real roots of the derivative polynomials). Between consecutive
//! evaluation points each quantity is therefore monotone, so the check is exact, not a
//! sampling approximation; the first crossing is located by bisection.
//!
//! # Files
//! Angles are in degrees (rates in °/s) at the file edge and radians inside. See [`parse_csv`]
//! and [`parse_waypoints_csv`].
//!
//! # Layout
//! The data types and [`Trajectory::sample`] live here; the segments and spline formulas in
//! `segment`, the constructors in `timing`, [`Trajectory::check`] in `check` (with the polynomial
//! root finder in `poly`), the file formats in `csv` and [`TrajectoryError`] in `error`.

mod check;
mod csv;
mod error;
#[cfg(test)]
mod fixtures;
mod poly;
mod segment;
mod timing;

pub use check::{ANGLE_TOL, CHECK_SAMPLES_PER_SEGMENT, LIMIT_REL_TOL};
pub use csv::{
    is_task_csv, load, parse_csv, parse_task_csv, parse_waypoints_csv, MAX_ABS_TIME, ROWS_HEADER,
    TASK_HEADER, WAYPOINTS_HEADER,
};
pub use error::TrajectoryError;

use crate::ids::Joint;
use segment::Segment;

/// Joint names in index order (0 waist, 1 shoulder, 2 elbow): [`Joint::name`] of [`Joint::ALL`].
pub const JOINT_NAMES: [&str; 3] = [
    Joint::Waist.name(),
    Joint::Shoulder.name(),
    Joint::Elbow.name(),
];

/// A timed waypoint: the joint angles θ (rad) to pass through at time t (s).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Waypoint {
    /// Time (s).
    pub t: f64,
    /// Joint angles θ0, θ1, θ2 (rad).
    pub theta: [f64; 3],
}

/// Per-joint rate (rad/s) and acceleration (rad/s²) limits; all must be finite and > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Limits {
    /// Maximum |θ̇_i| (rad/s).
    pub rate_max: [f64; 3],
    /// Maximum |θ̈_i| (rad/s²).
    pub accel_max: [f64; 3],
}

impl Limits {
    /// Checks that every limit is finite and strictly positive.
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        for joint in Joint::ALL {
            let j = joint.index();
            for (quantity, value) in [
                ("rate_max", self.rate_max[j]),
                ("accel_max", self.accel_max[j]),
            ] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(TrajectoryError::InvalidLimits {
                        joint,
                        quantity,
                        value,
                    });
                }
            }
        }
        Ok(())
    }
}

/// One row of a sampled table: time (s), angles (rad) and optional rates (rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Row {
    /// Time (s).
    pub t: f64,
    /// Joint angles θ0, θ1, θ2 (rad).
    pub theta: [f64; 3],
    /// Joint rates θ̇0, θ̇1, θ̇2 (rad/s), if the table gives them.
    pub theta_dot: Option<[f64; 3]>,
}

/// The desired state at one instant: angles (rad), rates (rad/s) and accelerations (rad/s²).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Sample {
    /// θ_d (rad).
    pub theta: [f64; 3],
    /// θ̇_d (rad/s).
    pub theta_dot: [f64; 3],
    /// θ̈_d (rad/s²).
    pub theta_ddot: [f64; 3],
}

/// How a trajectory passes through its waypoints (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Blend {
    /// Come to rest (θ̇ = θ̈ = 0) at every waypoint; never overshoots a waypoint.
    Stop,
    /// Pass through interior waypoints without stopping (C2 cubic spline, at rest at both ends).
    Smooth,
}

/// Peak absolute rate (rad/s) and acceleration (rad/s²) of each joint over a trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peaks {
    /// max |θ̇_i| (rad/s).
    pub rate: [f64; 3],
    /// max |θ̈_i| (rad/s²).
    pub accel: [f64; 3],
}

/// Waypoints read from a waypoint CSV file, with or without a time column.
#[derive(Clone, Debug, PartialEq)]
pub enum WaypointSet {
    /// The file had a `t` column.
    Timed(Vec<Waypoint>),
    /// The file had only angle columns (rad after parsing); times come from time scaling.
    Untimed(Vec<[f64; 3]>),
}

impl WaypointSet {
    /// Builds the trajectory: timed sets go through [`Trajectory::through_waypoints`], untimed
    /// sets through [`Trajectory::time_scaled`] starting at `t0` (`limits` and `t0` are only used
    /// for untimed sets; call [`Trajectory::check`] to verify a timed set against the limits).
    pub fn build(
        &self,
        limits: &Limits,
        blend: Blend,
        t0: f64,
    ) -> Result<Trajectory, TrajectoryError> {
        match self {
            WaypointSet::Timed(w) => Trajectory::through_waypoints(w, blend),
            WaypointSet::Untimed(p) => Trajectory::time_scaled(p, limits, blend, t0),
        }
    }
}

/// A C2 joint-space trajectory made of quintic Hermite segments, sampled at any time.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    times: Vec<f64>,
    segs: Vec<Segment>,
    first: [f64; 3],
    last: [f64; 3],
}

impl Trajectory {
    /// Desired state at time t (s); outside [t0, t_end] the first/last position with zero rate and acceleration.
    pub fn sample(&self, t: f64) -> Sample {
        let n = self.times.len();
        let hold = |theta: [f64; 3]| Sample {
            theta,
            theta_dot: [0.0; 3],
            theta_ddot: [0.0; 3],
        };
        if self.segs.is_empty() || t < self.times[0] {
            return hold(self.first);
        }
        if t > self.times[n - 1] {
            return hold(self.last);
        }
        let k = self
            .times
            .partition_point(|&tk| tk <= t)
            .saturating_sub(1)
            .min(self.segs.len() - 1);
        let s = &self.segs[k];
        let x = (t - s.t0) / s.h;
        let mut out = Sample {
            theta: [0.0; 3],
            theta_dot: [0.0; 3],
            theta_ddot: [0.0; 3],
        };
        for j in 0..3 {
            let c = &s.c[j];
            let (mut p, mut d, mut dd) = (c[5], 0.0, 0.0);
            for i in (0..5).rev() {
                dd = dd * x + d;
                d = d * x + p;
                p = p * x + c[i];
            }
            out.theta[j] = p;
            out.theta_dot[j] = d / s.h;
            out.theta_ddot[j] = 2.0 * dd / (s.h * s.h);
        }
        out
    }

    /// Time (s) of the first knot.
    pub fn start_time(&self) -> f64 {
        self.times[0]
    }

    /// Time (s) of the last knot.
    pub fn end_time(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// Duration t_end − t0 (s).
    pub fn duration(&self) -> f64 {
        self.end_time() - self.start_time()
    }

    /// Knot times (s): the waypoint or sample times, including the first and last.
    pub fn knot_times(&self) -> &[f64] {
        &self.times
    }

    /// Exact peak |θ̇| and |θ̈| of each joint over [t0, t_end].
    pub fn peaks(&self) -> Peaks {
        let mut out = Peaks {
            rate: [0.0; 3],
            accel: [0.0; 3],
        };
        for s in &self.segs {
            let pk = s.peaks();
            for j in 0..3 {
                out.rate[j] = out.rate[j].max(pk.rate[j]);
                out.accel[j] = out.accel[j].max(pk.accel[j]);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::*;
    use super::*;

    #[test]
    fn trajectory_is_c2_at_interior_knots() {
        let eps = 1e-7;
        for (name, tr) in all_trajectories() {
            let knots = tr.knot_times().to_vec();
            assert!(knots.len() >= 3, "{name}");
            for &tk in &knots[1..knots.len() - 1] {
                let (a, b) = (tr.sample(tk - eps), tr.sample(tk + eps));
                for j in 0..3 {
                    assert!(
                        (a.theta[j] - b.theta[j]).abs() < 1e-6,
                        "{name} θ t={tk} j={j}"
                    );
                    assert!(
                        (a.theta_dot[j] - b.theta_dot[j]).abs() < 1e-5,
                        "{name} θ̇ t={tk} j={j}"
                    );
                    assert!(
                        (a.theta_ddot[j] - b.theta_ddot[j]).abs() < 1e-4,
                        "{name} θ̈ t={tk} j={j}: {} vs {}",
                        a.theta_ddot[j],
                        b.theta_ddot[j]
                    );
                }
            }
        }
    }

    #[test]
    fn analytic_rates_match_finite_differences() {
        let h = 1e-5;
        for (name, tr) in all_trajectories() {
            let (t0, d) = (tr.start_time(), tr.duration());
            for i in 0..=400 {
                let t = t0 + d * (0.001 + 0.998 * i as f64 / 400.0);
                let (m, p, s) = (tr.sample(t - h), tr.sample(t + h), tr.sample(t));
                for j in 0..3 {
                    let fd = (p.theta[j] - m.theta[j]) / (2.0 * h);
                    assert!(
                        (fd - s.theta_dot[j]).abs() < 1e-6,
                        "{name} t={t} j={j}: {fd} vs {}",
                        s.theta_dot[j]
                    );
                    let fdd = (p.theta_dot[j] - m.theta_dot[j]) / (2.0 * h);
                    // The jerk may jump at knots, hence the looser bound (error ≤ |Δjerk|·h/4).
                    assert!((fdd - s.theta_ddot[j]).abs() < 1e-4, "{name} t={t} j={j}");
                }
            }
        }
    }

    #[test]
    fn sample_clamps_outside_range_and_reports_times() {
        let tr = Trajectory::through_waypoints(&waypoints(), Blend::Smooth).unwrap();
        assert_eq!(tr.start_time(), 0.0);
        assert_eq!(tr.end_time(), 7.0);
        assert_eq!(tr.duration(), 7.0);
        let before = tr.sample(-5.0);
        assert_eq!(before.theta, waypoints()[0].theta);
        assert_eq!(before.theta_dot, [0.0; 3]);
        let after = tr.sample(100.0);
        assert_eq!(after.theta, waypoints()[4].theta);
        assert_eq!(after.theta_ddot, [0.0; 3]);
        let single = Trajectory::through_waypoints(
            &[Waypoint {
                t: 2.0,
                theta: [0.1, 0.2, 0.3],
            }],
            Blend::Smooth,
        )
        .unwrap();
        assert_eq!(single.duration(), 0.0);
        assert_eq!(single.sample(1.0).theta, [0.1, 0.2, 0.3]);
        assert_eq!(single.sample(2.0).theta, [0.1, 0.2, 0.3]);
    }
}
