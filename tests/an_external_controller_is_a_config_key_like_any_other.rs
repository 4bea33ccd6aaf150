//! `controller_exec` and `controller_deadline` are config keys like any other: a run's
//! `config.toml` records the command, so `floatsim run --config` repeats an external
//! controller's run byte for byte; a sweep runs the client in every run; and a value that
//! cannot mean anything is refused by its key before anything is written.

mod common;

use std::path::Path;

fn client() -> String {
    format!(
        "python3 '{}'",
        common::repo("examples/lockstep/posture.py").display()
    )
}

fn run(args: &[&str]) -> std::process::Output {
    let mut all = vec!["run", "--no-images", "--log-rate", "100"];
    all.extend_from_slice(args);
    common::floatsim(&all)
}

#[test]
fn a_runs_config_repeats_its_external_controller() {
    let tmp = common::tempdir();
    let (first, again) = (tmp.path().join("first"), tmp.path().join("again"));
    let c = client();
    let o = run(&[
        "--duration",
        "0.3",
        "--controller-exec",
        &c,
        "--controller-deadline",
        "5",
        "--out",
        first.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    let config = std::fs::read_to_string(first.join("config.toml")).unwrap();
    let table: toml::Table = config.parse().unwrap();
    assert_eq!(
        table["controller_exec"].as_str(),
        Some(c.as_str()),
        "{config}"
    );
    assert_eq!(
        table["controller_deadline"].as_float(),
        Some(5.0),
        "{config}"
    );
    let o = run(&[
        "--config",
        first.join("config.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    assert_eq!(
        common::summary(&again)["stack"],
        format!("external controller `{c}`")
    );
    for f in ["timeseries.csv", "summary.json", "config.toml"] {
        assert_eq!(
            std::fs::read(first.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f} differs between the run and its repeat from config.toml"
        );
    }
    // The default directory says whose controller ran.
    let o = common::floatsim_in(
        tmp.path(),
        &[
            "run",
            "--no-images",
            "--config",
            first.join("config.toml").to_str().unwrap(),
            "--duration",
            "0.05",
        ],
    );
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    assert!(tmp.path().join("runs/external-001/summary.json").exists());
}

#[test]
fn a_sweep_runs_the_client_in_every_run() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    let c = client().replace('\\', "\\\\").replace('"', "\\\"");
    std::fs::write(
        &spec,
        format!(
            "[base]\nduration = 0.2\nimages = false\ncontroller_exec = \"{c}\"\n\
             [axes]\nmax_joint_velocity = [0.2, 1.0]\n"
        ),
    )
    .unwrap();
    let out = tmp.path().join("sweep");
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    let runs: Vec<_> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(runs.len(), 2, "{runs:?}");
    let mut reach = Vec::new();
    for r in &runs {
        let s = common::summary(r);
        assert_eq!(s["stack"], format!("external controller `{}`", client()));
        let (header, rows) = common::timeseries(r);
        // How far any commanded joint went from where it started.
        let moved = header
            .iter()
            .enumerate()
            .filter(|(_, h)| h.starts_with("commanded_") && h.ends_with("_rad"))
            .map(|(i, _)| {
                let at = |row: &Vec<String>| row[i].parse::<f64>().unwrap();
                rows.iter()
                    .map(|row| (at(row) - at(&rows[0])).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        reach.push(moved);
    }
    // The client clamps its commands at the max_joint_velocity floatsim sends it: 0.2 rad/s
    // for 0.2 s moves a joint 0.04 rad at most; 1 rad/s moves it further.
    reach.sort_by(f64::total_cmp);
    assert!(reach[0] <= 0.2 * 0.2 + 1e-9 && reach[1] > 0.05, "{reach:?}");
}

fn refused(config: &str, dir: &Path) -> String {
    let file = dir.join("bad.toml");
    std::fs::write(&file, config).unwrap();
    let out = dir.join("out");
    let o = run(&[
        "--config",
        file.to_str().unwrap(),
        "--duration",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1, "{config}: {}", common::stderr(&o));
    assert!(
        !out.exists(),
        "{config}: a refused run left {}",
        out.display()
    );
    common::stderr(&o)
}

#[test]
fn values_that_cannot_mean_anything_are_refused_by_key() {
    let tmp = common::tempdir();
    let cases = [
        (
            "controller_deadline = 2.0\n",
            "invalid value for 'controller_deadline': a deadline for the replies of controller_exec: set controller_exec too",
        ),
        (
            "controller_exec = \"true\"\ncontroller_deadline = 0.0\n",
            "invalid value for 'controller_deadline': 0 is out of range: valid > 0 and ≤ 3600 s",
        ),
        (
            "controller_exec = \"true\"\ncontroller_deadline = nan\n",
            "invalid value for 'controller_deadline': NaN is out of range: valid > 0 and ≤ 3600 s",
        ),
        (
            "controller_exec = \"  \"\n",
            "invalid value for 'controller_exec': the command is empty",
        ),
        (
            "controller_exec = \"a\\u0000b\"\n",
            "invalid value for 'controller_exec': a NUL byte at byte 1: a command line cannot hold one",
        ),
        (
            "controller_exec = \"true\"\nattitude_target = [1.0, 0.0, 0.0, 0.0]\n[reorient]\n",
            "invalid value for 'controller_exec': a reorientation's cycles supervise the stack's own tasks: run either your controller or `reorient`",
        ),
        (
            "controller_exec = 3\n",
            "controller_exec",
        ),
    ];
    for (config, message) in cases {
        let err = refused(config, tmp.path());
        assert!(err.contains(message), "{config}:\n{err}");
    }
    // reproduce chooses its controllers itself.
    let file = tmp.path().join("exec.toml");
    std::fs::write(&file, format!("controller_exec = \"{}\"\n", "true")).unwrap();
    let out = tmp.path().join("repro");
    let o = common::floatsim(&[
        "reproduce",
        "--no-images",
        "--config",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1, "{}", common::stderr(&o));
    assert!(
        common::stderr(&o).contains("sets 'controller_exec', which reproduce chooses itself"),
        "{}",
        common::stderr(&o)
    );
    assert!(!out.exists());
}
