//! A value written into `sweep.sbatch`, quoted for the reader of its place or refused.
//!
//! The script has two readers: sbatch parses the `#SBATCH` lines itself (a double-quoted value,
//! `\` escaping the next character, an unquoted `#` ending the line's options), and bash runs
//! the rest. No quoting carries a line break or a NUL through either, so those are refused,
//! with every other control character.

/// Where in the script a value goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// A word of the command bash runs.
    Shell,
    /// The value of an `#SBATCH --option=VALUE` line.
    Directive,
    /// `#SBATCH --output`'s directory, followed by the file name `pattern` as written (its `%A`
    /// and `%a` for sbatch to expand): a `%` of the directory is doubled, and one with a
    /// backslash is refused, since sbatch then expands no pattern at all.
    OutputIn {
        /// The log file's name pattern, such as `%A_%a.out`.
        pattern: &'static str,
    },
}

/// `value` quoted for `place`, or why it cannot be: `what` names it (`--out`, `--partition`).
pub fn quoted(what: &str, value: &str, place: Place) -> Result<String, String> {
    for (at, c) in value.char_indices() {
        if c.is_control() {
            let name = match c {
                '\n' => "a newline".to_string(),
                '\r' => "a carriage return".to_string(),
                '\0' => "a NUL".to_string(),
                '\t' => "a tab".to_string(),
                other => format!("the control character U+{:04X}", other as u32),
            };
            return Err(format!(
                "{what} '{}' has {name} at byte {at}: no quoting carries it through sweep.sbatch's lines; choose a value without control characters",
                value.escape_debug()
            ));
        }
        let output = matches!(place, Place::OutputIn { .. });
        if c == '\\' && output {
            return Err(format!(
                "{what} '{value}' has a backslash at byte {at}: sbatch would then not expand %A and %a in the tasks' log names; choose a directory without one"
            ));
        }
    }
    let directive = |value: &str, pattern: &str| {
        let mut s = String::from("\"");
        for c in value.chars() {
            match c {
                '"' | '\\' => {
                    s.push('\\');
                    s.push(c);
                }
                '%' if !pattern.is_empty() => s.push_str("%%"),
                c => s.push(c),
            }
        }
        if !pattern.is_empty() {
            s.push('/');
            s.push_str(pattern);
        }
        s.push('"');
        s
    };
    Ok(match place {
        Place::Shell => format!("'{}'", value.replace('\'', "'\\''")),
        Place::Directive => directive(value, ""),
        Place::OutputIn { pattern } => directive(value, pattern),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_breaks_nuls_and_control_characters_are_refused_by_position() {
        for (value, name) in [
            ("a\nb", "a newline at byte 1"),
            ("ab\rc", "a carriage return at byte 2"),
            ("\0", "a NUL at byte 0"),
            ("x\ty", "a tab at byte 1"),
            ("x\u{1b}[0m", "the control character U+001B at byte 1"),
        ] {
            for place in [
                Place::Shell,
                Place::Directive,
                Place::OutputIn { pattern: "%a" },
            ] {
                let e = quoted("--out", value, place).unwrap_err();
                assert!(e.contains(name), "{e}");
                assert!(e.starts_with("--out '"), "{e}");
            }
        }
    }

    #[test]
    fn shell_words_are_single_quoted() {
        assert_eq!(
            quoted("x", "a'b $(c)", Place::Shell).unwrap(),
            "'a'\\''b $(c)'"
        );
    }

    #[test]
    fn directive_values_escape_quotes_and_backslashes_and_output_doubles_percent() {
        assert_eq!(
            quoted("x", "a \"b\" \\ #%", Place::Directive).unwrap(),
            "\"a \\\"b\\\" \\\\ #%\""
        );
        let log = Place::OutputIn {
            pattern: "%A_%a.out",
        };
        assert_eq!(
            quoted("x", "/a b/50%", log).unwrap(),
            "\"/a b/50%%/%A_%a.out\""
        );
        let e = quoted("--out", "/a\\b", log).unwrap_err();
        assert!(e.contains("a backslash at byte 2"), "{e}");
    }
}
