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
use super::qp::{ActiveSet, QpError, QpOptions, QpProblem, QpStatus, QpWorkspace, SolvePath};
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
        let mut r = 0;
        for c in constraints {
            for i in 0..c.matrix.nrows() {
                if c.is_free(i) {
                    continue;
                }
                p.constraints.row_mut(r).copy_from(&c.matrix.row(i));
                p.lower[r] = c.lower[i];
                p.upper[r] = c.upper[i];
                r += 1;
            }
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
        h.fill_with_identity();
        *h *= eps;
        g.fill(0.0);
        for term in level.active_terms() {
            if term.jacobian.is_square() && term.jacobian.is_identity(0.0) {
                // A posture task (J = I): JᵀWJ is diag(W) and JᵀWv is W∘v, no products needed.
                for (i, w) in term.weight.iter().enumerate() {
                    h[(i, i)] += w;
                    g[i] -= w * term.reference[i];
                }
                continue;
            }
            // JᵀWJ row by row into the lower triangle (a few rows of n: nothing to block), and
            // JᵀW v_r; no buffer, so nothing to allocate.
            let (m, n) = term.jacobian.shape();
            let j = term.jacobian.as_slice();
            let hs = h.as_mut_slice();
            for r in 0..m {
                let w = term.weight[r];
                if w == 0.0 {
                    continue;
                }
                for c in 0..n {
                    let a = w * j[r + c * m];
                    if a == 0.0 {
                        continue;
                    }
                    g[c] -= a * term.reference[r];
                    for i in c..n {
                        hs[i + c * n] += a * j[r + i * m];
                    }
                }
            }
        }
        // The upper triangle from the lower: Cholesky reads one triangle and Clarabel the other,
        // so both must hold the same numbers.
        let n = h.nrows();
        for c in 0..n {
            for i in c + 1..n {
                h[(c, i)] = h[(i, c)];
            }
        }
    }

    /// The first non-finite entry of the level's cost (an overflow of finite task numbers).
    fn non_finite_cost(&self) -> Option<String> {
        let p = &self.problem;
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
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_matrix(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |_, _| rng.gen_range(-1.0..1.0))
    }

    fn random_vector(rng: &mut ChaCha8Rng, len: usize) -> DVector<f64> {
        DVector::from_fn(len, |_, _| rng.gen_range(-1.0..1.0))
    }

    fn pinv(m: &DMatrix<f64>) -> DMatrix<f64> {
        m.clone().pseudo_inverse(1e-10).expect("eps is positive")
    }

    fn assert_close(a: &DVector<f64>, b: &DVector<f64>, tolerance: f64) {
        let error = (a - b).amax();
        assert!(error <= tolerance, "‖a − b‖∞ = {error:e} > {tolerance:e}");
    }

    /// `x₁ = (√W₁J₁)⁺√W₁v₁`, then `x₂ = x₁ + (√W₂J₂N₁)⁺ √W₂(v₂ − J₂x₁)` with `N₁ = I − J₁⁺J₁`.
    fn null_space_projection(t1: &TaskTerm, t2: &TaskTerm) -> DVector<f64> {
        let n = t1.jacobian.ncols();
        let sqrt_w = |t: &TaskTerm| DMatrix::from_diagonal(&t.weight.map(f64::sqrt));
        let (s1, s2) = (sqrt_w(t1), sqrt_w(t2));
        let x1 = pinv(&(&s1 * &t1.jacobian)) * (&s1 * &t1.reference);
        let n1 = DMatrix::identity(n, n) - pinv(&t1.jacobian) * &t1.jacobian;
        x1.clone()
            + pinv(&(&s2 * &t2.jacobian * &n1)) * (&s2 * (&t2.reference - &t2.jacobian * &x1))
    }

    #[test]
    fn priorities_match_the_null_space_projection() {
        let mut rng = ChaCha8Rng::seed_from_u64(10);
        // (3×10, 4×10): both levels exactly solvable; (3×10, 12×10): level 2 is a weighted least
        // squares in level 1's null space, so its weights matter.
        for (m2, weighted) in [(4, false), (12, true), (4, true)] {
            for _ in 0..10 {
                let n = 10;
                let weight = |rng: &mut ChaCha8Rng, m: usize| {
                    if weighted {
                        DVector::from_fn(m, |_, _| rng.gen_range(0.1..2.0))
                    } else {
                        DVector::from_element(m, 1.0)
                    }
                };
                let t1 = TaskTerm {
                    jacobian: random_matrix(&mut rng, 3, n),
                    reference: random_vector(&mut rng, 3),
                    weight: weight(&mut rng, 3),
                };
                let t2 = TaskTerm {
                    jacobian: random_matrix(&mut rng, m2, n),
                    reference: random_vector(&mut rng, m2),
                    weight: weight(&mut rng, m2),
                };
                let expected = null_space_projection(&t1, &t2);
                // With ε = 0 the fast path returns the minimum-norm minimiser of each level, which is
                // what the pseudo-inverses compute.
                let solution = Ihqp::new(0.0)
                    .solve(n, &[vec![t1.clone()], vec![t2.clone()]], &[])
                    .unwrap();
                assert_close(&solution.qdot, &expected, 1e-9);
                assert_close(
                    &(&t1.jacobian * &solution.qdot),
                    &(&t1.jacobian * &expected),
                    1e-9,
                );
                assert_close(
                    &(&t2.jacobian * &solution.qdot),
                    &(&t2.jacobian * &expected),
                    1e-9,
                );
                // A tiny ε only moves the answer by O(ε).
                let solution = Ihqp::new(1e-12)
                    .solve(n, &[vec![t1], vec![t2]], &[])
                    .unwrap();
                assert_close(&solution.qdot, &expected, 1e-8);
            }
        }
    }

    #[test]
    fn clarabel_cascade_matches_the_unique_closed_form() {
        // 3 + 4 rows on 7 variables: the hierarchy determines q̇ completely, so any exact solver must
        // land on the closed form, even with ε = 0 where level 1 alone has many minimisers.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..10 {
            let t1 = TaskTerm::uniform(
                random_matrix(&mut rng, 3, 7),
                random_vector(&mut rng, 3),
                1.0,
            );
            let t2 = TaskTerm::uniform(
                random_matrix(&mut rng, 4, 7),
                random_vector(&mut rng, 4),
                1.0,
            );
            let expected = null_space_projection(&t1, &t2);
            let mut ihqp = Ihqp::new(0.0);
            ihqp.qp.fast_path = false;
            let solution = ihqp.solve(7, &[vec![t1], vec![t2]], &[]).unwrap();
            assert!(solution
                .levels
                .iter()
                .all(|l| l.as_ref().unwrap().path == SolvePath::Clarabel));
            assert_close(&solution.qdot, &expected, 1e-6);
        }
    }

    /// Random 3-level problem on `n` variables with a 6-row momentum-like equality `A q̇ = 0` and box
    /// bounds of half-width `bound` on the joints `q̇[6..]`.
    fn random_cascade(
        rng: &mut ChaCha8Rng,
        n: usize,
        bound: f64,
    ) -> (Vec<Vec<TaskTerm>>, Vec<LinearConstraint>) {
        let levels = vec![
            vec![TaskTerm::uniform(
                random_matrix(rng, 4, n),
                random_vector(rng, 4),
                1.0,
            )],
            vec![
                TaskTerm::uniform(random_matrix(rng, 3, n), random_vector(rng, 3), 2.0),
                TaskTerm::uniform(random_matrix(rng, 2, n), random_vector(rng, 2), 0.5),
            ],
            vec![TaskTerm {
                jacobian: DMatrix::identity(n, n),
                reference: random_vector(rng, n),
                weight: DVector::from_fn(n, |i, _| if i < 6 { 0.0 } else { 1.0 }),
            }],
        ];
        let mut bounds = DMatrix::zeros(n - 6, n);
        for i in 0..n - 6 {
            bounds[(i, i + 6)] = 1.0;
        }
        let constraints = vec![
            LinearConstraint::equality(random_matrix(rng, 6, n), DVector::zeros(6)),
            LinearConstraint {
                matrix: bounds,
                lower: DVector::from_element(n - 6, -bound),
                upper: DVector::from_element(n - 6, bound),
            },
        ];
        (levels, constraints)
    }

    fn level_residual(terms: &[TaskTerm], qdot: &DVector<f64>) -> f64 {
        terms.iter().map(|t| t.cost(qdot)).sum()
    }

    #[test]
    fn a_lower_level_never_worsens_a_higher_one() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let ihqp = Ihqp::new(1e-6);
        for _ in 0..20 {
            let (levels, constraints) = random_cascade(&mut rng, 20, 1e3);
            let full = ihqp.solve(20, &levels, &constraints).unwrap();
            for k in 0..levels.len() {
                let alone = ihqp.solve(20, &levels[..=k], &constraints).unwrap();
                let before = level_residual(&levels[k], &alone.qdot);
                let after = level_residual(&levels[k], &full.qdot);
                assert!(
                    (after - before).abs() <= 1e-8 * (1.0 + before),
                    "level {k}: {before} alone, {after} after the cascade"
                );
            }
        }
    }

    #[test]
    fn active_bounds_hold_and_keep_higher_levels_optimal() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let ihqp = Ihqp::new(1e-6);
        let mut clarabel_levels = 0;
        for _ in 0..20 {
            let (levels, constraints) = random_cascade(&mut rng, 20, 0.15);
            let full = ihqp.solve(20, &levels, &constraints).unwrap();
            clarabel_levels += full
                .levels
                .iter()
                .filter(|l| l.as_ref().unwrap().path == SolvePath::Clarabel)
                .count();
            let joints = full.qdot.rows(6, 14);
            assert!(
                joints.amax() <= 0.15 + 1e-7,
                "bound violated: {}",
                joints.amax()
            );
            for k in 0..levels.len() {
                let alone = ihqp.solve(20, &levels[..=k], &constraints).unwrap();
                let before = level_residual(&levels[k], &alone.qdot);
                let after = level_residual(&levels[k], &full.qdot);
                assert!(
                    after <= before + 1e-6 * (1.0 + before),
                    "level {k}: {before} alone, {after} after the cascade"
                );
            }
        }
        assert!(
            clarabel_levels >= 20,
            "bounds were rarely active ({clarabel_levels})"
        );
    }

    #[test]
    fn momentum_equality_holds_at_every_level() {
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        let ihqp = Ihqp::new(1e-6);
        for bound in [1e3, 0.15] {
            for _ in 0..10 {
                let (levels, constraints) = random_cascade(&mut rng, 20, bound);
                let a = &constraints[0].matrix;
                for k in 0..levels.len() {
                    let solution = ihqp.solve(20, &levels[..=k], &constraints).unwrap();
                    let momentum = (a * &solution.qdot).amax();
                    assert!(momentum <= 1e-8, "level {k}: ‖A q̇‖∞ = {momentum:e}");
                }
            }
        }
    }

    #[test]
    fn zero_weight_rows_are_left_to_lower_levels() {
        // Level 0 tracks q̇ = 1 on rows 0, 1 only; level 1 then sets rows 2, 3 freely.
        let posture = TaskTerm {
            jacobian: DMatrix::identity(4, 4),
            reference: DVector::from_element(4, 1.0),
            weight: DVector::from_vec(vec![1.0, 1.0, 0.0, 0.0]),
        };
        let lower = TaskTerm::uniform(
            DMatrix::identity(4, 4).rows(2, 2).into_owned(),
            DVector::from_element(2, 5.0),
            1.0,
        );
        let solution = Ihqp::new(0.0)
            .solve(4, &[vec![posture], vec![lower]], &[])
            .unwrap();
        assert_close(
            &solution.qdot,
            &DVector::from_vec(vec![1.0, 1.0, 5.0, 5.0]),
            1e-12,
        );
    }

    #[test]
    fn repeated_tasks_do_not_overconstrain() {
        // The same task at two levels stacks identical rows; compression keeps the QP well posed.
        let mut rng = ChaCha8Rng::seed_from_u64(15);
        let task = TaskTerm::uniform(
            random_matrix(&mut rng, 3, 6),
            random_vector(&mut rng, 3),
            1.0,
        );
        let last = TaskTerm::uniform(
            random_matrix(&mut rng, 2, 6),
            random_vector(&mut rng, 2),
            1.0,
        );
        let once = Ihqp::new(1e-6)
            .solve(6, &[vec![task.clone()], vec![last.clone()]], &[])
            .unwrap();
        let twice = Ihqp::new(1e-6)
            .solve(6, &[vec![task.clone()], vec![task], vec![last]], &[])
            .unwrap();
        assert_close(&once.qdot, &twice.qdot, 1e-9);
        assert!(twice
            .levels
            .iter()
            .all(|l| l.as_ref().unwrap().path == SolvePath::FastPath));
    }

    #[test]
    fn infeasible_constraints_name_the_first_level() {
        let task = TaskTerm::uniform(DMatrix::identity(2, 2), DVector::zeros(2), 1.0);
        let constraints = vec![LinearConstraint {
            matrix: DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]),
            lower: DVector::from_vec(vec![1.0, 1.0, f64::NEG_INFINITY]),
            upper: DVector::from_vec(vec![f64::INFINITY, f64::INFINITY, 1.0]),
        }];
        let error = Ihqp::new(1e-6)
            .solve(2, &[vec![task.clone()], vec![task]], &constraints)
            .unwrap_err();
        assert!(
            matches!(
                &error,
                IhqpError::Level {
                    level: 0,
                    source: QpError::Failed { .. }
                }
            ),
            "{error:?}"
        );
        assert_eq!(error.to_string(), "QP of level 0 failed");
    }

    #[test]
    fn a_failing_lower_level_is_named() {
        // Level 0 (q̇₀ = 0) is solved by the fast path; level 1 (q̇₁ = 5) pushes q̇₁ against its bound,
        // needs Clarabel, and one iteration is not enough.
        let level0 = TaskTerm::uniform(
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DVector::zeros(1),
            1.0,
        );
        let level1 = TaskTerm::uniform(
            DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
            DVector::from_element(1, 5.0),
            1.0,
        );
        let bound = LinearConstraint {
            matrix: DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
            lower: DVector::from_element(1, -1.0),
            upper: DVector::from_element(1, 1.0),
        };
        let mut ihqp = Ihqp::new(1e-6);
        ihqp.qp.max_iterations = 1;
        // Without the active-set step, level 1 (the only level with an active bound) needs Clarabel.
        ihqp.qp.active_set = false;
        let error = ihqp
            .solve(2, &[vec![level0], vec![level1]], &[bound])
            .unwrap_err();
        match error {
            IhqpError::Level {
                level: 1,
                source: QpError::Failed { status, .. },
            } => assert_eq!(status, "MaxIterations"),
            other => panic!("expected level 1 to fail, got {other:?}"),
        }
    }

    #[test]
    fn rejects_bad_tasks_constraints_and_eps() {
        let task = TaskTerm::uniform(DMatrix::identity(2, 3), DVector::zeros(2), 1.0);
        let ihqp = Ihqp::new(1e-6);
        assert_eq!(
            ihqp.solve(4, &[vec![task.clone()]], &[])
                .unwrap_err()
                .to_string(),
            "level 0, task 0: jacobian is 2×3, expected 2×4"
        );
        let mut negative = task.clone();
        negative.weight[1] = -1.0;
        assert_eq!(
            ihqp.solve(3, &[vec![task.clone()], vec![task.clone(), negative]], &[])
                .unwrap_err()
                .to_string(),
            "level 1, task 1: weight[1] = -1 must be finite and >= 0"
        );
        let constraint = LinearConstraint::equality(DMatrix::identity(1, 3), DVector::zeros(2));
        assert_eq!(
            ihqp.solve(3, &[vec![task.clone()]], &[constraint])
                .unwrap_err()
                .to_string(),
            "constraint 0: lower has length 2, expected 1 (matrix rows)"
        );
        assert_eq!(
            Ihqp::new(-1.0).solve(3, &[vec![task]], &[]).unwrap_err(),
            IhqpError::InvalidRegularization { value: -1.0 }
        );
        assert_eq!(ihqp.solve(3, &[], &[]).unwrap_err(), IhqpError::NoLevels);
    }
}
