//! One verdict per run, said first: the result line of `floatsim run` and the first row of its
//! report's results table both start with what a reader must not miss, in the same words. The
//! default stack's legs touch from about 4 s and push each other, and the commanded base then
//! parts from the ground truth: both are named, with when, and the cause.

mod common;

#[test]
fn the_result_line_and_the_report_name_the_contacts_and_the_gap_they_caused() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--duration",
        "8",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    let stdout = common::stdout(&o);
    let line = stdout.lines().nth(1).expect("the result line");
    let verdict = line
        .strip_prefix("(VS / P) << (CMC + JOINTS): ")
        .and_then(|rest| rest.split("; visual error").next())
        .unwrap_or_else(|| panic!("the line starts with the stack and its verdict: {line}"));
    for what in [
        "⚠ self-contact from 3.9 s for ",
        "(physical: they pushed each other)",
        "1 pair: LLowLeg|RThighLowLeg",
        "⚠ commanded base up to ",
        "the self-contacts pushed the links, forces the controller's model does not know (SCA keeps the links apart: --stack \"(VS / P) << (CMC + JOINTS + SCA)\")",
    ] {
        assert!(verdict.contains(what), "'{what}' in: {verdict}");
    }
    let s = common::summary(&out);
    let gap = s["max_base_orientation_error_deg"].as_f64().unwrap();
    assert!(
        verdict.contains(&format!("up to {gap:.1}° from the ground truth")),
        "{gap} in: {verdict}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let first_row = report
        .lines()
        .skip_while(|l| !l.starts_with("## Results"))
        .find(|l| l.starts_with("| ") && !l.starts_with("|  |") && !l.starts_with("|---"))
        .expect("the results table has rows");
    assert_eq!(
        first_row.replace("\\|", "|"),
        format!("| verdict | {verdict} |"),
        "the report's results table starts with the same verdict"
    );
}
