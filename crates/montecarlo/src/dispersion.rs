//! Dispersions of a Monte Carlo study: which crane and conditions can occur, as distributions, read
//! once from a TOML file (or the built-in default) into checked types.
//!
//! The file has one table per group and one distribution per parameter; every key is optional (an
//! absent one keeps the built-in default) and an unknown key is an error:
//!
//! ```toml
//! [points]                    # A, B, D, E, F, H, I, J (C, G are joint origins, K the payload)
//! shift = { uniform = [0.0, 0.005] }      # |Δp| / |p|, in a uniformly drawn in-plane direction
//! [pulleys]
//! radius_offset_m = { uniform = [-0.0005, 0.0005] }   # each of D, F, H, I
//! [cables]
//! ea_scale = { uniform = [0.9, 1.1] }                 # each cable
//! damping_scale = { uniform = [0.7, 1.3] }
//! [payload]
//! kg = { uniform = [0.0, 35.0] }
//! [motors]
//! lag_s = { uniform = [0.010, 0.020] }
//! speed_error_fraction = { uniform = [0.0, 1.0] }     # of the hardware δ̄, each motor
//! [initial]
//! offset_deg = { truncated_normal = { mean = 0.0, std = 0.05, min = -0.2, max = 0.2 } }
//! ```
//!
//! A distribution is `{ uniform = [min, max] }`, `{ normal = { mean, std } }`,
//! `{ truncated_normal = { mean, std, min, max } }` or `{ fixed = value }`.

use lsms_twin::rng::Rng;
use serde::{Deserialize, Serialize};

/// A distribution of one dispersed parameter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Uniform on [min, max].
    Uniform([f64; 2]),
    /// Normal N(mean, std²), unbounded (a draw outside the parameter's physical range fails its run).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (≥ 0).
        std: f64,
    },
    /// Normal N(mean, std²) conditioned on [min, max] (drawn by rejection).
    TruncatedNormal {
        /// Mean of the untruncated normal.
        mean: f64,
        /// Standard deviation of the untruncated normal (> 0).
        std: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Always this value.
    Fixed(f64),
}

/// Most rejected draws of a truncated normal before its run is failed with that reason.
const MAX_REJECTIONS: usize = 1_000_000;

impl Distribution {
    /// One draw from `rng`; `None` when a truncated normal rejected too often.
    pub fn draw(&self, rng: &mut Rng) -> Option<f64> {
        match *self {
            Distribution::Uniform([lo, hi]) => Some(lo + (hi - lo) * rng.uniform()),
            Distribution::Normal { mean, std } => Some(mean + std * rng.normal()),
            Distribution::TruncatedNormal {
                mean,
                std,
                min,
                max,
            } => (0..MAX_REJECTIONS)
                .map(|_| mean + std * rng.normal())
                .find(|x| (min..=max).contains(x)),
            Distribution::Fixed(v) => Some(v),
        }
    }

    /// The bounds every draw lies in (infinite for an unbounded normal).
    pub fn support(&self) -> [f64; 2] {
        match *self {
            Distribution::Uniform(r) => r,
            Distribution::Normal { std: 0.0, mean } => [mean, mean],
            Distribution::Normal { .. } => [f64::NEG_INFINITY, f64::INFINITY],
            Distribution::TruncatedNormal { min, max, .. } => [min, max],
            Distribution::Fixed(v) => [v, v],
        }
    }

    /// Check the distribution's own numbers (finite, ordered, σ ≥ 0) and that its support lies in
    /// the parameter's physical `range`; the message names what is wrong.
    fn check(&self, range: [f64; 2]) -> Result<(), String> {
        let finite = |v: f64, what: &str| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(format!("{what} {v} is not a finite number"))
            }
        };
        match *self {
            Distribution::Uniform([lo, hi]) => {
                finite(lo, "min")?;
                finite(hi, "max")?;
                if lo > hi {
                    return Err(format!("uniform range [{lo}, {hi}] has min > max"));
                }
            }
            Distribution::Normal { mean, std } => {
                finite(mean, "mean")?;
                finite(std, "std")?;
                if std < 0.0 {
                    return Err(format!("std {std} is negative"));
                }
                // Unbounded: a draw outside the range fails its run, so the mean must lie in the
                // range and σ must not exceed its width (else most runs would fail).
                if !(range[0]..=range[1]).contains(&mean) || std > range[1] - range[0] {
                    return Err(format!(
                        "normal {{ mean = {mean}, std = {std} }}: the mean must lie in the physical range [{}, {}] and std must not exceed its width",
                        range[0], range[1]
                    ));
                }
            }
            Distribution::TruncatedNormal {
                mean,
                std,
                min,
                max,
            } => {
                finite(mean, "mean")?;
                finite(std, "std")?;
                finite(min, "min")?;
                finite(max, "max")?;
                if std <= 0.0 {
                    return Err(format!("std {std} must be positive"));
                }
                if min >= max {
                    return Err(format!("truncation [{min}, {max}] has min ≥ max"));
                }
                // A truncation far narrower than σ accepts almost no draw (under 1 in 2,500).
                if (max - min) < 1e-3 * std {
                    return Err(format!(
                        "truncation [{min}, {max}] is narrower than 1/1000 of std {std}: almost every draw would be rejected"
                    ));
                }
                if max < mean - 6.0 * std || min > mean + 6.0 * std {
                    return Err(format!(
                        "truncation [{min}, {max}] lies beyond 6 σ of the mean {mean} (σ = {std})"
                    ));
                }
            }
            Distribution::Fixed(v) => finite(v, "value")?,
        }
        let [lo, hi] = self.support();
        if lo.is_finite() && hi.is_finite() && (lo < range[0] || hi > range[1]) {
            return Err(format!(
                "range [{lo}, {hi}] leaves the physical range [{}, {}]",
                range[0], range[1]
            ));
        }
        Ok(())
    }
}

/// The dispersed parameters: every distribution of a study.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dispersions {
    /// Shift of each crane point A, B, D, E, F, H, I, J as a fraction of its distance from its carrier's
    /// origin (Assumption 4's ε), in a uniformly drawn in-plane direction.
    pub point_shift: Distribution,
    /// Offset of each pulley radius D, F, H, I from the URDF's (m).
    pub pulley_radius_offset_m: Distribution,
    /// Factor on each cable's EA.
    pub cable_ea_scale: Distribution,
    /// Factor on each cable's damping.
    pub cable_damping_scale: Distribution,
    /// Payload at K (kg).
    pub payload_kg: Distribution,
    /// Motor lag τ (s) of the three motors.
    pub motor_lag_s: Distribution,
    /// Speed-error amplitude of each motor as a fraction of the hardware δ̄ (Assumption 5).
    pub speed_error_fraction: Distribution,
    /// Initial offset of each joint from θ_d(t0) (deg).
    pub initial_offset_deg: Distribution,
    /// Factor on the noise σ of every joint encoder the crane declares (`<lsms><encoder noise>`),
    /// one draw for the three; fixed at 1 by default.
    #[serde(default = "one")]
    pub encoder_noise_scale: Distribution,
    /// Latency (s) added to every joint encoder's declared latency, one draw for the three; fixed
    /// at 0 by default.
    #[serde(default = "zero")]
    pub encoder_latency_s: Distribution,
    /// Factor on every joint encoder's declared sample rate (`<lsms><encoder rate>`), one draw for
    /// the three, at most 1 (a crane's encoders cannot sample faster than it declares); fixed at 1
    /// by default.
    #[serde(default = "one")]
    pub encoder_rate_scale: Distribution,
    /// Factor on the quantum of every motor encoder the crane declares
    /// (`<lsms><motor_encoder quantum>`), one draw for the three; fixed at 1 by default.
    #[serde(default = "one")]
    pub motor_encoder_quantum_scale: Distribution,
    /// Noise σ (N) added to every load cell's declared noise (`<lsms><load_cell noise>`), one draw
    /// for the two; fixed at 0 by default.
    #[serde(default = "zero")]
    pub load_cell_noise_n: Distribution,
}

fn one() -> Distribution {
    Distribution::Fixed(1.0)
}

fn zero() -> Distribution {
    Distribution::Fixed(0.0)
}

/// Physical range of each parameter (support of its distribution must lie in it).
const RANGES: Ranges = Ranges {
    point_shift: [0.0, 0.2],
    pulley_radius_offset_m: [-0.01, 0.01],
    cable_ea_scale: [0.01, 100.0],
    cable_damping_scale: [0.0, 100.0],
    payload_kg: [0.0, 1000.0],
    motor_lag_s: [0.0, 1.0],
    speed_error_fraction: [0.0, 10.0],
    initial_offset_deg: [-10.0, 10.0],
    encoder_noise_scale: [0.0, 100.0],
    encoder_latency_s: [0.0, 0.1],
    encoder_rate_scale: [0.01, 1.0],
    motor_encoder_quantum_scale: [0.0, 100.0],
    load_cell_noise_n: [0.0, 100.0],
};

struct Ranges {
    point_shift: [f64; 2],
    pulley_radius_offset_m: [f64; 2],
    cable_ea_scale: [f64; 2],
    cable_damping_scale: [f64; 2],
    payload_kg: [f64; 2],
    motor_lag_s: [f64; 2],
    speed_error_fraction: [f64; 2],
    initial_offset_deg: [f64; 2],
    encoder_noise_scale: [f64; 2],
    encoder_latency_s: [f64; 2],
    encoder_rate_scale: [f64; 2],
    motor_encoder_quantum_scale: [f64; 2],
    load_cell_noise_n: [f64; 2],
}

impl Default for Dispersions {
    /// The built-in dispersions (their physical reasons are in docs/montecarlo.md).
    fn default() -> Self {
        Dispersions {
            point_shift: Distribution::Uniform([0.0, 0.005]),
            pulley_radius_offset_m: Distribution::Uniform([-0.0005, 0.0005]),
            cable_ea_scale: Distribution::Uniform([0.9, 1.1]),
            cable_damping_scale: Distribution::Uniform([0.7, 1.3]),
            payload_kg: Distribution::Uniform([0.0, 35.0]),
            motor_lag_s: Distribution::Uniform([0.010, 0.020]),
            speed_error_fraction: Distribution::Uniform([0.0, 1.0]),
            initial_offset_deg: Distribution::TruncatedNormal {
                mean: 0.0,
                std: 0.05,
                min: -0.2,
                max: 0.2,
            },
            // The sensors as declared: a fixed draw takes nothing from a run's generator, so the
            // studies without sensor dispersions draw what they drew before these existed.
            encoder_noise_scale: one(),
            encoder_latency_s: zero(),
            encoder_rate_scale: one(),
            motor_encoder_quantum_scale: one(),
            load_cell_noise_n: zero(),
        }
    }
}

/// The file's shape (every key optional, unknown keys refused).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default)]
    points: PointsT,
    #[serde(default)]
    pulleys: PulleysT,
    #[serde(default)]
    cables: CablesT,
    #[serde(default)]
    payload: PayloadT,
    #[serde(default)]
    motors: MotorsT,
    #[serde(default)]
    initial: InitialT,
    #[serde(default)]
    encoders: EncodersT,
    #[serde(default)]
    motor_encoders: MotorEncodersT,
    #[serde(default)]
    load_cells: LoadCellsT,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct PointsT {
    shift: Option<Distribution>,
}
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct PulleysT {
    radius_offset_m: Option<Distribution>,
}
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct CablesT {
    ea_scale: Option<Distribution>,
    damping_scale: Option<Distribution>,
}
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct PayloadT {
    kg: Option<Distribution>,
}
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct MotorsT {
    lag_s: Option<Distribution>,
    speed_error_fraction: Option<Distribution>,
}
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct InitialT {
    offset_deg: Option<Distribution>,
}
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct EncodersT {
    noise_scale: Option<Distribution>,
    latency_s: Option<Distribution>,
    rate_scale: Option<Distribution>,
}
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct MotorEncodersT {
    quantum_scale: Option<Distribution>,
}
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct LoadCellsT {
    noise_n: Option<Distribution>,
}

/// Why a dispersion file was refused (one line).
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{0}")]
pub struct DispersionError(pub String);

impl Dispersions {
    /// Parse and check a dispersion file's text: unknown keys, non-finite or reversed ranges, negative
    /// σ and ranges beyond a parameter's physical range are refused with one line naming the key.
    pub fn from_toml(text: &str) -> Result<Self, DispersionError> {
        let file: File = toml::from_str(text)
            .map_err(|e| DispersionError(lsms_model::tomlfile::error_line(text, &e)))?;
        let d = Dispersions::default();
        let out = Dispersions {
            point_shift: file.points.shift.unwrap_or(d.point_shift),
            pulley_radius_offset_m: file
                .pulleys
                .radius_offset_m
                .unwrap_or(d.pulley_radius_offset_m),
            cable_ea_scale: file.cables.ea_scale.unwrap_or(d.cable_ea_scale),
            cable_damping_scale: file.cables.damping_scale.unwrap_or(d.cable_damping_scale),
            payload_kg: file.payload.kg.unwrap_or(d.payload_kg),
            motor_lag_s: file.motors.lag_s.unwrap_or(d.motor_lag_s),
            speed_error_fraction: file
                .motors
                .speed_error_fraction
                .unwrap_or(d.speed_error_fraction),
            initial_offset_deg: file.initial.offset_deg.unwrap_or(d.initial_offset_deg),
            encoder_noise_scale: file.encoders.noise_scale.unwrap_or(d.encoder_noise_scale),
            encoder_latency_s: file.encoders.latency_s.unwrap_or(d.encoder_latency_s),
            encoder_rate_scale: file.encoders.rate_scale.unwrap_or(d.encoder_rate_scale),
            motor_encoder_quantum_scale: file
                .motor_encoders
                .quantum_scale
                .unwrap_or(d.motor_encoder_quantum_scale),
            load_cell_noise_n: file.load_cells.noise_n.unwrap_or(d.load_cell_noise_n),
        };
        out.check()?;
        Ok(out)
    }

    /// Check every distribution against its parameter's physical range.
    pub fn check(&self) -> Result<(), DispersionError> {
        let r = &RANGES;
        let items = [
            ("points.shift", self.point_shift, r.point_shift),
            (
                "pulleys.radius_offset_m",
                self.pulley_radius_offset_m,
                r.pulley_radius_offset_m,
            ),
            ("cables.ea_scale", self.cable_ea_scale, r.cable_ea_scale),
            (
                "cables.damping_scale",
                self.cable_damping_scale,
                r.cable_damping_scale,
            ),
            ("payload.kg", self.payload_kg, r.payload_kg),
            ("motors.lag_s", self.motor_lag_s, r.motor_lag_s),
            (
                "motors.speed_error_fraction",
                self.speed_error_fraction,
                r.speed_error_fraction,
            ),
            (
                "initial.offset_deg",
                self.initial_offset_deg,
                r.initial_offset_deg,
            ),
            (
                "encoders.noise_scale",
                self.encoder_noise_scale,
                r.encoder_noise_scale,
            ),
            (
                "encoders.latency_s",
                self.encoder_latency_s,
                r.encoder_latency_s,
            ),
            (
                "encoders.rate_scale",
                self.encoder_rate_scale,
                r.encoder_rate_scale,
            ),
            (
                "motor_encoders.quantum_scale",
                self.motor_encoder_quantum_scale,
                r.motor_encoder_quantum_scale,
            ),
            (
                "load_cells.noise_n",
                self.load_cell_noise_n,
                r.load_cell_noise_n,
            ),
        ];
        for (key, dist, range) in items {
            dist.check(range)
                .map_err(|m| DispersionError(format!("{key}: {m}")))?;
        }
        Ok(())
    }

    /// Whether a drawn value of each parameter lies in its physical range (for unbounded normals).
    pub(crate) fn in_range(key: &str, v: f64) -> Result<f64, String> {
        let r = &RANGES;
        let range = match key {
            "points.shift" => r.point_shift,
            "pulleys.radius_offset_m" => r.pulley_radius_offset_m,
            "cables.ea_scale" => r.cable_ea_scale,
            "cables.damping_scale" => r.cable_damping_scale,
            "payload.kg" => r.payload_kg,
            "motors.lag_s" => r.motor_lag_s,
            "motors.speed_error_fraction" => r.speed_error_fraction,
            "encoders.noise_scale" => r.encoder_noise_scale,
            "encoders.latency_s" => r.encoder_latency_s,
            "encoders.rate_scale" => r.encoder_rate_scale,
            "motor_encoders.quantum_scale" => r.motor_encoder_quantum_scale,
            "load_cells.noise_n" => r.load_cell_noise_n,
            _ => r.initial_offset_deg,
        };
        if v.is_finite() && (range[0]..=range[1]).contains(&v) {
            Ok(v)
        } else {
            Err(format!(
                "{key}: drawn value {v} leaves the physical range [{}, {}]",
                range[0], range[1]
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_documented_example_parses_to_the_default() {
        let text = r#"
[points]
shift = { uniform = [0.0, 0.005] }
[pulleys]
radius_offset_m = { uniform = [-0.0005, 0.0005] }
[cables]
ea_scale = { uniform = [0.9, 1.1] }
damping_scale = { uniform = [0.7, 1.3] }
[payload]
kg = { uniform = [0.0, 35.0] }
[motors]
lag_s = { uniform = [0.010, 0.020] }
speed_error_fraction = { uniform = [0.0, 1.0] }
[initial]
offset_deg = { truncated_normal = { mean = 0.0, std = 0.05, min = -0.2, max = 0.2 } }
[encoders]
noise_scale = { fixed = 1.0 }
latency_s = { fixed = 0.0 }
rate_scale = { fixed = 1.0 }
[motor_encoders]
quantum_scale = { fixed = 1.0 }
[load_cells]
noise_n = { fixed = 0.0 }
"#;
        assert_eq!(
            Dispersions::from_toml(text).unwrap(),
            Dispersions::default()
        );
        assert_eq!(Dispersions::from_toml("").unwrap(), Dispersions::default());
    }

    #[test]
    fn bad_files_name_the_key() {
        let bad = [
            ("[points]\nshfit = { fixed = 0.0 }\n", "shfit"),
            ("[payload]\nkg = { uniform = [10.0, 5.0] }\n", "payload.kg"),
            ("[payload]\nkg = { uniform = [-5.0, 5.0] }\n", "payload.kg"),
            ("[motors]\nlag_s = { normal = { mean = 0.01, std = -1.0 } }\n", "motors.lag_s"),
            ("[cables]\nea_scale = { fixed = nan }\n", "cables.ea_scale"),
            ("[cables]\nea_scale = { fixed = inf }\n", "cables.ea_scale"),
            ("[wind]\nspeed = { fixed = 1.0 }\n", "wind"),
            ("[encoders]\nnoise_scale = { uniform = [-1.0, 2.0] }\n", "encoders.noise_scale"),
            ("[encoders]\nlatency_s = { fixed = 0.5 }\n", "encoders.latency_s"),
            ("[encoders]\nrate_hz = { fixed = 100.0 }\n", "rate_hz"),
            ("[encoders]\nrate_scale = { uniform = [0.5, 2.0] }\n", "encoders.rate_scale"),
            ("[encoders]\nrate_scale = { fixed = 0.0 }\n", "encoders.rate_scale"),
            (
                "[motor_encoders]\nquantum_scale = { fixed = -1.0 }\n",
                "motor_encoders.quantum_scale",
            ),
            ("[load_cells]\nnoise_n = { uniform = [0.0, 500.0] }\n", "load_cells.noise_n"),
            ("[load_cells]\nnoise = { fixed = 1.0 }\n", "noise"),
            (
                "[initial]\noffset_deg = { truncated_normal = { mean = 0.0, std = 0.01, min = 1.0, max = 2.0 } }\n",
                "initial.offset_deg",
            ),
        ];
        for (text, key) in bad {
            let e = Dispersions::from_toml(text).unwrap_err().0;
            assert!(e.contains(key), "{text:?}: {e}");
            assert_eq!(e.lines().count(), 1, "{e}");
        }
    }

    #[test]
    fn draws_respect_their_support() {
        let mut rng = Rng::new(7);
        let t = Distribution::TruncatedNormal {
            mean: 0.0,
            std: 1.0,
            min: 0.5,
            max: 0.7,
        };
        let u = Distribution::Uniform([2.0, 3.0]);
        for _ in 0..10_000 {
            let x = t.draw(&mut rng).unwrap();
            assert!((0.5..=0.7).contains(&x));
            let y = u.draw(&mut rng).unwrap();
            assert!((2.0..=3.0).contains(&y));
        }
    }
}
