//! The crane's joint-space dynamics: the links' mass properties (`LinkMasses`, a payload point
//! mass added by `with_payload`) and, at a pose and rates, the mass matrix M(θ), the Coriolis,
//! centrifugal and gyroscopic forces h(θ, θ̇) and the generalized gravity forces Q_g
//! (`JointSpace`, `joint_space`), shared by the implicit cable tensions and the direct step.
//!
//! Nothing here allocates: every quantity is a fixed-size nalgebra matrix.

use super::kinematics::LinkFrames;
use nalgebra::{Matrix3, Point3, Vector3};

/// Mass properties of kingpost, arm and forearm, the payload at K included in the forearm's: the
/// model's, for the payload hanging now ([`super::TwinModel::link_masses`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LinkMasses {
    /// Masses (kg).
    pub mass: [f64; 3],
    /// Centres of mass in the bodies' own frames (m).
    pub com_local: [Point3<f64>; 3],
    /// Inertias about the centres of mass in the bodies' frames (kg m²).
    pub inertia_local: [Matrix3<f64>; 3],
}

/// The joint-space quantities of the current state, computed once per step (`joint_space`) and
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
    /// M(θ)⁻¹, shared by the implicit tensions and the direct step (`None` if M is singular, which
    /// a checked model cannot give).
    pub mass_inverse: Option<Matrix3<f64>>,
}

/// The bodies' motion at a pose and rates θ̇ with θ̈ = 0: their angular velocities, the bias parts
/// of their angular and centre-of-mass accelerations (what θ̇ alone gives), the joint axes' rates,
/// and the centres of mass in {G}. Shared by [`joint_space`] and the structure loads
/// ([`super::loads`]), which add the θ̈ terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BodyMotion {
    /// ω_b = Σ_{j≤b} a_j θ̇_j (rad/s).
    pub omega: [Vector3<f64>; 3],
    /// ȧ_j = ω_{j−1} × a_j (1/s).
    pub axis_rate: [Vector3<f64>; 3],
    /// α_b at θ̈ = 0: Σ_{j≤b} ȧ_j θ̇_j (rad/s²).
    pub alpha: [Vector3<f64>; 3],
    /// a_c,b at θ̈ = 0 (m/s²).
    pub com_acc: [Vector3<f64>; 3],
    /// c_b in {G} (m).
    pub coms: [Vector3<f64>; 3],
}

/// [`BodyMotion`] of the bodies `links` at the pose of `frames` and the rates θ̇ = `theta_dot`.
pub(crate) fn body_motion(
    links: &LinkMasses,
    frames: &LinkFrames,
    theta_dot: &[f64; 3],
) -> BodyMotion {
    let v = *theta_dot;
    let axes = frames.axis;
    let origins = frames.origin;
    // Angular velocities ω_b = Σ_{j≤b} a_j θ̇_j, and the axes' rates ȧ_j = ω_{j−1} × a_j.
    let mut omega = [Vector3::zeros(); 3];
    let mut axis_rate = [Vector3::zeros(); 3];
    let mut w = Vector3::zeros();
    for j in 0..3 {
        axis_rate[j] = w.cross(&axes[j]);
        w += axes[j] * v[j];
        omega[j] = w;
    }
    // Bias accelerations at θ̈ = 0, forward along the chain: α_b = α_{b−1} + ȧ_b θ̇_b, and a point p of
    // body b accelerates at a_p = a_{o_b} + α_b × (p − o_b) + ω_b × (ω_b × (p − o_b)), the joint
    // origin o_b being a point of both b − 1 and b (o_0 fixed).
    let coms = [0, 1, 2].map(|b| frames.point(b, &links.com_local[b]));
    let mut alpha = [Vector3::zeros(); 3];
    let mut com_acc = [Vector3::zeros(); 3];
    let mut origin_acc = Vector3::zeros();
    let mut angular = Vector3::zeros();
    for b in 0..3 {
        angular += axis_rate[b] * v[b];
        alpha[b] = angular;
        let r = coms[b] - origins[b];
        com_acc[b] = origin_acc + angular.cross(&r) + omega[b].cross(&omega[b].cross(&r));
        if b < 2 {
            let r = origins[b + 1] - origins[b];
            origin_acc += angular.cross(&r) + omega[b].cross(&omega[b].cross(&r));
        }
    }
    BodyMotion {
        omega,
        axis_rate,
        alpha,
        com_acc,
        coms,
    }
}

/// R I Rᵀ of body `b` of `links` at the pose of `frames`: its inertia about its centre of mass in
/// {G}.
pub(crate) fn body_world_inertia(
    links: &LinkMasses,
    frames: &LinkFrames,
    b: usize,
) -> Matrix3<f64> {
    world_inertia(&frames.rot[b], &links.inertia_local[b])
}

/// M(θ), Q_g and h(θ, θ̇) in one pass over kingpost, arm and forearm of mass properties `links`,
/// at the pose of `frames` and the rates θ̇ = `theta_dot`, gravity `gravity` (m/s²) along +z of
/// {G}: joint axes a_j and origins o_j, centres of mass c_b and world inertias I_b shared by the three.
pub(crate) fn joint_space(
    gravity: f64,
    links: &LinkMasses,
    frames: &LinkFrames,
    theta_dot: &[f64; 3],
) -> JointSpace {
    let g = Vector3::new(0.0, 0.0, gravity);
    let axes = frames.axis;
    let origins = frames.origin;
    let BodyMotion {
        omega,
        alpha,
        com_acc,
        coms,
        ..
    } = body_motion(links, frames, theta_dot);
    let mut js = JointSpace {
        mass: Matrix3::zeros(),
        gravity: Vector3::zeros(),
        bias: Vector3::zeros(),
        mass_inverse: None,
    };
    // The angular part of M_ij is Σ_{b ≥ max(i,j)} a_iᵀ I_b a_j = a_iᵀ (Σ_{b ≥ j} I_b) a_j for i ≤ j:
    // the bodies' world inertias are summed from the forearm down (`composite`), and
    // `composite_axis[j]` = (Σ_{b ≥ j} I_b) a_j. (Ranges are half-open so that the loops unroll.)
    let mut composite = Matrix3::zeros();
    let mut composite_axis = [Vector3::zeros(); 3];
    for b in (0..3).rev() {
        let c = coms[b];
        let r = &frames.rot[b];
        let inertia = world_inertia(r, &links.inertia_local[b]);
        // Linear Jacobian columns a_j × (c_b − o_j) for the joints that move body b.
        let mut jv = [Vector3::zeros(); 3];
        for j in 0..b + 1 {
            jv[j] = axes[j].cross(&(c - origins[j]));
        }
        let force = com_acc[b] * links.mass[b];
        let torque = inertia * alpha[b] + omega[b].cross(&(inertia * omega[b]));
        let weight = g * links.mass[b];
        for i in 0..b + 1 {
            js.gravity[i] += jv[i].dot(&weight);
            js.bias[i] += jv[i].dot(&force) + axes[i].dot(&torque);
            for j in 0..i + 1 {
                let mij = links.mass[b] * jv[i].dot(&jv[j]);
                js.mass[(i, j)] += mij;
                if i != j {
                    js.mass[(j, i)] += mij;
                }
            }
        }
        composite += inertia;
        composite_axis[b] = composite * axes[b];
    }
    for j in 0..3 {
        for i in 0..j + 1 {
            let mij = axes[i].dot(&composite_axis[j]);
            js.mass[(i, j)] += mij;
            if i != j {
                js.mass[(j, i)] += mij;
            }
        }
    }
    js.mass_inverse = js.mass.try_inverse();
    js
}

/// R I Rᵀ for a symmetric I: the body inertia I in the world frame of rotation R, its six distinct
/// entries each a row of R I dotted with a row of R.
#[inline(always)]
fn world_inertia(r: &Matrix3<f64>, inertia: &Matrix3<f64>) -> Matrix3<f64> {
    let ri = r * inertia;
    let e = |i: usize, j: usize| ri.row(i).dot(&r.row(j));
    let (xx, yy, zz, xy, xz, yz) = (e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(0, 2), e(1, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// A body of mass `m`, centre of mass `com` and inertia `inertia` (about `com`) with a point mass
/// `mp` at `k` added: the combined mass, centre of mass and inertia about it (parallel axes).
pub(crate) fn with_payload(
    m: f64,
    com: &Vector3<f64>,
    inertia: &Matrix3<f64>,
    k: &Vector3<f64>,
    mp: f64,
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let c = (com * m + k * mp) / (m + mp);
    let i = inertia + shift(m, &(com - c)) + shift(mp, &(k - c));
    (m + mp, c, i)
}

/// Parallel-axis term m (|d|² 1 − d dᵀ).
fn shift(m: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
}
