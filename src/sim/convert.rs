//! The one boundary between the crate's nalgebra types and rapier's glam types (rapier3d-f64
//! 0.36 does its math in glam `DVec3`/`DQuat`/`DMat3`; everything else in the crate uses
//! nalgebra).
//!
//! Owns: every conversion between the two, so that no other file of `sim` spells a component
//! copy. All conversions are exact (component copies, no arithmetic); the quaternion order
//! differs (glam `xyzw`, nalgebra `w, i, j, k`) and is handled here only.
//!
//! May use: rapier3d-f64's math types, nalgebra.

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};

/// nalgebra vector → rapier vector.
pub(crate) fn to_rapier_vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// rapier vector → nalgebra vector.
pub(crate) fn to_na_vec(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra unit quaternion → rapier rotation.
pub(crate) fn to_rapier_rot(q: &UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

/// nalgebra isometry → rapier pose.
pub(crate) fn to_rapier_pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from_parts(
        to_rapier_vec(&iso.translation.vector),
        to_rapier_rot(&iso.rotation),
    )
}

/// rapier pose → nalgebra isometry.
pub(crate) fn to_na_iso(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::from_quaternion(Quaternion::new(
            p.rotation.w,
            p.rotation.x,
            p.rotation.y,
            p.rotation.z,
        )),
    )
}

/// nalgebra 3×3 matrix → rapier (column-major) matrix.
pub(crate) fn to_rapier_mat(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}
