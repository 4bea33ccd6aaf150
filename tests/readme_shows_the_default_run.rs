//! The README's "Two commands" shows the result line of the default `floatsim run` as the current
//! binary prints it (the physics repeats bit for bit, and the line leaves the speed to the next
//! line), so what it says about contacts and the commanded-vs-measured gap cannot drift.

mod common;

/// The lines of README.md's `default run` block, inside its code fence.
fn readme_block() -> String {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let begin = readme
        .find("<!-- default run: begin")
        .expect("README has the default run markers");
    let body = &readme[begin..];
    let body = &body[body.find('\n').unwrap() + 1..];
    let block = &body[..body.find("<!-- default run: end -->").expect("end marker")];
    block
        .lines()
        .filter(|l| !l.starts_with("```"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_readme_shows_the_default_runs_result_line() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&["run", "--no-images", "--out", out.to_str().unwrap()]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    let stdout = common::stdout(&o);
    let line = stdout
        .lines()
        .nth(1)
        .expect("a result line after the directory");
    assert!(
        readme_block() == line,
        "README.md's default run line is stale; put this between its default run markers:\n{line}"
    );
    // What the paragraph around it says of this run.
    assert!(
        line.contains("⚠ self-contact") && line.contains("⚠ commanded base"),
        "{line}"
    );
}
