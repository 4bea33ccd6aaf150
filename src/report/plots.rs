//! Plots (PNG, plotters): the paper's figures and the ground-truth comparisons of a run.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::report::atomic::write_atomic_with;
use crate::report::trace::Trace;

/// One line of a plot.
pub struct Series<'a> {
    /// Legend label.
    pub label: String,
    /// x values.
    pub x: &'a [f64],
    /// y values.
    pub y: Vec<f64>,
    /// Colour.
    pub color: RGBColor,
    /// Dashed (for commanded values) or solid.
    pub dashed: bool,
}

/// A figure: title, axis labels, lines, horizontal reference lines (value, label).
pub struct Figure<'a> {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series<'a>>,
    /// Horizontal reference lines.
    pub hlines: Vec<(f64, String)>,
    /// Log scale on y.
    pub log_y: bool,
}

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The font is embedded (dejavu crate): plots need no system fonts.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// A palette that stays readable with many lines.
pub fn palette(i: usize) -> RGBColor {
    const C: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    C[i % C.len()]
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    lo.is_finite().then_some((lo, hi))
}

/// Draws a figure to a PNG file (atomically), 900 × 450 px.
pub fn draw(path: &Path, fig: &Figure) -> Result<(), crate::report::atomic::WriteError> {
    register_font();
    let (w, h) = (900u32, 450u32);
    let mut pixels = vec![255u8; (w * h * 3) as usize];
    render(&mut pixels, w, h, fig).map_err(|e| crate::report::atomic::WriteError {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    let img = image::RgbImage::from_raw(w, h, pixels).expect("buffer is w·h·3");
    write_atomic_with(path, |buf| {
        image::DynamicImage::ImageRgb8(img)
            .write_to(&mut std::io::Cursor::new(buf), image::ImageFormat::Png)
            .map_err(std::io::Error::other)
    })
}

fn render(pixels: &mut [u8], w: u32, h: u32, fig: &Figure) -> Result<(), String> {
    let root = BitMapBackend::with_buffer(pixels, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let xr =
        finite_range(fig.series.iter().flat_map(|s| s.x.iter().copied())).unwrap_or((0.0, 1.0));
    let mut yr = finite_range(
        fig.series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .chain(fig.hlines.iter().map(|l| l.0)),
    )
    .unwrap_or((0.0, 1.0));
    if fig.log_y {
        let lo = fig
            .series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .filter(|v| *v > 0.0 && v.is_finite())
            .fold(f64::INFINITY, f64::min);
        yr = (
            if lo.is_finite() { lo / 2.0 } else { 1e-12 },
            (yr.1 * 2.0).max(1e-11),
        );
    } else {
        let pad = ((yr.1 - yr.0) * 0.08).max(1e-9);
        yr = (yr.0 - pad, yr.1 + pad);
    }
    let xr = if xr.1 > xr.0 { xr } else { (xr.0, xr.0 + 1.0) };
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(&fig.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70);
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(fig.x_label)
                .y_desc(fig.y_label.as_str())
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| e.to_string())?;
            for (value, label) in &fig.hlines {
                let line = chart
                    .draw_series(LineSeries::new(
                        vec![(xr.0, *value), (xr.1, *value)],
                        BLACK.mix(0.5).stroke_width(1),
                    ))
                    .map_err(|e| e.to_string())?;
                // An unlabelled line (e.g. the second of a ±limit pair) stays out of the legend.
                if !label.is_empty() {
                    line.label(label.as_str()).legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.5))
                    });
                }
            }
            for s in &fig.series {
                let color = s.color;
                let points: Vec<(f64, f64)> = s
                    .x
                    .iter()
                    .zip(&s.y)
                    .filter(|(x, y)| x.is_finite() && y.is_finite() && (!fig.log_y || **y > 0.0))
                    .map(|(x, y)| (*x, *y))
                    .collect();
                let style = color.stroke_width(if s.dashed { 1 } else { 2 });
                if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(points, 6, 4, style))
                        .map_err(|e| e.to_string())?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
                } else {
                    chart
                        .draw_series(LineSeries::new(points, style))
                        .map_err(|e| e.to_string())?
                        .label(s.label.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                        });
                }
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .label_font(("sans-serif", 12))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| e.to_string())?;
        }};
    }
    if fig.log_y {
        finish!(builder
            .build_cartesian_2d(xr.0..xr.1, (yr.0..yr.1).log_scale())
            .map_err(|e| e.to_string())?);
    } else {
        finish!(builder
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(|e| e.to_string())?);
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// The figures of one run, from its trace; returns the file names written in `dir`.
pub fn run_figures(
    dir: &Path,
    trace: &Trace,
    title: &str,
    torso_limit: f64,
) -> Result<Vec<String>, crate::report::atomic::WriteError> {
    let t = &trace.time;
    let mut written = Vec::new();
    let mut put = |name: &str, fig: Figure| -> Result<(), crate::report::atomic::WriteError> {
        draw(&dir.join(name), &fig)?;
        written.push(name.to_string());
        Ok(())
    };

    // Fig. 4a/5a bottom: the joints that move.
    let mut moving: Vec<Series> = Vec::new();
    for (name, y) in trace.hinges.iter().zip(&trace.measured_joints) {
        if let Some((lo, hi)) = finite_range(y.iter().copied()) {
            if hi - lo > 0.05 {
                let color = palette(moving.len());
                moving.push(Series {
                    label: name.clone(),
                    x: t,
                    y: y.clone(),
                    color,
                    dashed: false,
                });
            }
        }
    }
    put(
        "joints.png",
        Figure {
            title: format!("{title}: joints that move (measured)"),
            x_label: "time [s]",
            y_label: "[rad]".into(),
            series: moving,
            hlines: vec![],
            log_y: false,
        },
    )?;

    // Fig. 4a/5a top: commanded vs ground-truth base orientation and position.
    put(
        "base_yaw.png",
        Figure {
            title: format!("{title}: base yaw, commanded vs ground truth"),
            x_label: "time [s]",
            y_label: "yaw [deg]".into(),
            series: vec![
                Series {
                    label: "commanded".into(),
                    x: t,
                    y: trace.commanded_base_yaw_deg.clone(),
                    color: palette(1),
                    dashed: true,
                },
                Series {
                    label: "measured (MuJoCo)".into(),
                    x: t,
                    y: trace.measured_base_yaw_deg.clone(),
                    color: palette(0),
                    dashed: false,
                },
            ],
            hlines: vec![],
            log_y: false,
        },
    )?;
    let mut pos = Vec::new();
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        pos.push(Series {
            label: format!("{axis} commanded"),
            x: t,
            y: trace.commanded_base_position[i].clone(),
            color: palette(i),
            dashed: true,
        });
        pos.push(Series {
            label: format!("{axis} measured"),
            x: t,
            y: trace.measured_base_position[i].clone(),
            color: palette(i),
            dashed: false,
        });
    }
    put(
        "base_position.png",
        Figure {
            title: format!("{title}: base position, commanded vs ground truth"),
            x_label: "time [s]",
            y_label: "[m]".into(),
            series: pos,
            hlines: vec![],
            log_y: false,
        },
    )?;

    // Fig. 4b/5b: the visual error.
    put(
        "visual_error.png",
        Figure {
            title: format!("{title}: visual error (mean per point)"),
            x_label: "time [s]",
            y_label: "[px]".into(),
            series: vec![Series {
                label: "|s − s_d|".into(),
                x: t,
                y: trace.visual_error_px.clone(),
                color: palette(0),
                dashed: false,
            }],
            hlines: vec![(2.0, "2 px".into())],
            log_y: false,
        },
    )?;

    // Fig. 5c: ‖CM‖ and CoM.
    put(
        "momentum.png",
        Figure {
            title: format!("{title}: centroidal momentum"),
            x_label: "time [s]",
            y_label: "norm (log)".into(),
            series: vec![
                Series {
                    label: "‖p‖ measured [kg·m/s]".into(),
                    x: t,
                    y: trace.measured_linear_momentum.clone(),
                    color: palette(0),
                    dashed: false,
                },
                Series {
                    label: "‖L‖ measured [kg·m²/s]".into(),
                    x: t,
                    y: trace.measured_angular_momentum.clone(),
                    color: palette(1),
                    dashed: false,
                },
                Series {
                    label: "‖A q̇*‖ commanded".into(),
                    x: t,
                    y: trace.commanded_momentum.clone(),
                    color: palette(2),
                    dashed: true,
                },
            ],
            hlines: vec![],
            log_y: true,
        },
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
                color: palette(i),
                dashed: false,
            }
        })
        .collect();
    put(
        "com.png",
        Figure {
            title: format!("{title}: CoM drift (measured)"),
            x_label: "time [s]",
            y_label: "[mm]".into(),
            series: com,
            hlines: vec![],
            log_y: false,
        },
    )?;

    put(
        "self_distance.png",
        Figure {
            title: format!("{title}: nearest pair of links"),
            x_label: "time [s]",
            y_label: "distance [mm]".into(),
            series: vec![
                Series {
                    label: "measured (MuJoCo)".into(),
                    x: t,
                    y: trace.measured_min_self_distance_mm.clone(),
                    color: palette(0),
                    dashed: false,
                },
                Series {
                    label: "controller model".into(),
                    x: t,
                    y: trace.commanded_min_self_distance_mm.clone(),
                    color: palette(1),
                    dashed: true,
                },
            ],
            hlines: vec![(0.0, "contact".into())],
            log_y: false,
        },
    )?;

    if let Some((measured, commanded)) = trace.joint(crate::robot::coman::TORSO_YAW) {
        put(
            "torso_yaw.png",
            Figure {
                title: format!("{title}: torso yaw (WaistYaw)"),
                x_label: "time [s]",
                y_label: "[rad]".into(),
                series: vec![
                    Series {
                        label: "measured".into(),
                        x: t,
                        y: measured.to_vec(),
                        color: palette(0),
                        dashed: false,
                    },
                    Series {
                        label: "commanded".into(),
                        x: t,
                        y: commanded.to_vec(),
                        color: palette(1),
                        dashed: true,
                    },
                ],
                hlines: vec![
                    (torso_limit, "limit".into()),
                    (-torso_limit, "−limit".into()),
                ],
                log_y: false,
            },
        )?;
    }
    Ok(written)
}
