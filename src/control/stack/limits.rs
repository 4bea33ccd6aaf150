//! Limits of a stack expression: what the parser accepts, so hostile input stays harmless.

/// Parentheses deeper than this are rejected, so hostile input cannot overflow the parser's stack
/// (chains of weights and of `<<` are parsed in loops, so they nest nothing).
pub const MAX_DEPTH: usize = 64;

/// The largest weight (a product of weights included): beyond it a task drowns the others.
pub const MAX_WEIGHT: f64 = 1e6;

/// The longest expression accepted [bytes]: a stack of every task and constraint there is fits in
/// a few hundred.
pub const MAX_LENGTH: usize = 4096;
