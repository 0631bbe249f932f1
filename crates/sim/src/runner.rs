//! The closed loop: sensed θ → control law (Eq. 23, 24, 27) at the control rate with zero-order hold →
//! motor commands ω_c → the plant at its own rate. Every control tick is logged.

use crate::estimation::Estimation;
use crate::faults::{Fault, FaultSchedule, ENCODER_SPIKE_DEG};
use crate::reference::Reference;
use crate::supervisor::{Detection, Supervise};
use lsms_control::geometry::forward_kinematics;
use lsms_control::{
    AnalyticModel, Cable, CableAConfig, CableBConfig, ControlLaw, CranePoints, Point, Pulley,
    Readings, Vec3,
};
use lsms_model::CraneModel;
use lsms_twin::twin::{StepPathCounts, Twin, TwinError, TwinModel, TwinOptions};
use std::sync::Arc;

pub use lsms_twin::{Observation, PulleyContact};

/// What the loop reads of a plant at a control tick ([`Plant::observe_tick`]): the part of its
/// [`Observation`] that the law, the supervisor and the tick log take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickObservation {
    /// True joint angles θ (rad).
    pub theta: [f64; 3],
    /// What the crane's sensors read.
    pub readings: Readings,
    /// Actual motor speeds ω (rad/s).
    pub omega: [f64; 3],
    /// Cable tensions (N) of A and B; NaN where the plant has none.
    pub tension: [f64; 2],
    /// Physical contact of the spreaders D, H, I (index by [`Pulley::spreader_index`]).
    pub spreader_contact: [bool; 3],
}

impl TickObservation {
    /// The part of `o` the loop reads.
    pub fn of(o: &Observation) -> Self {
        TickObservation {
            theta: o.theta,
            readings: o.readings,
            omega: o.omega,
            tension: o.tension,
            spreader_contact: o.spreader_contact(),
        }
    }
}

/// Most points a cable's path can have in a [`Scene`] (spool, two per pulley, attachment).
pub const MAX_SCENE_PATH: usize = 10;

/// What a viewer shows of a plant at one instant, in the ground frame {G}.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scene {
    /// Poses of kingpost ({0}), arm ({1}) and forearm ({2}) in {G}.
    pub link_poses: [nalgebra::Isometry3<f64>; 3],
    /// The cables' paths A and B, from spool to attachment (first `n_path[i]` points).
    pub path: [[Vec3; MAX_SCENE_PATH]; 2],
    /// Number of valid points in each path.
    pub n_path: [usize; 2],
    /// Whether pulleys D, F, H, I carry their cable.
    pub pulley_contact: [bool; 4],
    /// Cable tensions (N), NaN where the plant has none.
    pub tension: [f64; 2],
    /// The end effector K.
    pub k: Vec3,
    /// The payload on the hook (its lifting point in {G}, m), if one is
    /// ([`lsms_twin::twin::hook`]).
    pub hooked: Option<Vec3>,
}

/// Why a plant refused a step.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// The physics twin's error (wrap or bead cables).
    #[error(transparent)]
    Twin(#[from] TwinError),
    /// The analytic plant's state became non-finite.
    #[error("analytic plant: non-finite joint angle {0:?}")]
    NonFinite([f64; 3]),
    /// The plant cannot take this fault (faults are injected in the twin with wrap cables).
    #[error(
        "fault {0}: this plant cannot take it (faults are injected in the twin with wrap cables)"
    )]
    FaultUnsupported(Fault),
    /// The hook refused a mission's pick or release.
    #[error(transparent)]
    Hook(#[from] lsms_twin::twin::hook::HookError),
}

/// A plant the controller can fly: the analytic joint-rate model, or the physics twin with either
/// cable model (wrap or beads).
pub trait Plant {
    /// The plant's integration step (s).
    fn dt(&self) -> f64;
    /// Advance one step with motor commands ω_c = (ω_0c, ω_Ac, ω_Bc) (rad/s).
    fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), PlantError>;
    /// The current observation.
    fn observe(&self) -> Observation;
    /// The cable tensions (N) of A and B of [`Plant::observe`] (NaN where the plant has none),
    /// without forming the rest of the observation: for observers of every physics step.
    fn tension(&self) -> [f64; 2] {
        self.observe().tension
    }
    /// The part of [`Plant::observe`] the loop reads at a control tick, without what only
    /// observers take (path lengths, contact measures).
    fn observe_tick(&self) -> TickObservation {
        TickObservation::of(&self.observe())
    }
    /// The current scene for viewers.
    fn scene(&self) -> Scene;
    /// Inject `fault` now (between steps); plants without fault injection refuse.
    fn inject(&mut self, fault: &Fault) -> Result<(), PlantError> {
        Err(PlantError::FaultUnsupported(*fault))
    }
    /// The payload on the plant's hook, if it has one ([`lsms_twin::twin::hook`]).
    fn hooked(&self) -> Option<lsms_twin::twin::hook::HookedPayload> {
        None
    }
    /// The loads on the structure over the last step, if the plant computes them
    /// ([`lsms_twin::twin::loads`]).
    fn structure_loads(&self) -> Option<lsms_twin::twin::loads::StructureLoads> {
        None
    }
    /// The speeds (rad/s) at which the plant's motors saturate, if they do.
    fn motor_speed_limits(&self) -> Option<[f64; 3]> {
        None
    }
    /// How many steps so far took each path of the twin's multibody stage (the direct joint-space
    /// step, Rapier's pipeline); `None` for a plant without that stage.
    fn step_paths(&self) -> Option<StepPathCounts> {
        None
    }
}

/// A plant that can also be moved along a prescribed motion: its joints follow θ(t) exactly while
/// each spool holds its cable at a set tension (the kinematic validation, [`Prescribed`]).
pub trait Driven: Plant {
    /// Advance one step to the joint angles θ with rates θ̇ (rad, rad/s), each cable held at
    /// `tension` (N) by its spool.
    fn drive(
        &mut self,
        theta: &[f64; 3],
        theta_dot: &[f64; 3],
        tension: &[f64; 2],
    ) -> Result<(), PlantError>;
}

/// A [`Driven`] plant as a [`Plant`] whose joints follow `reference` (sampled at the end of each
/// step) whatever the motor commands: [`fly`] then runs prescribed motion through the same loop and
/// observers as a closed loop (the commands are logged, not applied).
pub struct Prescribed<'r, P> {
    /// The plant.
    pub plant: P,
    /// The motion it follows.
    pub reference: &'r dyn Reference,
    /// Tension (N) each spool holds on cables A, B.
    pub tension: [f64; 2],
}

impl<P: Driven> Plant for Prescribed<'_, P> {
    fn dt(&self) -> f64 {
        self.plant.dt()
    }
    fn step(&mut self, _omega_c: &[f64; 3]) -> Result<(), PlantError> {
        let t = self.plant.observe().t + self.plant.dt();
        let s = self.reference.sample(t);
        self.plant.drive(&s.theta, &s.theta_dot, &self.tension)
    }
    fn observe(&self) -> Observation {
        self.plant.observe()
    }
    fn tension(&self) -> [f64; 2] {
        self.plant.tension()
    }
    fn observe_tick(&self) -> TickObservation {
        self.plant.observe_tick()
    }
    fn scene(&self) -> Scene {
        self.plant.scene()
    }
}

/// Poses of kingpost, arm and forearm in {G} at θ: the frames of Eq. (1) as isometries.
pub fn link_poses(points: &CranePoints, theta: &[f64; 3]) -> [nalgebra::Isometry3<f64>; 3] {
    use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion};
    lsms_control::geometry::link_frames(points, theta).map(|(r, p)| {
        Isometry3::from_parts(
            Translation3::from(p),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
        )
    })
}

/// The analytic plant: Eq. (18)–(20) integrated by RK4 with ideal motors (ω = ω_c, Assumption 3).
#[derive(Clone, Debug)]
pub struct AnalyticPlant {
    /// The model of the real crane.
    pub model: AnalyticModel,
    /// Its points, for the scene.
    pub points: CranePoints,
    /// Joint angles θ (rad).
    pub theta: [f64; 3],
    /// Motor speeds of the last step (rad/s).
    pub omega: [f64; 3],
    /// Step (s).
    pub h: f64,
    /// Simulated time (s).
    pub t: f64,
}

impl AnalyticPlant {
    /// An analytic plant at θ with step `h`.
    pub fn new(model: AnalyticModel, points: CranePoints, theta: [f64; 3], h: f64) -> Self {
        AnalyticPlant {
            model,
            points,
            theta,
            omega: [0.0; 3],
            h,
            t: 0.0,
        }
    }
}

impl Plant for AnalyticPlant {
    fn dt(&self) -> f64 {
        self.h
    }
    fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), PlantError> {
        let f = |x: &[f64; 3]| self.model.joint_rates(x, omega_c);
        let add = |x: &[f64; 3], v: &[f64; 3], s: f64| {
            [x[0] + s * v[0], x[1] + s * v[1], x[2] + s * v[2]]
        };
        let h = self.h;
        let k1 = f(&self.theta);
        let k2 = f(&add(&self.theta, &k1, h / 2.0));
        let k3 = f(&add(&self.theta, &k2, h / 2.0));
        let k4 = f(&add(&self.theta, &k3, h));
        for j in 0..3 {
            self.theta[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        self.omega = *omega_c;
        self.t += h;
        if self.theta.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(PlantError::NonFinite(self.theta))
        }
    }
    fn observe(&self) -> Observation {
        let c = self.model.cables(self.theta[1], self.theta[2]);
        let contact = |in_contact| PulleyContact {
            in_contact,
            measure: 0.0,
        };
        Observation {
            t: self.t,
            theta: self.theta,
            readings: Readings {
                t: self.t,
                theta: self.theta,
                omega: self.omega,
                tension: [f64::NAN; 2],
            },
            omega: self.omega,
            tension: [f64::NAN; 2],
            path_length: [c.a.length, c.b.length],
            pulleys: [
                contact(c.a.config.contact_d()),
                contact(true),
                contact(c.b.config.contact_h()),
                contact(c.b.config.contact_i()),
            ],
        }
    }
    fn scene(&self) -> Scene {
        let q = forward_kinematics(&self.points, &self.theta);
        let (ca, cb) = self.model.configs(self.theta[1], self.theta[2]);
        let mut path = [[Vec3::zeros(); MAX_SCENE_PATH]; 2];
        let mut n_path = [0usize; 2];
        let mut push = |i: usize, p: Vec3| {
            path[i][n_path[i]] = p;
            n_path[i] += 1;
        };
        push(0, q.a);
        if ca.contact_d() {
            push(0, q.d);
        }
        push(0, q.e);
        push(1, q.b);
        push(1, q.f);
        if cb.contact_h() {
            push(1, q.h);
        }
        if cb.contact_i() {
            push(1, q.i);
        }
        push(1, q.j);
        Scene {
            link_poses: link_poses(&self.points, &self.theta),
            path,
            n_path,
            pulley_contact: [ca.contact_d(), true, cb.contact_h(), cb.contact_i()],
            tension: [f64::NAN; 2],
            k: q.k,
            hooked: None,
        }
    }
}

/// One control tick of the log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick {
    /// Time (s).
    pub t: f64,
    /// True θ (rad).
    pub theta: [f64; 3],
    /// Sensed θ (rad): the encoders' reading at this tick.
    pub theta_sensed: [f64; 3],
    /// θ the law acted on (rad): the estimator's θ̂, or without one the encoders' sample as
    /// delivered (at their rate and latency).
    pub theta_hat: [f64; 3],
    /// Standard deviation of θ̂ (rad); 0 without an estimator.
    pub theta_hat_std: [f64; 3],
    /// θ_d (rad).
    pub theta_d: [f64; 3],
    /// θ̇_d (rad/s).
    pub theta_d_dot: [f64; 3],
    /// e = θ − θ_d with the true θ (rad), Eq. (15).
    pub e: [f64; 3],
    /// ω_c (rad/s).
    pub omega_c: [f64; 3],
    /// ω (rad/s).
    pub omega: [f64; 3],
    /// Tensions of A and B (N).
    pub tension: [f64; 2],
    /// Cable A configuration the controller believes.
    pub config_a: CableAConfig,
    /// Cable B configuration the controller believes.
    pub config_b: CableBConfig,
    /// The configurations of cables A and B the state estimator believes
    /// ([`lsms_control::estimator::Estimate`]'s: the IMM's most probable mode, the UKF's at its
    /// mean); `None` without an estimator.
    pub filter_config: Option<(CableAConfig, CableBConfig)>,
    /// Physical contacts D, H, I in the plant.
    pub contact: [bool; 3],
}

/// Closed-loop options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopOptions {
    /// Control rate (Hz); the paper's is 400.
    pub control_hz: f64,
    /// Stop time (s); defaults to the trajectory's end.
    pub t_end: Option<f64>,
}

impl Default for LoopOptions {
    fn default() -> Self {
        LoopOptions {
            control_hz: 400.0,
            t_end: None,
        }
    }
}

/// Most control ticks one run may log (5000 s at 400 Hz; about 230 bytes each): a longer run is
/// refused before it starts.
pub const MAX_TICKS: usize = 2_000_000;

/// Longest run (s) at `control_hz` whose log fits in [`MAX_TICKS`] control ticks.
pub fn max_duration(control_hz: f64) -> f64 {
    (MAX_TICKS - 1) as f64 / control_hz
}

/// Why a run stopped or did not start.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The plant refused a step; `t` is the time of the control tick before it.
    #[error("t = {t:.4} s: {source}")]
    Plant {
        /// Time of the last control tick (s).
        t: f64,
        /// The plant's error.
        source: PlantError,
    },
    /// The run would log more control ticks than [`MAX_TICKS`] (or its length is not finite).
    #[error("the run of {duration_s} s would log {ticks} control ticks; at most {MAX_TICKS} are allowed")]
    TooLong {
        /// Simulated duration asked for (s).
        duration_s: f64,
        /// Control ticks it would take.
        ticks: f64,
    },
}

/// Something that happened in a run besides its ticks: a fault struck, or the supervisor detected one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LoopEvent {
    /// A scheduled fault was injected into the plant at the control tick at `t` (s).
    FaultInjected {
        /// Time of the tick (s).
        t: f64,
        /// The fault.
        fault: Fault,
    },
    /// The supervisor detected a fault at the control tick at `t` (s) and holds the crane (or, for
    /// [`Detection::Resumed`], resumes tracking after a recovery).
    Detected {
        /// Time of the tick (s).
        t: f64,
        /// What it detected.
        detection: Detection,
    },
    /// The law commanded motor `motor` (0 waist, 1 spool A, 2 spool B) beyond the speed it
    /// saturates at, at the control tick at `t` (s), after ticks within it: the motor delivers only
    /// its limit, so the paper's loop no longer acts as designed.
    MotorSaturated {
        /// Time of the tick (s).
        t: f64,
        /// The motor.
        motor: usize,
        /// The command (rad/s).
        commanded: f64,
        /// The motor's speed limit (rad/s).
        limit: f64,
    },
}

impl LoopEvent {
    /// Time of the event (s).
    pub fn t(&self) -> f64 {
        match self {
            LoopEvent::FaultInjected { t, .. }
            | LoopEvent::Detected { t, .. }
            | LoopEvent::MotorSaturated { t, .. } => *t,
        }
    }
}

impl std::fmt::Display for LoopEvent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoopEvent::FaultInjected {
                t,
                fault: Fault::Pick { kg, .. },
            } => write!(f, "t = {t:.4} s: mission: the hook closes on {kg} kg"),
            LoopEvent::FaultInjected {
                t,
                fault: Fault::Release,
            } => write!(f, "t = {t:.4} s: mission: the hook opens"),
            LoopEvent::FaultInjected { t, fault } => {
                write!(f, "t = {t:.4} s: fault injected: {fault}")
            }
            LoopEvent::Detected {
                t,
                detection: d @ Detection::Resumed { .. },
            } => write!(f, "t = {t:.4} s: supervisor: {d}"),
            LoopEvent::Detected { t, detection } => write!(
                f,
                "t = {t:.4} s: supervisor detected {}: {detection}; holding the crane (motors stopped)",
                detection.key()
            ),
            LoopEvent::MotorSaturated {
                t,
                motor,
                commanded,
                limit,
            } => write!(
                f,
                "t = {t:.4} s: motor {} saturated: commanded {commanded:.1} rad/s, limit {limit:.1} rad/s",
                MOTOR_NAMES[*motor]
            ),
        }
    }
}

/// Most supervisor events kept in one run: a detection and a resumption per recovery from a lost
/// tension ([`crate::supervisor::MAX_RECOVERIES`]), and the detection that holds the crane for good.
const MAX_DETECTIONS: usize = 2 * crate::supervisor::MAX_RECOVERIES as usize + 2;

/// Most motor-saturation events kept in one run (each is the start of a stretch of saturated
/// commands of one motor).
const MAX_SATURATIONS: usize = 32;

/// Names of the motors in events: waist, spool A, spool B.
const MOTOR_NAMES: [&str; 3] = ["0 (waist)", "A", "B"];

/// A finished (or stopped) run: the log, the error that stopped it, if any, and its events.
#[derive(Debug)]
pub struct Run {
    /// One entry per control tick.
    pub ticks: Vec<Tick>,
    /// Why the run stopped early.
    pub error: Option<RunError>,
    /// Faults injected and the supervisor's detections, in time order.
    pub events: Vec<LoopEvent>,
    /// The steps of each path of the twin's multibody stage over the run, where the plant has it.
    pub step_paths: Option<StepPathCounts>,
}

impl Run {
    /// The supervisor's first detection and its time (s), if any.
    pub fn detection(&self) -> Option<(f64, Detection)> {
        self.events.iter().find_map(|e| match e {
            LoopEvent::Detected { t, detection } => Some((*t, *detection)),
            _ => None,
        })
    }
}

/// Something that watches the loop (progress bars, recorders, statistics, validation).
pub trait Observer {
    /// Called after each control tick is logged, with the plant in the state the tick saw.
    fn tick(&mut self, _tick: &Tick, _plant: &dyn Plant) {}
    /// Called after every physics step of the plant (between control ticks).
    fn step(&mut self, _plant: &dyn Plant) {}
    /// Called when a fault is injected or the supervisor detects one, before the tick it happens at
    /// is shown to [`Observer::tick`].
    fn event(&mut self, _event: &LoopEvent, _plant: &dyn Plant) {}
}

impl Observer for () {}

/// Several observers fed the same ticks and steps, in order.
pub struct FanOut<'a>(pub Vec<&'a mut dyn Observer>);

impl Observer for FanOut<'_> {
    fn tick(&mut self, tick: &Tick, plant: &dyn Plant) {
        for o in self.0.iter_mut() {
            o.tick(tick, plant);
        }
    }
    fn step(&mut self, plant: &dyn Plant) {
        for o in self.0.iter_mut() {
            o.step(plant);
        }
    }
    fn event(&mut self, event: &LoopEvent, plant: &dyn Plant) {
        for o in self.0.iter_mut() {
            o.event(event, plant);
        }
    }
}

/// Physics steps per control tick: the control period over the plant's step, rounded, at least 1.
pub fn steps_per_tick(control_hz: f64, dt: f64) -> usize {
    (1.0 / control_hz / dt).round().max(1.0) as usize
}

/// Fly `reference` with `law` on `plant` from the reference's start; the plant must start where
/// the caller wants it. The plant runs ⌈(t_end − t0)/dt⌉ physics steps to the reference's end (or
/// `opts.t_end`); the control law runs before every [`steps_per_tick`]-th step, at the plant's own
/// time t0 + k·dt, with zero-order hold in between, and once more at the end when the last step
/// completes a control period. The log is allocated once up front; the loop itself does not
/// allocate.
pub fn fly(
    plant: &mut dyn Plant,
    law: &mut dyn ControlLaw,
    reference: &dyn Reference,
    opts: &LoopOptions,
    observer: &mut dyn Observer,
) -> Run {
    fly_guarded(
        plant,
        law,
        reference,
        opts,
        observer,
        &mut FaultSchedule::none(),
        None,
    )
}

/// [`fly`] with faults and a supervisor: at every control tick the faults of `faults` that are due
/// are injected into the plant first (each once, reported as [`LoopEvent::FaultInjected`]); then the
/// law's commands pass through `supervisor`, which may hold the crane ([`LoopEvent::Detected`]) and
/// may hand the law a re-planned reference ([`Supervise::desired`]).
/// The events are kept in [`Run::events`] and shown to the observer. A plant that refuses a fault
/// stops the run with its error. With no faults and a supervisor that does not act, the run is
/// bit-identical to [`fly`]'s. The loop does not allocate (the event log is sized up front).
pub fn fly_guarded(
    plant: &mut dyn Plant,
    law: &mut dyn ControlLaw,
    reference: &dyn Reference,
    opts: &LoopOptions,
    observer: &mut dyn Observer,
    faults: &mut FaultSchedule,
    supervisor: Option<&mut dyn Supervise>,
) -> Run {
    fly_loop(
        plant,
        law,
        reference,
        opts,
        observer,
        faults,
        supervisor,
        &mut Estimation::none(),
        true,
    )
}

/// [`fly_guarded`] without the tick log: the observer is shown every tick as before, but the
/// returned run's [`Run::ticks`] is empty (nothing is allocated for it). For callers that reduce
/// each tick as it comes (a Monte Carlo row): the log of a 180 s run at 400 Hz is 14 MB. The run
/// itself is bit-identical to [`fly_guarded`]'s.
pub fn fly_guarded_unlogged(
    plant: &mut dyn Plant,
    law: &mut dyn ControlLaw,
    reference: &dyn Reference,
    opts: &LoopOptions,
    observer: &mut dyn Observer,
    faults: &mut FaultSchedule,
    supervisor: Option<&mut dyn Supervise>,
) -> Run {
    fly_loop(
        plant,
        law,
        reference,
        opts,
        observer,
        faults,
        supervisor,
        &mut Estimation::none(),
        false,
    )
}

/// The loop of [`fly_guarded`] with the law acting through `estimation` (the encoders' delivery
/// and the estimator, [`Estimation`]), keeping the tick log if `log`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fly_loop(
    plant: &mut dyn Plant,
    law: &mut dyn ControlLaw,
    reference: &dyn Reference,
    opts: &LoopOptions,
    observer: &mut dyn Observer,
    faults: &mut FaultSchedule,
    mut supervisor: Option<&mut dyn Supervise>,
    estimation: &mut Estimation,
    log: bool,
) -> Run {
    let t0 = reference.start_time();
    let t_end = opts.t_end.unwrap_or(reference.end_time());
    let dt = plant.dt();
    let sub = steps_per_tick(opts.control_hz, dt);
    let steps = ((t_end - t0) / dt).ceil().max(0.0);
    let n_ticks = steps / sub as f64 + 1.0;
    if !(n_ticks <= MAX_TICKS as f64) {
        return Run {
            ticks: Vec::new(),
            error: Some(RunError::TooLong {
                duration_s: t_end - t0,
                ticks: n_ticks,
            }),
            events: Vec::new(),
            step_paths: None,
        };
    }
    let n_steps = steps as usize;
    law.reset();
    let mut ticks = Vec::with_capacity(if log { n_steps / sub + 1 } else { 0 });
    let mut events = Vec::with_capacity(faults.faults().len() + MAX_DETECTIONS + MAX_SATURATIONS);
    let limits = plant.motor_speed_limits();
    let start_paths = plant.step_paths();
    let mut saturated = [false; 3];
    let mut omega_c = [0.0; 3];
    let mut tick_t = t0;
    for k in 0..=n_steps {
        if k % sub == 0 {
            tick_t = t0 + k as f64 * dt;
            while let Some(f) = faults.next_due(tick_t) {
                // A mission's picks and releases wait on the crane: a held crane takes no more.
                let mission = matches!(f.fault, Fault::Pick { .. } | Fault::Release);
                if mission && supervisor.as_ref().is_some_and(|s| s.holding()) {
                    continue;
                }
                if let Err(source) = plant.inject(&f.fault) {
                    return Run {
                        ticks,
                        error: Some(RunError::Plant { t: tick_t, source }),
                        events,
                        step_paths: paths_since(&*plant, start_paths),
                    };
                }
                let e = LoopEvent::FaultInjected {
                    t: tick_t,
                    fault: f.fault,
                };
                push_event(&mut events, e);
                observer.event(&e, &*plant);
            }
            let guard = supervisor.as_mut().map(|s| &mut **s as &mut dyn Supervise);
            omega_c = control_tick(
                plant,
                law,
                reference,
                tick_t,
                log.then_some(&mut ticks),
                observer,
                guard,
                estimation,
                &omega_c,
                &mut events,
            );
            if let Some(limit) = limits {
                for i in 0..3 {
                    let now = !(omega_c[i].abs() <= limit[i]);
                    if now && !saturated[i] {
                        let e = LoopEvent::MotorSaturated {
                            t: tick_t,
                            motor: i,
                            commanded: omega_c[i],
                            limit: limit[i],
                        };
                        push_event(&mut events, e);
                        observer.event(&e, &*plant);
                    }
                    saturated[i] = now;
                }
            }
        }
        if k == n_steps {
            break;
        }
        if let Err(source) = plant.step(&omega_c) {
            return Run {
                ticks,
                error: Some(RunError::Plant { t: tick_t, source }),
                events,
                step_paths: paths_since(&*plant, start_paths),
            };
        }
        observer.step(&*plant);
    }
    Run {
        ticks,
        error: None,
        events,
        step_paths: paths_since(&*plant, start_paths),
    }
}

/// The plant's step-path counts since `start` (the counts when the run began).
fn paths_since(plant: &dyn Plant, start: Option<StepPathCounts>) -> Option<StepPathCounts> {
    let (now, start) = (plant.step_paths()?, start?);
    Some(StepPathCounts {
        direct: now.direct - start.direct,
        pipeline: now.pipeline - start.pipeline,
    })
}

/// Keep `e` in the run's event log if its capacity (sized before the loop) allows: no allocation.
fn push_event(events: &mut Vec<LoopEvent>, e: LoopEvent) {
    if events.len() < events.capacity() {
        events.push(e);
    }
}

/// One control tick: observe the plant, pass its readings through the estimation (with the
/// commands `held` since the last tick), sample the reference at `t`, evaluate the law, let the
/// supervisor review its commands, log the tick and show it to the observer; returns the commands
/// to hold until the next tick.
#[allow(clippy::too_many_arguments)]
fn control_tick(
    plant: &mut dyn Plant,
    law: &mut dyn ControlLaw,
    reference: &dyn Reference,
    t: f64,
    ticks: Option<&mut Vec<Tick>>,
    observer: &mut dyn Observer,
    supervisor: Option<&mut dyn Supervise>,
    estimation: &mut Estimation,
    held: &[f64; 3],
    events: &mut Vec<LoopEvent>,
) -> [f64; 3] {
    let obs = plant.observe_tick();
    let (readings, theta_hat_std) = estimation.law_readings(&obs.readings, held);
    let d = reference.sample(t);
    let mut supervisor = supervisor;
    // The law tracks the supervisor's re-planned reference while it blends back after a recovery;
    // the tick logs the reference's own θ_d and the error from it.
    let target = match supervisor.as_deref_mut() {
        Some(s) => s.desired(t, d),
        None => d,
    };
    let mut out = law.command(&readings, &target.theta, &target.theta_dot);
    if let Some(s) = supervisor {
        if let Some(detection) = s.review(t, &readings, &d, &mut out.omega_c) {
            let e = LoopEvent::Detected { t, detection };
            push_event(events, e);
            observer.event(&e, &*plant);
        }
    }
    let tick = Tick {
        t,
        theta: obs.theta,
        theta_sensed: obs.readings.theta,
        theta_hat: readings.theta,
        theta_hat_std,
        theta_d: d.theta,
        theta_d_dot: d.theta_dot,
        e: [
            obs.theta[0] - d.theta[0],
            obs.theta[1] - d.theta[1],
            obs.theta[2] - d.theta[2],
        ],
        omega_c: out.omega_c,
        omega: obs.omega,
        tension: obs.tension,
        config_a: out.config_a,
        config_b: out.config_b,
        filter_config: estimation.estimate().map(|e| (e.config_a, e.config_b)),
        contact: obs.spreader_contact,
    };
    if let Some(ticks) = ticks {
        ticks.push(tick);
    }
    observer.tick(&tick, &*plant);
    out.omega_c
}

/// Table III's statistics of |θ_i − θ_di| (deg) over a set of ticks.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ErrorStats {
    /// max |e_i| (deg).
    pub max_deg: [f64; 3],
    /// mean |e_i| (deg).
    pub mean_deg: [f64; 3],
    /// standard deviation of |e_i| about its mean (deg).
    pub std_deg: [f64; 3],
}

/// The end effector's tracking error over the ticks from time `from`: max and mean of
/// |K(θ) − K(θ_d)| (m), K by the forward kinematics of the crane `points` (Eq. 1).
pub fn end_effector_error(
    points: &lsms_control::CranePoints,
    ticks: &[Tick],
    from: f64,
) -> [f64; 2] {
    let k = |th: &[f64; 3]| lsms_control::geometry::forward_kinematics(points, th).k;
    let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    for t in ticks.iter().filter(|t| t.t >= from) {
        let e = (k(&t.theta) - k(&t.theta_d)).norm();
        max = max.max(e);
        sum += e;
        n += 1;
    }
    [max, if n > 0 { sum / n as f64 } else { 0.0 }]
}

/// Table III's statistics over the ticks with t ≥ `from` (s).
pub fn error_stats(ticks: &[Tick], from: f64) -> ErrorStats {
    let mut acc = ErrorAccumulator::new(from);
    for t in ticks {
        acc.add(t);
    }
    acc.stats()
}

/// [`error_stats`] taken in tick by tick (from a log, or live by an [`Observer`]): the same sums in
/// the same order, so the same statistics bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorAccumulator {
    from: f64,
    max: [f64; 3],
    sum: [f64; 3],
    sum2: [f64; 3],
    n: usize,
}

impl ErrorAccumulator {
    /// Nothing taken in yet; ticks before `from` (s) will be left out.
    pub fn new(from: f64) -> Self {
        ErrorAccumulator {
            from,
            max: [0.0; 3],
            sum: [0.0; 3],
            sum2: [0.0; 3],
            n: 0,
        }
    }

    /// Take in tick `t` (left out if before `from`).
    #[inline]
    pub fn add(&mut self, t: &Tick) {
        if !(t.t >= self.from) {
            return;
        }
        self.n += 1;
        for j in 0..3 {
            let a = t.e[j].abs().to_degrees();
            self.max[j] = self.max[j].max(a);
            self.sum[j] += a;
            self.sum2[j] += a * a;
        }
    }

    /// The statistics of the ticks taken in.
    pub fn stats(&self) -> ErrorStats {
        let n = self.n.max(1) as f64;
        let mean = self.sum.map(|s| s / n);
        let mut std = [0.0; 3];
        for j in 0..3 {
            std[j] = (self.sum2[j] / n - mean[j] * mean[j]).max(0.0).sqrt();
        }
        ErrorStats {
            max_deg: self.max,
            mean_deg: mean,
            std_deg: std,
        }
    }
}

/// A configuration change: believed by the controller, or of contact in the plant.
#[derive(Clone, Debug, PartialEq)]
pub struct Switch {
    /// Time of the first tick in the new state (s).
    pub t: f64,
    /// θ1, θ2 at that tick (deg, true angles).
    pub theta_deg: [f64; 2],
    /// Which cable.
    pub cable: Cable,
    /// The change, e.g. "a->b".
    pub change: String,
    /// Whether the controller believed it (true) or the plant's contact changed (false).
    pub believed: bool,
}

fn config_b_from_contact(c: &[bool; 3]) -> char {
    match CableBConfig::from_contacts(c[1], c[2]) {
        Some(b) => b.letter(),
        None => '?',
    }
}

/// The switch log (Table IV in time): believed configuration changes and plant contact changes.
pub fn switches(ticks: &[Tick]) -> Vec<Switch> {
    let mut log = SwitchLog::default();
    for t in ticks {
        log.add(t);
    }
    log.into_switches()
}

/// [`switches`] built tick by tick (from a log, or live by an [`Observer`]).
#[derive(Clone, Debug, Default)]
pub struct SwitchLog {
    prev: Option<Tick>,
    out: Vec<Switch>,
}

impl SwitchLog {
    /// Take in tick `q`: the switches between the tick before and `q`.
    pub fn add(&mut self, q: &Tick) {
        if let Some(p) = self.prev.replace(*q) {
            push_switches(&p, q, &mut self.out);
        }
    }

    /// The switches so far, in time order.
    pub fn switches(&self) -> &[Switch] {
        &self.out
    }

    /// The switches, in time order.
    pub fn into_switches(self) -> Vec<Switch> {
        self.out
    }
}

/// Push the switches from tick `p` to the next tick `q` onto `out`.
fn push_switches(p: &Tick, q: &Tick, out: &mut Vec<Switch>) {
    let at = [q.theta[1].to_degrees(), q.theta[2].to_degrees()];
    let mut push = |cable, from: char, to: char, believed| {
        if from != to {
            out.push(Switch {
                t: q.t,
                theta_deg: at,
                cable,
                change: format!("{from}->{to}"),
                believed,
            })
        }
    };
    push(Cable::A, p.config_a.letter(), q.config_a.letter(), true);
    push(Cable::B, p.config_b.letter(), q.config_b.letter(), true);
    let ca = |c: &[bool; 3]| if c[0] { 'b' } else { 'a' };
    push(Cable::A, ca(&p.contact), ca(&q.contact), false);
    push(
        Cable::B,
        config_b_from_contact(&p.contact),
        config_b_from_contact(&q.contact),
        false,
    );
}

/// The physics twin with the wrap-model cables as a [`Plant`], with the end effector K of its
/// model for the scene.
#[derive(Clone)]
pub struct TwinPlant {
    /// The twin.
    pub twin: Twin,
    /// K in the forearm frame {2}.
    pub k_local: Vec3,
}

impl TwinPlant {
    /// Build the twin of `model` with `opts`.
    pub fn new(model: &CraneModel, opts: TwinOptions) -> Result<Self, TwinError> {
        Ok(TwinPlant {
            twin: Twin::new(model, opts)?,
            k_local: model.point(Point::K),
        })
    }

    /// A plant with fresh data of a shared twin model.
    pub fn from_model(model: Arc<TwinModel>, crane: &CraneModel) -> Self {
        TwinPlant {
            twin: Twin::from_model(model),
            k_local: crane.point(Point::K),
        }
    }
}

impl Driven for TwinPlant {
    fn drive(
        &mut self,
        theta: &[f64; 3],
        theta_dot: &[f64; 3],
        tension: &[f64; 2],
    ) -> Result<(), PlantError> {
        Ok(self.twin.prescribed_step(theta, theta_dot, tension)?)
    }
}

impl Plant for TwinPlant {
    fn dt(&self) -> f64 {
        self.twin.dt()
    }
    fn motor_speed_limits(&self) -> Option<[f64; 3]> {
        self.twin.motor_speed_limits()
    }
    fn step_paths(&self) -> Option<StepPathCounts> {
        Some(self.twin.step_paths())
    }
    fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), PlantError> {
        Ok(self.twin.step(omega_c)?)
    }
    fn hooked(&self) -> Option<lsms_twin::twin::hook::HookedPayload> {
        self.twin.hooked()
    }
    fn structure_loads(&self) -> Option<lsms_twin::twin::loads::StructureLoads> {
        self.twin.structure_loads()
    }
    fn tension(&self) -> [f64; 2] {
        self.twin.state().tension
    }
    fn observe_tick(&self) -> TickObservation {
        // The fields `observe` takes from the state, without the contact measures.
        let s = self.twin.state();
        TickObservation {
            theta: s.theta,
            readings: Readings {
                t: s.t,
                theta: s.theta_sensed,
                omega: s.omega,
                tension: s.tension,
            },
            omega: s.omega,
            tension: s.tension,
            spreader_contact: Pulley::SPREADERS.map(|p| s.pulley(p).in_contact),
        }
    }
    fn observe(&self) -> Observation {
        self.twin.observation()
    }
    fn inject(&mut self, fault: &Fault) -> Result<(), PlantError> {
        match *fault {
            Fault::Cut(c) => self.twin.cut_cable(c),
            Fault::Stall(m) => self.twin.stall_motor(m.index()),
            Fault::EncoderStuck(j) => self.twin.freeze_encoder(j),
            Fault::EncoderSpike(j) => self.twin.spike_encoder(j, ENCODER_SPIKE_DEG.to_radians()),
            Fault::PayloadDrop => self.twin.drop_payload(),
            Fault::Pick { kg, spill_kg_s } => self.twin.pick(kg, spill_kg_s)?,
            Fault::Release => {
                self.twin.release()?;
            }
        }
        Ok(())
    }
    fn scene(&self) -> Scene {
        let s = self.twin.state();
        let mut path = [[Vec3::zeros(); MAX_SCENE_PATH]; 2];
        let mut n_path = [0usize; 2];
        for c in 0..2 {
            let pts = s.paths[c].points();
            let n = pts.len().min(MAX_SCENE_PATH);
            path[c][..n].copy_from_slice(&pts[..n]);
            n_path[c] = n;
        }
        let fore = self.twin.body_pose(2);
        Scene {
            link_poses: [self.twin.body_pose(0), self.twin.body_pose(1), fore],
            path,
            n_path,
            pulley_contact: s.pulleys.map(|p| p.in_contact),
            tension: s.tension,
            k: (fore * nalgebra::Point3::from(self.k_local)).coords,
            hooked: self.twin.hooked().map(|h| h.position),
        }
    }
}
