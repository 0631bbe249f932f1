//! [`TwinData`]: everything one step of the twin changes, cloneable for snapshots.

use super::direct::{JointSpace, Transform};
use super::events::EventBuffer;
use super::stages::for_each_node;
use super::{AppliedForce, CableSummary, TwinEvent, TwinModel, TwinState, MAX_NODES};
use crate::cable::CableRoute;
use crate::motor::Motors;
use lsms_control::{Cable, Pulley};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::pipeline::{CollisionPipeline, PhysicsPipeline, PhysicsWorld};

/// The Rapier world of one run. Rapier's sets (bodies, colliders, joints, islands, broad and narrow
/// phase) are plain data and cloned; its pipelines are per-step workspaces and start fresh in a clone.
pub struct World(pub PhysicsWorld);

impl Clone for World {
    fn clone(&self) -> Self {
        let w = &self.0;
        World(PhysicsWorld {
            gravity: w.gravity,
            integration_parameters: w.integration_parameters,
            physics_pipeline: PhysicsPipeline::new(),
            collision_pipeline: CollisionPipeline::new(),
            islands: w.islands.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
            soft_bodies: w.soft_bodies.clone(),
            ccd_solver: w.ccd_solver.clone(),
        })
    }
}

/// The changing part of one cable: its route over the pulleys (warm-started contact set), whether
/// it was cut, the length gradient and the anchors of the current path (its force nodes are
/// formed from the path, [`super::stages::for_each_node`]).
#[derive(Clone, Debug)]
pub(crate) struct CableData {
    pub route: CableRoute,
    pub cut: bool,
    /// ∂ℓ/∂θ_j (m/rad).
    pub grad: [f64; 3],
    /// The spool exit point and the attachment point in {G} (m).
    pub anchors: [Vector3<f64>; 2],
}

/// The link frames of the current pose: rotation matrices R_b, joint axes a_j = R_j ẑ (each
/// revolute joint turns about its child body's z axis) and joint origins o_j, from θ by the direct
/// step's kinematics ([`super::direct::link_frames`]) or from Rapier's body poses ([`LinkFrames::of`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LinkFrames {
    /// R_b of kingpost, arm and forearm in {G}.
    pub rot: [Matrix3<f64>; 3],
    /// a_j in {G} (unit).
    pub axis: [Vector3<f64>; 3],
    /// o_j in {G} (m).
    pub origin: [Vector3<f64>; 3],
}

impl LinkFrames {
    /// The frames of the body poses `poses`.
    pub fn of(poses: &[Isometry3<f64>; 3]) -> Self {
        Self::from_bodies(&poses.map(|p| Transform::of(&p)))
    }

    /// The frames of the bodies' transforms `bodies`.
    pub fn from_bodies(bodies: &[Transform; 3]) -> Self {
        LinkFrames {
            rot: bodies.map(|b| b.rot),
            axis: bodies.map(|b| b.rot.column(2).into_owned()),
            origin: bodies.map(|b| b.pos),
        }
    }

    /// The pose of body `b` in {G} as an isometry.
    pub fn pose(&self, b: usize) -> Isometry3<f64> {
        let r = Rotation3::from_matrix_unchecked(self.rot[b]);
        Isometry3::from_parts(
            Translation3::from(self.origin[b]),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    /// The point `p` of body `b`'s frame in {G}: R_b p + o_b.
    #[inline]
    pub fn point(&self, b: usize, p: &Point3<f64>) -> Vector3<f64> {
        self.rot[b] * p.coords + self.origin[b]
    }
}

/// Everything a step of the twin changes: the Rapier world, motor states, link
/// frames, the state snapshot, the cables' paths and force nodes, events. `Clone`: a copy taken mid-run and
/// put back continues bit-identically. Make one with [`super::TwinModel::make_data`].
#[derive(Clone)]
pub struct TwinData {
    pub(crate) world: World,
    pub(crate) motors: Motors,
    /// Frames of kingpost {0}, arm {1}, forearm {2} in {G} (set in `stages::read_joints`).
    pub(crate) frames: LinkFrames,
    pub(crate) state: TwinState,
    pub(crate) cables: [CableData; 2],
    pub(crate) at_limit: [bool; 3],
    /// M(θ) and Q_g of the pose at the start of the current step (stage 2).
    pub(crate) joint_space: JointSpace,
    /// Whether the current step's multibody stage takes the direct path (stage 2 decides).
    pub(crate) direct: bool,
    /// Whether Rapier's multibody (joint coordinates and velocities, links, bodies) lags the state's
    /// θ and θ̇: the direct step keeps those and the poses itself, and
    /// [`super::stages::sync_bodies`] brings Rapier's up to date when something needs it.
    pub(crate) bodies_stale: bool,
    pub(crate) events: EventBuffer,
    /// Mass (kg) of kingpost, arm and forearm, the payload at K included in the forearm's: data,
    /// not model, because a fault can drop the payload ([`super::inject::drop_payload`]).
    pub(crate) mass: [f64; 3],
    /// Centres of mass of the three bodies in their own frames (payload included).
    pub(crate) com_local: [Point3<f64>; 3],
    /// Inertias about the centres of mass in the bodies' frames (payload included) (kg m²).
    pub(crate) inertia_local: [Matrix3<f64>; 3],
    /// The payload hanging at K now (kg).
    pub(crate) payload_kg: f64,
    /// Encoder readings frozen by a fault ([`super::inject::freeze_encoder`]), per joint.
    pub(crate) encoder_stuck: [Option<f64>; 3],
}

impl TwinData {
    /// The state after the last step.
    pub fn state(&self) -> &TwinState {
        &self.state
    }

    /// Events of the last step (or of the last placement).
    pub fn events(&self) -> &[TwinEvent] {
        self.events.as_slice()
    }

    /// The forces `cable` of the crane `m` exerts on the bodies in the current state (they sum to
    /// zero): its path's force nodes (per unit tension) times its tension, formed when asked for.
    pub fn cable_forces(
        &self,
        m: &TwinModel,
        cable: Cable,
    ) -> impl ExactSizeIterator<Item = AppliedForce> {
        let c = cable.index();
        let t = self.state.tension[c];
        let mut nodes = [AppliedForce::ZERO; MAX_NODES];
        let mut n = 0;
        for_each_node(&m.cables[c], self, c, |body, point, force| {
            nodes[n] = AppliedForce {
                body,
                point: *point,
                force: force * t,
            };
            n += 1;
        });
        nodes.into_iter().take(n)
    }

    /// ∂ℓ/∂θ_j of `cable` at the current pose (m/rad), from the path's directions.
    pub fn length_gradient(&self, cable: Cable) -> [f64; 3] {
        self.cables[cable.index()].grad
    }

    /// Pose of body `b` (0 kingpost {0}, 1 arm {1}, 2 forearm {2}) in {G}.
    pub fn body_pose(&self, b: usize) -> Isometry3<f64> {
        self.frames.pose(b)
    }

    /// Cable lengths and spreader contacts of the current state.
    pub fn cable_summary(&self) -> CableSummary {
        let s = &self.state;
        CableSummary {
            length: s.path_length,
            contact: Pulley::SPREADERS.map(|p| s.pulley(p).in_contact),
        }
    }

    /// The payload hanging at K now (kg): the model's, until a fault drops it.
    pub fn payload_kg(&self) -> f64 {
        self.payload_kg
    }

    /// The Rapier world (multibody crane and the wrap model's pulley colliders), read-only.
    pub(crate) fn world(&self) -> &PhysicsWorld {
        &self.world.0
    }

    /// The Rapier world, mutable.
    pub(crate) fn world_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.world.0
    }
}
