//! Every duration or speed the README states about wall-clock time comes from a generated block
//! (between `<!-- NAME: begin … -->` and `<!-- NAME: end -->`, whose begin marker names the
//! command that writes it and the test that checks it), or is a ratio (`1.5–2×`, `49 %`), or a
//! range measured on the project's machine kind with the command that measures it named beside
//! it. Absolute times from one machine go stale on the next: the README once said "about 45 s"
//! where a machine of the same kind took 98 s.

/// Words that make a sentence about wall-clock time rather than simulated time.
const WALL_CLOCK: &[&str] = &[
    "wall time",
    "wall-clock",
    "took",
    "takes about",
    "take about",
    "cores",
    "real time",
    "real-time",
    "machine",
    "faster",
    "slower",
    "per frame",
    "here",
];

/// The README's text with its generated blocks left out, and the begin markers found.
fn without_generated_blocks(readme: &str) -> (String, Vec<String>) {
    let mut text = String::new();
    let mut markers = Vec::new();
    let mut inside: Option<String> = None;
    for line in readme.lines() {
        let trimmed = line.trim();
        if let Some(name) = &inside {
            if trimmed.starts_with(&format!("<!-- {name}: end")) {
                inside = None;
            }
            continue;
        }
        if let Some(rest) = trimmed.strip_prefix("<!-- ") {
            if let Some((name, after)) = rest.split_once(": begin") {
                markers.push(format!("{name}:{after}"));
                inside = Some(name.to_string());
                continue;
            }
        }
        text.push_str(line);
        text.push('\n');
    }
    assert!(
        inside.is_none(),
        "a generated block of README.md has no end marker"
    );
    (text, markers)
}

/// The sentences of `text`: paragraphs joined, split at sentence ends; table rows and code
/// lines one each.
fn sentences(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for paragraph in text.split("\n\n") {
        for block in paragraph.split("\n|").map(|b| b.replace('\n', " ")) {
            out.extend(
                block
                    .split(". ")
                    .map(|s| s.trim().to_string())
                    .filter(|s| !s.is_empty()),
            );
        }
    }
    out
}

/// The time figures of a sentence: a number (or range) and a unit of time.
fn time_figures(sentence: &str) -> Vec<String> {
    let units = ["µs", "ms", "s", "min", "minutes", "seconds", "h", "hours"];
    let chars: Vec<char> = sentence.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let starts = chars[i].is_ascii_digit() && (i == 0 || !chars[i - 1].is_alphanumeric());
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len() && (chars[j].is_ascii_digit() || "., –-".contains(chars[j])) {
            j += 1;
        }
        let rest: String = chars[j..].iter().collect();
        let number: String = chars[i..j].iter().collect();
        let unit = units.iter().find(|u| {
            rest.starts_with(*u)
                && !rest[u.len()..]
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_alphanumeric())
        });
        if let Some(u) = unit {
            out.push(format!("{}{u}", number.trim_start()));
        }
        i = j.max(i + 1);
    }
    out
}

/// Why a sentence's wall-clock figures are not allowed, if they are not.
fn violation(sentence: &str) -> Option<String> {
    let lower = sentence.to_lowercase();
    // Whole words only: "where" is not "here".
    let has_word = |w: &str| {
        lower.match_indices(w).any(|(i, _)| {
            let before = lower[..i].chars().next_back();
            let after = lower[i + w.len()..].chars().next();
            !before.is_some_and(char::is_alphanumeric) && !after.is_some_and(char::is_alphanumeric)
        })
    };
    if !WALL_CLOCK.iter().any(|w| has_word(w)) {
        return None;
    }
    let figures = time_figures(sentence);
    if figures.is_empty() {
        return None;
    }
    // A range measured on the machine kind, with the command that measures it.
    let ranged = figures.iter().all(|f| f.contains('–'));
    let measured_by = sentence.contains("`floatsim ");
    if ranged && measured_by {
        return None;
    }
    Some(format!("{figures:?} in: {sentence}"))
}

#[test]
fn every_wall_clock_figure_of_the_readme_is_generated_a_ratio_or_a_measured_range() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let (text, markers) = without_generated_blocks(&readme);
    let bad: Vec<String> = sentences(&text)
        .iter()
        .filter_map(|s| violation(s))
        .collect();
    assert!(
        bad.is_empty(),
        "README.md states wall-clock times from one machine; give a ratio (`1.1×`), a range measured on this machine kind with the `floatsim …` command that measures it, or a generated block:\n{}",
        bad.join("\n")
    );
    assert!(!markers.is_empty(), "README.md has generated blocks");
    for m in &markers {
        let test = m
            .split_whitespace()
            .find(|w| w.starts_with("tests/") && w.ends_with(".rs"))
            .unwrap_or_else(|| panic!("the generated block '{m}' names the test that checks it"));
        assert!(
            m.contains("floatsim "),
            "the generated block '{m}' names the command that writes it"
        );
        let name = m.split(':').next().unwrap_or_default();
        let source = std::fs::read_to_string(format!("{}/{test}", env!("CARGO_MANIFEST_DIR")))
            .unwrap_or_else(|e| panic!("{test}, named by the block '{m}': {e}"));
        assert!(
            source.contains(&format!("<!-- {name}: begin")),
            "{test} checks the block '{name}'"
        );
    }
}

#[test]
fn the_checker_flags_an_absolute_wall_time_and_accepts_ratios_and_simulated_times() {
    for bad in [
        "It runs the six stacks (about 45 s on 2 cores)",
        "The default 180° yaw (`floatsim reorient`, 44 s of wall time here) uses the cabin",
        "A sweep of 8 runs takes about 10 s",
        "it took 98 s",
    ] {
        assert!(violation(bad).is_some(), "flagged: {bad}");
    }
    for good in [
        "Absolute times vary 1.5–2× between machines of the same kind",
        "a control tick takes about 0.8× one physics step",
        "at 121 s the pattern is in view and `VS` takes over, bending the torso to take it",
        "the visual error is below 2 px from 142.8 s (1.3 px at 150 s)",
        "zero gravity and RK4 at 1 ms whatever the file says",
        "the pattern on the wall behind the robot; from 142.8 s",
        "40–100 s of wall time on this machine kind (`floatsim bench` times it)",
    ] {
        assert_eq!(violation(good), None, "accepted: {good}");
    }
    assert_eq!(
        time_figures("from 27.5 s, 1 ms steps, 45–98 s, 2 px, 3 sites"),
        ["27.5 s", "1 ms", "45–98 s"]
    );
}
