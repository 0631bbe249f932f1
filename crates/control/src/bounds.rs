//! Section III-A: the Ω_s angle bounds (Eq. 29–31), the perturbation terms (Eq. 34–36), and the
//! performance bounds of Theorem 1 (Eq. 37–38) and Theorem 2 (Eq. 39–42, 45–50).

use crate::cables::CableAConfig;
use crate::envelope::SafeEnvelope;
use crate::geometry::StructuralParams;
use crate::law::Gains;
use crate::model::AnalyticModel;
use std::f64::consts::TAU;

/// f̄(r, ν) of Eq. (31): the angle at the joint of a triangle whose angle at the cable's far end is ν and
/// whose side ratio is r, on the branch where the third angle is obtuse.
pub fn f_upper(r: f64, nu: f64) -> f64 {
    let s = nu.sin();
    let root = (1.0 - r * r * s * s).max(0.0).sqrt();
    (r * s * s + nu.cos() * root).clamp(-1.0, 1.0).acos()
}

/// f̲(r, ν) of Eq. (31): as [`f_upper`], on the branch where the third angle is acute.
pub fn f_lower(r: f64, nu: f64) -> f64 {
    let s = nu.sin();
    let root = (1.0 - r * r * s * s).max(0.0).sqrt();
    (r * s * s - nu.cos() * root).clamp(-1.0, 1.0).acos()
}

/// θ̄1 of Eq. (30): the largest θ1 at which cable A (configuration a) keeps the angle ν_A at A.
pub fn theta1_upper(s: &StructuralParams, nu_a: f64) -> f64 {
    TAU - s.theta_a - s.theta_e - f_upper(s.d_ac / s.d_ce, nu_a)
}

/// θ̲1 of Eq. (30): the smallest θ1 at which cable A (configuration b) keeps the angle ν_A at A.
pub fn theta1_lower(s: &StructuralParams, nu_a: f64) -> f64 {
    TAU - s.theta_a - s.theta_d - f_lower(s.d_ac / s.d_cd, nu_a)
}

/// θ̄2 of Eq. (30): the largest θ2 at which cable B (configuration a) keeps the angle ν_F at F.
///
/// In this crate's angle convention (see [`StructuralParams`]) the paper's `π − θ_J − f̄(·, ν_F)`
/// reads `2π − θ_J − θ_F2 − f̄(d_FG/d_GJ, ν_F)`: the side ratio of triangle F-G-J is d_FG/d_GJ by the law
/// of sines (the printed `d_GJ/d_FJ` has a varying ℓ_FJ in place of a fixed distance).
pub fn theta2_upper(s: &StructuralParams, nu_f: f64) -> f64 {
    TAU - s.theta_j - s.theta_f2 - f_upper(s.d_fg / s.d_gj, nu_f)
}

/// θ̲2 of Eq. (30): the smallest θ2 at which cable B (configuration c) keeps the angle ν_F at F.
pub fn theta2_lower(s: &StructuralParams, nu_f: f64) -> f64 {
    TAU - s.theta_h - s.theta_f2 - f_lower(s.d_fg / s.d_gh, nu_f)
}

/// The bounds ē_θi of Eq. (29) for a box Ω_s: 2π for the waist, θ̄_i − θ̲_i for shoulder and elbow.
pub fn max_errors(env: &SafeEnvelope) -> [f64; 3] {
    [
        TAU,
        env.theta_max[1] - env.theta_min[1],
        env.theta_max[2] - env.theta_min[2],
    ]
}

/// The perturbation terms of Eq. (34)–(35) at one pose, real model against the controller's nominal one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerturbationTerms {
    /// η_{1,A} = i_A r_A / (d_AC sin ν_A), Eq. (34).
    pub eta_1a: f64,
    /// η_{2,B} = i_B r_B / (d_FG sin ν_F), Eq. (34).
    pub eta_2b: f64,
    /// η_{1,1} = d_ACo sin ν_Ao / (d_AC sin ν_A) − 1, Eq. (34).
    pub eta_11: f64,
    /// η_{2,2} = d_FGo sin ν_Fo / (d_FG sin ν_F) − 1, Eq. (34).
    pub eta_22: f64,
    /// η_{2,A} = −i_A r_A d_BC sin ν_B / (d_AC d_FG sin ν_A sin ν_F), Eq. (35).
    pub eta_2a: f64,
    /// η_{2,1} of Eq. (35). The factor sin ν_B, which Eq. (46) carries and the derivation of Eq. (33c)
    /// produces, multiplies the printed d_BC / (d_FG sin ν_F).
    pub eta_21: f64,
}

/// Eq. (34)–(36): the perturbation terms at (θ1, θ2), each model in the configuration it assigns itself.
pub fn perturbation_terms(
    real: &AnalyticModel,
    nominal: &AnalyticModel,
    theta1: f64,
    theta2: f64,
) -> PerturbationTerms {
    let r = real.cables(theta1, theta2);
    let o = nominal.cables(theta1, theta2);
    let (s, so) = (&real.s, &nominal.s);
    let act = &real.act;
    let shoulder = so.d_ac * o.a.sin_nu_a / (s.d_ac * r.a.sin_nu_a);
    let coupling = so.d_bc * o.b.sin_nu_b / (s.d_bc * r.b.sin_nu_b);
    PerturbationTerms {
        eta_1a: act.i_a * act.r_a / (s.d_ac * r.a.sin_nu_a),
        eta_2b: act.i_b * act.r_b / (s.d_fg * r.b.sin_nu_f),
        eta_11: shoulder - 1.0,
        eta_22: so.d_fg * o.b.sin_nu_f / (s.d_fg * r.b.sin_nu_f) - 1.0,
        eta_2a: -act.i_a * act.r_a * s.d_bc * r.b.sin_nu_b
            / (s.d_ac * s.d_fg * r.a.sin_nu_a * r.b.sin_nu_f),
        eta_21: s.d_bc * r.b.sin_nu_b / (s.d_fg * r.b.sin_nu_f) * (coupling - shoulder),
    }
}

/// Ranges of sin ν_A, |sin ν_B| and sin ν_F over Ω_s (Assumption 4: ν bounded away from 0 and π).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NuRanges {
    /// [min, max] of sin ν_A.
    pub sin_nu_a: [f64; 2],
    /// [min, max] of |sin ν_B|.
    pub sin_nu_b: [f64; 2],
    /// [min, max] of sin ν_F.
    pub sin_nu_f: [f64; 2],
}

impl NuRanges {
    /// No sample yet: every range empty.
    const EMPTY: NuRanges = NuRanges {
        sin_nu_a: [f64::INFINITY, f64::NEG_INFINITY],
        sin_nu_b: [f64::INFINITY, f64::NEG_INFINITY],
        sin_nu_f: [f64::INFINITY, f64::NEG_INFINITY],
    };
}

/// Widen the range `r` to hold `v`.
fn grow(r: &mut [f64; 2], v: f64) {
    r[0] = r[0].min(v);
    r[1] = r[1].max(v);
}

/// Angle i of n evenly spaced over joint j's range in Ω_s.
fn grid(env: &SafeEnvelope, n: usize, i: usize, j: usize) -> f64 {
    env.theta_min[j] + (env.theta_max[j] - env.theta_min[j]) * i as f64 / (n - 1) as f64
}

/// Sample Ω_s (n points per joint, each cable in the configuration the model assigns) for [`NuRanges`].
pub fn nu_ranges(model: &AnalyticModel, env: &SafeEnvelope, n: usize) -> NuRanges {
    let n = n.max(2);
    let mut out = NuRanges::EMPTY;
    let at = |i: usize, j: usize| grid(env, n, i, j);
    for i in 0..n {
        // ν_A and ν_B depend on θ1 only, ν_F on θ2 only.
        let c1 = model.cables(at(i, 1), 0.0);
        grow(&mut out.sin_nu_a, c1.a.sin_nu_a);
        grow(&mut out.sin_nu_b, c1.b.sin_nu_b.abs());
        let c2 = model.cables(0.0, at(i, 2));
        grow(&mut out.sin_nu_f, c2.b.sin_nu_f);
    }
    // The transitions themselves, where ν jumps, belong to both sides.
    for t in [model.tr.theta1_star] {
        if t > env.theta_min[1] && t < env.theta_max[1] {
            let c = crate::cables::cable_a_in(&model.s, t, CableAConfig::B);
            grow(&mut out.sin_nu_a, c.sin_nu_a);
        }
    }
    out
}

/// Theorem 1 (Eq. 37–38): the waist's ultimate bound under a motor speed error |δ0| ≤ δ̄0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Theorem1 {
    /// ρ0 = ē_θ0 = 2π (Eq. 29, 37).
    pub rho0: f64,
    /// Whether |e_θ0(t0)| < ρ0 and δ̄0 < κ0 μ0 ρ0 / i0 (Eq. 37).
    pub conditions_met: bool,
    /// Guaranteed rate (1 − μ0) κ0 of the transient of Eq. (38) (1/s).
    pub rate: f64,
    /// Ultimate bound i0 δ̄0 / (κ0 μ0) of Eq. (38) (rad).
    pub ultimate_bound: f64,
}

/// Evaluate Theorem 1 for gear ratio i0, gain κ0, motor error bound δ̄0, 0 < μ0 < 1, and |e_θ0(t0)|.
pub fn theorem1(i0: f64, kappa0: f64, delta0_bar: f64, mu0: f64, e0_initial: f64) -> Theorem1 {
    let rho0 = TAU;
    Theorem1 {
        rho0,
        conditions_met: e0_initial.abs() < rho0
            && delta0_bar < kappa0 / i0 * mu0 * rho0
            && mu0 > 0.0
            && mu0 < 1.0,
        rate: (1.0 - mu0) * kappa0,
        ultimate_bound: i0 * delta0_bar / (kappa0 * mu0),
    }
}

/// The constants η̄ of Eq. (45)–(46) and η_δ, η_θ̇d of Eq. (50) for a tolerance ε.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EtaBounds {
    /// η̄_{1,A} of Eq. (46).
    pub eta_1a: f64,
    /// η̄_{2,1} of Eq. (46).
    pub eta_21: f64,
    /// |η̄_{2,A}| of Eq. (46) (the magnitude; η_{2,A} itself is negative).
    pub eta_2a: f64,
    /// η̄_{2,B} of Eq. (46).
    pub eta_2b: f64,
    /// η̄_{1,1} = η̄_{2,2} = (1 + ε)² − 1, the larger side of Eq. (45).
    pub eta_11: f64,
    /// η_δ ≥ σ_max(M2) of Eq. (50), as the Frobenius norm √(η̄_1A² + η̄_2A² + η̄_2B²): Eq. (50) prints the
    /// sum of squares, which bounds σ_max only when that sum is at least 1.
    pub eta_delta: f64,
    /// η_θ̇d ≥ σ_max(M3) of Eq. (50), as the Frobenius norm √(η̄_11² + η̄_22² + η̄_21²).
    pub eta_theta_d: f64,
}

/// Eq. (45)–(46), (50) for the model (its d's), the ν ranges over Ω_s, and the tolerance ε.
pub fn eta_bounds(model: &AnalyticModel, nu: &NuRanges, epsilon: f64) -> EtaBounds {
    let s = &model.s;
    let a = &model.act;
    let eta_1a = a.i_a * a.r_a / s.d_ac / nu.sin_nu_a[0];
    let eta_21 = s.d_bc / s.d_fg * nu.sin_nu_b[1] / nu.sin_nu_f[0] * 4.0 * epsilon;
    let eta_2a = a.i_a * a.r_a * s.d_bc / (s.d_ac * s.d_fg) * nu.sin_nu_b[1]
        / (nu.sin_nu_a[0] * nu.sin_nu_f[0]);
    let eta_2b = a.i_b * a.r_b / s.d_fg / nu.sin_nu_f[0];
    let eta_11 = (1.0 + epsilon).powi(2) - 1.0;
    EtaBounds {
        eta_1a,
        eta_21,
        eta_2a,
        eta_2b,
        eta_11,
        eta_delta: (eta_1a * eta_1a + eta_2a * eta_2a + eta_2b * eta_2b).sqrt(),
        eta_theta_d: (2.0 * eta_11 * eta_11 + eta_21 * eta_21).sqrt(),
    }
}

/// The choices that Theorem 2 leaves to the user, and the disturbance bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Theorem2Inputs {
    /// Geometric tolerance ε of Assumption 4, 0 ≤ ε < 1.
    pub epsilon: f64,
    /// ξ of Eq. (47), 0 < ξ < 1.
    pub xi: f64,
    /// μ of Eq. (39), 0 < μ < 1.
    pub mu: f64,
    /// δ̄ = ‖(δ̄_A, δ̄_B)‖ (rad/s of the motors), Assumption 5.
    pub delta_bar: f64,
    /// θ̄_d ≥ ‖θ̇_d‖ (rad/s) over the trajectory.
    pub theta_d_bar: f64,
    /// ‖e(t0)‖ (rad).
    pub e_initial: f64,
}

/// Theorem 2 (Eq. 39–42): conditions, rate and ultimate bound of the shoulder-elbow errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Theorem2 {
    /// The η constants used.
    pub eta: EtaBounds,
    /// ρ = ‖(ē_θ1, ē_θ2)‖ of Eq. (39).
    pub rho: f64,
    /// λ = ξ (1 − ε)² min(κ1, κ2) of Eq. (42) (1/s).
    pub lambda: f64,
    /// Right-hand side of the gain-ratio condition Eq. (40).
    pub gain_ratio_required: f64,
    /// Right-hand side of Eq. (48), the sufficient condition Eq. (40) is derived from.
    pub gain_ratio_required_48: f64,
    /// Whether κ2/κ1 satisfies Eq. (40).
    pub gain_ratio_ok: bool,
    /// Whether ‖e(t0)‖ < ρ and η_δ δ̄ + η_θ̇d θ̄_d < ρ μ λ (Eq. 39).
    pub conditions_met: bool,
    /// Guaranteed transient rate (1 − μ) λ of Eq. (41) (1/s).
    pub rate: f64,
    /// Ultimate bound (η_δ δ̄ + η_θ̇d θ̄_d) / (μ λ) of Eq. (41) (rad).
    pub ultimate_bound: f64,
}

/// [`NuRanges`] of the cable geometry `cables` believes in over Ω_s: the point model's (with its
/// jumps at the transitions) or the sheave model's, whose sin ν is continuous across them (length and
/// rate are), so the grid alone bounds it.
pub fn nu_ranges_of(
    model: &AnalyticModel,
    cables: &crate::law::Cables,
    env: &SafeEnvelope,
    n: usize,
) -> NuRanges {
    let sheave = match cables {
        crate::law::Cables::Point => return nu_ranges(model, env, n),
        crate::law::Cables::Sheave(m) => m,
    };
    let n = n.max(2);
    let mut out = NuRanges::EMPTY;
    let at = |i: usize, j: usize| grid(env, n, i, j);
    // With sheaves ν_F also depends on θ1 (F moves with the arm, the tangent from F to the
    // forearm's first node changes with its radius): sample the whole grid.
    for i in 0..n {
        for j in 0..n {
            let c = sheave.cables(at(i, 1), at(j, 2));
            grow(&mut out.sin_nu_a, c.a.sin_nu_a);
            grow(&mut out.sin_nu_b, c.b.sin_nu_b.abs());
            grow(&mut out.sin_nu_f, c.b.sin_nu_f);
        }
    }
    out
}

/// Evaluate Theorem 2 for the nominal model, Ω_s, the gains and the inputs.
pub fn theorem2(
    model: &AnalyticModel,
    env: &SafeEnvelope,
    gains: &Gains,
    p: &Theorem2Inputs,
) -> Theorem2 {
    theorem2_with(model, &nu_ranges(model, env, 721), env, gains, p)
}

/// Theorem 2 for the controller's belief: its nominal model's structure with the sin ν ranges of
/// the cable geometry it evaluates ([`nu_ranges_of`]).
pub fn theorem2_for(ctl: &crate::Controller, env: &SafeEnvelope, p: &Theorem2Inputs) -> Theorem2 {
    let n = match ctl.cables {
        crate::law::Cables::Point => 721,
        // A grid over both joints: 241² evaluations of the closed form.
        crate::law::Cables::Sheave(_) => 241,
    };
    let nu = nu_ranges_of(&ctl.model, &ctl.cables, env, n);
    theorem2_with(&ctl.model, &nu, env, &ctl.gains, p)
}

/// Theorem 2 (Eq. 39–42, 46–50) from the sin ν ranges `nu` over Ω_s.
pub fn theorem2_with(
    model: &AnalyticModel,
    nu: &NuRanges,
    env: &SafeEnvelope,
    gains: &Gains,
    p: &Theorem2Inputs,
) -> Theorem2 {
    let nu = *nu;
    let eta = eta_bounds(model, &nu, p.epsilon);
    let e_max = max_errors(env);
    let rho = e_max[1].hypot(e_max[2]);
    let eps = p.epsilon;
    let lambda = p.xi * (1.0 - eps).powi(2) * gains.kappa1.min(gains.kappa2);
    let ratio_sq = (model.s.d_bc / model.s.d_fg).powi(2);
    let gain_ratio_required = 4.0 * eps * eps * (1.0 + eps).powi(2)
        / ((1.0 - p.xi).powi(2) * (1.0 - eps).powi(6))
        * ratio_sq
        * nu.sin_nu_b[1].powi(2)
        / nu.sin_nu_f[0].powi(2);
    let gain_ratio_required_48 =
        eta.eta_21.powi(2) / (4.0 * (1.0 - p.xi).powi(2) * (1.0 - eps).powi(4));
    let drive = eta.eta_delta * p.delta_bar + eta.eta_theta_d * p.theta_d_bar;
    Theorem2 {
        eta,
        rho,
        lambda,
        gain_ratio_required,
        gain_ratio_required_48,
        gain_ratio_ok: gains.kappa2 / gains.kappa1 >= gain_ratio_required,
        conditions_met: p.e_initial < rho && drive < rho * p.mu * lambda,
        rate: (1.0 - p.mu) * lambda,
        ultimate_bound: drive / (p.mu * lambda),
    }
}
