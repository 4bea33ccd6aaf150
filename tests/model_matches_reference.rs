//! The COMAN model matches the public reference figures (names, axes, ranges, masses).
#![allow(clippy::approx_constant)] // the reference table states the ranges to four decimals

mod common;

use floatsim::mujoco::{JointType, ObjectKind};

/// (joint, axis, lower, upper) from the reference table, WaistYaw limited to ±0.78 rad as in the paper.
const JOINTS: &[(&str, [f64; 3], f64, f64)] = &[
    (
        "WaistLat",
        [0.93969262078, 0.0, 0.34202014332],
        -0.5236,
        0.5235,
    ),
    ("WaistSag", [0.0, 1.0, 0.0], -0.3491, 0.8727),
    ("WaistYaw", [0.0, 0.0, 1.0], -0.78, 0.78),
    ("RHipSag", [0.0, 1.0, 0.0], -1.9199, 0.7854),
    ("RHipLat", [1.0, 0.0, 0.0], -1.0472, 0.4363),
    ("RHipYaw", [0.0, 0.0, 1.0], -0.8727, 0.8727),
    ("RKneeSag", [0.0, 1.0, 0.0], -0.1745, 1.9199),
    ("RAnkLat", [1.0, 0.0, 0.0], -0.6109, 0.6109),
    ("RAnkSag", [0.0, 1.0, 0.0], -1.2217, 1.2217),
    ("LHipSag", [0.0, 1.0, 0.0], -1.9199, 0.7854),
    ("LHipLat", [1.0, 0.0, 0.0], -0.4363, 1.0472),
    ("LHipYaw", [0.0, 0.0, 1.0], -0.8727, 0.8727),
    ("LKneeSag", [0.0, 1.0, 0.0], -0.1745, 1.9199),
    ("LAnkLat", [1.0, 0.0, 0.0], -0.6109, 0.6109),
    ("LAnkSag", [0.0, 1.0, 0.0], -1.2217, 1.2217),
    ("RShSag", [0.0, 1.0, 0.0], -3.4034, 1.6581),
    ("RShLat", [1.0, 0.0, 0.0], -2.094, 0.31415),
    ("RShYaw", [0.0, 0.0, 1.0], -1.5708, 1.5708),
    ("RElbj", [0.0, 1.0, 0.0], -2.3562, 0.0),
    ("RForearmPlate", [0.0, 0.0, 1.0], -1.5708, 1.5708),
    ("RWrj1", [0.0, 1.0, 0.0], -0.524, 0.524),
    ("RWrj2", [1.0, 0.0, 0.0], -1.395, 0.785375),
    ("LShSag", [0.0, 1.0, 0.0], -3.4034, 1.6581),
    ("LShLat", [1.0, 0.0, 0.0], -0.31415, 2.094),
    ("LShYaw", [0.0, 0.0, 1.0], -1.5708, 1.5708),
    ("LElbj", [0.0, 1.0, 0.0], -2.3562, 0.0),
    ("LForearmPlate", [0.0, 0.0, 1.0], -1.5708, 1.5708),
    ("LWrj1", [0.0, 1.0, 0.0], -0.524, 0.524),
    ("LWrj2", [1.0, 0.0, 0.0], -0.785375, 1.395),
];

/// Link masses [kg] from the reference, fixed links merged into their moving parents
/// (Xtion_body + Xtion_cam_body → DWYTorso, soft hands → *WrMot3, imu_link → Waist).
const MASSES: &[(&str, f64)] = &[
    ("DWL", 0.54588774),
    ("DWS", 0.75398402),
    ("DWYTorso", 6.9517175),
    ("LElb", 0.63306933),
    ("LFoot", 0.66646684),
    ("LFootmot", 0.72992131),
    ("LForearm", 0.93351655),
    ("LHipMot", 0.89258227),
    ("LLowLeg", 1.4098179),
    ("LShp", 0.56782202),
    ("LShr", 0.77683752),
    ("LShy", 1.0462304),
    ("LThighLowLeg", 1.7001134),
    ("LThighUpLeg", 1.0246101),
    ("LWrMot2", 0.26070556),
    ("LWrMot3", 0.354007518),
    ("RElb", 0.63306933),
    ("RFoot", 0.66646684),
    ("RFootmot", 0.72992131),
    ("RForearm", 0.93351655),
    ("RHipMot", 0.89258227),
    ("RLowLeg", 1.4098179),
    ("RShp", 0.56782202),
    ("RShr", 0.77683752),
    ("RShy", 1.0462304),
    ("RThighLowLeg", 1.7001134),
    ("RThighUpLeg", 1.0246101),
    ("RWrMot2", 0.26070556),
    ("RWrMot3", 0.354007518),
    ("Waist", 1.8108695),
];

#[test]
fn the_model_has_one_free_joint_and_29_hinges() {
    let (model, robot) = common::cabin();
    assert_eq!((model.nq(), model.nv(), model.nu()), (36, 35, 29));
    assert_eq!(
        model.joint_type(model.joint("Waist").unwrap()).unwrap(),
        JointType::Free
    );
    assert_eq!(robot.hinges.len(), 29);
    assert_eq!(robot.base_qpos, 0);
}

#[test]
fn joint_names_axes_and_ranges_match_the_reference_table() {
    let (model, robot) = common::cabin();
    for &(name, axis, lo, hi) in JOINTS {
        let hinge = robot.hinge(name).unwrap_or_else(|e| panic!("{e}"));
        let a = model.joint_axis(hinge.joint);
        for k in 0..3 {
            assert!(
                (a[k] - axis[k]).abs() < 1e-9,
                "{name} axis {a:?} vs {axis:?}"
            );
        }
        assert!(
            (hinge.range.0 - lo).abs() < 1e-9 && (hinge.range.1 - hi).abs() < 1e-9,
            "{name} range {:?}",
            hinge.range
        );
        let act = hinge.actuator;
        assert_eq!(
            model.actuator_ctrlrange(act),
            Some((lo, hi)),
            "{name}: control range equals the joint range"
        );
    }
}

#[test]
fn total_and_per_link_masses_match_the_reference() {
    let (model, _) = common::cabin();
    let total: f64 = model.body_mass().iter().sum();
    assert!(
        (total - 32.053860196).abs() < 0.001 * 32.054,
        "total mass {total}"
    );
    assert!(
        (total - 32.053860196).abs() < 1e-6,
        "total mass {total} (merges preserve mass exactly)"
    );
    for &(name, mass) in MASSES {
        let b = model.body(name).unwrap();
        let m = model.body_mass()[floatsim::mujoco::ObjectId::index(b)];
        assert!((m - mass).abs() < 1e-6, "{name}: {m} kg vs {mass} kg");
    }
    // Every other body (cabin, pattern) is static: its mass does not count in the robot's momentum.
    let robot_bodies = (1..model.nbody())
        .filter(|&b| model.body_mass()[b] > 0.0)
        .count();
    assert_eq!(
        robot_bodies,
        MASSES.len(),
        "bodies with mass: {:?}",
        model.names(ObjectKind::Body)
    );
}

#[test]
fn no_armature_so_subtree_momentum_is_the_ground_truth() {
    let (model, _) = common::cabin();
    assert!(model.dof_armature().iter().all(|&a| a == 0.0));
    assert_eq!(model.gravity(), [0.0, 0.0, 0.0]);
}
