//! Figures: which plots a run has (the paper's Fig. 4–6 and the ground-truth comparisons), and
//! the ones that put every stack of a reproduction on shared axes.

use std::path::Path;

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
    let t = &trace.time;
    let mut figures = Vec::new();
    let mut put = |stem: &str, fig: Figure| -> Result<(), WriteError> {
        figures.push(draw(dir, stem, &fig)?);
        Ok(())
    };
    if let Some(target) = attitude_target {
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
                    Series {
                        label: "measured (MuJoCo)".into(),
                        x: t,
                        y: error(&measured),
                        stroke: Stroke::measured(0),
                    },
                    Series {
                        label: "commanded".into(),
                        x: t,
                        y: error(&commanded),
                        stroke: Stroke::commanded(1),
                    },
                ],
                vec![HLine::new(2.0, "2°")],
                false,
            ),
        )?;
        // Roll, pitch, yaw (fixed axes x, y, z), a panel each.
        let angles = |qs: &[nalgebra::UnitQuaternion<f64>], k: usize| -> Vec<f64> {
            qs.iter()
                .map(|q| {
                    let (r, p, y) = q.euler_angles();
                    [r, p, y][k].to_degrees()
                })
                .collect()
        };
        let panels = ["roll", "pitch", "yaw"]
            .iter()
            .enumerate()
            .map(|(k, name)| Panel {
                title: Some(format!("{name} (about world {})", ["x", "y", "z"][k])),
                y_label: "[deg]".into(),
                series: vec![
                    Series {
                        label: "measured (MuJoCo)".into(),
                        x: t,
                        y: angles(&measured, k),
                        stroke: Stroke::measured(0),
                    },
                    Series {
                        label: "commanded".into(),
                        x: t,
                        y: angles(&commanded, k),
                        stroke: Stroke::commanded(1),
                    },
                ],
                hlines: vec![],
                log_y: false,
            })
            .collect();
        put(
            "base_attitude",
            Figure {
                title: format!("{title}: base attitude, commanded vs ground truth"),
                x_label: "time [s]".into(),
                panels,
            },
        )?;
    }

    // Fig. 4a/5a bottom: the joints, a panel per limb.
    let panels = groups
        .iter()
        .map(|g| Panel {
            title: Some(g.title.clone()),
            y_label: "[rad]".into(),
            series: g
                .hinges
                .iter()
                .enumerate()
                .map(|(k, &j)| Series {
                    label: trace.hinges[j].clone(),
                    x: t,
                    y: trace.measured_joints[j].clone(),
                    stroke: Stroke::nth(k),
                })
                .collect(),
            hlines: vec![],
            log_y: false,
        })
        .collect();
    put(
        "joints",
        Figure {
            title: format!("{title}: joint positions (measured), by limb"),
            x_label: "time [s]".into(),
            panels,
        },
    )?;

    // Fig. 4a/5a top: commanded vs ground-truth base orientation and position.
    put(
        "base_yaw",
        Figure::single(
            format!("{title}: base yaw, commanded vs ground truth"),
            "time [s]",
            "yaw [deg]",
            vec![
                Series {
                    label: "measured (MuJoCo)".into(),
                    x: t,
                    y: trace.measured_base_yaw_deg.clone(),
                    stroke: Stroke::measured(0),
                },
                Series {
                    label: "commanded".into(),
                    x: t,
                    y: trace.commanded_base_yaw_deg.clone(),
                    stroke: Stroke::commanded(1),
                },
            ],
            vec![],
            false,
        ),
    )?;
    let mut position = Vec::new();
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        position.push(Series {
            label: format!("{axis} measured"),
            x: t,
            y: trace.measured_base_position[i].clone(),
            stroke: Stroke::measured(i),
        });
        position.push(Series {
            label: format!("{axis} commanded"),
            x: t,
            y: trace.commanded_base_position[i].clone(),
            stroke: Stroke::commanded(i),
        });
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

    // Fig. 4b/5b: the visual error, on a log axis so that the last tenth of a pixel shows.
    put(
        "visual_error",
        Figure::single(
            format!("{title}: visual error (mean per point)"),
            "time [s]",
            "|s − s_d| [px]",
            vec![Series {
                label: "|s − s_d|".into(),
                x: t,
                y: trace.visual_error_px.clone(),
                stroke: Stroke::measured(0),
            }],
            vec![HLine::new(2.0, "2 px (converged)")],
            true,
        ),
    )?;

    // Fig. 5c: ‖CM‖ and CoM.
    put(
        "momentum",
        Figure::single(
            format!("{title}: centroidal momentum"),
            "time [s]",
            "norm",
            vec![
                Series {
                    label: "‖p‖ measured [kg·m/s]".into(),
                    x: t,
                    y: trace.measured_linear_momentum.clone(),
                    stroke: Stroke::measured(0),
                },
                Series {
                    label: "‖L‖ measured [kg·m²/s]".into(),
                    x: t,
                    y: trace.measured_angular_momentum.clone(),
                    stroke: Stroke::measured(1),
                },
                Series {
                    label: "‖A q̇*‖ commanded".into(),
                    x: t,
                    y: trace.commanded_momentum.clone(),
                    stroke: Stroke::commanded(2),
                },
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
            Series {
                label: format!("CoM {a} − initial"),
                x: t,
                y: column.iter().map(|v| (v - c0) * 1000.0).collect(),
                stroke: Stroke::nth(i),
            }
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

    put(
        "self_distance",
        Figure::single(
            format!("{title}: nearest pair of links"),
            "time [s]",
            "distance [mm]",
            vec![
                Series {
                    label: "measured (MuJoCo)".into(),
                    x: t,
                    y: trace.measured_min_self_distance_mm.clone(),
                    stroke: Stroke::measured(0),
                },
                Series {
                    label: "controller model".into(),
                    x: t,
                    y: trace.commanded_min_self_distance_mm.clone(),
                    stroke: Stroke::commanded(1),
                },
            ],
            vec![HLine::new(0.0, "contact")],
            false,
        ),
    )?;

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
                    Series {
                        label: "measured".into(),
                        x: t,
                        y: measured.to_vec(),
                        stroke: Stroke::measured(0),
                    },
                    Series {
                        label: "commanded".into(),
                        x: t,
                        y: commanded.to_vec(),
                        stroke: Stroke::commanded(1),
                    },
                ],
                vec![
                    HLine::new(torso_limit, format!("limit ±{torso_limit} rad")),
                    HLine::new(-torso_limit, ""),
                ],
                false,
            ),
        )?;
    }
    Ok(figures)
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
                Some(Series {
                    label: name.to_string(),
                    x: &t.time,
                    y: column(t)?,
                    stroke: comparison_stroke(i),
                })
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
        yaw.push(Series {
            label: format!("{name} measured"),
            x: &t.time,
            y: t.measured_base_yaw_deg.clone(),
            stroke: comparison_stroke(i),
        });
        yaw.push(Series {
            label: format!("{name} commanded"),
            x: &t.time,
            y: t.commanded_base_yaw_deg.clone(),
            stroke: Stroke {
                dash: Dash::Dotted,
                width: 2,
                ..Stroke::nth(i)
            },
        });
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
