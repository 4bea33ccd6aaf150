//! The README reads as written: no file was spliced into an inline code span (an include step
//! once replaced a placeholder inside one), so no span outside fenced blocks holds a line break
//! followed by a comment, a blank line, or a `#` comment after its first word.

fn spliced_spans(text: &str) -> Vec<String> {
    let mut prose = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            prose.push('\n');
            continue;
        }
        if !fenced {
            prose.push_str(line);
        }
        prose.push('\n');
    }
    let mut bad = Vec::new();
    let mut rest = prose.as_str();
    while let Some(a) = rest.find('`') {
        let after = &rest[a + 1..];
        let Some(b) = after.find('`') else { break };
        let span = &after[..b];
        let comment_after_word = span
            .split_once(' ')
            .is_some_and(|(first, tail)| !first.is_empty() && tail.starts_with("# "));
        if span.contains("\n#")
            || span.contains("\n\n")
            || span.contains("\n ") && span.contains('#')
            || comment_after_word
        {
            bad.push(span.chars().take(60).collect());
        }
        rest = &after[b + 1..];
    }
    bad
}

#[test]
fn no_inline_code_span_holds_a_spliced_file() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let bad = spliced_spans(&readme);
    assert!(
        bad.is_empty(),
        "inline code spans with a file spliced in: {bad:?}"
    );
}

#[test]
fn the_check_finds_the_splice_it_is_for() {
    let spliced = "Run `floatsim sweep # A small sweep: two yaw targets,\n# 2 s each\n\nrepeats = 2\n.toml [--out DIR]` to sweep.\n";
    assert_eq!(spliced_spans(spliced).len(), 1);
    assert!(spliced_spans("Run `floatsim sweep SPEC.toml [--out DIR]` and `a\nb`.\n").is_empty());
}
