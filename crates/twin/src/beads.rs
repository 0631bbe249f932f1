//! The bead-chain twin: the same Rapier multibody crane as [`crate::twin`], but each cable is a chain of
//! N small rigid balls ("beads") linked by Rapier rope joints (distance ≤ segment length: a slack
//! segment does not push) over enabled pulley colliders, so that spreader contact emerges in
//! Rapier's narrow phase instead of from the wrap model's geometry.
//!
//! # Model
//! - Cable c: spool point (kingpost) → bead 1 → … → bead N → attachment (E or J): N + 1 rope
//!   segments of length ℓ0/(N + 1) each, ℓ0 the paid-out rest length; bead mass = mass_per_length ×
//!   ℓ0/N (URDF). Rotations of the beads are locked (frictionless balls: spin is irrelevant).
//! - Beads collide only with their own cable's pulleys (collision groups), friction 0, restitution 0.
//!   The bead-side pulley colliders have radius r − r_bead, so bead centres ride on the wrap model's
//!   circle of radius r ("equal pulley radii").
//! - Spools (Eq. 13): ℓ0 ← ℓ0 − ω i r dt, applied uniformly to all segment lengths.
//! - Elasticity (optional, [`BeadOptions::elastic`]): the rope segments are inextensible in Rapier;
//!   the cable's static stretch ℓ0 T/EA is added to the segment length from the low-pass filtered
//!   tension (quasi-static compliance, not a dynamic spring).
//! - Tension: the spool segment's rope impulse per Rapier substep (dt / substeps: Rapier keeps the
//!   last substep's impulse). Contact per pulley: the narrow phase's contact pairs of the pulley's
//!   collider with beads (flag: any active contact with positive impulse; normal force: Σ impulse
//!   per substep).
//!
//! The wrap model is evaluated at the bead twin's pose every step as a cross-check
//! ([`BeadState::wrap_length`], [`BeadState::wrap_contact`]); it never drives the beads.
//!
//! # Prescribed motion (the kinematic validation, issue 15)
//! [`BeadTwin::prescribed`] makes the crane's joints kinematic: [`BeadTwin::drive`] moves them to
//! θ(t) exactly, each chain's spool-end bead is pulled toward its spool point by the spool's
//! tension (the spool span is a free straight cable, the chain's length fixed), and the tension
//! reported is the one that reaches the attachment. The chain settles at the start pose first
//! ([`SETTLE_S`]). [`ChainKind::Rope`] builds the chain on Rapier's soft-body rope instead
//! (prescribed motion only). Figures and the studies behind the choices: docs/beads.md.

use crate::convert::{from_rapier_vec, to_rapier_vec};
use crate::twin::{stages, RigPulley, Twin, TwinError, TwinOptions};
use lsms_control::{Cable, Point, Pulley};
use lsms_model::urdf::CraneModel;
use nalgebra::{Point3, Vector3};
use rapier3d_f64::dynamics::{
    ImpulseJointHandle, RigidBodyBuilder, RigidBodyHandle, RopeJointBuilder, SphericalJointBuilder,
};
use rapier3d_f64::dynamics::{
    SoftBodyBuilder, SoftBodyHandle, SoftBodyMaterial, SpringCoefficients,
};
use rapier3d_f64::geometry::{ColliderBuilder, ColliderHandle, Group, InteractionGroups};

/// Default number of beads of the longer cable: the smallest N of the studies in docs/beads.md whose
/// static pose and path lengths meet the wrap-model targets (0.1°, 2 mm), with 16 substeps × 2 PGS.
pub const DEFAULT_BEADS: usize = 192;

/// Options of the bead chains of a [`BeadTwin`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeadOptions {
    /// Beads N (≥ 1) of the longer cable; the other gets N scaled by its rest length (same spacing).
    pub beads: usize,
    /// Bead (ball) radius (m); 0 = automatic: 0.6 × the segment length, at most 0.9 × the smallest
    /// pulley radius (neighbouring beads then overlap, so no pulley fits between two beads).
    pub bead_radius: f64,
    /// Rapier solver iterations (substeps) per step.
    pub solver_iterations: usize,
    /// Rapier PGS iterations within each substep (the chain's mass ratio, payload to bead ≈ 10⁴,
    /// needs many: see docs/beads.md).
    pub pgs_iterations: usize,
    /// Natural frequency (Hz) of Rapier's contact position correction (bead on pulley).
    pub contact_hz: f64,
    /// Add the static stretch ℓ0 T/EA to the rope length from the filtered tension.
    pub elastic: bool,
    /// Time constant (s) of the tension filter of the elastic stretch.
    pub stretch_tau: f64,
    /// Smallest inertial mass of a bead (kg): lighter beads are given this inertia with their
    /// gravity scaled down by m/M so that the cable's weight stays mass_per_length × ℓ0 (mass
    /// scaling: the iterative solver cannot converge a 35 kg payload on 1 g beads); 0 = off.
    pub min_bead_inertia: f64,
    /// Enlarge the bead-side pulley colliders by s²/(24 r) (s the segment length) so that the bead
    /// polygon over a pulley is as long as the wrap model's arc.
    pub arc_correction: bool,
    /// Rapier linear damping (1/s) of the beads: drag on their absolute velocity, which settles the
    /// chain's undamped transverse modes (0 = none).
    pub linear_damping: f64,
    /// The chain: rigid beads on rope joints, or Rapier's soft-body rope.
    pub chain: ChainKind,
    /// Rope chain only: natural frequency (Hz) of the rope's structural edges (Rapier normalizes it
    /// by the edge's effective mass; far above the substep rate it saturates, i.e. is stiff).
    pub rope_hz: f64,
    /// Prescribed motion with beads: segments this many times shorter where the chain can touch a
    /// pulley along the motion (the stretches [`BeadTwin::prescribed_refined`] is given), which
    /// divides the chordal swing of the tension (∝ s²) by its square; 1 = uniform.
    pub refine: usize,
}

/// The chain a [`BeadTwin`] models each cable with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChainKind {
    /// Rigid balls linked by Rapier rope joints; contact ball by ball.
    Beads,
    /// Rapier's soft-body rope: particles on tension-only edges, colliding along its segments
    /// (a wire); prescribed motion only.
    Rope,
}

impl Default for BeadOptions {
    fn default() -> Self {
        BeadOptions {
            beads: DEFAULT_BEADS,
            bead_radius: 0.0,
            solver_iterations: 16,
            pgs_iterations: 2,
            contact_hz: 2000.0,
            elastic: true,
            stretch_tau: 0.02,
            min_bead_inertia: 0.1,
            arc_correction: true,
            linear_damping: 0.0,
            chain: ChainKind::Beads,
            rope_hz: 1.0e5,
            refine: 1,
        }
    }
}

impl BeadOptions {
    /// The options of the kinematic validation: the defaults with [`KINEMATIC_DAMPING`],
    /// [`KINEMATIC_BEAD_INERTIA`], [`KINEMATIC_REFINE`] and [`KINEMATIC_SUBSTEPS`].
    pub fn kinematic() -> BeadOptions {
        BeadOptions {
            linear_damping: KINEMATIC_DAMPING,
            min_bead_inertia: KINEMATIC_BEAD_INERTIA,
            refine: KINEMATIC_REFINE,
            solver_iterations: KINEMATIC_SUBSTEPS,
            ..BeadOptions::default()
        }
    }

    /// The options of the kinematic validation with Rapier's rope ([`ChainKind::Rope`]).
    pub fn rope() -> BeadOptions {
        BeadOptions {
            chain: ChainKind::Rope,
            solver_iterations: 4,
            ..BeadOptions::kinematic()
        }
    }
}

/// Segment refinement ([`BeadOptions::refine`]) of the kinematic validation where the chain can
/// touch a pulley: cable B's chordal tension swing falls with s² (docs/beads.md).
pub const KINEMATIC_REFINE: usize = 3;

/// Rapier substeps per step in the kinematic validation ([`BeadOptions::kinematic`]): no payload
/// hangs on the chain, and 8 hold the refined chain's figures of 16 at half the cost (measured on
/// the whole sweep, docs/beads.md).
pub const KINEMATIC_SUBSTEPS: usize = 8;

/// Linear damping (1/s) of the beads in the kinematic validation ([`BeadOptions::kinematic`]).
pub const KINEMATIC_DAMPING: f64 = 5.0;

/// Smallest bead inertia (kg) in the kinematic validation ([`BeadOptions::kinematic`]): no payload
/// hangs on the chain there, so the beads need far less mass scaling than in the closed loop
/// (0.1 kg), and the damping's drag on them (which shifts the tension the chain carries) is ten
/// times smaller; 1 g beads (their anchors too) do not converge against the kinematic links.
pub const KINEMATIC_BEAD_INERTIA: f64 = 0.01;

/// Largest acceleration (m/s²) a spool's force may give a bead in prescribed motion: where the
/// tension asks for more, [`BeadTwin::prescribed`] raises the beads' inertia to T/this. Measured on
/// the kinematic test sweep at 3× the nominal tension (cable A at 1.22 kN): with 0.01 kg beads
/// (1.2·10⁵ m/s²) the chain left its path by 0.47 m, with 0.03 kg (4·10⁴ m/s²) it held it to 10⁻⁹ m.
pub const MAX_SPOOL_ACCEL: f64 = 4.0e4;

/// Contact state of one pulley (D, F, H or I) of the bead twin, from Rapier's narrow phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeadPulley {
    /// The pulley.
    pub point: Pulley,
    /// Whether any bead is in active contact with positive normal impulse.
    pub in_contact: bool,
    /// Total normal force of the beads on the pulley (N).
    pub normal_force: f64,
    /// Smallest signed gap (m) of the cable's beads to the pulley circle of radius r in the cable
    /// plane (negative = the bead centre inside r).
    pub gap: f64,
}

/// One narrow-phase contact of a bead ([`BeadTwin::bead_contacts`]): the pulley, the bead's index
/// (spool end 0), the normal on the bead in {G}, the force (N) and the contact point in {G}.
pub type BeadContact = (Pulley, usize, Vector3<f64>, f64, Vector3<f64>);

/// The bead twin's state after a step (SI units, {G}).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeadState {
    /// Simulated time (s).
    pub t: f64,
    /// Joint angles θ (rad).
    pub theta: [f64; 3],
    /// Joint rates θ̇ (rad/s).
    pub theta_dot: [f64; 3],
    /// Sensed joint angles (rad).
    pub theta_sensed: [f64; 3],
    /// Motor speeds ω (rad/s).
    pub omega: [f64; 3],
    /// Rest lengths ℓ0 of A, B (m).
    pub rest_length: [f64; 2],
    /// Chain lengths (spool → beads → attachment polyline) of A, B (m).
    pub path_length: [f64; 2],
    /// Wrap-model path lengths at this pose (m), for the cross-check.
    pub wrap_length: [f64; 2],
    /// Tensions of A, B (N): the spool segment's rope force.
    pub tension: [f64; 2],
    /// Pulleys D, F, H, I.
    pub pulleys: [BeadPulley; 4],
    /// Wrap-model contact of D, F, H, I at this pose (cross-check only).
    pub wrap_contact: [bool; 4],
}

/// Time (s) a prescribed-motion twin holds its start pose at construction, its spools ramping up
/// to their tension ([`SPOOL_RAMP_S`]), so that the chain lies settled on the pulleys when the
/// motion starts; its clock is then reset to 0 and [`ChainStats`] counts from there. Measured
/// (refined chain, whole sweep): after 0.25 s cable B's attachment tension still rang, its extremes
/// (−3.9 %, +4.0 %) 5 and 19 ms into the sweep; after 1 s they lie in the sweep.
pub const SETTLE_S: f64 = 1.0;

/// Time (s) over which the spools of a prescribed-motion twin ramp their tension up from zero
/// while it settles ([`SETTLE_S`]), so that the chain is not struck at the start.
pub const SPOOL_RAMP_S: f64 = 0.1;

/// Figures of a prescribed-motion run of a chain twin ([`BeadTwin::prescribed`]), kept step by
/// step from the end of the settling ([`SETTLE_S`]) on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainStats {
    /// Largest |chain length − wrap path at the same pose| of A, B (m).
    pub max_length_err: [f64; 2],
    /// Smallest and largest tension (N) of A, B at the attachment end of the chain.
    pub tension_range: [[f64; 2]; 2],
    /// Time-mean tension (N) of A, B at the attachment end of the chain.
    pub tension_mean: [f64; 2],
    /// Times (s) of the smallest and the largest tension of A, B in `tension_range`.
    pub tension_extreme_t: [[f64; 2]; 2],
    /// Smallest and largest spool span (m) of A, B: the free straight cable from the spool point
    /// to the chain's first bead.
    pub span_range: [[f64; 2]; 2],
    /// Steps at whose end cable B was taut but no bead touched F.
    pub f_lift_steps: u64,
    /// Steps counted.
    pub steps: u64,
}

impl ChainStats {
    fn new() -> ChainStats {
        ChainStats {
            max_length_err: [0.0; 2],
            tension_range: [[f64::INFINITY, f64::NEG_INFINITY]; 2],
            tension_mean: [0.0; 2],
            tension_extreme_t: [[0.0; 2]; 2],
            span_range: [[f64::INFINITY, f64::NEG_INFINITY]; 2],
            f_lift_steps: 0,
            steps: 0,
        }
    }
}

/// Prescribed motion ([`BeadTwin::prescribed`]): the spool tensions and the run's figures.
#[derive(Clone, Copy, Debug)]
struct PrescribedMode {
    /// Whether the twin is still settling at its start pose (spool ramp on, no stats).
    settling: bool,
    tension: [f64; 2],
    stats: ChainStats,
}

/// One bead chain.
struct Chain {
    n: usize,
    /// The anchor bodies pinned at the spool point and at the attachment point.
    anchors: [RigidBodyHandle; 2],
    beads: Vec<RigidBodyHandle>,
    segs: Vec<ImpulseJointHandle>,
    /// The rope ([`ChainKind::Rope`]): n + 1 particles on n edges, the last attached to anchor 1.
    soft: Option<SoftBodyHandle>,
    spool_local: Point3<f64>,
    end_body: usize,
    end_local: Point3<f64>,
    ir: f64,
    ea: f64,
    rest: f64,
    tension_filtered: f64,
    pulleys: Vec<(RigPulley, ColliderHandle, f64)>,
    /// Prescribed motion, refined chain: each chain segment's share of the chain's length
    /// (segment k + 1 of `segs`), empty for a uniform chain.
    seg_share: Vec<f64>,
}

/// The bead-chain twin of an LSMS crane (see the module documentation).
pub struct BeadTwin {
    twin: Twin,
    chains: [Chain; 2],
    bopts: BeadOptions,
    bead_radius: f64,
    k_local: Vector3<f64>,
    state: BeadState,
    prescribed: Option<PrescribedMode>,
}

/// Beads (rope: edges) of cables A, B for `beads` on the longer cable, in proportion to the rest
/// lengths `rest` (same spacing), at least 1 each.
pub fn chain_counts(beads: usize, rest: [f64; 2]) -> [usize; 2] {
    let l_max = rest[0].max(rest[1]);
    rest.map(|l| ((beads as f64 * l / l_max).round() as usize).max(1))
}

/// Points of the wrap path of `path` densified with arcs over the wrapped pulleys (centres `c`).
fn dense_path(
    path: &crate::cable::CablePath,
    centres: &[Vector3<f64>],
    normal: &Vector3<f64>,
) -> Vec<Vector3<f64>> {
    let pts = path.points();
    let mut out = vec![pts[0]];
    let mut i = 1;
    for (k, pc) in path.pulleys().iter().enumerate() {
        if !pc.in_contact || i + 1 >= pts.len() {
            continue;
        }
        let (a, b) = (pts[i], pts[i + 1]);
        let c = centres[k];
        let (ra, rb) = (a - c, b - c);
        let mut ang = ra.angle(&rb);
        if ra.cross(&rb).dot(normal) < 0.0 {
            ang = -ang;
        }
        let m = 16;
        for s in 0..=m {
            let rot = nalgebra::Rotation3::from_axis_angle(
                &nalgebra::Unit::new_normalize(*normal),
                ang * s as f64 / m as f64,
            );
            out.push(c + rot * ra);
        }
        i += 2;
    }
    out.extend_from_slice(&pts[i..]);
    out
}

/// Point at arc length `s` along the polyline `p`.
fn at_length(p: &[Vector3<f64>], mut s: f64) -> Vector3<f64> {
    for w in p.windows(2) {
        let l = (w[1] - w[0]).norm();
        if s <= l && l > 0.0 {
            return w[0] + (w[1] - w[0]) * (s / l);
        }
        s -= l;
    }
    *p.last().expect("non-empty path")
}

impl BeadTwin {
    /// Build the bead twin of `model`: the wrap twin's multibody with `opts` (at rest at
    /// `opts.initial_theta`, rest lengths at the wrap model's static tension), beads laid along the
    /// wrap path.
    pub fn new(
        model: &CraneModel,
        opts: TwinOptions,
        bopts: BeadOptions,
    ) -> Result<BeadTwin, TwinError> {
        BeadTwin::build(model, opts, bopts, None, &[Vec::new(), Vec::new()])
    }

    /// The bead twin of `model` for prescribed motion ([`BeadTwin::drive`]): the crane's joints
    /// kinematic at `opts.initial_theta`, and each chain laid along the wrap path from
    /// `spool_span[c]` (m) past the spool point to the attachment, its spool-end bead free and
    /// pulled toward the spool point by the spool's tension (no rope joint to the spool: the span
    /// is a straight free cable whose length changes as the crane moves, so the chain needs no
    /// reeling while the span stays clear of the first pulley). It settles at the start pose for
    /// [`SETTLE_S`] with the spools ramping up to `tension` (N), and starts at t = 0.
    pub fn prescribed(
        model: &CraneModel,
        opts: TwinOptions,
        bopts: BeadOptions,
        spool_span: [f64; 2],
        tension: [f64; 2],
    ) -> Result<BeadTwin, TwinError> {
        BeadTwin::prescribed_refined(
            model,
            opts,
            bopts,
            spool_span,
            tension,
            &[Vec::new(), Vec::new()],
        )
    }

    /// [`BeadTwin::prescribed`] with the chain's segments [`BeadOptions::refine`] times shorter
    /// on the stretches `fine[c]` of cable c: intervals (m) of distance from the attachment along
    /// the chain (laid on the wrap path), e.g. where the chain can touch a pulley along the motion.
    pub fn prescribed_refined(
        model: &CraneModel,
        opts: TwinOptions,
        bopts: BeadOptions,
        spool_span: [f64; 2],
        tension: [f64; 2],
        fine: &[Vec<(f64, f64)>; 2],
    ) -> Result<BeadTwin, TwinError> {
        for (c, v) in spool_span.iter().enumerate() {
            if !(v.is_finite() && *v >= 0.0) {
                return Err(TwinError::BadOption {
                    name: ["spool_span[0]", "spool_span[1]"][c],
                    value: *v,
                    reason: "must be a finite length >= 0",
                });
            }
        }
        for (c, v) in tension.iter().enumerate() {
            if !(v.is_finite() && *v >= 0.0) {
                return Err(TwinError::BadOption {
                    name: ["tension[0]", "tension[1]"][c],
                    value: *v,
                    reason: "must be a finite force >= 0",
                });
            }
        }
        let bopts = BeadOptions {
            min_bead_inertia: bopts
                .min_bead_inertia
                .max(tension[0].max(tension[1]) / MAX_SPOOL_ACCEL),
            ..bopts
        };
        let mut bt = BeadTwin::build(model, opts, bopts, Some(spool_span), fine)?;
        // Settle at the start pose, then restart the clock at 0.
        let theta = bt.state.theta;
        let steps = (SETTLE_S / bt.dt()).ceil() as usize;
        for _ in 0..steps {
            bt.drive(&theta, &tension)?;
        }
        let (_, d) = bt.twin.split_mut();
        d.state.t = 0.0;
        bt.state.t = 0.0;
        if let Some(p) = &mut bt.prescribed {
            p.settling = false;
        }
        Ok(bt)
    }

    fn build(
        model: &CraneModel,
        opts: TwinOptions,
        bopts: BeadOptions,
        lay: Option<[f64; 2]>,
        fine: &[Vec<(f64, f64)>; 2],
    ) -> Result<BeadTwin, TwinError> {
        if bopts.beads == 0 || bopts.beads > 10_000 {
            return Err(TwinError::BadOption {
                name: "beads",
                value: bopts.beads as f64,
                reason: "must be 1..=10000",
            });
        }
        if !(bopts.bead_radius >= 0.0 && bopts.bead_radius.is_finite()) {
            return Err(TwinError::BadOption {
                name: "bead_radius",
                value: bopts.bead_radius,
                reason: "must be >= 0",
            });
        }
        if bopts.chain == ChainKind::Rope && lay.is_none() {
            return Err(TwinError::BadOption {
                name: "chain",
                value: 1.0,
                reason: "the rope chain runs prescribed motion only (BeadTwin::prescribed)",
            });
        }
        if !(bopts.rope_hz > 0.0 && bopts.rope_hz.is_finite()) {
            return Err(TwinError::BadOption {
                name: "rope_hz",
                value: bopts.rope_hz,
                reason: "must be > 0",
            });
        }
        if !(bopts.linear_damping >= 0.0 && bopts.linear_damping.is_finite()) {
            return Err(TwinError::BadOption {
                name: "linear_damping",
                value: bopts.linear_damping,
                reason: "must be >= 0",
            });
        }
        if !(bopts.stretch_tau >= 0.0 && bopts.stretch_tau.is_finite()) {
            return Err(TwinError::BadOption {
                name: "stretch_tau",
                value: bopts.stretch_tau,
                reason: "must be >= 0",
            });
        }
        let mut twin = Twin::new(model, opts)?;
        let bodies = twin.model().body_handles();
        let s0 = *twin.state();
        let counts = chain_counts(bopts.beads, s0.rest_length);
        let n_of = |c: usize| counts[c];
        let seg_max = (0..2)
            .map(|c| s0.rest_length[c] / (n_of(c) + 1) as f64)
            .fold(0.0, f64::max);
        let r_min = Cable::ALL
            .into_iter()
            .flat_map(|c| twin.rig_pulleys(c))
            .filter_map(|p| {
                twin.world().colliders[p.collider]
                    .shape()
                    .as_cylinder()
                    .map(|cy| cy.radius)
            })
            .fold(f64::INFINITY, f64::min);
        let rb = if bopts.bead_radius > 0.0 {
            bopts.bead_radius
        } else if bopts.chain == ChainKind::Rope {
            // The wire's thickness: it touches nothing but the pulleys, so thin.
            (0.25 * r_min).min(0.5 * seg_max).max(1e-4)
        } else {
            (0.6 * seg_max).min(0.9 * r_min).max(1e-4)
        };
        let mut chains = Vec::with_capacity(2);
        {
            let w = twin.world_mut();
            let ip = &mut w.integration_parameters;
            ip.num_solver_iterations = bopts.solver_iterations.max(1);
            ip.num_internal_pgs_iterations = bopts.pgs_iterations.max(1);
            ip.num_internal_stabilization_iterations = 1;
            ip.contact_softness.natural_frequency = bopts.contact_hz;
            // Rapier 0.36 keeps a pair's old contact points while it moved less than the recycle
            // distance (5 cm by default): over 2 cm pulleys that leaves stale normals, which pull
            // on the chain tangentially (measured: a 5 N drop of B's 51 N tension across one bead
            // at F) and stale contact flags. Every pair is recomputed every step.
            ip.contact_recycling = false;
            // Fixed substeps, so that an edge impulse over the substep is the rope's tension.
            ip.soft_bodies.max_extra_substeps = 0;
            ip.static_contact_softness.natural_frequency = 2.0 * bopts.contact_hz;
        }
        for cable in Cable::ALL {
            let c = cable.index();
            let (spool_local, end_body, end_local, ir) = twin.rig_anchors(cable);
            let rig_pulleys = twin.rig_pulleys(cable);
            let spec = &model.cables[c];
            let mut n = n_of(c);
            let refined = lay.is_some()
                && bopts.chain == ChainKind::Beads
                && bopts.refine > 1
                && !fine[c].is_empty();
            let bead_group = Group::from_bits_truncate(1 << (8 + c));
            let mut pulley_bits = 0u32;
            let mut pulleys = Vec::new();
            let mut centres = Vec::new();
            let mut normal = Vector3::y();
            let w = twin.world_mut();
            for (k, p) in rig_pulleys.iter().enumerate() {
                let (local, r, half, pos) = {
                    let col = &w.colliders[p.collider];
                    let cy = col.shape().as_cylinder().ok_or_else(|| {
                        TwinError::Model(format!("pulley {} collider is not a cylinder", p.pulley))
                    })?;
                    (
                        *col.position_wrt_parent().unwrap_or(col.position()),
                        cy.radius,
                        cy.half_height,
                        crate::convert::compose_poses(
                            w.bodies[bodies[p.body]].position(),
                            col.position_wrt_parent().unwrap_or(col.position()),
                        ),
                    )
                };
                centres.push(pos.translation.vector);
                if k == 0 {
                    normal = pos.rotation * Vector3::y();
                }
                let bit = 1u32 << p.pulley.index();
                pulley_bits |= bit;
                // Axially extended (≥ 3 r_bead) so that a bead meets the cylindrical face with an
                // in-plane normal instead of sliding off the rim out of the cable plane.
                let seg_c = match lay {
                    Some(d0) => (s0.paths[c].length - d0[c]) / n as f64,
                    None => s0.rest_length[c] / (n + 1) as f64,
                };
                // Beads' centres are the vertices of a polygon inscribed in their circle
                // (its length s per angle s/R matches the arc r·δ at R = r + s²/(24 r)); a rope's
                // segments touch the pulley, so its polygon circumscribes the inner circle
                // (ρ = r − s²/(12 r)).
                let arc = match (bopts.arc_correction && r > 0.0, bopts.chain) {
                    (false, _) => 0.0,
                    (true, ChainKind::Beads) if refined => {
                        let s = seg_c / bopts.refine as f64;
                        s * s / (24.0 * r)
                    }
                    (true, ChainKind::Beads) => seg_c * seg_c / (24.0 * r),
                    (true, ChainKind::Rope) => -seg_c * seg_c / (12.0 * r),
                };
                let col = ColliderBuilder::cylinder(half.max(3.0 * rb), (r - rb + arc).max(1e-4))
                    .position(local)
                    .density(0.0)
                    .friction(0.0)
                    .restitution(0.0)
                    .collision_groups(InteractionGroups::new(
                        Group::from_bits_truncate(bit),
                        bead_group,
                        Default::default(),
                    ))
                    .build();
                let h = w
                    .colliders
                    .insert_with_parent(col, bodies[p.body], &mut w.bodies);
                pulleys.push((*p, h, r));
            }
            let rest = s0.rest_length[c];
            let path = &s0.paths[c];
            let dense = dense_path(path, &centres, &normal);
            let total: f64 = dense.windows(2).map(|q| (q[1] - q[0]).norm()).sum();
            // Prescribed motion: the chain covers the path from d0 on, bead 1 at d0.
            let d0 = lay.map(|d| d[c]);
            if let Some(d0) = d0 {
                if d0 >= total {
                    return Err(TwinError::BadOption {
                        name: "spool_span",
                        value: d0,
                        reason: "is longer than the cable's path",
                    });
                }
            }
            let rest = d0.map_or(rest, |d0| total - d0);
            // Refined chain: segment lengths from the spool end, s on the coarse stretches and
            // s / refine on the fine ones (each stretch split evenly).
            let mut seg_share = Vec::new();
            if let (true, Some(d0)) = (refined, d0) {
                let s_c = rest / n as f64;
                let s_f = s_c / bopts.refine as f64;
                // Fine stretches in distance v from the spool-end bead, merged.
                let mut iv: Vec<(f64, f64)> = fine[c]
                    .iter()
                    .map(|&(a, b)| ((rest - b).max(0.0), (rest - a).min(rest)))
                    .filter(|(a, b)| b > a)
                    .collect();
                iv.sort_by(|a, b| a.0.total_cmp(&b.0));
                let mut merged: Vec<(f64, f64)> = Vec::new();
                for (a, b) in iv {
                    match merged.last_mut() {
                        Some(m) if a <= m.1 + s_c => m.1 = m.1.max(b),
                        _ => merged.push((a, b)),
                    }
                }
                let _ = d0;
                let mut v = 0.0;
                let piece = |from: f64, to: f64, s: f64, out: &mut Vec<f64>| {
                    let l = to - from;
                    if l > 1e-9 {
                        let m = (l / s).ceil().max(1.0) as usize;
                        out.extend(std::iter::repeat_n(l / m as f64, m));
                    }
                };
                let mut lens = Vec::new();
                for (a, b) in merged {
                    piece(v, a, s_c, &mut lens);
                    piece(a.max(v), b, s_f, &mut lens);
                    v = b.max(v);
                }
                piece(v, rest, s_c, &mut lens);
                n = lens.len();
                seg_share = lens.iter().map(|l| l / rest).collect();
            }
            let bead_mass = spec.mass_per_length * rest / n as f64;
            let rope = bopts.chain == ChainKind::Rope;
            let mut beads = Vec::with_capacity(n);
            for i in 0..if rope { 0 } else { n } {
                let x = match d0 {
                    Some(d0) if !seg_share.is_empty() => {
                        at_length(&dense, d0 + rest * seg_share[..i].iter().sum::<f64>())
                    }
                    Some(d0) => at_length(&dense, d0 + rest * i as f64 / n as f64),
                    None => at_length(&dense, total * (i + 1) as f64 / (n + 1) as f64),
                };
                let inertia = bead_mass.max(bopts.min_bead_inertia).max(1e-9);
                let body = RigidBodyBuilder::dynamic()
                    .translation(to_rapier_vec(&x))
                    .gravity_scale(bead_mass / inertia)
                    .linear_damping(bopts.linear_damping)
                    .lock_rotations()
                    .can_sleep(false)
                    .build();
                let h = w.bodies.insert(body);
                let col = ColliderBuilder::ball(rb)
                    .mass(inertia)
                    .friction(0.0)
                    .restitution(0.0)
                    .collision_groups(InteractionGroups::new(
                        bead_group,
                        Group::from_bits_truncate(pulley_bits),
                        Default::default(),
                    ))
                    .build();
                w.colliders.insert_with_parent(col, h, &mut w.bodies);
                beads.push(h);
            }
            let seg = if d0.is_some() {
                rest / n as f64
            } else {
                rest / (n + 1) as f64
            };
            // Rapier 0.36 solves a rope joint's coupled distance limit only between rigid bodies
            // (its multibody path treats the limit as uncoupled), so each chain end is a massless-
            // ish anchor body held on the link by a spherical joint, and all ropes join rigid bodies.
            let anchor = |w: &mut rapier3d_f64::pipeline::PhysicsWorld, x: Vector3<f64>| {
                w.bodies.insert(
                    RigidBodyBuilder::dynamic()
                        .translation(to_rapier_vec(&x))
                        .additional_mass(bead_mass.max(bopts.min_bead_inertia).max(1e-9))
                        .gravity_scale(bead_mass / bead_mass.max(bopts.min_bead_inertia).max(1e-9))
                        .lock_rotations()
                        .can_sleep(false)
                        .build(),
                )
            };
            let zero = to_rapier_vec(&Vector3::zeros());
            let start = w.bodies[bodies[0]]
                .position()
                .transform_point(to_rapier_vec(&spool_local.coords));
            let endp = w.bodies[bodies[end_body]]
                .position()
                .transform_point(to_rapier_vec(&end_local.coords));
            let a0 = anchor(w, from_rapier_vec(start));
            let a1 = anchor(w, from_rapier_vec(endp));
            let pin0 = SphericalJointBuilder::new()
                .local_anchor1(to_rapier_vec(&spool_local.coords))
                .local_anchor2(zero)
                .contacts_enabled(false)
                .build();
            w.impulse_joints.insert(bodies[0], a0, pin0, true);
            let pin1 = SphericalJointBuilder::new()
                .local_anchor1(to_rapier_vec(&end_local.coords))
                .local_anchor2(zero)
                .contacts_enabled(false)
                .build();
            w.impulse_joints.insert(bodies[end_body], a1, pin1, true);
            let mut segs = Vec::with_capacity(n + 1);
            let mut soft = None;
            if rope {
                // n + 1 particles from d0 to the attachment, n tension-only edges, colliding as a
                // frictionless wire of radius rb with this cable's pulleys only; the last particle
                // attached to the attachment anchor.
                let d0 = d0.unwrap_or(0.0);
                // Particles on the wrap path, those on a wrapped pulley's arc pushed out to the
                // circumradius ρ/cos(δ/2) of the polygon whose segments touch the inner circle ρ
                // (collider + wire), so that the rope starts clear of the pulleys.
                let seg = rest / n as f64;
                let pts: Vec<_> = (0..=n)
                    .map(|i| {
                        let mut x = at_length(&dense, d0 + rest * i as f64 / n as f64);
                        for (k, (_, _, r)) in pulleys.iter().enumerate() {
                            if !path.pulleys()[k].in_contact {
                                continue;
                            }
                            let d = x - centres[k];
                            let d = d - normal * d.dot(&normal);
                            let rho = r - seg * seg / (12.0 * r);
                            if d.norm() < r + 1e-6 && rho > 0.0 {
                                let big = rho / (0.5 * seg / rho).min(1.2).cos();
                                x += d.normalize() * (big - d.norm());
                            }
                        }
                        to_rapier_vec(&x)
                    })
                    .collect();
                let edges: Vec<[u32; 2]> = (0..n as u32).map(|i| [i, i + 1]).collect();
                let material = SoftBodyMaterial {
                    edge_softness: SpringCoefficients {
                        natural_frequency: bopts.rope_hz,
                        damping_ratio: 1.0,
                    },
                    ..SoftBodyMaterial::default()
                };
                let pm = spec.mass_per_length * rest / (n + 1) as f64;
                let inertia = pm.max(bopts.min_bead_inertia).max(1e-9);
                let wire = ColliderBuilder::ball(rb)
                    .density(0.0)
                    .friction(0.0)
                    .restitution(0.0)
                    .collision_groups(InteractionGroups::new(
                        bead_group,
                        Group::from_bits_truncate(pulley_bits),
                        Default::default(),
                    ));
                let builder = SoftBodyBuilder::new(pts)
                    .edges(edges.clone())
                    .wire(edges)
                    .tension_only()
                    .material(material)
                    .particle_radius(rb)
                    .particle_mass(inertia)
                    .gravity_scale(pm / inertia)
                    .linear_damping(bopts.linear_damping)
                    .can_sleep(false)
                    .surface_collider(wire);
                let h = w.insert_soft_body(builder);
                if let Some(sb) = w.soft_bodies.get_mut(h) {
                    sb.attach_particle(n, a1, &w.bodies);
                }
                soft = Some(h);
            } else {
                let mut prev = a0;
                for (k, &b) in beads.iter().chain(std::iter::once(&a1)).enumerate() {
                    let l = match k {
                        0 => seg,
                        _ => seg_share.get(k - 1).map_or(seg, |f| f * rest),
                    };
                    let j = RopeJointBuilder::new(l).contacts_enabled(false).build();
                    segs.push(w.impulse_joints.insert(prev, b, j, true));
                    prev = b;
                }
            }
            chains.push(Chain {
                n,
                anchors: [a0, a1],
                beads,
                segs,
                soft,
                spool_local,
                end_body,
                end_local,
                ir,
                ea: spec.ea * opts.ea_scale,
                rest,
                tension_filtered: s0.tension[c],
                pulleys,
                seg_share,
            });
        }
        let chain_b = chains.pop().expect("two chains");
        let chain_a = chains.pop().expect("two chains");
        let pulleys = Pulley::ALL.map(|point| BeadPulley {
            point,
            in_contact: false,
            normal_force: 0.0,
            gap: 0.0,
        });
        let mut bt = BeadTwin {
            twin,
            chains: [chain_a, chain_b],
            bopts,
            bead_radius: rb,
            k_local: model.point(Point::K),
            prescribed: lay.map(|_| PrescribedMode {
                settling: true,
                tension: s0.tension,
                stats: ChainStats::new(),
            }),
            state: BeadState {
                t: 0.0,
                theta: s0.theta,
                theta_dot: s0.theta_dot,
                theta_sensed: s0.theta_sensed,
                omega: [0.0; 3],
                rest_length: s0.rest_length,
                path_length: [0.0; 2],
                wrap_length: [s0.paths[0].length, s0.paths[1].length],
                tension: s0.tension,
                pulleys,
                wrap_contact: [false; 4],
            },
        };
        if lay.is_some() {
            let (m, d) = bt.twin.split_mut();
            stages::set_kinematic(m, d, true)?;
            bt.state.rest_length = [bt.chains[0].rest, bt.chains[1].rest];
        }
        bt.set_lengths();
        bt.measure();
        Ok(bt)
    }

    /// Physics step (s).
    pub fn dt(&self) -> f64 {
        self.twin.dt()
    }

    /// The state after the last step.
    pub fn state(&self) -> &BeadState {
        &self.state
    }

    /// Bead radius (m) in use.
    pub fn bead_radius(&self) -> f64 {
        self.bead_radius
    }

    /// Beads per cable (A, B).
    pub fn bead_counts(&self) -> [usize; 2] {
        [self.chains[0].n, self.chains[1].n]
    }

    /// The bead options.
    pub fn bead_options(&self) -> &BeadOptions {
        &self.bopts
    }

    /// The end effector K in the forearm frame {2}.
    pub fn k_local(&self) -> Vector3<f64> {
        self.k_local
    }

    /// The underlying multibody twin (its wrap-model state is evaluated at this twin's pose).
    pub fn twin(&self) -> &Twin {
        &self.twin
    }

    /// Set every rest length ℓ0 (m) of cable `c` (0 = A, 1 = B); segments change uniformly.
    pub fn set_rest_length(&mut self, c: usize, rest: f64) {
        if c < 2 && rest.is_finite() && rest > 0.0 {
            self.chains[c].rest = rest;
            self.state.rest_length[c] = rest;
            self.set_lengths();
        }
    }

    /// Bead centre (rope: particle) positions of cable `c` in {G}, spool end first, without the
    /// rope's last particle (attached at the attachment point).
    pub fn bead_positions(&self, c: usize) -> Vec<Vector3<f64>> {
        (1..=self.chains[c].n).map(|i| self.node(c, i)).collect()
    }

    /// Point `i` of cable `c`'s chain in {G}: 0 the spool point, 1..=n the beads (rope:
    /// particles), n + 1 the attachment point.
    fn node(&self, c: usize, i: usize) -> Vector3<f64> {
        let ch = &self.chains[c];
        if i == 0 {
            return (self.twin.body_pose(0) * ch.spool_local).coords;
        }
        if i > ch.n {
            return (self.twin.body_pose(ch.end_body) * ch.end_local).coords;
        }
        let w = self.twin.world();
        match ch.soft {
            Some(h) => w.soft_bodies.get(h).map_or(Vector3::zeros(), |sb| {
                from_rapier_vec(sb.particle_position(i - 1))
            }),
            None => from_rapier_vec(w.bodies[ch.beads[i - 1]].translation()),
        }
    }

    /// Pulleys of cable `c` in routing order: the pulley, its centre and axis in {G}, and the
    /// radius (m) of the circle the bead centres ride on.
    pub fn pulley_frames(&self, c: usize) -> Vec<(Pulley, Vector3<f64>, Vector3<f64>, f64)> {
        let w = self.twin.world();
        self.chains[c]
            .pulleys
            .iter()
            .map(|(p, col, r)| {
                let cp = w.colliders[*col].position();
                let axis = crate::convert::from_rapier_pose(cp).rotation * Vector3::y();
                (p.pulley, from_rapier_vec(cp.translation), axis, *r)
            })
            .collect()
    }

    /// Narrow-phase contacts of cable `c`'s beads: the pulley, the bead's index (spool end 0), the
    /// manifold's normal on the bead in {G}, its force (N, Σ impulse / dt) and its first contact
    /// point on the pulley side (its local point placed with the collider's stored pose) in {G}.
    /// Diagnostic; allocates.
    pub fn bead_contacts(&self, c: usize) -> Vec<BeadContact> {
        let w = self.twin.world();
        let ch = &self.chains[c];
        let dt = self.twin.dt();
        let mut out = Vec::new();
        for (p, col, _) in &ch.pulleys {
            for pair in w.narrow_phase.contact_pairs_with(*col) {
                let other = if pair.collider1 == *col {
                    pair.collider2
                } else {
                    pair.collider1
                };
                let Some(body) = w.colliders[other].parent() else {
                    continue;
                };
                let Some(i) = ch.beads.iter().position(|b| *b == body) else {
                    continue;
                };
                for m in pair.solver_manifolds() {
                    let sign = if pair.collider1 == *col { 1.0 } else { -1.0 };
                    let q = m.points.first().map_or(Vector3::zeros(), |q| {
                        let (pc, lp) = if pair.collider1 == *col {
                            (w.colliders[*col].position(), q.local_p1)
                        } else {
                            (w.colliders[*col].position(), q.local_p2)
                        };
                        from_rapier_vec(pc.transform_point(lp))
                    });
                    out.push((
                        p.pulley,
                        i,
                        from_rapier_vec(m.data.normal) * sign,
                        m.points.iter().map(|q| q.data.impulse).sum::<f64>() / dt,
                        q,
                    ));
                }
            }
        }
        out
    }

    /// Bead speeds' maximum (m/s) over both cables.
    pub fn max_bead_speed(&self) -> f64 {
        let w = self.twin.world();
        let mut v = 0.0f64;
        for ch in &self.chains {
            for h in &ch.beads {
                v = v.max(from_rapier_vec(w.bodies[*h].linvel()).norm());
            }
            if let Some(sb) = ch.soft.and_then(|h| w.soft_bodies.get(h)) {
                for p in sb.particle_velocities() {
                    v = v.max(from_rapier_vec(p).norm());
                }
            }
        }
        v
    }

    /// Rapier's substep (s): joint and contact impulses are per substep.
    fn substep_dt(&self) -> f64 {
        self.twin.dt() / self.bopts.solver_iterations.max(1) as f64
    }

    /// Force (N) of segment joint `h`: the impulse of the rope's coupled distance limit (stored in
    /// the LinX limit) per substep.
    fn segment_force(&self, h: ImpulseJointHandle) -> f64 {
        let x = rapier3d_f64::dynamics::JointAxis::LinX;
        self.twin.world().impulse_joints.get(h).map_or(0.0, |j| {
            j.data.limits(x).map_or(0.0, |l| l.impulse.abs()) / self.substep_dt()
        })
    }

    /// Force (N) of segment `k` of cable `c`: the rope joint's (beads: k = 0 the spool segment,
    /// n the attachment segment) or the rope edge's (rope: k = 0 from the spool-end particle, n − 1
    /// the last) impulse per substep.
    fn seg_force(&self, c: usize, k: usize) -> f64 {
        let ch = &self.chains[c];
        match ch.soft {
            Some(h) => self.twin.world().soft_bodies.get(h).map_or(0.0, |sb| {
                sb.edges().get(k).map_or(0.0, |e| e.impulse().max(0.0)) / self.substep_dt()
            }),
            None => ch.segs.get(k).map_or(0.0, |h| self.segment_force(*h)),
        }
    }

    /// Force (N) of every segment of cable `c`, spool to attachment.
    pub fn segment_tensions(&self, c: usize) -> Vec<f64> {
        let ch = &self.chains[c];
        let n = if ch.soft.is_some() {
            ch.n
        } else {
            ch.segs.len()
        };
        (0..n).map(|k| self.seg_force(c, k)).collect()
    }

    /// Distances (m) of cable `c`'s anchor bodies from the spool point and from the attachment
    /// point (the spherical pins' drift).
    pub fn pin_drift(&self, c: usize) -> [f64; 2] {
        let w = self.twin.world();
        let ch = &self.chains[c];
        let s = (self.twin.body_pose(0) * ch.spool_local).coords;
        let e = (self.twin.body_pose(ch.end_body) * ch.end_local).coords;
        [
            (from_rapier_vec(w.bodies[ch.anchors[0]].translation()) - s).norm(),
            (from_rapier_vec(w.bodies[ch.anchors[1]].translation()) - e).norm(),
        ]
    }

    fn set_lengths(&mut self) {
        let elastic = self.bopts.elastic && self.prescribed.is_none();
        let free_spool = self.prescribed.is_some();
        let w = self.twin.world_mut();
        for ch in &self.chains {
            let mut l = ch.rest;
            if elastic && ch.ea > 0.0 {
                l *= 1.0 + ch.tension_filtered.max(0.0) / ch.ea;
            }
            // Prescribed motion: the spool segment is a free span (its rope never taut), the
            // chain's n segments share its length.
            let seg = if free_spool {
                (l / ch.n as f64).max(1e-6)
            } else {
                (l / (ch.n + 1) as f64).max(1e-6)
            };
            for (k, h) in ch.segs.iter().enumerate() {
                let max = match (free_spool, k) {
                    (true, 0) => 1.0e3,
                    (true, _) => ch.seg_share.get(k - 1).map_or(seg, |f| f * l),
                    _ => seg,
                };
                if let Some(j) = w.impulse_joints.get_mut(*h, false) {
                    j.data
                        .set_limits(rapier3d_f64::dynamics::JointAxis::LinX, [0.0, max]);
                }
            }
        }
    }

    /// Spool anchor, beads, attachment of cable `c` in {G}.
    /// The chain's points of cable `c` (spool end, the beads, attachment) in {G}.
    pub fn chain_points(&self, c: usize) -> Vec<Vector3<f64>> {
        (0..self.chains[c].n + 2).map(|i| self.node(c, i)).collect()
    }

    /// Tensions, chain lengths, narrow-phase contacts, gaps, wrap cross-check.
    fn measure(&mut self) {
        let ts = *self.twin.state();
        let dt = self.twin.dt();
        for c in 0..2 {
            let n_nodes = self.chains[c].n + 2;
            let mut length = 0.0;
            let mut prev = self.node(c, 0);
            for i in 1..n_nodes {
                let x = self.node(c, i);
                length += (x - prev).norm();
                prev = x;
            }
            self.state.path_length[c] = length;
            self.state.wrap_length[c] = ts.paths[c].length;
            let w = self.twin.world();
            let ch = &self.chains[c];
            // Prescribed motion: the tension that reaches the attachment, past every pulley.
            let t = match (self.prescribed.is_some(), ch.soft.is_some()) {
                (true, true) => self.seg_force(c, ch.n - 1),
                (true, false) => self.seg_force(c, ch.n),
                (false, _) => self.seg_force(c, 0),
            };
            for (k, (p, col, r)) in ch.pulleys.iter().enumerate() {
                let mut f = 0.0;
                let mut touching = false;
                for pair in w.narrow_phase.contact_pairs_with(*col) {
                    if pair.has_any_active_contact() {
                        // A pair's impulse is summed over the step's substeps (measured on a
                        // rope over one pulley: Σ impulse / dt = 2 T sin(φ/2) at 4 and at 16
                        // substeps).
                        let i = pair.total_impulse_magnitude();
                        f += i / dt;
                        if i > 0.0 {
                            touching = true;
                        }
                    }
                }
                let cp = w.colliders[*col].position();
                let centre = from_rapier_vec(cp.translation);
                let axis = crate::convert::from_rapier_pose(cp).rotation * Vector3::y();
                let mut gap = f64::INFINITY;
                for i in 1..n_nodes - 1 {
                    let d = self.node(c, i) - centre;
                    gap = gap.min((d - axis * d.dot(&axis)).norm() - r);
                }
                let slot = p.pulley.index();
                let s = &mut self.state.pulleys[slot];
                s.in_contact = touching;
                s.normal_force = f;
                s.gap = gap;
                self.state.wrap_contact[slot] = ts.paths[c].pulleys[k].in_contact;
            }
            self.state.tension[c] = t;
        }
        let tau = self.bopts.stretch_tau;
        let a = if tau > 0.0 { dt / (tau + dt) } else { 1.0 };
        for c in 0..2 {
            let t = self.state.tension[c];
            let ch = &mut self.chains[c];
            ch.tension_filtered += a * (t - ch.tension_filtered);
        }
        self.state.theta = ts.theta;
        self.state.theta_dot = ts.theta_dot;
        self.state.t = ts.t;
        let o = self.twin.options();
        self.state.theta_sensed = o.sensors.sense(&ts.theta, o.seed, ts.t);
        if self.prescribed.is_some_and(|p| !p.settling) {
            let spool = self.twin.body_pose(0);
            let span = [0, 1]
                .map(|c| ((spool * self.chains[c].spool_local).coords - self.node(c, 1)).norm());
            let s = self.state;
            if let Some(p) = &mut self.prescribed {
                let st = &mut p.stats;
                for c in 0..2 {
                    st.max_length_err[c] =
                        st.max_length_err[c].max((s.path_length[c] - s.wrap_length[c]).abs());
                    let k = st.steps as f64;
                    st.tension_mean[c] = (st.tension_mean[c] * k + s.tension[c]) / (k + 1.0);
                    let tr = &mut st.tension_range[c];
                    if s.tension[c] < tr[0] {
                        tr[0] = s.tension[c];
                        st.tension_extreme_t[c][0] = s.t;
                    }
                    if s.tension[c] > tr[1] {
                        tr[1] = s.tension[c];
                        st.tension_extreme_t[c][1] = s.t;
                    }
                    let sr = &mut st.span_range[c];
                    sr[0] = sr[0].min(span[c]);
                    sr[1] = sr[1].max(span[c]);
                }
                if s.tension[1] > 0.0 && !s.pulleys[Pulley::F.index()].in_contact {
                    st.f_lift_steps += 1;
                }
                st.steps += 1;
            }
        }
    }

    /// The figures of a prescribed-motion run so far (`None` for a closed-loop bead twin).
    pub fn chain_stats(&self) -> Option<ChainStats> {
        self.prescribed.map(|p| p.stats)
    }

    /// One step of prescribed motion (a twin built by [`BeadTwin::prescribed`]): the kinematic
    /// joints move to θ in this step, each chain's spool-end bead is pulled toward its spool
    /// point by `tension` (N), Rapier steps the chains over the pulleys, and the wrap model is
    /// evaluated at the new pose for the cross-check. No allocation.
    pub fn drive(&mut self, theta: &[f64; 3], tension: &[f64; 2]) -> Result<(), TwinError> {
        const Q: [&str; 5] = ["theta[0]", "theta[1]", "theta[2]", "tension A", "tension B"];
        for (k, v) in theta.iter().chain(tension.iter()).enumerate() {
            if !v.is_finite() {
                return Err(TwinError::NonFinite {
                    quantity: Q[k],
                    value: *v,
                    t: self.state.t,
                });
            }
        }
        let Some(p) = &mut self.prescribed else {
            return Err(TwinError::Model(
                "drive needs a bead twin built for prescribed motion".into(),
            ));
        };
        p.tension = *tension;
        let ramp = if p.settling {
            (self.state.t / SPOOL_RAMP_S).min(1.0)
        } else {
            1.0
        };
        let tension = &[tension[0] * ramp, tension[1] * ramp];
        let dt = self.twin.dt();
        let spool = self.twin.body_pose(0);
        let (m, d) = self.twin.split_mut();
        stages::prescribe_joints(m, d, theta)?;
        let w = self.twin.world_mut();
        for (c, ch) in self.chains.iter().enumerate() {
            let s = (spool * ch.spool_local).coords;
            let pull =
                |x1: Vector3<f64>| (s - x1) / (s - x1).norm().max(1e-9) * tension[c].max(0.0);
            if let Some(sb) = ch.soft.and_then(|h| w.soft_bodies.get_mut(h)) {
                let f = pull(from_rapier_vec(sb.particle_position(0)));
                sb.reset_forces(false);
                sb.add_particle_force(0, to_rapier_vec(&f), true);
            } else if let Some(rb) = ch.beads.first().and_then(|h| w.bodies.get_mut(*h)) {
                let f = pull(from_rapier_vec(rb.translation()));
                rb.reset_forces(false);
                rb.add_force(to_rapier_vec(&f), true);
            }
        }
        w.step();
        let (m, d) = self.twin.split_mut();
        stages::sync_kinematics(m, d, dt)?;
        self.measure();
        self.check_finite()
    }

    /// One physics step with motor commands ω_c (rad/s).
    pub fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), TwinError> {
        for (k, w) in omega_c.iter().enumerate() {
            if !w.is_finite() {
                return Err(TwinError::NonFinite {
                    quantity: ["omega_c[0]", "omega_c[1]", "omega_c[2]"][k],
                    value: *w,
                    t: self.state.t,
                });
            }
        }
        let dt = self.twin.dt();
        let (m, d) = self.twin.split_mut();
        let speeds = stages::motors(m, d, omega_c);
        stages::set_waist_rate(m, d, m.i0 * speeds.mean[0]);
        for c in 0..2 {
            let ch = &mut self.chains[c];
            ch.rest -= speeds.mean[1 + c] * ch.ir * dt;
            self.state.rest_length[c] = ch.rest;
        }
        self.set_lengths();
        self.twin.world_mut().step();
        self.state.omega = speeds.omega;
        let (m, d) = self.twin.split_mut();
        stages::sync_kinematics(m, d, dt)?;
        self.measure();
        self.check_finite()
    }

    fn check_finite(&self) -> Result<(), TwinError> {
        let s = &self.state;
        let vals = [
            ("theta[0]", s.theta[0]),
            ("theta[1]", s.theta[1]),
            ("theta[2]", s.theta[2]),
            ("tension A", s.tension[0]),
            ("tension B", s.tension[1]),
            ("path length A", s.path_length[0]),
            ("path length B", s.path_length[1]),
        ];
        for (q, v) in vals {
            if !v.is_finite() {
                return Err(TwinError::NonFinite {
                    quantity: q,
                    value: v,
                    t: s.t,
                });
            }
        }
        Ok(())
    }
}
