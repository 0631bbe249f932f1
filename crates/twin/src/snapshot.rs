//! [`Observation`]: what a plant reports after a step, one type for either cable model (the wrap
//! cable's [`crate::TwinState`] and the bead chains' [`crate::beads::BeadState`] each hold more, for
//! their own model, and each gives its observation), and [`PulleyContact`], a pulley's contact as
//! either model decides it.

use crate::beads::{BeadPulley, BeadState, BeadTwin};
use crate::twin::{Twin, TwinState};
use lsms_control::{Pulley, Readings};

/// A pulley's contact as the cable model decided it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulleyContact {
    /// Whether the pulley carries its cable.
    pub in_contact: bool,
    /// Signed contact measure (m): positive in contact, negative clear (the wrap cable's
    /// penetration of the chord, or minus its clearance, [`contact_measure`]; the beads' gap,
    /// negated). Its zero crossing interpolates a transition within a step. 0 where the plant has
    /// no measure (the analytic plant).
    pub measure: f64,
}

/// What a plant reports after a step, the same for both cable models (and for the analytic
/// plant): its true state, the contact state of every pulley as its physics decided it, and apart
/// from them what its sensors read (the only part the law and the supervisor are given).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// Simulated time of the plant (s).
    pub t: f64,
    /// True joint angles θ (rad).
    pub theta: [f64; 3],
    /// What the crane's sensors read: the law's and the supervisor's only input.
    pub readings: Readings,
    /// Actual motor speeds ω (rad/s).
    pub omega: [f64; 3],
    /// Cable tensions (N) of A and B; NaN where the plant has none.
    pub tension: [f64; 2],
    /// Cable path lengths ℓ_A, ℓ_B (m): over the pulleys (wrap cable) or along the chain (beads);
    /// NaN where the plant has none.
    pub path_length: [f64; 2],
    /// Contact of pulleys D, F, H, I (index by [`Pulley::index`]).
    pub pulleys: [PulleyContact; 4],
}

impl Observation {
    /// The observation of a twin's state (wrap cables or bead chains) at `t`: true angles, motor
    /// speeds, tensions, path lengths and pulley contacts, and the readings of its sensors (the
    /// encoders' `theta_sensed`, the motor speeds and the spool tensions, read exactly).
    #[allow(clippy::too_many_arguments)] // reason: each is one field of the state, named at the call
    fn of_twin(
        t: f64,
        theta: [f64; 3],
        theta_sensed: [f64; 3],
        omega: [f64; 3],
        tension: [f64; 2],
        path_length: [f64; 2],
        pulleys: [PulleyContact; 4],
    ) -> Self {
        Observation {
            t,
            theta,
            readings: Readings {
                t,
                theta: theta_sensed,
                omega,
                tension,
            },
            omega,
            tension,
            path_length,
            pulleys,
        }
    }

    /// Physical contact of the spreaders D, H, I (index by [`Pulley::spreader_index`]).
    pub fn spreader_contact(&self) -> [bool; 3] {
        Pulley::SPREADERS.map(|p| self.pulleys[p.index()].in_contact)
    }
}

/// Signed contact measure of pulley `p` in the wrap cable's state: in contact, the wrap angle times
/// the reduced span length (≈ the chord's penetration, m); clear, minus the clearance (m).
pub fn contact_measure(s: &TwinState, p: Pulley) -> f64 {
    let ps = s.pulley(p);
    if !ps.in_contact {
        return -ps.clearance;
    }
    // Position of the pulley in its cable's routing: D is A's first; F, H, I are B's.
    let (cable, k) = match p {
        Pulley::D => (0, 0),
        other => (1, other.index() - 1),
    };
    let path = &s.paths[cable];
    let m = (0..k).filter(|&i| path.pulleys[i].in_contact).count();
    let pts = path.points();
    let l1 = (pts[1 + 2 * m] - pts[2 * m]).norm();
    let l2 = (pts[3 + 2 * m] - pts[2 + 2 * m]).norm();
    let inv = 1.0 / l1.max(1e-9) + 1.0 / l2.max(1e-9);
    ps.wrap_angle / inv
}

impl TwinState {
    /// Pulley `p`'s contact in this wrap-cable state, its measure by [`contact_measure`]
    /// (the state's [`crate::PulleyState`] holds the wrap's own figures beside it).
    pub fn contact(&self, p: Pulley) -> PulleyContact {
        PulleyContact {
            in_contact: self.pulley(p).in_contact,
            measure: contact_measure(self, p),
        }
    }

    /// The observation of this wrap-cable state, each pulley's contact by [`TwinState::contact`].
    pub fn observation(&self) -> Observation {
        Observation::of_twin(
            self.t,
            self.theta,
            self.theta_sensed,
            self.omega,
            self.tension,
            self.path_length,
            Pulley::ALL.map(|p| self.contact(p)),
        )
    }
}

impl BeadPulley {
    /// This pulley's contact as the beads decided it, measured by their smallest gap to it,
    /// negated (≥ 0 on the pulley).
    pub fn contact(&self) -> PulleyContact {
        PulleyContact {
            in_contact: self.in_contact,
            measure: -self.gap,
        }
    }
}

impl BeadState {
    /// Pulley `p`'s contact in this bead-chain state ([`BeadPulley::contact`]).
    pub fn contact(&self, p: Pulley) -> PulleyContact {
        self.pulleys[p.index()].contact()
    }

    /// The observation of this bead-chain state: the chain's lengths and tensions, each pulley's
    /// contact by [`BeadState::contact`].
    pub fn observation(&self) -> Observation {
        Observation::of_twin(
            self.t,
            self.theta,
            self.theta_sensed,
            self.omega,
            self.tension,
            self.path_length,
            Pulley::ALL.map(|p| self.contact(p)),
        )
    }
}

impl Twin {
    /// The observation of the twin's current state ([`TwinState::observation`]).
    pub fn observation(&self) -> Observation {
        self.state().observation()
    }
}

impl BeadTwin {
    /// The observation of the bead twin's current state ([`BeadState::observation`]).
    pub fn observation(&self) -> Observation {
        self.state().observation()
    }
}
