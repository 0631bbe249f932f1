//! A study and its runs: what is fixed for the whole study (the nominal crane, the controller's belief,
//! the reference, the dispersions, the seed), and one run k flown on the hardware-profile twin of its
//! dispersed crane, reduced to one row of figures.

use crate::dispersion::Dispersions;
use crate::draw::{dispersed_crane, draw, realized_epsilon, Draw, MOVED_POINTS};
use lsms_control::bounds::{theorem1, theorem2_for, Theorem2Inputs};
use lsms_control::trajectory::Trajectory;
use lsms_control::{Controller, Gains, Joint, Pulley};
use lsms_model::belief::CableGeometry;
use lsms_model::CraneModel;
use lsms_sim::estimation::EstimationSpec;
use lsms_sim::profile::{ProfileKind, HARDWARE_SPEED_ERROR, THEOREM_MU};
use lsms_sim::reference::Reference;
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::{switches, ErrorAccumulator, Observer, Plant, Run, Switch, SwitchLog, Tick};
use lsms_sim::spec::{
    Belief, LawKind, LawSpec, PlantKind, PlantOverrides, ReferenceSpec, RunOutputs, RunSpec,
    Scenario, SpecError,
};
use lsms_twin::twin::LUNAR_GRAVITY;
use lsms_twin::{MotorModel, SpeedError};
use std::sync::Arc;
use std::time::Instant;

/// What a study flies: one of the paper's tests or a trajectory file.
#[derive(Clone, Debug, PartialEq)]
pub enum StudyReference {
    /// A test of the suite (Section IV), time-compressed by `time_scale` (1 = the full test).
    Test {
        /// The test.
        test: SuiteTest,
        /// Time compression (1 = the paper's test).
        time_scale: f64,
    },
    /// A trajectory read from a file (its name, for reports).
    File(String),
}

impl StudyReference {
    /// The reference's name in reports (`all`, `shoulder@0.5`, `file:NAME`).
    pub fn key(&self) -> String {
        match self {
            StudyReference::Test { test, time_scale } if *time_scale == 1.0 => test.key().into(),
            StudyReference::Test { test, time_scale } => format!("{}@{time_scale}", test.key()),
            StudyReference::File(name) => format!("file:{name}"),
        }
    }
}

/// Most runs one study may have (a larger study is refused before it starts): a row is about 600
/// bytes in memory, and a local study or a merge holds every row, so 2·10⁶ runs take about 1.2 GB.
pub const MAX_RUNS: u64 = 2_000_000;

/// Everything fixed for a study: built once, shared by every run (and every thread).
#[derive(Clone, Debug)]
pub struct Study {
    /// The nominal crane (the URDF): what the controller believes, and what each run disperses.
    pub crane: CraneModel,
    /// The nominal run: the paper's controller believing the nominal model (Gains::PAPER, point
    /// pulleys or the nominal sheaves), the hardware twin of the nominal crane, the trajectory;
    /// each run k is this specification on its dispersed crane ([`RunSpec::disperse`]).
    spec: RunSpec,
    /// Where the trajectory came from.
    pub reference: StudyReference,
    /// The dispersions.
    pub dispersions: Dispersions,
    /// The study's seed.
    pub seed: u64,
    /// Number of runs.
    pub runs: u64,
    /// Whether a nominal loop the stability analysis finds unstable flies anyway.
    force: bool,
}

/// Why a study could not be set up.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct StudyError(pub String);

impl Study {
    /// A study of `runs` runs of `trajectory` on dispersed copies of `crane`, flown by the paper's law
    /// believing the nominal crane with `cables` (point pulleys or its sheaves), the trajectory checked
    /// against the nominal crane's motor limits (a trajectory the nominal motors cannot fly is refused
    /// before any run) and the nominal loop against the stability analysis (refused when unstable,
    /// unless `force`).
    #[allow(
        clippy::too_many_arguments,
        reason = "a study's inputs, each checked here once"
    )]
    pub fn new(
        crane: CraneModel,
        trajectory: Trajectory,
        reference: StudyReference,
        dispersions: Dispersions,
        seed: u64,
        runs: u64,
        cables: CableGeometry,
        force: bool,
    ) -> Result<Study, StudyError> {
        if runs == 0 || runs > MAX_RUNS {
            return Err(StudyError(format!(
                "--runs {runs} must be in [1, {MAX_RUNS}]"
            )));
        }
        dispersions.check().map_err(|e| StudyError(e.0))?;
        let belief = Belief::new(&crane, 0.0, cables, Gains::PAPER)
            .map_err(|e| StudyError(format!("the controller's model: {e}")))?;
        let shared = Arc::new(crane.clone());
        let spec = RunSpec::builder(
            shared,
            ReferenceSpec::Trajectory {
                name: reference.key(),
                trajectory: Arc::new(trajectory),
            },
        )
        .belief(belief)
        .profile(ProfileKind::Hardware)
        .plant(PlantKind::Twin(lsms_sim::spec::CableKind::Wrap))
        .force(force)
        .build()
        .map_err(|e| match e {
            SpecError::MotorLimits(e) => StudyError(format!(
                "{}: the motors cannot fly this trajectory: {e}",
                reference.key()
            )),
            other => StudyError(format!("{}: {other}", reference.key())),
        })?;
        Ok(Study {
            crane,
            spec,
            reference,
            dispersions,
            seed,
            runs,
            force,
        })
    }

    /// The same study flown by `law` through `estimation` (every run on the same draws), its
    /// nominal loop checked again with that law (refused when unstable, unless the study was
    /// forced).
    pub fn with_loop(
        mut self,
        law: impl Into<LawSpec>,
        estimation: EstimationSpec,
    ) -> Result<Study, StudyError> {
        let refused = |e: SpecError| StudyError(format!("{}: {e}", self.reference.key()));
        let spec = self.spec.with_loop(law, estimation).map_err(refused)?;
        if !self.force {
            spec.refuse_unstable(&*spec.law()).map_err(refused)?;
        }
        self.spec = spec;
        Ok(self)
    }

    /// The law every run flies with its parameters, as reports print it.
    pub fn law_description(&self) -> String {
        self.spec.law().describe()
    }

    /// The law every run flies, and the estimator it acts through.
    pub fn loop_kind(&self) -> (LawKind, &EstimationSpec) {
        (self.spec.law_kind(), self.spec.estimation())
    }

    /// The paper's controller on the nominal model, as every run flies it.
    pub fn controller(&self) -> &Controller {
        self.spec.belief().controller()
    }

    /// The cable geometry the controller believes in.
    pub fn cables(&self) -> CableGeometry {
        self.spec.belief().cables()
    }

    /// The trajectory flown by every run.
    pub fn trajectory(&self) -> &dyn Reference {
        self.spec.path()
    }

    /// The draw of run k.
    pub fn draw(&self, k: u64) -> Result<Draw, String> {
        draw(
            &self.dispersions,
            &self.crane,
            HARDWARE_SPEED_ERROR,
            self.seed,
            k,
        )
    }

    /// The dispersed crane of run k (what [`Study::fly`] flies), or why it has none.
    pub fn crane_of(&self, k: u64) -> Result<CraneModel, String> {
        dispersed_crane(&self.crane, &self.draw(k)?)
    }

    /// Fly run k with `observer` watching (a recorder, a progress line, or `()`), and return its row,
    /// the dispersed crane and the run's log (None when the draw or the crane failed).
    pub fn fly(&self, k: u64, observer: &mut dyn Observer) -> Flight {
        self.flight(k, observer, true)
    }

    /// [`Study::fly`], keeping the run's tick log if `log` (the row's figures are taken from the
    /// ticks as they come either way, so the row is the same bit for bit).
    fn flight(&self, k: u64, observer: &mut dyn Observer, log: bool) -> Flight {
        let start = Instant::now();
        let mut row = RunRow::failed(k, String::new());
        let d = match self.draw(k) {
            Ok(d) => d,
            Err(e) => {
                row.error = e;
                return Flight::failed(row, start);
            }
        };
        row.twin_seed = d.twin_seed;
        row.set_draw(&d);
        let crane = match dispersed_crane(&self.crane, &d) {
            Ok(c) => c,
            Err(e) => {
                row.error = e;
                return Flight::failed(row, start);
            }
        };
        let eps = realized_epsilon(
            &self.controller().model,
            &crane.analytic(),
            &self.crane.envelope,
        );
        row.values[col::EPSILON] = eps;
        let overrides = PlantOverrides {
            motors: Some(MotorModel::FirstOrder {
                tau: d.motor_lag_s,
                speed_error: SpeedError {
                    bound: d.delta_bar,
                    period: 4.0,
                },
            }),
            initial_offset: Some(d.initial_offset_deg.map(f64::to_radians)),
            ..PlantOverrides::default()
        };
        let crane = Arc::new(crane);
        let spec = Scenario::new(d.payload_kg, LUNAR_GRAVITY, None).and_then(|scenario| {
            self.spec
                .disperse(Arc::clone(&crane), scenario, overrides, d.twin_seed)
        });
        let spec = match spec {
            Ok(s) => {
                let outputs = RunOutputs {
                    tick_log: log,
                    ..s.outputs()
                };
                s.with_outputs(outputs)
            }
            Err(e) => {
                row.error = format!("the run of the dispersed crane: {e}");
                return Flight::failed(row, start);
            }
        };
        // The loop's stability predicted before flight, for the row (NaN where the linear model
        // cannot take a pose, e.g. a cable slack at rest there).
        if let Ok(Some(check)) = spec.stability_check() {
            row.values[col::STABILITY_MODULUS] = check.worst_modulus;
            row.values[col::STABILITY_GROWTH] =
                check.worst_modulus.ln() * spec.control().control_hz;
        }
        let mut law = spec.law();
        let mut watch = RunWatch::new(self.trajectory().start_time(), &self.controller().gains);
        let flown = {
            let mut both = Both(&mut watch, observer);
            spec.fly(&mut *law, &mut both)
        };
        let run = match flown {
            Ok(f) => f.run,
            Err(e) => {
                row.error = format!("the twin of the dispersed crane: {e}");
                return Flight::failed(row, start);
            }
        };
        self.fill(&mut row, &d, &run, &watch);
        if let Some(e) = &run.error {
            row.error = format!("the run stopped: {e}");
        }
        row.values[col::WALL_S] = start.elapsed().as_secs_f64();
        Flight {
            row,
            crane: Some(crane),
            run: Some(run),
        }
    }

    /// The row of run k (flown without keeping its log).
    pub fn row(&self, k: u64) -> RunRow {
        let fly = || self.flight(k, &mut (), false).row;
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(fly)) {
            Ok(r) => r,
            Err(p) => {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown panic".into());
                RunRow::failed(k, format!("the run panicked: {msg}"))
            }
        }
    }

    /// The figures of a flown run: Table III statistics, hold errors, Theorem 1–2 bounds, cables
    /// (from what `watch` took in of its ticks and steps).
    fn fill(&self, row: &mut RunRow, d: &Draw, run: &Run, watch: &RunWatch) {
        let stats = watch.errors.stats();
        let peaks = &watch.peaks;
        let v = &mut row.values;
        v[col::MAX_E..col::MAX_E + 3].copy_from_slice(&stats.max_deg);
        v[col::MEAN_E..col::MEAN_E + 3].copy_from_slice(&stats.mean_deg);
        v[col::STD_E..col::STD_E + 3].copy_from_slice(&stats.std_deg);
        v[col::HOLD_E..col::HOLD_E + 3].copy_from_slice(&peaks.hold_deg);
        let theta_d_bar = peaks.theta_d_bar;
        // The initial error the plant actually started with (the drawn offset, plus the sag of the
        // twin's static start): the first tick's.
        let off = watch.first_e.unwrap_or([0.0; 3]);
        let ctl = self.controller();
        let t1 = theorem1(
            ctl.model.act.i0,
            ctl.gains.kappa0,
            d.delta_bar[0],
            THEOREM_MU,
            off[0],
        );
        let t2 = theorem2_for(
            ctl,
            &self.crane.envelope,
            &Theorem2Inputs {
                epsilon: v[col::EPSILON],
                xi: THEOREM_MU,
                mu: THEOREM_MU,
                delta_bar: d.delta_bar[1].hypot(d.delta_bar[2]),
                theta_d_bar,
                e_initial: off[1].hypot(off[2]),
            },
        );
        // Eq. (38), (41): the exponential phase starts at the initial error, the ultimate bound holds
        // after it; over the whole run the error is bounded by the larger of the two.
        let b0 = t1.ultimate_bound.max(off[0].abs());
        let b12 = t2.ultimate_bound.max(off[1].hypot(off[2]));
        let (m0, m12) = (peaks.e0, peaks.e12);
        v[col::BOUND_E0] = b0.to_degrees();
        v[col::MEASURED_E0] = m0.to_degrees();
        v[col::BOUND_E12] = b12.to_degrees();
        v[col::MEASURED_E12] = m12.to_degrees();
        v[col::SETTLED_E0] = peaks.e0_settled.to_degrees();
        v[col::SETTLED_E12] = peaks.e12_settled.to_degrees();
        v[col::MIN_TENSION] = watch.min_tension;
        v[col::SWITCH_LAG] = switch_lag(watch.switches.switches());
        row.slack_steps = watch.slack_steps;
        row.theorem1_met = t1.conditions_met;
        row.theorem2_met = t2.conditions_met && t2.gain_ratio_ok;
        row.inside_bound = run.error.is_none() && m0 <= b0 && m12 <= b12;
    }
}

/// The largest values over a run's ticks that its row takes, taken in tick by tick. Each is the
/// fold `max(…max(max(0, x_1), x_2)…, x_n)` in tick order that a pass over the log computed, so the
/// figures are the same bit for bit.
struct TickPeaks {
    /// max |e_j| (deg) over the ticks where θ_d is at rest (every |θ̇_dj| < 10⁻¹²).
    hold_deg: [f64; 3],
    /// max ‖(θ̇_d1, θ̇_d2)‖ (rad/s).
    theta_d_bar: f64,
    /// max |e0| (rad).
    e0: f64,
    /// max ‖(e1, e2)‖ (rad).
    e12: f64,
    /// The times from which the settled maxima are taken (s): for e0 and for (e1, e2).
    settle: [f64; 2],
    /// max |e0| from `settle[0]` on (rad).
    e0_settled: f64,
    /// max ‖(e1, e2)‖ from `settle[1]` on (rad).
    e12_settled: f64,
}

/// The times (s) from which a run's error is in its ultimate phase: 5/κ0 after `t0` for the waist
/// and 5/min(κ1, κ2) for shoulder and elbow, when Lemma 1's decay e^{−κt} has taken an initial
/// error to e^{−5} (0.7 %) of itself.
pub fn settle_times(t0: f64, gains: &Gains) -> [f64; 2] {
    [
        t0 + 5.0 / gains.kappa0,
        t0 + 5.0 / gains.kappa1.min(gains.kappa2),
    ]
}

impl TickPeaks {
    /// Nothing taken in yet; the settled maxima from the times `settle` on.
    fn new(settle: [f64; 2]) -> TickPeaks {
        TickPeaks {
            hold_deg: [0.0; 3],
            theta_d_bar: 0.0,
            e0: 0.0,
            e12: 0.0,
            settle,
            e0_settled: 0.0,
            e12_settled: 0.0,
        }
    }

    /// Take in tick `t`.
    #[inline]
    fn add(&mut self, t: &Tick) {
        if t.theta_d_dot.iter().all(|r| r.abs() < 1e-12) {
            for j in 0..3 {
                self.hold_deg[j] = f64::max(self.hold_deg[j], t.e[j].abs().to_degrees());
            }
        }
        self.theta_d_bar = f64::max(self.theta_d_bar, t.theta_d_dot[1].hypot(t.theta_d_dot[2]));
        let (e0, e12) = (t.e[0].abs(), t.e[1].hypot(t.e[2]));
        self.e0 = f64::max(self.e0, e0);
        self.e12 = f64::max(self.e12, e12);
        if t.t >= self.settle[0] {
            self.e0_settled = f64::max(self.e0_settled, e0);
        }
        if t.t >= self.settle[1] {
            self.e12_settled = f64::max(self.e12_settled, e12);
        }
    }
}

/// A flown run: its row, and (unless the draw or crane failed) the crane and the log.
pub struct Flight {
    /// The run's row.
    pub row: RunRow,
    /// The dispersed crane flown.
    pub crane: Option<Arc<CraneModel>>,
    /// The log of every control tick.
    pub run: Option<Run>,
}

impl Flight {
    fn failed(mut row: RunRow, start: Instant) -> Flight {
        row.values[col::WALL_S] = start.elapsed().as_secs_f64();
        Flight {
            row,
            crane: None,
            run: None,
        }
    }
}

/// Two observers fed in turn (the run's watch and the caller's).
struct Both<'a>(&'a mut RunWatch, &'a mut dyn Observer);

impl Observer for Both<'_> {
    fn tick(&mut self, tick: &Tick, plant: &dyn Plant) {
        self.0.tick(tick, plant);
        self.1.tick(tick, plant);
    }
    fn step(&mut self, plant: &dyn Plant) {
        self.0.step(plant);
        self.1.step(plant);
    }
}

/// Watches a run for its row: every control tick (Table III statistics, peaks, the first tick's
/// error, the switch log) and every physics step (the smallest cable tension, the steps with a
/// slack cable). The row is filled from it alone, so a run flown without its log
/// ([`Study::row`]) gives the row of the run flown with it ([`Study::fly`]).
struct RunWatch {
    errors: ErrorAccumulator,
    peaks: TickPeaks,
    /// e of the first tick (rad).
    first_e: Option<[f64; 3]>,
    switches: SwitchLog,
    min_tension: f64,
    slack_steps: u64,
}

impl RunWatch {
    /// Nothing seen yet; Table III's statistics over the ticks from `t0` (s), the settled maxima
    /// from [`settle_times`] of `t0` and the law's `gains`.
    fn new(t0: f64, gains: &Gains) -> Self {
        RunWatch {
            errors: ErrorAccumulator::new(t0),
            peaks: TickPeaks::new(settle_times(t0, gains)),
            first_e: None,
            switches: SwitchLog::default(),
            min_tension: f64::INFINITY,
            slack_steps: 0,
        }
    }
}

impl Observer for RunWatch {
    fn tick(&mut self, tick: &Tick, _plant: &dyn Plant) {
        self.errors.add(tick);
        self.peaks.add(tick);
        self.first_e.get_or_insert(tick.e);
        self.switches.add(tick);
    }
    fn step(&mut self, plant: &dyn Plant) {
        let tension = plant.tension();
        let t = tension[0].min(tension[1]);
        self.min_tension = self.min_tension.min(t);
        if t <= 0.0 {
            self.slack_steps += 1;
        }
    }
}

/// The largest lag (deg) between a configuration change the controller believed and the plant's
/// contact change of the same cable and kind nearest in time: |Δθ1| for cable A, |Δθ2| for B. 0 when
/// nothing switched; NaN when a believed switch has no plant counterpart.
pub fn switch_lag_deg(ticks: &[Tick]) -> f64 {
    switch_lag(&switches(ticks))
}

/// [`switch_lag_deg`] of a run's switch log `sw`.
fn switch_lag(sw: &[Switch]) -> f64 {
    let mut lag = 0.0f64;
    for b in sw.iter().filter(|s| s.believed) {
        let j = match b.cable {
            lsms_control::Cable::A => 0,
            lsms_control::Cable::B => 1,
        };
        let nearest = sw
            .iter()
            .filter(|p| !p.believed && p.cable == b.cable && p.change == b.change)
            .min_by(|x, y| (x.t - b.t).abs().total_cmp(&(y.t - b.t).abs()));
        match nearest {
            Some(p) => lag = lag.max((p.theta_deg[j] - b.theta_deg[j]).abs()),
            None => return f64::NAN,
        }
    }
    lag
}

/// Indices of the f64 columns of [`RunRow::values`].
pub mod col {
    /// First of the 16 point shifts (A x, A z, B x, B z, D x, D y, …, J y).
    pub const SHIFT: usize = 0;
    /// First of the radii of D, F, H, I.
    pub const RADIUS: usize = 16;
    /// EA of A, B.
    pub const EA: usize = 20;
    /// Damping of A, B.
    pub const DAMPING: usize = 22;
    /// Payload.
    pub const PAYLOAD: usize = 24;
    /// Motor lag.
    pub const LAG: usize = 25;
    /// δ̄ of the three motors.
    pub const DELTA: usize = 26;
    /// Initial offsets.
    pub const OFFSET: usize = 29;
    /// Factor on the encoders' noise.
    pub const ENCODER_NOISE: usize = 32;
    /// Latency added to the encoders.
    pub const ENCODER_LATENCY: usize = 33;
    /// Factor on the encoders' sample rate.
    pub const ENCODER_RATE: usize = 34;
    /// Drawn: factor on the motor encoders' declared quantum.
    pub const MOTOR_QUANTUM: usize = 35;
    /// Drawn: noise σ added to the load cells' declared noise (N).
    pub const LOAD_CELL_NOISE: usize = 36;
    /// Number of drawn columns (every column before it is a drawn value).
    pub const N_DRAWN: usize = 37;
    /// Realized ε of Assumption 4.
    pub const EPSILON: usize = 37;
    /// max |e_i|.
    pub const MAX_E: usize = 38;
    /// mean |e_i|.
    pub const MEAN_E: usize = 41;
    /// std |e_i|.
    pub const STD_E: usize = 44;
    /// Position-hold max |e_i|.
    pub const HOLD_E: usize = 47;
    /// Theorem 1 bound.
    pub const BOUND_E0: usize = 50;
    /// Measured max |e0|.
    pub const MEASURED_E0: usize = 51;
    /// Theorem 2 bound.
    pub const BOUND_E12: usize = 52;
    /// Measured max ‖(e1, e2)‖.
    pub const MEASURED_E12: usize = 53;
    /// Smallest tension.
    pub const MIN_TENSION: usize = 54;
    /// Switch lag.
    pub const SWITCH_LAG: usize = 55;
    /// Largest |z| of the run's linearized sampled loop along the trajectory (before flight).
    pub const STABILITY_MODULUS: usize = 56;
    /// Its continuous-equivalent growth rate ln|z| · f (1/s).
    pub const STABILITY_GROWTH: usize = 57;
    /// Result: max |e0| after the initial error's decay ([`super::settle_times`]) (deg).
    pub const SETTLED_E0: usize = 58;
    /// Result: max ‖(e1, e2)‖ after the initial error's decay (deg).
    pub const SETTLED_E12: usize = 59;
    /// Wall time.
    pub const WALL_S: usize = 60;
    /// Number of f64 columns.
    pub const N: usize = 61;
}

/// Name and meaning of each f64 column of [`RunRow::values`], in order.
pub fn value_columns() -> Vec<(String, String)> {
    let mut out = Vec::with_capacity(col::N);
    for p in MOVED_POINTS {
        let axes = match p {
            lsms_control::Point::A | lsms_control::Point::B => ["x", "z"],
            _ => ["x", "y"],
        };
        for a in axes {
            out.push((
                format!("shift_{}_{a}_m", p.letter().to_ascii_lowercase()),
                format!("drawn: shift of point {p} along {a} of its carrier's frame (m)"),
            ));
        }
    }
    for p in Pulley::ALL {
        out.push((
            format!("radius_{}_m", p.point().letter().to_ascii_lowercase()),
            format!("drawn: radius of pulley {p} (m)"),
        ));
    }
    for c in ["a", "b"] {
        out.push((
            format!("ea_{c}_n"),
            format!("drawn: EA of cable {} (N)", c.to_uppercase()),
        ));
    }
    for c in ["a", "b"] {
        out.push((
            format!("damping_{c}_ns"),
            format!("drawn: axial damping of cable {} (N s)", c.to_uppercase()),
        ));
    }
    out.push(("payload_kg".into(), "drawn: payload at K (kg)".into()));
    out.push((
        "motor_lag_s".into(),
        "drawn: motor lag τ of the three motors (s)".into(),
    ));
    for m in ["0", "a", "b"] {
        out.push((
            format!("delta_bar_{m}_rad_s"),
            format!(
                "drawn: speed-error amplitude δ̄ of motor {} (rad/s, Assumption 5)",
                m.to_uppercase()
            ),
        ));
    }
    for j in Joint::ALL {
        out.push((
            format!("offset_{}_deg", j.index()),
            format!("drawn: initial offset of θ{} from θ_d(t0) (deg)", j.index()),
        ));
    }
    out.push((
        "encoder_noise_scale".into(),
        "drawn: factor on the joint encoders' declared noise σ".into(),
    ));
    out.push((
        "encoder_latency_s".into(),
        "drawn: latency added to the joint encoders' declared latency (s)".into(),
    ));
    out.push((
        "encoder_rate_scale".into(),
        "drawn: factor on the joint encoders' declared sample rate".into(),
    ));
    out.push((
        "motor_encoder_quantum_scale".into(),
        "drawn: factor on the motor encoders' declared quantum".into(),
    ));
    out.push((
        "load_cell_noise_n".into(),
        "drawn: noise σ added to the load cells' declared noise (N)".into(),
    ));
    out.push((
        "epsilon".into(),
        "derived: tolerance ε of Assumption 4 (Eq. 28) of the nominal model against this crane"
            .into(),
    ));
    for (prefix, what) in [
        ("max_e", "max |e_i| (deg), Table III"),
        ("mean_e", "mean |e_i| (deg), Table III"),
        ("std_e", "std |e_i| (deg), Table III"),
        (
            "hold_e",
            "max |e_i| while θ_d is at rest (deg), position hold",
        ),
    ] {
        for j in 0..3 {
            out.push((
                format!("{prefix}{j}_deg"),
                format!("result: {what}, joint {j}"),
            ));
        }
    }
    out.push((
        "bound_e0_deg".into(),
        "result: Theorem 1 bound max(|e0(t0)|, i0 δ̄0/(κ0 μ0)) (deg), Eq. (38)".into(),
    ));
    out.push(("measured_e0_deg".into(), "result: max |e0| (deg)".into()));
    out.push((
        "bound_e12_deg".into(),
        "result: Theorem 2 bound max(‖e(t0)‖, ultimate bound) of ‖(e1, e2)‖ (deg), Eq. (41)".into(),
    ));
    out.push((
        "measured_e12_deg".into(),
        "result: max ‖(e1, e2)‖ (deg)".into(),
    ));
    out.push((
        "min_tension_n".into(),
        "result: smallest tension of A and B over every physics step (N)".into(),
    ));
    out.push((
        "switch_lag_deg".into(),
        "result: largest lag between a believed switch and the plant's contact change (deg)".into(),
    ));
    out.push((
        "stability_max_modulus".into(),
        "predicted: largest |z| of this crane's linearized sampled loop under the study's law at \
         25 poses along the trajectory, before flight (lsms stability); >= 1: unstable"
            .into(),
    ));
    out.push((
        "stability_growth_per_s".into(),
        "predicted: the growth rate ln|z| f of that mode (1/s); > 0: unstable".into(),
    ));
    out.push((
        "settled_e0_deg".into(),
        "result: max |e0| from 5/κ0 after the start on, once Lemma 1's decay has taken the initial \
         error to e^-5 of itself: the ultimate phase of Theorem 1 (deg)"
            .into(),
    ));
    out.push((
        "settled_e12_deg".into(),
        "result: max ‖(e1, e2)‖ from 5/min(κ1, κ2) after the start on: the ultimate phase of \
         Theorem 2 (deg)"
            .into(),
    ));
    out.push((
        "wall_s".into(),
        "wall time of the run (s); not reproducible".into(),
    ));
    debug_assert_eq!(out.len(), col::N);
    out
}

/// The f64 columns of a [`RunRow`] as entries of its object, by column name ([`value_columns`]):
/// a non-finite value (one the run has not) is `null`, and `null` reads back as NaN. Reading
/// refuses a missing or unknown column.
pub(crate) mod value_map {
    use super::{col, value_columns};
    use serde::de::Error as _;
    use serde::ser::SerializeMap;
    use serde::{Deserialize, Deserializer, Serializer};
    use std::collections::BTreeMap;

    /// The values as map entries in column order.
    pub fn serialize<S: Serializer>(values: &[f64; col::N], s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(col::N))?;
        for ((name, _), v) in value_columns().iter().zip(values) {
            m.serialize_entry(name, &v.is_finite().then_some(*v))?;
        }
        m.end()
    }

    /// The values from map entries by column name.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; col::N], D::Error> {
        let mut by_name = BTreeMap::<String, Option<f64>>::deserialize(d)?;
        let mut values = [f64::NAN; col::N];
        for ((name, _), v) in value_columns().iter().zip(values.iter_mut()) {
            let got = by_name
                .remove(name)
                .ok_or_else(|| D::Error::custom(format!("the row has no column '{name}'")))?;
            *v = got.unwrap_or(f64::NAN);
        }
        if let Some(extra) = by_name.keys().next() {
            return Err(D::Error::custom(format!("unknown column '{extra}'")));
        }
        Ok(values)
    }
}

/// One run's row: its id, seed, error (empty when it flew), counts, flags and the f64 columns of
/// [`value_columns`] (NaN where a failed run has no value). Serialized (`--json`) as one object of
/// every column by name in the table's order, a value the run has not as `null`
/// (`value_map`), and read back from it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct RunRow {
    /// Run id k.
    pub run: u64,
    /// The twin's seed (sensor noise, speed-error phases).
    pub twin_seed: u64,
    /// Why the run failed; empty when it flew to the end.
    pub error: String,
    /// Physics steps with a slack cable.
    pub slack_steps: u64,
    /// Whether Theorem 1's conditions (Eq. 37) hold for this run.
    pub theorem1_met: bool,
    /// Whether Theorem 2's conditions (Eq. 39, 40) hold for this run.
    pub theorem2_met: bool,
    /// Whether the run flew and max |e0|, max ‖(e1, e2)‖ stayed within both bounds.
    pub inside_bound: bool,
    /// The f64 columns.
    #[serde(flatten, with = "value_map")]
    pub values: [f64; col::N],
}

impl PartialEq for RunRow {
    /// Bit equality of every column but the wall time.
    fn eq(&self, o: &RunRow) -> bool {
        self.run == o.run
            && self.twin_seed == o.twin_seed
            && self.error == o.error
            && self.slack_steps == o.slack_steps
            && self.theorem1_met == o.theorem1_met
            && self.theorem2_met == o.theorem2_met
            && self.inside_bound == o.inside_bound
            && self
                .values
                .iter()
                .zip(o.values.iter())
                .enumerate()
                .all(|(i, (a, b))| i == col::WALL_S || a.to_bits() == b.to_bits())
    }
}

impl RunRow {
    /// A row of run k that failed for `error` (every value NaN).
    pub fn failed(run: u64, error: String) -> RunRow {
        RunRow {
            run,
            twin_seed: 0,
            error,
            slack_steps: 0,
            theorem1_met: false,
            theorem2_met: false,
            inside_bound: false,
            values: [f64::NAN; col::N],
        }
    }

    /// Whether the run flew to the end.
    pub fn ok(&self) -> bool {
        self.error.is_empty()
    }

    /// Copy the drawn values into their columns.
    fn set_draw(&mut self, d: &Draw) {
        let v = &mut self.values;
        for (k, s) in d.shift_m.iter().enumerate() {
            v[col::SHIFT + 2 * k] = s[0];
            v[col::SHIFT + 2 * k + 1] = s[1];
        }
        v[col::RADIUS..col::RADIUS + 4].copy_from_slice(&d.pulley_radius_m);
        v[col::EA..col::EA + 2].copy_from_slice(&d.ea_n);
        v[col::DAMPING..col::DAMPING + 2].copy_from_slice(&d.damping_ns);
        v[col::PAYLOAD] = d.payload_kg;
        v[col::LAG] = d.motor_lag_s;
        v[col::DELTA..col::DELTA + 3].copy_from_slice(&d.delta_bar);
        v[col::OFFSET..col::OFFSET + 3].copy_from_slice(&d.initial_offset_deg);
        v[col::ENCODER_NOISE] = d.encoder_noise_scale;
        v[col::ENCODER_LATENCY] = d.encoder_latency_s;
        v[col::ENCODER_RATE] = d.encoder_rate_scale;
        v[col::MOTOR_QUANTUM] = d.motor_encoder_quantum_scale;
        v[col::LOAD_CELL_NOISE] = d.load_cell_noise_n;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dispersion::Dispersions;
    use lsms_model::default_urdf_path;
    use lsms_sim::runner::error_stats;

    /// A study of `runs` runs of the all-joints test (180 s) with `cables`.
    fn study(runs: u64, cables: CableGeometry) -> Study {
        let crane = CraneModel::from_file(default_urdf_path()).unwrap();
        let scale = 1.0;
        let traj = SuiteTest::All
            .trajectory(scale, &crane.envelope, &crane.limits)
            .unwrap();
        let reference = StudyReference::Test {
            test: SuiteTest::All,
            time_scale: scale,
        };
        Study::new(
            crane,
            traj,
            reference,
            Dispersions::default(),
            1,
            runs,
            cables,
            false,
        )
        .unwrap()
    }

    /// `Study::row` flies without the tick log and reduces the ticks as they come; its rows are
    /// those of `Study::fly`, which keeps the log, bit for bit, and the figures are those of the
    /// passes over the log that filled the row before (`error_stats`, `switch_lag_deg`, the
    /// maxima).
    #[test]
    fn a_row_is_the_same_flown_with_or_without_the_log() {
        for cables in [CableGeometry::Point, CableGeometry::Sheave] {
            let s = study(2, cables);
            for k in 0..2 {
                let row = s.row(k);
                assert!(row.ok(), "run {k}: {}", row.error);
                let flight = s.fly(k, &mut ());
                assert_eq!(row, flight.row, "run {k} ({cables:?})");
                let ticks = &flight.run.as_ref().unwrap().ticks;
                assert!(ticks.len() > 3000);
                let stats = error_stats(ticks, s.trajectory().start_time());
                let v = &row.values;
                for j in 0..3 {
                    assert_eq!(v[col::MAX_E + j].to_bits(), stats.max_deg[j].to_bits());
                    assert_eq!(v[col::MEAN_E + j].to_bits(), stats.mean_deg[j].to_bits());
                    assert_eq!(v[col::STD_E + j].to_bits(), stats.std_deg[j].to_bits());
                }
                let m12 = ticks
                    .iter()
                    .map(|t| t.e[1].hypot(t.e[2]))
                    .fold(0.0, f64::max);
                assert_eq!(v[col::MEASURED_E12].to_bits(), m12.to_degrees().to_bits());
                // The settled maxima: the same fold over the ticks from the settle times on, at
                // most the whole run's, and (the drawn offsets dominating the start) below it.
                let gains = s.controller().gains;
                let [s0, s12] = settle_times(s.trajectory().start_time(), &gains);
                let late = |from: f64, f: &dyn Fn(&Tick) -> f64| {
                    ticks
                        .iter()
                        .filter(|t| t.t >= from)
                        .map(f)
                        .fold(0.0, f64::max)
                };
                let m0s = late(s0, &|t| t.e[0].abs());
                let m12s = late(s12, &|t| t.e[1].hypot(t.e[2]));
                assert_eq!(v[col::SETTLED_E0].to_bits(), m0s.to_degrees().to_bits());
                assert_eq!(v[col::SETTLED_E12].to_bits(), m12s.to_degrees().to_bits());
                assert!(v[col::SETTLED_E0] <= v[col::MEASURED_E0]);
                assert!(v[col::SETTLED_E12] <= v[col::MEASURED_E12]);
                assert!(s0 > s.trajectory().start_time() + 3.9 && s12 > s0 - 3.0);
                let lag = switch_lag_deg(ticks);
                assert_eq!(v[col::SWITCH_LAG].to_bits(), lag.to_bits());
            }
        }
    }
}
