//! The cables' forces on the twin at the current pose: the force nodes of each cable's path on the
//! bodies (`for_each_node`, [`TwinData::cable_forces`]), and in joint space the generalized
//! gravity, the mass matrix, the static tensions and the linearly implicit cable tensions of the
//! coming step.

use super::data::TwinData;
use super::dynamics::{self, JointSpace};
use super::loads::{StepStart, StructureLoads};
use super::model::{CableRig, TwinModel};
use super::{AppliedForce, MAX_NODES};
use crate::motor::MotorStep;
use lsms_control::Cable;
use nalgebra::{Matrix3, Vector3};

impl TwinData {
    /// The forces `cable` of the crane `m` exerts on the bodies in the current state (they sum to
    /// zero): its path's force nodes (per unit tension) times its tension, formed when asked for.
    pub fn cable_forces(
        &self,
        m: &TwinModel,
        cable: Cable,
    ) -> impl ExactSizeIterator<Item = AppliedForce> {
        let c = cable.index();
        let t = self.state.tension[c];
        let mut nodes = [AppliedForce::ZERO; MAX_NODES];
        let mut n = 0;
        for_each_node(&m.cables[c], self, c, |body, point, force| {
            nodes[n] = AppliedForce {
                body,
                point: *point,
                force: force * t,
            };
            n += 1;
        });
        nodes.into_iter().take(n)
    }
}

/// Calls `f(body, point, w)` for each force node of cable `c`'s current path: the force `w` per unit
/// tension that the cable exerts on `body` at `point` in {G}, at the spool exit (along the first
/// span), at each wrapped pulley's entry and exit tangent points (−u_in, u_out) and at the
/// attachment (back along the last span).
#[inline]
pub(crate) fn for_each_node(
    rig: &CableRig,
    d: &TwinData,
    c: usize,
    mut f: impl FnMut(usize, &Vector3<f64>, Vector3<f64>),
) {
    let (path, [start, end]) = (&d.state.paths[c], &d.cables[c].anchors);
    f(0, start, path.u_start);
    for k in 0..rig.n {
        let pc = &path.pulleys[k];
        if pc.in_contact {
            let b = rig.pulley_body[k];
            f(b, &pc.entry, -pc.u_in);
            f(b, &pc.exit, pc.u_out);
        }
    }
    f(rig.end_body, end, path.u_end);
}

/// M(θ), Q_g and h(θ, θ̇) of the current state of `d` (the crane's [`dynamics`]).
pub fn joint_space(m: &TwinModel, d: &TwinData) -> JointSpace {
    dynamics::joint_space(
        m.opts.gravity,
        &m.link_masses(d.payload_kg),
        &d.frames,
        &d.state.theta_dot,
    )
}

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

/// Safety factor of the damper weight of [`implicit_tensions`]: the stiffest cable mode is kept at
/// half its stability limit.
const DAMPER_MARGIN: f64 = 0.5;

/// Cable tensions for the coming step, linearly implicit in the end-of-step joint velocity v⁺:
/// T_c = EA/ℓ0 (s_c + α dt ṡ_c⁺) + c/ℓ0 (w ṡ_c⁺ + (1 − w) ṡ_c⁻), with the stretch rates of this step,
/// ṡ_c⁺ = ∇ℓ_c·v⁺ + ω̄ i r, and of the step before, ṡ_c⁻ = ∇ℓ_c·v + ω̄⁻ i r (Eq. 13 pays out ω i r;
/// ω̄, ω̄⁻ the steps' mean motor speeds), and v⁺ = v + dt M⁻¹(Q_g − Σ T_e ∇ℓ_e), a 2×2 solve over the
/// taut cables (Coriolis and waist-servo terms are left explicit).
///
/// The joint velocities of a semi-implicit Euler step are those of the half steps (leapfrog), so the
/// damper at the step's start is the mean of the two half steps' rates, w = ½: second order. The
/// weight w rises toward 1 (the implicit damper, first order) only where the stiffest cable mode,
/// λ the largest eigenvalue of K^½ G M⁻¹ Gᵀ K^½ (K = diag EA/ℓ0), needs it to stay within
/// [`DAMPER_MARGIN`] of its stability limit dt² λ < 4 + 2 (2w − 1) (c/EA) dt λ; a light, stiff mode
/// gets w = 1, which is stable for dt ≤ 2c/EA. The spring is explicit (α = 0) there and implicit in
/// part beyond, with w = 1 ([`CableRig::spring_implicitness`]).
pub(crate) fn implicit_tensions(
    m: &TwinModel,
    d: &TwinData,
    js: &JointSpace,
    speeds: &MotorStep,
) -> [f64; 2] {
    let dt = m.dt;
    let v = Vector3::from(d.state.theta_dot);
    let g = [0, 1].map(|c| Vector3::from(d.cables[c].grad));
    let mut k = [0.0; 2];
    let mut dm = [0.0; 2];
    let mut s_pred = [0.0; 2];
    let mut active = [false; 2];
    let mut implicit_spring = false;
    for c in 0..2 {
        let rig = &m.cables[c];
        if d.cables[c].cut {
            continue;
        }
        let l0 = d.state.rest_length[c];
        let per_length = 1.0 / l0;
        k[c] = rig.ea * per_length;
        dm[c] = rig.damping * per_length;
        // The spring's stretch at s + α dt ṡ⁺ (α of `CableRig::spring_implicitness`), predicted
        // here with v⁺ = v.
        let alpha = rig.spring_implicitness;
        s_pred[c] = d.state.paths[c].length - l0
            + alpha * dt * (g[c].dot(&v) + speeds.mean[1 + c] * rig.ir);
        if s_pred[c] > 0.0 {
            active[c] = true;
            implicit_spring |= alpha > 0.0;
        }
    }
    let Some(minv) = js.mass_inverse else {
        let t = [0, 1].map(|c| {
            if active[c] {
                (k[c] * s_pred[c]).max(0.0)
            } else {
                0.0
            }
        });
        return t;
    };
    let q = js.gravity + d.hook_load.generalized;
    let mg = [minv * g[0], minv * g[1]];
    let a = [g[0].dot(&(minv * q)), g[1].dot(&(minv * q))];
    let w = [
        [g[0].dot(&mg[0]), g[0].dot(&mg[1])],
        [g[1].dot(&mg[0]), g[1].dot(&mg[1])],
    ];
    let weight = if implicit_spring {
        1.0
    } else {
        let (lambda, tau) = stiffest_mode(m, &k, &w, &active);
        damper_weight(dt, lambda, tau)
    };
    let mut t0 = [0.0; 2];
    let mut beta = [0.0; 2];
    for c in 0..2 {
        if active[c] {
            let rig = &m.cables[c];
            let spool = weight * speeds.mean[1 + c] + (1.0 - weight) * speeds.previous_mean[1 + c];
            t0[c] = k[c] * s_pred[c] + dm[c] * (g[c].dot(&v) + spool * rig.ir);
            beta[c] = rig.spring_implicitness * k[c] * dt + weight * dm[c];
        }
    }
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
        let per_det = 1.0 / (a00 * a11 - a01 * a10);
        let t = [
            (b0 * a11 - a01 * b1) * per_det,
            (a00 * b1 - a10 * b0) * per_det,
        ];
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

/// λ, the largest eigenvalue of K^½ G M⁻¹ Gᵀ K^½ over the taut cables (`w` = G M⁻¹ Gᵀ, K = diag
/// `k`), and τ = c/EA, the smallest of theirs: the stiffest cable mode of [`damper_weight`].
fn stiffest_mode(m: &TwinModel, k: &[f64; 2], w: &[[f64; 2]; 2], active: &[bool; 2]) -> (f64, f64) {
    // √(k_i k_i) = k_i (a correctly rounded square root of a rounded square returns the number).
    let s = |i: usize, j: usize| match (active[i] && active[j], i == j) {
        (false, _) => 0.0,
        (true, true) => k[i] * w[i][i],
        (true, false) => (k[i] * k[j]).sqrt() * w[i][j],
    };
    let (s00, s01, s11) = (s(0, 0), s(0, 1), s(1, 1));
    let lambda = 0.5 * (s00 + s11) + (0.25 * (s00 - s11).powi(2) + s01 * s01).sqrt();
    let tau = (0..2)
        .filter(|&c| active[c])
        .map(|c| m.cables[c].tau)
        .fold(f64::INFINITY, f64::min);
    (lambda, tau)
}

/// The damper weight w of [`implicit_tensions`] for a cable mode of stiffness per unit mass λ (s⁻²)
/// and damping-to-stiffness ratio τ (s): ½, unless the mode needs more to stay within
/// [`DAMPER_MARGIN`] of its stability limit dt² λ < 4 + 2 (2w − 1) τ dt λ; at most 1 (stable for
/// every λ when dt ≤ 2τ).
fn damper_weight(dt: f64, lambda: f64, tau: f64) -> f64 {
    if !(lambda > 0.0) || !(tau > 0.0) || !tau.is_finite() {
        return 1.0;
    }
    let need = 0.5 + (dt * dt * lambda / DAMPER_MARGIN - 4.0) / (4.0 * tau * dt * lambda);
    if need.is_finite() {
        need.clamp(0.5, 1.0)
    } else {
        1.0
    }
}

/// The external forces on each body at the data's current state with cable tensions `tension`
/// (N): weights, cable nodes, the sling at K.
pub(crate) fn external_wrenches(
    m: &TwinModel,
    d: &TwinData,
    tension: &[f64; 2],
) -> [(Vector3<f64>, Vector3<f64>); 3] {
    let g = Vector3::new(0.0, 0.0, m.opts.gravity);
    let mut ext = [(Vector3::zeros(), Vector3::zeros()); 3];
    let links = m.link_masses(d.payload_kg);
    for (b, e) in ext.iter_mut().enumerate() {
        let w = g * links.mass[b];
        let c = d.frames.point(b, &links.com_local[b]);
        *e = (w, c.cross(&w));
    }
    for c in 0..2 {
        if tension[c] <= 0.0 || d.cables[c].cut {
            continue;
        }
        for_each_node(&m.cables[c], d, c, |body, point, u| {
            let f = u * tension[c];
            ext[body].0 += f;
            ext[body].1 += point.cross(&f);
        });
    }
    if d.hook.is_some() {
        let f = d.hook_load.force_on_k;
        let k = d.frames.point(2, &m.payload_local);
        ext[2].0 += f;
        ext[2].1 += k.cross(&f);
    }
    ext
}

/// The start of the coming step, for its loads ([`super::loads`]; after the cable forces).
pub(crate) fn step_start(m: &TwinModel, d: &TwinData) -> StepStart {
    StepStart {
        frames: d.frames,
        links: m.link_masses(d.payload_kg).into_owned(),
        theta_dot: d.state.theta_dot,
        external: external_wrenches(m, d, &d.state.applied_tension),
    }
}

/// The loads of the data's current state at rest-accelerations θ̈ = `theta_ddot`, with the cables
/// at their current tensions: for a held crane (θ̇ = θ̈ = 0, the statics) or a check.
pub fn loads_at(m: &TwinModel, d: &TwinData, theta_ddot: &[f64; 3]) -> StructureLoads {
    let s = StepStart {
        frames: d.frames,
        links: m.link_masses(d.payload_kg).into_owned(),
        theta_dot: d.state.theta_dot,
        external: external_wrenches(m, d, &d.state.tension),
    };
    super::loads::reactions(&s, theta_ddot, d.state.t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spectral radius of one step of x'' = −λ (x + τ x') by semi-implicit Euler, the damper
    /// weighted w on the end velocity and 1 − w on the start velocity: the recurrence of one cable
    /// mode in [`implicit_tensions`] (α = 0), in the variables (x, dt·v).
    fn spectral_radius(dt: f64, lambda: f64, tau: f64, w: f64) -> f64 {
        let (a, b) = (tau * dt * lambda, dt * dt * lambda);
        let (num, den) = (1.0 - (1.0 - w) * a, 1.0 + w * a);
        // u⁺ = (num u − b x)/den, x⁺ = x + u⁺.
        let m = [[1.0 - b / den, num / den], [-b / den, num / den]];
        let tr = m[0][0] + m[1][1];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let disc = tr * tr / 4.0 - det;
        if disc >= 0.0 {
            let r = disc.sqrt();
            (tr / 2.0 + r).abs().max((tr / 2.0 - r).abs())
        } else {
            det.sqrt()
        }
    }

    /// Over modes from heavy (the payload on a long cable) to light and stiff (a bare link on a
    /// short one) and rates from 200 Hz to 20 kHz with dt ≤ 2τ: the chosen weight is ½ where that is
    /// well inside the limit, and every mode is stable with it; the weight ½ alone would not be.
    #[test]
    fn the_damper_weight_keeps_every_cable_mode_stable() {
        let tau = 0.015;
        let (mut at_half, mut raised, mut half_unstable) = (0, 0, 0);
        for hz in [200.0, 400.0, 2000.0, 20000.0] {
            let dt: f64 = 1.0 / hz;
            assert!(dt <= 2.0 * tau);
            for e in 0..40 {
                let lambda = 10f64.powf(e as f64 * 0.25);
                let w = damper_weight(dt, lambda, tau);
                assert!((0.5..=1.0).contains(&w), "{w}");
                let r = spectral_radius(dt, lambda, tau, w);
                assert!(r < 1.0, "{hz} Hz, λ = {lambda:.3e}: w = {w}, radius {r}");
                if dt * dt * lambda <= 2.0 {
                    assert_eq!(w, 0.5);
                    at_half += 1;
                } else {
                    raised += 1;
                    if spectral_radius(dt, lambda, tau, 0.5) >= 1.0 {
                        half_unstable += 1;
                    }
                }
            }
        }
        assert!(
            at_half > 0 && raised > 0 && half_unstable > 0,
            "{at_half} {raised} {half_unstable}"
        );
    }
}
