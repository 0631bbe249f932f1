//! `lsms stability`: the linearized sampled closed loop of a crane and its law (the paper's or an
//! augmentation of it) at poses
//! along a trajectory (a test of the suite, a trajectory file) or over a grid of Ω_s, before any
//! flight (`lsms_model::stability`, `lsms_sim::stability`).

use crate::fly::{ModelArg, ProfileArg, ScenarioArgs, TestArg};
use crate::Failure;
use lsms_control::Gains;
use lsms_sim::profile::ProfileKind;
use lsms_sim::reference::SuiteTest;
use lsms_sim::spec::{Belief, ReferenceSpec, RunSpec};
use lsms_sim::stability::StudyPoses;
use std::path::PathBuf;
use std::sync::Arc;

/// `lsms stability` arguments.
#[derive(clap::Args)]
pub struct StabilityArgs {
    /// URDF of the crane (default: the built-in LSMS-L35).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Simulation profile: its motors, cables and the belief's tolerance ε.
    #[arg(long, value_enum, default_value = "hardware")]
    pub profile: ProfileArg,
    /// The cable geometry of the controller's belief.
    #[arg(long, value_enum, default_value = "point")]
    pub model: ModelArg,
    /// The control law: paper, l1 or integral, optionally with parameters (as `lsms suite --law`:
    /// l1:order=1,cutoff_hz=0.3); an augmentation's own states, its predictor, filter or integrator, enter
    /// the linearized loop.
    #[arg(long, default_value = "paper")]
    pub law: String,
    /// Analyse poses along this test of the suite (default: all joints).
    #[arg(long, value_enum, conflicts_with_all = ["trajectory", "grid"])]
    pub test: Option<TestArg>,
    /// Analyse poses along this trajectory file instead.
    #[arg(long, value_name = "FILE", conflicts_with = "grid")]
    pub trajectory: Option<PathBuf>,
    /// Analyse an N × N grid of (θ1, θ2) over Ω_s instead (2 to 60).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub grid: Option<usize>,
    /// Poses along the trajectory (2 to 2000).
    #[arg(long, default_value_t = lsms_sim::stability::CHECK_POSES, allow_hyphen_values = true)]
    pub poses: usize,
    /// Machine-readable JSON on stdout.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// `lsms stability`.
pub fn stability(a: &StabilityArgs) -> Result<(), Failure> {
    let law_kind = crate::fly::law_arg(&a.law)?;
    let poses = match a.grid {
        Some(n) => StudyPoses::Grid(n),
        None => StudyPoses::Along(a.poses),
    }
    .check()
    .map_err(Failure::usage)?;
    let scenario = a.scenario.scenario()?;
    let crane = Arc::new(crate::load(&a.urdf)?);
    let kind: ProfileKind = a.profile.into();
    let belief = Belief::new(&crane, kind.epsilon(), a.model.into(), Gains::PAPER)?;
    let reference = match (&a.trajectory, a.test) {
        (Some(p), _) => ReferenceSpec::Trajectory {
            name: p.display().to_string(),
            trajectory: Arc::new(crate::fly::read_trajectory(p, &crane)?),
        },
        (None, t) => ReferenceSpec::Test {
            test: match t.unwrap_or(TestArg::All) {
                TestArg::Waist => SuiteTest::Waist,
                TestArg::Shoulder => SuiteTest::Shoulder,
                TestArg::Elbow => SuiteTest::Elbow,
                TestArg::All => SuiteTest::All,
            },
            time_scale: 1.0,
        },
    };
    let spec = RunSpec::builder(Arc::clone(&crane), reference)
        .belief(belief)
        .profile(kind)
        .scenario(scenario)
        .law(law_kind)
        .force(true)
        .build()
        .map_err(|e| Failure::usage(e.to_string()))?;
    let study = spec
        .stability_study(poses)
        .expect("the twin with wrap cables")
        .map_err(|e| Failure::runtime(format!("the analysis: {e}")))?;
    if a.json {
        out!("{}", serde_json::to_string_pretty(&study)?);
        return Ok(());
    }
    let r = &study.report;
    out!(
        "{}, profile {}: the sampled closed loop of law {} ({} states) at {} Hz (motor lag {} ms), {}",
        study.crane,
        study.profile,
        study.law,
        study.states,
        study.control_hz,
        study.motor_tau_s * 1e3,
        study.what
    );
    out!(
        "{} of {} poses unstable; {} pose θ = ({:.2}°, {:.2}°, {:.2}°):",
        study.unstable,
        study.poses,
        if r.stable {
            "the least stable"
        } else {
            "the worst"
        },
        r.theta[0].to_degrees(),
        r.theta[1].to_degrees(),
        r.theta[2].to_degrees()
    );
    out!(
        "  largest |z| {:.6} (z = {:.6} {:+.6}i): growth {:+.3} /s at {:.2} Hz",
        r.max_modulus,
        r.dominant.re,
        r.dominant.im,
        r.growth_rate,
        r.frequency_hz
    );
    out!(
        "  cable mode {:.2} Hz, damping ratio {:.3}; static tensions A {:.1} N, B {:.1} N",
        r.cable_mode.frequency_hz,
        r.cable_mode.damping_ratio,
        r.tensions[0],
        r.tensions[1]
    );
    let delay = match r.delay_margin {
        Some(d) if d >= lsms_model::stability::MAX_DELAY_PERIODS => {
            format!("≥ {d} control periods")
        }
        Some(d) => format!(
            "{d} control periods ({:.1} ms)",
            d as f64 * 1e3 / study.control_hz
        ),
        None => "none (unstable without extra delay)".into(),
    };
    out!(
        "  gain margin {:.3}{}; delay margin {delay}",
        r.gain_margin,
        if r.stable {
            ""
        } else {
            " (the factor the gains would need to be cut to)"
        }
    );
    Ok(())
}
