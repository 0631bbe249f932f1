//! The typed reports of the runs, as `--json` prints them and their readers parse them: the suite
//! ([`SuiteSummary`]), one run ([`RunSummary`]) and the validation ([`ValidateSummary`]). Each carries a
//! `schema` key naming its format and version; every figure is the library's own value, unrounded.

use crate::runner::{ErrorStats, LoopEvent, Switch, Tick};
use crate::spec::Flight;
use crate::suite::{SuiteReport, TestReport, TheoremCheck};
use crate::validate::{SpreaderResult, ValidateReport};
use lsms_control::CableBConfig;
use lsms_model::belief::CableGeometry;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Schema of [`SuiteSummary`].
pub const SUITE_SCHEMA: &str = "lsms.suite/1";
/// Schema of [`RunSummary`].
pub const RUN_SCHEMA: &str = "lsms.run/1";
/// Schema of [`ValidateSummary`].
pub const VALIDATE_SCHEMA: &str = "lsms.validate/1";

/// One event of a run (a fault injected, a supervisor's detection, a motor saturating), as reported.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventSummary {
    /// A scheduled fault was injected at the control tick at `t` (s).
    Fault {
        /// Time (s).
        t: f64,
        /// The fault, as on the command line (`cut:A`).
        fault: String,
    },
    /// The supervisor detected a fault (or resumed tracking) at `t` (s).
    Detected {
        /// Time (s).
        t: f64,
        /// What it detected (`tension-lost`, …).
        detection: String,
        /// The detection in words.
        message: String,
        /// What the supervisor did.
        action: String,
    },
    /// A motor was commanded beyond its speed limit at `t` (s).
    MotorSaturated {
        /// Time (s).
        t: f64,
        /// The motor: `0`, `A` or `B`.
        motor: String,
        /// The command (rad/s).
        commanded_rad_s: f64,
        /// The speed limit (rad/s).
        limit_rad_s: f64,
        /// The event in words.
        message: String,
    },
}

impl From<&LoopEvent> for EventSummary {
    fn from(e: &LoopEvent) -> Self {
        match e {
            LoopEvent::FaultInjected { t, fault } => EventSummary::Fault {
                t: *t,
                fault: fault.to_string(),
            },
            LoopEvent::Detected { t, detection } => EventSummary::Detected {
                t: *t,
                detection: detection.key().to_string(),
                message: detection.to_string(),
                action: "hold: motors stopped, slack cables reeled in".to_string(),
            },
            LoopEvent::MotorSaturated {
                t,
                motor,
                commanded,
                limit,
            } => EventSummary::MotorSaturated {
                t: *t,
                motor: ["0", "A", "B"][*motor].to_string(),
                commanded_rad_s: *commanded,
                limit_rad_s: *limit,
                message: e.to_string(),
            },
        }
    }
}

/// The events of a run, in time order.
pub fn events(events: &[LoopEvent]) -> Vec<EventSummary> {
    events.iter().map(EventSummary::from).collect()
}

/// One configuration change of the switch log (Table IV in time).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwitchSummary {
    /// Time of the first tick in the new state (s).
    pub t: f64,
    /// The cable (`A`, `B`).
    pub cable: String,
    /// The change (`a->b`).
    pub change: String,
    /// Whether the controller believed it (true) or the plant's contact changed (false).
    pub believed: bool,
    /// θ1 at that tick (deg).
    pub theta1_deg: f64,
    /// θ2 at that tick (deg).
    pub theta2_deg: f64,
}

impl From<&Switch> for SwitchSummary {
    fn from(x: &Switch) -> Self {
        SwitchSummary {
            t: x.t,
            cable: x.cable.to_string(),
            change: x.change.clone(),
            believed: x.believed,
            theta1_deg: x.theta_deg[0],
            theta2_deg: x.theta_deg[1],
        }
    }
}

/// How many physics steps of a run took each path of the twin's multibody stage: the direct
/// joint-space step, and Rapier's pipeline (a joint limit within reach, or `--stepper pipeline`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepPathSummary {
    /// Steps taken by the direct step.
    pub direct: u64,
    /// Steps taken by Rapier's pipeline.
    pub pipeline: u64,
}

impl From<lsms_twin::StepPathCounts> for StepPathSummary {
    fn from(c: lsms_twin::StepPathCounts) -> Self {
        StepPathSummary {
            direct: c.direct,
            pipeline: c.pipeline,
        }
    }
}

/// Theorems 1–2 (Eq. 38, 41) of one test: the ultimate bounds next to the measured maxima (deg).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TheoremSummary {
    /// Ultimate bound of |e0| (deg), Eq. (38).
    pub waist_bound_deg: f64,
    /// Measured max |e0| (deg).
    pub waist_measured_deg: f64,
    /// Ultimate bound of ‖(e1, e2)‖ (deg), Eq. (41).
    pub shoulder_elbow_bound_deg: f64,
    /// Measured max ‖(e1, e2)‖ (deg).
    pub shoulder_elbow_measured_deg: f64,
    /// Whether the conditions of both theorems (Eq. 37, 39, 40) hold.
    pub conditions_met: bool,
}

impl From<&TheoremCheck> for TheoremSummary {
    fn from(th: &TheoremCheck) -> Self {
        TheoremSummary {
            waist_bound_deg: th.waist_bound.to_degrees(),
            waist_measured_deg: th.waist_measured.to_degrees(),
            shoulder_elbow_bound_deg: th.shoulder_elbow_bound.to_degrees(),
            shoulder_elbow_measured_deg: th.shoulder_elbow_measured.to_degrees(),
            conditions_met: th.theorem1_met && th.theorem2_met,
        }
    }
}

/// One test of the suite: its Table III row, switch log, position-hold errors, events and theorem
/// check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TestSummary {
    /// Table III's statistics (deg).
    #[serde(flatten)]
    pub stats: ErrorStats,
    /// The switch log.
    pub switches: Vec<SwitchSummary>,
    /// Max |e| (deg) of the joints held still, by joint name.
    pub position_hold_max_deg: BTreeMap<String, f64>,
    /// Faults, detections and saturations.
    pub events: Vec<EventSummary>,
    /// Theorems 1–2, when the law is the paper's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theorems: Option<TheoremSummary>,
    /// The physics steps of each path of the twin's multibody stage (the twin with wrap cables).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_paths: Option<StepPathSummary>,
    /// The elbow-error spike at each believed b↔c switch of cable B ([`spike_heights`]).
    #[serde(default)]
    pub spikes: Vec<SpikeSummary>,
    /// RMS of θ̂ − θ per joint while the reference moves (deg; [`estimation_rms`]): the error of
    /// the angles the law acted on.
    #[serde(default)]
    pub estimation_rms_deg: [f64; 3],
}

/// The elbow-error spike at one believed b↔c switch (issue figure): the largest |e2| within ±0.5 s
/// of the switch minus the median |e2| over the 5 s around it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpikeSummary {
    /// Time of the switch (s).
    pub t: f64,
    /// The change (`b->c`, `c->b`).
    pub change: String,
    /// The spike's height (deg).
    pub height_deg: f64,
}

impl From<&TestReport> for TestSummary {
    fn from(t: &TestReport) -> Self {
        TestSummary {
            stats: t.stats,
            switches: t.switches.iter().map(SwitchSummary::from).collect(),
            position_hold_max_deg: t
                .hold
                .iter()
                .map(|(j, v)| (j.name().to_string(), *v))
                .collect(),
            events: events(&t.run.events),
            theorems: t.theorems.as_ref().map(TheoremSummary::from),
            step_paths: t.run.step_paths.map(StepPathSummary::from),
            spikes: spike_heights(&t.run.ticks),
            estimation_rms_deg: estimation_rms(&t.run.ticks).map(f64::to_degrees),
        }
    }
}

/// The elbow-error spikes of a run ([`SpikeSummary`]): one per change of the law's believed
/// configuration of cable B between (b) and (c).
pub fn spike_heights(ticks: &[Tick]) -> Vec<SpikeSummary> {
    let mut out = Vec::new();
    for k in 1..ticks.len() {
        let (p, q) = (ticks[k - 1].config_b, ticks[k].config_b);
        let change = match (p, q) {
            (CableBConfig::B, CableBConfig::C) => "b->c",
            (CableBConfig::C, CableBConfig::B) => "c->b",
            _ => continue,
        };
        let t = ticks[k].t;
        let window = |half: f64| {
            ticks
                .iter()
                .filter(move |x| (x.t - t).abs() <= half)
                .map(|x| x.e[2].abs())
        };
        let peak = window(0.5).fold(0.0, f64::max);
        let mut around: Vec<f64> = window(2.5).collect();
        around.sort_by(f64::total_cmp);
        let median = around[around.len() / 2];
        out.push(SpikeSummary {
            t,
            change: change.into(),
            height_deg: (peak - median).to_degrees(),
        });
    }
    out
}

/// RMS of θ̂ − θ per joint (rad) over the ticks where the reference moves (‖θ̇_d‖ > 10⁻⁹ rad/s):
/// the error of the angles the law acted on ([`Tick::theta_hat`]).
pub fn estimation_rms(ticks: &[Tick]) -> [f64; 3] {
    let mut sq = [0.0; 3];
    let mut n = 0usize;
    for t in ticks {
        if t.theta_d_dot.iter().any(|v| v.abs() > 1e-9) {
            n += 1;
            for i in 0..3 {
                sq[i] += (t.theta_hat[i] - t.theta[i]).powi(2);
            }
        }
    }
    sq.map(|s| (s / n.max(1) as f64).sqrt())
}

/// What a suite flew: payload, gravity, rates, plant, gains and the law's cable model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioSummary {
    /// Payload at K (kg).
    pub payload_kg: f64,
    /// Gravity (m/s²).
    pub gravity_m_s2: f64,
    /// Physics rate of the plant (Hz).
    pub physics_hz: f64,
    /// The plant.
    pub plant: String,
    /// Control rate the law ran at (Hz).
    pub control_hz: f64,
    /// κ0, κ1, κ2 when the law is the paper's.
    pub gains: Option<[f64; 3]>,
    /// The cable model the law believes in (`point`, `sheave`).
    pub controller_cables: String,
    /// The estimator the law acted through (`none`, `ukf`, `hybrid`, with any change of its inputs
    /// or of the encoders' timing).
    #[serde(default)]
    pub estimator: String,
    /// The control law and its parameters (`paper`, `l1 (…)`, `integral (…)`).
    #[serde(default)]
    pub law: String,
}

/// The suite's report (`lsms suite --json`): per test (keyed `waist`, `shoulder`, `elbow`, `all`)
/// its [`TestSummary`], and what was flown.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuiteSummary {
    /// [`SUITE_SCHEMA`].
    pub schema: String,
    /// The profile (`hardware`, `ideal`).
    pub profile: String,
    /// What was flown.
    pub scenario: ScenarioSummary,
    /// The tests by key.
    #[serde(flatten)]
    pub tests: BTreeMap<String, TestSummary>,
}

impl SuiteSummary {
    /// The summary of `r`, flown by a law believing in `cables`.
    pub fn of(r: &SuiteReport, cables: CableGeometry) -> Self {
        SuiteSummary {
            schema: SUITE_SCHEMA.to_string(),
            profile: r.profile.key().to_string(),
            scenario: ScenarioSummary {
                payload_kg: r.scenario.payload_kg(),
                gravity_m_s2: r.scenario.gravity(),
                physics_hz: r.physics_hz,
                plant: r.plant.describe().to_string(),
                control_hz: r.control_hz,
                gains: r.gains.map(|g| g.as_array()),
                controller_cables: cables.key().to_string(),
                estimator: r.estimation.describe(),
                law: r.law.clone(),
            },
            tests: r
                .tests
                .iter()
                .map(|t| (t.test.key().to_string(), TestSummary::from(t)))
                .collect(),
        }
    }
}

/// One flown run's report (`lsms run --json`): Table III's statistics over the run and its events.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// [`RUN_SCHEMA`].
    pub schema: String,
    /// Table III's statistics (deg), from the trajectory's start.
    #[serde(flatten)]
    pub stats: ErrorStats,
    /// Faults, detections and saturations.
    pub events: Vec<EventSummary>,
    /// Control rate the law ran at (Hz).
    pub control_hz: f64,
    /// Physics rate of the plant (Hz).
    pub physics_hz: f64,
    /// The physics steps of each path of the twin's multibody stage (the twin with wrap cables).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_paths: Option<StepPathSummary>,
    /// The end effector K's tracking error |K(θ) − K(θ_d)|: max and mean (mm), from the
    /// trajectory's start (`runner::end_effector_error`).
    #[serde(default)]
    pub end_effector_error_mm: [f64; 2],
    /// The estimator the law acted through (as [`ScenarioSummary::estimator`]).
    #[serde(default)]
    pub estimator: String,
    /// The control law and its parameters (as [`ScenarioSummary::law`]).
    #[serde(default)]
    pub law: String,
    /// RMS of θ̂ − θ per joint while the reference moves (deg; [`estimation_rms`]).
    #[serde(default)]
    pub estimation_rms_deg: [f64; 3],
    /// The elbow-error spikes at the believed b↔c switches ([`spike_heights`]).
    #[serde(default)]
    pub spikes: Vec<SpikeSummary>,
}

impl RunSummary {
    /// The summary of `flight` with the statistics `stats` and the end effector's error
    /// `end_effector_m` (max and mean, m).
    pub fn of(flight: &Flight, stats: ErrorStats, end_effector_m: [f64; 2]) -> Self {
        RunSummary {
            schema: RUN_SCHEMA.to_string(),
            stats,
            events: events(&flight.run.events),
            control_hz: flight.control_hz,
            physics_hz: flight.physics_hz,
            step_paths: flight.run.step_paths.map(StepPathSummary::from),
            end_effector_error_mm: end_effector_m.map(|e| 1e3 * e),
            estimator: flight.estimation.describe(),
            law: flight.law.clone(),
            estimation_rms_deg: estimation_rms(&flight.run.ticks).map(f64::to_degrees),
            spikes: spike_heights(&flight.run.ticks),
        }
    }
}

/// What the validation found for one spreader.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpreaderSummary {
    /// The analytic transition (deg), Eq. (4–12).
    pub analytic_deg: f64,
    /// Joint angle (deg) where the twin's contact changed going down.
    pub emerged_down_deg: Option<f64>,
    /// Joint angle (deg) where the twin's contact changed going up.
    pub emerged_up_deg: Option<f64>,
    /// emerged_down − analytic (deg).
    pub diff_down_deg: Option<f64>,
    /// emerged_up − analytic (deg).
    pub diff_up_deg: Option<f64>,
    /// Contact changes going down (1 = clean).
    pub changes_down: usize,
    /// Contact changes going up.
    pub changes_up: usize,
    /// Largest |analytic ℓ − twin ℓ| (m) of the spreader's cable along the run.
    pub max_length_diff_m: f64,
}

impl From<&SpreaderResult> for SpreaderSummary {
    fn from(s: &SpreaderResult) -> Self {
        SpreaderSummary {
            analytic_deg: s.analytic_deg,
            emerged_down_deg: s.emerged_down_deg,
            emerged_up_deg: s.emerged_up_deg,
            diff_down_deg: s.diff_down_deg(),
            diff_up_deg: s.diff_up_deg(),
            changes_down: s.changes_down,
            changes_up: s.changes_up,
            max_length_diff_m: s.max_length_diff_m,
        }
    }
}

/// The closed-loop validation's report (`lsms validate --json`): per spreader (keyed `D`, `I`, `H`)
/// its [`SpreaderSummary`], and the run's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValidateSummary {
    /// [`VALIDATE_SCHEMA`]; absent in reports written before it had one.
    #[serde(default)]
    pub schema: String,
    /// The spreaders by name.
    #[serde(flatten)]
    pub spreaders: BTreeMap<String, SpreaderSummary>,
    /// Pulley radius override (m), `null` = the URDF's radii.
    pub pulley_radius_m: Option<f64>,
    /// The cable model (`wrap`, `beads`).
    pub cable: String,
    /// Largest |analytic ℓ_A − twin ℓ_A| (m).
    pub max_length_diff_a_m: f64,
    /// Largest |analytic ℓ_B − twin ℓ_B| (m).
    pub max_length_diff_b_m: f64,
    /// Largest tracking error of shoulder and elbow (deg).
    pub max_tracking_error_deg: [f64; 2],
    /// Smallest tension of A and B (N); `null` where none was seen.
    pub min_tension_n: [Option<f64>; 2],
    /// Steps at whose end A, B was slack.
    pub slack_steps: [u64; 2],
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Physics steps taken.
    pub steps: u64,
    /// Physics rate (Hz).
    pub physics_hz: f64,
    /// Multiplier of the URDF's EA.
    pub ea_scale: f64,
    /// Multiplier of the URDF's cable damping.
    pub damping_scale: f64,
}

impl ValidateSummary {
    /// The summary of `r`, run with cable model `cable` and the given EA and damping scales.
    pub fn of(r: &ValidateReport, cable: &str, ea_scale: f64, damping_scale: f64) -> Self {
        ValidateSummary {
            schema: VALIDATE_SCHEMA.to_string(),
            spreaders: r
                .spreaders
                .iter()
                .map(|s| (s.spreader.to_string(), SpreaderSummary::from(s)))
                .collect(),
            pulley_radius_m: r.pulley_radius,
            cable: cable.to_string(),
            max_length_diff_a_m: r.max_length_diff_m[0],
            max_length_diff_b_m: r.max_length_diff_m[1],
            max_tracking_error_deg: r.max_tracking_error_deg,
            min_tension_n: r.min_tension_n.map(|t| t.is_finite().then_some(t)),
            slack_steps: r.slack_steps,
            sim_time_s: r.sim_time_s,
            steps: r.steps,
            physics_hz: r.physics_hz,
            ea_scale,
            damping_scale,
        }
    }

    /// The measured transitions (deg) of spreaders D, I, H: the mean of each one's down and up
    /// crossings, or the name of a spreader without any.
    pub fn emerged_transitions(&self) -> Result<[f64; 3], String> {
        let mut t = [0.0; 3];
        for (slot, key) in t.iter_mut().zip(["D", "I", "H"]) {
            let s = self
                .spreaders
                .get(key)
                .ok_or_else(|| format!("spreader {key}: the report has no such spreader"))?;
            let crossings: Vec<f64> = [s.emerged_down_deg, s.emerged_up_deg]
                .into_iter()
                .flatten()
                .collect();
            if crossings.is_empty() {
                return Err(format!(
                    "spreader {key}: the report has no emerged transition"
                ));
            }
            *slot = crossings.iter().sum::<f64>() / crossings.len() as f64;
        }
        Ok(t)
    }
}

/// Schema of [`KinematicSummary`].
pub const KINEMATIC_SCHEMA: &str = "lsms.validate-kinematic/1";

/// One spreader's transitions in one cable model of the kinematic validation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransitionSummary {
    /// The analytic transition (deg), Eq. (4–12).
    pub analytic_deg: f64,
    /// Joint angle (deg) where contact changed going down.
    pub emerged_down_deg: Option<f64>,
    /// Joint angle (deg) where contact changed going up.
    pub emerged_up_deg: Option<f64>,
    /// Contact changes going down (1 = clean).
    pub changes_down: usize,
    /// Contact changes going up.
    pub changes_up: usize,
}

impl From<&SpreaderResult> for TransitionSummary {
    fn from(s: &SpreaderResult) -> Self {
        TransitionSummary {
            analytic_deg: s.analytic_deg,
            emerged_down_deg: s.emerged_down_deg,
            emerged_up_deg: s.emerged_up_deg,
            changes_down: s.changes_down,
            changes_up: s.changes_up,
        }
    }
}

/// One spreader in the wrap model and in the chain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpreaderPair {
    /// The wrap model's transitions.
    pub wrap: TransitionSummary,
    /// The chain's transitions (contact from Rapier's narrow phase).
    pub chain: TransitionSummary,
}

/// The kinematic validation's report (`lsms validate --cable beads|rope --json`): the wrap model and
/// a chain moved along the same prescribed sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KinematicSummary {
    /// [`KINEMATIC_SCHEMA`].
    #[serde(default)]
    pub schema: String,
    /// The chain model (`beads`, `rope`).
    pub cable: String,
    /// Always `prescribed`.
    pub motion: String,
    /// Spool tension (N) of A, B.
    pub tension_n: [f64; 2],
    /// Beads per cable (A, B).
    pub beads: [usize; 2],
    /// The spreaders by name.
    pub spreaders: BTreeMap<String, SpreaderPair>,
    /// Largest |chain length − wrap path| of A, B (m).
    pub max_length_err_m: [f64; 2],
    /// Smallest and largest tension (N) of A, B at the attachment.
    pub tension_range_n: [[f64; 2]; 2],
    /// Time-mean tension (N) of A, B at the attachment.
    pub tension_mean_n: [f64; 2],
    /// Smallest and largest spool span (m) of A, B.
    pub spool_span_range_m: [[f64; 2]; 2],
    /// Steps at whose end cable B was taut but no bead touched F.
    pub f_lift_steps: u64,
    /// Largest tracking error of shoulder and elbow (deg) of the chain's run.
    pub max_tracking_error_deg: [f64; 2],
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Physics steps.
    pub steps: u64,
    /// Physics rate (Hz).
    pub physics_hz: f64,
    /// Wall time (s) of the wrap run and of the chain run.
    pub wall_s: [f64; 2],
}

impl KinematicSummary {
    /// The summary of `r`, with the chain model's name `cable`.
    pub fn of(r: &crate::validate::KinematicReport, cable: &str) -> Self {
        KinematicSummary {
            schema: KINEMATIC_SCHEMA.to_string(),
            cable: cable.to_string(),
            motion: "prescribed".to_string(),
            tension_n: r.tension_n,
            beads: r.beads,
            spreaders: r
                .wrap
                .spreaders
                .iter()
                .zip(&r.chain.spreaders)
                .map(|(w, c)| {
                    (
                        w.spreader.to_string(),
                        SpreaderPair {
                            wrap: w.into(),
                            chain: c.into(),
                        },
                    )
                })
                .collect(),
            max_length_err_m: r.stats.max_length_err,
            tension_range_n: r.stats.tension_range,
            tension_mean_n: r.stats.tension_mean,
            spool_span_range_m: r.stats.span_range,
            f_lift_steps: r.stats.f_lift_steps,
            max_tracking_error_deg: r.chain.max_tracking_error_deg,
            sim_time_s: r.chain.sim_time_s,
            steps: r.chain.steps,
            physics_hz: r.chain.physics_hz,
            wall_s: r.wall_s,
        }
    }
}

/// Schema of [`GeometrySummary`].
pub const GEOMETRY_SCHEMA: &str = "lsms.geometry/1";
/// Schema of [`TransitionsSummary`].
pub const TRANSITIONS_SCHEMA: &str = "lsms.transitions/1";
/// Schema of [`IkSummary`].
pub const IK_SCHEMA: &str = "lsms.ik/1";
/// Schema of [`WorkspaceSummary`].
pub const WORKSPACE_SCHEMA: &str = "lsms.workspace/1";

/// The derived parameters of Assumption 2 and Eq. (13) (`lsms geometry --json`): distances d_XY (m),
/// structural angles θ_Z (Eq. 3, deg), gear ratios and spool radii.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct GeometrySummary {
    /// [`GEOMETRY_SCHEMA`].
    #[serde(default)]
    pub schema: String,
    /// The URDF's robot name.
    pub model: String,
    pub d_ac_m: f64,
    pub d_bc_m: f64,
    pub d_cd_m: f64,
    pub d_ce_m: f64,
    pub d_cf_m: f64,
    pub d_fg_m: f64,
    pub d_gh_m: f64,
    pub d_gi_m: f64,
    pub d_gj_m: f64,
    pub d_de_m: f64,
    pub d_hi_m: f64,
    pub d_ij_m: f64,
    pub theta_a_deg: f64,
    pub theta_b_deg: f64,
    pub theta_d_deg: f64,
    pub theta_e_deg: f64,
    pub theta_f1_deg: f64,
    pub theta_f2_deg: f64,
    pub theta_h_deg: f64,
    pub theta_i_deg: f64,
    pub theta_j_deg: f64,
    pub i0: f64,
    pub i_a: f64,
    pub i_b: f64,
    pub r_a_m: f64,
    pub r_b_m: f64,
}

impl GeometrySummary {
    /// The parameters of the analytic model `m` of the crane named `model`.
    pub fn of(model: &str, m: &lsms_control::AnalyticModel) -> Self {
        let (s, a) = (&m.s, &m.act);
        GeometrySummary {
            schema: GEOMETRY_SCHEMA.to_string(),
            model: model.to_string(),
            d_ac_m: s.d_ac,
            d_bc_m: s.d_bc,
            d_cd_m: s.d_cd,
            d_ce_m: s.d_ce,
            d_cf_m: s.d_cf,
            d_fg_m: s.d_fg,
            d_gh_m: s.d_gh,
            d_gi_m: s.d_gi,
            d_gj_m: s.d_gj,
            d_de_m: s.d_de,
            d_hi_m: s.d_hi,
            d_ij_m: s.d_ij,
            theta_a_deg: s.theta_a.to_degrees(),
            theta_b_deg: s.theta_b.to_degrees(),
            theta_d_deg: s.theta_d.to_degrees(),
            theta_e_deg: s.theta_e.to_degrees(),
            theta_f1_deg: s.theta_f1.to_degrees(),
            theta_f2_deg: s.theta_f2.to_degrees(),
            theta_h_deg: s.theta_h.to_degrees(),
            theta_i_deg: s.theta_i.to_degrees(),
            theta_j_deg: s.theta_j.to_degrees(),
            i0: a.i0,
            i_a: a.i_a,
            i_b: a.i_b,
            r_a_m: a.r_a,
            r_b_m: a.r_b,
        }
    }
}

/// The transition angles θ1*, θ2*, θ2** of Eq. (4–12) in degrees (`lsms transitions --json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransitionsSummary {
    /// [`TRANSITIONS_SCHEMA`].
    #[serde(default)]
    pub schema: String,
    /// θ1* (deg): spreader D, cable A.
    pub theta1_star_deg: f64,
    /// θ2* (deg): spreader I, cable B.
    pub theta2_star_deg: f64,
    /// θ2** (deg): spreader H, cable B.
    pub theta2_star2_deg: f64,
}

impl TransitionsSummary {
    /// The transitions `t` (rad) in degrees.
    pub fn of(t: &lsms_control::Transitions) -> Self {
        TransitionsSummary {
            schema: TRANSITIONS_SCHEMA.to_string(),
            theta1_star_deg: t.theta1_star.to_degrees(),
            theta2_star_deg: t.theta2_star.to_degrees(),
            theta2_star2_deg: t.theta2_star2.to_degrees(),
        }
    }
}

/// One inverse-kinematics solution in degrees (`lsms ik --json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IkSolutionSummary {
    /// The root it comes from: "plus" or "minus" (`lsms_control::ik::Branch`).
    pub branch: String,
    /// θ0, θ1, θ2 (deg).
    pub theta_deg: [f64; 3],
    /// Whether it lies inside Ω_s (the joint limits).
    pub feasible: bool,
    /// Why it is outside Ω_s, if it is.
    pub reason: Option<String>,
    /// |FK(θ) − target| (m).
    pub residual_m: f64,
}

/// Both inverse-kinematics solutions of the end effector (K, or the crane's hook below K) for a
/// target in {G} (`lsms ik --json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IkSummary {
    /// [`IK_SCHEMA`].
    pub schema: String,
    /// The end effector placed at the target (`K`, or `hook 0.3 m below K`).
    pub end_effector: String,
    /// The target (m, in {G}).
    pub target: [f64; 3],
    /// The two solutions, feasible or not.
    pub solutions: Vec<IkSolutionSummary>,
}

impl IkSummary {
    /// The solutions `sols` that place `end_effector` at `target` (m), in degrees.
    pub fn of(
        end_effector: &lsms_model::EndEffector,
        target: [f64; 3],
        sols: &[lsms_control::ik::IkSolution],
    ) -> Self {
        IkSummary {
            schema: IK_SCHEMA.to_string(),
            end_effector: end_effector.describe(),
            target,
            solutions: sols
                .iter()
                .map(|s| IkSolutionSummary {
                    branch: branch_key(s.branch).into(),
                    theta_deg: s.theta.map(f64::to_degrees),
                    feasible: s.feasible(),
                    reason: s.outside.clone(),
                    residual_m: s.residual_m,
                })
                .collect(),
        }
    }
}

/// One sample of the end effector's workspace (`lsms workspace --json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkspacePointSummary {
    /// θ1, θ2 (deg).
    pub theta_deg: [f64; 2],
    /// The end effector's distance from the waist axis (m).
    pub reach_m: f64,
    /// The end effector's height above the base (m).
    pub height_m: f64,
    /// The inverse-kinematics branch: "plus" or "minus".
    pub branch: String,
}

/// The set K reaches inside Ω_s in the arm's plane (`lsms workspace --json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkspaceSummary {
    /// [`WORKSPACE_SCHEMA`].
    pub schema: String,
    /// Samples per joint (the grid is n × n over Ω_s's θ1 and θ2).
    pub n: usize,
    /// The elbow angle (deg) where K is singular and the two branches meet.
    pub singular_theta2_deg: f64,
    /// The smallest and largest reach (m).
    pub reach_range_m: [f64; 2],
    /// The smallest and largest height (m).
    pub height_range_m: [f64; 2],
    /// The samples.
    pub points: Vec<WorkspacePointSummary>,
}

impl WorkspaceSummary {
    /// The samples `pts` of an n × n grid, with the singular elbow angle (rad).
    pub fn of(n: usize, singular_theta2: f64, pts: &[lsms_control::ik::WorkspacePoint]) -> Self {
        let range = |f: &dyn Fn(&lsms_control::ik::WorkspacePoint) -> f64| {
            pts.iter()
                .map(f)
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], v| {
                    [lo.min(v), hi.max(v)]
                })
        };
        WorkspaceSummary {
            schema: WORKSPACE_SCHEMA.to_string(),
            n,
            singular_theta2_deg: singular_theta2.to_degrees(),
            reach_range_m: range(&|p| p.reach_m),
            height_range_m: range(&|p| p.height_m),
            points: pts
                .iter()
                .map(|p| WorkspacePointSummary {
                    theta_deg: p.theta.map(f64::to_degrees),
                    reach_m: p.reach_m,
                    height_m: p.height_m,
                    branch: branch_key(p.branch).into(),
                })
                .collect(),
        }
    }
}

/// The key of an inverse-kinematics branch in reports.
pub fn branch_key(b: lsms_control::ik::Branch) -> &'static str {
    match b {
        lsms_control::ik::Branch::Plus => "plus",
        lsms_control::ik::Branch::Minus => "minus",
    }
}
