//! The direct multibody step: the crane's three revolute joints advanced in joint space by the
//! semi-implicit Euler step of Rapier's multibody solver, without Rapier's pipeline (islands, broad
//! and narrow phase, solver set-up, constraint assembly), for the steps in which nothing but the
//! joint dynamics, the cables, the waist servo and the waist bearing can act (no joint limit within
//! reach: [`super::stages::multibody`] hands those steps to Rapier).
//!
//! The step, as Rapier's multibody solver takes it:
//! 1. A = M(θ) + dt·diag(b) (b the joints' viscous damping, implicit), and the free velocity
//!    v_f = v + dt A⁻¹ (Q_g − Σ_c T_c ∇ℓ_c − h(θ, θ̇) − b∘v), h the Coriolis, centrifugal and
//!    gyroscopic forces (Rapier treats h semi-implicitly; here it is explicit, a difference of
//!    O(dt² ‖∂h/∂θ̇‖ ‖θ̈‖) per step, `direct_and_rapier_pipelines_agree_step_by_step`);
//! 2. the waist servo, Rapier's force-based velocity motor: the impulse λ = (v_f0 − θ̇0*) /
//!    (w0 + 1/(dt G)), w = A⁻¹ e0, clamped to the effort limit ±τ_max dt; v ← v_f − λ w;
//! 3. the waist bearing's Coulomb friction, Rapier's soft friction constraint: λ = v0 / (w0 (1 + cfm)),
//!    clamped to ±τ_c dt; v ← v − λ w (one sweep, in Rapier's order);
//! 4. θ⁺ = θ + dt v⁺ (as Rapier integrates a revolute coordinate) and the links' poses from θ⁺
//!    ([`link_poses`], Rapier's revolute-joint kinematics); Rapier's own multibody is brought up to
//!    date only when something needs it ([`super::stages::sync_bodies`]).
//!
//! Nothing here allocates: every quantity is a fixed-size nalgebra matrix.

use super::model::WAIST_SERVO_GAIN;
use super::{TwinData, TwinModel};
use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};

/// The joint-space quantities of the current state, computed once per step ([`joint_space`]) and
/// used by the implicit cable tensions and by the direct multibody step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpace {
    /// Joint-space mass matrix M(θ) = Σ_b m_b J_vᵀ J_v + J_ωᵀ I_b J_ω (kg m²), payload included.
    pub mass: Matrix3<f64>,
    /// Generalized gravity forces Q_g,j = Σ_{b ≥ j} (a_j × (c_b − o_j)) · m_b g (N m).
    pub gravity: Vector3<f64>,
    /// Coriolis, centrifugal and gyroscopic generalized forces h(θ, θ̇) (N m): what the links'
    /// inertia needs at θ̈ = 0 (recursive Newton–Euler on the three revolute links).
    pub bias: Vector3<f64>,
}

/// M(θ), Q_g and h(θ, θ̇) of the current state in one pass over kingpost, arm and forearm: joint
/// axes a_j and origins o_j, centres of mass c_b and world inertias I_b shared by the three.
pub fn joint_space(m: &TwinModel, d: &TwinData) -> JointSpace {
    let v = d.state.theta_dot;
    let g = Vector3::new(0.0, 0.0, m.opts.gravity);
    let axes = [0, 1, 2].map(|j| d.poses[j].rotation * Vector3::z());
    let origins = [0, 1, 2].map(|j| d.poses[j].translation.vector);
    // Angular velocities ω_b = Σ_{j≤b} a_j θ̇_j, and the axes' rates ȧ_j = ω_{j−1} × a_j.
    let mut omega = [Vector3::zeros(); 3];
    let mut axis_rate = [Vector3::zeros(); 3];
    let mut w = Vector3::zeros();
    for j in 0..3 {
        axis_rate[j] = w.cross(&axes[j]);
        w += axes[j] * v[j];
        omega[j] = w;
    }
    // The joint origins' velocities: o_j moves with body j − 1 (o_0 is fixed).
    let mut origin_velocity = [Vector3::zeros(); 3];
    for j in 1..3 {
        for k in 0..j {
            origin_velocity[j] += axes[k].cross(&(origins[j] - origins[k])) * v[k];
        }
    }
    let mut js = JointSpace {
        mass: Matrix3::zeros(),
        gravity: Vector3::zeros(),
        bias: Vector3::zeros(),
    };
    for b in 0..3 {
        let c = (d.poses[b] * m.com_local[b]).coords;
        let r = d.poses[b].rotation.to_rotation_matrix();
        let inertia = r.matrix() * m.inertia_local[b] * r.matrix().transpose();
        // Linear Jacobian columns a_j × (c_b − o_j), and I_b a_j, for the joints that move body b.
        let mut jv = [Vector3::zeros(); 3];
        let mut ia = [Vector3::zeros(); 3];
        let mut cdot = Vector3::zeros();
        for j in 0..=b {
            jv[j] = axes[j].cross(&(c - origins[j]));
            ia[j] = inertia * axes[j];
            cdot += jv[j] * v[j];
        }
        // Bias accelerations at θ̈ = 0: angular Σ θ̇_j ȧ_j, linear d/dt of Σ θ̇_j a_j × (c_b − o_j).
        let mut alpha = Vector3::zeros();
        let mut acc = Vector3::zeros();
        for j in 0..=b {
            alpha += axis_rate[j] * v[j];
            acc += (axis_rate[j].cross(&(c - origins[j]))
                + axes[j].cross(&(cdot - origin_velocity[j])))
                * v[j];
        }
        let force = acc * m.mass[b];
        let torque = inertia * alpha + omega[b].cross(&(inertia * omega[b]));
        let weight = g * m.mass[b];
        for i in 0..=b {
            js.gravity[i] += jv[i].dot(&weight);
            js.bias[i] += jv[i].dot(&force) + axes[i].dot(&torque);
            for j in 0..=i {
                let mij = m.mass[b] * jv[i].dot(&jv[j]) + axes[i].dot(&ia[j]);
                js.mass[(i, j)] += mij;
                if i != j {
                    js.mass[(j, i)] += mij;
                }
            }
        }
    }
    js
}

/// The end-of-step joint velocities v⁺ of the direct step (items 1–3 of the module docs), with the
/// cables pulling at `tension` (N) and the waist servo's target rate `waist_rate` (rad/s).
pub fn end_velocity(
    m: &TwinModel,
    d: &TwinData,
    js: &JointSpace,
    tension: &[f64; 2],
    waist_rate: f64,
) -> Vector3<f64> {
    let dt = m.dt;
    let v = Vector3::from(d.state.theta_dot);
    let (coulomb, viscous) = m
        .opts
        .waist_friction
        .map_or((0.0, 0.0), |f| (f.coulomb, f.viscous));
    let damping = Vector3::new(viscous, 0.0, 0.0);
    let mut a = js.mass;
    a[(0, 0)] += dt * damping[0];
    let mut force = js.gravity - js.bias - damping.component_mul(&v);
    for (c, t) in tension.iter().enumerate() {
        if *t > 0.0 {
            force -= Vector3::from(d.cables[c].grad) * *t;
        }
    }
    let Some(chol) = a.cholesky() else {
        // A non-positive-definite mass matrix cannot come from a checked model; keep the state
        // finite-checkable by the sensors stage instead of dividing by zero here.
        return Vector3::repeat(f64::NAN);
    };
    let mut vp = v + chol.solve(&force) * dt;
    let w = chol.solve(&Vector3::x());
    let lhs = w[0];
    // Waist servo (Rapier's force-based motor: cfm = 1/(dt G), impulse bounded by the effort limit)
    // and waist bearing (Rapier's soft Coulomb friction on θ̇0), projected Gauss–Seidel on the
    // accumulated impulses as Rapier's solver sweeps them, for `WAIST_SWEEPS` sweeps.
    let motor_cfm = 1.0 / (dt * WAIST_SERVO_GAIN);
    let motor_bound = m.waist_effort * dt;
    let friction_cfm = lhs * m.friction_cfm;
    let friction_bound = coulomb * dt;
    let (mut lm, mut lf) = (0.0, 0.0);
    for _ in 0..m.waist_sweeps {
        let total = (lm + (vp[0] - waist_rate - motor_cfm * lm) / (lhs + motor_cfm))
            .clamp(-motor_bound, motor_bound);
        vp -= w * (total - lm);
        lm = total;
        if coulomb > 0.0 {
            let total = (lf + (vp[0] - friction_cfm * lf) / (lhs + friction_cfm))
                .clamp(-friction_bound, friction_bound);
            vp -= w * (total - lf);
            lf = total;
        }
    }
    vp
}

/// Poses in {G} of kingpost, arm and forearm at joint angles θ: parent · f1 · R_x(θ_k) · f2⁻¹ per
/// joint, from the fixed base at the origin, as Rapier's multibody forward kinematics computes them.
pub fn link_poses(m: &TwinModel, theta: &[f64; 3]) -> [Isometry3<f64>; 3] {
    let mut parent = Isometry3::identity();
    let mut poses = [Isometry3::identity(); 3];
    for k in 0..3 {
        let (f1, f2_inv) = &m.joint_frames[k];
        let joint = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), theta[k]);
        parent = parent * f1 * joint * f2_inv;
        poses[k] = parent;
    }
    poses
}
