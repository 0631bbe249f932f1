//! [`TwinData`]: everything one step of the twin changes, cloneable for snapshots.

use super::dynamics::{JointSpace, LinkMasses};
use super::events::{EventBuffer, TwinEvent};
use super::hook::{HookLoad, HookedPayload};
use super::kinematics::LinkFrames;
use super::loads::{StepStart, StructureLoads};
use super::{CableSummary, TwinState};
use crate::cable::CableRoute;
use crate::motor::Motors;
use lsms_control::{Cable, Pulley};
use nalgebra::{Isometry3, Vector3};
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
/// formed from the path, [`super::forces::for_each_node`]).
#[derive(Clone, Debug)]
pub(crate) struct CableData {
    pub route: CableRoute,
    pub cut: bool,
    /// ∂ℓ/∂θ_j (m/rad).
    pub grad: [f64; 3],
    /// The spool exit point and the attachment point in {G} (m).
    pub anchors: [Vector3<f64>; 2],
}

/// The path the multibody stage takes in one step ([`super::stages::choose_step_path`] decides).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepPath {
    /// The direct joint-space step ([`super::direct`]).
    Direct,
    /// Rapier's whole pipeline, with the joint-limit constraints that can act.
    Pipeline,
}

/// How many steps of a run took each path of the multibody stage ([`TwinData::step_paths`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct StepPathCounts {
    /// Steps taken by the direct joint-space step.
    pub direct: u64,
    /// Steps taken by Rapier's pipeline.
    pub pipeline: u64,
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
    /// M(θ), h and Q_g of the pose at the start of the current step ([`super::stages::cable_forces`]).
    pub(crate) joint_space: JointSpace,
    /// The path of the current step's multibody stage ([`super::stages::choose_step_path`]).
    pub(crate) path: StepPath,
    /// The steps each path took since the data was made ([`super::stages::multibody`] counts).
    pub(crate) step_paths: StepPathCounts,
    /// Whether Rapier's multibody (joint coordinates and velocities, links, bodies) lags the state's
    /// θ and θ̇: the direct step keeps those and the poses itself, and
    /// [`super::stages::sync_bodies`] brings Rapier's up to date when something needs it.
    pub(crate) bodies_stale: bool,
    pub(crate) events: EventBuffer,
    /// Mass properties of kingpost, arm and forearm, the payload at K included in the forearm's:
    /// data, not model, because a fault can drop the payload ([`super::inject::drop_payload`]).
    pub(crate) links: LinkMasses,
    /// The payload hanging at K now (kg).
    pub(crate) payload_kg: f64,
    /// Encoder readings frozen by a fault ([`super::inject::freeze_encoder`]), per joint.
    pub(crate) encoder_stuck: [Option<f64>; 3],
    /// The payload on the hook, if one is ([`super::hook`]).
    pub(crate) hook: Option<HookedPayload>,
    /// The sling's pull on K at the current step's start ([`super::stages::hook`]).
    pub(crate) hook_load: HookLoad,
    /// The current step's start, kept for its loads ([`super::loads`]), when they are asked for.
    pub(crate) step_start: Option<StepStart>,
    /// The loads on the structure over the last step, when they are asked for.
    pub(crate) loads: Option<StructureLoads>,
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

    /// How many steps took the direct path and how many Rapier's pipeline since the data was made
    /// (a clone carries the counts on).
    pub fn step_paths(&self) -> StepPathCounts {
        self.step_paths
    }

    /// The payload hanging at K now (kg): the model's, until a fault drops it.
    pub fn payload_kg(&self) -> f64 {
        self.payload_kg
    }

    /// The loads on the structure over the last step ([`super::loads`]), if the options ask for
    /// them.
    pub fn structure_loads(&self) -> Option<StructureLoads> {
        self.loads
    }

    /// The payload on the hook and the forces on it in the last step, if one is ([`super::hook`]).
    pub fn hooked(&self) -> Option<HookedPayload> {
        self.hook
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
