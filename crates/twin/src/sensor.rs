//! Joint-angle sensors of the twin: optional Gaussian noise and encoder quantization, deterministic
//! from a seed (a small splitmix64 generator, no global state).

/// Deterministic 64-bit generator (splitmix64), used for sensor noise and speed-error phases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal N(0, 1) by Box–Muller (one of the pair).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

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
                    SplitMix64::new(
                        seed ^ 0x5e45_0000_0000_0000 ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15),
                    )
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
