//! The paper's law (Eq. 23, 24, 27) plus a bounded nonlinear integral term with anti-windup and
//! slack awareness (issue 27; see `docs/laws.md`).
//!
//! # The law
//!
//! ```text
//! u_i = θ̇_di − κ_i e_i − v_i(z_i),   ω_c = M(θ) u   (M: the paper's motor map, Eq. 23, 24, 27),
//! v_i(z) = κ_Ii ψ_i(z) = ū tanh(κ_Ii z / ū),   ψ_i(z) = z̄_i tanh(z / z̄_i),   z̄_i = ū / κ_Ii,
//! ż_i = φ(e_i) = e_i / (1 + |e_i| / e_s),
//! ```
//!
//! with κ_Ii = r κ_i² (r = `ki_ratio`). Near the origin v_i ≈ κ_Ii z_i and φ(e) ≈ e, so on the
//! ideal loop ė = −K e + σ (σ the lumped joint-rate disturbance of Assumptions 4–5) each joint is
//! the linear PI loop ë + κ_i ė + κ_Ii e = σ̇: a constant σ leaves no steady-state error
//! (z_i settles where v_i = σ_i, which needs |σ_i| < ū), and r = 1/4 puts both poles at −κ_i/2.
//! Far from it the term is bounded by the authority ū (|v_i| < ū) and the integrator's rate by
//! e_s (|ż_i| < e_s), so a large transient error (a start-up error, a saturated stretch) charges
//! the integrator only slowly. z_i is kept within ±2 z̄_i (v within 96 % of ū), so that it cannot
//! wind up inside the flat part of tanh either.
//!
//! # Anti-windup: conditional integration
//!
//! Given motor limits ω̄, z_i is frozen while a motor that joint i drives (waist: ω_0; shoulder:
//! ω_A and ω_B; elbow: ω_B, the nonzero entries of column i of the triangular M) is commanded at
//! or beyond its limit and integrating would push that command further out
//! (sign(ω_jc) · ∂ω_jc/∂z_i · φ(e_i) > 0, evaluated with the z of the previous reading).
//! Integration that brings it back is allowed. The law reports the unclipped command: the
//! saturation is the motors'.
//!
//! # Slack awareness
//!
//! When a cable's tension reading is below `slack_tension` (Assumption 1 violated: the joints it
//! holds are not controllable), the integrators of the joints it drives are frozen: cable A
//! freezes z_1 and z_2 (its length sets θ1 and, through Eq. 20's coupling, moves θ2), cable B
//! freezes z_2. A NaN reading (no load cell) freezes nothing.
//!
//! # Timing
//!
//! Ts is the difference of successive `readings.t`; z_i += Ts φ(e_i) at each reading that advances
//! the time. The first reading and a time that does not advance (repeated, earlier or not finite)
//! or a non-finite θ integrate nothing.

use crate::augment::{bad_limit, Clock, MotorMap, Tick, MOTOR_NAMES};
use crate::law::{Cables, ControlLaw, ControlOutput, Controller, Gains, Linearizable};
use crate::model::AnalyticModel;
use crate::readings::Readings;
use crate::sampled::{JointBlock, SampledAugmentation};

/// A parameter of the integral augmentation that is refused by [`IntegralParams::check`].
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum IntegralError {
    /// ki_ratio, authority or e_s is zero, negative, NaN or infinite.
    #[error("integral parameter {name} = {value} is not a finite number > 0")]
    NotPositive {
        /// The parameter's field name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The slack threshold is negative, NaN or infinite.
    #[error("integral parameter slack_tension = {value} N is not a finite number >= 0")]
    BadSlackTension {
        /// Its value (N).
        value: f64,
    },
    /// A motor speed limit is zero, negative or NaN (+∞ means unlimited).
    #[error("integral motor limit {motor} = {value} rad/s is not a number > 0")]
    BadMotorLimit {
        /// The motor (omega_0, omega_A or omega_B).
        motor: &'static str,
        /// Its value (rad/s).
        value: f64,
    },
}

/// Parameters of the nonlinear integral term: gain ratio, authority, knee of φ, slack threshold
/// and optional motor limits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct IntegralParams {
    /// r: the integral gains are κ_Ii = r κ_i² (1/s²); the linearized loop is s² + κ_i s + κ_Ii
    /// (r = 0.25: a double pole at −κ_i/2). Default 0.1 (poles at −0.11 κ_i and −0.89 κ_i): on the
    /// hardware twin r = 0.25 left the joints held still during the waist test up to 10 % worse
    /// than the paper's law, r = 0.1 within 3 %, while still cutting the moving joints' max error
    /// by 25–40 % (docs/laws.md).
    pub ki_ratio: f64,
    /// ū (rad/s): the bound of the integral term, |v_i| < ū; the largest constant joint-rate
    /// disturbance it can cancel. Default 0.1 rad/s (5.7°/s).
    pub authority: f64,
    /// e_s (rad): the knee of φ(e) = e/(1 + |e|/e_s), and the bound of ż. Default 1° (0.01745 rad).
    pub e_s: f64,
    /// Tension reading (N) below which a cable counts as slack and freezes the integrators of the
    /// joints it drives (0: only negative readings). Default 5 N.
    pub slack_tension: f64,
    /// Motor speed limits ω̄ = (ω̄0, ω̄_A, ω̄_B) (rad/s, > 0, +∞ = unlimited) for the conditional
    /// integration; None (default) for no anti-windup.
    pub motor_limits: Option<[f64; 3]>,
}

impl Default for IntegralParams {
    fn default() -> Self {
        IntegralParams {
            ki_ratio: 0.1,
            authority: 0.1,
            e_s: 1f64.to_radians(),
            slack_tension: 5.0,
            motor_limits: None,
        }
    }
}

impl IntegralParams {
    /// The law and its parameters for reports: `integral (r 0.1, ū 0.1 rad/s, e_s 1°, slack 5 N)`.
    pub fn describe(&self) -> String {
        format!(
            "integral (r {}, ū {} rad/s, e_s {:.3}°, slack {} N{})",
            self.ki_ratio,
            self.authority,
            self.e_s.to_degrees(),
            self.slack_tension,
            if self.motor_limits.is_some() {
                ", anti-windup at the motor limits"
            } else {
                ""
            }
        )
    }

    /// Refuse a non-positive or non-finite ki_ratio, authority or e_s, a negative or non-finite
    /// slack threshold and a non-positive or NaN motor limit.
    pub fn check(&self) -> Result<(), IntegralError> {
        for (name, value) in [
            ("ki_ratio", self.ki_ratio),
            ("authority", self.authority),
            ("e_s", self.e_s),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(IntegralError::NotPositive { name, value });
            }
        }
        if !(self.slack_tension >= 0.0 && self.slack_tension.is_finite()) {
            return Err(IntegralError::BadSlackTension {
                value: self.slack_tension,
            });
        }
        if let Some(l) = &self.motor_limits {
            if let Some(j) = bad_limit(l) {
                return Err(IntegralError::BadMotorLimit {
                    motor: MOTOR_NAMES[j],
                    value: l[j],
                });
            }
        }
        Ok(())
    }

    /// φ(e) = e/(1 + |e|/e_s): the bounded rate of the integrator (rad).
    #[inline]
    pub fn phi(&self, e: f64) -> f64 {
        e / (1.0 + e.abs() / self.e_s)
    }
}

/// The paper's law (Eq. 23, 24, 27) plus the bounded integral term −κ_I ψ(z), ż = φ(e), of the
/// module docs, on all three joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegralAugmented {
    ctl: Controller,
    params: IntegralParams,
    clock: Clock,
    /// κ_Ii = r κ_i² (1/s²).
    kappa_i: [f64; 3],
    /// The integral states z_i (rad·s).
    z: [f64; 3],
    /// The integral terms v_i(z_i) of the current z (kept with z, so that each tick evaluates the
    /// tanh of each term once).
    v: [f64; 3],
    /// Which integrators the last reading froze.
    frozen: [bool; 3],
}

impl IntegralAugmented {
    /// The paper's controller `ctl` plus the integral term of `params` (checked).
    pub fn new(ctl: Controller, params: IntegralParams) -> Result<Self, IntegralError> {
        params.check()?;
        let k = ctl.gains.as_array();
        let r = params.ki_ratio;
        Ok(IntegralAugmented {
            ctl,
            params,
            clock: Clock::new(),
            kappa_i: [r * k[0] * k[0], r * k[1] * k[1], r * k[2] * k[2]],
            z: [0.0; 3],
            v: [0.0; 3],
            frozen: [false; 3],
        })
    }

    /// The wrapped paper law (Eq. 23, 24, 27).
    pub fn controller(&self) -> &Controller {
        &self.ctl
    }

    /// The integral parameters.
    pub fn params(&self) -> &IntegralParams {
        &self.params
    }

    /// The integral gains κ_Ii = r κ_i² (1/s²).
    pub fn kappa_i(&self) -> [f64; 3] {
        self.kappa_i
    }

    /// The integral states z_i (rad·s).
    pub fn z(&self) -> [f64; 3] {
        self.z
    }

    /// The integral terms v_i = κ_Ii ψ_i(z_i) (rad/s) subtracted from u.
    pub fn integral_term(&self) -> [f64; 3] {
        [0, 1, 2].map(|i| self.v(i, self.z[i]))
    }

    /// Which integrators the last reading froze (slack cable or saturated motor).
    pub fn frozen(&self) -> [bool; 3] {
        self.frozen
    }

    /// Forget the integrals: the next reading starts as the first one.
    pub fn reset(&mut self) {
        self.clock = Clock::new();
        self.z = [0.0; 3];
        self.v = [0.0; 3];
        self.frozen = [false; 3];
    }

    /// v_i(z) = ū tanh(κ_Ii z / ū).
    #[inline]
    fn v(&self, i: usize, z: f64) -> f64 {
        let ub = self.params.authority;
        ub * (self.kappa_i[i] * z / ub).tanh()
    }

    /// The paper's u ([`Controller::tracking`]) minus the integral terms `v` (rad/s).
    #[inline]
    fn u(u_paper: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|i| u_paper[i] - v[i])
    }

    /// Motor speed commands for `readings`, desired θ_d and θ̇_d: the paper's u minus the integral
    /// terms, through the paper's motor map (Eq. 23, 24, 27). No allocation.
    #[inline]
    pub fn command(
        &mut self,
        readings: &Readings,
        theta_d: &[f64; 3],
        theta_d_dot: &[f64; 3],
    ) -> ControlOutput {
        let theta = &readings.theta;
        let (e, u_paper) = self.ctl.tracking(theta, theta_d, theta_d_dot);
        let finite = e.iter().all(|x| x.is_finite());
        let tick = if finite {
            self.clock.tick(readings.t)
        } else {
            Tick::Hold
        };
        let map = MotorMap::at(&self.ctl, theta);
        let p = &self.params;
        let phi = [p.phi(e[0]), p.phi(e[1]), p.phi(e[2])];

        // Slack: `<`, so that a NaN reading (no load cell) freezes nothing.
        let mut frozen = [false; 3];
        if readings.tension[0] < p.slack_tension {
            frozen[1] = true;
            frozen[2] = true;
        }
        if readings.tension[1] < p.slack_tension {
            frozen[2] = true;
        }
        // Conditional integration against the command of the previous z.
        if let Some(lim) = &p.motor_limits {
            let omega = map.omega(&Self::u(&u_paper, &self.v));
            let jm = map.jacobian();
            for i in 0..3 {
                for j in 0..3 {
                    // ∂ω_j/∂z_i = −M_ji v_i'(z_i) with v_i' > 0: its sign is −M_ji's.
                    let push = -jm[j][i] * phi[i];
                    if jm[j][i] != 0.0 && omega[j].abs() >= lim[j] && push * omega[j] > 0.0 {
                        frozen[i] = true;
                    }
                }
            }
        }
        if let Tick::Step(ts) = tick {
            for i in 0..3 {
                if !frozen[i] {
                    let zmax = 2.0 * p.authority / self.kappa_i[i];
                    self.z[i] = (self.z[i] + ts * phi[i]).clamp(-zmax, zmax);
                    self.v[i] = self.v(i, self.z[i]);
                }
            }
        }
        self.frozen = frozen;
        let u = Self::u(&u_paper, &self.v);
        ControlOutput {
            omega_c: map.omega(&u),
            e,
            config_a: map.config_a,
            config_b: map.config_b,
        }
    }
}

impl ControlLaw for IntegralAugmented {
    fn model(&self) -> &AnalyticModel {
        &self.ctl.model
    }
    fn linearizable(&self) -> Option<&dyn Linearizable> {
        Some(self)
    }
    fn reset(&mut self) {
        IntegralAugmented::reset(self)
    }
    fn describe(&self) -> String {
        self.params.describe()
    }
    fn gains(&self) -> Option<Gains> {
        Some(self.ctl.gains)
    }
    fn cables(&self) -> Cables {
        self.ctl.cables
    }
    #[inline]
    fn command(
        &mut self,
        readings: &Readings,
        theta_d: &[f64; 3],
        theta_d_dot: &[f64; 3],
    ) -> ControlOutput {
        IntegralAugmented::command(self, readings, theta_d, theta_d_dot)
    }
}

impl Linearizable for IntegralAugmented {
    fn paper_law(&self) -> &Controller {
        self.controller()
    }

    /// Per joint, the integral state z (`crate::integral`'s module docs): near the origin
    /// φ(e) ≈ e and v(z) ≈ κ_I z, and the law integrates before it commands, so
    /// z' = z + Ts e and u = −κ e − κ_I z' = −κ e − κ_I z − κ_I Ts e.
    fn sampled_augmentation(&self, ts: f64) -> Option<SampledAugmentation> {
        let ki = self.kappa_i();
        Some(SampledAugmentation::per_joint::<1>(|i| JointBlock {
            f: [[1.0]],
            g: [ts],
            h: [-ki[i]],
            d: -ki[i] * ts,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// check() accepts the defaults, a zero slack threshold and +∞ motor limits, and refuses zero,
    /// negative, NaN and infinite gains, authority and knee, negative or non-finite thresholds and
    /// zero, negative or NaN motor limits, each with a one-line message.
    #[test]
    fn params_refuse_bad_values() {
        let d = IntegralParams::default();
        assert_eq!(d.check(), Ok(()));
        let ok = IntegralParams {
            slack_tension: 0.0,
            motor_limits: Some([30.0, f64::INFINITY, 300.0]),
            ..d
        };
        assert_eq!(ok.check(), Ok(()));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            for (p, name) in [
                (IntegralParams { ki_ratio: bad, ..d }, "ki_ratio"),
                (
                    IntegralParams {
                        authority: bad,
                        ..d
                    },
                    "authority",
                ),
                (IntegralParams { e_s: bad, ..d }, "e_s"),
            ] {
                let err = p.check().unwrap_err();
                assert!(
                    matches!(err, IntegralError::NotPositive { name: n, .. } if n == name),
                    "{err}"
                );
                assert!(!err.to_string().contains('\n') && err.to_string().contains(name));
            }
        }
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let p = IntegralParams {
                slack_tension: bad,
                ..d
            };
            assert!(matches!(
                p.check(),
                Err(IntegralError::BadSlackTension { .. })
            ));
        }
        for bad in [0.0, -1.0, f64::NAN] {
            let p = IntegralParams {
                motor_limits: Some([bad, 300.0, 300.0]),
                ..d
            };
            let err = p.check().unwrap_err();
            assert!(
                matches!(
                    err,
                    IntegralError::BadMotorLimit {
                        motor: "omega_0",
                        ..
                    }
                ),
                "{err}"
            );
        }
    }

    /// φ is odd, ≈ e near 0 and bounded by e_s.
    #[test]
    fn phi_is_bounded_and_linear_near_zero() {
        let p = IntegralParams::default();
        assert!((p.phi(1e-6) - 1e-6).abs() < 1e-9);
        assert_eq!(p.phi(-0.3), -p.phi(0.3));
        assert!(p.phi(1e3) < p.e_s && p.phi(1e3) > 0.99 * p.e_s);
        assert!(p.phi(f64::NAN).is_nan());
    }
}
