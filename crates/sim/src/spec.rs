//! [`RunSpec`]: everything that says how one run is flown (the plant's crane, the law's belief, the
//! profile, the scenario, the reference, the supervisor, the faults and the seed), checked once when
//! it is built against the documented ranges. [`RunSpec::assemble`] is the one place where a plant,
//! a supervisor and a fault schedule are put together for a law; the suite, the command line and
//! the Monte Carlo studies all fly their runs through it.

use crate::estimation::{Estimation, EstimationSpec, SensorTiming};
use crate::faults::{FaultSchedule, ScheduledFault};
use crate::feasibility::{check_motor_limits, MotorLimitError};
use crate::profile::{twin_options, ProfileKind};
use crate::reference::Reference;
use crate::reference::SuiteTest;
use crate::reference::Sweep;
use crate::runner::{
    fly_loop, max_duration, steps_per_tick, AnalyticPlant, LoopOptions, Observer, Plant, Run,
    TwinPlant, MAX_TICKS,
};
use crate::sensing::Sensing;
use crate::stability;
use crate::supervisor::{Supervise, Supervisor, SupervisorConfig};
use lsms_control::trajectory::Sample;
use lsms_control::trajectory::{Trajectory, TrajectoryError};
use lsms_control::{short_num, AnalyticModel, Cables, ControlLaw, Controller, Gains, Linearizable};
use lsms_model::belief::{nominal_controller, CableGeometry};
use lsms_model::stability::{LoopParams, StabilityError, StabilityReport};
use lsms_model::{CraneModel, ModelError};
use lsms_twin::beads::{BeadOptions, BeadTwin};
use lsms_twin::twin::hook::Terrain;
use lsms_twin::twin::LUNAR_GRAVITY;
use lsms_twin::{MotorModel, TwinError, TwinOptions};
use std::sync::Arc;

/// Largest payload at K (kg) a run takes.
pub const MAX_PAYLOAD_KG: f64 = 1000.0;
/// Largest gravity (m/s²) a run takes.
pub const MAX_GRAVITY: f64 = 30.0;
/// Lowest physics rate (Hz) of a dynamic run: the control rate.
pub const MIN_PHYSICS_HZ: f64 = 400.0;
/// Highest physics rate (Hz) of a dynamic run.
pub const MAX_PHYSICS_HZ: f64 = 100_000.0;
/// Longest memory τ (s) of an estimator ([`crate::estimation::EstimationSpec::memory_s`]).
pub const MAX_FILTER_MEMORY_S: f64 = 1000.0;
/// Smallest time compression of a suite test (the waist test in 0.15 s).
pub const MIN_TIME_SCALE: f64 = 1e-3;

/// Default physics rate (Hz) of the plants the suite and `lsms run` fly: the lowest rate of the
/// study in docs/physics_rate.md (400, 800, 1200, 2000 Hz against a 16 kHz run) that keeps every
/// Table III figure of both profiles within 0.001° of the converged run: the control rate itself
/// (400 Hz: 4.9·10⁻⁵° on the hardware profile, 3.5·10⁻⁵° on the ideal one).
pub const PLANT_HZ: f64 = 400.0;

/// Why a run specification was refused: the value and the range it left, or the check it failed.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The payload is outside [0, [`MAX_PAYLOAD_KG`]] kg.
    #[error("payload {0} kg must be a mass in [0, {MAX_PAYLOAD_KG}] kg")]
    Payload(f64),
    /// The gravity is outside [0, [`MAX_GRAVITY`]] m/s².
    #[error("gravity {0} m/s² must be in [0, {MAX_GRAVITY}] m/s²")]
    Gravity(f64),
    /// The physics rate is outside [[`MIN_PHYSICS_HZ`], [`MAX_PHYSICS_HZ`]] Hz.
    #[error("physics rate {0} Hz must be in [{MIN_PHYSICS_HZ}, {MAX_PHYSICS_HZ}] Hz")]
    PhysicsHz(f64),
    /// The time compression of a suite test is outside [[`MIN_TIME_SCALE`], 1].
    #[error("time scale {0} must be in [{MIN_TIME_SCALE}, 1]")]
    TimeScale(f64),
    /// The reference's trajectory was refused (Ω_s or the limits).
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// The reference lasts longer than a run may log.
    #[error(
        "the trajectory lasts {} s (t = {} to {} s); a run may last at most {max_s:.0} s ({MAX_TICKS} control ticks)",
        short_num(*duration_s),
        short_num(*start_s),
        short_num(*end_s)
    )]
    TooLong {
        /// Its duration (s).
        duration_s: f64,
        /// Its first time (s).
        start_s: f64,
        /// Its last time (s).
        end_s: f64,
        /// The longest run at the control rate (s).
        max_s: f64,
    },
    /// The motors cannot fly the reference (hardware profile on the twin).
    #[error("the motors cannot fly this trajectory: {0}")]
    MotorLimits(#[from] MotorLimitError),
    /// A fault strikes outside the run.
    #[error("fault {fault}: t = {} s is outside the run [{t0}, {t_end}] s", .fault.t)]
    FaultTime {
        /// The fault.
        fault: ScheduledFault,
        /// The run's start (s).
        t0: f64,
        /// The run's end (s).
        t_end: f64,
    },
    /// Faults are injected only into the twin with wrap cables.
    #[error(
        "fault {0}: faults are injected in the twin with wrap cables (--plant twin --cable wrap)"
    )]
    FaultPlant(ScheduledFault),
    /// The belief's model could not be built.
    #[error("the controller's model: {0}")]
    Belief(#[from] ModelError),
    /// The linearized sampled closed loop is unstable at poses of the reference
    /// ([`RunSpec::stability_check`]).
    #[error(
        "the closed loop is unstable at {unstable} of {poses} poses along the reference: at θ = ({:.2}°, {:.2}°, {:.2}°) a mode of {frequency_hz:.2} Hz grows at {growth_per_s:.3} /s (the cable mode there: {cable_mode_hz:.2} Hz, ζ = {cable_mode_zeta:.3}); the law's command (the gains, and an augmentation's output with them) would need a cut to {gain_margin:.2}× (lsms stability; --force flies it anyway)",
        theta_deg[0], theta_deg[1], theta_deg[2]
    )]
    Unstable {
        /// The worst pose (deg).
        theta_deg: [f64; 3],
        /// Growth rate of its dominant mode (1/s).
        growth_per_s: f64,
        /// Frequency of its dominant mode (Hz).
        frequency_hz: f64,
        /// The least damped cable mode's frequency there (Hz).
        cable_mode_hz: f64,
        /// Its damping ratio.
        cable_mode_zeta: f64,
        /// Poses found unstable.
        unstable: usize,
        /// Poses analysed.
        poses: usize,
        /// The factor on the gains that would make the worst pose stable.
        gain_margin: f64,
    },
    /// The filters' memory is outside (0, [`MAX_FILTER_MEMORY_S`]] s.
    #[error("filter memory {0} s must be in (0, {MAX_FILTER_MEMORY_S}] s")]
    FilterMemory(f64),
    /// The encoders' sample rate is not positive or above the control rate.
    #[error("encoder rate {hz} Hz must be > 0 and at most the control rate {control_hz} Hz")]
    EncoderRate {
        /// The rate asked for (Hz).
        hz: f64,
        /// The control rate (Hz).
        control_hz: f64,
    },
    /// The encoders' latency is negative or not shorter than the run.
    #[error("encoder latency {latency_s} s must be ≥ 0 and shorter than the run ({duration_s} s)")]
    Latency {
        /// The latency asked for (s).
        latency_s: f64,
        /// The run's duration (s).
        duration_s: f64,
    },
}

/// The scenario of a run: the payload hanging at K, the gravity the crane works in, the physics
/// rate of the plant, and the pads a hooked payload rests on (a mission's). Built only by
/// [`Scenario::new`], which checks every value ([`Terrain::new`] checks the pads).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scenario {
    payload_kg: f64,
    gravity: f64,
    physics_hz: Option<f64>,
    terrain: Terrain,
}

impl Scenario {
    /// A scenario of `payload_kg` at K in `gravity` (m/s², +z of {G}) with the plant stepping at
    /// `physics_hz` (`None` = the plant's default: [`PLANT_HZ`], the bead chains' 2 kHz), each value
    /// checked against its range (a −0 is taken as 0).
    pub fn new(payload_kg: f64, gravity: f64, physics_hz: Option<f64>) -> Result<Self, SpecError> {
        if !(payload_kg.is_finite() && (0.0..=MAX_PAYLOAD_KG).contains(&payload_kg)) {
            return Err(SpecError::Payload(payload_kg));
        }
        if !(gravity.is_finite() && (0.0..=MAX_GRAVITY).contains(&gravity)) {
            return Err(SpecError::Gravity(gravity));
        }
        if let Some(hz) = physics_hz {
            if !(MIN_PHYSICS_HZ..=MAX_PHYSICS_HZ).contains(&hz) {
                return Err(SpecError::PhysicsHz(hz));
            }
        }
        Ok(Scenario {
            payload_kg: payload_kg + 0.0,
            gravity: gravity + 0.0,
            physics_hz,
            terrain: Terrain::default(),
        })
    }

    /// The same scenario with the pads of `terrain` around the crane.
    pub fn with_terrain(self, terrain: Terrain) -> Self {
        Scenario { terrain, ..self }
    }

    /// The pads around the crane (none unless [`Scenario::with_terrain`]).
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Payload point mass at K (kg).
    pub fn payload_kg(&self) -> f64 {
        self.payload_kg
    }

    /// Gravity (m/s², +z of {G}).
    pub fn gravity(&self) -> f64 {
        self.gravity
    }

    /// Physics rate (Hz) asked for; `None` = the plant's default.
    pub fn physics_hz(&self) -> Option<f64> {
        self.physics_hz
    }
}

impl Default for Scenario {
    /// The L35's rating: 35 kg in lunar gravity; each plant at its default physics rate.
    fn default() -> Self {
        Scenario {
            payload_kg: 35.0,
            gravity: LUNAR_GRAVITY,
            physics_hz: None,
            terrain: Terrain::default(),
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

/// Which plant the law flies.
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

/// Whether the plant's motors have the URDF's speed and acceleration limits (the twin on the
/// hardware profile): then a trajectory is checked in actuator space before it is flown.
pub fn motors_limited(profile: ProfileKind, plant: PlantKind) -> bool {
    profile == ProfileKind::Hardware && matches!(plant, PlantKind::Twin(_))
}

/// What the law believes: the nominal model of a crane (its URDF's geometry perturbed by the
/// tolerance ε of Assumption 4) with point pulleys or its sheaves, and the paper's law (Eq. 23, 24,
/// 27) on that model.
#[derive(Clone, Debug)]
pub struct Belief {
    cables: CableGeometry,
    epsilon: f64,
    controller: Controller,
}

impl Belief {
    /// The belief in `crane` with tolerance `epsilon` and cable model `cables`, with the paper's law
    /// at `gains`.
    pub fn new(
        crane: &CraneModel,
        epsilon: f64,
        cables: CableGeometry,
        gains: Gains,
    ) -> Result<Belief, ModelError> {
        Ok(Belief {
            cables,
            epsilon,
            controller: nominal_controller(crane, epsilon, cables, gains)?,
        })
    }

    /// The belief of a profile in `crane`: exact on the ideal profile, ε = `HARDWARE_EPSILON` on the
    /// hardware one ([`ProfileKind::epsilon`]); the paper's gains (Eq. 53).
    pub fn of_profile(
        crane: &CraneModel,
        profile: ProfileKind,
        cables: CableGeometry,
    ) -> Result<Belief, ModelError> {
        Belief::new(crane, profile.epsilon(), cables, Gains::PAPER)
    }

    /// The belief `law` carries (its own model and cable geometry; the paper's gains where it has
    /// none), with the tolerance ε of `profile`.
    pub fn of_law(law: &dyn ControlLaw, profile: ProfileKind) -> Belief {
        let controller = Controller {
            model: *law.model(),
            gains: law.gains().unwrap_or(Gains::PAPER),
            cables: law.cables(),
        };
        Belief {
            cables: cables_of(&controller),
            epsilon: profile.epsilon(),
            controller,
        }
    }

    /// The same belief with the law's gains `gains` (`--gains auto`).
    pub fn with_gains(&self, gains: Gains) -> Belief {
        let mut b = self.clone();
        b.controller.gains = gains;
        b
    }

    /// The paper's law on this belief.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The cable model believed in.
    pub fn cables(&self) -> CableGeometry {
        self.cables
    }

    /// The tolerance ε of Assumption 4 between the believed and the nominal crane.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }
}

/// Which control law flies a run: the paper's (Eq. 23, 24, 27) or one of its augmentations of
/// `lsms_control` (L1 adaptive, nonlinear integral), each with its documented default parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LawKind {
    /// The paper's law ([`Controller`]).
    #[default]
    Paper,
    /// The paper's law with an L1 adaptive augmentation ([`lsms_control::L1Augmented`]).
    L1,
    /// The paper's law with a nonlinear integral term ([`lsms_control::IntegralAugmented`]).
    Integral,
}

impl LawKind {
    /// Every law, in the order reports list them.
    pub const ALL: [LawKind; 3] = [LawKind::Paper, LawKind::L1, LawKind::Integral];

    /// Its name on the command line.
    pub fn key(self) -> &'static str {
        match self {
            LawKind::Paper => "paper",
            LawKind::L1 => "l1",
            LawKind::Integral => "integral",
        }
    }
}

/// A run's control law with its parameters: the kind, and the tuning of the augmentations
/// (`lsms_control::L1Params`, `IntegralParams`; their motor limits are the plant's, set when the
/// law is built). It reads `paper`, `l1`, `integral`, or a kind with parameters:
/// `l1:cutoff_hz=0.3`, `l1:a_s=5,cutoff_hz=0.05,order=2`, `integral:ki_ratio=0.25,authority=0.1`, each
/// checked by the augmentation's own rules.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawSpec {
    /// The law.
    pub kind: LawKind,
    /// The L1 augmentation's parameters (used when `kind` is [`LawKind::L1`]).
    pub l1: lsms_control::L1Params,
    /// The integral term's parameters (used when `kind` is [`LawKind::Integral`]).
    pub integral: lsms_control::IntegralParams,
}

impl From<LawKind> for LawSpec {
    fn from(kind: LawKind) -> Self {
        LawSpec {
            kind,
            l1: lsms_control::L1Params::default(),
            integral: lsms_control::IntegralParams::default(),
        }
    }
}

impl Default for LawSpec {
    fn default() -> Self {
        LawKind::default().into()
    }
}

impl LawSpec {
    /// The law on the belief's controller `ctl`, respecting `motor_limits` (rad/s; None:
    /// unlimited motors).
    pub fn build(
        &self,
        ctl: Controller,
        motor_limits: Option<[f64; 3]>,
    ) -> Box<dyn ControlLaw + Send> {
        match self.kind {
            LawKind::Paper => Box::new(ctl),
            LawKind::L1 => Box::new(
                lsms_control::L1Augmented::new(
                    ctl,
                    lsms_control::L1Params {
                        motor_limits,
                        ..self.l1
                    },
                )
                .expect("the L1 parameters were checked when read, the motor limits are the URDF's"),
            ),
            LawKind::Integral => Box::new(
                lsms_control::IntegralAugmented::new(
                    ctl,
                    lsms_control::IntegralParams {
                        motor_limits,
                        ..self.integral
                    },
                )
                .expect(
                    "the integral parameters were checked when read, the motor limits are the URDF's",
                ),
            ),
        }
    }
}

impl std::str::FromStr for LawSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, params) = match s.split_once(':') {
            Some((n, p)) => (n, Some(p)),
            None => (s, None),
        };
        let mut out = LawSpec::from(name.parse::<LawKind>()?);
        let Some(params) = params else {
            return Ok(out);
        };
        let keys: &[&str] = match out.kind {
            LawKind::Paper => &[],
            LawKind::L1 => &["a_s", "cutoff_hz", "order"],
            LawKind::Integral => &["ki_ratio", "authority"],
        };
        for item in params.split(',') {
            let (key, value) = item.split_once('=').ok_or_else(|| {
                format!(
                    "law parameter {:?}: expected KEY=VALUE",
                    lsms_control::quote_input(item)
                )
            })?;
            if !keys.contains(&key) {
                let expected = if keys.is_empty() {
                    "none".to_string()
                } else {
                    keys.join(", ")
                };
                return Err(format!(
                    "law {}: unknown parameter {:?} (expected {expected})",
                    out.kind.key(),
                    lsms_control::quote_input(key),
                ));
            }
            let v: f64 = value.parse().map_err(|_| {
                format!(
                    "law parameter {key} = {:?}: not a number",
                    lsms_control::quote_input(value)
                )
            })?;
            match key {
                "a_s" => out.l1.a_s = v,
                "cutoff_hz" => out.l1.cutoff_hz = v,
                "order" => {
                    out.l1.order = if v == 1.0 {
                        1
                    } else if v == 2.0 {
                        2
                    } else {
                        return Err(format!("L1 parameter order = {value} is not 1 or 2"));
                    }
                }
                "ki_ratio" => out.integral.ki_ratio = v,
                _ => out.integral.authority = v,
            }
        }
        out.l1.check().map_err(|e| e.to_string())?;
        out.integral.check().map_err(|e| e.to_string())?;
        Ok(out)
    }
}

impl std::str::FromStr for LawKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        LawKind::ALL
            .into_iter()
            .find(|k| k.key() == s)
            .ok_or_else(|| {
                format!(
                    "unknown law {:?} (expected paper, l1 or integral)",
                    lsms_control::quote_input(s)
                )
            })
    }
}

/// What a run flies.
#[derive(Clone, Debug)]
pub enum ReferenceSpec {
    /// One of the paper's tests (Section IV), time-compressed by `time_scale` (1 = the full test).
    Test {
        /// The test.
        test: SuiteTest,
        /// Time compression, in [[`MIN_TIME_SCALE`], 1].
        time_scale: f64,
    },
    /// A trajectory (read from a file, or built by the caller), with its name for reports.
    Trajectory {
        /// Its name in reports.
        name: String,
        /// The trajectory, already checked against Ω_s and the limits.
        trajectory: Arc<Trajectory>,
    },
    /// The validation's sweep of shoulder and elbow across Ω_s ([`crate::reference::Sweep`]).
    Sweep(Sweep),
}

/// The reference of a built specification: a checked trajectory, or the validation's sweep.
#[derive(Clone, Debug)]
enum Path {
    Trajectory(Arc<Trajectory>),
    Sweep(Sweep),
}

impl Reference for Path {
    fn start_time(&self) -> f64 {
        match self {
            Path::Trajectory(t) => t.start_time(),
            Path::Sweep(s) => s.start_time(),
        }
    }
    fn end_time(&self) -> f64 {
        match self {
            Path::Trajectory(t) => t.end_time(),
            Path::Sweep(s) => s.end_time(),
        }
    }
    fn sample(&self, t: f64) -> Sample {
        match self {
            Path::Trajectory(tr) => tr.sample(t),
            Path::Sweep(s) => s.sample(t),
        }
    }
}

/// Changes to the profile's plant: a study's dispersed motors and initial offset, the validation's
/// pulley radii and cable stiffness. `Default` changes nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantOverrides {
    /// The motors instead of the profile's.
    pub motors: Option<MotorModel>,
    /// Offset (rad) of the plant's start from the reference's first pose.
    pub initial_offset: Option<[f64; 3]>,
    /// The pulley radius override instead of the profile's (`Some(None)`: the URDF's radii).
    pub pulley_radius: Option<Option<f64>>,
    /// The multiplier of the URDF's EA instead of the profile's.
    pub ea_scale: Option<f64>,
    /// The multiplier of the URDF's cable damping instead of the profile's.
    pub damping_scale: Option<f64>,
}

/// What a run produces besides its report: the tick log ([`Run::ticks`]) and the loads on the
/// structure at every step (`lsms_twin::twin::loads`, read from the plant by an observer). The
/// default keeps the tick log and computes no loads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunOutputs {
    /// Keep every control tick in [`Run::ticks`] (a study's rows and a mission's legs reduce the
    /// ticks as they come and leave it empty).
    pub tick_log: bool,
    /// Compute the loads on the structure at every step.
    pub structure_loads: bool,
}

impl Default for RunOutputs {
    fn default() -> Self {
        RunOutputs {
            tick_log: true,
            structure_loads: false,
        }
    }
}

/// Everything about one run, checked when built ([`RunSpecBuilder::build`]): the plant's crane, the
/// belief, the profile, the plant, the scenario, the reference, the supervisor, the faults, the seed
/// and the control options.
#[derive(Clone, Debug)]
pub struct RunSpec {
    crane: Arc<CraneModel>,
    belief: Belief,
    profile: ProfileKind,
    plant: PlantKind,
    scenario: Scenario,
    reference: ReferenceSpec,
    path: Path,
    supervise: bool,
    overload_guard: bool,
    faults: Vec<ScheduledFault>,
    seed: u64,
    control: LoopOptions,
    overrides: PlantOverrides,
    outputs: RunOutputs,
    estimation: EstimationSpec,
    law: LawSpec,
}

/// Builds a [`RunSpec`]; every setting has the paper's default: the hardware profile, the twin with
/// wrap cables, the default scenario, the profile's point-pulley belief in the plant's crane, no
/// supervisor, no faults, seed 0, control at 400 Hz.
#[derive(Clone, Debug)]
pub struct RunSpecBuilder {
    crane: Arc<CraneModel>,
    reference: ReferenceSpec,
    belief: Option<Belief>,
    profile: ProfileKind,
    plant: PlantKind,
    scenario: Scenario,
    supervise: bool,
    overload_guard: bool,
    faults: Vec<ScheduledFault>,
    seed: u64,
    control: LoopOptions,
    overrides: PlantOverrides,
    outputs: RunOutputs,
    estimation: EstimationSpec,
    law: LawSpec,
    check_motors: bool,
    check_stability: bool,
}

impl RunSpecBuilder {
    /// The belief of the law (default: [`Belief::of_profile`] in the plant's crane, point pulleys).
    pub fn belief(mut self, belief: Belief) -> Self {
        self.belief = Some(belief);
        self
    }
    /// The profile.
    pub fn profile(mut self, profile: ProfileKind) -> Self {
        self.profile = profile;
        self
    }
    /// The plant.
    pub fn plant(mut self, plant: PlantKind) -> Self {
        self.plant = plant;
        self
    }
    /// Payload, gravity and physics rate.
    pub fn scenario(mut self, scenario: Scenario) -> Self {
        self.scenario = scenario;
        self
    }
    /// Whether the fault supervisor ([`crate::supervisor`]) watches above the law.
    pub fn supervise(mut self, on: bool) -> Self {
        self.supervise = on;
        self
    }
    /// Whether the supervisor also guards the crane's rated load from its payload estimate
    /// ([`Supervisor::with_overload_guard`]; a crane that declares none is not guarded).
    pub fn overload_guard(mut self, on: bool) -> Self {
        self.overload_guard = on;
        self
    }
    /// Faults injected into the twin, each at its time of the run.
    pub fn faults(mut self, faults: Vec<ScheduledFault>) -> Self {
        self.faults = faults;
        self
    }
    /// Seed of the twin's sensor noise and motor speed-error phases.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Control rate and stop time.
    pub fn control(mut self, control: LoopOptions) -> Self {
        self.control = control;
        self
    }
    /// Changes to the profile's plant.
    /// What the run produces besides its report (default: the tick log, no structure loads).
    pub fn outputs(mut self, outputs: RunOutputs) -> Self {
        self.outputs = outputs;
        self
    }
    pub fn overrides(mut self, overrides: PlantOverrides) -> Self {
        self.overrides = overrides;
        self
    }
    /// The estimator the law acts through and the encoders' timing (default: none, every tick).
    pub fn estimation(mut self, estimation: EstimationSpec) -> Self {
        self.estimation = estimation;
        self
    }
    /// The control law on the belief, with its parameters (default: the paper's).
    pub fn law(mut self, law: impl Into<LawSpec>) -> Self {
        self.law = law.into();
        self
    }
    /// Fly even a loop that the stability analysis finds unstable ([`RunSpec::stability_check`];
    /// default: refuse it).
    pub fn force(mut self, on: bool) -> Self {
        self.check_stability = !on;
        self
    }
    /// Skip the actuator-space check of the reference: for runs of a study whose nominal crane, with
    /// the same motor limits and belief, was checked once ([`RunSpec::disperse`]).
    fn motor_check(mut self, on: bool) -> Self {
        self.check_motors = on;
        self
    }

    /// Check everything and build the specification: the reference's trajectory (a suite test is
    /// built and checked against Ω_s and the limits here), its length against [`MAX_TICKS`], the
    /// faults' times and plant, and on the hardware twin the motors' speed and acceleration along it.
    pub fn build(self) -> Result<RunSpec, SpecError> {
        let crane = self.crane;
        let path = match &self.reference {
            ReferenceSpec::Test { test, time_scale } => {
                let s = *time_scale;
                if !(s.is_finite() && (MIN_TIME_SCALE..=1.0).contains(&s)) {
                    return Err(SpecError::TimeScale(s));
                }
                Path::Trajectory(Arc::new(test.trajectory(
                    s,
                    &crane.envelope,
                    &crane.limits,
                )?))
            }
            ReferenceSpec::Trajectory { trajectory, .. } => {
                Path::Trajectory(Arc::clone(trajectory))
            }
            ReferenceSpec::Sweep(s) => Path::Sweep(*s),
        };
        let max_s = max_duration(self.control.control_hz);
        let duration = path.end_time() - path.start_time();
        if !(duration <= max_s) {
            return Err(SpecError::TooLong {
                duration_s: duration,
                start_s: path.start_time(),
                end_s: path.end_time(),
                max_s,
            });
        }
        let timing = effective_timing(
            &crane,
            self.profile,
            &self.estimation.timing,
            self.control.control_hz,
        );
        if let Some(hz) = self.estimation.timing.encoder_hz {
            let control_hz = self.control.control_hz;
            if !(hz > 0.0 && hz <= control_hz) {
                return Err(SpecError::EncoderRate { hz, control_hz });
            }
        }
        let asked = self.estimation.timing.latency_s;
        if !(asked >= 0.0 && asked < duration) {
            return Err(SpecError::Latency {
                latency_s: asked,
                duration_s: duration,
            });
        }
        if !(timing.latency_s < duration) {
            return Err(SpecError::Latency {
                latency_s: timing.latency_s,
                duration_s: duration,
            });
        }
        let m = self.estimation.memory_s;
        if !(m > 0.0 && m <= MAX_FILTER_MEMORY_S) {
            return Err(SpecError::FilterMemory(m));
        }
        let belief = match self.belief {
            Some(b) => b,
            None => Belief::of_profile(&crane, self.profile, CableGeometry::Point)?,
        };
        if let Some(f) = self.faults.first() {
            if self.plant != PlantKind::Twin(CableKind::Wrap) {
                return Err(SpecError::FaultPlant(*f));
            }
        }
        let (t0, t_end) = (path.start_time(), path.end_time());
        FaultSchedule::new(self.faults.clone())
            .check_within(t0, t_end)
            .map_err(|fault| SpecError::FaultTime { fault, t0, t_end })?;
        if let (true, true, Path::Trajectory(tr)) = (
            self.check_motors,
            motors_limited(self.profile, self.plant),
            &path,
        ) {
            check_motor_limits(&crane, &feedforward(belief.controller()), tr)?;
        }
        let spec = RunSpec {
            crane,
            belief,
            profile: self.profile,
            plant: self.plant,
            scenario: self.scenario,
            reference: self.reference,
            path,
            supervise: self.supervise,
            overload_guard: self.overload_guard,
            faults: self.faults,
            seed: self.seed,
            control: self.control,
            overrides: self.overrides,
            outputs: self.outputs,
            estimation: self.estimation,
            law: self.law,
        };
        if self.check_stability {
            spec.refuse_unstable(&*spec.law())?;
        }
        Ok(spec)
    }
}

/// The paper's law evaluated on the desired path at zero error, through the cable geometry `law`
/// believes in: what the actuator-space check needs (the gains do not enter it).
fn feedforward(law: &Controller) -> Controller {
    Controller {
        model: law.model,
        gains: Gains::PAPER,
        cables: law.cables,
    }
}

impl RunSpec {
    /// A builder for a run of `reference` on `crane`, every other setting at its default.
    pub fn builder(crane: Arc<CraneModel>, reference: ReferenceSpec) -> RunSpecBuilder {
        RunSpecBuilder {
            crane,
            reference,
            belief: None,
            profile: ProfileKind::Hardware,
            plant: PlantKind::Twin(CableKind::Wrap),
            scenario: Scenario::default(),
            supervise: false,
            overload_guard: false,
            faults: Vec::new(),
            seed: 0,
            control: LoopOptions::default(),
            overrides: PlantOverrides::default(),
            outputs: RunOutputs::default(),
            estimation: EstimationSpec::default(),
            law: LawSpec::default(),
            check_motors: true,
            check_stability: true,
        }
    }

    /// The same run on a dispersed `crane` (a study's run k) with its own scenario, plant changes and
    /// seed. The actuator-space check of this (nominal) specification carries over when the
    /// dispersed crane has the same motor limits; otherwise it is made again.
    pub fn disperse(
        &self,
        crane: Arc<CraneModel>,
        scenario: Scenario,
        overrides: PlantOverrides,
        seed: u64,
    ) -> Result<RunSpec, SpecError> {
        let same_motors = crane.motor_max_speeds() == self.crane.motor_max_speeds()
            && crane.motor_max_accels() == self.crane.motor_max_accels();
        self.rebuild(crane)
            .scenario(scenario)
            .seed(seed)
            .overrides(overrides)
            .motor_check(!same_motors)
            .build()
    }

    /// A builder holding every setting of this specification on `crane`, with the stability check
    /// left out: a study's runs and a change of law fly a crane checked as the nominal one.
    fn rebuild(&self, crane: Arc<CraneModel>) -> RunSpecBuilder {
        RunSpec::builder(crane, self.reference.clone())
            .belief(self.belief.clone())
            .profile(self.profile)
            .plant(self.plant)
            .scenario(self.scenario)
            .supervise(self.supervise)
            .faults(self.faults.clone())
            .seed(self.seed)
            .control(self.control)
            .overrides(self.overrides)
            .outputs(self.outputs)
            .estimation(self.estimation)
            .law(self.law)
            .force(true)
    }

    /// The same run flown by `law` through `estimation` (the specification's other settings, and
    /// its actuator-space check, carry over; the estimation's ranges are checked again).
    pub fn with_loop(
        &self,
        law: impl Into<LawSpec>,
        estimation: EstimationSpec,
    ) -> Result<RunSpec, SpecError> {
        self.rebuild(Arc::clone(&self.crane))
            .estimation(estimation)
            .law(law)
            .motor_check(false)
            .build()
    }

    /// The plant's crane.
    pub fn crane(&self) -> &Arc<CraneModel> {
        &self.crane
    }
    /// The law's belief.
    pub fn belief(&self) -> &Belief {
        &self.belief
    }
    /// The profile.
    pub fn profile(&self) -> ProfileKind {
        self.profile
    }
    /// The plant.
    pub fn plant(&self) -> PlantKind {
        self.plant
    }
    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The reference as specified.
    pub fn reference(&self) -> &ReferenceSpec {
        &self.reference
    }
    /// The path flown: the trajectory, or the sweep.
    pub fn path(&self) -> &dyn Reference {
        &self.path
    }
    /// The trajectory flown, unless the reference is the validation's sweep.
    pub fn trajectory(&self) -> Option<&Trajectory> {
        match &self.path {
            Path::Trajectory(t) => Some(t),
            Path::Sweep(_) => None,
        }
    }
    /// Whether the supervisor watches.
    pub fn supervised(&self) -> bool {
        self.supervise
    }
    /// The faults.
    pub fn faults(&self) -> &[ScheduledFault] {
        &self.faults
    }
    /// Control rate and stop time.
    pub fn control(&self) -> &LoopOptions {
        &self.control
    }
    /// The estimator the law acts through and the encoders' timing.
    pub fn estimation(&self) -> &EstimationSpec {
        &self.estimation
    }
    /// The control law's kind.
    pub fn law_kind(&self) -> LawKind {
        self.law.kind
    }
    /// The control law with its parameters.
    pub fn law_spec(&self) -> LawSpec {
        self.law
    }
    /// The control law of this run on its belief ([`LawSpec::build`]), respecting the plant's motor
    /// speed limits when it has them.
    pub fn law(&self) -> Box<dyn ControlLaw + Send> {
        let limits =
            motors_limited(self.profile, self.plant).then(|| self.crane.motor_max_speeds());
        self.law.build(*self.belief.controller(), limits)
    }

    /// The plant's physics rate (Hz): the scenario's, else the plant's default ([`PLANT_HZ`]; the
    /// bead chains keep the twin's 2 kHz).
    pub fn physics_hz(&self) -> f64 {
        let default_hz = match self.plant {
            PlantKind::Twin(CableKind::Beads) => TwinOptions::default().physics_hz,
            _ => PLANT_HZ,
        };
        self.scenario.physics_hz.unwrap_or(default_hz)
    }

    /// The loop parameters of the stability analysis for this run's plant, if it has the elastic
    /// cables the analysis models (the twin with wrap cables); `None` for the analytic plant and
    /// the bead chains.
    pub fn loop_params(&self) -> Option<LoopParams> {
        (self.plant == PlantKind::Twin(CableKind::Wrap))
            .then(|| stability::loop_params_of(&self.twin_options(), self.control.control_hz))
    }

    /// The closed loop of this run (its law on its belief, augmentation included; its plant's
    /// loop parameters) at [`stability::CHECK_POSES`] poses along its reference
    /// ([`stability::check`]): the largest |z| and where, or `None` for a plant the analysis does
    /// not model.
    pub fn stability_check(&self) -> Result<Option<stability::Check>, StabilityError> {
        let law = self.law();
        self.stability_check_of(self.linearizable(&*law))
    }

    /// [`RunSpec::stability_check`] of this run's loop flown by `law` instead of its own (a law
    /// object handed to the suite, say), or `None` for a plant the analysis does not model.
    pub fn stability_check_of(
        &self,
        law: &dyn Linearizable,
    ) -> Result<Option<stability::Check>, StabilityError> {
        let Some(params) = self.loop_params() else {
            return Ok(None);
        };
        stability::check(&self.crane, law, &params, self.path()).map(Some)
    }

    /// Refuse this run flown by `law` when the stability analysis finds the loop unstable at a
    /// pose along its reference ([`SpecError::Unstable`], naming the pose, the mode and its
    /// growth). A pose the linear model cannot take (a cable slack at rest there, e.g. without
    /// gravity) leaves the verdict to the flight.
    pub fn refuse_unstable(&self, law: &dyn ControlLaw) -> Result<(), SpecError> {
        if let Ok(Some(w)) = self.stability_check_of(self.linearizable(law)) {
            if let Some(r) = &w.report {
                return Err(SpecError::Unstable {
                    theta_deg: r.theta.map(f64::to_degrees),
                    growth_per_s: r.growth_rate,
                    frequency_hz: r.frequency_hz,
                    cable_mode_hz: r.cable_mode.frequency_hz,
                    cable_mode_zeta: r.cable_mode.damping_ratio,
                    unstable: w.unstable,
                    poses: w.poses,
                    gain_margin: r.gain_margin,
                });
            }
        }
        Ok(())
    }

    /// `law` as the stability analysis linearizes it: every [`LawKind`] is linearizable
    /// (`lsms_control::sampled`; a test holds them to it), and the belief's paper law stands in
    /// for one that were not.
    fn linearizable<'a>(&'a self, law: &'a dyn ControlLaw) -> &'a dyn Linearizable {
        law.linearizable().unwrap_or(self.belief.controller())
    }

    /// The stability study of this run's loop (its law on its belief, its plant's loop
    /// parameters) at `poses` along its reference or over a grid of Ω_s ([`stability::study`]),
    /// or `None` for a plant the analysis does not model.
    pub fn stability_study(
        &self,
        poses: stability::StudyPoses,
    ) -> Option<Result<stability::StabilitySummary, StabilityError>> {
        let params = self.loop_params()?;
        let law = self.law();
        let reference = match &self.reference {
            ReferenceSpec::Test { test, .. } => format!("the {} test", test.key()),
            ReferenceSpec::Trajectory { name, .. } => name.clone(),
            ReferenceSpec::Sweep(_) => "the sweep".into(),
        };
        Some(stability::study(
            &self.crane,
            self.linearizable(&*law),
            law.describe(),
            self.profile.key(),
            &params,
            self.path(),
            &reference,
            poses,
        ))
    }

    /// The stability report of this run's loop at one pose `theta` (as
    /// [`RunSpec::stability_check`] evaluates it), or `None` for a plant the analysis does not
    /// model.
    pub fn stability_at(&self, theta: [f64; 3]) -> Option<Result<StabilityReport, StabilityError>> {
        let params = self.loop_params()?;
        let law = self.law();
        Some(lsms_model::stability::analyse(
            &self.crane,
            self.linearizable(&*law),
            &params,
            theta,
        ))
    }

    /// The twin's options of this run: the profile's, with the scenario, the seed and the overrides,
    /// starting at rest at the reference's first pose (plus the overrides' offset).
    pub fn twin_options(&self) -> TwinOptions {
        let mut theta0 = self.path.sample(self.path.start_time()).theta;
        if let Some(off) = self.overrides.initial_offset {
            theta0 = std::array::from_fn(|i| theta0[i] + off[i]);
        }
        let mut opts = TwinOptions {
            payload_kg: self.scenario.payload_kg,
            gravity: self.scenario.gravity,
            physics_hz: self.physics_hz(),
            seed: self.seed,
            terrain: self.scenario.terrain,
            ..twin_options(self.profile, theta0)
        };
        if self.profile == ProfileKind::Hardware {
            // The crane's own encoders (`<lsms><encoder>`), as declared.
            let e = &self.crane.encoders;
            opts.sensors = lsms_twin::SensorModel {
                noise_std: e.map(|x| x.noise),
                quantization: e.map(|x| x.quantum),
            };
        }
        let o = &self.overrides;
        if let Some(m) = o.motors {
            opts.motors = m;
        }
        if let Some(r) = o.pulley_radius {
            opts.pulley_radius = r;
        }
        if let Some(x) = o.ea_scale {
            opts.ea_scale = x;
        }
        if let Some(x) = o.damping_scale {
            opts.damping_scale = x;
        }
        opts.structure_loads = self.outputs.structure_loads;
        opts
    }

    /// Put the run together for a law whose model is `law_model`: the plant at rest at the start,
    /// the fault schedule, and the supervisor (configured for the profile, the law's model and the
    /// control rate the law actually runs at).
    pub fn assemble(&self, law_model: &AnalyticModel) -> Result<Assembly, TwinError> {
        let opts = self.twin_options();
        let plant: Box<dyn Plant> = match self.plant {
            PlantKind::Analytic => Box::new(AnalyticPlant::new(
                self.crane.analytic(),
                self.crane.geometry.points,
                opts.initial_theta,
                1.0 / opts.physics_hz,
            )),
            PlantKind::Twin(CableKind::Beads) => {
                Box::new(BeadTwin::new(&self.crane, opts, BeadOptions::default())?)
            }
            PlantKind::Twin(CableKind::Wrap) => Box::new(TwinPlant::new(&self.crane, opts)?),
        };
        let dt = plant.dt();
        let control_hz = 1.0 / (steps_per_tick(self.control.control_hz, dt) as f64 * dt);
        let timing = effective_timing(
            &self.crane,
            self.profile,
            &self.estimation.timing,
            control_hz,
        );
        let mut supervisor = self.supervise.then(|| {
            Supervisor::new(SupervisorConfig {
                encoder_period_s: timing.encoder_hz.map_or(0.0, |hz| 1.0 / hz),
                ..SupervisorConfig::for_profile(&self.crane, *law_model, self.profile, control_hz)
            })
        });
        if let Some(rated) = self.crane.rated_load.filter(|_| self.overload_guard) {
            if let Some(s) = supervisor.take() {
                let est = self
                    .crane
                    .payload_estimator_for(
                        self.scenario.gravity,
                        crate::supervisor::OVERLOAD_TAU_S,
                        opts.pulley_radius,
                    )
                    .map_err(|e| TwinError::Model(e.to_string()))?;
                let capacity = rated.capacity_kg(self.scenario.gravity);
                supervisor = Some(s.with_overload_guard(est, capacity));
            }
        }
        let speed_error = match opts.motors {
            MotorModel::FirstOrder { speed_error, .. } => speed_error.bound,
            MotorModel::Ideal => [0.0; 3],
        };
        // The crane's motor encoders and load cells (`<lsms><motor_encoder>`, `<load_cell>`), as
        // declared, on the hardware profile; the ideal profile's sensing is exact.
        let sensing = if self.profile == ProfileKind::Hardware {
            Sensing::new(
                &self.crane.motor_encoders,
                &self.crane.load_cells,
                self.seed,
                control_hz,
            )
        } else {
            Sensing::exact()
        };
        let estimation = Estimation::new(
            EstimationSpec {
                timing,
                ..self.estimation
            },
            self.belief.controller(),
            &opts.sensors,
            sensing,
            speed_error,
            control_hz,
        );
        Ok(Assembly {
            plant,
            supervisor,
            estimation,
            faults: FaultSchedule::new(self.faults.clone()),
            control: self.control,
            control_hz,
            physics_hz: 1.0 / dt,
        })
    }

    /// Assemble the run and fly it with `law`, `observer` watching (the observer sees every tick;
    /// the flight's [`Run::ticks`] holds them when the outputs ask for the tick log).
    pub fn fly(
        &self,
        law: &mut dyn ControlLaw,
        observer: &mut dyn Observer,
    ) -> Result<Flight, TwinError> {
        self.flight(law, observer, self.outputs.tick_log)
    }

    /// What the run produces besides its report.
    pub fn outputs(&self) -> RunOutputs {
        self.outputs
    }

    /// The same run producing `outputs` (nothing else changes, so nothing is checked again).
    pub fn with_outputs(mut self, outputs: RunOutputs) -> RunSpec {
        self.outputs = outputs;
        self
    }

    /// Assemble and fly, keeping the tick log if `log`.
    fn flight(
        &self,
        law: &mut dyn ControlLaw,
        observer: &mut dyn Observer,
        log: bool,
    ) -> Result<Flight, TwinError> {
        let mut a = self.assemble(law.model())?;
        let run = a.fly_with(law, &self.path, observer, log);
        Ok(Flight {
            run,
            control_hz: a.control_hz,
            physics_hz: a.physics_hz,
            estimation: self.estimation,
            law: law.describe(),
        })
    }
}

/// A run put together ([`RunSpec::assemble`]): the plant at its start, the supervisor and the fault
/// schedule, ready to fly.
pub struct Assembly {
    plant: Box<dyn Plant>,
    supervisor: Option<Supervisor>,
    estimation: Estimation,
    faults: FaultSchedule,
    control: LoopOptions,
    /// Control rate (Hz) the law runs at: the plant's step times the physics steps per tick.
    pub control_hz: f64,
    /// Physics rate (Hz) of the plant.
    pub physics_hz: f64,
}

impl Assembly {
    /// The plant, at its start until [`Assembly::fly`].
    pub fn plant(&self) -> &dyn Plant {
        &*self.plant
    }

    /// The plant, mutable: for a caller that drives it through the runner itself (the validation,
    /// which has no supervisor and no faults).
    pub fn plant_mut(&mut self) -> &mut dyn Plant {
        &mut *self.plant
    }

    /// Fly `reference` (the specification's [`RunSpec::path`]) with `law` through the runner
    /// ([`crate::runner::fly_guarded`], the law acting through the run's estimation).
    pub fn fly(
        &mut self,
        law: &mut dyn ControlLaw,
        reference: &dyn Reference,
        observer: &mut dyn Observer,
    ) -> Run {
        self.fly_with(law, reference, observer, true)
    }

    /// [`Assembly::fly`] without the tick log ([`crate::runner::fly_guarded_unlogged`]): the same run, shown to
    /// `observer` tick by tick, with an empty [`Run::ticks`].
    pub fn fly_unlogged(
        &mut self,
        law: &mut dyn ControlLaw,
        reference: &dyn Reference,
        observer: &mut dyn Observer,
    ) -> Run {
        self.fly_with(law, reference, observer, false)
    }

    /// Fly through the runner, keeping the tick log if `log`.
    fn fly_with(
        &mut self,
        law: &mut dyn ControlLaw,
        reference: &dyn Reference,
        observer: &mut dyn Observer,
        log: bool,
    ) -> Run {
        fly_loop(
            self.plant.as_mut(),
            law,
            reference,
            &self.control,
            observer,
            &mut self.faults,
            self.supervisor.as_mut().map(|s| s as &mut dyn Supervise),
            &mut self.estimation,
            log,
        )
    }
}

/// A flown run: its log and events, and the rates it ran at.
#[derive(Debug)]
pub struct Flight {
    /// The run.
    pub run: Run,
    /// Control rate (Hz) the law ran at.
    pub control_hz: f64,
    /// Physics rate (Hz) of the plant.
    pub physics_hz: f64,
    /// The estimator the law acted through.
    pub estimation: EstimationSpec,
    /// The law and its parameters ([`ControlLaw::describe`]).
    pub law: String,
}

/// The encoders' timing a run flies: the run's own (`--encoder-hz`, `--encoder-latency-ms`) where
/// given, else on the hardware profile the crane's declared encoders (`<lsms><encoder>`): the
/// slowest joint's rate (every control tick when it is at least the control rate) and the largest
/// latency. The ideal profile's sensing is exact and immediate.
pub fn effective_timing(
    crane: &CraneModel,
    profile: ProfileKind,
    asked: &SensorTiming,
    control_hz: f64,
) -> SensorTiming {
    if profile != ProfileKind::Hardware {
        return *asked;
    }
    let rate = crane
        .encoders
        .iter()
        .map(|e| e.rate_hz)
        .fold(f64::INFINITY, f64::min);
    let latency = crane
        .encoders
        .iter()
        .map(|e| e.latency_s)
        .fold(0.0, f64::max);
    SensorTiming {
        encoder_hz: asked.encoder_hz.or((rate < control_hz).then_some(rate)),
        latency_s: if asked.latency_s > 0.0 {
            asked.latency_s
        } else {
            latency
        },
    }
}

/// The cable model of a controller's cables, for reports.
pub fn cables_of(law: &Controller) -> CableGeometry {
    match law.cables {
        Cables::Point => CableGeometry::Point,
        Cables::Sheave(_) => CableGeometry::Sheave,
    }
}
