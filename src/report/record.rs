//! Record: one row of `timeseries.csv` per logged tick, with documented columns and units.

use serde::Serialize;

/// One logged instant; `commanded_*` from the controller, `measured_*` from MuJoCo (ground truth).
///
/// Serialized by the `csv` crate in field order, arrays and vectors flattened into one column per
/// entry, under the names [`header`] gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row<'a> {
    /// Simulated time [s].
    pub time: f64,
    /// Commanded base position [m] and orientation (w x y z).
    pub commanded_base: [f64; 7],
    /// Measured base position [m] and orientation (w x y z).
    pub measured_base: [f64; 7],
    /// Commanded base yaw, unwrapped [deg].
    pub commanded_base_yaw_deg: f64,
    /// Measured base yaw, unwrapped [deg].
    pub measured_base_yaw_deg: f64,
    /// Angle of the rotation between commanded and measured base orientation [deg].
    pub base_orientation_error_deg: f64,
    /// Measured CoM [m].
    pub measured_com: [f64; 3],
    /// Measured ‖linear momentum‖ [kg·m/s].
    pub measured_linear_momentum: f64,
    /// Measured ‖angular momentum about the CoM‖ [kg·m²/s].
    pub measured_angular_momentum: f64,
    /// ‖A q̇*‖ of the last command on the controller's model (linear and angular parts together).
    pub commanded_momentum: f64,
    /// Measured ‖h_lin − h₀_lin‖ [kg·m/s].
    pub measured_linear_momentum_drift: f64,
    /// Measured ‖h_ang − h₀_ang‖ about the CoM [kg·m²/s].
    pub measured_angular_momentum_drift: f64,
    /// ‖A q̇* − h₀‖ of the last command on the controller's model.
    pub commanded_momentum_residual: f64,
    /// Mean distance per point between s and s_d [px] (NaN while features are lost).
    pub visual_error_px: f64,
    /// Distance of each feature to its desired position [px].
    pub feature_errors_px: [f64; 4],
    /// 1 if the last frame lost the features.
    pub features_lost: u8,
    /// Status per level of the last solve (e.g. `fast`, `clarabel`, `hold`).
    pub qp_status: &'a [&'static str],
    /// Number of self-contacts.
    pub contacts: usize,
    /// The body pairs in contact, `A|B;C|D`.
    pub contact_pairs: &'a str,
    /// Feet drift from their initial positions [mm] (only with a foot restraint; NaN otherwise).
    pub feet_drift_mm: f64,
    /// The deepest interpenetration of two links in the physics [mm] (0 without contact).
    pub max_penetration_mm: f64,
    /// Distance of the nearest pair of links in the physics [mm] (NaN if not computed).
    pub measured_min_self_distance_mm: f64,
    /// That pair, `A|B`.
    pub measured_nearest_pair: &'a str,
    /// Distance of the nearest pair of links in the controller's model [mm].
    pub commanded_min_self_distance_mm: f64,
    /// Measured joint positions [rad], in hinge order.
    pub measured_joints: &'a [f64],
    /// Commanded joint positions [rad], in hinge order.
    pub commanded_joints: &'a [f64],
    /// Measured camera pose: position [m], quaternion w x y z (MuJoCo's camera convention).
    pub camera: [f64; 7],
    /// Distance [mm] and angle [deg] of the camera from the goal pose.
    pub camera_goal_error: [f64; 2],
    /// Detected features u0 v0 … u3 v3 [px] (NaN while lost).
    pub features_px: [f64; 8],
    /// Desired features s_d, u0 v0 … u3 v3 [px].
    pub desired_px: [f64; 8],
    /// Per level, the task error at the command.
    pub task_error: &'a [f64],
    /// The physics state: qpos (nq).
    pub qpos: &'a [f64],
    /// qvel (nv).
    pub qvel: &'a [f64],
    /// The constraint solver's warm start (nv).
    pub qacc_warmstart: &'a [f64],
}

/// What the columns depend on: the robot's hinges, the stack's levels and the model's sizes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// The hinge names, in model order.
    pub hinges: Vec<String>,
    /// The stack's levels.
    pub levels: usize,
    /// The model's nq.
    pub nq: usize,
    /// The model's nv.
    pub nv: usize,
}

impl Layout {
    /// The layout of a set-up run.
    pub fn of(setup: &crate::config::setup::Setup) -> Self {
        Layout {
            hinges: setup.robot.hinges.iter().map(|h| h.name.clone()).collect(),
            levels: setup.stack.levels.len(),
            nq: setup.physics.model().nq(),
            nv: setup.physics.model().nv(),
        }
    }

    /// The column names.
    pub fn header(&self) -> Vec<String> {
        header(&self.hinges, self.levels, self.nq, self.nv)
    }
}

/// The column names, for `hinges` joint names, `levels` stack levels and a model of `nq`
/// coordinates and `nv` dofs, in [`Row`]'s order.
fn header(hinges: &[String], levels: usize, nq: usize, nv: usize) -> Vec<String> {
    let mut h = vec!["time_s".to_string()];
    for prefix in ["commanded", "measured"] {
        for c in ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz"] {
            h.push(format!("{prefix}_base_{c}"));
        }
    }
    for c in [
        "commanded_base_yaw_deg",
        "measured_base_yaw_deg",
        "base_orientation_error_deg",
        "measured_com_x_m",
        "measured_com_y_m",
        "measured_com_z_m",
        "measured_linear_momentum_kgm_s",
        "measured_angular_momentum_kgm2_s",
        "commanded_momentum_norm",
        "measured_linear_momentum_drift_kgm_s",
        "measured_angular_momentum_drift_kgm2_s",
        "commanded_momentum_residual",
        "visual_error_px",
        "feature0_error_px",
        "feature1_error_px",
        "feature2_error_px",
        "feature3_error_px",
        "features_lost",
    ] {
        h.push(c.to_string());
    }
    for l in 0..levels {
        h.push(format!("qp_status_level{l}"));
    }
    for c in [
        "contacts",
        "contact_pairs",
        "feet_drift_mm",
        "max_penetration_mm",
        "measured_min_self_distance_mm",
        "measured_nearest_pair",
        "commanded_min_self_distance_mm",
    ] {
        h.push(c.to_string());
    }
    for name in hinges {
        h.push(format!("measured_{name}_rad"));
    }
    for name in hinges {
        h.push(format!("commanded_{name}_rad"));
    }
    for c in ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz"] {
        h.push(format!("measured_camera_{c}"));
    }
    h.push("camera_goal_distance_mm".into());
    h.push("camera_goal_angle_deg".into());
    for prefix in ["feature", "desired"] {
        for k in 0..4 {
            h.push(format!("{prefix}{k}_u_px"));
            h.push(format!("{prefix}{k}_v_px"));
        }
    }
    for l in 0..levels {
        h.push(format!("task_error_level{l}"));
    }
    for (name, n) in [("qpos", nq), ("qvel", nv), ("qacc_warmstart", nv)] {
        for i in 0..n {
            h.push(format!("{name}_{i}"));
        }
    }
    h
}

/// The column documentation written next to the CSV (`timeseries.md`).
pub const COLUMNS_DOC: &str = "# timeseries.csv columns\n\n\
Comma-separated, one header line, fields quoted where they hold a comma (RFC 4180, as the `csv` \
crate writes them); numbers in their shortest round-trip form (`1e-7`, `NaN`, `inf`).\n\n\
- `time_s`: simulated time [s], tick · timestep.\n\
- `commanded_base_*`: the controller's floating-base pose (its own open-loop configuration): position [m], quaternion w x y z.\n\
- `measured_base_*`: MuJoCo's base pose (ground truth), same units.\n\
- `commanded_base_yaw_deg`, `measured_base_yaw_deg`: yaw about world z [deg], unwrapped (may pass ±180°).\n\
- `base_orientation_error_deg`: angle of the rotation from measured to commanded base orientation [deg].\n\
- `measured_com_*`: CoM from MuJoCo's subtree CoM at the root [m].\n\
- `measured_linear_momentum_kgm_s`: ‖m · subtree_linvel(root)‖ [kg·m/s].\n\
- `measured_angular_momentum_kgm2_s`: ‖subtree_angmom(root)‖, about the CoM [kg·m²/s].\n\
- `commanded_momentum_norm`: ‖A q̇*‖ of the last command on the controller's model (6-vector norm; the CMC residual from rest; with an initial twist it is ≈ ‖h₀‖).\n\
- `measured_linear_momentum_drift_kgm_s`, `measured_angular_momentum_drift_kgm2_s`: ‖h − h₀‖ of MuJoCo's momentum against its value at t = 0, linear [kg·m/s] and angular about the CoM [kg·m²/s]: the conservation error, with or without an initial twist.\n\
- `commanded_momentum_residual`: ‖A q̇* − h₀‖ of the last command on the controller's model, h₀ = A(q₀) q̇₀ there (the CMC residual).\n\
- `visual_error_px`: mean distance per point between the detected features s and the desired s_d [px] (NaN while lost).\n\
- `featureK_error_px`: distance of feature K to its desired position [px].\n\
- `features_lost`: 1 if the last camera frame did not show exactly four dots (VS dropped).\n\
- `qp_status_levelL`: how level L of the cascade was solved: `fast` (equality-only optimum, exact), `active-set` (warm-started active set, KKT-checked, exact), `clarabel`, `clarabel-almost`, `hold` (failure: zero velocity), `-` (level empty, e.g. VS dropped).\n\
- `contacts`, `contact_pairs`: number of robot self-contacts and the body pairs `A|B` separated by `;`.\n\
- `feet_drift_mm`: largest displacement of a held foot from its initial position [mm] (NaN without foot restraint).\n\
- `max_penetration_mm`: the deepest interpenetration of two links in the physics [mm] (MuJoCo's contact distance; 0 without contact).\n\
- `measured_min_self_distance_mm`, `measured_nearest_pair`: distance of the nearest pair of link collision shapes in the physics [mm] (negative: interpenetration) and that pair `A|B`; `commanded_min_self_distance_mm`: the same in the controller's own model (what `SCA` sees). Exact distances between spheres, capsules and boxes; a cylinder is measured as the capsule that holds it and an ellipsoid as its bounding sphere, so their distances are lower bounds, never larger than the true ones (see `robot/geometry.rs`).\n\
- `measured_<joint>_rad`, `commanded_<joint>_rad`: joint positions, MuJoCo's and the controller's [rad]. The commanded ones of a row are the servo references (`ctrl`) that were applied up to that row's instant: the command computed at the previous control tick.\n\
- `measured_camera_*`: the on-board camera's pose in the physics: position [m], quaternion w x y z, MuJoCo's camera convention (looks along −z, y up).\n\
- `camera_goal_distance_mm`, `camera_goal_angle_deg`: how far that pose is from the goal pose the task asks for [mm, deg].\n\
- `featureK_u_px`, `featureK_v_px`: the detected features s in pixels (u right, v down, the centre of the top-left pixel at (0, 0)); NaN while lost. `desiredK_u_px`, `desiredK_v_px`: the desired s_d.\n\
- `task_error_levelL`: √(Σ ‖J q̇* − v_r‖²_W) over the active tasks of level L at the command q̇* (0 when the command does all the level asks; NaN when the level is empty or after a hold), in the weighted units of its tasks per second.\n\
- `qpos_I`, `qvel_I`: MuJoCo's full state, in MuJoCo's order (`floatsim model --json` gives each joint's `qposadr` and `dofadr`); `qacc_warmstart_I`: the constraint solver's warm start. With `time_s`, these and the next row's commanded joint positions (the servo references applied until then) restart the physics bit for bit: log at the control rate (`--log-rate`) to replay every tick.\n";
