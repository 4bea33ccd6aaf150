//! Rigid transforms between frames and the twist transformation `cV_h` they induce.

use nalgebra::{Isometry3, Matrix3, Matrix6, Translation3, UnitQuaternion};

/// Twist transformation `ᶜV_h` (6 × 6) for `c_from_h = (R, t)`: maps a twist `(v, ω)` of frame h,
/// expressed in h, to the twist of the rigidly attached frame c, expressed in c:
/// `ᶜV_h = [R  [t]×R; 0  R]` (linear rows first).
pub fn twist_transform(c_from_h: &Isometry3<f64>) -> Matrix6<f64> {
    let r = c_from_h.rotation.to_rotation_matrix().into_inner();
    let t = c_from_h.translation.vector;
    let mut v = Matrix6::zeros();
    v.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    v.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(t.cross_matrix() * r));
    v.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    v
}

/// An isometry from MuJoCo's position and row-major rotation matrix.
pub fn isometry_from_mujoco(pos: &[f64], mat: &[f64]) -> Isometry3<f64> {
    let r = Matrix3::from_row_slice(&mat[..9]);
    let rotation = UnitQuaternion::from_matrix(&r);
    Isometry3::from_parts(Translation3::new(pos[0], pos[1], pos[2]), rotation)
}

/// A rotation from MuJoCo's quaternion (w, x, y, z), normalised.
pub fn quat_wxyz(q: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// An isometry from MuJoCo's position and quaternion (w, x, y, z).
pub fn isometry_from_pos_quat(pos: &[f64], quat: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(pos[0], pos[1], pos[2]), quat_wxyz(quat))
}

/// Yaw (rotation about world z) of an orientation [rad], in (−π, π].
pub fn yaw(q: &UnitQuaternion<f64>) -> f64 {
    let (_, _, yaw) = q.euler_angles();
    yaw
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn twist_transform_moves_a_rigid_point_consistently() {
        // A frame h spinning with ω and moving with v carries c; compare with the transform.
        let c_from_h = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.3, -0.5, 0.7));
        let (v_h, w_h) = (Vector3::new(0.4, 0.1, -0.2), Vector3::new(-0.3, 0.8, 0.5));
        let h_from_c = c_from_h.inverse();
        let p_hc = h_from_c.translation.vector; // c's origin in h
        let v_c_in_h = v_h + w_h.cross(&p_hc);
        let r = c_from_h.rotation;
        let expected_v = r * v_c_in_h;
        let expected_w = r * w_h;
        let mut twist = nalgebra::Vector6::zeros();
        twist.fixed_rows_mut::<3>(0).copy_from(&v_h);
        twist.fixed_rows_mut::<3>(3).copy_from(&w_h);
        let got = twist_transform(&c_from_h) * twist;
        assert!((got.fixed_rows::<3>(0) - expected_v).norm() < 1e-14);
        assert!((got.fixed_rows::<3>(3) - expected_w).norm() < 1e-14);
    }
}
