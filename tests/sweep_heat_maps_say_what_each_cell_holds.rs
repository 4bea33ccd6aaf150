//! A grid over two axes gets a heat map per plotted figure, drawn by the report's plotting code:
//! its title says what it measures (the figure, the mean across what, n per cell, which runs and
//! which model), its axes name the levels, a colour scale gives the values, every cell with a
//! value is filled, and the sweep's page shows it with its caption.

mod common;

#[test]
fn a_two_axis_grid_has_heat_maps_that_name_their_cells_runs_model_and_scale() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("grid.toml");
    std::fs::write(
        &spec,
        "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.2\nimages = false\n\
         [axes]\nyaw_target = [0.6, 0.8]\ncamera_noise_sigma = [0.0, 2.0]\n",
    )
    .unwrap();
    let out = tmp.path().join("s");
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
    let heat = figures
        .iter()
        .find(|f| f["png"] == "sweep_0_heat.png")
        .unwrap_or_else(|| panic!("the heat map is in figures.json: {figures:#?}"));
    let title = "final visual error [px] over camera_noise_sigma × yaw_target: mean across runs \
                 (n = 1 per cell); from all 4 runs, model: the built-in COMAN";
    assert_eq!(heat["title"], title);
    let axis = |name: &str| -> (String, Vec<String>) {
        let a = heat["axes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["axis"] == name)
            .unwrap_or_else(|| panic!("a {name} axis: {heat:#}"));
        let labels = a["labels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l.as_str().unwrap().to_string())
            .collect();
        (a["title"].as_str().unwrap().to_string(), labels)
    };
    // The axes in the plan's order (alphabetical).
    assert_eq!(
        axis("x"),
        (
            "camera_noise_sigma".to_string(),
            vec!["0.0".into(), "2.0".into()]
        )
    );
    assert_eq!(
        axis("y"),
        ("yaw_target".to_string(), vec!["0.6".into(), "0.8".into()])
    );
    let (scale, ticks) = axis("colour");
    assert!(
        scale.starts_with("mean final visual error [px]"),
        "the colour scale says what it shows: {scale}"
    );
    assert!(ticks.len() >= 2, "the colour scale has values: {ticks:?}");

    // Each of the 2 × 2 cells is filled (sampled off its centre, where its value is written).
    let img = image::open(out.join("sweep_0_heat.png")).unwrap().to_rgb8();
    let plot: Vec<i64> = heat["panels"][0]["plot"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect();
    let (w, h) = ((plot[2] - plot[0]) as f64, (plot[3] - plot[1]) as f64);
    for i in 0..2 {
        for j in 0..2 {
            let x = plot[0] as f64 + (i as f64 + 0.2) * w / 2.0;
            let y = plot[3] as f64 - (j as f64 + 0.2) * h / 2.0;
            let p = img.get_pixel(x as u32, y as u32);
            assert!(
                p.0.iter().any(|c| *c < 230),
                "cell ({i}, {j}) is filled, not white: {p:?} at ({x}, {y})"
            );
        }
    }

    let html = std::fs::read_to_string(out.join("sweep.html")).unwrap();
    assert!(html.contains("<img src=\"sweep_0_heat.png\""), "{html}");
    assert!(html.contains(title), "the page's caption: {html}");
}
