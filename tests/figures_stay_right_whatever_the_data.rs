//! Figures stay right whatever the data: each figure type is drawn with a case that used to
//! break it (a yaw passing ±180°, a curve with jumps, data in every corner, two reference
//! lines, a long caption, a random sweep) and checked by its pixels: no series pixel outside
//! its panel's plot area, no legend over the plot area, and what each case is about.

mod common;

use std::path::Path;

use floatsim::report::plots::{self, FigureInfo, HLine, PanelLayout, Series, Stroke};
use floatsim::report::trace::Trace;
use image::RgbImage;

/// Set `KEEP_FIGURES=DIR` to keep the images for a look.
fn out_dir(tmp: &Path, case: &str) -> std::path::PathBuf {
    let dir = match std::env::var_os("KEEP_FIGURES") {
        Some(d) => Path::new(&d).join(case),
        None => tmp.join(case),
    };
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn inside(r: [i32; 4], x: i32, y: i32) -> bool {
    x >= r[0] && x < r[2] && y >= r[1] && y < r[3]
}

fn overlap(a: [i32; 4], b: [i32; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

/// The pixels of exactly these colours.
fn pixels_of(img: &RgbImage, colours: &[[u8; 3]]) -> Vec<(i32, i32)> {
    img.enumerate_pixels()
        .filter(|(_, _, p)| colours.contains(&p.0))
        .map(|(x, y, _)| (x as i32, y as i32))
        .collect()
}

fn rgb(s: Stroke) -> [u8; 3] {
    [s.color.0, s.color.1, s.color.2]
}

/// Every pixel in a series colour is in a plot area or in a legend beside one, and no legend
/// overlaps a plot area.
fn assert_contained(dir: &Path, info: &FigureInfo, colours: &[[u8; 3]]) -> RgbImage {
    let img = image::open(dir.join(&info.png)).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), info.size);
    let panels: &[PanelLayout] = &info.panels;
    for p in panels {
        if let Some(key) = p.key {
            for q in panels {
                assert!(
                    !overlap(key, q.plot),
                    "{}: a legend {key:?} over the plot area {:?}",
                    info.png,
                    q.plot
                );
            }
        }
    }
    let outside: Vec<(i32, i32)> = pixels_of(&img, colours)
        .into_iter()
        .filter(|&(x, y)| {
            !panels
                .iter()
                .any(|p| inside(p.plot, x, y) || p.key.is_some_and(|k| inside(k, x, y)))
        })
        .collect();
    assert!(
        outside.is_empty(),
        "{}: {} series pixels outside every plot area, e.g. {:?}",
        info.png,
        outside.len(),
        &outside[..outside.len().min(5)]
    );
    let svg = std::fs::read_to_string(dir.join(&info.svg)).unwrap();
    assert_eq!(
        svg.matches("<clipPath").count(),
        panels.len(),
        "{}: one clip per panel in the SVG",
        info.svg
    );
    img
}

/// A trace of `n` samples at 1 s whose base turns about z by `yaw(i)` [deg] with a little roll
/// and pitch, commanded and measured alike.
fn turning_trace(n: usize, yaw: impl Fn(usize) -> f64) -> Trace {
    let mut t = Trace::new(vec!["J1".into(), "J2".into()]);
    for i in 0..n {
        let q = nalgebra::UnitQuaternion::from_euler_angles(
            0.05 * (i as f64 * 0.3).sin(),
            0.03,
            yaw(i).to_radians(),
        );
        let wxyz = [q.w, q.i, q.j, q.k];
        t.time.push(i as f64);
        for k in 0..4 {
            t.measured_base_quat[k].push(wxyz[k]);
            t.commanded_base_quat[k].push(wxyz[k]);
        }
        let wrapped = (yaw(i) + 180.0).rem_euclid(360.0) - 180.0;
        t.measured_base_yaw_deg.push(wrapped);
        t.commanded_base_yaw_deg.push(wrapped);
        for a in 0..3 {
            t.measured_base_position[a].push(0.0);
            t.commanded_base_position[a].push(0.0);
            t.measured_com[a].push(0.0);
        }
        t.measured_linear_momentum.push(1e-9);
        t.measured_angular_momentum.push(1e-9);
        t.commanded_momentum.push(1e-15);
        t.visual_error_px.push(if i % 17 == 5 {
            f64::NAN
        } else {
            100.0 / (1.0 + i as f64)
        });
        t.measured_min_self_distance_mm.push(20.0 + (i % 9) as f64);
        t.commanded_min_self_distance_mm.push(20.0 + (i % 9) as f64);
        for j in 0..2 {
            t.measured_joints[j].push(0.4 * (i as f64 * 0.2 + j as f64).sin());
            t.commanded_joints[j].push(0.4 * (i as f64 * 0.2 + j as f64).sin());
        }
    }
    t
}

/// The data colours that text never has (text is black, anti-aliased through greys).
fn data_colours() -> Vec<[u8; 3]> {
    (0..6).map(|i| rgb(Stroke::nth(i))).collect()
}

#[test]
fn a_yaw_through_180_degrees_is_one_continuous_curve_inside_its_panel() {
    let tmp = common::tempdir();
    let dir = out_dir(tmp.path(), "yaw");
    // 0 → 200° and back a little around 180°, the reorientation's course.
    let trace = turning_trace(300, |i| {
        let i = i as f64;
        (i * 0.8).min(185.0) + 6.0 * (i * 0.5).sin()
    });
    let groups = [floatsim::report::figures::JointGroup::new(
        "pelvis",
        &trace.hinges,
        vec![0, 1],
    )];
    let target = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::PI);
    let figures = floatsim::report::figures::run_figures(
        &dir,
        &trace,
        "turn",
        Some("J1"),
        0.5,
        &groups,
        Some(target),
    )
    .unwrap();
    for f in &figures {
        let mut colours = data_colours();
        colours.extend((0..4).map(|i| rgb(Stroke::reference(i))));
        assert_contained(&dir, f, &colours);
    }
    let attitude = figures
        .iter()
        .find(|f| f.png == "base_attitude.png")
        .expect("base_attitude");
    let img = image::open(dir.join(&attitude.png)).unwrap().to_rgb8();
    let yaw = &attitude.panels[2].plot;
    // A wrap would draw a vertical line across the panel: no column of the measured curve
    // spans more than a tenth of the panel's height.
    let blue = rgb(Stroke::measured(0));
    let height = yaw[3] - yaw[1];
    for x in yaw[0]..yaw[2] {
        let rows: Vec<i32> = (yaw[1]..yaw[3])
            .filter(|&y| img.get_pixel(x as u32, y as u32).0 == blue)
            .collect();
        if let (Some(lo), Some(hi)) = (rows.first(), rows.last()) {
            assert!(
                hi - lo < height / 10,
                "column {x}: the yaw curve spans rows {lo}..{hi} of {height}: a jump"
            );
        }
    }
    let labels = &attitude
        .axes
        .iter()
        .find(|a| a.panel == 2 && a.axis == "y")
        .unwrap()
        .labels;
    let values: Vec<f64> = labels
        .iter()
        .map(|l| l.replace('−', "-").parse::<f64>().unwrap())
        .collect();
    assert!(
        values.iter().cloned().fold(f64::MIN, f64::max) >= 180.0
            && values.iter().cloned().fold(f64::MAX, f64::min) > -60.0,
        "the yaw axis runs from about 0 to past 180°: {labels:?}"
    );
    let from_start = figures
        .iter()
        .find(|f| f.png == "attitude_from_start.png")
        .expect("the rotation from the start, as axis and angle");
    let angle = from_start
        .axes
        .iter()
        .find(|a| a.panel == 0 && a.axis == "y")
        .unwrap();
    assert!(
        angle.labels.iter().any(|l| l == "150" || l == "200"),
        "the angle from the start reaches about 180°: {:?}",
        angle.labels
    );
}

#[test]
fn a_curve_with_jumps_stays_inside_its_panel() {
    let tmp = common::tempdir();
    let dir = out_dir(tmp.path(), "jump");
    let x: Vec<f64> = (0..400).map(|i| i as f64 * 0.05).collect();
    // Near reversals (up by 1000, down one sample later): where thick lines used to spike.
    let jumpy: Vec<f64> = (0..400)
        .map(|i| match i % 40 {
            10 => 1000.0,
            11 => 990.0,
            12 => -1000.0,
            _ => (i as f64 * 0.3).sin() * 50.0,
        })
        .collect();
    let fig = plots::Figure::new(
        "a curve with jumps",
        "time [s]",
        vec![
            plots::Panel {
                title: Some("above".into()),
                y_label: "[1]".into(),
                series: vec![Series::line(
                    "calm",
                    &x,
                    x.iter().map(|v| v.cos()).collect(),
                    Stroke::nth(2),
                )],
                hlines: vec![],
                log_y: false,
            },
            plots::Panel {
                title: Some("jumps".into()),
                y_label: "[deg]".into(),
                series: vec![
                    Series::line("measured", &x, jumpy.clone(), Stroke::measured(0)),
                    Series::line(
                        "commanded",
                        &x,
                        jumpy.iter().map(|v| v * 0.98).collect(),
                        Stroke::commanded(1),
                    ),
                ],
                hlines: vec![],
                log_y: false,
            },
        ],
    );
    let info = plots::draw(&dir, "jump", &fig).unwrap();
    let img = assert_contained(&dir, &info, &data_colours());
    // The jumping colours stay in their own panel, not only in some plot area.
    let own = |c: [u8; 3], panel: usize| {
        pixels_of(&img, &[c]).into_iter().all(|(x, y)| {
            inside(info.panels[panel].plot, x, y)
                || info.panels[panel].key.is_some_and(|k| inside(k, x, y))
        })
    };
    assert!(
        own(rgb(Stroke::measured(0)), 1),
        "the measured jumps leave their panel"
    );
    assert!(
        own(rgb(Stroke::commanded(1)), 1),
        "the commanded jumps leave their panel"
    );
}

#[test]
fn data_in_every_corner_stay_visible_and_the_legend_is_beside_them() {
    let tmp = common::tempdir();
    let dir = out_dir(tmp.path(), "corners");
    let x: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
    let rising: Vec<f64> = x.clone();
    let falling: Vec<f64> = x.iter().map(|v| 1.0 - v).collect();
    let edges: Vec<f64> = x.iter().map(|v| if *v < 0.5 { 0.0 } else { 1.0 }).collect();
    let fig = plots::Figure::single(
        "data in every corner, with a long legend",
        "x",
        "y",
        vec![
            Series::line(
                "rising from the lower left to the upper right",
                &x,
                rising,
                Stroke::nth(0),
            ),
            Series::line("falling", &x, falling, Stroke::nth(1)),
            Series::line("edges", &x, edges, Stroke::nth(2)),
        ],
        vec![],
        false,
    );
    let info = plots::draw(&dir, "corners", &fig).unwrap();
    let img = assert_contained(&dir, &info, &data_colours());
    let p = info.panels[0].plot;
    let key = info.panels[0].key.expect("a legend");
    assert!(
        key[0] >= p[2],
        "the legend {key:?} is right of the plot area {p:?}"
    );
    let s = 40;
    for (name, (x0, y0)) in [
        ("upper left", (p[0], p[1])),
        ("upper right", (p[2] - s, p[1])),
        ("lower left", (p[0], p[3] - s)),
        ("lower right", (p[2] - s, p[3] - s)),
    ] {
        let seen = pixels_of(&img, &data_colours())
            .into_iter()
            .filter(|&(x, y)| inside([x0, y0, x0 + s, y0 + s], x, y))
            .count();
        assert!(
            seen > 20,
            "the data in the {name} corner show: {seen} pixels"
        );
    }
}

#[test]
fn two_reference_lines_differ_and_are_labelled_at_their_line() {
    let tmp = common::tempdir();
    let dir = out_dir(tmp.path(), "references");
    let x: Vec<f64> = (0..200).map(|i| i as f64 * 0.1).collect();
    let y: Vec<f64> = x.iter().map(|v| 10.0 + 15.0 * (v * 0.5).sin()).collect();
    let fig = plots::Figure::single(
        "nearest pair of links",
        "time [s]",
        "distance [mm]",
        vec![Series::line("S_VS-P-CMC", &x, y, Stroke::nth(0))],
        vec![
            HLine::new(20.0, "SCA safety distance 20 mm"),
            HLine::new(0.0, "contact"),
        ],
        false,
    );
    let info = plots::draw(&dir, "references", &fig).unwrap();
    let refs = &info.panels[0].references;
    assert_eq!(refs.len(), 2, "{refs:?}");
    let (a, b) = (&refs[0], &refs[1]);
    assert!(
        a.color != b.color && a.dash != b.dash,
        "{a:?} and {b:?} look alike"
    );
    let data = data_colours();
    for r in refs {
        assert!(
            !data.contains(&r.color),
            "{} is drawn in a data colour",
            r.label
        );
    }
    let img = assert_contained(&dir, &info, &[rgb(Stroke::nth(0)), a.color, b.color]);
    let p = info.panels[0].plot;
    let key = info.panels[0].key.unwrap();
    for r in refs {
        let on_line = (p[0]..p[2])
            .filter(|&x| img.get_pixel(x as u32, r.row as u32).0 == r.color)
            .count();
        assert!(
            on_line > 100,
            "{} is drawn across the plot: {on_line} px",
            r.label
        );
        // Its label sits at its row, beside the plot area.
        let beside = (key[0]..key[2])
            .filter(|&x| img.get_pixel(x as u32, r.row as u32).0 == r.color)
            .count();
        assert!(
            beside > 10,
            "{} has its swatch at its row beside the plot: {beside} px",
            r.label
        );
        let text = (key[0]..key[2])
            .flat_map(|x| (r.row - 10..r.row + 10).map(move |y| (x, y)))
            .filter(|&(x, y)| {
                img.get_pixel(x as u32, y as u32).0[0] < 90
                    && img.get_pixel(x as u32, y as u32).0 != r.color
            })
            .count();
        assert!(
            text > 30,
            "{}: its label is written at its row ({text} dark px)",
            r.label
        );
    }
}

#[test]
fn a_long_caption_wraps_inside_its_image() {
    let img = RgbImage::from_pixel(640, 480, image::Rgb([90, 120, 150]));
    let text = "t = 150.00 s · external view 3 · azimuth 135°, elevation −20°, distance 2.5 m · \
                shadows on · the robot's cabin, the pattern and the floor as seen from behind";
    let out = floatsim::report::caption::captioned(&img, text);
    assert_eq!(out.width(), 640);
    assert!(
        out.height() >= 480 + 2 * 21,
        "two lines or more: {}",
        out.height()
    );
    let dark = |x0: u32, x1: u32, y0: u32, y1: u32| {
        (x0..x1)
            .flat_map(|x| (y0..y1).map(move |y| (x, y)))
            .filter(|&(x, y)| out.get_pixel(x, y).0[0] < 128)
            .count()
    };
    assert_eq!(
        dark(634, 640, 480, out.height()),
        0,
        "text reaches the right edge: cut"
    );
    assert!(
        dark(0, 640, 480 + 21, out.height()) > 50,
        "the second line is written"
    );
}

#[test]
fn a_random_sweep_draws_each_run_as_a_dot_inside_the_plot() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("random.toml");
    std::fs::write(
        &spec,
        "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.2\nimages = false\n\
         [axes]\nyaw_target = { from = 0.2, to = 0.8 }\ncamera_noise_sigma = { from = 0.0, to = 4.0 }\n\
         [sampling]\nmode = \"random\"\nsamples = 4\nseed = 7\n",
    )
    .unwrap();
    let out = out_dir(tmp.path(), "sweep");
    let out = out.join("s");
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let figures: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("figures.json")).unwrap()).unwrap();
    assert!(!figures.is_empty());
    let html = std::fs::read_to_string(out.join("sweep.html")).unwrap();
    assert!(
        html.contains("final visual error [px] against yaw_target: each dot one run (n = 4 runs); camera_noise_sigma drawn at random too"),
        "{html}"
    );
    assert!(
        html.contains("converged (&lt; 2 px) at [s] against yaw_target: each dot one run (n = 0 runs); camera_noise_sigma drawn at random too; not converged in 4 of 4 runs (left out)"),
        "{html}"
    );
    let dot = rgb(Stroke::nth(0));
    for f in &figures {
        let panel = &f["panels"][0];
        let rect = |v: &serde_json::Value| -> [i32; 4] {
            let a: Vec<i32> = v
                .as_array()
                .unwrap()
                .iter()
                .map(|n| n.as_i64().unwrap() as i32)
                .collect();
            [a[0], a[1], a[2], a[3]]
        };
        let plot = rect(&panel["plot"]);
        let key = rect(&panel["key"]);
        assert!(!overlap(plot, key));
        let img = image::open(out.join(f["png"].as_str().unwrap()))
            .unwrap()
            .to_rgb8();
        let pixels = pixels_of(&img, &[dot]);
        assert!(pixels
            .iter()
            .all(|&(x, y)| inside(plot, x, y) || inside(key, x, y)));
        if f["title"].as_str().unwrap().contains("n = 4 runs") {
            // Four dots and no line: the dots' pixels are few (4 discs of radius 6 and the
            // legend's), where a line across the plot would be hundreds.
            let in_plot = pixels.iter().filter(|&&(x, y)| inside(plot, x, y)).count();
            assert!((100..=600).contains(&in_plot), "{}: {in_plot} px", f["png"]);
        }
    }
}

/// A figure's files do not depend on what its thread drew before: a two-panel figure drawn after
/// a taller one and after a smaller one (whose canvases the thread keeps) is the same bytes as
/// in a fresh thread.
#[test]
fn a_figure_is_the_same_bytes_whatever_its_thread_drew_before() {
    let tmp = common::tempdir();
    let x: Vec<f64> = (0..300).map(|i| i as f64 * 0.1).collect();
    let panel = |title: &str, scale: f64| plots::Panel {
        title: Some(title.into()),
        y_label: "[1]".into(),
        series: vec![Series::line(
            title,
            &x,
            // Spikes far out of the panel's range: their strokes run over the other panels.
            x.iter()
                .enumerate()
                .map(|(i, v)| if i % 50 == 7 { 1e4 } else { (v * scale).sin() })
                .collect(),
            Stroke::nth(0),
        )],
        hlines: vec![],
        log_y: false,
    };
    let two = plots::Figure::new("two", "t [s]", vec![panel("a", 1.0), panel("b", 2.0)]);
    let four = plots::Figure::new(
        "four",
        "t [s]",
        (0..4).map(|k| panel("c", 0.5 + k as f64)).collect(),
    );
    let one = plots::Figure::new("one", "t [s]", vec![panel("d", 3.0)]);
    let bytes = |dir: &Path, stem: &str| std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
    let fresh = tmp.path().join("fresh");
    std::fs::create_dir_all(&fresh).unwrap();
    std::thread::scope(|s| {
        s.spawn(|| plots::draw(&fresh, "two", &two).unwrap());
    });
    let after = tmp.path().join("after");
    std::fs::create_dir_all(&after).unwrap();
    std::thread::scope(|s| {
        s.spawn(|| {
            plots::draw(&after, "four", &four).unwrap();
            plots::draw(&after, "two_after_four", &two).unwrap();
            plots::draw(&after, "one", &one).unwrap();
            plots::draw(&after, "two_after_one", &two).unwrap();
        });
    });
    let want = bytes(&fresh, "two");
    assert_eq!(
        bytes(&after, "two_after_four"),
        want,
        "after a taller figure"
    );
    assert_eq!(
        bytes(&after, "two_after_one"),
        want,
        "after a smaller figure"
    );
}
