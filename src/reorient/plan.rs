//! The loops of a turn, found once before it starts: the ellipses searched at the nominal
//! posture and the Fourier loop optimised about the turn's axis there; for a turn about a
//! horizontal axis, the same at a loop posture ([`crate::reorient::posture`]), where only
//! loops that `SCA`'s damper leaves alone ([`crate::reorient::damper`]) are kept.

use std::sync::Arc;

use nalgebra::Vector3;

use crate::config::scenario::ReorientSettings;
use crate::config::setup::Setup;
use crate::mujoco::{Model, MujocoError};
use crate::reorient::damper::{clearance, Damper};
use crate::reorient::fourier::{optimise, optimise_axes, rate, Limits, Optimised, SCA_MARGIN};
use crate::reorient::guide::turn_of;
use crate::reorient::posture::ARMS_FORWARD;
use crate::reorient::primitive::{ranked, search, Scored};
use crate::reorient::stages::{yaws_and_pitch, Split};
use crate::robot::collision_pairs::CollisionPairs;
use crate::robot::parts::Robot;

/// The loop posture is tried for a turn whose axis leans more than this from the base's
/// vertical [deg] (about the vertical, the nominal posture's hip loop is the fastest).
pub const POSTURE_FROM_VERTICAL_DEG: f64 = 45.0;

/// A turn about the vertical is split into yaw, pitch and yaw, the longer yaw first
/// ([`TurnPlan::LongYawFirst`]) when the hip loop's yaw alone would end further than this off
/// its target, and the two yaws add up to no more than the turn and this [deg].
pub const PITCH_BETWEEN_YAWS_FROM_DEG: f64 = 5.0;

/// Safe loops kept per axis at the loop posture (the optimisation's channels come from them).
const SAFE_PER_AXIS: usize = 4;

/// Candidates checked per axis, fastest first, for the safe ones.
const CHECKED_PER_AXIS: usize = 24;

/// The loops at a loop posture.
#[derive(Debug, Clone)]
pub struct PostureLoops {
    /// The posture's name.
    pub name: String,
    /// The posture (qpos).
    pub q: Vec<f64>,
    /// The loop optimised about the turn's axis there (from the safe ellipses).
    pub optimised: Optimised,
    /// The fastest safe ellipses about world x, y and z there, for what it leaves off its axis.
    pub corrections: Vec<Scored>,
}

/// The loops a guide plays, found once for a turn: every ellipse searched (each axis ranks
/// them) and the Fourier loop optimised about the turn's axis, started from the fastest of them.
#[derive(Debug, Clone)]
pub struct GuideLoops {
    /// The ellipse search at the initial posture.
    pub searched: Vec<Scored>,
    /// The loop optimised about the turn's axis.
    pub optimised: Optimised,
    /// The loops at the loop posture (about the turn's axis, or about the base's y for a
    /// turn split into yaw, pitch and yaw), when the plan uses it.
    pub at_posture: Option<PostureLoops>,
    /// How the turn is played.
    pub plan: TurnPlan,
}

/// How a turn is played.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum TurnPlan {
    /// At the nominal posture (a turn about an axis near the vertical).
    Nominal,
    /// At the loop posture, its loop about the turn's axis (conjugated when it leans off it).
    AtPosture,
    /// Split into yaw, pitch and yaw (z-y-z angles, base frame): the yaws at the nominal
    /// posture with its hip loop, the fastest there, the pitch at the loop posture with its
    /// arms' loop (an oblique axis, where no loop at either posture is faster).
    YawPitchYaw,
    /// A turn about the vertical whose hip loop's lean would leave more than
    /// [`PITCH_BETWEEN_YAWS_FROM_DEG`] (see there): yaw, pitch and yaw as [`TurnPlan::YawPitchYaw`], the
    /// longer yaw first, the pitch re-planned about the yaw loop's axis as its cycles measured
    /// it (a half turn: 169° of yaw, 21° of pitch, 11° of yaw).
    LongYawFirst,
}

/// No loop fits the robot.
pub(crate) fn no_loop() -> MujocoError {
    MujocoError::Value {
        what: "reorientation".into(),
        value: "no loop primitive fits the joint ranges".into(),
        valid: "a robot with two joints that can circle 0.1 rad around the posture",
    }
}

/// The optimisation's limits for `setup` under `settings`.
pub fn limits_of(setup: &Setup, settings: &ReorientSettings) -> Limits {
    Limits {
        speed: setup.scenario.max_joint_velocity * settings.speed_fraction,
        max_amplitude: settings.max_amplitude,
        safety_distance: setup.scenario.sca_safety_distance,
    }
}

/// `SCA`'s damper as `setup` configures it.
pub fn damper_of(setup: &Setup) -> Damper {
    Damper {
        safety_distance: setup.scenario.sca_safety_distance,
        influence_distance: setup.scenario.sca_influence_distance,
        gain: setup.scenario.sca_gain,
    }
}

/// The loops of a turn of `setup` under `settings`: one search serves every axis (a loop's
/// rotation does not depend on the turn), and the fastest ellipse about the turn's axis starts
/// the optimisation of its Fourier loop; for a turn about a horizontal axis, the loops at the
/// loop posture too, kept when they are faster; for one about the vertical, the pitch loops
/// there when the hip loop's lean calls for a pitch between two yaws.
pub fn plan_loops(setup: &Setup, settings: &ReorientSettings) -> Result<GuideLoops, MujocoError> {
    let model = setup.controller.model().clone();
    let robot = Robot::new(model.clone(), &setup.robot.names)?;
    let q0 = setup.controller.configuration().qpos().to_vec();
    let (axis, target, r0) = turn_of(setup, robot.base);
    let searched = search(&model, &robot, &q0, settings.max_amplitude)?;
    if searched.is_empty() {
        return Err(no_loop());
    }
    let limits = limits_of(setup, settings);
    let optimised = optimise_axes(&model, &robot, &q0, &searched, &[axis], limits)?
        .pop()
        .ok_or_else(no_loop)?;
    let vertical = r0 * Vector3::z();
    let leans = axis.dot(&vertical).abs() < POSTURE_FROM_VERTICAL_DEG.to_radians().cos();
    // About the vertical, the hip loop's own lean: a turn about its axis ends off the target
    // by a pitch, which only the loop posture turns fast; split into yaw, pitch and yaw when
    // the yaws add up to no more than the turn (a half turn; a quarter turn's add up to 126°).
    let split_pays = ranked(&searched, &vertical).first().is_some_and(|l| {
        let u = r0.inverse() * l.rotation;
        let (yaw, pitch) = yaws_and_pitch(&r0, &target, &u, Split::LongerYawFirst);
        let e = r0.inverse() * target;
        let yaws = yaw.angle() + ((yaw * pitch).inverse() * e).angle();
        pitch.angle().to_degrees() > PITCH_BETWEEN_YAWS_FROM_DEG
            && yaws <= e.angle() + PITCH_BETWEEN_YAWS_FROM_DEG.to_radians()
    });
    let (at_posture, plan) = match ARMS_FORWARD.apply(&robot, &q0) {
        Some(q) if !leans && split_pays => {
            let pitch = r0 * Vector3::y();
            let p = posture_loops(&model, &robot, &q, &pitch, limits, &damper_of(setup))?;
            let plan = if p.is_some() {
                TurnPlan::LongYawFirst
            } else {
                TurnPlan::Nominal
            };
            (p, plan)
        }
        Some(q) if leans => {
            let damper = damper_of(setup);
            let p = posture_loops(&model, &robot, &q, &axis, limits, &damper)?.filter(|p| {
                rate(&p.optimised.scored, &axis, limits.speed)
                    > rate(&optimised.scored, &axis, limits.speed)
            });
            match p {
                Some(p) => (Some(p), TurnPlan::AtPosture),
                None => {
                    let pitch = r0 * Vector3::y();
                    let p = posture_loops(&model, &robot, &q, &pitch, limits, &damper)?;
                    let plan = if p.is_some() {
                        TurnPlan::YawPitchYaw
                    } else {
                        TurnPlan::Nominal
                    };
                    (p, plan)
                }
            }
        }
        _ => (None, TurnPlan::Nominal),
    };
    Ok(GuideLoops {
        searched,
        optimised,
        at_posture,
        plan,
    })
}

/// The ellipses of `searched` (at the posture `q`) that `damper` leaves alone, fastest about
/// `axis` first, at most [`SAFE_PER_AXIS`] of the [`CHECKED_PER_AXIS`] fastest.
fn safe_about(
    model: &Arc<Model>,
    robot: &Robot,
    pairs: &CollisionPairs,
    q: &[f64],
    searched: &[Scored],
    axis: &Vector3<f64>,
    speed: f64,
    damper: &Damper,
) -> Result<Vec<Scored>, MujocoError> {
    let mut by_rate = ranked(searched, axis);
    by_rate.sort_by(|x, y| rate(y, axis, speed).total_cmp(&rate(x, axis, speed)));
    let mut safe = Vec::new();
    for s in by_rate.into_iter().take(CHECKED_PER_AXIS) {
        if rate(&s, axis, speed) <= 0.0 || safe.len() >= SAFE_PER_AXIS {
            break;
        }
        let period = s.primitive.period(s.amplitude, speed);
        let c = clearance(
            &s.primitive,
            model,
            robot,
            pairs,
            q,
            s.amplitude,
            1.0,
            period,
            damper,
        )?;
        if c.respected(damper, SCA_MARGIN) {
            safe.push(s);
        }
    }
    Ok(safe)
}

/// The loops at the posture `q`: the safe ellipses about the world axes and the loop optimised
/// from them about `axis` (the fastest safe ellipse where the optimised one does not respect
/// the damper); None when no loop about `axis` is safe there.
pub fn posture_loops(
    model: &Arc<Model>,
    robot: &Robot,
    q: &[f64],
    axis: &Vector3<f64>,
    limits: Limits,
    damper: &Damper,
) -> Result<Option<PostureLoops>, MujocoError> {
    let pairs = CollisionPairs::new(model, robot.base)?;
    let searched = search(model, robot, q, limits.max_amplitude)?;
    let safe =
        |a: &Vector3<f64>| safe_about(model, robot, &pairs, q, &searched, a, limits.speed, damper);
    let about_axis = safe(axis)?;
    if about_axis.is_empty() {
        return Ok(None);
    }
    let mut optimised = optimise(
        model,
        robot,
        q,
        &about_axis,
        axis,
        limits,
        crate::reorient::fourier::ITERATIONS,
    )?;
    let s = &optimised.scored;
    let period = s.primitive.period(s.amplitude, limits.speed);
    let c = clearance(
        &s.primitive,
        model,
        robot,
        &pairs,
        q,
        s.amplitude,
        1.0,
        period,
        damper,
    )?;
    if !c.respected(damper, SCA_MARGIN) {
        optimised.scored = about_axis[0].clone();
    }
    let mut corrections = Vec::new();
    // The optimised loop's mirror image, run backwards (its direction −1 made +1): it takes off
    // what the loop turns about z and adds about x (a torso loop about x tilts toward z).
    let s = &optimised.scored;
    if let Some(m) = s.primitive.mirrored(robot).filter(|m| *m != s.primitive) {
        let rotation = m.predict(model, robot, q, s.amplitude, 1.0)?;
        corrections.push(Scored {
            primitive: m,
            amplitude: s.amplitude,
            rotation,
        });
    }
    for world in [Vector3::x(), Vector3::y(), Vector3::z()] {
        if let Some(l) = safe(&world)?.into_iter().next() {
            if l.primitive != optimised.scored.primitive
                && corrections
                    .iter()
                    .all(|k: &Scored| k.primitive != l.primitive)
            {
                corrections.push(l);
            }
        }
    }
    Ok(Some(PostureLoops {
        name: ARMS_FORWARD.name.to_string(),
        q: q.to_vec(),
        optimised,
        corrections,
    }))
}
