//! Transition angles θ1*, θ2*, θ2** between spreader configurations, in closed form (Eq. 4–12).

use crate::geometry::{r10, r21, CranePoints, Vec3};
use std::f64::consts::PI;
use std::fmt;

/// The three transition angles of Table IV (rad): θ1* (spreader D), θ2* (spreader I), θ2** (spreader H).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Transitions {
    /// θ1*: cable A rests on D for θ1 < θ1* (Eq. 4, 8).
    pub theta1_star: f64,
    /// θ2*: cable B rests on I for θ2 < θ2* (Eq. 9, 11).
    pub theta2_star: f64,
    /// θ2**: cable B rests on H for θ2 < θ2** (Eq. 9, 11).
    pub theta2_star2: f64,
}

/// Which spreader a transition belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spreader {
    /// Spreader D, transition θ1*.
    D,
    /// Spreader I, transition θ2*.
    I,
    /// Spreader H, transition θ2**.
    H,
}

impl fmt::Display for Spreader {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (name, angle) = match self {
            Spreader::D => ("D", "theta1*"),
            Spreader::I => ("I", "theta2*"),
            Spreader::H => ("H", "theta2**"),
        };
        write!(f, "spreader {name} ({angle})")
    }
}

/// Why a transition angle has no solution.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum TransitionError {
    /// |c| > √(a² + b²) in Eq. (6): the three points are never colinear.
    #[error("{spreader}: the geometry has no transition (|c|/sqrt(a^2+b^2) = {:.6} > 1 in Eq. 6)", ratio.abs())]
    NoRealSolution {
        /// The spreader.
        spreader: Spreader,
        /// c / √(a² + b²), whose magnitude exceeds 1.
        ratio: f64,
    },
    /// Colinear at some angle, but at neither root does the pulley lie between its neighbours (Eq. 4, 9).
    #[error("{spreader}: the points become colinear but the pulley never lies between its neighbours (Eq. 4/9)")]
    NotBetween {
        /// The spreader.
        spreader: Spreader,
    },
    /// Both roots satisfy the betweenness condition: the transition is ambiguous.
    #[error("{spreader}: both roots of Eq. 8/11 satisfy the betweenness condition")]
    Ambiguous {
        /// The spreader.
        spreader: Spreader,
    },
    /// Degenerate geometry (a = b = 0 or a non-finite coefficient).
    #[error("{spreader}: degenerate geometry (a = b = 0 or non-finite coefficients)")]
    Degenerate {
        /// The spreader.
        spreader: Spreader,
    },
}

/// Coefficients (a, b, c) of a colinearity condition a cos θ + b sin θ = c (Eq. 6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Colinearity {
    /// a of Eq. (6).
    pub a: f64,
    /// b of Eq. (6).
    pub b: f64,
    /// c of Eq. (6).
    pub c: f64,
}

/// Wrap an angle into (−π, π].
pub fn wrap_pi(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(2.0 * PI) - PI;
    if y <= -PI {
        y + 2.0 * PI
    } else {
        y
    }
}

/// Eq. (7): coefficients of det(M1*) = 0 for spreader D (A, D, E colinear).
pub fn colinearity_d(p: &CranePoints) -> Colinearity {
    let v_ac = p.c - p.a; // ⁰v_AC
    let v_de = p.e - p.d; // ¹v_DE
    let v_cd = p.d; // ¹v_CD
    Colinearity {
        a: v_ac.x * v_de.y + v_ac.z * v_de.x,
        b: v_ac.x * v_de.x - v_ac.z * v_de.y,
        c: -v_cd.x * v_de.y + v_cd.y * v_de.x,
    }
}

/// Eq. (12): coefficients of det(M2) = 0 for a pulley P between F and the next point Q on the forearm
/// (P = I, Q = J gives θ2*; P = H, Q = I gives θ2**).
fn colinearity_forearm(p: &CranePoints, pulley: &Vec3, next: &Vec3) -> Colinearity {
    let v_fg = p.g - p.f; // ¹v_FG
    let v_pq = next - pulley; // ²v_PQ
    let v_gp = pulley; // ²v_GP
    Colinearity {
        a: v_fg.x * v_pq.y - v_fg.y * v_pq.x,
        b: v_fg.x * v_pq.x + v_fg.y * v_pq.y,
        c: -v_gp.x * v_pq.y + v_gp.y * v_pq.x,
    }
}

/// Eq. (12) for spreader I: F, I, J colinear.
pub fn colinearity_i(p: &CranePoints) -> Colinearity {
    colinearity_forearm(p, &p.i, &p.j)
}

/// Eq. (12) for spreader H: F, H, I colinear.
pub fn colinearity_h(p: &CranePoints) -> Colinearity {
    colinearity_forearm(p, &p.h, &p.i)
}

/// Betweenness of Eq. (4): ¹v_AD · ¹v_DE at θ1 (positive when D lies between A and E).
pub fn betweenness_d(p: &CranePoints, theta1: f64) -> f64 {
    let v_ad = r10(theta1).transpose() * (p.c - p.a) + p.d;
    v_ad.dot(&(p.e - p.d))
}

/// Betweenness of Eq. (9) for pulley P with next point Q: ²v_FP · ²v_PQ at θ2.
fn betweenness_forearm(p: &CranePoints, pulley: &Vec3, next: &Vec3, theta2: f64) -> f64 {
    let v_fp = r21(theta2).transpose() * (p.g - p.f) + pulley;
    v_fp.dot(&(next - pulley))
}

/// Eq. (9): ²v_FI · ²v_IJ at θ2.
pub fn betweenness_i(p: &CranePoints, theta2: f64) -> f64 {
    betweenness_forearm(p, &p.i, &p.j, theta2)
}

/// Eq. (9): ²v_FH · ²v_HI at θ2.
pub fn betweenness_h(p: &CranePoints, theta2: f64) -> f64 {
    betweenness_forearm(p, &p.h, &p.i, theta2)
}

/// Eq. (8)/(11): the two roots atan2(b, a) ± acos(c/√(a²+b²)), then the one that passes the
/// betweenness test; the result is wrapped into (−π, π].
pub fn solve_transition(
    k: Colinearity,
    spreader: Spreader,
    between: impl Fn(f64) -> f64,
) -> Result<f64, TransitionError> {
    let r = k.a.hypot(k.b);
    if !(r.is_finite() && k.c.is_finite()) || r == 0.0 {
        return Err(TransitionError::Degenerate { spreader });
    }
    let ratio = k.c / r;
    if ratio.abs() > 1.0 {
        return Err(TransitionError::NoRealSolution { spreader, ratio });
    }
    let base = k.b.atan2(k.a);
    let half = ratio.acos();
    let roots = [wrap_pi(base + half), wrap_pi(base - half)];
    let ok = roots.map(|t| between(t) > 0.0);
    match ok {
        [true, false] => Ok(roots[0]),
        [false, true] => Ok(roots[1]),
        [true, true] if half == 0.0 => Ok(roots[0]),
        [true, true] => Err(TransitionError::Ambiguous { spreader }),
        [false, false] => Err(TransitionError::NotBetween { spreader }),
    }
}

impl Transitions {
    /// θ1*, θ2*, θ2** of the point-pulley model from the points, in closed form (Eq. 4–12).
    pub fn from_points(p: &CranePoints) -> Result<Self, TransitionError> {
        Ok(Transitions {
            theta1_star: solve_transition(colinearity_d(p), Spreader::D, |t| betweenness_d(p, t))?,
            theta2_star: solve_transition(colinearity_i(p), Spreader::I, |t| betweenness_i(p, t))?,
            theta2_star2: solve_transition(colinearity_h(p), Spreader::H, |t| betweenness_h(p, t))?,
        })
    }

    /// The transition of one spreader (rad).
    pub fn of(&self, s: Spreader) -> f64 {
        match s {
            Spreader::D => self.theta1_star,
            Spreader::I => self.theta2_star,
            Spreader::H => self.theta2_star2,
        }
    }
}

/// det(M1*) of Eq. (5) evaluated directly at θ1 (for numeric root finding and tests).
pub fn det_m1(p: &CranePoints, theta1: f64) -> f64 {
    let v_ad = r10(theta1).transpose() * (p.c - p.a) + p.d;
    let v_de = p.e - p.d;
    v_ad.x * v_de.y - v_ad.y * v_de.x
}

/// det(M2*) (P = I, Q = J) or det(M2**) (P = H, Q = I) of Eq. (10), evaluated directly at θ2.
pub fn det_m2(p: &CranePoints, pulley: &Vec3, next: &Vec3, theta2: f64) -> f64 {
    let v_fp = r21(theta2).transpose() * (p.g - p.f) + pulley;
    let v_pq = next - pulley;
    v_fp.x * v_pq.y - v_fp.y * v_pq.x
}
