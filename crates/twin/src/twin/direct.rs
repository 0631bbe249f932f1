//! The direct multibody step: the crane's three revolute joints advanced in joint space by the
//! semi-implicit Euler step of Rapier's multibody solver, without Rapier's pipeline (islands, broad
//! and narrow phase, solver set-up, constraint assembly), for the steps in which nothing but the
//! joint dynamics, the cables, the waist servo and the waist bearing can act (no joint limit within
//! reach: [`super::stages::choose_step_path`] hands those steps to Rapier).
//!
//! The step (`advance`), as Rapier's multibody solver takes it:
//! 1. A = M(θ) + dt·diag(b) (b the joints' viscous damping, implicit), and the free velocity
//!    v_f = v + dt A⁻¹ (Q_g − Σ_c T_c ∇ℓ_c − h(θ, θ̇) − b∘v), h the Coriolis, centrifugal and
//!    gyroscopic forces ([`super::dynamics`]; Rapier treats h semi-implicitly, here it is explicit,
//!    a difference of O(dt² ‖∂h/∂θ̇‖ ‖θ̈‖) per step, `direct_and_rapier_pipelines_agree_step_by_step`);
//! 2. the waist servo (Rapier's force-based velocity motor: λ_m = clamp((θ̇0 − θ̇0*) dt G, ±τ_max dt))
//!    and the waist bearing's Coulomb friction (Rapier's soft friction constraint: λ_f =
//!    clamp(θ̇0 / cfm_f, ±τ_c dt)) solved together exactly (`solve_waist_rows`): v⁺ = v_f − (λ_m +
//!    λ_f) w, w = A⁻¹ e0 — the solution Rapier's projected Gauss–Seidel converges to with enough
//!    sweeps. The stiff servo carries the bearing's friction, as a real velocity servo would, up to
//!    its effort limit. A single sweep (friction after servo) instead leaves θ̇0 short by τ_c dt w0
//!    every step, a rate error proportional to dt (docs/physics_rate.md);
//! 3. θ⁺ = θ + dt v⁺ (as Rapier integrates a revolute coordinate); the links' poses follow from θ⁺
//!    (`kinematics::link_frames`, Rapier's revolute-joint kinematics) in the multibody stage.
//!    Rapier's world is not touched: it is loaded from the state when a step next needs it
//!    (`stages::rapier_world`).
//!
//! Nothing here allocates: every quantity is a fixed-size nalgebra matrix.

use super::data::TwinData;
use super::dynamics::JointSpace;
use super::model::{TwinModel, WAIST_SERVO_GAIN};
use nalgebra::Vector3;

/// The direct multibody step by dt (items 1–3 of the module docs): v⁺ ([`end_velocity`]) from the
/// step's joint-space quantities and applied tensions, θ⁺ = θ + dt v⁺, with the waist motor at the
/// step's mean speed `omega[0]` (rad/s).
pub(crate) fn advance(m: &TwinModel, d: &mut TwinData, omega: &[f64; 3]) {
    let vp = end_velocity(
        m,
        d,
        &d.joint_space,
        &d.state.applied_tension,
        m.i0 * omega[0],
    );
    for k in 0..3 {
        d.state.theta[k] += vp[k] * m.dt;
        d.state.theta_dot[k] = vp[k];
    }
}

/// The end-of-step joint velocities v⁺ of the direct step (items 1–2 of the module docs), with the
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
    let mut force = js.gravity + d.hook_load.generalized - js.bias - damping.component_mul(&v);
    for (c, t) in tension.iter().enumerate() {
        if *t > 0.0 {
            force -= Vector3::from(d.cables[c].grad) * *t;
        }
    }
    let Some(minv) = js.mass_inverse else {
        // A singular mass matrix cannot come from a checked model; keep the state
        // finite-checkable by the sensors stage instead of dividing by zero here.
        return Vector3::repeat(f64::NAN);
    };
    // A = M + k e0 e0ᵀ, k = dt b0 (the waist's viscous damping, implicit), inverted from M⁻¹ by
    // Sherman–Morrison: A⁻¹ f = M⁻¹ f − k M⁻¹e0 (M⁻¹ f)_0 / (1 + k M⁻¹_00), A⁻¹ e0 = M⁻¹e0 / (1 + k M⁻¹_00).
    let k = dt * damping[0];
    let col0 = minv.column(0).into_owned();
    let denom = 1.0 + k * minv[(0, 0)];
    let mf = minv * force;
    let vp = v + (mf - col0 * (k * mf[0] / denom)) * dt;
    let w = col0 / denom;
    // Waist servo (Rapier's force-based motor: cfm = 1/(dt G), impulse bounded by the effort limit)
    // and waist bearing (Rapier's soft Coulomb friction on θ̇0), solved together exactly.
    let servo = SoftRow {
        target: waist_rate,
        cfm: 1.0 / (dt * WAIST_SERVO_GAIN),
        bound: m.waist_effort * dt,
    };
    let bearing = SoftRow {
        target: 0.0,
        cfm: w[0] * m.friction_cfm,
        bound: coulomb * dt,
    };
    let v0 = if coulomb > 0.0 {
        solve_waist_rows(vp[0], w[0], &[servo, bearing])
    } else {
        solve_waist_rows(vp[0], w[0], &[servo])
    };
    // Both rows act along e0: the joint impulse is λ e0, and v⁺ = v_f − λ A⁻¹ e0 with λ w0 = v_f0 − v0.
    vp - w * ((vp[0] - v0) / w[0])
}

/// One soft, impulse-bounded velocity constraint on the waist rate θ̇0, as Rapier writes a motor or
/// a joint friction: its impulse is λ = clamp((θ̇0 − target)/cfm, ±bound).
#[derive(Clone, Copy, Debug, PartialEq)]
struct SoftRow {
    /// The rate the row drives θ̇0 to (rad/s).
    target: f64,
    /// Its compliance (rad/s per N m s), > 0.
    cfm: f64,
    /// Its impulse bound (N m s), ≥ 0.
    bound: f64,
}

/// The end-of-step waist rate θ̇0⁺ at which the soft rows `rows` hold together: the root of
/// g(v) = v − v_f0 + w0 Σ_r λ_r(v), w0 = (A⁻¹)00, the limit to which Rapier's projected Gauss–Seidel
/// sweeps of the same rows converge. g is piecewise linear and strictly increasing (slope ≥ 1), with
/// kinks where a row's impulse reaches its bound (v = target ± bound cfm): the root lies between the
/// last kink with g ≤ 0 and the first with g > 0, where g is one linear function.
fn solve_waist_rows(free_rate: f64, w0: f64, rows: &[SoftRow]) -> f64 {
    let impulse = |r: &SoftRow, v: f64| ((v - r.target) / r.cfm).clamp(-r.bound, r.bound);
    let g = |v: f64| v - free_rate + w0 * rows.iter().map(|r| impulse(r, v)).sum::<f64>();
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in rows {
        for kink in [r.target - r.bound * r.cfm, r.target + r.bound * r.cfm] {
            if g(kink) <= 0.0 {
                lo = lo.max(kink);
            } else {
                hi = hi.min(kink);
            }
        }
    }
    // A point strictly inside (lo, hi) tells which rows are at a bound there.
    let probe = match (lo.is_finite(), hi.is_finite()) {
        (true, true) => 0.5 * (lo + hi),
        (true, false) => lo + 1.0,
        (false, true) => hi - 1.0,
        (false, false) => free_rate,
    };
    // On (lo, hi): g(v) = slope v − offset, λ_r = (v − target)/cfm inside a row's band, else ±bound.
    let (mut slope, mut offset) = (1.0, free_rate);
    for r in rows {
        let lambda = impulse(r, probe);
        if lambda.abs() < r.bound {
            slope += w0 / r.cfm;
            offset += w0 * r.target / r.cfm;
        } else {
            offset -= w0 * lambda;
        }
    }
    // max/min rather than clamp: rounding must not turn a near-empty interval into a panic.
    (offset / slope).max(lo).min(hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Projected Gauss–Seidel on the same rows, swept `sweeps` times in order (Rapier's solver).
    fn pgs(free_rate: f64, w0: f64, rows: &[SoftRow], sweeps: usize) -> f64 {
        let mut lambda = [0.0; 2];
        let mut v = free_rate;
        for _ in 0..sweeps {
            for (k, r) in rows.iter().enumerate() {
                let total = (lambda[k] + (v - r.target - r.cfm * lambda[k]) / (w0 + r.cfm))
                    .clamp(-r.bound, r.bound);
                v -= w0 * (total - lambda[k]);
                lambda[k] = total;
            }
        }
        v
    }

    #[test]
    fn the_waist_rows_are_solved_as_gauss_seidel_converges() {
        // A stiff servo and a softer friction row (the twin's case) and servo saturation, bearing
        // slip and stick: free rates and targets around the kinks.
        let w0 = 1.0 / 150.0;
        let mut checked = 0;
        for &servo_cfm in &[4e-5, 3e-3] {
            for &effort in &[0.5, 1e-3] {
                for &free in &[-0.4, -0.02, -1e-4, 0.0, 3e-5, 0.01, 0.3] {
                    for &target in &[-0.2, -1e-3, 0.0, 2e-4, 0.05] {
                        let servo = SoftRow {
                            target,
                            cfm: servo_cfm,
                            bound: effort,
                        };
                        let bearing = SoftRow {
                            target: 0.0,
                            cfm: 0.5 * servo_cfm,
                            bound: 7.5e-3,
                        };
                        for rows in [&[servo][..], &[servo, bearing][..]] {
                            let exact = solve_waist_rows(free, w0, rows);
                            let converged = pgs(free, w0, rows, 200_000);
                            assert!(
                                (exact - converged).abs() < 1e-9,
                                "free {free}, target {target}, cfm {servo_cfm}, bound {effort}, {} rows: \
                                 {exact} vs {converged}",
                                rows.len()
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(checked, 280);
        // One sweep is not converged when the rows pull against each other (the servo's target
        // away from rest, the bearing slipping): it leaves the rate short by the friction impulse.
        let servo = SoftRow {
            target: 0.05,
            cfm: 4e-5,
            bound: 50.0,
        };
        let bearing = SoftRow {
            target: 0.0,
            cfm: 2e-5,
            bound: 7.5e-3,
        };
        let one = pgs(0.0, w0, &[servo, bearing], 1);
        let exact = solve_waist_rows(0.0, w0, &[servo, bearing]);
        let short = w0 * bearing.bound;
        assert!(
            (exact - one - short).abs() < 0.02 * short,
            "{exact} vs one sweep {one}"
        );
    }
}
