//! A run's config.toml holds every value that ran, defaults included: the self-collision mode,
//! the log rate and the scene the stack implies, so the file says which physics ran and repeats
//! the run byte for byte whatever later defaults become.

mod common;

#[test]
fn a_plain_run_writes_its_physics_and_repeats_from_its_config() {
    let tmp = common::tempdir();
    let first = tmp.path().join("first");
    let o = common::floatsim(&[
        "run",
        "--duration",
        "0.5",
        "--no-images",
        "--out",
        first.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let config = std::fs::read_to_string(first.join("config.toml")).unwrap();
    for line in [
        "self_collision = \"physical\"\n",
        "log_rate = 10.0\n",
        "scene = \"cabin\"\n",
    ] {
        assert!(config.contains(line), "{line} missing in:\n{config}");
    }
    let again = tmp.path().join("again");
    let o = common::floatsim(&[
        "run",
        "--config",
        first.join("config.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    for f in ["config.toml", "summary.json", "timeseries.csv"] {
        assert_eq!(
            std::fs::read(first.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn a_stack_that_holds_the_feet_writes_the_feet_held_cabin() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--stack",
        "VS << (CONT + JOINTS)",
        "--duration",
        "0.1",
        "--self-collision",
        "detect",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("scene = \"cabin_feet_held\"\n"), "{config}");
    assert!(config.contains("self_collision = \"detect\"\n"), "{config}");
}
