//! In a real terminal, progress bars go away and the results stay: `reproduce` and `run` under a
//! pseudo-terminal (`script`), their bytes replayed by a terminal emulator (`vt100`) of the same
//! size, leave no line of a progress bar on the screen or in its scrollback, and one result line
//! per stack, at a wide and at a narrow, short terminal (bars wrap, and reproduce's seven lines do
//! not fit); and a sweep's one bar. Without a terminal the output is plain lines.

mod common;

use std::process::{Command, Stdio};

/// The command's output bytes in a pseudo-terminal of `cols` × `rows`.
fn in_terminal(args: &[&str], cols: u16, rows: u16) -> Vec<u8> {
    let quote = |s: &str| format!("'{}'", s.replace('\'', r"'\''"));
    let mut line = format!(
        "stty cols {cols} rows {rows}; exec {}",
        quote(env!("CARGO_BIN_EXE_floatsim"))
    );
    for a in args {
        line.push(' ');
        line.push_str(&quote(a));
    }
    let o = Command::new("script")
        .args(["-qec", &line, "/dev/null"])
        .env("TERM", "xterm-256color")
        .stdin(Stdio::null())
        .output()
        .expect("script (util-linux) runs");
    assert!(
        o.status.success(),
        "floatsim {args:?} in a terminal: {:?}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout)
    );
    o.stdout
}

/// Every line the terminal shows once the command ended, the scrollback's first: rows that the
/// terminal wrapped are joined into the line they were written as.
fn final_screen(bytes: &[u8], cols: u16, rows: u16) -> Vec<String> {
    let size = |n: u16| std::num::NonZeroU16::new(n).expect("a terminal has rows and columns");
    let mut parser = vt100::Parser::new(size(rows), size(cols), 10_000);
    parser.process(bytes);
    let screen = parser.screen_mut();
    let mut physical: Vec<(String, bool)> = Vec::new();
    screen.set_scrollback(usize::MAX);
    for offset in (1..=screen.scrollback()).rev() {
        screen.set_scrollback(offset);
        let row = screen.rows(0, cols).next().unwrap_or_default();
        physical.push((row, screen.row_wrapped(0)));
    }
    screen.set_scrollback(0);
    for (i, row) in screen.rows(0, cols).enumerate() {
        physical.push((row, screen.row_wrapped(i as u16)));
    }
    let mut lines = vec![String::new()];
    for (text, wrapped) in physical {
        lines.last_mut().expect("one line").push_str(&text);
        if !wrapped {
            lines.push(String::new());
        }
    }
    lines.retain(|l| !l.trim().is_empty());
    lines
}

/// A line of floatsim's progress bars: their ETA, or a run's state in the queue or in time.
fn is_progress(line: &str) -> bool {
    line.contains("ETA") || line.contains("queued") || line.contains("sim s")
}

fn assert_no_progress(lines: &[String], what: &str) {
    let left: Vec<&String> = lines.iter().filter(|l| is_progress(l)).collect();
    assert!(
        left.is_empty(),
        "{what}: progress lines left on the screen: {left:#?}\nwhole screen:\n{}",
        lines.join("\n")
    );
}

fn reproduce_at(cols: u16, rows: u16) {
    let tmp = common::tempdir();
    let out = tmp.path().join("r");
    let bytes = in_terminal(
        &[
            "reproduce",
            "--duration",
            "0.5",
            "--no-images",
            "--out",
            out.to_str().unwrap(),
        ],
        cols,
        rows,
    );
    let lines = final_screen(&bytes, cols, rows);
    let what = format!("reproduce at {cols}×{rows}");
    assert_no_progress(&lines, &what);
    for spec in floatsim::runs::reproduce::STACKS {
        let results: Vec<&String> = lines
            .iter()
            .filter(|l| l.starts_with(&format!("{} ", spec.name)))
            .collect();
        assert_eq!(
            results.len(),
            1,
            "{what}: one result line for {}:\n{}",
            spec.name,
            lines.join("\n")
        );
    }
}

fn run_at(cols: u16, rows: u16) {
    let tmp = common::tempdir();
    let out = tmp.path().join("r");
    let bytes = in_terminal(
        &[
            "run",
            "--duration",
            "0.5",
            "--no-images",
            "--out",
            out.to_str().unwrap(),
        ],
        cols,
        rows,
    );
    let lines = final_screen(&bytes, cols, rows);
    let what = format!("run at {cols}×{rows}");
    assert_no_progress(&lines, &what);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let stack = summary["stack"].as_str().unwrap();
    let results = lines
        .iter()
        .filter(|l| l.starts_with(&format!("{stack}: ")))
        .count();
    assert_eq!(results, 1, "{what}: one result line:\n{}", lines.join("\n"));
}

#[test]
fn a_sweep_leaves_its_result_line_and_no_progress_line() {
    let tmp = common::tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(
        &spec,
        "[base]\nduration = 0.2\nimages = false\n\n[axes]\nyaw_target = [0.6, 0.8]\n",
    )
    .unwrap();
    let out = tmp.path().join("s");
    let (cols, rows) = (60, 6);
    let bytes = in_terminal(
        &[
            "sweep",
            spec.to_str().unwrap(),
            "--jobs",
            "2",
            "--out",
            out.to_str().unwrap(),
        ],
        cols,
        rows,
    );
    let lines = final_screen(&bytes, cols, rows);
    assert_no_progress(&lines, "sweep at 60×6");
    let results = lines
        .iter()
        .filter(|l| l.starts_with("2 runs: 2 done"))
        .count();
    assert_eq!(results, 1, "one result line:\n{}", lines.join("\n"));
}

#[test]
fn reproduce_leaves_one_result_line_per_stack_and_no_progress_line() {
    reproduce_at(150, 30);
    reproduce_at(50, 5);
}

#[test]
fn run_leaves_its_result_line_and_no_progress_line() {
    run_at(150, 30);
    run_at(40, 4);
}

#[test]
fn without_a_terminal_the_output_is_plain_lines() {
    let tmp = common::tempdir();
    let out = tmp.path().join("r");
    let o = common::floatsim(&[
        "run",
        "--duration",
        "0.2",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    for (name, text) in [
        ("stdout", common::stdout(&o)),
        ("stderr", common::stderr(&o)),
    ] {
        assert!(
            !text.contains('\x1b') && !text.contains('\r') && !text.lines().any(is_progress),
            "{name} holds terminal control or progress: {text:?}"
        );
    }
    assert_eq!(
        common::stdout(&o).lines().count(),
        3,
        "the directory, the result line, the speed: {}",
        common::stdout(&o)
    );
}
