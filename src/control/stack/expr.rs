//! Parser for the Math-of-Tasks text, e.g. `(VS / P) << (CMC + JOINTS)`, with byte-offset error spans.
//!
//! Grammar (loosest first; `+` binds tightest, as in OpenSoT's `AutoStack`):
//!
//! ```text
//! stack   := hard ( '<<' hard )*          constraints inserted into every level
//! hard    := soft ( '/' soft )*           hard priority: one level per operand
//! soft    := term ( '+' term )*           soft priority: a weighted sum within a level
//! term    := NUMBER '*' term | primary    optional non-negative weight, e.g. 0.5*P, 1e-2*P
//! primary := NAME | '(' stack ')'         NAME = [A-Za-z_][A-Za-z0-9_]*
//! ```
//!
//! The left operand of `<<` is the task part and the right operand the constraint part, which is a
//! `+`-sum of constraint names (no weights, no `/`). `A << B << C` adds both `B` and `C`. A weight
//! on a parenthesised soft sum distributes over it: `0.5*(VS + 2*P)` is `0.5*VS + 1*P`.

use std::collections::HashMap;

use super::error::{StackError, StackErrorKind};
use super::limits::{MAX_DEPTH, MAX_LENGTH, MAX_WEIGHT};
use super::vocabulary::Vocabulary;
use super::{Level, Stack, WeightedTask};

/// Parse a Math-of-Tasks expression into a [`Stack`], checking every name against `vocabulary`.
///
/// `parse("(VS / P) << (CMC + JOINTS)", &vocabulary)` gives two levels (`VS`, then `P`) and the
/// constraints `CMC`, `JOINTS` applied to both. Weights default to 1.
pub fn parse(expression: &str, vocabulary: &Vocabulary) -> Result<Stack, StackError> {
    let fail = |kind: StackErrorKind, (position, length): Span| StackError {
        kind,
        expression: expression.to_string(),
        position,
        length,
    };
    if expression.len() > MAX_LENGTH {
        return Err(StackError {
            kind: StackErrorKind::TooLong(expression.len()),
            // Not kept: a message must not carry megabytes of input.
            expression: String::new(),
            position: 0,
            length: 0,
        });
    }
    let tokens = lex(expression).map_err(|(kind, span)| fail(kind, span))?;
    let mut parser = Parser {
        expression,
        tokens: &tokens,
        next: 0,
        depth: 0,
    };
    let root = parser.stack().map_err(|(kind, span)| fail(kind, span))?;
    let lowered = Lowering { vocabulary }
        .stack(&root)
        .map_err(|(kind, span)| fail(kind, span))?;
    check_duplicates(&lowered).map_err(|(kind, span)| fail(kind, span))?;
    let (levels, constraints) = lowered;
    Ok(Stack {
        levels: levels
            .into_iter()
            .map(|tasks| Level {
                tasks: tasks
                    .into_iter()
                    .map(|(name, weight, _)| WeightedTask { name, weight })
                    .collect(),
            })
            .collect(),
        constraints: constraints.into_iter().map(|(name, _)| name).collect(),
    })
}

/// Byte offset and byte length of a token or node.
type Span = (usize, usize);

/// An error before it is attached to the expression.
type Failure = (StackErrorKind, Span);

#[derive(Debug, Clone, PartialEq)]
enum TokenKind {
    Name(String),
    Number(f64),
    Plus,
    Slash,
    Insert,
    Star,
    Open,
    Close,
    End,
}

#[derive(Debug, Clone)]
struct Token {
    kind: TokenKind,
    span: Span,
}

fn lex(expression: &str) -> Result<Vec<Token>, Failure> {
    let bytes = expression.as_bytes();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        let simple = match c {
            b'+' => Some(TokenKind::Plus),
            b'/' => Some(TokenKind::Slash),
            b'*' => Some(TokenKind::Star),
            b'(' => Some(TokenKind::Open),
            b')' => Some(TokenKind::Close),
            _ => None,
        };
        if let Some(kind) = simple {
            tokens.push(Token {
                kind,
                span: (start, 1),
            });
            i += 1;
        } else if c.is_ascii_whitespace() {
            i += 1;
        } else if c == b'<' {
            if bytes.get(i + 1) == Some(&b'<') {
                tokens.push(Token {
                    kind: TokenKind::Insert,
                    span: (start, 2),
                });
                i += 2;
            } else {
                return Err((
                    StackErrorKind::Expected {
                        expected: "'<<'",
                        found: "'<'".to_string(),
                    },
                    (start, 1),
                ));
            }
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            tokens.push(Token {
                kind: TokenKind::Name(expression[start..i].to_string()),
                span: (start, i - start),
            });
        } else if c.is_ascii_digit() || c == b'.' || c == b'-' {
            i = number_end(bytes, i);
            let text = &expression[start..i];
            let value: f64 = text.parse().map_err(|_| {
                (
                    StackErrorKind::InvalidNumber(text.to_string()),
                    (start, i - start),
                )
            })?;
            tokens.push(Token {
                kind: TokenKind::Number(value),
                span: (start, i - start),
            });
        } else {
            // Not ASCII or not a token start: report the whole character, whatever its byte length.
            let ch = expression[start..].chars().next().unwrap_or('?');
            return Err((
                StackErrorKind::UnexpectedCharacter(ch),
                (start, ch.len_utf8()),
            ));
        }
    }
    tokens.push(Token {
        kind: TokenKind::End,
        span: (expression.len(), 0),
    });
    Ok(tokens)
}

/// End of a numeric literal starting at `i`: sign, digits, fraction, exponent, then any identifier
/// characters glued to it, so that `1.2.3` or `2VS` is reported whole as an invalid number.
fn number_end(bytes: &[u8], mut i: usize) -> usize {
    if bytes[i] == b'-' {
        i += 1;
    }
    while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
        i += 1;
    }
    if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
        i += 1;
        if i < bytes.len() && (bytes[i] == b'+' || bytes[i] == b'-') {
            i += 1;
        }
    }
    while i < bytes.len()
        && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_' || bytes[i] == b'.')
    {
        i += 1;
    }
    i
}

/// Syntax tree; spans are byte ranges of the source, for error carets.
#[derive(Debug)]
enum Node {
    Name(String, Span),
    Weighted {
        weight: f64,
        weight_span: Span,
        inner: Box<Node>,
    },
    Soft(Vec<Node>),
    Hard {
        parts: Vec<Node>,
        slashes: Vec<Span>,
    },
    /// `tasks << c₁ << c₂ …`: the constraint operands, each with its `<<`.
    Insert {
        tasks: Box<Node>,
        constraints: Vec<(Node, Span)>,
    },
    Group(Box<Node>),
}

struct Parser<'t> {
    expression: &'t str,
    tokens: &'t [Token],
    next: usize,
    depth: usize,
}

impl Parser<'_> {
    fn peek(&self) -> &Token {
        // `lex` always ends the list with `End`, and the parser never advances past it.
        &self.tokens[self.next.min(self.tokens.len() - 1)]
    }

    fn advance(&mut self) -> Token {
        let token = self.peek().clone();
        if token.kind != TokenKind::End {
            self.next += 1;
        }
        token
    }

    /// The token as quoted in messages.
    fn found(&self, token: &Token) -> String {
        match token.kind {
            TokenKind::End => "end of expression".to_string(),
            _ => {
                let (start, length) = token.span;
                format!("'{}'", &self.expression[start..start + length])
            }
        }
    }

    fn stack(&mut self) -> Result<Node, Failure> {
        if self.peek().kind == TokenKind::End {
            return Err((StackErrorKind::Empty, (0, 0)));
        }
        let root = self.insert()?;
        let token = self.peek().clone();
        match token.kind {
            TokenKind::End => Ok(root),
            TokenKind::Close => Err((StackErrorKind::UnmatchedParenthesis, token.span)),
            _ => Err((
                StackErrorKind::TrailingInput {
                    found: self.found(&token),
                },
                token.span,
            )),
        }
    }

    fn insert(&mut self) -> Result<Node, Failure> {
        let tasks = self.hard()?;
        let mut constraints = Vec::new();
        while self.peek().kind == TokenKind::Insert {
            let op = self.advance().span;
            constraints.push((self.hard()?, op));
        }
        Ok(if constraints.is_empty() {
            tasks
        } else {
            Node::Insert {
                tasks: Box::new(tasks),
                constraints,
            }
        })
    }

    fn hard(&mut self) -> Result<Node, Failure> {
        let first = self.soft()?;
        if self.peek().kind != TokenKind::Slash {
            return Ok(first);
        }
        let mut parts = vec![first];
        let mut slashes = Vec::new();
        while self.peek().kind == TokenKind::Slash {
            slashes.push(self.advance().span);
            parts.push(self.soft()?);
        }
        Ok(Node::Hard { parts, slashes })
    }

    fn soft(&mut self) -> Result<Node, Failure> {
        let first = self.term()?;
        if self.peek().kind != TokenKind::Plus {
            return Ok(first);
        }
        let mut terms = vec![first];
        while self.peek().kind == TokenKind::Plus {
            self.advance();
            terms.push(self.term()?);
        }
        Ok(Node::Soft(terms))
    }

    /// `w₁ * w₂ * … * primary`, in a loop (a chain of weights nests nothing): one weight, their
    /// product, which must stay finite.
    fn term(&mut self) -> Result<Node, Failure> {
        let first = self.peek().clone();
        let mut product: Option<f64> = None;
        while let TokenKind::Number(weight) = self.peek().kind {
            let token = self.advance();
            if !(weight.is_finite() && weight <= MAX_WEIGHT) || weight.is_sign_negative() {
                return Err((StackErrorKind::InvalidWeight(weight), token.span));
            }
            let star = self.peek().clone();
            if star.kind != TokenKind::Star {
                return Err((
                    StackErrorKind::Expected {
                        expected: "'*' after a weight",
                        found: self.found(&star),
                    },
                    star.span,
                ));
            }
            self.advance();
            let p = product.unwrap_or(1.0) * weight;
            if !(p.is_finite() && p <= MAX_WEIGHT) {
                return Err((
                    StackErrorKind::InvalidWeight(p),
                    (first.span.0, token.span.0 + token.span.1 - first.span.0),
                ));
            }
            product = Some(p);
        }
        let inner = self.primary()?;
        Ok(match product {
            Some(weight) => Node::Weighted {
                weight,
                weight_span: first.span,
                inner: Box::new(inner),
            },
            None => inner,
        })
    }

    fn primary(&mut self) -> Result<Node, Failure> {
        let token = self.advance();
        match token.kind {
            TokenKind::Name(name) => Ok(Node::Name(name, token.span)),
            TokenKind::Open => {
                if self.depth >= MAX_DEPTH {
                    return Err((StackErrorKind::TooDeep, token.span));
                }
                self.depth += 1;
                let inner = self.insert()?;
                self.depth -= 1;
                let close = self.peek().clone();
                match close.kind {
                    TokenKind::Close => {
                        self.advance();
                        Ok(Node::Group(Box::new(inner)))
                    }
                    TokenKind::End => Err((StackErrorKind::UnclosedParenthesis, token.span)),
                    _ => Err((
                        StackErrorKind::Expected {
                            expected: "')'",
                            found: self.found(&close),
                        },
                        close.span,
                    )),
                }
            }
            _ => Err((
                StackErrorKind::Expected {
                    expected: "a name, a weight or '('",
                    found: self.found(&token),
                },
                token.span,
            )),
        }
    }
}

/// A task as lowered: name, weight, span of its name.
type SpannedTask = (String, f64, Span);

/// Levels (each a soft sum) and constraints, with the spans of their names.
type Lowered = (Vec<Vec<SpannedTask>>, Vec<(String, Span)>);

/// Turns the syntax tree into levels and constraints, checking names and the shape rules.
struct Lowering<'v> {
    vocabulary: &'v Vocabulary,
}

impl Lowering<'_> {
    fn stack(&self, node: &Node) -> Result<Lowered, Failure> {
        match node {
            Node::Group(inner) => self.stack(inner),
            // The left operand may itself be `(A << B)`, so chains accumulate constraints.
            Node::Insert { tasks, constraints } => {
                let (levels, mut names) = self.stack(tasks)?;
                for (c, _) in constraints {
                    names.extend(self.constraints(c)?);
                }
                Ok((levels, names))
            }
            _ => Ok((self.tasks(node)?, Vec::new())),
        }
    }

    fn tasks(&self, node: &Node) -> Result<Vec<Vec<SpannedTask>>, Failure> {
        match node {
            Node::Name(name, span) => {
                if self.vocabulary.is_task(name) {
                    Ok(vec![vec![(name.clone(), 1.0, *span)]])
                } else {
                    let valid = self.vocabulary.clone();
                    let name = name.clone();
                    let kind = if self.vocabulary.is_constraint(&name) {
                        StackErrorKind::ConstraintAsTask { name, valid }
                    } else {
                        StackErrorKind::UnknownTask { name, valid }
                    };
                    Err((kind, *span))
                }
            }
            Node::Weighted { weight, inner, .. } => {
                let mut levels = self.tasks(inner)?;
                if levels.len() > 1 {
                    return Err((StackErrorKind::HardPriorityInWeight, first_slash(inner)));
                }
                for task in levels.iter_mut().flatten() {
                    task.1 *= weight;
                }
                Ok(levels)
            }
            Node::Soft(terms) => {
                let mut level = Vec::new();
                for term in terms {
                    let levels = self.tasks(term)?;
                    if levels.len() > 1 {
                        return Err((StackErrorKind::HardPriorityInSoftSum, first_slash(term)));
                    }
                    level.extend(levels.into_iter().flatten());
                }
                Ok(vec![level])
            }
            Node::Hard { parts, .. } => {
                let mut levels = Vec::new();
                for part in parts {
                    levels.extend(self.tasks(part)?);
                }
                Ok(levels)
            }
            Node::Group(inner) => self.tasks(inner),
            Node::Insert { constraints, .. } => {
                Err((StackErrorKind::NestedInsert, constraints[0].1))
            }
        }
    }

    fn constraints(&self, node: &Node) -> Result<Vec<(String, Span)>, Failure> {
        match node {
            Node::Name(name, span) => {
                if self.vocabulary.is_constraint(name) {
                    Ok(vec![(name.clone(), *span)])
                } else {
                    let valid = self.vocabulary.clone();
                    let name = name.clone();
                    let kind = if self.vocabulary.is_task(&name) {
                        StackErrorKind::TaskAsConstraint { name, valid }
                    } else {
                        StackErrorKind::UnknownConstraint { name, valid }
                    };
                    Err((kind, *span))
                }
            }
            Node::Soft(terms) => {
                let mut names = Vec::new();
                for term in terms {
                    names.extend(self.constraints(term)?);
                }
                Ok(names)
            }
            Node::Group(inner) => self.constraints(inner),
            Node::Hard { slashes, .. } => {
                Err((StackErrorKind::HardPriorityInConstraints, slashes[0]))
            }
            Node::Weighted { weight_span, .. } => {
                Err((StackErrorKind::WeightOnConstraint, *weight_span))
            }
            Node::Insert { constraints, .. } => {
                Err((StackErrorKind::NestedInsert, constraints[0].1))
            }
        }
    }
}

/// Span of the first `/` inside a node that lowered to more than one level.
fn first_slash(node: &Node) -> Span {
    match node {
        Node::Hard { slashes, .. } => slashes[0],
        Node::Group(inner) | Node::Weighted { inner, .. } => first_slash(inner),
        Node::Soft(terms) => terms
            .iter()
            .map(first_slash)
            .find(|span| span.1 > 0)
            .unwrap_or((0, 0)),
        Node::Name(..) | Node::Insert { .. } => (0, 0),
    }
}

fn check_duplicates((levels, constraints): &Lowered) -> Result<(), Failure> {
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (name, _, span) in levels.iter().flatten() {
        if let Some(&first) = seen.get(name.as_str()) {
            return Err((
                StackErrorKind::DuplicateTask {
                    name: name.clone(),
                    first,
                },
                *span,
            ));
        }
        seen.insert(name, span.0);
    }
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (name, span) in constraints {
        if let Some(&first) = seen.get(name.as_str()) {
            return Err((
                StackErrorKind::DuplicateConstraint {
                    name: name.clone(),
                    first,
                },
                *span,
            ));
        }
        seen.insert(name, span.0);
    }
    Ok(())
}
