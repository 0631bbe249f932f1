//! `lsms suite` and `lsms run`: the paper's controller flying a plant, with Table III–IV shaped output.

use crate::Failure;
use lsms_control::trajectory::{Trajectory, TrajectoryError};
use lsms_control::{ControlLaw, Gains};
use lsms_model::belief::CableGeometry;
use lsms_model::files::{Output, Outputs};
use lsms_model::CraneModel;
use lsms_record::{RecordOptions, Recorder, Session};
use lsms_sim::estimation::{EstimationSpec, EstimatorKind, ProcessInput, SensorTiming};
use lsms_sim::faults::ScheduledFault;
use lsms_sim::profile::{ProfileKind, THEOREM_MU};
use lsms_sim::reference::SuiteTest;
use lsms_sim::report::{RunSummary, SuiteSummary};
use lsms_sim::runner::{
    error_stats, ErrorStats, LoopEvent, LoopOptions, Observer, Plant, Run, Tick,
};
use lsms_sim::spec::{
    Belief, CableKind, Flight, LawSpec, PlantKind, ReferenceSpec, RunSpec, Scenario, SpecError,
    MAX_GRAVITY, MAX_PAYLOAD_KG, MAX_PHYSICS_HZ, MIN_PHYSICS_HZ, MIN_TIME_SCALE,
};
use lsms_sim::suite::{run_suite, SuiteError, SuiteHooks, SuiteOptions, SuiteReport};
use lsms_twin::twin::{EARTH_GRAVITY, LUNAR_GRAVITY, MARS_GRAVITY};

use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Profile names on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum ProfileArg {
    /// Exact geometry, point pulleys, stiff cables, ideal motors, exact sensing.
    Ideal,
    /// Pulley radii, elastic cables, motor lag and speed error, friction, noise, geometric tolerance.
    Hardware,
}

impl From<ProfileArg> for ProfileKind {
    fn from(p: ProfileArg) -> Self {
        match p {
            ProfileArg::Ideal => ProfileKind::Ideal,
            ProfileArg::Hardware => ProfileKind::Hardware,
        }
    }
}

/// Which plant the controller flies.
#[derive(Clone, Copy, clap::ValueEnum, PartialEq, Eq)]
pub enum PlantArg {
    /// The physics twin (contact physics).
    Twin,
    /// The analytic joint-rate model of Eq. (18)–(20) (the controller's own model of the world).
    Analytic,
}

/// Which of the paper's tests to run.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum TestArg {
    /// Fig. 5.
    Waist,
    /// Fig. 6.
    Shoulder,
    /// Fig. 7.
    Elbow,
    /// Fig. 8.
    All,
}

/// The cable geometry of the controller's analytic model on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// Point pulleys: the paper's model (Tables I–II, Eq. 4–12).
    Point,
    /// Sheaves with the URDF's pulley radii: tangent spans and arcs (lsms_control::sheave).
    Sheave,
}

/// The model's name in reports (`point`, `sheave`).
pub fn model_key(m: ModelArg) -> &'static str {
    CableGeometry::from(m).key()
}

impl From<ModelArg> for CableGeometry {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Point => CableGeometry::Point,
            ModelArg::Sheave => CableGeometry::Sheave,
        }
    }
}

/// The cable model of `--cable`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CableArg {
    /// Massless elastic cables over the pulleys (the wrap model of lsms_twin::cable).
    Wrap,
    /// Chains of rigid beads linked by Rapier rope joints over the pulley colliders.
    Beads,
    /// Rapier's soft-body rope over the pulley colliders (kinematic validation only).
    Rope,
}

/// Options shared by `suite` and `run`.
#[derive(clap::Args)]
pub struct FlyArgs {
    /// The cable geometry of the controller's analytic model (its belief).
    #[arg(long, value_enum, default_value = "point")]
    pub model: ModelArg,
    /// Simulation profile.
    #[arg(long, value_enum, default_value = "hardware")]
    pub profile: ProfileArg,
    /// The plant to fly.
    #[arg(long, value_enum, default_value = "twin")]
    pub plant: PlantArg,
    /// Cable model of the twin plant: the wrap model, or bead chains over pulley colliders.
    #[arg(long, value_enum, default_value = "wrap")]
    pub cable: CableArg,
    /// URDF of the crane (default: the built-in LSMS-L35, as `lsms export-urdf` writes it).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// URDF of the crane the controller believes in (default: the plant's, --urdf); the hardware
    /// profile's ε perturbs this belief.
    #[arg(long = "controller-urdf", value_name = "FILE")]
    pub controller_urdf: Option<PathBuf>,
    /// Machine-readable JSON on stdout instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Write a Rerun recording of the run(s) to FILE (.rrd; open it with `rerun FILE`).
    #[arg(long, value_name = "FILE")]
    pub rrd: Option<PathBuf>,
    /// Start a Rerun viewer, if one is installed, and stream the run(s) to it live.
    #[arg(long)]
    pub spawn: bool,
    /// Stream the run(s) to a running Rerun viewer at ADDR (host:port or rerun+http://host:port/proxy).
    #[arg(long, value_name = "ADDR")]
    pub connect: Option<String>,
    /// Inject a fault into the twin (repeatable): cut:A|B@T, stall:0|A|B@T,
    /// encoder-stuck:waist|shoulder|elbow@T, encoder-spike:waist|shoulder|elbow@T, payload-drop@T
    /// (T in s of the run; on `suite`, of every test).
    #[arg(long = "fault", value_name = "KIND[:TARGET]@T")]
    pub fault: Vec<String>,
    /// Fly the paper's law without the fault supervisor above it (which otherwise watches every run
    /// on the twin, detects faults and holds the crane; it never acts on the paper's tests).
    #[arg(long = "no-supervisor")]
    pub no_supervisor: bool,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub estimator: EstimatorArgs,
    /// The control law: paper (Eq. 23, 24, 27), l1 (with an L1 adaptive augmentation) or integral
    /// (with a nonlinear integral term), optionally with parameters: l1:cutoff_hz=0.5,order=2,a_s=5
    /// (C(s)'s bandwidth, its order 1 or 2 on shoulder and elbow, the predictor's pole),
    /// integral:ki_ratio=0.25,authority=0.1; docs/laws.md.
    #[arg(long, value_name = "LAW", default_value = "paper")]
    pub law: String,
    /// Fly even when the stability analysis (lsms stability) finds the closed loop unstable.
    #[arg(long)]
    pub force: bool,
    /// The gains κ0, κ1, κ2: the paper's (Eq. 53), or auto: the paper's scaled to leave a gain
    /// margin of 2 at the worst pose of the trajectory (lsms stability).
    #[arg(long, value_enum, default_value = "paper")]
    pub gains: GainsArg,
}

/// `--gains`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum GainsArg {
    /// κ = (1.25, 3.50, 3.50) 1/s, Eq. (53).
    Paper,
    /// The paper's scaled by the stability analysis (lsms_sim::stability::auto_gains).
    Auto,
}

/// The estimator flags shared by `suite`, `run` and `montecarlo`.
#[derive(clap::Args, Debug, Clone)]
pub struct EstimatorArgs {
    /// The state estimator the law acts through: none (the encoders directly), ukf (the paper's
    /// Unscented Kalman filter), hybrid (an IMM over the spreader configurations).
    #[arg(long, value_name = "NAME", default_value = "none")]
    pub estimator: String,
    /// What drives the filter's prediction: the motors' measured speeds, or the commands.
    #[arg(long = "estimator-input", value_enum, default_value = "measured")]
    pub estimator_input: EstimatorInputArg,
    /// The UKF takes every sigma point's spreader configuration from its mean (a study of what makes
    /// a UKF spike at the switches).
    #[arg(long = "config-from-mean")]
    pub config_from_mean: bool,
    /// Joint encoder sample rate (Hz, > 0 and at most the 400 Hz control rate; default: every tick).
    #[arg(long = "encoder-hz", value_name = "HZ", allow_hyphen_values = true)]
    pub encoder_hz: Option<f64>,
    /// Joint encoder latency (ms, ≥ 0 and shorter than the run).
    #[arg(
        long = "encoder-latency-ms",
        value_name = "MS",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub encoder_latency_ms: f64,
    /// The filter's memory τ (s, > 0): it averages about τ of encoder samples (its joint-rate
    /// model error density is σ_z² Δt_z / τ²); longer trusts the model more.
    #[arg(
        long = "filter-memory-s",
        value_name = "S",
        default_value_t = lsms_sim::estimation::FILTER_MEMORY_S,
        allow_hyphen_values = true
    )]
    pub filter_memory_s: f64,
}

/// `--estimator-input`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum EstimatorInputArg {
    /// The motors' measured speeds.
    Measured,
    /// The law's commands, held over each control period.
    Commanded,
}

impl EstimatorArgs {
    /// These flags as they are typed, for a command line that repeats them (empty at the defaults).
    pub fn flags(&self) -> String {
        let mut c = String::new();
        if self.estimator != "none" {
            c += &format!(" --estimator {}", self.estimator);
        }
        if let EstimatorInputArg::Commanded = self.estimator_input {
            c += " --estimator-input commanded";
        }
        if self.config_from_mean {
            c += " --config-from-mean";
        }
        if let Some(hz) = self.encoder_hz {
            c += &format!(" --encoder-hz {hz}");
        }
        if self.encoder_latency_ms != 0.0 {
            c += &format!(" --encoder-latency-ms {}", self.encoder_latency_ms);
        }
        if self.filter_memory_s != lsms_sim::estimation::FILTER_MEMORY_S {
            c += &format!(" --filter-memory-s {}", self.filter_memory_s);
        }
        c
    }

    /// The estimation these flags ask for (its ranges are checked by the run specification).
    pub fn spec(&self) -> Result<EstimationSpec, Failure> {
        let kind: EstimatorKind = self
            .estimator
            .parse()
            .map_err(|e| Failure::usage(format!("--estimator: {e}")))?;
        if !self.encoder_latency_ms.is_finite() || self.encoder_latency_ms < 0.0 {
            return Err(Failure::usage(format!(
                "--encoder-latency-ms {} must be ≥ 0",
                lsms_control::short_num(self.encoder_latency_ms)
            )));
        }
        Ok(EstimationSpec {
            kind,
            input: match self.estimator_input {
                EstimatorInputArg::Measured => ProcessInput::Measured,
                EstimatorInputArg::Commanded => ProcessInput::Commanded,
            },
            config_from_mean: self.config_from_mean,
            timing: SensorTiming {
                encoder_hz: self.encoder_hz,
                latency_s: self.encoder_latency_ms * 1e-3,
            },
            memory_s: self.filter_memory_s,
        })
    }
}

/// The scenario flags shared by `suite`, `run` and `validate`.
#[derive(clap::Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Payload at K (kg, 0 to 1000).
    #[arg(
        long,
        value_name = "KG",
        default_value_t = 35.0,
        allow_hyphen_values = true
    )]
    pub payload: f64,
    /// Gravity: lunar, mars, earth, or a value in m/s² (0 to 30).
    #[arg(
        long,
        value_name = "G",
        default_value = "lunar",
        allow_hyphen_values = true
    )]
    pub gravity: String,
    /// Physics rate of the plant (Hz, 400 to 100000; default lsms_sim::suite::PLANT_HZ).
    #[arg(long = "physics-hz", value_name = "HZ", allow_hyphen_values = true)]
    pub physics_hz: Option<f64>,
}

/// A `--gravity` value: `lunar` (or `moon`), `mars`, `earth`, or m/s²; NaN for anything else (the
/// range is checked by [`Scenario::new`]).
pub(crate) fn gravity_of(name: &str) -> f64 {
    match name.trim().to_ascii_lowercase().as_str() {
        "lunar" | "moon" => LUNAR_GRAVITY,
        "mars" => MARS_GRAVITY,
        "earth" => EARTH_GRAVITY,
        other => other.parse::<f64>().unwrap_or(f64::NAN),
    }
}

impl ScenarioArgs {
    /// The scenario: the gravity's name parsed here, every value checked by [`Scenario::new`].
    pub fn scenario(&self) -> Result<Scenario, Failure> {
        let gravity = gravity_of(&self.gravity);
        Scenario::new(self.payload, gravity, self.physics_hz).map_err(|e| {
            let n = lsms_control::short_num;
            Failure::usage(match e {
                SpecError::Payload(v) => {
                    format!(
                        "--payload {} must be a mass in [0, {MAX_PAYLOAD_KG}] kg",
                        n(v)
                    )
                }
                SpecError::Gravity(_) => format!(
                    "--gravity {}: expected lunar, mars, earth or m/s² in [0, {MAX_GRAVITY}]",
                    self.gravity
                ),
                SpecError::PhysicsHz(v) => format!(
                    "--physics-hz {} must be in [{MIN_PHYSICS_HZ}, {MAX_PHYSICS_HZ}] Hz",
                    n(v)
                ),
                other => other.to_string(),
            })
        })
    }
}

impl FlyArgs {
    /// The recording sinks these flags ask for.
    fn record_options(&self) -> RecordOptions {
        RecordOptions {
            rrd: self.rrd.clone(),
            spawn: self.spawn,
            connect: self.connect.clone(),
            ..RecordOptions::default()
        }
    }
}

/// `lsms suite` arguments.
#[derive(clap::Args)]
pub struct SuiteArgs {
    /// Run only this test (default: all four).
    #[arg(long, value_enum)]
    pub test: Option<TestArg>,
    /// Write each test's control-tick log to `DIR/<test>.csv`.
    #[arg(long = "csv-dir", value_name = "DIR")]
    pub csv_dir: Option<PathBuf>,
    /// Write PNG figures shaped like Figs. 5–8 to `DIR/fig<N>_<test>.png`.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    /// Compress the tests' time by this factor (0.001 to 1; 1 = the full tests of a few minutes each).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub time_scale: f64,
    #[command(flatten)]
    pub fly: FlyArgs,
}

/// `lsms run` arguments.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Trajectory file: CSV `t,theta0_deg,theta1_deg,theta2_deg[,rates…]`, or waypoints
    /// `theta0_deg,theta1_deg,theta2_deg` (time-scaled to the URDF's limits) with an optional `t` column.
    #[arg(long)]
    pub trajectory: PathBuf,
    /// Write the control-tick log to FILE (CSV).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    #[command(flatten)]
    pub fly: FlyArgs,
}

/// Check `--time-scale`: in [[`MIN_TIME_SCALE`], 1].
pub(crate) fn time_scale(v: f64) -> Result<f64, Failure> {
    if v.is_finite() && (MIN_TIME_SCALE..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(Failure::usage(format!(
            "--time-scale {} must be in [{MIN_TIME_SCALE}, 1]",
            lsms_control::short_num(v)
        )))
    }
}

/// The one error line of a command that failed with `session` open: what it recorded is kept in
/// `<stem>.failed.rrd` (the target is left as it was), and the line names that file.
pub(crate) fn fail(session: Option<Session>, f: Failure) -> Failure {
    match session.map(Session::abandon) {
        Some(Ok(Some(p))) => f.map(|m| format!("{m} (its recording is in {})", p.display())),
        Some(Err(e)) => f.map(|m| format!("{m} (and keeping its recording failed: {e})")),
        _ => f,
    }
}

/// The pieces of a flight the flags give: the plant's crane, the law's belief, the profile, the
/// plant, the scenario, the faults and whether the supervisor watches; [`Setup::spec`] makes a
/// [`RunSpec`] of them for a reference.
struct Setup {
    model: Arc<CraneModel>,
    belief: Belief,
    kind: ProfileKind,
    plant: PlantKind,
    scenario: Scenario,
    /// The faults to inject (`--fault`), checked.
    faults: Vec<ScheduledFault>,
    /// Whether the supervisor watches (the wrap-cable twin, unless `--no-supervisor`).
    supervise: bool,
    /// The estimator and the encoders' timing.
    estimation: EstimationSpec,
    /// The control law.
    law: LawSpec,
    /// Fly an unstable loop anyway.
    force: bool,
    /// `--gains`.
    gains: GainsArg,
}

impl Setup {
    /// The run specification of `reference` with these flags.
    fn spec(&self, reference: ReferenceSpec) -> Result<RunSpec, SpecError> {
        self.builder(reference)
            .faults(self.faults.clone())
            .supervise(self.supervise)
            .estimation(self.estimation)
            .law(self.law)
            .force(self.force)
            .build()
    }

    /// A builder of `reference` on these flags' crane, belief, profile, plant and scenario.
    fn builder(&self, reference: ReferenceSpec) -> lsms_sim::spec::RunSpecBuilder {
        RunSpec::builder(Arc::clone(&self.model), reference)
            .belief(self.belief.clone())
            .profile(self.kind)
            .plant(self.plant)
            .scenario(self.scenario)
    }

    /// With `--gains auto`, the belief's gains replaced by those the stability analysis chooses
    /// over the poses of `references` ([`lsms_sim::stability::auto_gains`]), said on stderr; the
    /// belief as it is otherwise, or for a plant without cables to analyse.
    fn tune(&mut self, references: &[ReferenceSpec]) -> Result<(), Failure> {
        use lsms_sim::stability::{auto_gains, poses_along, AUTO_GAIN_MARGIN, CHECK_POSES};
        if self.gains != GainsArg::Auto {
            return Ok(());
        }
        let mut poses = Vec::new();
        let mut params = None;
        for r in references {
            let spec = self
                .builder(r.clone())
                .force(true)
                .build()
                .map_err(|e| spec_failure(e, None, "the run"))?;
            if let Some(p) = spec.loop_params() {
                params = Some(p);
                poses.extend(poses_along(spec.path(), CHECK_POSES));
            }
        }
        let Some(params) = params else {
            eprintln!("--gains auto: the plant has no cables to analyse; the paper's gains fly it");
            return Ok(());
        };
        let (g, least) = auto_gains(&self.model, self.belief.controller(), &params, &poses)
            .map_err(|e| Failure::usage(format!("--gains auto: {e}")))?;
        eprintln!(
            "--gains auto: kappa = ({:.3}, {:.3}, {:.3}) 1/s, a gain margin of {AUTO_GAIN_MARGIN} at the worst of {} poses (the paper's gains have {least:.3})",
            g.kappa0,
            g.kappa1,
            g.kappa2,
            poses.len()
        );
        self.belief = self.belief.with_gains(g);
        Ok(())
    }

    /// The law these flags ask for on the belief, respecting the plant's motor limits.
    fn law(&self) -> Box<dyn ControlLaw + Send> {
        let limits = lsms_sim::spec::motors_limited(self.kind, self.plant)
            .then(|| self.model.motor_max_speeds());
        self.law.build(*self.belief.controller(), limits)
    }
}

/// The `--fault` flags parsed (one line naming the flag and value on a bad one).
fn parse_faults(a: &FlyArgs) -> Result<Vec<ScheduledFault>, Failure> {
    a.fault
        .iter()
        .map(|v| {
            v.parse::<ScheduledFault>()
                .map_err(|e| Failure::usage(format!("--fault {v}: {e}")))
        })
        .collect()
}

/// The law of `--law NAME[:KEY=VALUE,…]` (paper, l1, integral, with parameters), or a usage error
/// naming the flag.
pub(crate) fn law_arg(name: &str) -> Result<LawSpec, Failure> {
    name.parse()
        .map_err(|e| Failure::usage(format!("--law: {e}")))
}

fn setup(a: &FlyArgs) -> Result<Setup, Failure> {
    let scenario = a.scenario.scenario()?;
    let estimation = a.estimator.spec()?;
    let law = law_arg(&a.law)?;
    let faults = parse_faults(a)?;
    let model = crate::load(&a.urdf)?;
    let kind: ProfileKind = a.profile.into();
    let belief = match &a.controller_urdf {
        Some(p) => Belief::new(
            &CraneModel::from_file(p)
                .map_err(|e| Failure::usage(format!("{}: {e}", p.display())))?,
            kind.epsilon(),
            a.model.into(),
            Gains::PAPER,
        )?,
        None => Belief::new(&model, kind.epsilon(), a.model.into(), Gains::PAPER)?,
    };
    let plant = match (a.plant, a.cable) {
        (PlantArg::Analytic, _) => PlantKind::Analytic,
        (PlantArg::Twin, CableArg::Beads) => PlantKind::Twin(CableKind::Beads),
        (PlantArg::Twin, CableArg::Wrap) => PlantKind::Twin(CableKind::Wrap),
        (PlantArg::Twin, CableArg::Rope) => {
            return Err(Failure::usage(
                "--cable rope: Rapier's rope chain runs only the kinematic validation \
(lsms validate --cable rope); fly it with --cable wrap or beads"
                    .into(),
            ))
        }
    };
    if plant == PlantKind::Twin(CableKind::Beads) {
        eprintln!(
            "warning: the bead-chain cable model is experimental: the controller does not hold the \
crane on it, and it runs at about 0.6x real time (docs/beads.md)"
        );
    }
    let wrap = plant == PlantKind::Twin(CableKind::Wrap);
    if let (Some(f), false) = (a.fault.first(), wrap) {
        return Err(Failure::usage(format!(
            "--fault {f}: faults are injected in the twin with wrap cables (--plant twin --cable wrap)"
        )));
    }
    Ok(Setup {
        model: Arc::new(model),
        belief,
        kind,
        plant,
        scenario,
        faults,
        supervise: wrap && !a.no_supervisor,
        estimation,
        law,
        force: a.force,
        gains: a.gains,
    })
}

/// The progress of a run on stderr ([`crate::progress::bar`], in simulated seconds), fed by the
/// run's ticks.
pub(crate) struct Progress {
    bar: indicatif::ProgressBar,
    /// The next simulated time to update the bar at (50 updates a run).
    next: f64,
    step: f64,
}

impl Observer for Progress {
    fn tick(&mut self, tick: &Tick, _plant: &dyn Plant) {
        if tick.t >= self.next {
            self.next += self.step;
            self.bar.set_position(tick.t.max(0.0) as u64);
        }
    }
}

/// The progress of a run of `t_end` simulated seconds labelled `label`.
pub(crate) fn progress(label: &str, t_end: f64) -> Progress {
    Progress {
        bar: crate::progress::bar(t_end.max(0.0).ceil() as u64, label, "s simulated"),
        next: 0.0,
        step: t_end / 50.0,
    }
}

/// End a run's progress line.
pub(crate) fn finish(p: &Progress) {
    p.bar.finish_and_clear();
}

/// Column names of the control-tick log ([`tick_csv`]), in file order.
pub const TICK_COLUMNS: [&str; 32] = [
    "t",
    "theta0_deg",
    "theta1_deg",
    "theta2_deg",
    "theta_d0_deg",
    "theta_d1_deg",
    "theta_d2_deg",
    "theta_d_dot0_deg_s",
    "theta_d_dot1_deg_s",
    "theta_d_dot2_deg_s",
    "e0_deg",
    "e1_deg",
    "e2_deg",
    "omega_c0",
    "omega_ca",
    "omega_cb",
    "omega0",
    "omega_a",
    "omega_b",
    "tension_a_n",
    "tension_b_n",
    "config_a",
    "config_b",
    "contact_d",
    "contact_h",
    "contact_i",
    "theta_hat0_deg",
    "theta_hat1_deg",
    "theta_hat2_deg",
    "theta_hat_std0_deg",
    "theta_hat_std1_deg",
    "theta_hat_std2_deg",
];

/// The control-tick log as CSV text (columns [`TICK_COLUMNS`]): angles in degrees to 10⁻⁶, motor
/// speeds in rad/s to 10⁻⁵, tensions in N to 10⁻⁴.
pub fn tick_csv(ticks: &[Tick]) -> String {
    use lsms_model::table::{csv_text, Fixed, Sci};
    let deg = |x: [f64; 3]| x.map(|v| Fixed(v.to_degrees(), 6));
    let fixed = |x: [f64; 3], n| x.map(|v| Fixed(v, n));
    csv_text(
        TICK_COLUMNS,
        ticks.iter().map(|t| {
            (
                Fixed(t.t, 4),
                [deg(t.theta), deg(t.theta_d), deg(t.theta_d_dot), deg(t.e)],
                [fixed(t.omega_c, 5), fixed(t.omega, 5)],
                t.tension.map(|v| Fixed(v, 4)),
                (t.config_a.to_string(), t.config_b.to_string()),
                t.contact.map(u8::from),
                deg(t.theta_hat),
                t.theta_hat_std.map(|v| Sci(v.to_degrees(), 3)),
            )
        }),
    )
}

fn stats_row(title: &str, s: &ErrorStats) -> String {
    format!(
        "{title:<14} {:>7.3} {:>7.3} {:>7.3}  {:>7.3} {:>7.3} {:>7.3}  {:>7.3} {:>7.3} {:>7.3}",
        s.max_deg[0],
        s.max_deg[1],
        s.max_deg[2],
        s.mean_deg[0],
        s.mean_deg[1],
        s.mean_deg[2],
        s.std_deg[0],
        s.std_deg[1],
        s.std_deg[2]
    )
}

const TABLE_HEADER: &str = "test           max|e_i| [deg]            mean|e_i| [deg]           std|e_i| [deg]\n               i=0     i=1     i=2      i=0     i=1     i=2      i=0     i=1     i=2";

/// The command line's hooks on a suite: a progress line, a recording per test, the figures and the
/// CSV log of each test.
struct CliHooks<'a> {
    model: &'a CraneModel,
    session: Option<&'a Session>,
    /// The figure and log directories (checked before the run), staged into `outputs`.
    plots: Option<&'a Output>,
    csv: Option<&'a Output>,
    outputs: Outputs,
    progress: Progress,
    recorder: Option<Recorder>,
}

impl SuiteHooks for CliHooks<'_> {
    fn begin(&mut self, test: SuiteTest, t_end: f64) -> Result<(), String> {
        self.progress = progress(test.key(), t_end);
        self.recorder = match self.session {
            Some(ses) => Some(
                ses.recorder(test.key(), self.model)
                    .map_err(|e| e.to_string())?,
            ),
            None => None,
        };
        Ok(())
    }
    fn observer(&mut self) -> &mut dyn Observer {
        self
    }
    fn end(&mut self, test: SuiteTest, run: &Run) -> Result<(), String> {
        finish(&self.progress);
        if let Some(r) = self.recorder.take() {
            r.finish(Some(run)).map_err(|e| e.to_string())?;
        }
        // A test that stopped on an error stages no figure and no log (the command fails and
        // commits nothing).
        if let (Some(dir), None) = (self.plots, &run.error) {
            let (name, png) =
                lsms_record::figures::suite_figure(test, &run.ticks).map_err(|e| e.to_string())?;
            self.outputs
                .write_in(dir, &name, &png)
                .map_err(|e| e.to_string())?;
        }
        if let (Some(dir), None) = (self.csv, &run.error) {
            let name = format!("{}.csv", test.key());
            self.outputs
                .write_in(dir, &name, tick_csv(&run.ticks).as_bytes())
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
    fn refused(&mut self, test: SuiteTest, error: &TrajectoryError) -> Result<(), String> {
        if let Some(ses) = self.session {
            ses.refused(test.key(), self.model, &error.to_string())
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// The current test's observers: the progress line, and the recording when there is one.
impl Observer for CliHooks<'_> {
    fn tick(&mut self, tick: &Tick, plant: &dyn Plant) {
        self.progress.tick(tick, plant);
        if let Some(r) = self.recorder.as_mut() {
            r.tick(tick, plant);
        }
    }
    fn event(&mut self, event: &LoopEvent, plant: &dyn Plant) {
        if let Some(r) = self.recorder.as_mut() {
            Observer::event(r, event, plant);
        }
    }
}

/// A run's events as lines of the table output.
fn print_events(label: &str, events: &[LoopEvent]) {
    for e in events {
        out!("  {label:<14} {e}");
    }
}

/// Fly the run `spec` with the paper's law of its belief, with progress and, when asked, a
/// recording.
fn fly_one(spec: &RunSpec, label: &str, session: Option<&Session>) -> Result<Flight, Failure> {
    let model = spec.crane();
    let mut hooks = CliHooks {
        model,
        session,
        plots: None,
        csv: None,
        outputs: Outputs::new(),
        progress: progress(label, spec.path().end_time()),
        recorder: None,
    };
    if let Some(ses) = session {
        hooks.recorder = Some(ses.recorder(label, model).map_err(crate::runtime)?);
    }
    let mut law = spec.law();
    let flight = spec.fly(&mut *law, &mut hooks)?;
    finish(&hooks.progress);
    if let Some(r) = hooks.recorder.take() {
        r.finish(Some(&flight.run)).map_err(crate::runtime)?;
    }
    Ok(flight)
}

/// The one error line of a refused run specification, naming the flag or the file.
fn spec_failure(e: SpecError, file: Option<&Path>, what: &str) -> Failure {
    let at = |m: String| match file {
        Some(p) => Failure::usage(format!("{}: {m}", p.display())),
        None => Failure::usage(m),
    };
    match e {
        SpecError::FaultTime { fault, t0, t_end } => Failure::usage(format!(
            "--fault {fault}: t = {} s is outside {what} [{t0}, {t_end}] s",
            fault.t
        )),
        SpecError::FaultPlant(f) => Failure::usage(format!(
            "--fault {f}: faults are injected in the twin with wrap cables (--plant twin --cable wrap)"
        )),
        SpecError::FilterMemory(m) => Failure::usage(format!(
            "--filter-memory-s {}: must be in (0, {}] s",
            lsms_control::short_num(m),
            lsms_sim::spec::MAX_FILTER_MEMORY_S
        )),
        SpecError::EncoderRate { hz, control_hz } => Failure::usage(format!(
            "--encoder-hz {}: must be > 0 and at most the control rate {control_hz} Hz",
            lsms_control::short_num(hz)
        )),
        SpecError::Latency {
            latency_s,
            duration_s,
        } => Failure::usage(format!(
            "--encoder-latency-ms {}: must be shorter than {what} ({} s)",
            lsms_control::short_num(latency_s * 1e3),
            lsms_control::short_num(duration_s)
        )),
        other => at(other.to_string()),
    }
}

/// `lsms suite`.
pub fn suite(a: &SuiteArgs) -> Result<(), Failure> {
    time_scale(a.time_scale)?;
    let mut s = setup(&a.fly)?;
    let tests: Vec<SuiteTest> = match a.test {
        None => SuiteTest::ALL.to_vec(),
        Some(t) => vec![match t {
            TestArg::Waist => SuiteTest::Waist,
            TestArg::Shoulder => SuiteTest::Shoulder,
            TestArg::Elbow => SuiteTest::Elbow,
            TestArg::All => SuiteTest::All,
        }],
    };
    let references: Vec<ReferenceSpec> = tests
        .iter()
        .map(|&test| ReferenceSpec::Test {
            test,
            time_scale: a.time_scale,
        })
        .collect();
    s.tune(&references)?;
    // Every output is checked before the run (the recording's when the session opens, last) and
    // all are put in place together at the end, or none.
    let csv = a.csv_dir.as_deref().map(Output::dir).transpose()?;
    let plots = a.plots.as_deref().map(Output::dir).transpose()?;
    let session = Session::open(&a.fly.record_options())?;
    let opts = SuiteOptions {
        profile: s.kind,
        plant: s.plant,
        scenario: s.scenario,
        tests,
        time_scale: a.time_scale,
        control: LoopOptions::default(),
        faults: s.faults.clone(),
        supervise: s.supervise,
        estimation: s.estimation,
        force: s.force,
    };
    let mut hooks = CliHooks {
        model: &s.model,
        session: session.as_ref(),
        plots: plots.as_ref(),
        csv: csv.as_ref(),
        outputs: Outputs::new(),
        progress: progress("", 0.0),
        recorder: None,
    };
    let mut law = s.law();
    let report = match run_suite(&s.model, &opts, &mut *law, &mut hooks) {
        Ok(r) => r,
        Err(e) => {
            let f = match e {
                // A refused trajectory is reported as the trajectory's own error.
                SuiteError::Trajectory { source, .. } => Failure::usage(source.to_string()),
                SuiteError::Spec { test, source } => {
                    spec_failure(source, None, &format!("test {}'s run", test.key()))
                }
                // A run the plant stopped, or a hook (figure, log, recording) that failed.
                e @ (SuiteError::Run { .. } | SuiteError::Hook(..)) => {
                    Failure::runtime(e.to_string())
                }
                // Refused before flying: the motor limits, the plant of these flags.
                other => Failure::usage(other.to_string()),
            };
            drop(hooks);
            return Err(fail(session, f));
        }
    };
    let mut outputs = std::mem::take(&mut hooks.outputs);
    drop(hooks);
    if let Some(ses) = session {
        ses.close_into(&mut outputs).map_err(crate::runtime)?;
    }
    outputs.commit()?;
    let cables = s.belief.cables();
    if a.fly.json {
        let summary = SuiteSummary::of(&report, cables);
        out!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_suite(&report, cables);
    }
    Ok(())
}

/// The estimation's figures of each run: the RMS of θ̂ − θ while moving, and the elbow spike at
/// each believed b↔c switch.
fn print_estimation<'a>(runs: impl Iterator<Item = (&'a str, &'a [Tick])>) {
    out!("\nAngles the law acted on: RMS of theta_hat - theta while moving [deg]; elbow spikes at the b<->c switches [deg]");
    for (title, ticks) in runs {
        let rms = lsms_sim::report::estimation_rms(ticks).map(f64::to_degrees);
        let spikes: Vec<String> = lsms_sim::report::spike_heights(ticks)
            .iter()
            .map(|s| format!("{} at {:.1} s: {:.4}", s.change, s.t, s.height_deg))
            .collect();
        out!(
            "  {:<14} RMS {:.5} {:.5} {:.5}{}{}",
            title,
            rms[0],
            rms[1],
            rms[2],
            if spikes.is_empty() { "" } else { "; spikes " },
            spikes.join(", ")
        );
    }
}

/// The suite report as tables: Table III, position-hold errors, Theorems 1–2, the switch log.
fn print_suite(r: &SuiteReport, cables: CableGeometry) {
    let gains = match r.gains {
        Some(g) => format!(
            ", gains kappa = ({:.2}, {:.2}, {:.2})",
            g.kappa0, g.kappa1, g.kappa2
        ),
        None => String::new(),
    };
    out!(
        "LSMS suite, profile {}, plant {}, control at {:.0} Hz{gains}, physics at {:.0} Hz",
        r.profile.key(),
        r.plant.describe(),
        r.control_hz,
        r.physics_hz,
    );
    out!(
        "scenario: payload {} kg, gravity {} m/s^2; the controller's cable model: {}; estimator: {}",
        r.scenario.payload_kg(),
        r.scenario.gravity(),
        cables.key(),
        r.estimation.describe()
    );
    out!("law: {}", r.law);
    out!("\nTable III: tracking errors |theta_i - theta_di|\n{TABLE_HEADER}");
    for t in &r.tests {
        out!("{}", stats_row(t.test.title(), &t.stats));
    }
    print_estimation(r.tests.iter().map(|t| (t.test.title(), &t.run.ticks[..])));
    out!("\nPosition-hold errors (joints whose desired rate is zero), max |e| [deg]:");
    for t in &r.tests {
        let parts: Vec<String> = t
            .hold
            .iter()
            .map(|(j, v)| format!("{} {v:.4}", j.name()))
            .collect();
        if !parts.is_empty() {
            out!("  {:<14} {}", t.test.title(), parts.join(", "));
        }
    }
    if r.tests.iter().any(|t| t.theorems.is_some()) {
        out!(
            "\nTheorems 1-2 (Eq. 38, 41; mu = xi = {THEOREM_MU}): ultimate bound vs measured max, deg"
        );
        out!(
            "  {:<14} {:>10} {:>10}   {:>12} {:>12}  conditions",
            "test",
            "|e0| bound",
            "measured",
            "||e|| bound",
            "measured"
        );
        for t in &r.tests {
            let Some(b) = &t.theorems else { continue };
            out!(
                "  {:<14} {:>10.4} {:>10.4}   {:>12.4} {:>12.4}  {}",
                t.test.title(),
                b.waist_bound.to_degrees(),
                b.waist_measured.to_degrees(),
                b.shoulder_elbow_bound.to_degrees(),
                b.shoulder_elbow_measured.to_degrees(),
                if b.theorem2_met { "met" } else { "NOT met" }
            );
        }
    }
    if r.tests.iter().any(|t| !t.run.events.is_empty()) {
        out!("\nFaults and the supervisor:");
        for t in &r.tests {
            print_events(t.test.title(), &t.run.events);
        }
    }
    if r.tests.iter().any(|t| t.run.step_paths.is_some()) {
        out!("\nPhysics steps by path of the twin's multibody stage (direct / Rapier pipeline):");
        for t in &r.tests {
            if let Some(p) = t.run.step_paths {
                out!("  {:<14} {:>8} / {}", t.test.title(), p.direct, p.pipeline);
            }
        }
    }
    out!("\nSwitch log (Table IV in time): believed by the controller vs. contact in the plant");
    for t in &r.tests {
        out!("  {}:", t.test.title());
        out!(
            "    {:>9}  {:<5} {:<6} {:<10} {:>10} {:>10}",
            "t [s]",
            "cable",
            "change",
            "source",
            "theta1",
            "theta2"
        );
        for x in &t.switches {
            out!(
                "    {:>9.3}  {:<5} {:<6} {:<10} {:>10.3} {:>10.3}",
                x.t,
                x.cable,
                x.change,
                if x.believed { "believed" } else { "contact" },
                x.theta_deg[0],
                x.theta_deg[1]
            );
        }
    }
}

/// Read a trajectory file ([`lsms_control::trajectory::load`]); errors name the file.
pub(crate) fn read_trajectory(path: &Path, model: &CraneModel) -> Result<Trajectory, Failure> {
    let text = lsms_model::files::read_input(path)
        .map_err(|e| Failure::usage(format!("{}: {e}", path.display())))?;
    lsms_sim::reference::trajectory_from_text(&text, model)
        .map_err(|e| Failure::usage(format!("{}: {e}", path.display())))
}

/// `lsms run`.
pub fn run(a: &RunArgs) -> Result<(), Failure> {
    let mut s = setup(&a.fly)?;
    // Every output is checked before the run (the recording's when the session opens, last) and
    // both are put in place together at the end, or neither.
    let csv = a.csv.as_deref().map(Output::file).transpose()?;
    let session = Session::open(&a.fly.record_options())?;
    // A refused trajectory is logged as an event of its own recording (kept in <stem>.failed.rrd).
    let refuse = |session: Option<Session>, model: &CraneModel, f: Failure| {
        if let Some(ses) = &session {
            if let Err(e) = ses.refused("run", model, &f.msg) {
                return fail(
                    session,
                    f.map(|m| format!("{m} (and recording the refusal failed: {e})")),
                );
            }
        }
        fail(session, f)
    };
    let traj = match read_trajectory(&a.trajectory, &s.model) {
        Ok(t) => t,
        Err(e) => return Err(refuse(session, &s.model, e)),
    };
    let reference = ReferenceSpec::Trajectory {
        name: a.trajectory.display().to_string(),
        trajectory: Arc::new(traj),
    };
    if let Err(e) = s.tune(std::slice::from_ref(&reference)) {
        return Err(refuse(session, &s.model, e));
    }
    let spec = match s.spec(reference) {
        Ok(spec) => spec,
        Err(e) => {
            let f = spec_failure(e, Some(&a.trajectory), "the run");
            return Err(refuse(session, &s.model, f));
        }
    };
    let flight = match fly_one(&spec, "run", session.as_ref()) {
        Ok(r) => r,
        Err(e) => return Err(fail(session, e)),
    };
    let run = &flight.run;
    // A run that stopped on an error writes no log and replaces no recording: the command fails.
    if let Some(e) = &run.error {
        let f = Failure::runtime(format!("{}: {e}", a.trajectory.display()));
        return Err(fail(session, f));
    }
    let mut outputs = Outputs::new();
    if let Some(out) = &csv {
        outputs.write(out, tick_csv(&run.ticks).as_bytes())?;
    }
    if let Some(ses) = session {
        ses.close_into(&mut outputs).map_err(crate::runtime)?;
    }
    outputs.commit()?;
    let st = error_stats(&run.ticks, spec.path().start_time());
    let ee = lsms_sim::runner::end_effector_error(
        &spec.crane().geometry.points,
        &run.ticks,
        spec.path().start_time(),
    );
    if a.fly.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&RunSummary::of(&flight, st, ee))?
        );
    } else {
        out!("{TABLE_HEADER}");
        out!("{}", stats_row("run", &st));
        out!(
            "end effector K: max |K - K_d| {:.3} mm, mean {:.3} mm",
            1e3 * ee[0],
            1e3 * ee[1]
        );
        out!(
            "law: {}; estimator: {}",
            flight.law,
            spec.estimation().describe()
        );
        print_estimation(std::iter::once(("run", &run.ticks[..])));
        if !run.events.is_empty() {
            out!("\nFaults and the supervisor:");
            print_events("run", &run.events);
        }
    }
    Ok(())
}
