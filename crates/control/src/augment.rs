//! Shared pieces of the augmented laws ([`crate::l1`], [`crate::integral`]): the motor mapping of
//! Eq. (23), (24), (27) evaluated once per tick (the paper law's own, `crate::law::MotorMap`), the
//! control period from successive reading times, and the motor-limit arithmetic.

pub(crate) use crate::law::MotorMap;

/// Names of the three motors of ω = (ω0, ω_A, ω_B), for error messages.
pub(crate) const MOTOR_NAMES: [&str; 3] = ["omega_0", "omega_A", "omega_B"];

/// One tick of the control clock: the first reading, a step of Ts > 0 s, or a time that did not
/// advance (repeated, earlier or not finite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Tick {
    /// The first reading with a finite time: initialise, no adaptation or integration.
    First,
    /// The time advanced by Ts (s) since the last accepted reading.
    Step(f64),
    /// The time did not advance (or is not finite): hold the states.
    Hold,
}

/// The control period from successive `readings.t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Clock {
    /// Time of the last accepted reading (s); NaN before the first.
    t_prev: f64,
}

impl Clock {
    /// A clock that has seen no reading.
    pub const fn new() -> Self {
        Clock { t_prev: f64::NAN }
    }

    /// Classify the reading at time t and accept it when it is the first or advances the time.
    #[inline]
    pub fn tick(&mut self, t: f64) -> Tick {
        if self.t_prev.is_nan() {
            if t.is_finite() {
                self.t_prev = t;
                return Tick::First;
            }
            return Tick::Hold;
        }
        let ts = t - self.t_prev;
        if ts > 0.0 && ts.is_finite() {
            self.t_prev = t;
            Tick::Step(ts)
        } else {
            Tick::Hold
        }
    }
}

/// The index of the first motor limit that is not a number > 0 (+∞ allowed: unlimited), if any.
pub(crate) fn bad_limit(limits: &[f64; 3]) -> Option<usize> {
    (0..3).find(|&j| !(limits[j] > 0.0))
}

/// The scalar x' closest to x such that `base + offset + coef·x'` lies in
/// [min(−limit, base), max(limit, base)]: with `base` the paper law's command and `offset` the
/// part of the augmentation already fixed, the augmentation may bring a command back inside
/// ±limit but never push it out (or further out).
#[inline]
pub(crate) fn clip_toward_limit(base: f64, offset: f64, coef: f64, x: f64, limit: f64) -> f64 {
    if coef == 0.0 || !coef.is_finite() || !base.is_finite() || !offset.is_finite() {
        return x;
    }
    let lo = (-limit).min(base);
    let hi = limit.max(base);
    let total = base + offset + coef * x;
    if total > hi {
        (hi - base - offset) / coef
    } else if total < lo {
        (lo - base - offset) / coef
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The clock: first reading, steps, and times that do not advance.
    #[test]
    fn clock_classifies_the_readings() {
        let mut c = Clock::new();
        assert_eq!(c.tick(f64::NAN), Tick::Hold);
        assert_eq!(c.tick(1.0), Tick::First);
        assert_eq!(c.tick(1.0), Tick::Hold);
        assert_eq!(c.tick(0.5), Tick::Hold);
        assert_eq!(c.tick(f64::INFINITY), Tick::Hold);
        assert_eq!(c.tick(1.25), Tick::Step(0.25));
    }

    /// Clipping brings a total back inside ±limit, never pushes it out or further out.
    #[test]
    fn clip_never_pushes_out() {
        // Inside, pushed out: clipped to the limit.
        assert_eq!(clip_toward_limit(8.0, 0.0, 2.0, 3.0, 10.0), 1.0);
        assert_eq!(clip_toward_limit(-8.0, 0.0, -2.0, 3.0, 10.0), 1.0);
        // Inside, staying inside: untouched.
        assert_eq!(clip_toward_limit(8.0, 0.0, 2.0, 0.5, 10.0), 0.5);
        // Outside already: may come back, may not go further.
        assert_eq!(clip_toward_limit(12.0, 0.0, 2.0, -3.0, 10.0), -3.0);
        assert_eq!(clip_toward_limit(12.0, 0.0, 2.0, 1.0, 10.0), 0.0);
        // With an offset from the other joint's augmentation.
        assert_eq!(clip_toward_limit(8.0, 1.0, 2.0, 3.0, 10.0), 0.5);
        // Unlimited.
        assert_eq!(clip_toward_limit(8.0, 0.0, 2.0, 1e6, f64::INFINITY), 1e6);
    }
}
