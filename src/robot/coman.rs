//! COMAN, the built-in robot: the names of its parts (the built-in profile) and of the cabin's
//! pattern.

/// The floating base body (pelvis) and its free joint.
pub const BASE: &str = "Waist";
/// The torso body the camera is fixed to.
pub const TORSO: &str = "DWYTorso";
/// The torso yaw joint, limited to ±0.78 rad in the experiments.
pub const TORSO_YAW: &str = "WaistYaw";
/// The Xtion RGB camera (MuJoCo convention: looks along −z, y up).
pub const CAMERA: &str = "xtion";
/// The keyframe with the experiments' initial posture.
pub const INITIAL_KEY: &str = "initial";
/// The feet, held in `S_VS-CONT`.
pub const FEET: [&str; 2] = ["LFoot", "RFoot"];
/// The visual pattern's body and its four dot sites.
pub const PATTERN: &str = "pattern";
/// Sites at the centres of the four green dots.
pub const PATTERN_DOTS: [&str; 4] = ["dot0", "dot1", "dot2", "dot3"];

/// COMAN's names (the built-in profile).
pub fn names() -> crate::robot::parts::RobotNames {
    crate::robot::parts::RobotNames {
        base: BASE.into(),
        camera: CAMERA.into(),
        initial_key: INITIAL_KEY.into(),
        feet: FEET.iter().map(|f| f.to_string()).collect(),
        reported_joint: Some(TORSO_YAW.into()),
    }
}
