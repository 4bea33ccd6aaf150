//! A pair of links that starts closer than SCA's safety distance d_s is not pushed toward d_s
//! (links such as the two ends of a wrist cannot move apart, and the QP would fail at every
//! tick): it is kept from coming closer, its floor following it out to d_s, and the run's
//! summary and result line say which pairs and how far apart they started.

mod common;

#[test]
fn pairs_inside_the_safety_distance_at_the_start_keep_their_distance_and_are_named() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    // COMAN's nearest links at rest are a few cm apart: d_s = 8 cm puts several pairs inside.
    let o = common::floatsim(&[
        "run",
        "--no-images",
        "--duration",
        "1",
        "--log-rate",
        "1000",
        "--stack",
        "(VS / P) << (CMC + JOINTS + SCA)",
        "--sca-safety-distance",
        "0.08",
        "--sca-influence-distance",
        "0.12",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    let s = common::summary(&out);
    assert_eq!(s["qp_failures"], 0, "{s}");
    let notes: Vec<String> = s["controller_notes"]
        .as_array()
        .expect("controller_notes")
        .iter()
        .map(|n| n.as_str().unwrap().to_string())
        .collect();
    assert!(!notes.is_empty());
    let mut start_mm = f64::INFINITY;
    for n in &notes {
        // "SCA: A|B start 41.3 mm apart, inside the safety distance d_s = 80.0 mm: ..."
        assert!(n.starts_with("SCA: ") && n.contains("inside the safety distance d_s = 80.0 mm: they are kept from coming closer, and their floor follows them out to d_s"), "{n}");
        let mm: f64 = n
            .split(" start ")
            .nth(1)
            .unwrap()
            .split(" mm")
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(mm < 80.0, "{n}");
        start_mm = start_mm.min(mm);
        assert!(
            common::stdout(&o).contains(&format!("note: {n}")),
            "{}",
            common::stdout(&o)
        );
    }
    // The controller's own nearest pair never comes closer than the closest start (to the
    // damper's first order in a control period: 0.1 mm).
    let (header, rows) = common::timeseries(&out);
    let col = header
        .iter()
        .position(|h| h == "commanded_min_self_distance_mm")
        .unwrap();
    let least = rows
        .iter()
        .map(|r| r[col].parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(
        least > start_mm - 0.1,
        "{least} mm < {start_mm} mm at the start"
    );
    // At the default d_s no pair of COMAN starts inside: no notes, and the key is absent.
    let out2 = tmp.path().join("default");
    let o = common::floatsim(&[
        "run",
        "--no-images",
        "--duration",
        "0.05",
        "--stack",
        "(VS / P) << (CMC + JOINTS + SCA)",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    assert!(common::summary(&out2).get("controller_notes").is_none());
}
