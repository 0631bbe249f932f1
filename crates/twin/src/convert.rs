//! The one boundary between nalgebra (the project's math) and glam (the types of Rapier 0.36's API).
//! Every conversion between the two goes through a function of this module.

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};

/// A nalgebra vector as a Rapier (glam) vector.
#[inline]
pub fn to_rapier_vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A Rapier (glam) vector as a nalgebra vector.
#[inline]
pub fn from_rapier_vec(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// A nalgebra isometry as a Rapier pose.
pub fn to_rapier_pose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        to_rapier_vec(&iso.translation.vector),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// A Rapier pose as a nalgebra isometry.
#[inline]
pub fn from_rapier_pose(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    Isometry3::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::new_unchecked(Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

/// A nalgebra 3×3 matrix as a Rapier (glam) matrix.
pub fn to_rapier_mat(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

/// The Rapier pose `a · b` (e.g. a body's pose times a collider's pose on it) as a nalgebra isometry.
#[inline]
pub fn compose_poses(a: &Pose, b: &Pose) -> Isometry3<f64> {
    from_rapier_pose(&(*a * *b))
}
