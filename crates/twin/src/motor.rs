//! Motor models of the twin: ideal (ω = ω_c), first-order lag with speed and acceleration limits, and
//! an additive bounded speed error δ(t), |δ| ≤ δ̄ (Assumption 5). Deterministic from a seed.

use crate::rng::Rng;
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

/// The motors' speeds over one step (rad/s): ω at its end and the mean (1/dt) ∫ ω dt over it.
/// The waist servo turns the waist, and the spools pay out (Eq. 13), at the mean: integrating the
/// end speed instead puts each step's lag transient a step early, a first-order error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorStep {
    /// ω at the end of the step (ω_0, ω_A, ω_B).
    pub omega: [f64; 3],
    /// (1/dt) ∫ ω dt over the step.
    pub mean: [f64; 3],
    /// The mean over the step before (the speeds a reset put the motors at, after a reset): the
    /// spools' rate over the half step before this step's start, which the cable damper averages
    /// with this step's ([`crate::twin`]'s implicit tensions).
    pub previous_mean: [f64; 3],
}

/// State of the three motors (speeds after lag and limits) and the speed-error phases.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motors {
    model: MotorModel,
    max_speed: [f64; 3],
    max_accel: [f64; 3],
    lag: [f64; 3],
    last_mean: [f64; 3],
    phase: [[f64; 3]; 3],
    /// The angular frequencies (2π/period)·FREQS of δ(t)'s three sines (rad/s), formed once: the
    /// same products [`Motors::speed_error`] formed at every call.
    freq: [f64; 3],
    /// The lag's decay e^(−dt/τ) over one step of `decay_dt` (s), kept from the last step of that
    /// length: the twin's step is fixed, so `exp` runs once per run instead of once per step.
    decay: f64,
    /// The step length (s) `decay` belongs to (0 before the first step; a step is > 0).
    decay_dt: f64,
    /// Motors stopped by a fault ([`Motors::stall`]): speed 0 from then on.
    stalled: [bool; 3],
}

impl Motors {
    /// Motors at rest with limits (rad/s, rad/s²) per motor; the phases of δ(t) come from `seed`.
    pub fn new(model: MotorModel, max_speed: [f64; 3], max_accel: [f64; 3], seed: u64) -> Self {
        let mut rng = Rng::new(seed ^ 0x6d6f_746f_7273_0001);
        let mut phase = [[0.0; 3]; 3];
        for row in phase.iter_mut() {
            for p in row.iter_mut() {
                *p = rng.uniform() * TAU;
            }
        }
        let freq = match model {
            MotorModel::Ideal => [0.0; 3],
            MotorModel::FirstOrder { speed_error, .. } => {
                let w = TAU / speed_error.period;
                FREQS.map(|f| w * f)
            }
        };
        Motors {
            model,
            max_speed,
            max_accel,
            lag: [0.0; 3],
            last_mean: [0.0; 3],
            phase,
            freq,
            decay: 0.0,
            decay_dt: 0.0,
            stalled: [false; 3],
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
                // (w·FREQS[k])·t: the product `w * FREQS[k] * t` rounds in that order, so forming
                // w·FREQS[k] once (`freq`) gives the same argument bit for bit.
                let mut s = 0.0;
                for k in 0..3 {
                    s += WEIGHTS[k] * (self.freq[k] * t + self.phase[motor][k]).sin();
                }
                b * s
            }
        }
    }

    /// Advance by `dt` toward the commands `omega_c` (held over the step): the speeds at `t + dt` and
    /// their means over the step, which are what the waist and the spools turn through.
    pub fn advance(&mut self, omega_c: &[f64; 3], t: f64, dt: f64) -> MotorStep {
        let mut step = self.advance_healthy(omega_c, t, dt);
        for i in 0..3 {
            if self.stalled[i] {
                self.lag[i] = 0.0;
                step.omega[i] = 0.0;
                step.mean[i] = 0.0;
            }
        }
        step.previous_mean = self.last_mean;
        self.last_mean = step.mean;
        step
    }

    /// Stall motor `motor` (0 waist, 1 spool A, 2 spool B; fault injection): it stops at once and
    /// turns at speed 0 whatever it is commanded from now on.
    pub fn stall(&mut self, motor: usize) {
        self.stalled[motor] = true;
        self.lag[motor] = 0.0;
    }

    /// Whether motor `motor` is stalled.
    pub fn is_stalled(&self, motor: usize) -> bool {
        self.stalled[motor]
    }

    /// The speed limits (rad/s) the motors saturate at, for the lagged model (URDF `<lsms>`); the
    /// ideal model has none.
    pub fn speed_limits(&self) -> Option<[f64; 3]> {
        match self.model {
            MotorModel::Ideal => None,
            MotorModel::FirstOrder { .. } => Some(self.max_speed),
        }
    }

    /// [`Motors::advance`] of motors without faults (`previous_mean` left for the caller).
    fn advance_healthy(&mut self, omega_c: &[f64; 3], t: f64, dt: f64) -> MotorStep {
        let mut out = MotorStep {
            omega: *omega_c,
            mean: *omega_c,
            previous_mean: self.last_mean,
        };
        if let MotorModel::FirstOrder { tau, .. } = self.model {
            let a = if tau > 0.0 { self.decay(tau, dt) } else { 0.0 };
            for i in 0..3 {
                let target = omega_c[i].clamp(-self.max_speed[i], self.max_speed[i]);
                let lagged = target + (self.lag[i] - target) * a;
                let dmax = self.max_accel[i] * dt;
                let change = lagged - self.lag[i];
                let next = self.lag[i] + change.clamp(-dmax, dmax);
                // The lag's exact mean, target + (ω − target) τ (1 − e^(−dt/τ))/dt, or the
                // midpoint of a ramp at the acceleration limit.
                let mean = if tau > 0.0 && change.abs() <= dmax {
                    target + (self.lag[i] - target) * tau * (1.0 - a) / dt
                } else {
                    0.5 * (self.lag[i] + next)
                };
                self.lag[i] = next;
                out.omega[i] = next + self.speed_error(i, t + dt);
                // δ(t) is smooth: its mean over the step is its mid-step value to O(dt²).
                out.mean[i] = mean + self.speed_error(i, t + 0.5 * dt);
            }
        }
        out
    }

    /// e^(−dt/τ), computed when the step length changes and kept otherwise.
    fn decay(&mut self, tau: f64, dt: f64) -> f64 {
        if dt != self.decay_dt {
            self.decay = (-dt / tau).exp();
            self.decay_dt = dt;
        }
        self.decay
    }

    /// Set the lagged speeds (e.g. when the twin is put at rest).
    pub fn reset(&mut self, omega: [f64; 3]) {
        self.lag = omega;
        self.last_mean = omega;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lag model stepped in `n` equal parts from the state of `motors`: the mean of its speeds
    /// over the parts (each part's end speed), and the end speeds.
    fn fine(
        motors: &Motors,
        omega_c: &[f64; 3],
        t: f64,
        dt: f64,
        n: usize,
    ) -> ([f64; 3], [f64; 3]) {
        let mut m = *motors;
        let mut sum = [0.0; 3];
        let mut end = [0.0; 3];
        for k in 0..n {
            let s = m.advance(omega_c, t + dt * k as f64 / n as f64, dt / n as f64);
            for i in 0..3 {
                sum[i] += s.omega[i] / n as f64;
            }
            end = s.omega;
        }
        (sum, end)
    }

    #[test]
    fn the_step_mean_is_the_integral_of_the_lagged_speed() {
        let model = MotorModel::FirstOrder {
            tau: 0.015,
            speed_error: SpeedError {
                bound: [0.02, 0.5, 0.5],
                period: 0.5,
            },
        };
        // Motor 1 is far from its command and hits the acceleration limit; 0 and 2 follow the lag.
        let mut motors = Motors::new(model, [1.0, 300.0, 300.0], [10.0, 100.0, 1e6], 7);
        motors.reset([0.2, 0.0, -40.0]);
        let omega_c = [-0.3, 250.0, 30.0];
        let (t, dt) = (0.3, 1.0 / 400.0);
        let (mean, end) = fine(&motors, &omega_c, t, dt, 20_000);
        let step = motors.advance(&omega_c, t, dt);
        // Motor 2's lag moves it by about 11 rad/s in the step: its mean is far from its end speed.
        assert!((step.mean[2] - step.omega[2]).abs() > 3.0);
        for i in 0..3 {
            let scale = omega_c[i].abs().max(1.0);
            assert!(
                (step.mean[i] - mean[i]).abs() < 1e-4 * scale,
                "motor {i}: mean {} vs the fine integral {}",
                step.mean[i],
                mean[i]
            );
            assert!(
                (step.omega[i] - end[i]).abs() < 1e-3 * scale,
                "motor {i}: end speed"
            );
        }
        // Ideal motors turn at the command throughout.
        let mut ideal = Motors::new(MotorModel::Ideal, [1.0; 3], [1.0; 3], 1);
        let s = ideal.advance(&omega_c, t, dt);
        assert_eq!((s.omega, s.mean), (omega_c, omega_c));
    }
}
