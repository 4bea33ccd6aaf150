//! The lockstep protocol's two example clients, the same posture servo in C++ (built here with
//! g++) and in Python (standard library only), give the same time series byte for byte: the
//! protocol carries every number exactly both ways.

mod common;

#[test]
fn the_cpp_and_python_posture_servos_give_identical_time_series() {
    let tmp = common::tempdir();
    let exe = tmp.path().join("posture");
    let built = std::process::Command::new("g++")
        .args([
            "-std=c++17",
            "-O2",
            "-ffp-contract=off",
            "-Wall",
            "-Werror",
            "-o",
        ])
        .arg(&exe)
        .arg(common::repo("examples/lockstep/posture.cpp"))
        .output()
        .expect("g++ runs (apt-get install g++)");
    assert!(built.status.success(), "{}", common::stderr(&built));
    let python = format!(
        "python3 '{}'",
        common::repo("examples/lockstep/posture.py").display()
    );
    let cpp = format!("'{}'", exe.display());
    let mut dirs = Vec::new();
    for (name, client) in [("python", &python), ("cpp", &cpp)] {
        let dir = tmp.path().join(name);
        let o = common::floatsim(&[
            "run",
            "--duration",
            "0.4",
            "--no-images",
            "--log-rate",
            "100",
            "--controller-exec",
            client,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_eq!(common::exit_code(&o), 0, "{name}: {}", common::stderr(&o));
        let s = common::summary(&dir);
        assert_eq!(s["stack"], format!("external controller `{client}`"));
        assert_eq!(s["control_ticks"], 400);
        let timing: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("timing.json")).unwrap())
                .unwrap();
        assert!(
            timing["controller_round_trip_us"]["median"]
                .as_f64()
                .unwrap()
                > 0.0,
            "{timing}"
        );
        dirs.push(dir);
    }
    let series = |d: &std::path::Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    let (py, cc) = (series(&dirs[0]), series(&dirs[1]));
    assert!(py == cc, "the two clients' timeseries.csv differ");
    // The servo moved the joints: the series is not the trivial one of a client that sends zeros.
    let (header, rows) = common::timeseries(&dirs[0]);
    let moved = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("commanded_") && h.ends_with("_rad"))
        .map(|(c, _)| {
            let at = |r: &Vec<String>| r[c].parse::<f64>().unwrap();
            (at(&rows[rows.len() - 1]) - at(&rows[0])).abs()
        })
        .fold(0.0, f64::max);
    assert!(moved > 0.05, "the joints moved at most {moved} rad");
}
