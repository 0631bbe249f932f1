//! Validation of the analytic model against the twin (issue §6): the paper's controller drives shoulder
//! and elbow slowly across Ω_s in the dynamic twin, and the joint angles where contact with the
//! spreaders D, I, H emerged are compared with the analytic transitions θ1*, θ2*, θ2** (Eq. 4–12), and
//! the twin's cable path lengths with the analytic ℓ_A, ℓ_B (Tables I–II) at the twin's actual θ.

use crate::beads::{BeadOptions, BeadTwin};
use crate::twin::{Twin, TwinError, TwinOptions, TwinState};
use crate::urdf::CraneModel;
use lsms_control::{Controller, Gains};
use std::f64::consts::TAU;

/// Physics rate (Hz) of the quasi-static validation sweep with the wrap model: half the twin's default
/// 2 kHz. The sweep moves at a few degrees per second, where the step size no longer matters: the
/// emerged transitions at 1 kHz and 2 kHz agree to 3e-9° and the cable lengths to 5e-10 m (measured with
/// `lsms validate --physics-hz 2000` against the default, radius 0 and the URDF's radii), and a test
/// checks that agreement. The bead chains keep the twin's 2 kHz ([`crate::beads`]).
pub const QUASI_STATIC_HZ: f64 = 1000.0;

/// Settings of a validation run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidateOptions {
    /// Override of all pulley radii (m); `None` = the URDF's radii, 0 = point pulleys.
    pub pulley_radius: Option<f64>,
    /// EA multiplier (100 = the stiff-cable profile).
    pub ea_scale: f64,
    /// Cable damping multiplier (1 = the URDF's damping).
    pub damping_scale: f64,
    /// Payload at K (kg).
    pub payload_kg: f64,
    /// Gravity (m/s², +z of {G}).
    pub gravity: f64,
    /// Physics rate (Hz); `None` = [`QUASI_STATIC_HZ`] for the wrap model, the twin's default
    /// (2 kHz) for the bead chains.
    pub physics_hz: Option<f64>,
    /// Control rate (Hz), zero-order hold between control ticks.
    pub control_hz: f64,
    /// Mean joint rate of the ramp (deg/s); the peak is twice this (cycloidal profile).
    pub rate_deg_s: f64,
    /// Distance (deg) kept from the joint limits at both ends of the ramp.
    pub margin_deg: f64,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        ValidateOptions {
            pulley_radius: None,
            ea_scale: 100.0,
            damping_scale: 1.0,
            payload_kg: 35.0,
            gravity: crate::twin::LUNAR_GRAVITY,
            physics_hz: None,
            control_hz: 400.0,
            rate_deg_s: 2.0,
            margin_deg: 1.0,
        }
    }
}

/// What the run found for one spreader.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpreaderResult {
    /// The spreader (D, I or H).
    pub spreader: char,
    /// The joint whose angle decides its contact (1 shoulder for D, 2 elbow for I and H).
    pub joint: usize,
    /// The analytic transition (deg), Eq. (4–12).
    pub analytic_deg: f64,
    /// Joint angle (deg) where the twin's contact changed going down, interpolated within the step.
    pub emerged_down_deg: Option<f64>,
    /// Joint angle (deg) where the twin's contact changed going up.
    pub emerged_up_deg: Option<f64>,
    /// Number of contact changes going down (1 = clean transition).
    pub changes_down: usize,
    /// Number of contact changes going up.
    pub changes_up: usize,
    /// Largest |analytic ℓ − twin ℓ| (m) of the cable this spreader belongs to, along the run.
    pub max_length_diff_m: f64,
}

impl SpreaderResult {
    /// emerged_down − analytic (deg).
    pub fn diff_down_deg(&self) -> Option<f64> {
        self.emerged_down_deg.map(|x| x - self.analytic_deg)
    }
    /// emerged_up − analytic (deg).
    pub fn diff_up_deg(&self) -> Option<f64> {
        self.emerged_up_deg.map(|x| x - self.analytic_deg)
    }
}

/// The result of a validation run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidateReport {
    /// Spreaders D, I, H in that order.
    pub spreaders: [SpreaderResult; 3],
    /// Largest |analytic ℓ − twin ℓ| of cables A and B (m).
    pub max_length_diff_m: [f64; 2],
    /// Largest tracking error |θ − θ_d| of shoulder and elbow (deg).
    pub max_tracking_error_deg: [f64; 2],
    /// Smallest tension of cables A and B along the run (N).
    pub min_tension_n: [f64; 2],
    /// Number of steps at whose end cable A, B was slack (stiff cables bounce off their static stretch).
    pub slack_steps: [u64; 2],
    /// Pulley radius used (m), `None` = the URDF's.
    pub pulley_radius: Option<f64>,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Physics rate (Hz) of the run.
    pub physics_hz: f64,
    /// Physics steps taken.
    pub steps: u64,
}

/// Cycloidal ramp from `a` to `b` over `T`: position and rate at `t` ∈ [0, T].
fn cycloid(a: f64, b: f64, period: f64, t: f64) -> (f64, f64) {
    let tau = (t / period).clamp(0.0, 1.0);
    (
        a + (b - a) * (tau - (TAU * tau).sin() / TAU),
        (b - a) / period * (1.0 - (TAU * tau).cos()),
    )
}

/// Signed contact measure of pulley `slot` of the twin state: in contact, the wrap angle times the
/// reduced span length (≈ the chord's penetration, m); clear, minus the clearance (m).
fn contact_measure(s: &TwinState, slot: usize) -> f64 {
    let p = &s.pulleys[slot];
    if !p.in_contact {
        return -p.clearance;
    }
    let (cable, k) = match slot {
        0 => (0, 0),
        n => (1, n - 1),
    };
    let path = &s.paths[cable];
    let m = (0..k).filter(|&i| path.pulleys[i].in_contact).count();
    let pts = path.points();
    let l1 = (pts[1 + 2 * m] - pts[2 * m]).norm();
    let l2 = (pts[3 + 2 * m] - pts[2 + 2 * m]).norm();
    let inv = 1.0 / l1.max(1e-9) + 1.0 / l2.max(1e-9);
    p.wrap_angle / inv
}

/// What a validation run reads of a plant after a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidationSample {
    /// Simulated time (s).
    pub t: f64,
    /// True joint angles (rad).
    pub theta: [f64; 3],
    /// Sensed joint angles (rad).
    pub theta_sensed: [f64; 3],
    /// Contact of pulleys D, F, H, I.
    pub contact: [bool; 4],
    /// Signed contact measure of D, F, H, I (m): positive in contact, negative clear; its zero
    /// crossing interpolates the transition within a step.
    pub measure: [f64; 4],
    /// Cable path lengths of A, B (m).
    pub path_length: [f64; 2],
    /// Tensions of A, B (N).
    pub tension: [f64; 2],
}

/// A twin that [`run_validation_with`] can drive: the wrap-model [`Twin`] or the [`BeadTwin`].
pub trait ValidationPlant {
    /// Physics step (s).
    fn dt(&self) -> f64;
    /// One physics step with motor commands ω_c (rad/s).
    fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), TwinError>;
    /// The state after the last step.
    fn sample(&self) -> ValidationSample;
}

impl ValidationPlant for Twin {
    fn dt(&self) -> f64 {
        Twin::dt(self)
    }
    fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), TwinError> {
        Twin::step(self, omega_c)
    }
    fn sample(&self) -> ValidationSample {
        let s = self.state();
        ValidationSample {
            t: s.t,
            theta: s.theta,
            theta_sensed: s.theta_sensed,
            contact: s.pulleys.map(|p| p.in_contact),
            measure: [0, 1, 2, 3].map(|k| contact_measure(s, k)),
            path_length: s.path_length,
            tension: s.tension,
        }
    }
}

impl ValidationPlant for BeadTwin {
    fn dt(&self) -> f64 {
        BeadTwin::dt(self)
    }
    fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), TwinError> {
        BeadTwin::step(self, omega_c)
    }
    fn sample(&self) -> ValidationSample {
        let s = self.state();
        ValidationSample {
            t: s.t,
            theta: s.theta,
            theta_sensed: s.theta_sensed,
            contact: s.pulleys.map(|p| p.in_contact),
            // The beads' smallest gap to the pulley circle (m), negated: ≥ 0 on the pulley.
            measure: s.pulleys.map(|p| -p.gap),
            path_length: s.path_length,
            tension: s.tension,
        }
    }
}

/// The validation twin's options from the validation options, starting at θ = (0, θ1, θ2), at
/// `default_hz` unless `opts` sets the physics rate.
fn twin_options(opts: &ValidateOptions, theta: [f64; 3], default_hz: f64) -> TwinOptions {
    TwinOptions {
        physics_hz: opts.physics_hz.unwrap_or(default_hz),
        gravity: opts.gravity,
        payload_kg: opts.payload_kg,
        pulley_radius: opts.pulley_radius,
        ea_scale: opts.ea_scale,
        damping_scale: opts.damping_scale,
        initial_theta: theta,
        ..TwinOptions::default()
    }
}

/// [`run_validation`] with the bead-chain cables of [`crate::beads`] instead of the wrap model.
pub fn run_validation_beads(
    model: &CraneModel,
    opts: &ValidateOptions,
    beads: BeadOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<ValidateReport, TwinError> {
    run_validation_with(
        model,
        opts,
        &mut |th| {
            let hz = TwinOptions::default().physics_hz;
            BeadTwin::new(model, twin_options(opts, th, hz), beads)
        },
        progress,
    )
}

/// Drive the paper's controller (Gains::PAPER, nominal = this model) down and up across Ω_s in the
/// twin and compare the emerged contacts and lengths with the analytic model. `progress` receives the
/// completed fraction (0–1) about a hundred times.
pub fn run_validation(
    model: &CraneModel,
    opts: &ValidateOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<ValidateReport, TwinError> {
    run_validation_with(
        model,
        opts,
        &mut |th| Twin::new(model, twin_options(opts, th, QUASI_STATIC_HZ)),
        progress,
    )
}

/// The validation run on any [`ValidationPlant`], built by `build` at the start pose θ.
pub fn run_validation_with<P: ValidationPlant>(
    model: &CraneModel,
    opts: &ValidateOptions,
    build: &mut dyn FnMut([f64; 3]) -> Result<P, TwinError>,
    progress: &mut dyn FnMut(f64),
) -> Result<ValidateReport, TwinError> {
    for (name, v, ok) in [
        ("rate_deg_s", opts.rate_deg_s, opts.rate_deg_s > 0.0),
        ("control_hz", opts.control_hz, opts.control_hz > 0.0),
        ("margin_deg", opts.margin_deg, opts.margin_deg >= 0.0),
    ] {
        if !(ok && v.is_finite()) {
            return Err(TwinError::BadOption {
                name,
                value: v,
                reason: "out of range",
            });
        }
    }
    let analytic = model.analytic();
    let env = model.envelope;
    let m = opts.margin_deg.to_radians();
    let hi = [env.theta_max[1] - m, env.theta_max[2] - m];
    let lo = [env.theta_min[1] + m, env.theta_min[2] + m];
    let span = (hi[0] - lo[0]).abs().max((hi[1] - lo[1]).abs());
    let period = span.to_degrees() / opts.rate_deg_s;
    let mut twin = build([0.0, hi[0], hi[1]])?;
    let ctrl = Controller::new(analytic, Gains::PAPER);
    let dt = twin.dt();
    let sub = ((1.0 / (dt * opts.control_hz)).round() as u64).max(1);
    let total = (2.0 * period / dt).ceil() as u64;

    let spreader = [
        ('D', 1usize, analytic.tr.theta1_star, 0usize),
        ('I', 2, analytic.tr.theta2_star, 3),
        ('H', 2, analytic.tr.theta2_star2, 2),
    ];
    let mut res = spreader.map(|(c, j, a, _)| SpreaderResult {
        spreader: c,
        joint: j,
        analytic_deg: a.to_degrees(),
        emerged_down_deg: None,
        emerged_up_deg: None,
        changes_down: 0,
        changes_up: 0,
        max_length_diff_m: 0.0,
    });
    let mut max_dl = [0.0f64; 2];
    let mut max_err = [0.0f64; 2];
    let mut min_t = [f64::INFINITY; 2];
    let mut slack = [0u64; 2];
    let mut omega_c = [0.0; 3];
    let mut prev = twin.sample();
    let mut last_report = 0u64;
    for k in 0..total {
        let t = k as f64 * dt;
        if k % sub == 0 {
            let (down, tt) = if t < period {
                (true, t)
            } else {
                (false, t - period)
            };
            let (a1, b1, a2, b2) = if down {
                (hi[0], lo[0], hi[1], lo[1])
            } else {
                (lo[0], hi[0], lo[1], hi[1])
            };
            let (th1, w1) = cycloid(a1, b1, period, tt);
            let (th2, w2) = cycloid(a2, b2, period, tt);
            let s = twin.sample();
            max_err[0] = max_err[0].max((s.theta[1] - th1).abs().to_degrees());
            max_err[1] = max_err[1].max((s.theta[2] - th2).abs().to_degrees());
            omega_c = ctrl
                .command(&s.theta_sensed, &[0.0, th1, th2], &[0.0, w1, w2])
                .omega_c;
        }
        twin.step(&omega_c)?;
        let s = &twin.sample();
        let down = s.t <= period;
        for (r, &(_, j, _, slot)) in res.iter_mut().zip(&spreader) {
            if s.contact[slot] != prev.contact[slot] {
                let m0 = prev.measure[slot];
                let m1 = s.measure[slot];
                let f = if m0 != m1 {
                    (m0 / (m0 - m1)).clamp(0.0, 1.0)
                } else {
                    0.5
                };
                let th = (prev.theta[j] + f * (s.theta[j] - prev.theta[j])).to_degrees();
                if down {
                    r.changes_down += 1;
                    r.emerged_down_deg.get_or_insert(th);
                } else {
                    r.changes_up += 1;
                    r.emerged_up_deg.get_or_insert(th);
                }
            }
        }
        let c = analytic.cables(s.theta[1], s.theta[2]);
        max_dl[0] = max_dl[0].max((c.a.length - s.path_length[0]).abs());
        max_dl[1] = max_dl[1].max((c.b.length - s.path_length[1]).abs());
        min_t[0] = min_t[0].min(s.tension[0]);
        min_t[1] = min_t[1].min(s.tension[1]);
        for c in 0..2 {
            if s.tension[c] <= 0.0 {
                slack[c] += 1;
            }
        }
        prev = *s;
        if (k + 1) * 100 / total > last_report {
            last_report = (k + 1) * 100 / total;
            progress((k + 1) as f64 / total as f64);
        }
    }
    res[0].max_length_diff_m = max_dl[0];
    res[1].max_length_diff_m = max_dl[1];
    res[2].max_length_diff_m = max_dl[1];
    Ok(ValidateReport {
        spreaders: res,
        max_length_diff_m: max_dl,
        max_tracking_error_deg: max_err,
        min_tension_n: min_t,
        slack_steps: slack,
        pulley_radius: opts.pulley_radius,
        sim_time_s: twin.sample().t,
        physics_hz: 1.0 / dt,
        steps: total,
    })
}
