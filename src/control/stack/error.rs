//! StackError: what is wrong with a stack expression and where, shown with a caret under it.

use super::limits::{MAX_DEPTH, MAX_LENGTH, MAX_WEIGHT};
use super::vocabulary::Vocabulary;

/// At most this many characters of the expression are shown around an error's caret.
const SHOWN: usize = 60;

/// What is wrong with a stack expression; [`StackError`] adds where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StackErrorKind {
    /// The expression has no tokens.
    #[error("empty stack expression")]
    Empty,
    /// A character that starts no token.
    #[error("unexpected character '{0}'")]
    UnexpectedCharacter(char),
    /// A numeric literal that `f64` parsing rejects, e.g. `1e` or `1.2.3`.
    #[error("invalid number '{0}'")]
    InvalidNumber(String),
    /// A weight that is negative (including `-0`), above [`MAX_WEIGHT`], infinite or NaN.
    #[error("weight must be between 0 and {MAX_WEIGHT:e}, got {}", crate::input::shown(*.0))]
    InvalidWeight(f64),
    /// A token where another was required.
    #[error("expected {expected} but found {found}")]
    Expected {
        /// What the grammar allows here.
        expected: &'static str,
        /// The token found, quoted, or `end of expression`.
        found: String,
    },
    /// A `(` without its `)`; the span is the `(`.
    #[error("unclosed '('")]
    UnclosedParenthesis,
    /// A `)` without its `(`.
    #[error("unmatched ')'")]
    UnmatchedParenthesis,
    /// Input left after a complete stack.
    #[error("unexpected {found} after a complete stack (expected '+', '/', '<<' or the end)")]
    TrailingInput {
        /// The first leftover token, quoted.
        found: String,
    },
    /// More nested parentheses than the parser accepts.
    #[error("parentheses nested deeper than {MAX_DEPTH}")]
    TooDeep,
    /// A longer expression than the parser accepts.
    #[error("stack expression of {0} bytes is longer than the {MAX_LENGTH} accepted")]
    TooLong(usize),
    /// A task-part name that is no task.
    #[error("unknown task '{name}'")]
    UnknownTask {
        /// The offending name.
        name: String,
        /// The names that would be valid.
        valid: Vocabulary,
    },
    /// A constraint-part name that is no constraint.
    #[error("unknown constraint '{name}'")]
    UnknownConstraint {
        /// The offending name.
        name: String,
        /// The names that would be valid.
        valid: Vocabulary,
    },
    /// A constraint name in the task part.
    #[error("'{name}' is a constraint, not a task (insert constraints with '<<')")]
    ConstraintAsTask {
        /// The offending name.
        name: String,
        /// The names that would be valid.
        valid: Vocabulary,
    },
    /// A task name in the constraint part.
    #[error("'{name}' is a task, not a constraint")]
    TaskAsConstraint {
        /// The offending name.
        name: String,
        /// The names that would be valid.
        valid: Vocabulary,
    },
    /// A task used twice.
    #[error("duplicate task '{name}' (first used at position {first})")]
    DuplicateTask {
        /// The repeated name.
        name: String,
        /// Byte offset of its first use.
        first: usize,
    },
    /// A constraint inserted twice.
    #[error("duplicate constraint '{name}' (first used at position {first})")]
    DuplicateConstraint {
        /// The repeated name.
        name: String,
        /// Byte offset of its first use.
        first: usize,
    },
    /// `(A / B) + C`: a level would contain levels.
    #[error("hard priority '/' inside a soft sum '+' (a level cannot contain levels)")]
    HardPriorityInSoftSum,
    /// `0.5*(A / B)`: weights scale tasks within one level.
    #[error("a weight cannot scale a hard priority '/' (weights act within one level)")]
    HardPriorityInWeight,
    /// `A << (B / C)`.
    #[error("hard priority '/' between constraints (join constraints with '+')")]
    HardPriorityInConstraints,
    /// `A << 0.5*B`.
    #[error("constraints take no weight")]
    WeightOnConstraint,
    /// `(A << B) / C` or `A << (B << C)`: constraints apply to the whole stack.
    #[error("'<<' inside a group (constraints apply to the whole stack: write (A / B) << C)")]
    NestedInsert,
}

impl StackErrorKind {
    /// The vocabulary to list after the caret, for errors about names.
    fn vocabulary(&self) -> Option<&Vocabulary> {
        match self {
            StackErrorKind::UnknownTask { valid, .. }
            | StackErrorKind::UnknownConstraint { valid, .. }
            | StackErrorKind::ConstraintAsTask { valid, .. }
            | StackErrorKind::TaskAsConstraint { valid, .. } => Some(valid),
            _ => None,
        }
    }
}

/// A rejected stack expression: what is wrong ([`StackErrorKind`]), the expression, and where.
///
/// `position` and `length` are 0-based byte offsets into `expression`. Display shows the message, the
/// expression, a caret line under the offending token and, for name errors, the valid names:
///
/// ```text
/// unknown task 'VZ' at position 1 in stack expression:
///   (VZ / P) << (CMC + JOINTS)
///    ^^
/// valid tasks: VS, P; valid constraints: CMC, JOINTS, CONT
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", render(.kind, .expression, *.position, *.length))]
pub struct StackError {
    /// What is wrong.
    pub kind: StackErrorKind,
    /// The whole expression as given.
    pub expression: String,
    /// Byte offset where the offending token starts (the expression's length at its end).
    pub position: usize,
    /// Byte length of the offending token (0 at the end of the expression).
    pub length: usize,
}

fn render(kind: &StackErrorKind, expression: &str, position: usize, length: usize) -> String {
    if let StackErrorKind::TooLong(_) = kind {
        // No caret: the point is that the expression is too long to show.
        return kind.to_string();
    }
    // Columns count characters, not bytes, so the caret lines up under non-ASCII input too; layout
    // characters become spaces to keep the expression on one line. A long expression is shown
    // as a window around the error.
    let chars: Vec<char> = expression.chars().collect();
    let column = expression
        .get(..position)
        .map_or(chars.len(), |s| s.chars().count());
    let width = expression
        .get(position..position + length)
        .map_or(0, |s| s.chars().count())
        .max(1);
    let from = column.saturating_sub(SHOWN);
    let to = (column + width + SHOWN).min(chars.len());
    let mut shown: String = if from > 0 {
        "…".into()
    } else {
        String::new()
    };
    let column = column - from + shown.chars().count();
    shown.extend(
        chars[from..to]
            .iter()
            .map(|&c| if c.is_whitespace() { ' ' } else { c }),
    );
    if to < chars.len() {
        shown.push('…');
    }
    let width = width.min(2 * SHOWN);
    let mut text = format!(
        "{kind} at position {position} in stack expression:\n  {shown}\n  {}{}",
        " ".repeat(column),
        "^".repeat(width)
    );
    if let Some(vocabulary) = kind.vocabulary() {
        text.push('\n');
        text.push_str(&vocabulary.to_string());
    }
    text
}
