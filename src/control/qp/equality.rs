//! The equality-constrained optimum `min ½ xᵀHx + gᵀx  s.t.  E x = e` of a level, for its
//! equality rows and the inequality sides an active set holds.
//!
//! With `H` positive definite (every level with `ε > 0`), the range-space method: `H = L Lᵀ`,
//! `V = L⁻¹ Eᵀ` with unit columns, `V P = Q R` by the pivoted QR of [`PivotedQr`], and then
//! `x = L⁻ᵀ Q [R⁻ᵀ e ; −(Qᵀ L⁻¹ g)_{r..n}]` and multipliers `ν = −R⁻¹ (R⁻ᵀ e + (Qᵀ L⁻¹ g)_{0..r})`.
//! `L` and the factorization of the equality rows are computed once per level; the rows an
//! active set adds are factored on top of them (their QR on the complement of the equality
//! rows), so adding or dropping a bound never refactors `H` or the equalities.
//!
//! With `H` singular (`ε = 0`), the null-space method: `x = Y d + z`, `Yᵀ z = 0`, `z` from
//! `(PHP + σYYᵀ) z = −P(H Y d + g)` with `P = I − YYᵀ`, solved by Cholesky or, when that too is
//! singular, by the pseudo-inverse (the minimum-norm minimiser).

use nalgebra::{Cholesky as NalgebraCholesky, DMatrix, DVector, SymmetricEigen};

use super::dense::{Cholesky, PivotedQr};
use super::problem::{QpProblem, Rows};
use super::Side;

/// Below this ratio of a pivot to the largest diagonal entry, `H` (or the null-space matrix)
/// counts as singular: a regularisation this small relative to `‖H‖` changes `x` by less than
/// rounding would, and the pseudo-inverse then picks the minimum-norm minimiser.
pub(super) const SINGULAR_RATIO: f64 = 1e-10;

/// One row of a working set: which row of `C` and the bound it is held at.
#[derive(Debug, Clone, Copy)]
pub(super) struct Held {
    /// Row of `C`.
    pub(super) row: usize,
    /// The value `C_row x` is held at.
    pub(super) value: f64,
}

/// The range-space factorization of one level, reused across the active set's iterations.
#[derive(Debug, Clone, Default)]
pub(super) struct RangeSpace {
    cholesky: Cholesky,
    /// `L⁻¹ g`.
    g_hat: Vec<f64>,
    /// The unit columns `L⁻¹ c_iᵀ / s_i` of the equality rows, factored.
    equalities: PivotedQr,
    /// `e_i / s_i` of the equality columns, in input order.
    equality_rhs: Vec<f64>,
    /// Row of `C`, bound `e_i` and `1 / s_i` of each equality column, in input order.
    equality_rows: Vec<usize>,
    equality_value: Vec<f64>,
    equality_scale: Vec<f64>,
    /// The held bounds' unit columns after `Q_eqᵀ`, factored on rows `r_eq..n`.
    bounds: PivotedQr,
    bound_rhs: Vec<f64>,
    /// `1 / s` of each held bound's column.
    bound_scale: Vec<f64>,
    column: Vec<f64>,
    correction: Vec<f64>,
    z: Vec<f64>,
    t: Vec<f64>,
}

impl RangeSpace {
    /// Room for `m` rows of an `n`-variable problem (equalities or held bounds).
    pub(super) fn reserve(&mut self, n: usize, m: usize) {
        self.equalities.reserve(n, m);
        self.bounds.reserve(n, m);
        for v in [
            &mut self.equality_rhs,
            &mut self.equality_value,
            &mut self.equality_scale,
            &mut self.bound_rhs,
            &mut self.bound_scale,
            &mut self.t,
            &mut self.correction,
        ] {
            v.reserve(m.saturating_sub(v.len()));
        }
        self.equality_rows
            .reserve(m.saturating_sub(self.equality_rows.len()));
        self.g_hat.reserve(n.saturating_sub(self.g_hat.len()));
        self.z.reserve(n.saturating_sub(self.z.len()));
        self.column.resize(n, 0.0);
    }

    /// Factors `H` and the equality rows of `problem`; false if `H` is not positive definite.
    pub(super) fn prepare(
        &mut self,
        problem: &QpProblem,
        rows: &Rows,
        diagonal: bool,
        rank_tolerance: f64,
    ) -> bool {
        let n = problem.nv();
        if !self
            .cholesky
            .factor(&problem.hessian, diagonal, SINGULAR_RATIO)
        {
            return false;
        }
        self.g_hat.clear();
        self.g_hat.extend_from_slice(problem.gradient.as_slice());
        self.cholesky.solve_lower(&mut self.g_hat);
        let m = rows.equalities.len();
        self.equalities.reserve(n, m);
        self.equality_rhs.clear();
        self.equality_rows.clear();
        self.equality_value.clear();
        self.equality_scale.clear();
        self.column.resize(n, 0.0);
        for (k, &i) in rows.equalities.iter().enumerate() {
            for (c, v) in self.column.iter_mut().enumerate() {
                *v = problem.constraints[(i, c)];
            }
            self.cholesky.solve_lower(&mut self.column);
            let s = norm(&self.column);
            // A zero row constrains nothing if its bound is 0; the feasibility check catches 0 = 1.
            let (scale, rhs) = if s > 0.0 {
                (1.0 / s, problem.lower[i] / s)
            } else {
                (0.0, 0.0)
            };
            for (r, v) in self.column.iter().enumerate() {
                self.equalities.a[(r, k)] = v * scale;
            }
            self.equality_rhs.push(rhs);
            self.equality_rows.push(i);
            self.equality_value.push(problem.lower[i]);
            self.equality_scale.push(scale);
        }
        self.equalities.factor(0, m, rank_tolerance);
        true
    }

    /// The optimum with the equality rows and `held` bounds active, into `x`, and the
    /// multipliers of `held` into `nu` (same order). A held bound in the span of the others (a
    /// degenerate vertex: more bounds touch than there are directions left) is implied by them
    /// or slack: it is left out of the factorization and gets `ν = 0`.
    pub(super) fn solve(
        &mut self,
        problem: &QpProblem,
        held: &[Held],
        rank_tolerance: f64,
        x: &mut DVector<f64>,
        nu: &mut Vec<f64>,
    ) {
        let n = problem.nv();
        let r_eq = self.equalities.rank;
        let k = held.len();
        self.bounds.reserve(n, k);
        self.bound_rhs.clear();
        self.bound_scale.clear();
        for (j, h) in held.iter().enumerate() {
            for (c, v) in self.column.iter_mut().enumerate() {
                *v = problem.constraints[(h.row, c)];
            }
            self.cholesky.solve_lower(&mut self.column);
            let s = norm(&self.column);
            // A zero row is dependent on anything: the factorization leaves it out.
            let scale = if s > 0.0 { 1.0 / s } else { 0.0 };
            self.column.iter_mut().for_each(|v| *v *= scale);
            self.equalities.apply_qt(&mut self.column);
            for (r, v) in self.column.iter().enumerate() {
                self.bounds.a[(r, j)] = *v;
            }
            self.bound_rhs.push(h.value * scale);
            self.bound_scale.push(scale);
        }
        self.bounds.factor(r_eq, k, rank_tolerance);
        let r = r_eq + self.bounds.rank;
        // z = Qᵀ L⁻¹ g.
        self.z.clear();
        self.z.extend_from_slice(&self.g_hat);
        self.equalities.apply_qt(&mut self.z);
        self.bounds.apply_qt(&mut self.z);
        // t = R⁻ᵀ e (forward substitution down R's columns, in pivot order).
        self.t.clear();
        for j in 0..r {
            let mut s = if j < r_eq {
                self.equality_rhs[self.equalities.perm[j]]
            } else {
                self.bound_rhs[self.bounds.perm[j - r_eq]]
            };
            for i in 0..j {
                s -= self.r(i, j) * self.t[i];
            }
            self.t.push(s / self.r(j, j));
        }
        // x = L⁻ᵀ Q [t; −z_{r..n}].
        let y = x.as_mut_slice();
        y[..r].copy_from_slice(&self.t);
        for i in r..n {
            y[i] = -self.z[i];
        }
        self.bounds.apply_q(y);
        self.equalities.apply_q(y);
        self.cholesky.solve_upper(y);
        self.refine(problem, held, x);
        // ν = −R⁻¹ (t + z_{0..r}), back substitution; the bounds' part, in `held` order.
        for i in 0..r {
            self.t[i] += self.z[i];
        }
        for i in (0..r).rev() {
            let mut s = self.t[i];
            for j in i + 1..r {
                s -= self.r(i, j) * self.t[j];
            }
            self.t[i] = s / self.r(i, i);
        }
        nu.clear();
        nu.resize(k, 0.0);
        for jb in 0..self.bounds.rank {
            // The rows were divided by positive norms: the multipliers keep their signs.
            nu[self.bounds.perm[jb]] = -self.t[r_eq + jb];
        }
    }

    /// One step of iterative refinement of the working set's rows: `x ← x + δ` with the
    /// smallest `‖Lᵀδ‖` that cancels their residual `E x − e`, from the same factors. It brings
    /// `A q̇*` of the CMC rows from ~1e-13 (when bounds are held) to rounding level.
    fn refine(&mut self, problem: &QpProblem, held: &[Held], x: &mut DVector<f64>) {
        let r_eq = self.equalities.rank;
        let r = r_eq + self.bounds.rank;
        self.correction.clear();
        for j in 0..r {
            let (row, value, scale) = if j < r_eq {
                let input = self.equalities.perm[j];
                (
                    self.equality_rows[input],
                    self.equality_value[input],
                    self.equality_scale[input],
                )
            } else {
                let input = self.bounds.perm[j - r_eq];
                (held[input].row, held[input].value, self.bound_scale[input])
            };
            let residual = (problem.row_dot(row, x) - value) * scale;
            let mut s = -residual;
            for i in 0..j {
                s -= self.r(i, j) * self.correction[i];
            }
            self.correction.push(s / self.r(j, j));
        }
        let w = &mut self.column;
        w.iter_mut().for_each(|v| *v = 0.0);
        w[..r].copy_from_slice(&self.correction);
        self.bounds.apply_q(w);
        self.equalities.apply_q(w);
        self.cholesky.solve_upper(w);
        for (xi, wi) in x.iter_mut().zip(w.iter()) {
            *xi += wi;
        }
    }

    /// `R[i][j]` of the whole working set: the equality block, then the bounds' columns.
    fn r(&self, i: usize, j: usize) -> f64 {
        let r_eq = self.equalities.rank;
        if j < r_eq {
            self.equalities.r(i, j)
        } else {
            self.bounds.a[(i, j - r_eq)]
        }
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The equality rows `E x = e` compressed to an orthonormal basis of their row space, `Yᵀ x = d`,
/// by the pivoted QR of the unit rows: for Clarabel (far better conditioned than the raw rows)
/// and for the null-space method.
#[derive(Debug, Clone)]
pub(super) struct RowBasis {
    /// `Y`, n × r, orthonormal columns.
    pub(super) directions: DMatrix<f64>,
    /// `d`, length r.
    pub(super) rhs: DVector<f64>,
}

impl RowBasis {
    /// The basis of `held` rows of `problem`.
    pub(super) fn new(problem: &QpProblem, held: &[Held], rank_tolerance: f64) -> Self {
        let n = problem.nv();
        let mut qr = PivotedQr::default();
        qr.reserve(n, held.len());
        let mut rhs = Vec::with_capacity(held.len());
        for (k, h) in held.iter().enumerate() {
            let row = problem.constraints.row(h.row);
            let s = row.norm();
            let scale = if s > 0.0 { 1.0 / s } else { 0.0 };
            for c in 0..n {
                qr.a[(c, k)] = row[c] * scale;
            }
            rhs.push(h.value * scale);
        }
        qr.factor(0, held.len(), rank_tolerance);
        let r = qr.rank;
        let mut directions = DMatrix::zeros(n, r);
        let mut unit = vec![0.0; n];
        for k in 0..r {
            unit.iter_mut().for_each(|v| *v = 0.0);
            unit[k] = 1.0;
            qr.apply_q(&mut unit);
            directions.set_column(k, &DVector::from_column_slice(&unit));
        }
        // Yᵀ x = d with Eᵀ_r = Y R: R ᵀ d = e_r.
        let mut d = DVector::zeros(r);
        for j in 0..r {
            let mut s = rhs[qr.perm[j]];
            for i in 0..j {
                s -= qr.r(i, j) * d[i];
            }
            d[j] = s / qr.r(j, j);
        }
        RowBasis { directions, rhs: d }
    }

    /// Whether the raw rows hold at the basis' minimum-norm point `Y d`, so that the basis
    /// describes the same set (false for inconsistent rows such as x₀ = 1 and x₀ = 2).
    pub(super) fn is_consistent(&self, problem: &QpProblem, held: &[Held], tolerance: f64) -> bool {
        let x0 = &self.directions * &self.rhs;
        held.iter().all(|h| {
            let value = problem.constraints.row(h.row).transpose().dot(&x0);
            (value - h.value).abs() <= tolerance * (1.0 + h.value.abs())
        })
    }
}

/// The null-space optimum with `held` rows active; `None` if that problem is unbounded or not
/// convex. For singular `H` only (it forms `n × n` products and allocates).
pub(super) fn null_space_optimum(
    problem: &QpProblem,
    held: &[Held],
    rank_tolerance: f64,
) -> Option<DVector<f64>> {
    let basis = RowBasis::new(problem, held, rank_tolerance);
    let y = &basis.directions;
    let x0 = y * &basis.rhs;
    let h = &problem.hessian;
    let c = h * &x0 + &problem.gradient;
    let (m, b) = if y.ncols() == 0 {
        (h.clone(), c)
    } else {
        let sigma = h.diagonal().max().max(f64::MIN_POSITIVE);
        let hy = h * y;
        let hp = h - &hy * y.transpose();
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

/// Multipliers `ν` of `held` rows at `x` from stationarity `H x + g + Σ ν_i c_i = 0`, by least
/// squares with the pivoted QR; `None` if no `ν` satisfies it (x is not optimal on those rows).
pub(super) fn multipliers(
    problem: &QpProblem,
    held: &[Held],
    x: &DVector<f64>,
) -> Option<Vec<f64>> {
    let n = problem.nv();
    let k = held.len();
    let r = -(&problem.hessian * x + &problem.gradient);
    let mut qr = PivotedQr::default();
    qr.reserve(n, k);
    for (j, h) in held.iter().enumerate() {
        for c in 0..n {
            qr.a[(c, j)] = problem.constraints[(h.row, c)];
        }
    }
    qr.factor(0, k, 1e-12);
    let mut w = r.as_slice().to_vec();
    qr.apply_qt(&mut w);
    let rank = qr.rank;
    let mut nu = vec![0.0; k];
    let mut t = w[..rank].to_vec();
    for i in (0..rank).rev() {
        let mut s = t[i];
        for j in i + 1..rank {
            s -= qr.r(i, j) * t[j];
        }
        t[i] = s / qr.r(i, i);
    }
    for (j, &v) in t.iter().enumerate() {
        nu[qr.perm[j]] = v;
    }
    // The least-squares residual must vanish for x to be stationary on these rows.
    let mut fit = DVector::zeros(n);
    for (j, h) in held.iter().enumerate() {
        fit += problem.constraints.row(h.row).transpose() * nu[j];
    }
    let scale = 1.0 + r.amax() + problem.gradient.amax();
    ((fit - &r).amax() <= 1e-9 * scale).then_some(nu)
}

/// The bound a held side stands for.
pub(super) fn held_value(problem: &QpProblem, row: usize, side: Side) -> f64 {
    match side {
        Side::Lower => problem.lower[row],
        Side::Upper => problem.upper[row],
    }
}

/// `y = −A⁺ b` for symmetric PSD `A`: Cholesky when well conditioned, else the eigen-decomposition with
/// eigenvalues below `SINGULAR_RATIO · λ_max` treated as zero. `None` if `b` has a component along
/// such a direction (unbounded below) or `A` has a clearly negative eigenvalue (not convex).
pub(super) fn projected_solve(a: DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    if b.is_empty() {
        return Some(DVector::zeros(0));
    }
    if let Some(cholesky) = NalgebraCholesky::new(a.clone()) {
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
