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

/// The figures drawn so far into a directory.
struct Drawn<'d> {
    dir: &'d Path,
    figures: Vec<FigureInfo>,
}

impl Drawn<'_> {
    /// Draws `fig` as `<stem>.png` and `.svg`.
    fn put(&mut self, stem: &str, fig: Figure) -> Result<(), WriteError> {
        self.figures.push(draw(self.dir, stem, &fig)?);
        Ok(())
    }
}

/// A one-panel figure against time, linear, without reference lines.
fn over_time<'a>(title: impl Into<String>, y_label: &str, series: Vec<Series<'a>>) -> Figure<'a> {
    Figure::single(title, TIME, y_label, series, vec![], false)
}

/// A panel with a title, linear, without reference lines.
fn panel<'a>(title: impl Into<String>, y_label: &str, series: Vec<Series<'a>>) -> Panel<'a> {
    Panel {
        title: Some(title.into()),
        y_label: y_label.into(),
        series,
        hlines: vec![],
        log_y: false,
    }
}

/// The x axis of every figure of a run.
const TIME: &str = "time [s]";

/// The ground truth (solid, colour 0) and the controller's value drawn over it (dashed,
/// colour 1), named `commanded`.
fn against<'a>(
    t: &'a [f64],
    measured: Vec<f64>,
    commanded: &str,
    computed: Vec<f64>,
) -> Vec<Series<'a>> {
    vec![
        Series::line("measured (MuJoCo)", t, measured, Stroke::measured(0)),
        Series::line(commanded, t, computed, Stroke::commanded(1)),
    ]
}

/// For each of x, y, z: the measured line and the commanded one, in the axis's colour, named
/// `<name(axis)> measured` and `<name(axis)> commanded`.
fn per_axis<'a>(
    t: &'a [f64],
    name: impl Fn(&str) -> String,
    measured: impl Fn(usize) -> Vec<f64>,
    commanded: impl Fn(usize) -> Vec<f64>,
) -> Vec<Series<'a>> {
    let mut out = Vec::new();
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        out.push(Series::line(
            format!("{} measured", name(axis)),
            t,
            measured(k),
            Stroke::measured(k),
        ));
        out.push(Series::line(
            format!("{} commanded", name(axis)),
            t,
            commanded(k),
            Stroke::commanded(k),
        ));
    }
    out
}

/// The lines ±`limit` of a joint.
fn joint_limits(limit: f64) -> Vec<HLine> {
    vec![
        HLine::new(limit, format!("limit ±{limit} rad")),
        HLine::new(-limit, ""),
    ]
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
    let mut out = Drawn {
        dir,
        figures: Vec::new(),
    };
    if let Some(target) = attitude_target {
        attitude_figures(&mut out, trace, title, target)?;
    }
    joints_figure(&mut out, trace, title, groups)?;
    base_figures(&mut out, trace, title)?;
    visual_error_figure(&mut out, trace, title)?;
    momentum_figures(&mut out, trace, title)?;
    self_distance_figure(&mut out, trace, title)?;
    torso_yaw_figure(&mut out, trace, title, reported, torso_limit)?;
    Ok(out.figures)
}

/// The attitude figures, against the attitude task's `target`: the error to it, roll-pitch-yaw
/// and the rotation from the start.
fn attitude_figures(
    out: &mut Drawn,
    trace: &Trace,
    title: &str,
    target: nalgebra::UnitQuaternion<f64>,
) -> Result<(), WriteError> {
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
    out.put(
        "attitude_error",
        Figure::single(
            format!("{title}: base attitude error to the target"),
            TIME,
            "error [deg]",
            against(
                &trace.time,
                error(&measured),
                "commanded",
                error(&commanded),
            ),
            vec![HLine::new(2.0, "2°")],
            false,
        ),
    )?;
    euler_figure(out, trace, title, (&measured, &commanded))?;
    rotation_from_start_figure(out, trace, title, (&measured, &commanded))
}

/// The base's attitude at each row, measured (MuJoCo) and commanded.
type Attitudes<'q> = (
    &'q [nalgebra::UnitQuaternion<f64>],
    &'q [nalgebra::UnitQuaternion<f64>],
);

/// Roll, pitch, yaw (fixed axes x, y, z), a panel each, continuous through ±180°.
fn euler_figure(
    out: &mut Drawn,
    trace: &Trace,
    title: &str,
    (measured, commanded): Attitudes,
) -> Result<(), WriteError> {
    let degrees = |a: [Vec<f64>; 3]| a.map(|v| v.iter().map(|r| r.to_degrees()).collect());
    let (euler_measured, euler_commanded): ([Vec<f64>; 3], [Vec<f64>; 3]) = (
        degrees(continuous_euler(measured)),
        degrees(continuous_euler(commanded)),
    );
    let panels = ["roll", "pitch", "yaw"]
        .iter()
        .enumerate()
        .map(|(k, name)| {
            panel(
                format!("{name} (about world {}, unwrapped)", ["x", "y", "z"][k]),
                "[deg]",
                against(
                    &trace.time,
                    euler_measured[k].clone(),
                    "commanded",
                    euler_commanded[k].clone(),
                ),
            )
        })
        .collect();
    out.put(
        "base_attitude",
        Figure::new(
            format!("{title}: base attitude, commanded vs ground truth"),
            TIME,
            panels,
        ),
    )
}

/// The same turn free of any angle convention: the rotation from the start as an axis and an
/// angle (its vector θ n, in world axes).
fn rotation_from_start_figure(
    out: &mut Drawn,
    trace: &Trace,
    title: &str,
    (measured, commanded): Attitudes,
) -> Result<(), WriteError> {
    let t = &trace.time;
    let (from_measured, from_commanded) = (
        rotation_from_start(measured),
        rotation_from_start(commanded),
    );
    let angle = |v: &[nalgebra::Vector3<f64>]| -> Vec<f64> {
        v.iter().map(|r| r.norm().to_degrees()).collect()
    };
    let part = |v: &[nalgebra::Vector3<f64>], k: usize| -> Vec<f64> {
        v.iter().map(|r| r[k].to_degrees()).collect()
    };
    let components = per_axis(
        t,
        |axis| format!("θ n{axis}"),
        |k| part(&from_measured, k),
        |k| part(&from_commanded, k),
    );
    out.put(
        "attitude_from_start",
        Figure::new(
            format!("{title}: base rotation from the start, as axis and angle"),
            TIME,
            vec![
                panel(
                    "rotation angle θ from the start",
                    "θ [deg]",
                    against(
                        t,
                        angle(&from_measured),
                        "commanded",
                        angle(&from_commanded),
                    ),
                ),
                panel("rotation vector θ n (world axes)", "[deg]", components),
            ],
        ),
    )
}

/// Fig. 4a/5a bottom: the joints, a panel per limb.
fn joints_figure(
    out: &mut Drawn,
    trace: &Trace,
    title: &str,
    groups: &[JointGroup],
) -> Result<(), WriteError> {
    let panels = groups
        .iter()
        .map(|g| {
            let series = g
                .hinges
                .iter()
                .enumerate()
                .map(|(k, &j)| {
                    Series::line(
                        trace.hinges[j].clone(),
                        &trace.time,
                        trace.measured_joints[j].clone(),
                        Stroke::nth(k),
                    )
                })
                .collect();
            panel(g.title.clone(), "[rad]", series)
        })
        .collect();
    out.put(
        "joints",
        Figure::new(
            format!("{title}: joint positions (measured), by limb"),
            TIME,
            panels,
        ),
    )
}

/// Fig. 4a/5a top: commanded vs ground-truth base orientation and position.
fn base_figures(out: &mut Drawn, trace: &Trace, title: &str) -> Result<(), WriteError> {
    let t = &trace.time;
    out.put(
        "base_yaw",
        over_time(
            format!("{title}: base yaw, commanded vs ground truth"),
            "yaw [deg]",
            against(
                t,
                trace.measured_base_yaw_deg.clone(),
                "commanded",
                trace.commanded_base_yaw_deg.clone(),
            ),
        ),
    )?;
    let position = per_axis(
        t,
        str::to_string,
        |k| trace.measured_base_position[k].clone(),
        |k| trace.commanded_base_position[k].clone(),
    );
    out.put(
        "base_position",
        over_time(
            format!("{title}: base position, commanded vs ground truth"),
            "[m]",
            position,
        ),
    )
}

/// Fig. 4b/5b: the visual error, on a log axis so that the last tenth of a pixel shows.
fn visual_error_figure(out: &mut Drawn, trace: &Trace, title: &str) -> Result<(), WriteError> {
    out.put(
        "visual_error",
        Figure::single(
            format!("{title}: visual error (mean per point)"),
            TIME,
            "|s − s_d| [px]",
            vec![Series::line(
                "|s − s_d|",
                &trace.time,
                trace.visual_error_px.clone(),
                Stroke::measured(0),
            )],
            vec![HLine::new(2.0, "2 px (converged)")],
            true,
        ),
    )
}

/// Fig. 5c: ‖CM‖ and CoM.
fn momentum_figures(out: &mut Drawn, trace: &Trace, title: &str) -> Result<(), WriteError> {
    let t = &trace.time;
    out.put(
        "momentum",
        Figure::single(
            format!("{title}: centroidal momentum"),
            TIME,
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
    out.put(
        "com",
        over_time(format!("{title}: CoM drift (measured)"), "[mm]", com),
    )
}

/// The nearest pair of links, measured and in the controller's model.
fn self_distance_figure(out: &mut Drawn, trace: &Trace, title: &str) -> Result<(), WriteError> {
    out.put(
        "self_distance",
        Figure::single(
            format!("{title}: nearest pair of links"),
            TIME,
            "distance [mm]",
            against(
                &trace.time,
                trace.measured_min_self_distance_mm.clone(),
                "controller model",
                trace.commanded_min_self_distance_mm.clone(),
            ),
            vec![HLine::new(0.0, "contact")],
            false,
        ),
    )
}

/// The reported joint against its limit ±`torso_limit`.
fn torso_yaw_figure(
    out: &mut Drawn,
    trace: &Trace,
    title: &str,
    reported: Option<&str>,
    torso_limit: f64,
) -> Result<(), WriteError> {
    let Some((name, (measured, commanded))) =
        reported.and_then(|name| Some((name, trace.joint(name)?)))
    else {
        return Ok(());
    };
    out.put(
        "torso_yaw",
        Figure::single(
            format!("{title}: {name}, the reported joint"),
            TIME,
            "[rad]",
            against(
                &trace.time,
                measured.to_vec(),
                "commanded",
                commanded.to_vec(),
            ),
            joint_limits(torso_limit),
            false,
        ),
    )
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
    let mut out = Drawn {
        dir,
        figures: Vec::new(),
    };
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
    out.put(
        "visual_error_all",
        Figure::single(
            "visual error of all stacks",
            TIME,
            "|s − s_d| [px]",
            lines(&|t| Some(t.visual_error_px.clone())),
            vec![HLine::new(2.0, "2 px (converged)")],
            true,
        ),
    )?;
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
    out.put(
        "base_yaw_all",
        over_time(
            "base yaw of all stacks: ground truth (as in the comparison strokes) and commanded (dotted)",
            "yaw [deg]",
            yaw,
        ),
    )?;
    if let Some(name) = reported {
        out.put(
            "torso_yaw_all",
            Figure::single(
                format!("{name} (the reported joint; COMAN's torso yaw), measured, of all stacks (Fig. 6)"),
                TIME,
                "[rad]",
                lines(&|t| t.joint(name).map(|(m, _)| m.to_vec())),
                joint_limits(torso_limit),
                false,
            ),
        )?;
    }
    out.put(
        "self_distance_all",
        Figure::single(
            "nearest pair of links of all stacks, in the physics (ground truth)",
            TIME,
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
    )?;
    Ok(out.figures)
}
