//! A robot's parts in a loaded model: its floating base, camera, initial posture, hinges and
//! their servos, feet and reported joint, found by the names a profile gives (COMAN's are
//! built in) and checked once.

use std::sync::Arc;

use crate::mujoco::{
    BodyId, CameraId, JointId, JointType, KeyId, Model, MujocoError, ObjectId, ObjectKind, SiteId,
};
use crate::robot::coman::PATTERN_DOTS;

/// The names that make a model's robot (what a profile resolves to).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RobotNames {
    /// The floating base body; its free joint carries the base pose.
    pub base: String,
    /// The on-board camera.
    pub camera: String,
    /// The keyframe with the initial posture.
    pub initial_key: String,
    /// Bodies that `CONT` holds (may be empty: `CONT` is then refused).
    pub feet: Vec<String>,
    /// The joint whose |angle| / limit the report tracks (COMAN: `WaistYaw`).
    pub reported_joint: Option<String>,
}

/// One actuated hinge of the robot, with where it lives in qpos/qvel/ctrl.
#[derive(Debug, Clone)]
pub struct Hinge {
    /// Joint name (the public COMAN name).
    pub name: String,
    /// Its id.
    pub joint: JointId,
    /// Index in qpos.
    pub qpos: usize,
    /// Index in qvel (and column of every Jacobian).
    pub dof: usize,
    /// Position range [rad].
    pub range: (f64, f64),
    /// The position actuator that drives it.
    pub actuator: usize,
}

/// The hinges of one limb (see [`Robot::limbs`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Limb {
    /// The body the limb starts at.
    pub root: String,
    /// Indices into [`Robot::hinges`].
    pub hinges: Vec<usize>,
}

impl Hinge {
    /// The largest angle the joint may reach either way, `max(|q_lo|, |q_hi|)` [rad]: what
    /// `|q| / limit` ratios (the torso yaw's saturation) divide by; `+∞` for a continuous hinge.
    pub fn limit(&self) -> f64 {
        self.range.0.abs().max(self.range.1.abs())
    }

    /// Whether the hinge has position limits (a continuous hinge has none).
    pub fn is_limited(&self) -> bool {
        self.range.0.is_finite() && self.range.1.is_finite()
    }

    /// A finite interval to sample the joint in: its range, or one turn (±π) for a continuous
    /// hinge.
    pub fn span(&self) -> (f64, f64) {
        if self.is_limited() {
            self.range
        } else {
            (-std::f64::consts::PI, std::f64::consts::PI)
        }
    }
}

/// The hinge's actuator is what floatsim's command assumes: a position servo (`ctrl` is the
/// joint angle the servo holds) of gear 1, whose control range does not cut the joint's range.
/// Anything else would make the joint settle away from the command, and the gap would be read
/// as the controller's.
fn check_servo(
    model: &Model,
    actuator: usize,
    joint: &str,
    range: (f64, f64),
) -> Result<(), MujocoError> {
    let name = model.name_of(ObjectKind::Actuator, actuator);
    let what = |field: &str| format!("{field} of actuator '{name}' (joint '{joint}')");
    let gear = model.actuator_gear(actuator);
    if gear != 1.0 {
        return Err(MujocoError::Value {
            what: what("gear"),
            value: crate::input::shown(gear),
            valid: "1: floatsim's command is the joint angle itself (ctrl = q_ref)",
        });
    }
    if !model.actuator_is_position_servo(actuator) {
        return Err(MujocoError::Value {
            what: what("type"),
            value: "not a position servo".into(),
            valid: "a position servo: dyntype none, gaintype fixed, biastype affine, biasprm = \"0 −kp −kv\" with gainprm = kp",
        });
    }
    // MuJoCo clamps ctrl to ctrlrange: a range inside the joint's would cut the references.
    const SLACK: f64 = 1e-3;
    if let Some((lo, hi)) = model.actuator_ctrlrange(actuator) {
        if lo > range.0 + SLACK || hi < range.1 - SLACK {
            return Err(MujocoError::Value {
                what: what("ctrlrange"),
                value: format!("{} {}", crate::input::shown(lo), crate::input::shown(hi)),
                valid: "a range that covers the joint's range (or ctrllimited=\"false\"): MuJoCo clamps the command to it",
            });
        }
    }
    Ok(())
}

/// The robot inside a loaded model: checked names and indices, or an error naming what is missing.
#[derive(Debug, Clone)]
pub struct Robot {
    model: Arc<Model>,
    /// Floating base body.
    pub base: BodyId,
    /// Index of the free joint's first qpos / dof (the base pose / twist).
    pub base_qpos: usize,
    /// Index of the base's first dof.
    pub base_dof: usize,
    /// The body the camera rides on.
    pub torso: BodyId,
    /// The on-board camera.
    pub camera: CameraId,
    /// The initial-posture keyframe.
    pub initial_key: KeyId,
    /// The hinges in model order.
    pub hinges: Vec<Hinge>,
    /// The feet `CONT` holds.
    pub feet: Vec<BodyId>,
    /// The names it was found by.
    pub names: RobotNames,
}

impl Robot {
    /// COMAN's parts in `model` (the built-in names).
    pub fn coman(model: Arc<Model>) -> Result<Self, MujocoError> {
        Self::new(model, &crate::robot::coman::names())
    }

    /// Finds the parts `names` gives in `model`; a missing part is an error that names it and
    /// lists what exists.
    pub fn new(model: Arc<Model>, names: &RobotNames) -> Result<Self, MujocoError> {
        let base = model.body(&names.base)?;
        let base_joint = free_joint_of(&model, base, &names.base)?;
        let camera = model.camera(&names.camera)?;
        let torso = model.camera_body(camera);
        let initial_key = model.key(&names.initial_key)?;
        let feet = names
            .feet
            .iter()
            .map(|f| model.body(f))
            .collect::<Result<Vec<_>, _>>()?;
        let mut hinges = Vec::new();
        for j in 0..model.njnt() {
            let joint: JointId = model.checked(j)?;
            if model.joint_type(joint)? != JointType::Hinge {
                continue;
            }
            let name = model.name_of(ObjectKind::Joint, j);
            let actuator = (0..model.nu())
                .find(|&a| model.actuator_joint(a) == Some(joint))
                .ok_or_else(|| MujocoError::UnknownName {
                    kind: "actuator for joint",
                    name: name.clone(),
                    valid: model.names(ObjectKind::Actuator),
                })?;
            let range = model
                .joint_range(joint)
                .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
            check_servo(&model, actuator, &name, range)?;
            hinges.push(Hinge {
                qpos: model.joint_qposadr(joint),
                dof: model.joint_dofadr(joint),
                name,
                joint,
                range,
                actuator,
            });
        }
        let robot = Robot {
            base_qpos: model.joint_qposadr(base_joint),
            base_dof: model.joint_dofadr(base_joint),
            model,
            base,
            torso,
            camera,
            initial_key,
            hinges,
            feet,
            names: names.clone(),
        };
        if let Some(j) = &names.reported_joint {
            robot.hinge(j)?;
        }
        Ok(robot)
    }

    /// The reported joint (COMAN: the torso yaw), if the robot has one.
    pub fn reported_joint(&self) -> Option<&Hinge> {
        let name = self.names.reported_joint.as_deref()?;
        self.hinges.iter().find(|h| h.name == name)
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The hinges grouped by limb, in model order: a limb is the chain of bodies from a branch of
    /// the tree (the base, or a body with several children) out to its tip, so a humanoid has two
    /// legs, a torso and two arms. For plots with a panel per limb.
    pub fn limbs(&self) -> Vec<Limb> {
        let parents = self.model.body_parents();
        let children = |b: usize| parents.iter().skip(1).filter(|&&p| p as usize == b).count();
        let root_of = |mut b: usize| loop {
            let p = parents[b] as usize;
            if p == self.base.index() || p == 0 || children(p) > 1 {
                return b;
            }
            b = p;
        };
        let mut limbs: Vec<(usize, Limb)> = Vec::new();
        for (i, h) in self.hinges.iter().enumerate() {
            let root = root_of(self.model.joint_body(h.joint).index());
            match limbs.iter_mut().find(|(r, _)| *r == root) {
                Some((_, limb)) => limb.hinges.push(i),
                None => limbs.push((
                    root,
                    Limb {
                        root: self.model.name_of(ObjectKind::Body, root),
                        hinges: vec![i],
                    },
                )),
            }
        }
        limbs.into_iter().map(|(_, l)| l).collect()
    }

    /// The hinge named `name`, or an error listing the hinges.
    pub fn hinge(&self, name: &str) -> Result<&Hinge, MujocoError> {
        self.hinges
            .iter()
            .find(|h| h.name == name)
            .ok_or_else(|| MujocoError::UnknownName {
                kind: "joint",
                name: name.into(),
                valid: self.hinges.iter().map(|h| h.name.clone()).collect(),
            })
    }

    /// The hinge whose position is `qpos[index]`, if one is.
    pub fn hinge_at(&self, index: usize) -> Option<&Hinge> {
        self.hinges.iter().find(|h| h.qpos == index)
    }

    /// The initial posture's qpos (length nq).
    pub fn initial_qpos(&self) -> Vec<f64> {
        self.model.key_qpos(self.initial_key).to_vec()
    }

    /// Names of the qvel columns: the six base dofs, then the hinges in model order.
    pub fn dof_names(&self) -> Vec<String> {
        let mut names: Vec<String> = [
            "base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut by_dof: Vec<&Hinge> = self.hinges.iter().collect();
        by_dof.sort_by_key(|h| h.dof);
        names.extend(by_dof.into_iter().map(|h| h.name.clone()));
        names
    }

    /// The four pattern dot sites.
    pub fn pattern_dots(&self) -> Result<[SiteId; 4], MujocoError> {
        Ok([
            self.model.site(PATTERN_DOTS[0])?,
            self.model.site(PATTERN_DOTS[1])?,
            self.model.site(PATTERN_DOTS[2])?,
            self.model.site(PATTERN_DOTS[3])?,
        ])
    }
}

/// The free joint of `base`: the first joint of that body, which must be free.
fn free_joint_of(model: &Model, base: BodyId, name: &str) -> Result<JointId, MujocoError> {
    for j in 0..model.njnt() {
        let joint: JointId = model.checked(j)?;
        if model.joint_body(joint) == base {
            if model.joint_type(joint)? == JointType::Free {
                return Ok(joint);
            }
            break;
        }
    }
    Err(MujocoError::UnknownName {
        kind: "free joint on body",
        name: name.into(),
        valid: vec![format!(
            "body '{name}' has no free joint: the floating base needs one"
        )],
    })
}
