//! The stack of tasks and constraints, in the paper's Math-of-Tasks notation (Sect. III-A, eqs. 9–11).
//!
//! OpenSoT `AutoStack` meanings: `+` is soft priority (a weighted sum within one level), `/` is hard
//! priority (level k keeps levels < k optimal), `<<` inserts constraints into every level. The paper's
//! stacks read `VS << (CMC + JOINTS)` (eq. 9), `VS << (CONT + JOINTS)` (eq. 10) and
//! `(VS / P) << (CMC + JOINTS)` (eq. 11). This module knows names only; what `VS` means is the
//! controller's business.

mod error;
mod expr;
mod limits;
mod vocabulary;

use std::fmt;

pub use error::{StackError, StackErrorKind};
pub use expr::parse;
pub use vocabulary::Vocabulary;

/// A task name with its soft-priority weight: the term `weight * name` of a level's sum.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightedTask {
    /// Task name, e.g. `VS`.
    pub name: String,
    /// Scalar weight ≥ 0 on the task's cost `‖J q̇ − v_r‖²_W` (dimensionless, default 1).
    pub weight: f64,
}

impl WeightedTask {
    /// `name` with weight 1.
    pub fn new(name: impl Into<String>) -> Self {
        WeightedTask {
            name: name.into(),
            weight: 1.0,
        }
    }

    /// `weight * name`.
    pub fn weighted(name: impl Into<String>, weight: f64) -> Self {
        WeightedTask {
            name: name.into(),
            weight,
        }
    }
}

impl fmt::Display for WeightedTask {
    /// `P`, or `0.5*P` when the weight is not 1; `{}` prints the shortest text that parses back exactly.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.weight == 1.0 {
            write!(f, "{}", self.name)
        } else {
            write!(f, "{}*{}", self.weight, self.name)
        }
    }
}

/// One hard-priority level: tasks in soft priority, `T₁ + T₂`, minimised as one weighted sum.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Level {
    /// The level's tasks, in the order written.
    pub tasks: Vec<WeightedTask>,
}

impl Level {
    /// An empty level; add tasks with [`Level::task`] or [`Level::weighted_task`].
    pub fn new() -> Self {
        Level::default()
    }

    /// Adds task `name` with weight 1.
    pub fn task(mut self, name: impl Into<String>) -> Self {
        self.tasks.push(WeightedTask::new(name));
        self
    }

    /// Adds the term `weight * name`.
    pub fn weighted_task(mut self, name: impl Into<String>, weight: f64) -> Self {
        self.tasks.push(WeightedTask::weighted(name, weight));
        self
    }
}

impl fmt::Display for Level {
    /// `0.5*VS + P`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, task) in self.tasks.iter().enumerate() {
            if i > 0 {
                f.write_str(" + ")?;
            }
            write!(f, "{task}")?;
        }
        Ok(())
    }
}

/// A stack `S = (L₀ / L₁ / …) << (C₁ + C₂ + …)`: levels in decreasing hard priority, and the
/// constraints every level is subject to.
///
/// Build with methods, `Stack::new().level(Level::new().task("VS")).level(Level::new().task("P"))
/// .subject_to("CMC").subject_to("JOINTS")`, or parse text with [`Stack::parse`]. `Display` prints the
/// canonical text, and `parse(&stack.to_string(), ..)` gives the stack back exactly.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Stack {
    /// Levels, highest priority first.
    pub levels: Vec<Level>,
    /// Constraint names, inserted into every level, in the order written.
    pub constraints: Vec<String>,
}

impl Stack {
    /// An empty stack.
    pub fn new() -> Self {
        Stack::default()
    }

    /// Appends `level` below the existing ones (`self / level`).
    pub fn level(mut self, level: Level) -> Self {
        self.levels.push(level);
        self
    }

    /// Inserts a constraint into every level (`self << constraint`).
    pub fn subject_to(mut self, constraint: impl Into<String>) -> Self {
        self.constraints.push(constraint.into());
        self
    }

    /// Parses Math-of-Tasks text, e.g. `(VS / P) << (CMC + JOINTS)`; see [`parse`].
    pub fn parse(expression: &str, vocabulary: &Vocabulary) -> Result<Self, StackError> {
        parse(expression, vocabulary)
    }

    /// All tasks, highest level first.
    pub fn tasks(&self) -> impl Iterator<Item = &WeightedTask> {
        self.levels.iter().flat_map(|level| level.tasks.iter())
    }
}

impl fmt::Display for Stack {
    /// Canonical text: `VS << JOINTS`, `VS << (CMC + JOINTS)`, `(VS / P) << (CMC + JOINTS)`, `VS / P`.
    ///
    /// The task part is parenthesised iff it has more than one task and constraints follow; the
    /// constraint part iff it has more than one constraint. `+` binds tighter than `/`, so levels
    /// never need their own parentheses.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let grouped = self.tasks().count() > 1 && !self.constraints.is_empty();
        if grouped {
            f.write_str("(")?;
        }
        for (i, level) in self.levels.iter().enumerate() {
            if i > 0 {
                f.write_str(" / ")?;
            }
            write!(f, "{level}")?;
        }
        if grouped {
            f.write_str(")")?;
        }
        if self.constraints.is_empty() {
            return Ok(());
        }
        f.write_str(" << ")?;
        if self.constraints.len() > 1 {
            write!(f, "({})", self.constraints.join(" + "))
        } else {
            f.write_str(&self.constraints[0])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn paper() -> Vocabulary {
        Vocabulary::new(&["VS", "P"], &["CMC", "JOINTS", "CONT"])
    }

    fn parse_ok(expression: &str) -> Stack {
        match parse(expression, &paper()) {
            Ok(stack) => stack,
            Err(error) => panic!("{expression:?} should parse:\n{error}"),
        }
    }

    fn parse_err(expression: &str, vocabulary: &Vocabulary) -> StackError {
        match parse(expression, vocabulary) {
            Ok(stack) => panic!("{expression:?} should fail, parsed as {stack:?}"),
            Err(error) => error,
        }
    }

    #[test]
    fn parses_the_paper_stacks() {
        let vs = || Level::new().task("VS");
        assert_eq!(
            parse_ok("VS << JOINTS"),
            Stack::new().level(vs()).subject_to("JOINTS")
        );
        assert_eq!(
            parse_ok("VS << (CMC + JOINTS)"),
            Stack::new()
                .level(vs())
                .subject_to("CMC")
                .subject_to("JOINTS")
        );
        assert_eq!(
            parse_ok("(VS / P) << (CMC + JOINTS)"),
            Stack::new()
                .level(vs())
                .level(Level::new().task("P"))
                .subject_to("CMC")
                .subject_to("JOINTS")
        );
        assert_eq!(
            parse_ok("VS << (CONT + JOINTS)"),
            Stack::new()
                .level(vs())
                .subject_to("CONT")
                .subject_to("JOINTS")
        );
        assert_eq!(
            parse_ok("VS / P"),
            Stack::new().level(vs()).level(Level::new().task("P"))
        );
    }

    #[test]
    fn soft_binds_tighter_than_hard_and_hard_tighter_than_insert() {
        let vocabulary = Vocabulary::new(&["VS", "P", "P2"], &["CMC", "JOINTS"]);
        let expected = Stack::new()
            .level(Level::new().weighted_task("VS", 0.5).task("P"))
            .level(Level::new().task("P2"))
            .subject_to("CMC");
        for text in [
            "(0.5*VS + P) / P2 << CMC",
            "0.5*VS + P / P2 << CMC",
            "((0.5 * VS + P) / (P2)) << (CMC)",
            "(((0.5*VS + P) / P2) << CMC)",
        ] {
            assert_eq!(parse(text, &vocabulary).unwrap(), expected, "{text}");
        }
        assert_eq!(
            parse("VS << CMC + JOINTS", &vocabulary).unwrap(),
            parse("VS << (CMC + JOINTS)", &vocabulary).unwrap()
        );
    }

    #[test]
    fn reads_weights_in_every_spelling() {
        assert_eq!(parse_ok("2 * VS").levels[0].tasks[0].weight, 2.0);
        assert_eq!(parse_ok("1e-2*P").levels[0].tasks[0].weight, 0.01);
        assert_eq!(parse_ok(".5*P").levels[0].tasks[0].weight, 0.5);
        assert_eq!(parse_ok("0*P").levels[0].tasks[0].weight, 0.0);
        assert_eq!(parse_ok("2*0.25*P").levels[0].tasks[0].weight, 0.5);
    }

    #[test]
    fn distributes_a_weight_over_a_soft_group() {
        assert_eq!(
            parse_ok("0.5*(VS + 4*P) << CMC"),
            Stack::new()
                .level(
                    Level::new()
                        .weighted_task("VS", 0.5)
                        .weighted_task("P", 2.0)
                )
                .subject_to("CMC")
        );
    }

    #[test]
    fn chained_inserts_accumulate_constraints() {
        assert_eq!(
            parse_ok("VS << CMC << JOINTS"),
            parse_ok("VS << (CMC + JOINTS)")
        );
    }

    #[test]
    fn displays_the_canonical_notation() {
        for text in [
            "VS << JOINTS",
            "VS << (CMC + JOINTS)",
            "(VS / P) << (CMC + JOINTS)",
            "VS << (CONT + JOINTS)",
            "VS / P",
            "0.5*VS + P",
            "(0.5*VS + P) << CMC",
            "(0.01*VS / 2*P) << CONT",
        ] {
            assert_eq!(parse_ok(text).to_string(), text);
        }
        let built = Stack::new()
            .level(Level::new().task("VS"))
            .level(Level::new().task("P"))
            .subject_to("CMC")
            .subject_to("JOINTS");
        assert_eq!(built.to_string(), "(VS / P) << (CMC + JOINTS)");
    }

    #[test]
    fn parse_points_at_unknown_task() {
        let error = parse_err("(VZ / P) << (CMC + JOINTS)", &paper());
        assert_eq!((error.position, error.length), (1, 2));
        assert_eq!(
            error.to_string(),
            "unknown task 'VZ' at position 1 in stack expression:\n  (VZ / P) << (CMC + JOINTS)\n   ^^\nvalid tasks: VS, P; valid constraints: CMC, JOINTS, CONT"
        );
    }

    #[test]
    fn parse_points_at_unknown_constraint() {
        let error = parse_err("VS << (CMC + JOINT)", &paper());
        assert_eq!(
            error.to_string(),
            "unknown constraint 'JOINT' at position 13 in stack expression:\n  VS << (CMC + JOINT)\n               ^^^^^\nvalid tasks: VS, P; valid constraints: CMC, JOINTS, CONT"
        );
    }

    #[test]
    fn rejects_hard_priority_inside_a_soft_sum() {
        let vocabulary = Vocabulary::new(&["A", "B", "C"], &[]);
        let error = parse_err("(A / B) + C", &vocabulary);
        assert_eq!(error.kind, StackErrorKind::HardPriorityInSoftSum);
        assert_eq!(
            error.to_string(),
            "hard priority '/' inside a soft sum '+' (a level cannot contain levels) at position 3 in stack expression:\n  (A / B) + C\n     ^"
        );
        let error = parse_err("C + (A / B)", &vocabulary);
        assert_eq!(error.position, 7);
        let error = parse_err("0.5*(A / B)", &vocabulary);
        assert_eq!(
            (error.kind, error.position),
            (StackErrorKind::HardPriorityInWeight, 7)
        );
    }

    #[test]
    fn rejects_names_used_in_the_wrong_part() {
        let error = parse_err("CMC << JOINTS", &paper());
        assert!(matches!(
            error.kind,
            StackErrorKind::ConstraintAsTask { .. }
        ));
        assert_eq!(error.position, 0);
        assert!(error.to_string().starts_with(
            "'CMC' is a constraint, not a task (insert constraints with '<<') at position 0"
        ));
        let error = parse_err("VS << (CMC + P)", &paper());
        assert!(matches!(
            error.kind,
            StackErrorKind::TaskAsConstraint { .. }
        ));
        assert_eq!((error.position, error.length), (13, 1));
        assert!(error
            .to_string()
            .ends_with("\nvalid tasks: VS, P; valid constraints: CMC, JOINTS, CONT"));
    }

    #[test]
    fn rejects_duplicates() {
        let error = parse_err("VS / VS", &paper());
        assert_eq!(
            error.kind,
            StackErrorKind::DuplicateTask {
                name: "VS".into(),
                first: 0
            }
        );
        assert_eq!(error.position, 5);
        let error = parse_err("VS << (CMC + JOINTS + CMC)", &paper());
        assert_eq!(
            error.to_string(),
            "duplicate constraint 'CMC' (first used at position 7) at position 22 in stack expression:\n  VS << (CMC + JOINTS + CMC)\n                        ^^^"
        );
    }

    #[test]
    fn rejects_malformed_text_with_its_position() {
        let cases: &[(&str, StackErrorKind, usize)] = &[
            ("", StackErrorKind::Empty, 0),
            ("   ", StackErrorKind::Empty, 0),
            (
                "VS P",
                StackErrorKind::TrailingInput {
                    found: "'P'".into(),
                },
                3,
            ),
            ("(VS / P", StackErrorKind::UnclosedParenthesis, 0),
            ("VS / P)", StackErrorKind::UnmatchedParenthesis, 6),
            ("1e*VS", StackErrorKind::InvalidNumber("1e".into()), 0),
            ("1.2.3*VS", StackErrorKind::InvalidNumber("1.2.3".into()), 0),
            ("-0.5*VS", StackErrorKind::InvalidWeight(-0.5), 0),
            ("1e400*VS", StackErrorKind::InvalidWeight(f64::INFINITY), 0),
            (
                "0.5 VS",
                StackErrorKind::Expected {
                    expected: "'*' after a weight",
                    found: "'VS'".into(),
                },
                4,
            ),
            (
                "VS <<",
                StackErrorKind::Expected {
                    expected: "a name, a weight or '('",
                    found: "end of expression".into(),
                },
                5,
            ),
            (
                "VS < CMC",
                StackErrorKind::Expected {
                    expected: "'<<'",
                    found: "'<'".into(),
                },
                3,
            ),
            ("VS % P", StackErrorKind::UnexpectedCharacter('%'), 3),
            ("VS << 0.5*CMC", StackErrorKind::WeightOnConstraint, 6),
            (
                "VS << (CMC / JOINTS)",
                StackErrorKind::HardPriorityInConstraints,
                11,
            ),
            ("(VS << CMC) / P", StackErrorKind::NestedInsert, 4),
            ("VS << (CMC << JOINTS)", StackErrorKind::NestedInsert, 11),
        ];
        for (text, kind, position) in cases {
            let error = parse_err(text, &paper());
            assert_eq!((&error.kind, error.position), (kind, *position), "{text}");
        }
    }

    #[test]
    fn carets_count_characters_not_bytes() {
        let error = parse_err("VS << é", &paper());
        assert_eq!(error.kind, StackErrorKind::UnexpectedCharacter('é'));
        assert_eq!((error.position, error.length), (6, 2));
        assert!(error.to_string().ends_with("\n  VS << é\n        ^"));
        let error = parse_err("é + VZ", &Vocabulary::new(&["é"], &[]));
        assert_eq!(error.position, 0);
    }

    #[test]
    fn rejects_deep_nesting_without_overflowing() {
        let text = format!("{}VS{}", "(".repeat(1_000), ")".repeat(1_000));
        assert_eq!(parse_err(&text, &paper()).kind, StackErrorKind::TooDeep);
        let text = format!("{}VS{}", "(".repeat(10_000), ")".repeat(10_000));
        assert_eq!(
            parse_err(&text, &paper()).kind,
            StackErrorKind::TooLong(20_002)
        );
        let text = format!("{}VS{}", "(".repeat(60), ")".repeat(60));
        assert_eq!(parse_ok(&text), Stack::new().level(Level::new().task("VS")));
    }

    /// Distinct identifiers split into task and constraint vocabularies.
    fn vocabulary_strategy() -> impl Strategy<Value = (Vec<String>, Vec<String>)> {
        prop::collection::btree_set("[A-Za-z_][A-Za-z0-9_]{0,6}", 2..12).prop_flat_map(|names| {
            let names: Vec<String> = names.into_iter().collect();
            let count = names.len();
            (Just(names), 1..count)
                .prop_map(|(names, split)| (names[..split].to_vec(), names[split..].to_vec()))
        })
    }

    /// Valid weights, from tiny subnormals to the largest allowed, often exactly 1.
    fn weight_strategy() -> impl Strategy<Value = f64> {
        prop_oneof![
            Just(1.0),
            Just(limits::MAX_WEIGHT),
            0.0..10.0f64,
            any::<u64>()
                .prop_map(|bits| f64::from_bits(bits).abs())
                .prop_filter("valid", |w| *w <= limits::MAX_WEIGHT),
        ]
    }

    fn stack_strategy() -> impl Strategy<Value = (Stack, Vocabulary)> {
        vocabulary_strategy().prop_flat_map(|(tasks, constraints)| {
            let n_tasks = tasks.len();
            let n_constraints = constraints.len();
            (
                Just(tasks),
                Just(constraints),
                (
                    Just((0..n_tasks).collect::<Vec<usize>>()).prop_shuffle(),
                    1..=n_tasks,
                )
                    .prop_map(|(mut order, used)| {
                        order.truncate(used);
                        order
                    }),
                prop::collection::vec(weight_strategy(), n_tasks),
                prop::collection::vec(any::<bool>(), n_tasks),
                prop::sample::subsequence(
                    (0..n_constraints).collect::<Vec<_>>(),
                    0..=n_constraints,
                ),
            )
                .prop_map(|(tasks, constraints, order, weights, breaks, chosen)| {
                    let mut stack = Stack::new();
                    let mut level = Level::new();
                    for (k, &i) in order.iter().enumerate() {
                        if k > 0 && breaks[k] {
                            stack = stack.level(std::mem::take(&mut level));
                        }
                        level = level.weighted_task(tasks[i].clone(), weights[k]);
                    }
                    stack = stack.level(level);
                    for &c in &chosen {
                        stack = stack.subject_to(constraints[c].clone());
                    }
                    let vocabulary = Vocabulary {
                        tasks: tasks.clone(),
                        constraints: constraints.clone(),
                    };
                    (stack, vocabulary)
                })
        })
    }

    const TOKENS: &[&str] = &[
        "VS", "P", "CMC", "JOINTS", "CONT", "VZ", "+", "/", "<<", "<", "*", "(", ")", "0.5", "2",
        "1e-2", "-1", "1e", "1e999", ".", " ", "é", "_x", "(", ")",
    ];

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn display_round_trips((stack, vocabulary) in stack_strategy()) {
            let text = stack.to_string();
            let parsed = parse(&text, &vocabulary);
            prop_assert_eq!(parsed, Ok(stack), "text: {}", text);
        }

        #[test]
        fn random_strings_never_panic(text in "[VSPCMJOINT()+/<*.0-9eé _\t-]{0,40}") {
            check_total(&text)?;
        }

        #[test]
        fn random_token_sequences_never_panic(
            tokens in prop::collection::vec(prop::sample::select(TOKENS), 0..16),
            glue in prop::sample::select(&["", " "][..]),
        ) {
            check_total(&tokens.join(glue))?;
        }
    }

    /// Any input gives a stack that prints back to itself, or an error whose span lies inside the input.
    fn check_total(text: &str) -> Result<(), TestCaseError> {
        match parse(text, &paper()) {
            Ok(stack) => {
                prop_assert_eq!(parse(&stack.to_string(), &paper()), Ok(stack));
            }
            Err(error) => {
                prop_assert!(error.position + error.length <= text.len());
                prop_assert!(text.is_char_boundary(error.position));
                prop_assert!(!error.to_string().is_empty());
            }
        }
        Ok(())
    }
}
