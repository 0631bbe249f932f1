//! A fault supervisor above the paper's law: it watches what a real controller can see (the joint
//! encoders, the motor speed readings next to its own commands, the cable tension readings of load
//! cells at the spools), detects a fault from them, reports it once, and then holds the crane: every
//! motor commanded to speed 0, so the spools hold their cables and the waist stands, except that a
//! spool whose cable reads slack (below [`TAUT_N`]) reels it in at [`REEL_IN_M_S`] until it is taut
//! again (at most [`REEL_IN_MAX_M`] in all): an arm or forearm left swinging on a slack cable after
//! a cut of the other (the joints have no friction) is caught by its cable and damped by it.
//! A lost tension is first taken for a slack cable: once both cables read above [`RESUME_N`] for
//! [`RESUME_S`] the supervisor resumes tracking along a [`RecoveryBlend`] from the held pose back
//! onto the trajectory (at most [`MAX_RECOVERIES`] times). Meanwhile it keeps the cable's length
//! balance from what it senses: the cable the spool paid out since the cable last read taut
//! (the measured motor speeds through Eq. 13) against the change of its path (the encoders through
//! the believed model's lengths, Eq. 2, 36), with the stretch it last had (tension · length / EA).
//! A slack cable is longer than its path; a cable whose path has grown [`CUT_MARGIN_M`] beyond
//! its length and still reads no tension cannot be slack: it is reported cut
//! ([`Detection::CableCut`]), and the crane stays held. (Cut, the joint the cable held falls
//! under gravity and lengthens its path at once: ℓ̈ = G M⁻¹ Gᵀ T* > 0 from rest.) A cable still
//! slack after [`REEL_IN_MAX_M`] of reeling is taken for cut too, and the crane stays held. While
//! nothing is detected it passes the law's commands through untouched (the tracking is bit-identical to a run
//! without it).
//!
//! Detectors, in the order they are checked each control tick:
//! - **implausible encoder jump**: the reading moved by more than [`JUMP_LIMIT_DEG`] beyond the
//!   motion the measured motor speeds explain through Eq. (18)–(20) in one tick;
//! - **frozen encoder**: the reading has not changed by a single bit, for longer than the encoders'
//!   sample period, while the measured motor speeds (Eq. 18–20) moved the joint by more than
//!   [`FROZEN_MOTION_DEG`], or (encoders with noise) for [`FROZEN_NOISY_S`];
//! - **growing tension oscillation**: a cable's tension through a band-pass ([`OSC_FILTER_S`])
//!   swings with [`OSC_HALF_CYCLES`] half-cycles in a row at a steady period
//!   ([`OSC_PERIOD_SPREAD`]) and a frequency within [`OSC_BAND_HZ`], each peak larger than the last
//!   one of its sign, the last above [`OSC_MIN_N`] and [`OSC_MIN_FRACTION`] of the mean tension,
//!   the envelope growing at a rate within
//!   [`OSC_GROWTH`]: an unstable loop (`lsms stability`) ringing up before a cable goes slack,
//!   reported with its frequency and growth rate;
//! - **tension lost**: a cable's tension reading below [`TENSION_LOST_N`] for [`TENSION_LOST_S`],
//!   unless within [`STEP_EXPLAINS_S`] of a commanded step (a slack the law rides out)
//!   (a cut cable, or a slack one: the paper's law has no authority over a joint then). Every cable
//!   whose reading has stayed low that long is reported: a cut can take the other cable slack within
//!   the same tick (cable B cut in the middle of a move of all three joints leaves A slack at the
//!   next 400 Hz reading too), and then the readings cannot tell which one went first;
//! - **motor stall**: the measured speed away from the speed the motor's known lag and limits make
//!   of the commands by more than a band around its speed error δ̄ (Assumption 5), for
//!   [`STALL_S`];
//! - **payload lost**: both tension readings fall by more than [`SUDDEN_FALL`] of their value in one
//!   tick (neither to zero, which is a cut), unless the supervisor's own commands stepped within
//!   [`STEP_EXPLAINS_S`] before (a trajectory starting with a velocity step rings the cables as
//!   hard): the crane unloaded at once. (On 200 random feasible
//!   trajectories both fell together by at most 7 % in a tick; 35 kg falling off K takes 38 % and 47 %.
//!   The payload the static moment balance of [`lsms_control::statics`] reads from cable B's tension
//!   is no detector: with point pulleys and the believed transitions it is off by half the payload at
//!   some poses of Ω_s.)
//! - **tracking lost**: a sensed joint error beyond [`TRACKING_LOST_DEG`];
//! - **overload** (when given the crane's rated load, [`Supervisor::with_overload_guard`]): the
//!   payload the crane estimates from its tension readings and encoders
//!   ([`lsms_control::payload`]) above the rated load by more than [`OVERLOAD_MARGIN`] for
//!   [`OVERLOAD_S`]: a lift of more than the crane may carry (an unstructured payload heavier than
//!   declared); the crane is held with it.
//!
//! One tick's review does not allocate.

use crate::faults::Motor;
use crate::profile::{ProfileKind, HARDWARE_SPEED_ERROR};
use lsms_control::trajectory::Sample;
use lsms_control::{AnalyticModel, Cable, Joint, Readings};
use lsms_model::CraneModel;
use std::fmt;

/// A reading that moves by more than this (deg) beyond the motion the motors explain in one tick is
/// implausible (normal innovations are about the encoder noise, 0.01°).
pub const JUMP_LIMIT_DEG: f64 = 0.5;
/// A reading that stays bit-identical while the motors move the joint by more than this (deg, about
/// 9 encoder quanta) is frozen.
pub const FROZEN_MOTION_DEG: f64 = 0.05;
/// A noisy encoder whose reading stays bit-identical for this long (s) is frozen (with 0.005° of
/// noise on a 0.0055° quantum a live reading repeats with probability ≈ 0.3 per sample).
pub const FROZEN_NOISY_S: f64 = 0.5;
/// A tension reading below this (N) is a lost cable (the static tensions over Ω_s are tens of N or more).
pub const TENSION_LOST_N: f64 = 2.0;
/// Time constants (s) of the band-pass a tension oscillation is measured through: the difference
/// of a fast running mean (which takes out the load cells' tick-to-tick ripple) and a slow one
/// (which takes out the tension's drift with the pose).
pub const OSC_FILTER_S: [f64; 2] = [0.01, 0.5];
/// Half-cycles in a row whose peaks must each grow (against the last peak of the same sign), at a
/// steady period, for a tension oscillation to be reported: four whole cycles.
pub const OSC_HALF_CYCLES: usize = 8;
/// Largest spread of the half-cycles' lengths about their mean (fraction): a mode rings at one
/// frequency, the crossings of a transient do not.
pub const OSC_PERIOD_SPREAD: f64 = 0.25;
/// Smallest last half-cycle peak (N) of a reported tension oscillation.
pub const OSC_MIN_N: f64 = 20.0;
/// Smallest last half-cycle peak of a reported tension oscillation as a fraction of the cable's
/// mean tension (the band-pass's slow running mean): a ring of a few percent of the tension is far
/// from slackening the cable. The hardware elbow test with 50 Hz encoders rings cable A at 3.1 Hz
/// by 10–24 N on 440 N (5 %), waxing and waning all run long, and a stable loop's beat meets the
/// growth test; the unstable 3× crane's ring is reported at 19 % of its tension, 2.1 s before the
/// slack.
pub const OSC_MIN_FRACTION: f64 = 0.1;
/// Frequencies (Hz) of a reported tension oscillation: the cable modes of the family's cranes
/// (1.5–3.8 Hz for the L35 and its 3× member, `lsms stability`), with room on both sides.
pub const OSC_BAND_HZ: [f64; 2] = [0.5, 10.0];
/// Envelope growth rates (1/s) of a reported tension oscillation: an unstable loop's mode grows
/// steadily at a fraction to a few per second (0.2–0.9 /s on the 3× crane); faster "growth" is a
/// transient's onset.
pub const OSC_GROWTH: [f64; 2] = [0.05, 5.0];
/// How long (s) a tension reading must stay below [`TENSION_LOST_N`]: one tick at 400 Hz (on the
/// paper's four tests the readings stay above 77 N).
pub const TENSION_LOST_S: f64 = 0.0025;
/// How long (s) a motor must stay outside its speed band to be stalled.
pub const STALL_S: f64 = 0.0025;
/// Fraction of both tension readings that must vanish in one tick for the payload to count as lost.
pub const SUDDEN_FALL: f64 = 0.2;
/// A command that changes by more than this fraction of the motor's URDF top speed in one tick is a
/// commanded step (a trajectory starting with a velocity step): a sudden fall of the tensions within
/// [`STEP_EXPLAINS_S`] after it is the crane answering it, not a payload falling off.
pub const COMMAND_STEP: f64 = 0.02;

/// How long (s) after a commanded step a sudden tension fall, or a slack cable, is taken as the
/// crane's answer to it and left to the law. A 5°/s velocity step at t = 0 (the fault tests' case)
/// rings a cable slack from 0.225 s to 0.64 s and both tensions fall by 22–25 % in a tick at
/// 0.585 s; the law alone keeps every joint within 0.37°, where holding and recovering reached
/// 4.2°. The other detectors stay armed meanwhile: a cut in the window shows as lost tracking
/// ([`TRACKING_LOST_DEG`]), or as a lost tension once the window has passed.
pub const STEP_EXPLAINS_S: f64 = 1.0;
/// A sensed joint error beyond this (deg) ends tracking (Table III's worst is about 1°).
pub const TRACKING_LOST_DEG: f64 = 5.0;
/// While holding, a cable whose tension has read below this (N) for [`SLACK_REEL_S`] is reeled in.
pub const TAUT_N: f64 = 2.0;
/// How long (s) a cable must read slack before a holding spool reels it in (a payload that falls
/// off leaves both cables slack for about 60 ms while the crane springs back).
pub const SLACK_REEL_S: f64 = 0.1;
/// Rate (m/s of cable) at which a holding spool reels in its slack cable.
pub const REEL_IN_M_S: f64 = 0.025;
/// Most cable (m) a holding spool reels in over a run (a cut cable has no end to catch).
pub const REEL_IN_MAX_M: f64 = 0.2;
/// A cable whose tension was lost counts as recovered once both readings stay above this (N) for
/// [`RESUME_S`]; then tracking resumes along a blend ([`RecoveryBlend`]).
pub const RESUME_N: f64 = 20.0;
/// How long (s) both tensions must read above [`RESUME_N`] before tracking resumes.
pub const RESUME_S: f64 = 0.2;
/// Shortest blend (s) from the held crane back onto the trajectory.
pub const BLEND_MIN_S: f64 = 2.0;
/// Most recoveries from lost tension in one run; after them a lost tension holds the crane.
pub const MAX_RECOVERIES: u32 = 3;
/// A cable that reads no tension while its path is this much (m) longer than the cable (the
/// length the spool paid out and the stretch it last had) is cut, not slack: 2 mm is 2.7 kN of
/// tension on the L35's cables (EA 2 MN over 1.5 m), and 50 times the path's noise from the
/// encoders' (0.005° on moment arms under 0.5 m).
pub const CUT_MARGIN_M: f64 = 0.002;
/// How far (fraction) the estimated payload may exceed the rated load before it is an overload:
/// the estimate's error in the slow moves of a mission (0.3 % at rest, a few % at a lift-off's
/// ring, which [`OVERLOAD_S`] rides out).
pub const OVERLOAD_MARGIN: f64 = 0.1;
/// How long (s) the estimate must stay over the rated load (plus [`OVERLOAD_MARGIN`]).
pub const OVERLOAD_S: f64 = 0.5;
/// Time constant (s) of the overload guard's payload estimate.
pub const OVERLOAD_TAU_S: f64 = 0.5;

/// What the supervisor knows of its motors: the velocity loops' lag and limits, and the speed error
/// bound δ̄ of Assumption 5.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorKnowledge {
    /// First-order lag τ (s) of the velocity loops; 0 = they follow the command at once.
    pub tau: f64,
    /// Speed limits (rad/s) of ω0, ω_A, ω_B.
    pub max_speed: [f64; 3],
    /// Acceleration limits (rad/s²).
    pub max_accel: [f64; 3],
    /// Speed error bounds δ̄ (rad/s), Assumption 5.
    pub delta_bar: [f64; 3],
    /// How far (rad/s) a motor speed reading may be from the speed itself, by the motor encoder's
    /// counts and noise ([`crate::sensing::speed_resolution`]; 0 for an exact reading).
    pub speed_resolution: [f64; 3],
}

/// Everything the supervisor is told before a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupervisorConfig {
    /// The analytic model it believes (the law's), for Eq. (18)–(20).
    pub model: AnalyticModel,
    /// The motors.
    pub motors: MotorKnowledge,
    /// Whether the encoders carry noise (then a reading that never changes is dead).
    pub encoder_noise: bool,
    /// Time (s) between the encoders' samples when they are slower than the control rate (0: a
    /// fresh reading every tick). A reading held that long is a held sample, not a frozen encoder.
    pub encoder_period_s: f64,
    /// Control rate (Hz) at which [`Supervisor::review`] is called.
    pub control_hz: f64,
    /// The joints' rate limits (rad/s), for the recovery blend.
    pub rate_max: [f64; 3],
    /// A change of command (rad/s) in one tick beyond which it is a commanded step ([`COMMAND_STEP`]
    /// of the URDF's top speeds).
    pub step_speed: [f64; 3],
    /// Whether a lost tension that comes back (a slack cable, not a cut) is recovered from: the
    /// slack reeled in, then tracking resumed along a blend; otherwise every fault holds for good.
    pub recover: bool,
    /// The cables' EA (N) of A and B, the URDF's: the stretch in the length balance that tells a
    /// cut from a slack.
    pub cable_ea: [f64; 2],
}

impl SupervisorConfig {
    /// The supervisor of a profile at `control_hz`: the controller's belief `model`, the profile's
    /// motors (15 ms lag, the URDF's limits, δ̄ of the hardware profile; ideal motors on the ideal
    /// profile) and encoders (noisy on the hardware profile).
    pub fn for_profile(
        crane: &CraneModel,
        model: AnalyticModel,
        profile: ProfileKind,
        control_hz: f64,
    ) -> Self {
        let max_speed = crane.motor_max_speeds();
        let max_accel = crane.motor_max_accels();
        let (motors, noise) = match profile {
            ProfileKind::Ideal => (
                MotorKnowledge {
                    tau: 0.0,
                    max_speed: [f64::INFINITY; 3],
                    max_accel: [f64::INFINITY; 3],
                    delta_bar: [0.0; 3],
                    speed_resolution: [0.0; 3],
                },
                false,
            ),
            ProfileKind::Hardware => (
                MotorKnowledge {
                    tau: 0.015,
                    max_speed,
                    max_accel,
                    delta_bar: HARDWARE_SPEED_ERROR,
                    speed_resolution: crane
                        .motor_encoders
                        .map(|e| crate::sensing::speed_resolution(&e, control_hz)),
                },
                true,
            ),
        };
        SupervisorConfig {
            model,
            motors,
            encoder_noise: noise,
            encoder_period_s: 0.0,
            control_hz,
            rate_max: crane.limits.rate_max,
            step_speed: max_speed.map(|w| COMMAND_STEP * w),
            recover: true,
            cable_ea: [crane.cables[0].ea, crane.cables[1].ea],
        }
    }
}

/// A fault the supervisor detected, with the figures that gave it away.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Detection {
    /// A reading moved implausibly far in one tick.
    EncoderJump {
        /// The joint.
        joint: Joint,
        /// The unexplained part of the move (deg).
        jump_deg: f64,
    },
    /// A reading froze while the joint moved.
    EncoderFrozen {
        /// The joint.
        joint: Joint,
        /// How far the motors moved the joint meanwhile (deg).
        moved_deg: f64,
        /// How long the reading has not changed (s).
        for_s: f64,
    },
    /// A cable's tension oscillates with a growing envelope (an unstable loop), before it goes
    /// slack.
    TensionOscillation {
        /// The cable.
        cable: Cable,
        /// The oscillation's frequency (Hz), from its half-cycles.
        frequency_hz: f64,
        /// Its envelope's growth rate (1/s).
        growth_per_s: f64,
        /// Its last half-cycle peak about the running mean (N).
        amplitude_n: f64,
        /// The cable's mean tension then (N): the band-pass's slow running mean.
        mean_n: f64,
    },
    /// One or both cables' tension readings vanished: slack, until the length balance says cut
    /// ([`Detection::CableCut`]) or both read taut again ([`Detection::Resumed`]).
    TensionLost {
        /// Which of A, B read below [`TENSION_LOST_N`] for [`TENSION_LOST_S`] (at least one).
        lost: [bool; 2],
        /// The readings of A, B (N).
        tension: [f64; 2],
    },
    /// After a lost tension: the cable reads no tension while its path has grown longer than the
    /// cable by more than [`CUT_MARGIN_M`] (module docs), so it cannot be slack: it is cut.
    CableCut {
        /// The cable.
        cable: Cable,
        /// By how much its path exceeds the cable, stretch included (m).
        path_over_cable_m: f64,
        /// The cable's tension reading (N).
        tension: f64,
    },
    /// A motor does not turn as commanded.
    MotorStall {
        /// The motor.
        motor: Motor,
        /// The speed its lag and limits make of the commands (rad/s).
        expected: f64,
        /// Its measured speed (rad/s).
        measured: f64,
    },
    /// Both tensions fell at once: the payload came off.
    PayloadLost {
        /// The fractions of the tensions of A and B that vanished in one tick.
        fall: [f64; 2],
    },
    /// Not a fault: both cables are taut again after a lost tension, and tracking resumes along a
    /// blend from the held pose back onto the trajectory.
    Resumed {
        /// Length of the blend (s).
        blend_s: f64,
    },
    /// A sensed joint error grew beyond [`TRACKING_LOST_DEG`].
    TrackingLost {
        /// The joint.
        joint: Joint,
        /// Its sensed error (deg).
        error_deg: f64,
    },
    /// The estimated payload is over the rated load.
    Overload {
        /// The crane's estimate (kg).
        estimate_kg: f64,
        /// Its rated load (kg).
        rated_kg: f64,
    },
}

impl Detection {
    /// A short name of the detection (`encoder-jump`, `tension-lost`, …) for reports.
    pub fn key(&self) -> &'static str {
        match self {
            Detection::EncoderJump { .. } => "encoder-jump",
            Detection::EncoderFrozen { .. } => "encoder-frozen",
            Detection::TensionOscillation { .. } => "tension-oscillation",
            Detection::TensionLost { .. } => "tension-lost",
            Detection::CableCut { .. } => "cable-cut",
            Detection::MotorStall { .. } => "motor-stall",
            Detection::PayloadLost { .. } => "payload-lost",
            Detection::Resumed { .. } => "resumed",
            Detection::TrackingLost { .. } => "tracking-lost",
            Detection::Overload { .. } => "overload",
        }
    }
}

impl fmt::Display for Detection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Detection::EncoderJump { joint, jump_deg } => write!(
                f,
                "{} encoder jumped {jump_deg:.3} deg in one tick beyond what the motors explain",
                joint.name()
            ),
            Detection::EncoderFrozen {
                joint,
                moved_deg,
                for_s,
            } => write!(
                f,
                "{} encoder frozen for {for_s:.3} s while the motors moved the joint {moved_deg:.3} deg",
                joint.name()
            ),
            Detection::TensionOscillation {
                cable,
                frequency_hz,
                growth_per_s,
                amplitude_n,
                mean_n,
            } => write!(
                f,
                "cable {cable}'s tension oscillates at {frequency_hz:.2} Hz, its envelope growing at \
                 {growth_per_s:.2} /s (now ±{amplitude_n:.0} N on {mean_n:.0} N): the loop is \
                 unstable (lsms stability)"
            ),
            Detection::TensionLost { lost, tension } => match lost {
                [true, true] => write!(
                    f,
                    "cables A and B lost their tension in the same tick ({:.2} N, {:.2} N): \
                     held as slack until they read taut again or their lengths say cut",
                    tension[0], tension[1]
                ),
                _ => {
                    let c = if lost[0] { Cable::A } else { Cable::B };
                    write!(
                        f,
                        "cable {c} lost its tension ({:.2} N): held as slack until it reads taut \
                         again or its length says cut",
                        tension[c.index()]
                    )
                }
            },
            Detection::CableCut {
                cable,
                path_over_cable_m,
                tension,
            } => write!(
                f,
                "cable {cable} is cut: it reads {tension:.2} N while the encoders and its spool put \
                 its path {:.1} mm longer than the cable (a slack cable is longer than its path)",
                path_over_cable_m * 1e3
            ),
            Detection::MotorStall {
                motor,
                expected,
                measured,
            } => write!(
                f,
                "motor {motor} stalled: measured {measured:.3} rad/s, expected {expected:.3} rad/s"
            ),
            Detection::PayloadLost { fall } => write!(
                f,
                "payload lost: the tensions of A and B fell by {:.0} % and {:.0} % in one tick",
                100.0 * fall[0],
                100.0 * fall[1]
            ),
            Detection::Resumed { blend_s } => write!(
                f,
                "both cables taut again: tracking resumes along a {blend_s:.2} s blend onto the trajectory"
            ),
            Detection::TrackingLost { joint, error_deg } => {
                write!(f, "{} tracking lost: sensed error {error_deg:.2} deg", joint.name())
            }
            Detection::Overload {
                estimate_kg,
                rated_kg,
            } => write!(
                f,
                "overload: the crane estimates {estimate_kg:.2} kg on it, over its rated {rated_kg} kg"
            ),
        }
    }
}

/// A supervisor above a control law: it reviews the law's commands once per control tick.
pub trait Supervise {
    /// Review the law's commands `omega_c` at tick time `t` (s) with the crane's readings `obs`
    /// (encoders, motor speeds, tension readings: the true state is not in them) and the desired
    /// state `desired`; it may replace them (to hold the crane), and returns a detection when it
    /// newly detects a fault.
    fn review(
        &mut self,
        t: f64,
        obs: &Readings,
        desired: &Sample,
        omega_c: &mut [f64; 3],
    ) -> Option<Detection>;

    /// Whether the supervisor has taken over (the law's commands no longer reach the motors).
    fn holding(&self) -> bool;

    /// The desired state the law is handed at `t` (s): `desired`, the reference's, unless the
    /// supervisor re-planned it (a blend back onto the trajectory after a recovery).
    fn desired(&mut self, _t: f64, desired: Sample) -> Sample {
        desired
    }
}

/// A blend from the pose θ_r where the crane was held at rest back onto the trajectory:
/// θ_ref(t) = θ_r + s(τ) (θ_d(t) − θ_r), τ = (t − t_r)/T, s = 10τ³ − 15τ⁴ + 6τ⁵, so θ_ref starts at
/// θ_r at rest (no velocity step, which would put the cables slack again) and meets θ_d, θ̇_d, θ̈_d at
/// τ = 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecoveryBlend {
    /// Start time t_r (s).
    pub t0: f64,
    /// Length T (s).
    pub duration: f64,
    /// The held pose θ_r (rad, sensed).
    pub from: [f64; 3],
}

impl RecoveryBlend {
    /// The blended desired state at `t` from the trajectory's `d`.
    pub fn sample(&self, t: f64, d: &Sample) -> Sample {
        let tau = ((t - self.t0) / self.duration).clamp(0.0, 1.0);
        let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
        let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / self.duration;
        let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (self.duration * self.duration);
        let mut out = *d;
        for j in 0..3 {
            let gap = d.theta[j] - self.from[j];
            out.theta[j] = self.from[j] + s * gap;
            out.theta_dot[j] = s * d.theta_dot[j] + ds * gap;
            out.theta_ddot[j] = s * d.theta_ddot[j] + 2.0 * ds * d.theta_dot[j] + dds * gap;
        }
        out
    }
}

/// What the supervisor is doing.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    /// Passing the law's commands through, detectors armed.
    Watching,
    /// Holding the crane for good (a fault it cannot recover from).
    Holding,
    /// Holding after a lost tension, reeling the slack in, waiting for both cables to be taut.
    Recovering,
    /// Tracking again along a blend back onto the trajectory (detectors armed).
    Blending(RecoveryBlend),
}

/// The fault supervisor of the module docs.
#[derive(Clone, Debug)]
pub struct Supervisor {
    cfg: SupervisorConfig,
    h: f64,
    /// The last tick's sensed angles, measured motor speeds and tension readings.
    prev: Option<([f64; 3], [f64; 3], [f64; 2])>,
    /// The commands sent at the last tick (held over the period since).
    sent: [f64; 3],
    /// The motors' expected speeds (the known lag and limits applied to the commands).
    expected: [f64; 3],
    stall_ticks: [u32; 3],
    frozen_ticks: [u32; 3],
    frozen_motion: [f64; 3],
    tension_ticks: [u32; 2],
    oscillation: [OscillationWatch; 2],
    mode: Mode,
    detection: Option<(f64, Detection)>,
    /// Ticks since the last commanded step (saturating).
    since_step: u32,
    /// Ticks both cables have read taut while recovering.
    taut_ticks: u32,
    /// Recoveries so far.
    recoveries: u32,
    /// Cable reeled in while holding (m), per cable.
    reeled: [f64; 2],
    /// Ticks each cable has read slack while holding.
    slack_ticks: [u32; 2],
    /// The per-tick constants of the detectors, formed once from `cfg` and `h`.
    k: TickConstants,
    /// The overload guard, if given the rated load.
    overload: Option<OverloadGuard>,
    /// The length balance of each cable (module docs).
    balance: [LengthBalance; 2],
    /// The motor speed readings of the last tick, for the balance's trapezoid.
    balance_omega: Option<[f64; 3]>,
}

/// One cable's length balance: the cable its spool has paid out over the run (m, from the measured
/// motor speeds, Eq. 13), and the last tick on which it read a tension.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct LengthBalance {
    /// Cable paid out since the start (m): −i r ∫ω dt, trapezoidal over the ticks.
    paid: f64,
    /// At the last tick with a tension reading ≥ [`TENSION_LOST_N`]: paid out then, the sensed
    /// (θ1, θ2) and the tension (N).
    taut: Option<(f64, [f64; 2], f64)>,
}

/// The overload detector: the payload estimate and how long it has been over the rated load.
#[derive(Clone, Debug)]
struct OverloadGuard {
    estimator: lsms_control::payload::PayloadEstimator,
    rated_kg: f64,
    over_ticks: u32,
}

/// What the detectors' thresholds come to at the supervisor's tick: formed once in
/// [`Supervisor::new`] by the same expressions the detectors evaluated at every tick.
#[derive(Clone, Copy, Debug, PartialEq)]
struct TickConstants {
    /// The known lag's decay over one tick, e^(−h/τ) (0 for τ = 0).
    decay: f64,
    /// Ticks of [`FROZEN_NOISY_S`].
    noisy: u32,
    /// Ticks of [`TENSION_LOST_S`].
    lost: u32,
    /// Ticks of [`STALL_S`].
    stall: u32,
    /// Ticks of [`STEP_EXPLAINS_S`].
    explains: u32,
}

impl Supervisor {
    /// A supervisor told `cfg`, with nothing seen yet.
    pub fn new(cfg: SupervisorConfig) -> Self {
        let h = 1.0 / cfg.control_hz;
        let tau = cfg.motors.tau;
        let k = TickConstants {
            decay: if tau > 0.0 { (-h / tau).exp() } else { 0.0 },
            noisy: ticks_of(FROZEN_NOISY_S, h),
            lost: ticks_of(TENSION_LOST_S, h),
            stall: ticks_of(STALL_S, h),
            explains: ticks_of(STEP_EXPLAINS_S, h),
        };
        Supervisor {
            h,
            cfg,
            prev: None,
            sent: [0.0; 3],
            expected: [0.0; 3],
            stall_ticks: [0; 3],
            frozen_ticks: [0; 3],
            frozen_motion: [0.0; 3],
            tension_ticks: [0; 2],
            oscillation: [OscillationWatch::default(); 2],
            mode: Mode::Watching,
            detection: None,
            taut_ticks: 0,
            recoveries: 0,
            since_step: u32::MAX,
            reeled: [0.0; 2],
            slack_ticks: [0; 2],
            k,
            overload: None,
            balance: [LengthBalance::default(); 2],
            balance_omega: None,
        }
    }

    /// Advance the cables' length balance by one tick of readings `obs` (the motor speeds of the
    /// last tick and this one, trapezoidal).
    fn advance_balance(&mut self, obs: &Readings) {
        let prev_omega = self.balance_omega.replace(obs.omega);
        let act = &self.cfg.model.act;
        let ir = [act.i_a * act.r_a, act.i_b * act.r_b];
        for c in 0..2 {
            let w = obs.omega[1 + c];
            let mean = prev_omega.map_or(w, |p| 0.5 * (p[1 + c] + w));
            // ℓ̇0 = −i r ω (Eq. 13).
            self.balance[c].paid -= ir[c] * mean * self.h;
            if obs.tension[c] >= TENSION_LOST_N {
                self.balance[c].taut = Some((
                    self.balance[c].paid,
                    [obs.theta[1], obs.theta[2]],
                    obs.tension[c],
                ));
            }
        }
    }

    /// By how much the path of cable `c` now exceeds the cable (m, stretch included; negative: the
    /// cable is longer than its path, slack), from the readings `obs`; `None` before it ever read
    /// a tension.
    fn path_over_cable(&self, c: usize, obs: &Readings) -> Option<f64> {
        let (paid_then, th, t_then) = self.balance[c].taut?;
        let length = |t1: f64, t2: f64| {
            let cs = self.cfg.model.cables(t1, t2);
            if c == 0 {
                cs.a.length
            } else {
                cs.b.length
            }
        };
        let then = length(th[0], th[1]);
        let now = length(obs.theta[1], obs.theta[2]);
        let stretch = t_then * then / self.cfg.cable_ea[c];
        Some((now - then) - (self.balance[c].paid - paid_then) + stretch)
    }

    /// The supervisor with the overload detector (module docs): `estimator` estimates the payload
    /// from the readings, `rated_kg` is the crane's rated load.
    pub fn with_overload_guard(
        mut self,
        estimator: lsms_control::payload::PayloadEstimator,
        rated_kg: f64,
    ) -> Self {
        self.overload = Some(OverloadGuard {
            estimator,
            rated_kg,
            over_ticks: 0,
        });
        self
    }

    /// Forget what the detectors saw (after a hold: the motors' expected speeds become the measured).
    fn rearm(&mut self, obs: &Readings) {
        self.prev = None;
        self.expected = obs.omega;
        self.stall_ticks = [0; 3];
        self.frozen_ticks = [0; 3];
        self.frozen_motion = [0.0; 3];
        self.tension_ticks = [0; 2];
        self.oscillation = [OscillationWatch::default(); 2];
    }

    /// Hold the crane: every motor at 0, a cable slack for [`SLACK_REEL_S`] reeled in (at most
    /// [`REEL_IN_MAX_M`]).
    fn hold(&mut self, obs: &Readings, omega_c: &mut [f64; 3]) {
        *omega_c = [0.0; 3];
        let act = &self.cfg.model.act;
        let ir = [act.i_a * act.r_a, act.i_b * act.r_b];
        let wait = self.ticks(SLACK_REEL_S);
        for c in 0..2 {
            let slack = obs.tension[c].is_finite() && obs.tension[c] < TAUT_N;
            self.slack_ticks[c] = if slack { self.slack_ticks[c] + 1 } else { 0 };
            if self.slack_ticks[c] >= wait && self.reeled[c] < REEL_IN_MAX_M {
                // ω > 0 shortens the paid-out cable (Eq. 13: ℓ̇0 = −ω i r).
                omega_c[1 + c] = REEL_IN_M_S / ir[c];
                self.reeled[c] += REEL_IN_M_S * self.h;
            }
        }
    }

    /// The blend back onto the trajectory from the sensed pose at `t`: long enough that its extra
    /// rate, 1.875 |θ_d − θ_r| / T at most, stays within half the joints' rate limits.
    fn blend_from(&self, t: f64, obs: &Readings, desired: &Sample) -> RecoveryBlend {
        let mut duration = BLEND_MIN_S;
        for j in 0..3 {
            let gap = (desired.theta[j] - obs.theta[j]).abs();
            duration = duration.max(1.875 * gap / (0.5 * self.cfg.rate_max[j]));
        }
        RecoveryBlend {
            t0: t,
            duration,
            from: obs.theta,
        }
    }

    /// The detection that made it hold the crane, with its time (s).
    pub fn detection(&self) -> Option<(f64, Detection)> {
        self.detection
    }

    /// Ticks a condition lasting `s` seconds takes (at least 1).
    fn ticks(&self, s: f64) -> u32 {
        ticks_of(s, self.h)
    }

    /// Advance the motors' expected speeds over the last period under the commands sent then.
    fn predict_motors(&mut self) {
        let m = &self.cfg.motors;
        let a = self.k.decay;
        for i in 0..3 {
            let target = self.sent[i].clamp(-m.max_speed[i], m.max_speed[i]);
            let lagged = target + (self.expected[i] - target) * a;
            let dmax = m.max_accel[i] * self.h;
            self.expected[i] += (lagged - self.expected[i]).clamp(-dmax, dmax);
        }
    }

    /// Every detector on this tick, in the order of the module docs.
    fn detect(&mut self, obs: &Readings, desired: &Sample) -> Option<Detection> {
        let th = obs.theta;
        let omega = obs.omega;
        self.predict_motors();
        let prev = self.prev.replace((th, omega, obs.tension));
        if let Some((pth, pomega, _)) = prev {
            let mean = [0, 1, 2].map(|i| 0.5 * (pomega[i] + omega[i]));
            let rate = self.cfg.model.joint_rates(&pth, &mean);
            for j in Joint::ALL {
                let k = j.index();
                let unexplained = (th[k] - pth[k]) - rate[k] * self.h;
                if unexplained.abs() > JUMP_LIMIT_DEG.to_radians() {
                    return Some(Detection::EncoderJump {
                        joint: j,
                        jump_deg: unexplained.to_degrees(),
                    });
                }
            }
            let noisy_ticks = self.k.noisy;
            for j in Joint::ALL {
                let k = j.index();
                if th[k].to_bits() == pth[k].to_bits() {
                    self.frozen_ticks[k] += 1;
                    self.frozen_motion[k] += rate[k] * self.h;
                } else {
                    self.frozen_ticks[k] = 0;
                    self.frozen_motion[k] = 0.0;
                }
                // A reading unchanged for no longer than the encoders' sample period is the last
                // sample, held until the next: the joint may move meanwhile.
                let held_sample = self.frozen_ticks[k] as f64 * self.h
                    <= self.cfg.encoder_period_s + 0.5 * self.h;
                let moved =
                    !held_sample && self.frozen_motion[k].abs() > FROZEN_MOTION_DEG.to_radians();
                let dead = self.cfg.encoder_noise && self.frozen_ticks[k] >= noisy_ticks;
                if self.frozen_ticks[k] > 0 && (moved || dead) {
                    return Some(Detection::EncoderFrozen {
                        joint: j,
                        moved_deg: self.frozen_motion[k].to_degrees(),
                        for_s: self.frozen_ticks[k] as f64 * self.h,
                    });
                }
            }
        }
        for c in Cable::ALL {
            let tn = obs.tension[c.index()];
            if let Some((frequency_hz, growth_per_s, amplitude_n, mean_n)) =
                self.oscillation[c.index()].add(obs.t, tn, self.h)
            {
                return Some(Detection::TensionOscillation {
                    cable: c,
                    frequency_hz,
                    growth_per_s,
                    amplitude_n,
                    mean_n,
                });
            }
        }
        let lost_ticks = self.k.lost;
        let mut lost = [false; 2];
        for c in 0..2 {
            let tn = obs.tension[c];
            if tn.is_finite() && tn < TENSION_LOST_N {
                self.tension_ticks[c] += 1;
                lost[c] = self.tension_ticks[c] >= lost_ticks;
            } else {
                self.tension_ticks[c] = 0;
            }
        }
        let slack_explained = self.since_step <= self.k.explains;
        if (lost[0] || lost[1]) && !slack_explained {
            return Some(Detection::TensionLost {
                lost,
                tension: obs.tension,
            });
        }
        let stall_ticks = self.k.stall;
        for motor in Motor::ALL {
            let i = motor.index();
            let m = &self.cfg.motors;
            let band =
                2.0 * m.delta_bar[i] + 0.2 * self.expected[i].abs() + 0.05 + m.speed_resolution[i];
            if (omega[i] - self.expected[i]).abs() > band {
                self.stall_ticks[i] += 1;
                if self.stall_ticks[i] >= stall_ticks {
                    return Some(Detection::MotorStall {
                        motor,
                        expected: self.expected[i],
                        measured: omega[i],
                    });
                }
            } else {
                self.stall_ticks[i] = 0;
            }
        }
        if let Some((_, _, pt)) = prev {
            let fall = [0, 1].map(|c| (pt[c] - obs.tension[c]) / pt[c]);
            let explained = self.since_step <= self.k.explains;
            if fall[0] > SUDDEN_FALL && fall[1] > SUDDEN_FALL && !explained {
                return Some(Detection::PayloadLost { fall });
            }
        }
        for j in Joint::ALL {
            let e = th[j.index()] - desired.theta[j.index()];
            if e.abs() > TRACKING_LOST_DEG.to_radians() {
                return Some(Detection::TrackingLost {
                    joint: j,
                    error_deg: e.to_degrees(),
                });
            }
        }
        let over_s = ticks_of(OVERLOAD_S, self.h);
        if let Some(g) = &mut self.overload {
            let over = g
                .estimator
                .update(obs)
                .is_some_and(|m| m > g.rated_kg * (1.0 + OVERLOAD_MARGIN));
            g.over_ticks = if over { g.over_ticks + 1 } else { 0 };
            if g.over_ticks >= over_s {
                return Some(Detection::Overload {
                    estimate_kg: g.estimator.estimate().unwrap_or(f64::NAN),
                    rated_kg: g.rated_kg,
                });
            }
        }
        None
    }
}

/// The growing-oscillation detector of one cable's tension: a running mean, the sign of the
/// deviation from it, and the peaks and end times of the last half-cycles (a fixed ring).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct OscillationWatch {
    /// The fast and slow running means of the band-pass.
    mean: Option<[f64; 2]>,
    sign: i8,
    peak: f64,
    /// Whether a whole half-cycle is under way (the first one, cut by the start, is not counted).
    counting: bool,
    peaks: [f64; OSC_HALF_CYCLES],
    ends: [f64; OSC_HALF_CYCLES],
    n: usize,
}

impl OscillationWatch {
    /// Take in the tension reading `tn` (N) at `t` (s), ticks of `h` (s): the oscillation's frequency
    /// (Hz), growth rate (1/s), amplitude (N) and the mean tension (N) when it now meets the
    /// detector's conditions.
    fn add(&mut self, t: f64, tn: f64, h: f64) -> Option<(f64, f64, f64, f64)> {
        if !tn.is_finite() {
            return None;
        }
        let m = match self.mean {
            None => [tn, tn],
            Some(m) => [0, 1].map(|i| m[i] + (tn - m[i]) * (h / OSC_FILTER_S[i]).min(1.0)),
        };
        self.mean = Some(m);
        let dev = m[0] - m[1];
        let sign = if dev > 0.0 {
            1
        } else if dev < 0.0 {
            -1
        } else {
            self.sign
        };
        let mut out = None;
        if sign != self.sign && self.sign != 0 {
            if self.counting {
                self.peaks.copy_within(1.., 0);
                self.ends.copy_within(1.., 0);
                self.peaks[OSC_HALF_CYCLES - 1] = self.peak;
                self.ends[OSC_HALF_CYCLES - 1] = t;
                self.n = (self.n + 1).min(OSC_HALF_CYCLES);
                out = self.verdict(m[1]);
            }
            self.counting = true;
            self.peak = 0.0;
        }
        self.sign = sign;
        self.peak = self.peak.max(dev.abs());
        out
    }

    /// Whether the last half-cycles show a growing oscillation about the mean tension `mean` (N):
    /// (frequency, growth, amplitude, mean).
    fn verdict(&self, mean: f64) -> Option<(f64, f64, f64, f64)> {
        if self.n < OSC_HALF_CYCLES {
            return None;
        }
        let p = &self.peaks;
        let last = p[OSC_HALF_CYCLES - 1];
        // Peaks of the same sign compared (every other half-cycle): the running mean lags a tension
        // that also drifts with the pose, which biases the two signs' peaks apart.
        let floor = OSC_MIN_N.max(OSC_MIN_FRACTION * mean.abs());
        if !(last >= floor) || !p.windows(3).all(|w| w[2] > w[0]) || !(p[0] > 0.0) {
            return None;
        }
        // Half-cycle k spans ends[k−1]..ends[k]: the first peak's half-cycle ended at ends[0].
        let span = self.ends[OSC_HALF_CYCLES - 1] - self.ends[0];
        if !(span > 0.0) {
            return None;
        }
        let half_cycles = (OSC_HALF_CYCLES - 1) as f64;
        let half_period = span / half_cycles;
        if !self
            .ends
            .windows(2)
            .all(|w| ((w[1] - w[0]) - half_period).abs() <= OSC_PERIOD_SPREAD * half_period)
        {
            return None;
        }
        let frequency = half_cycles / (2.0 * span);
        // The envelope's growth from the first two peaks to the last two (one of each sign).
        let first = 0.5 * (p[0] + p[1]);
        let latest = 0.5 * (p[OSC_HALF_CYCLES - 2] + last);
        // Each pair straddles a half-cycle end: the first ends[0], the latest ends[N − 2].
        let growth = (latest / first).ln() / (self.ends[OSC_HALF_CYCLES - 2] - self.ends[0]);
        let in_band = (OSC_BAND_HZ[0]..=OSC_BAND_HZ[1]).contains(&frequency);
        let growing = (OSC_GROWTH[0]..=OSC_GROWTH[1]).contains(&growth);
        (in_band && growing).then_some((frequency, growth, last, mean))
    }
}

/// Ticks of length `h` (s) a condition lasting `s` seconds takes (at least 1).
fn ticks_of(s: f64, h: f64) -> u32 {
    (s / h).round().max(1.0) as u32
}

impl Supervise for Supervisor {
    fn review(
        &mut self,
        t: f64,
        obs: &Readings,
        desired: &Sample,
        omega_c: &mut [f64; 3],
    ) -> Option<Detection> {
        let mut report = None;
        self.advance_balance(obs);
        match self.mode {
            Mode::Watching | Mode::Blending(_) => {
                let target = self.desired(t, *desired);
                if let Mode::Blending(b) = self.mode {
                    if t >= b.t0 + b.duration {
                        self.mode = Mode::Watching;
                    }
                }
                if let Some(d) = self.detect(obs, &target) {
                    report = Some(d);
                    self.detection.get_or_insert((t, d));
                    let slack = matches!(d, Detection::TensionLost { .. });
                    self.mode = if slack && self.cfg.recover && self.recoveries < MAX_RECOVERIES {
                        self.taut_ticks = 0;
                        Mode::Recovering
                    } else {
                        Mode::Holding
                    };
                }
            }
            Mode::Holding => {}
            Mode::Recovering => {
                let taut = obs.tension.iter().all(|&x| x >= RESUME_N);
                self.taut_ticks = if taut { self.taut_ticks + 1 } else { 0 };
                let cut = (0..2).find_map(|c| {
                    let lost = obs.tension[c].is_finite() && obs.tension[c] < TENSION_LOST_N;
                    let over = self.path_over_cable(c, obs).filter(|_| lost)?;
                    (over > CUT_MARGIN_M).then_some(Detection::CableCut {
                        cable: Cable::ALL[c],
                        path_over_cable_m: over,
                        tension: obs.tension[c],
                    })
                });
                if let Some(d) = cut {
                    report = Some(d);
                    self.mode = Mode::Holding;
                } else if self.reeled.iter().any(|&r| r >= REEL_IN_MAX_M) {
                    // A cable reeled in as far as the hold reels and still slack: cut.
                    self.mode = Mode::Holding;
                } else if self.taut_ticks >= self.ticks(RESUME_S) {
                    let blend = self.blend_from(t, obs, desired);
                    self.recoveries += 1;
                    self.rearm(obs);
                    self.mode = Mode::Blending(blend);
                    report = Some(Detection::Resumed {
                        blend_s: blend.duration,
                    });
                }
            }
        }
        if matches!(self.mode, Mode::Holding | Mode::Recovering) {
            self.hold(obs, omega_c);
        }
        let stepped = (0..3).any(|i| (omega_c[i] - self.sent[i]).abs() > self.cfg.step_speed[i]);
        self.since_step = if stepped {
            0
        } else {
            self.since_step.saturating_add(1)
        };
        self.sent = *omega_c;
        report
    }

    fn holding(&self) -> bool {
        matches!(self.mode, Mode::Holding | Mode::Recovering)
    }

    fn desired(&mut self, t: f64, desired: Sample) -> Sample {
        match self.mode {
            Mode::Blending(b) => b.sample(t, &desired),
            _ => desired,
        }
    }
}
