//! The paper's law (Eq. 23, 24, 27) with an L1 adaptive augmentation in the joint-rate channel
//! (issue 27; see `docs/laws.md` for the closed loop and its bounds).
//!
//! # The channel
//!
//! The paper's law is ω_c = M(θ) u with u_i = θ̇_di − κ_i e_i (Eq. 23, 24, 27; M is the nominal
//! motor map, lower triangular, its switch and sin ν factors from θ as in [`Controller::command`]).
//! With Assumptions 2–3 the plant realizes θ̇ = u and the loop is Lemma 1's ė = −K e, K = diag κ.
//! Under Assumptions 4–5 it realizes θ̇ = u + σ(t), where the lumped disturbance
//! σ := θ̇ − u collects the motor speed errors δ and the model mismatch ε of Eq. (33a)–(33c), so
//! ė = −K e + σ. The augmented law adds u_ad to u before the motor map:
//!
//! ```text
//! u_i = θ̇_di − κ_i e_i + u_ad,i,   ω_c = M(θ) u,   so   ė = −K e + u_ad + σ.
//! ```
//!
//! # State predictor
//!
//! ```text
//! ê̇ = −K e + u_ad + σ̂ + A_s (ê − e),   A_s = −a_s I (Hurwitz),
//! ```
//!
//! so the prediction error ẽ := ê − e obeys ẽ̇ = A_s ẽ + σ̂ − σ. (With A_s = −K this is the
//! predictor ê̇ = −K ê + u_ad + σ̂.) The law stores θ̂ := ê + θ_d, so ẽ = θ̂ − θ needs no θ_d
//! history. Between two readings (period Ts, commands held) it propagates the ideal-model part by
//! the exact integral of the held command and ẽ by the exact solution of ẽ̇ = A_s ẽ + σ̂:
//!
//! ```text
//! θ̂[k+1] = θ[k] + Ts u[k] + e^{A_s Ts} (θ̂[k] − θ[k]) + Φ(Ts) σ̂[k].
//! ```
//!
//! # Adaptation (piecewise constant, at the control rate)
//!
//! ```text
//! σ̂[k] = −Φ(Ts)⁻¹ e^{A_s Ts} ẽ[k],   Φ(Ts) = A_s⁻¹ (e^{A_s Ts} − I) = (1 − e^{−a_s Ts}) / a_s,
//! ```
//!
//! the value that would bring ẽ back to 0 at the next reading if σ were 0. For a constant σ it
//! settles after one period to σ̂ = β σ with β = a_s Ts / (e^{a_s Ts} − 1) = 1 − a_s Ts / 2 + …
//! (β = 0.9938 at the defaults and 400 Hz), β → 1 as Ts → 0.
//!
//! # Filter
//!
//! ```text
//! u_ad = −C(s) σ̂,   C(s) = (ω_f / (s + ω_f))^n,   ω_f = 2π·cutoff_hz,   n = order ∈ {1, 2},
//! ```
//!
//! The order is that of the cable-driven joints, shoulder and elbow; the waist, turned by its
//! motor through a gear and by no cable, keeps n = 1 (below).
//!
//! discretized exactly for the held σ̂ (a = e^{−ω_f Ts}):
//!
//! ```text
//! n = 1:  x_1[k+1] = x_1[k] + (1 − a) (σ̂[k] − x_1[k]),                          u_ad = −x_1;
//! n = 2:  x_2[k+1] = a x_2[k] + ω_f Ts a x_1[k] + (1 − a − ω_f Ts a) σ̂[k],  then x_1 as above,
//!                                                                              u_ad = −x_2.
//! ```
//!
//! Disturbances well inside ω_f are cancelled; the residual is
//! (1 − C(s)) σ / (s + κ) per joint.
//!
//! # Why a second order (docs/laws.md §2)
//!
//! In the ideal limit σ̂ = θ̇ − u, and the filter's loop u_ad = −C (θ̇ − u_p − u_ad) closes to
//! u_ad = −C/(1 − C) (ė + K e). With n = 1, C/(1 − C) = ω_f/s: the augmentation is a PI term whose
//! proportional part ω_f e adds to κ at every frequency, the cable mode's included, and so eats
//! the loop's gain margin (κ = 3.5 /s → 3.5 + ω_f). With n = 2, C/(1 − C) = ω_f²/(s (s + 2ω_f)):
//! the integral action stays (gain ω_f κ/2 at low frequency) but its share at a cable mode ω_c is
//! ω_f² |jω_c + κ|/ω_c², a few per cent of κ, so the second order reaches a wider bandwidth before
//! the cables' mode is destabilized. On the ideal plant both orders place the loop's poles at −K
//! and at the filter's −ω_f.
//!
//! The price is a sensitivity above 1 near the cutoff: |1 − C(jω_f)| = √5/2 ≈ 1.12 for n = 2,
//! 1/√2 for n = 1. The waist has no cable mode to protect, so it keeps n = 1 and its motor speed
//! error's content near ω_f is attenuated, not amplified.
//!
//! # Timing
//!
//! Ts is the difference of successive `readings.t`. The first reading with a finite time
//! initialises (θ̂ = θ, σ̂ = 0, u_ad = 0: the command is the paper's); a time that does not
//! advance (repeated, earlier or not finite) or a non-finite θ holds every state and only
//! re-evaluates the command. Ts in the adaptation law is the last period (the control rate is
//! assumed constant).
//!
//! # Motor limits
//!
//! Given motor speed limits ω̄, the augmentation is clipped so that it never pushes a command out
//! of ±ω̄ (nor further out when the paper's part alone already lies outside): u_ad,0 by ω_0c,
//! then u_ad,1 by ω_Ac, then u_ad,2 by ω_Bc given u_ad,1 (the order of the triangular M).
//! Adaptation continues: the predictor is driven by the applied (clipped) u_ad, so σ̂ stays an
//! estimate of σ, and the filter is stable, so nothing winds up.

use crate::augment::{bad_limit, clip_toward_limit, Clock, MotorMap, Tick, MOTOR_NAMES};
use crate::law::{Cables, ControlLaw, ControlOutput, Controller, Gains, Linearizable};
use crate::model::AnalyticModel;
use crate::readings::Readings;
use crate::sampled::{JointBlock, SampledAugmentation};
use std::f64::consts::TAU;

/// A parameter of the L1 augmentation that is refused by [`L1Params::check`].
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum L1Error {
    /// a_s or the cutoff is zero, negative, NaN or infinite.
    #[error("L1 parameter {name} = {value} is not a finite number > 0")]
    NotPositive {
        /// The parameter's field name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The filter order is not 1 or 2.
    #[error("L1 parameter order = {0} is not 1 or 2")]
    BadOrder(u8),
    /// A motor speed limit is zero, negative or NaN (+∞ means unlimited).
    #[error("L1 motor limit {motor} = {value} rad/s is not a number > 0")]
    BadMotorLimit {
        /// The motor (omega_0, omega_A or omega_B).
        motor: &'static str,
        /// Its value (rad/s).
        value: f64,
    },
}

/// Parameters of the L1 augmentation: predictor pole, filter bandwidth and optional motor limits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct L1Params {
    /// a_s (1/s): A_s = −a_s I, the pole of the prediction error ẽ̇ = A_s ẽ + σ̂ − σ. Default 5.
    /// The adaptation gain Φ⁻¹e^{A_s Ts} ≈ 1/Ts hardly depends on it; the settled estimate is
    /// β σ with β = a_s Ts/(e^{a_s Ts} − 1), so a_s Ts ≪ 1 keeps the bias small.
    pub a_s: f64,
    /// Bandwidth of C(s) = (ω_f/(s + ω_f))^order (Hz), ω_f = 2π·cutoff_hz. Default 0.3 Hz with
    /// order 2: the widest second-order filter at which the augmentation costs the hardware
    /// L35's loop at most 2 % of the paper law's gain margin along the all-joints test (1.244
    /// against 1.259, `lsms stability --law l1`; docs/laws.md §6). A first-order filter feeds the
    /// cables' 2.7–2.8 Hz mode ω_f of extra gain, and at 0.3 Hz makes the shoulder test's loop
    /// unstable. On an ideal plant a wider bandwidth rejects faster, e.g. 5 Hz (ω_f = 31.4 rad/s):
    /// about ten times the paper's κ, well below the 400 Hz control rate. Higher rejects faster
    /// and passes more sensor noise (σ̂ ≈ −ẽ/Ts differentiates θ).
    pub cutoff_hz: f64,
    /// Motor speed limits ω̄ = (ω̄0, ω̄_A, ω̄_B) (rad/s, > 0, +∞ = unlimited) that u_ad must not
    /// push a command beyond; None (default) for no clipping.
    pub motor_limits: Option<[f64; 3]>,
    /// The order n of C(s) = (ω_f/(s + ω_f))^n on the shoulder and elbow: 1 or 2 (module docs,
    /// "Why a second order"); the waist's filter is first order either way. Default 2.
    #[cfg_attr(feature = "serde", serde(default = "first_order"))]
    pub order: u8,
}

/// The filter order of a parameter set written before `order` existed.
#[cfg(feature = "serde")]
fn first_order() -> u8 {
    1
}

impl Default for L1Params {
    fn default() -> Self {
        L1Params {
            a_s: 5.0,
            cutoff_hz: 0.3,
            motor_limits: None,
            order: 2,
        }
    }
}

impl L1Params {
    /// The law and its parameters for reports: `l1 (a_s 5 1/s, C(s) 2nd-order 0.3 Hz,
    /// motor-limited)`, the filter's order named when it is 2.
    pub fn describe(&self) -> String {
        format!(
            "l1 (a_s {} 1/s, C(s) {}{} Hz{})",
            self.a_s,
            if self.order == 2 { "2nd-order " } else { "" },
            self.cutoff_hz,
            if self.motor_limits.is_some() {
                ", motor-limited"
            } else {
                ""
            }
        )
    }

    /// Refuse a non-positive or non-finite a_s or cutoff, a filter order other than 1 or 2, and a
    /// non-positive or NaN motor limit.
    pub fn check(&self) -> Result<(), L1Error> {
        for (name, value) in [("a_s", self.a_s), ("cutoff_hz", self.cutoff_hz)] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(L1Error::NotPositive { name, value });
            }
        }
        if !matches!(self.order, 1 | 2) {
            return Err(L1Error::BadOrder(self.order));
        }
        if let Some(l) = &self.motor_limits {
            if let Some(j) = bad_limit(l) {
                return Err(L1Error::BadMotorLimit {
                    motor: MOTOR_NAMES[j],
                    value: l[j],
                });
            }
        }
        Ok(())
    }

    /// ω_f = 2π·cutoff_hz (rad/s), the bandwidth of C(s).
    pub fn omega_f(&self) -> f64 {
        TAU * self.cutoff_hz
    }

    /// β = a_s Ts/(e^{a_s Ts} − 1): the settled σ̂/σ of the adaptation law for a constant σ at
    /// period Ts (s).
    pub fn settled_ratio(&self, ts: f64) -> f64 {
        let x = self.a_s * ts;
        x / x.exp_m1()
    }
}

/// The paper's law (Eq. 23, 24, 27) plus the L1 augmentation u_ad = −C(s)σ̂ of the module docs,
/// on all three joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct L1Augmented {
    ctl: Controller,
    params: L1Params,
    clock: Clock,
    /// θ̂ = ê + θ_d at the last accepted reading (rad).
    theta_hat: [f64; 3],
    /// θ at the last reading (rad).
    theta_prev: [f64; 3],
    /// The joint-rate command u held since the last reading (rad/s).
    u_prev: [f64; 3],
    /// σ̂ (rad/s).
    sigma_hat: [f64; 3],
    /// ẽ = ê − e at the last accepted reading (rad).
    e_tilde: [f64; 3],
    /// The first filter section x_1 = ω_f/(s + ω_f) σ̂ (rad/s).
    x_f: [f64; 3],
    /// The second section x_2 = ω_f/(s + ω_f) x_1 (rad/s), used on the shoulder and elbow when the
    /// order is 2 (the waist's stays 0).
    x_f2: [f64; 3],
    /// The u_ad last applied (after clipping) (rad/s).
    u_ad: [f64; 3],
}

impl L1Augmented {
    /// The paper's controller `ctl` augmented with the L1 law of `params` (checked).
    pub fn new(ctl: Controller, params: L1Params) -> Result<Self, L1Error> {
        params.check()?;
        Ok(L1Augmented {
            ctl,
            params,
            clock: Clock::new(),
            theta_hat: [0.0; 3],
            theta_prev: [0.0; 3],
            u_prev: [0.0; 3],
            sigma_hat: [0.0; 3],
            e_tilde: [0.0; 3],
            x_f: [0.0; 3],
            x_f2: [0.0; 3],
            u_ad: [0.0; 3],
        })
    }

    /// The wrapped paper law (Eq. 23, 24, 27).
    pub fn controller(&self) -> &Controller {
        &self.ctl
    }

    /// The L1 parameters.
    pub fn params(&self) -> &L1Params {
        &self.params
    }

    /// σ̂ (rad/s): the estimate of the lumped joint-rate disturbance σ = θ̇ − u.
    pub fn sigma_hat(&self) -> [f64; 3] {
        self.sigma_hat
    }

    /// u_ad = −C(s)σ̂ (rad/s) as last applied (after the motor-limit clipping).
    pub fn u_ad(&self) -> [f64; 3] {
        self.u_ad
    }

    /// The prediction error ẽ = ê − e (rad) at the last accepted reading.
    pub fn prediction_error(&self) -> [f64; 3] {
        self.e_tilde
    }

    /// Forget the adaptation: the next reading initialises as the first one.
    pub fn reset(&mut self) {
        *self = L1Augmented::new(self.ctl, self.params).expect("the parameters were checked");
    }

    /// Per joint, whether C(s) is of second order there: on the cable-driven shoulder and elbow
    /// when the order is 2, never on the waist (module docs).
    #[inline]
    fn second_order(&self) -> [bool; 3] {
        let two = self.params.order == 2;
        [false, two, two]
    }

    /// One adaptation step over the period `ts` (s) ending at the reading θ: predictor,
    /// filter and piecewise-constant law, in that order.
    #[inline]
    fn adapt(&mut self, theta: &[f64; 3], ts: f64) {
        let x = -self.params.a_s * ts;
        let eas = x.exp(); // e^{A_s Ts}
        let phi = -x.exp_m1() / self.params.a_s; // Φ(Ts)
        let gain = eas / phi; // Φ⁻¹ e^{A_s Ts}
        let w = -(-self.params.omega_f() * ts).exp_m1(); // 1 − e^{−ω_f Ts}
        let [a2, b2, c2] = second_section(self.params.omega_f(), ts);
        let second = self.second_order();
        for i in 0..3 {
            self.theta_hat[i] = self.theta_prev[i]
                + ts * self.u_prev[i]
                + eas * (self.theta_hat[i] - self.theta_prev[i])
                + phi * self.sigma_hat[i];
            if second[i] {
                self.x_f2[i] = a2 * self.x_f2[i] + b2 * self.x_f[i] + c2 * self.sigma_hat[i];
            }
            self.x_f[i] += w * (self.sigma_hat[i] - self.x_f[i]);
            self.e_tilde[i] = self.theta_hat[i] - theta[i];
            self.sigma_hat[i] = -gain * self.e_tilde[i];
        }
    }

    /// Motor speed commands for `readings`, desired θ_d and θ̇_d: the paper's u plus u_ad, through
    /// the paper's motor map (Eq. 23, 24, 27). No allocation.
    #[inline]
    pub fn command(
        &mut self,
        readings: &Readings,
        theta_d: &[f64; 3],
        theta_d_dot: &[f64; 3],
    ) -> ControlOutput {
        let theta = &readings.theta;
        let finite = theta.iter().all(|x| x.is_finite());
        let tick = if finite {
            self.clock.tick(readings.t)
        } else {
            Tick::Hold
        };
        match tick {
            Tick::First => {
                self.theta_hat = *theta;
                self.sigma_hat = [0.0; 3];
                self.e_tilde = [0.0; 3];
                self.x_f = [0.0; 3];
                self.x_f2 = [0.0; 3];
            }
            Tick::Step(ts) => self.adapt(theta, ts),
            Tick::Hold => {}
        }
        let (e, u_paper) = self.ctl.tracking(theta, theta_d, theta_d_dot);
        let map = MotorMap::at(&self.ctl, theta);
        let second = self.second_order();
        let mut u_ad = [0.0; 3];
        for i in 0..3 {
            u_ad[i] = -if second[i] { self.x_f2[i] } else { self.x_f[i] };
        }
        if let Some(lim) = &self.params.motor_limits {
            let base = map.omega(&u_paper);
            let jm = map.jacobian();
            u_ad[0] = clip_toward_limit(base[0], 0.0, jm[0][0], u_ad[0], lim[0]);
            u_ad[1] = clip_toward_limit(base[1], 0.0, jm[1][1], u_ad[1], lim[1]);
            u_ad[2] = clip_toward_limit(base[2], jm[2][1] * u_ad[1], jm[2][2], u_ad[2], lim[2]);
        }
        let u = [
            u_paper[0] + u_ad[0],
            u_paper[1] + u_ad[1],
            u_paper[2] + u_ad[2],
        ];
        if finite {
            self.u_ad = u_ad;
            self.u_prev = u;
            self.theta_prev = *theta;
        }
        ControlOutput {
            omega_c: map.omega(&u),
            e,
            config_a: map.config_a,
            config_b: map.config_b,
        }
    }
}

impl ControlLaw for L1Augmented {
    fn model(&self) -> &AnalyticModel {
        &self.ctl.model
    }
    fn linearizable(&self) -> Option<&dyn Linearizable> {
        Some(self)
    }
    fn reset(&mut self) {
        L1Augmented::reset(self)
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
        L1Augmented::command(self, readings, theta_d, theta_d_dot)
    }
}

impl Linearizable for L1Augmented {
    fn paper_law(&self) -> &Controller {
        self.controller()
    }

    /// Per joint, the states (θ̂ − θ*, θ_prev − θ*, u_prev, σ̂, x_1[, x_2]) of the predictor, the
    /// adaptation and the filter (`crate::l1`'s module docs, in the order `adapt` evaluates them):
    ///
    /// ```text
    /// θ̂'  = e^{−a_s Ts} θ̂ + (1 − e^{−a_s Ts}) θ_prev + Ts u_prev + Φ σ̂
    /// σ̂'  = −Φ⁻¹e^{−a_s Ts} (θ̂' − e)
    /// x_1' = (1 − w) x_1 + w σ̂,   w = 1 − e^{−ω_f Ts}
    /// x_2' = a x_2 + ω_f Ts a x_1 + (1 − a − ω_f Ts a) σ̂,   a = e^{−ω_f Ts}   (order 2)
    /// u    = −κ e − x_n',   u_prev' = u,   θ_prev' = e
    /// ```
    ///
    /// With order 2 every joint has the six states; the waist's x_2 is idle (its row and column
    /// zero: an eigenvalue 0 that decays in one period) because its filter is first order.
    fn sampled_augmentation(&self, ts: f64) -> Option<SampledAugmentation> {
        let p = self.params();
        let eas = (-p.a_s * ts).exp();
        let phi = -(-p.a_s * ts).exp_m1() / p.a_s;
        let gain = eas / phi;
        let w = -(-p.omega_f() * ts).exp_m1();
        let kappa = self.controller().gains.as_array();
        if p.order == 2 {
            let [a2, b2, c2] = second_section(p.omega_f(), ts);
            // Rows over (θ̂, θ_prev, u_prev, σ̂, x_1, x_2).
            let hat = [eas, 1.0 - eas, ts, phi, 0.0, 0.0];
            let first = [0.0, 0.0, 0.0, w, 1.0 - w, 0.0];
            let out = [0.0, 0.0, 0.0, c2, b2, a2];
            let second = self.second_order();
            return Some(SampledAugmentation::per_joint::<6>(|i| {
                let (u_row, x2_row) = if second[i] {
                    (out, out)
                } else {
                    (first, [0.0; 6])
                };
                JointBlock {
                    f: [
                        hat,
                        [0.0; 6],
                        u_row.map(|x| -x),
                        hat.map(|x| -gain * x),
                        first,
                        x2_row,
                    ],
                    g: [0.0, 1.0, -kappa[i], gain, 0.0, 0.0],
                    h: u_row.map(|x| -x),
                    d: 0.0,
                }
            }));
        }
        // θ̂' as a row over (θ̂, θ_prev, u_prev, σ̂, x_1).
        let hat = [eas, 1.0 - eas, ts, phi, 0.0];
        let filt = [0.0, 0.0, 0.0, w, 1.0 - w];
        Some(SampledAugmentation::per_joint::<5>(|i| JointBlock {
            f: [
                hat,
                [0.0; 5],
                filt.map(|x| -x),
                hat.map(|x| -gain * x),
                filt,
            ],
            g: [0.0, 1.0, -kappa[i], gain, 0.0],
            h: filt.map(|x| -x),
            d: 0.0,
        }))
    }
}

/// The exact sampled second section of C(s) for a held σ̂ over Ts: x_2' = a x_2 + b x_1 + c σ̂ with
/// a = e^{−ω_f Ts}, b = ω_f Ts a, c = 1 − a − b (x_1 relaxing towards σ̂ over the period).
#[inline]
fn second_section(omega_f: f64, ts: f64) -> [f64; 3] {
    let x = omega_f * ts;
    let a = (-x).exp();
    let b = x * a;
    // 1 − a − b without the cancellation of 1 − a for small x.
    [a, b, -(-x).exp_m1() - b]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// check() accepts the defaults and +∞ motor limits, and refuses zero, negative, NaN and
    /// infinite a_s and cutoff and zero, negative and NaN motor limits, each with a one-line message.
    #[test]
    fn params_refuse_bad_values() {
        assert_eq!(L1Params::default().check(), Ok(()));
        let unlimited = L1Params {
            motor_limits: Some([f64::INFINITY, 300.0, 300.0]),
            ..L1Params::default()
        };
        assert_eq!(unlimited.check(), Ok(()));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for (p, name) in [
                (
                    L1Params {
                        a_s: bad,
                        ..L1Params::default()
                    },
                    "a_s",
                ),
                (
                    L1Params {
                        cutoff_hz: bad,
                        ..L1Params::default()
                    },
                    "cutoff_hz",
                ),
            ] {
                let err = p.check().unwrap_err();
                assert!(
                    matches!(err, L1Error::NotPositive { name: n, .. } if n == name),
                    "{err}"
                );
                assert!(!err.to_string().contains('\n'));
                assert!(err.to_string().contains(name));
            }
        }
        for bad in [0.0, -1.0, f64::NAN, f64::NEG_INFINITY] {
            let p = L1Params {
                motor_limits: Some([30.0, 300.0, bad]),
                ..L1Params::default()
            };
            let err = p.check().unwrap_err();
            assert!(
                matches!(
                    err,
                    L1Error::BadMotorLimit {
                        motor: "omega_B",
                        ..
                    }
                ),
                "{err}"
            );
        }
        for order in [0, 3] {
            let err = L1Params {
                order,
                ..L1Params::default()
            }
            .check()
            .unwrap_err();
            assert_eq!(err, L1Error::BadOrder(order));
            assert_eq!(
                err.to_string(),
                format!("L1 parameter order = {order} is not 1 or 2")
            );
        }
        assert_eq!(
            L1Params {
                a_s: -2.0,
                ..L1Params::default()
            }
            .check()
            .unwrap_err()
            .to_string(),
            "L1 parameter a_s = -2 is not a finite number > 0"
        );
    }

    /// β = a_s Ts/(e^{a_s Ts} − 1): 1 − a_s Ts/2 to first order, → 1 as Ts → 0.
    #[test]
    fn settled_ratio_is_the_fixed_point_of_the_law() {
        let p = L1Params::default();
        let ts = 1.0 / 400.0;
        let b = p.settled_ratio(ts);
        assert!((b - (1.0 - p.a_s * ts / 2.0)).abs() < (p.a_s * ts).powi(2));
        // The law's fixed point: ẽ = −Ts σ after a step of σ, σ̂ = Φ⁻¹ e^{A_s Ts} Ts σ.
        let x = -p.a_s * ts;
        let phi = -x.exp_m1() / p.a_s;
        assert!((x.exp() * ts / phi - b).abs() < 1e-15);
        assert!((p.settled_ratio(1e-9) - 1.0).abs() < 1e-8);
    }
}
