//! What the crane can know of its load: the payload's mass estimated from what a real crane senses
//! (the spool tension readings and the joint encoders of [`Readings`]), never the true state.
//!
//! At rest, by virtual work, the cables' generalized forces balance gravity's: for the shoulder and
//! the elbow (j = 1, 2), Σ_c T_c ∂ℓ_c/∂θ_j = g Σ_i m_i ∂z_i/∂θ_j, the sum over the arm's and the
//! forearm's centres of mass and the payload m at K (z down in {G}). The right side is linear in m,
//! so each reading gives the least-squares mass of the two joints' equations. The cable-length
//! gradients ∂ℓ/∂θ are those of the cable model the estimator is given: the sheaves of the crane's
//! pulley radii (the wrap geometry of the twin, [`SheaveModel`]) or the paper's point pulleys
//! (Eq. 14, 36). A first-order low-pass of time constant τ smooths the cables' dynamics and the
//! sensors' noise out of the estimate; in motion the links' accelerations load the cables too, so
//! the estimate is exact only at rest.

use crate::geometry::{link_frames, CranePoints, Vec3};
use crate::model::AnalyticModel;
use crate::readings::Readings;
use crate::sheave::SheaveModel;
use crate::statics::LinkMass;

/// The cable-length gradients an estimator uses: the paper's point pulleys, or sheaves.
#[derive(Clone, Debug)]
#[allow(
    clippy::large_enum_variant,
    reason = "one value per estimator, built once per crane: boxing the sheave model would only add an indirection per reading"
)]
pub enum LengthGradients {
    /// Point pulleys (Eq. 14, 36).
    Point(AnalyticModel),
    /// Sheaves of finite radius.
    Sheave(SheaveModel),
}

impl LengthGradients {
    /// (∂ℓ_A/∂θ1, ∂ℓ_B/∂θ1, ∂ℓ_B/∂θ2) at (θ1, θ2) (m/rad); ℓ_A does not depend on θ2.
    fn at(&self, theta1: f64, theta2: f64) -> [f64; 3] {
        match self {
            LengthGradients::Point(m) => {
                let c = m.cables(theta1, theta2);
                [
                    c.a.rate(&m.s, 1.0),
                    c.b.rate(&m.s, 1.0, 0.0),
                    c.b.rate(&m.s, 0.0, 1.0),
                ]
            }
            LengthGradients::Sheave(m) => {
                let c = m.sheaves(theta1, theta2);
                [c.a.rate(1.0), c.b.rate(1.0, 0.0), c.b.rate(0.0, 1.0)]
            }
        }
    }
}

/// The payload-mass estimator of a crane (see the module documentation). Allocation-free.
#[derive(Clone, Debug)]
pub struct PayloadEstimator {
    points: CranePoints,
    cables: LengthGradients,
    arm: LinkMass,
    forearm: LinkMass,
    gravity: f64,
    tau_s: f64,
    estimate: Option<f64>,
    last_t: f64,
}

impl PayloadEstimator {
    /// The estimator of the crane `points` with the cable model `cables` and the links `arm`,
    /// `forearm` in gravity `gravity` (m/s²), with the low-pass time constant `tau_s` (s; 0 for
    /// none).
    pub fn new(
        points: CranePoints,
        cables: LengthGradients,
        arm: LinkMass,
        forearm: LinkMass,
        gravity: f64,
        tau_s: f64,
    ) -> Self {
        PayloadEstimator {
            points,
            cables,
            arm,
            forearm,
            gravity,
            tau_s: tau_s.max(0.0),
            estimate: None,
            last_t: f64::NAN,
        }
    }

    /// The least-squares mass (kg) of one reading at its encoder angles; `None` without tension
    /// readings (NaN), or without gravity or lever on the payload.
    pub fn instant(&self, r: &Readings) -> Option<f64> {
        if !(r.tension.iter().all(|t| t.is_finite()) && self.gravity > 0.0) {
            return None;
        }
        let [ga1, gb1, gb2] = self.cables.at(r.theta[1], r.theta[2]);
        let cable = [r.tension[0] * ga1 + r.tension[1] * gb1, r.tension[1] * gb2];
        // ∂z/∂θ1 and ∂z/∂θ2 of a point p of the arm (forearm = false) or the forearm.
        let [_, (r1, c), (r2, g)] = link_frames(&self.points, &r.theta);
        let z = Vec3::z();
        let dz = |p: Vec3, forearm: bool| {
            let d1 = (r1 * z).cross(&(p - c)).z;
            let d2 = if forearm {
                (r2 * z).cross(&(p - g)).z
            } else {
                0.0
            };
            [d1, d2]
        };
        let arm = dz(c + r1 * self.arm.com, false);
        let fore = dz(g + r2 * self.forearm.com, true);
        let k = dz(g + r2 * self.points.k, true);
        let links = [
            self.arm.mass * arm[0] + self.forearm.mass * fore[0],
            self.arm.mass * arm[1] + self.forearm.mass * fore[1],
        ];
        let norm2 = k[0] * k[0] + k[1] * k[1];
        if !(norm2 > 0.0) {
            return None;
        }
        let rest = [
            cable[0] / self.gravity - links[0],
            cable[1] / self.gravity - links[1],
        ];
        Some((rest[0] * k[0] + rest[1] * k[1]) / norm2)
    }

    /// Update with a reading: the filtered estimate (kg), `None` until the first usable reading.
    pub fn update(&mut self, r: &Readings) -> Option<f64> {
        let Some(m) = self.instant(r) else {
            return self.estimate;
        };
        self.estimate = Some(match self.estimate {
            Some(prev) if self.tau_s > 0.0 && r.t > self.last_t => {
                let a = 1.0 - (-(r.t - self.last_t) / self.tau_s).exp();
                prev + a * (m - prev)
            }
            _ => m,
        });
        self.last_t = r.t;
        self.estimate
    }

    /// The current estimate (kg), if any.
    pub fn estimate(&self) -> Option<f64> {
        self.estimate
    }
}
