//! The paper's test suite (Section IV, Figs. 5–8): waist only, shoulder only, elbow only, all joints.
//! Trajectories are smooth (C2), rest-to-rest between waypoints, held between moves, and checked
//! against Ω_s and the rate and acceleration limits before they are flown.

use lsms_control::trajectory::{Blend, Limits, Trajectory, TrajectoryError, Waypoint};
use lsms_control::SafeEnvelope;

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
