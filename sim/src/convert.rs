//! Conversions between the crate's f64 nalgebra poses and rapier's f32 glam types, through
//! plain arrays (rapier 0.36 math is glam; see docs/crate-notes.md, rapier).
//!
//! Everything geometric in this crate is computed in f64 nalgebra; rapier's types appear only
//! where a body, collider or joint is built or read back.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose, Rotation, Vector};

/// An f64 vector as rapier's f32 vector.
pub(crate) fn vec_to_rapier(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// A rapier vector as an f64 vector.
pub(crate) fn vec_from_rapier(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// An f64 rotation as rapier's f32 quaternion.
pub(crate) fn rot_to_rapier(q: &UnitQuaternion<f64>) -> Rotation {
    let c = q.quaternion().coords; // (i, j, k, w)
    Rotation::from_xyzw(c.x as f32, c.y as f32, c.z as f32, c.w as f32).normalize()
}

/// A rapier quaternion as an f64 rotation.
pub(crate) fn rot_from_rapier(q: Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(
        q.w as f64, q.x as f64, q.y as f64, q.z as f64,
    ))
}

/// An f64 pose as a rapier pose.
pub(crate) fn pose_to_rapier(p: &Isometry3<f64>) -> Pose {
    Pose::from_parts(
        vec_to_rapier(&p.translation.vector),
        rot_to_rapier(&p.rotation),
    )
}

/// A rapier pose as an f64 pose.
pub(crate) fn pose_from_rapier(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(vec_from_rapier(p.translation)),
        rot_from_rapier(p.rotation),
    )
}

/// The rotation R = Rz(yaw) Ry(pitch) Rx(roll) of URDF `rpy` (and of `orientation_rpy`).
pub(crate) fn rpy(r: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(r[0], r[1], r[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_round_trip_through_rapier() {
        let p = Isometry3::from_parts(Translation3::new(0.01, -0.02, 0.3), rpy([0.3, -1.1, 2.0]));
        let back = pose_from_rapier(&pose_to_rapier(&p));
        assert!((back.translation.vector - p.translation.vector).norm() < 1e-7);
        assert!(back.rotation.angle_to(&p.rotation) < 1e-6);
        // And the rapier pose acts on points like the nalgebra one.
        let pt = nalgebra::Point3::new(0.1, 0.2, -0.3);
        let a = p * pt;
        let b = pose_to_rapier(&p).transform_point(Vector::new(0.1, 0.2, -0.3));
        assert!((vec_from_rapier(b) - a.coords).norm() < 1e-6);
    }

    #[test]
    fn rpy_is_extrinsic_xyz_like_urdf() {
        // Rz(pi) Rx(pi/2) maps x -> -x, y -> z, z -> y (the right sensor pad's frame).
        let r = rpy([std::f64::consts::FRAC_PI_2, 0.0, std::f64::consts::PI]);
        assert!((r * Vector3::x() + Vector3::x()).norm() < 1e-12);
        assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-12);
        assert!((r * Vector3::z() - Vector3::y()).norm() < 1e-12);
    }
}
