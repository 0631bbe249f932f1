//! Joint-space quantities of the twin at the current pose: generalized gravity, the mass matrix, the
//! static tensions, and the linearly implicit cable tensions of the coming step.

use super::direct::{joint_space, JointSpace};
use super::{TwinData, TwinModel};
use nalgebra::{Matrix3, Vector3};

/// Generalized gravity forces Q_j = Σ_{b ≥ j} (a_j × (c_b − o_j)) · m_b g (N m), [`joint_space`].
pub fn gravity_torques(m: &TwinModel, d: &TwinData) -> [f64; 3] {
    joint_space(m, d).gravity.into()
}

/// Joint-space mass matrix M(θ) = Σ_b m_b J_vᵀ J_v + J_ωᵀ I_b J_ω of kingpost, arm and forearm
/// (payload included) at the current pose (kg m²), [`joint_space`].
pub fn mass_matrix(m: &TwinModel, d: &TwinData) -> Matrix3<f64> {
    joint_space(m, d).mass
}

/// Tensions (N) that balance gravity at the current pose with the current cable paths:
/// Σ_c T_c ∂ℓ_c/∂θ_j = Q_j (j = shoulder, elbow), Q the generalized gravity force.
pub fn static_tensions(m: &TwinModel, d: &TwinData) -> [f64; 2] {
    let q = gravity_torques(m, d);
    let ga = d.cables[0].grad;
    let gb = d.cables[1].grad;
    // Cable A does not span the elbow (ga[2] = 0): solve the triangular system.
    let t_b = q[2] / gb[2];
    let t_a = (q[1] - t_b * gb[1]) / ga[1];
    [t_a, t_b]
}

/// Cable tensions for the coming step, linearly implicit in the end-of-step joint velocity v⁺:
/// T_c = EA/ℓ0 (s_c + α dt ṡ_c⁺) + c/ℓ0 ṡ_c⁺, ṡ_c⁺ = ∇ℓ_c·v⁺ + ω i r, with
/// v⁺ = v + dt M⁻¹(Q_g − Σ T_e ∇ℓ_e), a 2×2 solve over the taut cables (Coriolis and waist-servo terms
/// are left explicit). The damper is always implicit; the spring is explicit (α = 0, the
/// semi-implicit Euler step of the rest of the dynamics) whenever that is stable, which an implicit
/// damper makes it for dt ≤ 2c/EA, and implicit in part beyond ([`CableSpec::spring_implicitness`]).
pub(crate) fn implicit_tensions(
    m: &TwinModel,
    d: &TwinData,
    js: &JointSpace,
    omega: &[f64; 3],
) -> [f64; 2] {
    let dt = m.dt;
    let v = Vector3::from(d.state.theta_dot);
    let g = [0, 1].map(|c| Vector3::from(d.cables[c].grad));
    let mut t0 = [0.0; 2];
    let mut beta = [0.0; 2];
    let mut active = [false; 2];
    for c in 0..2 {
        let rig = &m.cables[c];
        if d.cables[c].cut {
            continue;
        }
        let l0 = d.state.rest_length[c];
        let k = rig.ea / l0;
        let dm = rig.damping / l0;
        // The spring's stretch at s + α dt ṡ⁺ (α of `CableSpec::spring_implicitness`), predicted
        // here with v⁺ = v: s + α dt (∇ℓ·v + ω i r) (Eq. 13 pays out ω i r).
        let rate = g[c].dot(&v);
        let alpha = rig.spring_implicitness;
        let s_pred = d.state.paths[c].length - l0 + alpha * dt * (rate + omega[1 + c] * rig.ir);
        if s_pred > 0.0 {
            active[c] = true;
            // The damper acts on the strain rate (ℓ̇ − ℓ̇0)/ℓ0, ℓ̇0 = −ω i r (Eq. 13).
            t0[c] = k * s_pred + dm * (rate + omega[1 + c] * rig.ir);
            beta[c] = alpha * k * dt + dm;
        }
    }
    let Some(minv) = js.mass.try_inverse() else {
        return [t0[0].max(0.0), t0[1].max(0.0)];
    };
    let q = js.gravity;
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
    let would_be = |c: usize, t_other: f64| t0[c] + dt * beta[c] * (a[c] - w[c][1 - c] * t_other);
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
