//! The same inputs give the same outputs, byte for byte, across runs and across --threads.

mod common;

fn read(dir: &std::path::Path, f: &str) -> Vec<u8> {
    std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(f).display()))
}

#[test]
fn the_same_run_twice_gives_identical_timeseries_and_summary() {
    let dir = common::tempdir();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for out in [&a, &b] {
        let o = common::floatsim(&[
            "run",
            "--stack",
            "(VS / P) << (CMC + JOINTS)",
            "--duration",
            "2",
            "--log-rate",
            "100",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", common::stderr(&o));
    }
    for f in [
        "timeseries.csv",
        "summary.json",
        "config.toml",
        "camera_end.png",
    ] {
        assert!(
            read(&a, f) == read(&b, f),
            "{f} differs between two identical runs"
        );
    }
    assert!(
        read(&a, "timeseries.csv").len() > 10_000,
        "the timeseries holds 201 rows"
    );
}

#[test]
fn reproduce_gives_the_same_files_on_one_thread_and_on_two() {
    let dir = common::tempdir();
    let (a, b) = (dir.path().join("one"), dir.path().join("two"));
    for (out, threads) in [(&a, "1"), (&b, "2")] {
        let o = common::floatsim(&[
            "reproduce",
            "--duration",
            "1",
            "--no-images",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", common::stderr(&o));
    }
    assert!(read(&a, "summary.json") == read(&b, "summary.json"));
    for name in ["S_VS", "S_VS-CMC", "S_VS-P-CMC", "S_VS-CONT"] {
        assert!(
            read(&a.join(name), "timeseries.csv") == read(&b.join(name), "timeseries.csv"),
            "{name} differs across --threads"
        );
    }
}
