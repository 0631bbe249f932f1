//! Planar cable geometry: circles with a side, the tangent span between two of them, the clearance
//! of a circle from a span and the wrap angle on a pulley, shared by the sheave model
//! ([`crate::sheave`]) and the physics twin's wrap solver (`crates/twin/src/cable.rs`).
//!
//! # Conventions
//!
//! - **Plane.** 2D coordinates `(x, y)` of a right-handed plane; the plane cross product
//!   `a × b = a.x b.y − a.y b.x` is positive when `b` lies to the left of `a`.
//! - **Circle.** A pulley seen along its axis: centre `c`, radius `r ≥ 0` (0: a point, e.g. an
//!   anchor) and side `s = ±1`, +1 when the centre lies to the LEFT of the cable's travel direction
//!   where the cable touches it (the cable circulates counter-clockwise around the centre).
//! - **Tangent span.** Between circles A → B the straight span is the directed line `d` with
//!   `cross(d, c_A − p) = s_A r_A` and `cross(d, c_B − p) = s_B r_B`: the outer tangent for equal
//!   sides, the crossed one for opposite sides. With `D = c_B − c_A`, `L = |D|`,
//!   `Δ = s_B r_B − s_A r_A`: `d = cos α D̂ + sin α perp(D̂)`, `sin α = −Δ/L`, length
//!   `h = √(L² − Δ²)`, tangent points `p = c − s r perp(d)`, `perp(x, y) = (−y, x)`.
//! - **Clearance σ.** Of a circle from a span P → Q: where the centre projects inside the span, its
//!   signed distance from the span's line toward the side it belongs on, `s ((Q − P)/|Q − P|) × (c − P)`;
//!   where it projects outside, its distance from the nearest end. The span cuts into the circle
//!   iff `σ < r`.
//! - **Wrap angle.** The angle the travel direction turns on a pulley, in its circulation sense:
//!   `w = s atan2(u_in × u_out, u_in · u_out)`; the arc adds `r w` to the length.
//!
//! Everything is `Copy`, `#[inline]` and allocation-free: the twin evaluates it in every physics step.

use nalgebra::Vector2;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// A vector of the plane (m), f64: the 2D coordinates of the module doc.
pub type Vec2 = Vector2<f64>;

/// Geometric tolerance (m) of the tangent span: coincident centres (|D| ≤ it) and a tangent that
/// exists only in the limit (|Δ| − L ≤ it).
pub const GEOM_TOL: f64 = 1e-12;

/// A circle of the plane: centre, radius ≥ 0 and side ±1 of the module doc (points have radius 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre (m).
    pub c: Vec2,
    /// Radius (m), ≥ 0; 0 is a point.
    pub r: f64,
    /// Side: +1.0 when the centre lies left of the travel direction, −1.0 right.
    pub s: f64,
}

impl Circle {
    /// The circle of centre `c`, radius `r` and side `s` (module doc).
    #[inline]
    pub const fn new(c: Vec2, r: f64, s: f64) -> Self {
        Circle { c, r, s }
    }

    /// The point `c` as a circle: radius 0, side +1 (an anchor of a cable).
    #[inline]
    pub const fn point(c: Vec2) -> Self {
        Circle { c, r: 0.0, s: 1.0 }
    }

    /// The signed offset `s r` of the centre from a tangent line (left positive).
    #[inline]
    pub fn offset(&self) -> f64 {
        self.s * self.r
    }
}

/// The plane vector turned by +90°: `perp(x, y) = (−y, x)`.
#[inline]
pub fn perp(v: &Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// The plane cross product `a × b = a.x b.y − a.y b.x` (the normal component of the 3D product).
#[inline]
pub fn cross(a: &Vec2, b: &Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// A straight tangent span from circle A to circle B (module doc): tangent points, unit travel
/// direction, length, and whether a proper tangent exists.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    /// Exit tangent point on A, the span's start (m).
    pub a: Vec2,
    /// Entry tangent point on B, the span's end (m).
    pub b: Vec2,
    /// Unit travel direction (zero for a zero-length span between coincident centres).
    pub d: Vec2,
    /// Length `h = √(L² − Δ²)` (m); 0 where no proper tangent exists.
    pub len: f64,
    /// Whether the tangent exists (`|Δ| < L`, or within [`GEOM_TOL`] of it).
    pub exists: bool,
}

impl Span {
    /// A span of all bits zero (no tangent), the filler of unused span slots: an array of them is
    /// set up by zeroing memory rather than by copying a constant.
    pub const UNUSED: Span = Span {
        a: Vec2::new(0.0, 0.0),
        b: Vec2::new(0.0, 0.0),
        d: Vec2::new(0.0, 0.0),
        len: 0.0,
        exists: false,
    };

    /// The tangent span leaving A and reaching B with their sides (module doc): with
    /// `D = c_B − c_A`, `L² = |D|²`, `Δ = s_B r_B − s_A r_A`, `h = √(L² − Δ²)` the direction is
    /// `d = (h D − Δ perp(D)) / L²` (one square root and one division), so `cross(d, D) = Δ` and
    /// both centres sit at their signed offsets from the line. Where `|Δ| ≥ L` there is no proper
    /// tangent: length 0, the limiting direction `sin α = ∓1`, `exists` iff `|Δ| − L ≤ GEOM_TOL`;
    /// coincident centres (`L ≤ GEOM_TOL`) give a zero span that exists iff `|Δ| ≤ GEOM_TOL`.
    #[inline]
    pub fn tangent(a: &Circle, b: &Circle) -> Span {
        let dv = b.c - a.c;
        let l2 = dv.norm_squared();
        let delta = b.offset() - a.offset();
        if l2 <= GEOM_TOL * GEOM_TOL {
            // Coincident centres: only a degenerate zero-length span.
            return Span {
                a: a.c,
                b: b.c,
                d: Vec2::zeros(),
                len: 0.0,
                exists: delta.abs() <= GEOM_TOL,
            };
        }
        let h2 = l2 - delta * delta;
        let (d, h, exists) = if h2 > 0.0 {
            // |Δ| < L: the tangent exists.
            let h = h2.sqrt();
            ((dv * h - perp(&dv) * delta) * (1.0 / l2), h, true)
        } else {
            // |Δ| ≥ L: no proper tangent (unless |Δ| = L within the tolerance); the limiting
            // direction sin α = ∓1.
            let l = l2.sqrt();
            (
                perp(&dv) * (-delta.signum() / l),
                0.0,
                delta.abs() - l <= GEOM_TOL,
            )
        };
        let pd = perp(&d);
        Span {
            a: a.c - pd * a.offset(),
            b: b.c - pd * b.offset(),
            d,
            len: h,
            exists,
        }
    }
}

/// The clearance σ of circle `c` from `span` (module doc) and the span's point closest to the
/// centre: the projection of the centre onto the segment a → b (t = (b − a)·(c − a) against
/// |b − a|², the Voronoi regions of a segment), σ the signed distance `s d × (c − a)` inside, the
/// distance to the nearest end outside.
#[inline]
pub fn clearance_sigma(span: &Span, c: &Circle) -> (f64, Vec2) {
    let ab = span.b - span.a;
    let w = c.c - span.a;
    let t = ab.x * w.x + ab.y * w.y;
    let l2 = ab.x * ab.x + ab.y * ab.y;
    if t <= 0.0 {
        (w.norm(), span.a)
    } else if t >= l2 {
        ((c.c - span.b).norm(), span.b)
    } else {
        (c.s * cross(&span.d, &w), span.a + ab * (t / l2))
    }
}

/// The clearance σ − r of circle `c` from `span` ([`clearance_sigma`]): < 0 iff the span cuts into it.
#[inline]
pub fn clearance(span: &Span, c: &Circle) -> f64 {
    clearance_sigma(span, c).0 - c.r
}

/// The angle of (x, y) in (−π, π], as `f64::atan2`, from `atan` of the ratio of the smaller to the
/// larger component (within 1 ulp of `atan2` over the circle, `atan2_matches_the_library`; about
/// 60 % of a wrap angle's time, and the twin takes one per wrapped pulley every physics step).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    if !(x.is_finite() && y.is_finite()) || (x == 0.0 && y == 0.0) {
        return y.atan2(x);
    }
    if x.abs() >= y.abs() {
        let a = (y / x).atan();
        if x > 0.0 {
            a
        } else if y.is_sign_negative() {
            a - PI
        } else {
            a + PI
        }
    } else {
        let a = (x / y).atan();
        if y > 0.0 {
            FRAC_PI_2 - a
        } else {
            -FRAC_PI_2 - a
        }
    }
}

/// The wrap angle `w = s atan2(u_in × u_out, u_in · u_out)` on a pulley of side `s` between the
/// travel directions `din` and `dout` (module doc), on the branch (−π, π] of an optional contact or
/// (−π/2, 3π/2] of an `always` (threaded) pulley, which keeps a cable reversal continuous.
#[inline]
pub fn wrap_angle(s: f64, din: &Vec2, dout: &Vec2, always: bool) -> f64 {
    let raw = s * atan2(cross(din, dout), din.dot(dout));
    if always {
        if raw <= -FRAC_PI_2 {
            raw + TAU
        } else {
            raw
        }
    } else if raw <= -PI {
        PI
    } else {
        raw
    }
}

/// [`wrap_angle`] of an optional pulley, branch (−π, π] (a wrap beyond π reads as lift-off).
#[inline]
pub fn wrap_optional(s: f64, din: &Vec2, dout: &Vec2) -> f64 {
    wrap_angle(s, din, dout, false)
}

/// [`wrap_angle`] of an always-wrapped (threaded) pulley, branch (−π/2, 3π/2].
#[inline]
pub fn wrap_always(s: f64, din: &Vec2, dout: &Vec2) -> f64 {
    wrap_angle(s, din, dout, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_matches_the_library() {
        // Unit vectors all round the circle (as the wrap angle sees them), scaled ones, the axes
        // and signed zeros: within 2 ulp of the angle.
        let mut worst: f64 = 0.0;
        for k in 0..200_001 {
            let t = -PI + 2.0 * PI * k as f64 / 200_000.0;
            for scale in [1.0, 1e-9, 3.7e6] {
                let (y, x) = (t.sin() * scale, t.cos() * scale);
                let (lib, ours) = (y.atan2(x), atan2(y, x));
                let err = (lib - ours).abs() / (f64::EPSILON * lib.abs().max(f64::MIN_POSITIVE));
                worst = worst.max(err);
            }
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (0.0, 0.0),
            (-0.0, -0.0),
        ] {
            let (lib, ours) = (f64::atan2(y, x), atan2(y, x));
            assert!(
                (lib - ours).abs() <= 4.0 * f64::EPSILON,
                "({y}, {x}): {lib} vs {ours}"
            );
            assert_eq!(
                lib.is_sign_negative(),
                ours.is_sign_negative(),
                "({y}, {x})"
            );
        }
        assert!(atan2(f64::NAN, 1.0).is_nan());
    }

    /// Every side combination of two finite circles: a unit direction, each centre at its signed
    /// offset s r from the line, the tangent points on the circles and `len` apart along `d`.
    #[test]
    fn tangent_puts_both_centres_at_their_signed_offsets() {
        let (ca, cb) = (Vec2::new(0.3, -0.2), Vec2::new(2.1, 0.9));
        for (sa, sb) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let (a, b) = (Circle::new(ca, 0.25, sa), Circle::new(cb, 0.4, sb));
            let sp = Span::tangent(&a, &b);
            assert!(sp.exists);
            assert!((sp.d.norm() - 1.0).abs() < 1e-15);
            assert!((cross(&sp.d, &(a.c - sp.a)) - a.offset()).abs() < 1e-15);
            assert!((cross(&sp.d, &(b.c - sp.b)) - b.offset()).abs() < 1e-15);
            assert!(((sp.a - a.c).norm() - a.r).abs() < 1e-15);
            assert!(((sp.b - b.c).norm() - b.r).abs() < 1e-15);
            assert!((sp.a + sp.d * sp.len - sp.b).norm() < 1e-15);
        }
    }

    /// Between points the span is the segment; coincident centres and |Δ| ≥ L have no proper tangent.
    #[test]
    fn tangent_of_points_and_degenerate_pairs() {
        let (p, q) = (Vec2::new(1.0, 1.0), Vec2::new(4.0, 5.0));
        let sp = Span::tangent(&Circle::point(p), &Circle::point(q));
        assert_eq!((sp.a, sp.b, sp.len, sp.exists), (p, q, 5.0, true));
        assert_eq!(sp.d, Vec2::new(0.6, 0.8));
        // Coincident centres: a zero span, existing only for equal offsets.
        let same = Span::tangent(&Circle::point(p), &Circle::point(p));
        assert_eq!((same.d, same.len, same.exists), (Vec2::zeros(), 0.0, true));
        let nested = Span::tangent(&Circle::point(p), &Circle::new(p, 0.1, 1.0));
        assert!(!nested.exists);
        // A point inside a circle: no tangent, the limiting direction sin α = ∓1 (unit).
        let inside = Span::tangent(&Circle::point(p), &Circle::new(q, 6.0, 1.0));
        assert!(!inside.exists && inside.len == 0.0);
        assert!((inside.d.norm() - 1.0).abs() < 1e-15);
        // On the circle (|Δ| = L): the limit tangent exists.
        let on = Span::tangent(&Circle::point(p), &Circle::new(q, 5.0, 1.0));
        assert!(on.exists && on.len == 0.0);
    }

    /// The unused span is all bits zero (zeroed memory).
    #[test]
    fn unused_span_is_all_zero() {
        let u = Span::UNUSED;
        let bits = [u.a.x, u.a.y, u.b.x, u.b.y, u.d.x, u.d.y, u.len].map(f64::to_bits);
        assert_eq!(bits, [0; 7]);
        assert!(!u.exists);
    }

    /// Inside the span σ is the signed distance toward the circle's side, outside the distance to
    /// the nearest end; the closest point is the projection.
    #[test]
    fn clearance_inside_and_beyond_the_ends() {
        let sp = Span::tangent(
            &Circle::point(Vec2::new(0.0, 0.0)),
            &Circle::point(Vec2::new(4.0, 0.0)),
        );
        let left = Circle::new(Vec2::new(1.0, 0.5), 0.2, 1.0);
        assert_eq!(clearance_sigma(&sp, &left), (0.5, Vec2::new(1.0, 0.0)));
        assert!((clearance(&sp, &left) - 0.3).abs() < 1e-15);
        // The same centre belonging on the right: the span cuts into it.
        let wrong = Circle { s: -1.0, ..left };
        assert!(clearance(&sp, &wrong) < 0.0);
        let before = Circle::new(Vec2::new(-3.0, -4.0), 1.0, -1.0);
        assert_eq!(clearance_sigma(&sp, &before), (5.0, Vec2::new(0.0, 0.0)));
        let after = Circle::new(Vec2::new(7.0, 4.0), 1.0, 1.0);
        assert_eq!(clearance_sigma(&sp, &after), (5.0, Vec2::new(4.0, 0.0)));
    }

    /// The wrap angle follows the side and takes its branch: (−π, π] optional, (−π/2, 3π/2] always.
    #[test]
    fn wrap_angle_branches() {
        let (x, y) = (Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0));
        assert_eq!(wrap_optional(1.0, &x, &y), FRAC_PI_2);
        assert_eq!(wrap_optional(-1.0, &x, &y), -FRAC_PI_2);
        assert_eq!(wrap_always(-1.0, &x, &y), -FRAC_PI_2 + TAU);
        assert_eq!(wrap_always(1.0, &x, &y), FRAC_PI_2);
        // A reversal turns by π on every branch and side.
        assert_eq!(wrap_optional(1.0, &x, &-x), PI);
        assert_eq!(wrap_optional(-1.0, &x, &-x), PI);
        assert_eq!(wrap_always(-1.0, &x, &-x), PI);
        assert_eq!(wrap_angle(1.0, &x, &x, true), 0.0);
    }
}
