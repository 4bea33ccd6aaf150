//! One QP level, `min ½ xᵀHx + gᵀx  s.t.  lower ≤ C x ≤ upper` (paper eq. 4), solved exactly: an
//! equality-only fast path, else Clarabel (the only file that uses clarabel).
//!
//! The paper's level cost `‖J x − v_r‖²_W + ε‖x‖²` is this form with `H = JᵀWJ + εI`, `g = −JᵀW v_r`.
//!
//! Why the fast path is exact: a convex QP's minimiser over the equality rows alone minimises over a
//! superset of the feasible set, so if it also satisfies every inequality row it is the optimum.
//! In a control tick most bounds are inactive, and the fast path costs a few dense factorisations
//! instead of ~20 interior-point iterations.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{Cholesky, DMatrix, DVector, SymmetricEigen};

/// Below this ratio of smallest to largest squared Cholesky pivot the projected Hessian is treated as
/// singular and solved by a pseudo-inverse instead: a regularisation `ε` this small relative to `‖H‖`
/// changes `x` by less than rounding would, and the pseudo-inverse picks the minimum-norm minimiser.
const SINGULAR_RATIO: f64 = 1e-10;

/// A dense convex QP: `min ½ xᵀHx + gᵀx  s.t.  lower ≤ C x ≤ upper`.
///
/// Rows with `lower == upper` are equalities (Clarabel `ZeroConeT`); `±∞` bounds make a row one-sided
/// or free. Units are the caller's (for the paper's levels `x = q̇` in `[rad/s]`, `[m/s]`).
#[derive(Debug, Clone, PartialEq)]
pub struct QpProblem {
    /// `H`, `n × n`, symmetric positive semidefinite.
    pub hessian: DMatrix<f64>,
    /// `g`, length `n`.
    pub gradient: DVector<f64>,
    /// `C`, `m × n` (use `DMatrix::zeros(0, n)` for none).
    pub constraints: DMatrix<f64>,
    /// Lower bounds, length `m`; `−∞` for none.
    pub lower: DVector<f64>,
    /// Upper bounds, length `m`; `+∞` for none.
    pub upper: DVector<f64>,
}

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

impl Side {
    fn bound(self, problem: &QpProblem, row: usize) -> f64 {
        match self {
            Side::Lower => problem.lower[row],
            Side::Upper => problem.upper[row],
        }
    }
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

impl QpProblem {
    /// Number of variables `n`.
    pub fn nv(&self) -> usize {
        self.gradient.len()
    }

    /// Checks shapes, finiteness, bound order and symmetry of `H`; [`QpProblem::solve`] calls it first.
    pub fn validate(&self) -> Result<(), QpError> {
        let n = self.gradient.len();
        let m = self.constraints.nrows();
        let shape = |r: usize, c: usize| format!("{r}×{c}");
        if self.hessian.shape() != (n, n) {
            let (r, c) = self.hessian.shape();
            return Err(QpError::Dimension {
                what: "hessian",
                expected: format!("{n}×{n} (n = gradient length)"),
                found: shape(r, c),
            });
        }
        if self.constraints.ncols() != n {
            return Err(QpError::Dimension {
                what: "constraints",
                expected: format!("m×{n} (n = gradient length)"),
                found: shape(m, self.constraints.ncols()),
            });
        }
        for (what, bound) in [("lower", &self.lower), ("upper", &self.upper)] {
            if bound.len() != m {
                return Err(QpError::Dimension {
                    what,
                    expected: format!("length {m} (rows of constraints)"),
                    found: format!("length {}", bound.len()),
                });
            }
        }
        // Column-major slices: nalgebra's strided iterators are several times slower on this hot path.
        let finite = |what: &str, matrix: &DMatrix<f64>| -> Result<(), QpError> {
            match matrix.as_slice().iter().position(|v| !v.is_finite()) {
                Some(k) => Err(QpError::NotFinite {
                    what: format!("{what}[({}, {})]", k % matrix.nrows(), k / matrix.nrows()),
                }),
                None => Ok(()),
            }
        };
        finite("hessian", &self.hessian)?;
        finite("constraints", &self.constraints)?;
        if let Some(i) = self.gradient.as_slice().iter().position(|v| !v.is_finite()) {
            return Err(QpError::NotFinite {
                what: format!("gradient[{i}]"),
            });
        }
        for row in 0..m {
            let (lower, upper) = (self.lower[row], self.upper[row]);
            for (what, v) in [("lower", lower), ("upper", upper)] {
                if v.is_nan() {
                    return Err(QpError::NotFinite {
                        what: format!("{what}[{row}]"),
                    });
                }
            }
            if lower > upper || lower == f64::INFINITY || upper == f64::NEG_INFINITY {
                return Err(QpError::InvalidBounds { row, lower, upper });
            }
        }
        // Clarabel reads only the upper triangle and the fast path all of H, so an asymmetric H
        // would make the two paths solve different problems.
        let h = self.hessian.as_slice();
        let scale = h.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        for col in 0..n {
            for row in 0..col {
                let (value, mirror) = (h[row + col * n], h[col + row * n]);
                if (value - mirror).abs() > 1e-10 * scale {
                    return Err(QpError::NotSymmetric {
                        row,
                        col,
                        value,
                        mirror,
                    });
                }
            }
        }
        Ok(())
    }

    /// Solves the QP: validate, then the fast path (if enabled and it satisfies every row), else Clarabel.
    pub fn solve(&self, options: &QpOptions) -> Result<QpSolution, QpError> {
        self.solve_warm(options, &mut ActiveSet::default())
    }

    /// As [`solve`](Self::solve), with an active-set step between the fast path and Clarabel:
    /// starting from `active` (the bounds held at the previous solve, e.g. the last control
    /// tick), bounds are added while violated and dropped while their multiplier has the wrong
    /// sign; a point that passes the KKT conditions (primal and dual feasibility, stationarity)
    /// is the exact optimum of the convex QP. `active` is updated for the next call.
    pub fn solve_warm(
        &self,
        options: &QpOptions,
        active: &mut ActiveSet,
    ) -> Result<QpSolution, QpError> {
        self.validate()?;
        let rows = Rows::classify(self);
        let equalities: Vec<(usize, f64)> = rows
            .equalities
            .iter()
            .map(|&i| (i, self.lower[i]))
            .collect();
        // Computed only where needed: a warm start that holds bounds goes straight to the active set.
        let mut basis: Option<EqualityBasis> = None;
        if options.fast_path {
            active.bounds.retain(|&(i, side)| {
                i < self.constraints.nrows()
                    && self.lower[i] != self.upper[i]
                    && side.bound(self, i).is_finite()
            });
            if active.bounds.is_empty() {
                let basis = basis.get_or_insert_with(|| {
                    EqualityBasis::compute(self, &equalities, options.rank_tolerance)
                });
                if let Some(x) = self.equality_optimum(basis) {
                    if self.is_feasible(&x, options.feasibility_tolerance) {
                        return Ok(QpSolution {
                            x,
                            status: QpStatus::Solved,
                            iterations: 0,
                            path: SolvePath::FastPath,
                        });
                    }
                }
            }
            if !options.active_set {
                active.bounds.clear();
            } else if let Some((x, iterations)) = self.active_set(options, &equalities, active) {
                let path = if active.bounds.is_empty() {
                    SolvePath::FastPath
                } else {
                    SolvePath::ActiveSet
                };
                return Ok(QpSolution {
                    x,
                    status: QpStatus::Solved,
                    iterations,
                    path,
                });
            }
        }
        // The orthonormal basis conditions Clarabel's equality rows far better than the raw rows, but
        // it only describes the same set when the rows are consistent; otherwise Clarabel gets the
        // raw rows and can certify infeasibility.
        let basis = basis
            .unwrap_or_else(|| EqualityBasis::compute(self, &equalities, options.rank_tolerance));
        let consistent = self.is_consistent(&rows.equalities, &basis, options);
        let solution = self.solve_with_clarabel(&rows, consistent.then_some(&basis), options)?;
        // Warm start for the next call: the bounds Clarabel's optimum sits on.
        active.bounds = self.bounds_held(&solution.x, 1e-7);
        Ok(solution)
    }

    /// The inequality sides that `x` holds within `tolerance · (1 + |bound|)`.
    fn bounds_held(&self, x: &DVector<f64>, tolerance: f64) -> Vec<(usize, Side)> {
        let cx = &self.constraints * x;
        let mut held = Vec::new();
        for i in 0..cx.len() {
            if self.lower[i] == self.upper[i] {
                continue;
            }
            for side in [Side::Lower, Side::Upper] {
                let b = side.bound(self, i);
                if b.is_finite() && (cx[i] - b).abs() <= tolerance * (1.0 + b.abs()) {
                    held.push((i, side));
                }
            }
        }
        held
    }

    /// Primal active-set iterations from `active`; `Some((x, iterations))` only at a KKT point.
    fn active_set(
        &self,
        options: &QpOptions,
        equalities: &[(usize, f64)],
        active: &mut ActiveSet,
    ) -> Option<(DVector<f64>, u32)> {
        let tol = options.feasibility_tolerance;
        let max_iterations = 12 + active.bounds.len();
        for iteration in 0..max_iterations {
            let mut rows: Vec<(usize, f64)> = equalities.to_vec();
            rows.extend(
                active
                    .bounds
                    .iter()
                    .map(|&(i, side)| (i, side.bound(self, i))),
            );
            let basis = EqualityBasis::compute(self, &rows, options.rank_tolerance);
            let x = self.equality_optimum(&basis)?;
            // Primal: add the most violated inequality side.
            let cx = &self.constraints * &x;
            let mut worst: Option<(usize, Side, f64)> = None;
            for i in 0..cx.len() {
                if self.lower[i] == self.upper[i] || active.bounds.iter().any(|&(j, _)| j == i) {
                    continue;
                }
                let (l, u) = (self.lower[i], self.upper[i]);
                let below = (l - cx[i]) / (1.0 + l.abs());
                let above = (cx[i] - u) / (1.0 + u.abs());
                for (side, v) in [(Side::Lower, below), (Side::Upper, above)] {
                    if v > tol && worst.is_none_or(|w| v > w.2) {
                        worst = Some((i, side, v));
                    }
                }
            }
            if let Some((i, side, _)) = worst {
                active.bounds.push((i, side));
                continue;
            }
            // Inconsistent equalities (or held bounds that contradict them) are Clarabel's to report.
            if !self.is_feasible(&x, tol) {
                return None;
            }
            // Dual: stationarity H x + g + Σ ν_i a_i = 0 over the equality and held rows.
            let k = rows.len();
            if k == 0 {
                return Some((x, iteration as u32));
            }
            let mut at = DMatrix::zeros(self.nv(), k);
            for (c, &(i, _)) in rows.iter().enumerate() {
                at.set_column(c, &self.constraints.row(i).transpose());
            }
            let r = -(&self.hessian * &x + &self.gradient);
            // Normal equations (k × k Cholesky) when the rows are independent, else the SVD's
            // least-squares solution; the residual check below decides either way.
            let nu = match (at.tr_mul(&at)).cholesky() {
                Some(chol) => chol.solve(&at.tr_mul(&r)),
                None => at.clone().svd(true, true).solve(&r, 1e-12).ok()?,
            };
            let scale = 1.0 + r.amax() + self.gradient.amax();
            if (&at * &nu - &r).amax() > 1e-9 * scale {
                return None;
            }
            // An upper bound needs ν ≥ 0, a lower bound ν ≤ 0; drop the worst offender.
            let offset = equalities.len();
            let mut wrong: Option<(usize, f64)> = None;
            for (w, &(_, side)) in active.bounds.iter().enumerate() {
                let v = nu[offset + w] * if side == Side::Upper { 1.0 } else { -1.0 };
                if v < -1e-9 * scale && wrong.is_none_or(|(_, best)| v < best) {
                    wrong = Some((w, v));
                }
            }
            match wrong {
                Some((w, _)) => {
                    active.bounds.remove(w);
                }
                None => return Some((x, iteration as u32)),
            }
        }
        None
    }

    /// `min ½ xᵀHx + gᵀx  s.t.  Yᵀx = d` by the null-space method; `None` if that problem is
    /// unbounded or not convex.
    ///
    /// `x = x₀ + z` with `x₀ = Y d`, the minimum-norm point of the equalities, and `z` in their null
    /// space, the range of the projector `P = I − YYᵀ`. Instead of forming a null-space basis `Z`, `z`
    /// solves `M z = −P(H x₀ + g)` with `M = PHP + σ YYᵀ`: on the null space `M` acts as `ZᵀHZ`, and on
    /// the row space as `σ I`, which forces `Yᵀz = 0` and, with `σ` on the scale of `H`, keeps `M` as well
    /// conditioned as `ZᵀHZ`. It costs four thin products and one `n × n` Cholesky.
    fn equality_optimum(&self, basis: &EqualityBasis) -> Option<DVector<f64>> {
        let y = &basis.directions;
        let x0 = y * &basis.rhs;
        let c = &self.hessian * &x0 + &self.gradient;
        let (m, b) = if y.ncols() == 0 {
            (self.hessian.clone(), c)
        } else {
            let sigma = self.hessian.diagonal().max().max(f64::MIN_POSITIVE);
            let hy = &self.hessian * y;
            let hp = &self.hessian - &hy * y.transpose();
            let mut yt_hp = y.transpose() * &hp;
            yt_hp -= y.transpose() * sigma;
            let mut m = hp - y * yt_hp;
            // Rounding makes M slightly asymmetric; Cholesky and the eigen-solver read one triangle.
            let mirrored = m.transpose();
            m += mirrored;
            m *= 0.5;
            let b = &c - y * (y.transpose() * &c);
            (m, b)
        };
        let mut z = projected_solve(m, &b)?;
        if y.ncols() > 0 {
            // Remove the rounding-level row-space part, so the equalities hold to machine precision.
            let along = y.transpose() * &z;
            z -= y * along;
        }
        Some(x0 + z)
    }

    /// Every row within `tolerance · (1 + |bound|)` of its bounds.
    fn is_feasible(&self, x: &DVector<f64>, tolerance: f64) -> bool {
        let cx = &self.constraints * x;
        (0..cx.len()).all(|i| {
            let (lower, upper) = (self.lower[i], self.upper[i]);
            cx[i] >= lower - tolerance * (1.0 + lower.abs())
                && cx[i] <= upper + tolerance * (1.0 + upper.abs())
        })
    }

    /// The raw equality rows hold at the basis' minimum-norm point, so the basis describes the same set.
    fn is_consistent(
        &self,
        equalities: &[usize],
        basis: &EqualityBasis,
        options: &QpOptions,
    ) -> bool {
        let x0 = &basis.directions * &basis.rhs;
        equalities.iter().all(|&i| {
            let value = self.constraints.row(i).dot(&x0.transpose());
            (value - self.lower[i]).abs()
                <= options.feasibility_tolerance * (1.0 + self.lower[i].abs())
        })
    }

    fn solve_with_clarabel(
        &self,
        rows: &Rows,
        basis: Option<&EqualityBasis>,
        options: &QpOptions,
    ) -> Result<QpSolution, QpError> {
        let n = self.nv();
        // Clarabel's form: A x + s = b with s in a cone. Equalities go to the zero cone; each finite
        // side of an inequality becomes one nonnegative-cone row: C x ≤ u as (C, u), C x ≥ l as (−C, −l).
        let n_equalities = basis.map_or(rows.equalities.len(), |basis| basis.directions.ncols());
        let n_sides = rows.upper_sides.len() + rows.lower_sides.len();
        let mut a = DMatrix::zeros(n_equalities + n_sides, n);
        let mut b = Vec::with_capacity(n_equalities + n_sides);
        match basis {
            Some(basis) => {
                a.rows_mut(0, n_equalities)
                    .copy_from(&basis.directions.transpose());
                b.extend(basis.rhs.iter());
            }
            None => {
                for (k, &i) in rows.equalities.iter().enumerate() {
                    a.row_mut(k).copy_from(&self.constraints.row(i));
                    b.push(self.lower[i]);
                }
            }
        }
        let mut k = n_equalities;
        for &i in &rows.upper_sides {
            a.row_mut(k).copy_from(&self.constraints.row(i));
            b.push(self.upper[i]);
            k += 1;
        }
        for &i in &rows.lower_sides {
            a.row_mut(k).copy_from(&(-self.constraints.row(i)));
            b.push(-self.lower[i]);
            k += 1;
        }
        let mut cones = Vec::new();
        if n_equalities > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_equalities));
        }
        if n_sides > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_sides));
        }

        let settings = DefaultSettings::<f64> {
            verbose: false,
            max_iter: options.max_iterations,
            tol_gap_abs: options.tolerance,
            tol_gap_rel: options.tolerance,
            tol_feas: options.tolerance,
            ..DefaultSettings::default()
        };

        let p = csc(&self.hessian, true);
        let a = csc(&a, false);
        let q: Vec<f64> = self.gradient.iter().copied().collect();
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|error| {
            QpError::Setup {
                message: error.to_string(),
            }
        })?;
        solver.solve();
        let solution = &solver.solution;
        let status = match solution.status {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            other => {
                return Err(QpError::Failed {
                    status: format!("{other:?}"),
                    iterations: solution.iterations,
                })
            }
        };
        let x = DVector::from_column_slice(&solution.x);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(QpError::NotFiniteSolution {
                status: format!("{:?}", solution.status),
            });
        }
        Ok(QpSolution {
            x,
            status,
            iterations: solution.iterations,
            path: SolvePath::Clarabel,
        })
    }
}

/// The rows of `C` by kind.
struct Rows {
    /// `lower == upper`.
    equalities: Vec<usize>,
    /// Inequality rows with a finite upper bound.
    upper_sides: Vec<usize>,
    /// Inequality rows with a finite lower bound.
    lower_sides: Vec<usize>,
}

impl Rows {
    fn classify(problem: &QpProblem) -> Self {
        let mut rows = Rows {
            equalities: Vec::new(),
            upper_sides: Vec::new(),
            lower_sides: Vec::new(),
        };
        for i in 0..problem.constraints.nrows() {
            let (lower, upper) = (problem.lower[i], problem.upper[i]);
            if lower == upper {
                rows.equalities.push(i);
                continue;
            }
            if upper.is_finite() {
                rows.upper_sides.push(i);
            }
            if lower.is_finite() {
                rows.lower_sides.push(i);
            }
        }
        rows
    }
}

/// The equality rows `E x = e` compressed to an orthonormal basis of their row space: `Yᵀ x = d`.
struct EqualityBasis {
    /// `Y`, `n × r`, orthonormal columns spanning the row space of `E`.
    directions: DMatrix<f64>,
    /// `d`, length `r`.
    rhs: DVector<f64>,
}

impl EqualityBasis {
    /// Modified Gram–Schmidt with pivoting on the unit-normalised rows, largest residual first, with
    /// one re-orthogonalisation pass: a row whose residual falls below `rank_tolerance` lies in the
    /// span of the rows already taken and is dropped, so redundant rows never reach a factorisation.
    fn compute(problem: &QpProblem, equalities: &[(usize, f64)], rank_tolerance: f64) -> Self {
        let n = problem.nv();
        // Residual rows are kept as columns, contiguous in nalgebra's column-major storage.
        let mut residual = DMatrix::zeros(n, equalities.len());
        let mut rhs = DVector::zeros(equalities.len());
        let mut live = Vec::with_capacity(equalities.len());
        for (k, &(i, value)) in equalities.iter().enumerate() {
            let row = problem.constraints.row(i);
            let norm = row.norm();
            // A zero row constrains nothing (if its bound is 0); the consistency check catches 0 = 1.
            if norm > 0.0 {
                residual.set_column(k, &(row.transpose() / norm));
                rhs[k] = value / norm;
                live.push(k);
            }
        }
        let mut basis: Vec<DVector<f64>> = Vec::new();
        let mut values: Vec<f64> = Vec::new();
        while !live.is_empty() {
            let (slot, norm) = live
                .iter()
                .enumerate()
                .map(|(slot, &k)| (slot, residual.column(k).norm()))
                .fold((0, f64::NEG_INFINITY), |best, cur| {
                    if cur.1 > best.1 {
                        cur
                    } else {
                        best
                    }
                });
            if norm <= rank_tolerance {
                break;
            }
            let k = live.swap_remove(slot);
            let mut q = residual.column(k) / norm;
            let mut d = rhs[k] / norm;
            for (p, &dp) in basis.iter().zip(&values) {
                let c = p.dot(&q);
                q.axpy(-c, p, 1.0);
                d -= c * dp;
            }
            let renorm = q.norm();
            q /= renorm;
            d /= renorm;
            for &j in &live {
                let c = q.dot(&residual.column(j));
                residual.column_mut(j).axpy(-c, &q, 1.0);
                rhs[j] -= c * d;
            }
            basis.push(q);
            values.push(d);
        }
        let directions = if basis.is_empty() {
            DMatrix::zeros(n, 0)
        } else {
            DMatrix::from_columns(&basis)
        };
        EqualityBasis {
            directions,
            rhs: DVector::from_vec(values),
        }
    }
}

/// `y = −A⁺ b` for symmetric PSD `A`: Cholesky when well conditioned, else the eigen-decomposition with
/// eigenvalues below `SINGULAR_RATIO · λ_max` treated as zero. `None` if `b` has a component along
/// such a direction (unbounded below) or `A` has a clearly negative eigenvalue (not convex).
fn projected_solve(a: DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    if b.is_empty() {
        return Some(DVector::zeros(0));
    }
    if let Some(cholesky) = Cholesky::new(a.clone()) {
        let pivots = cholesky.l_dirty().diagonal().map(|l| l * l);
        if pivots.min() > SINGULAR_RATIO * pivots.max() {
            return Some(-cholesky.solve(b));
        }
    }
    let eigen = SymmetricEigen::new(a);
    let largest = eigen.eigenvalues.amax();
    let cutoff = SINGULAR_RATIO * largest;
    let scale = 1.0 + b.amax();
    let mut y = DVector::zeros(b.len());
    for (i, &lambda) in eigen.eigenvalues.iter().enumerate() {
        let v = eigen.eigenvectors.column(i);
        let along = v.dot(b);
        if lambda > cutoff {
            y.axpy(-along / lambda, &v, 1.0);
        } else if lambda < -cutoff.max(f64::EPSILON) || along.abs() > 1e-9 * scale {
            return None;
        }
    }
    Some(y)
}

/// Dense → Clarabel CSC, dropping exact zeros; `upper_only` keeps the upper triangle (for `P`).
fn csc(matrix: &DMatrix<f64>, upper_only: bool) -> CscMatrix<f64> {
    let (m, n) = matrix.shape();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        let rows = if upper_only { (j + 1).min(m) } else { m };
        for i in 0..rows {
            let v = matrix[(i, j)];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn fast() -> QpOptions {
        QpOptions::default()
    }

    fn clarabel() -> QpOptions {
        QpOptions {
            fast_path: false,
            ..QpOptions::default()
        }
    }

    fn random_matrix(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |_, _| rng.gen_range(-1.0..1.0))
    }

    fn random_vector(rng: &mut ChaCha8Rng, len: usize) -> DVector<f64> {
        DVector::from_fn(len, |_, _| rng.gen_range(-1.0..1.0))
    }

    /// `H = MᵀM + 0.1 I`, well conditioned and positive definite.
    fn random_hessian(rng: &mut ChaCha8Rng, n: usize) -> DMatrix<f64> {
        let m = random_matrix(rng, n, n);
        m.tr_mul(&m) + DMatrix::identity(n, n) * 0.1
    }

    fn unconstrained(hessian: DMatrix<f64>, gradient: DVector<f64>) -> QpProblem {
        let n = gradient.len();
        QpProblem {
            hessian,
            gradient,
            constraints: DMatrix::zeros(0, n),
            lower: DVector::zeros(0),
            upper: DVector::zeros(0),
        }
    }

    /// The QP with equality rows `A x = b` appended.
    fn with_rows(
        mut problem: QpProblem,
        rows: &DMatrix<f64>,
        lower: &DVector<f64>,
        upper: &DVector<f64>,
    ) -> QpProblem {
        let m = problem.constraints.nrows();
        let k = rows.nrows();
        let n = problem.nv();
        let mut c = DMatrix::zeros(m + k, n);
        c.rows_mut(0, m).copy_from(&problem.constraints);
        c.rows_mut(m, k).copy_from(rows);
        problem.constraints = c;
        problem.lower =
            DVector::from_iterator(m + k, problem.lower.iter().chain(lower.iter()).copied());
        problem.upper =
            DVector::from_iterator(m + k, problem.upper.iter().chain(upper.iter()).copied());
        problem
    }

    fn assert_close(a: &DVector<f64>, b: &DVector<f64>, tolerance: f64) {
        let error = (a - b).amax();
        assert!(
            error <= tolerance,
            "‖a − b‖∞ = {error:e} > {tolerance:e}\na = {a}\nb = {b}"
        );
    }

    /// KKT system `[H Aᵀ; A 0] [x; λ] = [−g; b]`, solved by LU.
    fn kkt_by_hand(
        h: &DMatrix<f64>,
        g: &DVector<f64>,
        a: &DMatrix<f64>,
        b: &DVector<f64>,
    ) -> DVector<f64> {
        let (n, p) = (g.len(), b.len());
        let mut k = DMatrix::zeros(n + p, n + p);
        k.view_mut((0, 0), (n, n)).copy_from(h);
        k.view_mut((0, n), (n, p)).copy_from(&a.transpose());
        k.view_mut((n, 0), (p, n)).copy_from(a);
        let mut rhs = DVector::zeros(n + p);
        rhs.rows_mut(0, n).copy_from(&(-g));
        rhs.rows_mut(n, p).copy_from(b);
        let solution = k.lu().solve(&rhs).expect("KKT matrix is nonsingular");
        solution.rows(0, n).into_owned()
    }

    #[test]
    fn unconstrained_minimum_is_minus_h_inverse_g() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let h = random_hessian(&mut rng, 6);
        let g = random_vector(&mut rng, 6);
        let expected = -h.clone().cholesky().unwrap().solve(&g);
        let problem = unconstrained(h, g);
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::FastPath);
        assert_close(&solution.x, &expected, 1e-12);
        let solution = problem.solve(&clarabel()).unwrap();
        assert_eq!(solution.path, SolvePath::Clarabel);
        assert_close(&solution.x, &expected, 1e-7);
    }

    #[test]
    fn equality_constrained_minimum_matches_the_kkt_system() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let h = random_hessian(&mut rng, 7);
        let g = random_vector(&mut rng, 7);
        let a = random_matrix(&mut rng, 3, 7);
        let b = random_vector(&mut rng, 3);
        let expected = kkt_by_hand(&h, &g, &a, &b);
        let problem = with_rows(unconstrained(h, g), &a, &b, &b);
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::FastPath);
        assert_close(&solution.x, &expected, 1e-11);
        assert_close(&solution.x, &problem.solve(&clarabel()).unwrap().x, 1e-7);
    }

    #[test]
    fn box_constrained_2d_stops_at_the_active_bound() {
        // min (x₀ − 2)² + (x₁ − 0.5)² on the box [0, 1]²: the answer is (1, 0.5), x₀'s upper bound active.
        let problem = QpProblem {
            hessian: DMatrix::identity(2, 2) * 2.0,
            gradient: DVector::from_vec(vec![-4.0, -1.0]),
            constraints: DMatrix::identity(2, 2),
            lower: DVector::zeros(2),
            upper: DVector::from_element(2, 1.0),
        };
        let expected = DVector::from_vec(vec![1.0, 0.5]);
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::ActiveSet);
        assert_eq!(solution.status, QpStatus::Solved);
        assert!(solution.iterations > 0);
        assert_close(&solution.x, &expected, 1e-12);
        let clarabel = problem
            .solve(&QpOptions {
                fast_path: false,
                ..fast()
            })
            .unwrap();
        assert_eq!(clarabel.path, SolvePath::Clarabel);
        assert_close(&clarabel.x, &expected, 1e-7);
        // Widening the box makes the bound inactive, and the fast path then finds (2, 0.5) exactly.
        let wide = QpProblem {
            upper: DVector::from_element(2, 3.0),
            ..problem
        };
        let solution = wide.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::FastPath);
        assert_close(&solution.x, &DVector::from_vec(vec![2.0, 0.5]), 1e-14);
    }

    #[test]
    fn one_sided_and_free_rows_are_honoured() {
        // min ½‖x − (3, −3, 1)‖² with x₀ ≤ 1, x₁ ≥ −1 and a free row on x₂.
        let problem = QpProblem {
            hessian: DMatrix::identity(3, 3),
            gradient: DVector::from_vec(vec![-3.0, 3.0, -1.0]),
            constraints: DMatrix::identity(3, 3),
            lower: DVector::from_vec(vec![f64::NEG_INFINITY, -1.0, f64::NEG_INFINITY]),
            upper: DVector::from_vec(vec![1.0, f64::INFINITY, f64::INFINITY]),
        };
        let solution = problem.solve(&fast()).unwrap();
        assert_close(&solution.x, &DVector::from_vec(vec![1.0, -1.0, 1.0]), 1e-7);
    }

    /// Random problem with 2 equalities and box rows on every variable, of half-width `box_size`
    /// around the origin.
    fn random_problem(rng: &mut ChaCha8Rng, n: usize, box_size: f64) -> QpProblem {
        let h = random_hessian(rng, n);
        let g = random_vector(rng, n) * 3.0;
        let a = random_matrix(rng, 2, n);
        let b = random_vector(rng, 2) * 0.1;
        let problem = with_rows(unconstrained(h, g), &a, &b, &b);
        with_rows(
            problem,
            &DMatrix::identity(n, n),
            &DVector::from_element(n, -box_size),
            &DVector::from_element(n, box_size),
        )
    }

    #[test]
    fn fast_path_matches_clarabel_when_bounds_are_inactive() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let n = rng.gen_range(4..12);
            let problem = random_problem(&mut rng, n, 1e3);
            let fast_solution = problem.solve(&fast()).unwrap();
            assert_eq!(fast_solution.path, SolvePath::FastPath);
            let clarabel_solution = problem.solve(&clarabel()).unwrap();
            assert_close(&fast_solution.x, &clarabel_solution.x, 1e-7);
        }
    }

    #[test]
    fn clarabel_active_set_resolved_exactly_gives_the_same_point() {
        // With active bounds the fast path cannot answer, so check Clarabel independently: turning
        // its active rows into equalities, the exact equality-only solve must land on the same x.
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut tested = 0;
        for _ in 0..20 {
            let n = rng.gen_range(4..12);
            let problem = random_problem(&mut rng, n, 0.3);
            let solution = problem
                .solve(&QpOptions {
                    fast_path: false,
                    ..fast()
                })
                .unwrap();
            if problem.solve(&fast()).unwrap().path == SolvePath::FastPath {
                continue;
            }
            tested += 1;
            let cx = &problem.constraints * &solution.x;
            let mut pinned = problem.clone();
            for i in 2..problem.constraints.nrows() {
                if (cx[i] - problem.upper[i]).abs() < 1e-6 {
                    pinned.lower[i] = problem.upper[i];
                } else if (cx[i] - problem.lower[i]).abs() < 1e-6 {
                    pinned.upper[i] = problem.lower[i];
                }
            }
            let exact = pinned.solve(&fast()).unwrap();
            assert_ne!(exact.path, SolvePath::Clarabel);
            assert_close(&solution.x, &exact.x, 1e-7);
        }
        assert!(tested >= 10, "only {tested} problems had active bounds");
    }

    #[test]
    fn redundant_equality_rows_are_compressed_away() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = 8;
        let h = random_hessian(&mut rng, n);
        let g = random_vector(&mut rng, n);
        let a = random_matrix(&mut rng, 3, n);
        let b = random_vector(&mut rng, 3);
        let expected = kkt_by_hand(&h, &g, &a, &b);
        // Rows: a, 2a₀, a₀ + a₁ (consistent multiples and combinations), and a zero row with rhs 0.
        let mut rows = DMatrix::zeros(6, n);
        rows.rows_mut(0, 3).copy_from(&a);
        rows.row_mut(3).copy_from(&(a.row(0) * 2.0));
        rows.row_mut(4).copy_from(&(a.row(0) + a.row(1)));
        let rhs = DVector::from_vec(vec![b[0], b[1], b[2], 2.0 * b[0], b[0] + b[1], 0.0]);
        let problem = with_rows(unconstrained(h, g), &rows, &rhs, &rhs);
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::FastPath);
        assert_close(&solution.x, &expected, 1e-11);
        assert_close(&problem.solve(&clarabel()).unwrap().x, &expected, 1e-7);
    }

    #[test]
    fn singular_hessian_gives_the_minimum_norm_minimiser() {
        // ½(x₀ + x₁ − 2)²: every point on x₀ + x₁ = 2 is optimal; the fast path picks (1, 1).
        let problem = unconstrained(
            DMatrix::from_element(2, 2, 1.0),
            DVector::from_vec(vec![-2.0, -2.0]),
        );
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::FastPath);
        assert_close(&solution.x, &DVector::from_vec(vec![1.0, 1.0]), 1e-12);
    }

    #[test]
    fn linear_cost_goes_to_clarabel_and_stops_at_the_box() {
        // H = 0: the equality-only problem is unbounded, so only the bounds make it solvable.
        let problem = QpProblem {
            hessian: DMatrix::zeros(2, 2),
            gradient: DVector::from_vec(vec![1.0, -1.0]),
            constraints: DMatrix::identity(2, 2),
            lower: DVector::from_element(2, -1.0),
            upper: DVector::from_element(2, 1.0),
        };
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::Clarabel);
        assert_close(&solution.x, &DVector::from_vec(vec![-1.0, 1.0]), 1e-7);
    }

    #[test]
    fn infeasible_bounds_fail_with_a_status() {
        // x₀ ≥ 1, x₁ ≥ 1 and x₀ + x₁ ≤ 1 have no common point.
        let problem = QpProblem {
            hessian: DMatrix::identity(2, 2),
            gradient: DVector::zeros(2),
            constraints: DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]),
            lower: DVector::from_vec(vec![1.0, 1.0, f64::NEG_INFINITY]),
            upper: DVector::from_vec(vec![f64::INFINITY, f64::INFINITY, 1.0]),
        };
        match problem.solve(&fast()) {
            Err(QpError::Failed { status, .. }) => {
                assert!(status.contains("Infeasible"), "{status}")
            }
            other => panic!("expected Failed, got {other:?}"),
        }
    }

    #[test]
    fn inconsistent_equalities_fail_with_a_status() {
        // x₀ = 1 and x₀ = 2.
        let problem = QpProblem {
            hessian: DMatrix::identity(2, 2),
            gradient: DVector::zeros(2),
            constraints: DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 1.0, 0.0]),
            lower: DVector::from_vec(vec![1.0, 2.0]),
            upper: DVector::from_vec(vec![1.0, 2.0]),
        };
        match problem.solve(&fast()) {
            Err(QpError::Failed { status, .. }) => {
                assert!(status.contains("Infeasible"), "{status}")
            }
            other => panic!("expected Failed, got {other:?}"),
        }
    }

    #[test]
    fn lower_above_upper_names_the_row() {
        let mut problem = with_rows(
            unconstrained(DMatrix::identity(2, 2), DVector::zeros(2)),
            &DMatrix::identity(2, 2),
            &DVector::from_vec(vec![0.0, 2.0]),
            &DVector::from_vec(vec![1.0, 1.0]),
        );
        let error = problem.solve(&fast()).unwrap_err();
        assert_eq!(
            error,
            QpError::InvalidBounds {
                row: 1,
                lower: 2.0,
                upper: 1.0
            }
        );
        assert_eq!(
            error.to_string(),
            "constraint row 1 has empty bounds [2, 1]"
        );
        problem.lower[1] = f64::INFINITY;
        problem.upper[1] = f64::INFINITY;
        assert!(matches!(
            problem.solve(&fast()),
            Err(QpError::InvalidBounds { row: 1, .. })
        ));
    }

    #[test]
    fn wrong_sizes_are_dimension_errors() {
        let good = with_rows(
            unconstrained(DMatrix::identity(3, 3), DVector::zeros(3)),
            &DMatrix::identity(3, 3),
            &DVector::zeros(3),
            &DVector::from_element(3, 1.0),
        );
        let mut bad = good.clone();
        bad.hessian = DMatrix::identity(3, 2);
        assert_eq!(
            bad.solve(&fast()).unwrap_err().to_string(),
            "hessian is 3×2, expected 3×3 (n = gradient length)"
        );
        let mut bad = good.clone();
        bad.constraints = DMatrix::zeros(3, 4);
        assert_eq!(
            bad.solve(&fast()).unwrap_err().to_string(),
            "constraints is 3×4, expected m×3 (n = gradient length)"
        );
        let mut bad = good.clone();
        bad.upper = DVector::zeros(2);
        assert_eq!(
            bad.solve(&fast()).unwrap_err().to_string(),
            "upper is length 2, expected length 3 (rows of constraints)"
        );
        let mut bad = good;
        bad.gradient = DVector::zeros(4);
        assert!(matches!(
            bad.solve(&fast()),
            Err(QpError::Dimension {
                what: "hessian",
                ..
            })
        ));
    }

    #[test]
    fn nan_is_not_finite() {
        let good = with_rows(
            unconstrained(DMatrix::identity(2, 2), DVector::zeros(2)),
            &DMatrix::identity(2, 2),
            &DVector::zeros(2),
            &DVector::from_element(2, 1.0),
        );
        let what = |problem: QpProblem| match problem.solve(&fast()) {
            Err(QpError::NotFinite { what }) => what,
            other => panic!("expected NotFinite, got {other:?}"),
        };
        let mut bad = good.clone();
        bad.hessian[(1, 0)] = f64::NAN;
        assert_eq!(what(bad), "hessian[(1, 0)]");
        let mut bad = good.clone();
        bad.gradient[1] = f64::INFINITY;
        assert_eq!(what(bad), "gradient[1]");
        let mut bad = good.clone();
        bad.constraints[(0, 1)] = f64::NAN;
        assert_eq!(what(bad), "constraints[(0, 1)]");
        let mut bad = good;
        bad.lower[0] = f64::NAN;
        assert_eq!(what(bad.clone()), "lower[0]");
        assert_eq!(
            QpError::NotFinite { what: what(bad) }.to_string(),
            "lower[0] is not finite"
        );
    }

    #[test]
    fn asymmetric_hessian_is_rejected() {
        let problem = unconstrained(
            DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]),
            DVector::zeros(2),
        );
        assert!(matches!(
            problem.solve(&fast()),
            Err(QpError::NotSymmetric { row: 0, col: 1, .. })
        ));
    }
}

#[cfg(test)]
mod active_set_tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Random convex QPs like one control level: 12 variables, 3 dense equalities, box bounds
    /// tight enough that several are active.
    fn random_problem(rng: &mut impl Rng) -> QpProblem {
        let n = 12;
        let j = DMatrix::from_fn(8, n, |_, _| rng.gen_range(-1.0..1.0));
        let hessian = j.transpose() * &j + DMatrix::identity(n, n) * 1e-3;
        let gradient = DVector::from_fn(n, |_, _| rng.gen_range(-3.0..3.0));
        let mut constraints = DMatrix::zeros(3 + n, n);
        let mut lower = DVector::zeros(3 + n);
        let mut upper = DVector::zeros(3 + n);
        for r in 0..3 {
            for c in 0..n {
                constraints[(r, c)] = rng.gen_range(-1.0..1.0);
            }
        }
        for i in 0..n {
            constraints[(3 + i, i)] = 1.0;
            lower[3 + i] = -rng.gen_range(0.05..0.5);
            upper[3 + i] = rng.gen_range(0.05..0.5);
        }
        QpProblem {
            hessian,
            gradient,
            constraints,
            lower,
            upper,
        }
    }

    #[test]
    fn warm_active_set_gives_clarabels_optimum_and_follows_a_drifting_problem() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let clarabel = QpOptions {
            fast_path: false,
            ..QpOptions::default()
        };
        let mut exact_paths = 0;
        for _ in 0..30 {
            let mut problem = random_problem(&mut rng);
            let mut warm = ActiveSet::default();
            for step in 0..5 {
                // Drift the problem a little, as between control ticks.
                problem.gradient += DVector::from_fn(12, |_, _| rng.gen_range(-0.05..0.05));
                let ours = problem
                    .solve_warm(&QpOptions::default(), &mut warm)
                    .unwrap();
                let reference = problem.solve(&clarabel).unwrap();
                let diff = (&ours.x - &reference.x).amax();
                assert!(
                    diff < 1e-5,
                    "step {step}: {:?} differs from Clarabel by {diff}",
                    ours.path
                );
                // Clarabel is accurate to its tolerance; the KKT point is at least as good.
                let cost = |x: &DVector<f64>| {
                    0.5 * x.dot(&(&problem.hessian * x)) + problem.gradient.dot(x)
                };
                assert!(
                    cost(&ours.x) <= cost(&reference.x) + 1e-10 * cost(&reference.x).abs().max(1.0),
                    "step {step}"
                );
                exact_paths += (ours.path != SolvePath::Clarabel) as usize;
                let cx = &problem.constraints * &ours.x;
                for i in 0..cx.len() {
                    assert!(cx[i] >= problem.lower[i] - 1e-9 && cx[i] <= problem.upper[i] + 1e-9);
                }
            }
        }
        assert!(
            exact_paths > 100,
            "the active-set step solves most drifting problems ({exact_paths}/150)"
        );
    }
}
