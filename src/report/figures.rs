//! Figures: which plots a run has (the paper's Fig. 4–6 and the ground-truth comparisons), and
//! the ones that put every stack of a reproduction on shared axes.

use std::path::Path;

use crate::report::angles::{continuous_euler, rotation_from_start};
use crate::report::atomic::WriteError;
use crate::report::plots::{draw, Dash, Figure, FigureInfo, HLine, Panel, Series, Stroke};
use crate::report::trace::Trace;

/// A panel of joints: its title and the indices of its hinges in the trace.
#[derive(Debug, Clone)]
pub struct JointGroup {
    /// E.g. `RHipSag … RAnkSag (6 joints)`.
    pub title: String,
    /// Indices into the trace's joint columns.
    pub hinges: Vec<usize>,
}

impl JointGroup {
    /// A group named after the body it starts at and its first and last joint.
    pub fn new(root: &str, names: &[String], hinges: Vec<usize>) -> Self {
        let title = match hinges.as_slice() {
            [one] => names[*one].clone(),
            [a, b] => format!("{}, {}", names[*a], names[*b]),
            [a, .., b] => format!("{} … {} ({} joints)", names[*a], names[*b], hinges.len()),
            [] => String::new(),
        };
        JointGroup {
            title: format!("limb from body {root}: {title}"),
            hinges,
        }
    }
}

/// Stroke `i` of a comparison: a colour, a dash and a width of its own, wider lines first so
/// that the thinner ones drawn later stay visible on top of them.
pub fn comparison_stroke(i: usize) -> Stroke {
    const DASHES: [Dash; 6] = [
        Dash::Solid,
        Dash::Dashed,
        Dash::Solid,
        Dash::Dotted,
        Dash::Long,
        Dash::Dashed,
    ];
    const WIDTHS: [u32; 6] = [7, 5, 3, 4, 3, 2];
    Stroke {
        dash: DASHES[i % DASHES.len()],
        width: WIDTHS[i % WIDTHS.len()],
        ..Stroke::nth(i)
    }
}

/// The figures of one run, from its trace, into `dir`; `groups` split the joints into panels.
pub fn run_figures(
    dir: &Path,
    trace: &Trace,
    title: &str,
    reported: Option<&str>,
    torso_limit: f64,
    groups: &[JointGroup],
    attitude_target: Option<nalgebra::UnitQuaternion<f64>>,
) -> Result<Vec<FigureInfo>, WriteError> {
    let mut figures = Vec::new();
    let mut put = |stem: &str, fig: Figure| -> Result<(), WriteError> {
        figures.push(draw(dir, stem, &fig)?);
        Ok(())
    };
    if let Some(target) = attitude_target {
        attitude_figures(&mut put, trace, title, target)?;
    }
    joints_figure(&mut put, trace, title, groups)?;
    base_figures(&mut put, trace, title)?;
    visual_error_figure(&mut put, trace, title)?;
    momentum_figures(&mut put, trace, title)?;
    self_distance_figure(&mut put, trace, title)?;
    torso_yaw_figure(&mut put, trace, title, reported, torso_limit)?;
    Ok(figures)
}

/// The attitude figures, against the attitude task's `target`: the error to it, roll-pitch-yaw
/// and the rotation from the start.
fn attitude_figures<'a>(
    put: &mut impl FnMut(&str, Figure<'a>) -> Result<(), WriteError>,
    trace: &'a Trace,
    title: &str,
    target: nalgebra::UnitQuaternion<f64>,
) -> Result<(), WriteError> {
    let t = &trace.time;
    let quats = |q: &[Vec<f64>; 4]| -> Vec<nalgebra::UnitQuaternion<f64>> {
        (0..q[0].len())
            .map(|i| crate::robot::frames::quat_wxyz(&[q[0][i], q[1][i], q[2][i], q[3][i]]))
            .collect()
    };
    let (measured, commanded) = (
        quats(&trace.measured_base_quat),
        quats(&trace.commanded_base_quat),
    );
    let error = |qs: &[nalgebra::UnitQuaternion<f64>]| -> Vec<f64> {
        qs.iter().map(|q| target.angle_to(q).to_degrees()).collect()
    };
    put(
        "attitude_error",
        Figure::single(
            format!("{title}: base attitude error to the target"),
            "time [s]",
            "error [deg]",
            vec![
                Series::line(
                    "measured (MuJoCo)",
                    t,
                    error(&measured),
                    Stroke::measured(0),
                ),
                Series::line("commanded", t, error(&commanded), Stroke::commanded(1)),
            ],
            vec![HLine::new(2.0, "2°")],
            false,
        ),
    )?;
    euler_figure(put, trace, title, &measured, &commanded)?;
    rotation_from_start_figure(put, trace, title, &measured, &commanded)?;
    Ok(())
}

/// Roll, pitch, yaw (fixed axes x, y, z), a panel each, continuous through ±180°.
fn euler_figure<'a>(
    put: &mut impl FnMut(&str, Figure<'a>) -> Result<(), WriteError>,
    trace: &'a Trace,
    title: &str,
    measured: &[nalgebra::UnitQuaternion<f64>],
    commanded: &[nalgebra::UnitQuaternion<f64>],
) -> Result<(), WriteError> {
    let t = &trace.time;
    let degrees = |a: [Vec<f64>; 3]| a.map(|v| v.iter().map(|r| r.to_degrees()).collect());
    let (euler_measured, euler_commanded): ([Vec<f64>; 3], [Vec<f64>; 3]) = (
        degrees(continuous_euler(&measured)),
        degrees(continuous_euler(&commanded)),
    );
    let panels = ["roll", "pitch", "yaw"]
        .iter()
        .enumerate()
        .map(|(k, name)| Panel {
            title: Some(format!(
                "{name} (about world {}, unwrapped)",
                ["x", "y", "z"][k]
            )),
            y_label: "[deg]".into(),
            series: vec![
                Series::line(
                    "measured (MuJoCo)",
                    t,
                    euler_measured[k].clone(),
                    Stroke::measured(0),
                ),
                Series::line(
                    "commanded",
                    t,
                    euler_commanded[k].clone(),
                    Stroke::commanded(1),
                ),
            ],
            hlines: vec![],
            log_y: false,
        })
        .collect();
    put(
        "base_attitude",
        Figure::new(
            format!("{title}: base attitude, commanded vs ground truth"),
            "time [s]",
            panels,
        ),
    )?;
    Ok(())
}

/// The same turn free of any angle convention: the rotation from the start as an axis and an
/// angle (its vector θ n, in world axes).
fn rotation_from_start_figure<'a>(
    put: &mut impl FnMut(&str, Figure<'a>) -> Result<(), WriteError>,
    trace: &'a Trace,
    title: &str,
    measured: &[nalgebra::UnitQuaternion<f64>],
    commanded: &[nalgebra::UnitQuaternion<f64>],
) -> Result<(), WriteError> {
    let t = &trace.time;
    let (from_measured, from_commanded) = (
        rotation_from_start(&measured),
        rotation_from_start(&commanded),
    );
    let angle = |v: &[nalgebra::Vector3<f64>]| -> Vec<f64> {
        v.iter().map(|r| r.norm().to_degrees()).collect()
    };
    let mut components = Vec::new();
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let part = |v: &[nalgebra::Vector3<f64>]| -> Vec<f64> {
            v.iter().map(|r| r[k].to_degrees()).collect()
        };
        components.push(Series::line(
            format!("θ n{axis} measured"),
            t,
            part(&from_measured),
            Stroke::measured(k),
        ));
        components.push(Series::line(
            format!("θ n{axis} commanded"),
            t,
            part(&from_commanded),
            Stroke::commanded(k),
        ));
    }
    put(
        "attitude_from_start",
        Figure::new(
            format!("{title}: base rotation from the start, as axis and angle"),
            "time [s]",
            vec![
                Panel {
                    title: Some("rotation angle θ from the start".into()),
                    y_label: "θ [deg]".into(),
                    series: vec![
                        Series::line(
                            "measured (MuJoCo)",
                            t,
                            angle(&from_measured),
                            Stroke::measured(0),
                        ),
                        Series::line("commanded", t, angle(&from_commanded), Stroke::commanded(1)),
                    ],
                    hlines: vec![],
                    log_y: false,
                },
                Panel {
                    title: Some("rotation vector θ n (world axes)".into()),
                    y_label: "[deg]".into(),
                    series: components,
                    hlines: vec![],
                    log_y: false,
                },
            ],
        ),
    )?;
    Ok(())
}

/// Fig. 4a/5a bottom: the joints, a panel per limb.
fn joints_figure<'a>(
    put: &mut impl FnMut(&str, Figure<'a>) -> Result<(), WriteError>,
    trace: &'a Trace,
    title: &str,
    groups: &[JointGroup],
) -> Result<(), WriteError> {
    let t = &trace.time;
    let panels = groups
        .iter()
        .map(|g| Panel {
            title: Some(g.title.clone()),
            y_label: "[rad]".into(),
            series: g
                .hinges
                .iter()
                .enumerate()
                .map(|(k, &j)| {
                    Series::line(
                        trace.hinges[j].clone(),
                        t,
                        trace.measured_joints[j].clone(),
                        Stroke::nth(k),
                    )
                })
                .collect(),
            hlines: vec![],
            log_y: false,
        })
        .collect();
    put(
        "joints",
        Figure::new(
            format!("{title}: joint positions (measured), by limb"),
            "time [s]",
            panels,
        ),
    )?;
    Ok(())
}

/// Fig. 4a/5a top: commanded vs ground-truth base orientation and position.
fn base_figures<'a>(
    put: &mut impl FnMut(&str, Figure<'a>) -> Result<(), WriteError>,
    trace: &'a Trace,
    title: &str,
) -> Result<(), WriteError> {
    let t = &trace.time;
    put(
        "base_yaw",
        Figure::single(
            format!("{title}: base yaw, commanded vs ground truth"),
            "time [s]",
            "yaw [deg]",
            vec![
                Series::line(
                    "measured (MuJoCo)",
                    t,
                    trace.measured_base_yaw_deg.clone(),
                    Stroke::measured(0),
                ),
                Series::line(
                    "commanded",
                    t,
                    trace.commanded_base_yaw_deg.clone(),
                    Stroke::commanded(1),
                ),
            ],
            vec![],
            false,
        ),
    )?;
    let mut position = Vec::new();
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        position.push(Series::line(
            format!("{axis} measured"),
            t,
            trace.measured_base_position[i].clone(),
            Stroke::measured(i),
        ));
        position.push(Series::line(
            format!("{axis} commanded"),
            t,
            trace.commanded_base_position[i].clone(),
            Stroke::commanded(i),
        ));
    }
    put(
        "base_position",
        Figure::single(
            format!("{title}: base position, commanded vs ground truth"),
            "time [s]",
            "[m]",
            position,
            vec![],
            false,
        ),
    )?;
    Ok(())
}

/// Fig. 4b/5b: the visual error, on a log axis so that the last tenth of a pixel shows.
fn visual_error_figure<'a>(
    put: &mut impl FnMut(&str, Figure<'a>) -> Result<(), WriteError>,
    trace: &'a Trace,
    title: &str,
) -> Result<(), WriteError> {
    let t = &trace.time;
    put(
        "visual_error",
        Figure::single(
            format!("{title}: visual error (mean per point)"),
            "time [s]",
            "|s − s_d| [px]",
            vec![Series::line(
                "|s − s_d|",
                t,
                trace.visual_error_px.clone(),
                Stroke::measured(0),
            )],
            vec![HLine::new(2.0, "2 px (converged)")],
            true,
        ),
    )?;
    Ok(())
}

/// Fig. 5c: ‖CM‖ and CoM.
fn momentum_figures<'a>(
    put: &mut impl FnMut(&str, Figure<'a>) -> Result<(), WriteError>,
    trace: &'a Trace,
    title: &str,
) -> Result<(), WriteError> {
    let t = &trace.time;
    put(
        "momentum",
        Figure::single(
            format!("{title}: centroidal momentum"),
            "time [s]",
            "norm",
            vec![
                Series::line(
                    "‖p‖ measured [kg·m/s]",
                    t,
                    trace.measured_linear_momentum.clone(),
                    Stroke::measured(0),
                ),
                Series::line(
                    "‖L‖ measured [kg·m²/s]",
                    t,
                    trace.measured_angular_momentum.clone(),
                    Stroke::measured(1),
                ),
                Series::line(
                    "‖A q̇*‖ commanded",
                    t,
                    trace.commanded_momentum.clone(),
                    Stroke::commanded(2),
                ),
            ],
            vec![],
            true,
        ),
    )?;
    let com: Vec<Series> = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let column = &trace.measured_com[i];
            let c0 = column.first().copied().unwrap_or(0.0);
            Series::line(
                format!("CoM {a} − initial"),
                t,
                column.iter().map(|v| (v - c0) * 1000.0).collect(),
                Stroke::nth(i),
            )
        })
        .collect();
    put(
        "com",
        Figure::single(
            format!("{title}: CoM drift (measured)"),
            "time [s]",
            "[mm]",
            com,
            vec![],
            false,
        ),
    )?;
    Ok(())
}

/// The nearest pair of links, measured and in the controller's model.
fn self_distance_figure<'a>(
    put: &mut impl FnMut(&str, Figure<'a>) -> Result<(), WriteError>,
    trace: &'a Trace,
    title: &str,
) -> Result<(), WriteError> {
    let t = &trace.time;
    put(
        "self_distance",
        Figure::single(
            format!("{title}: nearest pair of links"),
            "time [s]",
            "distance [mm]",
            vec![
                Series::line(
                    "measured (MuJoCo)",
                    t,
                    trace.measured_min_self_distance_mm.clone(),
                    Stroke::measured(0),
                ),
                Series::line(
                    "controller model",
                    t,
                    trace.commanded_min_self_distance_mm.clone(),
                    Stroke::commanded(1),
                ),
            ],
            vec![HLine::new(0.0, "contact")],
            false,
        ),
    )?;
    Ok(())
}

/// The reported joint against its limit ±`torso_limit`.
fn torso_yaw_figure<'a>(
    put: &mut impl FnMut(&str, Figure<'a>) -> Result<(), WriteError>,
    trace: &'a Trace,
    title: &str,
    reported: Option<&str>,
    torso_limit: f64,
) -> Result<(), WriteError> {
    let t = &trace.time;
    if let Some((name, (measured, commanded))) =
        reported.and_then(|name| Some((name, trace.joint(name)?)))
    {
        put(
            "torso_yaw",
            Figure::single(
                format!("{title}: {name}, the reported joint"),
                "time [s]",
                "[rad]",
                vec![
                    Series::line("measured", t, measured.to_vec(), Stroke::measured(0)),
                    Series::line("commanded", t, commanded.to_vec(), Stroke::commanded(1)),
                ],
                vec![
                    HLine::new(torso_limit, format!("limit ±{torso_limit} rad")),
                    HLine::new(-torso_limit, ""),
                ],
                false,
            ),
        )?;
    }
    Ok(())
}

/// One stack of a comparison: its name and trace.
pub type Compared<'a> = (&'a str, &'a Trace);

/// The figures that put every stack on shared axes, into `dir`.
pub fn comparison_figures(
    dir: &Path,
    runs: &[Compared],
    reported: Option<&str>,
    torso_limit: f64,
    safety_distance_mm: f64,
) -> Result<Vec<FigureInfo>, WriteError> {
    let mut figures = Vec::new();
    let lines = |column: &dyn Fn(&Trace) -> Option<Vec<f64>>| -> Vec<Series> {
        runs.iter()
            .enumerate()
            .filter_map(|(i, (name, t))| {
                Some(Series::line(
                    name.to_string(),
                    &t.time,
                    column(t)?,
                    comparison_stroke(i),
                ))
            })
            .collect()
    };
    figures.push(draw(
        dir,
        "visual_error_all",
        &Figure::single(
            "visual error of all stacks",
            "time [s]",
            "|s − s_d| [px]",
            lines(&|t| Some(t.visual_error_px.clone())),
            vec![HLine::new(2.0, "2 px (converged)")],
            true,
        ),
    )?);
    let mut yaw = Vec::new();
    for (i, (name, t)) in runs.iter().enumerate() {
        yaw.push(Series::line(
            format!("{name} measured"),
            &t.time,
            t.measured_base_yaw_deg.clone(),
            comparison_stroke(i),
        ));
        yaw.push(Series::line(
            format!("{name} commanded"),
            &t.time,
            t.commanded_base_yaw_deg.clone(),
            Stroke {
                dash: Dash::Dotted,
                width: 2,
                ..Stroke::nth(i)
            },
        ));
    }
    figures.push(draw(
        dir,
        "base_yaw_all",
        &Figure::single(
            "base yaw of all stacks: ground truth (as in the comparison strokes) and commanded (dotted)",
            "time [s]",
            "yaw [deg]",
            yaw,
            vec![],
            false,
        ),
    )?);
    if let Some(name) = reported {
        figures.push(draw(
            dir,
            "torso_yaw_all",
            &Figure::single(
                format!("{name} (the reported joint; COMAN's torso yaw), measured, of all stacks (Fig. 6)"),
                "time [s]",
                "[rad]",
                lines(&|t| t.joint(name).map(|(m, _)| m.to_vec())),
                vec![
                    HLine::new(torso_limit, format!("limit ±{torso_limit} rad")),
                    HLine::new(-torso_limit, ""),
                ],
                false,
            ),
        )?);
    }
    figures.push(draw(
        dir,
        "self_distance_all",
        &Figure::single(
            "nearest pair of links of all stacks, in the physics (ground truth)",
            "time [s]",
            "distance [mm]",
            lines(&|t| Some(t.measured_min_self_distance_mm.clone())),
            vec![
                HLine::new(
                    safety_distance_mm,
                    format!("SCA safety distance {safety_distance_mm} mm"),
                ),
                HLine::new(0.0, "contact"),
            ],
            false,
        ),
    )?);
    Ok(figures)
}
