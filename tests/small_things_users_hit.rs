//! Class 9, small things users hit: durations that are not a whole number of control periods
//! are refused with the nearest ones (never rounded without a word), rates are shown as given,
//! images are recognised by their bytes, `render` never writes both images into one file,
//! sizes never wrap around, thread counts are what is used, and long stacks still make a
//! valid directory name. (A dangling symlink as `--out`: racing_runs_have_one_winner.rs.)

mod common;

fn assert_refused(o: &std::process::Output, status: i32, message: &str) {
    assert_eq!(common::stderr(o), message);
    assert_eq!(common::exit_code(o), status);
}

#[test]
fn durations_are_whole_control_periods_or_refused_with_the_nearest() {
    let o = common::floatsim(&["run", "--duration", "1e-9", "--no-images"]);
    assert_refused(
        &o,
        1,
        "floatsim: error: invalid value for 'duration': 0.000000001 s is shorter than one control period (0.001 s): nothing would be simulated\n",
    );
    let o = common::floatsim(&["run", "--duration", "0.0105", "--no-images"]);
    assert_refused(
        &o,
        1,
        "floatsim: error: invalid value for 'duration': 0.0105 s is not a whole number of control periods (0.001 s); the nearest are 0.01 s and 0.011 s\n",
    );
    let o = common::floatsim(&[
        "run",
        "--duration",
        "0.255",
        "--control-rate",
        "100",
        "--camera-rate",
        "10",
        "--no-images",
    ]);
    assert_refused(
        &o,
        1,
        "floatsim: error: invalid value for 'duration': 0.255 s is not a whole number of control periods (0.01 s); the nearest are 0.25 s and 0.26 s\n",
    );
    // A duration that is not a whole number of camera periods runs to the end it says; the
    // last row is at that instant.
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--duration",
        "0.123",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert_eq!(common::summary(&out)["sim_time_s"], 0.123);
    let (_, rows) = common::timeseries(&out);
    assert_eq!(rows.last().unwrap()[0], "0.123");
}

#[test]
fn rates_are_shown_as_given() {
    // Gains are bounded by the control rate: slow controllers get slow gains.
    let slow = [
        "--vs-gain",
        "0.1",
        "--posture-gain",
        "0.1",
        "--sca-gain",
        "0.1",
    ];
    for (rates, message) in [
        (
            vec!["--control-rate", "0.3"],
            "control rate 0.3 Hz does not divide the physics rate 1000 Hz into a whole number of steps",
        ),
        (
            vec!["--control-rate", "0.5", "--camera-rate", "0.3"],
            "camera rate 0.3 Hz does not divide the control rate 0.5 Hz into a whole number of steps",
        ),
        (
            vec!["--log-rate", "3e-1", "--control-rate", "0.5", "--camera-rate", "0.5"],
            "log rate 0.3 Hz does not divide the control rate 0.5 Hz into a whole number of steps",
        ),
    ] {
        let mut args = vec!["run", "--duration", "10", "--no-images"];
        args.extend_from_slice(&slow);
        args.extend(rates);
        let o = common::floatsim(&args);
        assert_refused(&o, 1, &format!("floatsim: error: {message}\n"));
    }
}

#[test]
fn features_read_a_png_by_its_bytes_whatever_its_name() {
    let tmp = common::tempdir();
    let four = [
        (40.0, 40.0, 8.0),
        (160.0, 40.0, 8.0),
        (160.0, 110.0, 8.0),
        (40.0, 110.0, 8.0),
    ];
    let image = common::green_dots(200, 150, 0, &four);
    for name in ["frame", "frame.jpg", "frame.PNG"] {
        let path = tmp.path().join(name);
        image
            .write_to(
                &mut std::io::BufWriter::new(std::fs::File::create(&path).unwrap()),
                image::ImageFormat::Png,
            )
            .unwrap();
        let o = common::floatsim(&["features", path.to_str().unwrap()]);
        assert_eq!(common::exit_code(&o), 0, "{name}: {}", common::stderr(&o));
        assert_eq!(common::stdout(&o).lines().count(), 4, "{name}");
    }
}

#[test]
fn render_never_writes_both_images_into_one_file() {
    let tmp = common::tempdir();
    let out = tmp.path().join("x.png");
    let dir = tmp.path().to_str().unwrap();
    for depth in [
        out.to_str().unwrap().to_string(),
        format!("{dir}/./x.png"),
        format!(
            "{dir}/../{}/x.png",
            tmp.path().file_name().unwrap().to_str().unwrap()
        ),
    ] {
        let o = common::floatsim(&["render", "--out", out.to_str().unwrap(), "--depth", &depth]);
        assert_refused(
            &o,
            1,
            &format!(
                "floatsim: error: --depth '{depth}' is the file --out writes the RGB image to: give the depth image its own name\n"
            ),
        );
        assert!(!out.exists());
    }
    // A symbolic link to the RGB image is the same file too.
    std::fs::write(&out, b"earlier").unwrap();
    let link = tmp.path().join("link.png");
    std::os::unix::fs::symlink(&out, &link).unwrap();
    let o = common::floatsim(&[
        "render",
        "--out",
        out.to_str().unwrap(),
        "--depth",
        link.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1);
    assert_eq!(std::fs::read(&out).unwrap(), b"earlier");
}

#[test]
fn sizes_never_wrap_around() {
    for (width, status, message) in [
        (
            "9223372036854775807",
            1,
            "floatsim: error: --width 9223372036854775807 --height 480: an image has 1 to 16777216 pixels\n",
        ),
        (
            "18446744073709551615",
            1,
            "floatsim: error: --width 18446744073709551615 --height 480: an image has 1 to 16777216 pixels\n",
        ),
        (
            "0",
            1,
            "floatsim: error: --width 0 --height 480: an image has 1 to 16777216 pixels\n",
        ),
    ] {
        let o = common::floatsim(&["render", "--width", width, "--out", "/tmp/never.png"]);
        assert_refused(&o, status, message);
    }
    let o = common::floatsim(&[
        "render",
        "--width",
        "18446744073709551616",
        "--out",
        "x.png",
    ]);
    assert_eq!(common::exit_code(&o), 2);
    assert!(
        common::stderr(&o).starts_with(
            "error: invalid value '18446744073709551616' for '--width <WIDTH>': number too large to fit in target type\n"
        ),
        "{}",
        common::stderr(&o)
    );
}

#[test]
fn reproduce_reports_the_threads_it_uses() {
    for threads in ["0", "65536", "-1"] {
        let o = common::floatsim(&["reproduce", "--threads", threads]);
        assert_eq!(common::exit_code(&o), 2, "{threads}");
        assert!(
            common::stderr(&o).starts_with(&format!(
                "error: invalid value '{threads}' for '--threads <THREADS>'"
            )) || threads == "-1",
            "{}",
            common::stderr(&o)
        );
    }
    let tmp = common::tempdir();
    for (asked, used) in [("1", 1), ("10000", 6)] {
        let out = tmp.path().join(format!("repro{asked}"));
        let o = common::floatsim(&[
            "reproduce",
            "--threads",
            asked,
            "--duration",
            "0.05",
            "--no-images",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let last = common::stdout(&o).lines().last().unwrap().to_string();
        assert!(
            last.contains(&format!(" s on {used} threads; report: ")),
            "{last}"
        );
        let report = std::fs::read_to_string(out.join("report.html")).unwrap();
        assert!(
            report.contains(&format!(" of wall time on {used} threads.")),
            "the report names another thread count"
        );
    }
}

#[test]
fn a_long_stack_without_out_gets_a_short_directory_name() {
    let tmp = common::tempdir();
    let stack = format!("{}VS << JOINTS", "1.0*".repeat(300));
    let o = common::floatsim_in(
        tmp.path(),
        &[
            "run",
            "--stack",
            &stack,
            "--duration",
            "0.01",
            "--no-images",
        ],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let dir = common::stdout(&o).lines().next().unwrap().to_string();
    let name = dir.strip_prefix("runs/").unwrap();
    assert!(name.len() <= 64, "{name}");
    assert!(name.ends_with("-001"), "{name}");
    common::summary(&tmp.path().join(&dir));
    // Another stack with the same first words gets another name (the hash of the whole).
    let other = format!("{}VS << (JOINTS + CMC)", "1.0*".repeat(300));
    let o = common::floatsim_in(
        tmp.path(),
        &[
            "run",
            "--stack",
            &other,
            "--duration",
            "0.01",
            "--no-images",
        ],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let second = common::stdout(&o).lines().next().unwrap().to_string();
    assert_ne!(
        second.trim_end_matches("-001"),
        dir.trim_end_matches("-001")
    );
}
