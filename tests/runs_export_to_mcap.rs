//! `floatsim export` writes an MCAP file that reads back: every topic under Foxglove's schema
//! names, one time-series message per logged row, body poses equal to the logged base pose, the
//! camera frames equal to the run's own (the last one to `camera_end_raw.png`, pixel for pixel),
//! the features where the log has them; and an existing file is never replaced.

mod common;

use std::collections::BTreeMap;

#[test]
fn an_exported_run_reads_back_as_logged() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&["run", "--duration", "1", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let mcap_path = tmp.path().join("run.mcap");
    let o = common::floatsim(&[
        "export",
        out.to_str().unwrap(),
        "--out",
        mcap_path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));

    let bytes = std::fs::read(&mcap_path).unwrap();
    let mut by_topic: BTreeMap<String, Vec<(u64, serde_json::Value, String)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap().name.clone();
        assert_eq!(m.channel.message_encoding, "json");
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        by_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, v, schema));
    }
    let schema_of = |t: &str| by_topic[t][0].2.clone();
    assert_eq!(schema_of("/tf"), "foxglove.FrameTransforms");
    assert_eq!(schema_of("/camera/image"), "foxglove.CompressedImage");
    assert_eq!(
        schema_of("/camera/calibration"),
        "foxglove.CameraCalibration"
    );
    assert_eq!(schema_of("/camera/features"), "foxglove.ImageAnnotations");
    assert_eq!(schema_of("/robot/shapes"), "foxglove.SceneUpdate");

    // The CSV, row by row, against the file's messages.
    let mut csv = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<csv::StringRecord> = csv.records().map(|r| r.unwrap()).collect();
    let series = &by_topic["/floatsim/timeseries"];
    assert_eq!(series.len(), rows.len());
    let tf = &by_topic["/tf"];
    assert_eq!(tf.len(), rows.len());
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (i, row) in rows.iter().enumerate() {
        let t: f64 = row[0].parse().unwrap();
        assert_eq!(series[i].0, (t * 1e9).round() as u64);
        assert_eq!(series[i].1["time_s"].as_f64().unwrap(), t);
        let waist = tf[i].1["transforms"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["child_frame_id"] == "Waist")
            .unwrap();
        for (axis, c) in [
            ("x", "measured_base_x_m"),
            ("y", "measured_base_y_m"),
            ("z", "measured_base_z_m"),
        ] {
            let logged: f64 = row[col(c)].parse().unwrap();
            let got = waist["translation"][axis].as_f64().unwrap();
            assert!(
                (got - logged).abs() < 1e-12,
                "row {i} {axis}: {got} vs {logged}"
            );
        }
    }

    // Frames: one per camera period (10 Hz here: every row), the last as the run saw it.
    let images = &by_topic["/camera/image"];
    assert_eq!(images.len(), rows.len());
    use base64::Engine as _;
    let png = base64::engine::general_purpose::STANDARD
        .decode(images.last().unwrap().1["data"].as_str().unwrap())
        .unwrap();
    let exported = image::load_from_memory(&png).unwrap().to_rgb8();
    let saved = image::open(out.join("camera_end_raw.png"))
        .unwrap()
        .to_rgb8();
    assert!(
        exported == saved,
        "the last exported frame differs from camera_end_raw.png"
    );
    let calibration = &by_topic["/camera/calibration"][0].1;
    assert_eq!(calibration["width"], 640);
    assert!((calibration["K"][0].as_f64().unwrap() - 579.41).abs() < 0.01);

    // Features: detected and desired, at the logged pixels (Foxglove's pixel centres at +0.5).
    let features = &by_topic["/camera/features"];
    let last = rows.last().unwrap();
    let points = features.last().unwrap().1["points"]
        .as_array()
        .unwrap()
        .clone();
    assert_eq!(points.len(), 2, "detected and desired");
    let u0: f64 = last[col("feature0_u_px")].parse().unwrap();
    assert!((points[0]["points"][0]["x"].as_f64().unwrap() - (u0 + 0.5)).abs() < 1e-12);

    // Never replaces a file.
    let before = std::fs::read(&mcap_path).unwrap();
    let o = common::floatsim(&[
        "export",
        out.to_str().unwrap(),
        "--out",
        mcap_path.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        common::stderr(&o).contains("never overwrites"),
        "{}",
        common::stderr(&o)
    );
    assert_eq!(std::fs::read(&mcap_path).unwrap(), before);
}
