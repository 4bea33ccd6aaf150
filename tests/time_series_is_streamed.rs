//! timeseries.csv is a proper CSV (names with commas survive) streamed to disk, and a run's
//! memory does not grow with its duration.

mod common;

use std::process::Command;

/// Parses a CSV file with a real CSV reader: the header and the rows, each as long as the header.
fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut reader = csv::Reader::from_path(path).expect("the CSV opens");
    let header: Vec<String> = reader
        .headers()
        .expect("a header")
        .iter()
        .map(String::from)
        .collect();
    let rows: Vec<Vec<String>> = reader
        .records()
        .map(|r| {
            r.expect("a complete record")
                .iter()
                .map(String::from)
                .collect()
        })
        .collect();
    for row in &rows {
        assert_eq!(row.len(), header.len());
    }
    (header, rows)
}

#[test]
fn names_with_commas_in_a_users_mjcf_are_quoted_not_split() {
    let tmp = common::tempdir();
    let scene = common::scene_copy(&tmp.path().join("scene"));
    let dir = scene.parent().unwrap();
    // A joint and a body named with a comma: a header column and a contact pair carry them.
    common::edit(
        &dir.join("coman.xml"),
        r#"<joint name="RHipSag""#,
        r#"<joint name="RHip,Sag""#,
    );
    common::edit(
        &dir.join("coman_servos.xml"),
        r#"joint="RHipSag""#,
        r#"joint="RHip,Sag""#,
    );
    let text = std::fs::read_to_string(dir.join("coman.xml")).unwrap();
    std::fs::write(
        dir.join("coman.xml"),
        text.replace("\"LLowLeg\"", "\"L,LowLeg\""),
    )
    .unwrap();
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--mjcf",
        scene.to_str().unwrap(),
        "--duration",
        "6",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    let (header, rows) = read_csv(&out.join("timeseries.csv"));
    assert!(
        header.contains(&"measured_RHip,Sag_rad".to_string()),
        "{header:?}"
    );
    assert!(header.contains(&"commanded_RHip,Sag_rad".to_string()));
    let pairs = header.iter().position(|h| h == "contact_pairs").unwrap();
    assert!(
        rows.iter().any(|r| r[pairs].contains("L,LowLeg|")),
        "the legs of the postural stack touch within 6 s, under their new name"
    );
    let raw = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(
        raw.contains("\"measured_RHip,Sag_rad\""),
        "quoted in the file"
    );
}

/// Peak resident memory [kB] of `floatsim args` (the child's own, from wait4).
fn peak_rss_kb(args: &[&str]) -> i64 {
    let child = Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: rusage is plain data; wait4 fills it for our own child, which we have not reaped.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: pid is our child; the pointers are valid for the call.
    let reaped = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(reaped, pid, "wait4 reaps the run");
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "floatsim {args:?} failed with status {status}"
    );
    usage.ru_maxrss
}

#[test]
fn a_600_s_run_peaks_within_20_mb_of_a_60_s_run() {
    let tmp = common::tempdir();
    let run = |seconds: &'static str, name: &str| {
        let out = tmp.path().join(name);
        let out = out.to_str().unwrap().to_string();
        std::thread::spawn(move || {
            peak_rss_kb(&[
                "run",
                "--stack",
                "P << (CMC + JOINTS)",
                "--camera-rate",
                "1",
                // 100 rows per second: 60 000 rows in 600 s, 66 MB of text, which no part of
                // the run may hold in memory.
                "--log-rate",
                "100",
                "--duration",
                seconds,
                "--no-images",
                "--out",
                &out,
            ])
        })
    };
    let (short, long) = (run("60", "short"), run("600", "long"));
    let (short, long) = (short.join().unwrap(), long.join().unwrap());
    assert!(
        long - short < 20 * 1024,
        "600 s peaks at {long} kB, 60 s at {short} kB"
    );
    let (_, rows) = read_csv(&tmp.path().join("long").join("timeseries.csv"));
    assert_eq!(rows.len(), 60_001, "100 rows per second");
    println!("peak resident memory: 60 s {short} kB, 600 s {long} kB");
}
