//! Finite-radius ("sheave") cable model: the lengths of Tables I–II (Eq. 2), their rates (Eq. 14,
//! 36) and the transition angles θ1*, θ2*, θ2** (Eq. 4–12) with pulleys D, F, H, I of radii
//! r_D, r_F, r_H, r_I ≥ 0, in closed form. Radius 0 is the paper's point-pulley model.
//!
//! # Geometry
//!
//! Everything lives in the crane's plane, in 2D coordinates of one orientation: (x, −z) of {0}
//! (x forward, up), (x, y) of {1} and (x, y) of {2}; then {1} is {0} turned by θ1 about C and {2}
//! is {1} turned by θ2 about G, both counter-clockwise (Eq. 1). Out-of-plane components are dropped.
//! These are the plane coordinates of the physics twin's wrap model (`crates/twin/src/cable.rs`,
//! normal +y of {0}), so the sides below have the twin's values.
//!
//! - **Routes.** Cable A: A → (D while in contact) → E. Cable B: B → F (always) → (H while in
//!   contact) → (I while in contact) → J. A, B, E, J are points; D, F, H, I circles.
//! - **Sides.** A pulley carries its cable on the side away from its strut's root (C for D and F,
//!   G for H and I): its centre lies on the root's side of the cable. The side s = ±1 (+1: centre
//!   left of the travel direction) is sign((next − prev) × (root − centre)) with prev/next the
//!   neighbouring nodes of the routing list, decided once at the design pose θ = 0 (the twin's
//!   `set_sides`).
//! - **Spans.** Between consecutive nodes the straight span is the line tangent to both with each
//!   centre at signed distance s·r from it (outer tangent for equal sides, crossed for opposite);
//!   a wrapped pulley adds the arc r·w, w = s·atan2(u_in × u_out, u_in · u_out) the angle the travel
//!   direction turns on it (branch (−π, π] for D, H, I; (−π/2, 3π/2] for F, as in the twin). Spans,
//!   clearances and wraps are those of [`crate::planar`], the kernel of the twin's wrap solver.
//! - **Configuration from the geometry.** A span that would cut into a pulley rests on it: cable A
//!   is in (b) iff D cuts into the span A → E (clearance σ_D < r_D, [`crate::planar::clearance`]);
//!   cable B is in (a) unless I cuts into the span F → J, then in (b) unless H cuts into the span
//!   F → I, then in (c). No stored angle is compared; the transition angles are where a clearance
//!   is zero.
//! - **Rates.** Moving a joint rotates every node beyond it rigidly; the tangent points slide, but
//!   the length is stationary in them (arc + span), and the arcs' radius terms cancel pulley by
//!   pulley. So ∂ℓ/∂θ is the moment about the joint axis of the span that crosses the joint:
//!   ∂ℓ_A/∂θ1 = (A − C) × u_A, ∂ℓ_B/∂θ1 = (B − C) × u_BF, ∂ℓ_B/∂θ2 = (P − G) × u_F with u the span's
//!   travel direction and P its start on F (Eq. 14 and 36 with sin ν := −(∂ℓ/∂θ)/d).
//! - **Transitions.** Both points of the tangency that ends a free span sit on one link: in {1} the
//!   line from E tangent to D, in {2} the line from J tangent to I (θ2*) and the common tangent of
//!   H and I (θ2**). The transition is where the moving node (A about C; F's centre, offset s_F r_F
//!   from the line, about G) meets that line: a line–circle intersection, closed form like Eq. (8),
//!   the root chosen by the betweenness of Eq. (4) and (9) (the moving node before the pulley).
//!
//! Evaluation is f64 arithmetic on fixed-size values: no allocation.

use crate::cables::{CableA, CableAConfig, CableB, CableBConfig};
use crate::envelope::SafeEnvelope;
use crate::geometry::{Actuation, CranePoints, Geometry, StructuralParams, Vec3};
use crate::ids::{Joint, Point, Pulley};
use crate::model::CableState;
use crate::planar::{clearance, cross, perp, wrap_always, wrap_optional, Circle, Span};
use crate::transitions::{wrap_pi, Spreader, Transitions};
use std::f64::consts::TAU;
use std::ops::Index;

/// A vector in the crane's plane (m), f64: the 2D coordinates of the module doc (Eq. 1's plane).
pub use crate::planar::Vec2;

/// Pulley radii r_D, r_F, r_H, r_I (m) of the finite-radius Tables I–II; 0 is the paper's point pulley.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PulleyRadii {
    /// r_D (m), spreader D (Table I, θ1*).
    pub d: f64,
    /// r_F (m), internal pulley F (Table II, always wrapped).
    pub f: f64,
    /// r_H (m), spreader H (Table II, θ2**).
    pub h: f64,
    /// r_I (m), spreader I (Table II, θ2*).
    pub i: f64,
}

impl PulleyRadii {
    /// All radii 0: the point pulleys of Tables I–II and Eq. (4)–(12).
    pub const POINT: PulleyRadii = PulleyRadii::uniform(0.0);

    /// The same radius r (m) for D, F, H and I (Tables I–II with equal sheaves).
    pub const fn uniform(r: f64) -> Self {
        PulleyRadii {
            d: r,
            f: r,
            h: r,
            i: r,
        }
    }

    /// The radius of one pulley of Tables I–II (m).
    pub const fn get(&self, p: Pulley) -> f64 {
        match p {
            Pulley::D => self.d,
            Pulley::F => self.f,
            Pulley::H => self.h,
            Pulley::I => self.i,
        }
    }

    /// Each radius of Tables I–II finite and ≥ 0, or the first that is not.
    pub fn validate(&self) -> Result<(), SheaveError> {
        for p in Pulley::ALL {
            let r = self.get(p);
            if !(r.is_finite() && r >= 0.0) {
                return Err(SheaveError::InvalidRadius {
                    pulley: p,
                    radius: r,
                });
            }
        }
        Ok(())
    }
}

impl Index<Pulley> for PulleyRadii {
    type Output = f64;
    fn index(&self, p: Pulley) -> &f64 {
        match p {
            Pulley::D => &self.d,
            Pulley::F => &self.f,
            Pulley::H => &self.h,
            Pulley::I => &self.i,
        }
    }
}

impl std::ops::IndexMut<Pulley> for PulleyRadii {
    fn index_mut(&mut self, p: Pulley) -> &mut f64 {
        match p {
            Pulley::D => &mut self.d,
            Pulley::F => &mut self.f,
            Pulley::H => &mut self.h,
            Pulley::I => &mut self.i,
        }
    }
}

/// Why the finite-radius model (Tables I–II, Eq. 4–12 with sheaves) cannot be built.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SheaveError {
    /// A radius of Tables I–II is negative, NaN or infinite.
    #[error("pulley {pulley}: radius {radius} m is not a finite number >= 0")]
    InvalidRadius {
        /// The pulley.
        pulley: Pulley,
        /// The radius given (m).
        radius: f64,
    },
    /// A point of Fig. 1–2 has a NaN or infinite in-plane coordinate.
    #[error("point {point} is not finite")]
    NonFinitePoint {
        /// The point.
        point: Point,
    },
    /// The strut root lies on the cable's line at θ = 0, so the side of the pulley is undefined.
    #[error("pulley {pulley}: its strut root lies on the cable's line at theta = 0; cannot decide the side it carries the cable on")]
    SideUndefined {
        /// The pulley (radius > 0).
        pulley: Pulley,
    },
    /// A point the cable leaves or reaches lies inside a pulley: no tangent span (Eq. 2's segment).
    #[error("point {point} lies inside pulley {pulley} (distance {distance:.6} m < radius {radius:.6} m): no tangent span")]
    PointInsidePulley {
        /// The point (A, B, E or J).
        point: Point,
        /// The pulley.
        pulley: Pulley,
        /// Distance of the point from the pulley's centre (m); the least over Ω_s for moving pairs.
        distance: f64,
        /// The pulley's radius (m).
        radius: f64,
    },
    /// Two pulleys of one cable overlap: no tangent span between them (Eq. 2's segment).
    #[error("pulleys {first} and {second} overlap (centre distance {distance:.6} m < r_{first} + r_{second} = {radii:.6} m)")]
    PulleysOverlap {
        /// The first pulley along the cable.
        first: Pulley,
        /// The second pulley along the cable.
        second: Pulley,
        /// Distance of the centres (m); the least over Ω_s for moving pairs.
        distance: f64,
        /// The sum of the two radii (m).
        radii: f64,
    },
    /// The free span never becomes tangent to the spreader (Eq. 6 has no root that passes Eq. 4/9).
    #[error("{spreader} with radius {radius} m: the free span never becomes tangent to the pulley, so there is no transition")]
    NoTransition {
        /// The spreader (D, I or H) whose transition is missing.
        spreader: Spreader,
        /// The spreader's radius (m).
        radius: f64,
    },
    /// The free span becomes tangent to the spreader at two angles (both roots pass Eq. 4/9).
    #[error("{spreader} with radius {radius} m: the free span becomes tangent to the pulley at two angles ({first_deg:.4} and {second_deg:.4} deg)")]
    AmbiguousTransition {
        /// The spreader (D, I or H).
        spreader: Spreader,
        /// The spreader's radius (m).
        radius: f64,
        /// One angle (deg).
        first_deg: f64,
        /// The other angle (deg).
        second_deg: f64,
    },
    /// The transition lies outside Ω_s: one configuration of Table I or II is never reached.
    #[error("{spreader} with radius {radius} m: the transition at {angle_deg:.4} deg lies outside the {joint} range [{min_deg:.2}, {max_deg:.2}] deg of the safe envelope")]
    TransitionOutsideEnvelope {
        /// The spreader (D, I or H).
        spreader: Spreader,
        /// The spreader's radius (m).
        radius: f64,
        /// The joint the transition is an angle of.
        joint: Joint,
        /// The transition angle (deg).
        angle_deg: f64,
        /// Lower end of Ω_s for the joint (deg).
        min_deg: f64,
        /// Upper end of Ω_s for the joint (deg).
        max_deg: f64,
    },
}

/// R(θ) v for (sin θ, cos θ).
#[inline]
fn rot(sc: (f64, f64), v: &Vec2) -> Vec2 {
    let (s, c) = sc;
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// R(−θ) v for (sin θ, cos θ).
#[inline]
fn rot_back(sc: (f64, f64), v: &Vec2) -> Vec2 {
    let (s, c) = sc;
    Vec2::new(c * v.x + s * v.y, -s * v.x + c * v.y)
}

/// The crane's plane geometry of the model: nodes in their link's plane coordinates, the fixed spans.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Plane {
    /// A − C in {0}'s plane coordinates (= A in {1} at θ1 = 0).
    a0: Vec2,
    /// B − C in {0}'s plane coordinates.
    b0: Vec2,
    /// D in {1}.
    d: Circle,
    /// E in {1}.
    e: Vec2,
    /// F in {1}.
    f: Circle,
    /// F − G in {1} (= F's centre in {2} at θ2 = 0).
    fg: Vec2,
    /// H in {2}.
    h: Circle,
    /// I in {2}.
    i: Circle,
    /// J in {2}.
    j: Vec2,
    /// The fixed span D → E of Table I (b), in {1}.
    de: Span,
    /// The fixed span H → I of Table II (c), in {2}.
    hi: Span,
    /// The fixed span I → J of Table II (b), (c), in {2}.
    ij: Span,
    /// The wrap on I in Table II (c) (constant: both its spans are fixed in {2}).
    wrap_i_c: f64,
}

/// Cable A on the sheaves at θ1: ℓ_A of Table I with finite r_D, and ∂ℓ_A/∂θ1 (Eq. 14, 36).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheaveCableA {
    /// The configuration of Table I, from the geometry (D cuts into A → E or not).
    pub config: CableAConfig,
    /// Total length ℓ_A (m): Table I's ℓ_AE (a) or tangent span + r_D w_D + tangent span (b).
    pub length: f64,
    /// The free span leaving A (m): A → E (a) or A → D's tangent point (b); Eq. (2)'s ℓ_AE, ℓ_AD.
    pub span: f64,
    /// Wrap angle w_D on D (rad), Table I (b); 0 in (a).
    pub wrap_d: f64,
    /// σ_D − r_D of the span A → E (m), Eq. (4) with a radius: ≥ 0 iff D is free (a).
    pub clearance_d: f64,
    /// ∂ℓ_A/∂θ1 (m/rad), Eq. (14): the moment of the span leaving A about C; = −d_AC sin ν_A (Eq. 36).
    pub dl_dtheta1: f64,
}

/// Cable B on the sheaves at (θ1, θ2): ℓ_B of Table II with finite radii, ∂ℓ_B/∂θ1, ∂ℓ_B/∂θ2 (Eq. 14).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheaveCableB {
    /// The configuration of Table II, from the geometry (I cuts into F → J, H into F → I).
    pub config: CableBConfig,
    /// Total length ℓ_B (m): the tangent spans of Table II plus the arcs r w on F, H, I.
    pub length: f64,
    /// The span B → F's tangent point (m), Eq. (2)'s ℓ_BF.
    pub l_bf: f64,
    /// The span from F to the first forearm node J (a), I (b) or H (c) (m); Eq. (2)'s ℓ_FJ, ℓ_FI, ℓ_FH.
    pub span: f64,
    /// Wrap angles w_F, w_H, w_I (rad) of Table II's arcs; 0 on a pulley not in contact.
    pub wrap: [f64; 3],
    /// σ_I − r_I of the span F → J (m), Eq. (9) θ2* with radii: ≥ 0 iff I is free.
    pub clearance_i: f64,
    /// σ_H − r_H of the span F → I (m), Eq. (9) θ2** with radii: ≥ 0 iff H is free (I carrying).
    pub clearance_h: f64,
    /// ∂ℓ_B/∂θ1 (m/rad), Eq. (14): the moment of the span B → F about C; = −d_BC sin ν_B (Eq. 36).
    pub dl_dtheta1: f64,
    /// ∂ℓ_B/∂θ2 (m/rad), Eq. (14): the moment of the span leaving F about G; = −d_FG sin ν_F (Eq. 36).
    pub dl_dtheta2: f64,
}

/// Both cables on the sheaves at one pose (Tables I–II with finite radii).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheaveState {
    /// Cable A (Table I).
    pub a: SheaveCableA,
    /// Cable B (Table II).
    pub b: SheaveCableB,
}

impl SheaveCableA {
    /// ℓ̇_A of Table I (Eq. 14) with sheaves: ∂ℓ_A/∂θ1 θ̇1.
    pub fn rate(&self, theta1_dot: f64) -> f64 {
        self.dl_dtheta1 * theta1_dot
    }

    /// As the point model's [`CableA`] (Table I, Eq. 36): sin ν_A = −(∂ℓ_A/∂θ1)/d_AC, segment = `span`.
    pub fn to_cable_a(&self, s: &StructuralParams) -> CableA {
        CableA {
            config: self.config,
            length: self.length,
            segment: self.span,
            sin_nu_a: -self.dl_dtheta1 / s.d_ac,
        }
    }
}

impl SheaveCableB {
    /// ℓ̇_B of Table II (Eq. 14) with sheaves: ∂ℓ_B/∂θ1 θ̇1 + ∂ℓ_B/∂θ2 θ̇2.
    pub fn rate(&self, theta1_dot: f64, theta2_dot: f64) -> f64 {
        self.dl_dtheta1 * theta1_dot + self.dl_dtheta2 * theta2_dot
    }

    /// As the point model's [`CableB`] (Table II, Eq. 36): sin ν_B = −(∂ℓ_B/∂θ1)/d_BC,
    /// sin ν_F = −(∂ℓ_B/∂θ2)/d_FG, segment = `span`.
    pub fn to_cable_b(&self, s: &StructuralParams) -> CableB {
        CableB {
            config: self.config,
            length: self.length,
            l_bf: self.l_bf,
            segment: self.span,
            sin_nu_b: -self.dl_dtheta1 / s.d_bc,
            sin_nu_f: -self.dl_dtheta2 / s.d_fg,
        }
    }
}

impl SheaveState {
    /// As the point model's [`CableState`] (Tables I–II, Eq. 36), for the control law and the bounds.
    pub fn to_cable_state(&self, s: &StructuralParams) -> CableState {
        CableState {
            a: self.a.to_cable_a(s),
            b: self.b.to_cable_b(s),
        }
    }
}

/// The analytic model of Section II with sheaves: structure (Assumption 2), actuation (Eq. 13),
/// pulley radii, and the finite-radius transitions (Eq. 4–12); it stands beside [`crate::AnalyticModel`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheaveModel {
    /// Fixed distances and structural angles of the points (Assumption 2; the d's of Eq. 36).
    pub s: StructuralParams,
    /// Gear ratios and spool radii (Eq. 13, 18).
    pub act: Actuation,
    /// Transition angles with these radii (Eq. 4–12 generalized; informative: the configuration
    /// comes from the geometry).
    pub tr: Transitions,
    /// The pulley radii.
    pub radii: PulleyRadii,
    plane: Plane,
}

/// The in-plane coordinates (x, −z) of a point of {0}.
fn plane0(v: &Vec3) -> Vec2 {
    Vec2::new(v.x, -v.z)
}

/// The in-plane coordinates (x, y) of a point of {1} or {2}.
fn plane12(v: &Vec3) -> Vec2 {
    Vec2::new(v.x, v.y)
}

/// The side s = sign((next − prev) × (root − centre)) of the module doc; +1 for a degenerate point pulley.
fn side(
    pulley: Pulley,
    r: f64,
    prev: Vec2,
    centre: Vec2,
    next: Vec2,
    root: Vec2,
) -> Result<f64, SheaveError> {
    let s = cross(&(next - prev), &(root - centre));
    if s.is_finite() && s != 0.0 {
        Ok(s.signum())
    } else if r == 0.0 {
        Ok(1.0)
    } else {
        Err(SheaveError::SideUndefined { pulley })
    }
}

impl Plane {
    /// The plane geometry of the points and radii, checking what does not depend on θ.
    fn new(p: &CranePoints, radii: &PulleyRadii) -> Result<Self, SheaveError> {
        radii.validate()?;
        for pt in Point::ALL {
            let v = &p[pt];
            let inplane = match pt.frame() {
                Joint::Waist => plane0(v),
                _ => plane12(v),
            };
            if !(inplane.x.is_finite() && inplane.y.is_finite()) {
                return Err(SheaveError::NonFinitePoint { point: pt });
            }
        }
        let c0 = plane0(&p.c);
        let a0 = plane0(&p.a) - c0;
        let b0 = plane0(&p.b) - c0;
        let (d, e, f, g) = (plane12(&p.d), plane12(&p.e), plane12(&p.f), plane12(&p.g));
        let (h, i, j) = (plane12(&p.h), plane12(&p.i), plane12(&p.j));
        let fg = f - g;
        // Sides at θ = 0: {1} and {2} coincide with {0}'s plane up to the offsets C and G.
        let zero = Vec2::zeros();
        let s_d = side(Pulley::D, radii.d, a0, d, e, zero)?;
        let s_f = side(Pulley::F, radii.f, b0, f, g + h, zero)?;
        let s_h = side(Pulley::H, radii.h, fg, h, i, zero)?;
        let s_i = side(Pulley::I, radii.i, h, i, j, zero)?;
        let circle = |c, r, s| Circle { c, r, s };
        let dc = circle(d, radii.d, s_d);
        let hc = circle(h, radii.h, s_h);
        let ic = circle(i, radii.i, s_i);
        // Tangents on one link exist at every θ or never.
        let inside = |point, pulley, distance: f64, radius: f64| {
            if distance < radius {
                Err(SheaveError::PointInsidePulley {
                    point,
                    pulley,
                    distance,
                    radius,
                })
            } else {
                Ok(())
            }
        };
        inside(Point::E, Pulley::D, (e - d).norm(), radii.d)?;
        inside(Point::J, Pulley::I, (j - i).norm(), radii.i)?;
        inside(Point::J, Pulley::H, (j - h).norm(), radii.h)?;
        let d_hi = (i - h).norm();
        if d_hi <= 0.0 || d_hi < radii.h + radii.i {
            return Err(SheaveError::PulleysOverlap {
                first: Pulley::H,
                second: Pulley::I,
                distance: d_hi,
                radii: radii.h + radii.i,
            });
        }
        let de = Span::tangent(&dc, &Circle::point(e));
        let hi = Span::tangent(&hc, &ic);
        let ij = Span::tangent(&ic, &Circle::point(j));
        Ok(Plane {
            a0,
            b0,
            d: dc,
            e,
            f: circle(f, radii.f, s_f),
            fg,
            h: hc,
            i: ic,
            j,
            de,
            hi,
            ij,
            wrap_i_c: wrap_optional(s_i, &hi.d, &ij.d),
        })
    }

    /// Cable A at θ1 (sin, cos), in `config` or the geometry's.
    #[inline]
    fn cable_a(&self, sc1: (f64, f64), config: Option<CableAConfig>) -> SheaveCableA {
        let a1 = rot_back(sc1, &self.a0);
        let ae = Span::tangent(&Circle::point(a1), &Circle::point(self.e));
        let clearance_d = clearance(&ae, &self.d);
        let config = config.unwrap_or(if clearance_d >= 0.0 {
            CableAConfig::A
        } else {
            CableAConfig::B
        });
        match config {
            CableAConfig::A => SheaveCableA {
                config,
                length: ae.len,
                span: ae.len,
                wrap_d: 0.0,
                clearance_d,
                dl_dtheta1: cross(&a1, &ae.d),
            },
            CableAConfig::B => {
                let ad = Span::tangent(&Circle::point(a1), &self.d);
                let w = wrap_optional(self.d.s, &ad.d, &self.de.d);
                SheaveCableA {
                    config,
                    length: ad.len + self.d.r * w + self.de.len,
                    span: ad.len,
                    wrap_d: w,
                    clearance_d,
                    dl_dtheta1: cross(&a1, &ad.d),
                }
            }
        }
    }

    /// Cable B at θ1, θ2 (sin, cos each), in `config` or the geometry's.
    #[inline]
    fn cable_b(
        &self,
        sc1: (f64, f64),
        sc2: (f64, f64),
        config: Option<CableBConfig>,
    ) -> SheaveCableB {
        let b1 = rot_back(sc1, &self.b0);
        let bf = Span::tangent(&Circle::point(b1), &self.f);
        let f2 = Circle {
            c: rot_back(sc2, &self.fg),
            ..self.f
        };
        let fj = Span::tangent(&f2, &Circle::point(self.j));
        let clearance_i = clearance(&fj, &self.i);
        let fi = Span::tangent(&f2, &self.i);
        let clearance_h = clearance(&fi, &self.h);
        let config = config.unwrap_or(if clearance_i >= 0.0 {
            CableBConfig::A
        } else if clearance_h >= 0.0 {
            CableBConfig::B
        } else {
            CableBConfig::C
        });
        let (first, rest, wrap_h, wrap_i) = match config {
            CableBConfig::A => (fj, 0.0, 0.0, 0.0),
            CableBConfig::B => {
                let wi = wrap_optional(self.i.s, &fi.d, &self.ij.d);
                (fi, self.i.r * wi + self.ij.len, 0.0, wi)
            }
            CableBConfig::C => {
                let fh = Span::tangent(&f2, &self.h);
                let wh = wrap_optional(self.h.s, &fh.d, &self.hi.d);
                let wi = self.wrap_i_c;
                let rest = self.h.r * wh + self.hi.len + self.i.r * wi + self.ij.len;
                (fh, rest, wh, wi)
            }
        };
        // F's wrap: incoming B → F in {1}, outgoing in {2} turned into {1}.
        let wrap_f = wrap_always(self.f.s, &bf.d, &rot(sc2, &first.d));
        SheaveCableB {
            config,
            length: bf.len + self.f.r * wrap_f + first.len + rest,
            l_bf: bf.len,
            span: first.len,
            wrap: [wrap_f, wrap_h, wrap_i],
            clearance_i,
            clearance_h,
            dl_dtheta1: cross(&b1, &bf.d),
            dl_dtheta2: cross(&first.a, &first.d),
        }
    }

    /// The three transitions with these radii (Eq. 4–12 generalized, see the module doc).
    fn transitions(&self) -> Result<Transitions, SheaveError> {
        // θ1*: A on the line from D's tangent point to E, before the tangent point.
        let de = &self.de;
        let theta1_star = meet(Spreader::D, self.d.r, &de.b, &de.d, -de.len, &self.a0)?;
        // F's centre sits at s_F r_F from the line, on its side.
        let k = self.f.s * self.f.r;
        // θ2*: F's tangent point on the line from I's tangent point to J, before I.
        let ij = &self.ij;
        let theta2_star = meet(
            Spreader::I,
            self.i.r,
            &(ij.b + perp(&ij.d) * k),
            &ij.d,
            -ij.len,
            &self.fg,
        )?;
        // θ2**: F's tangent point on the common tangent of H and I, before H.
        let hi = &self.hi;
        let theta2_star2 = meet(
            Spreader::H,
            self.h.r,
            &(hi.a + perp(&hi.d) * k),
            &hi.d,
            0.0,
            &self.fg,
        )?;
        Ok(Transitions {
            theta1_star,
            theta2_star,
            theta2_star2,
        })
    }
}

/// Eq. (8) for sheaves: the joint angle at which the moving node R(−θ) `home` (on the circle of
/// radius |home| about the joint) lies on the line `p + t u` with t < `t_max` (the betweenness of
/// Eq. 4/9); the line–circle intersection in closed form.
fn meet(
    spreader: Spreader,
    radius: f64,
    p: &Vec2,
    u: &Vec2,
    t_max: f64,
    home: &Vec2,
) -> Result<f64, SheaveError> {
    let no = SheaveError::NoTransition { spreader, radius };
    let b = p.dot(u);
    let disc = b * b - (p.norm_squared() - home.norm_squared());
    if !(disc.is_finite() && disc >= 0.0) {
        return Err(no);
    }
    let sq = disc.sqrt();
    let angle = |t: f64| {
        let q = p + u * t;
        wrap_pi(cross(&q, home).atan2(q.dot(home)))
    };
    let roots = [-b - sq, -b + sq];
    match roots.map(|t| t < t_max) {
        [true, false] => Ok(angle(roots[0])),
        [false, true] => Ok(angle(roots[1])),
        [true, true] if sq == 0.0 => Ok(angle(roots[0])),
        [true, true] => Err(SheaveError::AmbiguousTransition {
            spreader,
            radius,
            first_deg: angle(roots[0]).to_degrees(),
            second_deg: angle(roots[1]).to_degrees(),
        }),
        [false, false] => Err(no),
    }
}

/// The least distance from the point R(−θ) `p0` to `q` for θ ∈ [lo, hi] (both about the same origin).
fn min_distance_on_arc(p0: &Vec2, q: &Vec2, lo: f64, hi: f64) -> f64 {
    let at = |t: f64| (rot_back(t.sin_cos(), p0) - q).norm();
    let mut m = at(lo).min(at(hi));
    // R(−θ) p0 points along q where θ = angle(p0) − angle(q) (mod 2π).
    let align = p0.y.atan2(p0.x) - q.y.atan2(q.x);
    let t = lo + (align - lo).rem_euclid(TAU);
    if t <= hi {
        m = m.min(at(t));
    }
    m
}

/// θ1*, θ2*, θ2** with pulley radii (Eq. 4–12 generalized); radius 0 gives [`Transitions::from_points`].
pub fn sheave_transitions(
    p: &CranePoints,
    radii: &PulleyRadii,
) -> Result<Transitions, SheaveError> {
    Plane::new(p, radii)?.transitions()
}

impl SheaveModel {
    /// The sheave model of the points, actuation and radii (Tables I–II, Eq. 4–13); fails on a bad
    /// radius, a tangent that cannot exist on one link, or a missing transition.
    pub fn new(g: &Geometry, radii: PulleyRadii) -> Result<Self, SheaveError> {
        let plane = Plane::new(&g.points, &radii)?;
        Ok(SheaveModel {
            s: StructuralParams::from_points(&g.points),
            act: g.actuation,
            tr: plane.transitions()?,
            radii,
            plane,
        })
    }

    /// [`SheaveModel::new`] followed by [`SheaveModel::check_envelope`] on Ω_s (Assumption 1).
    pub fn new_in(
        g: &Geometry,
        radii: PulleyRadii,
        env: &SafeEnvelope,
    ) -> Result<Self, SheaveError> {
        let m = SheaveModel::new(g, radii)?;
        m.check_envelope(env)?;
        Ok(m)
    }

    /// Over Ω_s (Assumption 1): every transition inside it (each configuration of Tables I–II
    /// reached) and every tangent span of every configuration existing (no point inside a pulley,
    /// no overlapping pulleys of cable B), for the pairs that move with θ1 or θ2.
    pub fn check_envelope(&self, env: &SafeEnvelope) -> Result<(), SheaveError> {
        let p = &self.plane;
        let (lo1, hi1) = (env.theta_min[1], env.theta_max[1]);
        let (lo2, hi2) = (env.theta_min[2], env.theta_max[2]);
        let checks = [
            (
                Spreader::D,
                self.radii.d,
                Joint::Shoulder,
                self.tr.theta1_star,
                lo1,
                hi1,
            ),
            (
                Spreader::I,
                self.radii.i,
                Joint::Elbow,
                self.tr.theta2_star,
                lo2,
                hi2,
            ),
            (
                Spreader::H,
                self.radii.h,
                Joint::Elbow,
                self.tr.theta2_star2,
                lo2,
                hi2,
            ),
        ];
        for (spreader, radius, joint, angle, lo, hi) in checks {
            if !(angle >= lo && angle <= hi) {
                return Err(SheaveError::TransitionOutsideEnvelope {
                    spreader,
                    radius,
                    joint,
                    angle_deg: angle.to_degrees(),
                    min_deg: lo.to_degrees(),
                    max_deg: hi.to_degrees(),
                });
            }
        }
        // A and B turn about C in {1}; F's centre turns about G in {2}.
        let points = [
            (Point::A, Pulley::D, &p.a0, &p.d.c, lo1, hi1),
            (Point::B, Pulley::F, &p.b0, &p.f.c, lo1, hi1),
            (Point::J, Pulley::F, &p.fg, &p.j, lo2, hi2),
        ];
        for (point, pulley, moving, centre, lo, hi) in points {
            let distance = min_distance_on_arc(moving, centre, lo, hi);
            let radius = self.radii.get(pulley);
            if distance < radius {
                return Err(SheaveError::PointInsidePulley {
                    point,
                    pulley,
                    distance,
                    radius,
                });
            }
        }
        for (second, centre) in [(Pulley::H, &p.h.c), (Pulley::I, &p.i.c)] {
            let distance = min_distance_on_arc(&p.fg, centre, lo2, hi2);
            let radii = self.radii.f + self.radii.get(second);
            if distance <= 0.0 || distance < radii {
                return Err(SheaveError::PulleysOverlap {
                    first: Pulley::F,
                    second,
                    distance,
                    radii,
                });
            }
        }
        Ok(())
    }

    /// The side s = ±1 on which a pulley carries its cable (+1: centre left of the travel direction
    /// in the module doc's plane coordinates), decided at θ = 0 (Fig. 3–4's routing).
    pub fn side(&self, p: Pulley) -> f64 {
        match p {
            Pulley::D => self.plane.d.s,
            Pulley::F => self.plane.f.s,
            Pulley::H => self.plane.h.s,
            Pulley::I => self.plane.i.s,
        }
    }

    /// Both cables at (θ1, θ2) as the point model's [`CableState`] (Tables I–II, Eq. 2, 36): the
    /// evaluation [`crate::AnalyticModel::cables`] gives, with sheaves.
    #[inline]
    pub fn cables(&self, theta1: f64, theta2: f64) -> CableState {
        self.sheaves(theta1, theta2).to_cable_state(&self.s)
    }

    /// Both cables at (θ1, θ2) with the sheave details (Tables I–II, Eq. 2, 14).
    #[inline]
    pub fn sheaves(&self, theta1: f64, theta2: f64) -> SheaveState {
        let sc1 = theta1.sin_cos();
        SheaveState {
            a: self.plane.cable_a(sc1, None),
            b: self.plane.cable_b(sc1, theta2.sin_cos(), None),
        }
    }

    /// Cable A at θ1 in the configuration the geometry gives (Table I, Eq. 2, 14).
    #[inline]
    pub fn cable_a(&self, theta1: f64) -> SheaveCableA {
        self.plane.cable_a(theta1.sin_cos(), None)
    }

    /// Cable A at θ1 in the configuration `config` (Table I's column, Eq. 2, 14), valid or not.
    pub fn cable_a_in(&self, theta1: f64, config: CableAConfig) -> SheaveCableA {
        self.plane.cable_a(theta1.sin_cos(), Some(config))
    }

    /// Cable B at (θ1, θ2) in the configuration the geometry gives (Table II, Eq. 2, 14).
    #[inline]
    pub fn cable_b(&self, theta1: f64, theta2: f64) -> SheaveCableB {
        self.plane.cable_b(theta1.sin_cos(), theta2.sin_cos(), None)
    }

    /// Cable B at (θ1, θ2) in the configuration `config` (Table II's column, Eq. 2, 14), valid or not.
    pub fn cable_b_in(&self, theta1: f64, theta2: f64, config: CableBConfig) -> SheaveCableB {
        self.plane
            .cable_b(theta1.sin_cos(), theta2.sin_cos(), Some(config))
    }

    /// Configurations of cables A and B at (θ1, θ2), from the geometry (Tables I–II's "Contact" rows).
    pub fn configs(&self, theta1: f64, theta2: f64) -> (CableAConfig, CableBConfig) {
        let s = self.sheaves(theta1, theta2);
        (s.a.config, s.b.config)
    }
}
