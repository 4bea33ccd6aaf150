//! `J_s q̇` (paper eq. 5, `J_s = L · ᶜV_h · ʰJ_h` on the controller's configuration) matches finite
//! differences of the projected features under small `q̇`.

mod common;

use floatsim::config::goal::camera_optical_pose;
use floatsim::control::tasks::visual_servo::{FeatureMeasurement, VisualServoTask};
use floatsim::mujoco::ObjectId;
use floatsim::robot::configuration::Configuration;
use floatsim::robot::finite_difference::directional_derivative;
use floatsim::robot::frames::isometry_from_pos_quat;
use floatsim::vision::interaction::DepthChoice;
use floatsim::vision::pinhole::{mujoco_camera_from_optical, CameraModel};
use nalgebra::{DVector, Point3};
use rand::{Rng, SeedableRng};

#[test]
fn feature_jacobian_times_qdot_matches_finite_differences() {
    let (model, robot) = common::cabin();
    let d = common::initial_state(&model, &robot);
    let camera = CameraModel::from_fovy(45.0, 640, 480);
    let dots: Vec<Point3<f64>> = robot
        .pattern_dots()
        .unwrap()
        .iter()
        .map(|s| {
            let p = &d.site_xpos()[3 * s.index()..];
            Point3::new(p[0], p[1], p[2])
        })
        .collect();
    let cam = robot.camera;
    let body_from_camera = isometry_from_pos_quat(&model.camera_pos(cam), &model.camera_quat(cam));
    let optical_from_body = (body_from_camera * mujoco_camera_from_optical()).inverse();
    // The controller's Data has kinematics only (no mj_camlight), so use the camera's site,
    // which sits at the camera's pose.
    let site = floatsim::robot::configuration::FrameRef::Site(model.site("xtion_optical").unwrap());
    let features = |cfg: &Configuration| -> FeatureMeasurement {
        let pose = cfg.pose(site) * mujoco_camera_from_optical();
        let p: Vec<_> = dots
            .iter()
            .map(|x| camera.project(&pose, x).unwrap())
            .collect();
        FeatureMeasurement {
            points: std::array::from_fn(|i| p[i].0),
            depths: std::array::from_fn(|i| p[i].1),
        }
    };
    let q0 = robot.initial_qpos();
    let mut cfg = Configuration::new(model.clone(), &q0).unwrap();
    let s0 = features(&cfg);
    // The site really is the camera: same optical pose as MuJoCo's camera in the physics state.
    let physics_pose = camera_optical_pose(&d, cam.index());
    let site_pose = cfg.pose(site) * mujoco_camera_from_optical();
    assert!((physics_pose.translation.vector - site_pose.translation.vector).norm() < 1e-9);
    assert!((physics_pose.rotation.angle_to(&site_pose.rotation)) < 1e-9);
    let mut vs = VisualServoTask::new(
        model.camera_body(cam),
        optical_from_body,
        s0,
        0.2,
        1.0,
        DepthChoice::Current,
    )
    .unwrap();
    let js = vs.feature_jacobian(&mut cfg, &s0).unwrap();

    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let h = 1e-6;
    for trial in 0..20 {
        let qdot = DVector::from_fn(model.nv(), |_, _| rng.gen_range(-1.0..1.0));
        let fd = directional_derivative(&model, &q0, qdot.as_slice(), h, |q| {
            features(&Configuration::new(model.clone(), q).unwrap()).vector()
        })
        .unwrap();
        let predicted = &js * &qdot;
        let rel = (&predicted - &fd).norm() / fd.norm();
        assert!(
            rel < 1e-6,
            "trial {trial}: J_s q̇ vs finite differences, relative error {rel:e}"
        );
    }
}
