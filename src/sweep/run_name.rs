//! The name of a sweep's run, as `plan.json` gives it: the one part of a path under `runs/` that
//! comes from a file, so it is checked before it is joined to anything.

/// The longest run name [bytes] (what the spec's expansion makes at most).
pub const MAX_RUN_NAME: usize = 120;

/// Checks `name`, the name of run `index`: its zero-padded index first (`0007-...`, so that no
/// two runs share a directory), then letters, digits, `.`, `-`, `=` and `_` only, so that it is
/// one plain directory inside `runs/` (never `..`, a `/`, or an absolute path).
pub fn check(index: usize, name: &str) -> Result<(), String> {
    let prefix = format!("{index:04}");
    if let Some((at, c)) = name
        .char_indices()
        .find(|(_, c)| !(c.is_ascii_alphanumeric() || ".-=_".contains(*c)))
    {
        return Err(format!(
            "run {index}: name '{}' has '{}' at byte {at}: a run's name is letters, digits, '.', '-', '=' and '_' (one directory inside runs/)",
            name.escape_debug(),
            c.escape_debug()
        ));
    }
    if name.len() > MAX_RUN_NAME {
        return Err(format!(
            "run {index}: name '{name}' is longer than {MAX_RUN_NAME} bytes"
        ));
    }
    if !(name == prefix || name.starts_with(&format!("{prefix}-"))) {
        return Err(format!(
            "run {index}: name '{name}' does not start with its index '{prefix}'"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_planned_name_passes() {
        check(7, "0007-yaw_target=0.6-seed=1").unwrap();
        check(12345, "12345").unwrap();
    }

    #[test]
    fn paths_out_of_runs_are_refused() {
        for (name, what) in [
            ("../../x", "has '/' at byte 2"),
            ("0000-/etc", "has '/' at byte 5"),
            ("/tmp/x", "has '/' at byte 0"),
            ("0000-a\0", "has '\\0' at byte 6"),
        ] {
            let e = check(0, name).unwrap_err();
            assert!(e.contains(what), "{name}: {e}");
        }
        let e = check(0, "..").unwrap_err();
        assert!(e.contains("does not start with its index '0000'"), "{e}");
        let e = check(1, "0000-a").unwrap_err();
        assert!(e.contains("does not start with its index '0001'"), "{e}");
        let e = check(0, "").unwrap_err();
        assert!(e.contains("does not start with its index"), "{e}");
    }
}
