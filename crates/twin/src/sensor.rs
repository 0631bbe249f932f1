//! Joint-angle sensors of the twin: optional Gaussian noise and encoder quantization, deterministic
//! from a seed ([`crate::rng::Rng`], no global state).

use crate::rng::Rng;

/// Rate (Hz) of the state estimator's samples whose noise the sensors report: the paper's control
/// rate, so every control tick sees a fresh draw whatever the physics rate.
pub const NOISE_HZ: f64 = 400.0;

/// Joint-angle sensor model: θ_sensed = q·round((θ + n)/q) with n ~ N(0, σ²) per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorModel {
    /// Noise standard deviation σ per joint (rad); 0 = none.
    pub noise_std: [f64; 3],
    /// Encoder quantum q per joint (rad); 0 = none.
    pub quantization: [f64; 3],
}

impl SensorModel {
    /// Exact sensors (no noise, no quantization).
    pub const EXACT: SensorModel = SensorModel {
        noise_std: [0.0; 3],
        quantization: [0.0; 3],
    };

    /// The sensed angles for true angles `theta` at time `t` (s): the noise is the draw of the
    /// estimator's sample nearest `t` (samples at [`NOISE_HZ`]; each sample's draw depends only on
    /// `seed` and its index), so the realization is the same at every physics rate.
    pub fn sense(&self, theta: &[f64; 3], seed: u64, t: f64) -> [f64; 3] {
        let mut out = *theta;
        let mut rng = None;
        for i in 0..3 {
            if self.noise_std[i] > 0.0 {
                let r = rng.get_or_insert_with(|| {
                    let k = (t * NOISE_HZ).round() as i64 as u64;
                    Rng::stream(seed ^ 0x5e45_0000_0000_0000, k)
                });
                out[i] += self.noise_std[i] * r.normal();
            }
            let q = self.quantization[i];
            if q > 0.0 {
                out[i] = q * (out[i] / q).round();
            }
        }
        out
    }
}

impl Default for SensorModel {
    fn default() -> Self {
        SensorModel::EXACT
    }
}
