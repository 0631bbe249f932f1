//! Validation of the analytic model against the twin (issue §6): the paper's controller drives shoulder
//! and elbow slowly across Ω_s in the dynamic twin, and the joint angles where contact with the
//! spreaders D, I, H emerged are compared with the analytic transitions θ1*, θ2*, θ2** (Eq. 4–12), and
//! the twin's cable path lengths with the analytic ℓ_A, ℓ_B (Tables I–II) at the twin's actual θ.
//! The kinematic validation ([`run_kinematic_validation`], issue 15) moves the crane along the same
//! sweep as prescribed motion instead, once with the wrap model and once with a bead chain whose
//! contact comes from Rapier's narrow phase, and compares the two.

use crate::profile::ProfileKind;
use crate::reference::{Reference, Sweep};
use crate::runner::{
    fly, LoopOptions, Observation, Observer, Plant, PlantError, Prescribed, RunError, Tick,
    TwinPlant,
};
use crate::spec::{
    Belief, CableKind, PlantKind, PlantOverrides, ReferenceSpec, RunSpec, Scenario, SpecError,
};
use lsms_control::sheave::PulleyRadii;
use lsms_control::{Cables, Controller, Gains, Joint, Pulley};
use lsms_model::belief::CableGeometry;
use lsms_model::CraneModel;
use lsms_twin::beads::{BeadOptions, BeadTwin, ChainStats};
use lsms_twin::twin::{TwinError, TwinOptions};
use std::sync::Arc;

/// Physics rate (Hz) of the quasi-static validation sweep with the wrap model: half the twin's default
/// 2 kHz. The sweep moves at a few degrees per second, where the step size no longer matters: the
/// emerged transitions at 1 kHz and 2 kHz agree to 3e-9° and the cable lengths to 5e-10 m (measured with
/// `lsms validate --physics-hz 2000` against the default, radius 0 and the URDF's radii), and a test
/// checks that agreement. The bead chains keep the twin's 2 kHz ([`lsms_twin::beads`]).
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
    /// The analytic model the controller uses and the twin is compared with: point pulleys (the
    /// paper's) or sheaves of the twin's pulley radii (`pulley_radius` when set).
    pub model: CableGeometry,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        ValidateOptions {
            pulley_radius: None,
            ea_scale: 100.0,
            damping_scale: 1.0,
            payload_kg: 35.0,
            gravity: lsms_twin::twin::LUNAR_GRAVITY,
            physics_hz: None,
            control_hz: 400.0,
            rate_deg_s: 2.0,
            margin_deg: 1.0,
            model: CableGeometry::Point,
        }
    }
}

/// Largest pulley radius (m) a validation or sweep takes: ten times the LSMS-L35's 20 mm pulleys.
pub const MAX_PULLEY_RADIUS: f64 = 0.2;

/// A validation option refused by [`ValidateOptions::check`]: the option's name as the command line
/// spells it (`rate`, `ea-scale`, `damping-scale`, `pulley-radius`), its value, and what it must be.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{name} {} {reason}", lsms_control::short_num(*value))]
pub struct OptionError {
    /// The option.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must be (`is not a finite number`, `must be in [0.01, 100] deg/s`, ...).
    pub reason: String,
}

impl ValidateOptions {
    /// Check the options a caller sets (the ramp's rate, the cables' EA and damping multipliers, the
    /// pulley radius) against the bounds that keep a validation's size finite and its physics
    /// meaningful; the scenario's ranges are [`Scenario::new`]'s. The command line and the Python
    /// package both check through here.
    pub fn check(&self) -> Result<(), OptionError> {
        let err = |name, value, reason: String| {
            Err(OptionError {
                name,
                value,
                reason,
            })
        };
        for (name, v) in [
            ("ea-scale", self.ea_scale),
            ("damping-scale", self.damping_scale),
            ("rate", self.rate_deg_s),
        ] {
            if !v.is_finite() {
                return err(name, v, "is not a finite number".into());
            }
        }
        if !(0.01..=100.0).contains(&self.rate_deg_s) {
            return err(
                "rate",
                self.rate_deg_s,
                "must be in [0.01, 100] deg/s".into(),
            );
        }
        if !(0.01..=1e4).contains(&self.ea_scale) {
            return err("ea-scale", self.ea_scale, "must be in [0.01, 10000]".into());
        }
        if !(0.0..=1e4).contains(&self.damping_scale) {
            return err(
                "damping-scale",
                self.damping_scale,
                "must be in [0, 10000]".into(),
            );
        }
        self.pulley_radius.map_or(Ok(()), check_pulley_radius)
    }
}

/// Check a pulley radius override (m) of a validation or a sweep: in [0, [`MAX_PULLEY_RADIUS`]].
pub fn check_pulley_radius(r: f64) -> Result<(), OptionError> {
    if r.is_finite() && (0.0..=MAX_PULLEY_RADIUS).contains(&r) {
        return Ok(());
    }
    Err(OptionError {
        name: "pulley-radius",
        value: r,
        reason: format!("must be a length in [0, {MAX_PULLEY_RADIUS}] m"),
    })
}

/// What the run found for one spreader.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpreaderResult {
    /// The spreader (D, I or H).
    pub spreader: Pulley,
    /// The joint whose angle decides its contact (shoulder for D, elbow for I and H).
    pub joint: Joint,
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

/// The validation twin's options from the validation options, starting at θ, at `default_hz` unless
/// `opts` sets the physics rate.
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

/// Largest spool tension (N) a kinematic validation accepts: far above any static tension of the
/// crane (hundreds of N), low enough that Rapier's contacts stay meaningful.
pub const MAX_SPOOL_TENSION: f64 = 1.0e5;

/// Physics rate (Hz) of the kinematic validation, for the wrap model and the chains alike (same
/// motion, same steps): the bead twin's 2 kHz.
pub const KINEMATIC_HZ: f64 = 2000.0;

/// The result of a kinematic validation ([`run_kinematic_validation`]): the wrap model and a chain
/// model moved along the same prescribed sweep, each cable held at the same spool tension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicReport {
    /// Spool tension (N) of A, B.
    pub tension_n: [f64; 2],
    /// The wrap model's run (contact purely geometric).
    pub wrap: ValidateReport,
    /// The chain's run (contact from Rapier's narrow phase).
    pub chain: ValidateReport,
    /// The chain's own figures (length against the wrap path, tension, spool span, lift-off from F).
    pub stats: ChainStats,
    /// Spool span (m) of A, B at the start: the free cable between spool point and chain.
    pub spool_span_m: [f64; 2],
    /// Beads per cable (A, B).
    pub beads: [usize; 2],
    /// Wall time (s) of the wrap run and of the chain run.
    pub wall_s: [f64; 2],
}

/// Kinematic validation (issue 15): shoulder and elbow follow the [`Sweep`] exactly (prescribed
/// motion, [`Prescribed`]) while each spool holds its cable at `tension` (N, of A and B; `None` =
/// the wrap model's static tension of each cable at the start pose), once with the wrap model and
/// once with the bead chains of [`BeadTwin::prescribed`], at [`KINEMATIC_HZ`] unless `opts` sets
/// the rate. The chain's spool-end bead starts far enough from the spool point that its free span
/// stays between two segment lengths and the first pulley along the whole sweep. `progress`
/// receives the completed fraction (0–1).
pub fn run_kinematic_validation(
    model: &CraneModel,
    opts: &ValidateOptions,
    beads: BeadOptions,
    tension: Option<[f64; 2]>,
    progress: &mut dyn FnMut(f64),
) -> Result<KinematicReport, TwinError> {
    check(opts)?;
    let sweep = Sweep::new(model, opts.rate_deg_s, opts.margin_deg);
    run_kinematic_sweep(model, opts, beads, tension, &sweep, progress)
}

/// [`run_kinematic_validation`] along any `sweep` (a short one across one transition, or one
/// inside a configuration); `opts.rate_deg_s` and `opts.margin_deg` are not used.
pub fn run_kinematic_sweep(
    model: &CraneModel,
    opts: &ValidateOptions,
    beads: BeadOptions,
    tension: Option<[f64; 2]>,
    sweep: &Sweep,
    progress: &mut dyn FnMut(f64),
) -> Result<KinematicReport, TwinError> {
    check(opts)?;
    if !(sweep.period.is_finite()
        && sweep.period > 0.0
        && sweep.hi.iter().chain(&sweep.lo).all(|x| x.is_finite()))
    {
        return Err(TwinError::BadOption {
            name: "sweep",
            value: sweep.period,
            reason: "needs finite ends and a finite period > 0",
        });
    }
    if !(1..=10_000).contains(&beads.beads) {
        return Err(TwinError::BadOption {
            name: "beads",
            value: beads.beads as f64,
            reason: "must be 1..=10000",
        });
    }
    for t in tension.iter().flatten() {
        if !(t.is_finite() && *t > 0.0 && *t <= MAX_SPOOL_TENSION) {
            return Err(TwinError::BadOption {
                name: "tension",
                value: *t,
                reason: "must be in (0, 1e5] N",
            });
        }
    }
    let topts = twin_options(opts, sweep.start(), KINEMATIC_HZ);
    let wrap_plant = TwinPlant::new(model, topts)?;
    let t_set = tension.unwrap_or(wrap_plant.twin.state().tension);
    // The chain's fixed length leaves the spool span d(t) = d0 + ℓ(t) − ℓ(0): sample the sweep's
    // path lengths and free first spans (spool point to the first tangent point) with the wrap model.
    let mut probe = wrap_plant.twin.clone();
    let l_start = [0, 1].map(|c| probe.state().paths[c].length);
    let samples = 400;
    let mut l_min = l_start;
    let mut dl = Vec::with_capacity(samples + 1);
    // Where along each chain (distance from the attachment) a pulley comes near the cable along
    // the sweep: its entry and exit tangent points, or the span point closest to it while the cable
    // clears it (geometry only: contact is left to the narrow phase), for the refined chain.
    let mut near: [Vec<(f64, f64)>; 2] = [Vec::new(), Vec::new()];
    for i in 0..=samples {
        let t = sweep.end_time() * i as f64 / samples as f64;
        probe.set_pose(sweep.sample(t).theta)?;
        let s = probe.state();
        let mut row = [(0.0, 0.0); 2];
        for c in 0..2 {
            let pts = s.paths[c].points();
            for (k, p) in s.paths[c].pulleys().iter().enumerate() {
                if near[c].len() <= k {
                    near[c].push((f64::INFINITY, f64::NEG_INFINITY));
                }
                // A pulley the span clears by more than the chain's sag can reach is not near.
                if !p.in_contact && p.clearance > NEAR_CLEARANCE {
                    continue;
                }
                let (a, b) = (from_end(pts, p.entry), from_end(pts, p.exit));
                let r = &mut near[c][k];
                *r = (r.0.min(a.min(b)), r.1.max(a.max(b)));
            }
            let free = (pts[1] - pts[0]).norm();
            row[c] = (s.paths[c].length - l_start[c], free);
            l_min[c] = l_min[c].min(s.paths[c].length);
        }
        dl.push(row);
    }
    let n = lsms_twin::beads::chain_counts(beads.beads, wrap_plant.twin.state().rest_length);
    let mut span = [0.0; 2];
    for c in 0..2 {
        let seg = l_start[c] / n[c] as f64;
        span[c] = l_start[c] - l_min[c] + 2.0 * seg;
        let worst = dl
            .iter()
            .map(|r| span[c] + r[c].0 - r[c].1)
            .fold(f64::NEG_INFINITY, f64::max);
        if worst > -seg {
            // The span is two segments at the sweep's shortest path: a coarse chain (long
            // segments) or a sweep that changes the path by more than its first straight span.
            return Err(TwinError::BadOption {
                name: "beads",
                value: beads.beads as f64,
                reason: "leave a spool span that would reach the first pulley along this sweep \
                         (too few beads, or the sweep changes the cable's length too much)",
            });
        }
    }
    let clock = std::time::Instant::now();
    let mut wrap = Prescribed {
        plant: wrap_plant,
        reference: sweep,
        tension: t_set,
    };
    let law = validation_law(model, opts)?;
    let wrap_report = validate_on(&mut wrap, law, opts, sweep, &mut |f| progress(0.03 * f))?;
    let wall_wrap = clock.elapsed().as_secs_f64();
    // Margin of the fine stretches: three coarse segments past the extreme tangent points.
    for c in 0..2 {
        let margin = 3.0 * l_start[c] / n[c] as f64;
        near[c].retain(|r| r.0 <= r.1);
        for r in &mut near[c] {
            *r = ((r.0 - margin).max(0.0), r.1 + margin);
        }
    }
    let clock = std::time::Instant::now();
    let mut chain = Prescribed {
        plant: BeadTwin::prescribed_refined(model, topts, beads, span, t_set, &near)?,
        reference: sweep,
        tension: t_set,
    };
    let chain_report = validate_on(&mut chain, law, opts, sweep, &mut |f| {
        progress(0.03 + 0.97 * f)
    })?;
    let wall_chain = clock.elapsed().as_secs_f64();
    let stats = chain
        .plant
        .chain_stats()
        .ok_or_else(|| TwinError::Model("the chain twin lost its prescribed mode".into()))?;
    Ok(KinematicReport {
        tension_n: t_set,
        wrap: wrap_report,
        chain: chain_report,
        stats,
        spool_span_m: span,
        beads: chain.plant.bead_counts(),
        wall_s: [wall_wrap, wall_chain],
    })
}

/// Clearance (m) of the wrap path's span from a pulley below which the refined chain
/// ([`BeadOptions::refine`]) counts the pulley as near: the bead polygon lies within s²/(8 r)
/// (2 mm at the default N) of the wrap path, so 10 mm leaves a wide margin.
const NEAR_CLEARANCE: f64 = 0.01;

/// Distance (m) from the end of the polyline `pts` to its point closest to `p`.
fn from_end(pts: &[nalgebra::Vector3<f64>], p: nalgebra::Vector3<f64>) -> f64 {
    let total: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let (mut best, mut at, mut s) = (f64::INFINITY, 0.0, 0.0);
    for w in pts.windows(2) {
        let d = w[1] - w[0];
        let l = d.norm();
        let f = if l > 0.0 {
            ((p - w[0]).dot(&d) / (l * l)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let e = (w[0] + d * f - p).norm();
        if e < best {
            best = e;
            at = s + f * l;
        }
        s += l;
    }
    total - at
}

/// [`run_validation`] with the bead-chain cables of [`lsms_twin::beads`] instead of the wrap model:
/// the closed loop on the bead plant (experimental: the controller does not hold the crane on it,
/// docs/beads.md).
pub fn run_validation_beads(
    model: &CraneModel,
    opts: &ValidateOptions,
    beads: BeadOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<ValidateReport, TwinError> {
    check(opts)?;
    let sweep = Sweep::new(model, opts.rate_deg_s, opts.margin_deg);
    let hz = TwinOptions::default().physics_hz;
    let mut plant = BeadTwin::new(model, twin_options(opts, sweep.start(), hz), beads)?;
    let ctrl = validation_law(model, opts)?;
    validate_on(&mut plant, ctrl, opts, &sweep, progress)
}

/// Drive the paper's controller (Gains::PAPER, nominal = this model) down and up across Ω_s in the
/// twin and compare the emerged contacts and lengths with the analytic model. `progress` receives the
/// completed fraction (0–1) about a hundred times.
pub fn run_validation(
    model: &CraneModel,
    opts: &ValidateOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<ValidateReport, TwinError> {
    run_validation_believing(model, model, opts, progress)
}

/// [`run_validation`] of the twin of `model` with a controller, and a comparison, that believe in
/// the crane `belief` (its URDF's points and, for the sheave model, its pulley radii). The run is a
/// [`RunSpec`]: the ideal profile's twin with the validation's pulley radii, cable stiffness and
/// damping, at [`QUASI_STATIC_HZ`] unless `opts` sets the rate, flying the [`Sweep`].
pub fn run_validation_believing(
    model: &CraneModel,
    belief: &CraneModel,
    opts: &ValidateOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<ValidateReport, TwinError> {
    check(opts)?;
    let sweep = Sweep::new(model, opts.rate_deg_s, opts.margin_deg);
    let ctrl = validation_law(belief, opts)?;
    let bad = |e: SpecError| match e {
        SpecError::TooLong { duration_s, .. } => TwinError::BadOption {
            name: "rate_deg_s",
            value: opts.rate_deg_s,
            reason: if duration_s.is_finite() {
                "makes the sweep longer than a run may be (runner::MAX_TICKS)"
            } else {
                "makes the sweep endless"
            },
        },
        other => TwinError::Model(format!("the validation's run: {other}")),
    };
    let scenario = Scenario::new(
        opts.payload_kg,
        opts.gravity,
        Some(opts.physics_hz.unwrap_or(QUASI_STATIC_HZ)),
    )
    .map_err(bad)?;
    let spec = RunSpec::builder(Arc::new(model.clone()), ReferenceSpec::Sweep(sweep))
        .belief(Belief::of_law(&ctrl, ProfileKind::Ideal))
        .profile(ProfileKind::Ideal)
        .plant(PlantKind::Twin(CableKind::Wrap))
        .scenario(scenario)
        .control(LoopOptions {
            control_hz: opts.control_hz,
            t_end: None,
        })
        .overrides(PlantOverrides {
            pulley_radius: Some(opts.pulley_radius),
            ea_scale: Some(opts.ea_scale),
            damping_scale: Some(opts.damping_scale),
            ..PlantOverrides::default()
        })
        .build()
        .map_err(bad)?;
    let mut assembly = spec.assemble(&ctrl.model)?;
    validate_on(assembly.plant_mut(), ctrl, opts, &sweep, progress)
}

/// The controller of a validation: the paper's law on the exact model of `model`, with point
/// pulleys or its sheaves (of the validation's pulley radius when it sets one).
fn validation_law(model: &CraneModel, opts: &ValidateOptions) -> Result<Controller, TwinError> {
    let analytic = model.analytic();
    Ok(match opts.model {
        CableGeometry::Point => Controller::new(analytic, Gains::PAPER),
        CableGeometry::Sheave => {
            let radii = opts.pulley_radius.map(PulleyRadii::uniform);
            let sheave = model
                .sheave(radii)
                .map_err(|e| TwinError::Model(format!("sheave model of the validation: {e}")))?;
            Controller::with_sheaves(analytic, sheave, Gains::PAPER)
        }
    })
}

/// Refuse validation options out of range, naming the option.
fn check(opts: &ValidateOptions) -> Result<(), TwinError> {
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
    Ok(())
}

/// The spreaders in the report's order, with the joint that decides each one's contact.
const SPREADERS: [(Pulley, Joint); 3] = [
    (Pulley::D, Joint::Shoulder),
    (Pulley::I, Joint::Elbow),
    (Pulley::H, Joint::Elbow),
];

/// The validation's bookkeeping, an [`Observer`] of the run: after every physics step, contact
/// changes of D, I, H (interpolated within the step by the contact measure), the largest analytic −
/// plant length difference, the smallest tension, slack steps; at every tick, the tracking error.
struct Validation<'a> {
    ctrl: Controller,
    period: f64,
    res: [SpreaderResult; 3],
    max_dl: [f64; 2],
    max_err: [f64; 2],
    min_t: [f64; 2],
    slack: [u64; 2],
    prev: Observation,
    steps: u64,
    total: u64,
    last_report: u64,
    progress: &'a mut dyn FnMut(f64),
}

impl Observer for Validation<'_> {
    fn tick(&mut self, tick: &Tick, _plant: &dyn Plant) {
        self.max_err[0] = self.max_err[0].max(tick.e[1].abs().to_degrees());
        self.max_err[1] = self.max_err[1].max(tick.e[2].abs().to_degrees());
    }

    fn step(&mut self, plant: &dyn Plant) {
        let s = plant.observe();
        let down = s.t <= self.period;
        for (r, &(p, joint)) in self.res.iter_mut().zip(&SPREADERS) {
            let (slot, j) = (p.index(), joint.index());
            if s.pulleys[slot].in_contact != self.prev.pulleys[slot].in_contact {
                let m0 = self.prev.pulleys[slot].measure;
                let m1 = s.pulleys[slot].measure;
                let f = if m0 != m1 {
                    (m0 / (m0 - m1)).clamp(0.0, 1.0)
                } else {
                    0.5
                };
                let th = (self.prev.theta[j] + f * (s.theta[j] - self.prev.theta[j])).to_degrees();
                if down {
                    r.changes_down += 1;
                    r.emerged_down_deg.get_or_insert(th);
                } else {
                    r.changes_up += 1;
                    r.emerged_up_deg.get_or_insert(th);
                }
            }
        }
        let c = self.ctrl.believed_cables(s.theta[1], s.theta[2]);
        self.max_dl[0] = self.max_dl[0].max((c.a.length - s.path_length[0]).abs());
        self.max_dl[1] = self.max_dl[1].max((c.b.length - s.path_length[1]).abs());
        for c in 0..2 {
            self.min_t[c] = self.min_t[c].min(s.tension[c]);
            if s.tension[c] <= 0.0 {
                self.slack[c] += 1;
            }
        }
        self.prev = s;
        self.steps += 1;
        let k = self.steps;
        if k * 100 / self.total > self.last_report {
            self.last_report = k * 100 / self.total;
            (self.progress)(k as f64 / self.total as f64);
        }
    }
}

/// The validation run on any [`Plant`]: the paper's controller (believing in the crane `model`)
/// flies the [`Sweep`] through the same runner as every closed loop, and a [`Validation`] observer
/// keeps the figures.
fn validate_on(
    plant: &mut dyn Plant,
    mut ctrl: Controller,
    opts: &ValidateOptions,
    sweep: &Sweep,
    progress: &mut dyn FnMut(f64),
) -> Result<ValidateReport, TwinError> {
    let tr = match &ctrl.cables {
        Cables::Point => ctrl.model.tr,
        Cables::Sheave(m) => m.tr,
    };
    let dt = plant.dt();
    // The runner's step count: ⌈(t_end − t0)/dt⌉.
    let total = ((sweep.end_time() / dt).ceil() as u64).max(1);
    let res = SPREADERS.map(|(p, joint)| SpreaderResult {
        spreader: p,
        joint,
        analytic_deg: match p {
            Pulley::D => tr.theta1_star,
            Pulley::I => tr.theta2_star,
            _ => tr.theta2_star2,
        }
        .to_degrees(),
        emerged_down_deg: None,
        emerged_up_deg: None,
        changes_down: 0,
        changes_up: 0,
        max_length_diff_m: 0.0,
    });
    let mut v = Validation {
        ctrl,
        period: sweep.period,
        res,
        max_dl: [0.0; 2],
        max_err: [0.0; 2],
        min_t: [f64::INFINITY; 2],
        slack: [0; 2],
        prev: plant.observe(),
        steps: 0,
        total,
        last_report: 0,
        progress,
    };
    let loop_opts = LoopOptions {
        control_hz: opts.control_hz,
        t_end: None,
    };
    let run = fly(plant, &mut ctrl, sweep, &loop_opts, &mut v);
    match run.error {
        None => {}
        Some(RunError::Plant {
            source: PlantError::Twin(e),
            ..
        }) => return Err(e),
        Some(RunError::Plant {
            t,
            source: PlantError::NonFinite(theta),
        }) => {
            return Err(TwinError::NonFinite {
                quantity: "theta",
                value: theta[1],
                t,
            })
        }
        Some(RunError::Plant {
            source: PlantError::FaultUnsupported(f),
            ..
        }) => return Err(TwinError::Model(format!("fault {f} in a validation sweep"))),
        Some(RunError::Plant {
            source: PlantError::Hook(e),
            ..
        }) => return Err(TwinError::Model(format!("{e} in a validation sweep"))),
        Some(RunError::TooLong { duration_s, .. }) => {
            return Err(TwinError::BadOption {
                name: "rate_deg_s",
                value: opts.rate_deg_s,
                reason: if duration_s.is_finite() {
                    "makes the sweep longer than a run may be (runner::MAX_TICKS)"
                } else {
                    "makes the sweep endless"
                },
            })
        }
    }
    let mut res = v.res;
    res[0].max_length_diff_m = v.max_dl[0];
    res[1].max_length_diff_m = v.max_dl[1];
    res[2].max_length_diff_m = v.max_dl[1];
    Ok(ValidateReport {
        spreaders: res,
        max_length_diff_m: v.max_dl,
        max_tracking_error_deg: v.max_err,
        min_tension_n: v.min_t,
        slack_steps: v.slack,
        pulley_radius: opts.pulley_radius,
        sim_time_s: plant.observe().t,
        physics_hz: 1.0 / dt,
        steps: v.steps,
    })
}
