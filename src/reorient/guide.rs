//! The guide of a reorientation: cycles of the best loop primitive, each cycle's amplitude and
//! direction re-planned from the remaining attitude error as measured (the base's IMU: MuJoCo's
//! ground truth), tracked as the posture reference of `(ATT / P) << (CMC + JOINTS + SCA)`; then
//! `ATT` settles what is left (it sits out while the cycles run), toward the target corrected by
//! what the controller's model has drifted from the measured attitude, above `VS` when the stack
//! has one (`(ATT / VS / P)`: the camera cannot trade the attitude away), the posture back at
//! its nominal below both.
//!
//! Loops do not commute, and no loop turns exactly about the turn's axis (COMAN's hip loop
//! leans 10.6° from the vertical). At the loop posture the cycles are planned as a
//! [`Sequence`] of three turns (one loop's, another's, the first's again, by Davenport's angles
//! about their axes as measured), the quickest at the loops' rates, re-planned every cycle. A
//! turn split into stages at two postures ([`stages_of`]: yaw, pitch and yaw) has its stages as
//! its sequence; about the vertical the longer yaw comes first, and the pitch is re-planned
//! about the yaw loop's axis as its cycles measured it.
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

use crate::config::scenario::ReorientSettings;
use crate::config::setup::Setup;
use crate::control::context::Observation;
use crate::control::supervisor::{Supervision, Supervisor};
use crate::mujoco::{BodyId, MujocoError};
use crate::reorient::cycle::{best_cycle, cycle_for, measured_cycle};
use crate::reorient::plan::limits_of;
pub use crate::reorient::plan::{plan_loops, GuideLoops, TurnPlan};
use crate::reorient::primitive::{ranked, Scored};
pub use crate::reorient::record::{Cycle, Record};
use crate::reorient::sequence::{self, LoopTurn, Sequence, WAYPOINT_DEG};
use crate::reorient::stages::{stages_of, yaws_and_pitch, Split};
use crate::robot::configuration::{Configuration, FrameRef};
use crate::robot::frames::quat_wxyz;

/// The cycles stop when the next would take off less than this per second of its duration, or
/// the last two did [deg/s].
pub const MIN_RATE_DEG_S: f64 = 0.25;

/// A cycle's measured rotation is learnt for its loop only above this share of the loop's
/// full-amplitude rotation (below it the servos' lag dominates what is measured).
const LEARN_SHARE: f64 = 0.05;

/// No cycle is shorter than this share of its loop's full-amplitude cycle.
const MIN_PERIOD_SHARE: f64 = 0.5;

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
    /// The sequence under way (the current cycle's, as planned at its start).
    sequence: Option<Sequence>,
    /// How the turn is played: at the loop posture ([`TurnPlan::AtPosture`]) the cycles are
    /// planned as [`Sequence`]s, whose loops there about every axis are quick (a turn split
    /// into yaw, pitch and yaw has its stages as its sequence; at the nominal, the pitch loops
    /// are slow and SCA bends them, and the loop that leaves the least error is played); in a
    /// [`TurnPlan::LongYawFirst`], the pitch is re-planned about the yaw loop's axis as
    /// measured.
    turn_plan: TurnPlan,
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
        (Some(p), TurnPlan::YawPitchYaw | TurnPlan::LongYawFirst) => {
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
        let phase = Phase::Move {
            start: 0.0,
            from: 0,
            to: first_at,
        };
        let mut guide = Guide {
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
            sequence: None,
            turn_plan: planned.plan,
        };
        if first_at == 0 {
            let (loop_index, amplitude, direction, _) = guide.next_cycle(&r0, true);
            guide.phase = Phase::Cycle {
                start: 0.0,
                loop_index,
                amplitude,
                direction,
            };
        }
        Ok(guide)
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

    /// A cycle's duration: its peak joint speed at the allowed fraction of the limit, and no
    /// shorter than [`MIN_PERIOD_SHARE`] of the loop's full-amplitude cycle (a small cycle at
    /// full speed is a fast one: its accelerations, and the servos' lag, the torso's most,
    /// grow as its period shrinks; a 0.13 rad torso cycle put 2.5° between the commanded and
    /// the measured attitude).
    fn period_of(&self, loop_index: usize, amplitude: f64) -> f64 {
        let l = &self.loops[loop_index];
        let full = l.primitive.period(l.amplitude, self.speed);
        l.primitive
            .period(amplitude, self.speed)
            .max(MIN_PERIOD_SHARE * full)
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
                self.sequence = None;
                if self.record.settling_from_s.is_some() {
                    self.record.back_at_nominal_s = Some(t);
                    self.phase = Phase::Settle;
                } else {
                    let (loop_index, amplitude, direction, _) = self.next_cycle(&r, true);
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
            plan_deg: self.sequence.map(|p| p.angles.map(f64::to_degrees)),
        });
        // The controller's model re-anchored on the measured attitude at rest between
        // cycles: its base, integrated from the commanded velocities, drifts as the
        // servos lag (about 0.2° a cycle), and ATT and VS then start from the truth.
        if let Some(q) = obs.base_attitude {
            s.anchor_base(q);
        }
        self.learn(loop_index, amplitude, direction, &r, t - start);
        // The loops' rotations are in the base's frame.
        let (mut next, mut a, mut d, progress) = self.next_cycle(&r, false);
        let rate = progress.to_degrees() / self.period_of(next, a);
        let mut stop = self.why_stop(e.norm(), a, rate);
        self.cycle_start = r;
        // A stage's aim reached (to its own tolerance): on to the next, at its posture. The
        // last stage turns about one loop's axis: what the one before leaves off it, it leaves.
        let tolerance = if self.stages.len() == 1 {
            self.settings.settle_below_deg
        } else {
            WAYPOINT_DEG
        };
        if !self.stages.is_empty() && (stop.is_some() || e.norm().to_degrees() < tolerance) {
            let (at, mut aim) = self.stages.remove(0);
            if self.turn_plan == TurnPlan::LongYawFirst && self.stages.len() == 1 {
                // The pitch between the yaws, about the yaw loop's axis as its cycles measured
                // it (the short yaw after it also takes what the long one left).
                let u = self.axis_of(0);
                let (_, pitch) = yaws_and_pitch(&r, &self.target, &u, Split::LongerYawFirst);
                aim = r * pitch;
            }
            self.stage_aim = aim;
            self.slow = 0;
            self.sequence = None;
            if at != self.at {
                self.phase = Phase::Move {
                    start: t,
                    from: self.at,
                    to: at,
                };
                return;
            }
            self.aim = self.aim_at();
            (next, a, d, _) = self.next_cycle(&r, false);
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
        let took = (self.remaining(&self.cycle_start) - self.remaining(r)).to_degrees();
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

    /// The next cycle from the measured attitude `r`: (loop, amplitude, direction, the rotation
    /// it takes off [rad]). Of the [`Sequence`] the aim needs, the one begun before followed to
    /// its end, else the loop and cycle that leave the least error; `first`: a loop is planned
    /// as predicted, at full amplitude (the guide's first cycle, and the first after a move),
    /// not probed.
    fn next_cycle(&mut self, r: &UnitQuaternion<f64>, first: bool) -> (usize, f64, f64, f64) {
        let e = r.inverse() * self.aim;
        self.sequence = match self.sequence {
            Some(p) => sequence::followed(&p, &e, &self.turns()),
            None if self.turn_plan == TurnPlan::AtPosture => sequence::best(&e, &self.turns()),
            None => None,
        };
        if let Some(p) = self.sequence {
            let (k, angle) = if p.stage == 0 {
                (p.a, p.angles[0])
            } else {
                (p.b, p.angles[1])
            };
            let e = angle * self.axis_of(k).normalize();
            let (a, d, left) = if first {
                cycle_for(&self.loops[k], &e)
            } else {
                let (_, a, d, left) = measured_cycle(
                    std::slice::from_ref(&self.loops[k]),
                    &self.measured_rotation[k..=k],
                    &e,
                );
                (a, d, left)
            };
            return (k, a, d, e.norm() - left.norm());
        }
        let e = r.inverse() * self.error(r);
        let (i, a, d, left) = if first {
            best_cycle(&self.loops, &self.allowed(), &e)
        } else {
            self.measured_cycle(&e)
        };
        (i, a, d, e.norm() - left.norm())
    }

    /// Loop `i`'s rotation at full amplitude in its direction +1 (base frame): as its last
    /// cycle measured it (either way), else as predicted.
    fn axis_of(&self, i: usize) -> Vector3<f64> {
        match self.measured_rotation[i] {
            [Some(plus), _] => plus,
            [None, Some(minus)] => -minus,
            [None, None] => self.loops[i].rotation,
        }
    }

    /// Loop `k`'s rate at full amplitude [rad/s].
    fn rate_of(&self, k: usize) -> f64 {
        self.axis_of(k).norm() / self.period_of(k, self.loops[k].amplitude)
    }

    /// This posture's loops for a [`Sequence`]: their axes as measured, their rates.
    fn turns(&self) -> Vec<LoopTurn> {
        let allowed = self.allowed();
        (0..self.loops.len())
            .filter(|&k| allowed[k])
            .map(|index| LoopTurn {
                index,
                rotation: self.axis_of(index),
                rate: self.rate_of(index),
            })
            .collect()
    }

    /// What is left to turn from `r` [rad]: the turns of the sequence under way, or the
    /// error.
    fn remaining(&self, r: &UnitQuaternion<f64>) -> f64 {
        let e = r.inverse() * self.aim;
        self.sequence
            .and_then(|p| sequence::followed(&p, &e, &self.turns()))
            .map_or_else(|| e.angle(), |s| s.angles.iter().map(|t| t.abs()).sum())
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
