//! Faults a run can inject into the twin, parsed once at the boundary (`--fault KIND[:TARGET]@T`),
//! and the schedule the closed loop checks once per control tick ([`crate::runner::fly_guarded`]).

use lsms_control::{Cable, Joint};
use std::fmt;
use std::str::FromStr;

/// Offset (deg) of the one wild reading of an [`Fault::EncoderSpike`].
pub const ENCODER_SPIKE_DEG: f64 = 10.0;

/// One of the crane's three motors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Motor {
    /// The waist motor (ω0, Eq. 18).
    Waist,
    /// Spool motor of cable A (ω_A).
    A,
    /// Spool motor of cable B (ω_B).
    B,
}

impl Motor {
    /// The three motors in the order of ω = (ω0, ω_A, ω_B).
    pub const ALL: [Motor; 3] = [Motor::Waist, Motor::A, Motor::B];

    /// Index into ω = (ω0, ω_A, ω_B).
    pub fn index(self) -> usize {
        match self {
            Motor::Waist => 0,
            Motor::A => 1,
            Motor::B => 2,
        }
    }

    /// The motor's name on the command line and in reports: `0`, `A`, `B`.
    pub fn key(self) -> &'static str {
        ["0", "A", "B"][self.index()]
    }
}

impl fmt::Display for Motor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// An event injected into the twin at a set time: a fault, or a mission's pick or release of a
/// payload (the one schedule serves both; only the faults are parsed from `--fault`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// The cable is cut: its tension is zero from then on.
    Cut(Cable),
    /// The motor stops: speed 0 from then on, whatever it is commanded.
    Stall(Motor),
    /// The joint's encoder reading freezes at its value.
    EncoderStuck(Joint),
    /// One reading of the joint's encoder is off by [`ENCODER_SPIKE_DEG`].
    EncoderSpike(Joint),
    /// The payload at K falls off: its mass goes to zero.
    PayloadDrop,
    /// A mission's pick: the hook closes on a payload of `kg` resting on the pad under K
    /// (`lsms_twin::twin::inject::pick`).
    Pick {
        /// The payload's mass (kg).
        kg: f64,
        /// The mass it loses in the air (kg/s; 0 for a rigid payload).
        spill_kg_s: f64,
    },
    /// A mission's place: the hook opens (`lsms_twin::twin::inject::release`).
    Release,
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::Cut(c) => write!(f, "cut:{c}"),
            Fault::Stall(m) => write!(f, "stall:{m}"),
            Fault::EncoderStuck(j) => write!(f, "encoder-stuck:{}", j.name()),
            Fault::EncoderSpike(j) => write!(f, "encoder-spike:{}", j.name()),
            Fault::PayloadDrop => f.write_str("payload-drop"),
            Fault::Pick { kg, spill_kg_s } if *spill_kg_s > 0.0 => {
                write!(f, "pick:{kg}kg spilling {spill_kg_s}kg/s")
            }
            Fault::Pick { kg, .. } => write!(f, "pick:{kg}kg"),
            Fault::Release => f.write_str("release"),
        }
    }
}

/// A fault and the time it strikes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScheduledFault {
    /// The fault.
    pub fault: Fault,
    /// Simulated time (s) at which it is injected (at the first control tick at or after it).
    pub t: f64,
}

impl fmt::Display for ScheduledFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}", self.fault, self.t)
    }
}

/// Why a fault specification was refused; the message says what was expected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct FaultSpecError(pub String);

const FORMS: &str = "expected cut:A|B@T, stall:0|A|B@T, encoder-stuck:waist|shoulder|elbow@T, \
encoder-spike:waist|shoulder|elbow@T or payload-drop@T (T in s)";

impl FromStr for ScheduledFault {
    type Err = FaultSpecError;

    /// `KIND[:TARGET]@T`, e.g. `cut:A@12`, `stall:0@3.5`, `encoder-stuck:elbow@8`, `payload-drop@20`;
    /// T finite and ≥ 0 (that it lies within the run is checked by [`FaultSchedule::check_within`]).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = |why: String| FaultSpecError(why);
        let (what, at) = s
            .trim()
            .split_once('@')
            .ok_or_else(|| bad(format!("no @T: {FORMS}")))?;
        let t: f64 = at
            .trim()
            .parse()
            .map_err(|_| bad(format!("time '{at}' is not a number")))?;
        if !(t.is_finite() && t >= 0.0) {
            return Err(bad(format!("time {at} must be finite and >= 0 s")));
        }
        let (kind, target) = match what.split_once(':') {
            Some((k, x)) => (k.trim(), Some(x.trim())),
            None => (what.trim(), None),
        };
        let joint = |x: Option<&str>| {
            x.and_then(Joint::from_name).ok_or_else(|| {
                bad(format!(
                    "{kind} needs a joint (waist, shoulder, elbow): {FORMS}"
                ))
            })
        };
        let fault = match kind {
            "cut" => Fault::Cut(
                x_char(target)
                    .and_then(Cable::from_letter)
                    .ok_or_else(|| bad(format!("cut needs a cable (A or B): {FORMS}")))?,
            ),
            "stall" => Fault::Stall(match target {
                Some("0") => Motor::Waist,
                Some("A") | Some("a") => Motor::A,
                Some("B") | Some("b") => Motor::B,
                _ => return Err(bad(format!("stall needs a motor (0, A or B): {FORMS}"))),
            }),
            "encoder-stuck" => Fault::EncoderStuck(joint(target)?),
            "encoder-spike" => Fault::EncoderSpike(joint(target)?),
            "payload-drop" if target.is_none() => Fault::PayloadDrop,
            "payload-drop" => return Err(bad(format!("payload-drop takes no target: {FORMS}"))),
            other => return Err(bad(format!("unknown fault '{other}': {FORMS}"))),
        };
        Ok(ScheduledFault { fault, t })
    }
}

/// The single character of a one-letter target, upper-cased.
fn x_char(target: Option<&str>) -> Option<char> {
    let mut cs = target?.chars();
    let c = cs.next()?;
    match cs.next() {
        None => Some(c.to_ascii_uppercase()),
        Some(_) => None,
    }
}

/// The faults of one run in time order, and how many of them have struck: the loop asks
/// [`FaultSchedule::next_due`] once per control tick (no allocation).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaultSchedule {
    faults: Vec<ScheduledFault>,
    next: usize,
}

impl FaultSchedule {
    /// A schedule of `faults` (sorted by time here, ties in the given order), none struck yet.
    pub fn new(mut faults: Vec<ScheduledFault>) -> Self {
        faults.sort_by(|a, b| a.t.total_cmp(&b.t));
        FaultSchedule { faults, next: 0 }
    }

    /// No faults.
    pub fn none() -> Self {
        FaultSchedule::default()
    }

    /// The faults, in time order.
    pub fn faults(&self) -> &[ScheduledFault] {
        &self.faults
    }

    /// Whether there are no faults.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// The same faults, none struck yet (for the next run of a suite).
    pub fn rewound(&self) -> Self {
        FaultSchedule {
            faults: self.faults.clone(),
            next: 0,
        }
    }

    /// The next fault due at time `t` (s) that has not struck yet, marked as struck.
    pub fn next_due(&mut self, t: f64) -> Option<ScheduledFault> {
        let f = *self.faults.get(self.next)?;
        if f.t <= t {
            self.next += 1;
            Some(f)
        } else {
            None
        }
    }

    /// The first fault whose time lies outside the run [t0, t_end] (s), if any.
    pub fn check_within(&self, t0: f64, t_end: f64) -> Result<(), ScheduledFault> {
        match self.faults.iter().find(|f| f.t < t0 || f.t > t_end) {
            Some(f) => Err(*f),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_forms_parse_and_print_back() {
        for s in [
            "cut:A@1.5",
            "cut:B@0",
            "stall:0@2",
            "stall:A@3",
            "stall:B@4",
            "encoder-stuck:waist@5",
            "encoder-stuck:elbow@6",
            "encoder-spike:shoulder@7",
            "payload-drop@8",
        ] {
            let f: ScheduledFault = s.parse().unwrap();
            assert_eq!(f.to_string(), s);
        }
        assert_eq!(
            "cut:a@2".parse::<ScheduledFault>().unwrap().fault,
            Fault::Cut(Cable::A)
        );
    }

    #[test]
    fn bad_forms_are_refused_naming_what_is_wrong() {
        for (s, says) in [
            ("cut:A", "no @T"),
            ("cut:C@1", "cable"),
            ("cut:AB@1", "cable"),
            ("stall:C@1", "motor"),
            ("encoder-stuck:knee@1", "joint"),
            ("encoder-spike@1", "joint"),
            ("payload-drop:K@1", "no target"),
            ("melt@1", "unknown fault 'melt'"),
            ("cut:A@x", "not a number"),
            ("cut:A@-1", ">= 0"),
            ("cut:A@inf", "finite"),
            ("cut:A@NaN", "finite"),
        ] {
            let e = s.parse::<ScheduledFault>().unwrap_err().0;
            assert!(e.contains(says), "{s}: {e}");
            assert!(!e.contains('\n'), "{s}: one line");
        }
    }

    #[test]
    fn the_schedule_releases_each_fault_once_in_time_order() {
        let mut s = FaultSchedule::new(
            ["payload-drop@3", "cut:A@1", "stall:B@1"]
                .map(|x| x.parse().unwrap())
                .to_vec(),
        );
        assert_eq!(s.next_due(0.5), None);
        assert_eq!(s.next_due(1.0).unwrap().fault, Fault::Cut(Cable::A));
        assert_eq!(s.next_due(1.0).unwrap().fault, Fault::Stall(Motor::B));
        assert_eq!(s.next_due(2.9), None);
        assert_eq!(s.next_due(3.1).unwrap().fault, Fault::PayloadDrop);
        assert_eq!(s.next_due(100.0), None);
        assert_eq!(
            s.rewound().next_due(1.0).unwrap().fault,
            Fault::Cut(Cable::A)
        );
        assert!(s.check_within(0.0, 3.0).is_ok());
        assert_eq!(s.check_within(0.0, 2.0).unwrap_err().t, 3.0);
        assert_eq!(s.check_within(1.5, 5.0).unwrap_err().t, 1.0);
    }
}
