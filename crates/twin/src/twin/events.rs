//! Events of the twin: cables going slack or taut, contact gained or lost, injected faults (cuts,
//! stalls, encoder faults, a dropped payload), joint limits.

use super::MAX_EVENTS;
use lsms_control::{Cable, Joint, Pulley};

/// Something that happened during the last step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TwinEvent {
    /// The cable went slack (ℓ ≤ ℓ0 or cut): its tension is zero.
    Slack {
        /// The cable.
        cable: Cable,
        /// Its path minus rest length (m), ≤ 0 unless cut.
        stretch: f64,
    },
    /// The cable is taut again.
    Taut {
        /// The cable.
        cable: Cable,
    },
    /// The cable came to rest on a pulley.
    ContactGained {
        /// The pulley.
        pulley: Pulley,
    },
    /// The cable lifted off a pulley.
    ContactLost {
        /// The pulley.
        pulley: Pulley,
    },
    /// A cable was cut by [`super::stages::cut_cable`].
    CableCut {
        /// The cable.
        cable: Cable,
    },
    /// A motor was stalled by [`super::inject::stall_motor`] (fault injection).
    MotorStalled {
        /// The motor: 0 waist, 1 spool A, 2 spool B.
        motor: usize,
    },
    /// A joint's encoder reading froze ([`super::inject::freeze_encoder`], fault injection).
    EncoderStuck {
        /// The joint.
        joint: Joint,
    },
    /// A joint's encoder reported one reading off by `offset` rad ([`super::inject::spike_encoder`]).
    EncoderSpike {
        /// The joint.
        joint: Joint,
        /// The reading's offset (rad).
        offset: f64,
    },
    /// The payload at K fell off ([`super::inject::drop_payload`], fault injection).
    PayloadDropped {
        /// The mass that fell (kg).
        kg: f64,
    },
    /// The hook closed on a payload resting on a pad ([`super::inject::pick`]).
    PayloadHooked {
        /// Its mass (kg).
        kg: f64,
    },
    /// The hooked payload left its pad: the pad's force reached zero with the sling taut.
    PayloadLiftOff {
        /// Its mass (kg).
        kg: f64,
        /// Time (s).
        t: f64,
    },
    /// The hook opened ([`super::inject::release`]).
    PayloadReleased {
        /// Its mass (kg).
        kg: f64,
        /// Where its lifting point was, in {G} (m).
        position: [f64; 3],
        /// The sling's tension at the release (N): 0 when the payload was set down.
        sling_tension: f64,
    },
    /// A joint reached one of its URDF limits.
    JointLimit {
        /// The joint.
        joint: Joint,
        /// The angle (rad).
        theta: f64,
    },
}

/// A fixed-capacity buffer of the events of one step (no allocation); events past
/// [`MAX_EVENTS`] in one step are dropped.
#[derive(Clone, Copy, Debug)]
pub(crate) struct EventBuffer {
    events: [TwinEvent; MAX_EVENTS],
    n: usize,
}

impl Default for EventBuffer {
    fn default() -> Self {
        EventBuffer {
            events: [TwinEvent::Taut { cable: Cable::A }; MAX_EVENTS],
            n: 0,
        }
    }
}

impl EventBuffer {
    /// Forget the events of the previous step.
    pub fn clear(&mut self) {
        self.n = 0;
    }

    /// Record an event.
    pub fn push(&mut self, e: TwinEvent) {
        if self.n < MAX_EVENTS {
            self.events[self.n] = e;
            self.n += 1;
        }
    }

    /// The events recorded since the last [`EventBuffer::clear`].
    pub fn as_slice(&self) -> &[TwinEvent] {
        &self.events[..self.n]
    }
}
