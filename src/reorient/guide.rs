//! The guide of a reorientation: cycles of the best loop primitive, each cycle's amplitude and
//! direction re-planned from the remaining attitude error as measured (the base's IMU: MuJoCo's
//! ground truth), tracked as the posture reference of `(ATT / P) << (CMC + JOINTS + SCA)`; then
//! `ATT` settles what is left (it sits out while the cycles run), toward the target corrected by
//! what the controller's model has drifted from the measured attitude, above `VS` when the stack
//! has one (`(ATT / VS / P)`: the camera cannot trade the attitude away), the posture back at
//! its nominal below both.

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use crate::config::scenario::ReorientSettings;
use crate::config::setup::Setup;
use crate::control::context::Observation;
use crate::control::supervisor::{Supervision, Supervisor};
use crate::mujoco::{BodyId, MujocoError};
use crate::reorient::fourier::{optimise_axes, Limits};
use crate::reorient::primitive::{ranked, search, Scored};
use crate::robot::configuration::{Configuration, FrameRef};
use crate::robot::frames::quat_wxyz;

/// One finished cycle.
#[derive(Debug, Clone, Serialize)]
pub struct Cycle {
    /// When it started [s].
    pub start_s: f64,
    /// The loop.
    pub primitive: String,
    /// Its amplitude [rad].
    pub amplitude: f64,
    /// Its direction (±1).
    pub direction: f64,
    /// The rotation the model predicted for it [deg].
    pub predicted_deg: f64,
    /// The attitude error after it, measured [deg].
    pub error_after_deg: f64,
    /// The attitude error after it on the controller's model [deg].
    pub commanded_error_after_deg: f64,
}

/// What the guide did.
#[derive(Debug, Clone, Serialize)]
pub struct Record {
    /// The primitive about the turn's axis.
    pub primitive: String,
    /// Every loop the cycles may use: that one (the Fourier loop optimised about the turn's
    /// axis, or the ellipse where it is not faster), then the best ellipses about world x, y
    /// and z.
    pub loops: Vec<String>,
    /// Its largest amplitude [rad].
    pub max_amplitude: f64,
    /// Its predicted rotation per cycle at that amplitude [deg].
    pub rotation_per_cycle_deg: f64,
    /// A full-amplitude cycle's duration [s].
    pub period_s: f64,
    /// The cycles run.
    pub cycles: Vec<Cycle>,
    /// When `ATT` took over [s] (None: the cycles never ended).
    pub settling_from_s: Option<f64>,
    /// When `VS` joined `ATT`, the pattern in view [s] (None: never, or no VS in the stack).
    pub visual_from_s: Option<f64>,
    /// The commanded posture's largest joint offset from its nominal at the last tick [rad].
    pub posture_from_nominal_rad: f64,
}

#[derive(Debug, Clone, Copy)]
enum Phase {
    Cycle {
        start: f64,
        loop_index: usize,
        amplitude: f64,
        direction: f64,
    },
    Settle,
}

/// The guide.
pub struct Guide {
    /// The best loop about the turn's axis first, then the best about each world axis (for
    /// what the first leaves off its axis).
    loops: Vec<Scored>,
    q0: Vec<f64>,
    /// The hinges' qpos indices.
    hinges: Vec<usize>,
    target: UnitQuaternion<f64>,
    base: BodyId,
    speed: f64,
    settings: ReorientSettings,
    phase: Phase,
    reference: Vec<f64>,
    record: Record,
}

/// A cycle of `l` that turns along its axis by the error's component at most: (amplitude,
/// direction, the error left after it).
fn cycle_for(l: &Scored, e: &Vector3<f64>) -> (f64, f64, Vector3<f64>) {
    let r_max = l.rotation.norm();
    let u = l.rotation / r_max;
    let needed = e.dot(&u);
    // The rotation of a loop grows with the area it encloses, about a².
    let f = (needed.abs() / r_max).min(1.0);
    (
        l.amplitude * f.sqrt(),
        needed.signum(),
        e - needed.signum() * f * r_max * u,
    )
}

/// The loop and cycle that leave the smallest error: (loop, amplitude, direction, error left).
fn best_cycle(loops: &[Scored], e: &Vector3<f64>) -> (usize, f64, f64, Vector3<f64>) {
    loops
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let (a, d, left) = cycle_for(l, e);
            (i, a, d, left)
        })
        .min_by(|x, y| x.3.norm().total_cmp(&y.3.norm()))
        .expect("at least one loop")
}

impl Guide {
    /// For `setup` (its controller's model, initial posture and attitude target).
    pub fn new(setup: &Setup, settings: ReorientSettings) -> Result<Self, MujocoError> {
        let cfg = setup.controller.configuration();
        let model = setup.controller.model().clone();
        let robot = crate::robot::parts::Robot::new(model.clone(), &setup.robot.names)?;
        let q0 = cfg.qpos().to_vec();
        let target = setup
            .scenario
            .attitude_target_rotation()
            .expect("a reorientation has an attitude target (checked in Scenario::validate)");
        let r0 = cfg.pose(FrameRef::Body(robot.base)).rotation;
        let e0 = (target * r0.inverse()).scaled_axis();
        let axis = if e0.norm() > 1e-9 {
            e0.normalize()
        } else {
            Vector3::z()
        };
        let none = || MujocoError::Value {
            what: "reorientation".into(),
            value: "no loop primitive fits the joint ranges".into(),
            valid: "a robot with two joints that can circle 0.1 rad around the posture",
        };
        // One search serves every axis: a loop's rotation does not depend on the turn. The
        // fastest ellipse about each axis starts the optimisation of its Fourier loop.
        let searched = search(&model, &robot, &q0, settings.max_amplitude)?;
        if searched.is_empty() {
            return Err(none());
        }
        let speed = setup.scenario.max_joint_velocity * settings.speed_fraction;
        let limits = Limits {
            speed,
            max_amplitude: settings.max_amplitude,
            safety_distance: setup.scenario.sca_safety_distance,
        };
        // The optimised loop about the turn's axis; for what it turns off the axis, the
        // ellipses that turn most about the world's (optimised loops there, slower on paper
        // than the ellipses, left the half turn 6° short at 90 s).
        let first = optimise_axes(&model, &robot, &q0, &searched, &[axis], limits)?
            .pop()
            .ok_or_else(none)?;
        let mut loops = vec![first.scored];
        if settings.correct_off_axis {
            for world in [Vector3::x(), Vector3::y(), Vector3::z()] {
                if let Some(l) = ranked(&searched, &world).into_iter().next() {
                    if loops.iter().all(|k| k.primitive != l.primitive) {
                        loops.push(l);
                    }
                }
            }
        }
        let best = loops[0].clone();
        // A loop turns the base the same way in the base's own frame whatever its attitude:
        // the rotations and errors are compared there.
        for l in &mut loops {
            l.rotation = r0.inverse() * l.rotation;
        }
        let period = (best.primitive.peak_speed(best.amplitude, 1.0) / speed).max(1.0);
        let (loop_index, amplitude, direction, _) = best_cycle(&loops, &(r0.inverse() * e0));
        let record = Record {
            primitive: best.primitive.name.clone(),
            loops: loops.iter().map(|l| l.primitive.name.clone()).collect(),
            max_amplitude: best.amplitude,
            rotation_per_cycle_deg: best.rotation.norm().to_degrees(),
            period_s: period,
            cycles: Vec::new(),
            settling_from_s: None,
            visual_from_s: None,
            posture_from_nominal_rad: 0.0,
        };
        Ok(Guide {
            reference: q0.clone(),
            hinges: robot.hinges.iter().map(|h| h.qpos).collect(),
            loops,
            q0,
            target,
            base: robot.base,
            speed,
            settings,
            phase: Phase::Cycle {
                start: 0.0,
                loop_index,
                amplitude,
                direction,
            },
            record,
        })
    }

    /// What it did so far.
    pub fn record(&self) -> &Record {
        &self.record
    }

    /// A cycle's duration: its peak joint speed at the allowed fraction of the limit.
    fn period_of(&self, loop_index: usize, amplitude: f64) -> f64 {
        (self.loops[loop_index].primitive.peak_speed(amplitude, 1.0) / self.speed).max(1.0)
    }

    /// The base's attitude on the controller's model.
    fn commanded(&self, cfg: &Configuration) -> UnitQuaternion<f64> {
        cfg.pose(FrameRef::Body(self.base)).rotation
    }

    /// The base's measured attitude (the controller's model where none is measured).
    fn measured(&self, cfg: &Configuration, obs: &Observation) -> UnitQuaternion<f64> {
        obs.base_attitude
            .map_or_else(|| self.commanded(cfg), |q| quat_wxyz(&q))
    }

    /// The remaining rotation from `r` to the target (world, axis × angle [rad]).
    fn error(&self, r: &UnitQuaternion<f64>) -> Vector3<f64> {
        (self.target * r.inverse()).scaled_axis()
    }

    /// Sets this tick's posture reference and whether `ATT` and `VS` act.
    fn guide(&mut self, t: f64, cfg: &Configuration, obs: &Observation, s: &mut Supervision) {
        let q = cfg.qpos();
        self.record.posture_from_nominal_rad = self
            .hinges
            .iter()
            .map(|&i| (q[i] - self.q0[i]).abs())
            .fold(0.0, f64::max);
        if let Phase::Cycle {
            start,
            loop_index,
            amplitude,
            direction,
        } = self.phase
        {
            if (t - start) / self.period_of(loop_index, amplitude) >= 1.0 {
                let l = &self.loops[loop_index];
                // Re-planned from the measured attitude: what the model mispredicted, the next
                // cycles make up for.
                let r = self.measured(cfg, obs);
                let e = self.error(&r);
                self.record.cycles.push(Cycle {
                    start_s: start,
                    primitive: l.primitive.name.clone(),
                    amplitude,
                    direction,
                    predicted_deg: (l.rotation.norm() * (amplitude / l.amplitude).powi(2))
                        .to_degrees(),
                    error_after_deg: e.norm().to_degrees(),
                    commanded_error_after_deg: self.error(&self.commanded(cfg)).norm().to_degrees(),
                });
                // The controller's model re-anchored on the measured attitude at rest between
                // cycles: its base, integrated from the commanded velocities, drifts as the
                // servos lag (about 0.2° a cycle), and ATT and VS then start from the truth.
                if let Some(q) = obs.base_attitude {
                    s.anchor_base(q);
                }
                // The loops' rotations are in the base's frame.
                let (next, a, d, left) = best_cycle(&self.loops, &(r.inverse() * e));
                // Stop when little is left, when no cycle would take half a degree off (a
                // tenth of what is left stopped a 90° pitch after one cycle of a 4° loop), or
                // when the last cycle made it grow (the loops' a² law is least exact at small
                // amplitudes).
                let before = self
                    .record
                    .cycles
                    .iter()
                    .rev()
                    .nth(1)
                    .map(|c| c.error_after_deg.to_radians());
                self.phase = if e.norm().to_degrees() < self.settings.settle_below_deg
                    || e.norm() - left.norm() < 0.5f64.to_radians()
                    || a < 0.05
                    || before.is_some_and(|b| e.norm() > b)
                {
                    self.record.settling_from_s = Some(t);
                    Phase::Settle
                } else {
                    Phase::Cycle {
                        start: t,
                        loop_index: next,
                        amplitude: a,
                        direction: d,
                    }
                };
            }
        }
        match self.phase {
            Phase::Cycle {
                start,
                loop_index,
                amplitude,
                direction,
            } => {
                let tau = (t - start) / self.period_of(loop_index, amplitude);
                self.loops[loop_index].primitive.posture(
                    &self.q0,
                    amplitude,
                    direction,
                    tau,
                    &mut self.reference,
                );
                s.set_reference("P", &self.reference);
                s.set_active("ATT", false);
                s.set_active("VS", false);
            }
            Phase::Settle => {
                s.clear_reference("P");
                // ATT acts on the controller's model: its target is moved by what the model has
                // drifted from the measured attitude, so that the measured one ends on target.
                let drift = self.measured(cfg, obs) * self.commanded(cfg).inverse();
                let aim = drift.inverse() * self.target;
                s.set_reference("ATT", &[aim.w, aim.i, aim.j, aim.k]);
                s.set_active("ATT", true);
                // VS joins once the pattern is in view, below ATT.
                let seen = obs.features.is_some();
                if seen && self.record.visual_from_s.is_none() {
                    self.record.visual_from_s = Some(t);
                }
                s.set_active("VS", seen);
            }
        }
    }
}

impl Supervisor for Guide {
    fn supervise(
        &mut self,
        t: f64,
        cfg: &Configuration,
        observation: &Observation,
        supervision: &mut Supervision,
    ) {
        self.guide(t, cfg, observation, supervision);
    }

    /// `reorient.json`: the cycles run, with their predicted and measured turns.
    fn files(&self) -> Vec<(&'static str, String)> {
        vec![(
            "reorient.json",
            serde_json::to_string_pretty(self.record()).expect("serializes") + "\n",
        )]
    }
}
