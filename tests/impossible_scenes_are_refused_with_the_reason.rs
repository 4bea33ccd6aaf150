//! Class 8, impossible or degenerate scenes: what cannot work is refused with the reason (a
//! camera the robot cannot move, a field of view no pinhole camera has), what MuJoCo would get
//! wrong without a word is sized by floatsim (the renderer's geom buffer), and a dot cut by the
//! image border counts as lost rather than giving a biased feature: its visible part's
//! centroid lies 3–4 px towards the image centre, which the servo would then chase.

mod common;

use std::path::{Path, PathBuf};

use floatsim::vision::features::{
    extract_full_frame, FeatureExtractor, FeatureSettings, VisionError,
};

const CAMERA: &str = r#"<camera name="xtion" pos="0.071 0 0.591" quat="0.499999841 0.500398163 -0.499999841 -0.499601837" fovy="45"/>"#;

fn assert_refused(o: &std::process::Output, message: &str) {
    assert_eq!(common::stderr(o), message);
    assert_eq!(common::exit_code(o), 1);
}

fn edited(dir: &Path, edits: &[(&str, &str, &str)]) -> PathBuf {
    let main = common::scene_copy(dir);
    for (file, from, to) in edits {
        common::edit(&dir.join(file), from, to);
    }
    main
}

#[test]
fn a_camera_on_the_world_body_is_refused_for_a_run_and_fine_for_a_view() {
    let tmp = common::tempdir();
    let mjcf = edited(
        tmp.path(),
        &[
            ("coman.xml", CAMERA, ""),
            (
                "cabin.xml",
                "  <worldbody>\n",
                "  <worldbody>\n    <camera name=\"xtion\" pos=\"0 0 0.7\" xyaxes=\"0 -1 0 0 0 1\" fovy=\"45\"/>\n",
            ),
        ],
    );
    let o = common::floatsim(&["run", "--mjcf", mjcf.to_str().unwrap()]);
    assert_refused(
        &o,
        "floatsim: error: camera 'xtion' is on body 'world', which is not part of the robot (its base is 'Waist'): the robot cannot move it; attach it to a robot body\n",
    );
    let png = tmp.path().join("view.png");
    let o = common::floatsim(&[
        "render",
        "--mjcf",
        mjcf.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

#[test]
fn a_field_of_view_no_pinhole_camera_has_is_refused_for_runs_and_renders() {
    let tmp = common::tempdir();
    for fovy in ["0", "-5", "180", "200"] {
        let dir = tmp.path().join(format!("fovy{fovy}"));
        let mjcf = edited(
            &dir,
            &[("coman.xml", r#"fovy="45""#, &format!(r#"fovy="{fovy}""#))],
        );
        let message = format!(
            "floatsim: error: fovy of camera 'xtion' = {fovy}° is invalid; valid: 0° < fovy < 180° (a pinhole camera)\n"
        );
        let o = common::floatsim(&["run", "--mjcf", mjcf.to_str().unwrap()]);
        assert_refused(&o, &message);
        let png = dir.join("view.png");
        let o = common::floatsim(&[
            "render",
            "--mjcf",
            mjcf.to_str().unwrap(),
            "--out",
            png.to_str().unwrap(),
        ]);
        assert_refused(&o, &message);
        assert!(!png.exists());
    }
}

#[test]
fn a_model_over_mujocos_default_maxgeom_renders_whole() {
    // 2000 extra geoms: over MuJoCo's default scene buffer (1000), which would drop the
    // pattern, drawn last, from the image.
    let tmp = common::tempdir();
    let spheres: String = (0..2000)
        .map(|i| {
            format!(
                "    <geom type=\"sphere\" size=\"0.005\" pos=\"{:.3} 1.9 -1.4\" contype=\"0\" conaffinity=\"0\"/>\n",
                -1.9 + 0.001 * f64::from(i)
            )
        })
        .collect();
    let mjcf = edited(
        tmp.path(),
        &[(
            "cabin.xml",
            "  <worldbody>\n",
            &format!("  <worldbody>\n{spheres}"),
        )],
    );
    let png = tmp.path().join("view.png");
    let o = common::floatsim(&[
        "render",
        "--mjcf",
        mjcf.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let o = common::floatsim(&["features", png.to_str().unwrap()]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    assert_eq!(common::stdout(&o).lines().count(), 4);
}

/// Three whole dots and a fourth at (u, v), radius 8 px, in a 200 × 150 image.
fn three_and(u: f64, v: f64) -> image::RgbImage {
    common::green_dots(
        200,
        150,
        0,
        &[
            (100.0, 40.0, 8.0),
            (160.0, 75.0, 8.0),
            (100.0, 110.0, 8.0),
            (u, v, 8.0),
        ],
    )
}

#[test]
fn a_dot_cut_by_the_image_border_counts_as_lost() {
    let settings = FeatureSettings::default();
    // A quarter dot in the corner, half dots at each edge, a sliver: never a fourth feature
    // (a cut dot that passes the area and roundness filters is counted as cut, others are
    // filtered out as they always were).
    for (u, v) in [
        (0.0, 0.0),
        (0.0, 75.0),
        (199.0, 75.0),
        (50.0, 0.0),
        (50.0, 149.0),
        (-5.0, 75.0),
    ] {
        let cut = match extract_full_frame(&three_and(u, v), &settings) {
            Err(VisionError::FeaturesLost { found: 3, cut }) => cut,
            other => panic!("dot at ({u}, {v}): {other:?}"),
        };
        // Tracking sees it the same way.
        let mut tracker = FeatureExtractor::new(settings.clone()).unwrap();
        assert!(tracker.extract(&three_and(40.0, 75.0)).is_ok());
        assert_eq!(
            tracker.extract(&three_and(u, v)),
            Err(VisionError::FeaturesLost { found: 3, cut }),
            "dot at ({u}, {v})"
        );
    }
    // The quarter dot passes the filters: without the border rule it was a fourth feature.
    assert_eq!(
        extract_full_frame(&three_and(0.0, 0.0), &settings),
        Err(VisionError::FeaturesLost { found: 3, cut: 1 })
    );
    // The ring the centroid reads (3 px) just clear of the border: accepted, and unbiased.
    let clear = 8.0 + 3.0 + 1.0;
    let blobs = extract_full_frame(&three_and(clear, 75.0), &settings).unwrap();
    let nearest = blobs
        .iter()
        .min_by(|a, b| a.centre.u.total_cmp(&b.centre.u))
        .unwrap();
    assert!(
        (nearest.centre.u - clear).abs() < 0.1 && (nearest.centre.v - 75.0).abs() < 0.1,
        "{:?}",
        nearest.centre
    );

    let tmp = common::tempdir();
    let png = tmp.path().join("corner.png");
    three_and(0.0, 0.0).save(&png).unwrap();
    let o = common::floatsim(&["features", png.to_str().unwrap()]);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: features lost: found 3 green blobs and 1 cut by the image border (a cut dot's centre is biased) in '{}', need exactly 4\n",
            png.display()
        )
    );
    assert_eq!(common::exit_code(&o), 3);
}
