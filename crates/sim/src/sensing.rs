//! The crane's motor encoders and load cells as the loop receives them (issue 25): the motor speed
//! readings ω̃ differenced from the motor encoders' samples and the tension readings T̃ of the load
//! cells, each sensor at its declared noise, quantum, rate and latency (`<lsms><motor_encoder>`,
//! `<lsms><load_cell>`, [`lsms_model::urdf::EncoderSpec`]), deterministically from the run's seed.
//!
//! At control tick k (period T_c) a channel that samples (every n = round(f_c/f) ticks) takes
//!
//! ```text
//! motor j:  φ̃_j = q·round((φ_j + n_j)/q),   ω̃_j = (φ̃_j[now] − φ̃_j[previous sample]) / (n T_c)
//! cable c:  T̃_c = q·round((T_c + n_c)/q)
//! ```
//!
//! with n ~ N(0, σ²) drawn from the seed and the sample's index, and φ_j the motor's shaft angle,
//! the trapezoid of its true speeds over the ticks. A reading is held until the next sample and
//! reaches the loop its latency (rounded to ticks) later, as the joint encoders' do
//! ([`crate::estimation`]). An exact sensor (no noise, no quantum, no latency, sampled at least at
//! the control rate) hands the quantity itself through, so a crane that declares exact sensors
//! flies as it did before they were declared. Allocation-free per tick.

use lsms_control::Readings;
use lsms_model::urdf::EncoderSpec;
use lsms_twin::rng::Rng;

/// Salts of the motor encoders' and the load cells' noise streams, apart from the joint encoders'.
const MOTOR_SALT: u64 = 0x6d6f_7465_6e63_0000;
const CELL_SALT: u64 = 0x6c6f_6164_6365_0000;

/// A ring of the last readings, for a latency: pushes one per tick, reads the one `delay` ticks
/// back. Sized once, never grows.
#[derive(Clone, Debug)]
pub(crate) struct DelayLine<const N: usize> {
    buf: Vec<[f64; N]>,
    head: usize,
    len: usize,
}

impl<const N: usize> DelayLine<N> {
    /// A line `delay_ticks` long.
    pub(crate) fn new(delay_ticks: usize) -> Self {
        DelayLine {
            buf: vec![[0.0; N]; delay_ticks + 1],
            head: 0,
            len: 0,
        }
    }

    /// Push `x`; return the reading `delay` ticks back (the oldest there is before the line fills).
    pub(crate) fn push(&mut self, x: [f64; N]) -> [f64; N] {
        let cap = self.buf.len();
        self.buf[self.head] = x;
        self.head = (self.head + 1) % cap;
        self.len = (self.len + 1).min(cap);
        let oldest = (self.head + cap - self.len) % cap;
        self.buf[oldest]
    }
}

/// How far (rad/s) a speed reading differenced from motor encoder `spec` at `control_hz` may be from
/// the motor's mean speed over the sample period: a count of quantum and ±4 σ of noise on each of
/// the two samples, over the period, (q + 8σ)/(n T_c); 0 for an exact encoder.
pub fn speed_resolution(spec: &EncoderSpec, control_hz: f64) -> f64 {
    let c = Channel::new(*spec, control_hz);
    if c.exact {
        return 0.0;
    }
    (spec.quantum + 8.0 * spec.noise) * control_hz / c.every as f64
}

/// One sensor at the control rate: its declaration, control ticks between samples, latency in
/// ticks, and whether it is exact.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Channel {
    spec: EncoderSpec,
    every: usize,
    exact: bool,
}

impl Channel {
    fn new(spec: EncoderSpec, control_hz: f64) -> Channel {
        Channel {
            spec,
            every: (control_hz / spec.rate_hz).round().max(1.0) as usize,
            exact: spec.is_exact(control_hz),
        }
    }

    /// The sensed value of `x` for sample `index` of stream `salt` (noise, then quantum).
    fn sense(&self, x: f64, seed: u64, salt: u64, index: u64) -> f64 {
        let mut v = x;
        if self.spec.noise > 0.0 {
            v += self.spec.noise * Rng::stream(seed ^ salt, index).normal();
        }
        let q = self.spec.quantum;
        if q > 0.0 {
            v = q * (v / q).round();
        }
        v
    }
}

/// The motor encoders and load cells of one run in progress ([`Sensing::sense`] at every control
/// tick).
#[derive(Clone, Debug)]
pub struct Sensing {
    motors: [Channel; 3],
    cells: [Channel; 2],
    seed: u64,
    control_dt: f64,
    tick: u64,
    /// The motors' true shaft angles since the start (rad): the trapezoid of the true speeds.
    angle: [f64; 3],
    /// The true speeds and the time of the last tick.
    last: Option<(f64, [f64; 3])>,
    /// Each motor's last sampled angle (rad), once it has one.
    sampled: [Option<f64>; 3],
    /// The readings held since the last samples: ω̃ (rad/s) and T̃ (N).
    speed: [f64; 3],
    tension: [f64; 2],
    speed_line: DelayLine<3>,
    tension_line: DelayLine<2>,
}

impl Sensing {
    /// Exact sensors: the loop reads the motor speeds and the tensions themselves (the ideal
    /// profile's sensing).
    pub fn exact() -> Sensing {
        let exact = EncoderSpec::L35_LOAD_CELL;
        Sensing::new(&[exact; 3], &[exact; 2], 0, exact.rate_hz)
    }

    /// The motor encoders `motors` (waist, A, B) and load cells `cells` (A, B) of a crane, their
    /// noise drawn from `seed`, at the control rate `control_hz`. The declarations were checked when
    /// the crane was read ([`lsms_model::CraneModel`]).
    pub fn new(
        motors: &[EncoderSpec; 3],
        cells: &[EncoderSpec; 2],
        seed: u64,
        control_hz: f64,
    ) -> Sensing {
        let motors = motors.map(|s| Channel::new(s, control_hz));
        let cells = cells.map(|s| Channel::new(s, control_hz));
        let ticks = |c: &Channel| (c.spec.latency_s * control_hz).round() as usize;
        let motor_delay = motors.iter().map(ticks).max().unwrap_or(0);
        let cell_delay = cells.iter().map(ticks).max().unwrap_or(0);
        Sensing {
            motors,
            cells,
            seed,
            control_dt: 1.0 / control_hz,
            tick: 0,
            angle: [0.0; 3],
            last: None,
            sampled: [None; 3],
            speed: [0.0; 3],
            tension: [f64::NAN; 2],
            speed_line: DelayLine::new(motor_delay),
            tension_line: DelayLine::new(cell_delay),
        }
    }

    /// The standard deviation (rad/s) of a motor speed reading of each motor: two samples'
    /// noise and quantum over their period, √(2 (σ² + q²/12)) / (n T_c); 0 for an exact encoder.
    pub fn speed_reading_std(&self) -> [f64; 3] {
        self.motors.map(|c| {
            if c.exact {
                return 0.0;
            }
            let s = &c.spec;
            (2.0 * (s.noise * s.noise + s.quantum * s.quantum / 12.0)).sqrt()
                / (c.every as f64 * self.control_dt)
        })
    }

    /// The plant's `readings` (true motor speeds and tensions) as the sensors deliver them at this
    /// control tick; θ is left as it is (the joint encoders are the twin's and
    /// [`crate::estimation::Estimation`]'s).
    pub fn sense(&mut self, readings: &Readings) -> Readings {
        let k = self.tick;
        self.tick += 1;
        let omega = readings.omega;
        if let Some((t, w)) = self.last {
            let dt = readings.t - t;
            for j in 0..3 {
                self.angle[j] += 0.5 * (w[j] + omega[j]) * dt;
            }
        }
        self.last = Some((readings.t, omega));
        for j in 0..3 {
            let c = &self.motors[j];
            if c.exact || !(k as usize).is_multiple_of(c.every) {
                continue;
            }
            let index = 3 * (k / c.every as u64) + j as u64;
            let now = c.sense(self.angle[j], self.seed, MOTOR_SALT, index);
            if let Some(prev) = self.sampled[j] {
                self.speed[j] = (now - prev) / (c.every as f64 * self.control_dt);
            }
            self.sampled[j] = Some(now);
        }
        for i in 0..2 {
            let c = &self.cells[i];
            if c.exact || !(k as usize).is_multiple_of(c.every) {
                continue;
            }
            let x = readings.tension[i];
            let index = 2 * (k / c.every as u64) + i as u64;
            self.tension[i] = if x.is_finite() {
                c.sense(x, self.seed, CELL_SALT, index)
            } else {
                x
            };
        }
        let speed = self.speed_line.push(self.speed);
        let tension = self.tension_line.push(self.tension);
        let mut out = *readings;
        for j in 0..3 {
            if !self.motors[j].exact {
                out.omega[j] = speed[j];
            }
        }
        for i in 0..2 {
            if !self.cells[i].exact {
                out.tension[i] = tension[i];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HZ: f64 = 400.0;

    fn readings(t: f64, omega: [f64; 3], tension: [f64; 2]) -> Readings {
        Readings {
            t,
            theta: [0.0; 3],
            omega,
            tension,
        }
    }

    /// Exact sensors hand the speeds and tensions through bit for bit.
    #[test]
    fn exact_sensors_pass_the_quantities_through() {
        let mut s = Sensing::exact();
        for k in 0..50 {
            let t = k as f64 / HZ;
            let r = readings(t, [0.1 * t, -3.0 * t, 2.5], [400.0 + t, f64::NAN]);
            let out = s.sense(&r);
            assert_eq!(out.omega.map(f64::to_bits), r.omega.map(f64::to_bits));
            assert_eq!(out.tension[0].to_bits(), r.tension[0].to_bits());
            assert!(out.tension[1].is_nan());
        }
        assert_eq!(s.speed_reading_std(), [0.0; 3]);
    }

    /// A quantized motor encoder's speed readings are whole counts per period, they sum to the
    /// quantized shaft angle (no drift: Σ ω̃ T = φ̃_end − φ̃_first), their mean is the true speed,
    /// and each is within a count per period of it. With a noise of one count the samples' errors
    /// are independent, and the readings' spread about the true speed is the σ_ω the filters are
    /// given, √(2 (σ² + q²/12))/T.
    #[test]
    fn motor_speed_readings_are_differenced_quantized_angles() {
        let q = std::f64::consts::TAU / 8192.0;
        let enc = |noise| EncoderSpec {
            noise,
            quantum: q,
            rate_hz: HZ,
            latency_s: 0.0,
        };
        let w_true = [1.234, -37.7, 141.3];
        let n = 40_000;
        for noise in [0.0, q] {
            let mut s = Sensing::new(&[enc(noise); 3], &[EncoderSpec::L35_LOAD_CELL; 2], 7, HZ);
            let mut sum = [0.0; 3];
            let mut sq = [0.0; 3];
            for k in 0..n {
                let out = s.sense(&readings(k as f64 / HZ, w_true, [f64::NAN; 2]));
                if k == 0 {
                    assert_eq!(out.omega, [0.0; 3], "no speed before a second sample");
                    continue;
                }
                for j in 0..3 {
                    let counts = out.omega[j] / HZ / q;
                    assert!((counts - counts.round()).abs() < 1e-6, "{counts}");
                    if noise == 0.0 {
                        assert!((out.omega[j] - w_true[j]).abs() <= q * HZ * (1.0 + 1e-9));
                    }
                    sum[j] += out.omega[j];
                    sq[j] += (out.omega[j] - w_true[j]).powi(2);
                }
            }
            let sigma = s.speed_reading_std();
            for j in 0..3 {
                let telescoped = sum[j] / HZ;
                let phi = w_true[j] * (n - 1) as f64 / HZ;
                assert!(
                    (telescoped - phi).abs() <= q * (1.0 + 8.0 * noise / q) + 1e-9,
                    "motor {j}: {telescoped} vs {phi}"
                );
                let mean = sum[j] / (n - 1) as f64;
                assert!(
                    (mean - w_true[j]).abs() < 20.0 * q * HZ / n as f64,
                    "motor {j}: mean {mean}"
                );
                if noise > 0.0 {
                    let rms = (sq[j] / (n - 1) as f64).sqrt();
                    assert!(
                        (rms / sigma[j] - 1.0).abs() < 0.05,
                        "motor {j}: rms {rms} vs {}",
                        sigma[j]
                    );
                }
            }
        }
    }

    /// A load cell with noise σ reads T with that standard deviation about it, the same draws for
    /// the same seed and other draws for another; a 10 ms latency delays it by 4 ticks, and a
    /// 100 Hz rate holds each sample for 4 ticks.
    #[test]
    fn load_cells_read_with_their_noise_rate_and_latency() {
        let cell = |noise, rate_hz, latency_s| EncoderSpec {
            noise,
            quantum: 0.0,
            rate_hz,
            latency_s,
        };
        let exact = [EncoderSpec::L35_LOAD_CELL; 3];
        let run = |spec: EncoderSpec, seed: u64| -> Vec<[f64; 2]> {
            let mut s = Sensing::new(&exact, &[spec; 2], seed, HZ);
            (0..4000)
                .map(|k| {
                    let t = k as f64 / HZ;
                    s.sense(&readings(t, [0.0; 3], [500.0 + t, 250.0])).tension
                })
                .collect()
        };
        let a = run(cell(2.0, HZ, 0.0), 1);
        let stats = |v: &[[f64; 2]], i: usize| {
            let d: Vec<f64> = v
                .iter()
                .enumerate()
                .map(|(k, x)| x[i] - [500.0 + k as f64 / HZ, 250.0][i])
                .collect();
            let m = d.iter().sum::<f64>() / d.len() as f64;
            (
                m,
                (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / d.len() as f64).sqrt(),
            )
        };
        for i in 0..2 {
            let (m, sd) = stats(&a, i);
            assert!(
                m.abs() < 0.15 && (sd / 2.0 - 1.0).abs() < 0.05,
                "cell {i}: mean {m}, sd {sd}"
            );
        }
        assert_eq!(a, run(cell(2.0, HZ, 0.0), 1));
        assert_ne!(a, run(cell(2.0, HZ, 0.0), 2));
        let late = run(cell(0.0, HZ, 0.01), 1);
        let quiet = run(cell(0.0, HZ / 4.0, 0.0), 1);
        for k in 10..4000 {
            assert_eq!(late[k][0], 500.0 + (k - 4) as f64 / HZ);
            assert_eq!(quiet[k][0], 500.0 + (k - k % 4) as f64 / HZ);
        }
    }
}
