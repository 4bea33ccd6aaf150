//! ModelSummary: what `floatsim model` prints — sizes, mass, joints, bodies, cameras.

use std::sync::Arc;

use serde::Serialize;

use crate::robot::frames::isometry_from_mujoco;

use crate::mujoco::{
    BodyId, CameraId, Data, JointId, JointType, Model, MujocoError, ObjectId, ObjectKind,
};

/// One joint of the summary.
#[derive(Debug, Serialize)]
pub struct JointSummary {
    /// Name.
    pub name: String,
    /// free, ball, slide or hinge.
    pub kind: String,
    /// Axis in the body frame (hinge and slide).
    pub axis: Option<[f64; 3]>,
    /// Range [rad], if limited.
    pub range: Option<(f64, f64)>,
    /// The actuator driving it and its position gain kp [N·m/rad].
    pub actuator: Option<(String, f64)>,
}

/// One body of the summary.
#[derive(Debug, Serialize)]
pub struct BodySummary {
    /// Name.
    pub name: String,
    /// Mass [kg].
    pub mass: f64,
}

/// One camera of the summary.
#[derive(Debug, Serialize)]
pub struct CameraSummary {
    /// Name.
    pub name: String,
    /// Body it is fixed to.
    pub body: String,
    /// Render resolution (width, height) [px].
    pub resolution: (usize, usize),
    /// Vertical field of view [deg].
    pub fovy_deg: f64,
    /// Horizontal field of view [deg] at that resolution.
    pub fovx_deg: f64,
    /// Pinhole intrinsics at that resolution [px]: focal length f (square pixels), principal
    /// point (cx, cy) with pixel centres at integers from the top-left.
    pub intrinsics: Intrinsics,
    /// The camera's pose at the initial state (keyframe `initial`, else qpos0), in MuJoCo's
    /// convention as `--goal-camera-pose` takes it: position [m] and quaternion w x y z, the
    /// camera looking along its −z with y up.
    pub initial_pose: [f64; 7],
}

/// Pinhole intrinsics [px].
#[derive(Debug, Serialize)]
pub struct Intrinsics {
    /// Focal length [px].
    pub f: f64,
    /// Principal point u [px].
    pub cx: f64,
    /// Principal point v [px].
    pub cy: f64,
}

/// A controlled joint and its servo.
#[derive(Debug, Serialize)]
pub struct ServoSummary {
    /// The joint.
    pub joint: String,
    /// Stiffness [N·m/rad].
    pub kp: f64,
    /// Damping [N·m·s/rad].
    pub kv: f64,
    /// Gear ratio (1: `ctrl` is the joint angle).
    pub gear: f64,
    /// Control range [rad] (`None`: unlimited).
    pub ctrlrange: Option<(f64, f64)>,
    /// Force range [N·m] (`None`: unlimited).
    pub forcerange: Option<(f64, f64)>,
}

/// What the robot resolved to.
#[derive(Debug, Serialize)]
pub struct RobotSummary {
    /// Its names (base, camera, initial keyframe, feet, reported joint).
    pub names: crate::robot::parts::RobotNames,
    /// The controlled joints, in model order, with their servos.
    pub servos: Vec<ServoSummary>,
    /// The pairs of collision shapes monitored for self-collision (bodies a|b).
    pub self_collision_pairs: Vec<String>,
    /// The pairs left out because they overlap in every sampled posture, with their largest
    /// distance [mm].
    pub self_collision_pairs_left_out: Vec<crate::robot::collision_pairs::LeftOut>,
    /// How the self-distances are computed, when a mesh is among the shapes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub self_distances: Option<&'static str>,
}

/// The summary of a model.
#[derive(Debug, Serialize)]
pub struct ModelSummary {
    /// Where the model came from.
    pub source: String,
    /// Generalized coordinates.
    pub nq: usize,
    /// Degrees of freedom.
    pub nv: usize,
    /// Actuators.
    pub nu: usize,
    /// Timestep [s].
    pub timestep: f64,
    /// Integrator.
    pub integrator: String,
    /// Gravity [m/s²].
    pub gravity: [f64; 3],
    /// Mass of all bodies [kg].
    pub total_mass: f64,
    /// Joints in model order.
    pub joints: Vec<JointSummary>,
    /// Bodies with mass.
    pub bodies: Vec<BodySummary>,
    /// Cameras.
    pub cameras: Vec<CameraSummary>,
    /// The robot's parts.
    pub robot: RobotSummary,
    /// What floatsim left out of or changed in a profile's robot file, and why (absent for
    /// none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

impl ModelSummary {
    /// Summarizes `model`.
    pub fn new(
        model: &Arc<Model>,
        source: &str,
        names: &crate::robot::parts::RobotNames,
    ) -> Result<Self, MujocoError> {
        let robot = crate::robot::parts::Robot::new(model.clone(), names)?;
        let pairs = crate::robot::collision_pairs::CollisionPairs::new(model, robot.base)?;
        let robot_summary = RobotSummary {
            names: names.clone(),
            servos: robot
                .hinges
                .iter()
                .map(|h| ServoSummary {
                    joint: h.name.clone(),
                    kp: model.actuator_gain(h.actuator),
                    kv: model.actuator_velocity_gain(h.actuator),
                    gear: model.actuator_gear(h.actuator),
                    ctrlrange: model.actuator_ctrlrange(h.actuator),
                    forcerange: model.actuator_forcerange(h.actuator),
                })
                .collect(),
            self_collision_pairs: (0..pairs.len())
                .map(|k| pairs.name(k).to_string())
                .collect(),
            self_collision_pairs_left_out: pairs.left_out().to_vec(),
            self_distances: pairs.mesh_distances(),
        };
        let mut data = Data::new(model.clone());
        if let Ok(key) = model.key(&names.initial_key) {
            data.reset_to_key(key)?;
        }
        data.forward();
        let mut joints = Vec::new();
        for j in 0..model.njnt() {
            let id: JointId = model.checked(j)?;
            let kind = model.joint_type(id)?;
            let actuator = (0..model.nu())
                .find(|&a| model.actuator_joint(a) == Some(id))
                .map(|a| {
                    (
                        model.name_of(ObjectKind::Actuator, a),
                        model.actuator_gain(a),
                    )
                });
            joints.push(JointSummary {
                name: model.name_of(ObjectKind::Joint, j),
                kind: format!("{kind:?}").to_lowercase(),
                axis: matches!(kind, JointType::Hinge | JointType::Slide)
                    .then(|| model.joint_axis(id)),
                range: model.joint_range(id),
                actuator,
            });
        }
        let bodies = (1..model.nbody())
            .filter(|&b| model.body_mass()[b] > 0.0)
            .map(|b| BodySummary {
                name: model.name_of(ObjectKind::Body, b),
                mass: model.body_mass()[b],
            })
            .collect();
        let mut cameras = Vec::new();
        for c in 0..model.ncam() {
            let id: CameraId = model.checked(c)?;
            // MuJoCo 2.2 cameras carry no resolution: every camera renders at floatsim's size.
            let (w, h) = crate::vision::pinhole::IMAGE_SIZE;
            let fovy = model.camera_fovy_deg(id);
            let fovx = 2.0
                * ((w as f64 / h as f64) * (fovy.to_radians() / 2.0).tan())
                    .atan()
                    .to_degrees();
            let body: BodyId = model.camera_body(id);
            let pinhole = crate::vision::pinhole::CameraModel::from_fovy(fovy, w, h);
            let pose = isometry_from_mujoco(&data.cam_xpos()[3 * c..], &data.cam_xmat()[9 * c..]);
            let q = pose.rotation;
            let t = pose.translation.vector;
            cameras.push(CameraSummary {
                name: model.name_of(ObjectKind::Camera, c),
                body: model.name_of(ObjectKind::Body, body.index()),
                resolution: (w, h),
                fovy_deg: fovy,
                fovx_deg: fovx,
                intrinsics: Intrinsics {
                    f: pinhole.fy,
                    cx: pinhole.cx,
                    cy: pinhole.cy,
                },
                initial_pose: [t.x, t.y, t.z, q.w, q.i, q.j, q.k],
            });
        }
        Ok(ModelSummary {
            source: source.to_string(),
            nq: model.nq(),
            nv: model.nv(),
            nu: model.nu(),
            timestep: model.timestep(),
            integrator: model.integrator().to_string(),
            gravity: model.gravity(),
            total_mass: model.body_mass().iter().sum(),
            joints,
            bodies,
            cameras,
            robot: robot_summary,
            notes: Vec::new(),
        })
    }
}

impl std::fmt::Display for ModelSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "model: {}", self.source)?;
        writeln!(f, "nq = {}, nv = {}, nu = {}", self.nq, self.nv, self.nu)?;
        writeln!(
            f,
            "integrator {} at {} s, gravity {:?} m/s²",
            self.integrator, self.timestep, self.gravity
        )?;
        writeln!(f, "total mass {:.6} kg", self.total_mass)?;
        writeln!(f, "\njoints ({}):", self.joints.len())?;
        writeln!(
            f,
            "  {:<14} {:<6} {:>22} {:>20}  actuator (kp)",
            "name", "type", "axis", "range [rad]"
        )?;
        for j in &self.joints {
            let axis = j.axis.map_or(String::from("-"), |a| {
                format!("({:.3} {:.3} {:.3})", a[0], a[1], a[2])
            });
            let range = j.range.map_or(String::from("unlimited"), |(lo, hi)| {
                format!("[{lo:.4}, {hi:.4}]")
            });
            let act = j
                .actuator
                .as_ref()
                .map_or(String::from("-"), |(n, kp)| format!("{n} ({kp})"));
            writeln!(
                f,
                "  {:<14} {:<6} {:>22} {:>20}  {}",
                j.name, j.kind, axis, range, act
            )?;
        }
        writeln!(f, "\nbodies with mass ({}):", self.bodies.len())?;
        for b in &self.bodies {
            writeln!(f, "  {:<16} {:>9.5} kg", b.name, b.mass)?;
        }
        writeln!(f, "\ncameras ({}):", self.cameras.len())?;
        for c in &self.cameras {
            writeln!(
                f,
                "  {} on {}: {}×{} px, fovy {:.1}°, fovx {:.1}°, f = {:.2} px, (cx, cy) = ({}, {}) px\n    initial pose (pos [m], quat w x y z; looks along −z): {}",
                c.name, c.body, c.resolution.0, c.resolution.1, c.fovy_deg, c.fovx_deg,
                c.intrinsics.f, c.intrinsics.cx, c.intrinsics.cy,
                c.initial_pose.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(" ")
            )?;
        }
        let r = &self.robot;
        writeln!(
            f,
            "\nrobot: base {}, camera {}, initial posture '{}', feet [{}], reported joint {}",
            r.names.base,
            r.names.camera,
            r.names.initial_key,
            r.names.feet.join(", "),
            r.names.reported_joint.as_deref().unwrap_or("none")
        )?;
        writeln!(f, "servos ({}):", r.servos.len())?;
        for s in &r.servos {
            writeln!(
                f,
                "  {}: kp {} N·m/rad, kv {} N·m·s/rad",
                s.joint, s.kp, s.kv
            )?;
        }
        writeln!(
            f,
            "self-collision pairs monitored: {}",
            r.self_collision_pairs.len()
        )?;
        for l in &r.self_collision_pairs_left_out {
            writeln!(
                f,
                "  left out: {} overlaps in every posture sampled (at most {:.1} mm apart): SCA could never hold it",
                l.pair, l.largest_distance_mm
            )?;
        }
        if let Some(how) = r.self_distances {
            writeln!(f, "self-distances: {how}")?;
        }
        if !self.notes.is_empty() {
            writeln!(f, "\nnotes ({}):", self.notes.len())?;
            for n in &self.notes {
                writeln!(f, "  {n}")?;
            }
        }
        Ok(())
    }
}
