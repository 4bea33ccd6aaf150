//! The iHQP cascade (paper Sect. III-A; Kanoun, Lamiraux & Wieber 2011): level k minimises its own
//! tasks while keeping every level < k optimal.
//!
//! Level k solves paper eq. (4),
//!
//! ```text
//! q̇*_k = argmin Σ_i ‖J_i q̇ − v_i‖²_{W_i} + ε‖q̇‖²   (i over the level's task terms)
//!        s.t.  lower ≤ C q̇ ≤ upper                  (shared constraints, every level)
//!              J_j q̇ = J_j q̇*_{k−1}                  (every task row of every level j < k with weight > 0)
//! ```
//!
//! and the answer is the last level's `q̇*`.
//!
//! Which rows are frozen: a level's cost is strictly convex in its weighted task values `z = √W J q̇`,
//! so all of its optimal points share one `z*`, and `{q̇ : √W J q̇ = z*}` (within the constraints) is
//! exactly its optimal set. Rows with weight 0 are not in `z`: freezing them would pin directions the
//! level never chose (e.g. the base rows of a posture task) and rob lower levels of them. The frozen
//! rows enter the next levels as unit-normalised equality rows whose right-hand side comes from the
//! latest solution `q̇*_{k−1}`, which keeps every earlier level optimal and makes the stacked rows
//! consistent by construction; the QP's rank-revealing factorization drops the redundant ones (e.g.
//! a task repeated at two levels). With `ε > 0` each level's optimum is unique but carries the
//! regularisation's bias, `O(ε/σ²)` for task singular values `σ`; the frozen values are the achieved ones.
//!
//! The cascade validates its inputs once, here, at its boundary; the QPs it builds are then solved
//! without checking them again.

use nalgebra::{DMatrix, DVector};

use super::constraint::LinearConstraint;
use super::qp::{
    is_diagonal, ActiveSet, QpError, QpOptions, QpProblem, QpStatus, QpWorkspace, SolvePath,
};
use super::task::TaskTerm;

/// One level of the cascade: its task terms (a soft-priority sum) and which of them take part
/// this tick. A level with no active term is skipped: it fixes nothing for the levels below.
#[derive(Debug, Clone, PartialEq)]
pub struct CascadeLevel {
    /// The terms, in the order the stack writes them.
    pub terms: Vec<TaskTerm>,
    /// `active[i]`: whether `terms[i]` is part of this tick's level.
    pub active: Vec<bool>,
}

impl CascadeLevel {
    /// A level whose terms are all active.
    pub fn new(terms: Vec<TaskTerm>) -> Self {
        let active = vec![true; terms.len()];
        CascadeLevel { terms, active }
    }

    /// The terms that take part this tick.
    pub fn active_terms(&self) -> impl Iterator<Item = &TaskTerm> {
        self.terms
            .iter()
            .zip(&self.active)
            .filter(|(_, &a)| a)
            .map(|(t, _)| t)
    }

    fn is_empty(&self) -> bool {
        !self.active.iter().any(|&a| a)
    }
}

/// Cascade settings (constant); what changes from solve to solve is in [`CascadeWorkspace`].
#[derive(Debug, Clone, PartialEq)]
pub struct Ihqp {
    /// `ε ≥ 0` of paper eq. (4), added as `ε‖q̇‖²` to every level's cost (units of the task costs per
    /// `‖q̇‖²`).
    pub regularization: f64,
    /// Options for every level's QP (its rank tolerance decides which frozen rows are redundant).
    pub qp: QpOptions,
}

/// What the cascade carries from one solve to the next (Pinocchio's Model/Data split: the
/// settings stay constant, the workspace is passed as `&mut`): the warm starts, and every buffer
/// a solve needs, sized on the first solve.
#[derive(Debug, Clone, Default)]
pub struct CascadeWorkspace {
    /// Each level's active bounds at the last solve: the warm start of the next (control ticks
    /// change the problem little, so the active set rarely changes).
    pub warm: Vec<ActiveSet>,
    /// The QP of the level being solved: shared constraint rows, then frozen rows, then free rows.
    problem: QpProblem,
    qp: QpWorkspace,
    x: DVector<f64>,
    reports: Vec<Option<LevelReport>>,
    /// Rows of `problem` the last solve filled (the others are free).
    used: usize,
    /// A task Jacobian's rows, one after the other (for `JᵀWJ`).
    rows_of_j: Vec<f64>,
    /// The rows of a constraint that constrain something.
    constraint_rows: Vec<usize>,
}

/// What one level's QP did.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelReport {
    /// Accuracy reached.
    pub status: QpStatus,
    /// Interior-point iterations (0 on the fast path).
    pub iterations: u32,
    /// Fast path or Clarabel.
    pub path: SolvePath,
    /// The level's cost `Σ ‖J q̇* − v_r‖²_W + ε‖q̇*‖²` at its own optimum.
    pub cost: f64,
}

/// The cascade's result.
#[derive(Debug, Clone, PartialEq)]
pub struct IhqpSolution {
    /// `q̇*` of the last level solved, length `nv` (`[m/s]`, `[rad/s]`); zero if every level was skipped.
    pub qdot: DVector<f64>,
    /// One entry per level, highest priority first; `None` for a skipped level.
    pub levels: Vec<Option<LevelReport>>,
}

/// Why the cascade could not be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IhqpError {
    /// `ε` is negative or not finite.
    #[error("regularization eps must be finite and >= 0, got {value}")]
    InvalidRegularization {
        /// The value given.
        value: f64,
    },
    /// No levels to solve.
    #[error("the cascade has no levels")]
    NoLevels,
    /// A task term has a wrong shape, a non-finite entry or a negative weight.
    #[error("level {level}, task {task}: {reason}")]
    InvalidTask {
        /// Level index (0 = highest priority).
        level: usize,
        /// Task index within the level.
        task: usize,
        /// What is wrong.
        reason: String,
    },
    /// A constraint has a wrong shape, a NaN or empty bounds.
    #[error("constraint {index}: {reason}")]
    InvalidConstraint {
        /// Index in the constraint list.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// Finite task numbers overflowed in a level's cost (e.g. a gain of 1e300).
    #[error("level {level}: the cost's {what} is not finite")]
    NotFinite {
        /// Level index (0 = highest priority).
        level: usize,
        /// The entry, e.g. `gradient[3]`.
        what: String,
    },
    /// The QP of one level failed; `source` says how.
    #[error("QP of level {level} failed")]
    Level {
        /// Level index (0 = highest priority).
        level: usize,
        /// The QP's error.
        #[source]
        source: QpError,
    },
}

impl Ihqp {
    /// Cascade with regularization `ε` and default rank tolerance and QP options.
    pub fn new(regularization: f64) -> Self {
        Ihqp {
            regularization,
            qp: QpOptions::default(),
        }
    }

    /// Solves the cascade for `nv` variables with every term active and no warm start:
    /// `levels[0]` has the highest priority, and every level is subject to all of `constraints`.
    pub fn solve(
        &self,
        nv: usize,
        levels: &[Vec<TaskTerm>],
        constraints: &[LinearConstraint],
    ) -> Result<IhqpSolution, IhqpError> {
        let levels: Vec<CascadeLevel> = levels.iter().cloned().map(CascadeLevel::new).collect();
        // Terms from outside the controller: every entry is checked, naming the one at fault.
        validate_tasks(nv, &levels, true)?;
        let mut workspace = CascadeWorkspace::default();
        self.solve_with(&mut workspace, nv, &levels, constraints, None)?;
        Ok(IhqpSolution {
            qdot: workspace.qdot().clone(),
            levels: workspace.reports().to_vec(),
        })
    }

    /// Solves the cascade, warm-started from and updating `workspace`, where the solution then
    /// is ([`CascadeWorkspace::qdot`], [`CascadeWorkspace::reports`]); pushes each solved level's
    /// QP onto `record` if given (for benchmarks and for inspecting what a level really solved).
    /// After the first solve of a stack it allocates nothing. It checks shapes, not every entry:
    /// a NaN or an infinity in a term shows as a non-finite level cost
    /// ([`IhqpError::NotFinite`]), and one in a constraint row when the row is copied.
    pub fn solve_with(
        &self,
        workspace: &mut CascadeWorkspace,
        nv: usize,
        levels: &[CascadeLevel],
        constraints: &[LinearConstraint],
        mut record: Option<&mut Vec<QpProblem>>,
    ) -> Result<(), IhqpError> {
        let eps = self.regularization;
        if !eps.is_finite() || eps < 0.0 {
            return Err(IhqpError::InvalidRegularization { value: eps });
        }
        if levels.is_empty() {
            return Err(IhqpError::NoLevels);
        }
        validate_tasks(nv, levels, false)?;
        validate_constraints(nv, constraints)?;
        let ws = workspace;
        let capacity: usize = constraints.iter().map(|c| c.matrix.nrows()).sum();
        let frozen_capacity: usize = levels[..levels.len() - 1]
            .iter()
            .flat_map(|l| l.terms.iter())
            .map(|t| t.jacobian.nrows())
            .sum();
        if ws.reserve(nv, capacity + frozen_capacity) {
            ws.used = ws.problem.constraints.nrows();
            ws.reports.reserve(levels.len());
        }
        if ws.warm.len() < levels.len() {
            ws.warm.resize(levels.len(), ActiveSet::default());
        }
        // The shared rows that constrain something, once: every level starts from them.
        let p = &mut ws.problem;
        let rows = &mut ws.constraint_rows;
        let dst_rows = p.constraints.nrows();
        let mut r = 0;
        for c in constraints {
            rows.clear();
            rows.extend((0..c.matrix.nrows()).filter(|&i| !c.is_free(i)));
            for (k, &i) in rows.iter().enumerate() {
                p.lower[r + k] = c.lower[i];
                p.upper[r + k] = c.upper[i];
            }
            // Column by column: both matrices are stored so.
            let src_rows = c.matrix.nrows();
            let (src, dst) = (c.matrix.as_slice(), p.constraints.as_mut_slice());
            for col in 0..nv {
                let (from, to) = (&src[col * src_rows..], &mut dst[col * dst_rows + r..]);
                for (k, &i) in rows.iter().enumerate() {
                    to[k] = from[i];
                }
            }
            r += rows.len();
        }
        let shared = r;
        // Rows the last solve used beyond them are free now.
        for i in shared..ws.used.min(p.constraints.nrows()) {
            p.lower[i] = f64::NEG_INFINITY;
            p.upper[i] = f64::INFINITY;
        }
        let mut frozen = shared;
        ws.x.fill(0.0);
        ws.reports.clear();
        let last = levels.iter().rposition(|l| !l.is_empty());
        for (k, level) in levels.iter().enumerate() {
            if level.is_empty() {
                ws.reports.push(None);
                continue;
            }
            ws.level_cost(level, eps);
            if let Some(what) = ws.non_finite_cost() {
                return Err(IhqpError::NotFinite { level: k, what });
            }
            // The frozen rows hold the latest solution's values.
            for i in shared..frozen {
                let v = ws.problem.row_dot(i, &ws.x);
                ws.problem.lower[i] = v;
                ws.problem.upper[i] = v;
            }
            if let Some(r) = record.as_deref_mut() {
                r.push(ws.problem.clone());
            }
            let CascadeWorkspace {
                warm,
                problem,
                qp,
                x,
                ..
            } = &mut *ws;
            let report = problem
                .solve_checked(&self.qp, qp, &mut warm[k], x)
                .map_err(|source| IhqpError::Level { level: k, source })?;
            let cost = level.active_terms().map(|t| t.cost(&ws.x)).sum::<f64>()
                + eps * ws.x.norm_squared();
            ws.reports.push(Some(LevelReport {
                status: report.status,
                iterations: report.iterations,
                path: report.path,
                cost,
            }));
            if Some(k) != last {
                for term in level.active_terms() {
                    for (i, &w) in term.weight.iter().enumerate() {
                        let row = term.jacobian.row(i);
                        let norm = row.norm();
                        if w > 0.0 && norm > 0.0 {
                            for (c, v) in row.iter().enumerate() {
                                ws.problem.constraints[(frozen, c)] = v / norm;
                            }
                            frozen += 1;
                        }
                    }
                }
            }
        }
        ws.used = frozen;
        Ok(())
    }
}

impl CascadeWorkspace {
    /// `q̇*` of the last solve (the last level solved; zero if every level was skipped).
    pub fn qdot(&self) -> &DVector<f64> {
        &self.x
    }

    /// One report per level of the last solve, highest priority first; `None` for a skipped level.
    pub fn reports(&self) -> &[Option<LevelReport>] {
        &self.reports
    }

    /// Sizes the buffers for `nv` variables and `rows` constraint rows (once, or when they
    /// change); true if the constraint rows were reallocated.
    fn reserve(&mut self, nv: usize, rows: usize) -> bool {
        let p = &mut self.problem;
        if p.hessian.shape() != (nv, nv) {
            p.hessian = DMatrix::zeros(nv, nv);
            p.gradient = DVector::zeros(nv);
            self.x = DVector::zeros(nv);
        }
        if p.constraints.shape() != (rows, nv) {
            p.constraints = DMatrix::zeros(rows, nv);
            p.lower = DVector::zeros(rows);
            p.upper = DVector::zeros(rows);
            return true;
        }
        false
    }

    /// `H = εI + Σ JᵀWJ`, `g = −Σ JᵀW v_r` of the level's active terms, into the problem: its cost
    /// as `½ q̇ᵀHq̇ + gᵀq̇` (up to a factor 2 and a constant, which do not move the minimiser).
    fn level_cost(&mut self, level: &CascadeLevel, eps: f64) {
        let h = &mut self.problem.hessian;
        let g = &mut self.problem.gradient;
        let rows_of_j = &mut self.rows_of_j;
        // ε I, written directly (the same numbers as `I · ε`: ε is finite and not negative).
        let n = h.nrows();
        let hs = h.as_mut_slice();
        hs.fill(0.0);
        for i in 0..n {
            hs[i + i * n] = eps;
        }
        g.fill(0.0);
        for term in level.active_terms() {
            if term.jacobian.is_square() && is_identity(&term.jacobian) {
                // A posture task (J = I): JᵀWJ is diag(W) and JᵀWv is W∘v, no products needed.
                for (i, w) in term.weight.iter().enumerate() {
                    h[(i, i)] += w;
                    g[i] -= w * term.reference[i];
                }
                continue;
            }
            // JᵀWJ row by row into the lower triangle (a few rows of n: nothing to block), and
            // JᵀW v_r. The rows of J are copied out first (J is stored by columns), so that
            // the innermost loop reads contiguous numbers; what is added, and in which order,
            // is the same.
            let (m, n) = term.jacobian.shape();
            if m == 0 {
                continue;
            }
            let j = term.jacobian.as_slice();
            rows_of_j.resize(m * n, 0.0);
            for (c, column) in j.chunks_exact(m).enumerate() {
                for (r, &v) in column.iter().enumerate() {
                    rows_of_j[r * n + c] = v;
                }
            }
            let hs = h.as_mut_slice();
            for r in 0..m {
                let w = term.weight[r];
                if w == 0.0 {
                    continue;
                }
                let row = &rows_of_j[r * n..(r + 1) * n];
                for c in 0..n {
                    let a = w * row[c];
                    if a == 0.0 {
                        continue;
                    }
                    g[c] -= a * term.reference[r];
                    for (hi, &ji) in hs[c + c * n..(c + 1) * n].iter_mut().zip(&row[c..]) {
                        *hi += a * ji;
                    }
                }
            }
        }
        // The upper triangle from the lower: Cholesky reads one triangle and Clarabel the other,
        // so both must hold the same numbers.
        let hs = h.as_mut_slice();
        for c in 0..n {
            for i in c + 1..n {
                hs[c + i * n] = hs[i + c * n];
            }
        }
    }

    /// The first non-finite entry of the level's cost (an overflow of finite task numbers).
    fn non_finite_cost(&self) -> Option<String> {
        let p = &self.problem;
        if all_finite(p.hessian.as_slice()) && all_finite(p.gradient.as_slice()) {
            return None;
        }
        let n = p.gradient.len();
        if let Some(k) = p.hessian.as_slice().iter().position(|v| !v.is_finite()) {
            return Some(format!("hessian[({}, {})]", k % n, k / n));
        }
        p.gradient
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| format!("gradient[{i}]"))
    }
}

/// `m.is_identity(0.0)` (entries within a relative `f64::EPSILON` of I's), checked over the
/// storage: most entries are exactly I's, which settles them without the tolerance.
fn is_identity(m: &nalgebra::DMatrix<f64>) -> bool {
    let n = m.nrows();
    if n == 0 {
        return true;
    }
    // Exactly I, the common case, without a branch per entry.
    let exact = m.is_square() && (0..n).all(|i| m[(i, i)] == 1.0) && is_diagonal(m);
    // Column by column (the storage's order), without a division per entry.
    exact
        || m.as_slice().chunks_exact(n).enumerate().all(|(c, column)| {
            column.iter().enumerate().all(|(r, &v)| {
                let e = if r == c { 1.0 } else { 0.0 };
                v == e || relative_eq(v, e)
            })
        })
}

/// Whether every number of `s` is finite, in one pass without branches (the common case of
/// the checks that then name the first one that is not).
fn all_finite(s: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    s.iter().fold(0u64, |bad, v| {
        bad | u64::from(v.to_bits() & EXPONENT == EXPONENT)
    }) == 0
}

/// approx's `relative_eq!(a, b, epsilon = 0.0)` for f64 (what `is_identity(0.0)` applies).
fn relative_eq(a: f64, b: f64) -> bool {
    if a == b {
        return true;
    }
    if a.is_infinite() || b.is_infinite() {
        return false;
    }
    let diff = (a - b).abs();
    diff <= 0.0 || diff <= a.abs().max(b.abs()) * f64::EPSILON
}

/// Checks the terms' shapes and weights, and, with `entries`, that every number is finite.
fn validate_tasks(nv: usize, levels: &[CascadeLevel], entries: bool) -> Result<(), IhqpError> {
    for (level, cascade_level) in levels.iter().enumerate() {
        if cascade_level.active.len() != cascade_level.terms.len() {
            return Err(IhqpError::InvalidTask {
                level,
                task: 0,
                reason: format!(
                    "{} activity flags for {} terms",
                    cascade_level.active.len(),
                    cascade_level.terms.len()
                ),
            });
        }
        for (task, term) in cascade_level.terms.iter().enumerate() {
            if !cascade_level.active[task] {
                continue;
            }
            let fail = |reason: String| IhqpError::InvalidTask {
                level,
                task,
                reason,
            };
            let (m, cols) = term.jacobian.shape();
            if cols != nv {
                return Err(fail(format!("jacobian is {m}×{cols}, expected {m}×{nv}")));
            }
            if term.reference.len() != m {
                return Err(fail(format!(
                    "reference has length {}, expected {m} (jacobian rows)",
                    term.reference.len()
                )));
            }
            if term.weight.len() != m {
                return Err(fail(format!(
                    "weight has length {}, expected {m} (jacobian rows)",
                    term.weight.len()
                )));
            }
            if !entries {
                continue;
            }
            if term.jacobian.iter().any(|v| !v.is_finite()) {
                return Err(fail("jacobian has a non-finite entry".to_string()));
            }
            if term.reference.iter().any(|v| !v.is_finite()) {
                return Err(fail("reference has a non-finite entry".to_string()));
            }
            if let Some(i) = term.weight.iter().position(|w| !w.is_finite() || *w < 0.0) {
                return Err(fail(format!(
                    "weight[{i}] = {} must be finite and >= 0",
                    term.weight[i]
                )));
            }
        }
    }
    Ok(())
}

/// Checks every constraint: its shape, and finite rows with bounds that some value satisfies.
fn validate_constraints(nv: usize, constraints: &[LinearConstraint]) -> Result<(), IhqpError> {
    for (index, constraint) in constraints.iter().enumerate() {
        let fail = |reason: String| IhqpError::InvalidConstraint { index, reason };
        let (c, cols) = constraint.matrix.shape();
        if cols != nv {
            return Err(fail(format!("matrix is {c}×{cols}, expected {c}×{nv}")));
        }
        for (what, bound) in [("lower", &constraint.lower), ("upper", &constraint.upper)] {
            if bound.len() != c {
                return Err(fail(format!(
                    "{what} has length {}, expected {c} (matrix rows)",
                    bound.len()
                )));
            }
        }
        // Every bound sound and every entry finite: nothing to name (the rows one by one
        // below find the first fault otherwise).
        let sound = |(&l, &u): (&f64, &f64)| {
            !(l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY)
        };
        if constraint
            .lower
            .iter()
            .zip(constraint.upper.iter())
            .all(sound)
            && all_finite(constraint.matrix.as_slice())
        {
            continue;
        }
        for i in 0..c {
            let (l, u) = (constraint.lower[i], constraint.upper[i]);
            if l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
                return Err(fail(format!("row {i} has empty or NaN bounds [{l}, {u}]")));
            }
            if !constraint.is_free(i) && constraint.matrix.row(i).iter().any(|v| !v.is_finite()) {
                return Err(fail(format!(
                    "row {i} of the matrix has a non-finite entry"
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
