//! The physics twin: `assets/lsms.urdf` in Rapier (reduced-coordinate multibody), two massless
//! elastic cables routed over the pulley shapes by the wrap model of [`crate::cable`], spools
//! (Eq. 13), motors and a velocity-driven waist (Eq. 18), sensors.
//!
//! # Model and data
//! As MuJoCo's `mjModel`/`mjData`: a [`TwinModel`] is built once from a [`CraneModel`] and the
//! [`TwinOptions`] (masses, inertias, limits, cable routing and material, Rapier handles; immutable,
//! `Send + Sync`, shared by reference or `Arc`), and a [`TwinData`] holds everything a step changes
//! (motor states, cable paths, tensions, events; `Clone`, so a run can be saved and restored).
//! [`TwinModel::make_data`] gives a fresh data at the initial pose by cloning the model's template,
//! far cheaper than building the model.
//!
//! θ and θ̇ live in one place, the data's [`TwinState`]; the link masses in one, the model
//! (`TwinModel::link_masses` of the payload hanging now). Rapier's world is built once, with the
//! model. A data shares it until a step first needs Rapier (the pipeline path near a joint limit, a
//! placement, the bead chains), then takes its own copy. Each time Rapier is needed the state is
//! loaded into that copy if it differs from what the copy holds (`stages::rapier_world`), and
//! after Rapier moves the crane the state is read back (`stages::read_rapier`). The direct
//! path never touches Rapier, and a data that never needed it clones without copying a world.
//!
//! # Pipeline of one step ([`step`], one function per stage in [`stages`])
//! 1. [`stages::motors`]: ω from the commands ω_c ([`crate::motor`]);
//! 2. [`stages::choose_step_path`]: the [`direct`] joint-space step while no joint limit is within
//!    reach, else Rapier's pipeline with the limits that can act ([`StepPath`]);
//!    then [`stages::hook`]: a payload on the hook (its sling to K and the pad under it) advances, and
//!    its pull on K is kept for stages 3 and 4;
//! 3. [`stages::cable_forces`]: the cable tensions of the current state act at the spools (kingpost),
//!    the pulley tangent points and the attachment points (linearly implicit, see below);
//! 4. [`stages::multibody`]: the multibody advances by semi-implicit Euler (gravity along +z of {G},
//!    the waist servo's target θ̇0 = i0 ω̄0,
//!    Rapier's implicit waist motor torque saturating at the URDF waist effort, the waist bearing's
//!    friction) on the path of stage 2, counted ([`TwinData::step_paths`]);
//! 5. [`stages::spools`]: ℓ0 ← ℓ0 − ω i r dt (Eq. 13);
//! 6. [`stages::cable_paths`]: new paths over the pulleys (contact emerges from the geometry),
//!    ℓ̇ = ∇ℓ·θ̇, tension T = max(0, EA/ℓ0 (ℓ − ℓ0) + c/ℓ0 (ℓ̇ − ℓ̇0)) while ℓ > ℓ0, else 0;
//!    then [`stages::structure_loads`], when the options ask for them: the force and moment at each
//!    joint over the step, by Newton–Euler ([`loads`]);
//! 7. [`stages::sensors`]: events, sensed angles (frozen encoders stay frozen), finiteness checks.
//!
//! # Two cable models, one pipeline
//! [`step`] runs the stages of the model's cable model. The massless wrap cable's are the seven
//! above ([`stages::step`]). The bead chains ([`chains`], built by `chain_build` into the model's
//! Rapier world once, their state in the data) take the same motor and waist-servo stages, then
//! their own spools, segment lengths and Rapier step, the kinematics read back with the wrap paths
//! as a cross-check, and their measures ([`chain_stages::step`]); [`crate::beads::BeadTwin`] is
//! their handle. Either model's data clones as a whole and reports one [`crate::Observation`].
//!
//! The modules below, each importing only those before it: `kinematics` (link frames from θ),
//! [`dynamics`] (M, h, Q_g), [`loads`] (Newton–Euler reactions), `events`, [`hook`] (a payload on
//! the hook and the pads), `data` ([`TwinData`]), `model` ([`TwinModel`]), [`forces`] (cable force
//! nodes, implicit tensions, the bodies' external forces), [`direct`] (the direct step), [`inject`]
//! (faults, picks and releases), [`stages`], and `build` (a model from the URDF, its template data
//! placed by the stages). The bead chains' modules sit beside them: [`chains`] (their part of the
//! model and the data) below `data` and `model`, [`chain_stages`] above [`stages`], and
//! `chain_build` above both.
//!
//! Faults are injected between steps: [`stages::cut_cable`] and the operations of [`inject`]
//! (a stalled motor, a frozen or spiking encoder, a payload that falls off K).
//!
//! # Stability
//! Explicit cable forces are unstable already at the URDF's EA = 5e5 N at 2 kHz (measured: the
//! arm/forearm mode grows ×1.3 per step). The twin therefore applies tensions that are linearly
//! implicit in the end-of-step joint velocity v⁺ (a 2×2 solve over the taut cables with the
//! joint-space mass matrix, whose prediction of v⁺ matches Rapier's to 1e-8 relative). The damper is
//! implicit; the spring acts at the stretch s + α dt ṡ⁺, with α = 0 (an explicit spring, as in the
//! semi-implicit Euler step of the rest) whenever the implicit damper makes that stable for every
//! mode (dt ≤ 2 c/EA, 30 ms for the URDF's cables) and α = 1 − 2c/(EA dt) beyond
//! (`stiff_cables_are_stable`: EA × 100 at 2 kHz). A fully implicit spring (α = 1) would add the
//! numerical damping EA dt/ℓ0, 17 % of the URDF's cable damping at 400 Hz and 5× the rest of the
//! step error (`examples/step_error.rs`). The taut set solves the two-cable complementarity problem
//! by enumeration. The damper acts on the strain rate (ℓ̇ − ℓ̇0)/ℓ0, so a cable paid out at a
//! constant rate is not damped against its own spool.
//!
//! `ea_scale` does not scale the damping: at EA × 100 the URDF's damping leaves the cable modes with
//! ζ ≈ 0.003, and a motor-speed step (ideal motors) rings the stiff cable slack. `damping_scale = 100`
//! keeps the URDF's relaxation time c/EA = 4 ms and gives clean first-order error decay at κ.
//!
//! Waist friction is Rapier's implicit joint friction (Coulomb, impulse-bounded) and joint damping
//! (viscous) on the waist coordinate.

mod build;
pub(crate) mod chain_build;
pub mod chain_stages;
pub mod chains;
mod data;
pub mod direct;
pub mod dynamics;
mod events;
pub mod forces;
pub mod hook;
pub mod inject;
mod kinematics;
pub mod loads;
mod model;
pub mod stages;

pub use data::{StepPath, StepPathCounts, TwinData};
pub use events::TwinEvent;
pub use model::TwinModel;

/// One physics step of the twin's stage pipeline with motor commands ω_c = (ω_0c, ω_Ac, ω_Bc)
/// (rad/s), by the model's cable model: the massless wrap cable's stages ([`stages::step`]) or the
/// bead chains' ([`chain_stages::step`]). No allocation.
pub fn step(m: &TwinModel, d: &mut TwinData, omega_c: &[f64; 3]) -> Result<(), TwinError> {
    if m.chains.is_some() {
        chain_stages::step(m, d, omega_c)
    } else {
        stages::step(m, d, omega_c)
    }
}

use crate::cable::{CableError, CablePath, MAX_PULLEYS};
use crate::motor::MotorModel;
use crate::sensor::SensorModel;
use lsms_control::{Cable, Pulley};
use lsms_model::urdf::CraneModel;
use nalgebra::{Isometry3, Matrix3, Vector3};
use std::sync::Arc;

pub use crate::motor::SpeedError;

/// Lunar surface gravity (m/s²), the default.
pub const LUNAR_GRAVITY: f64 = 1.62;
/// Mars surface gravity (m/s²).
pub const MARS_GRAVITY: f64 = 3.721;
/// Standard Earth gravity (m/s²).
pub const EARTH_GRAVITY: f64 = 9.80665;

/// Capacity of the per-step event buffer.
pub const MAX_EVENTS: usize = 16;
/// Maximum number of force application points of one cable (start, entry/exit per pulley, end).
pub const MAX_NODES: usize = 2 * MAX_PULLEYS + 2;

/// Coulomb plus viscous friction of the waist bearing: τ_f = −(τ_c sgn θ̇0 + b θ̇0), opposing the waist
/// servo (whose torque saturates at the URDF's effort limit); solved implicitly by Rapier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaistFriction {
    /// Coulomb torque τ_c (N m).
    pub coulomb: f64,
    /// Viscous coefficient b (N m s/rad).
    pub viscous: f64,
}

/// How the multibody stage advances the crane ([`stages::multibody`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Stepper {
    /// The [`direct`] joint-space step whenever no joint limit is within reach, Rapier's pipeline
    /// otherwise (the default).
    #[default]
    Direct,
    /// Rapier's whole pipeline at every step (the reference the direct step is tested against).
    RapierPipeline,
}

/// Options of a [`TwinModel`]; `Default` is 2 kHz, lunar gravity, 35 kg payload, the URDF's pulley
/// radii and cable EA/damping, ideal motors, no friction, exact sensors, at rest at θ = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwinOptions {
    /// Physics rate (Hz).
    pub physics_hz: f64,
    /// Gravity (m/s²) along +z of {G} (NED: down).
    pub gravity: f64,
    /// Payload point mass at K (kg).
    pub payload_kg: f64,
    /// Override of all pulley radii (m); 0 gives point pulleys (the paper's model).
    pub pulley_radius: Option<f64>,
    /// Multiplies the URDF's EA (stiff-cable profiles use e.g. 100); the damping is not scaled.
    pub ea_scale: f64,
    /// Multiplies the URDF's cable damping (1 = as in the URDF).
    pub damping_scale: f64,
    /// Motor model of the three motors.
    pub motors: MotorModel,
    /// Optional waist friction.
    pub waist_friction: Option<WaistFriction>,
    /// Joint-angle sensor model.
    pub sensors: SensorModel,
    /// Initial joint angles θ = (θ0, θ1, θ2) (rad); the twin starts at rest there at static tension.
    pub initial_theta: [f64; 3],
    /// Seed of the sensor noise and the speed-error phases.
    pub seed: u64,
    /// How the multibody stage advances the crane.
    pub stepper: Stepper,
    /// The pads a hooked payload rests on ([`hook`]); none by default.
    pub terrain: hook::Terrain,
    /// Compute the loads on the structure at every step ([`loads`]); off by default.
    pub structure_loads: bool,
}

impl Default for TwinOptions {
    fn default() -> Self {
        TwinOptions {
            physics_hz: 2000.0,
            gravity: LUNAR_GRAVITY,
            payload_kg: 35.0,
            pulley_radius: None,
            ea_scale: 1.0,
            damping_scale: 1.0,
            motors: MotorModel::Ideal,
            waist_friction: None,
            sensors: SensorModel::EXACT,
            initial_theta: [0.0; 3],
            seed: 0,
            stepper: Stepper::Direct,
            terrain: hook::Terrain::default(),
            structure_loads: false,
        }
    }
}

/// Contact state of one pulley (D, F, H or I) after a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulleyState {
    /// The pulley.
    pub point: Pulley,
    /// Whether the cable rests on the pulley (emerged from the path/pulley geometry).
    pub in_contact: bool,
    /// Wrap angle (rad); 0 when not in contact.
    pub wrap_angle: f64,
    /// Clearance σ − r of the passing span (m) when not in contact; 0 in contact.
    pub clearance: f64,
    /// Contact force of the cable on the pulley T(u_out − u_in) in {G} (N).
    pub force: Vector3<f64>,
}

impl PulleyState {
    const fn empty(point: Pulley) -> PulleyState {
        PulleyState {
            point,
            in_contact: false,
            wrap_angle: 0.0,
            clearance: 0.0,
            force: Vector3::new(0.0, 0.0, 0.0),
        }
    }
}

/// The twin's state after a step (all in SI units, vectors in {G}).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwinState {
    /// Simulated time (s).
    pub t: f64,
    /// Joint angles θ (rad).
    pub theta: [f64; 3],
    /// Joint rates θ̇ (rad/s).
    pub theta_dot: [f64; 3],
    /// Sensed joint angles (noise, quantization) (rad).
    pub theta_sensed: [f64; 3],
    /// Actual motor speeds ω = (ω0, ω_A, ω_B) (rad/s).
    pub omega: [f64; 3],
    /// Rest (unstretched, paid-out) lengths ℓ0 of cables A, B (m), Eq. (13).
    pub rest_length: [f64; 2],
    /// Path lengths ℓ of cables A, B over the pulleys (m).
    pub path_length: [f64; 2],
    /// Path length rates ℓ̇ = ∇_θ ℓ · θ̇ (m/s).
    pub length_rate: [f64; 2],
    /// Tensions of cables A, B (N) at this state: EA/ℓ0 (ℓ − ℓ0) + c/ℓ0 (ℓ̇ − ℓ̇0) while taut; 0 when slack or cut.
    pub tension: [f64; 2],
    /// Tensions applied during the last step (N): linearly implicit in the step's end velocity.
    pub applied_tension: [f64; 2],
    /// The cable paths (from [`crate::cable`]) in {G}.
    pub paths: [CablePath; 2],
    /// Pulleys D, F, H, I in that order (index by [`Pulley::index`]).
    pub pulleys: [PulleyState; 4],
}

impl TwinState {
    /// The state of pulley `p`.
    pub fn pulley(&self, p: Pulley) -> &PulleyState {
        &self.pulleys[p.index()]
    }
}

/// Error of the twin; its message names the element or value at fault.
#[derive(Debug, thiserror::Error)]
pub enum TwinError {
    /// An option is out of range.
    #[error("option {name} = {value} is invalid: {reason}")]
    BadOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// The URDF lacks something the twin needs or has it in the wrong form.
    #[error("URDF: {0}")]
    Model(String),
    /// The cable path solver rejected the geometry of a cable.
    #[error("cable {cable} (routing pulleys {pulleys}, numbered from 0): {source}")]
    Cable {
        /// The cable.
        cable: Cable,
        /// Its routing pulleys in order, e.g. "F, H, I".
        pulleys: String,
        /// The solver's error.
        source: CableError,
    },
    /// A state variable or input became NaN or infinite.
    #[error("non-finite {quantity} = {value} at t = {t} s")]
    NonFinite {
        /// The quantity (e.g. `theta[1]`, `tension B`).
        quantity: &'static str,
        /// Its value.
        value: f64,
        /// Simulated time (s).
        t: f64,
    },
}

/// One force of a cable on a body: the body (the joint whose child link it is), point and force in {G}.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AppliedForce {
    /// Body index: 0 kingpost, 1 arm, 2 forearm (the [`lsms_control::Joint`] index of its frame).
    pub body: usize,
    /// Application point in {G} (m).
    pub point: Vector3<f64>,
    /// Force in {G} (N).
    pub force: Vector3<f64>,
}

impl AppliedForce {
    const ZERO: AppliedForce = AppliedForce {
        body: 0,
        point: Vector3::new(0.0, 0.0, 0.0),
        force: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// A model and one data together: the convenient handle for a single run (tests, sweeps, plants).
/// Its methods are the stage functions applied to its own pair.
#[derive(Clone)]
pub struct Twin {
    model: Arc<TwinModel>,
    data: TwinData,
}

impl Twin {
    /// Build the model of `crane` with `opts` and a fresh data at `opts.initial_theta`.
    pub fn new(crane: &CraneModel, opts: TwinOptions) -> Result<Twin, TwinError> {
        Ok(Twin::from_model(Arc::new(TwinModel::new(crane, opts)?)))
    }

    /// A twin with fresh data of a shared model.
    pub fn from_model(model: Arc<TwinModel>) -> Twin {
        let data = model.make_data();
        Twin { model, data }
    }

    /// The model.
    pub fn model(&self) -> &Arc<TwinModel> {
        &self.model
    }

    /// The data (state of the run).
    pub fn data(&self) -> &TwinData {
        &self.data
    }

    /// The data, mutable (restore a snapshot by assigning a clone taken earlier).
    pub fn data_mut(&mut self) -> &mut TwinData {
        &mut self.data
    }

    /// One physics step with motor commands ω_c = (ω_0c, ω_Ac, ω_Bc) (rad/s), [`step`]. No allocation.
    pub fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), TwinError> {
        step(&self.model, &mut self.data, omega_c)
    }

    /// Physics time step (s).
    pub fn dt(&self) -> f64 {
        self.model.dt()
    }

    /// The state after the last step.
    pub fn state(&self) -> &TwinState {
        &self.data.state
    }

    /// The options the model was built with.
    pub fn options(&self) -> &TwinOptions {
        self.model.options()
    }

    /// The motors' speed limits (rad/s), where the motor model has them (`Motors::speed_limits`).
    pub fn motor_speed_limits(&self) -> Option<[f64; 3]> {
        self.data.motors.speed_limits()
    }

    /// How many steps took the direct path and how many Rapier's pipeline, [`TwinData::step_paths`].
    pub fn step_paths(&self) -> StepPathCounts {
        self.data.step_paths()
    }

    /// Events of the last step (or of construction / [`Twin::set_pose`]).
    pub fn events(&self) -> &[TwinEvent] {
        self.data.events()
    }

    /// The forces `cable` exerts on the bodies in the current state: spool, pulley tangent points,
    /// attachment (they sum to zero, Newton's third law for a massless cable).
    pub fn cable_forces(&self, cable: Cable) -> impl ExactSizeIterator<Item = AppliedForce> {
        self.data.cable_forces(&self.model, cable)
    }

    /// ∂ℓ/∂θ_j of `cable` at the current pose (m/rad), from the path's directions.
    pub fn length_gradient(&self, cable: Cable) -> [f64; 3] {
        self.data.length_gradient(cable)
    }

    /// Mass (kg) and world centre of mass of body `b` (0 kingpost, 1 arm, 2 forearm with payload).
    pub fn body_mass(&self, b: usize) -> (f64, Vector3<f64>) {
        self.model.body_mass(&self.data, b)
    }

    /// Pose of body `b` (0 kingpost {0}, 1 arm {1}, 2 forearm {2}) in {G}.
    pub fn body_pose(&self, b: usize) -> Isometry3<f64> {
        self.data.body_pose(b)
    }

    /// Cut `cable`: its tension is zero from now on (fault injection), [`stages::cut_cable`].
    pub fn cut_cable(&mut self, cable: Cable) {
        stages::cut_cable(&self.model, &mut self.data, cable)
    }

    /// Stall motor `motor` (0 waist, 1 spool A, 2 spool B): speed 0 from now on, [`inject::stall_motor`].
    pub fn stall_motor(&mut self, motor: usize) {
        inject::stall_motor(&self.model, &mut self.data, motor)
    }

    /// Freeze `joint`'s encoder at its current reading, [`inject::freeze_encoder`].
    pub fn freeze_encoder(&mut self, joint: lsms_control::Joint) {
        inject::freeze_encoder(&self.model, &mut self.data, joint)
    }

    /// Offset `joint`'s current reading by `offset` rad for one sample, [`inject::spike_encoder`].
    pub fn spike_encoder(&mut self, joint: lsms_control::Joint, offset: f64) {
        inject::spike_encoder(&self.model, &mut self.data, joint, offset)
    }

    /// Drop the payload at K (its mass goes to zero), [`inject::drop_payload`].
    pub fn drop_payload(&mut self) {
        inject::drop_payload(&self.model, &mut self.data)
    }

    /// The payload hanging at K now (kg).
    pub fn payload_kg(&self) -> f64 {
        self.data.payload_kg()
    }

    /// Close the hook on a payload of `kg` resting on the pad under K, spilling `spill_kg_s` kg/s
    /// in the air, [`inject::pick`].
    pub fn pick(&mut self, kg: f64, spill_kg_s: f64) -> Result<(), hook::HookError> {
        inject::pick(&self.model, &mut self.data, kg, spill_kg_s)
    }

    /// Open the hook, [`inject::release`]: the payload as it was at the release.
    pub fn release(&mut self) -> Result<hook::HookedPayload, hook::HookError> {
        inject::release(&self.model, &mut self.data)
    }

    /// The payload on the hook, if one is.
    pub fn hooked(&self) -> Option<hook::HookedPayload> {
        self.data.hooked()
    }

    /// The loads on the structure over the last step, if the options ask for them ([`loads`]).
    pub fn structure_loads(&self) -> Option<loads::StructureLoads> {
        self.data.structure_loads()
    }

    /// The loads on the structure at the current state with joint accelerations `theta_ddot`
    /// (rad/s²) and the cables at their current tensions, [`forces::loads_at`].
    pub fn loads_at(&self, theta_ddot: &[f64; 3]) -> loads::StructureLoads {
        forces::loads_at(&self.model, &self.data, theta_ddot)
    }

    /// Put the twin at rest at θ at static tension, [`stages::set_pose`].
    pub fn set_pose(&mut self, theta: [f64; 3]) -> Result<(), TwinError> {
        stages::set_pose(&self.model, &mut self.data, theta)
    }

    /// Set the joint rates θ̇ of the current pose in steady motion, [`stages::set_velocity`].
    pub fn set_velocity(&mut self, theta_dot: [f64; 3]) -> Result<(), TwinError> {
        stages::set_velocity(&self.model, &mut self.data, theta_dot)
    }

    /// One step of prescribed motion to θ, θ̇ with both cables held at `tension` (N),
    /// [`stages::prescribed`].
    pub fn prescribed_step(
        &mut self,
        theta: &[f64; 3],
        theta_dot: &[f64; 3],
        tension: &[f64; 2],
    ) -> Result<(), TwinError> {
        stages::prescribed(&self.model, &mut self.data, theta, theta_dot, tension)
    }

    /// Tensions (N) that balance gravity at the current pose, [`forces::static_tensions`].
    pub fn static_tensions(&self) -> [f64; 2] {
        forces::static_tensions(&self.model, &self.data)
    }

    /// Generalized gravity forces Q_j (N m), [`forces::gravity_torques`].
    pub fn gravity_torques(&self) -> [f64; 3] {
        forces::gravity_torques(&self.model, &self.data)
    }

    /// Coriolis, centrifugal and gyroscopic generalized forces h(θ, θ̇) (N m) of the current state,
    /// [`forces::joint_space`].
    pub fn bias_forces(&self) -> Vector3<f64> {
        forces::joint_space(&self.model, &self.data).bias
    }

    /// Joint-space mass matrix M(θ) (kg m²), [`forces::mass_matrix`].
    pub fn mass_matrix(&self) -> Matrix3<f64> {
        forces::mass_matrix(&self.model, &self.data)
    }

    /// Cable lengths and spreader contacts of the current state.
    pub fn cable_summary(&self) -> CableSummary {
        self.data.cable_summary()
    }
}

/// The twin's cable lengths and spreader contacts at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableSummary {
    /// Path lengths ℓ_A, ℓ_B (m).
    pub length: [f64; 2],
    /// Contact of the spreaders D, H, I (index by [`Pulley::spreader_index`]).
    pub contact: [bool; 3],
}

/// The twin's cable lengths and spreader contacts at a pose (kinematic, at rest), with the URDF's
/// pulley radii or `pulley_radius` (0 = point pulleys).
pub fn twin_cable_lengths_at(
    model: &CraneModel,
    theta: [f64; 3],
    pulley_radius: Option<f64>,
) -> Result<CableSummary, TwinError> {
    let twin = Twin::new(
        model,
        TwinOptions {
            pulley_radius,
            initial_theta: theta,
            ..TwinOptions::default()
        },
    )?;
    Ok(twin.cable_summary())
}
