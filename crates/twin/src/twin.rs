//! The physics twin: `assets/lsms.urdf` in Rapier (reduced-coordinate multibody), two massless
//! elastic cables routed over the pulley colliders by the wrap model of [`crate::cable`], spools
//! (Eq. 13), motors and a velocity-driven waist (Eq. 18), sensors.
//!
//! # Pipeline of one step ([`Twin::step`])
//! 1. motors: ω from the commands ω_c ([`crate::motor`]);
//! 2. forces: the cable tensions of the current state act at the spools (kingpost), the pulley
//!    tangent points and the attachment points (linearly implicit, see below); waist servo target
//!    θ̇0 = i0 ω0 (Rapier's implicit motor, torque saturating at the URDF waist effort);
//! 3. Rapier advances the multibody (semi-implicit Euler, gravity along +z of {G}, joint limits);
//! 4. spools: ℓ0 ← ℓ0 − ω i r dt (Eq. 13);
//! 5. cables: new paths over the pulley colliders (contact emerges from the geometry), ℓ̇ = ∇ℓ·θ̇,
//!    tension T = max(0, EA/ℓ0 (ℓ − ℓ0) + c/ℓ0 (ℓ̇ − ℓ̇0)) while ℓ > ℓ0, else 0; events; sensors.
//!
//! # Stability
//! Explicit cable forces are unstable already at the URDF's EA = 5e5 N at 2 kHz (measured: the
//! arm/forearm mode grows ×1.3 per step). The twin therefore applies tensions that are linearly
//! implicit in the end-of-step joint velocity v⁺ (backward Euler on the cable spring-damper, a 2×2
//! solve over the taut cables with the joint-space mass matrix, whose prediction of v⁺ matches
//! Rapier's to 1e-8 relative): stable for EA × 100 at 2 kHz (`stiff_cables_are_stable`). The taut set
//! solves the two-cable complementarity problem by enumeration. The damper acts on the strain rate
//! (ℓ̇ − ℓ̇0)/ℓ0, so a cable paid out at a constant rate is not damped against its own spool.
//!
//! `ea_scale` does not scale the damping: at EA × 100 the URDF's damping leaves the cable modes with
//! ζ ≈ 0.003, and a motor-speed step (ideal motors) rings the stiff cable slack. `damping_scale = 100`
//! keeps the URDF's relaxation time c/EA = 4 ms and gives clean first-order error decay at κ.
//!
//! Waist friction is Rapier's implicit joint friction (Coulomb, impulse-bounded) and joint damping
//! (viscous) on the waist coordinate.

use crate::cable::{CableError, CablePath, CableRoute, Pulley, MAX_PULLEYS};
use crate::convert::{
    compose_poses, from_rapier_pose, to_rapier_mat, to_rapier_pose, to_rapier_vec,
};
use crate::motor::{MotorModel, Motors};
use crate::sensor::{SensorModel, SplitMix64};
use crate::urdf::{carrier_of, point_link, CraneModel, PulleyContact as SpecContact};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::dynamics::{
    GenericJointBuilder, JointAxesMask, JointAxis, MassProperties, MultibodyJointHandle,
    RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_f64::geometry::{ColliderBuilder, ColliderHandle, InteractionGroups};
use rapier3d_f64::pipeline::PhysicsWorld;

pub use crate::motor::SpeedError;

/// Lunar surface gravity (m/s²), the default.
pub const LUNAR_GRAVITY: f64 = 1.62;
/// Standard Earth gravity (m/s²).
pub const EARTH_GRAVITY: f64 = 9.80665;

/// Gain (N m s/rad) of Rapier's implicit, force-based waist velocity servo; its torque saturates at
/// the URDF waist joint's effort limit.
const WAIST_SERVO_GAIN: f64 = 1.0e7;
/// Distance (rad) from a joint limit at which [`TwinEvent::JointLimit`] is reported.
const LIMIT_TOL: f64 = 1.0e-3;
/// Distance from a joint limit (rad) inside which Rapier's limit constraint is kept in the step
/// ([`Twin::arm_limits`]), on top of twice the joint's travel in one step.
const LIMIT_ARM_MARGIN: f64 = 0.01;
/// Capacity of the per-step event buffer.
pub const MAX_EVENTS: usize = 16;
/// Maximum number of force application points of one cable (start, entry/exit per pulley, end).
pub const MAX_NODES: usize = 2 * MAX_PULLEYS + 2;

/// Names of the joints, for messages.
const JOINTS: [&str; 3] = ["waist", "shoulder", "elbow"];
/// The links that carry the joints' child frames: kingpost {0}, arm {1}, forearm {2}.
const LINKS: [&str; 3] = ["kingpost", "arm", "forearm"];

/// Coulomb plus viscous friction of the waist bearing: τ_f = −(τ_c sgn θ̇0 + b θ̇0), opposing the waist
/// servo (whose torque saturates at the URDF's effort limit); solved implicitly by Rapier.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaistFriction {
    /// Coulomb torque τ_c (N m).
    pub coulomb: f64,
    /// Viscous coefficient b (N m s/rad).
    pub viscous: f64,
}

/// Options of a [`Twin`]; `Default` is 2 kHz, lunar gravity, 35 kg payload, the URDF's pulley radii
/// and cable EA/damping, ideal motors, no friction, exact sensors, at rest at θ = 0.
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
        }
    }
}

/// Contact state of one pulley (D, F, H or I) after a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulleyState {
    /// The point letter (D, F, H, I).
    pub point: char,
    /// Whether the cable rests on the pulley (emerged from the path/collider geometry).
    pub in_contact: bool,
    /// Wrap angle (rad); 0 when not in contact.
    pub wrap_angle: f64,
    /// Clearance σ − r of the passing span (m) when not in contact; 0 in contact.
    pub clearance: f64,
    /// Contact force of the cable on the pulley T(u_out − u_in) in {G} (N).
    pub force: Vector3<f64>,
}

impl PulleyState {
    const EMPTY: PulleyState = PulleyState {
        point: '?',
        in_contact: false,
        wrap_angle: 0.0,
        clearance: 0.0,
        force: Vector3::new(0.0, 0.0, 0.0),
    };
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
    /// Pulleys D, F, H, I in that order.
    pub pulleys: [PulleyState; 4],
}

/// Something that happened during the last step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TwinEvent {
    /// Cable (A or B) went slack (ℓ ≤ ℓ0 or cut): its tension is zero.
    Slack {
        /// The cable.
        cable: char,
        /// Its path minus rest length (m), ≤ 0 unless cut.
        stretch: f64,
    },
    /// Cable (A or B) is taut again.
    Taut {
        /// The cable.
        cable: char,
    },
    /// The cable came to rest on a pulley.
    ContactGained {
        /// The pulley letter.
        pulley: char,
    },
    /// The cable lifted off a pulley.
    ContactLost {
        /// The pulley letter.
        pulley: char,
    },
    /// A cable was cut by [`Twin::cut_cable`].
    CableCut {
        /// The cable.
        cable: char,
    },
    /// A joint reached one of its URDF limits.
    JointLimit {
        /// Joint index (0 waist, 1 shoulder, 2 elbow).
        joint: usize,
        /// The angle (rad).
        theta: f64,
    },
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
        /// The cable (A or B).
        cable: char,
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
    /// The cable index of [`Twin::cut_cable`] is not 0 (A) or 1 (B).
    #[error("no cable with index {0} (0 = A, 1 = B)")]
    NoSuchCable(usize),
}

/// One force of a cable on a body: body index (0 kingpost, 1 arm, 2 forearm), point and force in {G}.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AppliedForce {
    /// Body index: 0 kingpost, 1 arm, 2 forearm.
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

/// One cable of the rig: anchors, pulley colliders, material, spool, and per-step scratch.
#[derive(Clone, Debug)]
struct CableRig {
    name: char,
    spool_local: Point3<f64>,
    end_body: usize,
    end_local: Point3<f64>,
    n: usize,
    pulley_letter: [char; MAX_PULLEYS],
    pulley_body: [usize; MAX_PULLEYS],
    pulley_collider: [ColliderHandle; MAX_PULLEYS],
    /// Index of each pulley in [`TwinState::pulleys`].
    pulley_slot: [usize; MAX_PULLEYS],
    route: CableRoute,
    ea: f64,
    damping: f64,
    /// i r of Eq. (13) (m per motor rad).
    ir: f64,
    cut: bool,
    /// ∂ℓ/∂θ_j (m/rad).
    grad: [f64; 3],
    /// Force per unit tension at each node.
    nodes: [AppliedForce; MAX_NODES],
    n_nodes: usize,
}

/// The physics twin of an LSMS crane (see the module documentation for the pipeline).
pub struct Twin {
    world: PhysicsWorld,
    bodies: [RigidBodyHandle; 3],
    joints: [MultibodyJointHandle; 3],
    link_ids: [usize; 3],
    assembly: [usize; 3],
    limits: [[f64; 2]; 3],
    mass: [f64; 3],
    com_local: [Point3<f64>; 3],
    inertia_local: [Matrix3<f64>; 3],
    cables: [CableRig; 2],
    opts: TwinOptions,
    dt: f64,
    i0: f64,
    motors: Motors,
    rng: SplitMix64,
    poses: [Isometry3<f64>; 3],
    state: TwinState,
    forces: [[AppliedForce; MAX_NODES]; 2],
    n_forces: [usize; 2],
    at_limit: [bool; 3],
    events: [TwinEvent; MAX_EVENTS],
    n_events: usize,
}

fn iso_of(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

/// "F, H, I" from the pulley letters (error messages only).
fn letters(l: &[char]) -> String {
    l.iter()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

fn body_index(link: &str) -> Option<usize> {
    LINKS.iter().position(|l| *l == link)
}

/// The pose of link `link` in the frame of the moving body (or `base`) it is fixed to, walking up
/// the chain of fixed joints; returns that body's name and the pose.
fn fixed_chain(robot: &urdf_rs::Robot, link: &str) -> Result<(String, Isometry3<f64>), TwinError> {
    let mut iso = Isometry3::identity();
    let mut cur = link.to_string();
    for _ in 0..64 {
        if cur == "base" || body_index(&cur).is_some() {
            return Ok((cur, iso));
        }
        let j = robot
            .joints
            .iter()
            .find(|j| j.child.link == cur)
            .ok_or_else(|| TwinError::Model(format!("link '{cur}' has no parent joint")))?;
        if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
            return Err(TwinError::Model(format!(
                "joint '{}' above link '{link}' must be fixed",
                j.name
            )));
        }
        iso = iso_of(&j.origin) * iso;
        cur = j.parent.link.clone();
    }
    Err(TwinError::Model(format!(
        "fixed-joint chain above '{link}' does not end"
    )))
}

/// The revolute joint `name`: parent body, frame of the joint in the parent body, axis, limits, effort.
/// A revolute joint as the twin needs it: parent body, joint frame in it, axis, limits, effort.
type RevoluteSpec = (String, Isometry3<f64>, Vector3<f64>, [f64; 2], f64);

fn revolute(robot: &urdf_rs::Robot, name: &str) -> Result<RevoluteSpec, TwinError> {
    let j = robot
        .joints
        .iter()
        .find(|j| j.name == name)
        .ok_or_else(|| TwinError::Model(format!("missing joint '{name}'")))?;
    let (parent, up) = fixed_chain(robot, &j.parent.link)?;
    let [ax, ay, az] = j.axis.xyz.0;
    let axis = Vector3::new(ax, ay, az);
    if axis.norm().is_nan() || axis.norm() <= 0.5 {
        return Err(TwinError::Model(format!(
            "joint '{name}' axis has zero length"
        )));
    }
    Ok((
        parent,
        up * iso_of(&j.origin),
        axis.normalize(),
        [j.limit.lower, j.limit.upper],
        j.limit.effort,
    ))
}

/// Pulley collider of point `letter`: carrier body index, collider pose in the body, half length, radius.
fn pulley_collider(
    robot: &urdf_rs::Robot,
    letter: char,
) -> Result<(usize, Isometry3<f64>, f64, f64), TwinError> {
    let name = point_link(letter);
    let (body, iso) = fixed_chain(robot, &name)?;
    let b = body_index(&body).ok_or_else(|| {
        TwinError::Model(format!(
            "pulley link '{name}' is fixed to '{body}', not a moving link"
        ))
    })?;
    let link = robot
        .links
        .iter()
        .find(|l| l.name == name)
        .ok_or_else(|| TwinError::Model(format!("missing link '{name}'")))?;
    for c in &link.collision {
        if let urdf_rs::Geometry::Cylinder { radius, length } = c.geometry {
            // parry's cylinder axis is y; URDF's is z: rotate y onto z by +90° about x.
            let y_to_z = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
            return Ok((b, iso * iso_of(&c.origin) * y_to_z, 0.5 * length, radius));
        }
    }
    Err(TwinError::Model(format!(
        "link '{name}' has no collision cylinder (pulley {letter})"
    )))
}

/// Inertia tensor about the centre of mass in the link frame from the URDF's (ixx, iyy, izz, ixy, ixz, iyz, rpy).
fn inertia_matrix(i: &crate::urdf::LinkInertia) -> Matrix3<f64> {
    let [ixx, iyy, izz, ixy, ixz, iyz] = i.inertia;
    let m = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    let r = UnitQuaternion::from_euler_angles(i.rpy[0], i.rpy[1], i.rpy[2]).to_rotation_matrix();
    r.matrix() * m * r.matrix().transpose()
}

/// Parallel-axis term m (|d|² 1 − d dᵀ).
fn shift(m: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
}

fn check(name: &'static str, value: f64, ok: bool, reason: &'static str) -> Result<(), TwinError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(TwinError::BadOption {
            name,
            value,
            reason,
        })
    }
}

impl Twin {
    /// Build the twin of `model` with `opts`: at rest at `opts.initial_theta`, cables at static tension.
    pub fn new(model: &CraneModel, opts: TwinOptions) -> Result<Twin, TwinError> {
        check(
            "physics_hz",
            opts.physics_hz,
            opts.physics_hz > 0.0,
            "must be positive",
        )?;
        check("gravity", opts.gravity, true, "must be finite")?;
        check(
            "payload_kg",
            opts.payload_kg,
            opts.payload_kg >= 0.0,
            "must be >= 0",
        )?;
        check(
            "ea_scale",
            opts.ea_scale,
            opts.ea_scale > 0.0,
            "must be positive",
        )?;
        check(
            "damping_scale",
            opts.damping_scale,
            opts.damping_scale >= 0.0,
            "must be >= 0",
        )?;
        if let Some(r) = opts.pulley_radius {
            check("pulley_radius", r, r >= 0.0, "must be >= 0")?;
        }
        for (k, th) in opts.initial_theta.iter().enumerate() {
            check(
                ["initial_theta[0]", "initial_theta[1]", "initial_theta[2]"][k],
                *th,
                true,
                "must be finite",
            )?;
        }
        if let MotorModel::FirstOrder { tau, speed_error } = opts.motors {
            check("motors.tau", tau, tau >= 0.0, "must be >= 0")?;
            check(
                "motors.speed_error.period",
                speed_error.period,
                speed_error.period > 0.0,
                "must be positive",
            )?;
            for b in speed_error.bound {
                check("motors.speed_error.bound", b, b >= 0.0, "must be >= 0")?;
            }
        }
        if let Some(f) = opts.waist_friction {
            check(
                "waist_friction.coulomb",
                f.coulomb,
                f.coulomb >= 0.0,
                "must be >= 0",
            )?;
            check(
                "waist_friction.viscous",
                f.viscous,
                f.viscous >= 0.0,
                "must be >= 0",
            )?;
        }
        for k in 0..3 {
            check(
                "sensors.noise_std",
                opts.sensors.noise_std[k],
                opts.sensors.noise_std[k] >= 0.0,
                "must be >= 0",
            )?;
            check(
                "sensors.quantization",
                opts.sensors.quantization[k],
                opts.sensors.quantization[k] >= 0.0,
                "must be >= 0",
            )?;
        }
        let dt = 1.0 / opts.physics_hz;
        let robot = &model.robot;

        let mut world = PhysicsWorld::new();
        world.gravity = to_rapier_vec(&Vector3::new(0.0, 0.0, opts.gravity));
        world.integration_parameters.dt = dt;
        world.integration_parameters.num_solver_iterations = 1;
        world.integration_parameters.max_ccd_substeps = 0;
        world
            .integration_parameters
            .num_internal_stabilization_iterations = 0;

        // Bodies: base (fixed), kingpost {0}, arm {1}, forearm {2}, mass properties from the URDF.
        let base = world.bodies.insert(RigidBodyBuilder::fixed().build());
        let mut mass = [0.0; 3];
        let mut com_local = [Point3::origin(); 3];
        let mut inertia_local = [Matrix3::zeros(); 3];
        let mut handles = [base; 3];
        for b in 0..3 {
            let li = &model.links[b];
            let mut m = li.mass;
            let mut com = li.com;
            let mut inertia = inertia_matrix(li);
            if b == 2 && opts.payload_kg > 0.0 {
                let k = model.point('K');
                let mp = opts.payload_kg;
                let c = (com * m + k * mp) / (m + mp);
                inertia = inertia + shift(m, &(li.com - c)) + shift(mp, &(k - c));
                m += mp;
                com = c;
            }
            mass[b] = m;
            com_local[b] = Point3::from(com);
            inertia_local[b] = inertia;
            let mp = MassProperties::with_inertia_matrix(
                to_rapier_vec(&com),
                m,
                to_rapier_mat(&inertia),
            );
            handles[b] = world.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .additional_mass_properties(mp)
                    .can_sleep(false)
                    .build(),
            );
        }

        // Joints: waist, shoulder, elbow as multibody revolute joints (reduced coordinates).
        let mut joints = [MultibodyJointHandle::invalid(); 3];
        let mut limits = [[0.0; 2]; 3];
        let parents = [base, handles[0], handles[1]];
        for (k, name) in JOINTS.iter().enumerate() {
            let (parent, frame, axis, lim, effort) = revolute(robot, name)?;
            let want = if k == 0 { "base" } else { LINKS[k - 1] };
            if parent != want {
                return Err(TwinError::Model(format!(
                    "joint '{name}' must hang from '{want}' (hangs from '{parent}')"
                )));
            }
            limits[k] = lim;
            // Rapier's revolute axis is x of the joint frames: rotate x onto the URDF axis.
            let align =
                UnitQuaternion::rotation_between(&Vector3::x(), &axis).unwrap_or_else(|| {
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
                });
            let f1 = frame * Isometry3::from_parts(Translation3::identity(), align);
            let f2 = Isometry3::from_parts(Translation3::identity(), align);
            let mut jb = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(to_rapier_pose(&f1))
                .local_frame2(to_rapier_pose(&f2))
                .limits(JointAxis::AngX, lim);
            if k == 0 {
                jb = jb
                    .motor_model(
                        JointAxis::AngX,
                        rapier3d_f64::dynamics::MotorModel::ForceBased,
                    )
                    .motor_velocity(JointAxis::AngX, 0.0, WAIST_SERVO_GAIN)
                    .motor_max_force(
                        JointAxis::AngX,
                        if effort > 0.0 { effort } else { f64::MAX },
                    );
            }
            joints[k] = world
                .multibody_joints
                .insert(parents[k], handles[k], jb.build(), true)
                .ok_or_else(|| TwinError::Model(format!("joint '{name}' closes a loop")))?;
        }
        // A new multibody has a free (6-DoF) root until Rapier notices the root body is fixed; let it
        // notice now so that the generalized coordinates are exactly (θ0, θ1, θ2).
        if let Some((mb, _)) = world.multibody_joints.get_mut(joints[0]) {
            mb.forward_kinematics(&world.bodies, true);
        }
        let mut link_ids = [0; 3];
        let mut assembly = [0; 3];
        for k in 0..3 {
            let (mb, id) = world.multibody_joints.get(joints[k]).ok_or_else(|| {
                TwinError::Model(format!("joint '{}' not in the multibody", JOINTS[k]))
            })?;
            link_ids[k] = id;
            assembly[k] = mb
                .link(id)
                .ok_or_else(|| TwinError::Model(format!("joint '{}' has no link", JOINTS[k])))?
                .assembly_id();
        }
        if let Some((mb, _)) = world.multibody_joints.get_mut(joints[0]) {
            if mb.ndofs() != 3 || assembly != [0, 1, 2] {
                return Err(TwinError::Model(format!(
                    "the multibody has {} degrees of freedom (expected waist, shoulder, elbow)",
                    mb.ndofs()
                )));
            }
            // Rapier adds 0.1 N m s/rad per joint by default; the twin's joints are frictionless except
            // the waist's optional bearing friction, which Rapier treats implicitly: viscous as joint
            // damping (in the augmented mass), Coulomb as an impulse-bounded velocity constraint.
            mb.damping_mut().fill(0.0);
            if let Some(f) = opts.waist_friction {
                mb.damping_mut()[assembly[0]] = f.viscous;
                mb.frictions_mut()[assembly[0]] = f.coulomb;
            }
        }

        // Pulley colliders: the URDF collision cylinders, colliding with nothing.
        let mut cables = Vec::with_capacity(2);
        let mut slot = 0usize;
        for spec in &model.cables {
            let mut pulleys = [Pulley::new(Vector3::zeros(), 0.0, 1.0, true); MAX_PULLEYS];
            let mut rig = CableRig {
                name: spec.name,
                spool_local: Point3::from(model.point(spec.spool)),
                end_body: body_index(carrier_of(spec.attach)).unwrap_or(2),
                end_local: Point3::from(model.point(spec.attach)),
                n: spec.pulleys.len(),
                pulley_letter: ['?'; MAX_PULLEYS],
                pulley_body: [0; MAX_PULLEYS],
                pulley_collider: [ColliderHandle::invalid(); MAX_PULLEYS],
                pulley_slot: [0; MAX_PULLEYS],
                route: CableRoute::new(&[], Vector3::y()).map_err(|source| TwinError::Cable {
                    cable: spec.name,
                    pulleys: String::new(),
                    source,
                })?,
                ea: spec.ea * opts.ea_scale,
                damping: spec.damping * opts.damping_scale,
                ir: spec.gear_ratio * spec.spool_radius,
                cut: false,
                grad: [0.0; 3],
                nodes: [AppliedForce::ZERO; MAX_NODES],
                n_nodes: 0,
            };
            if rig.n > MAX_PULLEYS {
                return Err(TwinError::Model(format!(
                    "cable {} has {} pulleys (at most {MAX_PULLEYS})",
                    spec.name, rig.n
                )));
            }
            for (k, p) in spec.pulleys.iter().enumerate() {
                let (b, iso, half, radius) = pulley_collider(robot, p.point)?;
                let r = opts.pulley_radius.unwrap_or(radius);
                let col = ColliderBuilder::cylinder(half, r)
                    .position(to_rapier_pose(&iso))
                    .density(0.0)
                    .collision_groups(InteractionGroups::none())
                    .solver_groups(InteractionGroups::none())
                    // Queried by the cable model only: kept out of the broad phase, whose per-step
                    // cylinder AABBs cost ~15 % of a step and could never produce a pair anyway.
                    .enabled(false)
                    .build();
                rig.pulley_collider[k] =
                    world
                        .colliders
                        .insert_with_parent(col, handles[b], &mut world.bodies);
                rig.pulley_body[k] = b;
                rig.pulley_letter[k] = p.point;
                rig.pulley_slot[k] = slot;
                slot += 1;
                pulleys[k] =
                    Pulley::new(Vector3::zeros(), r, 1.0, p.contact == SpecContact::Always);
            }
            rig.route = CableRoute::new(&pulleys[..rig.n], Vector3::y()).map_err(|source| {
                TwinError::Cable {
                    cable: spec.name,
                    pulleys: letters(&rig.pulley_letter[..rig.n]),
                    source,
                }
            })?;
            cables.push(rig);
        }
        if slot != 4 {
            return Err(TwinError::Model(format!(
                "the routing has {slot} pulleys; the twin expects D, F, H, I"
            )));
        }
        let cable_b = cables.pop().expect("two cables");
        let cable_a = cables.pop().expect("two cables");

        let mut pulleys = [PulleyState::EMPTY; 4];
        for rig in [&cable_a, &cable_b] {
            for k in 0..rig.n {
                pulleys[rig.pulley_slot[k]].point = rig.pulley_letter[k];
            }
        }
        let state = TwinState {
            t: 0.0,
            theta: [0.0; 3],
            theta_dot: [0.0; 3],
            theta_sensed: [0.0; 3],
            omega: [0.0; 3],
            rest_length: [0.0; 2],
            path_length: [0.0; 2],
            length_rate: [0.0; 2],
            tension: [0.0; 2],
            applied_tension: [0.0; 2],
            paths: [CablePath::default(); 2],
            pulleys,
        };
        let max_speed = [
            model.waist.motor_max_speed,
            model.cables[0].motor_max_speed,
            model.cables[1].motor_max_speed,
        ];
        let max_accel = [
            model.waist.motor_max_accel,
            model.cables[0].motor_max_accel,
            model.cables[1].motor_max_accel,
        ];
        let mut twin = Twin {
            world,
            bodies: handles,
            joints,
            link_ids,
            assembly,
            limits,
            mass,
            com_local,
            inertia_local,
            cables: [cable_a, cable_b],
            opts,
            dt,
            i0: model.waist.gear_ratio,
            motors: Motors::new(opts.motors, max_speed, max_accel, opts.seed),
            rng: SplitMix64::new(opts.seed),
            poses: [Isometry3::identity(); 3],
            state,
            forces: [[AppliedForce::ZERO; MAX_NODES]; 2],
            n_forces: [0; 2],
            at_limit: [false; 3],
            events: [TwinEvent::Taut { cable: 'A' }; MAX_EVENTS],
            n_events: 0,
        };
        // Sides are a property of the routing, decided once at the design pose θ = 0.
        twin.place([0.0; 3])?;
        twin.set_sides()?;
        twin.set_pose(opts.initial_theta)?;
        Ok(twin)
    }

    /// Change gravity (m/s², +z of {G}) from now on; rest lengths are kept.
    pub fn set_gravity(&mut self, gravity: f64) {
        self.opts.gravity = gravity;
        self.world.gravity = to_rapier_vec(&Vector3::new(0.0, 0.0, gravity));
    }

    /// Physics time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The state after the last step.
    pub fn state(&self) -> &TwinState {
        &self.state
    }

    /// The options the twin was built with.
    pub fn options(&self) -> &TwinOptions {
        &self.opts
    }

    /// Events of the last step (or of construction / [`Twin::set_pose`]).
    pub fn events(&self) -> &[TwinEvent] {
        &self.events[..self.n_events]
    }

    /// The forces cable `cable` (0 = A, 1 = B) exerts on the bodies in the current state: spool,
    /// pulley tangent points, attachment (they sum to zero, Newton's third law for a massless cable).
    pub fn cable_forces(&self, cable: usize) -> &[AppliedForce] {
        &self.forces[cable][..self.n_forces[cable]]
    }

    /// ∂ℓ/∂θ_j of cable `cable` (0 = A, 1 = B) at the current pose (m/rad), from the path's directions.
    pub fn length_gradient(&self, cable: usize) -> [f64; 3] {
        self.cables[cable].grad
    }

    /// Mass (kg) and world centre of mass of body `b` (0 kingpost, 1 arm, 2 forearm with payload).
    pub fn body_mass(&self, b: usize) -> (f64, Vector3<f64>) {
        (self.mass[b], (self.poses[b] * self.com_local[b]).coords)
    }

    /// Pose of body `b` (0 kingpost {0}, 1 arm {1}, 2 forearm {2}) in {G}.
    pub fn body_pose(&self, b: usize) -> Isometry3<f64> {
        self.poses[b]
    }

    /// Cut cable `cable` (0 = A, 1 = B): its tension is zero from now on (fault injection).
    pub fn cut_cable(&mut self, cable: usize) -> Result<(), TwinError> {
        if cable > 1 {
            return Err(TwinError::NoSuchCable(cable));
        }
        self.cables[cable].cut = true;
        let name = self.cables[cable].name;
        self.push(TwinEvent::CableCut { cable: name });
        Ok(())
    }

    fn push(&mut self, e: TwinEvent) {
        if self.n_events < MAX_EVENTS {
            self.events[self.n_events] = e;
            self.n_events += 1;
        }
    }

    /// Put the multibody kinematically at θ with zero velocity (no cable update).
    fn place(&mut self, theta: [f64; 3]) -> Result<(), TwinError> {
        let w = &mut self.world;
        let (mb, _) = w
            .multibody_joints
            .get_mut(self.joints[0])
            .ok_or_else(|| TwinError::Model("multibody lost".into()))?;
        let mut disp = [0.0; 3];
        for k in 0..3 {
            let link = mb.link(self.link_ids[k]).expect("link ids checked");
            disp[self.assembly[k]] = theta[k] - link.joint().coords()[3];
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().fill(0.0);
        mb.forward_kinematics(&w.bodies, false);
        mb.update_rigid_bodies(&mut w.bodies, true);
        for h in self.bodies {
            if let Some(rb) = w.bodies.get_mut(h) {
                rb.set_linvel(to_rapier_vec(&Vector3::zeros()), false);
                rb.set_angvel(to_rapier_vec(&Vector3::zeros()), false);
            }
        }
        self.read_joints();
        Ok(())
    }

    /// Decide each pulley's side from the strut root (C for D and F, G for H and I: the origin of the
    /// pulley's carrier link): a pulley carries its cable on the side away from its strut's root, so
    /// its centre lies on the root's side of the cable's local direction (previous node → next node),
    /// evaluated at the design pose θ = 0.
    fn set_sides(&mut self) -> Result<(), TwinError> {
        for c in 0..2 {
            self.locate_pulleys(c);
            let rig = &mut self.cables[c];
            let n = rig.route.normal();
            let start = (self.poses[0] * rig.spool_local).coords;
            let end = (self.poses[rig.end_body] * rig.end_local).coords;
            let centres: [Vector3<f64>; MAX_PULLEYS] = {
                let mut a = [Vector3::zeros(); MAX_PULLEYS];
                for (k, p) in rig.route.pulleys().iter().enumerate() {
                    a[k] = p.centre;
                }
                a
            };
            for k in 0..rig.n {
                let prev = if k == 0 { start } else { centres[k - 1] };
                let next = if k + 1 == rig.n { end } else { centres[k + 1] };
                let root = self.poses[rig.pulley_body[k]].translation.vector;
                let s = (next - prev).cross(&(root - centres[k])).dot(&n);
                if s.is_nan() || s.abs() <= 1e-12 {
                    return Err(TwinError::Model(format!(
                        "pulley {}: its strut root lies on the cable's line; cannot decide its side",
                        rig.pulley_letter[k]
                    )));
                }
                rig.route.pulleys_mut()[k].side = s.signum();
            }
        }
        Ok(())
    }

    /// Put the twin at rest at θ with the cables at the static tension that holds the pose
    /// (ℓ0 = ℓ EA / (EA + T)); motors at rest; time unchanged. Also a kinematic probe (sweeps).
    pub fn set_pose(&mut self, theta: [f64; 3]) -> Result<(), TwinError> {
        self.n_events = 0;
        self.place(theta)?;
        self.motors.reset([0.0; 3]);
        self.state.omega = [0.0; 3];
        for c in 0..2 {
            self.cables[c].route.reset_contacts();
            self.eval_cable(c)?;
        }
        let t = self.static_tensions();
        for c in 0..2 {
            let rig = &self.cables[c];
            let l = self.state.paths[c].length;
            let tc = if rig.cut { 0.0 } else { t[c].max(0.0) };
            self.state.rest_length[c] = l * rig.ea / (rig.ea + tc);
        }
        self.finish(false)
    }

    /// Set the joint rates θ̇ (rad/s) of the current pose, with the motors turning at the speeds that
    /// keep the cables' stretch constant (ℓ̇0 = ℓ̇, Eq. 13; θ̇0 = i0 ω0, Eq. 18): the twin then starts in
    /// steady motion instead of at rest, as the closed loop of Lemma 1 does.
    pub fn set_velocity(&mut self, theta_dot: [f64; 3]) -> Result<(), TwinError> {
        const TD: [&str; 3] = ["theta_dot[0]", "theta_dot[1]", "theta_dot[2]"];
        for (k, v) in theta_dot.iter().enumerate() {
            if !v.is_finite() {
                return Err(TwinError::NonFinite {
                    quantity: TD[k],
                    value: *v,
                    t: self.state.t,
                });
            }
        }
        self.n_events = 0;
        {
            let (mb, _) = self
                .world
                .multibody_joints
                .get_mut(self.joints[0])
                .ok_or_else(|| TwinError::Model("multibody lost".into()))?;
            let mut v = mb.generalized_velocity_mut();
            for k in 0..3 {
                v[self.assembly[k]] = theta_dot[k];
            }
        }
        self.read_joints();
        let mut omega = [theta_dot[0] / self.i0, 0.0, 0.0];
        for c in 0..2 {
            let g = &self.cables[c].grad;
            let rate = g[0] * theta_dot[0] + g[1] * theta_dot[1] + g[2] * theta_dot[2];
            omega[1 + c] = -rate / self.cables[c].ir;
        }
        self.motors.reset(omega);
        self.state.omega = omega;
        self.finish(false)
    }

    /// Tensions (N) that balance gravity at the current pose with the current cable paths:
    /// Σ_c T_c ∂ℓ_c/∂θ_j = Q_j (j = shoulder, elbow), Q the generalized gravity force.
    pub fn static_tensions(&self) -> [f64; 2] {
        let q = self.gravity_torques();
        let ga = self.cables[0].grad;
        let gb = self.cables[1].grad;
        // Cable A does not span the elbow (ga[2] = 0): solve the triangular system.
        let t_b = q[2] / gb[2];
        let t_a = (q[1] - t_b * gb[1]) / ga[1];
        [t_a, t_b]
    }

    /// Generalized gravity forces Q_j = Σ_{b ≥ j} (a_j × (c_b − o_j)) · m_b g (N m).
    pub fn gravity_torques(&self) -> [f64; 3] {
        let g = Vector3::new(0.0, 0.0, self.opts.gravity);
        let mut q = [0.0; 3];
        for (j, qj) in q.iter_mut().enumerate() {
            let a = self.poses[j].rotation * Vector3::z();
            let o = self.poses[j].translation.vector;
            for b in j..3 {
                let c = (self.poses[b] * self.com_local[b]).coords;
                *qj += a.cross(&(c - o)).dot(&(g * self.mass[b]));
            }
        }
        q
    }

    /// Joint-space mass matrix M(θ) = Σ_b m_b J_vᵀ J_v + J_ωᵀ I_b J_ω of kingpost, arm and forearm
    /// (payload included) at the current pose (kg m²).
    pub fn mass_matrix(&self) -> Matrix3<f64> {
        let mut m = Matrix3::zeros();
        let axes = [0, 1, 2].map(|j| self.poses[j].rotation * Vector3::z());
        let origins = [0, 1, 2].map(|j| self.poses[j].translation.vector);
        for b in 0..3 {
            let c = (self.poses[b] * self.com_local[b]).coords;
            let r = self.poses[b].rotation.to_rotation_matrix();
            let iw = r.matrix() * self.inertia_local[b] * r.matrix().transpose();
            let mut jv = Matrix3::zeros();
            let mut jw = Matrix3::zeros();
            for j in 0..=b {
                jv.set_column(j, &axes[j].cross(&(c - origins[j])));
                jw.set_column(j, &axes[j]);
            }
            m += jv.transpose() * jv * self.mass[b] + jw.transpose() * iw * jw;
        }
        m
    }

    /// Cable tensions for the coming step, linearly implicit in the end-of-step joint velocity v⁺:
    /// T_c = EA/ℓ0 (s_c + dt (∇ℓ_c·v⁺ + ω i r)) + c/ℓ0 (∇ℓ_c·v⁺ + ω i r) with v⁺ = v + dt M⁻¹(Q_g − Σ T_e ∇ℓ_e),
    /// a 2×2 solve over the taut cables (Coriolis and waist-servo terms are left explicit).
    fn implicit_tensions(&self, omega: &[f64; 3]) -> [f64; 2] {
        let dt = self.dt;
        let v = Vector3::from(self.state.theta_dot);
        let g = [0, 1].map(|c| Vector3::from(self.cables[c].grad));
        let mut t0 = [0.0; 2];
        let mut beta = [0.0; 2];
        let mut active = [false; 2];
        for c in 0..2 {
            let rig = &self.cables[c];
            if rig.cut {
                continue;
            }
            let l0 = self.state.rest_length[c];
            let k = rig.ea / l0;
            let d = rig.damping / l0;
            // Stretch at the end of the step if v⁺ = v: s + dt (∇ℓ·v + ω i r) (Eq. 13 pays out ω i r).
            let rate = g[c].dot(&v);
            let s_pred = self.state.paths[c].length - l0 + dt * (rate + omega[1 + c] * rig.ir);
            if s_pred > 0.0 {
                active[c] = true;
                // The damper acts on the strain rate (ℓ̇ − ℓ̇0)/ℓ0, ℓ̇0 = −ω i r (Eq. 13).
                t0[c] = k * s_pred + d * (rate + omega[1 + c] * rig.ir);
                beta[c] = k * dt + d;
            }
        }
        let Some(minv) = self.mass_matrix().try_inverse() else {
            return [t0[0].max(0.0), t0[1].max(0.0)];
        };
        let q = Vector3::from(self.gravity_torques());
        let mg = [minv * g[0], minv * g[1]];
        let a = [g[0].dot(&(minv * q)), g[1].dot(&(minv * q))];
        let w = [
            [g[0].dot(&mg[0]), g[0].dot(&mg[1])],
            [g[1].dot(&mg[0]), g[1].dot(&mg[1])],
        ];
        // Unilateral: T_c ≥ 0, and a cable left out must not pull (its implicit tension with T_c = 0
        // is ≤ 0). Two cables: try the taut sets {A, B}, {A}, {B}, {} and take the first consistent one.
        let row = |c: usize| {
            (
                1.0 + dt * beta[c] * w[c][c],
                dt * beta[c] * w[c][1 - c],
                t0[c] + dt * beta[c] * a[c],
            )
        };
        let would_be =
            |c: usize, t_other: f64| t0[c] + dt * beta[c] * (a[c] - w[c][1 - c] * t_other);
        let (a00, a01, b0) = row(0);
        let (a11, a10, b1) = row(1);
        if active[0] && active[1] {
            let det = a00 * a11 - a01 * a10;
            let t = [(b0 * a11 - a01 * b1) / det, (a00 * b1 - a10 * b0) / det];
            if t[0] >= 0.0 && t[1] >= 0.0 {
                return t;
            }
        }
        if active[0] {
            let ta = b0 / a00;
            if ta >= 0.0 && (!active[1] || would_be(1, ta) <= 0.0) {
                return [ta, 0.0];
            }
        }
        if active[1] {
            let tb = b1 / a11;
            if tb >= 0.0 && (!active[0] || would_be(0, tb) <= 0.0) {
                return [0.0, tb];
            }
        }
        [0.0, 0.0]
    }

    fn read_joints(&mut self) {
        let (mb, _) = self
            .world
            .multibody_joints
            .get(self.joints[0])
            .expect("multibody");
        for k in 0..3 {
            let link = mb.link(self.link_ids[k]).expect("link ids checked");
            self.state.theta[k] = link.joint().coords()[3];
            self.state.theta_dot[k] = mb.joint_velocity(link)[0];
        }
        for b in 0..3 {
            self.poses[b] = from_rapier_pose(self.world.bodies[self.bodies[b]].position());
        }
    }

    /// Move cable `c`'s pulleys to their colliders' current poses (centre, axis = plane normal, radius).
    fn locate_pulleys(&mut self, c: usize) {
        let rig = &mut self.cables[c];
        let mut normal = Vector3::zeros();
        for k in 0..rig.n {
            let col = &self.world.colliders[rig.pulley_collider[k]];
            let body = &self.world.bodies[self.bodies[rig.pulley_body[k]]];
            // The collider's pose in {G}: its body's pose times its pose on the body.
            let pose = match col.position_wrt_parent() {
                Some(local) => compose_poses(body.position(), local),
                None => from_rapier_pose(col.position()),
            };
            let radius = col.shape().as_cylinder().map_or(0.0, |cy| cy.radius);
            let p = &mut rig.route.pulleys_mut()[k];
            p.centre = pose.translation.vector;
            p.radius = radius;
            if k == 0 {
                // parry's cylinder axis (local y) is the pulley axis: the cable plane's normal.
                normal = pose.rotation * Vector3::y();
            }
        }
        rig.route.set_normal(normal);
    }

    /// Path, gradient ∂ℓ/∂θ and force nodes of cable `c` at the current poses.
    fn eval_cable(&mut self, c: usize) -> Result<(), TwinError> {
        self.locate_pulleys(c);
        let rig = &mut self.cables[c];
        let start = (self.poses[0] * rig.spool_local).coords;
        let end = (self.poses[rig.end_body] * rig.end_local).coords;
        let path = &mut self.state.paths[c];
        rig.route
            .evaluate(&start, &end, path)
            .map_err(|source| TwinError::Cable {
                cable: rig.name,
                pulleys: letters(&rig.pulley_letter[..rig.n]),
                source,
            })?;
        let mut n = 0;
        rig.nodes[n] = AppliedForce {
            body: 0,
            point: start,
            force: path.u_start,
        };
        n += 1;
        for k in 0..rig.n {
            let pc = &path.pulleys[k];
            if pc.in_contact {
                let b = rig.pulley_body[k];
                rig.nodes[n] = AppliedForce {
                    body: b,
                    point: pc.entry,
                    force: -pc.u_in,
                };
                rig.nodes[n + 1] = AppliedForce {
                    body: b,
                    point: pc.exit,
                    force: pc.u_out,
                };
                n += 2;
            }
        }
        rig.nodes[n] = AppliedForce {
            body: rig.end_body,
            point: end,
            force: path.u_end,
        };
        n += 1;
        rig.n_nodes = n;
        // ∂ℓ/∂θ_j = −Σ_{nodes on bodies b ≥ j} w · (a_j × (p − o_j)), w the force per unit tension.
        for j in 0..3 {
            let a = self.poses[j].rotation * Vector3::z();
            let o = self.poses[j].translation.vector;
            let mut g = 0.0;
            for node in &rig.nodes[..n] {
                if node.body >= j {
                    g -= node.force.dot(&a.cross(&(node.point - o)));
                }
            }
            rig.grad[j] = g;
        }
        Ok(())
    }

    fn fill_forces(&mut self, c: usize) {
        let t = self.state.tension[c];
        let rig = &self.cables[c];
        for (k, node) in rig.nodes[..rig.n_nodes].iter().enumerate() {
            self.forces[c][k] = AppliedForce {
                force: node.force * t,
                ..*node
            };
        }
        self.n_forces[c] = rig.n_nodes;
        for k in 0..rig.n {
            let pc = &self.state.paths[c].pulleys[k];
            let s = &mut self.state.pulleys[rig.pulley_slot[k]];
            s.in_contact = pc.in_contact;
            s.wrap_angle = pc.wrap_angle;
            s.clearance = pc.clearance;
            s.force = pc.force(t);
        }
    }

    /// Tensions, forces, events, sensors and finiteness checks after the poses changed.
    fn finish(&mut self, emit: bool) -> Result<(), TwinError> {
        let prev_contact = self.state.pulleys.map(|p| p.in_contact);
        let prev_taut = self.state.tension.map(|t| t > 0.0);
        for c in 0..2 {
            let rig = &self.cables[c];
            let g = &rig.grad;
            let td = &self.state.theta_dot;
            let rate = g[0] * td[0] + g[1] * td[1] + g[2] * td[2];
            let l = self.state.paths[c].length;
            let l0 = self.state.rest_length[c];
            self.state.path_length[c] = l;
            self.state.length_rate[c] = rate;
            let stretch = l - l0;
            let t = if rig.cut || stretch <= 0.0 {
                0.0
            } else {
                let strain_rate = rate + self.state.omega[1 + c] * rig.ir;
                (rig.ea / l0 * stretch + rig.damping / l0 * strain_rate).max(0.0)
            };
            self.state.tension[c] = t;
            self.fill_forces(c);
            if emit && prev_taut[c] != (t > 0.0) {
                let name = self.cables[c].name;
                self.push(if t > 0.0 {
                    TwinEvent::Taut { cable: name }
                } else {
                    TwinEvent::Slack {
                        cable: name,
                        stretch,
                    }
                });
            }
        }
        if emit {
            for k in 0..4 {
                let p = self.state.pulleys[k];
                if p.in_contact != prev_contact[k] {
                    self.push(if p.in_contact {
                        TwinEvent::ContactGained { pulley: p.point }
                    } else {
                        TwinEvent::ContactLost { pulley: p.point }
                    });
                }
            }
            for j in 0..3 {
                let th = self.state.theta[j];
                let at = th <= self.limits[j][0] + LIMIT_TOL || th >= self.limits[j][1] - LIMIT_TOL;
                if at && !self.at_limit[j] {
                    self.push(TwinEvent::JointLimit {
                        joint: j,
                        theta: th,
                    });
                }
                self.at_limit[j] = at;
            }
        }
        self.state.theta_sensed = self.opts.sensors.sense(&self.state.theta, &mut self.rng);
        self.check_finite()
    }

    fn check_finite(&self) -> Result<(), TwinError> {
        const TH: [&str; 3] = ["theta[0]", "theta[1]", "theta[2]"];
        const TD: [&str; 3] = ["theta_dot[0]", "theta_dot[1]", "theta_dot[2]"];
        const OM: [&str; 3] = ["omega[0]", "omega[1]", "omega[2]"];
        const L: [&str; 2] = ["path length A", "path length B"];
        const L0: [&str; 2] = ["rest length A", "rest length B"];
        const T: [&str; 2] = ["tension A", "tension B"];
        let s = &self.state;
        let t = s.t;
        let bad = |q: &'static str, v: f64| -> Result<(), TwinError> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(TwinError::NonFinite {
                    quantity: q,
                    value: v,
                    t,
                })
            }
        };
        for k in 0..3 {
            bad(TH[k], s.theta[k])?;
            bad(TD[k], s.theta_dot[k])?;
            bad(OM[k], s.omega[k])?;
        }
        for c in 0..2 {
            bad(L[c], s.path_length[c])?;
            bad(L0[c], s.rest_length[c])?;
            bad(T[c], s.tension[c])?;
        }
        Ok(())
    }

    /// Hand Rapier the joint-limit constraints of the joints that can reach a limit in this step and
    /// withdraw the others. Rapier's limit constraint has zero impulse bounds while the joint is inside
    /// its limits, so a withdrawn constraint is one that could not act: the dynamics are unchanged, and
    /// a step without them skips three constraint builds (about 4 % of a step, measured).
    fn arm_limits(&mut self) {
        let Some((mb, _)) = self.world.multibody_joints.get_mut(self.joints[0]) else {
            return;
        };
        for k in 0..3 {
            let (th, rate) = (self.state.theta[k], self.state.theta_dot[k]);
            // Reach in one step at the current rate, doubled, plus a margin for the rate's change.
            let reach = 2.0 * rate.abs() * self.dt + LIMIT_ARM_MARGIN;
            let [lo, hi] = self.limits[k];
            let near = th - reach <= lo || th + reach >= hi;
            if let Some(link) = mb.link_mut(self.link_ids[k]) {
                let data = &mut link.joint.data;
                if near != data.limit_axes.contains(JointAxesMask::ANG_X) {
                    if near {
                        data.set_limits(JointAxis::AngX, [lo, hi]);
                    } else {
                        data.limit_axes.remove(JointAxesMask::ANG_X);
                    }
                }
            }
        }
    }

    /// One physics step with motor commands ω_c = (ω_0c, ω_Ac, ω_Bc) (rad/s). No allocation.
    pub fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), TwinError> {
        self.n_events = 0;
        const WC: [&str; 3] = ["omega_c[0]", "omega_c[1]", "omega_c[2]"];
        for k in 0..3 {
            if !omega_c[k].is_finite() {
                return Err(TwinError::NonFinite {
                    quantity: WC[k],
                    value: omega_c[k],
                    t: self.state.t,
                });
            }
        }
        let dt = self.dt;
        let omega = self.motors.advance(omega_c, self.state.t, dt);

        // Waist: velocity servo θ̇0 = i0 ω0 (Eq. 18) in Rapier's implicit motor, minus friction.
        if let Some((mb, id)) = self.world.multibody_joints.get_mut(self.joints[0]) {
            if let Some(link) = mb.link_mut(id) {
                link.joint.data.set_motor_velocity(
                    JointAxis::AngX,
                    self.i0 * omega[0],
                    WAIST_SERVO_GAIN,
                );
            }
        }
        self.arm_limits();
        for h in self.bodies {
            if let Some(rb) = self.world.bodies.get_mut(h) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        // Cable forces of the current state at spools, pulley tangent points and attachments, summed
        // per body as a force and a torque about the body's centre of mass (Rapier's own world centre
        // of mass is stale until its first step, so torques are not left to `add_force_at_point`).
        let tension = self.implicit_tensions(&omega);
        self.state.applied_tension = tension;
        let mut wrench = [(Vector3::zeros(), Vector3::zeros()); 3];
        let coms = [0, 1, 2].map(|b| (self.poses[b] * self.com_local[b]).coords);
        for c in 0..2 {
            if tension[c] <= 0.0 {
                continue;
            }
            let rig = &self.cables[c];
            for f in &rig.nodes[..rig.n_nodes] {
                let force = f.force * tension[c];
                let w = &mut wrench[f.body];
                w.0 += force;
                w.1 += (f.point - coms[f.body]).cross(&force);
            }
        }
        for (b, (f, tau)) in wrench.iter().enumerate() {
            if let Some(rb) = self.world.bodies.get_mut(self.bodies[b]) {
                rb.add_force(to_rapier_vec(f), false);
                rb.add_torque(to_rapier_vec(tau), false);
            }
        }

        self.world.step();

        // Spools, Eq. (13): ℓ̇0 = −ω i r.
        for c in 0..2 {
            self.state.rest_length[c] -= omega[1 + c] * self.cables[c].ir * dt;
        }
        self.state.omega = omega;
        self.state.t += dt;
        self.read_joints();
        for c in 0..2 {
            self.eval_cable(c)?;
        }
        self.finish(true)
    }
}

/// The twin's cable lengths and spreader contacts at a pose (kinematic, at rest): (ℓ_A, ℓ_B, contact
/// D, contact H, contact I), with the URDF's pulley radii or `pulley_radius` (0 = point pulleys).
pub fn twin_cable_lengths_at(
    model: &CraneModel,
    theta: [f64; 3],
    pulley_radius: Option<f64>,
) -> Result<(f64, f64, bool, bool, bool), TwinError> {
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

impl Twin {
    /// (ℓ_A, ℓ_B, contact D, contact H, contact I) of the current state.
    pub fn cable_summary(&self) -> (f64, f64, bool, bool, bool) {
        let s = &self.state;
        let contact = |p: char| s.pulleys.iter().any(|q| q.point == p && q.in_contact);
        (
            s.path_length[0],
            s.path_length[1],
            contact('D'),
            contact('H'),
            contact('I'),
        )
    }
}

/// One pulley of a cable's routing as the bead-chain twin ([`crate::beads`]) needs it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RigPulley {
    /// The point letter (D, F, H, I).
    pub letter: char,
    /// Carrier body index (0 kingpost, 1 arm, 2 forearm).
    pub body: usize,
    /// The (broad-phase disabled) pulley collider of the wrap model.
    pub collider: ColliderHandle,
    /// Index in [`TwinState::pulleys`].
    pub slot: usize,
}

/// Crate-internal access for the bead-chain twin ([`crate::beads`]), which reuses this multibody,
/// its options checks, its static-tension initialisation and its wrap-model kinematics.
impl Twin {
    /// The Rapier world (multibody crane and the wrap model's pulley colliders).
    pub(crate) fn world_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.world
    }

    /// The Rapier world, read-only.
    pub(crate) fn world(&self) -> &PhysicsWorld {
        &self.world
    }

    /// Rigid-body handles of kingpost, arm, forearm.
    pub(crate) fn body_handles(&self) -> [RigidBodyHandle; 3] {
        self.bodies
    }

    /// Waist gear ratio i0 (Eq. 18).
    pub(crate) fn waist_ratio(&self) -> f64 {
        self.i0
    }

    /// Cable `c`'s anchors: spool point on the kingpost (local), end body, end point (local), i r.
    pub(crate) fn rig_anchors(&self, c: usize) -> (Point3<f64>, usize, Point3<f64>, f64) {
        let r = &self.cables[c];
        (r.spool_local, r.end_body, r.end_local, r.ir)
    }

    /// Cable `c`'s routing pulleys in order.
    pub(crate) fn rig_pulleys(&self, c: usize) -> Vec<RigPulley> {
        let r = &self.cables[c];
        (0..r.n)
            .map(|k| RigPulley {
                letter: r.pulley_letter[k],
                body: r.pulley_body[k],
                collider: r.pulley_collider[k],
                slot: r.pulley_slot[k],
            })
            .collect()
    }

    /// Set the waist servo's target rate θ̇0 (rad/s) for the next Rapier step.
    pub(crate) fn set_waist_rate(&mut self, rate: f64) {
        if let Some((mb, id)) = self.world.multibody_joints.get_mut(self.joints[0]) {
            if let Some(link) = mb.link_mut(id) {
                link.joint
                    .data
                    .set_motor_velocity(JointAxis::AngX, rate, WAIST_SERVO_GAIN);
            }
        }
    }

    /// After the world was stepped by someone else: read θ, θ̇ and poses, evaluate the wrap-model
    /// paths of both cables at this pose (state.paths), advance the clock by `dt`.
    pub(crate) fn sync_kinematics(&mut self, dt: f64) -> Result<(), TwinError> {
        self.state.t += dt;
        self.read_joints();
        for c in 0..2 {
            self.eval_cable(c)?;
        }
        Ok(())
    }
}
