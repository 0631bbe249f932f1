//! [`TwinModel`]: what is fixed for one crane and one set of options ([`super::build`] makes it
//! from the URDF).

use super::chains::ChainRig;
use super::data::TwinData;
use super::dynamics::{with_payload, LinkMasses};
use super::kinematics::Transform;
use super::TwinOptions;
use crate::cable::MAX_PULLEYS;
use lsms_control::{Cable, Joint, Pulley};
use nalgebra::{Matrix3, Point3, Vector3};
use rapier3d_f64::dynamics::{MultibodyJointHandle, RigidBodyHandle};
use rapier3d_f64::geometry::ColliderHandle;
use std::borrow::Cow;

/// Gain (N m s/rad) of Rapier's implicit, force-based waist velocity servo; its torque saturates at
/// the URDF waist joint's effort limit.
pub(crate) const WAIST_SERVO_GAIN: f64 = 1.0e7;

/// The fixed part of one cable's rig: anchors, routing pulleys, material, spool.
#[derive(Clone, Debug)]
pub(crate) struct CableRig {
    pub name: Cable,
    pub spool_local: Point3<f64>,
    /// Body (joint index of its frame) that carries the attachment point.
    pub end_body: usize,
    pub end_local: Point3<f64>,
    /// Number of routing pulleys.
    pub n: usize,
    pub pulley: [Pulley; MAX_PULLEYS],
    pub pulley_body: [usize; MAX_PULLEYS],
    pub pulley_collider: [ColliderHandle; MAX_PULLEYS],
    /// Each pulley's centre on its carrier body (its collider's origin).
    pub pulley_centre_local: [Point3<f64>; MAX_PULLEYS],
    /// The cable plane's normal on the first pulley's carrier body: that pulley's axis (its
    /// collider's local y, parry's cylinder axis), unit.
    pub normal_local: Vector3<f64>,
    /// Each pulley's radius (m), as its collider has it.
    pub pulley_radius: [f64; MAX_PULLEYS],
    pub ea: f64,
    pub damping: f64,
    /// i r of Eq. (13) (m per motor rad).
    pub ir: f64,
    /// α of the implicit tensions ([`super::forces`]): the spring acts at the stretch s + α dt ṡ⁺.
    /// Semi-implicit Euler with an implicit damper c and an explicit spring k is stable for every
    /// mode when dt ≤ 2τ, τ = c/EA (a mode of frequency ω needs ω² dt (dt − 2τ') < 4, τ' = τ + α dt);
    /// α = clamp(1 − 2τ/dt, 0, 1) is 0 there and keeps τ' ≥ dt/2 beyond. An implicit spring adds
    /// the numerical damping α EA dt / ℓ0, the twin's largest step error at the URDF's cable (5× the
    /// rest at 400 Hz, measured with `examples/step_error.rs`).
    pub spring_implicitness: f64,
    /// τ = c/EA (s), the cable's damping time.
    pub tau: f64,
}

impl CableRig {
    /// "F, H, I": the routing pulleys (error messages only).
    pub fn pulley_list(&self) -> String {
        self.pulley[..self.n]
            .iter()
            .map(|p| p.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Everything about a twin that does not change while it runs: options, time step, masses and
/// inertias (payload included), joint limits, the cable rigs, the Rapier handles, and a template
/// [`TwinData`] at the initial pose. Immutable and `Send + Sync`.
pub struct TwinModel {
    pub(crate) opts: TwinOptions,
    pub(crate) dt: f64,
    pub(crate) i0: f64,
    pub(crate) bodies: [RigidBodyHandle; 3],
    pub(crate) joints: [MultibodyJointHandle; 3],
    pub(crate) link_ids: [usize; 3],
    pub(crate) assembly: [usize; 3],
    pub(crate) limits: [[f64; 2]; 3],
    /// Each joint's URDF frame in its parent body F_k: the child body's pose is parent · F_k · R_z(θ_k),
    /// the parent of the waist being the fixed base at the origin (Rapier's revolute joint turns
    /// about x of its frames f1 = F_k A, f2 = A, A turning x onto z: parent · f1 · R_x(θ) · f2⁻¹ is
    /// the same pose).
    pub(crate) joint_frames: [Transform; 3],
    /// The waist servo's torque limit (N m): the URDF waist effort, unbounded if the URDF gives 0.
    pub(crate) waist_effort: f64,
    /// The compliance coefficient of Rapier's joint friction constraint at dt (the waist joint's
    /// softness), used by the direct step.
    pub(crate) friction_cfm: f64,
    /// Mass properties of kingpost, arm and forearm, the configured payload (`opts.payload_kg`) at K
    /// included in the forearm's: the dispersed crane's, in one place ([`TwinModel::link_masses`]).
    pub(crate) links: LinkMasses,
    /// The forearm's own mass (kg), centre of mass and inertia (its link frame), without payload.
    pub(crate) forearm_bare: (f64, Point3<f64>, Matrix3<f64>),
    /// K in the forearm frame {2}, where the payload hangs.
    pub(crate) payload_local: Point3<f64>,
    /// The sling's rest length from K to a hooked payload (m): the crane's end effector's
    /// (`lsms_model::EndEffector::sling_m`).
    pub(crate) sling_m: f64,
    pub(crate) cables: [CableRig; 2],
    /// The data [`TwinModel::make_data`] clones: at rest at the initial pose, no step taken.
    pub(super) template: TwinData,
    /// The bead chains, when they are the cable model ([`super::chains::ChainRig`]).
    pub(crate) chains: Option<ChainRig>,
}

const _: () = {
    const fn shareable<T: Send + Sync>() {}
    shareable::<TwinModel>();
};

impl TwinModel {
    /// A fresh data at rest at the initial pose: a clone of the model's template.
    pub fn make_data(&self) -> TwinData {
        self.template.clone()
    }

    /// Physics time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The options the model was built with.
    pub fn options(&self) -> &TwinOptions {
        &self.opts
    }

    /// Waist gear ratio i0 (Eq. 18).
    pub fn waist_ratio(&self) -> f64 {
        self.i0
    }

    /// i r of `cable` (Eq. 13): cable length paid out per motor radian (m/rad).
    pub fn spool_ratio(&self, cable: Cable) -> f64 {
        self.cables[cable.index()].ir
    }

    /// The joint limits [lower, upper] (rad) of the URDF.
    pub fn joint_limits(&self, joint: Joint) -> [f64; 2] {
        self.limits[joint.index()]
    }

    /// Mass (kg) and world centre of mass of body `b` (0 kingpost, 1 arm, 2 forearm with payload) in
    /// the state of `data`.
    pub fn body_mass(&self, data: &TwinData, b: usize) -> (f64, Vector3<f64>) {
        let links = self.link_masses(data.payload_kg);
        (links.mass[b], data.frames.point(b, &links.com_local[b]))
    }

    /// The links' mass properties with `payload_kg` hanging at K: the model's own for the configured
    /// payload (borrowed, so the step copies nothing), else the bare forearm with the payload's point
    /// mass added (`with_payload`, the parallel-axis theorem), as after a fault dropped it or a
    /// mission hung another.
    #[inline]
    pub(crate) fn link_masses(&self, payload_kg: f64) -> Cow<'_, LinkMasses> {
        if payload_kg == self.opts.payload_kg {
            return Cow::Borrowed(&self.links);
        }
        let mut links = self.links;
        let (mass, com, inertia) = self.forearm_bare;
        let (mass, com, inertia) = if payload_kg > 0.0 {
            let (mt, c, i) = with_payload(
                mass,
                &com.coords,
                &inertia,
                &self.payload_local.coords,
                payload_kg,
            );
            (mt, Point3::from(c), i)
        } else {
            (mass, com, inertia)
        };
        links.mass[2] = mass;
        links.com_local[2] = com;
        links.inertia_local[2] = inertia;
        Cow::Owned(links)
    }

    /// Rigid-body handles of kingpost, arm, forearm in every data's world.
    pub(crate) fn body_handles(&self) -> [RigidBodyHandle; 3] {
        self.bodies
    }

    /// Cable `c`'s fixed rig.
    pub(crate) fn cable(&self, c: Cable) -> &CableRig {
        &self.cables[c.index()]
    }
}
