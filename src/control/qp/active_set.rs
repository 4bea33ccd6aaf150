//! The active-set step: from the bounds held at the previous solve (the last control tick),
//! bounds are added while violated and dropped while their multiplier has the wrong sign; a
//! point that passes the KKT conditions (primal and dual feasibility, stationarity) is the exact
//! optimum of the convex QP. With no bound held it is the equality-only optimum (the fast path).

use nalgebra::DVector;

use super::equality::{held_value, multipliers, null_space_optimum, Held, RangeSpace};
use super::problem::{QpProblem, Rows};
use super::{ActiveSet, QpOptions, Side};

/// How the level's equality-constrained problems are solved.
pub(super) enum Method<'a> {
    /// `H` positive definite, factored once (with the equality rows).
    RangeSpace(&'a mut RangeSpace),
    /// `H` singular: the null-space method, from scratch each time.
    NullSpace,
}

/// Buffers of the active-set step.
#[derive(Debug, Clone, Default)]
pub(super) struct Scratch {
    held: Vec<Held>,
    nu: Vec<f64>,
    cx: DVector<f64>,
}

impl Scratch {
    /// Room for `m` held rows of an `n`-variable problem.
    pub(super) fn reserve(&mut self, _n: usize, m: usize) {
        if self.cx.len() != m {
            self.cx = DVector::zeros(m);
        }
        self.held.reserve(m.saturating_sub(self.held.len()));
        self.nu.reserve(m.saturating_sub(self.nu.len()));
    }
}

/// Iterates from `active` to a KKT point, leaving it in `x` and its held bounds in `active`;
/// returns the iterations, or `None` when it cannot certify one (then Clarabel decides). With
/// `max_iterations = 0` beyond the first solve only the equality-only optimum is tried.
pub(super) fn solve(
    problem: &QpProblem,
    rows: &Rows,
    options: &QpOptions,
    method: &mut Method,
    active: &mut ActiveSet,
    scratch: &mut Scratch,
    x: &mut DVector<f64>,
    extra_iterations: usize,
) -> Option<u32> {
    let tol = options.feasibility_tolerance;
    let scale = 1.0 + problem.gradient.amax();
    let max_iterations = 1 + extra_iterations + active.bounds.len();
    for iteration in 0..max_iterations {
        scratch.held.clear();
        scratch
            .held
            .extend(active.bounds.iter().map(|&(row, side)| Held {
                row,
                value: held_value(problem, row, side),
            }));
        match method {
            Method::RangeSpace(rs) => rs.solve(
                problem,
                &scratch.held,
                options.rank_tolerance,
                x,
                &mut scratch.nu,
            ),
            Method::NullSpace => {
                let mut all: Vec<Held> = rows
                    .equalities
                    .iter()
                    .map(|&row| Held {
                        row,
                        value: problem.lower[row],
                    })
                    .collect();
                all.extend_from_slice(&scratch.held);
                *x = null_space_optimum(problem, &all, options.rank_tolerance)?;
                let nu = multipliers(problem, &all, x)?;
                scratch.nu.clear();
                scratch.nu.extend_from_slice(&nu[rows.equalities.len()..]);
            }
        }
        // Primal: add the most violated inequality side.
        problem.constrained_values(rows, x, &mut scratch.cx);
        let cx = &scratch.cx;
        let mut worst: Option<(usize, Side, f64)> = None;
        for &i in rows.upper_sides.iter().chain(&rows.lower_sides) {
            if active.bounds.iter().any(|&(j, _)| j == i) {
                continue;
            }
            let (l, u) = (problem.lower[i], problem.upper[i]);
            let below = (l - cx[i]) / (1.0 + l.abs());
            let above = (cx[i] - u) / (1.0 + u.abs());
            for (side, v) in [(Side::Lower, below), (Side::Upper, above)] {
                if v > tol && worst.is_none_or(|w| v > w.2) {
                    worst = Some((i, side, v));
                }
            }
        }
        if let Some((i, side, _)) = worst {
            if iteration + 1 == max_iterations {
                return None;
            }
            active.bounds.push((i, side));
            continue;
        }
        // Inconsistent equalities (or held bounds that contradict them) are Clarabel's to report.
        if !problem.is_feasible(rows, &scratch.cx, tol) {
            return None;
        }
        // Dual: an upper bound needs ν ≥ 0, a lower bound ν ≤ 0; drop the worst offender.
        let mut wrong: Option<(usize, f64)> = None;
        for (w, &(_, side)) in active.bounds.iter().enumerate() {
            let v = scratch.nu[w] * if side == Side::Upper { 1.0 } else { -1.0 };
            if v < -1e-9 * scale && wrong.is_none_or(|(_, best)| v < best) {
                wrong = Some((w, v));
            }
        }
        match wrong {
            Some((w, _)) => {
                active.bounds.remove(w);
            }
            None => return Some(iteration as u32),
        }
    }
    None
}
