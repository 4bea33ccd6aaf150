//! Clarabel: the interior-point solver of last resort, and the only file that names clarabel.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

use super::equality::RowBasis;
use super::problem::{QpProblem, Rows};
use super::{QpError, QpOptions, QpSolution, QpStatus, SolvePath};

/// Solves `problem` with Clarabel; the equality rows go in as `basis` (orthonormal, far better
/// conditioned) when it describes them, else raw, so that Clarabel can certify infeasibility.
pub(super) fn solve(
    problem: &QpProblem,
    rows: &Rows,
    basis: Option<&RowBasis>,
    options: &QpOptions,
) -> Result<QpSolution, QpError> {
    let n = problem.nv();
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
                a.row_mut(k).copy_from(&problem.constraints.row(i));
                b.push(problem.lower[i]);
            }
        }
    }
    let mut k = n_equalities;
    for &i in &rows.upper_sides {
        a.row_mut(k).copy_from(&problem.constraints.row(i));
        b.push(problem.upper[i]);
        k += 1;
    }
    for &i in &rows.lower_sides {
        a.row_mut(k).copy_from(&(-problem.constraints.row(i)));
        b.push(-problem.lower[i]);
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

    let p = csc(&problem.hessian, true);
    let a = csc(&a, false);
    let q: Vec<f64> = problem.gradient.iter().copied().collect();
    let mut solver =
        DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|error| QpError::Setup {
            message: error.to_string(),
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
