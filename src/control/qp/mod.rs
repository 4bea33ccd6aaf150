//! One QP level, `min ½ xᵀHx + gᵀx  s.t.  lower ≤ C x ≤ upper` (paper eq. 4), solved exactly,
//! split by mechanism:
//!
//! - [`problem`]: the problem and its checks (run once, where the input comes from outside);
//! - `equality`: the equality-constrained optimum (range space on `H = LLᵀ`, or null space);
//! - `active_set`: warm-started active-set iterations on top of it, KKT-checked;
//! - `clarabel`: the interior-point solver when neither certifies an optimum;
//! - `dense`: the in-place Cholesky and the one rank-revealing routine (pivoted QR).
//!
//! The paper's level cost `‖J x − v_r‖²_W + ε‖x‖²` is this form with `H = JᵀWJ + εI`, `g = −JᵀW v_r`.
//! Why the paths before Clarabel are exact: a convex QP's minimiser over its equality rows and a
//! set of held bounds that satisfies every other row, with multipliers of the right sign, meets
//! the KKT conditions, which for a convex QP are sufficient. In a control tick most bounds are
//! inactive, and the first such solve (no bound held: the fast path) already is the optimum.

mod active_set;
mod clarabel;
mod dense;
mod equality;
pub mod problem;

use nalgebra::DVector;

pub use problem::QpProblem;

use active_set::{Method, Scratch};
use equality::{Held, RangeSpace, RowBasis};
use problem::Rows;

/// How a solve went when it succeeded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// Optimal to the requested tolerance.
    Solved,
    /// Clarabel's reduced-accuracy optimum (its `AlmostSolved`), accepted and recorded.
    AlmostSolved,
}

/// Which method produced the solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolvePath {
    /// The equality-only optimum, which satisfied every inequality row.
    FastPath,
    /// Active-set iterations (warm-started from the previous solve) ending at a KKT point.
    ActiveSet,
    /// Clarabel's interior-point method.
    Clarabel,
}

/// The optimum `x*` of a [`QpProblem`].
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// `x*`, length `n`.
    pub x: DVector<f64>,
    /// Accuracy reached.
    pub status: QpStatus,
    /// Interior-point iterations (0 on the fast path).
    pub iterations: u32,
    /// Method that produced `x`.
    pub path: SolvePath,
}

/// Solver options; `QpOptions::default()` is what the controller uses.
#[derive(Debug, Clone, PartialEq)]
pub struct QpOptions {
    /// Try warm-started active-set iterations (exact, KKT-checked) before Clarabel.
    pub active_set: bool,
    /// Try the equality-only fast path first (default true); false forces Clarabel.
    pub fast_path: bool,
    /// Clarabel's gap and feasibility tolerances `tol_gap_abs`, `tol_gap_rel`, `tol_feas` (default 1e-9).
    pub tolerance: f64,
    /// The fast path's result is accepted if every row is within `feasibility_tolerance · (1 + |bound|)`
    /// of its bounds (default 1e-9).
    pub feasibility_tolerance: f64,
    /// Equality rows whose unit-normalised direction lies within this distance of the span of the
    /// previous rows are redundant and dropped (default 1e-9).
    pub rank_tolerance: f64,
    /// Clarabel's `max_iter` (default 200).
    pub max_iterations: u32,
}

impl Default for QpOptions {
    fn default() -> Self {
        QpOptions {
            active_set: true,
            fast_path: true,
            tolerance: 1e-9,
            feasibility_tolerance: 1e-9,
            rank_tolerance: 1e-9,
            max_iterations: 200,
        }
    }
}

/// Which bound of an inequality row is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// `C_i x = lower_i`.
    Lower,
    /// `C_i x = upper_i`.
    Upper,
}

/// The inequality bounds held at an optimum: the warm start of the next, similar QP.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ActiveSet {
    /// (row, side) pairs.
    pub bounds: Vec<(usize, Side)>,
}

/// Why a QP could not be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    /// An input has the wrong shape.
    #[error("{what} is {found}, expected {expected}")]
    Dimension {
        /// The input, e.g. `gradient`.
        what: &'static str,
        /// The shape it should have, e.g. `length 35 (n)`.
        expected: String,
        /// The shape it has.
        found: String,
    },
    /// A row whose bounds no finite value satisfies (`lower > upper`, `lower = +∞` or `upper = −∞`).
    #[error("constraint row {row} has empty bounds [{lower}, {upper}]")]
    InvalidBounds {
        /// Row of `C`.
        row: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// A NaN, or an infinity where only finite values make sense.
    #[error("{what} is not finite")]
    NotFinite {
        /// The entry, e.g. `hessian[(2, 3)]`.
        what: String,
    },
    /// `H` differs from `Hᵀ` beyond rounding.
    #[error(
        "hessian is not symmetric: H[({row}, {col})] = {value} but H[({col}, {row})] = {mirror}"
    )]
    NotSymmetric {
        /// Row of the offending entry.
        row: usize,
        /// Column of the offending entry.
        col: usize,
        /// `H[(row, col)]`.
        value: f64,
        /// `H[(col, row)]`.
        mirror: f64,
    },
    /// Clarabel refused the problem data or settings.
    #[error("clarabel rejected the problem: {message}")]
    Setup {
        /// Clarabel's message.
        message: String,
    },
    /// Clarabel stopped without an optimum: `PrimalInfeasible`, `DualInfeasible`, `MaxIterations`,
    /// `NumericalError`, `InsufficientProgress`, ...
    #[error("clarabel stopped with status {status} after {iterations} iterations")]
    Failed {
        /// Clarabel's status, e.g. `PrimalInfeasible`.
        status: String,
        /// Iterations run.
        iterations: u32,
    },
    /// Clarabel reported success but returned NaN or infinite entries.
    #[error("clarabel returned a non-finite x with status {status}")]
    NotFiniteSolution {
        /// Clarabel's status.
        status: String,
    },
}

/// Buffers of one level's solve, sized on first use and reused (no allocation on the hot path).
#[derive(Debug, Clone, Default)]
pub struct QpWorkspace {
    rows: Rows,
    range: RangeSpace,
    scratch: Scratch,
    equalities: Vec<Held>,
}

/// What a solve did, besides its `x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpReport {
    /// Accuracy reached.
    pub status: QpStatus,
    /// Active-set or interior-point iterations.
    pub iterations: u32,
    /// Method that produced `x`.
    pub path: SolvePath,
}

impl QpProblem {
    /// Solves the QP: validate, then the fast path (if enabled and it satisfies every row), then
    /// the active set, else Clarabel.
    pub fn solve(&self, options: &QpOptions) -> Result<QpSolution, QpError> {
        self.solve_warm(options, &mut ActiveSet::default())
    }

    /// As [`solve`](Self::solve), with the active set warm-started from `active` (the bounds held
    /// at the previous solve, e.g. the last control tick); `active` is updated for the next call.
    pub fn solve_warm(
        &self,
        options: &QpOptions,
        active: &mut ActiveSet,
    ) -> Result<QpSolution, QpError> {
        self.validate()?;
        let mut x = DVector::zeros(self.nv());
        let report = self.solve_checked(options, &mut QpWorkspace::default(), active, &mut x)?;
        Ok(QpSolution {
            x,
            status: report.status,
            iterations: report.iterations,
            path: report.path,
        })
    }

    /// Solves an already validated problem into `x` (length n), with buffers from `workspace`.
    pub(crate) fn solve_checked(
        &self,
        options: &QpOptions,
        workspace: &mut QpWorkspace,
        active: &mut ActiveSet,
        x: &mut DVector<f64>,
    ) -> Result<QpReport, QpError> {
        let QpWorkspace {
            rows,
            range,
            scratch,
            equalities,
        } = workspace;
        rows.classify(self);
        // Room for every row to be held, once: the active set then never allocates.
        let m = self.constraints.nrows();
        active.bounds.reserve(m.saturating_sub(active.bounds.len()));
        scratch.reserve(self.nv(), m);
        range.reserve(self.nv(), m);
        if options.fast_path {
            // Held sides that no longer exist (the problem changed shape) or became equalities.
            active.bounds.retain(|&(i, side)| {
                i < self.constraints.nrows()
                    && self.lower[i] != self.upper[i]
                    && equality::held_value(self, i, side).is_finite()
            });
            if !options.active_set {
                active.bounds.clear();
            }
            let diagonal = is_diagonal(&self.hessian);
            let mut method = if range.prepare(self, rows, diagonal, options.rank_tolerance) {
                Method::RangeSpace(range)
            } else {
                Method::NullSpace
            };
            let extra = if options.active_set { 12 } else { 0 };
            if let Some(iterations) =
                active_set::solve(self, rows, options, &mut method, active, scratch, x, extra)
            {
                let path = if active.bounds.is_empty() {
                    SolvePath::FastPath
                } else {
                    SolvePath::ActiveSet
                };
                return Ok(QpReport {
                    status: QpStatus::Solved,
                    iterations,
                    path,
                });
            }
        }
        equalities.clear();
        equalities.extend(rows.equalities.iter().map(|&row| Held {
            row,
            value: self.lower[row],
        }));
        let basis = RowBasis::new(self, equalities, options.rank_tolerance);
        let consistent = basis.is_consistent(self, equalities, options.feasibility_tolerance);
        let solution = clarabel::solve(self, rows, consistent.then_some(&basis), options)?;
        x.copy_from(&solution.x);
        // Warm start for the next call: the bounds Clarabel's optimum sits on.
        bounds_held(self, x, 1e-7, &mut active.bounds);
        Ok(QpReport {
            status: solution.status,
            iterations: solution.iterations,
            path: SolvePath::Clarabel,
        })
    }
}

/// Whether `h` has no entry off its diagonal (a posture level: `J = I`).
pub(crate) fn is_diagonal(h: &nalgebra::DMatrix<f64>) -> bool {
    let n = h.nrows();
    // Column by column (the storage's order), without a division per entry.
    n == 0
        || h.as_slice().chunks_exact(n).enumerate().all(|(c, column)| {
            let (above, rest) = column.split_at(c);
            nonzeros(above) + nonzeros(&rest[1..]) == 0
        })
}

/// How many entries of `s` are not zero (NaN counts), without a branch per entry.
fn nonzeros(s: &[f64]) -> u64 {
    s.iter().map(|&v| u64::from(v != 0.0)).sum()
}

/// The inequality sides that `x` holds within `tolerance · (1 + |bound|)`, into `held`.
fn bounds_held(
    problem: &QpProblem,
    x: &DVector<f64>,
    tolerance: f64,
    held: &mut Vec<(usize, Side)>,
) {
    held.clear();
    for i in 0..problem.constraints.nrows() {
        if problem.lower[i] == problem.upper[i] {
            continue;
        }
        let cx = problem.row_dot(i, x);
        for side in [Side::Lower, Side::Upper] {
            let b = equality::held_value(problem, i, side);
            if b.is_finite() && (cx - b).abs() <= tolerance * (1.0 + b.abs()) {
                held.push((i, side));
            }
        }
    }
}

#[cfg(test)]
mod tests;
