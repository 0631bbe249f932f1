//! What a run flies: the [`Reference`] the runner samples, the paper's four tests ([`SuiteTest`],
//! Section IV, Figs. 5–8), and the validation's sweep of shoulder and elbow across Ω_s ([`Sweep`]).
//! Trajectories are smooth (C2), rest-to-rest between waypoints, held between moves, and checked
//! against Ω_s and the rate and acceleration limits before they are flown.

use lsms_control::trajectory::{Blend, Limits, Sample, Trajectory, TrajectoryError, Waypoint};
use lsms_control::SafeEnvelope;
use lsms_model::CraneModel;
use std::f64::consts::TAU;

/// A desired trajectory θ_d(t) as the runner samples it: a [`Trajectory`] or any other reference
/// (the validation's sweep).
pub trait Reference {
    /// First time of the reference (s).
    fn start_time(&self) -> f64;
    /// Last time of the reference (s).
    fn end_time(&self) -> f64;
    /// θ_d, θ̇_d, θ̈_d at `t`.
    fn sample(&self, t: f64) -> Sample;
}

impl Reference for Trajectory {
    fn start_time(&self) -> f64 {
        Trajectory::start_time(self)
    }
    fn end_time(&self) -> f64 {
        Trajectory::end_time(self)
    }
    fn sample(&self, t: f64) -> Sample {
        Trajectory::sample(self, t)
    }
}

/// One of the paper's four tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SuiteTest {
    /// Fig. 5: only the waist moves; shoulder and elbow hold.
    Waist,
    /// Fig. 6: only the shoulder moves, crossing θ1* down and back (cable A a→b→a).
    Shoulder,
    /// Fig. 7: only the elbow moves, six switches through cable B's a, b, c.
    Elbow,
    /// Fig. 8: all joints, visiting all six configuration pairs.
    All,
}

impl SuiteTest {
    /// The four tests in the paper's order.
    pub const ALL: [SuiteTest; 4] = [
        SuiteTest::Waist,
        SuiteTest::Shoulder,
        SuiteTest::Elbow,
        SuiteTest::All,
    ];

    /// The test's key in tables and JSON (`waist`, `shoulder`, `elbow`, `all`).
    pub fn key(self) -> &'static str {
        match self {
            SuiteTest::Waist => "waist",
            SuiteTest::Shoulder => "shoulder",
            SuiteTest::Elbow => "elbow",
            SuiteTest::All => "all",
        }
    }

    /// The test's title as in Table III.
    pub fn title(self) -> &'static str {
        match self {
            SuiteTest::Waist => "Waist only",
            SuiteTest::Shoulder => "Shoulder only",
            SuiteTest::Elbow => "Elbow only",
            SuiteTest::All => "All joints",
        }
    }

    /// Parse a test key.
    pub fn from_key(s: &str) -> Option<Self> {
        SuiteTest::ALL.into_iter().find(|t| t.key() == s)
    }

    /// Timed waypoints (t in s, angles in degrees) of the test; `scale` < 1 compresses time for the
    /// short versions run by `cargo test`.
    fn waypoints_deg(self) -> Vec<(f64, [f64; 3])> {
        match self {
            SuiteTest::Waist => vec![
                (0.0, [0.0, 0.0, 0.0]),
                (5.0, [0.0, 0.0, 0.0]),
                (30.0, [60.0, 0.0, 0.0]),
                (35.0, [60.0, 0.0, 0.0]),
                (70.0, [-60.0, 0.0, 0.0]),
                (75.0, [-60.0, 0.0, 0.0]),
                (88.0, [0.0, 0.0, 0.0]),
                (90.0, [0.0, 0.0, 0.0]),
            ],
            SuiteTest::Shoulder => vec![
                (0.0, [0.0, 0.0, 0.0]),
                (5.0, [0.0, 0.0, 0.0]),
                (45.0, [0.0, -35.0, 0.0]),
                (60.0, [0.0, -35.0, 0.0]),
                (110.0, [0.0, 30.0, 0.0]),
                (115.0, [0.0, 30.0, 0.0]),
                (145.0, [0.0, 0.0, 0.0]),
                (150.0, [0.0, 0.0, 0.0]),
            ],
            SuiteTest::Elbow => vec![
                (0.0, [0.0, 0.0, 0.0]),
                (5.0, [0.0, 0.0, 0.0]),
                (30.0, [0.0, 0.0, 42.0]),
                (35.0, [0.0, 0.0, 42.0]),
                (95.0, [0.0, 0.0, -40.0]),
                (100.0, [0.0, 0.0, -40.0]),
                (160.0, [0.0, 0.0, 42.0]),
                (165.0, [0.0, 0.0, 42.0]),
                (178.0, [0.0, 0.0, 0.0]),
                (180.0, [0.0, 0.0, 0.0]),
            ],
            SuiteTest::All => vec![
                (0.0, [0.0, 0.0, 0.0]),
                (5.0, [0.0, 0.0, 0.0]),
                (30.0, [30.0, 10.0, 42.0]),
                (35.0, [30.0, 10.0, 42.0]),
                (65.0, [-30.0, 10.0, -38.0]),
                (70.0, [-30.0, 10.0, -38.0]),
                (95.0, [-30.0, -34.0, -38.0]),
                (100.0, [-30.0, -34.0, -38.0]),
                (130.0, [20.0, -34.0, 42.0]),
                (135.0, [20.0, -34.0, 42.0]),
                (155.0, [0.0, -34.0, 0.0]),
                (160.0, [0.0, -34.0, 0.0]),
                (178.0, [0.0, 0.0, 0.0]),
                (180.0, [0.0, 0.0, 0.0]),
            ],
        }
    }

    /// The test's trajectory, time-compressed by `time_scale` (1 = the full test), checked against Ω_s
    /// and the limits. A compressed version (the short tests of `cargo test`) is checked against limits
    /// relaxed in proportion (rates / scale, accelerations / scale²): it is the same path, faster.
    pub fn trajectory(
        self,
        time_scale: f64,
        envelope: &SafeEnvelope,
        limits: &Limits,
    ) -> Result<Trajectory, TrajectoryError> {
        let w: Vec<Waypoint> = self
            .waypoints_deg()
            .into_iter()
            .map(|(t, d)| Waypoint {
                t: t * time_scale,
                theta: d.map(f64::to_radians),
            })
            .collect();
        let traj = Trajectory::through_waypoints(&w, Blend::Stop)?;
        let relaxed = Limits {
            rate_max: limits.rate_max.map(|r| r / time_scale),
            accel_max: limits.accel_max.map(|a| a / (time_scale * time_scale)),
        };
        traj.check(envelope, &relaxed)?;
        Ok(traj)
    }
}

/// The joints whose desired rate is zero throughout a test (position hold, Section IV).
pub fn held_joints(test: SuiteTest) -> [bool; 3] {
    match test {
        SuiteTest::Waist => [false, true, true],
        SuiteTest::Shoulder => [true, false, true],
        SuiteTest::Elbow => [true, true, false],
        SuiteTest::All => [false, false, false],
    }
}

/// Cycloidal ramp from `a` to `b` over `T`: position and rate at `t` ∈ [0, T].
fn cycloid(a: f64, b: f64, period: f64, t: f64) -> (f64, f64) {
    let tau = (t / period).clamp(0.0, 1.0);
    (
        a + (b - a) * (tau - (TAU * tau).sin() / TAU),
        (b - a) / period * (1.0 - (TAU * tau).cos()),
    )
}

/// The validation's reference: shoulder and elbow together from the top of Ω_s (less the margin)
/// to the bottom and back, each leg a cycloidal ramp of duration `period`; the waist at 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sweep {
    /// Upper end (θ1, θ2) (rad).
    pub hi: [f64; 2],
    /// Lower end (θ1, θ2) (rad).
    pub lo: [f64; 2],
    /// Duration of each leg (s).
    pub period: f64,
}

impl Sweep {
    /// The sweep over the envelope of `model` at a mean joint rate of `rate_deg_s` (deg/s),
    /// `margin_deg` (deg) inside the joint limits at both ends.
    pub fn new(model: &CraneModel, rate_deg_s: f64, margin_deg: f64) -> Sweep {
        let env = model.envelope;
        let m = margin_deg.to_radians();
        let hi = [env.theta_max[1] - m, env.theta_max[2] - m];
        let lo = [env.theta_min[1] + m, env.theta_min[2] + m];
        let span = (hi[0] - lo[0]).abs().max((hi[1] - lo[1]).abs());
        Sweep {
            hi,
            lo,
            period: span.to_degrees() / rate_deg_s,
        }
    }

    /// The start pose θ = (0, θ1, θ2) at the top.
    pub fn start(&self) -> [f64; 3] {
        [0.0, self.hi[0], self.hi[1]]
    }
}

impl Reference for Sweep {
    fn start_time(&self) -> f64 {
        0.0
    }
    fn end_time(&self) -> f64 {
        2.0 * self.period
    }
    fn sample(&self, t: f64) -> Sample {
        let (down, tt) = if t < self.period {
            (true, t)
        } else {
            (false, t - self.period)
        };
        let (a1, b1, a2, b2) = if down {
            (self.hi[0], self.lo[0], self.hi[1], self.lo[1])
        } else {
            (self.lo[0], self.hi[0], self.lo[1], self.hi[1])
        };
        let (th1, w1) = cycloid(a1, b1, self.period, tt);
        let (th2, w2) = cycloid(a2, b2, self.period, tt);
        Sample {
            theta: [0.0, th1, th2],
            theta_dot: [0.0, w1, w2],
            theta_ddot: [0.0; 3],
        }
    }
}

/// The trajectory of a trajectory file's text (the CLI's `run --trajectory`, Python's
/// `fly(trajectory=...)`), checked against `crane`'s Ω_s and rate limits: joint waypoints
/// ([`lsms_control::trajectory::load`]), or task-space waypoints of K flown as straight lines
/// through the inverse kinematics ([`lsms_control::task::straight_lines`]).
pub fn trajectory_from_text(text: &str, crane: &CraneModel) -> Result<Trajectory, String> {
    if lsms_control::trajectory::is_task_csv(text) {
        let rows = lsms_control::trajectory::parse_task_csv(text).map_err(|e| e.to_string())?;
        let wps: Vec<lsms_control::task::TaskWaypoint> = rows
            .iter()
            .map(|(_, t, p)| lsms_control::task::TaskWaypoint {
                t: *t,
                p: nalgebra::Vector3::from(*p),
            })
            .collect();
        let (traj, _) =
            lsms_control::task::straight_lines(&crane.geometry.points, &crane.envelope, &wps, None)
                .map_err(|e| e.to_string())?;
        traj.check(&crane.envelope, &crane.limits)
            .map_err(|e| e.to_string())?;
        return Ok(traj);
    }
    // Its length is checked once, by the run specification (crate::spec::SpecError::TooLong).
    lsms_control::trajectory::load(text, &crane.envelope, &crane.limits).map_err(|e| e.to_string())
}
