//! The guide of a reorientation: cycles of the best loop primitive, each cycle's amplitude and
//! direction re-planned from the remaining attitude error as measured (the base's IMU: MuJoCo's
//! ground truth), tracked as the posture reference of `(ATT / P) << (CMC + JOINTS + SCA)`; then
//! `ATT` settles what is left (it sits out while the cycles run), toward the target corrected by
//! what the controller's model has drifted from the measured attitude, above `VS` when the stack
//! has one (`(ATT / VS / P)`: the camera cannot trade the attitude away), the posture back at
//! its nominal below both.
//!
//! The end of the turn: with CMC the attitude changes only through the posture, so what the
//! cycles leave `ATT` takes by bending the posture away from its nominal (about 0.03 rad a
//! degree on COMAN). The cycles therefore run down to `settle_below_deg` (0.5° by default),
//! each planned with every loop's rotation in each direction as the last cycle of it measured
//! (the servos' lag, the SCA and a wrong model make the prediction miss, least exactly at
//! small amplitudes; a loop the SCA bends turns about another axis; so a loop's first cycle is
//! a probe at half its amplitude), and stop earlier when the next cycle would take off less
//! than [`MIN_RATE_DEG_S`], or the last two did: `ATT` then takes the rest faster than the
//! loops would.

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use crate::config::scenario::ReorientSettings;
use crate::config::setup::Setup;
use crate::control::context::Observation;
use crate::control::supervisor::{Supervision, Supervisor};
use crate::mujoco::{BodyId, MujocoError};
use crate::reorient::plan::limits_of;
pub use crate::reorient::plan::{plan_loops, GuideLoops, TurnPlan};
use crate::reorient::primitive::{ranked, Scored};
use crate::reorient::stages::stages_of;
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
    /// Why the cycles stopped (None: they never did).
    pub stopped_because: Option<String>,
    /// The posture the cycles were played around, when not the nominal.
    pub loop_posture: Option<String>,
    /// When the posture was back at its nominal after the cycles [s] (None: never left it, or
    /// not yet back).
    pub back_at_nominal_s: Option<f64>,
}

/// The cycles stop when the next would take off less than this per second of its duration, or
/// the last two did [deg/s].
pub const MIN_RATE_DEG_S: f64 = 0.25;

/// A cycle's measured rotation is learnt for its loop only above this share of the loop's
/// full-amplitude rotation (below it the servos' lag dominates what is measured).
const LEARN_SHARE: f64 = 0.05;

/// A loop's first cycle turns at most this share of its predicted full-amplitude rotation (half
/// its amplitude): a probe, whose measured rotation then plans the next (a loop the SCA bends
/// can turn about another axis altogether).
const PROBE_SHARE: f64 = 0.25;

/// A waypoint of the plan counts as reached within this [deg] (the next stage is planned from
/// the measured attitude, so what is left is taken on the way).
const WAYPOINT_DEG: f64 = 2.0;

/// How long a move to or from the loop posture holds its end for the servos to settle [s].
const MOVE_HOLD_S: f64 = 0.5;

#[derive(Debug, Clone, Copy)]
enum Phase {
    Cycle {
        start: f64,
        loop_index: usize,
        amplitude: f64,
        direction: f64,
    },
    /// From one posture to another (indices into the guide's postures), a raised-cosine ramp.
    Move {
        start: f64,
        from: usize,
        to: usize,
    },
    Settle,
}

/// The guide.
pub struct Guide {
    /// The best loop about the turn's axis first, then the best about each world axis (for
    /// what the first leaves off its axis).
    loops: Vec<Scored>,
    /// The nominal posture.
    q0: Vec<f64>,
    /// The postures the cycles are played around: the nominal, and the loop posture.
    centers: Vec<Vec<f64>>,
    /// Each loop's posture (an index into `centers`).
    loop_center: Vec<usize>,
    /// The posture the cycles are at now.
    at: usize,
    /// What the cycles aim for: this stage's aim, at the loop posture times the rotation the
    /// move there made (base frame), which the way back undoes.
    aim: UnitQuaternion<f64>,
    /// This stage's aim, as the nominal posture would have it.
    stage_aim: UnitQuaternion<f64>,
    /// The stages after this one (posture, aim), nearest first.
    stages: Vec<(usize, UnitQuaternion<f64>)>,
    /// The rotation the last move to the loop posture made (base frame).
    move_rotation: UnitQuaternion<f64>,
    /// The hinges' qpos indices.
    hinges: Vec<usize>,
    target: UnitQuaternion<f64>,
    base: BodyId,
    speed: f64,
    settings: ReorientSettings,
    phase: Phase,
    reference: Vec<f64>,
    record: Record,
    /// The measured attitude at the current cycle's start.
    cycle_start: UnitQuaternion<f64>,
    /// Each loop's rotation at full amplitude in the direction +1 and −1 as its last cycle that
    /// way measured it (base frame, axis × angle [rad]); None until one ran.
    measured_rotation: Vec<[Option<Vector3<f64>>; 2]>,
    /// Cycles in a row that took off less than [`MIN_RATE_DEG_S`].
    slow: usize,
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
fn best_cycle(
    loops: &[Scored],
    allowed: &[bool],
    e: &Vector3<f64>,
) -> (usize, f64, f64, Vector3<f64>) {
    loops
        .iter()
        .enumerate()
        .filter(|(i, _)| allowed[*i])
        .map(|(i, l)| {
            let (a, d, left) = cycle_for(l, e);
            (i, a, d, left)
        })
        .min_by(|x, y| x.3.norm().total_cmp(&y.3.norm()))
        .expect("at least one loop")
}

/// The turn of `setup` on its controller's model, base `base`: its axis (unit, world frame;
/// the vertical for no turn), its target and the initial attitude.
pub fn turn_of(
    setup: &Setup,
    base: BodyId,
) -> (Vector3<f64>, UnitQuaternion<f64>, UnitQuaternion<f64>) {
    let target = setup
        .scenario
        .attitude_target_rotation()
        .unwrap_or_else(UnitQuaternion::identity);
    let r0 = setup
        .controller
        .configuration()
        .pose(FrameRef::Body(base))
        .rotation;
    let e0 = (target * r0.inverse()).scaled_axis();
    let axis = if e0.norm() > 1e-9 {
        e0.normalize()
    } else {
        Vector3::z()
    };
    (axis, target, r0)
}

/// The loops a guide plays under `planned`'s plan (the one about the turn's axis first), each
/// one's posture (an index into the postures returned: the nominal `q0`, and the loop posture
/// when the plan uses it), and the loop posture's name.
#[allow(clippy::type_complexity)]
fn loops_of(
    planned: &GuideLoops,
    settings: &ReorientSettings,
    q0: &[f64],
    r0: &UnitQuaternion<f64>,
) -> Result<(Vec<Scored>, Vec<usize>, Vec<Vec<f64>>, Option<String>), MujocoError> {
    let searched = &planned.searched;
    let nominal_loops = |first: Scored| {
        let mut loops = vec![first];
        if settings.correct_off_axis {
            for world in [Vector3::x(), Vector3::y(), Vector3::z()] {
                if let Some(l) = ranked(searched, &world).into_iter().next() {
                    if loops.iter().all(|k| k.primitive != l.primitive) {
                        loops.push(l);
                    }
                }
            }
        }
        loops
    };
    let posture_loops = |p: &crate::reorient::plan::PostureLoops| {
        let mut l = vec![p.optimised.scored.clone()];
        if settings.correct_off_axis {
            l.extend(p.corrections.iter().cloned());
        }
        l
    };
    let mut centers = vec![q0.to_vec()];
    let mut loop_posture = None;
    let (loops, loop_center) = match (&planned.at_posture, planned.plan) {
        (Some(p), TurnPlan::AtPosture) => {
            let loops = posture_loops(p);
            centers.push(p.q.clone());
            loop_posture = Some(p.name.clone());
            let n = loops.len();
            (loops, vec![1; n])
        }
        (Some(p), TurnPlan::YawPitchYaw) => {
            let yaw = ranked(searched, &(*r0 * Vector3::z())).into_iter().next();
            let mut loops = nominal_loops(yaw.ok_or_else(crate::reorient::plan::no_loop)?);
            let mut at = vec![0; loops.len()];
            let more = posture_loops(p);
            at.extend(std::iter::repeat_n(1, more.len()));
            loops.extend(more);
            centers.push(p.q.clone());
            loop_posture = Some(p.name.clone());
            (loops, at)
        }
        _ => {
            let loops = nominal_loops(planned.optimised.scored.clone());
            let n = loops.len();
            (loops, vec![0; n])
        }
    };
    Ok((loops, loop_center, centers, loop_posture))
}

impl Guide {
    /// For `setup` (its controller's model, initial posture and attitude target).
    pub fn new(setup: &Setup, settings: ReorientSettings) -> Result<Self, MujocoError> {
        let loops = plan_loops(setup, &settings)?;
        Self::with_loops(setup, settings, &loops)
    }

    /// For `setup`, playing `planned` ([`plan_loops`] of the same setup and settings).
    pub fn with_loops(
        setup: &Setup,
        settings: ReorientSettings,
        planned: &GuideLoops,
    ) -> Result<Self, MujocoError> {
        let model = setup.controller.model().clone();
        let robot = crate::robot::parts::Robot::new(model.clone(), &setup.robot.names)?;
        let q0 = setup.controller.configuration().qpos().to_vec();
        let (_, target, r0) = turn_of(setup, robot.base);
        let speed = limits_of(setup, &settings).speed;
        // The optimised loop about the turn's axis; for what it turns off the axis, the
        // ellipses that turn most about the world's (optimised loops there, slower on paper
        // than the ellipses, left the half turn 6° short at 90 s).
        let (mut loops, loop_center, centers, loop_posture) =
            loops_of(planned, &settings, &q0, &r0)?;
        let best = loops[0].clone();
        // A loop turns the base the same way in the base's own frame whatever its attitude:
        // the rotations and errors are compared there.
        for l in &mut loops {
            l.rotation = r0.inverse() * l.rotation;
        }
        let period = best.primitive.period(best.amplitude, speed);
        let stages = stages_of(planned.plan, &r0, &target, &loops[0].rotation);
        let (first_at, stage_aim) = stages[0];
        let e = r0.inverse() * (stage_aim * r0.inverse()).scaled_axis();
        let allowed: Vec<bool> = loop_center.iter().map(|&c| c == first_at).collect();
        let (loop_index, amplitude, direction, _) = best_cycle(&loops, &allowed, &e);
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
            stopped_because: None,
            loop_posture,
            back_at_nominal_s: None,
        };
        let phase = if first_at == 0 {
            Phase::Cycle {
                start: 0.0,
                loop_index,
                amplitude,
                direction,
            }
        } else {
            Phase::Move {
                start: 0.0,
                from: 0,
                to: first_at,
            }
        };
        Ok(Guide {
            cycle_start: r0,
            measured_rotation: vec![[None; 2]; loops.len()],
            slow: 0,
            reference: q0.clone(),
            hinges: robot.hinges.iter().map(|h| h.qpos).collect(),
            loops,
            q0,
            centers,
            loop_center,
            at: 0,
            aim: stage_aim,
            stage_aim,
            stages: stages[1..].to_vec(),
            move_rotation: UnitQuaternion::identity(),
            target,
            base: robot.base,
            speed,
            settings,
            phase,
            record,
        })
    }

    /// What it did so far.
    pub fn record(&self) -> &Record {
        &self.record
    }

    /// The loops the cycles may use, as [`Record::loops`] names them: the one about the turn's
    /// axis first; their rotations in the base's frame, as predicted on the controller's model.
    pub fn loops(&self) -> &[Scored] {
        &self.loops
    }

    /// A cycle's duration: its peak joint speed at the allowed fraction of the limit.
    fn period_of(&self, loop_index: usize, amplitude: f64) -> f64 {
        self.loops[loop_index]
            .primitive
            .period(amplitude, self.speed)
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

    /// The remaining rotation from `r` to what the cycles aim for (world, axis × angle [rad]).
    fn error(&self, r: &UnitQuaternion<f64>) -> Vector3<f64> {
        (self.aim * r.inverse()).scaled_axis()
    }

    /// A move's duration [s]: a raised cosine peaks at π/2 times its mean speed, held to the
    /// allowed speed, then half a second for the servos to settle.
    fn move_period(&self, from: usize, to: usize) -> f64 {
        let (a, b) = (&self.centers[from], &self.centers[to]);
        let widest = self
            .hinges
            .iter()
            .map(|&i| (a[i] - b[i]).abs())
            .fold(0.0, f64::max);
        (std::f64::consts::FRAC_PI_2 * widest / self.speed).max(1.0) + MOVE_HOLD_S
    }

    /// Sets this tick's posture reference and whether `ATT` and `VS` act.
    fn guide(&mut self, t: f64, cfg: &Configuration, obs: &Observation, s: &mut Supervision) {
        let q = cfg.qpos();
        self.record.posture_from_nominal_rad = self
            .hinges
            .iter()
            .map(|&i| (q[i] - self.q0[i]).abs())
            .fold(0.0, f64::max);
        match self.phase {
            Phase::Cycle {
                start,
                loop_index,
                amplitude,
                direction,
            } if (t - start) / self.period_of(loop_index, amplitude) >= 1.0 => {
                self.end_cycle(t, cfg, obs, s, loop_index, amplitude, direction, start);
            }
            Phase::Move { start, from, to } if t - start >= self.move_period(from, to) => {
                let r = self.measured(cfg, obs);
                if let Some(q) = obs.base_attitude {
                    s.anchor_base(q);
                }
                if to != 0 {
                    // The way back undoes the move's rotation (base frame): aimed for.
                    self.move_rotation = self.cycle_start.inverse() * r;
                }
                self.at = to;
                self.aim = self.aim_at();
                self.cycle_start = r;
                if self.record.settling_from_s.is_some() {
                    self.record.back_at_nominal_s = Some(t);
                    self.phase = Phase::Settle;
                } else {
                    let e = r.inverse() * self.error(&r);
                    let (loop_index, amplitude, direction, _) =
                        best_cycle(&self.loops, &self.allowed(), &e);
                    self.phase = Phase::Cycle {
                        start: t,
                        loop_index,
                        amplitude,
                        direction,
                    };
                }
            }
            _ => {}
        }
        self.act(t, obs, cfg, s);
    }

    /// The end of a cycle at `t`: recorded, learnt, and the next one planned from the measured
    /// attitude, or the cycles stopped.
    #[allow(clippy::too_many_arguments)]
    fn end_cycle(
        &mut self,
        t: f64,
        cfg: &Configuration,
        obs: &Observation,
        s: &mut Supervision,
        loop_index: usize,
        amplitude: f64,
        direction: f64,
        start: f64,
    ) {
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
            predicted_deg: (l.rotation.norm() * (amplitude / l.amplitude).powi(2)).to_degrees(),
            error_after_deg: e.norm().to_degrees(),
            commanded_error_after_deg: self.error(&self.commanded(cfg)).norm().to_degrees(),
        });
        // The controller's model re-anchored on the measured attitude at rest between
        // cycles: its base, integrated from the commanded velocities, drifts as the
        // servos lag (about 0.2° a cycle), and ATT and VS then start from the truth.
        if let Some(q) = obs.base_attitude {
            s.anchor_base(q);
        }
        self.learn(loop_index, amplitude, direction, &r, t - start);
        // The loops' rotations are in the base's frame.
        let (mut next, mut a, mut d, left) = self.measured_cycle(&(r.inverse() * e));
        let rate = (e.norm() - left.norm()).to_degrees() / self.period_of(next, a);
        let mut stop = self.why_stop(e.norm(), a, rate);
        self.cycle_start = r;
        // A stage's aim reached (to its own tolerance): on to the next, at its posture.
        if !self.stages.is_empty() && (stop.is_some() || e.norm().to_degrees() < WAYPOINT_DEG) {
            let (at, aim) = self.stages.remove(0);
            self.stage_aim = aim;
            self.slow = 0;
            if at != self.at {
                self.phase = Phase::Move {
                    start: t,
                    from: self.at,
                    to: at,
                };
                return;
            }
            self.aim = self.aim_at();
            let e = self.error(&r);
            (next, a, d, _) = self.measured_cycle(&(r.inverse() * e));
            stop = None;
        }
        self.phase = match stop {
            Some(why) => {
                self.record.settling_from_s = Some(t);
                self.record.stopped_because = Some(why);
                if self.at == 0 {
                    Phase::Settle
                } else {
                    Phase::Move {
                        start: t,
                        from: self.at,
                        to: 0,
                    }
                }
            }
            None => Phase::Cycle {
                start: t,
                loop_index: next,
                amplitude: a,
                direction: d,
            },
        };
    }

    /// This tick's posture reference and tasks for the phase.
    fn act(&mut self, t: f64, obs: &Observation, cfg: &Configuration, s: &mut Supervision) {
        match self.phase {
            Phase::Cycle {
                start,
                loop_index,
                amplitude,
                direction,
            } => {
                let tau = (t - start) / self.period_of(loop_index, amplitude);
                self.loops[loop_index].primitive.posture(
                    &self.centers[self.at],
                    amplitude,
                    direction,
                    tau,
                    &mut self.reference,
                );
                s.set_reference("P", &self.reference);
                s.set_active("ATT", false);
                s.set_active("VS", false);
            }
            Phase::Move { start, from, to } => {
                let ramp = self.move_period(from, to) - MOVE_HOLD_S;
                let x = ((t - start) / ramp).clamp(0.0, 1.0);
                let f = 0.5 * (1.0 - (std::f64::consts::PI * x).cos());
                let (a, b) = (&self.centers[from], &self.centers[to]);
                for (k, r) in self.reference.iter_mut().enumerate() {
                    *r = a[k] + f * (b[k] - a[k]);
                }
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

impl Guide {
    /// Learns loop `i`'s rotation from the cycle of amplitude `a`, direction `d` and duration
    /// `period` [s] that just ended at the measured attitude `r`: what it turned the base by in
    /// the base's frame, scaled to a full-amplitude cycle by the a² law; and counts it if it
    /// took off less than [`MIN_RATE_DEG_S`].
    fn learn(&mut self, i: usize, a: f64, d: f64, r: &UnitQuaternion<f64>, period: f64) {
        let share = (a / self.loops[i].amplitude).powi(2);
        if share >= LEARN_SHARE {
            let turned = (self.cycle_start.inverse() * r).scaled_axis();
            self.measured_rotation[i][usize::from(d < 0.0)] = Some(turned / share);
        }
        let took = (self.error(&self.cycle_start).norm() - self.error(r).norm()).to_degrees();
        self.slow = if took / period < MIN_RATE_DEG_S {
            self.slow + 1
        } else {
            0
        };
    }

    /// Why the cycles stop with the error `e` [rad] left, the next cycle's amplitude `a` [rad]
    /// and the rate it would take the error off at [deg/s]; None: they go on.
    fn why_stop(&self, e: f64, a: f64, rate: f64) -> Option<String> {
        let finish = self.settings.settle_below_deg;
        if e.to_degrees() < finish {
            Some(format!("the error is below {finish}°"))
        } else if a < 0.05 {
            Some("the next cycle's loop would be below 0.05 rad".into())
        } else if rate < MIN_RATE_DEG_S {
            Some(format!(
                "the next cycle would take off {rate:.3}°/s, below {MIN_RATE_DEG_S}°/s"
            ))
        } else if self.slow >= 2 {
            Some(format!(
                "the last two cycles took off less than {MIN_RATE_DEG_S}°/s"
            ))
        } else {
            None
        }
    }

    /// The loop and cycle that leave the smallest error `e` (base frame), with the rotations
    /// measured so far (see the function `measured_cycle`).
    fn measured_cycle(&self, e: &Vector3<f64>) -> (usize, f64, f64, Vector3<f64>) {
        let allowed = self.allowed();
        let (loops, measured): (Vec<Scored>, Vec<[Option<Vector3<f64>>; 2]>) = self
            .loops
            .iter()
            .zip(&self.measured_rotation)
            .zip(&allowed)
            .filter(|(_, &ok)| ok)
            .map(|((l, m), _)| (l.clone(), *m))
            .unzip();
        let (i, a, d, left) = measured_cycle(&loops, &measured, e);
        let index = (0..self.loops.len())
            .filter(|&k| allowed[k])
            .nth(i)
            .unwrap_or(0);
        (index, a, d, left)
    }

    /// Which loops are played at the current posture.
    fn allowed(&self) -> Vec<bool> {
        self.loop_center.iter().map(|&c| c == self.at).collect()
    }

    /// This stage's aim at the current posture: at the loop posture, times the rotation the
    /// move there made (the way back undoes it).
    fn aim_at(&self) -> UnitQuaternion<f64> {
        if self.at == 0 {
            self.stage_aim
        } else {
            self.stage_aim * self.move_rotation
        }
    }
}

/// The loop and cycle that leave the smallest error `e` (base frame), each loop's rotation each
/// way as `measured` (full amplitude, direction +1 then −1; a loop measured the other way only:
/// the opposite of that; neither way: as predicted, in a probe cycle of at most
/// [`PROBE_SHARE`] of it, since the prediction can be far off): (loop, amplitude, direction,
/// error left).
fn measured_cycle(
    loops: &[Scored],
    measured: &[[Option<Vector3<f64>>; 2]],
    e: &Vector3<f64>,
) -> (usize, f64, f64, Vector3<f64>) {
    let mut best = (0, 0.0, 1.0, *e);
    for (i, (l, &[plus, minus])) in loops.iter().zip(measured).enumerate() {
        for (d, this, other) in [(1.0, plus, minus), (-1.0, minus, plus)] {
            let (r, cap) = match (this, other) {
                (Some(r), _) => (r, 1.0),
                (None, Some(r)) => (-r, 1.0),
                (None, None) => (d * l.rotation, PROBE_SHARE),
            };
            let r_max = r.norm();
            let needed = e.dot(&r) / r_max;
            if !(needed > 0.0 && r_max > 0.0) {
                continue;
            }
            // The rotation of a loop grows with the area it encloses, about a².
            let f = (needed / r_max).min(cap);
            let left = e - f * r;
            if left.norm() < best.3.norm() {
                best = (i, l.amplitude * f.sqrt(), d, left);
            }
        }
    }
    best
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reorient::primitive::Primitive;

    fn about(name: &str, rotation: Vector3<f64>) -> Scored {
        Scored {
            primitive: Primitive::ellipse(name.into(), &[(7, 1.0)], &[(8, 1.0)]),
            amplitude: 0.5,
            rotation,
        }
    }

    #[test]
    fn an_unmeasured_loop_is_probed_at_half_its_amplitude() {
        let loops = [about("z", Vector3::new(0.0, 0.0, 0.2))];
        let (i, a, d, left) = measured_cycle(&loops, &[[None, None]], &Vector3::new(0.0, 0.0, 0.3));
        assert_eq!((i, d), (0, 1.0));
        assert!((a - 0.25).abs() < 1e-12, "{a}");
        assert!((left.z - 0.25).abs() < 1e-12, "{left:?}");
    }

    #[test]
    fn a_loop_is_planned_with_what_it_was_measured_to_turn() {
        // Predicted about x, measured about −z: the error about z is taken off the other way.
        let loops = [about("bent", Vector3::new(0.1, 0.0, 0.0))];
        let measured = [[Some(Vector3::new(0.0, 0.0, -0.2)), None]];
        let (_, a, d, left) = measured_cycle(&loops, &measured, &Vector3::new(0.0, 0.0, 0.05));
        // Measured one way only: the other way turns the opposite, a full cycle allowed.
        assert_eq!(d, -1.0);
        assert!((a - 0.25).abs() < 1e-12, "{a}");
        assert!(left.norm() < 1e-12, "{left:?}");
        // Nothing to take off about x with it: it is left alone.
        let (_, a, _, left) = measured_cycle(&loops, &measured, &Vector3::new(0.05, 0.0, 0.0));
        assert_eq!(a, 0.0);
        assert!((left.x - 0.05).abs() < 1e-12);
    }
}
