//! The checks of a [`Scenario`]: every number within the range that makes sense for it, every
//! `[task.NAME]` table against its task's own parameters; the first problem is named by its key.

use crate::config::scenario::{
    flat_key, Scenario, ScenarioError, MAX_CONTROLLER_DEADLINE_S, MAX_DURATION_S, MAX_JOINT_SPEED,
    MAX_LOG_ROWS, MAX_POSITION, MAX_WEIGHT, TASK_KEYS,
};
use crate::input::shown;

/// `v` within `[lo, hi]` (`(lo, hi]` when `open_lo`), said in the error with the unit.
fn within(
    key: &'static str,
    v: f64,
    lo: f64,
    hi: f64,
    open_lo: bool,
    unit: &str,
) -> Result<(), ScenarioError> {
    let above = if open_lo { v > lo } else { v >= lo };
    if v.is_finite() && above && v <= hi {
        Ok(())
    } else {
        let lower = if open_lo {
            format!("> {lo}")
        } else {
            format!("≥ {lo}")
        };
        Err(ScenarioError {
            key,
            message: format!(
                "{} is out of range: valid {lower} and ≤ {hi}{unit}",
                shown(v)
            ),
        })
    }
}

/// `v` finite and > 0.
fn positive(key: &'static str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError {
            key,
            message: format!("{} must be a finite number > 0", shown(v)),
        })
    }
}

/// A weight within `[0, MAX_WEIGHT]`.
fn weight(key: &'static str, v: f64) -> Result<(), ScenarioError> {
    within(key, v, 0.0, MAX_WEIGHT, false, "")
}

impl Scenario {
    /// Checks every number; the first bad one is named.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.validate_scene_and_time()?;
        self.validate_tasks()?;
        self.validate_disturbances()?;
        self.validate_attitude()?;
        self.validate_external_controller()?;
        self.validate_task_tables()
    }

    /// A gain within `[0, control rate]`: above it, it overshoots within one tick.
    fn gain(&self, key: &'static str, v: f64) -> Result<(), ScenarioError> {
        within(
            key,
            v,
            0.0,
            self.control_rate.max(0.0),
            false,
            " 1/s (the control rate)",
        )
    }

    /// The scene, the duration, the goal and the rates.
    fn validate_scene_and_time(&self) -> Result<(), ScenarioError> {
        if self.scene.is_some() && self.mjcf.is_some() {
            return Err(ScenarioError {
                key: "scene",
                message: "a built-in scene and an MJCF ('mjcf') are alternatives: set one of them"
                    .into(),
            });
        }
        positive("duration", self.duration)?;
        if self.duration > MAX_DURATION_S {
            return Err(ScenarioError {
                key: "duration",
                message: format!(
                    "{} s is longer than the {MAX_DURATION_S} s a run may last",
                    shown(self.duration)
                ),
            });
        }
        let rows = self.duration * self.log_rate.unwrap_or(self.camera_rate);
        if rows.is_finite() && rows > MAX_LOG_ROWS {
            return Err(ScenarioError {
                key: "log_rate",
                message: format!("{rows:.0} rows of timeseries.csv are more than the {MAX_LOG_ROWS:.0} a run keeps; lower the log rate or the duration"),
            });
        }
        if !self.yaw_target.is_finite() {
            return Err(ScenarioError {
                key: "yaw_target",
                message: format!("{} must be a finite angle [rad]", shown(self.yaw_target)),
            });
        }
        if let Some(p) = self.goal_camera_pose {
            let norm = (p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]).sqrt();
            if p[..3].iter().any(|v| !(v.abs() <= MAX_POSITION)) {
                return Err(ScenarioError {
                    key: "goal_camera_pose",
                    message: format!(
                        "position {:?} m is out of range: valid |x|, |y|, |z| ≤ {MAX_POSITION} m",
                        &p[..3]
                    ),
                });
            }
            if p.iter().any(|v| !v.is_finite()) || (norm - 1.0).abs() > 1e-6 {
                return Err(ScenarioError {
                    key: "goal_camera_pose",
                    message: format!("{p:?} must be 7 finite numbers: x y z [m] and a unit quaternion w x y z (its norm is {norm})"),
                });
            }
        }
        positive("control_rate", self.control_rate)?;
        positive("camera_rate", self.camera_rate)?;
        if self.duration < 1.0 / self.control_rate {
            return Err(ScenarioError {
                key: "duration",
                message: format!(
                    "{} s is shorter than one control period ({} s): nothing would be simulated",
                    self.duration,
                    1.0 / self.control_rate
                ),
            });
        }
        // A run is a whole number of control ticks; say so rather than round without a word.
        let periods = self.duration * self.control_rate;
        if (periods - periods.round()).abs() > 1e-9 * periods.max(1.0) {
            let dt = 1.0 / self.control_rate;
            return Err(ScenarioError {
                key: "duration",
                message: format!(
                    "{} s is not a whole number of control periods ({dt} s); the nearest are {} s and {} s",
                    self.duration,
                    periods.floor() / self.control_rate,
                    periods.ceil() / self.control_rate
                ),
            });
        }
        if let Some(r) = self.log_rate {
            positive("log_rate", r)?;
        }
        Ok(())
    }

    /// The paper's tasks' flat keys.
    fn validate_tasks(&self) -> Result<(), ScenarioError> {
        within("epsilon", self.epsilon, 0.0, MAX_WEIGHT, false, "")?;
        self.gain("vs_gain", self.vs_gain)?;
        weight("vs_weight", self.vs_weight)?;
        self.gain("posture_gain", self.posture_gain)?;
        weight("posture_weight_base", self.posture_weight_base)?;
        weight("posture_weight_torso_yaw", self.posture_weight_torso_yaw)?;
        weight("posture_weight_joints", self.posture_weight_joints)?;
        within(
            "max_joint_velocity",
            self.max_joint_velocity,
            0.0,
            MAX_JOINT_SPEED,
            true,
            " rad/s",
        )?;
        within(
            "joint_limit_margin",
            self.joint_limit_margin,
            0.0,
            std::f64::consts::PI,
            false,
            " rad",
        )?;
        self.gain("sca_gain", self.sca_gain)?;
        // A table `SCA` cannot read is the key `task`'s error, as `validate_task_tables` words it.
        let sca = self.self_collision_settings().map_err(|e| ScenarioError {
            key: "task",
            message: e.to_string(),
        })?;
        if let Some((field, message)) = sca.first_invalid() {
            return Err(ScenarioError {
                key: flat_key("SCA", field).unwrap_or("task"),
                message: format!("SCA: {message}"),
            });
        }
        Ok(())
    }

    /// The camera's disturbances, the initial twist and the controller's model errors.
    fn validate_disturbances(&self) -> Result<(), ScenarioError> {
        within(
            "camera_noise_sigma",
            self.camera_noise_sigma,
            0.0,
            255.0,
            false,
            " intensity levels",
        )?;
        within(
            "camera_salt_pepper",
            self.camera_salt_pepper,
            0.0,
            1.0,
            false,
            "",
        )?;
        within("camera_blur", self.camera_blur, 0.0, 20.0, false, " px")?;
        within(
            "camera_drop_probability",
            self.camera_drop_probability,
            0.0,
            1.0,
            false,
            "",
        )?;
        within("camera_latency", self.camera_latency, 0.0, 1.0, false, " s")?;
        let periods = self.camera_latency * self.control_rate;
        if (periods - periods.round()).abs() > 1e-9 * periods.max(1.0) {
            return Err(ScenarioError {
                key: "camera_latency",
                message: format!(
                    "{} s is not a whole number of control periods ({} s): features reach the controller at its ticks",
                    self.camera_latency,
                    1.0 / self.control_rate
                ),
            });
        }
        // Features arrive `camera_latency` after their frame: never, in a shorter run.
        if self.camera_latency > 0.0 && self.camera_latency >= self.duration {
            return Err(ScenarioError {
                key: "camera_latency",
                message: format!(
                    "{} s is not shorter than the run (duration = {} s): no camera frame would reach the controller",
                    shown(self.camera_latency),
                    shown(self.duration)
                ),
            });
        }
        for (i, v) in self.initial_base_twist.iter().enumerate() {
            if !(v.is_finite() && v.abs() <= 10.0) {
                return Err(ScenarioError {
                    key: "initial_base_twist",
                    message: format!(
                        "component {} is {}: valid within ±10 m/s or rad/s",
                        i + 1,
                        shown(*v)
                    ),
                });
            }
        }
        for (key, g) in [
            ("controller_mass_scale", self.controller_mass_scale),
            ("controller_inertia_scale", self.controller_inertia_scale),
        ] {
            for v in [g.arms, g.legs, g.torso] {
                within(key, v, 0.1, 10.0, false, " (arms, legs and torso factors)")?;
            }
        }
        Ok(())
    }

    /// A `controller_exec` command and its deadline.
    fn validate_external_controller(&self) -> Result<(), ScenarioError> {
        if let Some(d) = self.controller_deadline {
            if self.controller_exec.is_none() {
                return Err(ScenarioError {
                    key: "controller_deadline",
                    message:
                        "a deadline for the replies of controller_exec: set controller_exec too"
                            .into(),
                });
            }
            within(
                "controller_deadline",
                d,
                0.0,
                MAX_CONTROLLER_DEADLINE_S,
                true,
                " s",
            )?;
        }
        if let Some(c) = &self.controller_exec {
            if c.trim().is_empty() {
                return Err(ScenarioError {
                    key: "controller_exec",
                    message: "the command is empty".into(),
                });
            }
            if let Some(i) = c.find('\0') {
                return Err(ScenarioError {
                    key: "controller_exec",
                    message: format!("a NUL byte at byte {i}: a command line cannot hold one"),
                });
            }
            if self.reorient.is_some() {
                return Err(ScenarioError {
                    key: "controller_exec",
                    message: "a reorientation's cycles supervise the stack's own tasks: run either your controller or `reorient`".into(),
                });
            }
        }
        Ok(())
    }

    /// The attitude target and a reorientation's cycles.
    fn validate_attitude(&self) -> Result<(), ScenarioError> {
        if let Some(q) = self.attitude_target {
            self.gain("attitude_gain", self.attitude_gain)?;
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(n.is_finite() && n > 1e-6) {
                return Err(ScenarioError {
                    key: "attitude_target",
                    message: "a quaternion w x y z that is finite and not zero".into(),
                });
            }
        }
        if let Some(r) = &self.reorient {
            if self.attitude_target.is_none() {
                return Err(ScenarioError {
                    key: "reorient",
                    message: "cycles turn toward an attitude: set attitude_target too".into(),
                });
            }
            within(
                "reorient.max_amplitude",
                r.max_amplitude,
                0.05,
                1.5,
                false,
                " rad",
            )?;
            within(
                "reorient.speed_fraction",
                r.speed_fraction,
                0.05,
                1.0,
                false,
                "",
            )?;
            within(
                "reorient.settle_below_deg",
                r.settle_below_deg,
                0.1,
                45.0,
                false,
                " deg",
            )?;
        }
        Ok(())
    }

    /// Each `[task.NAME]` table names a registered task or constraint, repeats no flat key,
    /// and holds parameters its entry accepts.
    fn validate_task_tables(&self) -> Result<(), ScenarioError> {
        use crate::control::{constraints, tasks};
        let invalid = |message: String| ScenarioError {
            key: "task",
            message,
        };
        for (name, table) in &self.task {
            let check = tasks::REGISTRY
                .iter()
                .find(|e| e.name == name)
                .map(|e| e.check)
                .or_else(|| {
                    constraints::REGISTRY
                        .iter()
                        .find(|e| e.name == name)
                        .map(|e| e.check)
                })
                .ok_or_else(|| {
                    invalid(format!(
                        "[task.{name}]: no task or constraint is named '{name}'; {}",
                        crate::control::controller::vocabulary()
                    ))
                })?;
            if let Some((_, key, flat)) = TASK_KEYS
                .iter()
                .find(|(t, k, _)| t == name && table.contains_key(*k))
            {
                return Err(invalid(format!(
                    "[task.{name}]: '{key}' is the key '{flat}'; set it there"
                )));
            }
            check(table).map_err(|e| invalid(e.to_string()))?;
        }
        Ok(())
    }
}
