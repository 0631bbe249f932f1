//! [`CraneSnapshot`]: what either cable model's twin is after a step, in one vocabulary (the wrap
//! cable's [`crate::TwinState`] and the bead chains' [`crate::beads::BeadState`] each hold more, for
//! their own model), and [`PulleyContact`], a pulley's contact as either model decides it.

use crate::twin::{Twin, TwinState};
use lsms_control::Pulley;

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

/// The state of a crane after a step, as both cable models give it (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CraneSnapshot {
    /// Simulated time (s).
    pub t: f64,
    /// True joint angles θ (rad).
    pub theta: [f64; 3],
    /// Joint rates θ̇ (rad/s).
    pub theta_dot: [f64; 3],
    /// The joint encoders' readings (rad).
    pub theta_sensed: [f64; 3],
    /// Actual motor speeds ω = (ω0, ω_A, ω_B) (rad/s).
    pub omega: [f64; 3],
    /// Rest lengths ℓ0 of cables A, B (m), Eq. (13).
    pub rest_length: [f64; 2],
    /// Path lengths ℓ of A, B (m): over the pulleys (wrap cable) or along the chain (beads).
    pub path_length: [f64; 2],
    /// Tensions of A, B (N).
    pub tension: [f64; 2],
    /// Contact of pulleys D, F, H, I (index by [`Pulley::index`]).
    pub pulleys: [PulleyContact; 4],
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
    /// The snapshot of this wrap-cable state, the contact measures by [`contact_measure`].
    pub fn snapshot(&self) -> CraneSnapshot {
        CraneSnapshot {
            t: self.t,
            theta: self.theta,
            theta_dot: self.theta_dot,
            theta_sensed: self.theta_sensed,
            omega: self.omega,
            rest_length: self.rest_length,
            path_length: self.path_length,
            tension: self.tension,
            pulleys: Pulley::ALL.map(|p| PulleyContact {
                in_contact: self.pulley(p).in_contact,
                measure: contact_measure(self, p),
            }),
        }
    }
}

impl Twin {
    /// The snapshot of the twin's current state ([`TwinState::snapshot`]).
    pub fn snapshot(&self) -> CraneSnapshot {
        self.state().snapshot()
    }
}
