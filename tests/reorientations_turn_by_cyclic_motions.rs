//! Large reorientations: `floatsim reorient --yaw 90` (the suite's short variant of the 180°
//! turn) ends within 2° of the target on the logged (ground-truth) attitude, its posture near
//! the nominal (the cycles run the error down before `ATT` takes the rest by bending it), with
//! CMC, joint limits and no self-contact throughout; and bit for bit the same again, from the
//! `config.toml` the run wrote (a shorter run: its time series is the first one's beginning).

mod common;

#[test]
fn a_ninety_degree_yaw_ends_within_its_tolerances_bit_for_bit() {
    let tmp = common::tempdir();
    let a = tmp.path().join("a");
    let o = common::floatsim(&[
        "reorient",
        "--yaw",
        "90",
        "--duration",
        "64",
        "--no-images",
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let s = common::summary(&a);
    let att = &s["attitude"];
    assert!(
        (att["initial_error_deg"].as_f64().unwrap() - 90.0).abs() < 1e-6,
        "{att}"
    );
    assert!(att["final_error_deg"].as_f64().unwrap() < 2.0, "{att}");
    assert!(att["reached_at_s"].as_f64().is_some(), "{att}");
    assert!(s["max_commanded_momentum"].as_f64().unwrap() < 1e-8, "{s}");
    assert!(
        s["max_base_orientation_error_deg"].as_f64().unwrap() < 2.0,
        "{s}"
    );
    assert!(
        s["max_angular_momentum"].as_f64().unwrap() < 1e-5,
        "momentum at today's level: {s}"
    );
    assert_eq!(s["self_collisions"]["ticks"], 0, "{s}");
    assert_eq!(s["self_collisions"]["mode"], "physical");
    assert!(
        s["max_joint_limit_excess_rad"].as_f64().unwrap() <= 1e-9,
        "{s}"
    );
    assert_eq!(s["qp_failures"], 0);
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("reorient.json")).unwrap()).unwrap();
    assert!(record["cycles"].as_array().unwrap().len() >= 3, "{record}");
    assert!(record["stopped_because"].is_string(), "{record}");
    // ATT holds the attitude on target with the posture near its nominal: the cycles left
    // ATT a few degrees only.
    assert!(
        record["posture_from_nominal_rad"].as_f64().unwrap() < 0.25,
        "{record}"
    );
    // The table: the guide's loop about the axis at three amplitudes (for a yaw the fastest
    // ellipse, which the optimised loop does not beat; otherwise the ellipse follows it).
    let table = std::fs::read_to_string(a.join("reorient_primitives.csv")).unwrap();
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "one primitive at three amplitudes:\n{table}");
    let primitive = record["primitive"].as_str().unwrap();
    assert!(
        rows.iter().all(|r| r.starts_with(&format!("{primitive},"))),
        "the guide's loop {primitive}:\n{table}"
    );
    // Bit-repeatable: the same run from its own config.toml, shorter (20 s: 4 cycles).
    let config = std::fs::read_to_string(a.join("config.toml")).unwrap();
    assert!(config.contains("\nduration = 64.0\n"), "{config}");
    let again = tmp.path().join("again.toml");
    std::fs::write(
        &again,
        config.replace("\nduration = 64.0\n", "\nduration = 20.0\n"),
    )
    .unwrap();
    let b = tmp.path().join("b");
    let o = common::floatsim(&[
        "run",
        "--config",
        again.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let first = std::fs::read_to_string(a.join("timeseries.csv")).unwrap();
    let second = std::fs::read_to_string(b.join("timeseries.csv")).unwrap();
    let rows = second.lines().count();
    assert!(rows > 200, "{rows} rows in 20 s");
    let first: Vec<&str> = first.lines().take(rows).collect();
    let second: Vec<&str> = second.lines().collect();
    assert_eq!(first, second, "the time series of the shorter run");
    let cycles = |dir: &std::path::Path| {
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("reorient.json")).unwrap())
                .unwrap();
        r["cycles"].as_array().unwrap().clone()
    };
    let (long, short) = (cycles(&a), cycles(&b));
    assert!(short.len() >= 3, "{short:?}");
    assert_eq!(
        long[..short.len()],
        short[..],
        "the cycles of the shorter run"
    );
}
