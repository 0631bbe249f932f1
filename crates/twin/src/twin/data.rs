//! [`TwinData`]: everything one step of the twin changes, cloneable for snapshots.

use super::chains::ChainData;
use super::dynamics::JointSpace;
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
use std::sync::Arc;

/// Rapier's world (bodies, colliders, joints, islands, broad and narrow phase) as a copy of the
/// model's, built once per model ([`super::TwinModel::new`]). Its sets are plain data and cloned;
/// its pipelines are per-step workspaces and start fresh in a clone.
pub(crate) struct World(pub PhysicsWorld);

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

/// The joint state a Rapier workspace's multibody holds: what it was last loaded with from the
/// data's state, or read back into it ([`RapierWorkspace::holds`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Loaded {
    /// θ (rad).
    pub theta: [f64; 3],
    /// θ̇ (rad/s).
    pub theta_dot: [f64; 3],
}

/// What a data needs of Rapier: the model's world, shared until the data first writes to it (the
/// pipeline path, a placement, the bead chains), then its own copy ([`Arc::make_mut`]). It is not
/// a home of the joint state: the data's [`TwinState`] is, and [`super::stages::rapier_world`]
/// loads θ, θ̇ and the payload into it whenever they differ from what it holds. A clone of a data
/// that never stepped Rapier shares the model's world.
#[derive(Clone)]
pub(crate) struct RapierWorkspace {
    pub world: Arc<World>,
    /// The joint state the world's multibody holds (`None` before the first placement).
    pub holds: Option<Loaded>,
    /// The payload at K in the forearm body's mass properties (kg).
    pub payload_kg: f64,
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

/// Everything a step of the twin changes: motor states, the [`TwinState`] (the one home of θ and
/// θ̇), the link frames of its pose, the cables' paths and force nodes, events, and the Rapier
/// workspace of the steps Rapier takes. `Clone`: a copy taken mid-run and
/// put back continues bit-identically. Make one with [`super::TwinModel::make_data`].
#[derive(Clone)]
pub struct TwinData {
    pub(crate) rapier: RapierWorkspace,
    pub(crate) motors: Motors,
    /// Frames of kingpost {0}, arm {1}, forearm {2} in {G} at the state's θ, set by the stage that
    /// set θ: from θ on the direct path ([`super::kinematics::link_frames`]), from Rapier's bodies
    /// where Rapier moved the crane ([`super::stages::read_rapier`]).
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
    pub(crate) events: EventBuffer,
    /// The cable wrench on each body of the coming pipeline step, as a force and a torque about
    /// the body's centre of mass: set by [`super::stages::cable_forces`] on the pipeline path
    /// only, and read by the multibody stage on that path.
    pub(crate) wrench: [(Vector3<f64>, Vector3<f64>); 3],
    /// The payload hanging at K now (kg); the links' mass properties follow from it
    /// ([`super::TwinModel::link_masses`]).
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
    /// The bead chains' state, when they are the cable model ([`super::chains::ChainData`]).
    pub(crate) chains: Option<Box<ChainData>>,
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
}
