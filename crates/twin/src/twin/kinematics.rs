//! The crane's kinematics: rigid [`Transform`]s, the [`LinkFrames`] of a pose (rotation matrices,
//! joint axes and origins of kingpost, arm and forearm), and those frames from the joint angles θ
//! ([`link_frames`], Rapier's revolute-joint forward kinematics composed with rotation matrices).
//!
//! Nothing here allocates: every quantity is a fixed-size nalgebra matrix.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A rigid transform x ↦ R x + t held as a rotation matrix and a translation, as the direct step's
/// kinematics composes them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Transform {
    /// R.
    pub rot: Matrix3<f64>,
    /// t (m).
    pub pos: Vector3<f64>,
}

impl Transform {
    /// x ↦ x.
    pub const IDENTITY: Transform = Transform {
        rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        pos: Vector3::new(0.0, 0.0, 0.0),
    };

    /// The transform of the isometry `iso`.
    pub fn of(iso: &Isometry3<f64>) -> Self {
        Transform {
            rot: *iso.rotation.to_rotation_matrix().matrix(),
            pos: iso.translation.vector,
        }
    }

    /// self ∘ other: x ↦ R_s (R_o x + t_o) + t_s.
    #[inline]
    fn then(&self, other: &Transform) -> Transform {
        Transform {
            rot: self.rot * other.rot,
            pos: self.rot * other.pos + self.pos,
        }
    }

    /// self ∘ R_z(θ), R_z(θ) = [[c, −s, 0], [s, c, 0], [0, 0, 1]]: columns (c R e0 + s R e1,
    /// c R e1 − s R e0, R e2).
    #[inline]
    fn rotated_about_z(&self, theta: f64) -> Transform {
        let (s, c) = theta.sin_cos();
        let (r0, r1) = (self.rot.column(0), self.rot.column(1));
        Transform {
            rot: Matrix3::from_columns(&[
                r0 * c + r1 * s,
                r1 * c - r0 * s,
                self.rot.column(2).into_owned(),
            ]),
            pos: self.pos,
        }
    }
}

/// The link frames of the current pose: rotation matrices R_b, joint axes a_j = R_j ẑ (each
/// revolute joint turns about its child body's z axis) and joint origins o_j, from θ
/// ([`link_frames`]) or from Rapier's body poses ([`LinkFrames::of`]).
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

/// Frames in {G} of kingpost, arm and forearm at joint angles θ: parent · F_k · R_z(θ_k) per joint
/// (F_k = `joint_frames[k]`, the joint's frame in its parent, the model's `joint_frames`), from the
/// fixed base at the origin: the poses of Rapier's multibody forward kinematics, composed with
/// rotation matrices where Rapier composes quaternions.
pub(crate) fn link_frames(joint_frames: &[Transform; 3], theta: &[f64; 3]) -> LinkFrames {
    let mut bodies = [Transform::IDENTITY; 3];
    for k in 0..3 {
        let frame = &joint_frames[k];
        // The waist's parent is the base at the origin: its frame is the joint frame in {G}.
        let joint = if k == 0 {
            *frame
        } else {
            bodies[k - 1].then(frame)
        };
        bodies[k] = joint.rotated_about_z(theta[k]);
    }
    LinkFrames::from_bodies(&bodies)
}
