//! Stability before flight: the loop parameters of a twin ([`loop_params_of`]: the profile's motors
//! and cables, the scenario's payload and gravity, the control rate) and the linearized sampled
//! closed loop of `lsms_model::stability` at poses along a reference ([`check`]). A run
//! specification applies them to itself (`RunSpec::loop_params`, `RunSpec::stability_check`,
//! `RunSpec::stability_at`), and `RunSpecBuilder::build` refuses a twin run the analysis finds
//! unstable unless forced. This module sits below `spec` and knows nothing of it.

use crate::reference::Reference;
use lsms_control::{Controller, Gains, Linearizable};
use lsms_model::stability::{
    analyse_grid, analyse_trajectory, dominant_eigenvalue, gain_margin, linearize, report,
    LoopParams, StabilityError, StabilityReport, MIN_GAIN_FACTOR, N_STATE,
};
use lsms_model::CraneModel;
use lsms_twin::{MotorModel, TwinOptions};

/// Poses sampled along a reference for the check (evenly in time, ends included).
pub const CHECK_POSES: usize = 25;

/// The linear model's loop parameters of a twin with `opts` at the control rate `control_hz`.
pub fn loop_params_of(opts: &TwinOptions, control_hz: f64) -> LoopParams {
    LoopParams {
        control_hz,
        motor_tau: match opts.motors {
            MotorModel::FirstOrder { tau, .. } => tau,
            MotorModel::Ideal => 0.0,
        },
        ea_scale: opts.ea_scale,
        damping_scale: opts.damping_scale,
        payload_kg: opts.payload_kg,
        gravity: opts.gravity,
        pulley_radius: opts.pulley_radius,
    }
}

/// `n` poses (≥ 2) of `path` evenly in time, both ends included.
pub fn poses_along(path: &dyn Reference, n: usize) -> Vec<[f64; 3]> {
    let (t0, t1) = (path.start_time(), path.end_time());
    let n = n.max(2);
    (0..n)
        .map(|i| {
            path.sample(t0 + (t1 - t0) * i as f64 / (n - 1) as f64)
                .theta
        })
        .collect()
}

/// What [`check`] found along a reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Check {
    /// Poses analysed.
    pub poses: usize,
    /// Poses whose loop is unstable.
    pub unstable: usize,
    /// The pose of the largest |z| (rad).
    pub worst_theta: [f64; 3],
    /// Its |z|.
    pub worst_modulus: f64,
    /// The full report of the worst pose (margins included) when the loop is unstable there; a
    /// stable loop's margins are left to `RunSpec::stability_at` (they cost as much as the check
    /// itself).
    pub report: Option<StabilityReport>,
}

/// The closed loop of `law` (the paper's law or an augmentation of it, on the belief) on `crane`
/// with the plant's loop parameters `params`, at [`CHECK_POSES`] poses along `path`: the largest
/// |z| and where.
pub fn check(
    crane: &CraneModel,
    law: &dyn Linearizable,
    params: &LoopParams,
    path: &dyn Reference,
) -> Result<Check, StabilityError> {
    let mut worst: Option<(f64, lsms_model::stability::Linearization)> = None;
    let mut unstable = 0;
    let poses = poses_along(path, CHECK_POSES);
    for theta in &poses {
        let lin = linearize(crane, law, params, *theta)?;
        let r = dominant_eigenvalue(lin.closed_loop(1.0))?.norm();
        unstable += usize::from(!(r < 1.0));
        if worst.as_ref().is_none_or(|w| r > w.0) {
            worst = Some((r, lin));
        }
    }
    let (worst_modulus, lin) = worst.ok_or(StabilityError::NoPoses)?;
    Ok(Check {
        poses: poses.len(),
        unstable,
        worst_theta: lin.theta,
        worst_modulus,
        report: if unstable > 0 {
            Some(report(&lin)?)
        } else {
            None
        },
    })
}

/// The gain margin `--gains auto` leaves at the worst pose: 2 (6 dB), the classical margin of a
/// loop whose plant (cable damping, motor lag) is known to a factor of about two.
pub const AUTO_GAIN_MARGIN: f64 = 2.0;

/// Why no gains could be chosen.
#[derive(Debug, thiserror::Error)]
pub enum AutoGainsError {
    /// The analysis failed at a pose (a slack cable at rest there, …).
    #[error(transparent)]
    Analysis(#[from] StabilityError),
    /// No factor on the gains makes the loop stable at a pose.
    #[error(
        "no gains make the loop stable: at θ = ({:.2}°, {:.2}°, {:.2}°) it is unstable even with the gains cut to {MIN_GAIN_FACTOR}× (a mode of {frequency_hz:.2} Hz grows at {growth_per_s:.3} /s; the cable mode there: {cable_mode_hz:.2} Hz, ζ = {cable_mode_zeta:.3}): the crane needs more cable damping or faster motors",
        theta_deg[0], theta_deg[1], theta_deg[2]
    )]
    NoStableGains {
        /// The pose (deg).
        theta_deg: [f64; 3],
        /// Growth of its dominant mode at the given gains (1/s).
        growth_per_s: f64,
        /// Frequency of that mode (Hz).
        frequency_hz: f64,
        /// The least damped cable mode's frequency (Hz).
        cable_mode_hz: f64,
        /// Its damping ratio.
        cable_mode_zeta: f64,
    },
}

/// `--gains auto`: the largest gains along the direction of `ctl`'s (their ratios kept, so that
/// Theorem 2's gain-ratio condition is unchanged) that leave a gain margin of [`AUTO_GAIN_MARGIN`]
/// at every pose of `poses`: κ_auto = κ · min_poses(gain margin) / [`AUTO_GAIN_MARGIN`]. Returns the
/// gains and the smallest margin of `ctl`'s own gains.
pub fn auto_gains(
    crane: &CraneModel,
    ctl: &Controller,
    params: &LoopParams,
    poses: &[[f64; 3]],
) -> Result<(Gains, f64), AutoGainsError> {
    let mut least = f64::INFINITY;
    for theta in poses {
        let lin = linearize(crane, ctl, params, *theta)?;
        let m = gain_margin(&lin)?;
        if !(m > 0.0) {
            let r = report(&lin)?;
            return Err(AutoGainsError::NoStableGains {
                theta_deg: theta.map(f64::to_degrees),
                growth_per_s: r.growth_rate,
                frequency_hz: r.frequency_hz,
                cable_mode_hz: r.cable_mode.frequency_hz,
                cable_mode_zeta: r.cable_mode.damping_ratio,
            });
        }
        least = least.min(m);
    }
    if !least.is_finite() {
        return Err(AutoGainsError::Analysis(StabilityError::NoPoses));
    }
    let s = least / AUTO_GAIN_MARGIN;
    let g = ctl.gains;
    Ok((
        Gains {
            kappa0: g.kappa0 * s,
            kappa1: g.kappa1 * s,
            kappa2: g.kappa2 * s,
        },
        least,
    ))
}

/// Schema of [`StabilitySummary`].
pub const STABILITY_SCHEMA: &str = "lsms.stability/1";

/// Where a stability study looks: poses along the reference, or a grid over Ω_s.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StudyPoses {
    /// This many poses (2 to 2000) evenly in time along the reference.
    Along(usize),
    /// An n × n grid (n from 2 to 60) of (θ1, θ2) over Ω_s at θ0 = 0.
    Grid(usize),
}

impl StudyPoses {
    /// Refuse a count outside its range, naming the CLI's flag and the value.
    pub fn check(self) -> Result<Self, String> {
        match self {
            StudyPoses::Along(n) if !(2..=2000).contains(&n) => {
                Err(format!("--poses {n} must be in [2, 2000]"))
            }
            StudyPoses::Grid(n) if !(2..=60).contains(&n) => {
                Err(format!("--grid {n} must be in [2, 60]"))
            }
            ok => Ok(ok),
        }
    }
}

/// One pose's verdict in a [`StabilitySummary`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PoseSummary {
    /// The pose (deg).
    pub theta_deg: [f64; 3],
    /// Whether every |z| < 1.
    pub stable: bool,
    /// The largest |z|.
    pub max_modulus: f64,
    /// Its growth rate ln|z|/T_s (1/s).
    pub growth_per_s: f64,
    /// Its frequency (Hz).
    pub frequency_hz: f64,
    /// The least damped cable mode's frequency (Hz).
    pub cable_mode_hz: f64,
    /// Its damping ratio.
    pub cable_mode_zeta: f64,
    /// The static tensions of A, B (N).
    pub tensions_n: [f64; 2],
    /// The gain margin.
    pub gain_margin: f64,
    /// Whole control periods of extra delay the loop takes (None: unstable without).
    pub delay_margin_periods: Option<usize>,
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

/// A stability study of one crane, law and reference (`lsms stability --json`, Python's
/// `lsms.stability`): the loop's worst pose among those analysed.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StabilitySummary {
    /// [`STABILITY_SCHEMA`].
    pub schema: &'static str,
    /// The crane's name.
    pub crane: String,
    /// The profile's key.
    pub profile: &'static str,
    /// The law and its parameters (`paper`, `l1 (a_s 5 1/s, C(s) 0.1 Hz, …)`, …).
    pub law: String,
    /// Dimension of the sampled closed loop's state (10 for the paper's law).
    pub states: usize,
    /// The control rate (Hz).
    pub control_hz: f64,
    /// The motors' lag τ (s).
    pub motor_tau_s: f64,
    /// What was analysed (`25 poses along the all test`, `an 9 × 9 grid …`).
    pub what: String,
    /// Poses analysed.
    pub poses: usize,
    /// Poses whose loop is unstable.
    pub unstable: usize,
    /// The worst pose (largest |z|).
    pub worst: PoseSummary,
    /// The worst pose's full report (for the text output).
    #[serde(skip)]
    pub report: StabilityReport,
}

/// The study of `law` (linearizable) on `crane` with the plant's `params`, at `poses` of
/// `path` (named `reference` in the report) or over a grid; `profile` and `law_name` name them.
#[allow(
    clippy::too_many_arguments,
    reason = "a study's inputs, which RunSpec::stability_study gathers from one specification"
)]
pub fn study(
    crane: &CraneModel,
    law: &dyn Linearizable,
    law_name: String,
    profile: &'static str,
    params: &LoopParams,
    path: &dyn Reference,
    reference: &str,
    poses: StudyPoses,
) -> Result<StabilitySummary, StabilityError> {
    let states = N_STATE
        + law
            .sampled_augmentation(params.period())
            .map_or(0, |aug| aug.states());
    let (what, worst) = match poses {
        StudyPoses::Grid(n) => (
            format!("an {n} × {n} grid of (θ1, θ2) over Ω_s"),
            analyse_grid(crane, law, params, n, n)?,
        ),
        StudyPoses::Along(n) => (
            format!("{n} poses along {reference}"),
            analyse_trajectory(crane, law, params, &poses_along(path, n))?,
        ),
    };
    Ok(StabilitySummary {
        schema: STABILITY_SCHEMA,
        crane: crane.name.clone(),
        profile,
        law: law_name,
        states,
        control_hz: params.control_hz,
        motor_tau_s: params.motor_tau,
        what,
        poses: worst.poses,
        unstable: worst.unstable,
        worst: PoseSummary::from(&worst.report),
        report: worst.report,
    })
}
