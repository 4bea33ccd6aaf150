//! Class 4, races: a run claims its directory atomically (creation, then an O_EXCL claim file),
//! so of two runs started at once into the same new `--out` exactly one runs and the other is
//! refused with a clear error, leaving the winner's files alone. Runs without `--out` get
//! distinct numbered directories. A setup that fails leaves nothing that blocks the next try.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};

fn start(args: &[&str], cwd: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_floatsim"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

const QUICK: [&str; 4] = ["run", "--duration", "0.05", "--no-images"];

#[test]
fn of_twenty_pairs_racing_into_the_same_directory_exactly_one_of_each_wins() {
    let tmp = common::tempdir();
    for pair in 0..20 {
        let out = tmp.path().join(format!("race{pair}"));
        let mut args = QUICK.to_vec();
        args.extend(["--out", out.to_str().unwrap()]);
        let children = [start(&args, tmp.path()), start(&args, tmp.path())];
        let outputs: Vec<_> = children
            .into_iter()
            .map(|c| c.wait_with_output().unwrap())
            .collect();
        let winners: Vec<_> = outputs.iter().filter(|o| o.status.success()).collect();
        assert_eq!(
            winners.len(),
            1,
            "pair {pair}: {} winners; stderr: {:?}",
            winners.len(),
            outputs.iter().map(common::stderr).collect::<Vec<_>>()
        );
        let loser = outputs.iter().find(|o| !o.status.success()).unwrap();
        assert_eq!(common::exit_code(loser), 1);
        // Depending on how far the winner got, the loser sees its claim or its first files.
        let taken = format!(
            "floatsim: error: output directory '{}' was just taken by another run started at the same time: choose a new --out\n",
            out.display()
        );
        let holds = format!(
            "floatsim: error: output directory '{}' already holds files; floatsim never overwrites a run: choose a new --out\n",
            out.display()
        );
        let err = common::stderr(loser);
        assert!(err == taken || err == holds, "pair {pair}: {err}");
        assert_eq!(common::stdout(loser), "");
        // The winner's files are whole and its own.
        let s = common::summary(&out);
        assert_eq!(s["sim_time_s"], 0.05);
        assert_eq!(s["interrupted"], false);
        common::timeseries(&out);
        assert!(
            !common::file_names(&out).iter().any(|n| n.starts_with('.')),
            "pair {pair}: the claim or a temporary file stayed"
        );
    }
}

#[test]
fn runs_started_together_without_out_get_distinct_directories() {
    let tmp = common::tempdir();
    let children: Vec<_> = (0..6).map(|_| start(&QUICK, tmp.path())).collect();
    let mut dirs: Vec<String> = children
        .into_iter()
        .map(|c| {
            let o = c.wait_with_output().unwrap();
            assert!(o.status.success(), "{}", common::stderr(&o));
            common::stdout(&o).lines().next().unwrap().to_string()
        })
        .collect();
    dirs.sort();
    let expected: Vec<String> = (1..=6)
        .map(|n| format!("runs/VS-P-CMC-JOINTS-{n:03}"))
        .collect();
    assert_eq!(dirs, expected);
    for d in &dirs {
        common::summary(&tmp.path().join(d));
    }
}

#[test]
fn a_failed_setup_leaves_nothing_that_blocks_the_next_try() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--stack",
        "VS << NOPE",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 1);
    assert!(!out.exists(), "a failed setup left {}", out.display());
    // An existing empty directory stays usable after a failure, too.
    std::fs::create_dir(&out).unwrap();
    let o = common::floatsim(&["run", "--yaw-target", "2", "--out", out.to_str().unwrap()]);
    assert_eq!(common::exit_code(&o), 1);
    assert_eq!(common::file_names(&out), Vec::<String>::new());
    let mut args = QUICK.to_vec();
    args.extend(["--out", out.to_str().unwrap()]);
    let o = common::floatsim(&args);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

#[test]
fn a_dangling_symlink_as_out_is_named_as_such() {
    let tmp = common::tempdir();
    let link = tmp.path().join("link");
    std::os::unix::fs::symlink(tmp.path().join("nowhere/dir"), &link).unwrap();
    let mut args = QUICK.to_vec();
    args.extend(["--out", link.to_str().unwrap()]);
    let o = common::floatsim(&args);
    assert_eq!(
        common::stderr(&o),
        format!(
            "floatsim: error: output directory '{}' is a symbolic link to '{}', which does not exist\n",
            link.display(),
            tmp.path().join("nowhere/dir").display()
        )
    );
    assert_eq!(common::exit_code(&o), 1);
    // A symlink to an empty directory is a fine --out.
    let target = tmp.path().join("target");
    std::fs::create_dir(&target).unwrap();
    let good = tmp.path().join("good");
    std::os::unix::fs::symlink(&target, &good).unwrap();
    let mut args = QUICK.to_vec();
    args.extend(["--out", good.to_str().unwrap()]);
    let o = common::floatsim(&args);
    assert!(o.status.success(), "{}", common::stderr(&o));
    common::summary(&target);
}
