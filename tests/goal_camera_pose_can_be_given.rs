//! The task's goal can be a camera pose the user gives instead of a yaw target: the same pose
//! gives the same desired features, and a pose that loses the pattern is refused.

mod common;

use floatsim::config::scenario::Scenario;
use floatsim::config::setup::Setup;
use floatsim::vision::pinhole::mujoco_camera_from_optical;

#[test]
fn the_goal_pose_of_a_yaw_target_gives_the_same_desired_features() {
    let by_yaw = Setup::new(Scenario {
        yaw_target: 0.6,
        ..Scenario::default()
    })
    .unwrap();
    // Back to MuJoCo's camera convention, as a user would give it.
    let pose = by_yaw.goal.world_from_optical_goal * mujoco_camera_from_optical().inverse();
    let (t, q) = (pose.translation.vector, pose.rotation.into_inner());
    let given = [t.x, t.y, t.z, q.w, q.i, q.j, q.k];
    let by_pose = Setup::new(Scenario {
        goal_camera_pose: Some(given),
        ..Scenario::default()
    })
    .unwrap();
    for (a, b) in by_yaw.goal.desired_px.iter().zip(&by_pose.goal.desired_px) {
        assert!(a.distance(*b) < 1e-9, "{a:?} vs {b:?}");
    }
}

#[test]
fn a_goal_pose_that_loses_the_pattern_or_is_not_a_pose_is_refused() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    // The identity orientation looks straight down (MuJoCo cameras look along −z): the pattern is not in front.
    let run = |pose: [&str; 7]| {
        let mut args = vec![
            "run",
            "--duration",
            "0.1",
            "--no-images",
            "--out",
            out.to_str().unwrap(),
            "--goal-camera-pose",
        ];
        args.extend_from_slice(&pose);
        common::floatsim(&args)
    };
    let o = run(["0", "0", "0.67", "1", "0", "0", "0"]);
    assert_eq!(common::exit_code(&o), 1);
    assert!(
        common::stderr(&o)
            .contains("is behind the goal camera pose (goal camera pose at [0.0, 0.0, 0.67] m)"),
        "{}",
        common::stderr(&o)
    );
    let o = run(["0", "0", "0.67", "1", "1", "0", "0"]);
    assert_eq!(common::exit_code(&o), 1);
    assert!(
        common::stderr(&o).contains("invalid value for 'goal_camera_pose'")
            && common::stderr(&o).contains("unit quaternion"),
        "{}",
        common::stderr(&o)
    );
    assert!(!out.exists(), "nothing is written for a refused run");
}
