//! The bead chains as a cable model of the twin's stage pipeline: their options, their part of the
//! [`super::TwinModel`] (`ChainRig`: the chains' bodies and joints, built into the model's Rapier
//! world once) and of the [`super::TwinData`] (`ChainData`: rest lengths, filtered tensions and
//! the [`BeadState`] they report), advanced by the stages of [`super::chain_stages`]. The public
//! handle is [`crate::beads::BeadTwin`]; the model is described there.

use lsms_control::Pulley;
use nalgebra::{Point3, Vector3};
use rapier3d_f64::dynamics::{ImpulseJointHandle, RigidBodyHandle, SoftBodyHandle};
use rapier3d_f64::geometry::ColliderHandle;

/// Default number of beads of the longer cable: the smallest N of the studies in docs/beads.md whose
/// static pose and path lengths meet the wrap-model targets (0.1°, 2 mm), with 16 substeps × 2 PGS.
pub const DEFAULT_BEADS: usize = 192;

/// Options of the bead chains of a [`BeadTwin`](crate::beads::BeadTwin).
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
    /// pulley along the motion (the stretches [`BeadTwin::prescribed_refined`](crate::beads::BeadTwin::prescribed_refined) is given), which
    /// divides the chordal swing of the tension (∝ s²) by its square; 1 = uniform.
    pub refine: usize,
}

/// The chain a [`BeadTwin`](crate::beads::BeadTwin) models each cable with.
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
/// tension asks for more, [`BeadTwin::prescribed`](crate::beads::BeadTwin::prescribed) raises the beads' inertia to T/this. Measured on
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

/// One narrow-phase contact of a bead ([`BeadTwin::bead_contacts`](crate::beads::BeadTwin::bead_contacts)): the pulley, the bead's index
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

/// Figures of a prescribed-motion run of a chain twin ([`BeadTwin::prescribed`](crate::beads::BeadTwin::prescribed)), kept step by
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
    pub(crate) fn new() -> ChainStats {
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

/// Prescribed motion ([`BeadTwin::prescribed`](crate::beads::BeadTwin::prescribed)): the spool tensions and the run's figures.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PrescribedMode {
    /// Whether the twin is still settling at its start pose (spool ramp on, no stats).
    pub settling: bool,
    /// The spool tensions (N) of A, B last asked for.
    pub tension: [f64; 2],
    /// The run's figures from the end of the settling on.
    pub stats: ChainStats,
}

/// One bead chain: its bodies and joints in the model's Rapier world and its fixed figures.
#[derive(Clone, Debug)]
pub(crate) struct Chain {
    /// Beads (rope: edges) of the chain.
    pub n: usize,
    /// The anchor bodies pinned at the spool point and at the attachment point.
    pub anchors: [RigidBodyHandle; 2],
    /// The beads, spool end first (empty for the rope).
    pub beads: Vec<RigidBodyHandle>,
    /// The rope joints, spool segment first (empty for the rope).
    pub segs: Vec<ImpulseJointHandle>,
    /// The rope ([`ChainKind::Rope`]): n + 1 particles on n edges, the last attached to anchor 1.
    pub soft: Option<SoftBodyHandle>,
    /// The spool point in the kingpost frame {0}.
    pub spool_local: Point3<f64>,
    /// The body (1 arm, 2 forearm) of the attachment.
    pub end_body: usize,
    /// The attachment point in its body's frame.
    pub end_local: Point3<f64>,
    /// The spool's gear ratio times drum radius, i r (m/rad).
    pub ir: f64,
    /// The cable's axial stiffness EA (N).
    pub ea: f64,
    /// The pulleys the chain can touch: the pulley, its bead-side collider, and the radius (m) of
    /// the circle the bead centres ride on.
    pub pulleys: Vec<(Pulley, ColliderHandle, f64)>,
    /// Prescribed motion, refined chain: each chain segment's share of the chain's length
    /// (segment k + 1 of `segs`), empty for a uniform chain.
    pub seg_share: Vec<f64>,
}

/// The bead chains' part of a [`super::TwinModel`]: what is fixed for the crane's chains.
#[derive(Clone, Debug)]
pub(crate) struct ChainRig {
    /// Chains of A, B.
    pub chains: [Chain; 2],
    /// The options the chains were built with.
    pub bopts: BeadOptions,
    /// Bead (ball) radius (m) in use.
    pub bead_radius: f64,
    /// The end effector K in the forearm frame {2}.
    pub k_local: Vector3<f64>,
    /// Whether the crane's joints are kinematic, driven by [`super::chain_stages::drive`].
    pub prescribed: bool,
}

/// The bead chains' part of a [`super::TwinData`]: what a step of the chains changes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ChainData {
    /// The chains' state after the last step (its rest lengths are the chains' ℓ0).
    pub state: BeadState,
    /// Low-pass filtered tensions (N) of A, B, for the elastic stretch.
    pub tension_filtered: [f64; 2],
    /// Prescribed motion: the spool tensions and the run's figures (unused in the closed loop).
    pub prescribed: PrescribedMode,
}
