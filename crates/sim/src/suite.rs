//! The paper's test suite (Section IV, Figs. 5–8): waist only, shoulder only, elbow only, all joints.
//! Trajectories are smooth (C2), rest-to-rest between waypoints, held between moves, and checked
//! against Ω_s and the rate and acceleration limits before they are flown.

use lsms_twin::beads::{BeadOptions, BeadTwin};
use crate::faults::{FaultSchedule, ScheduledFault};
use crate::feasibility::{check_motor_limits, MotorLimitError};
use crate::profile::{theorem_bounds, twin_options as profile_options, ProfileKind};
use crate::runner::{
    error_stats, fly_guarded, steps_per_tick, switches, AnalyticPlant, ErrorStats, LoopOptions,
    Observer, Plant, Run, RunError, Switch, TwinPlant,
};
use crate::supervisor::{Supervise, Supervisor, SupervisorConfig};
use lsms_twin::twin::{TwinError, TwinOptions};
use lsms_model::CraneModel;
use lsms_control::trajectory::{Blend, Limits, Trajectory, TrajectoryError, Waypoint};
use lsms_control::{ControlLaw, Gains, Joint, SafeEnvelope};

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

/// The scenario of a run: the payload hanging at K and the gravity the crane works in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scenario {
    /// Payload point mass at K (kg).
    pub payload_kg: f64,
    /// Gravity (m/s², +z of {G}).
    pub gravity: f64,
    /// Physics rate (Hz) of the plant (the analytic plant's RK4 step and the twin's step); `None` =
    /// the plant's default ([`PLANT_HZ`]; the bead chains keep the twin's 2 kHz).
    pub physics_hz: Option<f64>,
}

impl Default for Scenario {
    /// The L35's rating: 35 kg in lunar gravity; each plant at its default physics rate.
    fn default() -> Self {
        Scenario {
            payload_kg: 35.0,
            gravity: lsms_twin::twin::LUNAR_GRAVITY,
            physics_hz: None,
        }
    }
}

/// The cable model of the physics twin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CableKind {
    /// Massless elastic cables wrapping the pulleys ([`lsms_twin::cable`]).
    Wrap,
    /// Bead chains on Rapier joints over the pulley colliders ([`lsms_twin::beads`], experimental).
    Beads,
}

/// Which plant the controller flies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantKind {
    /// The physics twin with a cable model.
    Twin(CableKind),
    /// The analytic joint-rate model of Eq. (18)–(20) (the controller's own model of the world).
    Analytic,
}

impl PlantKind {
    /// How the plant is named in reports.
    pub fn describe(self) -> &'static str {
        match self {
            PlantKind::Twin(CableKind::Beads) => "twin (bead-chain cables)",
            PlantKind::Twin(CableKind::Wrap) => "twin (wrap cables)",
            PlantKind::Analytic => "analytic",
        }
    }
}

/// Default physics rate (Hz) of the plants the suite and `lsms run` fly: the lowest rate of the
/// study in docs/physics_rate.md (400, 800, 1200, 2000 Hz against a 16 kHz run) that keeps every
/// Table III figure of both profiles within 0.001° of the converged run: the control rate itself
/// (400 Hz: 4.9·10⁻⁵° on the hardware profile, 3.5·10⁻⁵° on the ideal one).
pub const PLANT_HZ: f64 = 400.0;

/// The plant of a profile and scenario, at rest at θ0, stepping at `scenario.physics_hz` (or the
/// plant's default).
pub fn make_plant(
    crane: &CraneModel,
    profile: ProfileKind,
    plant: PlantKind,
    scenario: &Scenario,
    theta0: [f64; 3],
) -> Result<Box<dyn Plant>, TwinError> {
    let default_hz = match plant {
        PlantKind::Twin(CableKind::Beads) => TwinOptions::default().physics_hz,
        _ => PLANT_HZ,
    };
    let hz = scenario.physics_hz.unwrap_or(default_hz);
    let opts = TwinOptions {
        payload_kg: scenario.payload_kg,
        gravity: scenario.gravity,
        physics_hz: hz,
        ..profile_options(profile, theta0)
    };
    Ok(match plant {
        PlantKind::Analytic => Box::new(AnalyticPlant::new(
            crane.analytic(),
            crane.geometry.points,
            theta0,
            1.0 / hz,
        )),
        PlantKind::Twin(CableKind::Beads) => {
            Box::new(BeadTwin::new(crane, opts, BeadOptions::default())?)
        }
        PlantKind::Twin(CableKind::Wrap) => Box::new(TwinPlant::new(crane, opts)?),
    })
}

/// Whether the plant's motors have the URDF's speed and acceleration limits (the twin on the
/// hardware profile): then a trajectory is checked in actuator space before it is flown.
pub fn motors_limited(profile: ProfileKind, plant: PlantKind) -> bool {
    profile == ProfileKind::Hardware && matches!(plant, PlantKind::Twin(_))
}

/// Options of a suite run.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteOptions {
    /// The simulation profile (plant options and the controller's ε).
    pub profile: ProfileKind,
    /// The plant.
    pub plant: PlantKind,
    /// Payload and gravity.
    pub scenario: Scenario,
    /// The tests, in order.
    pub tests: Vec<SuiteTest>,
    /// Time compression of the tests (1 = the full tests).
    pub time_scale: f64,
    /// Control rate and stop time of the loop.
    pub control: LoopOptions,
    /// Faults injected into every test (each at its time in that test's run).
    pub faults: Vec<ScheduledFault>,
    /// Whether the fault supervisor ([`crate::supervisor`]) watches above the law (it never acts on
    /// the paper's tests, which then fly bit-identically).
    pub supervise: bool,
}

impl Default for SuiteOptions {
    /// The paper's suite: hardware profile, the twin with wrap cables, 35 kg in lunar gravity, the
    /// four tests at full length, control at 400 Hz.
    fn default() -> Self {
        SuiteOptions {
            profile: ProfileKind::Hardware,
            plant: PlantKind::Twin(CableKind::Wrap),
            scenario: Scenario::default(),
            tests: SuiteTest::ALL.to_vec(),
            time_scale: 1.0,
            control: LoopOptions::default(),
            faults: Vec::new(),
            supervise: false,
        }
    }
}

/// Theorems 1–2 (Eq. 38, 41) for one test: the ultimate bounds for the profile's disturbances and
/// the controller's gains, next to the measured maxima.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TheoremCheck {
    /// Ultimate bound of |e0| (rad), Eq. (38).
    pub waist_bound: f64,
    /// Measured max |e0| (rad).
    pub waist_measured: f64,
    /// Ultimate bound of ‖(e1, e2)‖ (rad), Eq. (41).
    pub shoulder_elbow_bound: f64,
    /// Measured max ‖(e1, e2)‖ (rad).
    pub shoulder_elbow_measured: f64,
    /// Whether Theorem 1's conditions (Eq. 37) hold.
    pub theorem1_met: bool,
    /// Whether Theorem 2's conditions (Eq. 39) and gain ratio (Eq. 40) hold.
    pub theorem2_met: bool,
}

/// One test of the suite: its Table III row, position-hold errors, switch log, theorem check and
/// the full tick log.
#[derive(Debug)]
pub struct TestReport {
    /// The test.
    pub test: SuiteTest,
    /// Table III's statistics (deg), from the trajectory's start.
    pub stats: ErrorStats,
    /// Max |e| (deg) of the joints held still (position hold).
    pub hold: Vec<(Joint, f64)>,
    /// Believed and plant configuration changes.
    pub switches: Vec<Switch>,
    /// Theorems 1–2, when the control law is the paper's.
    pub theorems: Option<TheoremCheck>,
    /// The run (the log of every control tick).
    pub run: Run,
}

/// The suite's result: what was flown, and one report per test.
#[derive(Debug)]
pub struct SuiteReport {
    /// Profile.
    pub profile: ProfileKind,
    /// Plant.
    pub plant: PlantKind,
    /// Payload and gravity.
    pub scenario: Scenario,
    /// Control rate (Hz) the law actually ran at (the plant's step times the ticks' step count).
    pub control_hz: f64,
    /// Physics rate (Hz) of the plant.
    pub physics_hz: f64,
    /// The law's gains, when it is the paper's law.
    pub gains: Option<Gains>,
    /// The tests in the order flown.
    pub tests: Vec<TestReport>,
}

/// Why a suite stopped.
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    /// A test's trajectory was refused (Ω_s or the limits).
    #[error("{test}: {source}", test = .test.key())]
    Trajectory {
        /// The test.
        test: SuiteTest,
        /// Why.
        source: TrajectoryError,
    },
    /// The plant could not be built.
    #[error(transparent)]
    Plant(#[from] TwinError),
    /// A run stopped on the plant's error.
    #[error("{test}: {source}", test = .test.key())]
    Run {
        /// The test.
        test: SuiteTest,
        /// The error.
        source: RunError,
    },
    /// A test's trajectory needs more than the motors can give (hardware profile on the twin).
    #[error("{test}: the motors cannot fly this trajectory: {source}", test = .test.key())]
    MotorLimits {
        /// The test.
        test: SuiteTest,
        /// Which motor, when, and the figures.
        source: MotorLimitError,
    },
    /// An observer hook (recording, figures, files) failed.
    #[error("{0}")]
    Hook(String),
}

/// What the caller attaches to a suite: an observer per test (progress, recording) and what to do
/// when a test ends or is refused (write files, finish a recording).
pub trait SuiteHooks {
    /// Before test `test` (of `t_end` simulated seconds) is flown.
    fn begin(&mut self, _test: SuiteTest, _t_end: f64) -> Result<(), String> {
        Ok(())
    }
    /// The observer of the current test's run.
    fn observer(&mut self) -> &mut dyn Observer;
    /// After the test's run ended (also when it stopped on an error, before that error is
    /// returned).
    fn end(&mut self, _test: SuiteTest, _run: &Run) -> Result<(), String> {
        Ok(())
    }
    /// When the test's trajectory was refused.
    fn refused(&mut self, _test: SuiteTest, _error: &TrajectoryError) -> Result<(), String> {
        Ok(())
    }
}

/// No hooks: the suite runs silently.
#[derive(Default)]
pub struct NoHooks(());

impl SuiteHooks for NoHooks {
    fn observer(&mut self) -> &mut dyn Observer {
        &mut self.0
    }
}

/// Fly the paper's suite (Section IV) with `law` on the plant of `opts`: Table III rows, position-
/// hold errors, switch logs and the bounds of Theorems 1–2 (from the law's own gains).
pub fn run_suite(
    crane: &CraneModel,
    opts: &SuiteOptions,
    law: &mut dyn ControlLaw,
    hooks: &mut dyn SuiteHooks,
) -> Result<SuiteReport, SuiteError> {
    let mut tests = Vec::with_capacity(opts.tests.len());
    let mut control_hz = opts.control.control_hz;
    let mut physics_hz = f64::NAN;
    for &test in &opts.tests {
        let traj = match test.trajectory(opts.time_scale, &crane.envelope, &crane.limits) {
            Ok(t) => t,
            Err(source) => {
                hooks.refused(test, &source).map_err(SuiteError::Hook)?;
                return Err(SuiteError::Trajectory { test, source });
            }
        };
        if motors_limited(opts.profile, opts.plant) {
            // The feedforward through the cable geometry the law believes in (gains do not enter
            // it: the check evaluates the law on the desired path, at zero error).
            let ctl = lsms_control::Controller {
                model: *law.model(),
                gains: Gains::PAPER,
                cables: law.cables(),
            };
            check_motor_limits(crane, &ctl, &traj)
                .map_err(|source| SuiteError::MotorLimits { test, source })?;
        }
        let mut plant = make_plant(
            crane,
            opts.profile,
            opts.plant,
            &opts.scenario,
            traj.sample(traj.start_time()).theta,
        )?;
        control_hz =
            1.0 / (steps_per_tick(opts.control.control_hz, plant.dt()) as f64 * plant.dt());
        physics_hz = 1.0 / plant.dt();
        hooks
            .begin(test, traj.end_time())
            .map_err(SuiteError::Hook)?;
        let mut faults = FaultSchedule::new(opts.faults.clone());
        let mut supervisor = opts.supervise.then(|| {
            Supervisor::new(SupervisorConfig::for_profile(
                crane,
                *law.model(),
                opts.profile,
                control_hz,
            ))
        });
        let run = fly_guarded(
            plant.as_mut(),
            law,
            &traj,
            &opts.control,
            hooks.observer(),
            &mut faults,
            supervisor.as_mut().map(|s| s as &mut dyn Supervise),
        );
        hooks.end(test, &run).map_err(SuiteError::Hook)?;
        let mut report = test_report(crane, opts.profile, law, test, &traj, run);
        if let Some(source) = report.run.error.take() {
            return Err(SuiteError::Run { test, source });
        }
        tests.push(report);
    }
    Ok(SuiteReport {
        profile: opts.profile,
        plant: opts.plant,
        scenario: opts.scenario,
        control_hz,
        physics_hz,
        gains: law.gains(),
        tests,
    })
}

/// The report of one flown test.
fn test_report(
    crane: &CraneModel,
    profile: ProfileKind,
    law: &dyn ControlLaw,
    test: SuiteTest,
    traj: &Trajectory,
    run: Run,
) -> TestReport {
    let stats = error_stats(&run.ticks, traj.start_time());
    let held = held_joints(test);
    let hold = Joint::ALL
        .into_iter()
        .filter(|j| held[j.index()])
        .map(|j| (j, stats.max_deg[j.index()]))
        .collect();
    let theorems = law.gains().map(|gains| {
        let theta_d_bar = run
            .ticks
            .iter()
            .map(|t| t.theta_d_dot[1].hypot(t.theta_d_dot[2]))
            .fold(0.0, f64::max);
        let ctl = lsms_control::Controller {
            model: *law.model(),
            gains,
            cables: law.cables(),
        };
        let (t1, t2) = theorem_bounds(crane, &ctl, profile, theta_d_bar);
        TheoremCheck {
            waist_bound: t1.ultimate_bound,
            waist_measured: run.ticks.iter().map(|t| t.e[0].abs()).fold(0.0, f64::max),
            shoulder_elbow_bound: t2.ultimate_bound,
            shoulder_elbow_measured: run
                .ticks
                .iter()
                .map(|t| t.e[1].hypot(t.e[2]))
                .fold(0.0, f64::max),
            theorem1_met: t1.conditions_met,
            theorem2_met: t2.conditions_met && t2.gain_ratio_ok,
        }
    });
    TestReport {
        test,
        stats,
        hold,
        switches: switches(&run.ticks),
        theorems,
        run,
    }
}
