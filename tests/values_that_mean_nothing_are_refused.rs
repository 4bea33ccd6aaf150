//! Values that would be accepted but mean nothing are refused with the key and what is valid:
//! a list of numbers of the wrong length (`initial_base_twist` with 7, `attitude_target` with
//! 3), a camera latency as long as the run (no frame would ever arrive), and an orbit camera
//! so far away that the picture is empty.

mod common;

fn config_run(tmp: &std::path::Path, text: &str) -> std::process::Output {
    let cfg = tmp.join("c.toml");
    std::fs::write(&cfg, text).unwrap();
    common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--no-images",
        "--out",
        tmp.join("out").to_str().unwrap(),
    ])
}

#[test]
fn lists_of_the_wrong_length_are_refused_not_cut() {
    let tmp = common::tempdir();
    for (line, n, taken) in [
        ("initial_base_twist = [0, 0, 0, 0, 0, 0, 1]", 7, 6),
        ("initial_base_twist = [0.1, 0.2]", 2, 6),
        ("attitude_target = [1, 0, 0]", 3, 4),
    ] {
        let o = config_run(tmp.path(), &format!("duration = 0.1\n{line}\n"));
        let e = common::stderr(&o);
        assert!(
            e.contains(&format!("{n} numbers where exactly {taken} are taken")),
            "{line}: {e}"
        );
        assert!(
            e.contains(&tmp.path().join("c.toml").display().to_string()),
            "{e}"
        );
        assert_eq!(common::exit_code(&o), 1);
        assert!(!tmp.path().join("out").exists());
    }
}

#[test]
fn a_camera_latency_as_long_as_the_run_is_refused() {
    let tmp = common::tempdir();
    let o = common::floatsim(&[
        "run",
        "--duration",
        "0.2",
        "--camera-latency",
        "0.5",
        "--no-images",
        "--out",
        tmp.path().join("out").to_str().unwrap(),
    ]);
    assert_eq!(
        common::stderr(&o),
        "floatsim: error: invalid value for 'camera_latency': 0.5 s is not shorter than the run (duration = 0.2 s): no camera frame would reach the controller\n"
    );
    assert_eq!(common::exit_code(&o), 1);
    assert!(!tmp.path().join("out").exists());
}

#[test]
fn an_orbit_too_far_to_see_the_robot_is_refused() {
    let tmp = common::tempdir();
    let run = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--duration",
        "0.1",
        "--no-images",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    for d in ["1e300", "100.5"] {
        let png = tmp.path().join("o.png");
        let o = common::floatsim(&[
            "render",
            "--run",
            run.to_str().unwrap(),
            "--time",
            "0",
            "--orbit",
            "0",
            "-20",
            d,
            "--out",
            png.to_str().unwrap(),
        ]);
        let shown = if d == "1e300" { "1e300" } else { "100.5" };
        assert_eq!(
            common::stderr(&o),
            format!("floatsim: error: an orbit's distance {shown} m is out of range: valid > 0 and ≤ 100 m\n")
        );
        assert_eq!(common::exit_code(&o), 1);
        assert!(!png.exists());
    }
}
