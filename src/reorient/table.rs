//! The primitive table of a reorientation: for the loops about the turn's axis (the optimised
//! Fourier loop and the fastest two-hinge ellipse it started from), at three amplitudes, the
//! base rotation per cycle predicted on the controller's model and measured in the physics, the
//! cycle period and the peak joint speed (`reorient_primitives.csv`, and a plot of rotation per
//! cycle against amplitude).

use std::path::Path;

use nalgebra::Vector3;

use crate::config::setup::Setup;
use crate::reorient::primitive::Scored;
use crate::report::atomic::{write_atomic_with, WriteError};
use crate::report::plots::{draw, Figure, FigureInfo, Series, Stroke};

/// One row.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    /// The primitive.
    pub primitive: String,
    /// Amplitude [rad].
    pub amplitude_rad: f64,
    /// Predicted rotation about the turn's axis per cycle (controller's model) [deg].
    pub predicted_deg: f64,
    /// Measured rotation about it per cycle (physics) [deg].
    pub measured_deg: f64,
    /// Cycle period [s].
    pub period_s: f64,
    /// Peak joint speed [rad/s].
    pub peak_joint_speed: f64,
    /// The curvature bound on any loop over its hinges (within the family's reach of the
    /// posture, ranges less their margin) at the joint speed limit, about the turn's axis
    /// [deg/s] ([`crate::reorient::bound`]).
    pub bound_deg_per_s: f64,
}

/// The turn's axis of `setup` (unit, world frame; the vertical for no turn).
pub fn turn_axis(setup: &Setup) -> Result<Vector3<f64>, crate::mujoco::MujocoError> {
    let model = setup.controller.model().clone();
    let robot = crate::robot::parts::Robot::new(model, &setup.robot.names)?;
    Ok(crate::reorient::guide::turn_of(setup, robot.base).0)
}

/// The table for `setup` (at rest in its initial posture): each of `loops` at its largest
/// amplitude and at ½ and ¾ of it, cycles at `speed` [rad/s] peak.
pub fn table(
    setup: &Setup,
    loops: &[Scored],
    speed: f64,
) -> Result<Vec<Row>, crate::mujoco::MujocoError> {
    let model = setup.controller.model().clone();
    let robot = crate::robot::parts::Robot::new(model.clone(), &setup.robot.names)?;
    let q0 = setup.controller.configuration().qpos().to_vec();
    let axis = turn_axis(setup)?;
    // The bound takes the axis in the base's frame: a turn about it leaves it there.
    let base = setup
        .controller
        .configuration()
        .pose(crate::robot::configuration::FrameRef::Body(robot.base))
        .rotation;
    let base_axis = base.inverse() * axis;
    let reach = 2.0 * setup.scenario.reorient.unwrap_or_default().max_amplitude;
    let mut rows = Vec::new();
    for best in loops {
        let bound = family_bound(setup, &robot, &q0, &best.primitive, &base_axis, reach)?;
        for f in [0.5, 0.75, 1.0] {
            let a = best.amplitude * f;
            let period = best.primitive.period(a, speed);
            let predicted = best.primitive.predict(&model, &robot, &q0, a, 1.0)?;
            let measured =
                best.primitive
                    .measure(&setup.physics, &setup.robot, &q0, a, 1.0, period);
            rows.push(Row {
                primitive: best.primitive.name.clone(),
                amplitude_rad: a,
                predicted_deg: predicted.dot(&axis).to_degrees(),
                measured_deg: measured.dot(&axis).to_degrees(),
                period_s: period,
                peak_joint_speed: best.primitive.peak_speed(a, period),
                bound_deg_per_s: bound.rate.to_degrees(),
            });
        }
    }
    Ok(rows)
}

/// The curvature bound on the loops over `primitive`'s hinges that stay within `reach` [rad] of
/// `q0` and [`RANGE_MARGIN`](crate::reorient::fourier::RANGE_MARGIN) inside the ranges, about
/// `axis` (base frame), at the joint speed limit.
pub fn family_bound(
    setup: &Setup,
    robot: &crate::robot::parts::Robot,
    q0: &[f64],
    primitive: &crate::reorient::primitive::Primitive,
    axis: &Vector3<f64>,
    reach: f64,
) -> Result<crate::reorient::bound::CurvatureBound, crate::mujoco::MujocoError> {
    let margin = crate::reorient::fourier::RANGE_MARGIN;
    let hinges: Vec<&crate::robot::parts::Hinge> = primitive
        .terms
        .iter()
        .filter_map(|t| robot.hinge_at(t.qpos))
        .collect();
    let (lo, hi): (Vec<f64>, Vec<f64>) = hinges
        .iter()
        .map(|h| {
            let q = q0[h.qpos];
            (
                (q - reach).max(h.range.0 + margin),
                (q + reach).min(h.range.1 - margin),
            )
        })
        .unzip();
    crate::reorient::bound::curvature_bound(
        setup.controller.model(),
        robot,
        q0,
        &hinges,
        &lo,
        &hi,
        axis,
        setup.scenario.max_joint_velocity,
    )
}

/// Writes `reorient_primitives.csv` and its plot into `dir`.
pub fn write(dir: &Path, rows: &[Row]) -> Result<FigureInfo, WriteError> {
    write_atomic_with(&dir.join("reorient_primitives.csv"), |buf| {
        let mut w = csv::Writer::from_writer(buf);
        for r in rows {
            w.serialize(r).map_err(std::io::Error::other)?;
        }
        w.flush()
    })?;
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if !names.contains(&r.primitive.as_str()) {
            names.push(&r.primitive);
        }
    }
    let columns: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = names
        .iter()
        .map(|n| {
            let mine: Vec<&Row> = rows.iter().filter(|r| r.primitive == *n).collect();
            (
                mine.iter().map(|r| r.amplitude_rad).collect(),
                mine.iter().map(|r| r.predicted_deg).collect(),
                mine.iter().map(|r| r.measured_deg).collect(),
            )
        })
        .collect();
    let mut series = Vec::new();
    for (i, (n, (x, p, m))) in names.iter().zip(&columns).enumerate() {
        series.push(Series::line(
            format!("{n}: measured"),
            x,
            m.clone(),
            Stroke::measured(i),
        ));
        series.push(Series::line(
            format!("{n}: predicted"),
            x,
            p.clone(),
            Stroke::commanded(i),
        ));
    }
    draw(
        dir,
        "reorient_primitives",
        &Figure::single(
            "rotation per cycle about the turn's axis against amplitude",
            "amplitude [rad]",
            "rotation per cycle [deg]",
            series,
            vec![],
            false,
        ),
    )
}
