//! State: a robot state a user gives as JSON (`{"qpos": [..], "qvel": [..]}`), checked against the
//! model, and its centroidal momentum as `floatsim cmm` reports it.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::mujoco::{Model, MujocoError};
use crate::robot::centroidal::CentroidalMomentum;
use crate::robot::coman::Coman;
use crate::robot::configuration::Configuration;

/// Why a state file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StateError {
    /// The file cannot be read.
    #[error("cannot read state file '{}': {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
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
        let text = std::fs::read_to_string(path).map_err(|source| StateError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let s: State = serde_json::from_str(&text).map_err(|e| StateError::Parse {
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
        if let Some(i) = s.qpos.iter().chain(&s.qvel).position(|v| !v.is_finite()) {
            return Err(invalid(format!(
                "entry {i} of qpos/qvel is not a finite number"
            )));
        }
        Ok(s)
    }
}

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
    /// `A(q)` and `h` of `state` on `model`.
    pub fn new(model: &Arc<Model>, state: &State) -> Result<Self, StateError> {
        let robot = Coman::new(model.clone())?;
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
