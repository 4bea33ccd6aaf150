//! Vocabulary: the task and constraint names a stack expression may use.

use std::fmt;

/// The names a stack expression may use: task names (before `<<`) and constraint names (after it).
///
/// A name listed in both is read as a task in the task part and as a constraint in the constraint part.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Vocabulary {
    /// Valid task names, e.g. `VS`, `P`.
    pub tasks: Vec<String>,
    /// Valid constraint names, e.g. `CMC`, `JOINTS`, `CONT`.
    pub constraints: Vec<String>,
}

impl Vocabulary {
    /// Vocabulary from task and constraint names, e.g. `Vocabulary::new(&["VS", "P"], &["CMC", "JOINTS"])`.
    pub fn new(tasks: &[&str], constraints: &[&str]) -> Self {
        Vocabulary {
            tasks: tasks.iter().map(|s| s.to_string()).collect(),
            constraints: constraints.iter().map(|s| s.to_string()).collect(),
        }
    }

    pub(super) fn is_task(&self, name: &str) -> bool {
        self.tasks.iter().any(|t| t == name)
    }

    pub(super) fn is_constraint(&self, name: &str) -> bool {
        self.constraints.iter().any(|c| c == name)
    }
}

impl fmt::Display for Vocabulary {
    /// `valid tasks: VS, P; valid constraints: CMC, JOINTS, CONT`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn list(names: &[String]) -> String {
            if names.is_empty() {
                "(none)".to_string()
            } else {
                names.join(", ")
            }
        }
        write!(
            f,
            "valid tasks: {}; valid constraints: {}",
            list(&self.tasks),
            list(&self.constraints)
        )
    }
}
