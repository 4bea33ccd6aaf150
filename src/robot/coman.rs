//! What COMAN is, independently of control: its named parts, joint groups and on-board camera.

use std::sync::Arc;

use crate::mujoco::{
    BodyId, CameraId, JointId, JointType, KeyId, Model, MujocoError, ObjectId, ObjectKind, SiteId,
};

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

/// The hinges of one limb (see [`Coman::limbs`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Limb {
    /// The body the limb starts at.
    pub root: String,
    /// Indices into [`Coman::hinges`].
    pub hinges: Vec<usize>,
}

impl Hinge {
    /// The largest angle the joint may reach either way, `max(|q_lo|, |q_hi|)` [rad]: what
    /// `|q| / limit` ratios (the torso yaw's saturation) divide by.
    pub fn limit(&self) -> f64 {
        self.range.0.abs().max(self.range.1.abs())
    }
}

/// The robot inside a loaded model: checked names and indices, or an error naming what is missing.
#[derive(Debug, Clone)]
pub struct Coman {
    model: Arc<Model>,
    /// Floating base body.
    pub base: BodyId,
    /// Index of the free joint's first qpos / dof (the base pose / twist).
    pub base_qpos: usize,
    /// Index of the base's first dof.
    pub base_dof: usize,
    /// The torso (camera) body.
    pub torso: BodyId,
    /// The on-board camera.
    pub camera: CameraId,
    /// The initial-posture keyframe.
    pub initial_key: KeyId,
    /// The hinges in model order.
    pub hinges: Vec<Hinge>,
}

impl Coman {
    /// Finds COMAN's parts in `model`; a missing part is an error that names it and lists what exists.
    pub fn new(model: Arc<Model>) -> Result<Self, MujocoError> {
        let base = model.body(BASE)?;
        let base_joint = model.joint(BASE)?;
        if model.joint_type(base_joint)? != JointType::Free {
            return Err(MujocoError::UnknownName {
                kind: "free joint",
                name: BASE.into(),
                valid: vec![format!("joint '{BASE}' exists but is not a free joint")],
            });
        }
        let torso = model.body(TORSO)?;
        let camera = model.camera(CAMERA)?;
        let initial_key = model.key(INITIAL_KEY)?;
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
                .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI));
            hinges.push(Hinge {
                qpos: model.joint_qposadr(joint),
                dof: model.joint_dofadr(joint),
                name,
                joint,
                range,
                actuator,
            });
        }
        Ok(Coman {
            base_qpos: model.joint_qposadr(base_joint),
            base_dof: model.joint_dofadr(base_joint),
            model,
            base,
            torso,
            camera,
            initial_key,
            hinges,
        })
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
