//! A payload on the hook: a point mass hung from K by a sling (short for the end effector K, the
//! declared drop for a hook below K) and, until it is lifted,
//! resting on a pad of the [`Terrain`]. The crane takes its load through physics, not by a step in
//! a mass: when the hook is closed on a resting payload the sling is slack and the pad carries the
//! weight; as K rises the sling stretches, its tension grows while the pad's contact force falls,
//! and the payload lifts off when the pad's force reaches zero. Placing is the same in reverse: the
//! payload touches a pad, the sling goes slack, and the hook opens with no load on it.
//!
//! The sling is a tension-only spring–damper between K and the payload (rigged with the slack K's
//! height leaves when the hook closes, [`super::inject::pick`]), whose pivot damps the payload's swing ([`SWING_DAMPING_RATIO`]); a pad is a horizontal
//! square whose surface pushes up on a payload below it (a penalty spring–damper,
//! [`PAD_STIFFNESS`]) with regularized Coulomb friction. Both dampers engage in proportion to the
//! stretch or depth up to that of the payload's weight (δ/δ_w, δ_w = m g / k), so a force starts
//! from zero when a contact closes instead of jumping by c·δ̇. The payload is
//! advanced by the semi-implicit Euler step of the multibody; the sling's pull on K enters the
//! multibody as a generalized force Q_hook,j = (a_j × (K − o_j)) · F_K (both step paths).
//!
//! This module holds the payload's physics; the twin's data meets it in the hook stage
//! ([`super::stages::hook`]) and in [`super::inject::pick`] and [`super::inject::release`].
//!
//! Nothing here allocates.

use nalgebra::Vector3;

/// Shortest rest length of the sling between K and the payload's lifting point (m) when the end
/// effector is K: the hook closed right on it (`lsms_model::urdf::K_SLING_M`). A crane whose end
/// effector is a hook below K declares its own sling (`<lsms><end_effector point="hook"
/// below_k>`). A hook closed farther above its lifting point (up to [`HOOK_REACH_M`]) rigs the
/// sling with the slack it finds.
pub const SLING_LENGTH_M: f64 = lsms_model::urdf::K_SLING_M;
/// How far (m) beyond the sling's shortest reach, [`SLING_LENGTH_M`] short of its rest length,
/// a payload's lifting point may lie below K for the hook to close on it ([`closing_gaps`]).
pub const HOOK_REACH_M: f64 = 0.05;

/// The gaps (m) from K down to a payload's lifting point at which a hook on a sling of rest length
/// `sling_m` closes on it: from `sling_m` − [`SLING_LENGTH_M`] to that plus [`HOOK_REACH_M`] (for
/// the end effector K, 0 to [`HOOK_REACH_M`]).
pub fn closing_gaps(sling_m: f64) -> std::ops::RangeInclusive<f64> {
    let near = sling_m - SLING_LENGTH_M;
    near..=near + HOOK_REACH_M
}
/// Axial stiffness of the sling (N/m): 35 kg in lunar gravity stretch it by 0.57 mm.
pub const SLING_STIFFNESS: f64 = 1.0e5;
/// Damping ratio of the sling's axial mode with the payload's mass.
pub const SLING_DAMPING_RATIO: f64 = 0.2;
/// Damping ratio of the payload's swing under the hook at its pendulum frequency √(g/L): the
/// hook's pivot friction, as a viscous force on the payload's motion across the sling.
pub const SWING_DAMPING_RATIO: f64 = 0.5;
/// Stiffness of a pad's surface under a payload (N/m).
pub const PAD_STIFFNESS: f64 = 1.0e5;
/// Damping ratio of a pad's contact with the payload's mass.
pub const PAD_DAMPING_RATIO: f64 = 0.7;
/// Coulomb friction coefficient between a payload and a pad.
pub const PAD_FRICTION: f64 = 0.6;
/// Sliding speed (m/s) below which a pad's friction is viscous (the regularization of Coulomb's law).
pub const PAD_STICK_SPEED: f64 = 1.0e-3;
/// Most pads a terrain holds.
pub const MAX_PADS: usize = 16;

/// A horizontal square surface a payload can rest on, in {G} (z down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pad {
    /// Centre of the square (x, y) in {G} (m).
    pub centre: [f64; 2],
    /// Half its side (m), > 0.
    pub half_side: f64,
    /// Height of its surface: z in {G} (m, down positive).
    pub surface_z: f64,
}

impl Pad {
    /// Whether the point (x, y) lies over the pad.
    pub fn covers(&self, x: f64, y: f64) -> bool {
        (x - self.centre[0]).abs() <= self.half_side && (y - self.centre[1]).abs() <= self.half_side
    }
}

/// The pads of the crane's surroundings (a fixed-capacity list: the options stay `Copy`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Terrain {
    pads: [Option<Pad>; MAX_PADS],
}

/// Why a terrain was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TerrainError {
    /// More pads than [`MAX_PADS`].
    #[error("{n} pads: a terrain holds at most {MAX_PADS}")]
    TooMany {
        /// How many were given.
        n: usize,
    },
    /// A pad with a non-finite number or a side that is not positive.
    #[error("pad {index}: centre ({}, {}), half side {}, surface z {} must be finite with a positive side", pad.centre[0], pad.centre[1], pad.half_side, pad.surface_z)]
    BadPad {
        /// Its index.
        index: usize,
        /// The pad.
        pad: Pad,
    },
}

impl Terrain {
    /// A terrain of `pads` (at most [`MAX_PADS`], each finite with a positive side).
    pub fn new(pads: &[Pad]) -> Result<Terrain, TerrainError> {
        if pads.len() > MAX_PADS {
            return Err(TerrainError::TooMany { n: pads.len() });
        }
        let mut t = Terrain::default();
        for (index, pad) in pads.iter().enumerate() {
            let finite = pad.centre.iter().all(|c| c.is_finite()) && pad.surface_z.is_finite();
            if !(finite && pad.half_side > 0.0 && pad.half_side.is_finite()) {
                return Err(TerrainError::BadPad { index, pad: *pad });
            }
            t.pads[index] = Some(*pad);
        }
        Ok(t)
    }

    /// The pads.
    pub fn pads(&self) -> impl Iterator<Item = &Pad> {
        self.pads.iter().flatten()
    }

    /// The highest surface (smallest z) of the pads over (x, y), if any.
    pub fn surface_under(&self, x: f64, y: f64) -> Option<f64> {
        self.pads()
            .filter(|p| p.covers(x, y))
            .map(|p| p.surface_z)
            .fold(None, |a: Option<f64>, z| Some(a.map_or(z, |a| a.min(z))))
    }
}

/// The payload on the hook: its mass, position and velocity in {G}, and the forces on it in the
/// last step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HookedPayload {
    /// Mass (kg), > 0.
    pub kg: f64,
    /// The sling's rest length (m): the crane's (the end effector's sling; [`SLING_LENGTH_M`] for
    /// K), or the gap K had to the lifting point when the hook closed, if longer.
    pub sling_m: f64,
    /// Position of its lifting point in {G} (m).
    pub position: Vector3<f64>,
    /// Velocity (m/s).
    pub velocity: Vector3<f64>,
    /// Sling tension (N), ≥ 0: the hook load.
    pub sling_tension: f64,
    /// Normal force of the pad under it (N), ≥ 0; 0 in the air.
    pub pad_force: f64,
    /// Whether it has left its pad since it was hooked.
    pub lifted: bool,
    /// The rate (kg/s) at which it loses mass while in the air (regolith spilling from a scoop;
    /// 0 for a rigid payload). It never spills below [`MIN_PAYLOAD_KG`].
    pub spill_kg_s: f64,
}

/// The least mass (kg) a spilling payload keeps.
pub const MIN_PAYLOAD_KG: f64 = 0.1;

/// What the hook stage leaves for the multibody: the sling's pull on K and its generalized force.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub(crate) struct HookLoad {
    /// The force of the sling on the forearm at K, in {G} (N).
    pub force_on_k: Vector3<f64>,
    /// Q_hook,j = (a_j × (K − o_j)) · F_K (N m).
    pub generalized: Vector3<f64>,
}

/// Why the hook refused an action.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum HookError {
    /// A payload is already on the hook.
    #[error("the hook already holds {kg} kg")]
    Occupied {
        /// The mass on it (kg).
        kg: f64,
    },
    /// The mass is not positive and finite, or the spill rate not finite and ≥ 0.
    #[error("payload mass {0} kg, spilling {1} kg/s: the mass must be positive and finite, the rate finite and >= 0")]
    BadMass(f64, f64),
    /// No pad under K to take the payload from.
    #[error("no pad under K at ({:.4}, {:.4}) m to pick a payload from", .0[0], .0[1])]
    NoPad([f64; 2]),
    /// The payload to pick lies outside the hook's [`closing_gaps`] below K.
    #[error("the pad's surface is {gap_m:.4} m below K: the hook closes on a payload from {near_m:.4} to {far_m:.4} m below K")]
    OutOfReach {
        /// Surface z minus K's z (m).
        gap_m: f64,
        /// The nearest gap it closes at (m).
        near_m: f64,
        /// The farthest (m).
        far_m: f64,
    },
    /// The hook is empty.
    #[error("the hook holds no payload")]
    Empty,
    /// The crane also carries a fixed payload at K (the options' `payload_kg`).
    #[error("the twin already carries a fixed {0} kg at K: hooked payloads need payload_kg = 0")]
    FixedPayload(f64),
}

/// The payload of `kg`, spilling `spill_kg_s` kg/s in the air, that the hook on a sling of rest
/// length `sling_m` from K at `k` (m, in {G}) closes on: resting on the pad under K, within
/// [`closing_gaps`] below it (1 mm nearer allowed for rounding), at rest on the pad's surface in
/// equilibrium with it, the sling rigged with the slack K's height leaves (at least `sling_m`
/// long); in `gravity` (m/s²) over `terrain`.
pub(crate) fn grip(
    kg: f64,
    spill_kg_s: f64,
    k: Vector3<f64>,
    sling_m: f64,
    terrain: &Terrain,
    gravity: f64,
) -> Result<HookedPayload, HookError> {
    if !(kg >= MIN_PAYLOAD_KG && kg.is_finite() && spill_kg_s >= 0.0 && spill_kg_s.is_finite()) {
        return Err(HookError::BadMass(kg, spill_kg_s));
    }
    let Some(surface) = terrain.surface_under(k.x, k.y) else {
        return Err(HookError::NoPad([k.x, k.y]));
    };
    let gap_m = surface - k.z;
    let gaps = closing_gaps(sling_m);
    if !(gaps.start() - 1.0e-3..=*gaps.end()).contains(&gap_m) {
        return Err(HookError::OutOfReach {
            gap_m,
            near_m: *gaps.start(),
            far_m: *gaps.end(),
        });
    }
    // At rest on the pad: the weight pressed into the surface by m g / k_pad.
    let sink = kg * gravity / PAD_STIFFNESS;
    let position = Vector3::new(k.x, k.y, surface + sink);
    Ok(HookedPayload {
        kg,
        sling_m: (position - k).norm().max(sling_m),
        position,
        velocity: Vector3::zeros(),
        sling_tension: 0.0,
        pad_force: kg * gravity,
        lifted: false,
        spill_kg_s,
    })
}

/// Advance the hooked payload `h` by `dt` (s) under the forces at the step's start, with K at `k`
/// moving at `vk` (m, m/s), in `gravity` over `terrain` (module docs): the sling's and the pad's
/// forces, then semi-implicit Euler, then the spill. Returns the sling's force on K (N, in {G}) and
/// whether the payload left its pad in this step.
pub(crate) fn advance(
    h: &mut HookedPayload,
    k: Vector3<f64>,
    vk: Vector3<f64>,
    terrain: &Terrain,
    gravity: f64,
    dt: f64,
) -> (Vector3<f64>, bool) {
    let g = gravity;
    // Sling: tension-only along r = K − p, spring plus a damper on the stretch rate while taut.
    let r = k - h.position;
    let len = r.norm();
    let mut on_payload = Vector3::new(0.0, 0.0, h.kg * g);
    let mut tension = 0.0;
    // The sling's force on the payload (its reaction pulls K).
    let mut sling = Vector3::zeros();
    // The stretch (or depth) at which a damper is fully engaged: the weight's.
    let weight_depth = |k: f64| (h.kg * g / k).max(f64::MIN_POSITIVE);
    if len > h.sling_m {
        let u = r / len;
        let rel = vk - h.velocity;
        let stretch = len - h.sling_m;
        let engaged = (stretch / weight_depth(SLING_STIFFNESS)).min(1.0);
        let c = 2.0 * SLING_DAMPING_RATIO * (SLING_STIFFNESS * h.kg).sqrt();
        tension = (SLING_STIFFNESS * stretch + engaged * c * u.dot(&rel)).max(0.0);
        sling = u * tension;
        if tension > 0.0 {
            let across = rel - u * u.dot(&rel);
            let c_swing = 2.0 * SWING_DAMPING_RATIO * h.kg * (g / len).sqrt();
            sling += across * (engaged * c_swing);
        }
        on_payload += sling;
    }
    // Pad: the highest surface under the payload pushes up on it while it is below that surface.
    let mut normal = 0.0;
    if let Some(surface) = terrain.surface_under(h.position.x, h.position.y) {
        let depth = h.position.z - surface;
        if depth > 0.0 {
            let engaged = (depth / weight_depth(PAD_STIFFNESS)).min(1.0);
            let c = 2.0 * PAD_DAMPING_RATIO * (PAD_STIFFNESS * h.kg).sqrt();
            normal = (PAD_STIFFNESS * depth + engaged * c * h.velocity.z).max(0.0);
            on_payload.z -= normal;
            let slide = Vector3::new(h.velocity.x, h.velocity.y, 0.0);
            let speed = slide.norm();
            if speed > 0.0 {
                let f = PAD_FRICTION * normal * (speed / PAD_STICK_SPEED).min(1.0);
                // No more than what stops the slide in this step (the friction cannot reverse it).
                let f = f.min(h.kg * speed / dt);
                on_payload -= slide * (f / speed);
            }
        }
    }
    let lift_off = normal == 0.0 && !h.lifted && tension > 0.0;
    h.lifted |= lift_off;
    h.velocity += on_payload * (dt / h.kg);
    h.position += h.velocity * dt;
    if normal == 0.0 && h.spill_kg_s > 0.0 {
        // Spilled mass leaves with the payload's velocity: no force on what stays.
        h.kg = (h.kg - h.spill_kg_s * dt).max(MIN_PAYLOAD_KG);
    }
    h.sling_tension = tension;
    h.pad_force = normal;
    (-sling, lift_off)
}
