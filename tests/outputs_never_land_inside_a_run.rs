//! floatsim never writes into an earlier run, whatever the command: `render --run`, `render`,
//! `replay` (a GIF or a frame directory), `export` and `run` refuse an output inside a run's
//! directory (its own or another's, through a symbolic link too) before any work, and the run's
//! files stay as they were; `export`'s default file lies beside the run.

mod common;

use std::path::Path;

fn logged_run(tmp: &Path) -> std::path::PathBuf {
    let run = tmp.join("run");
    let o = common::floatsim(&[
        "run",
        "--duration",
        "0.2",
        "--no-images",
        "--stack",
        "VS << (CMC + JOINTS)",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    run
}

#[test]
fn every_command_refuses_an_output_inside_a_run() {
    let tmp = common::tempdir();
    let run = logged_run(tmp.path());
    let canonical = std::fs::canonicalize(&run).unwrap();
    let link = tmp.path().join("link");
    std::os::unix::fs::symlink(&run, &link).unwrap();
    let before: Vec<(String, Vec<u8>)> = common::file_names(&run)
        .into_iter()
        .map(|f| {
            let bytes = std::fs::read(run.join(&f)).unwrap();
            (f, bytes)
        })
        .collect();
    let r = run.to_str().unwrap().to_string();
    let plot = run.join("visual_error.png");
    let new_png = link.join("new.png");
    let gif = run.join("again.gif");
    let mcap = run.join("run.mcap");
    for (args, out) in [
        (vec!["render", "--run", &r, "--time", "0.1", "--out"], &plot),
        (
            vec!["render", "--run", &r, "--time", "0.1", "--out"],
            &new_png,
        ),
        (vec!["render", "--out"], &new_png),
        (vec!["replay", &r, "--out"], &gif),
        (vec!["export", &r, "--out"], &mcap),
    ] {
        let mut args = args.clone();
        args.push(out.to_str().unwrap());
        let o = common::floatsim(&args);
        assert_eq!(
            common::stderr(&o),
            format!(
                "floatsim: error: cannot write '{}': it is inside the run '{}', and floatsim never writes into an earlier run: choose an --out outside it\n",
                out.display(),
                canonical.display()
            ),
            "{args:?}"
        );
        assert_eq!(common::exit_code(&o), 1);
    }
    for (args, out) in [
        (
            vec!["replay".to_string(), r.clone(), "--out".into()],
            run.join("frames"),
        ),
        (
            vec![
                "run".to_string(),
                "--duration".into(),
                "0.1".into(),
                "--no-images".into(),
                "--out".into(),
            ],
            run.join("sub"),
        ),
    ] {
        let mut args = args.clone();
        args.push(out.to_str().unwrap().to_string());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = common::floatsim(&args);
        assert_eq!(
            common::stderr(&o),
            format!(
                "floatsim: error: output directory '{}' is inside the run '{}': floatsim never writes into an earlier run: choose a new --out outside it\n",
                out.display(),
                canonical.display()
            ),
            "{args:?}"
        );
        assert_eq!(common::exit_code(&o), 1);
    }
    let after: Vec<(String, Vec<u8>)> = common::file_names(&run)
        .into_iter()
        .map(|f| {
            let bytes = std::fs::read(run.join(&f)).unwrap();
            (f, bytes)
        })
        .collect();
    assert!(after == before, "the run's files changed");
}

#[test]
fn export_writes_beside_the_run_by_default() {
    let tmp = common::tempdir();
    let run = logged_run(tmp.path());
    let o = common::floatsim(&["export", run.to_str().unwrap()]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    let beside = tmp.path().join("run.mcap");
    assert_eq!(
        common::stdout(&o).lines().next().unwrap(),
        beside.to_str().unwrap()
    );
    assert!(beside.is_file());
    assert!(!run.join("run.mcap").exists());
}
