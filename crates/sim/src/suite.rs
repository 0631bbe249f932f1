//! The paper's test suite (Section IV, Figs. 5–8): waist only, shoulder only, elbow only, all joints.
//! Trajectories are smooth (C2), rest-to-rest between waypoints, held between moves, and checked
//! against Ω_s and the rate and acceleration limits before they are flown.

use crate::estimation::EstimationSpec;
use crate::faults::{FaultSchedule, ScheduledFault};
use crate::feasibility::MotorLimitError;
use crate::profile::{theorem_bounds, ProfileKind};
use crate::reference::{held_joints, SuiteTest};
use crate::runner::{
    error_stats, switches, ErrorStats, LoopOptions, Observer, Run, RunError, Switch,
};
use crate::spec::{Belief, CableKind, PlantKind, ReferenceSpec, RunSpec, Scenario, SpecError};
use lsms_control::trajectory::TrajectoryError;
use lsms_control::{ControlLaw, Gains, Joint};
use lsms_model::CraneModel;
use lsms_twin::TwinError;
use std::sync::Arc;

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
    /// The estimator the law acts through and the encoders' timing.
    pub estimation: EstimationSpec,
    /// Fly every test even when the stability analysis finds its loop unstable.
    pub force: bool,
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
            estimation: EstimationSpec::default(),
            force: false,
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
    /// The estimator the law acted through.
    pub estimation: EstimationSpec,
    /// The law and its parameters ([`ControlLaw::describe`]).
    pub law: String,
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
    /// A test's run specification was refused (its faults, its length).
    #[error("{test}: {source}", test = .test.key())]
    Spec {
        /// The test.
        test: SuiteTest,
        /// Why.
        source: SpecError,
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
/// hold errors, switch logs and the bounds of Theorems 1–2 (from the law's own gains). Each test is
/// one [`RunSpec`] believing what `law` believes; every fault's time is checked against every test's
/// run before the first test is flown.
pub fn run_suite(
    crane: &CraneModel,
    opts: &SuiteOptions,
    law: &mut dyn ControlLaw,
    hooks: &mut dyn SuiteHooks,
) -> Result<SuiteReport, SuiteError> {
    let belief = Belief::of_law(law, opts.profile);
    let shared = Arc::new(crane.clone());
    for &test in &opts.tests {
        if let Ok(traj) = test.trajectory(opts.time_scale, &crane.envelope, &crane.limits) {
            let (t0, t_end) = (traj.start_time(), traj.end_time());
            FaultSchedule::new(opts.faults.clone())
                .check_within(t0, t_end)
                .map_err(|fault| SuiteError::Spec {
                    test,
                    source: SpecError::FaultTime { fault, t0, t_end },
                })?;
        }
    }
    let mut tests = Vec::with_capacity(opts.tests.len());
    let mut control_hz = opts.control.control_hz;
    let mut physics_hz = f64::NAN;
    for &test in &opts.tests {
        let reference = ReferenceSpec::Test {
            test,
            time_scale: opts.time_scale,
        };
        let spec = RunSpec::builder(Arc::clone(&shared), reference)
            .belief(belief.clone())
            .profile(opts.profile)
            .plant(opts.plant)
            .scenario(opts.scenario)
            .supervise(opts.supervise)
            .faults(opts.faults.clone())
            .control(opts.control)
            .estimation(opts.estimation)
            // The check below analyses the law that flies, not the specification's own.
            .force(true)
            .build()
            .and_then(|s| {
                if !opts.force {
                    s.refuse_unstable(&*law)?;
                }
                Ok(s)
            });
        let spec = match spec {
            Ok(s) => s,
            Err(SpecError::Trajectory(source)) => {
                hooks.refused(test, &source).map_err(SuiteError::Hook)?;
                return Err(SuiteError::Trajectory { test, source });
            }
            Err(SpecError::MotorLimits(source)) => {
                return Err(SuiteError::MotorLimits { test, source })
            }
            Err(source) => return Err(SuiteError::Spec { test, source }),
        };
        let mut assembly = spec.assemble(law.model())?;
        control_hz = assembly.control_hz;
        physics_hz = assembly.physics_hz;
        let path = spec.path();
        hooks
            .begin(test, path.end_time())
            .map_err(SuiteError::Hook)?;
        let run = assembly.fly(law, path, hooks.observer());
        hooks.end(test, &run).map_err(SuiteError::Hook)?;
        let mut report = test_report(crane, opts.profile, law, test, path.start_time(), run);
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
        estimation: opts.estimation,
        law: law.describe(),
        tests,
    })
}

/// The report of one flown test.
fn test_report(
    crane: &CraneModel,
    profile: ProfileKind,
    law: &dyn ControlLaw,
    test: SuiteTest,
    t0: f64,
    run: Run,
) -> TestReport {
    let stats = error_stats(&run.ticks, t0);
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
