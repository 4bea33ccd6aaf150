//! A damaged run directory is refused by `replay`, `export` and `render --run` with the file,
//! the line and the column (status 1), and no output is made: a NaN or an infinity in the
//! state, a state column missing, a run killed before its first row, a row cut short, and a
//! `config.toml` edited to another robot. None of them panics, hangs or writes an empty result.

mod common;

use std::path::{Path, PathBuf};

fn logged_run(tmp: &Path) -> PathBuf {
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

/// A copy of `run` named `name` whose time series is `edit`ed (header first).
fn damaged(run: &Path, name: &str, edit: impl Fn(&mut Vec<Vec<String>>)) -> PathBuf {
    let copy = run.with_file_name(name);
    std::fs::create_dir(&copy).unwrap();
    for f in ["config.toml", "summary.json"] {
        std::fs::copy(run.join(f), copy.join(f)).unwrap();
    }
    let mut rows: Vec<Vec<String>> = csv::Reader::from_path(run.join("timeseries.csv"))
        .unwrap()
        .into_records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    let header: Vec<String> = csv::Reader::from_path(run.join("timeseries.csv"))
        .unwrap()
        .headers()
        .unwrap()
        .iter()
        .map(String::from)
        .collect();
    rows.insert(0, header);
    edit(&mut rows);
    let mut w = csv::WriterBuilder::new()
        .flexible(true)
        .from_path(copy.join("timeseries.csv"))
        .unwrap();
    for r in &rows {
        w.write_record(r).unwrap();
    }
    w.flush().unwrap();
    copy
}

fn column(rows: &[Vec<String>], name: &str) -> usize {
    rows[0].iter().position(|h| h == name).unwrap()
}

/// Every command that reads a logged run, with its output in `tmp/out.*`; each must fail with
/// exactly `message` and make no output.
fn assert_refused_everywhere(tmp: &Path, run: &Path, message: &str) {
    let out = tmp.join("out");
    let s = run.to_str().unwrap();
    let gif = out.with_extension("gif");
    let mcap = out.with_extension("mcap");
    let png = out.with_extension("png");
    for args in [
        vec!["replay", s, "--out", gif.to_str().unwrap()],
        vec!["replay", s, "--out", out.to_str().unwrap()],
        vec!["export", s, "--out", mcap.to_str().unwrap()],
        vec![
            "render",
            "--run",
            s,
            "--time",
            "0.1",
            "--out",
            png.to_str().unwrap(),
        ],
    ] {
        let o = common::floatsim(&args);
        assert_eq!(common::stderr(&o), message, "{args:?}");
        assert_eq!(common::exit_code(&o), 1, "{args:?}");
        for p in [&out, &gif, &mcap, &png] {
            assert!(!p.exists(), "{args:?} left {}", p.display());
        }
    }
}

#[test]
fn a_nan_or_an_infinity_in_the_state_names_its_line_and_column() {
    let tmp = common::tempdir();
    let run = logged_run(tmp.path());
    for (name, col, value) in [("nan", "qpos_3", "NaN"), ("inf", "qvel_0", "-inf")] {
        let copy = damaged(&run, name, |rows| {
            let i = column(rows, col);
            rows[1][i] = value.into();
        });
        let i = csv::Reader::from_path(run.join("timeseries.csv"))
            .unwrap()
            .headers()
            .unwrap()
            .iter()
            .position(|h| h == col)
            .unwrap();
        let shown = if value == "NaN" { "NaN" } else { "-inf" };
        assert_refused_everywhere(
            tmp.path(),
            &copy,
            &format!(
                "floatsim: error: '{}': line 2: column {} ({col}) is {shown}, not a finite number: the row is damaged\n",
                copy.join("timeseries.csv").display(),
                i + 1
            ),
        );
    }
}

#[test]
fn a_missing_state_column_names_it_and_the_robots_size() {
    let tmp = common::tempdir();
    let run = logged_run(tmp.path());
    for (col, of, size) in [("qpos_5", "nq", 36), ("qacc_warmstart_34", "nv", 35)] {
        let copy = damaged(&run, col, |rows| {
            let i = column(rows, col);
            for r in rows.iter_mut() {
                r.remove(i);
            }
        });
        let prefix = col.rsplit_once('_').unwrap().0;
        assert_refused_everywhere(
            tmp.path(),
            &copy,
            &format!(
                "floatsim: error: '{}': has no column {col}: the robot of '{}' has {of} = {size}, so the state needs {prefix}_0 to {prefix}_{}\n",
                copy.join("timeseries.csv").display(),
                copy.join("config.toml").display(),
                size - 1
            ),
        );
    }
}

#[test]
fn a_run_killed_before_its_first_row_makes_no_empty_gif_or_mcap() {
    let tmp = common::tempdir();
    let run = logged_run(tmp.path());
    let copy = damaged(&run, "empty", |rows| rows.truncate(1));
    assert_refused_everywhere(
        tmp.path(),
        &copy,
        &format!(
            "floatsim: error: '{}': has no rows: the run ended before its first logged row, so there is nothing to replay\n",
            copy.join("timeseries.csv").display()
        ),
    );
}

#[test]
fn a_row_cut_short_is_refused_before_any_output() {
    let tmp = common::tempdir();
    let run = logged_run(tmp.path());
    let copy = damaged(&run, "cut", |rows| {
        let last = rows.len() - 1;
        rows[last].truncate(10);
    });
    let out = tmp.path().join("out.gif");
    let o = common::floatsim(&[
        "replay",
        copy.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = common::stderr(&o);
    assert!(
        e.starts_with(&format!(
            "floatsim: error: '{}': CSV error: record 3 (line: 4, ",
            copy.join("timeseries.csv").display()
        )),
        "{e}"
    );
    assert_eq!(common::exit_code(&o), 1);
    assert!(!out.exists());
}

#[test]
fn a_config_edited_to_another_robot_is_refused_not_a_panic() {
    let tmp = common::tempdir();
    let run = logged_run(tmp.path());
    let copy = damaged(&run, "robot", |_| {});
    common::edit(
        &copy.join("config.toml"),
        "scene = \"cabin\"",
        &format!(
            "robot = \"{}\"",
            common::repo("tests/robots/minibot.toml").display()
        ),
    );
    assert_refused_everywhere(
        tmp.path(),
        &copy,
        &format!(
            "floatsim: error: '{}': logs 36 qpos_* columns, but the robot of '{}' has nq = 23: the config names another robot than the run's\n",
            copy.join("timeseries.csv").display(),
            copy.join("config.toml").display()
        ),
    );
}
