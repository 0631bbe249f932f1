//! The bead-chain twin: the same Rapier multibody crane as [`crate::twin`], but each cable is a chain of
//! N small rigid balls ("beads") linked by Rapier rope joints (distance ≤ segment length: a slack
//! segment does not push) over enabled pulley colliders, so that spreader contact emerges in
//! Rapier's narrow phase instead of from the wrap model's geometry.
//!
//! The chains are a cable model of the twin's stage pipeline: their bodies and joints are built into
//! the [`TwinModel`]'s Rapier world once, their state lives in the [`TwinData`]
//! ([`crate::twin::chains`]), and [`crate::twin::step`] advances a model with chains by the stages of
//! [`crate::twin::chain_stages`]. A [`BeadTwin`] pairs such a model with one data.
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

use crate::convert::from_rapier_vec;
use crate::twin::chain_build::{add_chains, check_bead_options, check_prescribed};
use crate::twin::chain_stages::{self, node, seg_force, substep_dt};
use crate::twin::chains::{ChainData, ChainRig};
use crate::twin::{step, TwinData, TwinError, TwinModel, TwinOptions};
use lsms_control::Pulley;
use lsms_model::urdf::CraneModel;
use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::pipeline::PhysicsWorld;
use std::sync::Arc;

pub use crate::twin::chain_build::chain_counts;
pub use crate::twin::chains::{
    BeadContact, BeadOptions, BeadPulley, BeadState, ChainKind, ChainStats, DEFAULT_BEADS,
    KINEMATIC_BEAD_INERTIA, KINEMATIC_DAMPING, KINEMATIC_REFINE, KINEMATIC_SUBSTEPS,
    MAX_SPOOL_ACCEL, SETTLE_S, SPOOL_RAMP_S,
};

/// The bead-chain twin of an LSMS crane (see the module documentation): a twin whose model has
/// the bead chains as its cable model, and one data of it.
#[derive(Clone)]
pub struct BeadTwin {
    model: Arc<TwinModel>,
    data: TwinData,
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
        check_prescribed(&spool_span, &tension)?;
        let bopts = BeadOptions {
            min_bead_inertia: bopts
                .min_bead_inertia
                .max(tension[0].max(tension[1]) / MAX_SPOOL_ACCEL),
            ..bopts
        };
        let mut bt = BeadTwin::build(model, opts, bopts, Some(spool_span), fine)?;
        // Settle at the start pose, then restart the clock at 0.
        let theta = bt.state().theta;
        let steps = (SETTLE_S / bt.dt()).ceil() as usize;
        for _ in 0..steps {
            bt.drive(&theta, &tension)?;
        }
        chain_stages::end_settling(&mut bt.data);
        Ok(bt)
    }

    /// The model with its chains built in ([`add_chains`]) and a fresh data of it.
    fn build(
        model: &CraneModel,
        opts: TwinOptions,
        bopts: BeadOptions,
        lay: Option<[f64; 2]>,
        fine: &[Vec<(f64, f64)>; 2],
    ) -> Result<BeadTwin, TwinError> {
        check_bead_options(&bopts, lay.is_some())?;
        let mut tm = TwinModel::new(model, opts)?;
        add_chains(&mut tm, model, bopts, lay, fine)?;
        let model = Arc::new(tm);
        let data = model.make_data();
        Ok(BeadTwin { model, data })
    }

    /// The model's chains (a bead twin's model always has them).
    fn rig(&self) -> &ChainRig {
        self.model
            .chains
            .as_ref()
            .expect("a bead twin's model holds its chains")
    }

    /// The data's chains (a bead twin's data always has them).
    fn chain_data(&self) -> &ChainData {
        self.data
            .chains
            .as_deref()
            .expect("a bead twin's data holds its chains")
    }

    /// The data's Rapier world, as the last step left it.
    fn world(&self) -> &PhysicsWorld {
        &self.data.rapier.world.0
    }

    /// Physics step (s).
    pub fn dt(&self) -> f64 {
        self.model.dt()
    }

    /// The state after the last step.
    pub fn state(&self) -> &BeadState {
        &self.chain_data().state
    }

    /// Bead radius (m) in use.
    pub fn bead_radius(&self) -> f64 {
        self.rig().bead_radius
    }

    /// Beads per cable (A, B).
    pub fn bead_counts(&self) -> [usize; 2] {
        let ch = &self.rig().chains;
        [ch[0].n, ch[1].n]
    }

    /// The bead options.
    pub fn bead_options(&self) -> &BeadOptions {
        &self.rig().bopts
    }

    /// The end effector K in the forearm frame {2}.
    pub fn k_local(&self) -> Vector3<f64> {
        self.rig().k_local
    }

    /// The model: the multibody crane with the chains in its Rapier world ([`TwinModel::options`],
    /// the joint limits, the ratios).
    pub fn model(&self) -> &Arc<TwinModel> {
        &self.model
    }

    /// The data: the wrap model's state at this twin's pose ([`TwinData::state`], the cross-check)
    /// and the link frames.
    pub fn data(&self) -> &TwinData {
        &self.data
    }

    /// Pose of body `b` (0 kingpost {0}, 1 arm {1}, 2 forearm {2}) in {G}.
    pub fn body_pose(&self, b: usize) -> Isometry3<f64> {
        self.data.body_pose(b)
    }

    /// Set every rest length ℓ0 (m) of cable `c` (0 = A, 1 = B); segments change uniformly
    /// ([`chain_stages::set_chain_rest`]).
    pub fn set_rest_length(&mut self, c: usize, rest: f64) {
        chain_stages::set_chain_rest(&self.model, &mut self.data, c, rest)
    }

    /// Point `i` of cable `c`'s chain in {G}: 0 the spool point, 1..=n the beads (rope:
    /// particles), n + 1 the attachment point.
    fn node(&self, c: usize, i: usize) -> Vector3<f64> {
        node(&self.rig().chains[c], self.world(), &self.data.frames, i)
    }

    /// Bead centre (rope: particle) positions of cable `c` in {G}, spool end first, without the
    /// rope's last particle (attached at the attachment point).
    pub fn bead_positions(&self, c: usize) -> Vec<Vector3<f64>> {
        (1..=self.rig().chains[c].n)
            .map(|i| self.node(c, i))
            .collect()
    }

    /// The chain's points of cable `c` (spool end, the beads, attachment) in {G}.
    pub fn chain_points(&self, c: usize) -> Vec<Vector3<f64>> {
        (0..self.rig().chains[c].n + 2)
            .map(|i| self.node(c, i))
            .collect()
    }

    /// Pulleys of cable `c` in routing order: the pulley, its centre and axis in {G}, and the
    /// radius (m) of the circle the bead centres ride on.
    pub fn pulley_frames(&self, c: usize) -> Vec<(Pulley, Vector3<f64>, Vector3<f64>, f64)> {
        let w = self.world();
        self.rig().chains[c]
            .pulleys
            .iter()
            .map(|(p, col, r)| {
                let cp = w.colliders[*col].position();
                let axis = crate::convert::from_rapier_pose(cp).rotation * Vector3::y();
                (*p, from_rapier_vec(cp.translation), axis, *r)
            })
            .collect()
    }

    /// Narrow-phase contacts of cable `c`'s beads: the pulley, the bead's index (spool end 0), the
    /// manifold's normal on the bead in {G}, its force (N, Σ impulse / dt) and its first contact
    /// point on the pulley side (its local point placed with the collider's stored pose) in {G}.
    /// Diagnostic; allocates.
    pub fn bead_contacts(&self, c: usize) -> Vec<BeadContact> {
        let w = self.world();
        let ch = &self.rig().chains[c];
        let dt = self.dt();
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
                        *p,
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
        let w = self.world();
        let mut v = 0.0f64;
        for ch in &self.rig().chains {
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

    /// Force (N) of every segment of cable `c`, spool to attachment ([`chain_stages`]'s segment
    /// forces: the rope joints', or the rope's edges').
    pub fn segment_tensions(&self, c: usize) -> Vec<f64> {
        let ch = &self.rig().chains[c];
        let n = if ch.soft.is_some() {
            ch.n
        } else {
            ch.segs.len()
        };
        let sub = substep_dt(&self.model, self.rig());
        (0..n)
            .map(|k| seg_force(ch, self.world(), sub, k))
            .collect()
    }

    /// Distances (m) of cable `c`'s anchor bodies from the spool point and from the attachment
    /// point (the spherical pins' drift).
    pub fn pin_drift(&self, c: usize) -> [f64; 2] {
        let w = self.world();
        let ch = &self.rig().chains[c];
        let s = (self.body_pose(0) * ch.spool_local).coords;
        let e = (self.body_pose(ch.end_body) * ch.end_local).coords;
        [
            (from_rapier_vec(w.bodies[ch.anchors[0]].translation()) - s).norm(),
            (from_rapier_vec(w.bodies[ch.anchors[1]].translation()) - e).norm(),
        ]
    }

    /// The figures of a prescribed-motion run so far (`None` for a closed-loop bead twin).
    pub fn chain_stats(&self) -> Option<ChainStats> {
        self.rig()
            .prescribed
            .then_some(self.chain_data().prescribed.stats)
    }

    /// One step of prescribed motion (a twin built by [`BeadTwin::prescribed`]):
    /// [`chain_stages::drive`]. No allocation.
    pub fn drive(&mut self, theta: &[f64; 3], tension: &[f64; 2]) -> Result<(), TwinError> {
        chain_stages::drive(&self.model, &mut self.data, theta, tension)
    }

    /// One physics step with motor commands ω_c (rad/s): the stage pipeline with the bead chains
    /// as its cable model ([`crate::twin::step`], [`chain_stages::step`]). No allocation.
    pub fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), TwinError> {
        step(&self.model, &mut self.data, omega_c)
    }
}
