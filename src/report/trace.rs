//! Trace: the logged rows as typed columns for the plots and the report, bounded in length.
//!
//! The CSV on disk holds every logged row; the trace keeps at most [`MAX_POINTS`] of them, so a
//! run's memory does not grow with its duration: when it is full, every other point is dropped
//! and from then on only every other row is kept (the stride doubles).

use crate::report::record::Row;

/// At most this many points per column (a default 60 s run logs 601).
pub const MAX_POINTS: usize = 8192;

/// One column per plotted quantity; entry `i` of every column belongs to `time[i]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// The hinge names, in the order of the joint columns.
    pub hinges: Vec<String>,
    /// Simulated time [s].
    pub time: Vec<f64>,
    /// Commanded base yaw, unwrapped [deg].
    pub commanded_base_yaw_deg: Vec<f64>,
    /// Measured base yaw, unwrapped [deg].
    pub measured_base_yaw_deg: Vec<f64>,
    /// Commanded base position x, y, z [m].
    pub commanded_base_position: [Vec<f64>; 3],
    /// Measured base position x, y, z [m].
    pub measured_base_position: [Vec<f64>; 3],
    /// Measured CoM x, y, z [m].
    pub measured_com: [Vec<f64>; 3],
    /// Commanded base orientation (w x y z).
    pub commanded_base_quat: [Vec<f64>; 4],
    /// Measured base orientation (w x y z).
    pub measured_base_quat: [Vec<f64>; 4],
    /// Measured ‖linear momentum‖ [kg·m/s].
    pub measured_linear_momentum: Vec<f64>,
    /// Measured ‖angular momentum‖ about the CoM [kg·m²/s].
    pub measured_angular_momentum: Vec<f64>,
    /// ‖A q̇*‖ of the commands.
    pub commanded_momentum: Vec<f64>,
    /// Mean visual error per point [px] (NaN while lost).
    pub visual_error_px: Vec<f64>,
    /// Distance of the nearest pair of links in the physics [mm].
    pub measured_min_self_distance_mm: Vec<f64>,
    /// The same in the controller's model [mm].
    pub commanded_min_self_distance_mm: Vec<f64>,
    /// Measured joint positions [rad], one column per hinge.
    pub measured_joints: Vec<Vec<f64>>,
    /// Commanded joint positions [rad], one column per hinge.
    pub commanded_joints: Vec<Vec<f64>>,
    stride: usize,
    offered: usize,
}

impl Trace {
    /// An empty trace for a robot with these hinges.
    pub fn new(hinges: Vec<String>) -> Self {
        let n = hinges.len();
        Trace {
            hinges,
            measured_joints: vec![Vec::new(); n],
            commanded_joints: vec![Vec::new(); n],
            stride: 1,
            ..Trace::default()
        }
    }

    /// Number of points kept.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether no point was kept.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The measured and commanded columns of hinge `name`, if the robot has it.
    pub fn joint(&self, name: &str) -> Option<(&[f64], &[f64])> {
        let i = self.hinges.iter().position(|h| h == name)?;
        Some((&self.measured_joints[i], &self.commanded_joints[i]))
    }

    /// Offers a logged row; it is kept if it falls on the current stride.
    pub fn push(&mut self, row: &Row) {
        let keep = self.offered.is_multiple_of(self.stride);
        self.offered += 1;
        if !keep {
            return;
        }
        self.time.push(row.time);
        self.commanded_base_yaw_deg.push(row.commanded_base_yaw_deg);
        self.measured_base_yaw_deg.push(row.measured_base_yaw_deg);
        for a in 0..3 {
            self.commanded_base_position[a].push(row.commanded_base[a]);
            self.measured_base_position[a].push(row.measured_base[a]);
            self.measured_com[a].push(row.measured_com[a]);
        }
        for k in 0..4 {
            self.commanded_base_quat[k].push(row.commanded_base[3 + k]);
            self.measured_base_quat[k].push(row.measured_base[3 + k]);
        }
        self.measured_linear_momentum
            .push(row.measured_linear_momentum);
        self.measured_angular_momentum
            .push(row.measured_angular_momentum);
        self.commanded_momentum.push(row.commanded_momentum);
        self.visual_error_px.push(row.visual_error_px);
        self.measured_min_self_distance_mm
            .push(row.measured_min_self_distance_mm);
        self.commanded_min_self_distance_mm
            .push(row.commanded_min_self_distance_mm);
        for (column, &v) in self.measured_joints.iter_mut().zip(row.measured_joints) {
            column.push(v);
        }
        for (column, &v) in self.commanded_joints.iter_mut().zip(row.commanded_joints) {
            column.push(v);
        }
        if self.time.len() >= MAX_POINTS {
            self.halve();
        }
    }

    /// Keeps every other point and doubles the stride (points stay evenly spaced in rows).
    fn halve(&mut self) {
        fn thin(v: &mut Vec<f64>) {
            let mut k = 0;
            v.retain(|_| {
                k += 1;
                k % 2 == 1
            });
        }
        thin(&mut self.time);
        thin(&mut self.commanded_base_yaw_deg);
        thin(&mut self.measured_base_yaw_deg);
        for a in 0..3 {
            thin(&mut self.commanded_base_position[a]);
            thin(&mut self.measured_base_position[a]);
            thin(&mut self.measured_com[a]);
        }
        for k in 0..4 {
            thin(&mut self.commanded_base_quat[k]);
            thin(&mut self.measured_base_quat[k]);
        }
        thin(&mut self.measured_linear_momentum);
        thin(&mut self.measured_angular_momentum);
        thin(&mut self.commanded_momentum);
        thin(&mut self.visual_error_px);
        thin(&mut self.measured_min_self_distance_mm);
        thin(&mut self.commanded_min_self_distance_mm);
        self.measured_joints.iter_mut().for_each(thin);
        self.commanded_joints.iter_mut().for_each(thin);
        self.stride *= 2;
    }
}
