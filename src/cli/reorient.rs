//! `floatsim reorient`: turn the floating robot from rest to a target attitude by cyclic joint
//! motions (the geometric phase of `A(q) q̇ = 0`), then settle with `ATT`; a run directory with
//! the run's files, `reorient.json` (the cycles) and `reorient_primitives.csv`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use nalgebra::{UnitQuaternion, Vector3};

use floatsim::config::model_choice::ModelChoice;
use floatsim::config::scenario::SceneChoice;
use floatsim::robot::frames::quat_wxyz;

use floatsim::config::scenario::{ReorientSettings, Scenario};
use floatsim::config::setup::Setup;
use floatsim::reorient::guide::{plan_loops, Guide};
use floatsim::reorient::table;
use floatsim::report::run_dir::RunDir;
use floatsim::report::verdict::Verdict;
use floatsim::scene::SelfCollision;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Turn about the world vertical [deg] (default 180 when no other turn is given).
    #[arg(long, allow_negative_numbers = true)]
    yaw: Option<f64>,
    /// Turn about the world y axis [deg].
    #[arg(long, allow_negative_numbers = true)]
    pitch: Option<f64>,
    /// Turn about the world x axis [deg].
    #[arg(long, allow_negative_numbers = true)]
    roll: Option<f64>,
    /// The target attitude of the base as a quaternion w x y z (world frame) instead.
    #[arg(long, num_args = 4, value_names = ["W", "X", "Y", "Z"], allow_negative_numbers = true, conflicts_with_all = ["yaw", "pitch", "roll"])]
    quat: Option<Vec<f64>>,
    /// Simulated time [s] (the half turn ends with VS at about 143 s).
    #[arg(long, default_value_t = 150.0)]
    duration: f64,
    /// The largest loop amplitude [rad].
    #[arg(long, default_value_t = ReorientSettings::default().max_amplitude)]
    max_amplitude: f64,
    /// A model error: the controller's arm and leg link masses scaled by this (the physics
    /// keeps the true ones); the cycles are re-planned from the measured attitude.
    #[arg(long, default_value_t = 1.0)]
    controller_limb_mass_scale: f64,
    /// Self-collisions: physical (the default) or detect.
    #[arg(long, value_enum, default_value_t = SelfCollision::Physical)]
    self_collision: SelfCollision,
    /// A robot profile instead of the built-in COMAN.
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Skip the image files.
    #[arg(long)]
    no_images: bool,
    /// Output directory (new or empty); default: runs/reorient-NNN.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The turn `--quat`, or `--yaw/--pitch/--roll` (z-y-x, degrees) asks for; a half turn about
/// the vertical when none is given.
fn turn_of(a: &Args) -> Result<UnitQuaternion<f64>> {
    Ok(match &a.quat {
        Some(q) => {
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(n.is_finite() && n > 1e-6) {
                bail!("--quat: a finite, non-zero quaternion w x y z");
            }
            quat_wxyz(q)
        }
        None => {
            let none = a.yaw.is_none() && a.pitch.is_none() && a.roll.is_none();
            let deg = |v: Option<f64>| v.unwrap_or(0.0).to_radians();
            let yaw = if none {
                std::f64::consts::PI
            } else {
                deg(a.yaw)
            };
            for (flag, v) in [("--yaw", a.yaw), ("--pitch", a.pitch), ("--roll", a.roll)] {
                if v.is_some_and(|v| !(v.is_finite() && v.abs() <= 360.0)) {
                    bail!("{flag} {}: an angle within ±360 degrees", v.unwrap_or(0.0));
                }
            }
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), deg(a.pitch))
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), deg(a.roll))
        }
    })
}

pub fn run(a: Args) -> Result<()> {
    let turn = turn_of(&a)?;
    // A half turn about the vertical ends with VS on the pattern behind the robot (built-in cabin).
    let (turn_axis, turn_angle) = turn
        .axis_angle()
        .map_or((Vector3::z(), 0.0), |(a, t)| (a.into_inner(), t));
    let model = a
        .robot
        .as_deref()
        .map_or_else(ModelChoice::default, ModelChoice::robot);
    let half_turn = model.is_builtin()
        && turn_axis.z.abs() > 1.0 - 1e-9
        && (turn_angle - std::f64::consts::PI).abs() < 10f64.to_radians();
    let mut scenario = Scenario {
        stack: if half_turn {
            "(ATT / VS / P) << (CMC + JOINTS + SCA)".into()
        } else {
            "(ATT / P) << (CMC + JOINTS + SCA)".into()
        },
        yaw_target: if half_turn {
            turn_angle * turn_axis.z.signum()
        } else {
            Scenario::default().yaw_target
        },
        duration: a.duration,
        posture_gain: 10.0,
        // The camera's error closes in a few seconds once the pattern is in view (at the
        // default 0.2 it takes 20 s after the attitude is on target).
        vs_gain: if half_turn {
            1.0
        } else {
            Scenario::default().vs_gain
        },
        controller_mass_scale: floatsim::config::scenario::GroupScale {
            arms: a.controller_limb_mass_scale,
            legs: a.controller_limb_mass_scale,
            ..Default::default()
        },
        self_collision: Some(a.self_collision),
        images: !a.no_images,
        reorient: Some(ReorientSettings {
            max_amplitude: a.max_amplitude,
            // What a loop turns off the axis is cycled away too: left to ATT, it would bend the
            // posture away from its nominal.
            correct_off_axis: true,
            ..ReorientSettings::default()
        }),
        // A placeholder until the initial attitude is known (below).
        attitude_target: Some([1.0, 0.0, 0.0, 0.0]),
        ..Scenario::default()
    };
    scenario.set_model(if half_turn {
        ModelChoice::Builtin(Some(SceneChoice::CabinPatternBehind))
    } else {
        model.map_path(|p| std::path::absolute(p))?
    });
    // The target is the turn applied to the base's initial attitude, in the world frame: the
    // scene's initial state is enough to know it (no controller yet).
    let stack = floatsim::control::stack::Stack::parse(
        &scenario.stack,
        &floatsim::control::controller::vocabulary(),
    )?;
    let source = scenario.scene_source(&stack)?;
    let model = source.load()?;
    let base = floatsim::robot::parts::Robot::new(model.clone(), &source.robot_names())?.base_qpos;
    let initial = floatsim::runs::view::initial_data(&model);
    let target = turn * quat_wxyz(&initial.qpos()[base + 3..base + 7]);
    scenario.attitude_target = Some([target.w, target.i, target.j, target.k]);
    let mut setup = Setup::new(scenario.clone())?;
    let dir = match &a.out {
        Some(p) => RunDir::create(p)?,
        None => RunDir::next_free(Path::new("runs"), "reorient")?,
    };
    super::install_interrupt();
    // The primitive table: the optimised loop about the turn's axis and the fastest ellipse it
    // started from, at three amplitudes.
    // The loops are searched and optimised once, for the table and the guide.
    let settings = scenario.reorient.expect("set above");
    let speed = scenario.max_joint_velocity * settings.speed_fraction;
    let planned = plan_loops(&setup, &settings)?;
    let (searched, optimised) = (&planned.searched, &planned.optimised);
    let mut loops = vec![optimised.scored.clone()];
    if optimised.ellipse.primitive != optimised.scored.primitive {
        loops.push(optimised.ellipse.clone());
    }
    let rows = table::table(&setup, &loops, speed)?;
    table::write(dir.path(), &rows)?;
    let guide = Guide::with_loops(&setup, settings, &planned)
        .map_err(floatsim::config::setup::SetupError::from)?;
    setup.controller.set_supervisor(Box::new(guide));
    let outcome = super::run_with_bar(setup, None, &dir, "reorient")?;
    let s = &outcome.summary;
    let att = s.attitude.unwrap_or_default();
    super::outln!("{}", dir.path().display());
    super::outln!(
        "{}: {}; attitude error {:.1}° → {:.2}° (ground truth; controller's model {:.2}°){}, max ‖A q̇*‖ {:.1e}, visual error {:.1} px",
        s.stack,
        Verdict::of(&outcome),
        att.initial_error_deg,
        att.final_error_deg,
        att.final_error_commanded_deg,
        att.reached_at_s.map_or(String::from(", never below 2°"), |t| format!(", below 2° from {t:.1} s")),
        s.max_commanded_momentum,
        s.final_visual_error_px
    );
    let mut family = searched.clone();
    family.extend(loops.iter().cloned());
    print_rates(&rows, &family, &turn_axis, scenario.max_joint_velocity)?;
    print_posture_loops(&planned, speed)?;
    for r in &rows {
        super::outln!(
            "  {}: amplitude {:.2} rad, {:.2}° per cycle predicted, {:.2}° measured, {:.1} s, peak {:.2} rad/s",
            r.primitive, r.amplitude_rad, r.predicted_deg, r.measured_deg, r.period_s, r.peak_joint_speed
        );
    }
    if s.interrupted {
        return super::interrupted(s.sim_time_s, dir.path());
    }
    Ok(())
}

/// The loops at the loop posture, when the plan plays there: predicted per cycle and per second
/// at `speed` [rad/s] peak (their cycles' measured rotations are in reorient.json).
fn print_posture_loops(planned: &floatsim::reorient::plan::GuideLoops, speed: f64) -> Result<()> {
    let Some(p) = &planned.at_posture else {
        return Ok(());
    };
    for l in std::iter::once(&p.optimised.scored).chain(&p.corrections) {
        let period = l.primitive.period(l.amplitude, speed);
        let r = l.rotation.map(f64::to_degrees);
        super::outln!(
            "  at the loop posture ({}): {}: amplitude {:.2} rad, ({:.2}, {:.2}, {:.2})° per cycle predicted, {:.1} s, {:.2}°/s",
            p.name, l.primitive.name, l.amplitude, r.x, r.y, r.z, period, r.norm() / period
        );
    }
    Ok(())
}

/// The rate about the turn's axis of each loop of the table (the optimised one first), predicted
/// and measured at its largest amplitude, beside the bound on any loop over its hinges at the
/// joint speed limit `max_speed` [rad/s], and the best loop found at that limit (over `family`:
/// every ellipse searched and the optimised loop).
fn print_rates(
    rows: &[table::Row],
    family: &[floatsim::reorient::primitive::Scored],
    axis: &Vector3<f64>,
    max_speed: f64,
) -> Result<()> {
    let best = floatsim::reorient::primitive::bound_rate(family, axis, max_speed);
    for r in rows.chunks(3).filter_map(|c| c.last()) {
        super::outln!(
            "  rotation rate about the turn's axis: {:.2}°/s predicted, {:.2}°/s measured ({:.2}° a cycle of {:.1} s: {}); at {:.1} rad/s the best loop found turns {:.2}°/s, and no loop over its hinges more than {:.2}°/s (curvature bound)",
            r.predicted_deg.abs() / r.period_s,
            r.measured_deg.abs() / r.period_s,
            r.predicted_deg.abs(),
            r.period_s,
            r.primitive,
            max_speed,
            best.to_degrees(),
            r.bound_deg_per_s
        );
    }
    Ok(())
}
