//! `lsms stability`: the linearized sampled closed loop of a crane and its law (the paper's or an
//! augmentation of it) at poses
//! along a trajectory (a test of the suite, a trajectory file) or over a grid of Ω_s, before any
//! flight (`lsms_model::stability`, `lsms_sim::stability`).

use crate::fly::{ModelArg, ProfileArg, ScenarioArgs, TestArg};
use crate::Failure;
use lsms_control::Gains;
use lsms_model::stability::{analyse, analyse_grid, StabilityReport};
use lsms_sim::profile::ProfileKind;
use lsms_sim::reference::SuiteTest;
use lsms_sim::spec::{Belief, ReferenceSpec, RunSpec};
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
    /// The control law: paper, l1 or integral (an augmentation's own states, its predictor,
    /// filter or integrator, enter the linearized loop).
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

/// One pose's verdict (`lsms stability --json`).
#[derive(serde::Serialize)]
struct PoseSummary {
    theta_deg: [f64; 3],
    stable: bool,
    max_modulus: f64,
    growth_per_s: f64,
    frequency_hz: f64,
    cable_mode_hz: f64,
    cable_mode_zeta: f64,
    tensions_n: [f64; 2],
    gain_margin: f64,
    /// Whole control periods of extra delay the loop takes (None: unstable without).
    delay_margin_periods: Option<usize>,
}

impl From<&StabilityReport> for PoseSummary {
    fn from(r: &StabilityReport) -> Self {
        PoseSummary {
            theta_deg: r.theta.map(f64::to_degrees),
            stable: r.stable,
            max_modulus: r.max_modulus,
            growth_per_s: r.growth_rate,
            frequency_hz: r.frequency_hz,
            cable_mode_hz: r.cable_mode.frequency_hz,
            cable_mode_zeta: r.cable_mode.damping_ratio,
            tensions_n: r.tensions,
            gain_margin: r.gain_margin,
            delay_margin_periods: r.delay_margin,
        }
    }
}

/// The report of `lsms stability --json`.
#[derive(serde::Serialize)]
struct StabilitySummary {
    schema: &'static str,
    crane: String,
    profile: &'static str,
    /// The law and its parameters (`paper`, `l1 (a_s 5 1/s, C(s) 0.1 Hz, …)`, …).
    law: String,
    /// Dimension of the sampled closed loop's state (10 for the paper's law).
    states: usize,
    control_hz: f64,
    motor_tau_s: f64,
    what: String,
    poses: usize,
    unstable: usize,
    worst: PoseSummary,
}

/// `lsms stability`.
pub fn stability(a: &StabilityArgs) -> Result<(), Failure> {
    let law_kind = crate::fly::law_arg(&a.law)?;
    if !(2..=2000).contains(&a.poses) {
        return Err(Failure::usage(format!(
            "--poses {} must be in [2, 2000]",
            a.poses
        )));
    }
    if let Some(n) = a.grid {
        if !(2..=60).contains(&n) {
            return Err(Failure::usage(format!("--grid {n} must be in [2, 60]")));
        }
    }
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
    let what = match &reference {
        ReferenceSpec::Test { test, .. } => {
            format!("{} poses along the {} test", a.poses, test.key())
        }
        ReferenceSpec::Trajectory { name, .. } => format!("{} poses along {name}", a.poses),
        ReferenceSpec::Sweep(_) => unreachable!("not built here"),
    };
    let spec = RunSpec::builder(Arc::clone(&crane), reference)
        .belief(belief)
        .profile(kind)
        .scenario(scenario)
        .law(law_kind)
        .force(true)
        .build()
        .map_err(|e| Failure::usage(e.to_string()))?;
    let params = spec.loop_params().expect("the twin with wrap cables");
    let law = spec.law();
    let Some(ctl) = law.linearizable() else {
        return Err(Failure::usage(format!(
            "--law {}: the analysis cannot linearize this law",
            a.law
        )));
    };
    let states = lsms_model::stability::N_STATE
        + ctl
            .sampled_augmentation(params.period())
            .map_or(0, |aug| aug.states());
    let (what, worst) = match a.grid {
        Some(n) => (
            format!("an {n} × {n} grid of (θ1, θ2) over Ω_s"),
            analyse_grid(&crane, ctl, &params, n, n),
        ),
        None => {
            let poses = lsms_sim::stability::poses_along(spec.path(), a.poses);
            (
                what,
                lsms_model::stability::analyse_trajectory(&crane, ctl, &params, &poses),
            )
        }
    };
    let worst = worst.map_err(|e| Failure::runtime(format!("the analysis: {e}")))?;
    let r = &worst.report;
    // The report's own pose, analysed again, is the same (a check of the worst-pose bookkeeping).
    debug_assert_eq!(
        analyse(&crane, ctl, &params, r.theta)
            .ok()
            .map(|x| x.max_modulus),
        Some(r.max_modulus)
    );
    if a.json {
        let s = StabilitySummary {
            schema: "lsms.stability/1",
            crane: crane.name.clone(),
            profile: kind.key(),
            law: law.describe(),
            states,
            control_hz: params.control_hz,
            motor_tau_s: params.motor_tau,
            what,
            poses: worst.poses,
            unstable: worst.unstable,
            worst: PoseSummary::from(r),
        };
        out!("{}", serde_json::to_string_pretty(&s)?);
        return Ok(());
    }
    out!(
        "{}, profile {}: the sampled closed loop of law {} ({states} states) at {} Hz (motor lag {} ms), {what}",
        crane.name,
        kind.key(),
        law.describe(),
        params.control_hz,
        params.motor_tau * 1e3
    );
    out!(
        "{} of {} poses unstable; {} pose θ = ({:.2}°, {:.2}°, {:.2}°):",
        worst.unstable,
        worst.poses,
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
            d as f64 * 1e3 / params.control_hz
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
