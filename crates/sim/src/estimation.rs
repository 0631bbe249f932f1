//! The state estimator in the loop: the twin's joint encoders, delivered at their own rate and
//! latency ([`SensorTiming`]), feed an estimator ([`EstimatorKind`]: none, the paper's kind of UKF,
//! or the IMM over the spreader configurations of [`lsms_control::estimator`]); the law then acts on
//! θ̂ instead of the raw readings. [`Estimation`] is built once per run and advanced once per
//! control tick without allocating.

use crate::sensing::{DelayLine, Sensing};
use lsms_control::estimator::{
    ConfigPolicy, Estimate, Estimator, Imm, ImmParams, NoiseModel, RateModel, SigmaParams, Ukf,
};
use lsms_control::{Controller, Readings};
use lsms_twin::SensorModel;

/// Which estimator the law acts through.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EstimatorKind {
    /// None: the law reads the encoders (as delivered) directly.
    #[default]
    None,
    /// The Unscented Kalman filter ([`Ukf`]).
    Ukf,
    /// The interacting-multiple-model filter over the spreader configurations ([`Imm`]).
    Hybrid,
}

impl EstimatorKind {
    /// Every estimator, in the order reports list them.
    pub const ALL: [EstimatorKind; 3] = [
        EstimatorKind::None,
        EstimatorKind::Ukf,
        EstimatorKind::Hybrid,
    ];

    /// Its name on the command line and in reports.
    pub fn key(self) -> &'static str {
        match self {
            EstimatorKind::None => "none",
            EstimatorKind::Ukf => "ukf",
            EstimatorKind::Hybrid => "hybrid",
        }
    }
}

impl std::str::FromStr for EstimatorKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        EstimatorKind::ALL
            .into_iter()
            .find(|k| k.key() == s)
            .ok_or_else(|| {
                format!(
                    "unknown estimator {:?} (expected none, ukf or hybrid)",
                    lsms_control::quote_input(s)
                )
            })
    }
}

impl std::fmt::Display for EstimatorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.key())
    }
}

/// Which motor speeds drive the filter's prediction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ProcessInput {
    /// The motors' measured speeds (trapezoid over the control period).
    #[default]
    Measured,
    /// The law's commands, held over the period (what a filter without speed readings has).
    Commanded,
}

/// When the joint encoders' samples reach the loop: their rate (≤ the control rate; `None` = every
/// control tick) and their latency (s; the sample the loop gets at t was taken at t − latency, to
/// the control tick).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SensorTiming {
    /// Encoder sample rate (Hz); `None` = the control rate.
    pub encoder_hz: Option<f64>,
    /// Encoder latency (s).
    pub latency_s: f64,
}

/// Everything about the estimation of a run: the estimator, what drives its prediction, where it
/// takes each sigma point's configuration, and the encoders' timing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimationSpec {
    /// The estimator.
    pub kind: EstimatorKind,
    /// The prediction's input.
    pub input: ProcessInput,
    /// The UKF's sigma points' configuration (per sigma point unless studied).
    pub config_from_mean: bool,
    /// The encoders' timing.
    pub timing: SensorTiming,
    /// The filters' memory τ (s; [`FILTER_MEMORY_S`] by default): the process model's error density
    /// is q = σ_z² Δt_z / τ².
    pub memory_s: f64,
}

impl Default for EstimationSpec {
    /// No estimator, measured input, per-sigma-point configurations, encoders at every tick, τ =
    /// [`FILTER_MEMORY_S`].
    fn default() -> Self {
        EstimationSpec {
            kind: EstimatorKind::None,
            input: ProcessInput::Measured,
            config_from_mean: false,
            timing: SensorTiming::default(),
            memory_s: FILTER_MEMORY_S,
        }
    }
}

impl EstimationSpec {
    /// How the estimation is named in reports: `none`, `ukf`, `hybrid`, with any departure from the
    /// defaults (`ukf (commanded input, config from mean, encoders 100 Hz, latency 10 ms)`).
    pub fn describe(&self) -> String {
        let mut parts: Vec<String> = Vec::new();
        if self.kind != EstimatorKind::None && self.input == ProcessInput::Commanded {
            parts.push("commanded input".into());
        }
        if self.kind == EstimatorKind::Ukf && self.config_from_mean {
            parts.push("config from mean".into());
        }
        if let Some(hz) = self.timing.encoder_hz {
            parts.push(format!("encoders {hz} Hz"));
        }
        if self.timing.latency_s > 0.0 {
            parts.push(format!("latency {} ms", self.timing.latency_s * 1e3));
        }
        if self.kind != EstimatorKind::None && self.memory_s != FILTER_MEMORY_S {
            parts.push(format!("memory {} s", self.memory_s));
        }
        if parts.is_empty() {
            self.kind.key().into()
        } else {
            format!("{} ({})", self.kind.key(), parts.join(", "))
        }
    }
}

/// The filters' memory τ (s): the joint-rate model-error density is q = σ_z² Δt_z / τ² (Δt_z the
/// encoders' sample period), which gives a filter on a held crane a steady gain K ≈ Δt_z/τ: it
/// averages about τ of encoder samples, cutting their noise by about √(2τ/Δt_z), and lags a
/// model-rate error b by about b·τ. 0.01 s (4 samples at 400 Hz) is the memory at which the RMS of
/// θ̂ − θ of every joint on every test of the hardware suite is below half the encoder noise: a
/// longer one averages the waist's noise further but lags the shoulder's and the elbow's rate-model
/// error (the belief's ε and its point pulleys against the twin's sheaves) more (docs/estimation.md).
pub const FILTER_MEMORY_S: f64 = 0.01;

/// The smallest standard deviation (rad/s) the filters give a motor speed input: an exact motor
/// encoder's readings still leave the prediction this much to doubt.
pub const MIN_SPEED_STD: f64 = 1e-6;

/// The noise the filters assume for encoders `sensors` sampled every `sample_dt` (s), the motor
/// speed readings' standard deviation `speed_reading_std` (rad/s, from the declared motor encoders:
/// [`Sensing::speed_reading_std`]), the input `input` (δ̄ = `speed_error` when the commands drive
/// the prediction, Assumption 5) and the memory `memory_s` (τ, [`FILTER_MEMORY_S`]).
pub fn noise_model(
    sensors: &SensorModel,
    sample_dt: f64,
    speed_reading_std: [f64; 3],
    input: ProcessInput,
    speed_error: [f64; 3],
    memory_s: f64,
) -> NoiseModel {
    let reading = speed_reading_std.map(|s| s.max(MIN_SPEED_STD));
    let encoder_std: [f64; 3] = std::array::from_fn(|i| {
        let q = sensors.quantization[i];
        (sensors.noise_std[i].powi(2) + q * q / 12.0).sqrt()
    });
    // An exact encoder still gets a floor (10⁻⁶ rad) so that the update stays well posed.
    let encoder_std = encoder_std.map(|s| s.max(1e-6));
    NoiseModel {
        encoder_std,
        input_std: match input {
            ProcessInput::Measured => reading,
            ProcessInput::Commanded => std::array::from_fn(|i| speed_error[i].max(reading[i])),
        },
        rate_psd: encoder_std.map(|s| s * s * sample_dt / (memory_s * memory_s)),
    }
}

/// The estimation of one run in progress: the sensors' delivery (the joint encoders' timing here,
/// the motor encoders and load cells in [`Sensing`]), the filter and its last inputs.
pub struct Estimation {
    spec: EstimationSpec,
    sensing: Sensing,
    filter: Option<Box<dyn Estimator + Send>>,
    line: DelayLine<3>,
    /// Control ticks between encoder samples (1 = every tick).
    every: usize,
    tick: usize,
    held: [f64; 3],
    last: Option<(f64, [f64; 3])>,
    estimate: Option<Estimate>,
}

impl std::fmt::Debug for Estimation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Estimation")
            .field("spec", &self.spec)
            .finish_non_exhaustive()
    }
}

impl Estimation {
    /// No estimator, encoders at every tick, exact motor speeds and tensions: the law reads the
    /// plant's readings as they are.
    pub fn none() -> Self {
        Estimation {
            spec: EstimationSpec::default(),
            sensing: Sensing::exact(),
            filter: None,
            line: DelayLine::new(0),
            every: 1,
            tick: 0,
            held: [0.0; 3],
            last: None,
            estimate: None,
        }
    }

    /// The estimation of `spec` for a law believing `belief`, joint encoders `sensors`, the motor
    /// encoders and load cells `sensing`, the plant's speed-error bound `speed_error`, at the
    /// control rate `control_hz`. The spec's values were checked when it entered
    /// ([`crate::spec::RunSpecBuilder::build`]).
    pub fn new(
        spec: EstimationSpec,
        belief: &Controller,
        sensors: &SensorModel,
        sensing: Sensing,
        speed_error: [f64; 3],
        control_hz: f64,
    ) -> Self {
        let rates = RateModel::new(belief.model, belief.cables);
        let every = spec
            .timing
            .encoder_hz
            .map_or(1, |hz| (control_hz / hz).round().max(1.0) as usize);
        let sample_dt = every as f64 / control_hz;
        let noise = noise_model(
            sensors,
            sample_dt,
            sensing.speed_reading_std(),
            spec.input,
            speed_error,
            spec.memory_s,
        );
        let filter: Option<Box<dyn Estimator + Send>> = match spec.kind {
            EstimatorKind::None => None,
            EstimatorKind::Ukf => Some(Box::new(
                Ukf::new(
                    rates,
                    noise,
                    SigmaParams::DEFAULT,
                    if spec.config_from_mean {
                        ConfigPolicy::Mean
                    } else {
                        ConfigPolicy::PerSigmaPoint
                    },
                )
                .expect("the noise model is built from checked sensors"),
            )),
            EstimatorKind::Hybrid => Some(Box::new(
                Imm::new(rates, noise, SigmaParams::DEFAULT, ImmParams::DEFAULT)
                    .expect("the noise model is built from checked sensors"),
            )),
        };
        let delay_ticks = (spec.timing.latency_s * control_hz).round() as usize;
        Estimation {
            spec,
            sensing,
            filter,
            line: DelayLine::new(delay_ticks),
            every,
            tick: 0,
            held: [0.0; 3],
            last: None,
            estimate: None,
        }
    }

    /// The specification.
    pub fn spec(&self) -> &EstimationSpec {
        &self.spec
    }

    /// The readings the law acts on at this control tick, from the plant's `readings` and the law's
    /// last commands `omega_c` (held since the last tick): the motor encoders' and load cells'
    /// readings ([`Sensing::sense`]) and the joint encoders' delivered sample, passed through the
    /// filter if there is one. Returns them and θ̂'s standard deviations (0 without a filter).
    pub fn law_readings(
        &mut self,
        readings: &Readings,
        omega_c: &[f64; 3],
    ) -> (Readings, [f64; 3]) {
        let readings = &self.sensing.sense(readings);
        let delayed = self.line.push(readings.theta);
        let fresh = self.tick.is_multiple_of(self.every);
        self.tick += 1;
        if fresh {
            self.held = delayed;
        }
        let mut out = *readings;
        let Some(f) = self.filter.as_mut() else {
            out.theta = self.held;
            return (out, [0.0; 3]);
        };
        match self.last {
            None => {
                f.reset(&self.held, &[START_STD; 3]);
            }
            Some((t_prev, omega_prev)) => {
                let dt = readings.t - t_prev;
                let input = match self.spec.input {
                    ProcessInput::Measured => {
                        std::array::from_fn(|i| 0.5 * (omega_prev[i] + readings.omega[i]))
                    }
                    ProcessInput::Commanded => *omega_c,
                };
                if dt > 0.0 {
                    f.predict(&input, dt);
                }
                if fresh {
                    f.update_joints(&self.held);
                }
            }
        }
        self.last = Some((readings.t, readings.omega));
        let e = f.estimate();
        self.estimate = Some(e);
        out.theta = e.theta;
        (out, e.std())
    }

    /// The filter's last estimate, if there is a filter.
    pub fn estimate(&self) -> Option<&Estimate> {
        self.estimate.as_ref()
    }
}

/// The starting standard deviation of θ̂ per joint (rad): 0.01°, twice the hardware encoders' noise.
pub const START_STD: f64 = 0.01 * std::f64::consts::PI / 180.0;
