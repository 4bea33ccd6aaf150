//! State: a robot state a user gives as JSON (`{"qpos": [..], "qvel": [..]}`), checked against the
//! model, and its centroidal momentum as `floatsim cmm` reports it.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::mujoco::{JointId, JointType, Model, MujocoError, ObjectKind};
use crate::robot::centroidal::CentroidalMomentum;
use crate::robot::configuration::Configuration;
use crate::robot::parts::Robot;

/// Why a state file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StateError {
    /// The file cannot be read (missing, not a regular file, larger than its budget).
    #[error(transparent)]
    Read(#[from] crate::input::InputError),
    /// The file is not `{"qpos": [..], "qvel": [..]}`.
    #[error("'{}' is not a state {{\"qpos\": [..], \"qvel\": [..]}}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// serde_json's message.
        message: String,
    },
    /// The lengths or values do not fit the model.
    #[error("'{}': {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The model.
    #[error(transparent)]
    Model(#[from] MujocoError),
}

/// A state in MuJoCo's convention.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// Generalized coordinates (nq).
    pub qpos: Vec<f64>,
    /// Generalized velocities (nv).
    pub qvel: Vec<f64>,
}

impl State {
    /// Reads and checks a state file for `model`.
    pub fn from_file(path: &Path, model: &Model) -> Result<Self, StateError> {
        let text = crate::input::read_text(path, "state file", crate::input::STATE_BYTES)?;
        let mut s: State = serde_json::from_str(&text).map_err(|e| StateError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let invalid = |message: String| StateError::Invalid {
            path: path.to_path_buf(),
            message,
        };
        if s.qpos.len() != model.nq() || s.qvel.len() != model.nv() {
            return Err(invalid(format!(
                "qpos has {} numbers and qvel {}, the model needs nq = {} and nv = {}",
                s.qpos.len(),
                s.qvel.len(),
                model.nq(),
                model.nv()
            )));
        }
        for (name, values) in [("qpos", &s.qpos), ("qvel", &s.qvel)] {
            if let Some(i) = values.iter().position(|v| !(v.abs() <= MAX_ENTRY)) {
                return Err(invalid(format!(
                    "{name}[{i}] = {} is out of range: every entry is finite and within ±{MAX_ENTRY:e} (m, rad, m/s, rad/s), where double precision still resolves the robot's millimetres",
                    crate::input::shown(values[i])
                )));
            }
        }
        for j in 0..model.njnt() {
            let joint: JointId = model.checked(j)?;
            let first = match model.joint_type(joint)? {
                JointType::Free => model.joint_qposadr(joint) + 3,
                JointType::Ball => model.joint_qposadr(joint),
                JointType::Slide | JointType::Hinge => continue,
            };
            let quat = &mut s.qpos[first..first + 4];
            let norm = quat.iter().map(|v| v * v).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > QUAT_TOLERANCE {
                return Err(invalid(format!(
                    "qpos[{first}..{}] of joint '{}' is a quaternion of norm {norm}, not a unit quaternion (within {QUAT_TOLERANCE:e} of 1)",
                    first + 4,
                    model.name_of(ObjectKind::Joint, j)
                )));
            }
            // MuJoCo normalises too; doing it here makes the report's state the one used.
            quat.iter_mut().for_each(|v| *v /= norm);
        }
        Ok(s)
    }
}

/// The largest magnitude of a state entry: 10 km or 10⁴ rad(/s). Beyond ~10¹² m, CoM differences of
/// millimetres are below double precision and A(q) is quietly wrong.
pub const MAX_ENTRY: f64 = 1e4;
/// How far from 1 a quaternion's norm may be (rounded values written by hand pass; zero does not).
pub const QUAT_TOLERANCE: f64 = 1e-3;

/// What `floatsim cmm` prints: `A(q)`, `h = A q̇`, the mass and the CoM.
#[derive(Debug, Clone, Serialize)]
pub struct MomentumReport {
    /// Total mass [kg].
    pub total_mass: f64,
    /// CoM, world frame [m].
    pub com: [f64; 3],
    /// `A` (6 × nv), row by row.
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    /// `h = A q̇` (6).
    pub h: Vec<f64>,
    /// The names of A's rows.
    pub rows: [&'static str; 6],
    /// The names of A's columns (the dofs).
    pub columns: Vec<String>,
    /// The units.
    pub units: Units,
}

/// Units of the report's numbers.
#[derive(Debug, Clone, Serialize)]
pub struct Units {
    /// Of A's linear rows.
    #[serde(rename = "A_linear")]
    pub a_linear: &'static str,
    /// Of A's angular rows.
    #[serde(rename = "A_angular")]
    pub a_angular: &'static str,
    /// Of the CoM.
    pub com: &'static str,
}

impl MomentumReport {
    /// `A(q)` and `h` of `state` on `model`, whose robot has the parts `names`.
    pub fn new(
        model: &Arc<Model>,
        names: &crate::robot::parts::RobotNames,
        state: &State,
    ) -> Result<Self, StateError> {
        let robot = Robot::new(model.clone(), names)?;
        let cfg = Configuration::new(model.clone(), &state.qpos)?;
        let map = CentroidalMomentum::new(robot.base).compute(&cfg);
        let h = map.momentum(&nalgebra::DVector::from_column_slice(&state.qvel));
        Ok(MomentumReport {
            total_mass: map.mass,
            com: [map.com.x, map.com.y, map.com.z],
            a: (0..6)
                .map(|r| map.matrix.row(r).iter().copied().collect())
                .collect(),
            h: h.as_slice().to_vec(),
            rows: ["p_x", "p_y", "p_z", "L_x", "L_y", "L_z"],
            columns: robot.dof_names(),
            units: Units {
                a_linear: "kg (p = A q̇ in kg·m/s)",
                a_angular: "kg·m² about the CoM, world axes",
                com: "m",
            },
        })
    }
}
