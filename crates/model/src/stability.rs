//! Stability before flight: the sampled closed loop of a crane and the paper's law (Eq. 23, 24, 27)
//! linearized at a pose, discretized exactly at the control rate, and its eigenvalues.
//!
//! # Plant (the physics twin's model, linearized)
//!
//! State x = (θ0, θ1, θ2, θ̇1, θ̇2, ℓ0,A, ℓ0,B, ω0, ω_A, ω_B) ∈ R¹⁰ (rad, rad/s, m, rad/s at the
//! motor), input u = ω_c = (ω_0c, ω_Ac, ω_Bc) (rad/s). The waist is kinematic (the twin's stiff
//! velocity servo: θ̇0 = i0 ω0, Eq. 18) and decouples from the arm at rest (its axis is vertical and
//! the links are planar: M_01 = M_02 = 0, gravity does not depend on θ0); it is kept in the same
//! state so that one gain matrix and one set of margins cover all three joints.
//!
//! - Arm and forearm, the massless elastic cables pulling on them (the twin's `forces.rs`):
//!   M(θ) θ̈ + h(θ, θ̇) = Q_g(θ) − Gᵀ(θ) T, with G_cj = ∂ℓ_c/∂θ_j (= −d sin ν of Eq. 36, the sheave
//!   model's gradient for pulleys of finite radius), Q_g the generalized gravity forces of arm,
//!   forearm and the payload at K (gravity along +z of {G}, down), and each cable's tension
//!   T_c = EA (ℓ_c − ℓ0,c)/ℓ0,c + c (ℓ̇_c − ℓ̇0,c)/ℓ0,c (Kelvin–Voigt, c the damping per unit strain
//!   rate; the twin clips T_c at 0, which the linear model cannot, so a slack cable at the pose is
//!   refused).
//! - Spools: ℓ̇0,c = −i_c r_c ω_c (Eq. 13: a positive motor speed shortens the cable).
//! - Motors: τ ω̇ = ω_c − ω (the twin's first-order lag; τ = 0 is the ideal motor ω = ω_c). Speed and
//!   acceleration limits, the speed error δ of Assumption 5, waist friction and sensor noise are not
//!   in a linear model.
//!
//! The equilibrium at the pose θ* is at rest with the static tensions T* that solve Gᵀ T* = Q_g
//! (both must be > 0, Assumption 1) and rest lengths ℓ0* = ℓ EA/(EA + T*) (the twin's `set_pose`).
//! About it (h is quadratic in θ̇ and drops out):
//!
//! ```text
//! δT_c   = k_c G_c·δθ + d_c G_c·δθ̇ − b_c δℓ0,c + d_c i_c r_c δω_c,
//!          k_c = EA/ℓ0*, d_c = c/ℓ0*, b_c = (EA + T*_c)/ℓ0*,
//! M δθ̈  = S δθ − Gᵀ δT,    S = ∂/∂θ [Q_g(θ) − Gᵀ(θ) T*]   (gravity and cable-geometry stiffness),
//! δℓ̇0,c = −i_c r_c δω_c,   τ δω̇ = δω_c − δω,   δθ̇0 = i0 δω0,
//! ```
//!
//! i.e. ẋ = A x + B u. With τ = 0 the motor rows are empty and the spools take u directly; the ω
//! entries of the sampled state then record the speed held over the last period (they feed nothing:
//! eigenvalues 0).
//!
//! # Law and sampling
//!
//! The law runs at the control rate 1/T_s on the sensed θ (the runner: no computation delay, the
//! command holds until the next tick). At θ_d = θ*, θ̇_d = 0 it is linearized in θ,
//! K_ij = ∂ω_ci/∂θ_j (a 3 × 10 matrix, non-zero in the θ columns only), by central differences of
//! [`Controller::command`]: the controller's own belief (Assumption 4), gains and cable geometry;
//! at e = 0 the derivative of the switched factors d sin ν / (i r) drops out, so this is
//! Eq. (23)–(27)'s ∂ω_c/∂θ = −κ d sin ν / (i r) per term. The plant is discretized exactly with a
//! zero-order hold, exp([A B; 0 0] T_s) = [Φ Γ; 0 I], and the closed loop is
//!
//! ```text
//! x_{k+1} = Φ_cl x_k,   Φ_cl = Φ + Γ K.
//! ```
//!
//! For ideal motors and rigid cables Φ_cl has the joint poles z_i = 1 − κ_i T_s (the forward-Euler
//! image of Lemma 1's ė = −κ e, within (κ T_s)²/2 of e^{−κ_i T_s}).
//!
//! An augmented law (L1, integral: `lsms_control::sampled`) brings its own states z, linearized at
//! rest and sampled at T_s in its joint-rate channel, z_{k+1} = F z_k + G e_k, u_aug = H z_k + D e_k,
//! added to the paper's u before the motor map M(θ*). In the plant's coordinates (e = C x, C the θ
//! columns) the closed loop on (x, z) is
//!
//! ```text
//! [x; z]_{k+1} = [ Φ + Γ (K + M D C)   Γ M H ] [x; z]_k
//!                [ G C                 F     ]
//! ```
//!
//! and the margins scale and delay the law's whole command, augmentation included.
//!
//! # Report
//!
//! The largest |z| of Φ_cl and its eigenvalue, the continuous-equivalent growth rate ln|z|/T_s and
//! frequency |arg z|/(2π T_s), the cables' modes of the open-loop plant (motors held), the gain
//! margin (the smallest k > 1 at which Φ + k Γ K has |z| ≥ 1, by doubling then bisection; for an
//! unstable loop the largest stabilizing k < 1) and the
//! delay margin (the most whole periods of extra delay, u_k = K x_{k−d}, that keep every |z| < 1).
//!
//! # What limits the loop
//!
//! The law commands spool speed, an integrator, through the cable onto the arm. For one cable mode
//! M θ̈ + C θ̇ + K θ = K ℓ + C ℓ̇ (ℓ the spool's share of θ) under ℓ̇ = −κ θ the characteristic
//! polynomial is M s³ + C s² + (K + κ C) s + κ K, stable (Routh) iff
//!
//! ```text
//! κ < 2 ζ ω_n / (1 − 4ζ²),   2 ζ ω_n = C/M,
//! ```
//!
//! which the computed gain margin follows within a few per cent once sampling and motor lag are
//! negligible (`tests/stability.rs`). The bound is the cables' joint-space damping over the inertia:
//! it does not depend on EA. A crane s times the L35 in every length on the L35's cables has C/M
//! 1/s of the L35's (C ∝ s, M ∝ s²), and at s = 3 it drops below κ = 3.5 1/s with the rated payload:
//! the sampled loop is unstable at every pose, its growing mode at the cable mode's frequency.

use crate::urdf::{CraneModel, LinkInertia};
use lsms_control::geometry::link_frames;
use lsms_control::sheave::PulleyRadii;
use lsms_control::{Cable, Controller, Linearizable, SheaveModel, Vec3};
use nalgebra::allocator::Allocator;
use nalgebra::{
    Complex, DMatrix, DefaultAllocator, Dim, DimDiff, DimSub, Matrix2, Matrix3, OMatrix, Rotation3,
    SMatrix, Schur, Vector2, U1,
};

/// Dimension of the plant state x = (θ0, θ1, θ2, θ̇1, θ̇2, ℓ0,A, ℓ0,B, ω0, ω_A, ω_B).
pub const N_STATE: usize = 10;
/// Dimension of the input u = ω_c = (ω_0c, ω_Ac, ω_Bc) (Eq. 23, 24, 27).
pub const N_INPUT: usize = 3;

/// A state matrix (A, Φ, Φ_cl) of the linearized loop.
pub type StateMatrix = SMatrix<f64, N_STATE, N_STATE>;
/// An input matrix (B, Γ) of the linearized loop.
pub type InputMatrix = SMatrix<f64, N_STATE, N_INPUT>;
/// The law's gain matrix K = ∂ω_c/∂x (Eq. 23–27 linearized).
pub type GainMatrix = SMatrix<f64, N_INPUT, N_STATE>;

/// Index of θ0 in the state.
pub const X_THETA0: usize = 0;
/// Index of θ1 in the state (θ2 follows).
pub const X_THETA1: usize = 1;
/// Index of θ̇1 in the state (θ̇2 follows).
pub const X_RATE1: usize = 3;
/// Index of ℓ0,A in the state (ℓ0,B follows).
pub const X_REST_A: usize = 5;
/// Index of ω0 in the state (ω_A, ω_B follow).
pub const X_OMEGA0: usize = 7;

/// Lunar surface gravity (m/s²), the twin's default.
pub const LUNAR_GRAVITY: f64 = 1.62;
/// Most whole control periods of extra delay the delay margin tries.
pub const MAX_DELAY_PERIODS: usize = 20;
/// Largest gain factor the gain margin tries.
pub const MAX_GAIN_FACTOR: f64 = 1024.0;
/// Smallest gain factor the gain margin tries (for a loop unstable at its own gains).
pub const MIN_GAIN_FACTOR: f64 = 1e-3;
/// Relative resolution of the gain margin's bisection.
const GAIN_TOL: f64 = 1e-4;
/// Step (rad) of the central differences for S and K.
const FD_STEP: f64 = 1e-6;
/// Iteration budget of the Schur decomposition (nalgebra's default is unbounded).
const SCHUR_ITERATIONS: usize = 100_000;

/// A bad argument or a pose the linear model cannot take; the message is one line naming it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StabilityError {
    /// A [`LoopParams`] field is out of its range.
    #[error("loop parameter {name} = {value}: {rule}")]
    Param {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        rule: &'static str,
    },
    /// A pose is not finite.
    #[error("pose θ = ({}, {}, {}) is not finite", .0[0], .0[1], .0[2])]
    Pose([f64; 3]),
    /// A cable is slack (or would push) at the static equilibrium of the pose (Assumption 1).
    #[error("cable {cable} is slack at θ = ({theta1:.4}, {theta2:.4}) rad: static tension {tension:.3} N")]
    Slack {
        /// The cable.
        cable: Cable,
        /// θ1 (rad).
        theta1: f64,
        /// θ2 (rad).
        theta2: f64,
        /// Its static tension (N), ≤ 0.
        tension: f64,
    },
    /// The plant's cable geometry (the sheave model) cannot be built or evaluated.
    #[error("plant cable geometry: {0}")]
    Plant(String),
    /// The eigenvalue iteration did not converge.
    #[error("the eigenvalues of the {0}×{0} closed loop did not converge")]
    Eigen(usize),
    /// An empty list of poses, or a grid of fewer than one point per joint.
    #[error("no poses to analyse")]
    NoPoses,
}

/// What the loop runs at and the plant's options beyond the URDF (the twin's `TwinOptions` and the
/// runner's control rate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopParams {
    /// Control rate 1/T_s (Hz) of the law (zero-order hold between ticks).
    pub control_hz: f64,
    /// Motor time constant τ (s) of τ ω̇ = ω_c − ω; 0 is the ideal motor.
    pub motor_tau: f64,
    /// Factor on the URDF's cable EA.
    pub ea_scale: f64,
    /// Factor on the URDF's cable damping.
    pub damping_scale: f64,
    /// Payload point mass at K (kg).
    pub payload_kg: f64,
    /// Gravity (m/s²) along +z of {G} (north-east-down: down).
    pub gravity: f64,
    /// Radius of every pulley (m), 0 for the paper's point pulleys; `None`: the URDF's radii.
    pub pulley_radius: Option<f64>,
}

impl LoopParams {
    /// The hardware profile (`lsms_sim::profile`): 400 Hz, τ = 15 ms, the URDF's cables and pulley
    /// radii, 35 kg at K in lunar gravity.
    pub const HARDWARE: LoopParams = LoopParams {
        control_hz: 400.0,
        motor_tau: 0.015,
        ea_scale: 1.0,
        damping_scale: 1.0,
        payload_kg: 35.0,
        gravity: LUNAR_GRAVITY,
        pulley_radius: None,
    };

    /// The ideal profile: 400 Hz, ideal motors, point pulleys, EA and damping × 100, 35 kg at K in
    /// lunar gravity.
    pub const IDEAL: LoopParams = LoopParams {
        control_hz: 400.0,
        motor_tau: 0.0,
        ea_scale: 100.0,
        damping_scale: 100.0,
        payload_kg: 35.0,
        gravity: LUNAR_GRAVITY,
        pulley_radius: Some(0.0),
    };

    /// The control period T_s = 1/f (s).
    pub fn period(&self) -> f64 {
        1.0 / self.control_hz
    }

    /// Refuse a non-finite or out-of-range field, naming it and its value.
    pub fn validate(&self) -> Result<(), StabilityError> {
        let check = |name, value: f64, ok: bool, rule| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(StabilityError::Param { name, value, rule })
            }
        };
        check(
            "control_hz",
            self.control_hz,
            self.control_hz > 0.0,
            "must be finite and > 0",
        )?;
        check(
            "motor_tau",
            self.motor_tau,
            self.motor_tau >= 0.0,
            "must be finite and >= 0",
        )?;
        check(
            "ea_scale",
            self.ea_scale,
            self.ea_scale > 0.0,
            "must be finite and > 0",
        )?;
        check(
            "damping_scale",
            self.damping_scale,
            self.damping_scale >= 0.0,
            "must be finite and >= 0",
        )?;
        check(
            "payload_kg",
            self.payload_kg,
            self.payload_kg >= 0.0,
            "must be finite and >= 0",
        )?;
        check(
            "gravity",
            self.gravity,
            self.gravity >= 0.0,
            "must be finite and >= 0",
        )?;
        if let Some(r) = self.pulley_radius {
            check("pulley_radius", r, r >= 0.0, "must be finite and >= 0")?;
        }
        Ok(())
    }
}

/// One mode of the arm on its cables with the motors held (ω = 0): M δθ̈ + C δθ̇ + K_θ δθ = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableMode {
    /// Undamped natural frequency ω_n/(2π) (Hz); 0 if the mode is statically unstable.
    pub frequency_hz: f64,
    /// Damping ratio ζ = φᵀ C φ / (2 ω_n φᵀ M φ) of the mode shape φ (exact for proportional damping,
    /// which holds when both cables have the same c/EA and gravity's stiffness is small); NaN if the
    /// mode is statically unstable.
    pub damping_ratio: f64,
}

/// An augmented law's own states in the sampled loop (`lsms_control::sampled`), in the plant's
/// coordinates: z_{k+1} = F z_k + G x_k, and the law adds H z_k + D x_k to its command ω_c.
#[derive(Clone, Debug, PartialEq)]
pub struct LawStates {
    /// F (n × n).
    pub f: DMatrix<f64>,
    /// G (n × 10): the augmentation's G on the θ columns.
    pub g: DMatrix<f64>,
    /// H (3 × n): the motor map M(θ*) times the augmentation's H.
    pub h: DMatrix<f64>,
    /// D (3 × 10): M(θ*) times the augmentation's D, on the θ columns.
    pub d: GainMatrix,
}

/// The loop linearized and sampled at one pose (see the module docs for the equations).
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization {
    /// The pose θ* (rad).
    pub theta: [f64; 3],
    /// The control period T_s (s).
    pub ts: f64,
    /// Static tensions T*_A, T*_B (N) that hold the pose: Gᵀ T* = Q_g.
    pub tensions: [f64; 2],
    /// Joint-space mass matrix M(θ*) of arm and forearm, payload included (kg m²).
    pub mass: Matrix2<f64>,
    /// Joint stiffness with the motors held, K_θ = Gᵀ diag(k) G − S (N m/rad).
    pub stiffness: Matrix2<f64>,
    /// Joint damping with the motors held, C = Gᵀ diag(d) G (N m s/rad).
    pub damping: Matrix2<f64>,
    /// Continuous plant ẋ = A x + B u.
    pub a: StateMatrix,
    /// Continuous input matrix.
    pub b: InputMatrix,
    /// Φ of the zero-order-hold discretization.
    pub phi: StateMatrix,
    /// Γ of the zero-order-hold discretization.
    pub gamma: InputMatrix,
    /// The paper law's gain matrix K = ∂ω_c/∂x at θ_d = θ*, θ̇_d = 0 (Eq. 23–27).
    pub k: GainMatrix,
    /// The augmentation's states, when the law has one (`None`: the paper's law).
    pub law_states: Option<LawStates>,
}

/// The stability of the sampled closed loop at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityReport {
    /// The pose θ* (rad).
    pub theta: [f64; 3],
    /// Whether every eigenvalue of Φ_cl = Φ + Γ K lies inside the unit circle.
    pub stable: bool,
    /// The largest eigenvalue modulus |z| of Φ_cl.
    pub max_modulus: f64,
    /// The eigenvalue of largest modulus (of a complex pair, the one with Im ≥ 0).
    pub dominant: Complex<f64>,
    /// Its continuous-equivalent growth rate ln|z|/T_s (1/s): negative when stable.
    pub growth_rate: f64,
    /// Its continuous-equivalent frequency |arg z|/(2π T_s) (Hz).
    pub frequency_hz: f64,
    /// The open-loop cable modes (motors held), lower frequency first.
    pub cable_modes: [CableMode; 2],
    /// The least damped of [`StabilityReport::cable_modes`].
    pub cable_mode: CableMode,
    /// Static tensions T*_A, T*_B (N).
    pub tensions: [f64; 2],
    /// Gain margin: for a stable loop, the smallest factor k > 1 on K at which Φ + k Γ K reaches
    /// |z| = 1 (to 1e-4 relative; [`MAX_GAIN_FACTOR`] if none up to it); for an unstable loop, the
    /// largest factor k < 1 that makes it stable (the cut the gains need), 0 if none down to
    /// [`MIN_GAIN_FACTOR`]. Stable iff > 1.
    pub gain_margin: f64,
    /// Delay margin: the most whole control periods d of extra delay (u_k = K x_{k−d}) for which
    /// the loop stays stable at every delay up to d; `Some(MAX_DELAY_PERIODS)` means at least that
    /// many, `None` that the loop is unstable without extra delay.
    pub delay_margin: Option<usize>,
}

/// The worst pose of a set (largest |z|) and what was found over the set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorstPose {
    /// Index of the worst pose in the list (for a grid: i1 · n2 + i2).
    pub index: usize,
    /// Its report.
    pub report: StabilityReport,
    /// Poses analysed.
    pub poses: usize,
    /// Poses whose loop is unstable.
    pub unstable: usize,
}

/// The plant at a pose: cable geometry (the crane's own points, the sheave model's lengths and
/// gradients), links and payload.
struct Plant<'a> {
    crane: &'a CraneModel,
    sheave: SheaveModel,
    payload: f64,
    gravity: f64,
    ea: [f64; 2],
    damping: [f64; 2],
    ir: [f64; 2],
}

impl<'a> Plant<'a> {
    fn new(crane: &'a CraneModel, p: &LoopParams) -> Result<Self, StabilityError> {
        let radii = match p.pulley_radius {
            Some(r) => PulleyRadii::uniform(r),
            None => crane.pulley_radii(),
        };
        let sheave = SheaveModel::new(&crane.geometry, radii)
            .map_err(|e| StabilityError::Plant(e.to_string()))?;
        let c = &crane.cables;
        Ok(Plant {
            crane,
            sheave,
            payload: p.payload_kg,
            gravity: p.gravity,
            ea: [c[0].ea * p.ea_scale, c[1].ea * p.ea_scale],
            damping: [
                c[0].damping * p.damping_scale,
                c[1].damping * p.damping_scale,
            ],
            ir: [
                c[0].gear_ratio * c[0].spool_radius,
                c[1].gear_ratio * c[1].spool_radius,
            ],
        })
    }

    /// G (rows: cables A, B; columns: θ1, θ2) = ∂ℓ/∂θ, and the lengths ℓ_A, ℓ_B (m).
    fn cables(&self, t1: f64, t2: f64) -> (Matrix2<f64>, [f64; 2]) {
        let s = self.sheave.sheaves(t1, t2);
        (
            Matrix2::new(s.a.dl_dtheta1, 0.0, s.b.dl_dtheta1, s.b.dl_dtheta2),
            [s.a.length, s.b.length],
        )
    }

    /// Q_g (generalized gravity forces on θ1, θ2, N m) and M (kg m²) of arm, forearm and payload.
    fn joint_space(&self, t1: f64, t2: f64) -> (Vector2<f64>, Matrix2<f64>) {
        let frames = link_frames(&self.crane.geometry.points, &[0.0, t1, t2]);
        let axis = [frames[1].0 * Vec3::z(), frames[2].0 * Vec3::z()];
        let origin = [frames[1].1, frames[2].1];
        let down = Vec3::new(0.0, 0.0, self.gravity);
        let mut q = Vector2::zeros();
        let mut m = Matrix2::zeros();
        let mut add = |joints: usize, mass: f64, c: Vec3, inertia: Option<Matrix3<f64>>| {
            let jv = [
                axis[0].cross(&(c - origin[0])),
                axis[1].cross(&(c - origin[1])),
            ];
            for i in 0..joints {
                q[i] += jv[i].dot(&(down * mass));
                for j in 0..joints {
                    let rot = inertia.map_or(0.0, |w| axis[i].dot(&(w * axis[j])));
                    m[(i, j)] += mass * jv[i].dot(&jv[j]) + rot;
                }
            }
        };
        for b in 1..3 {
            let li = &self.crane.links[b];
            let (rot, o) = frames[b];
            add(b, li.mass, o + rot * li.com, Some(world_inertia(&rot, li)));
        }
        if self.payload > 0.0 {
            let (rot, o) = frames[2];
            add(
                2,
                self.payload,
                o + rot * self.crane.geometry.points.k,
                None,
            );
        }
        (q, m)
    }

    /// The net static generalized force Q_g(θ) − Gᵀ(θ) T with the tensions held at `t`.
    fn static_force(&self, t1: f64, t2: f64, t: &Vector2<f64>) -> Vector2<f64> {
        let (q, _) = self.joint_space(t1, t2);
        let (g, _) = self.cables(t1, t2);
        q - g.transpose() * t
    }
}

/// A link's inertia about its centre of mass in {G}: R R_in I R_inᵀ Rᵀ (URDF `<inertial>`).
fn world_inertia(rot: &Matrix3<f64>, li: &LinkInertia) -> Matrix3<f64> {
    let [xx, yy, zz, xy, xz, yz] = li.inertia;
    let local = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
    let r = rot * Rotation3::from_euler_angles(li.rpy[0], li.rpy[1], li.rpy[2]).matrix();
    r * local * r.transpose()
}

/// Linearize and sample the loop of `crane` flown by `law` with `params` at the pose `theta`
/// (module docs: A, B of the plant, K of Eq. 23–27 and the augmentation's states, Φ, Γ by the
/// exact zero-order hold).
pub fn linearize(
    crane: &CraneModel,
    law: &dyn Linearizable,
    params: &LoopParams,
    theta: [f64; 3],
) -> Result<Linearization, StabilityError> {
    params.validate()?;
    if !theta.iter().all(|x| x.is_finite()) {
        return Err(StabilityError::Pose(theta));
    }
    let plant = Plant::new(crane, params)?;
    let (t1, t2) = (theta[1], theta[2]);
    let (q, mass) = plant.joint_space(t1, t2);
    let (g, len) = plant.cables(t1, t2);
    // Gᵀ T* = Q_g; G is lower triangular (cable A does not span the elbow).
    let tensions = g
        .transpose()
        .try_inverse()
        .map(|gi| gi * q)
        .unwrap_or(Vector2::new(f64::NAN, f64::NAN));
    for c in Cable::ALL {
        let t = tensions[c.index()];
        if !(t > 0.0) {
            return Err(StabilityError::Slack {
                cable: c,
                theta1: t1,
                theta2: t2,
                tension: t,
            });
        }
    }
    // S = ∂/∂θ [Q_g − Gᵀ T*], central differences.
    let mut s = Matrix2::zeros();
    for j in 0..2 {
        let mut hi = [t1, t2];
        let mut lo = [t1, t2];
        hi[j] += FD_STEP;
        lo[j] -= FD_STEP;
        let d = (plant.static_force(hi[0], hi[1], &tensions)
            - plant.static_force(lo[0], lo[1], &tensions))
            / (2.0 * FD_STEP);
        s.set_column(j, &d);
    }
    let mut k_c = [0.0; 2];
    let mut d_c = [0.0; 2];
    let mut b_c = [0.0; 2];
    for c in 0..2 {
        let rest = len[c] * plant.ea[c] / (plant.ea[c] + tensions[c]);
        k_c[c] = plant.ea[c] / rest;
        d_c[c] = plant.damping[c] / rest;
        b_c[c] = (plant.ea[c] + tensions[c]) / rest;
    }
    let gt = g.transpose();
    let stiffness = gt * Matrix2::from_diagonal(&Vector2::from(k_c)) * g - s;
    let damping = gt * Matrix2::from_diagonal(&Vector2::from(d_c)) * g;
    let minv = mass
        .try_inverse()
        .ok_or_else(|| StabilityError::Plant("singular mass matrix".into()))?;
    let mut a = StateMatrix::zeros();
    // θ̇1, θ̇2 = v.
    a[(X_THETA1, X_RATE1)] = 1.0;
    a[(X_THETA1 + 1, X_RATE1 + 1)] = 1.0;
    // v̇ = M⁻¹ (−K_θ δθ − C δv + Gᵀ diag(b) δℓ0 − Gᵀ diag(d i r) δω).
    let from_theta = -(minv * stiffness);
    let from_rate = -(minv * damping);
    let minv_gt = minv * gt;
    // The coupling E of the motor speeds (ω0, ω_A, ω_B) into the other states.
    let mut e = InputMatrix::zeros();
    e[(X_THETA0, 0)] = crane.waist.gear_ratio;
    for i in 0..2 {
        for j in 0..2 {
            a[(X_RATE1 + i, X_THETA1 + j)] = from_theta[(i, j)];
            a[(X_RATE1 + i, X_RATE1 + j)] = from_rate[(i, j)];
            a[(X_RATE1 + i, X_REST_A + j)] = minv_gt[(i, j)] * b_c[j];
            e[(X_RATE1 + i, 1 + j)] = -minv_gt[(i, j)] * d_c[j] * plant.ir[j];
        }
        e[(X_REST_A + i, 1 + i)] = -plant.ir[i];
    }
    let tau = params.motor_tau;
    let mut b = InputMatrix::zeros();
    if tau > 0.0 {
        for i in 0..N_INPUT {
            a.set_column(X_OMEGA0 + i, &e.column(i));
            a[(X_OMEGA0 + i, X_OMEGA0 + i)] = -1.0 / tau;
            b[(X_OMEGA0 + i, i)] = 1.0 / tau;
        }
    } else {
        b = e;
    }
    let ts = params.period();
    let (mut phi, mut gamma) = zero_order_hold(&a, &b, ts);
    if !(tau > 0.0) {
        // Ideal motors: the ω entries record the speed held over the last period.
        for i in 0..N_INPUT {
            phi.row_mut(X_OMEGA0 + i).fill(0.0);
            gamma.row_mut(X_OMEGA0 + i).fill(0.0);
            gamma[(X_OMEGA0 + i, i)] = 1.0;
        }
    }
    let controller = law.paper_law();
    let k = law_gain(controller, theta);
    let law_states = law.sampled_augmentation(ts).map(|aug| {
        let jm = controller.motor_jacobian(&theta);
        let m = Matrix3::from_fn(|r, c| jm[r][c]);
        // The θ columns of the plant state: e = θ − θ* = C x.
        let mut sel = SMatrix::<f64, 3, N_STATE>::zeros();
        for j in 0..3 {
            sel[(j, X_THETA0 + j)] = 1.0;
        }
        let sel_d = DMatrix::from_column_slice(3, N_STATE, sel.as_slice());
        let m_d = DMatrix::from_column_slice(3, 3, m.as_slice());
        LawStates {
            g: &aug.g * sel_d,
            h: m_d * &aug.h,
            d: m * aug.d * sel,
            f: aug.f,
        }
    });
    Ok(Linearization {
        theta,
        ts,
        tensions: [tensions[0], tensions[1]],
        mass,
        stiffness,
        damping,
        a,
        b,
        phi,
        gamma,
        k,
        law_states,
    })
}

/// Φ = e^{A T}, Γ = ∫₀ᵀ e^{A s} ds B: the exact zero-order-hold discretization, from the exponential
/// of the augmented [A B; 0 0] T (nalgebra's scaling-and-squaring Padé approximant).
pub fn zero_order_hold(a: &StateMatrix, b: &InputMatrix, ts: f64) -> (StateMatrix, InputMatrix) {
    let mut z = SMatrix::<f64, { N_STATE + N_INPUT }, { N_STATE + N_INPUT }>::zeros();
    z.fixed_view_mut::<N_STATE, N_STATE>(0, 0)
        .copy_from(&(a * ts));
    z.fixed_view_mut::<N_STATE, N_INPUT>(0, N_STATE)
        .copy_from(&(b * ts));
    let ez = z.exp();
    (
        ez.fixed_view::<N_STATE, N_STATE>(0, 0).into_owned(),
        ez.fixed_view::<N_STATE, N_INPUT>(0, N_STATE).into_owned(),
    )
}

/// K = ∂ω_c/∂x of Eq. (23), (24), (27) at θ_d = θ, θ̇_d = 0: central differences of the
/// controller's command in θ0, θ1, θ2 (the law does not read the other states).
pub fn law_gain(controller: &Controller, theta: [f64; 3]) -> GainMatrix {
    let mut k = GainMatrix::zeros();
    for j in 0..3 {
        let mut hi = theta;
        let mut lo = theta;
        hi[j] += FD_STEP;
        lo[j] -= FD_STEP;
        let wh = controller.command(&hi, &theta, &[0.0; 3]).omega_c;
        let wl = controller.command(&lo, &theta, &[0.0; 3]).omega_c;
        for i in 0..N_INPUT {
            k[(i, X_THETA0 + j)] = (wh[i] - wl[i]) / (2.0 * FD_STEP);
        }
    }
    k
}

impl Linearization {
    /// Dimension of the sampled closed loop's state: the plant's 10, plus the augmentation's.
    pub fn closed_loop_dim(&self) -> usize {
        N_STATE + self.law_states.as_ref().map_or(0, |l| l.f.nrows())
    }

    /// The sampled closed loop with the law's command multiplied by `k`: Φ + k Γ K for the
    /// paper's law; with an augmentation's states z (`law_states`), on (x, z),
    ///
    /// ```text
    /// [ Φ + k Γ (K + D)   k Γ H ]
    /// [ G                 F     ]
    /// ```
    pub fn closed_loop(&self, k: f64) -> DMatrix<f64> {
        self.delayed_closed_loop_scaled(0, k)
    }

    /// The closed loop with `d` whole periods of extra delay on the law's command,
    /// u_k = (law output)_{k−d}, on the state (x_k, z_k, u_{k−1}, …, u_{k−d}) of dimension
    /// [`Linearization::closed_loop_dim`] + 3d.
    pub fn delayed_closed_loop(&self, d: usize) -> DMatrix<f64> {
        self.delayed_closed_loop_scaled(d, 1.0)
    }

    /// The closed loop with `d` periods of extra delay and the command multiplied by `k`.
    fn delayed_closed_loop_scaled(&self, d: usize, k: f64) -> DMatrix<f64> {
        let (n, m) = (N_STATE, N_INPUT);
        let nz = self.closed_loop_dim() - n;
        let dim = n + nz + m * d;
        let mut out = DMatrix::zeros(dim, dim);
        // The law's command from (x, z): (K + D) x + H z, times k.
        let mut kx = self.k;
        if let Some(l) = &self.law_states {
            kx += l.d;
        }
        let kx = kx * k;
        // Where the plant takes its command from: the law now, or the oldest slot of the delay line.
        if d == 0 {
            out.view_mut((0, 0), (n, n))
                .copy_from(&(self.phi + self.gamma * kx));
        } else {
            out.view_mut((0, 0), (n, n)).copy_from(&self.phi);
            out.view_mut((0, n + nz + m * (d - 1)), (n, m))
                .copy_from(&self.gamma);
            out.view_mut((n + nz, 0), (m, n)).copy_from(&kx);
            for slot in 1..d {
                for i in 0..m {
                    out[(n + nz + m * slot + i, n + nz + m * (slot - 1) + i)] = 1.0;
                }
            }
        }
        if let Some(l) = &self.law_states {
            let hz = &l.h * k;
            if d == 0 {
                let g_h = DMatrix::from_column_slice(n, m, self.gamma.as_slice()) * hz;
                out.view_mut((0, n), (n, nz)).copy_from(&g_h);
            } else {
                out.view_mut((n + nz, n), (m, nz)).copy_from(&hz);
            }
            out.view_mut((n, 0), (nz, n)).copy_from(&l.g);
            out.view_mut((n, n), (nz, nz)).copy_from(&l.f);
        }
        out
    }

    /// The open-loop modes of the arm on its cables (motors held): M φ̈ + C φ̇ + K_θ φ = 0 by modal
    /// decomposition (M = L Lᵀ, the eigenvectors of L⁻¹ K_θ L⁻ᵀ), lower frequency first.
    pub fn cable_modes(&self) -> [CableMode; 2] {
        let nan = CableMode {
            frequency_hz: f64::NAN,
            damping_ratio: f64::NAN,
        };
        let Some(chol) = self.mass.cholesky() else {
            return [nan; 2];
        };
        let l_inv = chol.l().try_inverse().unwrap_or(Matrix2::zeros());
        let ks = l_inv * self.stiffness * l_inv.transpose();
        let eig = (0.5 * (ks + ks.transpose())).symmetric_eigen();
        let mut modes = [nan; 2];
        let mut order = [0, 1];
        if eig.eigenvalues[1] < eig.eigenvalues[0] {
            order = [1, 0];
        }
        for (slot, &i) in order.iter().enumerate() {
            let w2 = eig.eigenvalues[i];
            let phi = l_inv.transpose() * eig.eigenvectors.column(i);
            if w2 > 0.0 {
                let w = w2.sqrt();
                modes[slot] = CableMode {
                    frequency_hz: w / std::f64::consts::TAU,
                    damping_ratio: phi.dot(&(self.damping * phi)) / (2.0 * w),
                };
            } else {
                modes[slot] = CableMode {
                    frequency_hz: 0.0,
                    damping_ratio: f64::NAN,
                };
            }
        }
        modes
    }
}

/// The eigenvalue of largest modulus of a real square matrix (balanced, then the real Schur form),
/// with Im ≥ 0 for a complex pair.
pub fn dominant_eigenvalue<D>(mut m: OMatrix<f64, D, D>) -> Result<Complex<f64>, StabilityError>
where
    D: Dim + DimSub<U1>,
    DefaultAllocator:
        Allocator<D, DimDiff<D, U1>> + Allocator<DimDiff<D, U1>> + Allocator<D, D> + Allocator<D>,
{
    let n = m.nrows();
    if !m.iter().all(|x| x.is_finite()) {
        return Err(StabilityError::Eigen(n));
    }
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut m);
    let schur =
        Schur::try_new(m, f64::EPSILON, SCHUR_ITERATIONS).ok_or(StabilityError::Eigen(n))?;
    let mut best = Complex::new(0.0, 0.0);
    let mut best_mod = -1.0;
    for z in schur.complex_eigenvalues().iter() {
        let r = z.norm();
        if r > best_mod || (r == best_mod && z.im > best.im) {
            best_mod = r;
            best = *z;
        }
    }
    if best.im < 0.0 {
        best = best.conj();
    }
    Ok(best)
}

/// The largest eigenvalue modulus of the closed loop with the law's command × k.
fn radius_at_gain(lin: &Linearization, k: f64) -> Result<f64, StabilityError> {
    Ok(dominant_eigenvalue(lin.closed_loop(k))?.norm())
}

/// The gain margin of the linearized loop `lin` ([`StabilityReport::gain_margin`]): from a stable
/// k = 1, doubling to the first unstable factor, then bisection; from an unstable k = 1, bisection
/// on [[`MIN_GAIN_FACTOR`], 1] for the largest stable factor (the stable set taken as an interval).
pub fn gain_margin(lin: &Linearization) -> Result<f64, StabilityError> {
    let stable = |k: f64| -> Result<bool, StabilityError> { Ok(radius_at_gain(lin, k)? < 1.0) };
    let (mut lo, mut hi);
    if stable(1.0)? {
        (lo, hi) = (1.0, 2.0);
        loop {
            if !stable(hi)? {
                break;
            }
            if hi >= MAX_GAIN_FACTOR {
                return Ok(MAX_GAIN_FACTOR);
            }
            lo = hi;
            hi *= 2.0;
        }
    } else {
        if !stable(MIN_GAIN_FACTOR)? {
            return Ok(0.0);
        }
        (lo, hi) = (MIN_GAIN_FACTOR, 1.0);
    }
    while hi - lo > GAIN_TOL * lo {
        let mid = 0.5 * (lo + hi);
        if stable(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}

/// The delay margin of the report.
fn delay_margin(lin: &Linearization) -> Result<Option<usize>, StabilityError> {
    if !(radius_at_gain(lin, 1.0)? < 1.0) {
        return Ok(None);
    }
    for d in 1..=MAX_DELAY_PERIODS {
        if !(dominant_eigenvalue(lin.delayed_closed_loop(d))?.norm() < 1.0) {
            return Ok(Some(d - 1));
        }
    }
    Ok(Some(MAX_DELAY_PERIODS))
}

/// The report of a linearized loop: eigenvalues, modes and margins.
pub fn report(lin: &Linearization) -> Result<StabilityReport, StabilityError> {
    let z = dominant_eigenvalue(lin.closed_loop(1.0))?;
    let r = z.norm();
    let modes = lin.cable_modes();
    let cable_mode = if modes[1].damping_ratio < modes[0].damping_ratio {
        modes[1]
    } else {
        modes[0]
    };
    Ok(StabilityReport {
        theta: lin.theta,
        stable: r < 1.0,
        max_modulus: r,
        dominant: z,
        growth_rate: r.ln() / lin.ts,
        frequency_hz: z.im.atan2(z.re).abs() / (std::f64::consts::TAU * lin.ts),
        cable_modes: modes,
        cable_mode,
        tensions: lin.tensions,
        gain_margin: gain_margin(lin)?,
        delay_margin: delay_margin(lin)?,
    })
}

/// The stability of the sampled closed loop of `crane` and `law` with `params` at the pose
/// `theta` (rad): [`linearize`] then [`report`].
pub fn analyse(
    crane: &CraneModel,
    law: &dyn Linearizable,
    params: &LoopParams,
    theta: [f64; 3],
) -> Result<StabilityReport, StabilityError> {
    report(&linearize(crane, law, params, theta)?)
}

/// The worst (largest |z|) of the poses `poses` (e.g. sampled along a trajectory by the caller); a
/// pose where a cable is slack or the model fails is an error naming it.
pub fn analyse_trajectory(
    crane: &CraneModel,
    law: &dyn Linearizable,
    params: &LoopParams,
    poses: &[[f64; 3]],
) -> Result<WorstPose, StabilityError> {
    let mut worst: Option<WorstPose> = None;
    let mut unstable = 0;
    for (i, theta) in poses.iter().enumerate() {
        let r = analyse(crane, law, params, *theta)?;
        unstable += usize::from(!r.stable);
        if worst.is_none_or(|w| r.max_modulus > w.report.max_modulus) {
            worst = Some(WorstPose {
                index: i,
                report: r,
                poses: 0,
                unstable: 0,
            });
        }
    }
    let mut w = worst.ok_or(StabilityError::NoPoses)?;
    w.poses = poses.len();
    w.unstable = unstable;
    Ok(w)
}

/// The worst pose of an `n1` × `n2` grid over Ω_s's (θ1, θ2) box (`crane.envelope`, bounds
/// included; one point is the box's centre) at θ0 = 0 (the waist decouples).
pub fn analyse_grid(
    crane: &CraneModel,
    law: &dyn Linearizable,
    params: &LoopParams,
    n1: usize,
    n2: usize,
) -> Result<WorstPose, StabilityError> {
    if n1 == 0 || n2 == 0 {
        return Err(StabilityError::NoPoses);
    }
    let env = &crane.envelope;
    let at = |j: usize, i: usize, n: usize| {
        let (lo, hi) = (env.theta_min[j], env.theta_max[j]);
        if n == 1 {
            0.5 * (lo + hi)
        } else {
            lo + (hi - lo) * i as f64 / (n - 1) as f64
        }
    };
    let mut worst: Option<WorstPose> = None;
    let mut unstable = 0;
    for i1 in 0..n1 {
        for i2 in 0..n2 {
            let theta = [0.0, at(1, i1, n1), at(2, i2, n2)];
            let r = analyse(crane, law, params, theta)?;
            unstable += usize::from(!r.stable);
            if worst.is_none_or(|w| r.max_modulus > w.report.max_modulus) {
                worst = Some(WorstPose {
                    index: i1 * n2 + i2,
                    report: r,
                    poses: 0,
                    unstable: 0,
                });
            }
        }
    }
    let mut w = worst.ok_or(StabilityError::NoPoses)?;
    w.poses = n1 * n2;
    w.unstable = unstable;
    Ok(w)
}
