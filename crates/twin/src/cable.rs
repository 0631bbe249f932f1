//! Massless taut-cable ("wrap") path over pulleys.
//!
//! A cable runs from a start anchor (spool exit point) through an ordered
//! routing list of pulleys to an end anchor (attachment point). Every pulley is
//! a circle of radius `r >= 0` in the cable plane (a cylinder seen along its
//! axis, the plane normal `n`); `r = 0` is a point pulley.
//!
//! # Geometry
//!
//! All geometry is evaluated in the plane through the start anchor with normal
//! `n`; every input point is projected orthogonally onto that plane. In-plane
//! 2D coordinates `(x, y)` use an orthonormal basis `e1, e2` with
//! `e1 × e2 = n`, so the 2D cross product `a × b = a.x b.y − a.y b.x` equals
//! `(A × B)·n` in 3D ("left" = positive, seen looking against `n`). The plane
//! geometry below (circles, tangent spans, clearance, wrap angles) is the
//! planar kernel `lsms_control::planar`, shared with the sheave model.
//!
//! * **Side.** `side = +1` means the pulley centre lies to the LEFT of the
//!   travel direction (start → end) of the cable where it touches the pulley;
//!   the cable then circulates counter-clockwise around the centre. `−1` is the
//!   mirror image.
//! * **Tangent span.** Between two consecutive wrapped circles A → B (anchors
//!   are circles of radius 0) the straight span is the unique directed line
//!   `d` with `cross(d, c_A − p) = s_A r_A` and `cross(d, c_B − p) = s_B r_B`,
//!   i.e. the external tangent when the sides are equal and the internal
//!   (crossed) tangent when they are opposite. Its tangent points are
//!   `p = c − s r · perp(d)` with `perp(x, y) = (−y, x)`.
//! * **Wrap angle.** The angle the travel direction turns on a pulley,
//!   measured in the circulation sense: `θ = s · atan2(u_in × u_out, u_in·u_out)`.
//!   The arc contributes `r θ` to the length.
//! * **Clearance σ.** For an unwrapped pulley and the span P → Q that passes
//!   it, `σ = side · ((Q − P) × (c − P)) / |Q − P|` when the centre projects
//!   inside the span (the distance of the centre from the span, positive on the
//!   side where the centre belongs) and `σ = |c − nearest endpoint|` when it
//!   projects outside. The span is clear iff `σ >= r`; it cuts into the
//!   pulley iff `σ < r`.
//!
//! # Contact set
//!
//! `always` pulleys are wrapped by construction. The optional pulleys in
//! contact form the set for which (a) every wrapped optional pulley has a wrap
//! angle `>= 0` (within [`WRAP_TOL`]) and (b) every unwrapped optional pulley
//! is clear (within [`CLEARANCE_TOL`]) of the span passing it. Candidate sets
//! are tested warm-started: the previous set first, then the other sets in
//! order of increasing Hamming distance from it. Everything lives in
//! fixed-capacity arrays; an evaluation performs no heap allocation.
//!
//! # Forces
//!
//! With cable tension `T`: the spool-side body receives `T·u_start`, the
//! attachment body `T·u_end` (pointing from the end anchor back along the
//! cable) and every wrapped pulley `T·(u_out − u_in)`. These sum to zero and
//! equal `−T ∂ℓ/∂x` for the respective body position `x` (virtual work).
//!
//! # Limitations
//!
//! * Planar model: out-of-plane offsets are dropped (reported in
//!   [`CablePath::out_of_plane`]); outputs lie in the plane through the start.
//! * Wrap branches: optional pulleys use `(−π, π]` (a wrap beyond π on an
//!   optional pulley reads as lift-off); `always` pulleys use `(−π/2, 3π/2]`
//!   so a cable reversal stays continuous, and may report a negative wrap when
//!   the geometry bends the cable the wrong way around them (length then jumps
//!   by `2πr` if the wrap crosses −π/2).
//! * An unwrapped pulley that projects outside its passing span counts as
//!   clear while the span's endpoints stay `r` away, whichever side it is on;
//!   in such (non crane-like) layouts two contact sets can both be valid and
//!   the warm start decides (hysteresis). Arcs are not tested against other
//!   pulleys, only straight spans.

use lsms_control::planar::{self, clearance_sigma, Circle, Span};
use nalgebra::{Vector2, Vector3};
use parry3d_f64::shape::Cylinder;

/// Maximum number of pulleys in one cable routing list.
pub const MAX_PULLEYS: usize = 4;

/// Maximum number of path points: start, entry + exit per pulley, end.
pub const MAX_PATH_POINTS: usize = 2 * MAX_PULLEYS + 2;

/// Tolerance (rad) below zero accepted for the wrap angle of a wrapped optional pulley.
pub const WRAP_TOL: f64 = 1e-10;

/// Tolerance (m) by which an unwrapped optional pulley may be cut into and still count as clear.
pub const CLEARANCE_TOL: f64 = 1e-10;

/// Largest accepted coordinate / radius magnitude (m); beyond it squared distances could overflow.
const MAX_COORD: f64 = 1e100;

/// Geometric tolerance (m) for "anchor inside pulley", "pulleys overlap" and tangent existence
/// (the planar kernel's, [`planar::GEOM_TOL`], which [`Span::tangent`] applies).
const GEOM_TOL: f64 = planar::GEOM_TOL;

type V2 = Vector2<f64>;
type V3 = Vector3<f64>;

/// One pulley of a routing list: a circle in the cable plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoutePulley {
    /// Centre of the pulley (on its axis), world frame (m).
    pub centre: Vector3<f64>,
    /// Radius at which the cable bears on the pulley (m), `>= 0`; 0 is a point pulley.
    pub radius: f64,
    /// `+1.0`: centre lies left of the cable travel direction (seen against `n`); `-1.0`: right.
    pub side: f64,
    /// `true`: the cable is threaded over this pulley and always wraps it; `false`: optional contact.
    pub always: bool,
}

impl RoutePulley {
    /// A pulley from centre, radius, side (`±1.0`) and the `always` flag.
    pub fn new(centre: Vector3<f64>, radius: f64, side: f64, always: bool) -> Self {
        Self {
            centre,
            radius,
            side,
            always,
        }
    }

    /// A pulley whose radius is read from a parry cylinder collider (its axis is the plane normal).
    pub fn from_cylinder(
        centre: Vector3<f64>,
        cylinder: &Cylinder,
        side: f64,
        always: bool,
    ) -> Self {
        Self::new(centre, cylinder.radius, side, always)
    }
}

/// Set of wrapped pulleys as a bitmask over routing-list indices (bit `i` = pulley `i`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct ContactSet(u8);

impl ContactSet {
    /// The empty set (no pulley in contact).
    pub const EMPTY: ContactSet = ContactSet(0);

    /// A set from raw bits (bit `i` = pulley `i`); bits `>= MAX_PULLEYS` are dropped.
    pub fn from_bits(bits: u8) -> Self {
        ContactSet(bits & FULL_MASK)
    }

    /// The raw bits (bit `i` = pulley `i`).
    pub fn bits(self) -> u8 {
        self.0
    }

    /// Whether pulley `i` is in the set.
    pub fn contains(self, i: usize) -> bool {
        i < MAX_PULLEYS && self.0 & (1 << i) != 0
    }

    /// This set with pulley `i` added (`in_contact = true`) or removed.
    pub fn with(self, i: usize, in_contact: bool) -> Self {
        if i >= MAX_PULLEYS {
            return self;
        }
        if in_contact {
            ContactSet(self.0 | (1 << i))
        } else {
            ContactSet(self.0 & !(1 << i))
        }
    }

    /// Number of pulleys in the set.
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// Whether the set is empty.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

const FULL_MASK: u8 = ((1u16 << MAX_PULLEYS) - 1) as u8;

/// Contact state of one pulley of the routing list after an evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulleyWrap {
    /// Whether the cable wraps this pulley.
    pub in_contact: bool,
    /// Wrap angle (rad) in the pulley's circulation sense; 0 when not in contact.
    pub wrap_angle: f64,
    /// Entry tangent point (world); for an unwrapped pulley the span point closest to the centre.
    pub entry: Vector3<f64>,
    /// Exit tangent point (world); equals `entry` for an unwrapped pulley.
    pub exit: Vector3<f64>,
    /// Unit travel direction of the incoming span (zero for a zero-length span without direction).
    pub u_in: Vector3<f64>,
    /// Unit travel direction of the outgoing span (equals `u_in` for an unwrapped pulley).
    pub u_out: Vector3<f64>,
    /// `σ − r` (m) of the span passing an unwrapped pulley (`>= 0` when clear); 0 when in contact.
    pub clearance: f64,
}

impl PulleyWrap {
    const ZERO: PulleyWrap = PulleyWrap {
        in_contact: false,
        wrap_angle: 0.0,
        entry: V3::new(0.0, 0.0, 0.0),
        exit: V3::new(0.0, 0.0, 0.0),
        u_in: V3::new(0.0, 0.0, 0.0),
        u_out: V3::new(0.0, 0.0, 0.0),
        clearance: 0.0,
    };

    /// Contact force of the cable on this pulley for tension `tension`: `T·(u_out − u_in)` (zero when not in contact).
    pub fn force(&self, tension: f64) -> Vector3<f64> {
        if self.in_contact {
            (self.u_out - self.u_in) * tension
        } else {
            V3::zeros()
        }
    }
}

/// Result of one cable-path evaluation (fixed capacity, `Copy`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CablePath {
    /// Total path length ℓ = straight spans + arcs (m).
    pub length: f64,
    /// Ordered path points (projected into the cable plane): start, entry/exit per wrapped pulley, end.
    pub points: [Vector3<f64>; MAX_PATH_POINTS],
    /// Number of valid entries in `points`.
    pub n_points: usize,
    /// Per routing-list pulley contact state.
    pub pulleys: [PulleyWrap; MAX_PULLEYS],
    /// Number of valid entries in `pulleys` (length of the routing list).
    pub n_pulleys: usize,
    /// The set of wrapped pulleys (always pulleys included); feed back as the next warm start.
    pub contact_set: ContactSet,
    /// Unit direction at the start anchor toward the first path point; spool-side force = `T·u_start`.
    pub u_start: Vector3<f64>,
    /// Unit direction at the end anchor toward the previous path point; attachment force = `T·u_end`.
    pub u_end: Vector3<f64>,
    /// `false` if no contact set satisfied both contact conditions (the least-violating one is reported).
    pub consistent: bool,
    /// Largest distance (m) of an input point from the cable plane through the start anchor.
    pub out_of_plane: f64,
    /// Number of candidate contact sets evaluated (1 when the warm start was valid).
    pub candidates_evaluated: u8,
}

impl Default for CablePath {
    fn default() -> Self {
        Self {
            length: 0.0,
            points: [V3::zeros(); MAX_PATH_POINTS],
            n_points: 0,
            pulleys: [PulleyWrap::ZERO; MAX_PULLEYS],
            n_pulleys: 0,
            contact_set: ContactSet::EMPTY,
            u_start: V3::zeros(),
            u_end: V3::zeros(),
            consistent: true,
            out_of_plane: 0.0,
            candidates_evaluated: 0,
        }
    }
}

impl CablePath {
    /// The valid path points (start, tangent points, end).
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points[..self.n_points]
    }

    /// The contact state of every pulley of the routing list.
    pub fn pulleys(&self) -> &[PulleyWrap] {
        &self.pulleys[..self.n_pulleys]
    }

    /// Force of the cable on the spool-side body at the start anchor for tension `tension`.
    pub fn start_force(&self, tension: f64) -> Vector3<f64> {
        self.u_start * tension
    }

    /// Force of the cable on the attachment body at the end anchor for tension `tension`.
    pub fn end_force(&self, tension: f64) -> Vector3<f64> {
        self.u_end * tension
    }

    /// Contact force of the cable on pulley `i` of the routing list for tension `tension`.
    pub fn pulley_force(&self, i: usize, tension: f64) -> Vector3<f64> {
        self.pulleys()[i].force(tension)
    }
}

/// Which input a [`CableError::NonFinite`] refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CableInput {
    /// The start anchor.
    Start,
    /// The end anchor.
    End,
    /// The plane normal.
    Normal,
    /// Centre or radius of pulley `i`.
    Pulley(usize),
}

/// Which anchor a [`CableError::AnchorInsidePulley`] refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The start anchor (spool exit).
    Start,
    /// The end anchor (attachment point).
    End,
}

/// Degenerate input rejected by [`solve_path`].
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum CableError {
    /// A coordinate or radius is NaN, infinite or beyond ±1e100 m (where squared distances overflow).
    #[error("{}", non_finite(*.0))]
    NonFinite(CableInput),
    /// The routing list has more than [`MAX_PULLEYS`] pulleys.
    #[error("cable routing has {count} pulleys, at most {MAX_PULLEYS} supported")]
    TooManyPulleys {
        /// Number of pulleys given.
        count: usize,
    },
    /// A pulley radius is negative.
    #[error("pulley {pulley} has negative radius {radius}")]
    NegativeRadius {
        /// Index of the pulley.
        pulley: usize,
        /// The radius given.
        radius: f64,
    },
    /// A pulley side is not exactly `+1.0` or `-1.0`.
    #[error("pulley {pulley} has side {side}, expected +1 or -1")]
    InvalidSide {
        /// Index of the pulley.
        pulley: usize,
        /// The side given.
        side: f64,
    },
    /// The plane normal has (near) zero length.
    #[error("cable plane normal has zero length")]
    DegenerateNormal,
    /// An anchor lies strictly inside a finite-radius pulley (in the plane).
    #[error("cable {} anchor lies inside pulley {pulley}", .anchor.name())]
    AnchorInsidePulley {
        /// Which anchor.
        anchor: Anchor,
        /// Index of the pulley.
        pulley: usize,
    },
    /// Two pulleys of the routing list overlap (or coincide) in the plane.
    #[error("pulleys {first} and {second} overlap in the cable plane")]
    PulleysOverlap {
        /// Index of the first pulley.
        first: usize,
        /// Index of the second pulley.
        second: usize,
    },
}

/// The message of a [`CableError::NonFinite`]: which input is not finite.
fn non_finite(input: CableInput) -> String {
    match input {
        CableInput::Start => "cable start anchor is not finite".into(),
        CableInput::End => "cable end anchor is not finite".into(),
        CableInput::Normal => "cable plane normal is not finite".into(),
        CableInput::Pulley(i) => format!("pulley {i} has a non-finite centre or radius"),
    }
}

impl Anchor {
    /// `start` or `end`.
    fn name(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::End => "end",
        }
    }
}

/// A cable's routing (fixed-capacity pulley list and plane normal) plus its warm-start contact set.
#[derive(Clone, Copy, Debug)]
pub struct CableRoute {
    pulleys: [RoutePulley; MAX_PULLEYS],
    count: usize,
    normal: Vector3<f64>,
    warm: Option<ContactSet>,
    /// The solver's workspace for the warm-start candidate, kept between evaluations so that it
    /// is not set up afresh (zeroed) at every step: [`Problem::evaluate`] writes every field the
    /// solver reads before reading it, so what it held before does not matter.
    scratch: Candidate,
}

impl PartialEq for CableRoute {
    /// The routing, normal and warm start (the solver's workspace is not part of the route).
    fn eq(&self, o: &CableRoute) -> bool {
        self.pulleys == o.pulleys
            && self.count == o.count
            && self.normal == o.normal
            && self.warm == o.warm
    }
}

impl CableRoute {
    /// A route over `pulleys` (in travel order) in the plane with normal `normal`.
    pub fn new(pulleys: &[RoutePulley], normal: Vector3<f64>) -> Result<Self, CableError> {
        if pulleys.len() > MAX_PULLEYS {
            return Err(CableError::TooManyPulleys {
                count: pulleys.len(),
            });
        }
        let mut arr = [RoutePulley::new(V3::zeros(), 0.0, 1.0, true); MAX_PULLEYS];
        arr[..pulleys.len()].copy_from_slice(pulleys);
        Ok(Self {
            pulleys: arr,
            count: pulleys.len(),
            normal,
            warm: None,
            scratch: Candidate::empty(),
        })
    }

    /// The pulleys of the routing list.
    pub fn pulleys(&self) -> &[RoutePulley] {
        &self.pulleys[..self.count]
    }

    /// Mutable access to the pulleys (e.g. to move centres with their bodies each step).
    pub fn pulleys_mut(&mut self) -> &mut [RoutePulley] {
        &mut self.pulleys[..self.count]
    }

    /// The plane normal.
    pub fn normal(&self) -> Vector3<f64> {
        self.normal
    }

    /// Sets the plane normal (e.g. when the crane plane rotates).
    pub fn set_normal(&mut self, normal: Vector3<f64>) {
        self.normal = normal;
    }

    /// The contact set of the last successful evaluation (the warm start), if any.
    pub fn contact_set(&self) -> Option<ContactSet> {
        self.warm
    }

    /// Forgets the warm start so the next evaluation starts cold.
    pub fn reset_contacts(&mut self) {
        self.warm = None;
    }

    /// Evaluates the path from `start` to `end`, warm-started from and updating the stored contact set.
    pub fn evaluate(
        &mut self,
        start: &Vector3<f64>,
        end: &Vector3<f64>,
        out: &mut CablePath,
    ) -> Result<(), CableError> {
        solve_path_in(
            start,
            end,
            &self.pulleys[..self.count],
            &self.normal,
            self.warm.as_ref(),
            out,
            &mut self.scratch,
        )?;
        self.warm = Some(out.contact_set);
        Ok(())
    }
}

/// Solves the taut cable path `start` → `pulleys` → `end` in the plane with normal `normal` into `out`.
///
/// `warm` is the previous contact set (checked first); on error `out` is left unchanged.
pub fn solve_path(
    start: &Vector3<f64>,
    end: &Vector3<f64>,
    pulleys: &[RoutePulley],
    normal: &Vector3<f64>,
    warm: Option<&ContactSet>,
    out: &mut CablePath,
) -> Result<(), CableError> {
    solve_path_in(
        start,
        end,
        pulleys,
        normal,
        warm,
        out,
        &mut Candidate::empty(),
    )
}

/// [`solve_path`] with `warm_cand` as the workspace of the warm-start candidate (its contents on
/// entry are never read: [`Problem::evaluate`] writes every field before the solver reads it).
fn solve_path_in(
    start: &Vector3<f64>,
    end: &Vector3<f64>,
    pulleys: &[RoutePulley],
    normal: &Vector3<f64>,
    warm: Option<&ContactSet>,
    out: &mut CablePath,
    warm_cand: &mut Candidate,
) -> Result<(), CableError> {
    let nhat = Problem::check_inputs(start, end, pulleys, normal)?;
    let problem = Problem::project(start, end, pulleys, &nhat);
    problem.check_geometry()?;
    let n = problem.n;
    let always = problem.always_mask;
    let optional = problem.optional_mask();
    let warm_bits = warm.map_or(0, |w| w.bits()) & optional;

    problem.evaluate(warm_bits | always, warm_cand);
    if warm_cand.is_valid() {
        // The common case in a running twin: the previous contact set still holds.
        problem.write_output(warm_cand, out);
        out.n_pulleys = n;
        out.candidates_evaluated = 1;
        return Ok(());
    }
    let mut cands = [*warm_cand, Candidate::empty()];
    let mut best = 0usize; // index of the best candidate so far in `cands`
    let mut evaluated: u8 = 1;

    {
        let k = optional.count_ones();
        'search: for distance in 1..=k {
            for sub in 0..=optional {
                if sub & !optional != 0 || (sub ^ warm_bits).count_ones() != distance {
                    continue;
                }
                let scratch = 1 - best;
                problem.evaluate(sub | always, &mut cands[scratch]);
                evaluated += 1;
                if cands[scratch].better_than(&cands[best]) {
                    best = scratch;
                }
                if cands[best].is_valid() {
                    break 'search;
                }
            }
        }
    }

    problem.write_output(&cands[best], out);
    out.n_pulleys = n;
    out.candidates_evaluated = evaluated;
    Ok(())
}

/// One evaluated candidate contact set.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    /// Wrapped pulleys (bit per routing index).
    mask: u8,
    /// Routing indices of the wrapped pulleys, in order.
    wrapped: [usize; MAX_PULLEYS],
    /// Number of wrapped pulleys.
    nw: usize,
    /// Spans: `spans[j]` leaves node j (0 = start, m = m-th wrapped pulley) toward node j + 1.
    spans: [Span; MAX_PULLEYS + 1],
    /// Wrap angle per routing index (0 when unwrapped).
    wrap: [f64; MAX_PULLEYS],
    /// `σ − r` per routing index for unwrapped pulleys (0 when wrapped).
    clearance: [f64; MAX_PULLEYS],
    /// Closest point of the passing span to the centre, per unwrapped routing index.
    closest: [V2; MAX_PULLEYS],
    /// Index of the span passing each unwrapped pulley.
    passing: [usize; MAX_PULLEYS],
    /// Total length.
    length: f64,
    /// Number of violated conditions.
    violations: u32,
    /// Sum of the (dimensionless) violation magnitudes.
    violation: f64,
}

impl Candidate {
    /// A candidate worse than any evaluated one (every field zero but the violation counts).
    #[inline]
    fn empty() -> Candidate {
        let mut c = Candidate {
            mask: 0,
            wrapped: [0; MAX_PULLEYS],
            nw: 0,
            spans: [Span::UNUSED; MAX_PULLEYS + 1],
            wrap: [0.0; MAX_PULLEYS],
            clearance: [0.0; MAX_PULLEYS],
            closest: [V2::new(0.0, 0.0); MAX_PULLEYS],
            passing: [0; MAX_PULLEYS],
            length: 0.0,
            violations: 0,
            violation: 0.0,
        };
        c.violations = u32::MAX;
        c.violation = f64::INFINITY;
        c
    }

    fn is_valid(&self) -> bool {
        self.violations == 0
    }

    fn better_than(&self, other: &Candidate) -> bool {
        self.violations < other.violations
            || (self.violations == other.violations && self.violation < other.violation)
    }
}

/// Validated input projected into plane coordinates.
struct Problem {
    origin: V3,
    e1: V3,
    e2: V3,
    start: V2,
    end: V2,
    circles: [Circle; MAX_PULLEYS],
    n: usize,
    always_mask: u8,
    out_of_plane: f64,
}

impl Problem {
    /// The checks of the inputs themselves (count, finite coordinates, radii, sides, the normal's
    /// length), in that order and pulley by pulley; the unit normal.
    #[inline]
    fn check_inputs(
        start: &V3,
        end: &V3,
        pulleys: &[RoutePulley],
        normal: &V3,
    ) -> Result<V3, CableError> {
        let n = pulleys.len();
        if n > MAX_PULLEYS {
            return Err(CableError::TooManyPulleys { count: n });
        }
        if !is_finite3(normal) {
            return Err(CableError::NonFinite(CableInput::Normal));
        }
        if !is_finite3(start) {
            return Err(CableError::NonFinite(CableInput::Start));
        }
        if !is_finite3(end) {
            return Err(CableError::NonFinite(CableInput::End));
        }
        let nn = normal.norm();
        if nn.is_nan() || nn <= 1e-12 || !nn.is_finite() {
            return Err(CableError::DegenerateNormal);
        }
        for (i, p) in pulleys.iter().enumerate() {
            if !(is_finite3(&p.centre) && p.radius.abs() <= MAX_COORD) {
                return Err(CableError::NonFinite(CableInput::Pulley(i)));
            }
            if p.radius < 0.0 {
                return Err(CableError::NegativeRadius {
                    pulley: i,
                    radius: p.radius,
                });
            }
            if p.side != 1.0 && p.side != -1.0 {
                return Err(CableError::InvalidSide {
                    pulley: i,
                    side: p.side,
                });
            }
        }
        // Scaled by a reciprocal: one division instead of three.
        Ok(normal * (1.0 / nn))
    }

    /// The inputs that passed [`Problem::check_inputs`] (`nhat` its unit normal) in plane
    /// coordinates through the start anchor. Every coordinate is at most MAX_COORD in magnitude,
    /// so the projections and their squared distances stay finite.
    #[inline]
    fn project(start: &V3, end: &V3, pulleys: &[RoutePulley], nhat: &V3) -> Problem {
        let (e1, e2) = plane_basis(nhat);
        let origin = *start;
        let to2 = |p: &V3| {
            let q = p - origin;
            V2::new(q.dot(&e1), q.dot(&e2))
        };
        let mut problem = Problem {
            origin,
            e1,
            e2,
            start: V2::zeros(),
            end: to2(end),
            circles: [Circle::point(V2::zeros()); MAX_PULLEYS],
            n: pulleys.len(),
            always_mask: 0,
            out_of_plane: (end - origin).dot(nhat).abs(),
        };
        for (i, p) in pulleys.iter().enumerate() {
            problem.out_of_plane = problem
                .out_of_plane
                .max((p.centre - origin).dot(nhat).abs());
            problem.circles[i] = Circle::new(to2(&p.centre), p.radius, p.side);
            if p.always {
                problem.always_mask |= 1 << i;
            }
        }
        problem
    }

    /// The checks of the projected geometry: no anchor inside a pulley, no two pulleys overlapping.
    #[inline]
    fn check_geometry(&self) -> Result<(), CableError> {
        let circles = &self.circles[..self.n];
        for (i, ci) in circles.iter().enumerate() {
            // Distances are compared squared: |x| < r' ⟺ |x|² < r'² for r' > 0 (never for r' ≤ 0).
            let inner = ci.r - GEOM_TOL;
            if inner > 0.0 {
                if (self.start - ci.c).norm_squared() < inner * inner {
                    return Err(CableError::AnchorInsidePulley {
                        anchor: Anchor::Start,
                        pulley: i,
                    });
                }
                if (self.end - ci.c).norm_squared() < inner * inner {
                    return Err(CableError::AnchorInsidePulley {
                        anchor: Anchor::End,
                        pulley: i,
                    });
                }
            }
            for (j, cj) in circles.iter().enumerate().skip(i + 1) {
                let dist2 = (cj.c - ci.c).norm_squared();
                let reach = ci.r + cj.r - GEOM_TOL;
                if dist2 <= GEOM_TOL * GEOM_TOL || (reach > 0.0 && dist2 < reach * reach) {
                    return Err(CableError::PulleysOverlap {
                        first: i,
                        second: j,
                    });
                }
            }
        }
        Ok(())
    }

    fn optional_mask(&self) -> u8 {
        (((1u16 << self.n) - 1) as u8) & !self.always_mask
    }

    fn to3(&self, q: &V2) -> V3 {
        self.origin + self.e1 * q.x + self.e2 * q.y
    }

    fn dir3(&self, d: &V2) -> V3 {
        self.e1 * d.x + self.e2 * d.y
    }

    /// Builds the path that wraps exactly the pulleys in `mask` and checks the contact conditions.
    fn evaluate(&self, mask: u8, cand: &mut Candidate) {
        cand.mask = mask;
        cand.nw = 0;
        for i in 0..self.n {
            if mask & (1 << i) != 0 {
                cand.wrapped[cand.nw] = i;
                cand.nw += 1;
            }
        }
        let anchor_end = Circle::point(self.end);

        // The spans node to node (start, the wrapped pulleys, end), and each wrapped pulley's wrap
        // angle from the spans either side of it as soon as both are known.
        let mut violations = 0u32;
        let mut violation = 0.0f64;
        let mut length = 0.0f64;
        cand.wrap = [0.0; MAX_PULLEYS];
        cand.clearance = [0.0; MAX_PULLEYS];
        let mut from = Circle::point(self.start);
        for j in 0..=cand.nw {
            let to = if j < cand.nw {
                self.circles[cand.wrapped[j]]
            } else {
                anchor_end
            };
            let span = Span::tangent(&from, &to);
            if !span.exists {
                violations += 1;
                violation += 1.0;
            }
            length += span.len;
            cand.spans[j] = span;
            if j > 0 {
                // `from` is the wrapped pulley between span j − 1 and span j.
                let i = cand.wrapped[j - 1];
                let din = cand.spans[j - 1].d;
                let always = self.always_mask & (1 << i) != 0;
                // Threaded pulley: branch (−π/2, 3π/2] keeps large wraps (cable reversal) continuous.
                let wrap = planar::wrap_angle(from.s, &din, &span.d, always);
                if !always && wrap < -WRAP_TOL {
                    violations += 1;
                    violation += -wrap;
                }
                cand.wrap[i] = wrap;
                length += from.r * wrap;
            }
            from = to;
        }

        let mut span_idx = 0usize;
        for i in 0..self.n {
            if mask & (1 << i) != 0 {
                span_idx += 1;
                continue;
            }
            let span = &cand.spans[span_idx];
            let c = &self.circles[i];
            let (sigma, closest) = clearance_sigma(span, c);
            cand.passing[i] = span_idx;
            cand.closest[i] = closest;
            cand.clearance[i] = sigma - c.r;
            if sigma - c.r < -CLEARANCE_TOL {
                violations += 1;
                violation += (c.r - sigma) / (span.len + c.r + GEOM_TOL);
            }
        }
        cand.length = length;
        cand.violations = violations;
        cand.violation = violation;
    }

    fn write_output(&self, cand: &Candidate, out: &mut CablePath) {
        let nw = cand.nw;
        out.length = cand.length;
        out.points[0] = self.to3(&self.start);
        for m in 0..nw {
            out.points[1 + 2 * m] = self.to3(&cand.spans[m].b);
            out.points[2 + 2 * m] = self.to3(&cand.spans[m + 1].a);
        }
        out.points[1 + 2 * nw] = self.to3(&self.end);
        out.n_points = 2 + 2 * nw;
        out.points[out.n_points..].fill(V3::zeros());

        let mut m = 0usize;
        for i in 0..self.n {
            out.pulleys[i] = if cand.mask & (1 << i) != 0 {
                // The tangent points are the path points just written (entry 1 + 2m, exit 2 + 2m).
                let (sin, sout) = (&cand.spans[m], &cand.spans[m + 1]);
                let contact = PulleyWrap {
                    in_contact: true,
                    wrap_angle: cand.wrap[i],
                    entry: out.points[1 + 2 * m],
                    exit: out.points[2 + 2 * m],
                    u_in: self.dir3(&sin.d),
                    u_out: self.dir3(&sout.d),
                    clearance: 0.0,
                };
                m += 1;
                contact
            } else {
                let p = self.to3(&cand.closest[i]);
                let u = self.dir3(&cand.spans[cand.passing[i]].d);
                PulleyWrap {
                    in_contact: false,
                    wrap_angle: 0.0,
                    entry: p,
                    exit: p,
                    u_in: u,
                    u_out: u,
                    clearance: cand.clearance[i],
                }
            };
        }
        out.pulleys[self.n..].fill(PulleyWrap::ZERO);
        out.contact_set = ContactSet(cand.mask);
        out.u_start = self.dir3(&cand.spans[0].d);
        out.u_end = -self.dir3(&cand.spans[nw].d);
        out.consistent = cand.is_valid();
        out.out_of_plane = self.out_of_plane;
    }
}

/// An orthonormal basis (e1, e2) of the plane with unit normal `n`, e1 × e2 = n, without a square
/// root or a branch on the axes (Duff et al., "Building an orthonormal basis, revisited", 2017):
/// with s = sign(n_z), a = −1/(s + n_z) and b = n_x n_y a, e1 = (1 + s n_x² a, s b, −s n_x) and
/// e2 = (b, s + n_y² a, −n_y).
#[inline]
fn plane_basis(n: &V3) -> (V3, V3) {
    let s = 1.0f64.copysign(n.z);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    (
        V3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x),
        V3::new(b, s + n.y * n.y * a, -n.y),
    )
}

/// Whether all components are finite and at most [`MAX_COORD`] in magnitude (a NaN or an infinity
/// fails the comparison).
#[inline]
fn is_finite3(v: &V3) -> bool {
    (v.x.abs() <= MAX_COORD) & (v.y.abs() <= MAX_COORD) & (v.z.abs() <= MAX_COORD)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;
    use lsms_control::planar::{cross, perp};
    use parry3d_f64::math::Vector as ParryVector;
    use parry3d_f64::query::PointQueryWithLocation;
    use parry3d_f64::shape::{Segment, SegmentPointLocation};

    /// The project's generator with the two draws these tests use.
    struct Rng(crate::rng::Rng);

    impl Rng {
        fn new(seed: u64) -> Self {
            Rng(crate::rng::Rng::new(seed))
        }
        fn next_u64(&mut self) -> u64 {
            self.0.next_u64()
        }
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.0.uniform()
        }
        fn sign(&mut self) -> f64 {
            if self.next_u64() & 1 == 0 {
                1.0
            } else {
                -1.0
            }
        }
    }

    /// A test frame mapping plane coordinates (x, y) to 3D: origin + x·a + y·b, normal a × b.
    struct Frame {
        origin: V3,
        a: V3,
        b: V3,
    }

    impl Frame {
        fn random(rng: &mut Rng) -> Frame {
            let n = V3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            )
            .normalize();
            let t = V3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            );
            let a = (t - n * t.dot(&n)).normalize();
            let b = n.cross(&a);
            let origin = V3::new(
                rng.uniform(-5.0, 5.0),
                rng.uniform(-5.0, 5.0),
                rng.uniform(-5.0, 5.0),
            );
            Frame { origin, a, b }
        }
        fn p(&self, x: f64, y: f64) -> V3 {
            self.origin + self.a * x + self.b * y
        }
        fn normal(&self) -> V3 {
            self.a.cross(&self.b)
        }
        fn local(&self, p: &V3) -> V2 {
            let q = p - self.origin;
            V2::new(q.dot(&self.a), q.dot(&self.b))
        }
    }

    fn solve(
        start: &V3,
        end: &V3,
        pulleys: &[RoutePulley],
        n: &V3,
        warm: Option<&ContactSet>,
    ) -> CablePath {
        let mut out = CablePath::default();
        solve_path(start, end, pulleys, n, warm, &mut out).expect("valid input");
        out
    }

    fn assert_finite(path: &CablePath) {
        assert!(path.length.is_finite());
        for p in path.points() {
            assert!(is_finite3(p));
        }
        for c in path.pulleys() {
            assert!(c.wrap_angle.is_finite() && c.clearance.is_finite());
            for v in [c.entry, c.exit, c.u_in, c.u_out] {
                assert!(is_finite3(&v));
            }
        }
        assert!(is_finite3(&path.u_start) && is_finite3(&path.u_end));
    }

    /// Sum of the forces on all bodies touched by the cable for tension `t`.
    fn net_force(path: &CablePath, t: f64) -> V3 {
        let mut f = path.start_force(t) + path.end_force(t);
        for i in 0..path.n_pulleys {
            f += path.pulley_force(i, t);
        }
        f
    }

    /// Independent σ: parry projection of the centre onto the segment p→q plus own side test.
    fn sigma_independent(p: &V3, q: &V3, pulley: &RoutePulley, n: &V3) -> f64 {
        let seg = Segment::new(
            ParryVector::new(p.x, p.y, p.z),
            ParryVector::new(q.x, q.y, q.z),
        );
        let c = ParryVector::new(pulley.centre.x, pulley.centre.y, pulley.centre.z);
        let (proj, loc) = seg.project_local_point_and_get_location(c, true);
        let closest = V3::new(proj.point.x, proj.point.y, proj.point.z);
        match loc {
            SegmentPointLocation::OnEdge(_) => {
                let d = (q - p).normalize();
                pulley.side * d.cross(&(pulley.centre - p)).dot(&n.normalize())
            }
            SegmentPointLocation::OnVertex(_) => (pulley.centre - closest).norm(),
        }
    }

    /// The solver's clearance before the planar kernel: parry's projection of the centre onto the
    /// span (z = 0), σ the signed distance inside, the distance to the nearest end outside.
    fn clearance_sigma_parry(span: &Span, c: &Circle) -> (f64, V2) {
        let seg = Segment::new(
            ParryVector::new(span.a.x, span.a.y, 0.0),
            ParryVector::new(span.b.x, span.b.y, 0.0),
        );
        let (proj, loc) =
            seg.project_local_point_and_get_location(ParryVector::new(c.c.x, c.c.y, 0.0), true);
        let closest = V2::new(proj.point.x, proj.point.y);
        let sigma = match loc {
            SegmentPointLocation::OnEdge(_) => c.s * cross(&span.d, &(c.c - span.a)),
            SegmentPointLocation::OnVertex(_) => (c.c - closest).norm(),
        };
        (sigma, closest)
    }

    /// The kernel's clearance is parry's segment projection bit for bit (σ and closest point), on
    /// random spans and centres, centres near the ends (where the region changes) and zero spans.
    #[test]
    fn kernel_clearance_is_parry_projection_bit_for_bit() {
        let mut rng = Rng::new(0x5EED_C1EA);
        let bits = |(s, p): (f64, V2)| (s.to_bits(), p.x.to_bits(), p.y.to_bits());
        for k in 0..200_000 {
            let circle = |rng: &mut Rng, scale: f64| {
                Circle::new(
                    V2::new(rng.uniform(-scale, scale), rng.uniform(-scale, scale)),
                    rng.uniform(0.0, 0.1 * scale),
                    rng.sign(),
                )
            };
            let scale = [1.0, 1e-6, 1e3][k % 3];
            let (a, b) = (circle(&mut rng, scale), circle(&mut rng, scale));
            let span = if k % 97 == 0 {
                Span::tangent(&a, &a)
            } else {
                Span::tangent(&a, &b)
            };
            let mut c = circle(&mut rng, scale);
            if k % 5 == 1 {
                // Just beside an end, across the line of the end's Voronoi boundary.
                let end = if k % 2 == 0 { span.a } else { span.b };
                c.c = end + perp(&span.d) * rng.uniform(-scale, scale) + span.d * (1e-16 * scale);
            }
            assert_eq!(
                bits(clearance_sigma(&span, &c)),
                bits(clearance_sigma_parry(&span, &c)),
                "{span:?} {c:?}"
            );
        }
    }

    /// Path points immediately before and after pulley `k` (start/end or neighbouring tangent points).
    fn passing_span(path: &CablePath, k: usize) -> (V3, V3) {
        let mut prev = path.points[0];
        let mut next = path.points[path.n_points - 1];
        for (i, c) in path.pulleys().iter().enumerate() {
            if c.in_contact && i < k {
                prev = c.exit;
            }
        }
        for (i, c) in path.pulleys().iter().enumerate().rev() {
            if c.in_contact && i > k {
                next = c.entry;
            }
        }
        (prev, next)
    }

    /// Checks all geometric invariants of a solved path; returns the max force-balance residual.
    fn check_invariants(path: &CablePath, pulleys: &[RoutePulley], n: &V3) {
        assert_finite(path);
        assert!(path.consistent, "no consistent contact set: {path:?}");
        // Force balance for a few tensions.
        for t in [1.0, 1234.5, 0.01] {
            let f = net_force(path, t);
            assert!(
                f.norm() <= 1e-9 * t.max(1.0),
                "force residual {} at T={t}",
                f.norm()
            );
        }
        // Length = polyline + arcs.
        let mut poly = 0.0;
        for w in path.points().windows(2) {
            poly += (w[1] - w[0]).norm();
        }
        let mut arcs = 0.0;
        for (i, c) in path.pulleys().iter().enumerate() {
            if c.in_contact {
                arcs += pulleys[i].radius * c.wrap_angle;
            }
        }
        // Polyline includes the chords across arcs; replace them by the arcs.
        let mut chords = 0.0;
        for c in path.pulleys() {
            if c.in_contact {
                chords += (c.exit - c.entry).norm();
            }
        }
        assert!(
            (path.length - (poly - chords + arcs)).abs() < 1e-9,
            "length bookkeeping"
        );
        for (k, (c, p)) in path.pulleys().iter().zip(pulleys).enumerate() {
            if c.in_contact {
                if !p.always {
                    assert!(c.wrap_angle >= -WRAP_TOL, "negative wrap {}", c.wrap_angle);
                }
                // Tangent points on the circle, span directions tangent to it, on the right side.
                for (pt, u) in [(c.entry, c.u_in), (c.exit, c.u_out)] {
                    let rad = pt - p.centre;
                    assert!((rad.norm() - p.radius).abs() < 1e-9);
                    assert!((u.norm() - 1.0).abs() < 1e-12);
                    assert!(rad.dot(&u).abs() < 1e-9);
                    let left = u.cross(&(p.centre - pt)).dot(&n.normalize());
                    assert!((left - p.side * p.radius).abs() < 1e-9);
                }
            } else {
                assert_eq!(c.wrap_angle, 0.0);
                assert_eq!(c.force(10.0), V3::zeros());
                let (a, b) = passing_span(path, k);
                let sigma = sigma_independent(&a, &b, p, n);
                assert!(
                    sigma >= p.radius - 1e-9,
                    "unwrapped pulley {k} cut: σ={sigma} r={}",
                    p.radius
                );
                assert!((sigma - p.radius - c.clearance).abs() < 1e-9);
            }
        }
        // Span directions agree with the path points where the span has length.
        let mut dirs = [V3::zeros(); MAX_PULLEYS + 1];
        dirs[0] = path.u_start;
        let mut m = 1;
        for c in path.pulleys() {
            if c.in_contact {
                assert_eq!(c.u_in, dirs[m - 1]);
                dirs[m] = c.u_out;
                m += 1;
            }
        }
        assert_eq!(-path.u_end, dirs[m - 1]);
        for (j, dir) in dirs.iter().enumerate().take(m) {
            let (p, q) = (path.points[2 * j], path.points[2 * j + 1]);
            if (q - p).norm() > 1e-9 {
                assert!(((q - p).normalize() - dir).norm() < 1e-7);
            }
        }
    }

    // ---------- 1. point pulleys ----------

    #[test]
    fn point_pulley_contact_is_wrong_side_of_line() {
        let mut rng = Rng::new(1);
        for _ in 0..200 {
            let fr = Frame::random(&mut rng);
            let n = fr.normal();
            let s2 = V2::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
            let e2 = V2::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
            if (e2 - s2).norm() < 0.5 {
                continue;
            }
            // Centre projecting inside the span, offset either way.
            let t = rng.uniform(0.05, 0.95);
            let dir = (e2 - s2).normalize();
            let off = rng.uniform(-1.0, 1.0);
            let c2 = s2 + (e2 - s2) * t + perp(&dir) * off;
            let side = rng.sign();
            let (s, e, c) = (fr.p(s2.x, s2.y), fr.p(e2.x, e2.y), fr.p(c2.x, c2.y));
            let pulley = [RoutePulley::new(c, 0.0, side, false)];
            let path = solve(&s, &e, &pulley, &n, None);
            check_invariants(&path, &pulley, &n);
            // Centre is on the wrong side iff side·cross(e−s, c−s)·n < 0, i.e. side·off < 0.
            let wrong = side * (e - s).cross(&(c - s)).dot(&n) < 0.0;
            assert_eq!(path.pulleys[0].in_contact, wrong);
            let expect = if wrong {
                (s - c).norm() + (c - e).norm()
            } else {
                (s - e).norm()
            };
            assert!((path.length - expect).abs() < 1e-12 * expect.max(1.0));
        }
    }

    #[test]
    fn point_pulley_length_continuous_across_line() {
        let fr = Frame::random(&mut Rng::new(7));
        let n = fr.normal();
        let (s, e) = (fr.p(0.0, 0.0), fr.p(3.0, 1.0));
        let dir = V2::new(3.0, 1.0).normalize();
        let mid = V2::new(1.2, 0.4);
        let at = |off: f64| {
            let c = mid + perp(&dir) * off;
            solve(
                &s,
                &e,
                &[RoutePulley::new(fr.p(c.x, c.y), 0.0, 1.0, false)],
                &n,
                None,
            )
        };
        // Bisect the switch between off = −0.1 (contact) and +0.1 (clear).
        let (mut lo, mut hi) = (-0.1, 0.1);
        assert!(at(lo).pulleys[0].in_contact && !at(hi).pulleys[0].in_contact);
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if m == lo || m == hi {
                break;
            }
            if at(m).pulleys[0].in_contact {
                lo = m;
            } else {
                hi = m;
            }
        }
        assert!(
            lo.abs() < 1e-9 && hi.abs() < 1e-9,
            "switch at the line: {lo} {hi}"
        );
        assert!((at(lo).length - at(hi).length).abs() < 1e-12);
        // And the length near the line approaches |s − e| from both sides.
        for off in [-1e-6, -1e-9, 1e-9, 1e-6] {
            assert!((at(off).length - (s - e).norm()).abs() < 1e-11);
        }
    }

    // ---------- 2. finite radius ----------

    /// Andrew monotone chain: lower (`lower = true`) or upper hull of 2D points, ordered by x.
    fn hull_chain(pts: &mut [V2], lower: bool) -> Vec<V2> {
        pts.sort_by(|a, b| {
            a.x.partial_cmp(&b.x)
                .unwrap()
                .then(a.y.partial_cmp(&b.y).unwrap())
        });
        let sgn = if lower { 1.0 } else { -1.0 };
        let mut h: Vec<V2> = Vec::new();
        for p in pts.iter() {
            while h.len() >= 2
                && sgn * cross(&(h[h.len() - 1] - h[h.len() - 2]), &(p - h[h.len() - 2])) <= 0.0
            {
                h.pop();
            }
            h.push(*p);
        }
        h
    }

    /// Brute force: taut path from s=(0,0) to e=(L,0) past a disc as the convex-hull chain on the cable side.
    fn brute_force_length(len: f64, centre: V2, r: f64, side: f64) -> f64 {
        const N: usize = 200_000;
        let mut pts = Vec::with_capacity(N + 2);
        pts.push(V2::new(0.0, 0.0));
        pts.push(V2::new(len, 0.0));
        for k in 0..N {
            let a = 2.0 * PI * k as f64 / N as f64;
            pts.push(centre + V2::new(a.cos(), a.sin()) * r);
        }
        // side +1: centre on the left (+y) of the cable, so the cable is the lower chain.
        let chain = hull_chain(&mut pts, side > 0.0);
        chain.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    #[test]
    fn finite_pulley_sweep_switches_at_sigma_equals_r() {
        let r = 0.3;
        let len = 4.0;
        let mut rng = Rng::new(11);
        for side in [1.0, -1.0] {
            let fr = Frame::random(&mut rng);
            let n = fr.normal();
            let (s, e) = (fr.p(0.0, 0.0), fr.p(len, 0.0));
            let at = |sigma: f64| {
                // σ = side·y for a centre at (x, y).
                let c = V2::new(1.7, side * sigma);
                let p = [RoutePulley::new(fr.p(c.x, c.y), r, side, false)];
                (solve(&s, &e, &p, &n, None), p)
            };
            let mut prev_len = f64::INFINITY;
            let steps = 1000;
            for k in 0..=steps {
                let sigma = -1.0 + 2.0 * k as f64 / steps as f64;
                let (path, p) = at(sigma);
                check_invariants(&path, &p, &n);
                if (sigma - r).abs() > 1e-9 {
                    assert_eq!(path.pulleys[0].in_contact, sigma < r, "σ={sigma}");
                }
                // Moving the pulley away from the cable side never lengthens the cable.
                assert!(
                    path.length <= prev_len + 1e-12,
                    "length not monotone at σ={sigma}"
                );
                prev_len = path.length;
                if k % 50 == 0 {
                    let c = fr.local(&p[0].centre);
                    let brute = brute_force_length(len, c, r, side);
                    assert!(
                        (path.length - brute).abs() < 1e-6,
                        "σ={sigma}: {} vs brute {brute}",
                        path.length
                    );
                }
            }
            // Bisect the switch: it must sit at σ = r and the length must be continuous there.
            let (mut lo, mut hi) = (r - 0.01, r + 0.01);
            assert!(at(lo).0.pulleys[0].in_contact && !at(hi).0.pulleys[0].in_contact);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if m == lo || m == hi {
                    break;
                }
                if at(m).0.pulleys[0].in_contact {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            assert!(
                (lo - r).abs() < 1e-9 && (hi - r).abs() < 1e-9,
                "switch at {lo}..{hi}"
            );
            assert!((at(lo).0.length - at(hi).0.length).abs() < 1e-9);
            assert!((at(hi).0.length - len).abs() < 1e-9);
        }
    }

    #[test]
    fn finite_pulley_matches_analytic_tangent_formula() {
        // ℓ = √(d₁² − r²) + √(d₂² − r²) + r·θ with θ from the angles of the two tangent
        // points around the centre (a derivation independent of the span construction).
        let mut rng = Rng::new(5);
        let n = V3::z();
        for _ in 0..300 {
            let r = rng.uniform(0.01, 0.5);
            let s = V3::new(0.0, 0.0, 0.0);
            let e = V3::new(rng.uniform(2.0, 5.0), rng.uniform(-1.0, 1.0), 0.0);
            let side = rng.sign();
            let c = V3::new(rng.uniform(0.7, 1.3), rng.uniform(-1.5, 1.5), 0.0);
            if (c - s).norm() < r + 0.05 || (c - e).norm() < r + 0.05 {
                continue;
            }
            let p = [RoutePulley::new(c, r, side, false)];
            let path = solve(&s, &e, &p, &n, None);
            check_invariants(&path, &p, &n);
            if !path.pulleys[0].in_contact || path.pulleys[0].wrap_angle < 1e-6 {
                continue;
            }
            let (d1, d2) = ((c - s).norm(), (c - e).norm());
            // Tangent point angle: the direction from c toward s rotated by ±acos(r/d).
            let ang = |v: V3| v.y.atan2(v.x);
            let phi_in = ang(s - c) + side * (r / d1).acos();
            let phi_out = ang(e - c) - side * (r / d2).acos();
            let theta = (side * (phi_out - phi_in)).rem_euclid(2.0 * PI);
            let expect = (d1 * d1 - r * r).sqrt() + (d2 * d2 - r * r).sqrt() + r * theta;
            assert!(
                (path.length - expect).abs() < 1e-9,
                "{} vs {expect}",
                path.length
            );
            assert!((path.pulleys[0].wrap_angle - theta).abs() < 1e-9);
        }
    }

    // ---------- 3. cable-B-like routing: F (always) → H, I (optional) ----------

    /// Random crane-like configuration: spool B, F always, H and I optional, end J.
    ///
    /// F sits at a strut tip with its side chosen so that the straight route B → F → J bends
    /// around it (positive wrap, as the threading guarantees on the crane); H and I lie near
    /// the span F → J, in routing order along it, with random offsets, radii and sides, so
    /// every combination of H/I contact occurs.
    fn cable_b_config(rng: &mut Rng) -> Option<(V3, V3, [RoutePulley; 3], V3)> {
        let fr = Frame::random(rng);
        let n = fr.normal();
        let b = V2::new(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3));
        let f = V2::new(rng.uniform(1.5, 3.0), rng.uniform(1.5, 3.0));
        let j = V2::new(rng.uniform(5.0, 7.0), rng.uniform(-1.5, 1.5));
        let along = (j - f).normalize();
        let near_span = |t: f64, off: f64| f + (j - f) * t + perp(&along) * off;
        let h = near_span(rng.uniform(0.2, 0.45), rng.uniform(-0.6, 0.6));
        let i = near_span(rng.uniform(0.55, 0.8), rng.uniform(-0.6, 0.6));
        let f_side = cross(&(f - b), &(j - f)).signum();
        let pulleys = [
            RoutePulley::new(fr.p(f.x, f.y), rng.uniform(0.0, 0.3), f_side, true),
            RoutePulley::new(fr.p(h.x, h.y), rng.uniform(0.0, 0.3), rng.sign(), false),
            RoutePulley::new(fr.p(i.x, i.y), rng.uniform(0.0, 0.3), rng.sign(), false),
        ];
        let (s, e) = (fr.p(b.x, b.y), fr.p(j.x, j.y));
        let mut out = CablePath::default();
        solve_path(&s, &e, &pulleys, &n, None, &mut out).ok()?;
        Some((s, e, pulleys, n))
    }

    #[test]
    fn cable_b_random_force_balance_and_contact_conditions() {
        let mut rng = Rng::new(42);
        let mut seen = [0usize; 1 << MAX_PULLEYS];
        let mut tested = 0;
        while tested < 2000 {
            let Some((s, e, pulleys, n)) = cable_b_config(&mut rng) else {
                continue;
            };
            tested += 1;
            let cold = solve(&s, &e, &pulleys, &n, None);
            check_invariants(&cold, &pulleys, &n);
            assert!(cold.pulleys[0].in_contact, "always pulley must be wrapped");
            seen[cold.contact_set.bits() as usize] += 1;
            // Warm-started from every possible previous set: identical result.
            for bits in 0..8u8 {
                let warm = ContactSet::from_bits(bits);
                let w = solve(&s, &e, &pulleys, &n, Some(&warm));
                assert_eq!(w.contact_set, cold.contact_set, "warm {bits:03b}");
                assert!((w.length - cold.length).abs() <= 1e-12 * cold.length);
                for k in 0..3 {
                    assert_eq!(w.pulleys[k], cold.pulleys[k]);
                }
            }
            // A valid warm start is accepted after one evaluation.
            let w = solve(&s, &e, &pulleys, &n, Some(&cold.contact_set));
            assert_eq!(w.candidates_evaluated, 1);
        }
        // The random family exercises every combination of H and I contact.
        for bits in [0b001usize, 0b011, 0b101, 0b111] {
            assert!(
                seen[bits] > 20,
                "contact set {bits:03b} seen {} times",
                seen[bits]
            );
        }
    }

    #[test]
    fn contact_set_is_unique_for_cable_b() {
        // Exactly one contact set satisfies both conditions, so the warm start cannot bias the answer.
        let mut rng = Rng::new(99);
        let mut tested = 0;
        while tested < 2000 {
            let Some((s, e, pulleys, n)) = cable_b_config(&mut rng) else {
                continue;
            };
            tested += 1;
            let nhat = Problem::check_inputs(&s, &e, &pulleys, &n).unwrap();
            let problem = Problem::project(&s, &e, &pulleys, &nhat);
            problem.check_geometry().unwrap();
            let mut cand = Candidate::empty();
            let valid = (0..4u8)
                .filter(|opt| {
                    problem.evaluate((opt << 1) | 1, &mut cand);
                    cand.is_valid()
                })
                .count();
            assert_eq!(valid, 1);
        }
    }

    #[test]
    fn forces_are_minus_tension_times_length_gradient() {
        // Virtual work: F_body = −T ∂ℓ/∂x_body for every anchor and pulley (finite differences in the plane).
        let mut rng = Rng::new(3);
        let h = 1e-6;
        let mut tested = 0;
        while tested < 300 {
            let Some((s, e, pulleys, n)) = cable_b_config(&mut rng) else {
                continue;
            };
            let path = solve(&s, &e, &pulleys, &n, None);
            // Stay away from contact switches, where ℓ is not differentiable at second order.
            let near_switch = path.pulleys().iter().zip(&pulleys).any(|(c, p)| {
                (c.in_contact && !p.always && c.wrap_angle < 1e-3)
                    || (!c.in_contact && c.clearance < 1e-3)
            });
            if near_switch {
                continue;
            }
            tested += 1;
            let nn = n.normalize();
            let e1 = nn
                .cross(&if nn.x.abs() < 0.9 { V3::x() } else { V3::y() })
                .normalize();
            let e2 = nn.cross(&e1);
            let len_with = |body: usize, dx: V3| {
                let (mut s2, mut e2_, mut p2) = (s, e, pulleys);
                match body {
                    0 => s2 += dx,
                    4 => e2_ += dx,
                    k => p2[k - 1].centre += dx,
                }
                solve(&s2, &e2_, &p2, &n, Some(&path.contact_set)).length
            };
            for body in 0..5 {
                let force = match body {
                    0 => path.start_force(1.0),
                    4 => path.end_force(1.0),
                    k => path.pulley_force(k - 1, 1.0),
                };
                for dir in [e1, e2] {
                    let grad = (len_with(body, dir * h) - len_with(body, -dir * h)) / (2.0 * h);
                    assert!(
                        (grad + force.dot(&dir)).abs() < 1e-6,
                        "body {body}: ∂ℓ={grad} F·d={}",
                        force.dot(&dir)
                    );
                }
            }
        }
    }

    #[test]
    fn warm_started_trajectory_is_continuous() {
        // Move every body smoothly; the warm-started route must track the cold solution
        // and the length must change by at most O(step) per step.
        let mut rng = Rng::new(8);
        let Some((s0, e0, p0, n)) = cable_b_config(&mut rng) else {
            panic!("config")
        };
        let mut route = CableRoute::new(&p0, n).unwrap();
        let mut out = CablePath::default();
        let steps = 20_000;
        let mut prev_len: Option<f64> = None;
        let mut switches = 0;
        let mut prev_set = None;
        for k in 0..=steps {
            let t = k as f64 / steps as f64 * 2.0 * PI;
            let wobble = |a: f64, b: f64| V3::new((t * a).sin(), (t * b).cos(), 0.0) * 0.8;
            let proj = |v: V3| v - n.normalize() * v.dot(&n.normalize());
            let s = s0;
            let e = e0 + proj(wobble(1.0, 2.0));
            for (i, p) in route.pulleys_mut().iter_mut().enumerate() {
                p.centre = p0[i].centre + proj(wobble(1.0 + i as f64, 3.0 - i as f64)) * 0.5;
            }
            if route.evaluate(&s, &e, &mut out).is_err() {
                route.reset_contacts();
                prev_len = None;
                continue;
            }
            let cold = solve(&s, &e, route.pulleys(), &n, None);
            assert_eq!(out.contact_set, cold.contact_set);
            assert!((out.length - cold.length).abs() < 1e-12 * cold.length);
            check_invariants(&out, route.pulleys(), &n);
            if let Some(l) = prev_len {
                assert!(
                    (out.length - l).abs() < 1e-2,
                    "jump {} at step {k}",
                    out.length - l
                );
            }
            if prev_set.is_some_and(|p| p != out.contact_set) {
                switches += 1;
            }
            prev_set = Some(out.contact_set);
            prev_len = Some(out.length);
        }
        assert!(switches > 0, "trajectory should cross contact switches");
    }

    // ---------- 4. radius → 0 ----------

    #[test]
    fn finite_radius_converges_to_point_pulley() {
        let mut rng = Rng::new(21);
        let mut tested = 0;
        while tested < 100 {
            let Some((s, e, mut pulleys, n)) = cable_b_config(&mut rng) else {
                continue;
            };
            for p in pulleys.iter_mut() {
                p.radius = 0.0;
            }
            let point = solve(&s, &e, &pulleys, &n, None);
            // Skip configurations where an optional point pulley is nearly straight or nearly
            // clear (its contact would be undecided at small r).
            let ok = point.pulleys().iter().zip(&pulleys).all(|(c, p)| {
                if c.in_contact {
                    p.always || c.wrap_angle > 0.05
                } else {
                    c.clearance > 0.05
                }
            });
            if !ok {
                continue;
            }
            tested += 1;
            // The cable goes around the outside of each pulley: ℓ(r) − ℓ(0) = r Σ θ + O(r²),
            // θ the point-pulley wrap angles (tangent spans shift by O(r) but change length by O(r²)).
            let slope: f64 = point
                .pulleys()
                .iter()
                .filter(|c| c.in_contact)
                .map(|c| c.wrap_angle)
                .sum();
            for r in [1e-3, 1e-4, 1e-5, 1e-6] {
                let mut pr = pulleys;
                for p in pr.iter_mut() {
                    p.radius = r;
                }
                let fin = solve(&s, &e, &pr, &n, None);
                assert_eq!(fin.contact_set, point.contact_set);
                let diff = fin.length - point.length;
                assert!(
                    diff.abs() <= 10.0 * r,
                    "difference {diff} not O(r) at r={r}"
                );
                assert!(
                    (diff / r - slope).abs() < 100.0 * r + 1e-6,
                    "r={r}: {} vs {slope}",
                    diff / r
                );
            }
        }
    }

    // ---------- 5. bad input ----------

    #[test]
    fn bad_input_gives_errors_and_leaves_output_untouched() {
        let n = V3::z();
        let s = V3::new(0.0, 0.0, 0.0);
        let e = V3::new(4.0, 0.0, 0.0);
        let good = RoutePulley::new(V3::new(2.0, 0.1, 0.0), 0.3, 1.0, false);
        let mut out = CablePath::default();
        solve_path(&s, &e, &[good], &n, None, &mut out).unwrap();
        let before = out;
        let nan = f64::NAN;
        let inf = f64::INFINITY;
        let cases: Vec<(V3, V3, Vec<RoutePulley>, V3, CableError)> = vec![
            (
                V3::new(nan, 0.0, 0.0),
                e,
                vec![good],
                n,
                CableError::NonFinite(CableInput::Start),
            ),
            (
                s,
                V3::new(0.0, inf, 0.0),
                vec![good],
                n,
                CableError::NonFinite(CableInput::End),
            ),
            (
                s,
                e,
                vec![good],
                V3::new(0.0, nan, 1.0),
                CableError::NonFinite(CableInput::Normal),
            ),
            (s, e, vec![good], V3::zeros(), CableError::DegenerateNormal),
            (
                s,
                e,
                vec![
                    good,
                    RoutePulley {
                        centre: V3::new(3.0, nan, 0.0),
                        ..good
                    },
                ],
                n,
                CableError::NonFinite(CableInput::Pulley(1)),
            ),
            (
                s,
                e,
                vec![RoutePulley {
                    radius: inf,
                    ..good
                }],
                n,
                CableError::NonFinite(CableInput::Pulley(0)),
            ),
            (
                s,
                e,
                vec![RoutePulley {
                    radius: -0.1,
                    ..good
                }],
                n,
                CableError::NegativeRadius {
                    pulley: 0,
                    radius: -0.1,
                },
            ),
            (
                s,
                e,
                vec![RoutePulley { side: 0.0, ..good }],
                n,
                CableError::InvalidSide {
                    pulley: 0,
                    side: 0.0,
                },
            ),
            (
                s,
                e,
                vec![good; 5],
                n,
                CableError::TooManyPulleys { count: 5 },
            ),
            (
                V3::new(2.0, 0.2, 0.0),
                e,
                vec![good],
                n,
                CableError::AnchorInsidePulley {
                    anchor: Anchor::Start,
                    pulley: 0,
                },
            ),
            (
                s,
                V3::new(2.1, 0.0, 5.0),
                vec![good],
                n,
                CableError::AnchorInsidePulley {
                    anchor: Anchor::End,
                    pulley: 0,
                },
            ),
            (
                s,
                e,
                vec![
                    good,
                    RoutePulley {
                        centre: V3::new(2.4, 0.1, 0.0),
                        ..good
                    },
                ],
                n,
                CableError::PulleysOverlap {
                    first: 0,
                    second: 1,
                },
            ),
        ];
        for (s, e, p, n, expect) in cases {
            let err = solve_path(&s, &e, &p, &n, None, &mut out).unwrap_err();
            assert_eq!(err, expect);
            assert!(!err.to_string().is_empty());
            assert_eq!(out, before, "output modified on error");
        }
        assert!(CableRoute::new(&[good; 5], n).is_err());
    }

    #[test]
    fn extreme_inputs_never_produce_nan() {
        let mut rng = Rng::new(1234);
        let mut out = CablePath::default();
        let mut solved = 0;
        for _ in 0..20_000 {
            let scale = 10f64.powf(rng.uniform(-60.0, 60.0));
            let mut v = || {
                V3::new(
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(-1.0, 1.0),
                ) * scale
            };
            let (s, e, nrm) = (v(), v(), v());
            let c = [v(), v(), v(), v()];
            let mut pulleys = [RoutePulley::new(V3::zeros(), 0.0, 1.0, false); 4];
            for (k, p) in pulleys.iter_mut().enumerate() {
                *p = RoutePulley::new(
                    c[k],
                    rng.uniform(0.0, 0.3) * scale,
                    rng.sign(),
                    rng.next_u64().is_multiple_of(3),
                );
            }
            let count = (rng.next_u64() % 5) as usize;
            if solve_path(&s, &e, &pulleys[..count], &nrm, None, &mut out).is_ok() {
                solved += 1;
                assert_finite(&out);
                let f = net_force(&out, 1.0);
                assert!(f.norm() < 1e-9);
            }
        }
        assert!(solved > 5_000, "only {solved} random inputs were accepted");
        // Anchors exactly on a pulley rim (zero-length tangent span) are accepted and finite.
        let p = [RoutePulley::new(V3::new(1.0, 0.5, 0.0), 0.5, 1.0, false)];
        solve_path(
            &V3::zeros(),
            &V3::new(1.0, 1.0, 0.0),
            &p,
            &V3::z(),
            None,
            &mut out,
        )
        .unwrap();
        assert_finite(&out);
        check_invariants(&out, &p, &V3::z());
        // Coincident anchors and a point pulley on an anchor are finite too.
        let p = [RoutePulley::new(V3::zeros(), 0.0, 1.0, true)];
        solve_path(&V3::zeros(), &V3::zeros(), &p, &V3::z(), None, &mut out).unwrap();
        assert_finite(&out);
        assert_eq!(out.length, 0.0);
    }

    #[test]
    fn cylinder_constructor_reads_radius() {
        let cyl = Cylinder::new(0.05, 0.2);
        let p = RoutePulley::from_cylinder(V3::new(1.0, 2.0, 3.0), &cyl, -1.0, true);
        assert_eq!(p.radius, 0.2);
        assert_eq!(p.side, -1.0);
        assert!(p.always);
    }
}
