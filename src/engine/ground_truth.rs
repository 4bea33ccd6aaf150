//! GroundTruth: MuJoCo's measurements of the run, compared with what the controller commanded.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use crate::control::command_source::CommandSource;
use crate::mujoco::{take_warnings, BodyId, CameraId, Data, ObjectId};
use crate::report::summary::{CameraGoalError, SummaryBuilder};
use crate::robot::centroidal::subtree_momentum;
use crate::robot::collision_pairs::{CollisionPairs, PairDistance};
use crate::robot::frames::{isometry_from_pos_quat, yaw};
use crate::robot::parts::{Hinge, Robot};

/// A joint faster than this [rad/s] means the physics has run away.
const RUNAWAY_SPEED: f64 = 100.0;

/// MuJoCo's state at one instant, as floatsim reads it.
#[derive(Debug, Clone)]
pub struct Measured {
    /// Base position [m] and orientation (w x y z).
    pub base: [f64; 7],
    /// CoM [m] (root subtree CoM).
    pub com: Vector3<f64>,
    /// ‖linear momentum‖ [kg·m/s].
    pub linear: f64,
    /// ‖angular momentum about the CoM‖ [kg·m²/s].
    pub angular: f64,
    /// ‖h_lin − h₀_lin‖ [kg·m/s], h₀ MuJoCo's momentum at t = 0.
    pub linear_drift: f64,
    /// ‖h_ang − h₀_ang‖ about the CoM [kg·m²/s].
    pub angular_drift: f64,
    /// Heading of the camera's line of sight about world z [rad], when asked for.
    pub camera_heading: Option<f64>,
    /// The camera's pose, position [m] and quaternion (w x y z) in MuJoCo's camera convention
    /// (looks along −z, y up), when asked for.
    pub camera_pose: Option<[f64; 7]>,
}

/// Commanded against measured, at one tick.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The measurement.
    pub measured: Measured,
    /// The controller's base pose (position [m], quaternion w x y z).
    pub commanded_base: [f64; 7],
    /// Commanded base yaw, unwrapped [deg].
    pub commanded_base_yaw_deg: f64,
    /// Measured base yaw, unwrapped [deg].
    pub measured_base_yaw_deg: f64,
    /// Angle between commanded and measured base orientation [deg].
    pub orientation_error_deg: f64,
    /// Measured camera yaw from its initial heading, unwrapped [deg].
    pub camera_yaw_deg: f64,
    /// Distance [mm] and angle [deg] of the measured camera pose from the goal, at rows that
    /// measured the camera.
    pub camera_goal_error: Option<(f64, f64)>,
    /// Largest drift of a held foot [mm] (NaN without held feet).
    pub feet_drift_mm: f64,
    /// The nearest pair of links in the physics: its distance [m] and name (None for a robot
    /// whose collision shapes the distances do not cover).
    pub measured_nearest: Option<(f64, usize)>,
    /// The nearest distance between links in the controller's model [m] (at logged rows).
    pub commanded_nearest: Option<f64>,
}

/// Keeps an angle continuous across ±π.
#[derive(Debug, Clone, Copy)]
struct Unwrap {
    last: f64,
    total: f64,
}

impl Unwrap {
    fn new(a: f64) -> Self {
        Unwrap { last: a, total: a }
    }

    fn update(&mut self, a: f64) -> f64 {
        let d = (a - self.last + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        self.last = a;
        self.total += d;
        self.total
    }
}

fn quat(p: &[f64; 7]) -> UnitQuaternion<f64> {
    isometry_from_pos_quat(&p[..3], &p[3..]).rotation
}

/// The ground-truth stage: measures the physics and compares it with the controller's model.
pub struct GroundTruth {
    base: BodyId,
    base_qpos: usize,
    camera: CameraId,
    hinges: Vec<Hinge>,
    torso_yaw: Option<Hinge>,
    torso_limit: f64,
    feet: Vec<usize>,
    feet0: Vec<Vector3<f64>>,
    com0: Vector3<f64>,
    commanded_com0: Vector3<f64>,
    commanded_yaw: Unwrap,
    measured_yaw: Unwrap,
    camera_heading: Unwrap,
    heading0: f64,
    /// The camera yaw at the last measurement that had it [deg].
    camera_yaw_deg: f64,
    /// The goal camera pose, MuJoCo's camera convention.
    camera_goal: Isometry3<f64>,
    /// The link pairs of the physics model and of the controller's model.
    physics_pairs: Option<CollisionPairs>,
    controller_pairs: Option<CollisionPairs>,
    near: Vec<PairDistance>,
    /// MuJoCo's momentum at t = 0 (linear, angular about the CoM).
    h0: nalgebra::Vector6<f64>,
    /// The base attitude the run aims for, if any (the summary's attitude figures).
    attitude_target: Option<nalgebra::UnitQuaternion<f64>>,
}

/// Pairs within this distance [m] at a logged row count in the per-pair minima of the summary.
const PAIR_REPORT_DISTANCE: f64 = 0.1;

impl GroundTruth {
    /// At the physics state of t = 0 (after `mj_forward`), with the feet of a foot restraint
    /// tracked if `feet_held`.
    pub fn new(
        physics: &mut Data,
        robot: &Robot,
        controller: &dyn CommandSource,
        goal: &crate::config::goal::Goal,
        feet_held: bool,
    ) -> Result<Self, crate::mujoco::MujocoError> {
        let torso_yaw = robot.reported_joint().cloned();
        let feet: Vec<usize> = if feet_held {
            robot.feet.iter().map(|b| b.index()).collect()
        } else {
            Vec::new()
        };
        let feet0 = feet
            .iter()
            .map(|&b| Vector3::from_column_slice(&physics.xpos()[3 * b..3 * b + 3]))
            .collect();
        let mut truth = GroundTruth {
            base: robot.base,
            base_qpos: robot.base_qpos,
            camera: robot.camera,
            hinges: robot.hinges.clone(),
            // A continuous hinge has no limit to saturate: its ratio is undefined (NaN), not 0.
            torso_limit: torso_yaw
                .as_ref()
                .filter(|h| h.is_limited())
                .map_or(f64::NAN, Hinge::limit),
            torso_yaw,
            feet,
            feet0,
            com0: Vector3::zeros(),
            commanded_com0: controller.configuration().com(robot.base),
            commanded_yaw: Unwrap::new(0.0),
            measured_yaw: Unwrap::new(0.0),
            camera_heading: Unwrap::new(0.0),
            heading0: 0.0,
            camera_yaw_deg: 0.0,
            camera_goal: goal.world_from_optical_goal
                * crate::vision::pinhole::mujoco_camera_from_optical().inverse(),
            // A robot with shapes the distances do not cover has no distances to report; SCA
            // refuses it with the reason when it is in the stack.
            physics_pairs: CollisionPairs::new(physics.model_arc(), robot.base).ok(),
            controller_pairs: CollisionPairs::new(
                controller.configuration().data().model_arc(),
                controller.robot().base,
            )
            .ok(),
            near: Vec::new(),
            h0: nalgebra::Vector6::zeros(),
            attitude_target: None,
        };
        let m0 = truth.measure(physics, true);
        truth.h0 = subtree_momentum(physics, robot.base);
        let yaw0 = yaw(&quat(&m0.base));
        truth.com0 = m0.com;
        truth.commanded_yaw = Unwrap::new(yaw0);
        truth.measured_yaw = Unwrap::new(yaw0);
        let heading0 = m0.camera_heading.expect("asked for");
        truth.camera_heading = Unwrap::new(heading0);
        truth.heading0 = heading0;
        Ok(truth)
    }

    /// With the base attitude the run aims for (None: no attitude figures).
    pub fn with_attitude_target(mut self, target: Option<nalgebra::UnitQuaternion<f64>>) -> Self {
        self.attitude_target = target;
        self
    }

    /// The physics' pairs left out because they overlap in every posture (`A|B`).
    pub fn pairs_left_out(&self) -> Vec<String> {
        self.physics_pairs.as_ref().map_or_else(Vec::new, |p| {
            p.left_out().iter().map(|l| l.pair.clone()).collect()
        })
    }

    /// How the physics' pair distances are computed, when a mesh is among them.
    pub fn mesh_distances(&self) -> Option<String> {
        self.physics_pairs
            .as_ref()
            .and_then(|p| p.mesh_distances())
            .map(str::to_string)
    }

    /// MuJoCo's momentum at t = 0: linear [kg·m/s], angular about the CoM [kg·m²/s].
    pub fn initial_momentum(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.h0[i])
    }

    /// Reads MuJoCo's state after `mj_step`: recomputes just what the ground truth reads, the
    /// camera's pose only `with_camera` (camera frames and logged rows: the frame rendered at
    /// this tick must be seen from this state).
    pub fn measure(&self, physics: &mut Data, with_camera: bool) -> Measured {
        // After mj_step the positions are new but the derived quantities are not: recompute
        // just what the ground truth reads (no collision or constraint work).
        physics.kinematics();
        physics.com_pos();
        physics.com_vel();
        if with_camera {
            physics.camlight();
        }
        self.measure_forwarded(physics, with_camera)
    }

    /// Reads MuJoCo's state once the forward pass's position and velocity stages are current
    /// at it ([`crate::engine::collision_skip::CollisionSkip::forward`]): only the subtree
    /// velocities are left to compute (`mj_forward` computes them for sensors that need them).
    pub fn measure_forwarded(&self, physics: &mut Data, with_camera: bool) -> Measured {
        physics.subtree_vel();
        let camera = with_camera.then(|| {
            let cam = self.camera.index();
            let m = &physics.cam_xmat()[9 * cam..9 * cam + 9];
            let p = &physics.cam_xpos()[3 * cam..3 * cam + 3];
            let r =
                nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_row_slice(m));
            let q = UnitQuaternion::from_rotation_matrix(&r);
            // Line of sight is the camera's −z axis (third column of the row-major matrix).
            let heading = (-m[5]).atan2(-m[2]);
            (heading, [p[0], p[1], p[2], q.w, q.i, q.j, q.k])
        });
        let b = self.base.index();
        let q = physics.qpos();
        let base: [f64; 7] = std::array::from_fn(|i| q[self.base_qpos + i]);
        let c = &physics.subtree_com()[3 * b..3 * b + 3];
        let h = subtree_momentum(physics, self.base);
        let drift = h - self.h0;

        Measured {
            base,
            com: Vector3::new(c[0], c[1], c[2]),
            linear: h.fixed_rows::<3>(0).norm(),
            angular: h.fixed_rows::<3>(3).norm(),
            linear_drift: drift.fixed_rows::<3>(0).norm(),
            angular_drift: drift.fixed_rows::<3>(3).norm(),
            camera_heading: camera.map(|c| c.0),
            camera_pose: camera.map(|c| c.1),
        }
    }

    /// Why the physics cannot go on at time `t` (a MuJoCo warning, a NaN state, a joint that
    /// ran away), if it cannot.
    pub fn trouble(&self, physics: &Data, t: f64) -> Option<String> {
        let warnings = take_warnings();
        if !warnings.is_empty() {
            return Some(format!(
                "MuJoCo warning at t = {t} s: {}",
                warnings.join("; ")
            ));
        }
        let diverged = physics
            .qpos()
            .iter()
            .chain(physics.qvel())
            .any(|v| !v.is_finite());
        if diverged {
            return Some(format!(
                "the physics state became NaN/infinite at t = {t} s"
            ));
        }
        self.hinges
            .iter()
            .find(|h| physics.qvel()[h.dof].abs() > RUNAWAY_SPEED)
            .map(|h| {
                format!(
                    "joint {} ran away (|q̇| = {:.0} rad/s > {RUNAWAY_SPEED} rad/s) at t = {t} s",
                    h.name,
                    physics.qvel()[h.dof].abs()
                )
            })
    }

    /// The nearest pair of links in the physics at its current kinematics (None for a robot
    /// whose shapes the distances do not cover); once per compared tick, before
    /// [`GroundTruth::compare`], which it starts from the last call's nearest pair.
    pub fn nearest_pair(&mut self, physics: &Data) -> Option<PairDistance> {
        self.physics_pairs.as_mut().and_then(|p| p.nearest(physics))
    }

    /// Commanded against measured at this tick (unwraps the yaw angles, so call it once per tick),
    /// with the physics' `nearest` pair from [`GroundTruth::nearest_pair`]; the controller
    /// model's nearest links only at a `logged` row.
    pub fn compare(
        &mut self,
        physics: &Data,
        measured: Measured,
        nearest: Option<PairDistance>,
        controller: &dyn CommandSource,
        logged: bool,
    ) -> Comparison {
        let cfg_q = controller.configuration().qpos();
        let commanded_base: [f64; 7] = std::array::from_fn(|i| cfg_q[self.base_qpos + i]);
        let (qc, qm) = (quat(&commanded_base), quat(&measured.base));
        let commanded_base_yaw_deg = self.commanded_yaw.update(yaw(&qc)).to_degrees();
        let measured_base_yaw_deg = self.measured_yaw.update(yaw(&qm)).to_degrees();
        let orientation_error_deg = (qc * qm.inverse()).angle().to_degrees();
        if let Some(heading) = measured.camera_heading {
            self.camera_yaw_deg =
                (self.camera_heading.update(heading) - self.heading0).to_degrees();
        }
        let camera_yaw_deg = self.camera_yaw_deg;
        let camera_goal_error = measured.camera_pose.map(|p| {
            let pose = isometry_from_pos_quat(&p[..3], &p[3..]);
            let d = self.camera_goal.inverse() * pose;
            (
                d.translation.vector.norm() * 1000.0,
                d.rotation.angle().to_degrees(),
            )
        });
        let feet_drift_mm = self
            .feet
            .iter()
            .zip(&self.feet0)
            .map(|(&b, p0)| {
                (Vector3::from_column_slice(&physics.xpos()[3 * b..3 * b + 3]) - p0).norm() * 1000.0
            })
            .fold(if self.feet.is_empty() { f64::NAN } else { 0.0 }, f64::max);
        let measured_nearest = nearest.map(|d| (d.closest.distance, d.pair));
        let commanded_nearest = self
            .controller_pairs
            .as_mut()
            .filter(|_| logged)
            .and_then(|p| p.nearest(controller.configuration().data()))
            .map(|d| d.closest.distance);
        Comparison {
            measured,
            commanded_base,
            commanded_base_yaw_deg,
            measured_base_yaw_deg,
            orientation_error_deg,
            camera_yaw_deg,
            camera_goal_error,
            feet_drift_mm,
            measured_nearest,
            commanded_nearest,
        }
    }

    /// Whether the pairs' distances cover every pair MuJoCo checks (none left out as
    /// overlapping in every posture).
    pub fn covers_every_pair(&self) -> bool {
        self.physics_pairs
            .as_ref()
            .is_some_and(|p| p.left_out().is_empty())
    }

    /// A bound from below on the distance of every pair MuJoCo checks at `physics` [m]
    /// (kinematics current): the nearest pair's, or the rigid pairs' if nearer; None when the
    /// distances do not cover every pair (no distances, or pairs left out as overlapping).
    pub fn nearest_bound(&self, physics: &Data) -> Option<f64> {
        let pairs = self
            .physics_pairs
            .as_ref()
            .filter(|_| self.covers_every_pair())?;
        Some(pairs.nearest_distance(physics)?.min(pairs.rigid_distance()))
    }

    /// A bound from below on the distance of the physics pairs left out as rigid [m].
    pub fn rigid_distance(&self) -> f64 {
        self.physics_pairs
            .as_ref()
            .map_or(f64::NEG_INFINITY, |p| p.rigid_distance())
    }

    /// The name `A|B` of a physics pair.
    pub fn pair_name(&self, pair: usize) -> &str {
        self.physics_pairs.as_ref().map_or("", |p| p.name(pair))
    }

    /// At a logged row: every physics pair within 10 cm into the summary's per-pair minima.
    pub fn log_pairs(&mut self, physics: &Data, builder: &mut SummaryBuilder) {
        let Some(pairs) = &self.physics_pairs else {
            return;
        };
        pairs.within(physics, PAIR_REPORT_DISTANCE, &mut self.near);
        let minima = &mut builder.summary.min_self_distance_mm.pairs;
        for d in &self.near {
            let mm = d.closest.distance * 1000.0;
            let entry = minima.entry(pairs.name(d.pair).to_string()).or_insert(mm);
            *entry = entry.min(mm);
        }
    }

    /// Folds a comparison at time `t` into the summary's final values and maxima.
    pub fn summarize(
        &self,
        c: &Comparison,
        physics: &Data,
        controller: &dyn CommandSource,
        t: f64,
        builder: &mut SummaryBuilder,
    ) {
        let s = &mut builder.summary;
        s.sim_time_s = t;
        SummaryBuilder::max(
            &mut s.max_base_yaw_error_deg,
            (c.commanded_base_yaw_deg - c.measured_base_yaw_deg).abs(),
        );
        SummaryBuilder::max(
            &mut s.max_base_orientation_error_deg,
            c.orientation_error_deg,
        );
        if let Some(target) = self.attitude_target {
            let measured = target.angle_to(&quat(&c.measured.base)).to_degrees();
            let commanded = target.angle_to(&quat(&c.commanded_base)).to_degrees();
            let a = s
                .attitude
                .get_or_insert(crate::report::summary::AttitudeFigures {
                    target: [target.w, target.i, target.j, target.k],
                    initial_error_deg: measured,
                    ..Default::default()
                });
            a.final_error_deg = measured;
            a.final_error_commanded_deg = commanded;
            // As `converged_at_s`: from when on it stays below, not a pass through 2° mid-cycle.
            if measured >= 2.0 {
                a.reached_at_s = None;
            } else if a.reached_at_s.is_none() {
                a.reached_at_s = Some(t);
            }
        }
        s.final_base_yaw_commanded_deg = c.commanded_base_yaw_deg;
        s.final_base_yaw_measured_deg = c.measured_base_yaw_deg;
        s.final_camera_yaw_measured_deg = c.camera_yaw_deg;
        if let Some((mm, deg)) = c.camera_goal_error {
            s.final_camera_goal_error = CameraGoalError {
                position_mm: mm,
                orientation_deg: deg,
            };
        }
        SummaryBuilder::max(
            &mut s.com_drift_mm,
            (c.measured.com - self.com0).norm() * 1000.0,
        );
        SummaryBuilder::max(
            &mut s.commanded_com_drift_mm,
            (controller.configuration().com(self.base) - self.commanded_com0).norm() * 1000.0,
        );
        SummaryBuilder::max(&mut s.max_linear_momentum, c.measured.linear);
        SummaryBuilder::max(&mut s.max_angular_momentum, c.measured.angular);
        SummaryBuilder::max(&mut s.max_linear_momentum_drift, c.measured.linear_drift);
        SummaryBuilder::max(&mut s.max_angular_momentum_drift, c.measured.angular_drift);
        let q = physics.qpos();
        for h in &self.hinges {
            let excess = (h.range.0 - q[h.qpos]).max(q[h.qpos] - h.range.1).max(0.0);
            SummaryBuilder::max(&mut s.max_joint_limit_excess_rad, excess);
        }
        if let Some(h) = &self.torso_yaw {
            let torso = physics.qpos()[h.qpos];
            SummaryBuilder::max(&mut s.max_torso_yaw_rad, torso.abs());
            s.max_torso_yaw_ratio = s.max_torso_yaw_rad / self.torso_limit;
        }
        if !self.feet.is_empty() {
            let f = s.feet_drift_mm.get_or_insert(0.0);
            SummaryBuilder::max(f, c.feet_drift_mm);
        }
        let distances = &mut s.min_self_distance_mm;
        if let Some((d, _)) = c.measured_nearest {
            SummaryBuilder::min(&mut distances.measured, d * 1000.0);
        }
        if let Some(d) = c.commanded_nearest {
            SummaryBuilder::min(&mut distances.commanded, d * 1000.0);
        }
    }
}
