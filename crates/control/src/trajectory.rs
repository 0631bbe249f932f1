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

use crate::envelope::SafeEnvelope;
use std::fmt;

/// Joint names in index order (0 waist, 1 shoulder, 2 elbow), used in error messages.
pub const JOINT_NAMES: [&str; 3] = ["waist", "shoulder", "elbow"];

/// Absolute tolerance (rad) with which [`Trajectory::check`] applies the Ω_s bounds.
pub const ANGLE_TOL: f64 = 1e-12;

/// Relative tolerance with which [`Trajectory::check`] applies the rate and acceleration limits.
pub const LIMIT_REL_TOL: f64 = 1e-9;

/// Number of uniform grid intervals per segment evaluated by [`Trajectory::check`] (extrema are added).
pub const CHECK_SAMPLES_PER_SEGMENT: usize = 32;

/// Header of a sampled-table CSV file (the three rate columns are optional).
pub const ROWS_HEADER: &str =
    "t,theta0_deg,theta1_deg,theta2_deg[,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s]";

/// Header of a waypoint CSV file (the leading time column is optional).
pub const WAYPOINTS_HEADER: &str = "[t,]theta0_deg,theta1_deg,theta2_deg";

const ROW_COLS: [&str; 7] = [
    "t",
    "theta0_deg",
    "theta1_deg",
    "theta2_deg",
    "theta0_dot_deg_s",
    "theta1_dot_deg_s",
    "theta2_dot_deg_s",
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
        for j in 0..3 {
            for (quantity, value) in [
                ("rate_max", self.rate_max[j]),
                ("accel_max", self.accel_max[j]),
            ] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(TrajectoryError::InvalidLimits {
                        joint: j,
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

/// Everything that can go wrong building, checking or parsing a trajectory.
#[derive(Clone, Debug, PartialEq)]
pub enum TrajectoryError {
    /// The file has no header line (empty, or only blank and comment lines).
    EmptyFile {
        /// The expected header.
        expected: &'static str,
    },
    /// The first content line is data, not a header.
    MissingHeader {
        /// 1-based line number.
        line: usize,
        /// The expected header.
        expected: &'static str,
    },
    /// The header line is not one of the accepted headers.
    UnknownHeader {
        /// 1-based line number.
        line: usize,
        /// The header as found.
        found: String,
        /// The expected header.
        expected: &'static str,
    },
    /// The header is present but no data rows follow.
    NoData {
        /// 1-based line number of the header.
        line: usize,
    },
    /// A data row has the wrong number of columns.
    ColumnCount {
        /// 1-based line number.
        line: usize,
        /// Number of columns found.
        found: usize,
        /// Number of columns the header announces.
        expected: usize,
    },
    /// A field is not a number.
    BadNumber {
        /// 1-based line number.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// Column name from the header.
        name: &'static str,
        /// The field text.
        text: String,
    },
    /// A field is NaN or infinite.
    NonFinite {
        /// 1-based line number.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// Column name from the header.
        name: &'static str,
        /// The field text.
        text: String,
    },
    /// A row's time is not strictly after the previous row's.
    NonIncreasingTime {
        /// 1-based line number.
        line: usize,
        /// This row's time (s).
        t: f64,
        /// The previous row's time (s).
        prev: f64,
    },
    /// Too few points were given to build a trajectory.
    TooFewPoints {
        /// Points given.
        found: usize,
        /// Points needed.
        needed: usize,
    },
    /// A point given through the API has a non-finite time, angle or rate.
    NonFiniteInput {
        /// 0-based index of the point.
        index: usize,
    },
    /// A point given through the API is not strictly after the previous one.
    NotIncreasing {
        /// 0-based index of the point.
        index: usize,
        /// Its time (s).
        t: f64,
        /// The previous point's time (s).
        prev: f64,
    },
    /// Some rows give rates and others do not.
    MixedRates {
        /// 0-based index of the first row that disagrees with row 0.
        index: usize,
    },
    /// A rate or acceleration limit is not finite and positive.
    InvalidLimits {
        /// Joint index.
        joint: usize,
        /// `rate_max` or `accel_max`.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The trajectory leaves Ω_s.
    OutsideEnvelope {
        /// First time (s) the joint leaves Ω_s.
        t: f64,
        /// Joint index.
        joint: usize,
        /// Most extreme angle (rad) reached beyond the bound over the trajectory.
        value: f64,
        /// The bound of Ω_s that is crossed (rad).
        bound: f64,
    },
    /// The trajectory exceeds a rate limit.
    RateLimit {
        /// First time (s) the limit is exceeded.
        t: f64,
        /// Joint index.
        joint: usize,
        /// Most extreme signed rate (rad/s) on the violating side over the trajectory.
        value: f64,
        /// The limit (rad/s).
        limit: f64,
    },
    /// The trajectory exceeds an acceleration limit.
    AccelLimit {
        /// First time (s) the limit is exceeded.
        t: f64,
        /// Joint index.
        joint: usize,
        /// Most extreme signed acceleration (rad/s²) on the violating side over the trajectory.
        value: f64,
        /// The limit (rad/s²).
        limit: f64,
    },
}

impl fmt::Display for TrajectoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use TrajectoryError::*;
        match self {
            EmptyFile { expected } => write!(f, "empty file: expected header `{expected}`"),
            MissingHeader { line, expected } => {
                write!(
                    f,
                    "line {line}: missing header: expected `{expected}` before the data"
                )
            }
            UnknownHeader {
                line,
                found,
                expected,
            } => {
                write!(
                    f,
                    "line {line}: unknown header `{found}`: expected `{expected}`"
                )
            }
            NoData { line } => write!(f, "line {line}: header but no data rows"),
            ColumnCount {
                line,
                found,
                expected,
            } => {
                write!(
                    f,
                    "line {line}: malformed row: {found} columns, expected {expected}"
                )
            }
            BadNumber {
                line,
                column,
                name,
                text,
            } => write!(
                f,
                "line {line}: malformed row: column {column} ({name}) `{text}` is not a number"
            ),
            NonFinite {
                line,
                column,
                name,
                text,
            } => {
                write!(
                    f,
                    "line {line}: column {column} ({name}) is not finite: `{text}`"
                )
            }
            NonIncreasingTime { line, t, prev } => {
                write!(
                    f,
                    "line {line}: time {t} s is not after the previous row's {prev} s"
                )
            }
            TooFewPoints { found, needed } => {
                write!(
                    f,
                    "need at least {needed} point(s) to build a trajectory, got {found}"
                )
            }
            NonFiniteInput { index } => {
                write!(f, "point {index}: time, angle or rate is not finite")
            }
            NotIncreasing { index, t, prev } => {
                write!(
                    f,
                    "point {index}: time {t} s is not after the previous point's {prev} s"
                )
            }
            MixedRates { index } => write!(
                f,
                "row {index}: rates must be given for every row or for none"
            ),
            InvalidLimits {
                joint,
                quantity,
                value,
            } => write!(
                f,
                "invalid limits: {} {quantity} = {value} must be finite and > 0",
                JOINT_NAMES[*joint]
            ),
            OutsideEnvelope {
                t,
                joint,
                value,
                bound,
            } => {
                let side = if value > bound { "max" } else { "min" };
                write!(
                    f,
                    "t = {t:.4} s: {} angle leaves the safe envelope, reaching {:.3}° vs {side} {:.3}°",
                    JOINT_NAMES[*joint],
                    value.to_degrees(),
                    bound.to_degrees()
                )
            }
            RateLimit {
                t,
                joint,
                value,
                limit,
            } => write!(
                f,
                "t = {t:.4} s: {} rate reaches {:.3}°/s vs limit ±{:.3}°/s",
                JOINT_NAMES[*joint],
                value.to_degrees(),
                limit.to_degrees()
            ),
            AccelLimit {
                t,
                joint,
                value,
                limit,
            } => write!(
                f,
                "t = {t:.4} s: {} acceleration reaches {:.3}°/s² vs limit ±{:.3}°/s²",
                JOINT_NAMES[*joint],
                value.to_degrees(),
                limit.to_degrees()
            ),
        }
    }
}

impl std::error::Error for TrajectoryError {}

/// One quintic segment: θ_j(t) = Σ c[j][i] τ^i with τ = (t − t0)/h ∈ [0, 1].
#[derive(Clone, Debug, PartialEq)]
struct Segment {
    t0: f64,
    h: f64,
    c: [[f64; 6]; 3],
}

impl Segment {
    /// Quintic Hermite segment matching (p, v, a) at both ends.
    #[allow(clippy::too_many_arguments)]
    fn hermite(
        t0: f64,
        h: f64,
        p0: &[f64; 3],
        v0: &[f64; 3],
        a0: &[f64; 3],
        p1: &[f64; 3],
        v1: &[f64; 3],
        a1: &[f64; 3],
    ) -> Self {
        let mut c = [[0.0; 6]; 3];
        for j in 0..3 {
            let d = p1[j] - p0[j];
            let (vv0, vv1) = (v0[j] * h, v1[j] * h);
            let (aa0, aa1) = (a0[j] * h * h, a1[j] * h * h);
            c[j] = [
                p0[j],
                vv0,
                0.5 * aa0,
                10.0 * d - 6.0 * vv0 - 4.0 * vv1 - 0.5 * (3.0 * aa0 - aa1),
                -15.0 * d + 8.0 * vv0 + 7.0 * vv1 + 0.5 * (3.0 * aa0 - 2.0 * aa1),
                6.0 * d - 3.0 * vv0 - 3.0 * vv1 - 0.5 * (aa0 - aa1),
            ];
        }
        Segment { t0, h, c }
    }

    /// Polynomial in τ of quantity `kind` (0 angle, 1 rate, 2 acceleration) of joint j.
    fn quantity(&self, kind: usize, j: usize) -> Vec<f64> {
        let mut q = self.c[j].to_vec();
        for _ in 0..kind {
            q = deriv(&q).into_iter().map(|x| x / self.h).collect();
        }
        q
    }
}

/// Knot states used to build a trajectory (times strictly increasing, all finite).
struct Knots {
    t: Vec<f64>,
    p: Vec<[f64; 3]>,
    v: Vec<[f64; 3]>,
    a: Vec<[f64; 3]>,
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
    fn from_knots(k: &Knots) -> Self {
        let n = k.t.len();
        let segs = (0..n.saturating_sub(1))
            .map(|i| {
                Segment::hermite(
                    k.t[i],
                    k.t[i + 1] - k.t[i],
                    &k.p[i],
                    &k.v[i],
                    &k.a[i],
                    &k.p[i + 1],
                    &k.v[i + 1],
                    &k.a[i + 1],
                )
            })
            .collect();
        Trajectory {
            times: k.t.clone(),
            segs,
            first: k.p[0],
            last: k.p[n - 1],
        }
    }

    /// Trajectory through timed waypoints (times strictly increasing; one waypoint gives a hold).
    pub fn through_waypoints(
        waypoints: &[Waypoint],
        blend: Blend,
    ) -> Result<Self, TrajectoryError> {
        if waypoints.is_empty() {
            return Err(TrajectoryError::TooFewPoints {
                found: 0,
                needed: 1,
            });
        }
        for (i, w) in waypoints.iter().enumerate() {
            if !(w.t.is_finite() && w.theta.iter().all(|x| x.is_finite())) {
                return Err(TrajectoryError::NonFiniteInput { index: i });
            }
            if i > 0 && w.t <= waypoints[i - 1].t {
                return Err(TrajectoryError::NotIncreasing {
                    index: i,
                    t: w.t,
                    prev: waypoints[i - 1].t,
                });
            }
        }
        let t: Vec<f64> = waypoints.iter().map(|w| w.t).collect();
        let p: Vec<[f64; 3]> = waypoints.iter().map(|w| w.theta).collect();
        Ok(Self::from_knots(&blend_knots(t, p, blend)))
    }

    /// Trajectory through untimed waypoints starting at `t0`, with segment durations chosen so
    /// that the rate and acceleration limits hold.
    ///
    /// Consecutive identical waypoints are merged. With [`Blend::Stop`] each segment gets the
    /// shortest rest-to-rest minimum-jerk duration, T = max_j max(15|Δθ_j|/(8 θ̇max_j),
    /// √(10|Δθ_j|/(√3 θ̈max_j))) (peak rate 15Δ/8T, peak acceleration 10Δ/(√3T²)), so every
    /// segment reaches a limit exactly. With [`Blend::Smooth`] the durations start from those
    /// values, are refined a few times by rescaling each segment by its own peak ratio
    /// max(rate/θ̇max, √(accel/θ̈max)), and the whole trajectory is finally stretched uniformly by
    /// the global peak ratio (uniform stretching by k divides rates by k and accelerations by k²
    /// exactly), so the limits hold and the tightest one is reached.
    pub fn time_scaled(
        points: &[[f64; 3]],
        limits: &Limits,
        blend: Blend,
        t0: f64,
    ) -> Result<Self, TrajectoryError> {
        limits.validate()?;
        if points.is_empty() {
            return Err(TrajectoryError::TooFewPoints {
                found: 0,
                needed: 1,
            });
        }
        if !t0.is_finite() {
            return Err(TrajectoryError::NonFiniteInput { index: 0 });
        }
        let mut p: Vec<[f64; 3]> = Vec::with_capacity(points.len());
        let mut durations: Vec<f64> = Vec::new();
        for (i, q) in points.iter().enumerate() {
            if !q.iter().all(|x| x.is_finite()) {
                return Err(TrajectoryError::NonFiniteInput { index: i });
            }
            if let Some(prev) = p.last() {
                let mut tseg: f64 = 0.0;
                for j in 0..3 {
                    let d = (q[j] - prev[j]).abs();
                    tseg = tseg
                        .max(15.0 * d / (8.0 * limits.rate_max[j]))
                        .max((10.0 * d / (3f64.sqrt() * limits.accel_max[j])).sqrt());
                }
                if !(tseg > 0.0 && tseg.is_finite()) {
                    continue; // duplicate waypoint
                }
                durations.push(tseg);
            }
            p.push(*q);
        }
        let times_of = |d: &[f64]| {
            let mut t = Vec::with_capacity(d.len() + 1);
            t.push(t0);
            let mut acc = t0;
            for &x in d {
                acc += x;
                t.push(acc);
            }
            t
        };
        if blend == Blend::Stop || durations.len() <= 1 {
            return Ok(Self::from_knots(&blend_knots(
                times_of(&durations),
                p,
                Blend::Stop,
            )));
        }
        let ratio = |rate: f64, accel: f64, j: usize| -> f64 {
            (rate / limits.rate_max[j]).max((accel / limits.accel_max[j]).sqrt())
        };
        for _ in 0..12 {
            let traj =
                Self::from_knots(&blend_knots(times_of(&durations), p.clone(), Blend::Smooth));
            let mut converged = true;
            for (s, d) in traj.segs.iter().zip(durations.iter_mut()) {
                let pk = s.peaks();
                let f = (0..3)
                    .map(|j| ratio(pk.rate[j], pk.accel[j], j))
                    .fold(0.0, f64::max);
                if f > 0.0 && f.is_finite() {
                    if (f - 1.0).abs() > 1e-3 {
                        converged = false;
                    }
                    *d *= f;
                }
            }
            if converged {
                break;
            }
        }
        let traj = Self::from_knots(&blend_knots(times_of(&durations), p.clone(), Blend::Smooth));
        let pk = traj.peaks();
        let k = (0..3)
            .map(|j| ratio(pk.rate[j], pk.accel[j], j))
            .fold(0.0, f64::max);
        if k > 0.0 && k.is_finite() {
            for d in durations.iter_mut() {
                *d *= k;
            }
        }
        Ok(Self::from_knots(&blend_knots(
            times_of(&durations),
            p,
            Blend::Smooth,
        )))
    }

    /// Trajectory through a sampled table (see the module documentation for how missing rates
    /// and the knot accelerations are derived); times must be strictly increasing.
    pub fn from_rows(rows: &[Row]) -> Result<Self, TrajectoryError> {
        if rows.is_empty() {
            return Err(TrajectoryError::TooFewPoints {
                found: 0,
                needed: 1,
            });
        }
        let has_rates = rows[0].theta_dot.is_some();
        for (i, r) in rows.iter().enumerate() {
            if r.theta_dot.is_some() != has_rates {
                return Err(TrajectoryError::MixedRates { index: i });
            }
            let finite = r.t.is_finite()
                && r.theta.iter().all(|x| x.is_finite())
                && r.theta_dot.is_none_or(|v| v.iter().all(|x| x.is_finite()));
            if !finite {
                return Err(TrajectoryError::NonFiniteInput { index: i });
            }
            if i > 0 && r.t <= rows[i - 1].t {
                return Err(TrajectoryError::NotIncreasing {
                    index: i,
                    t: r.t,
                    prev: rows[i - 1].t,
                });
            }
        }
        let n = rows.len();
        let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
        let p: Vec<[f64; 3]> = rows.iter().map(|r| r.theta).collect();
        let mut v = vec![[0.0; 3]; n];
        let mut a = vec![[0.0; 3]; n];
        if n >= 2 {
            for j in 0..3 {
                let (vj, aj) = if has_rates {
                    let vj: Vec<f64> = rows.iter().map(|r| r.theta_dot.unwrap()[j]).collect();
                    let aj = diff3(&t, &vj);
                    (vj, aj)
                } else {
                    let y: Vec<f64> = p.iter().map(|q| q[j]).collect();
                    let m = n.min(4);
                    let m0 = end_slope(&t[..m], &y[..m]);
                    let tr: Vec<f64> = t[n - m..].iter().rev().copied().collect();
                    let yr: Vec<f64> = y[n - m..].iter().rev().copied().collect();
                    let mn = end_slope(&tr, &yr);
                    let vj = spline_slopes(&t, &y, m0, mn);
                    let aj = spline_accels(&t, &y, &vj);
                    (vj, aj)
                };
                for i in 0..n {
                    v[i][j] = vj[i];
                    a[i][j] = aj[i];
                }
            }
        } else if let Some(r) = rows[0].theta_dot {
            v[0] = r;
        }
        Ok(Self::from_knots(&Knots { t, p, v, a }))
    }

    /// Parses a sampled-table CSV (see [`parse_csv`]) and builds it with [`Trajectory::from_rows`].
    pub fn from_csv(text: &str) -> Result<Self, TrajectoryError> {
        Self::from_rows(&parse_csv(text)?)
    }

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

    /// Refuses a trajectory that leaves Ω_s or exceeds a rate or acceleration limit anywhere in
    /// [t0, t_end]; the error names the earliest violation (time, joint, peak value vs bound).
    pub fn check(&self, envelope: &SafeEnvelope, limits: &Limits) -> Result<(), TrajectoryError> {
        limits.validate()?;
        // (onset time, kind, joint, upper side?, min, max) of the earliest violation
        let mut first: Option<(f64, usize, usize, bool, f64, f64)> = None;
        for kind in 0..3 {
            for j in 0..3 {
                let (lo, hi) = match kind {
                    0 => (
                        envelope.theta_min[j] - ANGLE_TOL,
                        envelope.theta_max[j] + ANGLE_TOL,
                    ),
                    1 => {
                        let l = limits.rate_max[j] * (1.0 + LIMIT_REL_TOL);
                        (-l, l)
                    }
                    _ => {
                        let l = limits.accel_max[j] * (1.0 + LIMIT_REL_TOL);
                        (-l, l)
                    }
                };
                let sc = self.scan(kind, j, lo, hi);
                if let Some((t, upper)) = sc.onset {
                    if first.is_none_or(|f| t < f.0) {
                        first = Some((t, kind, j, upper, sc.min, sc.max));
                    }
                }
            }
        }
        let Some((t, kind, joint, upper, min, max)) = first else {
            return Ok(());
        };
        let value = if upper { max } else { min };
        Err(match kind {
            0 => TrajectoryError::OutsideEnvelope {
                t,
                joint,
                value,
                bound: if upper {
                    envelope.theta_max[joint]
                } else {
                    envelope.theta_min[joint]
                },
            },
            1 => TrajectoryError::RateLimit {
                t,
                joint,
                value,
                limit: limits.rate_max[joint],
            },
            _ => TrajectoryError::AccelLimit {
                t,
                joint,
                value,
                limit: limits.accel_max[joint],
            },
        })
    }

    /// First crossing of [lo, hi] and the range of quantity `kind` of joint j.
    fn scan(&self, kind: usize, j: usize, lo: f64, hi: f64) -> Scan {
        let mut sc = Scan {
            onset: None,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        };
        if self.segs.is_empty() {
            let v = if kind == 0 { self.first[j] } else { 0.0 };
            sc.min = v;
            sc.max = v;
            if v > hi || v < lo {
                sc.onset = Some((self.times[0], v > hi));
            }
            return sc;
        }
        let n = CHECK_SAMPLES_PER_SEGMENT;
        for s in &self.segs {
            let q = s.quantity(kind, j);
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

struct Scan {
    onset: Option<(f64, bool)>,
    min: f64,
    max: f64,
}

impl Segment {
    fn peaks(&self) -> Peaks {
        let mut out = Peaks {
            rate: [0.0; 3],
            accel: [0.0; 3],
        };
        for j in 0..3 {
            out.rate[j] = max_abs(&self.quantity(1, j));
            out.accel[j] = max_abs(&self.quantity(2, j));
        }
        out
    }
}

/// Knot states for waypoints (t, p) under the given blend.
fn blend_knots(t: Vec<f64>, p: Vec<[f64; 3]>, blend: Blend) -> Knots {
    let n = t.len();
    let mut v = vec![[0.0; 3]; n];
    let mut a = vec![[0.0; 3]; n];
    if blend == Blend::Smooth && n >= 3 {
        for j in 0..3 {
            let y: Vec<f64> = p.iter().map(|q| q[j]).collect();
            let m = spline_slopes(&t, &y, 0.0, 0.0);
            let acc = spline_accels(&t, &y, &m);
            for i in 1..n - 1 {
                v[i][j] = m[i];
                a[i][j] = acc[i];
            }
        }
    }
    Knots { t, p, v, a }
}

/// Knot slopes of the C2 cubic spline through (t, y) with end slopes m0 and mn (Thomas algorithm).
fn spline_slopes(t: &[f64], y: &[f64], m0: f64, mn: f64) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    m[0] = m0;
    m[n - 1] = mn;
    if n <= 2 {
        return m;
    }
    let h: Vec<f64> = (0..n - 1).map(|k| t[k + 1] - t[k]).collect();
    let d: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    let nu = n - 2;
    let mut sub = vec![0.0; nu];
    let mut diag = vec![0.0; nu];
    let mut sup = vec![0.0; nu];
    let mut rhs = vec![0.0; nu];
    for r in 0..nu {
        let i = r + 1;
        sub[r] = h[i];
        diag[r] = 2.0 * (h[i - 1] + h[i]);
        sup[r] = h[i - 1];
        rhs[r] = 3.0 * (h[i] * d[i - 1] + h[i - 1] * d[i]);
    }
    rhs[0] -= sub[0] * m0;
    rhs[nu - 1] -= sup[nu - 1] * mn;
    for r in 1..nu {
        let w = sub[r] / diag[r - 1];
        diag[r] -= w * sup[r - 1];
        rhs[r] -= w * rhs[r - 1];
    }
    m[nu] = rhs[nu - 1] / diag[nu - 1];
    for r in (0..nu - 1).rev() {
        m[r + 1] = (rhs[r] - sup[r] * m[r + 2]) / diag[r];
    }
    m
}

/// Knot second derivatives of the cubic Hermite interpolant with slopes m (C2 if m is a spline).
fn spline_accels(t: &[f64], y: &[f64], m: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut a = vec![0.0; n];
    if n < 2 {
        return a;
    }
    for k in 0..n - 1 {
        let h = t[k + 1] - t[k];
        let d = (y[k + 1] - y[k]) / h;
        a[k] = (6.0 * d - 4.0 * m[k] - 2.0 * m[k + 1]) / h;
    }
    let k = n - 2;
    let h = t[k + 1] - t[k];
    let d = (y[k + 1] - y[k]) / h;
    a[n - 1] = (-6.0 * d + 2.0 * m[k] + 4.0 * m[k + 1]) / h;
    a
}

/// Derivative at x[0] of the polynomial interpolating (x, y) (Lagrange form, any node order).
fn end_slope(x: &[f64], y: &[f64]) -> f64 {
    let m = x.len();
    let mut s = y[0] * (1..m).map(|j| 1.0 / (x[0] - x[j])).sum::<f64>();
    for i in 1..m {
        let (mut num, mut den) = (1.0, 1.0);
        for j in 0..m {
            if j != i {
                den *= x[i] - x[j];
                if j != 0 {
                    num *= x[0] - x[j];
                }
            }
        }
        s += y[i] * num / den;
    }
    s
}

/// Derivative of v(t) at every knot from the quadratic through three neighbouring knots
/// (one-sided at the ends; the secant if there are only two knots).
fn diff3(t: &[f64], v: &[f64]) -> Vec<f64> {
    let n = t.len();
    if n == 2 {
        let s = (v[1] - v[0]) / (t[1] - t[0]);
        return vec![s, s];
    }
    let mut a = vec![0.0; n];
    for (k, ak) in a.iter_mut().enumerate() {
        let c = k.clamp(1, n - 2);
        let (x0, x1, x2) = (t[c - 1], t[c], t[c + 1]);
        let x = t[k];
        // derivative of the Lagrange quadratic through (x0,v0),(x1,v1),(x2,v2) at x
        let l0 = (2.0 * x - x1 - x2) / ((x0 - x1) * (x0 - x2));
        let l1 = (2.0 * x - x0 - x2) / ((x1 - x0) * (x1 - x2));
        let l2 = (2.0 * x - x0 - x1) / ((x2 - x0) * (x2 - x1));
        *ak = v[c - 1] * l0 + v[c] * l1 + v[c + 1] * l2;
    }
    a
}

/// Horner evaluation of Σ c_i x^i.
fn eval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// Coefficients of the derivative of Σ c_i x^i.
fn deriv(c: &[f64]) -> Vec<f64> {
    (1..c.len()).map(|i| i as f64 * c[i]).collect()
}

/// max |p(x)| over x ∈ [0, 1] (ends and interior critical points).
fn max_abs(c: &[f64]) -> f64 {
    let mut xs = vec![0.0, 1.0];
    roots_in_unit(&deriv(c), &mut xs);
    xs.iter().map(|&x| eval(c, x).abs()).fold(0.0, f64::max)
}

/// Appends the real roots of Σ c_i x^i lying in the open interval (0, 1), in ascending order.
/// The critical points (roots of the derivative, found recursively) split [0, 1] into monotone
/// pieces; each sign change is then bisected to full precision.
fn roots_in_unit(c: &[f64], out: &mut Vec<f64>) {
    let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return;
    }
    let mut len = c.len();
    while len > 0 && c[len - 1].abs() <= 1e-13 * scale {
        len -= 1;
    }
    let c = &c[..len];
    match len {
        0 | 1 => {}
        2 => {
            let r = -c[0] / c[1];
            if r > 0.0 && r < 1.0 {
                out.push(r);
            }
        }
        _ => {
            let mut pts = vec![0.0];
            roots_in_unit(&deriv(c), &mut pts);
            pts.push(1.0);
            for w in pts.windows(2) {
                let (mut a, mut b) = (w[0], w[1]);
                let (fa, fb) = (eval(c, a), eval(c, b));
                if fa == 0.0 && a > 0.0 {
                    out.push(a);
                    continue;
                }
                if fa * fb < 0.0 {
                    let neg_a = fa < 0.0;
                    for _ in 0..200 {
                        let m = 0.5 * (a + b);
                        if m <= a || m >= b {
                            break;
                        }
                        let fm = eval(c, m);
                        if fm == 0.0 {
                            a = m;
                            b = m;
                            break;
                        }
                        if (fm < 0.0) == neg_a {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    out.push(0.5 * (a + b));
                }
            }
        }
    }
}

/// Non-blank, non-comment lines as (1-based line number, trimmed text).
fn content_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

/// Reads the header: returns its line number and which of `accepted` it matches.
fn read_header<'a>(
    lines: &mut impl Iterator<Item = (usize, &'a str)>,
    accepted: &[&[&str]],
    expected: &'static str,
) -> Result<(usize, usize), TrajectoryError> {
    let Some((line, text)) = lines.next() else {
        return Err(TrajectoryError::EmptyFile { expected });
    };
    let fields: Vec<String> = text
        .split(',')
        .map(|f| f.trim().to_ascii_lowercase())
        .collect();
    if let Some(i) = accepted
        .iter()
        .position(|h| h.len() == fields.len() && h.iter().zip(&fields).all(|(a, b)| *a == b))
    {
        return Ok((line, i));
    }
    if fields.iter().all(|f| f.parse::<f64>().is_ok()) {
        Err(TrajectoryError::MissingHeader { line, expected })
    } else {
        Err(TrajectoryError::UnknownHeader {
            line,
            found: text.to_string(),
            expected,
        })
    }
}

/// Parses one data row with the given column names into `out[..names.len()]`.
fn parse_fields(
    line: usize,
    text: &str,
    names: &[&'static str],
    out: &mut [f64; 7],
) -> Result<(), TrajectoryError> {
    let found = text.split(',').count();
    if found != names.len() {
        return Err(TrajectoryError::ColumnCount {
            line,
            found,
            expected: names.len(),
        });
    }
    for (i, field) in text.split(',').enumerate() {
        let f = field.trim();
        let v: f64 = f.parse().map_err(|_| TrajectoryError::BadNumber {
            line,
            column: i + 1,
            name: names[i],
            text: f.to_string(),
        })?;
        if !v.is_finite() {
            return Err(TrajectoryError::NonFinite {
                line,
                column: i + 1,
                name: names[i],
                text: f.to_string(),
            });
        }
        out[i] = v;
    }
    Ok(())
}

/// Parses a sampled-table CSV: header `t,theta0_deg,theta1_deg,theta2_deg` optionally followed by
/// `,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s`; t in s, angles in degrees and rates in
/// °/s, returned in radians. Blank lines and `#` lines are ignored; time must strictly increase.
pub fn parse_csv(text: &str) -> Result<Vec<Row>, TrajectoryError> {
    let mut lines = content_lines(text);
    let (header_line, which) =
        read_header(&mut lines, &[&ROW_COLS[..4], &ROW_COLS[..]], ROWS_HEADER)?;
    let names = if which == 0 {
        &ROW_COLS[..4]
    } else {
        &ROW_COLS[..]
    };
    let mut rows: Vec<Row> = Vec::new();
    let mut buf = [0.0; 7];
    for (line, text) in lines {
        parse_fields(line, text, names, &mut buf)?;
        if let Some(prev) = rows.last() {
            if buf[0] <= prev.t {
                return Err(TrajectoryError::NonIncreasingTime {
                    line,
                    t: buf[0],
                    prev: prev.t,
                });
            }
        }
        let theta = [
            buf[1].to_radians(),
            buf[2].to_radians(),
            buf[3].to_radians(),
        ];
        let theta_dot = (which == 1).then(|| {
            [
                buf[4].to_radians(),
                buf[5].to_radians(),
                buf[6].to_radians(),
            ]
        });
        rows.push(Row {
            t: buf[0],
            theta,
            theta_dot,
        });
    }
    if rows.is_empty() {
        return Err(TrajectoryError::NoData { line: header_line });
    }
    Ok(rows)
}

/// Parses a waypoint CSV: header `theta0_deg,theta1_deg,theta2_deg` with an optional leading `t`
/// column (s); angles in degrees, returned in radians. Blank lines and `#` lines are ignored;
/// with a time column, time must strictly increase.
pub fn parse_waypoints_csv(text: &str) -> Result<WaypointSet, TrajectoryError> {
    let mut lines = content_lines(text);
    let (header_line, which) = read_header(
        &mut lines,
        &[&ROW_COLS[1..4], &ROW_COLS[..4]],
        WAYPOINTS_HEADER,
    )?;
    let timed = which == 1;
    let names = if timed {
        &ROW_COLS[..4]
    } else {
        &ROW_COLS[1..4]
    };
    let mut timed_out: Vec<Waypoint> = Vec::new();
    let mut untimed_out: Vec<[f64; 3]> = Vec::new();
    let mut buf = [0.0; 7];
    for (line, text) in lines {
        parse_fields(line, text, names, &mut buf)?;
        if timed {
            if let Some(prev) = timed_out.last() {
                if buf[0] <= prev.t {
                    return Err(TrajectoryError::NonIncreasingTime {
                        line,
                        t: buf[0],
                        prev: prev.t,
                    });
                }
            }
            let theta = [
                buf[1].to_radians(),
                buf[2].to_radians(),
                buf[3].to_radians(),
            ];
            timed_out.push(Waypoint { t: buf[0], theta });
        } else {
            untimed_out.push([
                buf[0].to_radians(),
                buf[1].to_radians(),
                buf[2].to_radians(),
            ]);
        }
    }
    if timed_out.is_empty() && untimed_out.is_empty() {
        return Err(TrajectoryError::NoData { line: header_line });
    }
    Ok(if timed {
        WaypointSet::Timed(timed_out)
    } else {
        WaypointSet::Untimed(untimed_out)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Limits {
        Limits {
            rate_max: [0.10, 0.05, 0.08],
            accel_max: [0.05, 0.02, 0.04],
        }
    }

    fn wide_envelope() -> SafeEnvelope {
        SafeEnvelope {
            theta_min: [-3.0; 3],
            theta_max: [3.0; 3],
        }
    }

    fn waypoints() -> Vec<Waypoint> {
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

    fn untimed() -> Vec<[f64; 3]> {
        vec![
            [0.0, 0.2, -0.3],
            [0.5, 0.4, -0.1],
            [0.9, 0.5, 0.2],
            [1.0, 0.3, 0.3],
            [0.2, 0.3, 0.3],
        ]
    }

    fn sampled_table(with_rates: bool) -> Trajectory {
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
                    theta_dot: with_rates
                        .then(|| [t.cos(), -(2.0 * t).sin(), 0.2 * t - 0.06 * t * t]),
                }
            })
            .collect();
        Trajectory::from_rows(&rows).unwrap()
    }

    /// Trajectories under test: every construction path.
    fn all_trajectories() -> Vec<(&'static str, Trajectory)> {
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
    fn waypoints_are_interpolated_and_ends_at_rest() {
        let wps = waypoints();
        for blend in [Blend::Stop, Blend::Smooth] {
            let tr = Trajectory::through_waypoints(&wps, blend).unwrap();
            for w in &wps {
                let s = tr.sample(w.t);
                for j in 0..3 {
                    assert!((s.theta[j] - w.theta[j]).abs() < 1e-12);
                    if blend == Blend::Stop {
                        assert!(s.theta_dot[j].abs() < 1e-12 && s.theta_ddot[j].abs() < 1e-12);
                    }
                }
            }
            for t in [0.0, 7.0] {
                let s = tr.sample(t);
                assert!(s
                    .theta_dot
                    .iter()
                    .chain(&s.theta_ddot)
                    .all(|x| x.abs() < 1e-12));
            }
        }
        // Smooth really passes through interior waypoints without stopping.
        let tr = Trajectory::through_waypoints(&wps, Blend::Smooth).unwrap();
        assert!(tr.sample(2.0).theta_dot[0].abs() > 1e-3);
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

    #[test]
    fn time_scaled_respects_limits_and_passes_through_waypoints() {
        let lim = limits();
        let pts = untimed();
        for blend in [Blend::Stop, Blend::Smooth] {
            let tr = Trajectory::time_scaled(&pts, &lim, blend, 1.0).unwrap();
            assert_eq!(tr.start_time(), 1.0);
            // Passes through every waypoint, at its knot, in order.
            assert_eq!(tr.knot_times().len(), pts.len());
            for (tk, p) in tr.knot_times().iter().zip(&pts) {
                let s = tr.sample(*tk);
                for (got, want) in s.theta.iter().zip(p) {
                    assert!((got - want).abs() < 1e-12, "{blend:?}");
                }
            }
            // Dense sampling: limits hold, and the tightest one is (nearly) reached.
            let (mut vmax, mut amax) = ([0.0f64; 3], [0.0f64; 3]);
            let n = 200_000;
            for i in 0..=n {
                let s = tr.sample(tr.start_time() + tr.duration() * i as f64 / n as f64);
                for j in 0..3 {
                    vmax[j] = vmax[j].max(s.theta_dot[j].abs());
                    amax[j] = amax[j].max(s.theta_ddot[j].abs());
                }
            }
            let mut tight: f64 = 0.0;
            for j in 0..3 {
                assert!(
                    vmax[j] <= lim.rate_max[j] * (1.0 + 1e-9),
                    "{blend:?} rate j={j}: {}",
                    vmax[j]
                );
                assert!(
                    amax[j] <= lim.accel_max[j] * (1.0 + 1e-9),
                    "{blend:?} accel j={j}: {}",
                    amax[j]
                );
                tight = tight
                    .max(vmax[j] / lim.rate_max[j])
                    .max(amax[j] / lim.accel_max[j]);
            }
            assert!(
                tight > 0.999,
                "{blend:?}: not time-optimal at all, tightest ratio {tight}"
            );
            tr.check(&wide_envelope(), &lim).unwrap();
            let pk = tr.peaks();
            for j in 0..3 {
                assert!(
                    pk.rate[j] >= vmax[j] - 1e-12 && pk.rate[j] <= vmax[j] * (1.0 + 1e-6) + 1e-15
                );
                assert!(pk.accel[j] >= amax[j] - 1e-12);
            }
        }
        // Every Stop segment is individually tight; Smooth beats Stop on this path.
        let stop = Trajectory::time_scaled(&pts, &lim, Blend::Stop, 0.0).unwrap();
        let smooth = Trajectory::time_scaled(&pts, &lim, Blend::Smooth, 0.0).unwrap();
        for s in &stop.segs {
            let pk = s.peaks();
            let r = (0..3)
                .map(|j| (pk.rate[j] / lim.rate_max[j]).max(pk.accel[j] / lim.accel_max[j]))
                .fold(0.0, f64::max);
            assert!((r - 1.0).abs() < 1e-9, "{r}");
        }
        assert!(
            smooth.duration() < stop.duration(),
            "{} vs {}",
            smooth.duration(),
            stop.duration()
        );
    }

    #[test]
    fn time_scaled_merges_duplicates_and_validates() {
        let lim = limits();
        let tr = Trajectory::time_scaled(&[[0.1; 3], [0.1; 3], [0.3; 3]], &lim, Blend::Smooth, 0.0)
            .unwrap();
        assert_eq!(tr.knot_times().len(), 2);
        let hold = Trajectory::time_scaled(&[[0.1; 3]], &lim, Blend::Stop, 4.0).unwrap();
        assert_eq!(hold.sample(9.0).theta, [0.1; 3]);
        let bad = Limits {
            rate_max: [0.1, -1.0, 0.1],
            accel_max: [0.1; 3],
        };
        let e = Trajectory::time_scaled(&untimed(), &bad, Blend::Stop, 0.0).unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::InvalidLimits {
                joint: 1,
                quantity: "rate_max",
                value: -1.0
            }
        );
        assert!(e.to_string().contains("shoulder rate_max"));
        assert!(matches!(
            Trajectory::time_scaled(&[], &lim, Blend::Stop, 0.0),
            Err(TrajectoryError::TooFewPoints { .. })
        ));
    }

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
                assert_eq!(joint, 1);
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
                assert_eq!(joint, 2);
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
                assert_eq!(joint, 0);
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
                assert_eq!(joint, 0);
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
            Err(TrajectoryError::RateLimit { joint: 2, .. })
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

    #[test]
    fn table_with_derived_rates_reproduces_derivative() {
        let tr = sampled_table(false);
        let (mut e0, mut e1, mut e2) = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..=3000 {
            let t = tr.start_time() + tr.duration() * i as f64 / 3000.0;
            let s = tr.sample(t);
            e0 = e0.max((s.theta_dot[0] - t.cos()).abs());
            e1 = e1.max((s.theta_dot[1] + (2.0 * t).sin()).abs());
            e2 = e2.max((s.theta_dot[2] - (0.2 * t - 0.06 * t * t)).abs());
            assert!((s.theta[0] - t.sin()).abs() < 2e-5);
        }
        // Spline derivative error ~ h³‖f⁗‖/24 with h ≤ 0.074 s: measured 5e-6 and 4e-4.
        assert!(e0 < 2e-5, "{e0}");
        assert!(e1 < 1e-3, "{e1}");
        assert!(e2 < 1e-9, "a cubic must be reproduced exactly: {e2}");
        // With given rates, the rates are honoured at the knots.
        let tr = sampled_table(true);
        for &t in tr.knot_times() {
            assert!((tr.sample(t).theta_dot[0] - t.cos()).abs() < 1e-12);
        }
    }

    #[test]
    fn table_validation() {
        let r = |t: f64, d: Option<[f64; 3]>| Row {
            t,
            theta: [0.0; 3],
            theta_dot: d,
        };
        assert_eq!(
            Trajectory::from_rows(&[r(0.0, None), r(0.0, None)]).unwrap_err(),
            TrajectoryError::NotIncreasing {
                index: 1,
                t: 0.0,
                prev: 0.0
            }
        );
        assert_eq!(
            Trajectory::from_rows(&[r(0.0, None), r(1.0, Some([0.0; 3]))]).unwrap_err(),
            TrajectoryError::MixedRates { index: 1 }
        );
        assert_eq!(
            Trajectory::from_rows(&[r(0.0, None), r(f64::NAN, None)]).unwrap_err(),
            TrajectoryError::NonFiniteInput { index: 1 }
        );
        // Two rows: a straight line.
        let tr = Trajectory::from_rows(&[
            Row {
                t: 0.0,
                theta: [0.0; 3],
                theta_dot: None,
            },
            Row {
                t: 2.0,
                theta: [1.0, 0.0, -1.0],
                theta_dot: None,
            },
        ])
        .unwrap();
        assert!((tr.sample(0.5).theta_dot[0] - 0.5).abs() < 1e-12);
        assert!((tr.sample(1.5).theta[2] + 0.75).abs() < 1e-12);
    }

    const CSV_OK: &str = "# LSMS test trajectory\n\
        t,theta0_deg,theta1_deg,theta2_deg\n\
        \n\
        0.0, 0, 10, -20\n\
        1.0, 5, 12, -18\n\
        # a comment in the middle\n\
        2.5, 10, 15, -10\n\
        4.0, 10, 15, -10\n";

    #[test]
    fn csv_parses_degrees_to_radians() {
        let rows = parse_csv(CSV_OK).unwrap();
        assert_eq!(rows.len(), 4);
        assert_eq!(rows[1].t, 1.0);
        assert!((rows[1].theta[0] - 5f64.to_radians()).abs() < 1e-15);
        assert!(rows[1].theta_dot.is_none());
        let with_rates = "t,theta0_deg,theta1_deg,theta2_deg,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s\r\n\
            0,0,0,0,1,2,3\r\n1,1,2,3,1,2,3\r\n";
        let rows = parse_csv(with_rates).unwrap();
        assert_eq!(rows[1].theta_dot.unwrap()[2], 3f64.to_radians());
        let tr = Trajectory::from_csv(with_rates).unwrap();
        assert!((tr.sample(0.5).theta_dot[1] - 2f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn csv_errors_name_the_line() {
        let e =
            parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n\n# c\n1,2,3\n").unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::ColumnCount {
                line: 5,
                found: 3,
                expected: 4
            }
        );
        assert!(e.to_string().starts_with("line 5: malformed row"), "{e}");

        let e = parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n1,2,x3,4\n").unwrap_err();
        assert!(
            matches!(
                e,
                TrajectoryError::BadNumber {
                    line: 3,
                    column: 3,
                    name: "theta1_deg",
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("line 3: malformed row"));

        let text = "# header follows\nt,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n1.0,0,0,0\n\n3.5,0,0,0\n3.2,0,0,0\n";
        let e = parse_csv(text).unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 7: time 3.2 s is not after the previous row's 3.5 s"
        );

        let e = parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n1,0,NaN,0\n").unwrap_err();
        assert!(
            matches!(
                e,
                TrajectoryError::NonFinite {
                    line: 3,
                    column: 3,
                    ..
                }
            ),
            "{e:?}"
        );
        let e = parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n1,0,0,-inf\n").unwrap_err();
        assert!(
            matches!(
                e,
                TrajectoryError::NonFinite {
                    line: 3,
                    column: 4,
                    ..
                }
            ),
            "{e:?}"
        );

        let e = parse_csv("\n# only data\n0,0,0,0\n").unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::MissingHeader {
                line: 3,
                expected: ROWS_HEADER
            }
        );
        let e = parse_csv("time,a,b,c\n0,0,0,0\n").unwrap_err();
        assert!(matches!(e, TrajectoryError::UnknownHeader { line: 1, .. }));
        assert!(e.to_string().contains("unknown header `time,a,b,c`"));
        assert!(matches!(
            parse_csv("# nothing\n\n"),
            Err(TrajectoryError::EmptyFile { .. })
        ));
        assert_eq!(
            parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n").unwrap_err(),
            TrajectoryError::NoData { line: 1 }
        );
        // Rate columns announced: a 4-column row is malformed.
        let e = parse_csv("t,theta0_deg,theta1_deg,theta2_deg,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s\n0,0,0,0\n")
            .unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::ColumnCount {
                line: 2,
                found: 4,
                expected: 7
            }
        );
        for e in [
            e,
            TrajectoryError::EmptyFile {
                expected: ROWS_HEADER,
            },
        ] {
            assert!(!e.to_string().contains('\n'));
        }
    }

    #[test]
    fn csv_angle_outside_envelope_is_refused_by_check() {
        // Shoulder reaches 80° in the row at t = 2 s; Ω_s allows at most 60°.
        let text = "t,theta0_deg,theta1_deg,theta2_deg\n0,0,10,0\n1,0,30,0\n2,0,80,0\n3,0,40,0\n4,0,20,0\n";
        let tr = Trajectory::from_csv(text).unwrap();
        let env = SafeEnvelope {
            theta_min: [-90f64.to_radians(); 3],
            theta_max: [90f64.to_radians(), 60f64.to_radians(), 90f64.to_radians()],
        };
        let lim = Limits {
            rate_max: [10.0; 3],
            accel_max: [10.0; 3],
        };
        let e = tr.check(&env, &lim).unwrap_err();
        match &e {
            TrajectoryError::OutsideEnvelope {
                t,
                joint,
                value,
                bound,
            } => {
                assert_eq!(*joint, 1);
                assert!(*t > 1.0 && *t < 2.0, "{t}");
                assert!(value.to_degrees() >= 80.0 - 1e-9);
                assert_eq!(*bound, 60f64.to_radians());
            }
            other => panic!("{other:?}"),
        }
        assert!(
            e.to_string()
                .contains("shoulder angle leaves the safe envelope"),
            "{e}"
        );
        assert!(e.to_string().contains("vs max 60.000°"), "{e}");
    }

    #[test]
    fn waypoint_csv_timed_and_untimed() {
        let lim = limits();
        let untimed =
            "# untimed\ntheta0_deg,theta1_deg,theta2_deg\n0,10,-20\n20,15,-10\n\n25,5,0\n";
        let set = parse_waypoints_csv(untimed).unwrap();
        let WaypointSet::Untimed(p) = &set else {
            panic!("{set:?}")
        };
        assert_eq!(p.len(), 3);
        assert_eq!(p[1][0], 20f64.to_radians());
        let tr = set.build(&lim, Blend::Smooth, 0.0).unwrap();
        tr.check(&wide_envelope(), &lim).unwrap();
        assert!((tr.sample(tr.end_time()).theta[2]).abs() < 1e-12);

        let timed = "t,theta0_deg,theta1_deg,theta2_deg\n0,0,10,-20\n10,20,15,-10\n30,25,5,0\n";
        let set = parse_waypoints_csv(timed).unwrap();
        let WaypointSet::Timed(w) = &set else {
            panic!("{set:?}")
        };
        assert_eq!(w[2].t, 30.0);
        let tr = set.build(&lim, Blend::Stop, 0.0).unwrap();
        assert_eq!(tr.duration(), 30.0);
        assert!((tr.sample(10.0).theta[1] - 15f64.to_radians()).abs() < 1e-12);

        let e = parse_waypoints_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n0,1,1,1\n")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 3: time 0 s is not after the previous row's 0 s"
        );
        let e = parse_waypoints_csv("theta0_deg,theta1_deg,theta2_deg\n0,0\n").unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::ColumnCount {
                line: 2,
                found: 2,
                expected: 3
            }
        );
        let e = parse_waypoints_csv("theta0_deg,theta1_deg,theta2_deg\n0,0,inf\n").unwrap_err();
        assert!(matches!(
            e,
            TrajectoryError::NonFinite {
                line: 2,
                column: 3,
                name: "theta2_deg",
                ..
            }
        ));
        let e = parse_waypoints_csv("1,2,3\n").unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::MissingHeader {
                line: 1,
                expected: WAYPOINTS_HEADER
            }
        );
    }

    #[test]
    fn polynomial_root_finder() {
        // (x − 0.2)(x − 0.5)(x − 0.9)(x + 1) = x⁴ − 0.6x³ − 0.87x² + 0.64x − 0.09 → roots in (0,1): 0.2, 0.5, 0.9
        let c = [-0.09, 0.64, -0.87, -0.6, 1.0];
        let mut r = Vec::new();
        roots_in_unit(&c, &mut r);
        assert_eq!(r.len(), 3, "{r:?}");
        for (a, b) in r.iter().zip([0.2, 0.5, 0.9]) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        // Double root at 0.5: (x − 0.5)² = x² − x + 0.25
        let mut r = Vec::new();
        roots_in_unit(&[0.25, -1.0, 1.0], &mut r);
        assert_eq!(r, vec![0.5]);
    }
}
