//! The rendered head camera shows exactly four green blobs, where the camera model projects the
//! pattern's 3D dots (checks the camera convention end to end), and `floatsim features` finds them.

mod common;

use floatsim::config::goal::camera_optical_pose;
use floatsim::mujoco::{ObjectId, OffscreenRenderer, RenderQuality, View};
use floatsim::report::image_io::{frame_rgb, write_png};
use floatsim::vision::features::{detect_blobs, extract_full_frame, FeatureSettings};
use floatsim::vision::pinhole::CameraModel;
use floatsim::vision::pinhole::IMAGE_SIZE;
use nalgebra::Point3;

#[test]
fn detected_centres_match_the_projection_of_the_dots_within_one_pixel() {
    let (model, robot) = common::cabin();
    let mut d = common::initial_state(&model, &robot);
    let (w, h) = IMAGE_SIZE;
    let mut renderer = OffscreenRenderer::new(model.clone(), w, h, RenderQuality::Fast).unwrap();
    let frame = renderer
        .render(&mut d, View::Camera(robot.camera), true)
        .unwrap();
    let image = frame_rgb(&frame);
    let blobs = detect_blobs(&image, &FeatureSettings::default()).unwrap();
    assert_eq!(
        blobs.len(),
        4,
        "exactly four green blobs in the initial view"
    );
    let found = extract_full_frame(&image, &FeatureSettings::default()).unwrap();

    let camera = CameraModel::from_fovy(model.camera_fovy_deg(robot.camera), w, h);
    let pose = camera_optical_pose(&d, robot.camera.index());
    let dots = robot.pattern_dots().unwrap();
    for site in dots {
        let p = &d.site_xpos()[3 * site.index()..];
        let (ip, z) = camera
            .project(&pose, &Point3::new(p[0], p[1], p[2]))
            .unwrap();
        let px = camera.to_pixel(ip);
        assert!(camera.contains(px), "dot inside the image");
        let nearest = found
            .iter()
            .map(|b| b.centre.distance(px))
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 1.0,
            "a detected centre lies within 1 px of the projection {px:?} (nearest {nearest} px)"
        );
        // The rendered depth at the dot is the projected depth (metric depth from the z-buffer).
        let (u, v) = (px.u.round() as usize, px.v.round() as usize);
        let depth = frame.depth_at(u, v);
        assert!((depth - z).abs() < 0.01, "depth {depth} m vs {z} m");
    }
    assert!(
        found.iter().all(|b| b.centre.u < 160.0),
        "the pattern starts off to the left side of the view"
    );
}

#[test]
fn features_command_prints_four_points_and_exit_codes_say_what_happened() {
    let (model, robot) = common::cabin();
    let mut d = common::initial_state(&model, &robot);
    let mut renderer =
        OffscreenRenderer::new(model.clone(), 640, 480, RenderQuality::Fast).unwrap();
    let frame = renderer
        .render(&mut d, View::Camera(robot.camera), false)
        .unwrap();
    let dir = common::tempdir();
    let good = dir.path().join("frame.png");
    write_png(&good, &frame_rgb(&frame)).unwrap();
    let o = common::floatsim(&["features", good.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["points"].as_array().unwrap().len(), 4);
    assert!(v["points"][0]["area_px"].as_f64().unwrap() > 50.0);

    let grey = dir.path().join("grey.png");
    write_png(
        &grey,
        &image::RgbImage::from_pixel(640, 480, image::Rgb([128, 128, 128])),
    )
    .unwrap();
    let o = common::floatsim(&["features", grey.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(3));
    assert!(
        common::stderr(&o).contains("features lost: found 0 green blobs"),
        "{}",
        common::stderr(&o)
    );

    let text = dir.path().join("not-an-image.png");
    std::fs::write(&text, "hello").unwrap();
    let o = common::floatsim(&["features", text.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("is not a PNG image"),
        "{}",
        common::stderr(&o)
    );
}
