//! Motor models of the twin: ideal (ω = ω_c), first-order lag with speed and acceleration limits, and
//! an additive bounded speed error δ(t), |δ| ≤ δ̄ (Assumption 5). Deterministic from a seed.

use crate::sensor::SplitMix64;
use std::f64::consts::TAU;

/// Bounded additive motor speed error δ(t) of Assumption 5: a sum of three sines per motor whose
/// amplitudes sum to δ̄, so |δ_i(t)| ≤ δ̄_i at every t; phases are drawn from the twin's seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedError {
    /// δ̄ per motor (ω_0, ω_A, ω_B), rad/s.
    pub bound: [f64; 3],
    /// Period of the slowest sine (s); the others run 2.3× and 3.7× faster.
    pub period: f64,
}

impl SpeedError {
    /// No speed error (δ̄ = 0).
    pub const NONE: SpeedError = SpeedError {
        bound: [0.0; 3],
        period: 1.0,
    };
}

/// Which motor model drives the three motors (waist, spool A, spool B).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MotorModel {
    /// ω = ω_c exactly (no lag, no limits).
    Ideal,
    /// τ ω̇ = sat(ω_c) − ω with |ω| and |ω̇| limited by the URDF `<lsms>` limits, plus δ(t).
    FirstOrder {
        /// Time constant τ (s).
        tau: f64,
        /// The additive speed error δ(t) (Assumption 5).
        speed_error: SpeedError,
    },
}

/// Relative amplitudes of the three sines of δ(t) (they sum to 1).
const WEIGHTS: [f64; 3] = [0.5, 0.3, 0.2];
/// Frequencies of the three sines relative to 1/period.
const FREQS: [f64; 3] = [1.0, 2.3, 3.7];

/// State of the three motors (speeds after lag and limits) and the speed-error phases.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motors {
    model: MotorModel,
    max_speed: [f64; 3],
    max_accel: [f64; 3],
    lag: [f64; 3],
    phase: [[f64; 3]; 3],
}

impl Motors {
    /// Motors at rest with limits (rad/s, rad/s²) per motor; the phases of δ(t) come from `seed`.
    pub fn new(model: MotorModel, max_speed: [f64; 3], max_accel: [f64; 3], seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed ^ 0x6d6f_746f_7273_0001);
        let mut phase = [[0.0; 3]; 3];
        for row in phase.iter_mut() {
            for p in row.iter_mut() {
                *p = rng.uniform() * TAU;
            }
        }
        Motors {
            model,
            max_speed,
            max_accel,
            lag: [0.0; 3],
            phase,
        }
    }

    /// δ_i(t) (rad/s), |δ_i| ≤ δ̄_i (Assumption 5); zero for the ideal model.
    pub fn speed_error(&self, motor: usize, t: f64) -> f64 {
        match self.model {
            MotorModel::Ideal => 0.0,
            MotorModel::FirstOrder { speed_error, .. } => {
                let b = speed_error.bound[motor];
                if b == 0.0 {
                    return 0.0;
                }
                let w = TAU / speed_error.period;
                let mut s = 0.0;
                for k in 0..3 {
                    s += WEIGHTS[k] * (w * FREQS[k] * t + self.phase[motor][k]).sin();
                }
                b * s
            }
        }
    }

    /// Advance by `dt` toward the commands `omega_c` and return the actual speeds at `t + dt`.
    pub fn advance(&mut self, omega_c: &[f64; 3], t: f64, dt: f64) -> [f64; 3] {
        match self.model {
            MotorModel::Ideal => *omega_c,
            MotorModel::FirstOrder { tau, .. } => {
                let a = if tau > 0.0 { (-dt / tau).exp() } else { 0.0 };
                let mut out = [0.0; 3];
                for i in 0..3 {
                    let target = omega_c[i].clamp(-self.max_speed[i], self.max_speed[i]);
                    let lagged = target + (self.lag[i] - target) * a;
                    let dmax = self.max_accel[i] * dt;
                    let next = self.lag[i] + (lagged - self.lag[i]).clamp(-dmax, dmax);
                    self.lag[i] = next;
                    out[i] = next + self.speed_error(i, t + dt);
                }
                out
            }
        }
    }

    /// Set the lagged speeds (e.g. when the twin is put at rest).
    pub fn reset(&mut self, omega: [f64; 3]) {
        self.lag = omega;
    }
}
