//! Record: one row of `timeseries.csv` per logged tick, with documented columns and units.

use std::fmt::Write as _;

/// One logged instant; `commanded_*` from the controller, `measured_*` from MuJoCo (ground truth).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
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
    /// Mean distance per point between s and s_d [px] (NaN while features are lost).
    pub visual_error_px: f64,
    /// Distance of each feature to its desired position [px].
    pub feature_errors_px: [f64; 4],
    /// Whether the last frame lost the features.
    pub features_lost: bool,
    /// Status per level of the last solve (e.g. `fast`, `clarabel`, `failed`).
    pub qp_status: Vec<String>,
    /// Number of self-contacts and the body pairs (`A|B;C|D`).
    pub contacts: (usize, String),
    /// Measured joint positions [rad], in hinge order.
    pub measured_joints: Vec<f64>,
    /// Commanded joint positions [rad], in hinge order.
    pub commanded_joints: Vec<f64>,
    /// Feet drift from their initial positions [mm] (only with a foot restraint; NaN otherwise).
    pub feet_drift_mm: f64,
}

/// The CSV header, for `hinges` joint names and `levels` stack levels.
pub fn header(hinges: &[String], levels: usize) -> String {
    let mut h = String::from("time_s");
    for prefix in ["commanded", "measured"] {
        for c in ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz"] {
            let _ = write!(h, ",{prefix}_base_{c}");
        }
    }
    h.push_str(",commanded_base_yaw_deg,measured_base_yaw_deg,base_orientation_error_deg");
    h.push_str(",measured_com_x_m,measured_com_y_m,measured_com_z_m");
    h.push_str(
        ",measured_linear_momentum_kgm_s,measured_angular_momentum_kgm2_s,commanded_momentum_norm",
    );
    h.push_str(",visual_error_px,feature0_error_px,feature1_error_px,feature2_error_px,feature3_error_px,features_lost");
    for l in 0..levels {
        let _ = write!(h, ",qp_status_level{l}");
    }
    h.push_str(",contacts,contact_pairs,feet_drift_mm");
    for name in hinges {
        let _ = write!(h, ",measured_{name}_rad");
    }
    for name in hinges {
        let _ = write!(h, ",commanded_{name}_rad");
    }
    h.push('\n');
    h
}

/// Appends one row in the header's order. Numbers print in Rust's shortest round-trip form,
/// so the file is the same bit for bit for the same run.
pub fn append(out: &mut String, row: &Row, levels: usize) {
    let _ = write!(out, "{}", row.time);
    for v in row.commanded_base.iter().chain(&row.measured_base) {
        let _ = write!(out, ",{v}");
    }
    let _ = write!(
        out,
        ",{},{},{}",
        row.commanded_base_yaw_deg, row.measured_base_yaw_deg, row.base_orientation_error_deg
    );
    for v in &row.measured_com {
        let _ = write!(out, ",{v}");
    }
    let _ = write!(
        out,
        ",{},{},{}",
        row.measured_linear_momentum, row.measured_angular_momentum, row.commanded_momentum
    );
    let _ = write!(out, ",{}", row.visual_error_px);
    for v in &row.feature_errors_px {
        let _ = write!(out, ",{v}");
    }
    let _ = write!(out, ",{}", row.features_lost as u8);
    for l in 0..levels {
        let _ = write!(out, ",{}", row.qp_status.get(l).map_or("-", |s| s.as_str()));
    }
    let _ = write!(
        out,
        ",{},{},{}",
        row.contacts.0, row.contacts.1, row.feet_drift_mm
    );
    for v in row.measured_joints.iter().chain(&row.commanded_joints) {
        let _ = write!(out, ",{v}");
    }
    out.push('\n');
}

/// The column documentation written next to the CSV (`timeseries.md`).
pub const COLUMNS_DOC: &str = "# timeseries.csv columns\n\n\
- `time_s`: simulated time [s], tick · timestep.\n\
- `commanded_base_*`: the controller's floating-base pose (its own open-loop configuration): position [m], quaternion w x y z.\n\
- `measured_base_*`: MuJoCo's base pose (ground truth), same units.\n\
- `commanded_base_yaw_deg`, `measured_base_yaw_deg`: yaw about world z [deg], unwrapped (may pass ±180°).\n\
- `base_orientation_error_deg`: angle of the rotation from measured to commanded base orientation [deg].\n\
- `measured_com_*`: CoM from MuJoCo's subtree CoM at the root [m].\n\
- `measured_linear_momentum_kgm_s`: ‖m · subtree_linvel(root)‖ [kg·m/s].\n\
- `measured_angular_momentum_kgm2_s`: ‖subtree_angmom(root)‖, about the CoM [kg·m²/s].\n\
- `commanded_momentum_norm`: ‖A q̇*‖ of the last command on the controller's model (6-vector norm; the CMC residual when CMC is in the stack).\n\
- `visual_error_px`: mean distance per point between the detected features s and the desired s_d [px] (NaN while lost).\n\
- `featureK_error_px`: distance of feature K to its desired position [px].\n\
- `features_lost`: 1 if the last camera frame did not show exactly four dots (VS dropped).\n\
- `qp_status_levelL`: how level L of the cascade was solved: `fast` (equality-only optimum, exact), `active-set` (warm-started active set, KKT-checked, exact), `clarabel`, `clarabel-almost`, `hold` (failure: zero velocity), `-` (level empty, e.g. VS dropped).\n\
- `contacts`, `contact_pairs`: number of robot self-contacts and the body pairs `A|B` separated by `;`.\n\
- `feet_drift_mm`: largest displacement of a held foot from its initial position [mm] (NaN without foot restraint).\n\
- `measured_<joint>_rad`, `commanded_<joint>_rad`: joint positions, MuJoCo's and the controller's [rad].\n";
