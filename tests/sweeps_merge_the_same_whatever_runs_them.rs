//! Sweeps: the merged results are byte-identical whatever the worker count; a sweep killed in
//! the middle resumes and ends with the same results, skipping the runs that were complete; and
//! each disturbance a sweep varies does what it says (noise measured on the rendered frames,
//! latency in when the controller first moves, drops counted, h₀ kept with CMC).

mod common;

use std::path::Path;
use std::process::Command;

fn spec(dir: &Path, runs_seconds: f64) -> std::path::PathBuf {
    let p = dir.join("spec.toml");
    std::fs::write(
        &p,
        format!(
            "repeats = 2\n[base]\nstack = \"(VS / P) << (CMC + JOINTS)\"\nduration = {runs_seconds}\nimages = false\n\
             [axes]\nyaw_target = [0.6, 0.8]\ncamera_noise_sigma = {{ from = 0.0, to = 6.0, steps = 2 }}\n"
        ),
    )
    .unwrap();
    p
}

fn sweep(args: &[&str]) -> std::process::Output {
    let mut all = vec!["sweep"];
    all.extend_from_slice(args);
    common::floatsim(&all)
}

fn merged(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    (
        std::fs::read(dir.join("sweep.csv")).unwrap(),
        std::fs::read(dir.join("sweep.json")).unwrap(),
    )
}

#[test]
fn merges_are_byte_identical_across_worker_counts() {
    let tmp = common::tempdir();
    let spec = spec(tmp.path(), 0.5);
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    for (dir, jobs) in [(&one, "1"), (&two, "2")] {
        let o = sweep(&[
            spec.to_str().unwrap(),
            "--jobs",
            jobs,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", common::stderr(&o));
        assert!(
            common::stdout(&o).contains("8 runs: 8 done"),
            "{}",
            common::stdout(&o)
        );
    }
    assert_eq!(merged(&one), merged(&two));
    // A tidy table: one header, one row per run, the swept values and the figures as columns.
    let csv = String::from_utf8(merged(&one).0).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for c in [
        "index",
        "run",
        "status",
        "yaw_target",
        "camera_noise_sigma",
        "seed",
        "final_visual_error_px",
        "max_base_yaw_error_deg",
        "self_contact_ticks",
    ] {
        assert!(header.contains(&c), "{c} in {header:?}");
    }
    assert_eq!(csv.lines().count(), 9);
    assert!(csv
        .lines()
        .skip(1)
        .all(|l| l.split(',').nth(2) == Some("done")));
    let html = std::fs::read_to_string(one.join("sweep.html")).unwrap();
    assert!(html.contains("sweep_0_heat.png"), "two axes make heat maps");
    // Merging again, or asking the status, changes nothing.
    let o = sweep(&["merge", one.to_str().unwrap()]);
    assert!(o.status.success());
    assert_eq!(merged(&one), merged(&two));
    let o = sweep(&["status", one.to_str().unwrap()]);
    assert_eq!(common::stdout(&o), "8 runs: 8 done, 0 failed, 0 missing\n");
    // Another spec into the same directory is refused.
    let other = tmp.path().join("other.toml");
    std::fs::write(
        &other,
        std::fs::read_to_string(&spec)
            .unwrap()
            .replace("0.6, 0.8", "0.7"),
    )
    .unwrap();
    let o = sweep(&[other.to_str().unwrap(), "--out", one.to_str().unwrap()]);
    assert_eq!(common::exit_code(&o), 1);
    assert!(
        common::stderr(&o).contains("holds another sweep"),
        "{}",
        common::stderr(&o)
    );
}

#[test]
fn a_killed_sweep_resumes_to_the_same_results() {
    let tmp = common::tempdir();
    let spec = spec(tmp.path(), 2.0);
    let whole = tmp.path().join("whole");
    let o = sweep(&[
        spec.to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        whole.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));

    let cut = tmp.path().join("cut");
    let mut child = Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "--jobs",
            "2",
            "--out",
            cut.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it outright (as a node failure would) once some runs are complete: their files
    // written and synced, their claims let go.
    let started = std::time::Instant::now();
    loop {
        let done = std::fs::read_dir(cut.join("runs"))
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .filter(|e| {
                        e.path().join("timing.json").exists()
                            && !e.path().join(".floatsim-run").exists()
                    })
                    .count()
            })
            .unwrap_or(0);
        if done >= 2 || started.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let o = sweep(&["status", cut.to_str().unwrap()]);
    let status = common::stdout(&o);
    assert!(
        !status.contains("8 done"),
        "killed before the end: {status}"
    );

    let o = sweep(&[
        spec.to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        cut.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let out = common::stdout(&o);
    let skipped: usize = out
        .split(" done (")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(skipped >= 2, "the complete runs were skipped: {out}");
    assert_eq!(merged(&whole), merged(&cut));
}

fn run(args: &[&str], out: &Path) -> serde_json::Value {
    let mut all = vec!["run", "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let o = common::floatsim(&all);
    assert!(o.status.success(), "{args:?}: {}", common::stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn camera_noise_has_the_sigma_asked_for_on_rendered_frames() {
    let tmp = common::tempdir();
    let (clean, noisy) = (tmp.path().join("clean"), tmp.path().join("noisy"));
    run(&["--duration", "0.1"], &clean);
    run(
        &[
            "--duration",
            "0.1",
            "--camera-noise-sigma",
            "6",
            "--seed",
            "4",
        ],
        &noisy,
    );
    let a = image::open(clean.join("camera_start_raw.png"))
        .unwrap()
        .to_rgb8();
    let b = image::open(noisy.join("camera_start_raw.png"))
        .unwrap()
        .to_rgb8();
    // Away from black and white, where clamping would narrow the noise.
    let diffs: Vec<f64> = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .filter(|(x, _)| (30..225).contains(*x))
        .map(|(x, y)| *y as f64 - *x as f64)
        .collect();
    let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
    let sd = (diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / diffs.len() as f64).sqrt();
    assert!(diffs.len() > 100_000);
    assert!(
        mean.abs() < 0.1 && (sd - 6.0).abs() < 0.15,
        "mean {mean}, σ {sd}"
    );
    // Seeded: the same run twice is the same, bit for bit.
    let again = tmp.path().join("again");
    run(
        &[
            "--duration",
            "0.1",
            "--camera-noise-sigma",
            "6",
            "--seed",
            "4",
        ],
        &again,
    );
    assert_eq!(
        std::fs::read(noisy.join("camera_start_raw.png")).unwrap(),
        std::fs::read(again.join("camera_start_raw.png")).unwrap()
    );
}

/// The first logged instant at which a commanded joint has left its initial value.
fn first_motion(dir: &Path) -> f64 {
    let mut r = csv::Reader::from_path(dir.join("timeseries.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let cols: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("commanded_") && h.ends_with("_rad"))
        .map(|(i, _)| i)
        .collect();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let q0: Vec<f64> = cols.iter().map(|&c| rows[0][c].parse().unwrap()).collect();
    rows.iter()
        .find(|row| {
            cols.iter()
                .zip(&q0)
                .any(|(&c, q)| (row[c].parse::<f64>().unwrap() - q).abs() > 1e-12)
        })
        .map(|row| row[0].parse().unwrap())
        .unwrap()
}

#[test]
fn latency_delays_the_controllers_first_motion_by_its_value() {
    let tmp = common::tempdir();
    let (now, late) = (tmp.path().join("now"), tmp.path().join("late"));
    let common_args = [
        "--stack",
        "VS << (CMC + JOINTS)",
        "--duration",
        "0.3",
        "--log-rate",
        "1000",
        "--no-images",
    ];
    run(&common_args, &now);
    let mut with = common_args.to_vec();
    with.extend(["--camera-latency", "0.05"]);
    run(&with, &late);
    let (t0, t1) = (first_motion(&now), first_motion(&late));
    assert!(
        t0 <= 0.002,
        "without latency the first command moves at once: {t0}"
    );
    assert!(
        (t1 - 0.05 - t0).abs() <= 1e-9 + 0.0011,
        "with 50 ms: {t1} (without: {t0})"
    );
    let o = common::floatsim(&[
        "run",
        "--camera-latency",
        "0.0005",
        "--duration",
        "0.1",
        "--out",
        tmp.path().join("x").to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1);
    assert!(
        common::stderr(&o).contains("camera_latency"),
        "{}",
        common::stderr(&o)
    );
}

#[test]
fn dropped_frames_are_counted_and_repeat_with_the_seed() {
    let tmp = common::tempdir();
    let args = [
        "--duration",
        "10",
        "--camera-drop-probability",
        "0.3",
        "--seed",
        "9",
        "--no-images",
    ];
    let a = run(&args, &tmp.path().join("a"));
    let b = run(&args, &tmp.path().join("b"));
    assert_eq!(a, b);
    let dropped = a["camera_frames_dropped"].as_u64().unwrap();
    // 101 frames at 10 Hz: 30 expected, a standard deviation of 4.6.
    assert!((16..=44).contains(&dropped), "{dropped}");
    let clean = run(&["--duration", "1", "--no-images"], &tmp.path().join("c"));
    assert!(
        clean.get("camera_frames_dropped").is_none(),
        "left out when none: {clean}"
    );
}

#[test]
fn with_cmc_a_start_that_moves_keeps_its_measured_momentum() {
    let tmp = common::tempdir();
    let out = tmp.path().join("twist");
    let s = run(
        &[
            "--stack",
            "VS << (CMC + JOINTS)",
            "--duration",
            "3",
            "--no-images",
            "--log-rate",
            "100",
            "--initial-base-twist",
            "0.02",
            "0",
            "0",
            "0",
            "0",
            "0.1",
        ],
        &out,
    );
    let mut r = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let l = |row: &csv::StringRecord| {
        row[col("measured_angular_momentum_kgm2_s")]
            .parse::<f64>()
            .unwrap()
    };
    let p = |row: &csv::StringRecord| {
        row[col("measured_linear_momentum_kgm_s")]
            .parse::<f64>()
            .unwrap()
    };
    let (first, last) = (&rows[0], rows.last().unwrap());
    assert!(
        l(first) > 0.05 && p(first) > 0.5,
        "h₀ ≠ 0: ‖L‖ {} ‖p‖ {}",
        l(first),
        p(first)
    );
    assert!(
        (l(last) - l(first)).abs() < 1e-6 * l(first)
            && (p(last) - p(first)).abs() < 1e-6 * p(first)
    );
    // The controller kept the measured h₀, so its base moves as the physics' does.
    assert!(s["max_base_yaw_error_deg"].as_f64().unwrap() < 0.5, "{s}");
    let yaw = |row: &csv::StringRecord| row[col("measured_base_yaw_deg")].parse::<f64>().unwrap();
    assert!((yaw(last) - yaw(first)).abs() > 5.0, "the base turned");
    assert!(
        s["com_drift_mm"].as_f64().unwrap() > 40.0,
        "and drifted at 2 cm/s"
    );
}

#[test]
fn a_controller_model_error_shows_as_a_commanded_vs_measured_gap() {
    let tmp = common::tempdir();
    let args = [
        "--stack",
        "VS << (CMC + JOINTS)",
        "--duration",
        "8",
        "--no-images",
    ];
    let exact = run(&args, &tmp.path().join("exact"));
    let mut wrong = args.to_vec();
    wrong.extend(["--controller-mass-scale", "1.5", "1.5", "0.8"]);
    let off = run(&wrong, &tmp.path().join("off"));
    let gap = |s: &serde_json::Value| s["max_base_orientation_error_deg"].as_f64().unwrap();
    // The controller's A(q) is wrong, so its base does not move as the physics' does.
    assert!(
        gap(&off) > 1.8 * gap(&exact),
        "{} vs {}",
        gap(&off),
        gap(&exact)
    );
    // The physics is the same robot: its momentum stays conserved.
    assert!(off["max_angular_momentum"].as_f64().unwrap() < 1e-6);
}
