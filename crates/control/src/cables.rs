//! Cable segment lengths (Eq. 2–3), their rates (Eq. 14), and the spreader configurations of
//! Tables I and II.

use crate::geometry::StructuralParams;
use crate::transitions::Transitions;
use std::fmt;

/// Spreader configuration of cable A (Table I): (a) free of D, (b) resting on D.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum CableAConfig {
    /// (a): θ1 ≥ θ1*, ℓ_A = ℓ_AE.
    A,
    /// (b): θ1 < θ1*, ℓ_A = ℓ_AD + d_DE.
    B,
}

/// Spreader configuration of cable B (Table II): (a) only F, (b) F and I, (c) F, H and I.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum CableBConfig {
    /// (a): θ2 ≥ θ2*, ℓ_B = ℓ_BF + ℓ_FJ.
    A,
    /// (b): θ2** ≤ θ2 < θ2*, ℓ_B = ℓ_BF + ℓ_FI + d_IJ.
    B,
    /// (c): θ2 < θ2**, ℓ_B = ℓ_BF + ℓ_FH + d_HI + d_IJ.
    C,
}

impl CableAConfig {
    /// The configuration of Table I's "Condition" row for θ1.
    pub fn from_theta1(theta1: f64, tr: &Transitions) -> Self {
        if theta1 >= tr.theta1_star {
            CableAConfig::A
        } else {
            CableAConfig::B
        }
    }
    /// The letter of the configuration (a or b).
    pub fn letter(self) -> char {
        match self {
            CableAConfig::A => 'a',
            CableAConfig::B => 'b',
        }
    }
    /// Whether cable A rests on pulley D.
    pub fn contact_d(self) -> bool {
        self == CableAConfig::B
    }
}

impl CableBConfig {
    /// The configuration of Table II's "Condition" row for θ2.
    pub fn from_theta2(theta2: f64, tr: &Transitions) -> Self {
        if theta2 >= tr.theta2_star {
            CableBConfig::A
        } else if theta2 >= tr.theta2_star2 {
            CableBConfig::B
        } else {
            CableBConfig::C
        }
    }
    /// The configuration implied by the contacts with H and I (None if H without I, which Table II excludes).
    pub fn from_contacts(contact_h: bool, contact_i: bool) -> Option<Self> {
        match (contact_h, contact_i) {
            (false, false) => Some(CableBConfig::A),
            (false, true) => Some(CableBConfig::B),
            (true, true) => Some(CableBConfig::C),
            (true, false) => None,
        }
    }
    /// The letter of the configuration (a, b or c).
    pub fn letter(self) -> char {
        match self {
            CableBConfig::A => 'a',
            CableBConfig::B => 'b',
            CableBConfig::C => 'c',
        }
    }
    /// Whether cable B rests on pulley H.
    pub fn contact_h(self) -> bool {
        self == CableBConfig::C
    }
    /// Whether cable B rests on pulley I.
    pub fn contact_i(self) -> bool {
        self != CableBConfig::A
    }
}

impl fmt::Display for CableAConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.letter().encode_utf8(&mut [0; 4]))
    }
}

impl fmt::Display for CableBConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.letter().encode_utf8(&mut [0; 4]))
    }
}

/// Law of cosines of Eq. (2): √(d1² + d2² − 2 d1 d2 cos angle).
#[inline]
pub fn law_of_cosines(d1: f64, d2: f64, angle: f64) -> f64 {
    (d1 * d1 + d2 * d2 - 2.0 * d1 * d2 * angle.cos())
        .max(0.0)
        .sqrt()
}

/// α_a(θ1) = 2π − θ_A − θ_E − θ1 (Eq. 3).
#[inline]
pub fn alpha_a(s: &StructuralParams, theta1: f64) -> f64 {
    std::f64::consts::TAU - s.theta_a - s.theta_e - theta1
}
/// α_b(θ1) = 2π − θ_A − θ_D − θ1 (Eq. 3).
#[inline]
pub fn alpha_b(s: &StructuralParams, theta1: f64) -> f64 {
    std::f64::consts::TAU - s.theta_a - s.theta_d - theta1
}
/// γ(θ1) = 2π − θ_B − θ_{F1} − θ1 (Eq. 3).
#[inline]
pub fn gamma(s: &StructuralParams, theta1: f64) -> f64 {
    std::f64::consts::TAU - s.theta_b - s.theta_f1 - theta1
}
/// β_a(θ2) = 2π − θ_J − θ_{F2} − θ2 (Eq. 3).
#[inline]
pub fn beta_a(s: &StructuralParams, theta2: f64) -> f64 {
    std::f64::consts::TAU - s.theta_j - s.theta_f2 - theta2
}
/// β_b(θ2) = 2π − θ_I − θ_{F2} − θ2 (Eq. 3).
#[inline]
pub fn beta_b(s: &StructuralParams, theta2: f64) -> f64 {
    std::f64::consts::TAU - s.theta_i - s.theta_f2 - theta2
}
/// β_c(θ2) = 2π − θ_H − θ_{F2} − θ2 (Eq. 3).
#[inline]
pub fn beta_c(s: &StructuralParams, theta2: f64) -> f64 {
    std::f64::consts::TAU - s.theta_h - s.theta_f2 - theta2
}

/// ℓ_AE(θ1), Eq. (2).
pub fn l_ae(s: &StructuralParams, theta1: f64) -> f64 {
    law_of_cosines(s.d_ac, s.d_ce, alpha_a(s, theta1))
}
/// ℓ_AD(θ1), Eq. (2).
pub fn l_ad(s: &StructuralParams, theta1: f64) -> f64 {
    law_of_cosines(s.d_ac, s.d_cd, alpha_b(s, theta1))
}
/// ℓ_BF(θ1), Eq. (2).
pub fn l_bf(s: &StructuralParams, theta1: f64) -> f64 {
    law_of_cosines(s.d_bc, s.d_cf, gamma(s, theta1))
}
/// ℓ_FJ(θ2), Eq. (2).
pub fn l_fj(s: &StructuralParams, theta2: f64) -> f64 {
    law_of_cosines(s.d_fg, s.d_gj, beta_a(s, theta2))
}
/// ℓ_FI(θ2), Eq. (2).
pub fn l_fi(s: &StructuralParams, theta2: f64) -> f64 {
    law_of_cosines(s.d_fg, s.d_gi, beta_b(s, theta2))
}
/// ℓ_FH(θ2), Eq. (2).
pub fn l_fh(s: &StructuralParams, theta2: f64) -> f64 {
    law_of_cosines(s.d_fg, s.d_gh, beta_c(s, theta2))
}

/// Rate of a law-of-cosines segment, Eq. (14): ℓ̇ = −d1 d2 θ̇ sin(angle) / ℓ.
#[inline]
pub fn segment_rate(d1: f64, d2: f64, angle: f64, length: f64, theta_dot: f64) -> f64 {
    -d1 * d2 * theta_dot * angle.sin() / length
}

/// Cable A in its configuration at θ1: ℓ_A (Table I) and sin ν_A (Eq. 36).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableA {
    /// Spreader configuration (Table I).
    pub config: CableAConfig,
    /// Total length ℓ_A (m), Table I.
    pub length: f64,
    /// Length of the variable segment, ℓ_AE (a) or ℓ_AD (b) (m).
    pub segment: f64,
    /// sin ν_A of Eq. (36): ∂ℓ_A/∂θ1 = −d_AC sin ν_A.
    pub sin_nu_a: f64,
}

/// Cable B in its configuration at (θ1, θ2): ℓ_B (Table II), sin ν_B and sin ν_F (Eq. 36).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CableB {
    /// Spreader configuration (Table II).
    pub config: CableBConfig,
    /// Total length ℓ_B (m), Table II.
    pub length: f64,
    /// ℓ_BF (m).
    pub l_bf: f64,
    /// Length of the variable forearm segment, ℓ_FJ (a), ℓ_FI (b) or ℓ_FH (c) (m).
    pub segment: f64,
    /// sin ν_B of Eq. (36): ∂ℓ_B/∂θ1 = −d_BC sin ν_B.
    pub sin_nu_b: f64,
    /// sin ν_F of Eq. (36): ∂ℓ_B/∂θ2 = −d_FG sin ν_F.
    pub sin_nu_f: f64,
}

/// Cable A at θ1 in the configuration `config` (Table I, Eq. 2, 36).
pub fn cable_a_in(s: &StructuralParams, theta1: f64, config: CableAConfig) -> CableA {
    let (d_cx, angle, extra) = match config {
        CableAConfig::A => (s.d_ce, alpha_a(s, theta1), 0.0),
        CableAConfig::B => (s.d_cd, alpha_b(s, theta1), s.d_de),
    };
    let segment = law_of_cosines(s.d_ac, d_cx, angle);
    CableA {
        config,
        length: segment + extra,
        segment,
        sin_nu_a: d_cx * angle.sin() / segment,
    }
}

/// Cable B at (θ1, θ2) in the configuration `config` (Table II, Eq. 2, 36).
pub fn cable_b_in(s: &StructuralParams, theta1: f64, theta2: f64, config: CableBConfig) -> CableB {
    let g = gamma(s, theta1);
    let l_bf = law_of_cosines(s.d_bc, s.d_cf, g);
    let (d_gx, angle, extra) = match config {
        CableBConfig::A => (s.d_gj, beta_a(s, theta2), 0.0),
        CableBConfig::B => (s.d_gi, beta_b(s, theta2), s.d_ij),
        CableBConfig::C => (s.d_gh, beta_c(s, theta2), s.d_hi + s.d_ij),
    };
    let segment = law_of_cosines(s.d_fg, d_gx, angle);
    CableB {
        config,
        length: l_bf + segment + extra,
        l_bf,
        segment,
        sin_nu_b: s.d_cf * g.sin() / l_bf,
        sin_nu_f: d_gx * angle.sin() / segment,
    }
}

/// Cable A at θ1 in the configuration Table I assigns it.
pub fn cable_a(s: &StructuralParams, tr: &Transitions, theta1: f64) -> CableA {
    cable_a_in(s, theta1, CableAConfig::from_theta1(theta1, tr))
}

/// Cable B at (θ1, θ2) in the configuration Table II assigns it.
pub fn cable_b(s: &StructuralParams, tr: &Transitions, theta1: f64, theta2: f64) -> CableB {
    cable_b_in(s, theta1, theta2, CableBConfig::from_theta2(theta2, tr))
}

impl CableA {
    /// ℓ̇_A of Table I's last row (Eq. 14): −d_AC sin ν_A θ̇1.
    pub fn rate(&self, s: &StructuralParams, theta1_dot: f64) -> f64 {
        -s.d_ac * self.sin_nu_a * theta1_dot
    }
}

impl CableB {
    /// ℓ̇_B of Table II's last row (Eq. 14): −d_BC sin ν_B θ̇1 − d_FG sin ν_F θ̇2.
    pub fn rate(&self, s: &StructuralParams, theta1_dot: f64, theta2_dot: f64) -> f64 {
        -s.d_bc * self.sin_nu_b * theta1_dot - s.d_fg * self.sin_nu_f * theta2_dot
    }
}
