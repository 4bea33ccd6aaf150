//! QpProblem: one dense QP level, `min ½ xᵀHx + gᵀx  s.t.  lower ≤ C x ≤ upper`, its checks,
//! and its rows by kind.

use nalgebra::{DMatrix, DVector};

use super::QpError;

/// A dense convex QP: `min ½ xᵀHx + gᵀx  s.t.  lower ≤ C x ≤ upper`.
///
/// Rows with `lower == upper` are equalities (Clarabel `ZeroConeT`); `±∞` bounds make a row one-sided
/// or free. Units are the caller's (for the paper's levels `x = q̇` in `[rad/s]`, `[m/s]`).
#[derive(Debug, Clone, PartialEq, Default)]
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

impl QpProblem {
    /// Number of variables `n`.
    pub fn nv(&self) -> usize {
        self.gradient.len()
    }

    /// Checks shapes, finiteness, bound order and symmetry of `H`; [`QpProblem::solve`](QpProblem::solve) calls it first.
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

    /// `C_i x`.
    pub(crate) fn row_dot(&self, i: usize, x: &DVector<f64>) -> f64 {
        let m = self.constraints.nrows();
        let c = self.constraints.as_slice();
        x.iter().enumerate().map(|(k, xk)| c[i + k * m] * xk).sum()
    }

    /// `C_i x` of every row `rows` lists, into `cx`, each bit for bit [`QpProblem::row_dot`]'s
    /// (the free rows among them get a value too, which nothing reads: they always hold).
    pub(super) fn constrained_values(&self, rows: &Rows, x: &DVector<f64>, cx: &mut DVector<f64>) {
        let m = self.constraints.nrows();
        if cx.len() != m {
            *cx = DVector::zeros(m);
        }
        let Some(&last) = rows.constrained.last() else {
            return;
        };
        // Down the columns (the storage's order) for all rows up to the last constrained one:
        // contiguous loads, and still each row's products added in column order from the
        // empty sum, as `row_dot` adds them.
        let rows_up_to = last + 1;
        let c = self.constraints.as_slice();
        let out = &mut cx.as_mut_slice()[..rows_up_to];
        out.fill(std::iter::empty::<f64>().sum());
        for (k, &xk) in x.iter().enumerate() {
            let column = &c[k * m..k * m + rows_up_to];
            for (o, &v) in out.iter_mut().zip(column) {
                *o += v * xk;
            }
        }
    }

    /// Every row within `tolerance · (1 + |bound|)` of its bounds, from `cx` of
    /// [`QpProblem::constrained_values`].
    pub(super) fn is_feasible(&self, rows: &Rows, cx: &DVector<f64>, tolerance: f64) -> bool {
        rows.constrained.iter().all(|&i| {
            let (lower, upper) = (self.lower[i], self.upper[i]);
            cx[i] >= lower - tolerance * (1.0 + lower.abs())
                && cx[i] <= upper + tolerance * (1.0 + upper.abs())
        })
    }
}

/// The rows of `C` by kind (index lists, reused from solve to solve).
#[derive(Debug, Clone, Default)]
pub(super) struct Rows {
    /// `lower == upper`.
    pub(super) equalities: Vec<usize>,
    /// Inequality rows with a finite upper bound.
    pub(super) upper_sides: Vec<usize>,
    /// Inequality rows with a finite lower bound.
    pub(super) lower_sides: Vec<usize>,
    /// Every row that is not free, in order.
    pub(super) constrained: Vec<usize>,
}

impl Rows {
    /// Sorts the rows of `problem`; free rows (both bounds infinite) are in no list.
    pub(super) fn classify(&mut self, problem: &QpProblem) {
        let m = problem.constraints.nrows();
        for v in [
            &mut self.equalities,
            &mut self.upper_sides,
            &mut self.lower_sides,
            &mut self.constrained,
        ] {
            v.clear();
            v.reserve(m);
        }
        self.equalities.clear();
        self.upper_sides.clear();
        self.lower_sides.clear();
        self.constrained.clear();
        for i in 0..problem.constraints.nrows() {
            let (lower, upper) = (problem.lower[i], problem.upper[i]);
            if lower == f64::NEG_INFINITY && upper == f64::INFINITY {
                continue;
            }
            self.constrained.push(i);
            if lower == upper {
                self.equalities.push(i);
                continue;
            }
            if upper.is_finite() {
                self.upper_sides.push(i);
            }
            if lower.is_finite() {
                self.lower_sides.push(i);
            }
        }
    }
}
