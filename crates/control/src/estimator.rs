//! State estimation of the joint angles: the Unscented Kalman filter the paper's hardware closes its
//! loop on (Section IV, Fig. 7, acknowledgments) and an interacting-multiple-model filter over the
//! spreader configurations, the "filter specifically designed for hybrid systems" its Section IV asks
//! for.
//!
//! Both filters estimate θ = (θ0, θ1, θ2). Their process model is the joint-rate model of
//! Eq. (18)–(21) driven by the motor speeds ω:
//!
//! ```text
//! θ_{k+1} = θ_k + Δt · f_σ(θ_k, ω_k),
//! f_σ(θ, ω) = (i0 ω0, i_A r_A ω_A / (d_AC sin ν_A), (n_σ i_A r_A ω_A + i_B r_B ω_B) / (d_FG sin ν_F)),
//! ```
//!
//! which is piecewise in θ through the spreader configuration σ = (σ_A, σ_B) (Tables I–II): the
//! [`Ukf`] evaluates each sigma point in the configuration at its own θ (or, as a studied
//! simplification, all of them in the configuration of the mean, [`ConfigPolicy::Mean`]); the
//! [`Imm`] runs one filter per configuration and weighs them by how well each explains the encoders.
//!
//! The joint encoders measure θ itself (z = θ + n), so the unscented update of a linear measurement
//! is exactly the Kalman update; it is written as such. Every step is allocation-free: the state is
//! three numbers and a 3×3 covariance on the stack.

use crate::cables::{cable_a_in, cable_b_in, CableAConfig, CableBConfig};
use crate::law::Cables;
use crate::model::{AnalyticModel, CableState};
use nalgebra::{Matrix3, Vector3};

/// Why an estimator's parameters were refused: the parameter and its value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EstimatorError {
    /// A noise standard deviation or density is negative or not finite.
    #[error("estimator {what} = {value} must be a finite value ≥ 0")]
    Noise {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A sigma-point parameter is outside its range.
    #[error("sigma-point parameter {what} = {value} must be {range}")]
    Sigma {
        /// Which parameter (α, β or κ).
        what: &'static str,
        /// Its value.
        value: f64,
        /// Its range.
        range: &'static str,
    },
    /// An IMM parameter is outside its range.
    #[error("IMM parameter {what} = {value} must be {range}")]
    Imm {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
        /// Its range.
        range: &'static str,
    },
}

/// The estimate of the joint state at one instant: θ̂, θ̂̇, their covariance, and the spreader
/// configuration the filter believes the crane is in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// θ̂ (rad).
    pub theta: [f64; 3],
    /// θ̂̇ = f_σ(θ̂, ω) (rad/s), Eq. (18)–(20) at the estimate and the last input.
    pub theta_dot: [f64; 3],
    /// Covariance of θ̂ (rad²).
    pub cov: [[f64; 3]; 3],
    /// Configuration of cable A the filter believes (Table I).
    pub config_a: CableAConfig,
    /// Configuration of cable B the filter believes (Table II).
    pub config_b: CableBConfig,
}

impl Estimate {
    /// Standard deviation of each θ̂_i (rad): the square roots of the covariance's diagonal.
    pub fn std(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.cov[i][i].max(0.0).sqrt())
    }
}

/// A joint-state estimator in the loop: the sensors' readings in, θ̂ and its covariance out. The
/// runner calls [`Estimator::predict`] once per control period with the motor speeds, then
/// [`Estimator::update_joints`] when an encoder sample arrived, then reads [`Estimator::estimate`].
pub trait Estimator {
    /// Its name in reports (`ukf`, `hybrid`).
    fn name(&self) -> &'static str;
    /// Start at θ̂ = `theta0` with standard deviations `std0` (rad).
    fn reset(&mut self, theta0: &[f64; 3], std0: &[f64; 3]);
    /// Propagate over `dt` (s) with motor speeds `omega` (rad/s) held, Eq. (18)–(21).
    fn predict(&mut self, omega: &[f64; 3], dt: f64);
    /// Correct with a joint-encoder sample `z` (rad).
    fn update_joints(&mut self, z: &[f64; 3]);
    /// The current estimate.
    fn estimate(&self) -> Estimate;
}

/// The noise the filters assume: the encoders' and the input's, from the sensor declarations and
/// the motor model, plus the process model's own error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseModel {
    /// Joint-encoder noise σ_z per joint (rad), quantization included (q/√12 in quadrature).
    pub encoder_std: [f64; 3],
    /// Uncertainty σ_ω of the motor speeds that drive the prediction (rad/s at the motor): the
    /// speed readings' noise, or the speed error δ̄ of Assumption 5 when the commands drive it.
    pub input_std: [f64; 3],
    /// Power spectral density q of the joint-rate model error per joint (rad²/s): the geometric
    /// tolerance of Assumption 4 and the cables' stretch, as white noise on θ̇.
    pub rate_psd: [f64; 3],
}

impl NoiseModel {
    /// Check that every value is finite and ≥ 0.
    pub fn check(&self) -> Result<(), EstimatorError> {
        let groups: [(&'static str, &[f64; 3]); 3] = [
            ("encoder noise σ_z (rad)", &self.encoder_std),
            ("input noise σ_ω (rad/s)", &self.input_std),
            ("rate noise density q (rad²/s)", &self.rate_psd),
        ];
        for (what, v) in groups {
            for &value in v {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(EstimatorError::Noise { what, value });
                }
            }
        }
        Ok(())
    }
}

/// The scaled unscented transform's parameters (Julier's scaling, Van der Merwe's weights):
/// λ = α²(n + κ) − n, sigma points x̂ ± √(n + λ)·(columns of √P), W₀ᵐ = λ/(n + λ),
/// W₀ᶜ = W₀ᵐ + 1 − α² + β, Wᵢ = 1/(2(n + λ)), with n = 3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SigmaParams {
    /// α ∈ (0, 1]: the spread of the sigma points about the mean.
    pub alpha: f64,
    /// β ≥ 0: prior knowledge of the distribution (2 is optimal for a Gaussian).
    pub beta: f64,
    /// κ > −n: secondary scaling.
    pub kappa: f64,
}

impl SigmaParams {
    /// α = 1, β = 2, κ = 0: λ = 0, so the six sigma points sit at ±√3 σ, where they straddle a
    /// switch surface whenever the estimate is within √3 σ of it, and W₀ᵐ = 0 (no negative weight).
    /// A small α (10⁻³, common elsewhere) would put them at ±√3·10⁻³ σ: each would then sit in the
    /// configuration of the mean, which is the simplification this project studies separately
    /// ([`ConfigPolicy::Mean`]).
    pub const DEFAULT: SigmaParams = SigmaParams {
        alpha: 1.0,
        beta: 2.0,
        kappa: 0.0,
    };

    /// Check α ∈ (0, 1], β ≥ 0, κ > −3.
    pub fn check(&self) -> Result<(), EstimatorError> {
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return Err(EstimatorError::Sigma {
                what: "α",
                value: self.alpha,
                range: "in (0, 1]",
            });
        }
        if !(self.beta >= 0.0 && self.beta.is_finite()) {
            return Err(EstimatorError::Sigma {
                what: "β",
                value: self.beta,
                range: "finite and ≥ 0",
            });
        }
        if !(self.kappa > -3.0 && self.kappa.is_finite()) {
            return Err(EstimatorError::Sigma {
                what: "κ",
                value: self.kappa,
                range: "finite and > −3",
            });
        }
        Ok(())
    }

    fn weights(&self) -> Weights {
        let n = 3.0;
        let lambda = self.alpha * self.alpha * (n + self.kappa) - n;
        let c = n + lambda;
        let wm0 = lambda / c;
        Weights {
            gamma: c.sqrt(),
            wm0,
            wc0: wm0 + 1.0 - self.alpha * self.alpha + self.beta,
            wi: 1.0 / (2.0 * c),
        }
    }
}

impl Default for SigmaParams {
    fn default() -> Self {
        SigmaParams::DEFAULT
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Weights {
    gamma: f64,
    wm0: f64,
    wc0: f64,
    wi: f64,
}

/// Where the process model takes the spreader configuration of each sigma point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigPolicy {
    /// Each sigma point in the configuration at its own θ (the switch surfaces are honoured inside
    /// the spread of the estimate).
    PerSigmaPoint,
    /// Every sigma point in the configuration at the mean θ̂ (one configuration per step).
    Mean,
}

/// The process model: Eq. (18)–(21) on the belief's cable geometry (point pulleys or sheaves).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateModel {
    model: AnalyticModel,
    cables: Cables,
}

impl RateModel {
    /// The joint-rate model of `model` with the cables evaluated in `cables`.
    pub fn new(model: AnalyticModel, cables: Cables) -> Self {
        RateModel { model, cables }
    }

    /// The spreader configurations at θ (Tables I–II, in the belief's geometry).
    #[inline]
    pub fn configs(&self, theta: &[f64; 3]) -> (CableAConfig, CableBConfig) {
        match &self.cables {
            Cables::Point => self.model.configs(theta[1], theta[2]),
            Cables::Sheave(m) => m.configs(theta[1], theta[2]),
        }
    }

    /// Both cables at θ in the configurations `ca`, `cb`, valid there or not (Eq. 2, 36).
    #[inline]
    fn cables_in(&self, theta: &[f64; 3], ca: CableAConfig, cb: CableBConfig) -> CableState {
        match &self.cables {
            Cables::Point => CableState {
                a: cable_a_in(&self.model.s, theta[1], ca),
                b: cable_b_in(&self.model.s, theta[1], theta[2], cb),
            },
            Cables::Sheave(m) => CableState {
                a: m.cable_a_in(theta[1], ca).to_cable_a(&m.s),
                b: m.cable_b_in(theta[1], theta[2], cb).to_cable_b(&m.s),
            },
        }
    }

    /// θ̇ = f_σ(θ, ω) in the configuration σ = (`ca`, `cb`), Eq. (18)–(20).
    #[inline]
    pub fn rates_in(
        &self,
        theta: &[f64; 3],
        omega: &[f64; 3],
        ca: CableAConfig,
        cb: CableBConfig,
    ) -> [f64; 3] {
        self.model
            .joint_rates_at(&self.cables_in(theta, ca, cb), omega)
    }

    /// θ̇ = f_σ(θ)(θ, ω) in the configuration at θ itself, Eq. (18)–(21).
    #[inline]
    pub fn rates(&self, theta: &[f64; 3], omega: &[f64; 3]) -> [f64; 3] {
        let (ca, cb) = self.configs(theta);
        self.rates_in(theta, omega, ca, cb)
    }

    /// ∂θ̇/∂ω at θ in σ: θ̇ is linear in ω (Eq. 18–20), so column j is f_σ(θ, e_j).
    fn input_jacobian(&self, theta: &[f64; 3], ca: CableAConfig, cb: CableBConfig) -> Matrix3<f64> {
        let c = self.cables_in(theta, ca, cb);
        let mut j = Matrix3::zeros();
        for col in 0..3 {
            let mut e = [0.0; 3];
            e[col] = 1.0;
            let r = self.model.joint_rates_at(&c, &e);
            for row in 0..3 {
                j[(row, col)] = r[row];
            }
        }
        j
    }
}

/// A Gaussian belief in θ: its mean and covariance.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Gaussian {
    x: Vector3<f64>,
    p: Matrix3<f64>,
}

impl Gaussian {
    fn at(theta0: &[f64; 3], std0: &[f64; 3]) -> Self {
        Gaussian {
            x: Vector3::from(*theta0),
            p: Matrix3::from_diagonal(&Vector3::from(std0.map(|s| s * s))),
        }
    }

    fn theta(&self) -> [f64; 3] {
        [self.x[0], self.x[1], self.x[2]]
    }
}

/// Lower Cholesky factor of a symmetric 3×3 matrix, made positive definite by a floor on the pivots
/// (a covariance that round-off pushed indefinite keeps a tiny spread instead of failing).
fn cholesky3(p: &Matrix3<f64>) -> Matrix3<f64> {
    const FLOOR: f64 = 1e-30;
    let mut l = Matrix3::zeros();
    for j in 0..3 {
        let mut d = p[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        let ljj = d.max(FLOOR).sqrt();
        l[(j, j)] = ljj;
        for i in (j + 1)..3 {
            let mut s = p[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / ljj;
        }
    }
    l
}

/// The process noise over `dt`: Q = Δt² J Σ_ω Jᵀ + Δt diag(q), with J = ∂θ̇/∂ω at the mean.
fn process_noise(
    rates: &RateModel,
    noise: &NoiseModel,
    theta: &[f64; 3],
    ca: CableAConfig,
    cb: CableBConfig,
    dt: f64,
) -> Matrix3<f64> {
    let j = rates.input_jacobian(theta, ca, cb);
    let s_omega = Matrix3::from_diagonal(&Vector3::from(noise.input_std.map(|s| s * s)));
    let q = Matrix3::from_diagonal(&Vector3::from(noise.rate_psd));
    j * s_omega * j.transpose() * (dt * dt) + q * dt
}

/// The unscented prediction of `g` through θ ↦ θ + Δt f(θ, ω), each sigma point in the
/// configuration `config_of` gives it, plus the process noise `q`.
fn unscented_predict(
    g: &Gaussian,
    w: &Weights,
    rates: &RateModel,
    omega: &[f64; 3],
    dt: f64,
    config_of: impl Fn(&[f64; 3]) -> (CableAConfig, CableBConfig),
    q: &Matrix3<f64>,
) -> Gaussian {
    let l = cholesky3(&g.p) * w.gamma;
    let propagate = |x: Vector3<f64>| -> Vector3<f64> {
        let th = [x[0], x[1], x[2]];
        let (ca, cb) = config_of(&th);
        let r = rates.rates_in(&th, omega, ca, cb);
        x + Vector3::from(r) * dt
    };
    let mut ys = [Vector3::zeros(); 7];
    ys[0] = propagate(g.x);
    for i in 0..3 {
        let col = l.column(i).into_owned();
        ys[1 + i] = propagate(g.x + col);
        ys[4 + i] = propagate(g.x - col);
    }
    let mut mean = ys[0] * w.wm0;
    for y in &ys[1..] {
        mean += y * w.wi;
    }
    let d0 = ys[0] - mean;
    let mut p = d0 * d0.transpose() * w.wc0;
    for y in &ys[1..] {
        let d = y - mean;
        p += d * d.transpose() * w.wi;
    }
    p += q;
    Gaussian {
        x: mean,
        p: (p + p.transpose()) * 0.5,
    }
}

/// The Kalman update of `g` with z = θ + n, n ~ N(0, diag(σ_z²)) (Joseph form); returns the
/// posterior and the log-likelihood of the innovation, ln N(z − θ̂; 0, S).
fn kalman_update(g: &Gaussian, z: &[f64; 3], encoder_std: &[f64; 3]) -> (Gaussian, f64) {
    let r = Matrix3::from_diagonal(&Vector3::from(encoder_std.map(|s| s * s)));
    let s = g.p + r;
    let nu = Vector3::from(*z) - g.x;
    let Some(s_inv) = s.try_inverse() else {
        return (*g, f64::NEG_INFINITY);
    };
    let k = g.p * s_inv;
    let i_k = Matrix3::identity() - k;
    let p = i_k * g.p * i_k.transpose() + k * r * k.transpose();
    let det = s.determinant();
    let m = (nu.transpose() * s_inv * nu)[0];
    let ll = -0.5 * (m + det.max(f64::MIN_POSITIVE).ln() + 3.0 * (std::f64::consts::TAU).ln());
    (
        Gaussian {
            x: g.x + k * nu,
            p: (p + p.transpose()) * 0.5,
        },
        ll,
    )
}

fn to_cov(p: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| p[(i, j)]))
}

/// The paper's kind of filter: an Unscented Kalman filter on θ with the piecewise joint-rate
/// process model of Eq. (18)–(21) and the joint encoders as its measurements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ukf {
    rates: RateModel,
    noise: NoiseModel,
    sigma: SigmaParams,
    w: Weights,
    policy: ConfigPolicy,
    g: Gaussian,
    omega: [f64; 3],
}

impl Ukf {
    /// A filter on the belief `rates` with the noise `noise`, the sigma points `sigma` and the
    /// configuration policy `policy`, at θ̂ = 0 with unit covariance until [`Estimator::reset`].
    pub fn new(
        rates: RateModel,
        noise: NoiseModel,
        sigma: SigmaParams,
        policy: ConfigPolicy,
    ) -> Result<Self, EstimatorError> {
        noise.check()?;
        sigma.check()?;
        Ok(Ukf {
            rates,
            noise,
            sigma,
            w: sigma.weights(),
            policy,
            g: Gaussian::at(&[0.0; 3], &[1.0; 3]),
            omega: [0.0; 3],
        })
    }

    /// The sigma-point parameters.
    pub fn sigma(&self) -> SigmaParams {
        self.sigma
    }

    /// The noise the filter assumes.
    pub fn noise(&self) -> NoiseModel {
        self.noise
    }
}

impl Estimator for Ukf {
    fn name(&self) -> &'static str {
        "ukf"
    }

    fn reset(&mut self, theta0: &[f64; 3], std0: &[f64; 3]) {
        self.g = Gaussian::at(theta0, std0);
        self.omega = [0.0; 3];
    }

    fn predict(&mut self, omega: &[f64; 3], dt: f64) {
        self.omega = *omega;
        let th = self.g.theta();
        let (ca, cb) = self.rates.configs(&th);
        let q = process_noise(&self.rates, &self.noise, &th, ca, cb, dt);
        let rates = &self.rates;
        self.g = match self.policy {
            ConfigPolicy::PerSigmaPoint => {
                unscented_predict(&self.g, &self.w, rates, omega, dt, |t| rates.configs(t), &q)
            }
            ConfigPolicy::Mean => {
                unscented_predict(&self.g, &self.w, rates, omega, dt, |_| (ca, cb), &q)
            }
        };
    }

    fn update_joints(&mut self, z: &[f64; 3]) {
        self.g = kalman_update(&self.g, z, &self.noise.encoder_std).0;
    }

    fn estimate(&self) -> Estimate {
        let th = self.g.theta();
        let (ca, cb) = self.rates.configs(&th);
        Estimate {
            theta: th,
            theta_dot: self.rates.rates_in(&th, &self.omega, ca, cb),
            cov: to_cov(&self.g.p),
            config_a: ca,
            config_b: cb,
        }
    }
}

/// The spreader configurations the IMM runs a filter for: every pair (σ_A, σ_B) of Tables I–II.
pub const MODES: [(CableAConfig, CableBConfig); 6] = [
    (CableAConfig::A, CableBConfig::A),
    (CableAConfig::A, CableBConfig::B),
    (CableAConfig::A, CableBConfig::C),
    (CableAConfig::B, CableBConfig::A),
    (CableAConfig::B, CableBConfig::B),
    (CableAConfig::B, CableBConfig::C),
];

/// The IMM's parameters: where a switch may happen and how readily.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImmParams {
    /// Half-width w (rad) of the band about each believed switch surface (θ1*, θ2*, θ2**) in which
    /// the crane may be in either adjacent configuration: the belief's transition angles are off
    /// the crane's by the tolerance of Assumption 4 and the sheaves' radius.
    pub band: f64,
    /// Probability p per second that the crane changes to an adjacent configuration while the
    /// estimate is inside the band (the Markov chain's rate).
    pub switch_rate: f64,
    /// Mode probability below which a mode is dropped until the band brings it back.
    pub floor: f64,
}

impl ImmParams {
    /// w = 5°, p = 5 /s, floor 10⁻⁶: the band covers the 3.4° by which the LSMS-L35's 20 mm sheaves
    /// move θ2* from its point-pulley value (the point belief of the hardware profile).
    pub const DEFAULT: ImmParams = ImmParams {
        band: 5.0 * std::f64::consts::PI / 180.0,
        switch_rate: 5.0,
        floor: 1e-6,
    };

    /// Check w ∈ (0, π/2], p > 0 finite, floor ∈ (0, 0.1).
    pub fn check(&self) -> Result<(), EstimatorError> {
        if !(self.band > 0.0 && self.band <= std::f64::consts::FRAC_PI_2) {
            return Err(EstimatorError::Imm {
                what: "band (rad)",
                value: self.band,
                range: "in (0, π/2]",
            });
        }
        if !(self.switch_rate > 0.0 && self.switch_rate.is_finite()) {
            return Err(EstimatorError::Imm {
                what: "switch rate (1/s)",
                value: self.switch_rate,
                range: "finite and > 0",
            });
        }
        if !(self.floor > 0.0 && self.floor < 0.1) {
            return Err(EstimatorError::Imm {
                what: "floor",
                value: self.floor,
                range: "in (0, 0.1)",
            });
        }
        Ok(())
    }
}

impl Default for ImmParams {
    fn default() -> Self {
        ImmParams::DEFAULT
    }
}

/// The filter designed for the hybrid system: an interacting-multiple-model filter (Blom and
/// Bar-Shalom) over the six spreader configurations of [`MODES`]. Mode m's filter propagates with
/// f_m, the joint rates in configuration m wherever its sigma points are; the modes mix through a
/// Markov chain that allows a change to an adjacent configuration only while the estimate is
/// within the band of a believed switch surface; each mode's probability follows the likelihood of
/// its encoder innovations. The configuration is thus decided by the measurements near a switch,
/// not by the side of the believed surface the mean is on. Outside every band a single mode
/// carries all the probability and the filter is one UKF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Imm {
    rates: RateModel,
    noise: NoiseModel,
    params: ImmParams,
    w: Weights,
    modes: [Gaussian; 6],
    mu: [f64; 6],
    omega: [f64; 3],
}

impl Imm {
    /// An IMM on the belief `rates` with the noise `noise`, sigma points `sigma` and `params`.
    pub fn new(
        rates: RateModel,
        noise: NoiseModel,
        sigma: SigmaParams,
        params: ImmParams,
    ) -> Result<Self, EstimatorError> {
        noise.check()?;
        sigma.check()?;
        params.check()?;
        let mut f = Imm {
            rates,
            noise,
            params,
            w: sigma.weights(),
            modes: [Gaussian::at(&[0.0; 3], &[1.0; 3]); 6],
            mu: [0.0; 6],
            omega: [0.0; 3],
        };
        f.reset(&[0.0; 3], &[1.0; 3]);
        Ok(f)
    }

    /// The probability of each configuration of [`MODES`].
    pub fn mode_probabilities(&self) -> [f64; 6] {
        self.mu
    }

    /// Which configurations of each cable are possible at θ: those on either side of a believed
    /// switch surface within the band, else the one at θ.
    fn allowed(&self, theta: &[f64; 3]) -> [bool; 6] {
        let tr = &self.rates_transitions();
        let w = self.params.band;
        let near = |x: f64, s: f64| (x - s).abs() <= w;
        let (ca, cb) = self.rates.configs(theta);
        let a_ok = |c: CableAConfig| c == ca || near(theta[1], tr.0);
        let b_ok = |c: CableBConfig| {
            c == cb
                || match (cb, c) {
                    (CableBConfig::A, CableBConfig::B) | (CableBConfig::B, CableBConfig::A) => {
                        near(theta[2], tr.1)
                    }
                    (CableBConfig::B, CableBConfig::C) | (CableBConfig::C, CableBConfig::B) => {
                        near(theta[2], tr.2)
                    }
                    _ => false,
                }
        };
        std::array::from_fn(|m| a_ok(MODES[m].0) && b_ok(MODES[m].1))
    }

    /// The believed switch angles (θ1*, θ2*, θ2**) of the rate model's geometry.
    fn rates_transitions(&self) -> (f64, f64, f64) {
        let tr = match &self.rates.cables {
            Cables::Point => self.rates.model.tr,
            Cables::Sheave(m) => m.tr,
        };
        (tr.theta1_star, tr.theta2_star, tr.theta2_star2)
    }

    /// The combined mean and covariance of the modes (the moment-matched mixture).
    fn combined(&self) -> Gaussian {
        let mut x = Vector3::zeros();
        for m in 0..6 {
            x += self.modes[m].x * self.mu[m];
        }
        let mut p = Matrix3::zeros();
        for m in 0..6 {
            if self.mu[m] > 0.0 {
                let d = self.modes[m].x - x;
                p += (self.modes[m].p + d * d.transpose()) * self.mu[m];
            }
        }
        Gaussian { x, p }
    }

    fn most_probable(&self) -> usize {
        let mut best = 0;
        for m in 1..6 {
            if self.mu[m] > self.mu[best] {
                best = m;
            }
        }
        best
    }
}

impl Estimator for Imm {
    fn name(&self) -> &'static str {
        "hybrid"
    }

    fn reset(&mut self, theta0: &[f64; 3], std0: &[f64; 3]) {
        let g = Gaussian::at(theta0, std0);
        self.modes = [g; 6];
        let (ca, cb) = self.rates.configs(theta0);
        self.mu = std::array::from_fn(|m| if MODES[m] == (ca, cb) { 1.0 } else { 0.0 });
        self.omega = [0.0; 3];
    }

    fn predict(&mut self, omega: &[f64; 3], dt: f64) {
        self.omega = *omega;
        let c = self.combined();
        let allowed = self.allowed(&c.theta());
        // The Markov chain over dt: from each mode, p·dt to each allowed adjacent mode (one cable
        // changes), the rest stays; a mode outside the band hands its probability to the allowed
        // mode of the same other cable.
        let p_sw = (self.params.switch_rate * dt).min(0.5);
        let mut pi = [[0.0; 6]; 6];
        for i in 0..6 {
            let mut out = 0.0;
            for j in 0..6 {
                if i != j && allowed[j] && adjacent(MODES[i], MODES[j]) {
                    pi[i][j] = p_sw;
                    out += p_sw;
                }
            }
            if allowed[i] {
                pi[i][i] = 1.0 - out;
            } else {
                // Not possible here: its probability moves to the allowed neighbours (or, if none,
                // to every allowed mode equally).
                let n_adj = (0..6)
                    .filter(|&j| allowed[j] && adjacent(MODES[i], MODES[j]))
                    .count();
                let n_all = allowed.iter().filter(|&&a| a).count().max(1);
                for j in 0..6 {
                    pi[i][j] = if n_adj > 0 {
                        if allowed[j] && adjacent(MODES[i], MODES[j]) {
                            1.0 / n_adj as f64
                        } else {
                            0.0
                        }
                    } else if allowed[j] {
                        1.0 / n_all as f64
                    } else {
                        0.0
                    };
                }
            }
        }
        // Mixing: c̄_j = Σ_i π_ij μ_i; μ_i|j = π_ij μ_i / c̄_j.
        let mut cbar = [0.0; 6];
        for j in 0..6 {
            for i in 0..6 {
                cbar[j] += pi[i][j] * self.mu[i];
            }
        }
        let mut mixed = self.modes;
        for j in 0..6 {
            if cbar[j] < self.params.floor {
                continue;
            }
            let mut x = Vector3::zeros();
            for i in 0..6 {
                x += self.modes[i].x * (pi[i][j] * self.mu[i] / cbar[j]);
            }
            let mut p = Matrix3::zeros();
            for i in 0..6 {
                let wij = pi[i][j] * self.mu[i] / cbar[j];
                if wij > 0.0 {
                    let d = self.modes[i].x - x;
                    p += (self.modes[i].p + d * d.transpose()) * wij;
                }
            }
            mixed[j] = Gaussian { x, p };
        }
        let mut total = 0.0;
        for j in 0..6 {
            if cbar[j] < self.params.floor {
                self.mu[j] = 0.0;
                continue;
            }
            let (ca, cb) = MODES[j];
            let th = mixed[j].theta();
            let q = process_noise(&self.rates, &self.noise, &th, ca, cb, dt);
            self.modes[j] =
                unscented_predict(&mixed[j], &self.w, &self.rates, omega, dt, |_| (ca, cb), &q);
            self.mu[j] = cbar[j];
            total += cbar[j];
        }
        if total > 0.0 {
            for m in &mut self.mu {
                *m /= total;
            }
        }
    }

    fn update_joints(&mut self, z: &[f64; 3]) {
        let mut ll = [f64::NEG_INFINITY; 6];
        let mut best = f64::NEG_INFINITY;
        for m in 0..6 {
            if self.mu[m] > 0.0 {
                let (g, l) = kalman_update(&self.modes[m], z, &self.noise.encoder_std);
                self.modes[m] = g;
                ll[m] = l;
                best = best.max(l);
            }
        }
        if best == f64::NEG_INFINITY {
            return;
        }
        let mut total = 0.0;
        for m in 0..6 {
            if self.mu[m] > 0.0 {
                self.mu[m] *= (ll[m] - best).exp();
                total += self.mu[m];
            }
        }
        for m in &mut self.mu {
            *m /= total;
        }
    }

    fn estimate(&self) -> Estimate {
        let g = self.combined();
        let th = g.theta();
        let (ca, cb) = MODES[self.most_probable()];
        let mut theta_dot = [0.0; 3];
        for m in 0..6 {
            if self.mu[m] > 0.0 {
                let (a, b) = MODES[m];
                let r = self
                    .rates
                    .rates_in(&self.modes[m].theta(), &self.omega, a, b);
                for i in 0..3 {
                    theta_dot[i] += self.mu[m] * r[i];
                }
            }
        }
        Estimate {
            theta: th,
            theta_dot,
            cov: to_cov(&g.p),
            config_a: ca,
            config_b: cb,
        }
    }
}

/// Whether two configurations differ by one switch of one cable (A: a↔b; B: a↔b or b↔c).
fn adjacent(x: (CableAConfig, CableBConfig), y: (CableAConfig, CableBConfig)) -> bool {
    let b_step = |p: CableBConfig, q: CableBConfig| {
        matches!(
            (p, q),
            (CableBConfig::A, CableBConfig::B)
                | (CableBConfig::B, CableBConfig::A)
                | (CableBConfig::B, CableBConfig::C)
                | (CableBConfig::C, CableBConfig::B)
        )
    };
    (x.0 != y.0 && x.1 == y.1) || (x.0 == y.0 && b_step(x.1, y.1))
}
