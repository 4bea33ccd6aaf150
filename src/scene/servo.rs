//! The position servos floatsim puts on a profile's robot: one on every hinge, with the
//! profile's gains, every attribute written out.

use crate::mujoco::Model;
use crate::robot::profile::Profile;
use crate::scene::compose::num;
use crate::scene::xml::{Element, Node};

/// A position servo on every hinge, with the profile's gains.
pub fn servos(profile: &Profile, alone: &Model, hinges: &[String]) -> Element {
    let mut actuator = Element::new("actuator", &[]);
    for h in hinges {
        let g = profile.servo.gains(h);
        let range = alone.joint(h).ok().and_then(|j| alone.joint_range(j));
        actuator
            .children
            .push(Node::Element(servo(h, g.kp, g.kv, range)));
    }
    actuator
}

/// The position servo `ctrl = q_ref` on hinge `joint`: torque `kp (q_ref − q) − kv q̇`. Every
/// attribute is written out, so that none comes from the robot file's `<default>` (a default
/// `gear`, `ctrlrange` or `forcerange` would make the joint settle elsewhere than the reference,
/// and the controller would be blamed for the gap); the control range is the joint's own.
fn servo(joint: &str, kp: f64, kv: f64, range: Option<(f64, f64)>) -> Element {
    let (limited, ctrlrange) = match range {
        Some((lo, hi)) => ("true", format!("{} {}", num(lo), num(hi))),
        None => ("false", "0 0".to_string()),
    };
    Element::new(
        "general",
        &[
            ("name", joint.to_string()),
            ("joint", joint.to_string()),
            ("group", "0".into()),
            ("gear", "1 0 0 0 0 0".into()),
            ("ctrllimited", limited.into()),
            ("ctrlrange", ctrlrange),
            ("forcelimited", "false".into()),
            ("forcerange", "0 0".into()),
            ("actlimited", "false".into()),
            ("actrange", "0 0".into()),
            ("lengthrange", "0 0".into()),
            ("dyntype", "none".into()),
            ("dynprm", "1 0 0".into()),
            ("gaintype", "fixed".into()),
            ("gainprm", num(kp)),
            ("biastype", "affine".into()),
            ("biasprm", format!("0 {} {}", num(-kp), num(-kv))),
        ],
    )
}
