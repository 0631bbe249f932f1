//! The analytic model of Section II as one immutable value: structure (Assumption 2), actuation
//! (Eq. 13) and transitions (Eq. 4–12), plus the joint-rate model of Eq. (18)–(21).

use crate::cables::{cable_a, cable_b, CableA, CableAConfig, CableB, CableBConfig};
use crate::geometry::{Actuation, Geometry, StructuralParams};
use crate::transitions::{TransitionError, Transitions};

/// Everything the controller knows about a crane: d_XY, θ_Z, i, r and the transition angles.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AnalyticModel {
    /// Fixed distances and structural angles (Assumption 2).
    pub s: StructuralParams,
    /// Gear ratios and spool radii (Eq. 13, 18).
    pub act: Actuation,
    /// Transition angles (Eq. 4–12).
    pub tr: Transitions,
}

/// Both cables at one pose, each in the configuration Tables I–II assign it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableState {
    /// Cable A (Table I).
    pub a: CableA,
    /// Cable B (Table II).
    pub b: CableB,
}

impl AnalyticModel {
    /// Build the model from the points and actuation; fails when a transition has no solution.
    pub fn new(g: &Geometry) -> Result<Self, TransitionError> {
        Ok(AnalyticModel {
            s: StructuralParams::from_points(&g.points),
            act: g.actuation,
            tr: Transitions::from_points(&g.points)?,
        })
    }

    /// Both cables at (θ1, θ2) (Tables I–II, Eq. 2, 36).
    #[inline]
    pub fn cables(&self, theta1: f64, theta2: f64) -> CableState {
        CableState {
            a: cable_a(&self.s, &self.tr, theta1),
            b: cable_b(&self.s, &self.tr, theta1, theta2),
        }
    }

    /// Configurations of cables A and B at (θ1, θ2) (Tables I–II).
    pub fn configs(&self, theta1: f64, theta2: f64) -> (CableAConfig, CableBConfig) {
        (
            CableAConfig::from_theta1(theta1, &self.tr),
            CableBConfig::from_theta2(theta2, &self.tr),
        )
    }

    /// n_a or n_b of Eq. (21) for the configuration of cable A in `c`: −d_BC sin ν_B / (d_AC sin ν_A).
    #[inline]
    pub fn n_coupling(&self, c: &CableState) -> f64 {
        -self.s.d_bc * c.b.sin_nu_b / (self.s.d_ac * c.a.sin_nu_a)
    }

    /// Joint rates θ̇ for motor speeds ω = (ω0, ω_A, ω_B), Eq. (18)–(20).
    pub fn joint_rates(&self, theta: &[f64; 3], omega: &[f64; 3]) -> [f64; 3] {
        let c = self.cables(theta[1], theta[2]);
        self.joint_rates_at(&c, omega)
    }

    /// Eq. (18)–(20) with the cable state already evaluated.
    #[inline]
    pub fn joint_rates_at(&self, c: &CableState, omega: &[f64; 3]) -> [f64; 3] {
        let a = &self.act;
        let spool_a = a.i_a * a.r_a * omega[1];
        let spool_b = a.i_b * a.r_b * omega[2];
        [
            a.i0 * omega[0],
            spool_a / (self.s.d_ac * c.a.sin_nu_a),
            (self.n_coupling(c) * spool_a + spool_b) / (self.s.d_fg * c.b.sin_nu_f),
        ]
    }
}
