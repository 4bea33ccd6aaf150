//! `floatsim reproduce` on the defaults reproduces the paper's findings (Sect. V), as numbers:
//! without CMC the commanded base motion never happens and the error stays; with CMC the base
//! moves as commanded and the error is zeroed but the torso yaw saturates; with the postural
//! task in the null space the torso yaw stays near zero; with the feet held, CONT does the job.
//! And the two stacks with self-collision avoidance do the same with the links kept apart.

mod common;

use serde_json::Value;

/// The README's results table is the current binary's: it is what `reproduce` writes as
/// `results.md` (the physics is bit-for-bit repeatable, so the figures are exact).
fn readme_table_is_current(out: &std::path::Path) {
    let generated = std::fs::read_to_string(out.join("results.md")).unwrap();
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let begin = readme
        .find("<!-- results: begin")
        .expect("README has the results markers");
    let body = &readme[begin..];
    let body = &body[body.find('\n').unwrap() + 1..];
    let section = &body[..body.find("<!-- results: end -->").expect("end marker")];
    assert!(
        section == generated,
        "README.md's results table is stale; replace the lines between its results markers with:\n{generated}"
    );
}

fn reproduce() -> (tempfile::TempDir, Value) {
    let dir = common::tempdir();
    let out = dir.path().join("rep");
    let o = common::floatsim(&["reproduce", "--out", out.to_str().unwrap(), "--no-images"]);
    assert!(
        o.status.success(),
        "reproduce failed: {}",
        common::stderr(&o)
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for f in [
        "report.html",
        "report.md",
        "results.md",
        "torso_yaw_all.png",
        "self_distance_all.png",
        "S_VS/timeseries.csv",
        "S_VS-CONT/summary.json",
        "S_VS-P-CMC/config.toml",
    ] {
        assert!(out.join(f).exists(), "{f} is written");
    }
    readme_table_is_current(&out);
    (dir, summary)
}

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is a number: {v}"))
}

#[test]
fn the_paper_findings_hold_on_the_defaults() {
    let (_dir, s) = reproduce();
    let runs = &s["runs"];
    for name in ["S_VS", "S_VS-CMC", "S_VS-P-CMC", "S_VS-CONT"] {
        let r = &runs[name];
        assert_eq!(f(r, "sim_time_s"), 60.0, "{name} ran the whole 60 s");
        assert_eq!(r["interrupted"], false);
        assert_eq!(
            r["stopped_early"],
            Value::Null,
            "{name}: {}",
            r["stopped_early"]
        );
        assert!(
            f(r, "initial_visual_error_px") > 400.0,
            "{name}: the task starts far from the goal"
        );
    }

    // S_VS: the commanded base motion is not what the physics does, the error is not zeroed,
    // and the torso yaw reaches its limit.
    let r = &runs["S_VS"];
    assert!(
        f(r, "final_visual_error_px") > 0.25 * f(r, "initial_visual_error_px"),
        "S_VS final error {}",
        r["final_visual_error_px"]
    );
    assert!(
        f(r, "max_base_yaw_error_deg") > 5.0,
        "S_VS commanded vs ground-truth base yaw part: {}",
        r["max_base_yaw_error_deg"]
    );
    assert!(
        f(r, "max_torso_yaw_ratio") >= 0.95,
        "S_VS torso yaw reaches its limit: {}",
        r["max_torso_yaw_ratio"]
    );

    // S_VS-CMC: error zeroed, base as commanded, CoM still, momentum zero, torso yaw to its limit.
    let r = &runs["S_VS-CMC"];
    assert!(
        f(r, "final_visual_error_px") < 2.0,
        "S_VS-CMC final error {}",
        r["final_visual_error_px"]
    );
    assert!(
        f(r, "max_base_orientation_error_deg") < 1.0,
        "S_VS-CMC base orientation error {}",
        r["max_base_orientation_error_deg"]
    );
    assert!(
        f(r, "com_drift_mm") < 1.0,
        "S_VS-CMC CoM drift {}",
        r["com_drift_mm"]
    );
    assert!(
        f(r, "max_commanded_momentum") < 1e-8,
        "S_VS-CMC ‖A q̇*‖ {}",
        r["max_commanded_momentum"]
    );
    assert!(
        f(r, "max_linear_momentum") < 1e-3 && f(r, "max_angular_momentum") < 1e-3,
        "S_VS-CMC measured momentum stays at zero"
    );
    assert!(
        f(r, "max_torso_yaw_ratio") >= 0.90,
        "S_VS-CMC torso yaw tends to its limit: {}",
        r["max_torso_yaw_ratio"]
    );

    // S_VS-P-CMC: error zeroed, base as commanded, torso yaw far from its limit.
    let r = &runs["S_VS-P-CMC"];
    assert!(
        f(r, "final_visual_error_px") < 2.0,
        "S_VS-P-CMC final error {}",
        r["final_visual_error_px"]
    );
    assert!(
        f(r, "max_base_orientation_error_deg") < 1.0,
        "S_VS-P-CMC base orientation error {}",
        r["max_base_orientation_error_deg"]
    );
    assert!(
        f(r, "com_drift_mm") < 1.0,
        "S_VS-P-CMC CoM drift {}",
        r["com_drift_mm"]
    );
    assert!(
        f(r, "max_torso_yaw_ratio") <= 0.25,
        "S_VS-P-CMC torso yaw stays far from its limit: {}",
        r["max_torso_yaw_ratio"]
    );

    // S_VS-CONT: the feet stay held and the (reachable) target is reached.
    let r = &runs["S_VS-CONT"];
    assert!(
        f(r, "feet_drift_mm") < 1.0,
        "S_VS-CONT feet drift {}",
        r["feet_drift_mm"]
    );
    assert!(
        f(r, "final_visual_error_px") < 2.0,
        "S_VS-CONT final error {}",
        r["final_visual_error_px"]
    );
    assert_eq!(f(r, "qp_failures"), 0.0);

    // The paper's stacks ran as the paper did (self-contacts reported, not pushing), and the
    // postural stack's legs pass through each other; the SCA stacks run with physical contacts.
    for name in ["S_VS", "S_VS-CMC", "S_VS-P-CMC", "S_VS-CONT"] {
        assert_eq!(runs[name]["self_collisions"]["mode"], "detect", "{name}");
    }
    assert!(f(&runs["S_VS-P-CMC"]["self_collisions"], "ticks") > 1000.0);
    for name in ["S_VS-CMC-SCA", "S_VS-P-CMC-SCA"] {
        let r = &runs[name];
        assert_eq!(r["self_collisions"]["mode"], "physical", "{name}");
        assert_eq!(
            f(&r["self_collisions"], "ticks"),
            0.0,
            "{name}: no self-contact"
        );
        let d = &r["min_self_distance_mm"];
        assert!(
            f(d, "measured") >= 18.0,
            "{name}: links ≥ d_s − 2 mm apart: {d}"
        );
        assert!(f(r, "max_commanded_momentum") < 1e-8, "{name}");
        assert!(f(r, "max_base_yaw_error_deg") < 1.0, "{name}");
        assert_eq!(f(r, "qp_failures"), 0.0, "{name}");
        assert!(
            f(r, "max_joint_limit_excess_rad") < 1e-3,
            "{name}: joints in range"
        );
        assert!(f(r, "final_visual_error_px") < 2.0, "{name}");
    }
    assert!(f(&runs["S_VS-P-CMC-SCA"], "max_torso_yaw_ratio") <= 0.25);
}
