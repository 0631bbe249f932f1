//! The loads on the structure: the force and moment each joint's parent exerts on its child — the
//! base on the kingpost (the waist bearing: the loads at the kingpost's base), the kingpost on the
//! arm (shoulder), the arm on the forearm (elbow) — by Newton–Euler, inward from the forearm:
//!
//! R_b = m_b a_c,b − F_e,b + R_{b+1},
//! Q_b = c_b × m_b a_c,b + I_b α_b + ω_b × I_b ω_b − M_e,b − o_b × R_b + o_{b+1} × R_{b+1} + Q_{b+1},
//!
//! with F_e,b and M_e,b (about {G}'s origin) the external forces on body b: its weight, the cables'
//! pulls at their nodes (spool exits, pulley tangent points, attachments) and, on the forearm, the
//! sling's pull at K. Q_b is the moment about the joint's origin o_b; its component along the joint
//! axis is what the joint carries about its axis: the waist servo's torque at the waist, zero at
//! the shoulder and elbow, which turn freely (the cables hold them).
//!
//! The external forces are taken at a step's start and the accelerations over the step
//! (θ̈ = (θ̇⁺ − θ̇)/dt), so on a direct step the loads satisfy the twin's own joint-space dynamics.
//! Computed only when [`super::TwinOptions::structure_loads`] asks for it. Nothing here allocates.

use super::dynamics::{body_motion, body_world_inertia, LinkMasses};
use super::kinematics::LinkFrames;
use nalgebra::Vector3;

/// A force and a moment in {G}: what one body exerts on another at a joint.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Wrench {
    /// Force (N).
    pub force: Vector3<f64>,
    /// Moment about the joint's origin (N m).
    pub moment: Vector3<f64>,
}

/// The loads at the three joints, in {G}.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StructureLoads {
    /// Time (s) of the step's end they belong to.
    pub t: f64,
    /// Base on kingpost (waist), kingpost on arm (shoulder), arm on forearm (elbow).
    pub joint: [Wrench; 3],
    /// The joint axes a_j in {G} at the step's start (unit).
    pub axis: [Vector3<f64>; 3],
    /// The joint origins o_j in {G} at the step's start (m).
    pub origin: [Vector3<f64>; 3],
}

impl StructureLoads {
    /// The moment joint `j` carries about its own axis (N m).
    pub fn axial_moment(&self, j: usize) -> f64 {
        self.joint[j].moment.dot(&self.axis[j])
    }

    /// The bending moment at joint `j`: the part of its moment across its axis (N m).
    pub fn bending_moment(&self, j: usize) -> f64 {
        let m = self.joint[j].moment;
        (m - self.axis[j] * m.dot(&self.axis[j])).norm()
    }
}

/// What the loads stage keeps of a step's start: the pose, rates and external forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct StepStart {
    pub frames: LinkFrames,
    pub links: LinkMasses,
    pub theta_dot: [f64; 3],
    /// Per body: the external force and its moment about {G}'s origin, weight included.
    pub external: [(Vector3<f64>, Vector3<f64>); 3],
}

/// Newton–Euler inward (module docs) at the pose, rates and external forces of `s`, with the joint
/// accelerations θ̈ = `theta_ddot`.
pub(crate) fn reactions(s: &StepStart, theta_ddot: &[f64; 3], t: f64) -> StructureLoads {
    let bm = body_motion(&s.links, &s.frames, &s.theta_dot);
    let (axes, origins) = (s.frames.axis, s.frames.origin);
    let mut out = StructureLoads {
        t,
        axis: axes,
        origin: origins,
        ..StructureLoads::default()
    };
    // The θ̈ terms: α_b += Σ_{j≤b} a_j θ̈_j, a_c,b += Σ_{j≤b} (a_j × (c_b − o_j)) θ̈_j.
    let mut child = Wrench::default();
    let mut child_origin = Vector3::zeros();
    for b in (0..3).rev() {
        let c = bm.coms[b];
        let mut alpha = bm.alpha[b];
        let mut acc = bm.com_acc[b];
        for j in 0..b + 1 {
            alpha += axes[j] * theta_ddot[j];
            acc += axes[j].cross(&(c - origins[j])) * theta_ddot[j];
        }
        let inertia = body_world_inertia(&s.links, &s.frames, b);
        let w = bm.omega[b];
        let m_acc = acc * s.links.mass[b];
        let (fe, me) = s.external[b];
        let force = m_acc - fe + child.force;
        let moment = c.cross(&m_acc) + inertia * alpha + w.cross(&(inertia * w))
            - me
            - origins[b].cross(&force)
            + child_origin.cross(&child.force)
            + child.moment;
        out.joint[b] = Wrench { force, moment };
        child = out.joint[b];
        child_origin = origins[b];
    }
    out
}
